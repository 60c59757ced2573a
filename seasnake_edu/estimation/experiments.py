"""The report's estimation experiments (Tables 4.1–4.6, Fig. 4.9) on any set of trials.

Each experiment runs the estimator over trials (optionally corrupted) and
reports the mean absolute roll, pitch and yaw errors of the head, in degrees,
against the trial's ground truth, as the report does. Trials come from
:func:`seasnake_edu.datasets.synthetic_trial` or, with the simulator, from
:func:`seasnake_edu.datasets.mocap_trial`.

Examples
--------
>>> from seasnake_edu.datasets import synthetic_trial
>>> trial = synthetic_trial("slither", duration=1.0)
>>> run = run_estimator(trial, filter="ekf")
>>> run.errors.shape
(3,)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import quaternion as quat
from .snake_estimator import SnakeEstimator
from .snake_model import NOISE_BY_SOURCE

MODULES_DROPPED = (3, 6, 7, 12)
"""Modules (numbered from the head) whose feedback the report removes (Tables 4.4, 4.5)."""


@dataclass
class Run:
    """The result of one estimator run on one trial."""

    name: str
    errors: np.ndarray  # mean |roll|, |pitch|, |yaw| error, degrees
    error_series: np.ndarray  # (T, 3) degrees
    joint_angles: np.ndarray  # (T, N)
    joint_angle_std: np.ndarray  # (T, N)
    rejected: np.ndarray  # (T, N, 2)
    steps_per_second: float


def run_estimator(trial, use_commands=True, skip=0.0, **estimator_args) -> Run:
    """Run a :class:`SnakeEstimator` over a trial and score the head orientation.

    The estimator starts from the true initial heading (yaw is not observable
    from gravity, so the report's yaw errors are relative to the start too).
    With ``use_commands`` the commanded joint velocities are blended into the
    prediction (eq. 4.12) and the commanded angles fill encoders missing when
    the filter starts (see :class:`SnakeEstimator`).
    ``skip`` seconds at the start are left out of the mean errors (convergence).
    The estimator gets the noise fitted for the trial's source (``trial.estimator_noise``:
    :data:`~seasnake_edu.estimation.snake_model.SIMULATOR_NOISE` for simulator trials)
    unless ``noise`` is given; a trial from a source without fitted settings gets the
    defaults of :class:`~seasnake_edu.estimation.NoiseSettings`.
    """
    import time

    if "noise" not in estimator_args and trial.source in NOISE_BY_SOURCE:
        estimator_args["noise"] = trial.estimator_noise
    yaw0 = float(quat.euler_zyx(trial.true_head_orientation[0])[2])
    est = SnakeEstimator(trial.n_modules, initial_head_yaw=yaw0, **estimator_args)
    T, N = trial.position.shape
    head = np.empty((T, 4))
    th = np.empty((T, N))
    sd = np.empty((T, N))
    rej = np.zeros((T, N, 2), dtype=bool)
    t0 = time.perf_counter()
    for k in range(T):
        cmd = trial.commanded_velocity[k] if use_commands else None
        cmd_pos = trial.commanded_position[k] if use_commands else None
        est.update(trial.position[k], trial.accelerometer[k], trial.gyro[k], trial.dt, cmd, cmd_pos)
        head[k] = est.head_orientation
        th[k] = est.joint_angles
        sd[k] = est.joint_angle_std
        rej[k] = est.rejected
    rate = T / (time.perf_counter() - t0)
    err = quat.euler_errors_deg(head, trial.true_head_orientation)
    k0 = int(round(skip / trial.dt))
    return Run(trial.name, err[k0:].mean(axis=0), err, th, sd, rej, rate)


def _mean_errors(trials, **kw):
    return np.mean([run_estimator(t, **kw).errors for t in trials], axis=0)


def table_filters(trials, noise_adjustment=True):
    """Tables 4.1 / 4.2: each filter, averaged over the trials."""
    return {
        f.upper(): _mean_errors(trials, filter=f, noise_adjustment=noise_adjustment)
        for f in ("ekf", "ukf", "ssukf")
    }


def table_missing(trials, fractions=(0.25, 0.5, 0.75), seed=0):
    """Table 4.3: the SSUKF with a share of all feedback removed at random."""
    rows = {"Baseline": _mean_errors(trials)}
    for f in fractions:
        rows[f"{int(round(100 * f))}% Missing"] = _mean_errors(
            [t.with_missing(f, seed) for t in trials]
        )
    return rows


def table_dropped(trials, modules=MODULES_DROPPED):
    """Table 4.4: the SSUKF with whole modules silent for the entire run."""
    return {
        "Baseline": _mean_errors(trials),
        f"Missing {len(modules)} Modules": _mean_errors(
            [t.with_dropped_modules(modules) for t in trials]
        ),
    }


def table_corrupted(trials, modules=MODULES_DROPPED):
    """Table 4.5: sign-reversed IMUs on some modules, with and without outlier detection."""
    bad = [t.with_flipped_imus(modules) for t in trials]
    return {
        "Outlier Detection OFF": _mean_errors(bad, outlier_detection=False),
        "Outlier Detection ON": _mean_errors(bad, outlier_detection=True),
        "Baseline (Clean Data)": _mean_errors(trials),
    }


def table_body_frames(trials):
    """Table 4.6: the SSUKF in each body frame."""
    names = {
        "head": "Head-Fixed Frame",
        "head_orientation_centre": "Head-Fixed Orientation / COM",
        "virtual_chassis": "Virtual Chassis",
    }
    return {label: _mean_errors(trials, body_frame=k) for k, label in names.items()}


def figure_imus(trials, counts=(1, 2, 4, 8, 16)):
    """Fig. 4.9: errors with only the first n modules' IMUs, from the head back."""
    return {f"{n} IMUs": _mean_errors([t.with_imus_only(n) for t in trials]) for n in counts}


def dropped_joint_tracking(trial, module=7, modules=MODULES_DROPPED, skip=5.0):
    """Fig. 4.7/4.8: how well a silent module's joint angle is tracked.

    Returns the mean absolute error (degrees) after ``skip`` s and the share
    of steps within the filter's 3σ bound.
    """
    run = run_estimator(trial.with_dropped_modules(modules))
    k0 = int(round(min(skip, trial.duration / 4) / trial.dt))
    i = module - 1
    err = run.joint_angles[k0:, i] - trial.true_joint_angles[k0:, i]
    within = np.abs(err) <= 3 * run.joint_angle_std[k0:, i]
    return float(np.degrees(np.abs(err)).mean()), float(within.mean())


def format_table(title, rows) -> str:
    """A table in the report's layout: rows of Roll, Pitch, Yaw errors in degrees."""
    width = max(len(k) for k in rows) + 2
    lines = [
        title,
        "Euler Angle Errors (degrees)",
        f"{'':<{width}}{'Roll':>8}{'Pitch':>8}{'Yaw':>8}",
    ]
    for k, v in rows.items():
        lines.append(f"{k:<{width}}{v[0]:>8.1f}{v[1]:>8.1f}{v[2]:>8.1f}")
    return "\n".join(lines)


TABLES = {
    "4.1": ("Filter Performance Comparison", table_filters),
    "4.2": (
        "Filter Performance - Without Dynamic Noise Adjustment",
        lambda trials: table_filters(trials, noise_adjustment=False),
    ),
    "4.3": ("SSUKF Performance - Missing Data", table_missing),
    "4.4": ("SSUKF Performance - Dropped Modules", table_dropped),
    "4.5": ("SSUKF Performance - Corrupted IMU Data", table_corrupted),
    "4.6": ("SSUKF Performance - Different Body Frames", table_body_frames),
    "4.9": ("SSUKF Performance - Number of IMUs (Fig. 4.9)", figure_imus),
}
"""Table number -> (title, function of a list of trials returning rows)."""
