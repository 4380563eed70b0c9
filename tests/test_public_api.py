"""The curated public API: every name in __all__ exists, and nothing private leaks in."""

import relaysim


def test_all_names_exist_and_are_public():
    for name in relaysim.__all__:
        assert hasattr(relaysim, name), name
        assert not name.startswith("_") or name == "__version__"
    assert len(set(relaysim.__all__)) == len(relaysim.__all__)


def test_core_round_trip_through_public_names():
    body = relaysim.CATALOGUE["gaspra"]
    g = relaysim.gravity_model("c20c22", body)
    y0 = relaysim.normalized_to_si([0.0, 1.25, 0.0, 2.95, 0.0, 1.65], body)
    tr = relaysim.propagate("relay", body, g, y0, relaysim.osculating_period_s(y0, body))
    site = relaysim.site_from_latlon(body, "p1", 0.0, 0.0)
    w = relaysim.find_windows(tr, site)
    assert tr.status == "ok" and w.ndim == 2 and w.shape[1] == 2
