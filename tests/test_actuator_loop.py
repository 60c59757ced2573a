"""The gear's play and stiction in the test stand's physics, a hand on its load, and a
controller of one's own in the loop (``actuator.loop``): against analytic results, the numpy
reference, the firmware's own loop and the behaviour Lab 4 teaches."""

import doctest
import math

import mujoco
import numpy as np
import pytest

import seasnake_edu.sim as sim
from seasnake_edu.actuator import PID, TestStand, loop
from seasnake_edu.actuator import stand as stand_module
from seasnake_edu.actuator.loop import oscillation, pid_controller, run_controller, step_metrics
from seasnake_edu.specs import STAND_PUNCH_GAINS


def library_update(gains, state, target, measured, dt):
    """The library's PID with the signature Lab 4's pid_update has."""
    pid = state or PID(shape=np.shape(measured), **gains)
    return pid.update(target, measured, dt), pid


def position_run(load, gains, target, seconds, rate=100.0, **stand_options):
    stand = TestStand(load, feedback_frequency=rate, **stand_options)
    run = run_controller(stand.group, pid_controller(library_update, gains, target, rate), seconds)
    return stand, run


# -- the gear's play ----------------------------------------------------------------------
def test_the_play_is_a_dead_band_of_the_spring_and_the_encoder_sees_the_spring():
    play = 0.02
    stand = TestStand("locked", backlash=play, noise=False)
    assert stand.model.tendon_lengthspring[0].tolist() == [-play / 2, play / 2]
    d, k = stand.data, stand.bank.drivetrain.spring.stiffness
    out_dof = stand.model.joint("output").dofadr[0]
    for motor_side, spring_deflection in (
        (0.006, 0.0),
        (-0.0099, 0.0),
        (0.016, 0.006),
        (-0.03, -0.02),
    ):
        d.qpos[stand._qm], d.qpos[stand._qo] = motor_side, 0.0
        d.qvel[:] = 0.0
        mujoco.mj_forward(stand.model, d)
        # MuJoCo's spring pushes the output only beyond the play, by k times the excess
        assert d.qfrc_passive[out_dof] == pytest.approx(k * spring_deflection, abs=1e-12)
        stand.coupling.apply()  # one firmware tick on this state
        sensed = stand.bank.sensed["deflection"][0]
        assert sensed == pytest.approx(spring_deflection, abs=stand.bank._res / 2 + 1e-15)
        assert stand.truth()["deflection"] == pytest.approx(spring_deflection, abs=1e-15)
    with pytest.raises(ValueError, match="backlash must lie in"):
        TestStand("free", backlash=0.2)


def test_the_coupling_refuses_a_dead_band_that_misses_zero():
    xml = """<mujoco><worldbody>
      <body name="gear"><joint name="motor" type="hinge"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>
      <body name="load"><joint name="out" type="hinge"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody>
      <tendon><fixed name="s" stiffness="12" springlength="0.01 0.02">
        <joint joint="motor" coef="1"/><joint joint="out" coef="-1"/></fixed></tendon></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    from seasnake_edu.actuator import ActuatorBank, MujocoCoupling

    with pytest.raises(ValueError, match="must hold 0"):
        MujocoCoupling(model, mujoco.MjData(model), ActuatorBank(1), ["motor"], ["out"])


def test_play_and_stiction_run_bit_for_bit_as_the_numpy_reference(monkeypatch):
    """The compiled kernel's play (spring input, friction stop force, hysteresis rate) against
    the coupling's numpy path, on a run that crosses the play many times."""
    from functools import partial

    from seasnake_edu.actuator import ActuatorBank

    options = dict(inertia=0.01, backlash=0.014, stiction=0.3, seed=3, feedback_frequency=1000.0)
    fast = TestStand("inertia", **options)
    monkeypatch.setattr(stand_module, "ActuatorBank", partial(ActuatorBank, compiled=False))
    slow = TestStand("inertia", **options)
    assert fast.coupling._compiled and not slow.coupling._compiled
    cmd = sim.GroupCommand(1)
    for stand in (fast, slow):
        stand.group.command_lifetime = 0
    for k in range(400):  # a torque that reverses every 40 ms: the gear crosses its play
        cmd.effort = 0.4 * math.copysign(1.0, math.sin(2 * math.pi * k / 80))
        rows = []
        for stand in (fast, slow):
            stand.group.send_command(cmd)
            fbk = stand.group.get_next_feedback()
            truth = stand.truth()
            rows.append([fbk.position[0], fbk.effort[0], fbk.deflection[0], *truth.values()])
        np.testing.assert_array_equal(rows[0], rows[1], err_msg=f"tick {k}")


def test_backlash_makes_a_stiff_loop_cycle_and_the_dead_zone_stops_it():
    """Lab 4's Q2 on the stand: kp 10 N·m/rad with little damping on a flywheel."""
    gains = dict(kp=10.0, kd=100.0, min_output=-6.0, max_output=6.0)
    amplitude = {}
    for play in (0.0, 0.014):
        _, run = position_run("inertia", gains, 0.3, 2.5, inertia=0.01, backlash=play, seed=1)
        amplitude[play] = oscillation(run["time"], run["position"][:, 0], start=1.5)["amplitude"]
    assert amplitude[0.0] < 0.01 < 0.025 < amplitude[0.014]  # the play alone keeps it cycling
    _, run = position_run(
        "inertia", {**gains, "dead_zone": 0.03}, 0.3, 2.5, inertia=0.01, backlash=0.014, seed=1
    )
    late = run["time"] >= 1.5
    assert np.all(run["command"][late, 0] == 0.0)  # the loop is silent
    assert np.max(np.abs(0.3 - run["position"][late, 0])) < 0.03


def test_stiction_leaves_about_a_sixth_over_kp_and_punch_removes_it():
    """A proportional-derivative loop through the torque loop stops short by about
    stiction / (6 kp); the example punch gains bring it into their dead zone."""
    errors = {}
    for stiction in (0.4, 0.8):
        _, run = position_run("inertia", {"kp": 3.0, "kd": 200.0}, 0.3, 2.0,
                              inertia=0.015, stiction=stiction)  # fmt: skip
        errors[stiction] = 0.3 - run["position"][-1, 0]
        assert errors[stiction] == pytest.approx(stiction / (6 * 3.0), rel=0.3)
    assert errors[0.8] > 1.7 * errors[0.4]
    gains = STAND_PUNCH_GAINS.position.as_dict()
    for update in ("controller", "firmware"):
        stand = TestStand("inertia", feedback_frequency=100.0, inertia=0.015, stiction=0.8)
        if update == "controller":
            control = pid_controller(library_update, gains, 0.3, 100.0)
            run = run_controller(stand.group, control, 2.5)
        else:
            cmd = sim.GroupCommand(1)
            cmd.control_strategy = STAND_PUNCH_GAINS.control_strategy
            for name, value in gains.items():
                setattr(cmd, f"position_{name}", value)
            stand.group.send_command(cmd)
            run = run_controller(stand.group, lambda t, fbk: 0.3, 2.5, field="position")
        assert abs(0.3 - run["position"][-1, 0]) < 0.012, update


# -- a hand on the load ---------------------------------------------------------------------
def test_hold_keeps_the_output_against_the_motor_and_release_lets_it_go():
    stand = TestStand("pendulum", noise=False)
    stand.group.command_lifetime = 0
    cmd = sim.GroupCommand(1)
    cmd.effort = 1.0
    stand.hold(0.1)
    assert stand.held
    for _ in range(30):
        stand.group.send_command(cmd)
        fbk = stand.group.get_next_feedback()
    assert fbk.position[0] == pytest.approx(0.1, abs=2e-3)
    assert fbk.effort[0] == pytest.approx(1.0, abs=0.1)  # the spring wound against the hand
    stand.release()
    assert not stand.held
    for _ in range(30):
        stand.group.send_command(cmd)
        fbk = stand.group.get_next_feedback()
    assert fbk.position[0] > 0.3  # 1 N·m lifts the 0.2 kg pendulum on 0.15 m past 0.3 rad
    with pytest.raises(ValueError, match="angle must lie in"):
        stand.hold(4.0)
    locked = TestStand("locked")
    assert locked.held
    with pytest.raises(ValueError, match="clamped at 0 for good"):
        locked.release()


# -- the loop -------------------------------------------------------------------------------
def test_run_controller_calls_at_the_feedback_rate_and_records_what_it_sent():
    calls = []

    def controller(t, fbk):
        calls.append((t, fbk.position.copy()))
        return np.array([2.0 + 0.001 * len(calls)])

    fired = []
    stand = TestStand("locked", feedback_frequency=1000.0)
    run = run_controller(stand.group, controller, 0.3, events=[(0.02, lambda: fired.append(1))])
    assert len(calls) == 300 and fired == [1]  # every 1 ms firmware tick, for 0.3 s
    np.testing.assert_allclose(run["time"], np.arange(300) * 1e-3)
    np.testing.assert_allclose(run["command"][:, 0], 2.0 + 0.001 * np.arange(1, 301))
    assert set(run) == {"time", "command", "position", "velocity", "effort", "deflection"}
    assert run["position"].shape == (300, 1)
    # the torque set-point reached the firmware: the locked output's spring winds to it
    assert run["effort"][-1, 0] == pytest.approx(2.3, abs=0.1)


def test_several_groups_are_one_vector_and_hebi_py_commands_work_too():
    hebi = pytest.importorskip("hebi")
    stands = [TestStand("inertia", feedback_frequency=100.0, seed=s) for s in (1, 2)]
    control = pid_controller(library_update, {"kp": 4.0, "kd": 200.0}, [0.3, -0.2], 100.0)
    run = run_controller([s.group for s in stands], control, 1.5, hebi=hebi)
    np.testing.assert_allclose(run["position"][-1], [0.3, -0.2], atol=0.01)
    alone = TestStand("inertia", feedback_frequency=100.0, seed=2)
    control = pid_controller(library_update, {"kp": 4.0, "kd": 200.0}, -0.2, 100.0)
    np.testing.assert_array_equal(run_controller(alone.group, control, 1.5)["position"][:, 0],
                                  run["position"][:, 1])  # fmt: skip


def test_a_controller_at_every_tick_reproduces_the_firmware_position_loop():
    """Strategy 2's position loop is the same PID as one's own at 1 kHz driving effort (one
    tick later: the feedback is the sample the firmware took at the start of the tick)."""
    gains = dict(kp=5.0, kd=150.0, ki=0.005, i_clamp=0.3, min_output=-4.0, max_output=4.0)
    mine = position_run("pendulum", gains, 0.4, 1.0, rate=1000.0, noise=False)[1]
    stand = TestStand("pendulum", feedback_frequency=1000.0, noise=False)
    cmd = sim.GroupCommand(1)
    cmd.control_strategy = 2
    for name, value in gains.items():
        setattr(cmd, f"position_{name}", value)
    stand.group.send_command(cmd)
    firmware = run_controller(stand.group, lambda t, fbk: 0.4, 1.0, field="position")
    difference = np.abs(mine["position"][:, 0] - firmware["position"][:, 0])
    assert difference.max() < 0.01
    assert step_metrics(firmware["time"], firmware["position"][:, 0], 0.4)["rise_time"] < 0.3


def test_run_controller_refuses_what_it_cannot_run():
    stand = TestStand("free")
    with pytest.raises(ValueError, match="field must be one of"):
        run_controller(stand.group, lambda t, f: 0.0, 0.1, field="pwm")
    with pytest.raises(ValueError, match="seconds must be a positive number"):
        run_controller(stand.group, lambda t, f: 0.0, -1.0)
    with pytest.raises(TypeError, match="callable"):
        run_controller(stand.group, 3.0, 0.1)
    with pytest.raises(TypeError, match="not a hebi-py group"):
        run_controller(object(), lambda t, f: 0.0, 0.1)
    other = TestStand("free", feedback_frequency=50.0)
    with pytest.raises(ValueError, match="share one feedback_frequency"):
        run_controller([stand.group, other.group], lambda t, f: 0.0, 0.1)
    with pytest.raises(ValueError, match="events are"):
        run_controller(stand.group, lambda t, f: 0.0, 0.1, events=[(0.0, "release")])
    with pytest.raises(ValueError, match="rate must be positive"):
        pid_controller(library_update, {}, 0.0, 0.0)


# -- measuring a response -------------------------------------------------------------------
def test_step_metrics_of_analytic_responses():
    t = np.linspace(0.0, 10.0, 100_001)
    tau = 0.5
    m = step_metrics(t, 2.0 * (1 - np.exp(-t / tau)), target=2.0)
    assert m["rise_time"] == pytest.approx(tau * math.log(9), rel=1e-4)  # 10 % to 90 %
    assert m["settling_time"] == pytest.approx(tau * math.log(50), rel=1e-3)  # the 2 % band
    assert m["overshoot"] == 0.0 and abs(m["steady_state_error"]) < 1e-6
    # a second-order step, zeta 0.3: overshoot exp(-zeta pi / sqrt(1 - zeta^2)), from -1 to 1
    zeta, wn = 0.3, 8.0
    wd = wn * math.sqrt(1 - zeta**2)
    unit = 1 - np.exp(-zeta * wn * t) * (
        np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)
    )
    m = step_metrics(t, -1.0 + 2.0 * unit, target=1.0)
    assert m["overshoot"] == pytest.approx(
        math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-4
    )
    assert m["peak"] == pytest.approx(1.0 + 2.0 * m["overshoot"], rel=1e-9)
    # a late step, from where the response is when it starts
    m = step_metrics(
        t, np.where(t < 1.0, 0.3, 0.3 + 0.2 * (1 - np.exp(-(t - 1.0) / tau))), 0.5, start=1.0
    )
    assert m["rise_time"] == pytest.approx(tau * math.log(9), rel=1e-3)
    assert math.isinf(step_metrics(t[:100], t[:100], target=5.0)["rise_time"])
    for bad, match in (((t, t[:-1]), "same length"), ((t[::-1], t), "increase"),
                       ((t, np.full_like(t, np.nan)), "finite")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            step_metrics(*bad, target=1.0)
    with pytest.raises(ValueError, match="step is zero"):
        step_metrics(t, np.zeros_like(t), target=0.0)


def test_oscillation_of_a_sine_and_of_a_constant():
    t = np.arange(0.0, 3.0, 1e-3)
    r = oscillation(t, 0.3 + 0.02 * np.sin(2 * np.pi * 3.0 * t + 0.4), start=1.0)
    assert r["amplitude"] == pytest.approx(0.02, rel=1e-3)
    assert r["period"] == pytest.approx(1 / 3.0, rel=1e-4)
    assert r["mean"] == pytest.approx(0.3, abs=1e-4)
    flat = oscillation(t, np.full_like(t, 0.1))
    assert flat["amplitude"] == 0.0 and math.isnan(flat["period"])


def test_the_examples_in_the_docstrings_run():
    runner = doctest.DocTestRunner()
    finder = doctest.DocTestFinder()
    tests = finder.find(loop) + finder.find(TestStand.hold, "hold", module=stand_module)
    for test in tests:
        runner.run(test)
    assert runner.tries >= 10 and runner.failures == 0
