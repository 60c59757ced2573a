"""The actuator model: motor and gear, heat, spring hysteresis and calibration, firmware bank."""

import dataclasses
import math

import numpy as np
import pytest

import seasnake_edu.sim as sim
from seasnake_edu.actuator import (
    ActuatorBank,
    OnlineSpringEstimator,
    TestStand,
    TwoNodeThermal,
    fit_spring_constant,
    mujoco_joint_params,
    sls_torque,
)
from seasnake_edu.specs import SEA_SNAKE_DRIVETRAIN, SEA_SNAKE_MODULE, ThermalSpec, sources
from seasnake_edu.specs.actuator import MotorSpec

D = SEA_SNAKE_DRIVETRAIN
Z1 = np.zeros(1)


def pwm_command(n, pwm):
    cmd = sim.GroupCommand(n)
    cmd.control_strategy = "DirectPWM"
    cmd.pwm = pwm
    return cmd


# -- specs -------------------------------------------------------------------------------------
def test_every_drivetrain_value_has_a_source():
    for part in (D.motor, D.gear, D.spring, D.encoder, D.thermal, D.gains, D):
        for name, text in sources(part).items():
            assert text, f"{type(part).__name__}.{name} has no source"


def test_spec_validation():
    with pytest.raises(ValueError, match="resistance"):
        MotorSpec(resistance=-1.0)
    with pytest.raises(ValueError, match="derating_start"):
        ThermalSpec(derating_start=200.0)


# -- MuJoCo parameters -------------------------------------------------------------------------
def test_mujoco_joint_params_follow_the_specs_and_reach_the_stand_model():
    p = mujoco_joint_params()
    assert p["motor"]["armature"] == pytest.approx(D.motor.rotor_inertia * 349.0**2)
    assert p["motor"]["frictionloss"] == D.gear.coulomb_friction
    assert p["spring"]["stiffness"] == SEA_SNAKE_MODULE.spring_constant
    assert p["spring"]["range"] == (-0.6, 0.6)
    stand = TestStand("free")
    m = stand.model
    motor, spring = m.joint("motor"), m.tendon("spring")
    assert m.dof_armature[motor.dofadr[0]] == pytest.approx(p["motor"]["armature"])
    # the coupling applies the gear's friction itself and took it out of MuJoCo's model
    assert stand.coupling.drive[1, 0] == pytest.approx(p["motor"]["frictionloss"])
    assert m.dof_frictionloss[motor.dofadr[0]] == 0.0
    assert m.tendon_stiffness[spring.id] == pytest.approx(12.0)
    np.testing.assert_allclose(m.tendon_range[spring.id], [-0.6, 0.6])
    np.testing.assert_allclose(m.jnt_range[motor.id], [-math.pi / 2, math.pi / 2])


# -- motor and gear ----------------------------------------------------------------------------
def test_locked_rotor_current_and_torque_follow_ohms_law():
    bank = ActuatorBank(1, noise=False)
    bank.apply_command(pwm_command(1, 0.5))
    tau = bank.step(1e-3, Z1, Z1, Z1, Z1)
    i = 0.5 * 48.0 / 69.9
    assert bank.current[0] == pytest.approx(i, rel=1e-9)
    assert tau[0] == pytest.approx(0.75 * 349 * 0.0374 * i, rel=1e-9)


def test_back_emf_brakes_a_driven_motor_at_zero_pwm():
    bank = ActuatorBank(1, noise=False)
    bank.apply_command(pwm_command(1, 0.0))
    w = np.array([1.0])  # rad/s at the gear output
    tau = bank.step(1e-3, Z1, w, w, w)
    ke = 60 / (225 * 2 * math.pi)
    assert bank.current[0] == pytest.approx(-ke * 349 * 1.0 / 69.9, rel=1e-9)
    assert tau[0] < 0


def test_stall_torque_emerges_within_10_percent_of_table_b1():
    stand = TestStand("locked", noise=False)
    stand.group.command_lifetime = 0
    stand.group.send_command(pwm_command(1, 1.0))
    for _ in range(100):  # 1 s: the spring winds up with the back-EMF time constant (0.17 s)
        fbk = stand.group.get_next_feedback()
    stall = stand.truth()["spring_torque"]
    assert stall == pytest.approx(7.0, rel=0.10), f"stall torque {stall:.2f} N·m"
    assert fbk.effort[0] == pytest.approx(stall, abs=0.05)


def test_no_load_speed_emerges_within_10_percent_of_table_b1():
    stand = TestStand("free", noise=False)
    stand.group.command_lifetime = 0
    stand.group.send_command(pwm_command(1, 1.0))
    speeds = []
    for _ in range(30):  # 0.3 s: up to speed, before the joint stop at +90°
        speeds.append(stand.group.get_next_feedback().velocity[0])
    rpm = np.mean(speeds[15:]) * 60 / (2 * math.pi)
    assert rpm == pytest.approx(33.0, rel=0.10), f"no-load speed {rpm:.1f} RPM"
    # it is set by the back-EMF: V / (K_e N), less the friction's share
    ideal = 48.0 * 225 / 349
    assert rpm < ideal


# -- thermal -----------------------------------------------------------------------------------
def test_two_node_model_reaches_the_analytic_steady_state():
    fast = ThermalSpec(winding_capacitance=0.05, housing_capacitance=0.2)
    motor = dataclasses.replace(D.motor, resistance_temperature_coefficient=0.0)
    th = TwoNodeThermal(1, fast, motor)
    i = np.array([0.2])
    for _ in range(40000):
        th.step(i, 1e-3)
    p = 0.2**2 * 69.9
    assert th.winding[0] == pytest.approx(25.0 + p * (6.0 + 14.0), rel=1e-3)
    assert th.housing[0] == pytest.approx(25.0 + p * 14.0, rel=1e-3)


def stalled_winding(drivetrain, seconds):
    bank = ActuatorBank(1, drivetrain=drivetrain, noise=False)
    bank.apply_command(pwm_command(1, 1.0))
    temps, est, current = [], [], []
    for k in range(int(seconds * 1000)):
        bank.step(1e-3, Z1, Z1, Z1, Z1)
        if k % 500 == 0:
            temps.append(bank.thermal.winding[0])
            est.append(bank.estimator.winding[0])
            current.append(bank.current[0])
    return np.array(temps), np.array(est), np.array(current)


@pytest.mark.slow
def test_derating_keeps_a_stalled_winding_below_its_limit():
    temps, est, current = stalled_winding(D, 60.0)
    limit = D.thermal.winding_limit
    assert temps[0] < 30 and temps.max() > D.thermal.derating_start  # it heats up a lot
    assert temps.max() < limit
    assert current[-1] < 0.7 * current[0]  # by cutting the current
    np.testing.assert_allclose(est, temps, atol=1.0)  # the online estimate tracks the winding
    hot = dataclasses.replace(
        D, thermal=dataclasses.replace(D.thermal, winding_limit=1000.0, derating_start=900.0)
    )
    temps_hot, _, _ = stalled_winding(hot, 30.0)
    assert temps_hot.max() > limit  # without derating the same stall overheats


# -- spring ------------------------------------------------------------------------------------
@pytest.mark.parametrize("freq", [0.5, 3.0, 10.0])
def test_hysteresis_loop_area_matches_the_standard_linear_solid(freq):
    dt, amp = 1e-4, 0.3
    t = np.arange(0, 4.0 / freq + 2.0, dt)
    d = amp * np.sin(2 * np.pi * freq * t)
    tau = sls_torque(d, dt)
    last = t >= t[-1] - 1.0 / freq  # one period after the transient
    area = -np.trapezoid(d[last], tau[last])  # energy lost per cycle, ∮ tau dd
    w, T, km = 2 * np.pi * freq, D.spring.relaxation_time, D.spring.maxwell_stiffness
    expected = math.pi * amp**2 * km * w * T / (1 + (w * T) ** 2)
    assert area == pytest.approx(expected, rel=0.02)


def test_stand_torque_against_deflection_shows_a_loop():
    stand = TestStand("inertia", noise=False, inertia=2e-3)
    cmd = sim.GroupCommand(1)
    stand.group.command_lifetime = 0
    d, tau = [], []
    for k in range(300):
        cmd.effort = 3.0 * math.sin(2 * math.pi * 4.0 * k / 100)
        stand.group.send_command(cmd)
        stand.group.get_next_feedback()
        tr = stand.truth()
        d.append(tr["deflection"])
        tau.append(tr["spring_torque"])
    d, tau = np.array(d[100:]), np.array(tau[100:])
    k, _, _ = fit_spring_constant(d, tau)
    assert k == pytest.approx(12.0, rel=0.25)
    resid = tau - k * d
    # a loop: the residual is correlated with the deflection rate, not with the deflection
    rate = np.gradient(d)
    assert np.corrcoef(resid, rate)[0, 1] > 0.5


@pytest.mark.slow
def test_least_squares_calibration_on_a_pendulum_recovers_k_within_2_percent():
    mass, length = 1.0, 0.15
    stand = TestStand("pendulum", seed=4, mass=mass, length=length)
    stand.group.command_lifetime = 0
    cmd = sim.GroupCommand(1)
    defl, torque = [], []
    for angle in np.linspace(-1.2, 1.2, 9):
        cmd.position = angle
        stand.group.send_command(cmd)
        for _ in range(150):  # settle
            stand.group.get_next_feedback()
        for _ in range(50):
            fbk = stand.group.get_next_feedback()
            defl.append(fbk.deflection[0])
            torque.append(mass * 9.81 * length * math.sin(fbk.position[0]))  # known load
    k, std, _ = fit_spring_constant(defl, torque)
    assert k == pytest.approx(12.0, rel=0.02)
    assert std < 0.1


def test_least_squares_from_noisy_synthetic_data():
    rng = np.random.default_rng(7)
    d = rng.uniform(-0.5, 0.5, 400)
    noisy_d = d + rng.normal(0, 2e-3, d.size)
    tau = 11.3 * d + 0.2 + rng.normal(0, 0.15, d.size)
    k, std, tau0 = fit_spring_constant(noisy_d, tau, offset=True)
    assert k == pytest.approx(11.3, rel=0.02)
    assert tau0 == pytest.approx(0.2, abs=0.05)
    assert abs(k - 11.3) < 4 * std
    with pytest.raises(ValueError, match="length"):
        fit_spring_constant([0.1, 0.2], [1.0])
    with pytest.raises(ValueError, match="distinct"):
        fit_spring_constant([0.1, 0.1, 0.1], [1.0, 1.0, 1.0])


def test_online_estimator_equals_filterpy_kalman_filter_and_converges():
    import filterpy.kalman as filterpy

    rng = np.random.default_rng(2)
    est = OnlineSpringEstimator(k0=8.0, var0=16.0, torque_noise=0.1, process_noise=1e-6,
                                min_deflection=0.0)  # fmt: skip
    kf = filterpy.KalmanFilter(dim_x=1, dim_z=1)
    kf.x, kf.P, kf.F = np.array([[8.0]]), np.array([[16.0]]), np.eye(1)
    kf.Q, kf.R = np.array([[1e-6]]), np.array([[0.01]])
    for d in rng.uniform(-0.5, 0.5, 300):
        z = 12.0 * d + rng.normal(0, 0.1)
        est.update(z, d, 0.0)
        kf.predict()
        kf.H = np.array([[d]])
        kf.update(np.array([[z]]))
        assert est.k == pytest.approx(kf.x[0, 0], rel=1e-9)
        assert est.var == pytest.approx(kf.P[0, 0], rel=1e-9)
    assert est.k == pytest.approx(12.0, rel=0.02)
    assert est.std < 0.05


def test_online_estimator_equals_filterpy_unscented_filter():
    """Ford et al. run a UKF over k; with z = k d linear in k it gives the same estimate."""
    from filterpy import kalman

    rng = np.random.default_rng(5)
    est = OnlineSpringEstimator(k0=9.0, var0=9.0, torque_noise=0.2, process_noise=1e-6,
                                min_deflection=0.0)  # fmt: skip
    points = kalman.MerweScaledSigmaPoints(1, alpha=0.5, beta=2.0, kappa=0.0)
    d_now = [0.0]
    ukf = kalman.UnscentedKalmanFilter(dim_x=1, dim_z=1, dt=1.0, hx=lambda x: x * d_now[0],
                                       fx=lambda x, dt: x, points=points)  # fmt: skip
    ukf.x, ukf.P, ukf.Q, ukf.R = np.array([9.0]), np.array([[9.0]]), np.array([[1e-6]]), 0.04
    for d in rng.uniform(-0.5, 0.5, 200):
        z = 12.0 * d + rng.normal(0, 0.2)
        est.update(z, d, 0.0)
        d_now[0] = d
        ukf.predict()
        ukf.update(np.array([z]))
        assert est.k == pytest.approx(ukf.x[0], rel=1e-6)
        assert est.var == pytest.approx(ukf.P[0, 0], rel=1e-6)


def test_online_estimator_gate_rejects_fast_or_small_samples():
    est = OnlineSpringEstimator(k0=10.0, max_speed=0.5, min_deflection=0.02)
    assert not est.update(1.2, 0.1, output_speed=2.0)
    assert not est.update(0.12, 0.01, output_speed=0.0)
    assert not est.update(math.nan, 0.1)
    assert est.accepted == 0 and est.k == 10.0
    assert est.update(1.2, 0.1, output_speed=0.1)


@pytest.mark.slow
def test_online_calibration_from_motor_current_on_the_stand():
    stand = TestStand("locked", seed=5)
    stand.group.command_lifetime = 0
    cmd = sim.GroupCommand(1)
    est = OnlineSpringEstimator(k0=8.0, var0=25.0, torque_noise=0.2)
    eta_n_kt = 0.75 * 349 * 0.0374
    for k in range(400):
        cmd.effort = 4.0 * math.sin(2 * math.pi * 0.25 * k / 100)
        stand.group.send_command(cmd)
        fbk = stand.group.get_next_feedback()
        motor_torque = eta_n_kt * fbk.motor_winding_current[0]
        est.update(motor_torque, fbk.deflection[0], fbk.motor_velocity[0] / 349)
    assert est.k == pytest.approx(12.0, rel=0.05)
    assert est.accepted > 100


# -- firmware bank -----------------------------------------------------------------------------
def test_bank_is_vectorised_exactly():
    cmds = []
    for i in range(3):
        c = sim.GroupCommand(1)
        c.position = 0.1 * (i + 1)
        c.velocity = [0.0, math.nan, 0.5][i]
        c.control_strategy = [4, 3, 2][i]
        c.position_kp = [10.0, 4.0, 8.0][i]
        cmds.append(c)
    multi = sim.GroupCommand(3)
    multi.position = [0.1, 0.2, 0.3]
    multi.velocity = [0.0, math.nan, 0.5]
    multi.control_strategy = [4, 3, 2]
    multi.position_kp = [10.0, 4.0, 8.0]
    bank3 = ActuatorBank(3, noise=False)
    bank3.apply_command(multi)
    singles = [ActuatorBank(1, noise=False) for _ in range(3)]
    for b, c in zip(singles, cmds, strict=True):
        b.apply_command(c)
    rng = np.random.default_rng(0)
    for _ in range(200):
        x = rng.normal(0, 0.2, (4, 3))
        tau3 = bank3.step(1e-3, *x)
        tau1 = [b.step(1e-3, *x[:, [i]])[0] for i, b in enumerate(singles)]
        np.testing.assert_allclose(tau3, tau1, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("strategy", [2, 3, 4])
def test_bank_cascade_matches_three_pid_loops(strategy):
    """The bank's firmware equals three PID objects wired as HEBI documents the strategy."""
    from seasnake_edu.actuator import PID

    rng = np.random.default_rng(strategy)
    gains = {}
    for loop in ("position", "velocity", "effort"):
        gains[loop] = dict(kp=rng.uniform(0.1, 2), ki=rng.uniform(0, 0.01), i_clamp=0.3,
                           kd=rng.uniform(0, 0.5), feed_forward=rng.uniform(0, 0.2),
                           dead_zone=0.005, punch=0.01, output_lowpass=rng.uniform(0.3, 1),
                           target_lowpass=rng.uniform(0.5, 1), d_on_error=bool(rng.integers(2)),
                           min_output=-3.0, max_output=3.0)  # fmt: skip
    cmd = sim.GroupCommand(1)
    cmd.control_strategy = strategy
    for loop, g in gains.items():
        for name, value in g.items():
            setattr(cmd, f"{loop}_{name}", value)
    cmd.position, cmd.velocity, cmd.effort = 0.4, -0.3, 0.2
    bank = ActuatorBank(1, noise=False)
    bank.apply_command(cmd)
    f32 = lambda x: x if isinstance(x, bool) else float(np.float32(x))  # the command's dtype
    pids = {loop: PID(**{k: f32(v) for k, v in g.items()}) for loop, g in gains.items()}
    res = D.encoder.resolution
    for _ in range(100):
        ma, mv, oa, ov = rng.normal(0, 0.3, 4)
        bank.step(1e-3, np.array([ma]), np.array([mv]), np.array([oa]), np.array([ov]))
        pos = round(oa / res) * res
        effort = 12.0 * (round(ma / res) * res - pos)
        p = pids["position"].update(0.4, pos)
        v = pids["velocity"].update(f32(-0.3), mv)  # the velocity loop sees the motor side
        into = f32(0.2) + (p if strategy in (2, 4) else 0.0) + (v if strategy == 2 else 0.0)
        e = pids["effort"].update(into, effort)
        pwm = e + (v if strategy in (3, 4) else 0.0) + (p if strategy == 3 else 0.0)
        assert bank.pwm[0] == pytest.approx(np.clip(pwm, -1, 1), abs=1e-12)


def test_nan_targets_switch_loops_off_and_all_nan_is_limp():
    bank = ActuatorBank(1, noise=False)
    cmd = sim.GroupCommand(1)
    cmd.velocity = 1.0  # position NaN: velocity loop only
    bank.apply_command(cmd)
    bank.step(1e-3, Z1, Z1, Z1, Z1)
    assert bank.pwm[0] > 0
    assert np.isnan(bank.effort_target[0])  # Strategy 4: velocity feeds the PWM directly
    cmd.velocity = math.nan
    cmd.effort = math.nan
    bank.apply_command(cmd)
    tau = bank.step(1e-3, Z1, np.array([0.3]), Z1, Z1)
    assert bank.current[0] == 0.0 and tau[0] == 0.0


def test_strategy_wiring():
    """Which loop outputs reach the effort target (HEBI's enum: 2 = P and V feed T,
    3 = P, V and T feed the PWM, 4 = P feeds T and V feeds the PWM)."""
    x = np.array([0.0])
    g = ActuatorBank(1).gains
    v_out = (g["velocity_kp"][0] + g["velocity_feed_forward"][0] + g["velocity_ki"][0]) * 0.2
    p_out = g["position_kp"][0] * 0.1
    for strategy, expected in [(2, 0.5 + p_out + v_out), (3, 0.5), (4, 0.5 + p_out)]:
        bank = ActuatorBank(1, noise=False)
        cmd = sim.GroupCommand(1)
        cmd.control_strategy = strategy
        cmd.position, cmd.velocity, cmd.effort = 0.1, 0.2, 0.5
        cmd.velocity_output_lowpass = 1.0
        bank.apply_command(cmd)
        bank.step(1e-3, x, x, x, x)
        assert bank.effort_target[0] == pytest.approx(expected, rel=1e-6), strategy


def test_direct_pwm_and_off():
    bank = ActuatorBank(1, noise=False)
    bank.apply_command(pwm_command(1, -0.4))
    bank.step(1e-3, Z1, Z1, Z1, Z1)
    assert bank.pwm[0] == pytest.approx(-0.4)
    off = sim.GroupCommand(1)
    off.control_strategy = "Off"
    off.position = 0.5
    bank.apply_command(off)
    tau = bank.step(1e-3, Z1, Z1, Z1, Z1)
    assert tau[0] == 0.0 and bank.pwm[0] == 0.0


def test_bank_accepts_a_hebi_py_command():
    import hebi

    bank = ActuatorBank(2, noise=False)
    cmd = hebi.GroupCommand(2)
    cmd.position = [0.2, -0.2]
    cmd.position_kp = 6.0
    bank.apply_command(cmd)
    assert bank.gains["position_kp"] == pytest.approx([6.0, 6.0])
    np.testing.assert_array_equal(bank.strategy, [4, 4])  # 0 from hebi-py means "unset"
    tau = bank.step(1e-3, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))
    assert tau[0] > 0 > tau[1]
    bad = hebi.GroupCommand(2)
    bad.velocity_kp = -1.0
    with pytest.raises(ValueError, match="kp"):
        bank.apply_command(bad)
    assert bank.gains["velocity_kp"] == pytest.approx([0.1, 0.1])


def test_hebi_py_commands_with_unset_fields_leave_them_alone():
    import hebi

    from seasnake_edu.sim.hebi_fields import hebi_field_mask

    # The [dev] extra's hebi-py (2.15) exposes which fields are set: a None here means the
    # private interface changed and the fallback (reading values) would be tested instead.
    probe = hebi.GroupCommand(2)
    probe.velocity = [0.5, -0.5]
    np.testing.assert_array_equal(hebi_field_mask(probe, "position"), [False, False])
    np.testing.assert_array_equal(hebi_field_mask(probe, "velocity"), [True, True])
    bank = ActuatorBank(2, noise=False)
    move = hebi.GroupCommand(2)
    move.velocity = [0.5, -0.5]  # position unset: reads 0.0 in hebi-py, but is not a target
    bank.apply_command(move)
    assert np.isnan(bank.targets["position"]).all()
    np.testing.assert_allclose(bank.targets["velocity"], [0.5, -0.5])
    gains = hebi.GroupCommand(2)
    gains.effort_kp = 0.5  # a gains-only command: the targets stay
    bank.apply_command(gains)
    np.testing.assert_allclose(bank.targets["velocity"], [0.5, -0.5])
    assert bank.gains["effort_kp"] == pytest.approx([0.5, 0.5])
    assert bank.gains["effort_d_on_error"].tolist() == [False, False]  # unset: kept
    off = hebi.GroupCommand(2)
    off.control_strategy = "Off"  # 0, set on purpose
    off.velocity = 0.5
    bank.apply_command(off)
    np.testing.assert_array_equal(bank.strategy, [0, 0])
    assert bank.step(1e-3, *np.zeros((4, 2))).tolist() == [0.0, 0.0]


def test_bad_commands_and_steps_leave_the_bank_untouched():
    bank = ActuatorBank(2, noise=False)
    good = sim.GroupCommand(2)
    good.position = 0.3
    bank.apply_command(good)
    before = bank.gains
    with pytest.raises(ValueError, match="modules"):
        bank.apply_command(sim.GroupCommand(3))
    with pytest.raises(ValueError, match="shape"):
        bank.step(1e-3, np.zeros(3), np.zeros(2), np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="dt"):
        bank.step(5e-3, *np.zeros((4, 2)))
    for name in before:
        np.testing.assert_array_equal(bank.gains[name], before[name])
    np.testing.assert_allclose(bank.targets["position"], 0.3)
    with pytest.raises(ValueError, match="n_modules"):
        ActuatorBank(0)


def test_reset_and_limp():
    bank = ActuatorBank(2, noise=False)
    cmd = sim.GroupCommand(2)
    cmd.position = 0.3
    cmd.position_kp = 2.0
    cmd.control_strategy = 3
    bank.apply_command(cmd)
    bank.step(1e-3, *np.zeros((4, 2)))
    bank.set_limp([True, False])
    tau = bank.step(1e-3, *np.zeros((4, 2)))
    assert tau[0] == 0.0 and tau[1] != 0.0
    bank.reset_modules([False, True])
    assert bank.gains["position_kp"][1] == 10.0 and bank.gains["position_kp"][0] == 2.0
    assert bank.strategy[1] == 4 and bank.strategy[0] == 3
    assert np.isnan(bank.targets["position"]).all()
    reset = sim.GroupCommand(2)
    reset.reset = [True, False]
    bank.apply_command(reset)
    assert bank.gains["position_kp"][0] == 10.0


def test_firmware_keeps_its_1khz_rate_when_the_physics_steps_faster():
    bank = ActuatorBank(1, noise=False)
    cmd = sim.GroupCommand(1)
    cmd.position = 0.5
    bank.apply_command(cmd)
    pwms, currents = [], []
    for k in range(12):
        x = np.array([0.001 * k])
        bank.step(2.5e-4, x, np.array([0.5]), x, np.array([0.5]))
        pwms.append(bank.pwm[0])
        currents.append(bank.current[0])
    # the first step runs a tick, then one every four 0.25 ms steps; PWM is held in between
    assert len(set(pwms[0:3])) == 1 and len(set(pwms[3:7])) == 1 and len(set(pwms[7:11])) == 1
    assert pwms[2] != pwms[3] != pwms[7]
    assert all(np.isfinite(currents))


def test_sensors_quantise_to_the_encoder_resolution():
    bank = ActuatorBank(1, noise=False)
    x = np.array([0.123456])
    bank.step(1e-3, x, Z1, x + 0.01, Z1)
    res = D.encoder.resolution
    pos = bank.sensed["position"][0]
    assert pos / res == pytest.approx(round(pos / res), abs=1e-9)
    assert abs(pos - 0.133456) <= res / 2
    assert bank.sensed["deflection"][0] == pytest.approx(-0.01, abs=res)
    fbk = sim.GroupFeedback(1)
    bank.fill_feedback(fbk)
    assert fbk.effort[0] == pytest.approx(12.0 * bank.sensed["deflection"][0], rel=1e-6)
    assert fbk.voltage[0] == pytest.approx(48.0)
