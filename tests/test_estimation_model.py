"""Kinematics, quaternions and the snake's process and measurement models, checked independently."""

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from seasnake_edu.datasets.synthetic import ideal_imu
from seasnake_edu.description import snake
from seasnake_edu.estimation import SnakeModel, chain_frames, quaternion, virtual_chassis_fast
from seasnake_edu.estimation.chain import angular_rate
from seasnake_edu.kinematics import SnakeKinematics, virtual_chassis


@pytest.fixture(scope="module")
def kin():
    return SnakeKinematics(snake(16))


def test_numpy_chain_matches_pinocchio(kin):
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi / 2, np.pi / 2, size=(7, 16))
    R, p = chain_frames(q)
    T = kin.body_frames(q)
    np.testing.assert_allclose(R, T[..., :3, :3], atol=1e-9)
    np.testing.assert_allclose(p, T[..., :3, 3], atol=1e-9)
    R1, p1 = chain_frames(q[0])  # unbatched
    np.testing.assert_allclose(p1, T[0, :, :3, 3], atol=1e-9)
    R3, _ = chain_frames(q.reshape(7, 1, 16))  # any batch shape
    np.testing.assert_allclose(R3[:, 0], R, atol=1e-15)


def test_fast_virtual_chassis_matches_the_reference(kin):
    rng = np.random.default_rng(1)
    q = rng.uniform(-1.2, 1.2, size=(20, 16))
    P = kin.body_positions(q)
    V, c = virtual_chassis_fast(P)
    for k in range(len(q)):
        T = virtual_chassis(P[k])
        np.testing.assert_allclose(V[k], T[:3, :3], atol=1e-9)
        np.testing.assert_allclose(c[k], T[:3, 3], atol=1e-12)
    # With a previous frame whose x and y are flipped, the signs follow it.
    prev = np.array([virtual_chassis(P[k]) @ np.diag([-1, -1, 1, 1]) for k in range(len(q))])
    V2, _ = virtual_chassis_fast(P, prev[:, :3, :3])
    for k in range(len(q)):
        np.testing.assert_allclose(
            V2[k], virtual_chassis(P[k], previous=prev[k])[:3, :3], atol=1e-9
        )
    # A straight snake (equal spreads across the body) keeps the previous frame's axes.
    straight = kin.body_positions(np.zeros(16))[None]
    V3, _ = virtual_chassis_fast(straight, np.eye(3))
    np.testing.assert_allclose(V3[0], virtual_chassis(straight[0])[:3, :3], atol=1e-9)


def test_quaternion_update_is_equation_4_5():
    rng = np.random.default_rng(2)
    q = quaternion.normalize(rng.normal(size=4))
    w = rng.normal(size=3)
    dt = 0.05
    wx, wy, wz = w
    Psi = np.array([[0, wx, wy, wz], [-wx, 0, -wz, wy], [-wy, wz, 0, -wx], [-wz, -wy, wx, 0]])
    expected = expm(-0.5 * Psi * dt) @ q  # eq. (4.5) with Ψ of eq. (4.6)
    np.testing.assert_allclose(quaternion.integrate_body_rate(q, w, dt), expected, atol=1e-12)


def test_quaternion_conversions_match_scipy():
    rng = np.random.default_rng(3)
    q = quaternion.normalize(rng.normal(size=(10, 4)))
    scipy_R = Rotation.from_quat(q[:, [1, 2, 3, 0]])
    np.testing.assert_allclose(quaternion.rotation_matrix(q), scipy_R.as_matrix(), atol=1e-12)
    back = quaternion.from_rotation_matrix(scipy_R.as_matrix())
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=1)), 1.0, atol=1e-12)
    ypr = scipy_R.as_euler("ZYX")
    np.testing.assert_allclose(quaternion.euler_zyx(q), ypr[:, ::-1], atol=1e-9)


def test_angular_rate_recovers_a_steady_body_rate():
    """A frame turning at a fixed body rate ω, R(t) = R0 exp([ω] t): the central difference
    gives ω in the frame's axes, to second order in the step."""
    rng = np.random.default_rng(4)
    w = rng.normal(size=(5, 3)) * 2.0
    R0 = Rotation.random(5, random_state=5).as_matrix()
    h = 1e-4

    def R(t):
        return R0 @ Rotation.from_rotvec(w * t).as_matrix()

    np.testing.assert_allclose(angular_rate(R(0.3 - h), R(0.3 + h), 2 * h), w, atol=1e-6)


@pytest.mark.parametrize("gait", ["sidewind_right", "slither", "turn_cw"])
def test_measurement_model_matches_world_frame_differences(gait):
    """h(x) at the true state equals IMU readings made from the modules' world poses."""
    t = np.linspace(0.5, 9.5, 5)
    truth = ideal_imu(gait, t, duration=10.0)
    model = SnakeModel(16)
    s = model.slices
    N = 16
    for k in range(len(t)):
        x = np.zeros(model.dim_x)
        x[s["a"]] = truth["origin_accel"][k]
        x[s["q"]] = quaternion.from_rotation_matrix(truth["body_rotation"][k])
        x[s["w"]] = truth["body_rate"][k]
        x[s["wd"]] = truth["body_accel"][k]
        x[s["th"]] = truth["theta"][k]
        x[s["thd"]] = truth["theta_dot"][k]
        x[s["thdd"]] = truth["theta_ddot"][k]
        model.previous_body = truth["body_in_head"][k]
        z = model.hx(x)
        np.testing.assert_allclose(z[:N], truth["theta"][k], atol=1e-12)
        acc = z[N : 4 * N].reshape(N, 3)
        gyro = z[4 * N :].reshape(N, 3)
        np.testing.assert_allclose(acc, truth["accelerometer"][k], atol=1e-3, err_msg="accel")
        np.testing.assert_allclose(gyro, truth["gyro"][k], atol=1e-3, err_msg="gyro")


@pytest.mark.parametrize("frame", ["virtual_chassis", "head_orientation_centre", "head"])
def test_at_rest_accelerometers_read_gravity_up(frame, kin):
    model = SnakeModel(16, body_frame=frame)
    rng = np.random.default_rng(4)
    theta = rng.uniform(-1, 1, 16)
    q_body = quaternion.normalize(rng.normal(size=4))
    x = model.initial_state(theta, q_body)
    R, p = chain_frames(theta[None])
    from seasnake_edu.estimation.chain import body_frame

    Rb, _ = body_frame(R, p, frame, None)
    model.previous_body = Rb[0]
    z = model.hx(x)
    # World rotation of each module from Pinocchio's frames: R_world = V · R_bᵀ · R_head.
    V = quaternion.rotation_matrix(q_body)
    Rm = V @ Rb[0].T @ kin.body_frames(theta)[:, :3, :3]
    expected = np.einsum("nji,j->ni", Rm, [0, 0, 9.81])
    np.testing.assert_allclose(z[16:64].reshape(16, 3), expected, atol=1e-9)
    np.testing.assert_allclose(z[64:], 0.0, atol=1e-9)


def test_process_model_third_order_and_command_blend():
    model = SnakeModel(4, command_blend=0.25, damping=20.0)
    s = model.slices
    x = model.initial_state(np.array([0.1, 0.2, 0.3, 0.4]))
    x[s["a"]] = [1.0, -2.0, 0.5]
    x[s["thd"]] = [1.0, 0.0, -1.0, 2.0]
    x[s["thdd"]] = [0.5, 1.0, 0.0, -3.0]
    x[s["w"]] = [0.1, 0.0, 0.2]
    x[s["wd"]] = [1.0, 0.0, 0.0]
    dt = 0.02
    cmd = np.array([2.0, np.nan, 0.0, 2.0])
    y = model.fx(x, dt, commanded_velocity=cmd)
    np.testing.assert_allclose(y[s["a"]], np.exp(-20 * dt) * x[s["a"]])
    th = x[s["th"]] + x[s["thd"]] * dt + 0.5 * x[s["thdd"]] * dt**2
    np.testing.assert_allclose(y[s["th"]], th)
    v = x[s["thd"]] + x[s["thdd"]] * dt
    blended = np.where(np.isnan(cmd), v, 0.75 * v + 0.25 * np.nan_to_num(cmd))
    np.testing.assert_allclose(y[s["thd"]], blended)
    np.testing.assert_allclose(y[s["w"]], x[s["w"]] + x[s["wd"]] * dt)
    np.testing.assert_allclose(np.linalg.norm(y[s["q"]]), 1.0, atol=1e-12)


def test_noise_adjustment_inflates_with_motion():
    model = SnakeModel(4)
    x = model.initial_state()
    z = np.zeros(model.dim_z)
    R_still = np.diag(model.R(x, z))
    z[model.z_slices["gyro"]] = 1.0
    R_moving = np.diag(model.R(x, z))
    assert np.all(R_moving[4:16] > R_still[4:16]) and np.all(R_moving[16:] == R_still[16:])
    x2 = x.copy()
    x2[model.slices["thdd"]] = 5.0
    assert np.all(np.diag(model.Q(x2, 0.02))[-4:] > np.diag(model.Q(x, 0.02))[-4:])
    fixed = SnakeModel(4, noise_adjustment=False)
    np.testing.assert_array_equal(fixed.Q(x2, 0.02), fixed.Q(x, 0.02))


def test_bad_model_arguments():
    with pytest.raises(ValueError, match="body_frame"):
        SnakeModel(16, body_frame="tail")
    with pytest.raises(ValueError, match="n_modules"):
        SnakeModel(2)
    with pytest.raises(ValueError, match="command_blend"):
        SnakeModel(16, command_blend=1.5)


@pytest.mark.parametrize("frame", ["virtual_chassis", "head_orientation_centre", "head"])
def test_analytic_rates_equal_finite_differences(frame):
    """The exact module rates agree with the report's finite differences of the kinematics."""
    from seasnake_edu.estimation.chain import body_frame

    rng = np.random.default_rng(6)
    model = SnakeModel(16, body_frame=frame, fd_step=1e-4)
    th = rng.uniform(-1, 1, (6, 16))
    thd = rng.normal(size=(6, 16))
    thdd = 5 * rng.normal(size=(6, 16))
    R, p = chain_frames(th)
    Rb, _ = body_frame(R, p, frame, None)
    fd = model.kinematics(th, thd, thdd, previous=Rb)
    exact = model.kinematics_analytic(th, thd, thdd, previous=Rb)
    for key in ("W", "p", "body"):
        np.testing.assert_allclose(exact[key], fd[key], atol=1e-12, err_msg=key)
    for key in ("p_dot", "p_ddot", "w_rel"):
        np.testing.assert_allclose(exact[key], fd[key], atol=2e-5, err_msg=key)


@pytest.mark.parametrize("frame", ["virtual_chassis", "head_orientation_centre", "head"])
@pytest.mark.parametrize("derivatives", ["analytic", "finite_difference"])
def test_batched_jacobian_rows_equal_one_state_at_a_time(frame, derivatives):
    # The batch shares the kinematics of rows whose joint states equal the first row's
    # (the rigid-body columns of a numerical Jacobian); each row must still be exactly
    # what the model gives for that state alone.
    rng = np.random.default_rng(7)
    model = SnakeModel(16, body_frame=frame, derivatives=derivatives)
    x = model.initial_state(rng.uniform(-0.8, 0.8, 16), quaternion.normalize(rng.normal(size=4)))
    x[:3], x[7:13] = rng.normal(size=3), rng.normal(size=6)
    x[13 + 16 :] = rng.normal(size=32)
    X = np.vstack([x, x + np.diag(1e-6 * np.maximum(np.abs(x), 1.0))])
    Z = model.hx(X)
    Z1 = np.array([model.hx(row) for row in X])
    np.testing.assert_allclose(Z, Z1, rtol=0, atol=1e-12)
