"""The snake estimator on synthetic trials with known truth: accuracy, missing data, outliers."""

import types

import numpy as np
import pytest

from seasnake_edu.datasets import synthetic_trial
from seasnake_edu.estimation import SnakeEstimator, quaternion
from seasnake_edu.estimation.experiments import dropped_joint_tracking, run_estimator

FLIPPED = (3, 6, 7, 12)


@pytest.fixture(scope="module")
def trial():
    return synthetic_trial("mixed", seed=1, duration=10.0)


@pytest.mark.parametrize("kind", ["ekf", "ukf", "ssukf"])
def test_each_filter_tracks_orientation_and_shape(trial, kind):
    run = run_estimator(trial, filter=kind, skip=1.0)
    roll, pitch, yaw = run.errors
    assert roll < 3.0 and pitch < 3.0, f"{kind}: roll/pitch errors {run.errors} deg"
    assert yaw < 8.0, f"{kind}: yaw error {yaw} deg after 10 s"
    joint_err = np.degrees(np.abs(run.joint_angles - trial.true_joint_angles))[50:].mean()
    assert joint_err < 1.0, f"{kind}: joint angle error {joint_err} deg"


def test_body_orientation_matches_the_true_virtual_chassis(trial):
    yaw0 = quaternion.euler_zyx(trial.true_head_orientation[0])[2]
    est = SnakeEstimator(16, initial_head_yaw=yaw0)
    errs = []
    for k in range(trial.n_steps):
        est.update(trial.position[k], trial.accelerometer[k], trial.gyro[k], trial.dt)
        errs.append(
            quaternion.euler_errors_deg(est.body_orientation, trial.true_body_orientation[k])
        )
    errs = np.array(errs)[50:]
    assert errs[:, :2].mean() < 3.0, errs.mean(axis=0)


def test_dropped_modules_are_tracked_through_their_neighbours(trial):
    mae, within = dropped_joint_tracking(trial, module=7, skip=3.0)
    assert mae < 6.0, f"silent module 7 joint error {mae} deg"
    # A consistent filter would keep ~99 % inside 3σ; this one is overconfident on silent
    # joints (about 80 % here), which the bound below records rather than hides.
    assert within > 0.7, f"only {within:.0%} of steps inside the 3-sigma bound"
    run = run_estimator(trial.with_dropped_modules(FLIPPED), skip=1.0)
    assert run.errors[0] < 4.0 and run.errors[1] < 4.0, run.errors
    sd = run.joint_angle_std[-1]
    silent = np.array(FLIPPED) - 1
    speaking = np.setdiff1d(np.arange(16), silent)
    assert np.all(sd[silent] > 1.3 * np.median(sd[speaking])), f"silent joints' std {sd}"


@pytest.mark.slow
def test_outlier_detection_rejects_sign_flipped_imus(trial):
    bad = trial.with_flipped_imus(FLIPPED)
    on = run_estimator(bad, outlier_detection=True, skip=1.0)
    off = run_estimator(bad, outlier_detection=False, skip=1.0)
    clean = run_estimator(trial, skip=1.0)
    i = np.array(FLIPPED) - 1
    good = np.setdiff1d(np.arange(16), i)
    present = np.isfinite(bad.accelerometer[..., 0])
    acc_rate = on.rejected[:, i, 0].sum() / present[:, i].sum()
    assert acc_rate > 0.85, f"flipped accelerometers rejected {acc_rate:.0%} of the time"
    assert on.rejected[:, good, 0].mean() < 0.02
    assert on.rejected[:, good, 1].mean() < 0.02
    assert on.errors[0] < clean.errors[0] + 1.0 and on.errors[1] < clean.errors[1] + 1.0
    assert off.errors[0] > 2 * on.errors[0], (off.errors, on.errors)


def _assert_healthy(est):
    assert np.all(np.isfinite(est.x)) and np.all(np.isfinite(est.P))
    np.linalg.cholesky(est.P)  # raises if not positive definite
    np.testing.assert_allclose(np.linalg.norm(est.body_orientation), 1.0, atol=1e-9)
    assert np.all(np.isfinite(est.head_orientation))


@pytest.mark.parametrize("kind", ["ekf", "ssukf"])
def test_never_nan_never_indefinite_whatever_the_input(trial, kind):
    est = SnakeEstimator(16, filter=kind)
    nan1, nan3 = np.full(16, np.nan), np.full((16, 3), np.nan)
    rng = np.random.default_rng(0)
    for k in range(trial.n_steps):
        pos, acc, gyr = trial.position[k], trial.accelerometer[k], trial.gyro[k]
        dt = trial.dt
        if 50 <= k < 150:  # all feedback gone for 2 s
            pos, acc, gyr = nan1, nan3, nan3
        elif 150 <= k < 170:  # corrupted sensors: garbage, huge values, infinities
            acc = rng.normal(scale=1e4, size=(16, 3))
            gyr = np.where(rng.random((16, 3)) < 0.3, np.inf, rng.normal(scale=1e3, size=(16, 3)))
            pos = rng.uniform(-1e3, 1e3, 16)
        elif k in (200, 260):
            dt = 5.0  # a wrong dt
        elif k == 230:
            dt = 0.0
        est.update(pos, acc, gyr, dt)
        _assert_healthy(est)
    # And it recovers once the data is good again.
    err = quaternion.euler_errors_deg(est.head_orientation, trial.true_head_orientation[-1])
    assert err[0] < 10 and err[1] < 10, err


def test_update_from_feedback_accepts_hebi_style_objects(trial):
    est = SnakeEstimator(16, filter="ekf")
    for k in range(5):
        fbk = types.SimpleNamespace(
            position=trial.position[k],
            accelerometer=trial.accelerometer[k],
            gyro=trial.gyro[k],
            velocity_command=np.full(16, np.nan),
        )
        est.update_from_feedback(fbk, trial.dt)
    assert est.n_updates == 5
    with pytest.raises(TypeError, match="gyro"):
        est.update_from_feedback(
            types.SimpleNamespace(position=np.zeros(16), accelerometer=np.zeros((16, 3))), 0.01
        )


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="filter"):
        SnakeEstimator(16, filter="pf")
    with pytest.raises(ValueError, match="body_frame"):
        SnakeEstimator(16, body_frame="tail")
    est = SnakeEstimator(16)
    with pytest.raises(RuntimeError, match="update"):
        est.head_orientation  # noqa: B018
    with pytest.raises(ValueError, match="accelerometer"):
        est.update(np.zeros(16), np.zeros((15, 3)), np.zeros((16, 3)), 0.01)
    with pytest.raises(ValueError, match="dt"):
        est.update(np.zeros(16), np.zeros((16, 3)), np.zeros((16, 3)), 0.01)
        est.update(np.zeros(16), np.zeros((16, 3)), np.zeros((16, 3)), -1.0)


@pytest.mark.parametrize("kind", ["ssukf", "ukf"])
def test_scaled_sigma_points_keep_the_state_s_mean_and_covariance(trial, kind):
    """``sigma_alpha``/``sigma_beta``: the filter's points are the scaled set, which still
    gives back the state's mean and covariance exactly (the scaled transform's property);
    the filter's roll and pitch are the unscaled one's to 0.5°; the EKF and bad values
    refuse."""
    from seasnake_edu.estimation.sigma_points import (
        MerweScaledSigmaPoints,
        SphericalSimplexSigmaPoints,
    )

    est = SnakeEstimator(trial.n_modules, filter=kind, sigma_alpha=0.1, sigma_beta=2.0)
    for k in range(trial.n_steps):
        est.update(trial.position[k], trial.accelerometer[k], trial.gyro[k], trial.dt)
    points = est.filter.points
    expected = (SphericalSimplexSigmaPoints if kind == "ssukf" else MerweScaledSigmaPoints)(
        est.model.dim_x, alpha=0.1, beta=2.0
    )
    np.testing.assert_array_equal(points.Wm, expected.Wm)
    np.testing.assert_array_equal(points.Wc, expected.Wc)
    x, P = est.filter.x, est.filter.P
    X = points.sigma_points(x, P)
    np.testing.assert_allclose(points.Wm @ X, x, atol=1e-9)
    D = X - x
    np.testing.assert_allclose((D.T * points.Wc) @ D, P, atol=1e-9 * np.abs(P).max())
    scaled = run_estimator(trial, filter=kind, sigma_alpha=0.1, sigma_beta=2.0).errors
    unscaled = run_estimator(trial, filter=kind).errors
    assert np.all(np.abs(scaled[:2] - unscaled[:2]) < 0.5) and scaled[2] < 10, (scaled, unscaled)
    with pytest.raises(ValueError, match="only for the UKF"):
        SnakeEstimator(trial.n_modules, filter="ekf", sigma_alpha=0.1)
    bad_values = ({"sigma_alpha": 0.0}, {"sigma_alpha": np.inf}, {"sigma_beta": -1.0},
                  {"sigma_alpha": "small"}, {"sigma_beta": [2.0]})  # fmt: skip
    for bad in bad_values:
        (name,) = bad
        with pytest.raises(ValueError, match=f"{name} must be a finite number"):
            SnakeEstimator(trial.n_modules, filter=kind, **bad)
