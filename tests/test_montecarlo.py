"""Monte Carlo through the sweep engine's executors (issue 13, item 6).

The linear case of estimation_cases (EKF, position measurements, white acceleration noise,
one manoeuvre) is run from seeds: inline and on a 2-process pool the members and the
ensemble statistics are identical bit for bit, members come back in seed order, a failing
member is reported with its seed, and the statistics of 200 members agree with LinCov's
true covariance (an independent recursion) and with the chi-square bands of NEES.
"""

import functools
import os
import time

import numpy as np
import pytest
from estimation_cases import MANEUVER_EPOCH, N_EPOCHS, N_RUNS, case_run, lincov
from scipy.stats import chi2

from relaysim.batch.executors import run_tasks
from relaysim.batch.montecarlo import MAX_RUNS, run_monte_carlo
from relaysim.batch.spec import SweepError
from relaysim.estimation.ensemble import CaseRun, ensemble_stats, failed_run

BASE_SEED = 7000
#: band of the mean of N squared N(0, sigma^2) errors over sigma^2, 99.9 % two-sided
BAND = (chi2.ppf(0.0005, N_RUNS) / N_RUNS, chi2.ppf(0.9995, N_RUNS) / N_RUNS)
#: epochs checked state by state: early, either side of the manoeuvre, the end
EPOCHS_CHECKED = (5, MANEUVER_EPOCH - 1, MANEUVER_EPOCH, N_EPOCHS - 1)


@pytest.fixture(scope="module")
def inline():
    return run_monte_carlo(case_run, N_RUNS, base_seed=BASE_SEED, workers=0)


@pytest.fixture(scope="module")
def pooled():
    return run_monte_carlo(case_run, N_RUNS, base_seed=BASE_SEED, workers=2)


def _tiny(seed, n_epochs=3):
    """A CaseRun whose error is its seed (to see the order), unit covariance."""
    t, one = np.arange(1.0, n_epochs + 1.0), np.ones(n_epochs)
    cov = np.broadcast_to(np.eye(2), (n_epochs, 2, 2))
    error = np.full((n_epochs, 2), float(seed))
    return CaseRun(t, ("a", "b"), error, cov, one, one, np.zeros(n_epochs, bool), "ok", "ok")


def slow_case(seed, n_runs):
    """Later seeds finish first: member k sleeps 0.05 (n_runs - k) s."""
    time.sleep(0.05 * (n_runs - seed))
    return _tiny(seed)


def flaky_case(seed):
    """Raises for seed 3, returns a list for seed 4, kills its process for seed 9 (pool)."""
    if seed == 3:
        raise ValueError(f"seed {seed} is bad\nsecond line")
    if seed == 4:
        return [seed]
    if seed == 9:
        os._exit(1)
    return _tiny(seed)


def _assert_same_stats(a, b):
    for field in ("t_s", "mean_error", "sample_covariance", "mean_sigma", "n_edited"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    for field in ("mean", "lower", "upper", "in_band"):
        assert np.array_equal(getattr(a.nees, field), getattr(b.nees, field)), field
        assert np.array_equal(getattr(a.nis, field), getattr(b.nis, field)), field
    assert (a.status, a.message, a.n_runs) == (b.status, b.message, b.n_runs)


def test_inline_and_pool_give_identical_members_and_statistics(inline, pooled):
    assert inline.status == pooled.status == "ok" and inline.n_ok == N_RUNS
    assert inline.seeds == pooled.seeds == tuple(range(BASE_SEED, BASE_SEED + N_RUNS))
    for a, b in zip(inline.runs, pooled.runs, strict=True):
        assert a.seed == b.seed
        for field in ("t_s", "error", "covariance", "nis", "nis_dim", "edited"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), (a.seed, field)
    _assert_same_stats(inline.ensemble(), pooled.ensemble())
    # member k is the case run from seed base + k (an independent call in this process)
    for k in (0, 57, N_RUNS - 1):
        again = case_run(BASE_SEED + k)
        assert np.array_equal(pooled.runs[k].error, again.error)


def test_members_come_back_in_seed_order_whatever_order_they_finish_in():
    tasks = [(k, slow_case, (k, 4)) for k in range(4)]
    finished = [key for key, _ in run_tasks(tasks, 2, None, None)]
    assert finished != sorted(finished)  # the pool did finish them out of order
    res = run_monte_carlo(functools.partial(slow_case, n_runs=4), 4, workers=2)
    assert [r.seed for r in res.runs] == [0, 1, 2, 3]
    assert [r.error[0, 0] for r in res.runs] == [0.0, 1.0, 2.0, 3.0]


@pytest.mark.parametrize("workers", [0, 2])
def test_a_failing_member_is_reported_with_its_seed(workers):
    n = 10 if workers else 9  # seed 9 kills the process: only on a pool
    res = run_monte_carlo(flaky_case, n, workers=workers)
    assert res.status == "partial" and len(res.runs) == n
    failed = dict(res.failures)
    assert failed[3] == "error: ValueError: seed 3 is bad | second line"
    assert failed[4] == "error: TypeError: the case returned list, not a CaseRun"
    assert res.runs[3].seed == 3 and res.runs[3].status == "error"
    assert "seed 3: error: ValueError" in res.message
    if workers:  # a dead process: its member (and the pool's pending ones) are failures
        assert "worker process failed" in failed[9]
    stats = res.ensemble()
    assert stats.status == "partial" and stats.n_members == n
    assert stats.n_runs == res.n_ok and stats.n_runs + len(stats.left_out) == n
    assert (3, 3, "error", "ValueError: seed 3 is bad | second line") in stats.left_out
    assert "member 3 (seed 3) error" in stats.message


def test_cost_and_argument_checks_come_before_any_work():
    for n in (0, -1, MAX_RUNS + 1):
        with pytest.raises(ValueError, match="n_runs must be in 1..100000"):
            run_monte_carlo(case_run, n, workers=0)
    for n in (2.5, True):
        with pytest.raises(ValueError, match="n_runs must be an integer"):
            run_monte_carlo(case_run, n, workers=0)
    with pytest.raises(ValueError, match="workers must be an integer >= 0"):
        run_monte_carlo(case_run, 2, workers=-1)
    with pytest.raises(SweepError, match="cannot be sent to worker processes"):
        run_monte_carlo(lambda seed: _tiny(seed), 2, workers=2)
    with pytest.raises(SweepError, match="cannot parse"):
        run_monte_carlo(case_run, 2, scheduler="http://nowhere:1/x")


def test_ensemble_refuses_members_on_another_grid():
    runs = [_tiny(0), _tiny(1), _tiny(2, n_epochs=4)]
    with pytest.raises(ValueError, match=r"member 2 \(seed None\) does not match member 0"):
        ensemble_stats(runs)
    shifted = _tiny(5)
    object.__setattr__(shifted, "t_s", shifted.t_s + np.array([0.0, 0.5, 0.0]))
    with pytest.raises(ValueError, match=r"epoch 1 is t = 2.5 s, not 2.0 s"):
        ensemble_stats([_tiny(0), shifted])
    with pytest.raises(ValueError, match="no member of 1 has status 'ok'"):
        ensemble_stats([failed_run(4, "boom")])


def test_sample_variances_of_200_members_agree_with_lincov_true_covariance(inline):
    stats = inline.ensemble()
    true_var = np.diagonal(lincov(1.0).true, axis1=1, axis2=2)
    ratio = np.diagonal(stats.sample_covariance, axis1=1, axis2=2) / true_var
    assert ratio.shape == (N_EPOCHS, 6)
    for k in EPOCHS_CHECKED:  # the epochs test_lincov checks: every state in band
        assert np.all((ratio[k] > BAND[0]) & (ratio[k] < BAND[1])), (k, ratio[k], BAND)
    in_band = np.mean((ratio > BAND[0]) & (ratio < BAND[1]))
    assert in_band >= 0.99, in_band  # measured: 1.0 of 720
    # a matched filter: the mean filter sigma is the true sigma (sigma is the same each run)
    np.testing.assert_allclose(stats.mean_sigma, np.sqrt(true_var), rtol=1e-12)


def test_nees_in_band_for_the_matched_filter_and_not_for_q_over_ten(inline):
    matched = inline.ensemble()
    assert matched.nees.status == "consistent" and matched.nees.fraction_in_band >= 0.9
    assert matched.nis.fraction_in_band >= 0.9
    assert np.all(matched.nees.lower < 6.0) and np.all(matched.nees.upper > 6.0)
    mistuned = run_monte_carlo(
        functools.partial(case_run, q_factor=0.1), N_RUNS, base_seed=BASE_SEED, workers=2
    ).ensemble()
    assert mistuned.nees.status == "inconsistent" and mistuned.nees.fraction_in_band < 0.1
    assert np.sum(mistuned.nees.mean > mistuned.nees.upper) > 0.5 * N_EPOCHS  # optimistic


def test_dask_local_cluster_gives_the_same_members(inline):
    distributed = pytest.importorskip("distributed")
    n = 8
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, protocol="tcp://",
        host="127.0.0.1", scheduler_port=0, dashboard_address=None,
    ) as cluster:  # fmt: skip
        res = run_monte_carlo(case_run, n, base_seed=BASE_SEED, scheduler=cluster.scheduler_address)
    assert res.status == "ok" and [r.seed for r in res.runs] == list(inline.seeds[:n])
    for a, b in zip(res.runs, inline.runs[:n], strict=False):
        assert np.array_equal(a.error, b.error) and np.array_equal(a.nis, b.nis)


def test_progress_bar(capsys):
    run_monte_carlo(_tiny, 3, workers=0, progress=True)
    assert "monte carlo" in capsys.readouterr().err
