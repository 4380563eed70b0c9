"""The filter benchmarks run and their baseline is a true baseline: the loop of single
sigma-point propagations gives the vectorised ODE's states (the speed is in the bench)."""

from relaysim.bench.filters import filter_rates, sigma_point_propagation


def test_the_vectorised_sigma_points_equal_their_loop():
    got = sigma_point_propagation(repeats=1)
    assert got["points"] == 167
    assert got["max_difference_m"] < 1e-6  # measured 1e-13 m


def test_filter_rates_cover_both_filters_at_both_sizes():
    rows = filter_rates(n_steps=2)
    assert {(r["filter"], r["L"]) for r in rows} == {("ekf", 7), ("ekf", 83), ("ukf", 7),
                                                     ("ukf", 83)}  # fmt: skip
    assert all(r["steps_per_s"] > 0 for r in rows)
