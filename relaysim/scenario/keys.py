"""The scenario key schema: every table, key, type, unit, default and check.

One source of truth: the loader validates against it, and the test suite checks that
``scenarios/README.md`` documents every key listed here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

REQUIRED = object()
"""Sentinel default: the key must be given."""


@dataclass(frozen=True)
class Key:
    """One scenario key. ``kind``: float, int, str, bool, or floatN (a list of N floats).

    ``check``: positive | nonneg | fraction | lat | lon | mask | None.
    ``allow_inf``: the string "inf" (or a TOML inf) is accepted for a float.
    ``choices``: the valid strings for a str key (or, with ``auto_ok``, a float or "auto").
    """

    kind: str
    default: object = REQUIRED
    doc: str = ""
    check: str | None = None
    allow_inf: bool = False
    choices: tuple[str, ...] | None = None
    auto_ok: bool = False


TOP = {
    "name": Key("str", None, "scenario name; output goes to reports/<name>/ (default: file stem)"),
    "description": Key("str", "", "free text, copied into summary.md"),
    "seed": Key("int", 0, "seed of every random draw (probe layout, noise)", "nonneg"),
    "duration_orbits": Key(
        "float",
        None,
        "run length in osculating two-body periods of the first orbiter's initial state",
        "positive",
    ),
    "duration_days": Key("float", None, "run length in days", "positive"),
    "duration_s": Key("float", None, "run length in seconds", "positive"),
}
DURATION_KEYS = ("duration_orbits", "duration_days", "duration_s")

BODY = {
    "catalogue": Key(
        "str",
        None,
        "start from a catalogue body (vesta, eros, gaspra, tempel2, ida, nereus); other keys override it",
    ),
    "semi_axes_km": Key("float3", REQUIRED, "ellipsoid semi-axes a >= b >= c [km]", "positive"),
    "density_g_cm3": Key("float", REQUIRED, "bulk density [g/cm^3]", "positive"),
    "spin_period_h": Key(
        "float", REQUIRED, "spin period about +z (largest moment of inertia) [h]", "positive"
    ),
    "gravity": Key("str", "c20c22", "gravity model", choices=("point", "c20c22", "ellipsoid")),
}

ORBITER = {
    "name": Key("str", REQUIRED, "orbiter name (unique)"),
    "state_normalized": Key(
        "float6",
        None,
        "rotating-frame [x, y, z, vx, vy, vz] in units of a and a*omega (seed 003 Table 1)",
    ),
    "position_km": Key("float3", None, "rotating-frame position [km] (with velocity_m_s)"),
    "velocity_m_s": Key("float3", None, "rotating-frame velocity [m/s] (with position_km)"),
}

PROBE = {
    "name": Key("str", REQUIRED, "probe name (unique)"),
    "lat_deg": Key("float", REQUIRED, "planetocentric latitude [deg], -90..90", "lat"),
    "lon_deg": Key("float", REQUIRED, "planetocentric longitude [deg], -360..360", "lon"),
}

PROBE_LAYOUT = {
    "latitudes_deg": Key(
        "float3", REQUIRED, "the three latitudes of seed 003's placement rule [deg]", "lat"
    ),
    "seed": Key("int", None, "seed of the longitude draw (default: the scenario seed)", "nonneg"),
    "name_prefix": Key("str", "p", "probes are named <prefix>1, <prefix>2, ..."),
}

VISIBILITY = {
    "elevation_mask_deg": Key(
        "float", 0.0, "minimum elevation above the local tangent plane [deg], 0..90", "mask"
    ),
}

TRAFFIC = {
    "data_rate_kbps": Key("float", 20.0, "probe data generation rate [kbit/s]", "nonneg"),
    "alpha": Key(
        "float", 0.1, "margin of seed 003 eq. (7): send = (1/p + alpha) data rate", "nonneg"
    ),
    "send_rate_kbps": Key(
        "float",
        "auto",
        'probe-to-orbiter link rate [kbit/s], or "auto" for eq. (7)',
        "positive",
        auto_ok=True,
    ),
    "buffer_capacity_kbit": Key(
        "float", "inf", 'probe buffer capacity [kbit], or "inf"', "positive", allow_inf=True
    ),
    "drop_policy": Key(
        "str", "drop-tail", "what a full buffer loses", choices=("drop-tail", "drop-oldest")
    ),
    "fidelity": Key("str", "fluid", "network model", choices=("fluid", "bundle")),
    "bundle_kbit": Key("float", 1.0, "bundle size in bundle fidelity [kbit]", "positive"),
}

RELAY = {
    "link_rate_kbps": Key(
        "float",
        100.0,
        "probe<->orbiter rate for the probe-to-probe relay matrix (seed 003 sec. 4) [kbit/s]",
        "positive",
    ),
    "matrix": Key("bool", True, "compute the effective rate of every ordered probe pair"),
    "scheduling": Key(
        "str",
        "independent",
        "orbiter receiver: a channel per probe (seed 003), or one shared by this policy",
        choices=("independent", "largest-buffer-first", "round-robin"),
    ),
}

EARTH = {
    "link_rate_kbps": Key("float", 1000.0, "orbiter-to-Earth downlink rate [kbit/s]", "positive"),
    "orbiter_buffer_capacity_kbit": Key(
        "float", "inf", 'orbiter store capacity [kbit], or "inf"', "positive", allow_inf=True
    ),
}

RANGING = {
    "interval_s": Key("float", 60.0, "time between ranging exchanges [s]", "positive"),
    "processing_delay_ms": Key("float", 0.0, "probe transponder delay d [ms]", "nonneg"),
    "processing_jitter_ms": Key("float", 0.0, "1-sigma Gaussian jitter of d [ms]", "nonneg"),
    "range_sigma_m": Key(
        "float",
        0.316,
        "1-sigma range noise [m] (seed 000's 'variance 0.1 m' is sigma^2 = 0.1 m^2)",
        "positive",
    ),
    "schedule": Key(
        "str",
        "round-robin",
        "which probes an exchange interrogates",
        choices=("round-robin", "simultaneous"),
    ),
    "time_tag": Key(
        "str",
        "midpoint",
        "epoch a range is tagged with",
        choices=("transmit", "midpoint", "receive"),
    ),
    "fix_method": Key(
        "str", "gauss-newton", "orbiter fix estimator", choices=("lls", "gauss-newton")
    ),
    "gn_iterations": Key("int", 0, "Gauss-Newton iterations (0: to convergence)", "nonneg"),
    "min_anchors": Key("int", 3, "probes needed for an orbiter fix", "positive"),
    "fix_window_s": Key(
        "float", 0.0, "ranges within this span form one fix (0: one interval)", "nonneg"
    ),
    "orbiter_fixes": Key("bool", True, "fix the orbiter from the probes' ranges"),
    "probe_fixes": Key("bool", True, "fix each probe from the ranges of each pass (known orbit)"),
    "probe_fix_downsample": Key(
        "int", 1, "use every k-th range of a pass for probe fixes", "positive"
    ),
}

PROPAGATION = {
    "method": Key(
        "str",
        "dop853",
        "integrator: Fortran DOP853 + quintic Hermite, or solve_ivp DOP853 + its dense output",
        choices=("dop853", "dop853-dense"),
    ),
    "rtol": Key("float", 1e-11, "integrator relative tolerance", "positive"),
    "escape_radius_a": Key("float", 200.0, "escape sphere radius in units of a", "positive"),
    "sample_step_s": Key(
        "float", 0.0, "step of the statistics sampling [s] (0: period/2000)", "nonneg"
    ),
}

OUTPUT = {
    "plots": Key("bool", True, "write PNG plots"),
}

TABLES: dict[str, dict[str, Key]] = {
    "body": BODY,
    "probe_layout": PROBE_LAYOUT,
    "visibility": VISIBILITY,
    "traffic": TRAFFIC,
    "relay": RELAY,
    "earth": EARTH,
    "ranging": RANGING,
    "propagation": PROPAGATION,
    "output": OUTPUT,
}
"""Plain tables of the scenario file, by name."""

ARRAYS: dict[str, dict[str, Key]] = {"orbiters": ORBITER, "probes": PROBE}
"""Arrays of tables (``[[orbiters]]``, ``[[probes]]``), by name."""


def all_key_paths() -> list[str]:
    """Every documented key as a dotted path (``body.gravity``, ``orbiters.name``, ...)."""
    out = list(TOP)
    for t, spec in {**TABLES, **ARRAYS}.items():
        out += [f"{t}.{k}" for k in spec]
    return out


INF = math.inf

__all__ = ["Key", "REQUIRED", "TOP", "TABLES", "ARRAYS", "DURATION_KEYS", "all_key_paths"]


def _default_text(key: Key) -> str:
    if key.default is REQUIRED:
        return "required"
    if key.default is None:
        return "—"
    if isinstance(key.default, bool):
        return str(key.default).lower()
    if isinstance(key.default, str):
        return f'"{key.default}"'
    return f"{key.default:g}" if isinstance(key.default, float) else str(key.default)


def keys_markdown() -> str:
    """A Markdown table of every key (for scenarios/README.md: ``relaysim keys``)."""
    rows = ["| key | type | default | meaning |", "| --- | --- | --- | --- |"]
    sections = [("", TOP)] + [(f"{t}.", s) for t, s in TABLES.items()]
    sections += [(f"{t}[].", s) for t, s in ARRAYS.items()]
    for prefix, spec in sections:
        for name, key in spec.items():
            kind = key.kind if not key.choices else " \\| ".join(key.choices)
            doc = key.doc.replace("|", "\\|")
            rows.append(f"| `{prefix}{name}` | {kind} | {_default_text(key)} | {doc} |")
    return "\n".join(rows) + "\n"
