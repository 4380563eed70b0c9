"""Where spherical-harmonic coefficients come from: files, and bodies of known shape.

- :func:`read_harmonics_file`: the VESTA20H format (a header line ``R [m], GM [m^3/s^2],
  sigma GM, max degree, max order, normalisation flag, ref. lon, ref. lat``, then lines
  ``n, m, C̄, S̄, sigma C, sigma S``) or a plain CSV with the header ``n,m,C,S`` (fully
  normalised; the reference radius and GM given by the caller).
- :func:`mascon_coefficients`: a set of point masses, exactly.
- :func:`ellipsoid_coefficients`: a homogeneous triaxial ellipsoid, to any degree. The
  mass coefficients are volume means of the regular solid harmonics r^n P_nm(sin phi)
  e^(i m lambda), polynomials of degree n in x, y, z; the mean over the ellipsoid is the
  mean over the unit ball of the polynomial in (a u, b v, c w), which a product rule
  (Gauss-Jacobi in r, Gauss-Legendre in cos theta, the trapezoid in longitude) with
  enough nodes integrates exactly. So the coefficients are exact to rounding, odd
  degrees and odd orders (and every S̄) are 0, as they must be.

The same mean, over any body of constant density, gives its coefficients
(:func:`coefficients_from_points`: the points and weights of a rule exact for the
body).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.special import roots_jacobi, roots_legendre

from .harmonics import normalisation


@dataclass(frozen=True)
class HarmonicsField:
    """Fully normalised coefficients with their reference radius and GM.

    Parameters
    ----------
    radius_m : float
        Reference radius [m].
    mu_m3_s2 : float
        GM [m^3/s^2] (NaN if the source gives none).
    cbar, sbar : numpy.ndarray
        (L + 1, L + 1) C̄_nm, S̄_nm (row n, column m).
    sigma_cbar, sigma_sbar : numpy.ndarray
        Their formal sigmas (zeros if the source gives none).
    source : str
        Where they came from (a file, or a description).
    """

    radius_m: float
    mu_m3_s2: float
    cbar: np.ndarray
    sbar: np.ndarray
    sigma_cbar: np.ndarray
    sigma_sbar: np.ndarray
    source: str

    @property
    def degree(self) -> int:
        """The largest degree held."""
        return self.cbar.shape[0] - 1


class HarmonicsFileError(ValueError):
    """A coefficient file that cannot be read (its name and the line are in the message)."""


def read_harmonics_file(
    path: str | Path, radius_m: float | None = None, mu_m3_s2: float | None = None
) -> HarmonicsField:
    """Read a VESTA20H-format or ``n,m,C,S`` CSV coefficient file (fully normalised).

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    radius_m, mu_m3_s2 : float, optional
        Reference radius [m] and GM [m^3/s^2]: required for a CSV (it holds neither);
        for a VESTA20H file they must agree with its header if given.

    Returns
    -------
    HarmonicsField
        The coefficients to the file's degree; C̄00 = 1.

    Raises
    ------
    HarmonicsFileError
        A missing or unreadable file, a malformed line (named), a degree or order out of
        range, a coefficient repeated, a CSV without radius_m and mu_m3_s2, or a header
        that disagrees with them.
    """
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise HarmonicsFileError(f"{path}: cannot read the coefficient file ({exc})") from exc
    lines = [(k + 1, ln.strip()) for k, ln in enumerate(lines) if ln.strip()]
    if not lines:
        raise HarmonicsFileError(f"{path}: empty coefficient file")
    first = [x.strip() for x in lines[0][1].split(",")]
    if [x.lower() for x in first[:4]] == ["n", "m", "c", "s"]:
        if radius_m is None or mu_m3_s2 is None:
            raise HarmonicsFileError(
                f"{path}: a CSV of n,m,C,S holds no reference radius or GM: give both"
            )
        rows, width = lines[1:], 4
        r_ref, mu, n_top, m_top = float(radius_m), float(mu_m3_s2), None, None
    else:
        try:
            head = [float(x) for x in first]
        except ValueError:
            raise HarmonicsFileError(
                f"{path}:{lines[0][0]}: neither an 'n,m,C,S' header nor a VESTA20H header "
                "line (R, GM, sigma GM, degree, order, normalisation, lon, lat)"
            ) from None
        if len(head) < 5:
            raise HarmonicsFileError(
                f"{path}:{lines[0][0]}: the header needs R, GM, sigma GM, degree, order"
            )
        r_ref, mu, n_top, m_top = head[0], head[1], int(head[3]), int(head[4])
        if len(head) >= 6 and int(head[5]) != 1:
            raise HarmonicsFileError(
                f"{path}: normalisation flag {int(head[5])}: only fully normalised (1) is read"
            )
        for given, value, what in ((radius_m, r_ref, "radius"), (mu_m3_s2, mu, "GM")):
            if given is not None and not math.isclose(given, value, rel_tol=1e-12):
                raise HarmonicsFileError(
                    f"{path}: its {what} {value} differs from the {given} given"
                )
        rows, width = lines[1:], 6
    if not (r_ref > 0 and (mu > 0 or math.isnan(mu))):
        raise HarmonicsFileError(f"{path}: reference radius and GM must be > 0 (got {r_ref}, {mu})")
    parsed = []
    for line_no, text in rows:
        parts = [x.strip() for x in text.split(",")]
        try:
            n, m = int(parts[0]), int(parts[1])
            vals = [float(x) for x in parts[2:width]]
        except (ValueError, IndexError):
            raise HarmonicsFileError(
                f"{path}:{line_no}: not 'n, m, C, S...': {text[:60]!r}"
            ) from None
        if len(vals) < 2 or not all(math.isfinite(v) for v in vals):
            raise HarmonicsFileError(f"{path}:{line_no}: C and S must be finite numbers")
        if not 0 <= m <= n:
            raise HarmonicsFileError(f"{path}:{line_no}: degree {n}, order {m}: need 0 <= m <= n")
        parsed.append((line_no, n, m, vals + [0.0] * (4 - len(vals))))
    degree = max([n for _, n, _, _ in parsed], default=0)
    if n_top is not None:
        if degree > n_top or any(m > m_top for _, _, m, _ in parsed):
            raise HarmonicsFileError(
                f"{path}: a term beyond the header's degree {n_top} / order {m_top}"
            )
        degree = n_top
    arrays = np.zeros((4, degree + 1, degree + 1))
    seen = set()
    for line_no, n, m, vals in parsed:
        if (n, m) in seen:
            raise HarmonicsFileError(f"{path}:{line_no}: coefficient {n},{m} given twice")
        seen.add((n, m))
        arrays[:, n, m] = vals
    arrays[0, 0, 0], arrays[1, :, 0] = 1.0, 0.0
    return HarmonicsField(r_ref, mu, *arrays, source=str(path))


def regular_solid_harmonics(r_m: np.ndarray, n_max: int) -> np.ndarray:
    """r^n P_nm(sin phi) cos(m lambda) and ... sin(m lambda) at points r_m (N, 3) [m].

    The polynomials of the mass coefficients (no Condon-Shortley phase, as the V, W of
    :func:`relaysim.physics.harmonics.cunningham_vw`): U_00 = 1, U_mm + i Y_mm = (2m - 1)
    (x + i y) (U + i Y)_{m-1,m-1}, U_nm = ((2n - 1) z U_{n-1,m} - (n + m - 1) r^2
    U_{n-2,m}) / (n - m).

    Parameters
    ----------
    r_m : ndarray (N, 3)
        Points [m].
    n_max : int
        The largest degree.

    Returns
    -------
    ndarray (2, n_max + 1, n_max + 1, N)
        [0] U_nm (cosine), [1] Y_nm (sine) [m^n].
    """
    x, y, z = (np.ascontiguousarray(r_m[:, k]) for k in range(3))
    r2 = x * x + y * y + z * z
    uy = np.zeros((2, n_max + 1, n_max + 1, len(x)))
    u, w = uy
    u[0, 0] = 1.0
    for m in range(n_max + 1):
        if m > 0:
            f = 2 * m - 1
            u[m, m] = f * (x * u[m - 1, m - 1] - y * w[m - 1, m - 1])
            w[m, m] = f * (x * w[m - 1, m - 1] + y * u[m - 1, m - 1])
        if m + 1 <= n_max:
            u[m + 1, m] = (2 * m + 1) * z * u[m, m]
            w[m + 1, m] = (2 * m + 1) * z * w[m, m]
        for n in range(m + 2, n_max + 1):
            a, b = (2 * n - 1) / (n - m), (n + m - 1) / (n - m)
            u[n, m] = a * z * u[n - 1, m] - b * r2 * u[n - 2, m]
            w[n, m] = a * z * w[n - 1, m] - b * r2 * w[n - 2, m]
    return uy


def coefficients_from_points(
    points_m: np.ndarray, weights: np.ndarray, n_max: int, radius_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Fully normalised C̄, S̄ of a constant-density body from a volume rule.

    C_nm + i S_nm = (2 - d_m0) (n - m)! / (n + m)! <U_nm + i Y_nm> / R^n, the mean <.>
    over the body by the rule (points, weights); C̄ = C / N_nm.

    Parameters
    ----------
    points_m : ndarray (K, 3)
        Nodes inside the body [m], centred on its centre of mass.
    weights : ndarray (K,)
        Their weights (any scale: the mean divides by their sum).
    n_max : int
        The largest degree.
    radius_m : float
        Reference radius R [m].

    Returns
    -------
    tuple of ndarray (n_max + 1, n_max + 1)
        (C̄, S̄).
    """
    p, w = np.asarray(points_m, dtype=float), np.asarray(weights, dtype=float)
    blocks = (
        (p[k : k + BLOCK_NODES], w[k : k + BLOCK_NODES]) for k in range(0, len(w), BLOCK_NODES)
    )
    return coefficients_from_blocks(blocks, n_max, radius_m)


BLOCK_NODES = 4096
"""Rule nodes whose solid harmonics are evaluated at once (memory ~ 16 (n+1)^2 B each)."""


def coefficients_from_blocks(blocks, n_max: int, radius_m: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`coefficients_from_points` from a rule given block by block (bounded memory).

    Parameters
    ----------
    blocks : iterable of tuple
        (points (K, 3) [m], weights (K,)) of the rule, in any number of pieces.
    n_max : int
        The largest degree.
    radius_m : float
        Reference radius R [m].

    Returns
    -------
    tuple of ndarray (n_max + 1, n_max + 1)
        (C̄, S̄).
    """
    mean = np.zeros((2, n_max + 1, n_max + 1))
    total = 0.0
    for pts, w in blocks:
        for k in range(0, len(w), BLOCK_NODES):
            sl = slice(k, k + BLOCK_NODES)
            mean += regular_solid_harmonics(np.asarray(pts[sl], float), n_max) @ w[sl]
        total += float(np.sum(w))
    mean /= total
    n = np.arange(n_max + 1)[:, None]
    m = np.arange(n_max + 1)[None, :]
    lg = np.vectorize(math.lgamma)
    ratio = np.where(
        m <= n, (2.0 - (m == 0)) * np.exp(lg(np.abs(n - m) + 1.0) - lg(n + m + 1.0)), 0.0
    )
    scaled = mean * ratio / radius_m ** n.astype(float)
    norm = normalisation(n_max)
    with np.errstate(invalid="ignore", divide="ignore"):
        cbar, sbar = (np.where(norm > 0, x / np.where(norm > 0, norm, 1.0), 0.0) for x in scaled)
    sbar[:, 0] = 0.0
    return cbar, sbar


def mascon_coefficients(
    positions_m: np.ndarray, masses_kg: np.ndarray, n_max: int, radius_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Fully normalised C̄, S̄ of a set of point masses (mascons), exactly.

    The mass-weighted mean of the regular solid harmonics over the points (the same
    expression as :func:`coefficients_from_points`, with the masses as the weights).

    Parameters
    ----------
    positions_m : ndarray (K, 3)
        Mascon positions [m], body frame (about the origin of the expansion).
    masses_kg : ndarray (K,)
        Their masses [kg], > 0.
    n_max : int
        The largest degree.
    radius_m : float
        Reference radius R [m].

    Returns
    -------
    tuple of ndarray (n_max + 1, n_max + 1)
        (C̄, S̄); GM is G times the total mass.

    Raises
    ------
    ValueError
        If a mass is not > 0 or the shapes disagree.
    """
    m = np.asarray(masses_kg, dtype=float)
    p = np.asarray(positions_m, dtype=float)
    if p.shape != (len(m), 3) or not np.all(m > 0):
        raise ValueError(
            f"mascons need positions (K, 3) and masses (K,) > 0 (got {p.shape}, {m.shape})"
        )
    return coefficients_from_points(p, m, n_max, radius_m)


def unit_ball_rule(n_max: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (K, 3) and weights (K,) on the unit ball, exact for polynomials of degree <= n_max.

    Gauss-Jacobi (weight r^2) in r, Gauss-Legendre in cos theta, the trapezoid in
    longitude with n_max + 1 nodes.

    Parameters
    ----------
    n_max : int
        The polynomial degree to integrate exactly.

    Returns
    -------
    nodes : ndarray (K, 3)
        Points in the unit ball.
    weights : ndarray (K,)
        Weights summing to the ball's volume 4 pi / 3.
    """
    k = n_max // 2 + 1
    t, wt = roots_jacobi(k, 0.0, 2.0)  # on [-1, 1], weight (1 + t)^2
    r, wr = 0.5 * (t + 1.0), wt / 8.0  # integral_0^1 f(r) r^2 dr
    mu, wmu = roots_legendre(k)
    n_phi = n_max + 1
    phi = 2.0 * np.pi * np.arange(n_phi) / n_phi
    R, MU, PHI = np.meshgrid(r, mu, phi, indexing="ij")
    W = wr[:, None, None] * wmu[None, :, None] * np.full(n_phi, 2.0 * np.pi / n_phi)[None, None, :]
    s = np.sqrt(1.0 - MU * MU)
    nodes = np.stack([R * s * np.cos(PHI), R * s * np.sin(PHI), R * MU], axis=-1).reshape(-1, 3)
    return nodes, W.ravel()


def ellipsoid_coefficients(
    semi_axes_m, n_max: int, radius_m: float | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Fully normalised C̄, S̄ of a homogeneous ellipsoid x²/a² + y²/b² + z²/c² <= 1.

    Exact to rounding at every degree (the mean of a polynomial of degree n over the
    ellipsoid, by :func:`unit_ball_rule` mapped onto it).

    Parameters
    ----------
    semi_axes_m : sequence of float
        (a, b, c) [m] along x, y, z.
    n_max : int
        The largest degree.
    radius_m : float, optional
        Reference radius [m] (default: a, the longest semi-axis along x).

    Returns
    -------
    tuple of ndarray (n_max + 1, n_max + 1)
        (C̄, S̄).
    """
    axes = np.asarray(semi_axes_m, dtype=float)
    nodes, w = unit_ball_rule(n_max)
    return coefficients_from_points(nodes * axes, w, n_max, float(radius_m or axes[0]))


__all__ = [
    "HarmonicsField",
    "HarmonicsFileError",
    "coefficients_from_blocks",
    "coefficients_from_points",
    "ellipsoid_coefficients",
    "mascon_coefficients",
    "read_harmonics_file",
    "regular_solid_harmonics",
    "unit_ball_rule",
]
