"""The [body], [[orbiters]], [[probes]] and [probe_layout] sections of a scenario file:
each checked key by key (problems collected, never raised) and built into its spec."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..physics.body import Ellipsoid
from ..physics.constants import G_M3_KG_S2
from ..physics.fields import REAL_FIELD_MODELS, FieldSource, inspect_source
from ..physics.polyhedron import MeshError
from ..physics.propagate import normalized_to_si
from ..physics.real_bodies import BODIES, REAL_BODIES, bundled_file
from .keys import ARRAYS, TABLES
from .model import OrbiterSpec, ProbeSpec
from .names import node_name_problem
from .values import Problems, show, table

FLATTEST_C_OVER_A = 0.01
"""Smallest c/a of a body (a thinner ellipsoid is a plate, not a small body)."""


def body_from_table(
    raw: Any, problems: Problems, base_dir: str | None = None
) -> tuple[Ellipsoid | None, str, FieldSource | None]:
    """The body (None if invalid), the gravity model name and, for a real field, its source.

    Parameters
    ----------
    raw : Any
        The raw [body] table (None: missing).
    problems : Problems
        Gets one message per problem (missing table, bad key, unordered or too flat
        semi-axes, density and GM both or neither, a field file that cannot be used).
    base_dir : str, optional
        The scenario file's directory (field files are relative to it; None: the
        current directory).

    Returns
    -------
    body : Ellipsoid or None
        SI units; a catalogue body with the given keys overriding it. With gm_m3_s2 (or a
        harmonics file's GM) the density is the one that gives that GM.
    gravity : str
        The gravity model name (default "c20c22").
    field : FieldSource or None
        The inspected source of a "harmonics" or "polyhedron" field.
    """
    if raw is None:
        problems.add("body", "missing required table [body]")
        return None, "c20c22", None
    if not isinstance(raw, dict):
        problems.add("body", f"expected a table, got {show(raw)}")
        return None, "c20c22", None
    spec = TABLES["body"]
    vals = table(raw, spec, "body", problems, required="catalogue" not in raw)
    real = REAL_BODIES.get(vals["catalogue"])
    gravity = vals["gravity"] or "c20c22"
    if real is not None and "gravity" not in raw:
        gravity = real.gravity
    if any(vals[k] is None and k in raw for k in spec):
        return None, gravity, None
    field = _field_source(vals, gravity, raw, problems, base_dir, real)
    if field is False:
        return None, gravity, None
    base = BODIES.get(vals["catalogue"]) if vals["catalogue"] else None
    file_gm = field.file_gm_m3_s2 if field is not None else None
    if "density_g_cm3" in raw and "gm_m3_s2" in raw:
        problems.add("body.gm_m3_s2", "give density_g_cm3 or gm_m3_s2, not both")
        return None, gravity, None
    has_mass = "density_g_cm3" in raw or "gm_m3_s2" in raw or file_gm is not None
    if base is None and not has_mass:
        problems.add("body.density_g_cm3", "missing required key (or give body.gm_m3_s2)")
    if base is None and any(vals[k] is None for k in ("semi_axes_km", "spin_period_h")):
        return None, gravity, None
    if base is None and not has_mass:
        return None, gravity, None
    axes = vals["semi_axes_km"]
    a, b, c = (np.array(axes) * 1e3) if axes else (base.a_m, base.b_m, base.c_m)
    if not a >= b >= c:
        problems.add(
            "body.semi_axes_km",
            f"semi-axes must be ordered a >= b >= c (spin about the shortest), got {axes}",
        )
        return None, gravity, None
    if c < FLATTEST_C_OVER_A * a:
        problems.add(
            "body.semi_axes_km",
            f"c/a = {c / a:.3g} is flatter than {FLATTEST_C_OVER_A:g} (a plate, not a body)",
        )
        return None, gravity, None
    gm = vals["gm_m3_s2"]
    if gm is not None and file_gm is not None and abs(gm - file_gm) > 1e-9 * file_gm:
        problems.add(
            "body.gm_m3_s2",
            f"{gm:g} differs from the GM {file_gm:g} of {vals['harmonics_file']}; omit it "
            "(the file's is used)",
        )
        return None, gravity, None
    gm = gm if gm is not None else (file_gm if "density_g_cm3" not in raw else None)
    volume = 4.0 / 3.0 * math.pi * a * b * c
    if gm is not None:
        rho = gm / (G_M3_KG_S2 * volume)
    else:
        rho = vals["density_g_cm3"] * 1e3 if vals["density_g_cm3"] else base.density_kg_m3
    per = vals["spin_period_h"] * 3600.0 if vals["spin_period_h"] else base.spin_period_s
    body = Ellipsoid(
        vals["catalogue"] or "body", float(a), float(b), float(c), float(rho), float(per)
    )
    return body, gravity, field


def _field_source(vals, gravity, raw, problems, base_dir, real) -> FieldSource | None | bool:
    """The inspected FieldSource of a real field; None for the ellipsoid models; False if
    a problem was reported. A real catalogue body (``real``, a RealBody or None) gives
    its bundled file and degree when the scenario names no file."""
    files = {k: vals[k] for k in ("shape_file", "harmonics_file") if vals[k] is not None}
    if real is not None and not files and gravity in REAL_FIELD_MODELS:
        vals = dict(vals)
        for k in ("shape_file", "harmonics_file"):
            name = getattr(real, k)
            if name is not None and (k == "shape_file" or gravity == "harmonics"):
                files[k] = vals[k] = bundled_file(name)
        if "harmonics_degree" not in raw and "harmonics_file" not in files:
            vals["harmonics_degree"] = real.harmonics_degree
    if gravity not in REAL_FIELD_MODELS:
        for k in (*files, *(["harmonics_degree"] if "harmonics_degree" in raw else [])):
            problems.add(
                f"body.{k}", f'only with gravity = "harmonics" or "polyhedron" (got "{gravity}")'
            )
        return False if files or "harmonics_degree" in raw else None
    if gravity == "polyhedron" and "shape_file" not in files:
        problems.add("body.shape_file", 'missing: gravity = "polyhedron" needs a mesh')
        return False
    if gravity == "polyhedron" and "harmonics_file" in files:
        problems.add("body.harmonics_file", 'not with gravity = "polyhedron"')
        return False
    root = Path(base_dir) if base_dir else Path.cwd()
    paths = {}
    for k, name in files.items():
        p = (root / name).resolve()
        if not p.is_file():
            problems.add(f"body.{k}", f"no such file: {name!r} (looked for {p})")
            return False
        paths[k] = str(p)
    source = FieldSource(
        gravity, paths.get("shape_file"), paths.get("harmonics_file"), vals["harmonics_degree"]
    )
    try:
        return inspect_source(source)
    except ValueError as exc:  # HarmonicsFileError, MeshError: they name the file
        key = "shape_file" if isinstance(exc, MeshError) else "harmonics_file"
        if "degree" in str(exc) and "above" in str(exc):
            key = "harmonics_degree"
        problems.add(f"body.{key}", str(exc))
        return False


def orbiters_from_tables(
    raw: Any, body: Ellipsoid | None, escape_a: float | None, problems: Problems, nodes: list
) -> list[OrbiterSpec]:
    """Valid orbiters; every valid name goes to ``nodes`` as (key path, name).

    Parameters
    ----------
    raw : Any
        The raw [[orbiters]] array (None: missing).
    body : Ellipsoid or None
        The body (None: invalid; states are then not checked or built).
    escape_a : float or None
        Escape sphere radius [units of a]; an initial position on or beyond it is a problem.
    problems : Problems
        Gets one message per problem (either state_normalized or position_km +
        velocity_m_s, not inside the body, not outside the escape sphere).
    nodes : list
        Gets (key path, name) of every valid name.

    Returns
    -------
    list of OrbiterSpec
        Initial states in SI units [m, m/s], file order; invalid orbiters left out.
    """
    if raw is None:
        problems.add("orbiters", "missing required array [[orbiters]]")
        return []
    if not isinstance(raw, list) or not raw:
        problems.add("orbiters", "expected one or more [[orbiters]] tables")
        return []
    out = []
    for i, item in enumerate(raw):
        where = f"orbiters.{i}"
        vals = table(item, ARRAYS["orbiters"], where, problems)
        if vals["name"] is not None:
            nodes.append((f"{where}.name", vals["name"]))
        if not isinstance(item, dict):
            continue
        has_n = "state_normalized" in item
        has_pv = "position_km" in item or "velocity_m_s" in item
        has_c = "circular_radius_km" in item
        if has_n + has_pv + has_c != 1:
            problems.add(
                where,
                "give one of state_normalized, position_km + velocity_m_s, circular_radius_km",
            )
            continue
        if "inclination_deg" in item and not has_c:
            problems.add(f"{where}.inclination_deg", "only with circular_radius_km")
            continue
        if has_pv and (vals["position_km"] is None or vals["velocity_m_s"] is None):
            if "position_km" not in item or "velocity_m_s" not in item:
                problems.add(where, "position_km and velocity_m_s go together")
            continue
        if body is None or (has_n and vals["state_normalized"] is None):
            continue
        if has_c and (vals["circular_radius_km"] is None or vals["inclination_deg"] is None):
            continue
        if has_c:
            state = _circular_state(vals["circular_radius_km"] * 1e3, vals["inclination_deg"], body)
            key = f"{where}.circular_radius_km"
        elif has_n:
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
        if vals["name"] is not None:
            out.append(OrbiterSpec(vals["name"], tuple(float(v) for v in state)))
    return out


def _circular_state(radius_m: float, inclination_deg: float, body: Ellipsoid) -> np.ndarray:
    """Rotating-frame state (6,) of a circular two-body orbit of radius_m [m] starting on
    +x: inertial velocity sqrt(mu / r) (0, cos i, sin i), minus omega x r."""
    inc = math.radians(inclination_deg)
    v = math.sqrt(body.mu_m3_s2 / radius_m)
    w = body.omega_rad_s
    return np.array([radius_m, 0.0, 0.0, 0.0, v * math.cos(inc) - w * radius_m, v * math.sin(inc)])


def probes_from_tables(
    raw: dict,
    layout: dict | None,
    seed: int | None,
    body: Ellipsoid | None,
    problems: Problems,
    nodes: list,
) -> list[ProbeSpec]:
    """Explicit and laid-out probes; every name goes to ``nodes`` as (key path, name).

    Parameters
    ----------
    raw : dict
        The whole raw scenario mapping (its [[probes]] are read).
    layout : dict or None
        The validated [probe_layout] table, or None without one.
    seed : int or None
        The scenario seed, for a layout without its own seed.
    body : Ellipsoid or None
        The body (None: the layout is not placed).
    problems : Problems
        Gets one message per problem (no probes at all, a bad key, a bad name prefix).
    nodes : list
        Gets (key path, name) of every name.

    Returns
    -------
    list of ProbeSpec
        The explicit probes (degrees converted to radians), then the six of the layout
        (:func:`~relaysim.physics.surface.paper_layout`).
    """
    out: list[ProbeSpec] = []
    items = raw.get("probes", [])
    if not isinstance(items, list):
        problems.add("probes", "expected [[probes]] tables")
        items = []
    for i, item in enumerate(items):
        vals = table(item, ARRAYS["probes"], f"probes.{i}", problems)
        if vals["name"] is not None:
            nodes.append((f"probes.{i}.name", vals["name"]))
        if None not in (vals["name"], vals["lat_deg"], vals["lon_deg"]):
            out.append(
                ProbeSpec(
                    vals["name"], math.radians(vals["lat_deg"]), math.radians(vals["lon_deg"])
                )
            )
    if not items and layout is None:
        problems.add("probes", "no probes: give [[probes]] tables or a [probe_layout] table")
    if layout is None or None in (layout["latitudes_deg"], layout["name_prefix"]):
        return out
    names = [f"{layout['name_prefix']}{k + 1}" for k in range(6)]
    nodes += [("probe_layout.name_prefix", n) for n in names]
    bad = [(n, node_name_problem(n)) for n in names if node_name_problem(n)]
    if bad:
        problems.add("probe_layout.name_prefix", f"makes the probe name {bad[0][0]!r}: {bad[0][1]}")
    elif body is not None:
        from ..physics.surface import paper_layout

        lseed = layout["seed"] if layout["seed"] is not None else (seed or 0)
        sites = paper_layout(
            body, np.radians(layout["latitudes_deg"]), np.random.default_rng(lseed), names
        )
        out += [ProbeSpec(s.name, float(s.lat_rad), float(s.lon_rad)) for s in sites]
    return out


def check_unique_nodes(nodes: list[tuple[str, str]], problems: Problems) -> None:
    """Every probe and orbiter name once (rows of the outputs are keyed by node name).

    Parameters
    ----------
    nodes : list of tuple[str, str]
        (key path, name) of every node, in file order.
    problems : Problems
        Gets one message per repeated name, at its later key path.
    """
    first: dict[str, str] = {}
    for path, name in nodes:
        if name in first:
            problems.add(path, f"duplicate node name {name!r} (also {first[name]})")
        else:
            first[name] = path


__all__ = ["body_from_table", "check_unique_nodes", "orbiters_from_tables", "probes_from_tables"]
