"""The dynamics at other parameter values, exactly and for many states at once.

A filter estimates the state with parameters of the dynamics (design.md, "Sequential
estimation"): mu, chosen C̄nm/S̄nm (:mod:`relaysim.physics.parameters`), "sun_scale" and
"srp_scale". Each sigma point of a UKF has its own values, so the right-hand side is
evaluated at K states each with its own parameter vector, without rebuilding the fields.

This is exact, not a first-order expansion, because every parameter enters linearly
given the others:

- a gravity field is mu times a function of r alone: a = mu F(r); for spherical
  harmonics F is moreover linear in the coefficients (C̄00 = 1 is fixed, mu stands for
  it): F(r; C) = F(r; C0) + sum_k (C_k - C_k0) dF/dC_k(r), a Taylor series of degree one
  with nothing left over. With F(r; C0) = a_nominal / mu0 and dF/dC_k = P_k / mu0
  (P_k = the field's ``coefficient_partials``, at mu0):

      a(r; mu, C) = (mu / mu0) [a_nominal(r) + sum_k (C_k - C_k0) P_k(r)];

  the same holds for the gradient (d/dr commutes with the sum, with
  ``coefficient_gradients`` for dP_k/dr), and at these values d a / d mu =
  a / mu, d a / d C_k = (mu / mu0) P_k.
- the Sun's tidal pull and radiation pressure are p u(t, r), their one parameter p times
  a unit force u (mu_sun's scale, nominally 1; Cr, nominally the force's ``cr``), so
  a = p u, d a / d r = p du/dr, d a / d p = u.
- a body-fixed force seen from the inertial frame (``BodyFixedForce``) is R a_body(R^T r):
  the same evaluation in the body frame, its vectors turned by R, its gradients R G R^T.

Forces not named among the parameters are evaluated as they are (any force model).
Rounding aside, the results equal fields rebuilt with the values (tests/test_parametric_
dynamics.py: 1e-12 relative). :func:`~relaysim.physics.variational.propagate_points`
integrates K such states, each with its own values, as one vectorised ODE.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from .forces import BodyFixedForce, GravityForce
from .parameters import coefficient_term
from .sun import SolarRadiationPressure, SunThirdBody


def nominal_value(force, name: str) -> float:
    """The value a force model is built with for its parameter ``name``.

    Parameters
    ----------
    force : ForceModel
        A :class:`GravityForce` (mu [m^3/s^2], C̄nm, S̄nm), a :class:`BodyFixedForce` of
        one, :class:`SunThirdBody` (sun_scale: 1) or :class:`SolarRadiationPressure`
        (srp_scale: its Cr).
    name : str
        One of ``force.parameters``.

    Returns
    -------
    float
        The nominal value.

    Raises
    ------
    ValueError
        For another kind of force model (its parameters have no known values).
    """
    if isinstance(force, BodyFixedForce):
        return nominal_value(force.force, name)
    if isinstance(force, GravityForce):
        if name == "mu":
            return float(force.field.mu_m3_s2)
        kind, n, m = coefficient_term(name)
        return float((force.field.cbar if kind == "C" else force.field.sbar)[n, m])
    if isinstance(force, SolarRadiationPressure):
        return force.cr
    if isinstance(force, SunThirdBody):
        return 1.0
    raise _no_values(force)


def _no_values(force) -> ValueError:
    return ValueError(f"force model {force.name!r} cannot be evaluated at other parameter values")


def force_with(
    force,
    t_s: float,
    r_m: np.ndarray,
    names: Sequence[str],
    values: np.ndarray,
    gradient: bool = False,
    partials: bool = True,
) -> tuple:
    """One force model at K points, each with its own values of some of its parameters.

    Parameters
    ----------
    force : ForceModel
        A force model :func:`nominal_value` knows.
    t_s : float
        Time [s].
    r_m : ndarray (K, 3)
        Positions [m] in the frame of integration.
    names : sequence of str
        P distinct names of ``force.parameters``; the others keep their nominal values.
    values : ndarray (K, P)
        Their values, a row per point.
    gradient : bool, default False
        Also return d a / d r.
    partials : bool, default True
        Also return d a / d p (False: None, and a faster path for the acceleration).

    Returns
    -------
    acceleration : ndarray (K, 3)
        a [m/s^2] at the values.
    gradient : ndarray (K, 3, 3) or None
        d a_i / d r_j [1/s^2] at the values (None unless asked).
    partials : ndarray (K, 3, P) or None
        d a / d p at the values (None unless asked).

    Raises
    ------
    ValueError
        For a force model :func:`nominal_value` does not know.
    """
    if isinstance(force, BodyFixedForce):
        rot = force.rotation(t_s)
        a, g, p = force_with(force.force, t_s, r_m @ rot, names, values, gradient, partials)
        g = None if g is None else rot @ g @ rot.T
        return a @ rot.T, g, None if p is None else np.einsum("ij,kjp->kip", rot, p)
    if isinstance(force, GravityForce):
        return _field_with(force.field, r_m, names, values, gradient, partials)
    if isinstance(force, (SunThirdBody, SolarRadiationPressure)):
        unit = force
        if isinstance(force, SolarRadiationPressure):
            unit = SolarRadiationPressure(force.ephemeris, force.area_m2, force.mass_kg, 1.0,
                                          force.shadow_radius_m, force.omega_rad_s)  # fmt: skip
        p = values[:, 0]
        u = unit.acceleration(t_s, r_m)
        g = p[:, None, None] * unit.gradient(t_s, r_m) if gradient else None
        return p[:, None] * u, g, u[:, :, None] if partials else None
    raise _no_values(force)


@functools.lru_cache(maxsize=64)
def _split_terms(names: tuple) -> tuple[list, list]:
    """(columns, terms) of the coefficient names among ``names`` (mu left out)."""
    cols = [j for j, name in enumerate(names) if name != "mu"]
    return cols, [coefficient_term(names[j]) for j in cols]


def _field_with(field, r, names, values, gradient, partials=True):
    """A gravity field at its values: (mu / mu0) [a0 + sum_k (C_k - C_k0) P_k]; without
    gradient or partials, the compiled kernel with each point's own coefficients when
    the field offers it (the same sum, evaluated directly)."""
    mu0 = field.mu_m3_s2
    scale = np.ones(len(r))
    if "mu" in names:
        scale = values[:, names.index("mu")] / mu0
    cols, terms = _split_terms(tuple(names))
    if not gradient and not partials and hasattr(field, "acceleration_per_point"):
        cbar = np.repeat(field.cbar[None], len(r), axis=0)
        sbar = np.repeat(field.sbar[None], len(r), axis=0)
        for j, (kind, n, m) in zip(cols, terms, strict=True):
            (cbar if kind == "C" else sbar)[:, n, m] = values[:, j]
        a = field.acceleration_per_point(r, cbar, sbar)
        if a is not None:
            return scale[:, None] * a, None, None
    if gradient and hasattr(field, "acceleration_and_gradient"):
        a, g = field.acceleration_and_gradient(r)
    else:
        a, g = field.acceleration(r), (field.gradient(r) if gradient else None)
    part = np.zeros((len(r), 3, len(names)))
    if terms:
        got = field.coefficient_partials(r, terms)
        p = np.stack([got[t] for t in terms], axis=2)  # (K, 3, T)
        c0 = [(field.cbar if kind == "C" else field.sbar)[n, m] for kind, n, m in terms]
        dc = values[:, cols] - np.array(c0)
        a = a + np.einsum("kit,kt->ki", p, dc)
        if gradient:
            dg = field.coefficient_gradients(r, terms)
            g = g + np.einsum("tkij,kt->kij", np.stack([dg[t] for t in terms]), dc)
        part[:, :, cols] = scale[:, None, None] * p
    if "mu" in names:
        part[:, :, names.index("mu")] = a / mu0
    g = None if g is None else scale[:, None, None] * g
    return scale[:, None] * a, g, (part if partials else None)


def forces_with(
    forces: Sequence,
    groups: dict,
    t_s: float,
    r_m: np.ndarray,
    names: Sequence[str],
    values: np.ndarray,
    gradient: bool = False,
    partials: bool = True,
) -> tuple:
    """The sum of force models at K points with their own parameter values.

    Parameters
    ----------
    forces : sequence of ForceModel
        The force models.
    groups : dict of int to list of int
        Force index -> the columns of ``names`` that are its parameters (the others are
        evaluated at their nominal values).
    t_s : float
        Time [s].
    r_m : ndarray (K, 3)
        Positions [m].
    names : sequence of str
        P distinct parameter names.
    values : ndarray (K, P)
        Their values per point.
    gradient : bool, default False
        Also return the sum of d a / d r.
    partials : bool, default True
        Also return d a / d p (False: None).

    Returns
    -------
    acceleration : ndarray (K, 3)
        Sum of the forces [m/s^2] (no frame terms).
    gradient : ndarray (K, 3, 3) or None
        Sum of their Jacobians [1/s^2] (None unless asked).
    partials : ndarray (K, 3, P) or None
        d a / d p at the values (None unless asked).
    """
    acc = np.zeros((len(r_m), 3))
    grad = np.zeros((len(r_m), 3, 3)) if gradient else None
    part = np.zeros((len(r_m), 3, len(names))) if partials else None
    for i, force in enumerate(forces):
        cols = groups.get(i)
        if cols is None:
            acc += force.acceleration(t_s, r_m)
            if gradient:
                grad += force.gradient(t_s, r_m)
            continue
        a, g, p = force_with(force, t_s, r_m, [names[j] for j in cols], values[:, cols],
                             gradient, partials)  # fmt: skip
        acc += a
        if partials:
            part[:, :, cols] = p
        if gradient:
            grad += g
    return acc, grad, part


__all__ = ["force_with", "forces_with", "nominal_value"]
