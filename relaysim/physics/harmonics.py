"""Spherical-harmonic gravity: fully normalised coefficients, a non-singular Cartesian
recursion, many points at once, with the gradient and the coefficient partials.

The field (seed 002 eq. 5) is

    U = (mu / R) sum_{n, m} (C_nm V_nm + S_nm W_nm),

with the unnormalised coefficients C_nm = N_nm C̄_nm (N_nm = sqrt((2 - d_m0) (2n + 1)
(n - m)! / (n + m)!)) and Cunningham's functions V_nm + i W_nm = (R / r)^(n + 1)
P_nm(sin phi) e^(i m lambda) from the recursion of Montenbruck and Gill (Satellite
Orbits, 2000, eqs. 3.29-3.31) in x, y, z / r^2: no latitude, so no 1/cos phi and nothing
singular at the poles (seed 002 flies polar orbits; its eq. 2 is singular there).

Derivatives: the x, y and z derivatives of a sum ``sum C V + S W`` of degree n are sums of
the same kind of degree n + 1 (M&G eq. 3.33 read as a map on the coefficient arrays,
:func:`derivative_coefficients`). So the acceleration, the gradient (applied twice) and
the single-term partials d a / d C̄_nm, d a / d S̄_nm (and their gradients) are each a
fixed set of coefficients over V, W to degree n_max + 2, prepared once (a term's on first
use); evaluating them at N points is one recursion and one matrix product. d a / d mu =
a / mu. C̄00 is 1 (mu is the state), and the expansion is valid outside the Brillouin
sphere (:func:`brillouin_radius_m`).
"""

from __future__ import annotations

import math

import numpy as np

from . import harmonics_kernel
from .gravity import GravityModel

BLOCK_POINTS = 2048
"""Points evaluated at once (the V, W table of a block stays in cache)."""


def normalisation(n_max: int) -> np.ndarray:
    """N_nm = sqrt((2 - d_m0) (2n + 1) (n - m)! / (n + m)!), (n_max + 1, n_max + 1), 0 for m > n.

    C_nm = N_nm C̄_nm converts fully normalised coefficients to the unnormalised ones of
    the recursion (computed by log-gamma: no overflow at any degree).

    Parameters
    ----------
    n_max : int
        The largest degree.

    Returns
    -------
    ndarray (n_max + 1, n_max + 1)
        N_nm.
    """
    out = np.zeros((n_max + 1, n_max + 1))
    for n in range(n_max + 1):
        for m in range(n + 1):
            lg = math.lgamma(n - m + 1) - math.lgamma(n + m + 1)
            out[n, m] = math.sqrt((2.0 - (m == 0)) * (2 * n + 1)) * math.exp(0.5 * lg)
    return out


def derivative_coefficients(c: np.ndarray, s: np.ndarray, axis: int):
    """The coefficients of d/dx_axis of F = sum (c_nm V_nm + s_nm W_nm), times R.

    R dF/dx is a sum of the same form one degree higher (Montenbruck & Gill eq. 3.33):
    for m = 0, R dV_n0/dx = -V_{n+1,1}, R dV_n0/dy = -W_{n+1,1}; for m > 0, with
    k = (n - m + 2)(n - m + 1), R dV_nm/dx = (-V_{n+1,m+1} + k V_{n+1,m-1}) / 2,
    R dW_nm/dx = (-W_{n+1,m+1} + k W_{n+1,m-1}) / 2, R dV_nm/dy = (-W_{n+1,m+1} - k
    W_{n+1,m-1}) / 2, R dW_nm/dy = (V_{n+1,m+1} + k V_{n+1,m-1}) / 2; and for every m,
    R dV_nm/dz = -(n - m + 1) V_{n+1,m}, R dW_nm/dz = -(n - m + 1) W_{n+1,m}.

    Parameters
    ----------
    c, s : ndarray (L + 1, L + 1)
        Coefficients of V_nm and W_nm (row n, column m; m <= n).
    axis : int
        0, 1 or 2 (x, y, z).

    Returns
    -------
    tuple of ndarray (L + 2, L + 2)
        (c', s') with R dF/dx_axis = sum (c'_nm V_nm + s'_nm W_nm).
    """
    size = c.shape[0]
    cp, sp = np.zeros((size + 1, size + 1)), np.zeros((size + 1, size + 1))
    for n in range(size):
        m = np.arange(n + 1)
        cn, sn = c[n, : n + 1], s[n, : n + 1]
        if axis == 2:
            cp[n + 1, m] -= (n - m + 1) * cn
            sp[n + 1, m] -= (n - m + 1) * sn
            continue
        k = ((n - m + 2) * (n - m + 1))[1:]
        c0, cm, sm = cn[0], cn[1:], sn[1:]
        up, down = m[1:] + 1, m[1:] - 1
        if axis == 0:
            cp[n + 1, 1] -= c0
            np.add.at(cp[n + 1], up, -0.5 * cm)
            np.add.at(cp[n + 1], down, 0.5 * k * cm)
            np.add.at(sp[n + 1], up, -0.5 * sm)
            np.add.at(sp[n + 1], down, 0.5 * k * sm)
        else:
            sp[n + 1, 1] -= c0
            np.add.at(sp[n + 1], up, -0.5 * cm)
            np.add.at(sp[n + 1], down, -0.5 * k * cm)
            np.add.at(cp[n + 1], up, 0.5 * sm)
            np.add.at(cp[n + 1], down, 0.5 * k * sm)
    sp[:, 0] = 0.0  # W_n0 = 0: a coefficient there multiplies nothing
    return cp, sp


def cunningham_vw(r_m: np.ndarray, radius_m: float, n_max: int) -> np.ndarray:
    """V_nm and W_nm at points r_m (N, 3) [m], (2, n_max + 1, n_max + 1, N).

    V_00 = R / r, W_00 = 0; V_mm + i W_mm = (2m - 1) (x + i y) R / r^2 (V + i W)_{m-1,m-1};
    V_nm = ((2n - 1) z R / r^2 V_{n-1,m} - (n + m - 1) R^2 / r^2 V_{n-2,m}) / (n - m), the
    same for W (Montenbruck & Gill eqs. 3.29-3.31). Entries with m > n are 0.

    Parameters
    ----------
    r_m : ndarray (N, 3)
        Positions [m], body frame (not at the origin).
    radius_m : float
        Reference radius R [m].
    n_max : int
        The largest degree.

    Returns
    -------
    ndarray (2, n_max + 1, n_max + 1, N)
        [0] V_nm, [1] W_nm (dimensionless).
    """
    x, y, z = (np.ascontiguousarray(r_m[:, k]) for k in range(3))
    r2 = x * x + y * y + z * z
    rho = radius_m / r2
    xr, yr, zr, rr = x * rho, y * rho, z * rho, radius_m * rho
    vw = np.zeros((2, n_max + 1, n_max + 1, len(x)))
    v, w = vw
    v[0, 0] = radius_m / np.sqrt(r2)
    for m in range(n_max + 1):
        if m > 0:
            f = 2 * m - 1
            v[m, m] = f * (xr * v[m - 1, m - 1] - yr * w[m - 1, m - 1])
            w[m, m] = f * (xr * w[m - 1, m - 1] + yr * v[m - 1, m - 1])
        if m + 1 <= n_max:
            f = 2 * m + 1
            v[m + 1, m] = f * zr * v[m, m]
            w[m + 1, m] = f * zr * w[m, m]
        for n in range(m + 2, n_max + 1):
            a, b = (2 * n - 1) / (n - m), (n + m - 1) / (n - m)
            v[n, m] = a * zr * v[n - 1, m] - b * rr * v[n - 2, m]
            w[n, m] = a * zr * w[n - 1, m] - b * rr * w[n - 2, m]
    return vw


class SphericalHarmonics(GravityModel):
    """A gravity field given by fully normalised spherical-harmonic coefficients.

    Parameters
    ----------
    mu_m3_s2 : float
        GM [m^3/s^2], > 0.
    radius_m : float
        Reference radius R [m], > 0.
    cbar, sbar : array_like (L + 1, L + 1)
        Fully normalised C̄_nm, S̄_nm (row n, column m; C̄00 = 1 is implied, entries with
        m > n are ignored).
    degree : int, optional
        Use degrees 0 ... degree (default: all of the arrays).
    body : Ellipsoid, optional
        The body it belongs to (kept as ``body``).

    Raises
    ------
    ValueError
        If mu or R is not > 0, the arrays are not square and equal in shape, or degree is
        above theirs.
    """

    name = "harmonics"

    def __init__(self, mu_m3_s2, radius_m, cbar, sbar, degree=None, body=None):
        cbar, sbar = np.array(cbar, dtype=float), np.array(sbar, dtype=float)
        if not (mu_m3_s2 > 0 and radius_m > 0):
            raise ValueError(
                f"mu and the reference radius must be > 0 (got {mu_m3_s2}, {radius_m})"
            )
        if cbar.ndim != 2 or cbar.shape[0] != cbar.shape[1] or cbar.shape != sbar.shape:
            raise ValueError(f"C̄ and S̄ must be square and alike (got {cbar.shape}, {sbar.shape})")
        top = cbar.shape[0] - 1
        degree = top if degree is None else int(degree)
        if not 0 <= degree <= top:
            raise ValueError(f"degree {degree} is above the coefficients' {top}")
        self.body = body
        self.mu_m3_s2 = float(mu_m3_s2)
        self.radius_m = float(radius_m)
        self.degree = degree
        tri = np.tril(np.ones((degree + 1, degree + 1), bool))
        self.cbar = np.where(tri, cbar[: degree + 1, : degree + 1], 0.0)
        self.sbar = np.where(tri, sbar[: degree + 1, : degree + 1], 0.0)
        self.cbar[0, 0] = 1.0
        self.sbar[:, 0] = 0.0
        self._norm = norm = normalisation(degree)
        self._c, self._s = self.cbar * norm, self.sbar * norm  # unnormalised
        self._rows_cache: dict[tuple, np.ndarray] = {}

    # --- the fixed coefficient rows over the V, W table of degree + 2 -------------------

    def _rows(self, kind: str) -> np.ndarray:
        """Rows (K, 2 (L + 3)^2) of the functionals ``kind`` ("U", "a", "g") over V, W."""
        if kind not in self._rows_cache:
            self._rows_cache[kind] = self._functionals(self._c, self._s, kind)
        return self._rows_cache[kind]

    def _functionals(self, c, s, kind):
        size = self.degree + 3
        funcs = [(c, s)]
        if kind in ("a", "g"):
            funcs = [derivative_coefficients(c, s, i) for i in range(3)]
        if kind == "g":  # xx, xy, xz, yy, yz, zz
            funcs = [derivative_coefficients(*funcs[i], j) for i in range(3) for j in range(i, 3)]
        rows = np.zeros((len(funcs), 2, size, size))
        for k, (cf, sf) in enumerate(funcs):
            rows[k, 0, : cf.shape[0], : cf.shape[1]] = cf
            rows[k, 1, : sf.shape[0], : sf.shape[1]] = sf
        return rows.reshape(len(funcs), -1)

    def _evaluate(self, r: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """rows @ [V; W] at the points r (N, 3), block by block: (K, N)."""
        out = np.empty((rows.shape[0], len(r)))
        for k in range(0, len(r), BLOCK_POINTS):
            vw = cunningham_vw(r[k : k + BLOCK_POINTS], self.radius_m, self.degree + 2)
            out[:, k : k + BLOCK_POINTS] = rows @ vw.reshape(-1, vw.shape[-1])
        return out

    def _potential_impl(self, r):
        return self.mu_m3_s2 / self.radius_m * self._evaluate(r, self._rows("U"))[0]

    def _acceleration_impl(self, r):
        scale = self.mu_m3_s2 / self.radius_m**2
        return scale * self._evaluate(r, self._rows("a")).T

    def _gradient_impl(self, r):
        return _symmetric(self.mu_m3_s2 / self.radius_m**3 * self._evaluate(r, self._rows("g")))

    def acceleration_xyz(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """dU/dr at one position given as floats [m] -> (ax, ay, az) [m/s^2].

        The integrator's right-hand side: the compiled one-point kernel
        (:mod:`relaysim.physics.harmonics_kernel`) when numba is installed, else the
        numpy path with one point; equal to :meth:`acceleration` to rounding.

        Parameters
        ----------
        x, y, z : float
            Position [m], body frame.

        Returns
        -------
        tuple of float
            (ax, ay, az) [m/s^2].
        """
        kernel = harmonics_kernel.compiled()
        if kernel is None:
            return super().acceleration_xyz(x, y, z)
        return kernel(float(x), float(y), float(z), self.radius_m, self.mu_m3_s2, self._c, self._s)

    def acceleration_per_point(
        self, r_m: np.ndarray, cbar: np.ndarray, sbar: np.ndarray
    ) -> np.ndarray | None:
        """Acceleration (K, 3) [m/s^2] at K points, each with its own coefficients.

        The field's mu and radius, the points' own fully normalised C̄, S̄ (a filter's
        sigma points with their estimated coefficients), through the compiled kernel.

        Parameters
        ----------
        r_m : ndarray (K, 3)
            Positions [m], body frame.
        cbar, sbar : ndarray (K, L + 1, L + 1)
            Each point's coefficients (L = the field's degree).

        Returns
        -------
        ndarray (K, 3) or None
            The accelerations; None without numba (the caller takes the linear path).
        """
        kernel = harmonics_kernel.compiled_points()
        if kernel is None:
            return None
        norm = self._norm[None]
        r = np.ascontiguousarray(r_m, dtype=float)
        out = np.empty((len(r), 3))
        kernel(r, self.radius_m, self.mu_m3_s2, np.ascontiguousarray(cbar * norm),
               np.ascontiguousarray(sbar * norm), out)  # fmt: skip
        return out

    def acceleration_and_gradient(self, r_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Acceleration (N, 3) [m/s^2] and gradient (N, 3, 3) [1/s^2] from one recursion.

        Parameters
        ----------
        r_m : ndarray (N, 3)
            Positions [m], body frame.

        Returns
        -------
        acceleration : ndarray (N, 3)
            dU/dr [m/s^2].
        gradient : ndarray (N, 3, 3)
            d a_i / d r_j [1/s^2].
        """
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        both = np.vstack([self._rows("a"), self._rows("g")])
        got = self._evaluate(r, both)
        a = self.mu_m3_s2 / self.radius_m**2 * got[:3].T
        return a, _symmetric(self.mu_m3_s2 / self.radius_m**3 * got[3:])

    def _term_rows(self, terms: list, kind: str) -> np.ndarray:
        """Stacked single-term rows ``kind`` ("a": 3, "g": 6 per term), cached per term."""
        blocks = []
        for kind_nm in terms:
            rows = self._rows_cache.get((kind, *kind_nm))
            if rows is None:
                c_or_s, n, m = kind_nm
                ok = c_or_s in ("C", "S") and 0 <= m <= n <= self.degree
                if not ok or (c_or_s, m) == ("S", 0):
                    raise ValueError(
                        f"no coefficient {c_or_s}{n},{m} in a degree-{self.degree} field"
                    )
                c, s = np.zeros_like(self._c), np.zeros_like(self._s)
                (c if c_or_s == "C" else s)[n, m] = normalisation(self.degree)[n, m]
                rows = self._rows_cache[(kind, *kind_nm)] = self._functionals(c, s, kind)
            blocks.append(rows)
        return np.vstack(blocks)

    def _terms(self, r_m: np.ndarray, terms, kind: str) -> tuple[list, np.ndarray]:
        """The terms as tuples and their single-term functionals at r_m, times mu / R^k."""
        terms = [tuple(t) for t in terms]
        if not terms:
            return terms, np.zeros((0, 0))
        r = np.atleast_2d(np.asarray(r_m, dtype=float))
        power = 2 if kind == "a" else 3
        got = self._evaluate(r, self._term_rows(terms, kind))
        return terms, self.mu_m3_s2 / self.radius_m**power * got

    def coefficient_partials(self, r_m: np.ndarray, terms) -> dict[tuple, np.ndarray]:
        """d a / d C̄_nm and d a / d S̄_nm (N, 3) [m/s^2] for the chosen terms.

        Each is the acceleration of the single term N_nm V_nm (or N_nm W_nm) times mu / R^2:
        the field is linear in its coefficients.

        Parameters
        ----------
        r_m : ndarray (N, 3)
            Positions [m], body frame.
        terms : iterable of tuple
            ("C", n, m) or ("S", n, m), with 0 <= m <= n <= degree (S: m >= 1).

        Returns
        -------
        dict of tuple to ndarray (N, 3)
            Term -> d a / d coefficient [m/s^2 per unit of the normalised coefficient].

        Raises
        ------
        ValueError
            For a term outside the field's degree, or S with m = 0.
        """
        terms, got = self._terms(r_m, terms, "a")
        return {t: got[3 * k : 3 * k + 3].T for k, t in enumerate(terms)}

    def coefficient_gradients(self, r_m: np.ndarray, terms) -> dict[tuple, np.ndarray]:
        """d/dr of :meth:`coefficient_partials`, (N, 3, 3) [1/s^2] per term.

        Parameters
        ----------
        r_m : ndarray (N, 3)
            Positions [m], body frame.
        terms : iterable of tuple
            ("C", n, m) or ("S", n, m), as for :meth:`coefficient_partials`.

        Returns
        -------
        dict of tuple to ndarray (N, 3, 3)
            Term -> d^2 a_i / (d r_j d coefficient), symmetric in i, j.

        Raises
        ------
        ValueError
            For a term outside the field's degree, or S with m = 0.
        """
        terms, got = self._terms(r_m, terms, "g")
        return {t: _symmetric(got[6 * k : 6 * k + 6]) for k, t in enumerate(terms)}


def _symmetric(g6: np.ndarray) -> np.ndarray:
    """(6, N) rows xx, xy, xz, yy, yz, zz -> the symmetric (N, 3, 3)."""
    xx, xy, xz, yy, yz, zz = g6
    return np.stack([xx, xy, xz, xy, yy, yz, xz, yz, zz], axis=1).reshape(-1, 3, 3)


def brillouin_radius_m(vertices_m: np.ndarray) -> float:
    """Radius [m] of the Brillouin sphere: the farthest surface point from the centre.

    Parameters
    ----------
    vertices_m : ndarray (V, 3)
        Surface points [m], body frame, centred on the centre of mass.

    Returns
    -------
    float
        max |vertex| [m].
    """
    return float(np.max(np.linalg.norm(np.asarray(vertices_m, dtype=float), axis=1)))


__all__ = [
    "BLOCK_POINTS",
    "SphericalHarmonics",
    "brillouin_radius_m",
    "cunningham_vw",
    "derivative_coefficients",
    "normalisation",
]
