"""Load and validate scenario TOML files into :class:`~relaysim.scenario.model.Scenario`.

Every problem is collected (not just the first) as ``"<file>: <key.path>: <message>"``;
:class:`ScenarioError` carries them all. Units are converted here and nowhere else.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping
from typing import IO, Any

import numpy as np

from ..physics.body import CATALOGUE, Ellipsoid
from ..physics.propagate import normalized_to_si, osculating_period_s
from .keys import ARRAYS, DURATION_KEYS, REQUIRED, TABLES, TOP, Key, all_key_paths
from .model import (
    EarthSpec,
    OrbiterSpec,
    ProbeSpec,
    PropagationSpec,
    RangingSpec,
    RelaySpec,
    Scenario,
    TrafficSpec,
)
from .overrides import apply_overrides, set_path


class ScenarioError(Exception):
    """Bad scenario input; ``problems`` holds one message per problem, each naming its key."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class _Problems(list):
    def __init__(self, source: str):
        super().__init__()
        self.source = source

    def add(self, key: str, message: str) -> None:
        self.append(f"{self.source}: {key}: {message}")


def _did_you_mean(key: str, table: str | None, valid: list[str]) -> str:
    near = difflib.get_close_matches(key, valid, n=1, cutoff=0.6)
    if near:
        return f" (did you mean {near[0]!r}?)"
    leaf = key.split(".")[-1]
    elsewhere = [p for p in all_key_paths() if p.split(".")[-1] == leaf]
    if elsewhere:
        return f" (did you mean {elsewhere[0]!r}?)"
    return ""


def _convert(path: str, key: Key, value: Any, problems: _Problems) -> Any:
    kind = key.kind
    if kind == "str":
        if not isinstance(value, str):
            problems.add(path, f"expected a string, got {value!r}")
            return None
        if key.choices and value not in key.choices:
            problems.add(path, f"unknown value {value!r}; valid: {', '.join(key.choices)}")
            return None
        return value
    if kind == "bool":
        if not isinstance(value, bool):
            problems.add(path, f"expected true or false, got {value!r}")
            return None
        return value
    if kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            problems.add(path, f"expected an integer, got {value!r}")
            return None
        return _check(path, key, value, problems)
    if kind.startswith("float") and kind != "float":
        n = int(kind[5:])
        if not isinstance(value, list) or len(value) != n:
            problems.add(path, f"expected a list of {n} numbers, got {value!r}")
            return None
        out = [_scalar(f"{path}[{i}]", key, v, problems) for i, v in enumerate(value)]
        return None if any(v is None for v in out) else out
    return _scalar(path, key, value, problems)


def _scalar(path: str, key: Key, value: Any, problems: _Problems) -> Any:
    if key.auto_ok and value == "auto":
        return "auto"
    if isinstance(value, str) and value.strip().lower() in ("inf", "+inf", "infinity"):
        value = math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ' or "auto"' if key.auto_ok else (' or "inf"' if key.allow_inf else "")
        problems.add(path, f"expected a number{hint}, got {value!r}")
        return None
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not key.allow_inf):
        problems.add(path, f"expected a finite number, got {value!r}")
        return None
    return _check(path, key, value, problems)


_CHECKS = {
    "positive": (lambda v: v > 0, "must be > 0"),
    "nonneg": (lambda v: v >= 0, "must be >= 0"),
    "fraction": (lambda v: 0 <= v <= 1, "must be in [0, 1]"),
    "lat": (lambda v: -90 <= v <= 90, "latitude must be in [-90, 90] deg"),
    "lon": (lambda v: -360 <= v <= 360, "longitude must be in [-360, 360] deg"),
    "mask": (lambda v: 0 <= v < 90, "elevation mask must be in [0, 90) deg"),
}


def _check(path: str, key: Key, value: Any, problems: _Problems) -> Any:
    if key.check is None:
        return value
    ok, msg = _CHECKS[key.check]
    if not ok(value):
        problems.add(path, f"{msg}, got {value!r}")
        return None
    return value


def _table(
    raw: Any, spec: dict[str, Key], where: str, problems: _Problems, required: bool = True
) -> dict[str, Any]:
    """Validate one table; returns key -> converted value (defaults filled, None if bad)."""
    prefix = f"{where}." if where else ""
    if not isinstance(raw, dict):
        problems.add(where, f"expected a table, got {raw!r}")
        raw = {}
    out: dict[str, Any] = {}
    for k in raw:
        if k not in spec and not (where == "" and (k in TABLES or k in ARRAYS)):
            valid = list(spec) + (list(TABLES) + list(ARRAYS) if where == "" else [])
            problems.add(prefix + k, "unknown key" + _did_you_mean(k, where, valid))
    for k, key in spec.items():
        if k in raw:
            out[k] = _convert(prefix + k, key, raw[k], problems)
        elif key.default is REQUIRED:
            if required:
                problems.add(prefix + k, "missing required key")
            out[k] = None
        else:
            out[k] = key.default if key.default != "inf" else math.inf
    return out


def load_scenario(
    fh: IO[bytes],
    source: str = "<scenario>",
    sets: list[str] | None = None,
    values: Mapping[str, Any] | None = None,
) -> Scenario:
    """Parse, override and validate an open binary TOML file.

    ``sets`` are ``key.path=value`` strings (``--set``); ``values`` maps key paths to
    already-parsed values (sweep points). Both are applied before validation.
    """
    problems = _Problems(source)
    try:
        raw = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError([f"{source}: not valid TOML: {exc}"]) from None
    for path, msg in apply_overrides(raw, sets or []):
        problems.add(path, msg)
    for path, value in (values or {}).items():
        err = set_path(raw, path, value)
        if err:
            problems.add(path, err)
    if problems:
        raise ScenarioError(problems)
    scenario = _build(raw, source, problems)
    if problems:
        raise ScenarioError(problems)
    return scenario


def load_scenario_path(path: str, sets: list[str] | None = None) -> Scenario:
    """Open ``path`` and :func:`load_scenario` it; a missing file is a ScenarioError."""
    try:
        with open(path, "rb") as fh:
            return load_scenario(fh, str(path), sets)
    except OSError as exc:
        raise ScenarioError([f"{path}: cannot read the scenario file: {exc.strerror}"]) from None


def _build(raw: dict, source: str, problems: _Problems) -> Scenario | None:
    top = _table(raw, TOP, "", problems)
    tables = {}
    for name, spec in TABLES.items():
        if name == "body":
            continue
        tables[name] = _table(raw.get(name, {}), spec, name, problems, required=name in raw)
    body, gravity = _body(raw.get("body"), problems)
    prop = tables["propagation"]
    orbiters = _orbiters(raw.get("orbiters"), body, prop["escape_radius_a"], problems)
    probes, layout = _probes(
        raw, tables["probe_layout"] if "probe_layout" in raw else None, top["seed"], body, problems
    )

    given = [k for k in DURATION_KEYS if k in raw]
    duration_s = period_s = None
    if len(given) != 1:
        problems.add(
            "duration_orbits",
            "give exactly one of duration_orbits, duration_days, "
            f"duration_s (got {', '.join(given) or 'none'})",
        )
    if body is not None and orbiters:
        try:
            period_s = osculating_period_s(orbiters[0].state0_array, body)
        except ValueError as exc:
            if given == ["duration_orbits"]:
                problems.add("duration_orbits", str(exc))
    if len(given) == 1 and top[given[0]] is not None:
        value = top[given[0]]
        if given[0] == "duration_orbits":
            duration_s = value * period_s if period_s else None
        else:
            duration_s = value * (86400.0 if given[0] == "duration_days" else 1.0)
    if problems:
        return None

    tr, rl, ea = tables["traffic"], tables["relay"], tables["earth"]
    rg = tables["ranging"]
    if "ranging" in raw and rg["min_anchors"] < 3:
        problems.add(
            "ranging.min_anchors", f"a 3-D fix needs at least 3 anchors, got {rg['min_anchors']}"
        )
        return None
    send = tr["send_rate_kbps"]
    return Scenario(
        name=top["name"] or _stem(source),
        source=source,
        description=top["description"],
        seed=top["seed"],
        duration_s=float(duration_s),
        duration_key=given[0],
        duration_value=float(top[given[0]]),
        period_s=period_s,
        body=body,
        gravity=gravity,
        orbiters=tuple(orbiters),
        probes=tuple(probes),
        probe_layout=layout,
        elevation_mask_rad=math.radians(tables["visibility"]["elevation_mask_deg"]),
        traffic=TrafficSpec(
            data_rate_bps=tr["data_rate_kbps"] * 1e3,
            alpha=tr["alpha"],
            send_rate_bps=None if send == "auto" else send * 1e3,
            buffer_capacity_bits=tr["buffer_capacity_kbit"] * 1e3,
            drop_policy=tr["drop_policy"],
            fidelity=tr["fidelity"],
            bundle_bits=tr["bundle_kbit"] * 1e3,
        ),
        relay=RelaySpec(rl["link_rate_kbps"] * 1e3, rl["matrix"], rl["scheduling"]),
        earth=EarthSpec(ea["link_rate_kbps"] * 1e3, ea["orbiter_buffer_capacity_kbit"] * 1e3),
        ranging=None
        if "ranging" not in raw
        else RangingSpec(
            interval_s=rg["interval_s"],
            processing_delay_s=rg["processing_delay_ms"] * 1e-3,
            processing_jitter_s=rg["processing_jitter_ms"] * 1e-3,
            range_sigma_m=rg["range_sigma_m"],
            schedule=rg["schedule"],
            time_tag=rg["time_tag"],
            fix_method=rg["fix_method"],
            gn_iterations=rg["gn_iterations"],
            min_anchors=rg["min_anchors"],
            fix_window_s=rg["fix_window_s"],
            probe_fix_downsample=rg["probe_fix_downsample"],
            orbiter_fixes=rg["orbiter_fixes"],
            probe_fixes=rg["probe_fixes"],
        ),
        propagation=PropagationSpec(
            prop["rtol"], prop["escape_radius_a"], prop["sample_step_s"], prop["method"]
        ),
        plots=tables["output"]["plots"],
    )


def _stem(source: str) -> str:
    base = source.replace("\\", "/").rsplit("/", 1)[-1]
    return base[:-5] if base.endswith(".toml") else base


def _body(raw: Any, problems: _Problems) -> tuple[Ellipsoid | None, str]:
    """The body (None if invalid) and the gravity model name."""
    if raw is None:
        problems.add("body", "missing required table [body]")
        return None, "c20c22"
    if not isinstance(raw, dict):
        problems.add("body", f"expected a table, got {raw!r}")
        return None, "c20c22"
    spec = TABLES["body"]
    cat_name = raw.get("catalogue")
    base = None
    if cat_name is not None:
        if cat_name not in CATALOGUE:
            problems.add(
                "body.catalogue", f"unknown body {cat_name!r}; valid: {', '.join(CATALOGUE)}"
            )
            return None, "c20c22"
        base = CATALOGUE[cat_name]
    vals = _table(raw, spec, "body", problems, required=base is None)
    gravity = vals["gravity"] or "c20c22"
    if any(vals[k] is None and k in raw for k in spec):
        return None, gravity
    if base is None and any(
        vals[k] is None for k in ("semi_axes_km", "density_g_cm3", "spin_period_h")
    ):
        return None, gravity
    axes = vals["semi_axes_km"]
    a, b, c = (np.array(axes) * 1e3) if axes else (base.a_m, base.b_m, base.c_m)
    if not a >= b >= c:
        problems.add(
            "body.semi_axes_km",
            f"semi-axes must be ordered a >= b >= c (spin about the shortest), got {axes}",
        )
        return None, gravity
    rho = vals["density_g_cm3"] * 1e3 if vals["density_g_cm3"] else base.density_kg_m3
    per = vals["spin_period_h"] * 3600.0 if vals["spin_period_h"] else base.spin_period_s
    return Ellipsoid(
        cat_name or "body", float(a), float(b), float(c), float(rho), float(per)
    ), gravity


def _orbiters(
    raw: Any, body: Ellipsoid | None, escape_a: float | None, problems: _Problems
) -> list[OrbiterSpec]:
    if raw is None:
        problems.add("orbiters", "missing required array [[orbiters]]")
        return []
    if not isinstance(raw, list) or not raw:
        problems.add("orbiters", "expected one or more [[orbiters]] tables")
        return []
    out, seen = [], set()
    for i, item in enumerate(raw):
        where = f"orbiters.{i}"
        vals = _table(item, ARRAYS["orbiters"], where, problems)
        name = vals["name"]
        if name in seen:
            problems.add(f"{where}.name", f"duplicate orbiter name {name!r}")
        seen.add(name)
        has_n = isinstance(item, dict) and "state_normalized" in item
        has_pv = isinstance(item, dict) and ("position_km" in item or "velocity_m_s" in item)
        if has_n == has_pv:
            problems.add(where, "give either state_normalized or position_km + velocity_m_s")
            continue
        if has_pv and (vals["position_km"] is None or vals["velocity_m_s"] is None):
            if isinstance(item, dict) and ("position_km" not in item or "velocity_m_s" not in item):
                problems.add(where, "position_km and velocity_m_s go together")
            continue
        if body is None or (has_n and vals["state_normalized"] is None):
            continue
        if has_n:
            state = normalized_to_si(vals["state_normalized"], body)
            key = f"{where}.state_normalized"
        else:
            state = np.concatenate([np.array(vals["position_km"]) * 1e3, vals["velocity_m_s"]])
            key = f"{where}.position_km"
        if body.shape_function(state[:3]) <= 0.0:
            problems.add(
                key,
                f"initial position {np.round(state[:3] / 1e3, 3).tolist()} km is inside the body",
            )
            continue
        if escape_a and np.linalg.norm(state[:3]) >= escape_a * body.a_m:
            problems.add(key, f"initial position is outside the escape sphere ({escape_a} a)")
            continue
        out.append(OrbiterSpec(name, tuple(float(v) for v in state)))
    return out


def _probes(
    raw: dict, layout: dict | None, seed: int | None, body: Ellipsoid | None, problems: _Problems
) -> tuple[list[ProbeSpec], dict | None]:
    out: list[ProbeSpec] = []
    items = raw.get("probes", [])
    if not isinstance(items, list):
        problems.add("probes", "expected [[probes]] tables")
        items = []
    for i, item in enumerate(items):
        vals = _table(item, ARRAYS["probes"], f"probes.{i}", problems)
        if None not in (vals["name"], vals["lat_deg"], vals["lon_deg"]):
            out.append(
                ProbeSpec(
                    vals["name"], math.radians(vals["lat_deg"]), math.radians(vals["lon_deg"])
                )
            )
    if layout is not None and layout["latitudes_deg"] is not None and body is not None:
        from ..physics.surface import paper_layout

        lseed = layout["seed"] if layout["seed"] is not None else (seed or 0)
        names = [f"{layout['name_prefix']}{k + 1}" for k in range(6)]
        sites = paper_layout(
            body, np.radians(layout["latitudes_deg"]), np.random.default_rng(lseed), names
        )
        out += [ProbeSpec(s.name, float(s.lat_rad), float(s.lon_rad)) for s in sites]
    if not items and layout is None:
        problems.add("probes", "no probes: give [[probes]] tables or a [probe_layout] table")
    names = [p.name for p in out]
    for n in {n for n in names if names.count(n) > 1}:
        problems.add("probes", f"duplicate probe name {n!r}")
    return out, layout


__all__ = ["ScenarioError", "load_scenario", "load_scenario_path"]
