"""Golden snapshot guard for the restructure (issue 10): every bundled scenario's summary
tables and every table of `relaysim reproduce` equal the snapshot in tests/golden/ within
physical tolerances (not bytes).

The snapshot was captured by ``python tests/golden/capture.py`` from a commit whose
results the rest of the suite checks against independent references; it guards the
layout changes against changing any result. A deliberate change of results recaptures it
(the commit message says why).

Tolerances go by the unit a column's name ends with: 1 mm, 1 ms, 1 mbit/s, 1 bit,
1e-9 deg; 1e-9 relative on top of each, for float rounding that a change in the order of
a sum may bring. Integer counts and text compare exactly; ``nfev`` (integrator cost, not
a result) within 5 %.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.cli import main

GOLDEN = Path(__file__).resolve().parent / "golden"
ROOT = Path(__file__).resolve().parents[1]
META = json.loads((GOLDEN / "golden.json").read_text())

# (suffix, absolute tolerance in that unit); the first suffix that ends the name wins
ABS_TOL = (
    ("_m_s", 1e-6),  # m/s
    ("_bps", 1e-3),  # bit/s
    ("_kbps", 1e-6),  # kbit/s
    ("_bits", 1.0),  # bit
    ("_m", 1e-3),  # m
    ("_s", 1e-3),  # s
    ("_ms", 1e-6),  # ms
    ("_deg", 1e-9),  # deg
)
REL_TOL = 1e-9
LOOSE = {"nfev": 0.05}  # relative: the integrator's cost, not a result


def tolerance(column: str) -> tuple[float, float]:
    """(absolute, relative) tolerance for a numeric column, by the unit its name ends with."""
    if column in LOOSE:
        return 0.0, LOOSE[column]
    for suffix, atol in ABS_TOL:
        if column.endswith(suffix):
            return atol, REL_TOL
    return 1e-12, REL_TOL  # dimensionless: fractions, ratios, drifts, counts


def differences(ours: pd.DataFrame, golden: pd.DataFrame) -> list[str]:
    """Every cell where ``ours`` leaves the golden table's tolerance, as readable lines."""
    if list(ours.columns) != list(golden.columns):
        return [f"columns {list(ours.columns)} != golden {list(golden.columns)}"]
    if len(ours) != len(golden):
        return [f"{len(ours)} rows != golden {len(golden)}"]
    out = []
    for col in golden.columns:
        a, b = ours[col], golden[col]
        num_a, num_b = pd.api.types.is_numeric_dtype(a), pd.api.types.is_numeric_dtype(b)
        if num_a and num_b:
            atol, rtol = tolerance(col)
            x, y = a.to_numpy(float), b.to_numpy(float)
            same_nan = np.isnan(x) & np.isnan(y)
            same_inf = np.isinf(x) & np.isinf(y) & (np.sign(x) == np.sign(y))
            with np.errstate(invalid="ignore"):
                close = np.abs(x - y) <= atol + rtol * np.abs(y)
            bad = ~(same_nan | same_inf | close)
            out += [f"{col}[{i}]: {x[i]!r} != golden {y[i]!r} (tol {atol:g} + {rtol:g} rel)"
                    for i in np.flatnonzero(bad)[:5]]  # fmt: skip
        else:
            sa, sb = a.fillna("").astype(str), b.fillna("").astype(str)
            out += [f"{col}[{i}]: {sa[i]!r} != golden {sb[i]!r}"
                    for i in np.flatnonzero((sa != sb).to_numpy())[:5]]  # fmt: skip
    return out


# Tables of a chaotic ensemble. Seed 003's Tempel 2 orbit is chaotic over its 886 days: a
# difference in the last bit grows into another trajectory, so a perturbed member is
# reproducible only on the same floating-point stack (a numpy or scipy release that
# reorders a sum changes it; numpy 2.4 / scipy 1.17 moved member 8). The snapshot pins the
# inputs and the unperturbed member (the tempel2 scenario's golden tables pin it too) cell
# by cell, and the ensemble's statistics within their sampling error.
ENSEMBLE_MEMBERS, ENSEMBLE_SUMMARY = "tempel2_ensemble_members.csv", "tempel2_ensemble.csv"
MEMBER_INPUTS = ["scenario", "member", "relative_perturbation", "probe"]


def ensemble_differences(name: str, ours: pd.DataFrame, golden: pd.DataFrame) -> list[str]:
    """Differences of an ensemble table beyond its sampling error (see ENSEMBLE_*)."""
    if list(ours.columns) != list(golden.columns) or len(ours) != len(golden):
        return differences(ours, golden)
    if name.endswith(ENSEMBLE_MEMBERS):
        out = differences(ours[MEMBER_INPUTS], golden[MEMBER_INPUTS])
        nominal = (golden["member"] == 0).to_numpy()
        return out + differences(ours[nominal], golden[nominal])
    exact = [c for c in golden.columns if c not in ("mean", "std", "min", "max")]
    out = differences(ours[exact], golden[exact])
    n = golden["n_members"].to_numpy(float)
    se = golden["std"].to_numpy(float) / np.sqrt(n)  # standard error of the mean
    dmean = np.abs(ours["mean"].to_numpy(float) - golden["mean"].to_numpy(float))
    # 4 standard errors: both runs sample the same distribution, so their means differ
    # by about sqrt(2) of one standard error; with n = 20 a standard deviation is known to
    # ~16 % (1 / sqrt(2 (n - 1))), so it may move by a factor of 2 at most
    out += [f"mean[{i}]: {dmean[i]:.3g} from golden > 4 standard errors ({4 * se[i]:.3g})"
            for i in np.flatnonzero(dmean > 4 * se)]  # fmt: skip
    ratio = ours["std"].to_numpy(float) / golden["std"].to_numpy(float)
    out += [f"std[{i}]: {ratio[i]:.3g} x golden, outside [0.5, 2]"
            for i in np.flatnonzero(~((ratio >= 0.5) & (ratio <= 2.0)))]  # fmt: skip
    return out


def compare_dirs(ours: Path, golden: Path, names: list[str]) -> list[str]:
    problems = []
    for name in names:
        g, o = golden / name, ours / name
        if not o.exists():
            problems.append(f"{name}: missing (golden has it)")
            continue
        a, b = pd.read_csv(o), pd.read_csv(g)
        ens = name.endswith((ENSEMBLE_MEMBERS, ENSEMBLE_SUMMARY))
        found = ensemble_differences(name, a, b) if ens else differences(a, b)
        problems += [f"{name}: {d}" for d in found]
    return problems


@pytest.mark.slow
@pytest.mark.parametrize("scenario", META["scenarios"])
def test_scenario_tables_match_the_golden_snapshot(scenario, tmp_path):
    out = tmp_path / scenario
    rc = main(["run", str(ROOT / "scenarios" / f"{scenario}.toml"), "--out", str(out),
               "--set", "output.plots=false", "--quiet"])  # fmt: skip
    assert rc == 0
    golden = GOLDEN / "scenarios" / scenario
    names = sorted(p.name for p in golden.glob("*.csv"))
    assert names, f"no golden tables for {scenario}"
    # a table the run writes now but the snapshot lacks is new output, not a change
    problems = compare_dirs(out, golden, names)
    assert not problems, "\n".join(problems[:40])


@pytest.mark.slow
def test_reproduce_tables_match_the_golden_snapshot(paper):
    golden = GOLDEN / "paper"
    names = sorted(str(p.relative_to(golden)) for p in golden.rglob("*.csv"))
    assert len(names) > 20
    problems = compare_dirs(paper, golden, names)
    assert not problems, "\n".join(problems[:40])


def test_the_ensemble_comparison_allows_sampling_error_only():
    g = pd.read_csv(GOLDEN / "paper" / ENSEMBLE_SUMMARY)
    assert ensemble_differences(ENSEMBLE_SUMMARY, g.copy(), g) == []
    moved = g.copy()
    moved.loc[0, "mean"] += 3 * g.loc[0, "std"] / math.sqrt(g.loc[0, "n_members"])  # 3 se
    moved.loc[1, "std"] *= 1.8
    assert ensemble_differences(ENSEMBLE_SUMMARY, moved, g) == []
    moved.loc[0, "mean"] += 2 * g.loc[0, "std"] / math.sqrt(g.loc[0, "n_members"])  # 5 se
    moved.loc[1, "std"] *= 1.2  # 2.16 x
    moved.loc[2, "nominal"] += 1e-6  # the unperturbed member: exact
    found = ensemble_differences(ENSEMBLE_SUMMARY, moved, g)
    assert [f.split("[")[0] for f in found] == ["nominal", "mean", "std"], found
    m = pd.read_csv(GOLDEN / "paper" / ENSEMBLE_MEMBERS)
    member = m.copy()
    member.loc[m["member"] == 3, "n_windows"] += 7  # a perturbed member: not cell by cell
    assert ensemble_differences(ENSEMBLE_MEMBERS, member, m) == []
    member.loc[m["member"] == 0, "visible_fraction"] += 1e-6  # the nominal member: exact
    member.loc[m.index[m["member"] == 2][0], "relative_perturbation"] *= 2  # an input: exact
    found = ensemble_differences(ENSEMBLE_MEMBERS, member, m)
    assert {f.split("[")[0] for f in found} == {"relative_perturbation", "visible_fraction"}


def test_the_comparison_flags_a_change_beyond_the_unit_tolerance():
    g = pd.DataFrame({"orbiter": ["a", "b"], "min_altitude_m": [1000.0, 2.0e6],
                      "visible_fraction": [0.5, math.nan], "status": ["ok", "impact"]})  # fmt: skip
    same = g.copy()
    same.loc[1, "min_altitude_m"] += 1e-4  # 0.1 mm: inside 1 mm + 1e-9 rel
    assert differences(same, g) == []
    moved = g.copy()
    moved.loc[0, "min_altitude_m"] += 2e-3  # 2 mm
    moved.loc[1, "visible_fraction"] = 0.1  # NaN became a number
    moved.loc[1, "status"] = "ok"
    found = differences(moved, g)
    assert len(found) == 3 and {f.split("[")[0] for f in found} == {
        "min_altitude_m", "visible_fraction", "status"}  # fmt: skip
    assert differences(g.drop(columns="status"), g) and differences(g.iloc[:1], g)
