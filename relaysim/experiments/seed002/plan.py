"""Which runs each seed 002 experiment makes, in full and in quick mode.

Every run is a :class:`~.runs.RunSpec`; the choices seed 002 leaves open are the
constants below (the README section prints them from here):

- Figs 3-4 (mu with the Sun or SRP): EKF, inertial frame, equatorial orbits, 3 days
  of normal points every hour, state [r, v, mu]; the filter knows the field to degree 6
  (the rest of the degree-16 truth is < 1e-7 of the central pull at 150 km); a priori
  off by (100, 0.1, -1) m, 1 cm/s per axis and 1,350 m^3/s^2, sigmas 100 m, 1 cm/s and
  10 % of mu; process noise q = 1e-14 m^2/s^3.
- C̄20 alone: UKF, rotating frame, polar orbits, 5 days, normal points every 600 s, mu
  known, the filter's field the point mass (with the mesh's degree-1 terms) + C̄20.
- Figs 6-8: UKF, polar orbits, normal points every 600 s, all C̄nm/S̄nm of degrees 2-8
  (77) a priori 0 with sigma 0.1 each; 45 and 50 km for 5 days, 35 km for 10 days.
- Quick mode keeps every experiment and claim with shorter arcs, fewer radii and, for
  the coefficients, degrees 2-6.
- The truncation bias of Fig. 7's filters: the same runs (same noise) on the truth cut at
  the filter's degree; the difference of the estimates is the bias.
- The sweeps of what seed 002 leaves open, on Fig. 6's case (45 km, sigma_p 10 m, its
  arc): the coefficients' a-priori sigma (APRIORI_SWEEP; Fig. 6's own run is the 0.1
  point) and the truth (the field of the 1,708-facet mesh, ALT_TRUTH_MESH, at the same
  mu and reference radius, instead of the 7,790-facet one's).
"""

from __future__ import annotations

from dataclasses import replace

from ...physics.parameters import coefficient_names
from .runs import RunSpec

DAY_S = 86_400.0
MU_RADII_KM = (150.0, 250.0, 350.0, 500.0, 1000.0, 1500.0)
"""Seed 002's radii of Figs 3-4 [km]."""
C20_RADII_KM = (25.0, 30.0, 35.0, 40.0, 45.0, 50.0, 60.0, 75.0, 100.0, 150.0)
"""Radii of the C̄20-alone sweep [km]."""
SIGMAS_FIG6_M = (1000.0, 100.0, 10.0)
"""Seed 002's position noises of Fig. 6 [m]."""
Q_SWEEP = (0.0, 1e-14, 1e-12, 1e-10)
"""Process-noise PSDs of the sweep [m^2/s^3]."""
RATE_SWEEP_S = (300.0, 3600.0)
"""Normal-point intervals of the filter-level rate check [s]."""
APRIORI_SWEEP = (1e-4, 1e-3, 1e-2, 0.1, 1.0)
"""A-priori sigmas of the coefficients in the sweep [-] (a priori value 0)."""
APRIORI_SWEEP_QUICK = (1e-4, 1e-2, 0.1, 1.0)
"""The same in quick mode."""
ALT_TRUTH_MESH = "EROS856Vert1708Fac.txt"
"""The mesh of the truth sweep's second truth (bundled, 1,708 facets)."""

MU_BASE = RunSpec("mu", filter="ekf", dt_s=3600.0, duration_s=3 * DAY_S, known_degree=6)
"""Figs 3-4's run."""
COEF_BASE = RunSpec(
    "coef", filter="ukf", plane="polar", dt_s=600.0, known_degree=1, sigma_c0=0.1,
    dr0_m=(100.0, 0.1, -1.0), dv0_m_s=(0.01, 0.01, 0.01),
)  # fmt: skip
"""Figs 6-8's and the C̄20 sweep's run."""


def _km(r_km: float) -> str:
    return f"{r_km:g}km"


def mu_specs(quick: bool) -> dict[str, list[RunSpec]]:
    """Figs 3-4, the process-noise sweep and the filter-level rate check.

    Parameters
    ----------
    quick : bool
        Reduced set (3 radii, 1 day).

    Returns
    -------
    dict of str to list of RunSpec
        "fig3", "fig4", "q_sweep", "rate_filter".
    """
    radii = (150.0, 500.0, 1500.0) if quick else MU_RADII_KM
    base = replace(MU_BASE, duration_s=DAY_S) if quick else MU_BASE
    out: dict[str, list[RunSpec]] = {"fig3": [], "fig4": []}
    for r in radii:
        for fig, force in (("fig3", "sun"), ("fig4", "srp")):
            for modelled in (False, True):
                tag = "modelled" if modelled else "unmodelled"
                out[fig].append(replace(base, name=f"{fig}_{force}_{tag}_{_km(r)}",
                                        radius_m=r * 1e3, truth_extras=(force,),
                                        filter_extras=(force,) if modelled else ()))  # fmt: skip
    qs = (1e-14, 1e-10) if quick else Q_SWEEP
    out["q_sweep"] = [replace(base, name=f"q_sweep_{q:g}", radius_m=1000e3, truth_extras=("sun",),
                              q_m2_s3=q, information="none") for q in qs]  # fmt: skip
    rate_arc = 0.25 * DAY_S if quick else DAY_S
    out["rate_filter"] = [replace(base, name=f"rate_{dt:g}s", radius_m=150e3, duration_s=rate_arc,
                                  truth_extras=("sun",), filter_extras=("sun",), dt_s=dt,
                                  information="none") for dt in RATE_SWEEP_S]  # fmt: skip
    return out


def coefficient_specs(quick: bool) -> dict[str, list[RunSpec]]:
    """The C̄20 sweep and Figs 6-7 (Fig. 8 is the 35 km run of Fig. 7).

    Parameters
    ----------
    quick : bool
        Reduced set (degrees 2-6, 1-2 days, 3 radii for C̄20).

    Returns
    -------
    dict of str to list of RunSpec
        "c20", "fig6", "fig7", "fig7_cut" (Fig. 7's runs on the truth cut at degree 8).
    """
    top = 6 if quick else 8
    names = coefficient_names(2, top)
    short, long = (DAY_S, 2 * DAY_S) if quick else (5 * DAY_S, 10 * DAY_S)
    radii = (30.0, 45.0, 100.0) if quick else C20_RADII_KM
    c20 = [replace(COEF_BASE, name=f"c20_{_km(r)}", radius_m=r * 1e3, duration_s=short,
                   estimate=("C_2_0",), known_degree=1) for r in radii]  # fmt: skip
    fig6 = [replace(COEF_BASE, name=f"fig6_sigma_{s:g}m", radius_m=45e3, duration_s=short,
                    sigma_1hz_m=s, estimate=names) for s in SIGMAS_FIG6_M]  # fmt: skip
    fig7 = [
        replace(COEF_BASE, name="fig7a_50km", radius_m=50e3, duration_s=short, estimate=names),
        replace(COEF_BASE, name="fig7b_35km", radius_m=35e3, duration_s=long, estimate=names),
    ]
    # the same runs on a truth cut at the filter's degree: the truncation bias as a difference
    cut = [replace(s, name=f"{s.name}_truth{top}", truth_degree=top, information="none")
           for s in fig7]  # fmt: skip
    return {"c20": c20, "fig6": fig6, "fig7": fig7, "fig7_cut": cut}


def sweep_specs(quick: bool) -> dict[str, list[RunSpec]]:
    """The a-priori and truth sweeps on Fig. 6's sigma_p = 10 m run.

    Fig. 6's own run (a-priori sigma COEF_BASE.sigma_c0, the 7,790-facet truth) is each
    sweep's reference point and is not run again: it is not in these lists.

    Parameters
    ----------
    quick : bool
        Reduced set (Fig. 6's quick run, APRIORI_SWEEP_QUICK).

    Returns
    -------
    dict of str to list of RunSpec
        "apriori" (the other a-priori sigmas), "truth" (the run on ALT_TRUTH_MESH's truth).
    """
    base = next(s for s in coefficient_specs(quick)["fig6"] if s.sigma_1hz_m == 10.0)
    sigmas = APRIORI_SWEEP_QUICK if quick else APRIORI_SWEEP
    apriori = [replace(base, name=f"apriori_sigma_{s:g}", sigma_c0=s) for s in sigmas
               if s != base.sigma_c0]  # fmt: skip
    truth = [replace(base, name="truth_1708_facets", truth_mesh=ALT_TRUTH_MESH)]
    return {"apriori": apriori, "truth": truth}


__all__ = ["ALT_TRUTH_MESH", "APRIORI_SWEEP", "APRIORI_SWEEP_QUICK", "C20_RADII_KM", "DAY_S",
           "MU_RADII_KM", "SIGMAS_FIG6_M", "coefficient_specs", "mu_specs",
           "sweep_specs"]  # fmt: skip
