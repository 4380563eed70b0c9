"""Load and validate scenario TOML files into :class:`~relaysim.scenario.model.Scenario`.

Every problem is collected (not just the first) as ``"<file>: <key.path>: <message>"``;
:class:`ScenarioError` carries them all. Units are converted here and nowhere else.
Validation ends with the cost estimate (:mod:`relaysim.scenario.cost`): a scenario that
could not run in minutes and a few GB is refused here, before any work.
"""

from __future__ import annotations

import codecs
import dataclasses
import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import IO, Any

from ..estimation.navigation_config import NavigationConfig
from ..network.ranging import RangingConfig
from ..output.tables import parquet_available
from ..physics.propagate import osculating_period_s
from ..physics.sun import AU_M, SunEphemeris
from .cost import cost_problems, estimate_cost
from .keys import (
    DURATION_KEYS,
    DURATION_MAX_S,
    TABLES,
    TOP,
)
from .model import (
    EarthSpec,
    PropagationSpec,
    RelaySpec,
    Scenario,
    SunSpec,
    TrafficSpec,
)
from .names import scenario_name_problem
from .nodes import body_from_table, check_unique_nodes, orbiters_from_tables, probes_from_tables
from .overrides import apply_overrides, set_path
from .values import Problems, show, table


class ScenarioError(Exception):
    """Bad scenario input (exit status 2).

    Parameters
    ----------
    problems : list of str
        One message per problem, each ``"<file>: <key.path>: <message>"``; kept as
        ``problems``, joined by newlines as the exception's text.
    """

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


def _parse(data: bytes | str, source: str) -> dict:
    """The TOML document in ``data``; undecodable, empty or malformed input -> ScenarioError.

    A leading UTF-8 byte-order mark is skipped (editors write one; TOML is UTF-8 anyway).
    """
    if isinstance(data, bytes):
        skip = len(codecs.BOM_UTF8) if data.startswith(codecs.BOM_UTF8) else 0
        try:
            text = data[skip:].decode("utf-8")
        except UnicodeDecodeError as exc:
            at = exc.start + skip
            raise ScenarioError(
                [f"{source}: not UTF-8 (byte 0x{data[at]:02x} at offset {at}); save it as UTF-8"]
            ) from None
    else:
        text = data.removeprefix("\ufeff")
    if not text.strip():
        raise ScenarioError([f"{source}: the file is empty (a scenario needs [body], ...)"])
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError([f"{source}: not valid TOML: {exc}"]) from None
    except RecursionError:
        raise ScenarioError([f"{source}: not valid TOML: nested too deeply"]) from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits
        raise ScenarioError([f"{source}: not valid TOML: {exc}"]) from None
    if not raw:
        raise ScenarioError([f"{source}: the file has no keys (a scenario needs [body], ...)"])
    return raw


def load_scenario(
    fh: IO[bytes],
    source: str = "<scenario>",
    sets: list[str] | None = None,
    values: Mapping[str, Any] | None = None,
) -> Scenario:
    """Parse, override and validate an open binary TOML file.

    Parameters
    ----------
    fh : binary file
        The TOML file, UTF-8 (a byte-order mark is skipped).
    source : str, default "<scenario>"
        The file's name in messages; its stem is the default scenario name.
    sets : list of str, optional
        ``key.path=value`` strings (``--set``), applied first.
    values : mapping of str to Any, optional
        Key paths -> already-parsed values (sweep points), applied after ``sets``.

    Returns
    -------
    Scenario
        Validated, in SI units, carrying its
        :class:`~relaysim.scenario.cost.CostEstimate` (``cost``).

    Raises
    ------
    ScenarioError
        With every problem: undecodable, empty or malformed TOML, a bad override, a bad
        or missing key, a run that would cost too much.
    """
    problems = Problems(source)
    raw = _parse(fh.read(), source)
    durations = [k for k in DURATION_KEYS if k in raw]  # the file's own
    try:
        for path, msg in apply_overrides(raw, sets or []):
            problems.add(path, msg)
        for path, value in (values or {}).items():
            err = set_path(raw, path, value)
            if err:
                problems.add(path, err)
        if problems:
            raise ScenarioError(problems)
        _override_duration(raw, durations, [*_set_paths(sets or []), *(values or {})])
        scenario = _build(raw, source, problems)
    except RecursionError:  # a hostile override nested beyond Python's stack
        raise ScenarioError([f"{source}: a value is nested too deeply"]) from None
    if problems:
        raise ScenarioError(problems)
    return scenario


def load_scenario_path(path: str, sets: list[str] | None = None) -> Scenario:
    """Open ``path`` and :func:`load_scenario` it; a missing file is a ScenarioError.

    Parameters
    ----------
    path : str
        The scenario TOML file.
    sets : list of str, optional
        ``key.path=value`` overrides.

    Returns
    -------
    Scenario
        The validated scenario.

    Raises
    ------
    ScenarioError
        If the file cannot be read or does not validate.
    """
    try:
        with open(path, "rb") as fh:
            return load_scenario(fh, str(path), sets)
    except OSError as exc:
        raise ScenarioError([f"{path}: cannot read the scenario file: {exc.strerror}"]) from None


def _build(raw: dict, source: str, problems: Problems) -> Scenario | None:
    top = table(raw, TOP, "", problems)
    tables = {}
    for name, spec in TABLES.items():
        if name == "body":
            continue
        tables[name] = table(raw.get(name, {}), spec, name, problems, required=name in raw)
    base_dir = str(Path(source).parent) if source and Path(source).exists() else None
    body, gravity, field = body_from_table(raw.get("body"), problems, base_dir)
    prop = tables["propagation"]
    nodes: list[tuple[str, str]] = []  # (key path, name) of every node named in the file
    orbiters = orbiters_from_tables(
        raw.get("orbiters"), body, prop["escape_radius_a"], problems, nodes
    )
    layout = tables["probe_layout"] if "probe_layout" in raw else None
    probes = probes_from_tables(raw, layout, top["seed"], body, problems, nodes)
    check_unique_nodes(nodes, problems)
    name = _scenario_name(top["name"], "name" in raw, source, problems)
    duration_key, duration_s, period_s = _duration(raw, top, body, orbiters, problems)
    rg = tables["ranging"]
    if "ranging" in raw and rg["orbiter_fixes"] and (rg["min_anchors"] or 0) > len(probes):
        problems.add(
            "ranging.min_anchors",
            f"an orbiter fix needs {rg['min_anchors']} anchors but the scenario has "
            f"{len(probes)} probe(s); lower it or set ranging.orbiter_fixes = false",
        )
    _check_delay_offset(raw, rg, problems)
    navigation = _navigation(raw, tables["navigation"], top["seed"], problems)
    sun = _sun(raw, tables, problems)
    if navigation is not None and navigation.dsn and (sun is None or sun.ephemeris.fixed_m):
        key = "dsn_range_sigma_m" if navigation.dsn_range_sigma_m > 0 else "dsn_doppler_sigma_mm_s"
        problems.add(
            f"navigation.{key}",
            "DSN tracking needs Earth's position relative to the body: give the body's "
            "heliocentric orbit, [sun] a_au (not distance_km)",
        )
    if tables["output"]["format"] == "parquet" and not parquet_available():
        problems.add(
            "output.format",
            "parquet needs pyarrow, which is not installed (pip install 'relaysim[parquet]'); "
            'or use format = "csv"',
        )
    if problems:
        return None
    duration = (duration_key, float(duration_s), float(top[duration_key]), period_s)
    sc = _assemble(raw, top, tables, (source, name), duration, body, gravity, orbiters, probes)
    sc = dataclasses.replace(sc, field=field, sun=sun, navigation=navigation)
    est = estimate_cost(sc)
    for key, message in cost_problems(sc, est):
        problems.add(key, message)
    return None if problems else dataclasses.replace(sc, cost=est)


def _set_paths(sets: list[str]) -> list[str]:
    """The key paths of ``key.path=value`` overrides."""
    return [item.split("=", 1)[0].strip() for item in sets if "=" in item]


def _override_duration(raw: dict, in_file: list[str], overridden: list[str]) -> None:
    """An override of a duration key replaces the file's duration key (``raw``, in place):
    ``--set duration_orbits=5`` runs a ``duration_days`` scenario for 5 orbits."""
    if any(k in DURATION_KEYS for k in overridden):
        for k in in_file:
            if k not in overridden:
                raw.pop(k, None)


def _check_delay_offset(raw, rg, problems: Problems) -> None:
    """The probes' true delay, d + offset, must not be negative."""
    d_ms, offset_us = rg["processing_delay_ms"], rg["processing_delay_offset_us"]
    if "ranging" not in raw or d_ms is None or offset_us is None:
        return
    if not d_ms * 1e-3 + offset_us * 1e-6 >= 0.0:  # as RangingConfig checks it, in s
        problems.add(
            "ranging.processing_delay_offset_us",
            f"the true delay d + offset must be >= 0: d = {d_ms * 1e3:g} us "
            f"(processing_delay_ms), offset {offset_us:g} us",
        )


def _navigation(raw, nv, seed, problems: Problems) -> NavigationConfig | None:
    """The navigation filter from [navigation] (None without it), seeded by the scenario's
    seed; it needs the relay's ranges, [ranging]. Probe positions are estimable with any
    number of probes: what one or two cannot observe is the filter's report to give."""
    if "navigation" not in raw or not isinstance(raw["navigation"], dict):
        return None  # (not a table: already a problem)
    if "ranging" not in raw:
        problems.add("navigation", "navigation needs the relay's ranges: add [ranging]")
        return None
    if seed is None or any(v is None for v in nv.values()):
        return None  # already a problem
    return NavigationConfig(
        filter=nv["filter"],
        frame=nv["frame"],
        estimate=nv["estimate"],
        process_noise_psd_m2_s3=nv["process_noise_psd_m2_s3"],
        a_priori_position_sigma_m=nv["a_priori_position_sigma_m"],
        a_priori_velocity_sigma_m_s=nv["a_priori_velocity_sigma_m_s"],
        a_priori_probe_sigma_m=nv["a_priori_probe_sigma_m"],
        a_priori_mu_sigma=nv["a_priori_mu_sigma"],
        a_priori_delay_sigma_s=nv["a_priori_delay_sigma_us"] * 1e-6,
        a_priori_bias_sigma_m=nv["a_priori_bias_sigma_m"],
        gate_probability=nv["gate_probability"] or None,  # 0: no gate
        ekf_iterations=nv["ekf_iterations"],
        ekf_second_order=nv["ekf_second_order"],
        ukf_alpha=nv["ukf_alpha"],
        dsn_range_sigma_m=nv["dsn_range_sigma_m"],
        dsn_doppler_sigma_m_s=nv["dsn_doppler_sigma_mm_s"] * 1e-3,
        dsn_interval_s=nv["dsn_interval_s"],
        dsn_pass_h=nv["dsn_pass_h"],
        epoch_jd_tdb=nv["epoch_jd_tdb"],
        optical_sigma_rad=nv["optical_sigma_urad"] * 1e-6,
        optical_interval_s=nv["optical_interval_h"] * 3600.0,
        seed=seed,
    )


def _sun(raw, tables, problems: Problems) -> SunSpec | None:
    """The Sun from [sun] and [srp] (None without them); problems for what does not fit:
    both or neither of distance_km and a_au, [srp] without [sun]."""
    if "srp" in raw and "sun" not in raw:
        problems.add("srp", "radiation pressure needs the Sun: add a [sun] table")
        return None
    if "sun" not in raw or not isinstance(raw["sun"], dict):
        return None  # (not a table: already a problem)
    if "srp" in raw and not isinstance(raw["srp"], dict):
        return None
    sn = tables["sun"]
    given = [k for k in ("distance_km", "a_au") if k in raw["sun"]]
    if len(given) != 1:
        problems.add(
            "sun.distance_km", "give the Sun's distance_km or the body's a_au (one of them)"
        )
        return None
    if sn[given[0]] is None:
        return None
    if given == ["distance_km"]:
        extra = [k for k in ("e", "i_deg", "raan_deg", "argp_deg", "m0_deg") if k in raw["sun"]]
        if extra:
            problems.add(f"sun.{extra[0]}", "orbital elements only with a_au (not distance_km)")
            return None
        eph = SunEphemeris.fixed(sn["distance_km"] * 1e3)
    else:
        rad = math.radians
        eph = SunEphemeris(sn["a_au"] * AU_M, sn["e"], rad(sn["i_deg"]), rad(sn["raan_deg"]),
                           rad(sn["argp_deg"]), rad(sn["m0_deg"]))  # fmt: skip
    sr = tables["srp"] if "srp" in raw else None
    if sr is not None and (sr["area_m2"] is None or sr["mass_kg"] is None):
        return None
    return SunSpec(
        eph,
        third_body=bool(sn["third_body"]),
        srp_area_m2=sr["area_m2"] if sr else None,
        srp_mass_kg=sr["mass_kg"] if sr else None,
        srp_cr=sr["cr"] if sr else 1.0,
        srp_shadow=bool(sr["shadow"]) if sr else True,
    )


def _scenario_name(given: str | None, in_file: bool, source: str, problems: Problems) -> str:
    """The scenario name: as given (already checked), or the file stem if it is a name."""
    if in_file:
        return given or ""
    stem = _stem(source)
    why = scenario_name_problem(stem)
    if why:
        problems.add(
            "name", f"the default name from the file name, {show(stem)}, {why}; set name = ..."
        )
    return stem


def _duration(raw, top, body, orbiters, problems) -> tuple[str, float | None, float | None]:
    """(duration key, duration [s], first orbiter's osculating period [s] or None)."""
    given = [k for k in DURATION_KEYS if k in raw]
    duration_s = period_s = None
    if len(given) != 1:
        problems.add(
            "duration_orbits",
            "give exactly one of duration_orbits, duration_days, "
            f"duration_s (got {', '.join(given) or 'none'})",
        )
        return "duration_orbits", None, None
    if body is not None and orbiters:
        try:
            period_s = osculating_period_s(orbiters[0].state0_array, body)
        except (ValueError, OverflowError) as exc:
            if given == ["duration_orbits"]:
                problems.add("duration_orbits", str(exc))
    value = top[given[0]]
    if value is None:
        return given[0], None, period_s
    if given[0] == "duration_orbits":
        duration_s = value * period_s if period_s else None
        if duration_s is not None and not duration_s <= DURATION_MAX_S:
            problems.add(
                "duration_orbits",
                f"{value:g} orbits of {period_s:.4g} s are {duration_s:.4g} s, beyond the "
                f"longest run of {DURATION_MAX_S:.3g} s (about 100 years)",
            )
    else:
        duration_s = value * (86400.0 if given[0] == "duration_days" else 1.0)
    return given[0], duration_s, period_s


def _assemble(raw, top, tables, source_name, duration, body, gravity, orbiters, probes):
    """The Scenario from validated, converted values; ``duration`` is (key, duration [s],
    the value given, the first orbiter's period [s] or None)."""
    tr, rl, ea = tables["traffic"], tables["relay"], tables["earth"]
    rg, prop = tables["ranging"], tables["propagation"]
    send = tr["send_rate_kbps"]
    duration_key, duration_s, duration_value, period_s = duration
    return Scenario(
        name=source_name[1],
        source=source_name[0],
        description=top["description"],
        seed=top["seed"],
        duration_s=duration_s,
        duration_key=duration_key,
        duration_value=duration_value,
        period_s=period_s,
        body=body,
        gravity=gravity,
        orbiters=tuple(orbiters),
        probes=tuple(probes),
        probe_layout=tables["probe_layout"] if "probe_layout" in raw else None,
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
        else RangingConfig(
            interval_s=rg["interval_s"],
            processing_delay_s=rg["processing_delay_ms"] * 1e-3,
            processing_jitter_s=rg["processing_jitter_ms"] * 1e-3,
            processing_delay_offset_s=rg["processing_delay_offset_us"] * 1e-6,
            range_sigma_m=rg["range_sigma_m"],
            schedule=rg["schedule"],
            time_tag=rg["time_tag"],
            fix_method=rg["fix_method"],
            gn_iterations=rg["gn_iterations"] or None,  # 0: to convergence
            min_anchors=rg["min_anchors"],
            fix_window_s=rg["fix_window_s"] or None,  # 0: the schedule's default
            probe_fix_downsample=rg["probe_fix_downsample"],
            orbiter_fixes=rg["orbiter_fixes"],
            probe_fixes=rg["probe_fixes"],
        ),
        propagation=PropagationSpec(
            prop["rtol"],
            prop["escape_radius_a"],
            prop["sample_step_s"],
            prop["method"],
            prop["frame"],
        ),
        plots=tables["output"]["plots"],
        table_format=tables["output"]["format"],
        compare_gravity=tables["output"]["compare_gravity"],
    )


def _stem(source: str) -> str:
    base = source.replace("\\", "/").rsplit("/", 1)[-1]
    return base[:-5] if base.endswith(".toml") else base


__all__ = ["ScenarioError", "load_scenario", "load_scenario_path"]
