"""Random mutations of a valid scenario: `relaysim validate` exits 0 or cleanly with 2.

Each example mutates a valid scenario (delete or rename a key, change a value's type,
scale a number by 10^k, flip its sign, nan/inf, a string, a deep nesting, random bytes
in the file) and runs ``relaysim validate`` in-process. Whatever the input: the exit
status is 0 or 2, every line of a 2 names the file and a key (or says what is wrong
with the file as a whole), no exception escapes, and each example takes under a few
seconds (hypothesis ``deadline``). CI runs it derandomized (the ``ci`` profile of
conftest.py); ``HYPOTHESIS_PROFILE=fuzz`` runs 3,000 examples.
"""

from __future__ import annotations

import copy
import json
import math
import re
import string
from datetime import timedelta

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from relaysim.cli import main
from relaysim.scenario.keys import ARRAYS, TABLES, TOP

BASE = {
    "name": "fuzz",
    "seed": 3,
    "duration_orbits": 2.0,
    "body": {
        "semi_axes_km": [9.5, 6.0, 5.5],
        "density_g_cm3": 3.5,
        "spin_period_h": 7.0,
        "gravity": "c20c22",
    },
    "orbiters": [
        {"name": "relay", "state_normalized": [0.0, 1.25, 0.0, 2.95, 0.0, 1.65]},
        {"name": "relay2", "position_km": [15.0, 0.0, 0.0], "velocity_m_s": [0.0, 3.0, 1.0]},
    ],
    "probes": [
        {"name": "p1", "lat_deg": 0.0, "lon_deg": 30.0},
        {"name": "p2", "lat_deg": 45.0, "lon_deg": 150.0},
        {"name": "p3", "lat_deg": -45.0, "lon_deg": 270.0},
    ],
    "visibility": {"elevation_mask_deg": 5.0},
    "traffic": {
        "data_rate_kbps": 20.0,
        "alpha": 0.1,
        "send_rate_kbps": "auto",
        "buffer_capacity_kbit": "inf",
        "drop_policy": "drop-tail",
        "fidelity": "fluid",
        "bundle_kbit": 1.0,
    },
    "relay": {"link_rate_kbps": 100.0, "matrix": True, "scheduling": "independent"},
    "earth": {"link_rate_kbps": 1000.0, "orbiter_buffer_capacity_kbit": 1e6},
    "ranging": {
        "interval_s": 60.0,
        "min_anchors": 3,
        "gn_iterations": 5,
        "fix_window_s": 0.0,
        "processing_delay_ms": 1.0,
        "processing_delay_offset_us": -2.0,
    },
    "navigation": {
        "filter": "ekf",
        "estimate": ["mu", "probe_positions"],
        "a_priori_delay_sigma_us": 1.0,
        "gate_probability": 0.9999,
    },
    "propagation": {"rtol": 1e-11, "escape_radius_a": 200.0, "sample_step_s": 0.0},
    "output": {"plots": False},
}

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")
FILE_LEVEL = (
    "not UTF-8",
    "not valid TOML",
    "the file is empty",
    "the file has no keys",
    "a value is nested too deeply",
)


def _key(k: str) -> str:
    return k if _BARE.match(k) else _string(k)


def _string(s: str) -> str:
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _value(v) -> str:
    """A TOML value (inline tables for nested mappings)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(doc: dict) -> str:
    """Top-level scalars, then tables and arrays of tables (what a scenario file holds)."""
    lines, later = [], []
    for k, v in doc.items():
        if isinstance(v, dict):
            later.append(f"[{_key(k)}]")
            later += [f"{_key(a)} = {_value(b)}" for a, b in v.items()]
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for item in v:
                later.append(f"[[{_key(k)}]]")
                later += [f"{_key(a)} = {_value(b)}" for a, b in item.items()]
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    return "\n".join(lines + later) + "\n"


def _paths(node, prefix=()):
    """Every (container, key) pair below node, to mutate in place."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for k, v in list(items):
        yield prefix + (k,), node, k
        if isinstance(v, (dict, list)):
            yield from _paths(v, prefix + (k,))


scalars = st.one_of(
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=20),
    st.sampled_from(["inf", "auto", "", "..", "/etc", "earth", "relay", "p1", "a>b"]),
)


def _mutate(data, paths: list) -> None:
    _, parent, k = data.draw(st.sampled_from(paths))
    v = parent[k]
    kind = data.draw(
        st.sampled_from(["delete", "rename", "type", "scale", "sign", "special", "nest"])
    )
    if kind == "delete":
        del parent[k]
    elif kind == "rename" and isinstance(parent, dict):
        new = data.draw(
            st.one_of(st.text(string.ascii_lowercase + "_", min_size=1), st.just(k + "x"))
        )
        parent[new] = parent.pop(k)
    elif kind == "type":
        parent[k] = data.draw(scalars)
    elif kind == "scale" and isinstance(v, (int, float)) and not isinstance(v, bool):
        parent[k] = v * 10.0 ** data.draw(st.integers(-300, 300))
    elif kind == "sign" and isinstance(v, (int, float)) and not isinstance(v, bool):
        parent[k] = -v
    elif kind == "special":
        parent[k] = data.draw(st.sampled_from([math.nan, math.inf, -math.inf, 0, -1, 1e308]))
    elif kind == "nest":
        depth = data.draw(st.integers(1, 400))
        for _ in range(depth):
            v = [v] if data.draw(st.booleans()) or depth > 50 else {"x": v}
        parent[k] = v


def _damage(data, text: bytes) -> bytes:
    if not data.draw(st.integers(0, 4)) == 0:  # one example in five gets random bytes
        return text
    at = data.draw(st.integers(0, len(text)))
    junk = data.draw(st.binary(min_size=1, max_size=8))
    return text[:at] + junk + text[at + data.draw(st.integers(0, 8)) :]


@settings(
    deadline=timedelta(seconds=3),
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(data=st.data())
def test_mutated_scenarios_exit_0_or_cleanly_2(data, tmp_path, capsys):
    doc = copy.deepcopy(BASE)
    for _ in range(data.draw(st.integers(1, 3))):
        paths = list(_paths(doc))
        if paths:
            _mutate(data, paths)
    try:
        text = to_toml(doc).encode()
    except RecursionError:  # nested beyond what this little writer can write
        text = b"x = " + b"[" * 2000 + b"]" * 2000 + b"\n"
    damaged = _damage(data, text)
    path = tmp_path / "fuzz.toml"
    path.write_bytes(damaged)
    capsys.readouterr()
    rc = main(["validate", str(path)])
    out = capsys.readouterr()
    assert rc in (0, 2), out
    if rc == 2:
        lines = out.err.splitlines()
        assert lines
        known = set(doc) | set(TOP) | set(TABLES) | set(ARRAYS)
        for line in lines:
            assert line.startswith(f"error: {path}: "), line
            rest = line.removeprefix(f"error: {path}: ")
            if rest.startswith(FILE_LEVEL):
                continue
            key, sep, message = rest.partition(": ")
            assert sep and message, line
            if damaged == text:  # random bytes may make keys of their own
                assert re.split(r"[.\[]", key)[0] in known, line
    else:
        assert "error" not in out.err, out.err
