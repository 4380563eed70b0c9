"""Many probes: the site table, line of sight, window statistics and plots scale with N.

Issue 9: a valid 1,000-probe scenario never finished (sites.csv was O(N^3)). The
references here are brute force: every pair through the general occlusion test, every
site through the one-site statistics, contact counts by direct evaluation at random times.
"""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from relaysim.cli import main
from relaysim.output.buffer_plot import plot_buffers
from relaysim.output.visibility_plot import contacts_in_view, plot_visibility_timeline
from relaysim.output.visibility_tables import LOS_LIST_MAX, sites_frame
from relaysim.physics.body import Ellipsoid
from relaysim.physics.surface import Site, site_from_latlon
from relaysim.physics.visibility import segment_clear, visible_site_pairs
from relaysim.physics.window_grid import bracket_grid_s
from relaysim.physics.window_stats import window_stats, window_stats_many
from relaysim.physics.windows import find_windows_many
from relaysim.runner.result import RunState
from relaysim.runner.run import propagate_all
from relaysim.runner.stages import stage_visibility
from relaysim.scenario.load import load_scenario

ROOT = Path(__file__).resolve().parents[1]
GASPRA = ROOT / "scenarios" / "gaspra.toml"
BODY = Ellipsoid("gaspra", 9500.0, 6000.0, 5500.0, 3500.0, 7.0 * 3600.0)


def grid_scenario(path: Path, n_lat: int, n_lon: int, orbits: float, extra: str = "") -> Path:
    """Gaspra (scenarios/gaspra.toml) with n_lat x n_lon probes on a lat/lon grid,
    ``orbits`` orbits, no relay matrix, no plots; ``extra`` probe tables appended."""
    text = GASPRA.read_text()
    head = text[: text.index("[[probes]]")]
    head = re.sub(r"(?m)^duration_orbits = .*$", f"duration_orbits = {orbits!r}", head)
    head = re.sub(r'(?m)^name = "gaspra"$', 'name = "gaspra-grid"', head)
    tail = text[text.index("[visibility]") :]
    probes = []
    for i, lat in enumerate(np.linspace(-80.0, 80.0, n_lat)):
        for j, lon in enumerate(np.linspace(-180.0, 180.0, n_lon, endpoint=False)):
            probes.append(
                f'[[probes]]\nname = "g{i:02d}_{j:02d}"\n'
                f"lat_deg = {float(lat)!r}\nlon_deg = {float(lon)!r}\n"
            )
    body = head + "\n".join(probes) + extra + "\n" + tail
    body += "matrix = false\n\n[output]\nplots = false\n"
    path.write_text(body)
    return path


def _sites(rng, n):
    lat = rng.uniform(-np.pi / 2, np.pi / 2, n)
    lon = rng.uniform(-np.pi, np.pi, n)
    return [
        site_from_latlon(BODY, f"s{k}", la, lo)
        for k, (la, lo) in enumerate(zip(lat, lon, strict=True))
    ]


def _brute_pairs(r_m):
    m = len(r_m)
    i, j = np.triu_indices(m, k=1)
    clear = segment_clear(BODY, r_m[i], r_m[j])
    return np.column_stack([i[clear], j[clear]])


def test_visible_pairs_on_the_surface_equal_the_general_test_on_every_pair():
    rng = np.random.default_rng(3)
    sites = _sites(rng, 120)
    # coincident sites (a triple and a pair), the poles at several longitudes, -0.0
    sites += [site_from_latlon(BODY, "d0", sites[5].lat_rad, sites[5].lon_rad)] * 2
    sites += [site_from_latlon(BODY, "d1", sites[9].lat_rad, sites[9].lon_rad)]
    sites += [site_from_latlon(BODY, f"np{k}", np.pi / 2, lo) for k, lo in enumerate([0, 1, 2])]
    sites += [site_from_latlon(BODY, "z+", 0.0, 0.3), site_from_latlon(BODY, "z-", -0.0, 0.3)]
    r = np.array([s.r_m for s in sites])
    got = visible_site_pairs(BODY, r)
    want = _brute_pairs(r)
    assert len(want) >= 5  # the coincident groups: 3 + 1 + 1 pairs at least
    assert np.array_equal(got, want)


def test_visible_pairs_off_the_surface_use_the_general_test():
    rng = np.random.default_rng(4)
    sites = _sites(rng, 40)
    # raise some sites 1-2 km above the surface along the normal: now some pairs see
    # each other over the limb, which only the general test can tell
    r = np.array([s.r_m + rng.uniform(0.0, 2000.0) * s.normal for s in sites])
    got = visible_site_pairs(BODY, r, chunk_pairs=97)  # chunking must not matter
    want = _brute_pairs(r)
    assert 0 < len(want) < 40 * 39 // 2
    assert np.array_equal(got, want)


def test_sites_frame_counts_and_names_pairs_from_both_ends():
    names = [f"p{k}" for k in range(LOS_LIST_MAX + 5)]
    sites = [Site(n, 0.1, 0.2, np.zeros(3), np.array([1.0, 0.0, 0.0])) for n in names]
    # p0 sees everyone (a group of coincident sites), p1 sees p2
    pairs = np.array([(0, k) for k in range(1, len(names))] + [(1, 2)])
    df = sites_frame(sites, pairs)
    assert list(df.columns[:10]) == [
        "probe", "lat_deg", "lon_deg", "x_m", "y_m", "z_m", "nx", "ny", "nz", "n_visible_sites"
    ]  # fmt: skip
    assert "direct_line_of_sight_to" in df.columns
    n = df.set_index("probe")["n_visible_sites"]
    assert n["p0"] == len(names) - 1 and n["p1"] == 2 and n["p2"] == 2 and n["p3"] == 1
    seen = df.set_index("probe")["direct_line_of_sight_to"]
    assert seen["p1"] == "p0 p2" and seen["p3"] == "p0"
    assert seen["p0"].split()[:LOS_LIST_MAX] == names[1 : LOS_LIST_MAX + 1]
    assert seen["p0"].endswith(f"+{len(names) - 1 - LOS_LIST_MAX} more")
    assert (sites_frame(sites)["direct_line_of_sight_to"] == "-").all()


@pytest.fixture(scope="module")
def many_probes(tmp_path_factory):
    """Propagated Gaspra, 0.5 orbit, 600 probes on a grid plus two coincident ones."""
    extra = '[[probes]]\nname = "twin_a"\nlat_deg = 10.0\nlon_deg = 20.0\n'
    extra += '[[probes]]\nname = "twin_b"\nlat_deg = 10.0\nlon_deg = 20.0\n'
    path = grid_scenario(tmp_path_factory.mktemp("many") / "many.toml", 20, 30, 0.5, extra)
    with open(path, "rb") as fh:
        sc = load_scenario(fh, str(path))
    trajs, stats = propagate_all(sc)
    return sc, trajs, stats


def test_visibility_stage_with_600_probes_is_fast_and_counts_line_of_sight(many_probes):
    sc, trajs, stats = many_probes
    result = RunState(sc, trajs, stats, make_plots=False)
    stage_visibility(result)
    sites = result.tables["sites"].set_index("probe")
    assert len(sites) == 602 and len(result.tables["visibility"]) == 602
    # on the convex body only the coincident twins see each other (the chord test)
    assert sites.loc["twin_a", "direct_line_of_sight_to"] == "twin_b"
    assert sites["n_visible_sites"].sum() == 2


def test_window_stats_many_equals_one_site_at_a_time(many_probes):
    sc, trajs, _ = many_probes
    traj = trajs["relay"]
    rng = np.random.default_rng(5)
    sites = [
        site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad)
        for p in rng.choice(np.array(sc.probes, dtype=object), 25, replace=False)
    ]
    found = find_windows_many(traj, sites, 0.0)
    assert sum(len(w) for w in found) > 5 and any(len(w) == 0 for w in found)
    many = window_stats_many(traj, sites, found, traj.duration_s, sc.body)
    chunked = window_stats_many(traj, sites, found, traj.duration_s, sc.body, chunk_windows=2)
    for s, w, st, ch in zip(sites, found, many, chunked, strict=True):
        one = window_stats(traj, s, w, traj.duration_s, sc.body)
        assert one.n_windows == st.n_windows == ch.n_windows == len(w)
        _assert_same_stats(one, st)
        _assert_same_stats(one, ch)  # groups of sites give the same numbers
        if len(w):  # independent reference: dense sampling of the range in the windows
            t = np.concatenate([np.linspace(a, b, 4001) for a, b in w])
            rng_m = np.linalg.norm(traj.position(t) - s.r_m, axis=1)
            assert st.min_range_visible_m <= rng_m.min() + 1e-6
            assert st.max_range_visible_m >= rng_m.max() - 1e-6
            assert st.min_range_visible_m == pytest.approx(rng_m.min(), abs=0.5)  # m
            assert st.max_range_visible_m == pytest.approx(rng_m.max(), abs=0.5)
            assert st.visible_fraction == pytest.approx(np.sum(w[:, 1] - w[:, 0]) / traj.duration_s)


def _assert_same_stats(one, other):
    for key, a in vars(one).items():
        b = getattr(other, key)
        if np.isnan(a):
            assert np.isnan(b), key
        elif key.endswith("_m"):
            assert b == pytest.approx(a, abs=1e-3), key  # 1 mm
        else:
            assert b == pytest.approx(a, abs=1e-9), key


def test_window_finding_in_chunks_of_sites_equals_one_pass(many_probes):
    sc, trajs, _ = many_probes
    traj = trajs["relay"]
    sites = [site_from_latlon(sc.body, p.name, p.lat_rad, p.lon_rad) for p in sc.probes[::10]]
    one = find_windows_many(traj, sites, 0.0)
    n_grid = len(bracket_grid_s(traj))
    chunked = find_windows_many(traj, sites, 0.0, chunk_elements=7 * n_grid)  # 7 sites a pass
    assert sum(len(w) for w in one) > 20
    for a, b in zip(one, chunked, strict=True):
        assert a.shape == b.shape
        assert np.allclose(a, b, rtol=0.0, atol=2e-4)  # s: twice the edge tolerance


def test_contacts_in_view_counts_sites_in_contact_at_any_time():
    rng = np.random.default_rng(6)
    windows = []
    for _ in range(50):
        edges = np.sort(rng.uniform(0.0, 1000.0, 2 * rng.integers(0, 6)))
        windows.append(edges.reshape(-1, 2))
    windows.append(np.array([[100.0, 200.0]]))
    windows.append(np.array([[200.0, 300.0]]))  # ends and starts at one instant
    t_edge, count = contacts_in_view(windows)
    assert np.all(np.diff(t_edge) > 0)
    for t in np.concatenate([rng.uniform(-10.0, 1010.0, 500), [200.0]]):
        want = sum(int(np.any((w[:, 0] <= t) & (t < w[:, 1]))) for w in windows)
        k = np.searchsorted(t_edge, t, side="right") - 1
        assert (count[k] if k >= 0 else 0) == want, t


def test_timeline_and_buffer_plots_aggregate_many_probes():
    rng = np.random.default_rng(7)
    n = 300
    windows = {
        ("relay", f"p{k}"): np.sort(rng.uniform(0, 7200.0, 4)).reshape(2, 2) for k in range(n)
    }
    ax = plot_visibility_timeline(windows, 7200.0)
    assert len(ax.collections) < 5 and len(ax.get_yticklabels()) < 20  # not 300 rows
    assert "probes in contact" in ax.get_ylabel()
    (line,) = ax.lines
    t_h, c = line.get_data()
    assert max(c) <= n and ax.get_xlim() == (0.0, 2.0)
    small = dict(list(windows.items())[:3])
    assert len(plot_visibility_timeline(small, 7200.0).collections) == 3  # bars below the cap

    t = np.linspace(0.0, 7200.0, 50)
    series = {f"p{k}": np.column_stack([t, rng.uniform(0, 1e5, 50) * (1 + k)]) for k in range(n)}
    ax = plot_buffers(series, nodes=list(series), top=5)
    labels = [x.get_text() for x in ax.get_legend().get_texts()]
    assert len(labels) <= 8
    peaks = sorted(series, key=lambda k: -series[k][:, 1].max())[:5]
    assert set(peaks) <= set(labels)  # the five highest peaks are drawn exactly
    drawn = {ln.get_label(): ln for ln in ax.lines}
    assert np.max(drawn[peaks[0]].get_data()[1]) == pytest.approx(
        series[peaks[0]][:, 1].max() / 1e3
    )


@pytest.mark.slow
def test_run_1000_probes_end_to_end(tmp_path):
    """Issue 9 "Must show": 1,000 probes, relay matrix off, plots off, through the CLI.

    0.05 orbit (18 min): the network engine's per-event pass over every node costs about
    50 s here whatever the duration (issue 11 makes it incremental); the visibility stage,
    O(N^3) before, is bounded on its own from the timings in summary.md.
    """
    path = grid_scenario(tmp_path / "g1000.toml", 25, 40, 0.05)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--quiet"]) == 0
    sites = pd.read_csv(out / "sites.csv")
    vis = pd.read_csv(out / "visibility.csv")
    buffers = pd.read_csv(out / "buffers.csv")
    assert len(sites) == len(vis) == 1000
    assert (sites["n_visible_sites"] == 0).all()  # distinct sites on a convex body
    assert vis["n_windows"].sum() > 100
    probes = buffers[buffers["node"].isin(sites["probe"])]
    assert len(probes) == 1000
    # every bit accounted for, per probe
    held = probes["delivered_bits"] + probes["dropped_bits"] + probes["final_bits"]
    assert np.allclose(probes["generated_bits"], held, rtol=1e-9, atol=1e-3)
