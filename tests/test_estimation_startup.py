"""Starting (and restarting) the snake estimator when encoders are missing from the sample.

A joint started at 0 rad instead of its true angle puts the first body frame off, and since
the heading is set for the head and never observed again, the yaw error stays for the whole
run (measured before the fix: 0.4° to 26° in one step on ``mixed`` seed 0 with module 4
missing at the first sample).
"""

import types

import numpy as np
import pytest

from seasnake_edu.datasets import synthetic_trial
from seasnake_edu.estimation import SnakeEstimator, SnakeModel, quaternion
from seasnake_edu.estimation.snake_model import START_JOINT_STD

MISSING = 3  # module 4 (0-based index 3)


@pytest.fixture(scope="module")
def trial():
    """The trial of the regression, module 4's encoder lost at the first sample."""
    trial = synthetic_trial("mixed", seed=0, duration=10.0).head(3.0)
    position = trial.position.copy()
    position[0, MISSING] = np.nan
    assert abs(trial.true_joint_angles[0, MISSING]) > 0.3  # far from 0 rad: a real test
    from dataclasses import replace

    return replace(trial, position=position)


def _yaw_errors(trial, commands, **options):
    yaw0 = float(quaternion.euler_zyx(trial.true_head_orientation[0])[2])
    est = SnakeEstimator(16, initial_head_yaw=yaw0, **options)
    heads = []
    for k in range(trial.n_steps):
        extra = {}
        if commands:
            extra = dict(
                commanded_velocity=trial.commanded_velocity[k],
                commanded_position=trial.commanded_position[k],
            )
        est.update(trial.position[k], trial.accelerometer[k], trial.gyro[k], trial.dt, **extra)
        heads.append(est.head_orientation)
    return quaternion.euler_errors_deg(np.array(heads), trial.true_head_orientation)[:, 2], est


@pytest.mark.parametrize("kind", ["ekf", "ssukf"])
def test_a_joint_missing_at_the_start_does_not_turn_the_heading(trial, kind):
    # Without commands the joint starts at 0 rad with a wide spread; its corrections turn the
    # body frame within the robot, and the heading is held through them until it reports.
    yaw, _ = _yaw_errors(trial, commands=False, filter=kind)
    assert yaw.mean() < 5.0, f"{kind}: mean yaw error {yaw.mean():.1f}° (before the fix: 20-26°)"
    assert yaw[:10].max() < 6.0, f"{kind}: yaw error {yaw[:10].max():.1f}° in the first samples"


def test_commanded_angles_fill_missing_encoders(trial):
    yaw, est = _yaw_errors(trial, commands=True, filter="ekf")
    assert yaw.mean() < 4.0, f"mean yaw error {yaw.mean():.1f}° with commanded angles"
    model = SnakeModel(16)
    x0, P0 = model.start_state(
        trial.position[0], trial.accelerometer[0], 0.0, trial.commanded_position[0]
    )
    th = model.slices["th"].start
    assert x0[th + MISSING] == trial.commanded_position[0, MISSING]
    assert np.sqrt(P0[th + MISSING, th + MISSING]) == START_JOINT_STD["commanded"]
    np.testing.assert_array_equal(
        np.delete(x0[model.slices["th"]], MISSING), np.delete(trial.position[0], MISSING)
    )


def test_a_restart_fills_from_commands_then_the_last_estimate(trial):
    """A blind spell longer than max_blind_time restarts the filter at the next sample with data;
    a joint missing there starts from its command, or without one from the last estimate."""
    for commands in (True, False):
        est = SnakeEstimator(16, filter="ekf", max_blind_time=0.2)
        nan1, nan3 = np.full(16, np.nan), np.full((16, 3), np.nan)
        k_back = 60
        for k in range(k_back + 1):
            blind = 30 <= k < k_back
            pos = trial.position[k].copy()
            if k == k_back:
                pos[MISSING] = np.nan
                last = est.joint_angles[MISSING]
            est.update(
                nan1 if blind else pos,
                nan3 if blind else trial.accelerometer[k],
                nan3 if blind else trial.gyro[k],
                trial.dt,
                commanded_position=trial.commanded_position[k] if commands else None,
            )
        assert est.n_resets == 1
        want = trial.commanded_position[k_back, MISSING] if commands else last
        # the first update after the restart moves the joint only by what its neighbours say
        assert abs(est.joint_angles[MISSING] - want) < 0.1, (commands, est.joint_angles[MISSING])
        if commands:  # (the last estimate is 0.6 s old: the joint has moved since)
            truth = trial.true_joint_angles[k_back, MISSING]
            assert abs(est.joint_angles[MISSING] - truth) < 0.2


def test_start_state_takes_readings_then_commands_then_the_last_estimate():
    model = SnakeModel(4)
    up = np.tile([0.0, 0.0, 9.81], (4, 1))
    position = np.array([0.1, np.nan, np.nan, np.nan])
    command = np.array([9.0, 0.2, np.nan, np.nan])  # the reading wins over the command
    last = np.array([9.0, 9.0, 0.3, np.nan])
    x0, P0 = model.start_state(position, up, 0.0, command, last)
    th = model.slices["th"]
    np.testing.assert_allclose(x0[th], [0.1, 0.2, 0.3, 0.0])
    std = np.sqrt(np.diag(P0)[th])
    want = [START_JOINT_STD[k] for k in ("measured", "commanded", "last_estimate", "unknown")]
    np.testing.assert_allclose(std, want)
    with pytest.raises(ValueError, match="shape"):
        model.head_orientation(np.zeros(3))


def test_head_orientation_is_the_body_times_the_body_frame():
    model = SnakeModel(8)
    rng = np.random.default_rng(3)
    x = model.initial_state(rng.uniform(-0.6, 0.6, 8), quaternion.normalize(rng.normal(size=4)))
    model.previous_body = model.body_rotation(x[model.slices["th"]], np.eye(3))
    V = quaternion.rotation_matrix(x[model.slices["q"]])
    want = V @ model.body_rotation(x[model.slices["th"]]).T
    np.testing.assert_allclose(quaternion.rotation_matrix(model.head_orientation(x)), want)


def test_feedback_commands_reach_the_start(trial):
    est = SnakeEstimator(16, filter="ekf")
    fbk = types.SimpleNamespace(
        position=trial.position[0],
        accelerometer=trial.accelerometer[0],
        gyro=trial.gyro[0],
        velocity_command=trial.commanded_velocity[0],
        position_command=trial.commanded_position[0],
    )
    est.update_from_feedback(fbk, trial.dt)
    # one update from the commanded angle: near it, not near 0 rad
    assert abs(est.joint_angles[MISSING] - trial.commanded_position[0, MISSING]) < 0.1


def test_from_rotation_matrix_matches_scipy():
    from scipy.spatial.transform import Rotation

    R = np.concatenate(
        [
            Rotation.random(500, random_state=2).as_matrix(),
            np.stack([np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])]),
            np.eye(3)[None],
        ]
    )
    q = quaternion.from_rotation_matrix(R)
    xyzw = Rotation.from_matrix(R).as_quat()
    ref = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1)
    ref[ref[:, 0] < 0] *= -1
    # the same rotation (q and -q are one when w = 0), unit length, w >= 0
    np.testing.assert_allclose(np.abs(np.sum(q * ref, axis=1)), 1.0, atol=1e-12)
    np.testing.assert_allclose(quaternion.rotation_matrix(q), R, atol=1e-12)
    assert np.all(q[:, 0] >= 0)
    assert quaternion.from_rotation_matrix(np.eye(3)[None, None]).shape == (1, 1, 4)
    with pytest.raises(ValueError, match="3, 3"):
        quaternion.from_rotation_matrix(np.eye(4))
