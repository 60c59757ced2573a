"""Noise fitted to the simulator's ground truth: the models at the true states."""

import numpy as np
import pytest

from seasnake_edu.datasets.recording import record_trial
from seasnake_edu.estimation.tuning import fit_noise, measurement_residuals, true_states
from seasnake_edu.specs import SEA_SNAKE_IMU


@pytest.fixture(scope="module")
def recording():
    log = []
    trial = record_trial("sidewinding", seed=21, duration=3.0, truth_log=log)
    return trial, log


def test_truth_log_has_one_sample_per_step(recording):
    trial, log = recording
    assert len(log) == trial.n_steps
    np.testing.assert_allclose([t.joint_angles for t in log], trial.true_joint_angles)


def test_measurement_model_reproduces_the_simulators_gyros(recording):
    # MuJoCo's noise-free gyros against the kinematic gyro model (eq. 4.19) at the exact
    # state: the same rigid-chain rates computed two independent ways.
    trial, log = recording
    X, Rb = true_states(log, trial.dt, resolved=False)
    from seasnake_edu.estimation.snake_model import SnakeModel

    model = SnakeModel(trial.n_modules)
    true_gyro = np.array([t.gyro for t in log])
    err = []
    for k in range(5, trial.n_steps - 5):
        model.previous_body = Rb[k]
        z = model.hx(X[k])
        err.append(z[4 * trial.n_modules :].reshape(-1, 3) - true_gyro[k])
    rms = float(np.sqrt(np.mean(np.square(err))))
    assert rms < 1e-3, f"gyro model vs MuJoCo's gyros: {rms:.2e} rad/s rms"


def test_exact_residuals_are_the_sensor_noise(recording):
    # At the exact state the gyro residual is the simulated sensor's noise and bias
    # (MPU-9250 figures in specs), far below what the 50 Hz samples resolve.
    trial, log = recording
    exact = measurement_residuals(trial, log, resolved=False)
    resolved = measurement_residuals(trial, log, resolved=True)
    sensor = np.hypot(SEA_SNAKE_IMU.gyro_noise_std, SEA_SNAKE_IMU.gyro_bias_std)
    rms = float(np.sqrt(np.nanmean(exact["gyro"][2:-2] ** 2)))
    assert 0.3 * sensor < rms < 3 * sensor, f"gyro residual {rms:.4f} vs sensor {sensor:.4f} rad/s"
    rms_resolved = float(np.sqrt(np.nanmean(resolved["gyro"][2:-2] ** 2)))
    assert rms_resolved > 5 * rms
    enc = float(np.sqrt(np.nanmean(exact["encoder"] ** 2)))
    assert enc < 2e-3, f"encoder residual {enc:.2e} rad"


def test_fit_noise_gives_finite_positive_settings(recording):
    noise = fit_noise([recording])
    values = np.array([float(v) for v in vars(noise).values()])
    assert np.all(np.isfinite(values)) and np.all(values >= 0), noise
    # The accelerometer's variance model σ² + g|ω| reproduces the mean squared residual.
    trial, log = recording
    r = measurement_residuals(trial, log)
    e2 = np.mean(r["accelerometer"][2:-2] ** 2, axis=-1)  # NaN where a reading is lost
    g = r["gyro_norm"][2:-2]
    ok = np.isfinite(e2) & np.all(np.isfinite(trial.gyro[2:-2]), axis=-1)
    model_var = noise.accelerometer_std**2 + noise.accelerometer_gyro_gain * g[ok]
    assert abs(model_var.mean() / e2[ok].mean() - 1) < 0.05


def test_too_few_samples_is_an_error(recording):
    _, log = recording
    with pytest.raises(ValueError, match="at least 3"):
        true_states(log[:2], 0.02)


def test_outlier_detection_helps_on_simulator_trials():
    # Table 4.5 in shape on a simulator trial that is not one of the held-out ones:
    # sign-reversed IMUs on a quarter of the modules cost roll and pitch without outlier
    # detection and little with it (SIMULATOR_NOISE).
    from seasnake_edu.estimation.experiments import MODULES_DROPPED, run_estimator

    trial = record_trial("mixed_fast", seed=12, duration=10.0)
    clean = run_estimator(trial).errors
    bad = trial.with_flipped_imus(MODULES_DROPPED)
    off = run_estimator(bad, outlier_detection=False).errors
    on = run_estimator(bad, outlier_detection=True).errors
    msg = f"roll/pitch/yaw: clean {clean}, detection off {off}, on {on}"
    assert on[:2].sum() < 0.7 * off[:2].sum(), msg
    assert on[:2].sum() < clean[:2].sum() + 4.0, msg
