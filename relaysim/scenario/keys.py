"""The scenario key schema: every table, key, type, unit, default and check.

One source of truth: the loader validates against it, and the test suite checks that
``scenarios/README.md`` documents every key listed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..estimation.navigation_config import ESTIMABLE, FILTER_NAMES, NAV_FRAMES
from ..estimation.trilateration import FIX_METHODS
from ..network.engine import FIDELITIES
from ..network.policies import DROP_POLICIES, SCHEDULING_POLICIES
from ..network.ranging import SCHEDULES
from ..output.tables import TABLE_FORMATS
from ..physics.fields import COMPARE_GRAVITY, GRAVITY_CHOICES, MAX_DEGREE
from ..physics.lighttime import TIME_TAGS
from ..physics.propagate import FRAMES, INTEGRATORS
from ..physics.real_bodies import BODIES
from .names import NAME_RULES

INF = math.inf

REQUIRED = object()
"""Sentinel default: the key must be given."""


@dataclass(frozen=True)
class Key:
    """One scenario key.

    Parameters
    ----------
    kind : str
        float, int, str, bool, floatN (a list of N floats) or strs (a list of distinct
        strings, each one of ``choices``).
    default : object, default REQUIRED
        The value when the key is not given (in the key's unit; "inf" for inf, None for no
        value, a tuple for strs); :data:`REQUIRED`: the key must be given.
    doc : str, default ""
        What the key means, with its unit (the key table's "meaning").
    bounds : tuple of (float, float), optional
        The plausible range ``(lo, hi)`` of a number (of each element of a floatN),
        inclusive unless ``open_lo`` / ``open_hi``; every number key has one, chosen far
        wider than any mission needs and narrow enough that the arithmetic stays finite.
    allow_inf : bool, default False
        The string "inf" (or a TOML inf) is accepted for a float.
    choices : tuple of str, optional
        The valid strings for a str key or each element of a strs key (or, with
        ``auto_ok``, a float or "auto").
    auto_ok : bool, default False
        The string "auto" is accepted for a float.
    open_lo, open_hi : bool, default False
        Exclude the lower, upper bound.
    special : tuple of float, default ()
        Values accepted outside ``bounds`` (0 meaning "automatic").
    why : str, default ""
        Why the bounds lie where they do, where it is not obvious (in the message).
    rule : str, optional
        For a str key, the rule of :data:`NAME_RULES` its value obeys.
    """

    kind: str
    default: object = REQUIRED
    doc: str = ""
    bounds: tuple[float, float] | None = None
    allow_inf: bool = False
    choices: tuple[str, ...] | None = None
    auto_ok: bool = False
    open_lo: bool = False
    open_hi: bool = False
    special: tuple[float, ...] = ()
    why: str = ""
    rule: str | None = None

    def range_text(self) -> str:
        """The accepted values as text: ``[0.01, 30]``, ``0 or [0.001, 1e+07]``, ...

        Returns
        -------
        str
            The rule's text for a str key with a rule, "" for a key without bounds.
        """
        if self.rule is not None:
            return NAME_RULES[self.rule][1]
        if self.bounds is None:
            return ""
        lo, hi = self.bounds
        text = f"{'(' if self.open_lo else '['}{lo:g}, {hi:g}{')' if self.open_hi else ']'}"
        extra = [f"{v:g}" for v in self.special] + (['"inf"'] if self.allow_inf else [])
        extra += ['"auto"'] if self.auto_ok else []
        return " or ".join(extra + [text])

    def check(self, value: float) -> str | None:
        """Why the number ``value`` is out of range, or None when it is accepted.

        Parameters
        ----------
        value : float
            A converted number (an element, for a floatN).

        Returns
        -------
        str or None
            "must be in <range> (<why>), got <value>", or None.
        """
        if self.bounds is None or value in self.special or (self.allow_inf and value == INF):
            return None
        lo, hi = self.bounds
        below = value <= lo if self.open_lo else value < lo
        above = value >= hi if self.open_hi else value > hi
        if not (below or above):
            return None
        why = f" ({self.why})" if self.why else ""
        verb = "must be" if self.special or self.allow_inf or self.auto_ok else "must be in"
        return f"{verb} {self.range_text()}{why}, got {value!r}"


SEED_MAX = 2**63 - 1
"""Largest seed (TOML integers are signed 64-bit)."""

DURATION_MAX_S = 3.2e9
"""Longest run [s], about 100 years; a longer mission is not a proximity-operations run."""

TOP = {
    "name": Key(
        "str",
        None,
        "scenario name; output goes to reports/<name>/ (default: file stem)",
        rule="scenario",
    ),
    "description": Key("str", "", "free text, copied into summary.md", rule="text"),
    "seed": Key("int", 0, "seed of every random draw (probe layout, noise)", (0, SEED_MAX)),
    "duration_orbits": Key(
        "float",
        None,
        "run length in osculating two-body periods of the first orbiter's initial state",
        (1e-3, 1e6),
    ),
    "duration_days": Key("float", None, "run length in days", (1e-5, DURATION_MAX_S / 86400.0)),
    "duration_s": Key(
        "float", None, "run length in seconds (at most about 100 years)", (1.0, DURATION_MAX_S)
    ),
}
DURATION_KEYS = ("duration_orbits", "duration_days", "duration_s")

BODY = {
    "catalogue": Key(
        "str",
        None,
        "start from a catalogue body; the other keys override it (eros-near, vesta-dawn: "
        "real data, with their gravity files)",
        choices=tuple(BODIES),
    ),
    "semi_axes_km": Key(
        "float3",
        REQUIRED,
        "ellipsoid semi-axes a >= b >= c [km], c >= a/100; from a 1 m boulder to 10,000 km "
        "(Ceres is 480 km)",
        (1e-3, 1e4),
    ),
    "density_g_cm3": Key(
        "float",
        None,
        "bulk density [g/cm^3]; comets are ~0.5, the densest metal 22.6 (required unless "
        "gm_m3_s2 is given, a catalogue body or a harmonics file gives it)",
        (0.01, 30.0),
    ),
    "gm_m3_s2": Key(
        "float",
        None,
        "GM [m^3/s^2] instead of density_g_cm3 (real fields come with theirs); from a 1 m "
        "boulder to Ceres (6.3e10)",
        (1e-9, 1e13),
    ),
    "spin_period_h": Key(
        "float",
        REQUIRED,
        "spin period about +z (largest moment of inertia) [h]; the fastest known rotators "
        "spin in under a minute, the slowest in months",
        (0.005, 1e5),
    ),
    "gravity": Key(
        "str",
        "c20c22",
        "gravity model: point, c20c22, ellipsoid (exact), harmonics (from harmonics_file, "
        "else derived from shape_file, else from the ellipsoid) or polyhedron (shape_file)",
        choices=tuple(GRAVITY_CHOICES),
    ),
    "shape_file": Key(
        "str",
        None,
        "a mesh of the body [km] (PDS 'v x y z' / 'f i j k', or an 'n_vertices n_facets' "
        "header; the index base is detected), relative to the scenario file",
    ),
    "harmonics_file": Key(
        "str",
        None,
        "fully normalised spherical-harmonic coefficients with their reference radius and "
        "GM (VESTA20H format), relative to the scenario file",
    ),
    "harmonics_degree": Key(
        "int",
        None,
        "degree of the harmonics field (default: the file's; 8 when derived)",
        (0, MAX_DEGREE),
        why="the recursion is exact to about degree 150; 60 is beyond any small-body field",
    ),
}

ORBITER = {
    "name": Key("str", REQUIRED, "orbiter name (unique among all nodes)", rule="node"),
    "state_normalized": Key(
        "float6",
        None,
        "rotating-frame [x, y, z, vx, vy, vz] in units of a and a*omega (seed 003 Table 1)",
        (-1e4, 1e4),
        why="the escape sphere is at most 1e4 a",
    ),
    "position_km": Key(
        "float3", None, "rotating-frame position [km] (with velocity_m_s)", (-1e8, 1e8)
    ),
    "velocity_m_s": Key(
        "float3",
        None,
        "rotating-frame velocity [m/s] (with position_km); 100 km/s is beyond any flyby",
        (-1e5, 1e5),
    ),
    "circular_radius_km": Key(
        "float",
        None,
        "instead: a circular two-body orbit of this radius [km], starting on +x at t = 0 "
        "with the inertial circular speed sqrt(GM/r) (seed 002's orbits)",
        (1e-3, 1e8),
    ),
    "inclination_deg": Key(
        "float",
        0.0,
        "the circular orbit's inclination to the body's equator [deg] (90: polar)",
        (0.0, 180.0),
    ),
}

PROBE = {
    "name": Key("str", REQUIRED, "probe name (unique among all nodes)", rule="node"),
    "lat_deg": Key("float", REQUIRED, "planetocentric latitude [deg]", (-90.0, 90.0)),
    "lon_deg": Key("float", REQUIRED, "planetocentric longitude [deg]", (-360.0, 360.0)),
}

PROBE_LAYOUT = {
    "latitudes_deg": Key(
        "float3", REQUIRED, "the three latitudes of seed 003's placement rule [deg]", (-90.0, 90.0)
    ),
    "seed": Key(
        "int", None, "seed of the longitude draw (default: the scenario seed)", (0, SEED_MAX)
    ),
    "name_prefix": Key(
        "str", "p", "probes are named <prefix>1, <prefix>2, ... (node names)", rule="prefix"
    ),
}

VISIBILITY = {
    "elevation_mask_deg": Key(
        "float",
        0.0,
        "minimum elevation above the local tangent plane [deg]",
        (0.0, 90.0),
        open_hi=True,
    ),
}

TRAFFIC = {
    "data_rate_kbps": Key(
        "float", 20.0, "probe data generation rate [kbit/s] (up to 1 Gbit/s)", (0.0, 1e6)
    ),
    "alpha": Key(
        "float",
        0.1,
        "margin of seed 003 eq. (7): send = (1/p + alpha) data rate",
        (0.0, 1e3),
    ),
    "send_rate_kbps": Key(
        "float",
        "auto",
        'probe-to-orbiter link rate [kbit/s], or "auto" for eq. (7)',
        (1e-3, 1e7),
        auto_ok=True,
    ),
    "buffer_capacity_kbit": Key(
        "float", "inf", 'probe buffer capacity [kbit], or "inf"', (1e-3, 1e15), allow_inf=True
    ),
    "drop_policy": Key(
        "str",
        "drop-tail",
        "what a full buffer loses: drop-tail the arrivals, drop-oldest the oldest queued data",
        choices=tuple(DROP_POLICIES),
    ),
    "fidelity": Key("str", "fluid", "network model", choices=tuple(FIDELITIES)),
    "bundle_kbit": Key(
        "float", 1.0, "bundle size in bundle fidelity [kbit] (1 bit to 1 Gbit)", (1e-3, 1e6)
    ),
}

RELAY = {
    "link_rate_kbps": Key(
        "float",
        100.0,
        "probe<->orbiter rate for the probe-to-probe relay matrix (seed 003 sec. 4) [kbit/s]",
        (1e-3, 1e7),
    ),
    "matrix": Key("bool", True, "compute the effective rate of every ordered probe pair"),
    "scheduling": Key(
        "str",
        "independent",
        "orbiter receiver: a channel per probe (seed 003), or one shared by this policy",
        choices=tuple(SCHEDULING_POLICIES),
    ),
}

EARTH = {
    "link_rate_kbps": Key("float", 1000.0, "orbiter-to-Earth downlink rate [kbit/s]", (1e-3, 1e7)),
    "orbiter_buffer_capacity_kbit": Key(
        "float",
        "inf",
        'orbiter store capacity [kbit], or "inf"',
        (1e-3, 1e15),
        allow_inf=True,
    ),
}

RANGING = {
    "interval_s": Key("float", 60.0, "time between ranging exchanges [s]", (0.1, 1e7)),
    "processing_delay_ms": Key(
        "float", 0.0, "probe transponder delay d [ms], known to the orbiter", (0.0, 1e4)
    ),
    "processing_jitter_ms": Key("float", 0.0, "1-sigma Gaussian jitter of d [ms]", (0.0, 1e3)),
    "processing_delay_offset_us": Key(
        "float",
        0.0,
        "the probes' true delay minus the d the orbiter assumes [us]: an unmodelled "
        "transponder delay, every range reads c offset / 2 long (d + offset >= 0)",
        (-1e7, 1e7),
        why="10 s either way, the longest processing delay",
    ),
    "range_sigma_m": Key(
        "float",
        0.316,
        "1-sigma range noise [m] (seed 000's 'variance 0.1 m' is sigma^2 = 0.1 m^2)",
        (1e-6, 1e5),
    ),
    "schedule": Key(
        "str",
        "simultaneous",
        "which probes an exchange interrogates: all in view (snapshot orbiter fixes), or one "
        "per exchange in turn (round-robin ranges of different epochs give no snapshot fix)",
        choices=tuple(SCHEDULES),
    ),
    "time_tag": Key(
        "str",
        "midpoint",
        "epoch a range is tagged with",
        choices=tuple(TIME_TAGS),
    ),
    "fix_method": Key("str", "gauss-newton", "orbiter fix estimator", choices=tuple(FIX_METHODS)),
    "gn_iterations": Key("int", 0, "Gauss-Newton iterations (0: to convergence)", (0, 1000)),
    "min_anchors": Key(
        "int",
        3,
        "probes needed for an orbiter fix (at most the number of probes)",
        (3, 1000),
        why="a 3-D fix needs at least 3 anchors",
    ),
    "fix_window_s": Key(
        "float",
        0.0,
        "ranges within this span form one fix [s] (0: the schedule's default, interval_s / 2 "
        "simultaneous, interval_s x probes round-robin)",
        (0.0, 1e7),
    ),
    "orbiter_fixes": Key("bool", True, "fix the orbiter from the probes' ranges"),
    "probe_fixes": Key("bool", True, "fix each probe from the ranges of each pass (known orbit)"),
    "probe_fix_downsample": Key(
        "int", 1, "use every k-th range of a pass for probe fixes", (1, 10000)
    ),
}

PROPAGATION = {
    "method": Key(
        "str",
        "dop853",
        "integrator: scipy ode's DOP853 (compiled for a lone point or c20c22 field) + quintic "
        "Hermite, or solve_ivp DOP853 + its dense output",
        choices=tuple(INTEGRATORS),
    ),
    "rtol": Key(
        "float",
        1e-11,
        "integrator relative tolerance; at 1e-6 the Jacobi integral drifts by 3e-4 in 20 "
        "orbits (6100 % at 10), below 1e-13 is double-precision round-off",
        (1e-13, 1e-6),
    ),
    "escape_radius_a": Key(
        "float",
        200.0,
        "escape sphere radius in units of a; it must enclose the body (> 1), and 1e4 a is "
        "beyond the Hill sphere of any small body",
        (1.0, 1e4),
        open_lo=True,
        why="the escape sphere must enclose the body",
    ),
    "sample_step_s": Key(
        "float",
        0.0,
        "step of the statistics sampling [s] (0: period/2000)",
        (1e-3, 1e7),
        special=(0.0,),
    ),
    "frame": Key(
        "str",
        "rotating",
        "frame of integration: the rotating body frame, or inertial (the body frame at "
        "t = 0); both give the same body-frame orbit to the integrator's tolerance",
        choices=tuple(FRAMES),
    ),
}

OUTPUT = {
    "plots": Key("bool", True, "write PNG plots"),
    "format": Key(
        "str",
        "csv",
        "the tables' files: csv, or parquet (columnar, for large runs; needs pyarrow)",
        choices=tuple(TABLE_FORMATS),
    ),
    "compare_gravity": Key(
        "str",
        "c20c22",
        "with a real field (harmonics, polyhedron): rerun in this ellipsoid model for the "
        "summary's what-if table field_whatif (visibility and relay rates of both; the "
        "ellipsoid keeps the GM, or for a coefficient file's GM on a seed body with its "
        "semi-axes takes the seed's density, seed 003's own model); none: no rerun",
        choices=tuple(COMPARE_GRAVITY),
    ),
}

SUN = {
    "distance_km": Key(
        "float",
        None,
        "a fixed Sun distance from the body [km] (seed 002: 218.155e6), along +x of the "
        "inertial frame (the body frame at t = 0); or give a_au",
        (1e6, 1e11),
        why="from inside Mercury's orbit to far beyond the Kuiper belt",
    ),
    "a_au": Key("float", None, "the body's heliocentric semi-major axis [AU]", (0.05, 500.0)),
    "e": Key("float", 0.0, "its eccentricity", (0.0, 0.99)),
    "i_deg": Key("float", 0.0, "its inclination to the frame's xy plane [deg]", (0.0, 180.0)),
    "raan_deg": Key("float", 0.0, "its ascending node [deg]", (-360.0, 360.0)),
    "argp_deg": Key("float", 0.0, "its argument of perihelion [deg]", (-360.0, 360.0)),
    "m0_deg": Key("float", 0.0, "its mean anomaly at t = 0 [deg]", (-360.0, 360.0)),
    "third_body": Key("bool", True, "the Sun's tidal pull acts on the orbiters"),
}

SRP = {
    "area_m2": Key("float", REQUIRED, "spacecraft cross-section [m^2]", (1e-4, 1e4)),
    "mass_kg": Key("float", REQUIRED, "spacecraft mass [kg]", (1e-3, 1e6)),
    "cr": Key("float", 1.0, "reflectivity coefficient Cr (1: absorbing, 2: a mirror)", (0.0, 2.0)),
    "shadow": Key("bool", True, "the body's cylindrical shadow (radius a) switches SRP off"),
}

NAVIGATION = {
    "filter": Key(
        "str", "ekf", "the orbiters' navigation filter on the relay's ranges", choices=FILTER_NAMES
    ),
    "frame": Key(
        "str",
        "rotating",
        "the filter's state frame: the rotating body frame, or inertial (the body frame at t = 0)",
        choices=NAV_FRAMES,
    ),
    "estimate": Key(
        "strs",
        (),
        "states estimated beside the orbiter's position and velocity: mu (the body's GM), "
        "probe_positions (3 per probe), transponder_delay (one offset for all probes), "
        "range_bias (one, [m]); each at most once",
        choices=ESTIMABLE,
    ),
    "process_noise_psd_m2_s3": Key(
        "float",
        0.0,
        "white-noise acceleration PSD of the filter [m^2/s^3] (0: none; the filter flies the "
        "run's own dynamics, so none is needed)",
        (0.0, 1.0),
        why="1 m^2/s^3 is a random 1 m/s^2 each second, beyond any unmodelled force",
    ),
    "a_priori_position_sigma_m": Key(
        "float",
        100.0,
        "a-priori 1-sigma of the orbiter's position per axis [m]",
        (1e-3, 1e7),
        why="a millimetre to 10,000 km, beyond the largest small body",
    ),
    "a_priori_velocity_sigma_m_s": Key(
        "float",
        0.1,
        "a-priori 1-sigma of the orbiter's velocity per axis [m/s]",
        (1e-6, 1e4),
        why="10 km/s is beyond any orbit about a small body",
    ),
    "a_priori_probe_sigma_m": Key(
        "float",
        100.0,
        "a-priori 1-sigma of each probe's position per axis [m] (with probe_positions)",
        (1e-3, 1e6),
        why="a millimetre to 1000 km, twice the radius of Ceres",
    ),
    "a_priori_mu_sigma": Key(
        "float",
        0.01,
        "a-priori 1-sigma of the body's GM relative to its value (with mu)",
        (1e-9, 10.0),
    ),
    "a_priori_delay_sigma_us": Key(
        "float",
        1.0,
        "a-priori 1-sigma of the transponder delay offset [us] (with transponder_delay)",
        (1e-6, 1e7),
        why="a picosecond to 10 s, the longest processing delay",
    ),
    "a_priori_bias_sigma_m": Key(
        "float",
        1.0,
        "a-priori 1-sigma of the range bias [m] (with range_bias)",
        (1e-6, 1e5),
    ),
    "gate_probability": Key(
        "float",
        0.9999,
        "chi-square probability of the innovation gate: a range whose normalised innovation "
        "lies beyond it is edited out (0: no gate)",
        (0.5, 1.0),
        open_hi=True,
        special=(0.0,),
        why="below 0.5 the gate would edit most good ranges; 1 would be no gate, written 0",
    ),
    "ekf_iterations": Key(
        "int",
        1,
        "linearisations of the range per EKF update: 1 is the EKF, more the iterated EKF "
        "(relinearised at each new estimate; for probe positions far off a priori)",
        (1, 20),
        why="Gauss-Newton on one range converges in a few steps; 20 bounds the cost",
    ),
    "ekf_second_order": Key(
        "bool",
        True,
        "the EKF takes the range's curvature over its prior to second order (the Gaussian "
        "second-order filter); false: first order",
    ),
    "ukf_alpha": Key(
        "float",
        0.5,
        "the UKF's sigma-point spread alpha (points at alpha sqrt(L) sigma; beta 2, kappa 0)",
        (1e-3, 1.0),
        why="alpha above 1 spreads the points beyond sqrt(L) sigma; 1e-3 is seed 002's value",
    ),
    "dsn_range_sigma_m": Key(
        "float",
        0.0,
        "DSN two-way range of the orbiter, 1-sigma [m] (0: none; needs [sun] a_au)",
        (0.0, 1e4),
        why="seed 001 takes 50 m; 10 km would carry nothing at a small body",
    ),
    "dsn_doppler_sigma_mm_s": Key(
        "float",
        0.0,
        "DSN two-way Doppler of the orbiter (60-s count), 1-sigma [mm/s] (0: none)",
        (0.0, 1e3),
        why="seed 001 takes 0.1 mm/s; 1 m/s is beyond any Doppler link",
    ),
    "dsn_interval_s": Key(
        "float",
        600.0,
        "one DSN point (range and/or Doppler) per interval while tracked [s]",
        (1.0, 86400.0),
    ),
    "dsn_pass_h": Key(
        "float",
        8.0,
        "hours of DSN tracking a day from the start of each day (24: continuous); each "
        "point from the first of Goldstone, Canberra, Madrid above 10 deg",
        (0.0, 24.0),
        open_lo=True,
    ),
    "epoch_jd_tdb": Key(
        "float",
        2460000.5,
        "Julian date (TDB) of t = 0, for Earth's position and rotation (DSN)",
        (2415020.5, 2488070.5),
        why="1900 to 2100, the span of erfa.epv00",
    ),
    "optical_sigma_urad": Key(
        "float",
        0.0,
        "optical line-of-sight angles to the body's centre, 1-sigma per angle [urad] "
        "(0: none); the camera points along the filter's estimate",
        (0.0, 1e5),
        why="seed 001 takes 25 urad; 0.1 rad would carry nothing",
    ),
    "optical_interval_h": Key(
        "float",
        7.0,
        "time between images [h] (seed 001: 7 h)",
        (1e-3, 1e3),
    ),
}

TABLES: dict[str, dict[str, Key]] = {
    "body": BODY,
    "probe_layout": PROBE_LAYOUT,
    "visibility": VISIBILITY,
    "traffic": TRAFFIC,
    "relay": RELAY,
    "earth": EARTH,
    "ranging": RANGING,
    "navigation": NAVIGATION,
    "propagation": PROPAGATION,
    "sun": SUN,
    "srp": SRP,
    "output": OUTPUT,
}
"""Plain tables of the scenario file, by name."""

ARRAYS: dict[str, dict[str, Key]] = {"orbiters": ORBITER, "probes": PROBE}
"""Arrays of tables (``[[orbiters]]``, ``[[probes]]``), by name."""


def all_key_paths() -> list[str]:
    """Every documented key as a dotted path (``body.gravity``, ``orbiters.name``, ...).

    Returns
    -------
    list of str
        Top-level keys first, then each table's and array's keys, in schema order.
    """
    out = list(TOP)
    for t, spec in {**TABLES, **ARRAYS}.items():
        out += [f"{t}.{k}" for k in spec]
    return out


__all__ = [
    "Key",
    "REQUIRED",
    "TOP",
    "TABLES",
    "ARRAYS",
    "DURATION_KEYS",
    "all_key_paths",
]
