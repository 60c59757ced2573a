"""Fit the estimator's measurement noise to the simulator's ground truth.

Records tuning trials (not the held-out ones the tables use: those are ``mixed`` seed 0,
``mixed_fast`` seed 1, ``mixed`` seed 2), evaluates the measurement model at the true
states and prints the fitted settings, from which ``SIMULATOR_NOISE`` in
``seasnake_edu/estimation/snake_model.py`` was set (measurement noise only; see its
docstring). Run: ``python benchmarks/tune_simulator_noise.py`` (about 10 s).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from seasnake_edu.datasets.recording import record_trial  # noqa: E402
from seasnake_edu.estimation.tuning import fit_noise, measurement_residuals  # noqa: E402

TUNING_TRIALS = [("mixed", 10), ("mixed_fast", 11)]


def main(duration=20.0):
    recordings = []
    for name, seed in TUNING_TRIALS:
        log = []
        trial = record_trial(name, seed=seed, duration=duration, truth_log=log)
        recordings.append((trial, log))
    for resolved in (True, False):
        label = "resolved by the 50 Hz samples" if resolved else "exact (instantaneous) state"
        acc, gyro = [], []
        for trial, log in recordings:
            r = measurement_residuals(trial, log, resolved=resolved)
            acc.append(r["accelerometer"][2:-2].ravel())
            gyro.append(r["gyro"][2:-2].ravel())
        acc, gyro = np.concatenate(acc), np.concatenate(gyro)
        acc_rms, acc_p99 = np.sqrt(np.nanmean(acc**2)), np.nanpercentile(abs(acc), 99)
        print(
            f"residuals at the true state, {label}: accelerometer {acc_rms:.2f} m/s² rms "
            f"(p99 {acc_p99:.1f}), gyro {np.sqrt(np.nanmean(gyro**2)):.3f} rad/s rms"
        )
    noise = fit_noise(recordings)
    print("fitted (resolved):")
    for key, value in vars(noise).items():
        print(f"  {key} = {value:.4g}")


if __name__ == "__main__":
    main()
