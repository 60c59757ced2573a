"""Lab 6 submissions for the grader: plausible wrong answers and answers through the library.

Each is built from the solved or the untouched notebook of ``solutions/lab06_kalman.py`` the
way a student's notebook could be, with the points per question the grader must award.
"""

from __future__ import annotations

from .lab01_cases import add_cell, append_to

FULL = {"q1": 3, "q2": 2, "q3": 3, "q4": 2, "q5": 4, "q6": 3}
ZERO = dict.fromkeys(FULL, 0)

NAN_AS_ZERO = """
def kf_update_partial(x, P, z, H, R):  # a lost reading taken as a reading of 0
    return kf_update(x, P, np.nan_to_num(np.asarray(z, dtype=float)), H, R)
"""

NAIVE_ONLY = """
def loo_distances_woodbury(r, S, blocks):  # Woodbury in name only: one solve per sensor
    return loo_distances_naive(r, S, blocks)
"""

LIBRARY_ANSWERS = """
import numpy as np

from seasnake_edu.estimation import (
    ExtendedKalmanFilter,
    SnakeEstimator,
    leave_one_out_distances,
    outlier_scores,
)


def kf_predict(x, P, F, Q):
    F = np.asarray(F, dtype=float)
    kf = ExtendedKalmanFilter(lambda x, dt: F @ x, lambda x: x, Q, np.eye(len(x)), x, P,
                              F=lambda x, dt: F)
    kf.predict(1.0)
    return {"x": kf.x, "P": kf.P}


def kf_update(x, P, z, H, R):
    H = np.asarray(H, dtype=float)
    kf = ExtendedKalmanFilter(lambda x, dt: x, lambda x: H @ x, np.zeros((len(x), len(x))), R,
                              x, P, H=lambda x: H)
    kf.update(z)
    return {"x": kf.x, "P": kf.P, "y": kf.y, "S": kf.S}


kf_update_partial = kf_update  # the library's filter skips missing rows


def tilt_filter(accelerometer, gyro, dt, update=None):
    F, Q, H, R = tilt_model(float(dt), TILT_NOISE)
    kf = ExtendedKalmanFilter(lambda x, dt: F @ x, lambda x: H @ x, Q, R, TILT_X0, TILT_P0,
                              F=lambda x, dt: F, H=lambda x: H)
    T = len(accelerometer)
    out = {"roll": np.empty(T), "pitch": np.empty(T), "P": np.empty((T, 6, 6)),
           "nis": np.full(T, np.nan), "dof": np.zeros(T)}
    for k in range(T):
        if k:
            kf.predict(dt)
        kf.update(tilt_measurement(accelerometer[k], gyro[k]))
        if kf.y.size:
            out["nis"][k], out["dof"][k] = kf.y @ np.linalg.solve(kf.S, kf.y), kf.y.size
        out["roll"][k], out["pitch"][k], out["P"][k] = kf.x[0], kf.x[1], kf.P
    return out


def tilt_filter_partial(accelerometer, gyro, dt):
    return tilt_filter(accelerometer, gyro, dt)


TILT_NOISE = {"rate": 1.0, "bias": 1e-6, "angle": 0.015, "gyro": 0.025}
SNAKE_FILTER = "ekf"


def snake_filter(inputs, outlier_detection=False):
    position = np.asarray(inputs["position"], dtype=float)
    T, N = position.shape
    est = SnakeEstimator(N, filter="ekf", outlier_detection=bool(outlier_detection),
                         initial_head_yaw=float(inputs["initial_head_yaw"]))
    out = {"head_orientation": np.empty((T, 4)), "joint_angles": np.empty((T, N)),
           "joint_angle_std": np.empty((T, N)), "flags": np.zeros((T, N, 2), dtype=bool),
           "covariances": []}
    for k in range(T):
        est.update(position[k], np.asarray(inputs["accelerometer"][k]),
                   np.asarray(inputs["gyro"][k]), inputs["dt"],
                   np.asarray(inputs["commanded_velocity"][k]),
                   np.asarray(inputs["commanded_position"][k]))
        out["head_orientation"][k] = est.head_orientation
        out["joint_angles"][k], out["joint_angle_std"][k] = est.joint_angles, est.joint_angle_std
        out["flags"][k] = est.rejected
        if k % 25 == 0 or k == T - 1:
            out["covariances"].append(est.P)
    out["covariances"] = np.array(out["covariances"])
    return out


def loo_distances_naive(r, S, blocks):
    return leave_one_out_distances(r, S, blocks, method="naive")


def loo_distances_woodbury(r, S, blocks):
    return leave_one_out_distances(r, S, blocks)


def outlier_flags(distances, threshold=50.0, n_discard=None):
    d = np.asarray(distances, dtype=float)
    if d.size < 3:
        return np.zeros(d.size, dtype=bool)
    n = -(-d.size // 4) if n_discard is None else int(n_discard)
    return outlier_scores(d, min(n, d.size - 2)) > threshold
"""


def wrong_answers(solution):
    """The solved notebook with two independent mistakes: a lost reading read as 0 in the
    tilt filter (Q2), and "Woodbury" distances that are the naive ones (Q5's speed)."""
    nb = append_to(solution(), "def kf_update_partial", NAN_AS_ZERO)
    return append_to(nb, "def loo_distances_woodbury", NAIVE_ONLY)


# Q2 loses both its tests (the update of the rows that arrived, the hidden lossy trial); Q5
# loses its two timing tests (the public one in the notebook, the grader's own) and keeps
# the two that check the distances; nothing else changes.
WRONG_EXPECTED = {**FULL, "q2": 0, "q5": 2}


def library_answers(student):
    """The untouched notebook with every graded function written through the library."""
    return add_cell(student(), LIBRARY_ANSWERS)
