"""Constant-density polyhedron gravity (Werner & Scheeres 1996) and its meshes.

With r_e (r_f) the vector from the field point to any point of edge e (face f), F_f =
n_f n_fᵀ (outward normal), E_e = n_A n_{e,A}ᵀ + n_B n_{e,B}ᵀ (the normals of the two
faces at the edge and the edge's outward normals within them), L_e = ln((r_1 + r_2 +
e) / (r_1 + r_2 - e)) and ω_f the signed solid angle of face f seen from the point:

    U = (G ρ / 2) [Σ_e r_e·E_e·r_e L_e - Σ_f r_f·F_f·r_f ω_f]
    a = ∇U = -G ρ Σ_e E_e r_e L_e + G ρ Σ_f F_f r_f ω_f
    ∇∇U = G ρ Σ_e E_e L_e - G ρ Σ_f F_f ω_f,

valid everywhere, down to the surface; the Laplacian is -G ρ Σ_f ω_f: -4πGρ inside,
0 outside (a test of the mesh and of the code). Σ_f ω_f also tells inside from outside
(:meth:`Polyhedron.inside`, impact detection against the mesh).

Meshes (:func:`read_mesh`): the PDS ``v x y z`` / ``f i j k`` format (Eros, 7,790 facets,
0-based) and the ``n_vertices n_facets`` header format (Eros, 1,708 facets, 1-based);
the index base is detected (a closed mesh uses every vertex) or declared. A mesh that is
not closed, not consistently oriented or whose volume is not positive is refused.

Spherical-harmonic coefficients of the polyhedron (:func:`polyhedron_coefficients`): the
exact mean of the regular solid harmonics over the body, by a conical-product rule on
the tetrahedra (origin, face) with signed volumes, exact for polynomials of the degree.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.special import roots_jacobi

from . import polyhedron_kernel
from .constants import G_M3_KG_S2

BLOCK_POINTS = 64
"""Field points evaluated at once (each against every face and edge)."""


class MeshError(ValueError):
    """A mesh file that cannot be read or is not a closed, outward-oriented surface."""


def read_mesh(
    path: str | Path, index_base: int | None = None, scale_m: float = 1000.0
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) [m] and facets (F, 3) (0-based vertex indices) of a mesh file.

    Parameters
    ----------
    path : str or pathlib.Path
        A ``v x y z`` / ``f i j k`` file (PDS) or an ``n_vertices n_facets`` header file.
    index_base : int, optional
        0 or 1: the facets' first vertex index; None: detected (a closed mesh uses every
        vertex, so the smallest index is the base).
    scale_m : float, default 1000.0
        Metres per file unit (the bundled files are in km).

    Returns
    -------
    vertices : ndarray (V, 3)
        [m].
    facets : ndarray (F, 3) of int
        0-based.

    Raises
    ------
    MeshError
        An unreadable file, a malformed line (named), counts that disagree with the
        header, indices that fit neither base (or not the declared one), or a mesh that
        :func:`check_closed` refuses.
    """
    path = Path(path)
    try:
        lines = [ln.split() for ln in path.read_text().splitlines()]
    except (OSError, UnicodeDecodeError) as exc:
        raise MeshError(f"{path}: cannot read the mesh file ({exc})") from exc
    lines = [(k + 1, p) for k, p in enumerate(lines) if p]
    if not lines:
        raise MeshError(f"{path}: empty mesh file")
    verts, faces = [], []
    try:
        if lines[0][1][0].lower() in ("v", "f"):
            for no, p in lines:
                tag = p[0].lower()
                if tag == "v" and len(p) == 4:
                    verts.append([float(x) for x in p[1:]])
                elif tag == "f" and len(p) == 4:
                    faces.append([int(x) for x in p[1:]])
                else:
                    raise MeshError(
                        f"{path}:{no}: not 'v x y z' or 'f i j k': {' '.join(p)[:60]!r}"
                    )
        else:
            nv, nf = (int(x) for x in lines[0][1][:2])
            body = lines[1:]
            if len(body) != nv + nf:
                raise MeshError(
                    f"{path}: the header says {nv} vertices and {nf} facets, the file has "
                    f"{len(body)} lines after it"
                )
            for no, p in body[:nv]:
                if len(p) != 3:
                    raise MeshError(f"{path}:{no}: a vertex line needs x y z")
                verts.append([float(x) for x in p])
            for no, p in body[nv:]:
                if len(p) != 3:
                    raise MeshError(f"{path}:{no}: a facet line needs i j k")
                faces.append([int(x) for x in p])
    except ValueError as exc:
        if isinstance(exc, MeshError):
            raise
        raise MeshError(f"{path}: a number that does not parse ({exc})") from None
    v = np.array(verts, dtype=float) * scale_m
    f = np.array(faces, dtype=np.int64)
    if len(v) < 4 or len(f) < 4:
        raise MeshError(f"{path}: {len(v)} vertices and {len(f)} facets: not a solid")
    lo, hi = int(f.min()), int(f.max())
    base = lo if index_base is None else int(index_base)
    if base not in (0, 1) or lo < base or hi - base > len(v) - 1:
        raise MeshError(
            f"{path}: facet indices {lo}..{hi} with {len(v)} vertices fit "
            + ("neither base 0 nor base 1" if index_base is None else f"not base {index_base}")
        )
    f = f - base
    check_closed(v, f, str(path))
    return v, f


def check_closed(vertices: np.ndarray, facets: np.ndarray, where: str = "mesh") -> float:
    """Refuse a mesh that is not a closed, consistently outward-oriented surface.

    Every directed edge must appear once and its reverse once (closed, consistently
    oriented), no facet may be degenerate, and the signed volume must be positive
    (outward normals with counterclockwise facets).

    Parameters
    ----------
    vertices : ndarray (V, 3)
        [m].
    facets : ndarray (F, 3)
        0-based indices.
    where : str, default "mesh"
        The name for messages (the file).

    Returns
    -------
    float
        The volume [m^3].

    Raises
    ------
    MeshError
        An open edge, an edge used twice in one direction, a degenerate facet, or a
        volume that is not positive (an inside-out mesh).
    """
    f = np.asarray(facets)
    if np.any((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])):
        raise MeshError(f"{where}: a facet repeats a vertex")
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    n = len(vertices)
    key = directed[:, 0] * n + directed[:, 1]
    rev = directed[:, 1] * n + directed[:, 0]
    if len(np.unique(key)) != len(key):
        raise MeshError(
            f"{where}: an edge is used twice in one direction (facets not consistently oriented)"
        )
    if not np.all(np.isin(rev, key)):
        raise MeshError(f"{where}: the mesh is not closed (an edge belongs to one facet only)")
    v = np.asarray(vertices)
    vol = float(np.sum(np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])))) / 6.0
    if not vol > 0:
        raise MeshError(f"{where}: volume {vol:.6g} m^3 is not positive (the mesh is inside out)")
    return vol


@dataclass
class Polyhedron:
    """A constant-density polyhedron's gravity field (potential, acceleration, gradient).

    Parameters
    ----------
    vertices : ndarray (V, 3)
        [m], body frame.
    facets : ndarray (F, 3)
        0-based, counterclockwise seen from outside.
    density_kg_m3 : float
        ρ [kg/m^3], > 0.

    Raises
    ------
    MeshError
        If the mesh is not closed and outward-oriented (:func:`check_closed`).
    ValueError
        If the density is not > 0.
    """

    vertices: np.ndarray
    facets: np.ndarray
    density_kg_m3: float
    volume_m3: float = field(init=False)

    name = "polyhedron"

    def __post_init__(self):
        self.vertices = np.asarray(self.vertices, dtype=float)
        self.facets = np.asarray(self.facets, dtype=np.int64)
        if not self.density_kg_m3 > 0:
            raise ValueError(f"density must be > 0 (got {self.density_kg_m3})")
        self.volume_m3 = check_closed(self.vertices, self.facets)
        v, f = self.vertices, self.facets
        e1, e2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
        nrm = np.cross(e1, e2)
        nrm /= np.linalg.norm(nrm, axis=1)[:, None]
        self._face_f = nrm[:, :, None] * nrm[:, None, :]  # (F, 3, 3)
        # each undirected edge once, with E_e summed over its two facets
        edges, mats = {}, {}
        for k in range(3):
            a, b = f[:, k], f[:, (k + 1) % 3]
            d = v[b] - v[a]
            en = np.cross(d, nrm)
            en /= np.linalg.norm(en, axis=1)[:, None]
            outer = nrm[:, :, None] * en[:, None, :]
            for i in range(len(f)):
                key = (min(a[i], b[i]), max(a[i], b[i]))
                mats[key] = mats.get(key, 0.0) + outer[i]
                edges[key] = key
        keys = list(edges)
        self._edge_ends = np.array(keys, dtype=np.int64)  # (E, 2)
        self._edge_e = np.array([mats[k] for k in keys])  # (E, 3, 3)
        i, j = self._edge_ends.T
        self._edge_len = np.linalg.norm(v[j] - v[i], axis=1)
        self.mu_m3_s2 = G_M3_KG_S2 * self.density_kg_m3 * self.volume_m3

    @classmethod
    def from_gm(cls, vertices, facets, mu_m3_s2: float) -> Polyhedron:
        """The polyhedron whose density gives GM = mu_m3_s2 [m^3/s^2].

        Parameters
        ----------
        vertices, facets : ndarray
            As the class.
        mu_m3_s2 : float
            GM [m^3/s^2], > 0.

        Returns
        -------
        Polyhedron
            ρ = mu / (G V).
        """
        vol = check_closed(np.asarray(vertices, float), np.asarray(facets))
        return cls(vertices, facets, mu_m3_s2 / (G_M3_KG_S2 * vol))

    def _terms(self, p: np.ndarray):
        """Per block of field points p (B, 3): (L_e, r_e) of the edges and (ω_f, r_f)."""
        v, f = self.vertices, self.facets
        r = v[None, :, :] - p[:, None, :]  # (B, V, 3): vertices seen from the points
        dist = np.linalg.norm(r, axis=2)
        i, j = self._edge_ends.T
        length = self._edge_len
        s = dist[:, i] + dist[:, j]
        le = np.log((s + length) / (s - length))  # (B, E)
        r1, r2, r3 = r[:, f[:, 0]], r[:, f[:, 1]], r[:, f[:, 2]]
        d1, d2, d3 = dist[:, f[:, 0]], dist[:, f[:, 1]], dist[:, f[:, 2]]
        num = np.einsum("bfi,bfi->bf", r1, np.cross(r2, r3))
        den = (
            d1 * d2 * d3
            + d1 * np.einsum("bfi,bfi->bf", r2, r3)
            + d2 * np.einsum("bfi,bfi->bf", r3, r1)
            + d3 * np.einsum("bfi,bfi->bf", r1, r2)
        )
        omega = 2.0 * np.arctan2(num, den)  # (B, F)
        return le, r[:, i], omega, r1

    def _blocks(self, r_m, fn):
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        return [fn(r[k : k + BLOCK_POINTS]) for k in range(0, len(r), BLOCK_POINTS)]

    def potential(self, r_m: np.ndarray) -> np.ndarray:
        """U (N,) [m^2/s^2] at positions r_m (N, 3) [m] (positive, mu / r far away).

        Parameters
        ----------
        r_m : ndarray (N, 3)
            Positions [m], body frame.

        Returns
        -------
        ndarray (N,)
            The potential.
        """

        def block(p):
            le, re, om, rf = self._terms(p)
            edge = np.einsum("bei,eij,bej,be->b", re, self._edge_e, re, le)
            face = np.einsum("bfi,fij,bfj,bf->b", rf, self._face_f, rf, om)
            return 0.5 * G_M3_KG_S2 * self.density_kg_m3 * (edge - face)

        return np.concatenate(self._blocks(r_m, block))

    def acceleration(self, r_m: np.ndarray) -> np.ndarray:
        """∇U (N, 3) [m/s^2] at positions r_m (N, 3) [m].

        Parameters
        ----------
        r_m : ndarray (N, 3)
            Positions [m], body frame.

        Returns
        -------
        ndarray (N, 3)
            The acceleration.
        """

        def block(p):
            le, re, om, rf = self._terms(p)
            edge = np.einsum("eij,bej,be->bi", self._edge_e, re, le)
            face = np.einsum("fij,bfj,bf->bi", self._face_f, rf, om)
            return G_M3_KG_S2 * self.density_kg_m3 * (face - edge)

        return np.concatenate(self._blocks(r_m, block))

    def gradient(self, r_m: np.ndarray) -> np.ndarray:
        """∇∇U (N, 3, 3) [1/s^2] at positions r_m (N, 3) [m].

        Parameters
        ----------
        r_m : ndarray (N, 3)
            Positions [m], body frame.

        Returns
        -------
        ndarray (N, 3, 3)
            d a_i / d r_j; its trace is -4πGρ inside, 0 outside.
        """

        def block(p):
            le, _, om, _ = self._terms(p)
            edge = np.einsum("eij,be->bij", self._edge_e, le)
            face = np.einsum("fij,bf->bij", self._face_f, om)
            return G_M3_KG_S2 * self.density_kg_m3 * (edge - face)

        return np.concatenate(self._blocks(r_m, block))

    def _one(self, x: float, y: float, z: float, acceleration: bool):
        kernel = polyhedron_kernel.compiled()
        if kernel is None:
            return None
        return kernel(float(x), float(y), float(z), self.vertices, self._edge_ends,
                      self._edge_e, self._edge_len, self.facets, self._face_f,
                      G_M3_KG_S2 * self.density_kg_m3, acceleration)  # fmt: skip

    def acceleration_xyz(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """The acceleration at one point given as floats [m] -> (ax, ay, az) [m/s^2].

        The integrator's right-hand side: the compiled one-point kernel
        (:mod:`relaysim.physics.polyhedron_kernel`) when numba is installed, else
        :meth:`acceleration` with one point; equal to rounding.

        Parameters
        ----------
        x, y, z : float
            Position [m], body frame.

        Returns
        -------
        tuple of float
            (ax, ay, az) [m/s^2].
        """
        got = self._one(x, y, z, True)
        if got is None:
            a = self.acceleration(np.array([[x, y, z]]))[0]
            return float(a[0]), float(a[1]), float(a[2])
        return got[0], got[1], got[2]

    def solid_angle_xyz(self, x: float, y: float, z: float) -> float:
        """:meth:`solid_angle_sum` at one point given as floats [m] (the impact event).

        Parameters
        ----------
        x, y, z : float
            Position [m], body frame.

        Returns
        -------
        float
            The summed signed solid angle [sr] (compiled when numba is installed).
        """
        got = self._one(x, y, z, False)
        if got is None:
            return float(self.solid_angle_sum(np.array([[x, y, z]]))[0])
        return got[3]

    def solid_angle_sum(self, r_m: np.ndarray) -> np.ndarray:
        """Σ_f ω_f (N,): 4π inside the body, 0 outside, 2π on a face.

        Parameters
        ----------
        r_m : ndarray (N, 3)
            Positions [m], body frame.

        Returns
        -------
        ndarray (N,)
            The summed signed solid angle [sr].
        """
        return np.concatenate(self._blocks(r_m, lambda p: self._terms(p)[2].sum(axis=1)))

    def inside(self, r_m: np.ndarray) -> np.ndarray:
        """Whether positions r_m (N, 3) [m] are inside the body (impact detection).

        Parameters
        ----------
        r_m : ndarray (N, 3)
            Positions [m], body frame.

        Returns
        -------
        ndarray (N,) of bool
            Σ ω_f > 2π.
        """
        return self.solid_angle_sum(r_m) > 2.0 * np.pi


def tetrahedron_rule(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Barycentric-free nodes (K, 3) and weights (K,) on the unit simplex, exact for
    polynomials of total degree <= ``degree`` (Stroud's conical product of Gauss-Jacobi
    rules: x = s, y = t (1 - s), z = u (1 - s)(1 - t)); the weights sum to 1/6.

    Parameters
    ----------
    degree : int
        The polynomial degree to integrate exactly.

    Returns
    -------
    nodes : ndarray (K, 3)
        (x, y, z) in the unit simplex.
    weights : ndarray (K,)
        Weights.
    """
    k = degree // 2 + 1
    rules = []
    for alpha in (2.0, 1.0, 0.0):
        t, w = roots_jacobi(k, alpha, 0.0)  # weight (1 - t)^alpha on [-1, 1]
        rules.append((0.5 * (t + 1.0), w / 2.0 ** (alpha + 1.0)))
    (s, ws), (t, wt), (u, wu) = rules
    S, T, U = np.meshgrid(s, t, u, indexing="ij")
    W = ws[:, None, None] * wt[None, :, None] * wu[None, None, :]
    nodes = np.stack([S, T * (1 - S), U * (1 - S) * (1 - T)], axis=-1).reshape(-1, 3)
    return nodes, W.ravel()


def polyhedron_coefficients(poly: Polyhedron, n_max: int, radius_m: float):
    """Fully normalised C̄, S̄ (about the mesh's origin) of a constant-density polyhedron.

    Parameters
    ----------
    poly : Polyhedron
        The body.
    n_max : int
        The largest degree.
    radius_m : float
        Reference radius [m].

    Returns
    -------
    tuple of ndarray (n_max + 1, n_max + 1)
        (C̄, S̄), exact to rounding (tetrahedra origin-face, signed volumes).
    """
    from .harmonics_sources import BLOCK_NODES, coefficients_from_blocks

    nodes, w = tetrahedron_rule(n_max)
    v, f = poly.vertices, poly.facets
    per = max(1, BLOCK_NODES // len(w))  # facets whose rule nodes are built at once

    def blocks():
        for k in range(0, len(f), per):
            fk = f[k : k + per]
            a, b, c = v[fk[:, 0]], v[fk[:, 1]], v[fk[:, 2]]  # (F, 3)
            det = np.einsum("fi,fi->f", a, np.cross(b, c))  # 6 x signed volume
            pts = nodes[None, :, 0:1] * a[:, None] + nodes[None, :, 1:2] * b[:, None]
            pts = pts + nodes[None, :, 2:3] * c[:, None]  # (F, K, 3)
            yield pts.reshape(-1, 3), (det[:, None] * w[None, :]).ravel()

    return coefficients_from_blocks(blocks(), n_max, radius_m)


__all__ = [
    "BLOCK_POINTS",
    "MeshError",
    "Polyhedron",
    "check_closed",
    "polyhedron_coefficients",
    "read_mesh",
    "tetrahedron_rule",
]
