"""Estimation outputs (issue 13, item 7): the filter, residual, LinCov and ensemble tables
have their documented columns and hold what the records say, checked against
recomputations from the records (sqrt diag P, e P^-1 e by a solve, the innovation and its
variance from the previous record propagated by hand); each plot renders to a PNG."""

import matplotlib
import numpy as np
import pytest
from estimation_cases import (
    DT_S,
    LAYOUT,
    MODEL,
    N_EPOCHS,
    P0,
    PROP,
    Q_TRUTH,
    TIMES_S,
    X0,
    case_run,
    lincov,
    member,
)
from matplotlib.figure import Figure

from relaysim.batch.montecarlo import run_monte_carlo
from relaysim.estimation.ekf import ExtendedKalmanFilter
from relaysim.estimation.lincov import PARTITIONS
from relaysim.estimation.models import MeasurementBase, Observation
from relaysim.output.estimation_plots import (
    plot_consistency,
    plot_lincov_partitions,
    plot_residuals,
    plot_state_errors,
)
from relaysim.output.estimation_tables import (
    LINCOV_SOURCES,
    RESIDUAL_COLUMNS,
    ensemble_frame,
    filter_frame,
    lincov_frame,
    residuals_frame,
)

matplotlib.use("Agg")
NAMES = LAYOUT.names


class XMeasurement(MeasurementBase):
    """A scalar measurement of the x coordinate (sigma 5 m)."""

    name, dim = "x-only", 1

    def predict(self, t_s, x):
        return np.asarray(x[:1], dtype=float)

    def jacobian(self, t_s, x):
        h = np.zeros((1, 6))
        h[0, 0] = 1.0
        return h

    def noise_covariance(self):
        return np.array([[25.0]])


@pytest.fixture(scope="module")
def run():
    result, truths = member(np.random.default_rng(11))
    return result, dict(zip(TIMES_S.tolist(), truths, strict=True)).__getitem__


@pytest.fixture(scope="module")
def mixed():
    """Position and x-only measurements alternating along a noise-free truth; one outlier."""
    rng = np.random.default_rng(5)
    scalar, obs, x = XMeasurement(), [], X0 + 50.0
    for k, t in enumerate(TIMES_S[:40]):
        truth, _ = PROP.propagate(0.0, t, x)
        model = MODEL if k % 2 else scalar
        z = model.simulate(t, truth, rng) + (400.0 if k == 21 else 0.0)
        obs.append(Observation(t, z, model))
    ekf = ExtendedKalmanFilter(PROP, Q_TRUTH)
    return ekf.run(0.0, X0, P0, obs), obs


def test_filter_frame_columns_and_sigmas_are_the_records(run):
    result, truth_at = run
    df = filter_frame(result, LAYOUT, truth_at)
    assert len(df) == N_EPOCHS
    per_state = [f"{n}{s}" for n in NAMES for s in ("", "_sigma", "_error")]
    rest = ["t_s", "measurement", "position_error_m", "position_sigma_m", "velocity_error_m_s"]
    rest += ["velocity_sigma_m_s", "nees", "nis", "nis_dim", "edited", "recovery"]
    assert set(per_state + rest) <= set(df.columns)
    cov = np.array([r.covariance for r in result.records])
    sig = np.sqrt(np.diagonal(cov, axis1=1, axis2=2))
    np.testing.assert_array_equal(df[[f"{n}_sigma" for n in NAMES]].to_numpy(), sig)
    np.testing.assert_allclose(
        df["position_sigma_m"], np.sqrt(np.trace(cov[:, :3, :3], axis1=1, axis2=2)), rtol=1e-15
    )
    np.testing.assert_allclose(
        df["velocity_sigma_m_s"], np.sqrt(np.trace(cov[:, 3:, 3:], axis1=1, axis2=2)), rtol=1e-15
    )
    e = np.array([r.x - truth_at(r.t_s) for r in result.records])
    np.testing.assert_array_equal(df[[f"{n}_error" for n in NAMES]].to_numpy(), e)
    np.testing.assert_allclose(df["position_error_m"], np.linalg.norm(e[:, :3], axis=1))
    nees = np.einsum("ti,ti->t", e, np.linalg.solve(cov, e[..., None])[..., 0])
    np.testing.assert_allclose(df["nees"], nees, rtol=1e-10)
    assert df["nis"].tolist() == [r.nis for r in result.records]
    plain = filter_frame(result, LAYOUT)  # no truth: no error columns
    assert "nees" not in plain and "x_error" not in plain and "x_sigma" in plain


def test_residuals_equal_the_innovation_recomputed_from_the_previous_record(mixed):
    result, obs = mixed
    df = residuals_frame(result)
    assert list(df.columns) == RESIDUAL_COLUMNS
    assert set(df["measurement"]) == {"position", "x-only"}
    assert len(df) == sum(o.model.dim for o in obs)
    assert df.loc[df["t_s"] == TIMES_S[21], "edited"].all()  # the outlier, gated
    for k in range(1, len(obs)):  # independent: x-, P- by Phi and Q(dt), then y and S
        prev, rec, o = result.records[k - 1], result.records[k], obs[k]
        phi = PROP.propagate(prev.t_s, rec.t_s, prev.x)[1]
        x_prior = phi @ prev.x
        p_prior = phi @ prev.covariance @ phi.T + Q_TRUTH(DT_S)
        h = o.model.jacobian(rec.t_s, x_prior)
        y = o.z - h @ x_prior
        s = h @ p_prior @ h.T + o.model.noise_covariance()
        rows = df[df["t_s"] == rec.t_s]
        np.testing.assert_allclose(rows["innovation"], y, rtol=1e-9, atol=1e-9)
        if o.model.dim == 1:
            np.testing.assert_allclose(rows["normalized"], y / np.sqrt(s[0, 0]), rtol=1e-9)
        else:
            assert rows["normalized"].isna().all()


def test_lincov_frame_partitions_sum_to_the_true_variance():
    res = lincov(0.1)
    df = lincov_frame(res, NAMES)
    assert len(df) == N_EPOCHS * 6 and list(df.columns[:2]) == ["t_s", "state"]
    for source in LINCOV_SOURCES:
        assert f"variance_{source}" in df and f"sigma_{source}" in df
    total = sum(df[f"variance_{p}"] for p in PARTITIONS)
    assert np.max(np.abs(total / df["variance_true"] - 1.0)) < 1e-12
    true_var = np.diagonal(res.true, axis1=1, axis2=2).reshape(-1)
    np.testing.assert_allclose(df["sigma_true"], np.sqrt(true_var), rtol=1e-15)
    formal = np.diagonal(res.formal, axis1=1, axis2=2).reshape(-1)
    np.testing.assert_array_equal(df["variance_formal"], formal)
    vx = df[df["state"] == "vx"]
    np.testing.assert_array_equal(vx["t_s"], res.t_s)
    np.testing.assert_array_equal(vx["variance_maneuver"], res.partitions["maneuver"][:, 3, 3])
    with pytest.raises(ValueError, match="120 epochs of 6 states; got 5 names"):
        lincov_frame(res, NAMES[:5])


@pytest.fixture(scope="module")
def ensemble():
    mc = run_monte_carlo(case_run, 20, base_seed=300, workers=0)
    return mc, mc.ensemble()


def test_ensemble_frame_is_the_members_statistics(ensemble):
    mc, stats = ensemble
    df = ensemble_frame(stats)
    assert len(df) == N_EPOCHS and (df["n_runs"] == 20).all()
    for c in ("t_s", "nees_mean", "nees_lower", "nees_upper", "nees_in_band", "nis_mean"):
        assert c in df
    for c in ("nis_lower", "nis_upper", "nis_in_band", "nis_dim", "n_edited"):
        assert c in df
    e = np.stack([r.error for r in mc.runs])
    p = np.stack([r.covariance for r in mc.runs])
    nees = np.einsum("kti,kti->kt", e, np.linalg.solve(p, e[..., None])[..., 0])
    np.testing.assert_allclose(df["nees_mean"], nees.mean(axis=0), rtol=1e-10)
    np.testing.assert_allclose(df["nis_mean"], np.mean([r.nis for r in mc.runs], axis=0))
    for i, n in enumerate(NAMES):
        np.testing.assert_allclose(df[f"{n}_sample_sigma"], np.sqrt(np.mean(e[..., i] ** 2, 0)))
        np.testing.assert_allclose(df[f"{n}_mean_error"], e[..., i].mean(axis=0))
        sig = np.sqrt(p[..., i, i]).mean(axis=0)
        np.testing.assert_allclose(df[f"{n}_filter_sigma"], sig, rtol=1e-14)
    assert (df["nees_lower"] < 6.0).all() and (df["nees_upper"] > 6.0).all()


def _png(fig, path):
    fig.savefig(path, dpi=60)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_each_plot_renders_to_png(tmp_path, run, mixed, ensemble):
    result, truth_at = run
    _png(plot_state_errors(filter_frame(result, LAYOUT, truth_at), NAMES), tmp_path / "e.png")
    table = lincov_frame(lincov(), NAMES)
    _png(plot_lincov_partitions(table, ["x", "vx"]), tmp_path / "l.png")
    _png(plot_lincov_partitions(table, ["vx"], fraction=True), tmp_path / "share.png")
    _png(plot_consistency(ensemble_frame(ensemble[1])), tmp_path / "c.png")
    _png(plot_residuals(residuals_frame(mixed[0])), tmp_path / "r.png")
    axes = Figure().subplots(2, 1)  # drawing on given Axes returns their Figure
    fig = plot_consistency(ensemble_frame(ensemble[1]), ax=axes)
    assert fig is axes[0].figure
    with pytest.raises(ValueError, match="draws 3 panels; got 2 Axes"):
        plot_state_errors(filter_frame(result, LAYOUT, truth_at), NAMES[:3], ax=axes)
