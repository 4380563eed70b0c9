"""Gravity models of a homogeneous triaxial ellipsoid, in the body frame.

Every model gives the potential U (positive, U = mu/r far away), its gradient, the
acceleration dU/dr, and the gravity gradient d^2U/dr^2 (the acceleration's Jacobian, for
the variational equations), vectorised over positions ``r_m`` of shape (N, 3) or (3,) [m].
Models are chosen by the scenario's ``gravity`` string through :data:`GRAVITY_MODELS`.

Subclasses implement ``_potential_impl`` and ``_acceleration_impl`` on (N, 3) arrays;
the base class handles shapes. ``acceleration_xyz`` is a scalar fast path (plain floats)
used by the propagator's right-hand side, where numpy's per-call overhead dominates.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import elliprd, elliprf

from .body import Ellipsoid
from .registry import lookup


class GravityModel:
    """Base class: shape handling; subclasses implement the potential and its gradient.

    Parameters
    ----------
    body : Ellipsoid
        The body whose field this is; its mu [m^3/s^2] is kept as ``mu_m3_s2``.
    """

    name = "base"

    def __init__(self, body: Ellipsoid):
        self.body = body
        self.mu_m3_s2 = body.mu_m3_s2

    def potential(self, r_m: np.ndarray) -> np.ndarray:
        """U at positions r_m (N, 3) -> (N,), or (3,) -> scalar [m^2/s^2].

        Parameters
        ----------
        r_m : array_like (N, 3) or (3,)
            Positions [m], body frame.

        Returns
        -------
        ndarray (N,) or float
            Potential U (positive, mu/r far away) [m^2/s^2].
        """
        r = np.asarray(r_m, dtype=float)
        out = self._potential_impl(np.atleast_2d(r))
        return out[0] if r.ndim == 1 else out

    def acceleration(self, r_m: np.ndarray) -> np.ndarray:
        """dU/dr at positions r_m (N, 3) -> (N, 3), or (3,) -> (3,) [m/s^2].

        Parameters
        ----------
        r_m : array_like (N, 3) or (3,)
            Positions [m], body frame.

        Returns
        -------
        ndarray (N, 3) or (3,)
            Gravitational acceleration dU/dr [m/s^2], body frame.
        """
        r = np.asarray(r_m, dtype=float)
        out = self._acceleration_impl(np.atleast_2d(r))
        return out[0] if r.ndim == 1 else out

    def gradient(self, r_m: np.ndarray) -> np.ndarray:
        """Gravity gradient d^2U/dr dr (the acceleration's Jacobian) [1/s^2].

        At r_m (N, 3) -> (N, 3, 3), or (3,) -> (3, 3); symmetric, with trace 0 outside
        the body.

        Parameters
        ----------
        r_m : array_like (N, 3) or (3,)
            Positions [m], body frame.

        Returns
        -------
        ndarray (N, 3, 3) or (3, 3)
            d a_i / d r_j [1/s^2].
        """
        r = np.asarray(r_m, dtype=float)
        out = self._gradient_impl(np.atleast_2d(r))
        return out[0] if r.ndim == 1 else out

    def acceleration_xyz(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """dU/dr at one position given as floats [m] -> (ax, ay, az) [m/s^2].

        Parameters
        ----------
        x, y, z : float
            Position [m], body frame.

        Returns
        -------
        tuple of float
            Acceleration (ax, ay, az) [m/s^2].
        """
        a = self._acceleration_impl(np.array([[x, y, z]]))[0]
        return float(a[0]), float(a[1]), float(a[2])

    def gradient_xyz(self, x: float, y: float, z: float) -> tuple:
        """d^2U/dr dr at one position given as floats [m]: 9 floats, row-major [1/s^2].

        The variational equations' path for one state; models with a plain-float form
        override it, the others take their numpy path with one point.

        Parameters
        ----------
        x, y, z : float
            Position [m], body frame.

        Returns
        -------
        tuple of float
            (g_xx, g_xy, g_xz, g_yx, ..., g_zz) [1/s^2].
        """
        return tuple(self._gradient_impl(np.array([[x, y, z]]))[0].ravel().tolist())

    def _potential_impl(self, r: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def _acceleration_impl(self, r: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def _gradient_impl(self, r: np.ndarray) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError


def _point_mass_gradient(mu: float, r: np.ndarray) -> np.ndarray:
    """mu (3 r r^T / |r|^5 - I / |r|^3) for r (N, 3) -> (N, 3, 3)."""
    rn = np.linalg.norm(r, axis=1)
    outer = r[:, :, None] * r[:, None, :]
    return mu * (3.0 * outer / rn[:, None, None] ** 5 - np.eye(3) / rn[:, None, None] ** 3)


class PointMass(GravityModel):
    """U = mu / r.

    Parameters
    ----------
    body : Ellipsoid
        The body; only its mu [m^3/s^2] is used.
    """

    name = "point"

    def _potential_impl(self, r):
        return self.mu_m3_s2 / np.linalg.norm(r, axis=1)

    def _acceleration_impl(self, r):
        rn = np.linalg.norm(r, axis=1)
        return -self.mu_m3_s2 * r / rn[:, None] ** 3

    def acceleration_xyz(self, x, y, z):
        """-mu r / |r|^3 at one position given as floats [m] -> (ax, ay, az) [m/s^2].

        Parameters
        ----------
        x, y, z : float
            Position [m], body frame (not the origin).

        Returns
        -------
        tuple of float
            Acceleration (ax, ay, az) [m/s^2].
        """
        r2 = x * x + y * y + z * z
        k = -self.mu_m3_s2 / (r2 * math.sqrt(r2))
        return k * x, k * y, k * z

    def _gradient_impl(self, r):
        return _point_mass_gradient(self.mu_m3_s2, r)


class C20C22(GravityModel):
    """Second degree and order field of a homogeneous ellipsoid (design's corrected seed 003 eq. 6).

    U = mu/r + mu C20R^2 (3z^2 - r^2)/(2 r^5) + 3 mu C22R^2 (x^2 - y^2)/r^5.

    Parameters
    ----------
    body : Ellipsoid
        The body; its mu [m^3/s^2], C20 R0^2 and C22 R0^2 [m^2] are used.
    """

    name = "c20c22"

    def __init__(self, body: Ellipsoid):
        super().__init__(body)
        self.c20r2_m2 = body.c20r2_m2
        self.c22r2_m2 = body.c22r2_m2

    def _potential_impl(self, r):
        x, y, z = r.T
        r2 = x * x + y * y + z * z
        rn = np.sqrt(r2)
        r5 = r2 * r2 * rn
        mu = self.mu_m3_s2
        return (
            mu / rn
            + mu * self.c20r2_m2 * (3.0 * z * z - r2) / (2.0 * r5)
            + 3.0 * mu * self.c22r2_m2 * (x * x - y * y) / r5
        )

    def _acceleration_impl(self, r):
        x, y, z = r.T
        return np.stack(self._grad(x, y, z), axis=1)

    def acceleration_xyz(self, x, y, z):
        """dU/dr of the degree-2 field at one position given as floats [m] -> (ax, ay, az).

        Parameters
        ----------
        x, y, z : float
            Position [m], body frame (not the origin).

        Returns
        -------
        tuple of float
            Acceleration (ax, ay, az) [m/s^2].
        """
        return self._grad(x, y, z, math.sqrt)

    def gradient_xyz(self, x, y, z):
        """The gradient at one position as plain floats (the same terms as the numpy path).

        Parameters
        ----------
        x, y, z : float
            Position [m], body frame (not the origin).

        Returns
        -------
        tuple of float
            9 floats, row-major [1/s^2].
        """
        mu = self.mu_m3_s2
        k20 = 0.5 * mu * self.c20r2_m2
        k22 = 3.0 * mu * self.c22r2_m2
        q = (-k20 + k22, -k20 - k22, 2.0 * k20)
        r = (x, y, z)
        r2 = x * x + y * y + z * z
        ir2 = 1.0 / r2
        ir3 = ir2 / math.sqrt(r2)
        ir5 = ir3 * ir2
        ir7 = ir5 * ir2
        ir9 = ir7 * ir2
        p = q[0] * x * x + q[1] * y * y + q[2] * z * z
        out = []
        for i in range(3):
            for j in range(3):
                rij = r[i] * r[j]
                g = 3.0 * mu * rij * ir5 - 10.0 * (q[i] + q[j]) * rij * ir7 + 35.0 * p * rij * ir9
                if i == j:
                    g += -mu * ir3 + 2.0 * q[i] * ir5 - 5.0 * p * ir7
                out.append(g)
        return tuple(out)

    def _gradient_impl(self, r):
        # the degree-2 term is P(r) / |r|^5 with the quadratic form P = r^T Q r
        k20 = 0.5 * self.mu_m3_s2 * self.c20r2_m2
        k22 = 3.0 * self.mu_m3_s2 * self.c22r2_m2
        q = np.array([-k20 + k22, -k20 - k22, 2.0 * k20])
        qr = r * q
        p = np.sum(r * qr, axis=1)[:, None, None]
        rn = np.linalg.norm(r, axis=1)[:, None, None]
        rr = r[:, :, None] * r[:, None, :]
        cross = qr[:, :, None] * r[:, None, :]
        second = (
            2.0 * np.eye(3) * q / rn**5
            - 10.0 * (cross + np.swapaxes(cross, 1, 2)) / rn**7
            - 5.0 * p * np.eye(3) / rn**7
            + 35.0 * p * rr / rn**9
        )
        return _point_mass_gradient(self.mu_m3_s2, r) + second

    def _grad(self, x, y, z, sqrt=np.sqrt):
        mu = self.mu_m3_s2
        r2 = x * x + y * y + z * z
        rn = sqrt(r2)
        ir2 = 1.0 / r2
        ir3 = ir2 / rn
        ir5 = ir3 * ir2
        ir7 = ir5 * ir2
        k20 = 0.5 * mu * self.c20r2_m2
        k22 = 3.0 * mu * self.c22r2_m2
        p20 = 3.0 * z * z - r2
        p22 = x * x - y * y
        common = -mu * ir3 - 5.0 * (k20 * p20 + k22 * p22) * ir7
        ax = x * common + x * (-2.0 * k20 + 2.0 * k22) * ir5
        ay = y * common + y * (-2.0 * k20 - 2.0 * k22) * ir5
        az = z * common + z * (4.0 * k20) * ir5
        return ax, ay, az


class ExactEllipsoid(GravityModel):
    """Exact potential of a homogeneous ellipsoid via Carlson's symmetric integrals.

    U = (3 mu / 2) [R_F(A, B, C) - (1/3) sum_i x_i^2 R_D(.., .., A_i)],  A_i = a_i^2 + lambda,
    dU/dx_i = -mu x_i R_D(A_j, A_k, A_i), with lambda the largest root of
    sum x_i^2 / (a_i^2 + lambda) = 1 outside the body and lambda = 0 inside.

    Parameters
    ----------
    body : Ellipsoid
        The body; its mu [m^3/s^2] and squared semi-axes [m^2] are used.
    """

    name = "ellipsoid"

    def __init__(self, body: Ellipsoid):
        super().__init__(body)
        self.axes2_m2 = body.semi_axes_m**2

    def confocal_lambda(self, r: np.ndarray) -> np.ndarray:
        """lambda >= 0 for positions r (N, 3) [m] -> (N,) [m^2].

        The largest root of sum r_i^2 / (a_i^2 + lambda) = 1 for points outside the body
        (Newton from below, at most 60 steps), 0 for points inside or on the surface.

        Parameters
        ----------
        r : ndarray (N, 3)
            Positions [m], body frame (must be 2-D).

        Returns
        -------
        ndarray (N,)
            Confocal ellipsoidal coordinate lambda [m^2].
        """
        ax2 = self.axes2_m2
        outside = np.sum(r * r / ax2, axis=1) > 1.0
        out = np.zeros(len(r))
        r2 = r[outside] ** 2  # inside points keep lambda = 0 (and never enter Newton)
        # f(lam) = sum r_i^2/(a_i^2+lam) - 1 is convex and decreasing: Newton from a point
        # left of the root (where f >= 0) converges monotonically from below.
        lam = np.maximum(np.sum(r2, axis=1) - ax2[0], 0.0)
        for _ in range(60):
            d = ax2[None, :] + lam[:, None]
            f = np.sum(r2 / d, axis=1) - 1.0
            fp = -np.sum(r2 / d**2, axis=1)
            step = -f / fp
            lam = lam + step
            if np.all(np.abs(step) <= 1e-15 * (lam + ax2[2])):
                break
        out[outside] = lam
        return out

    def _carlson(self, r):
        lam = self.confocal_lambda(r)
        A = self.axes2_m2[None, :] + lam[:, None]
        rf = elliprf(A[:, 0], A[:, 1], A[:, 2])
        rd = np.stack(
            [
                elliprd(A[:, 1], A[:, 2], A[:, 0]),
                elliprd(A[:, 0], A[:, 2], A[:, 1]),
                elliprd(A[:, 0], A[:, 1], A[:, 2]),
            ],
            axis=1,
        )
        return rf, rd

    def _potential_impl(self, r):
        rf, rd = self._carlson(r)
        return 1.5 * self.mu_m3_s2 * (rf - np.sum(r * r * rd, axis=1) / 3.0)

    def _acceleration_impl(self, r):
        _, rd = self._carlson(r)
        return -self.mu_m3_s2 * r * rd

    def _gradient_impl(self, r):
        # a_i = -mu x_i R_D,i(lambda); outside, lambda(r) moves with r:
        # d lambda / d x_j = (2 x_j / A_j) / S, S = sum_k x_k^2 / A_k^2, and
        # d R_D,i / d lambda = -(3/2) / (A_i sqrt(A_1 A_2 A_3))
        lam = self.confocal_lambda(r)
        _, rd = self._carlson(r)
        g = -self.mu_m3_s2 * rd[:, :, None] * np.eye(3)
        A = self.axes2_m2[None, :] + lam[:, None]
        u = r / A
        s = np.sum(u * u, axis=1)
        out = lam > 0.0
        den = np.sqrt(np.prod(A, axis=1)) * np.where(out, s, 1.0)
        k = np.where(out, 3.0 * self.mu_m3_s2 / den, 0.0)
        return g + k[:, None, None] * u[:, :, None] * u[:, None, :]


GRAVITY_MODELS: dict[str, type[GravityModel]] = {
    PointMass.name: PointMass,
    C20C22.name: C20C22,
    ExactEllipsoid.name: ExactEllipsoid,
}
"""Gravity models keyed by the scenario's ``body.gravity`` string."""


def gravity_model(name: str, body: Ellipsoid) -> GravityModel:
    """The model called ``name`` for ``body``; an unknown name lists the valid ones.

    Parameters
    ----------
    name : str
        A key of :data:`GRAVITY_MODELS` ("point", "c20c22", "ellipsoid").
    body : Ellipsoid
        The body whose field is built.

    Returns
    -------
    GravityModel
        A new model instance for ``body``.

    Raises
    ------
    UnknownNameError
        If ``name`` is not a gravity model; the message lists the valid names.
    """
    return lookup(GRAVITY_MODELS, name, "gravity model")(body)


__all__ = [
    "GravityModel",
    "PointMass",
    "C20C22",
    "ExactEllipsoid",
    "GRAVITY_MODELS",
    "gravity_model",
]
