"""Names of the dynamics' parameters: mu, the harmonic coefficients, the Sun's scales.

A force model lists the names it can differentiate with respect to (its ``parameters``).
The body's field has "mu" [m^3/s^2]; a field of spherical harmonics also one name per
fully normalised coefficient, "C_n_m" and "S_n_m" for degrees 1 ... its degree (never
C_0_0, which mu stands for, nor S_n_0, which multiply nothing); the Sun's forces have
"sun_scale" (a scale of mu_sun, nominally 1) and "srp_scale" (Cr). A filter picks its
coefficients with :func:`coefficient_names`; :func:`coefficient_term` reads a name back
as the (kind, n, m) the harmonics take, and the messages of a refused name sum up the
coefficients (:func:`describe_parameters`) rather than list thousands of them.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

_COEFFICIENT = re.compile(r"^([CS])_(\d+)_(\d+)$")


def coefficient_names(degree_min: int, degree_max: int) -> tuple[str, ...]:
    """The parameter names of every coefficient of degrees degree_min ... degree_max.

    Degree by degree, order by order: "C_n_m", then "S_n_m" for m >= 1, e.g.
    ``coefficient_names(2, 2)`` = ("C_2_0", "C_2_1", "S_2_1", "C_2_2", "S_2_2").

    Parameters
    ----------
    degree_min : int
        The lowest degree, >= 1 (C_0_0 is mu's).
    degree_max : int
        The highest degree, >= degree_min.

    Returns
    -------
    tuple of str
        (degree_max + 1)^2 - degree_min^2 names.

    Raises
    ------
    ValueError
        If not 1 <= degree_min <= degree_max.
    """
    if not 1 <= degree_min <= degree_max:
        raise ValueError(f"need 1 <= degree_min <= degree_max (got {degree_min}, {degree_max})")
    out = []
    for n in range(degree_min, degree_max + 1):
        for m in range(n + 1):
            out += [f"C_{n}_{m}"] + ([f"S_{n}_{m}"] if m else [])
    return tuple(out)


def coefficient_term(name: str) -> tuple[str, int, int] | None:
    """("C" or "S", n, m) of a coefficient's parameter name, None for any other name.

    Parameters
    ----------
    name : str
        A parameter name such as "C_2_2".

    Returns
    -------
    tuple or None
        The term as :meth:`~relaysim.physics.harmonics.SphericalHarmonics.coefficient_partials`
        takes it; None if ``name`` is not of the form C_n_m / S_n_m.
    """
    got = _COEFFICIENT.match(name)
    return None if got is None else (got[1], int(got[2]), int(got[3]))


def describe_parameters(names: Iterable[str]) -> str:
    """The names sorted and joined by ", ", the coefficients' summed up by their degree.

    Parameters
    ----------
    names : iterable of str
        Parameter names.

    Returns
    -------
    str
        E.g. "mu, srp_scale" or "C_n_m/S_n_m to degree 8, mu".

    """
    names = set(names)
    terms = [t for t in map(coefficient_term, names) if t is not None]
    out = sorted(n for n in names if coefficient_term(n) is None)
    if terms:
        out.insert(0, f"C_n_m/S_n_m to degree {max(n for _, n, _ in terms)}")
    return ", ".join(out)


def unknown_parameters(force, names: Iterable[str]) -> None:
    """Refuse names that are not among a force model's parameters.

    Parameters
    ----------
    force : ForceModel
        The force model (its ``name`` and ``parameters``).
    names : iterable of str
        The names asked for.

    Raises
    ------
    ValueError
        If any name is not one of ``force.parameters``.
    """
    known = getattr(force, "parameter_set", None) or frozenset(force.parameters)
    unknown = sorted(set(names) - known)
    if unknown:
        raise ValueError(
            f"force model {force.name!r} has no parameter {', '.join(unknown)}; "
            f"valid: {describe_parameters(force.parameters)}"
        )


__all__ = ["coefficient_names", "coefficient_term", "describe_parameters", "unknown_parameters"]
