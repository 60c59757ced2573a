"""The test stand as a module on the simulated network: Lookup, logs, the firmware's spring
calibration, the loads' size ranges, ground truth at the sample instant, and the rubber's
hysteresis against the standard linear solid's closed form."""

import math

import numpy as np
import pytest

import seasnake_edu.sim as hebi
from seasnake_edu.actuator import TestStand
from seasnake_edu.actuator.stand import PARAMETERS, SIZE_RANGES, drivetrain_with
from seasnake_edu.specs.actuator import SEA_SNAKE_DRIVETRAIN, SpringSpec


@pytest.fixture
def stand_on_the_network():
    stand = hebi.start_stand(load="locked", seed=1)
    yield stand
    stand.close()


def _push(group, effort, samples):
    cmd = hebi.GroupCommand(group.size)
    cmd.effort = effort
    for _ in range(samples):
        group.send_command(cmd)
        fbk = group.get_next_feedback()
    return fbk


def test_lookup_finds_the_stand_as_module_sa01(stand_on_the_network):
    stand = stand_on_the_network
    lookup = hebi.Lookup()
    (entry,) = list(lookup.entrylist)
    assert (entry.family, entry.name) == ("SEA-Snake", "SA01")
    assert entry.mac_address.startswith("D8:80:39:")
    by_name = lookup.get_group_from_names(["SEA-Snake"], ["SA01"])
    by_family = lookup.get_group_from_family("SEA-Snake")
    assert by_name.size == by_family.size == 1
    assert lookup.get_group_from_names(["SEA-Snake"], ["SA02"], timeout_ms=0) is None
    # the group from Lookup drives this stand: 2 N·m held against the clamp winds the spring
    fbk = _push(by_name, 2.0, 60)
    assert stand.truth()["spring_torque"] == pytest.approx(2.0, abs=0.1)
    assert fbk.effort[0] == pytest.approx(2.0, abs=0.1)
    # a second group of the same module sees the same module (the same simulated time)
    assert by_family.get_next_feedback().hardware_receive_time[0] > 0.5


def test_the_last_started_robot_hides_the_stand_and_close_removes_it():
    stand = hebi.start_stand(load="free")
    snake = hebi.start(n_modules=3)
    assert hebi.Lookup().get_group_from_family("SEA-Snake").size == 3
    snake.close()
    assert hebi.Lookup().get_group_from_family("SEA-Snake").size == 1
    with stand:  # the stand as a context manager closes itself
        pass
    assert stand.closed
    assert hebi.Lookup().get_group_from_family("*", timeout_ms=0) is None
    with pytest.raises(RuntimeError, match="closed"):
        stand.make_group()


def test_make_group_takes_the_stands_defaults_and_only_its_one_module():
    stand = TestStand("free", feedback_frequency=200.0, command_lifetime=100)
    group = stand.make_group()
    assert group.feedback_frequency == 200.0 and group.command_lifetime == 100
    assert stand.make_group([0], command_lifetime=0).command_lifetime == 0
    with pytest.raises(ValueError, match="one module"):
        stand.make_group([0, 1])


def test_start_stand_passes_its_options_and_checks_them():
    stand = hebi.start_stand(load="pendulum", mass=0.5, length=0.3, spring_stiffness=9.0)
    try:
        assert stand.sizes["mass"] == 0.5 and stand.sizes["length"] == 0.3
        assert stand.bank.drivetrain.spring.stiffness == 9.0
    finally:
        stand.close()
    with pytest.raises(ValueError, match="load must be one of"):
        hebi.start_stand(load="wall")
    assert "start_stand" in hebi.__all__


def test_a_log_of_the_stand_replays_what_the_group_reported(tmp_path):
    stand = hebi.start_stand(load="locked", seed=2)
    try:
        group = hebi.Lookup().get_group_from_names(["SEA-Snake"], ["SA01"])
        path = group.start_log(str(tmp_path), "push")
        seen = []
        cmd = hebi.GroupCommand(1)
        for j in range(50):
            cmd.effort = 3.0 * math.sin(j / 10)
            group.send_command(cmd)
            fbk = group.get_next_feedback()
            seen.append((fbk.deflection[0], fbk.effort[0], fbk.motor_position[0]))
        log = group.stop_log()
    finally:
        stand.close()
    replayed = hebi.util.load_log(path)
    assert len(log) == len(replayed) == 50
    again = [(f.deflection[0], f.effort[0], f.motor_position[0]) for f in replayed.feedback_iterate]
    np.testing.assert_array_equal(np.array(again), np.array(seen))
    np.testing.assert_array_equal(replayed.deflection[:, 0], np.array(seen)[:, 0])
    assert stand.group.start_log(str(tmp_path), "own").endswith("own.hebilog")  # the stand's own
    assert len(stand.group.stop_log()) == 0


def test_the_firmware_computes_effort_with_its_own_spring_constant():
    """With a calibration off from the rubber, effort is the firmware's k times the deflection,
    the torque loop holds that effort, so the spring's true torque is k_true / k_fw of it."""
    stand = TestStand("locked", noise=False, spring_stiffness=10.0, firmware_spring_constant=12.5)
    group = stand.make_group(command_lifetime=0)
    assert group.request_info().spring_constant[0] == pytest.approx(12.5)
    fbk = _push(group, 3.0, 80)
    truth = stand.truth()
    assert fbk.effort[0] == pytest.approx(12.5 * fbk.deflection[0], rel=1e-6)
    assert fbk.effort[0] == pytest.approx(3.0, abs=0.2)  # what the torque loop holds
    # at rest (the rubber relaxed) the spring's torque is the true k times the same deflection
    assert truth["spring_torque"] == pytest.approx(fbk.effort[0] * 10.0 / 12.5, abs=0.01)
    assert truth["spring_torque"] == pytest.approx(10.0 * truth["deflection"], abs=0.01)
    # a command sets the firmware's constant; a reset restores the stand's calibration
    cmd = hebi.GroupCommand(1)
    cmd.spring_constant = 10.0
    group.send_command(cmd)
    assert group.request_info().spring_constant[0] == pytest.approx(10.0)
    reset = hebi.GroupCommand(1)
    reset.reset = True
    group.send_command(reset)
    assert group.request_info().spring_constant[0] == pytest.approx(12.5)


def test_the_calibration_is_a_checked_parameter_of_the_spring_spec():
    assert PARAMETERS["firmware_spring_constant"] == ("spring", "calibration", 4.0, 40.0)
    spring = drivetrain_with(SEA_SNAKE_DRIVETRAIN, firmware_spring_constant=11.0).spring
    assert (spring.stiffness, spring.calibration, spring.firmware_constant) == (12.0, 11.0, 11.0)
    # without a calibration the firmware knows the true stiffness, whatever it is
    assert SpringSpec(stiffness=9.0).firmware_constant == 9.0
    with pytest.raises(ValueError, match="calibration must be positive"):
        SpringSpec(calibration=-1.0)
    with pytest.raises(ValueError, match=r"firmware_spring_constant must lie in \[4, 40\]"):
        TestStand("locked", firmware_spring_constant=2.0)


@pytest.mark.parametrize("name", sorted(SIZE_RANGES))
def test_each_size_has_a_checked_range(name):
    low, high = SIZE_RANGES[name]
    load = {"inertia": "inertia", "output_inertia": "free"}.get(name, "pendulum")
    for bad in (high * 1.5, low / 2):
        with pytest.raises(ValueError, match=rf"{name} must lie in \[{low:g}, {high:g}\]"):
            TestStand(load, **{name: bad})
    with pytest.raises(ValueError, match=f"{name} must be a number"):
        TestStand(load, **{name: "big"})
    # both ends of the range give a stand that holds a step without blowing up
    for value in (low, high):
        stand = TestStand(load, noise=False, **{name: value})
        group = stand.make_group(command_lifetime=0)
        cmd = hebi.GroupCommand(1)
        cmd.position = 0.8
        group.send_command(cmd)
        rows = [group.get_next_feedback().position[0] for _ in range(60)]
        assert np.isfinite(rows).all() and stand.sizes[name] == value


def test_truth_is_taken_at_the_feedback_sample():
    """Noise off: the feedback's deflection is the truth's deflection quantised, even at 3 Hz
    where 1 ms of lag would be several counts."""
    stand = TestStand("locked", noise=False)
    group = stand.make_group(command_lifetime=0)
    resolution = stand.bank.drivetrain.encoder.resolution
    cmd = hebi.GroupCommand(1)
    worst, rate = 0.0, 0.0
    for j in range(100):
        cmd.effort = 3.0 * math.sin(2 * math.pi * 3.0 * j / 100)
        group.send_command(cmd)
        fbk = group.get_next_feedback()
        truth = stand.truth()
        worst = max(worst, abs(fbk.deflection[0] - truth["deflection"]))
        rate = max(rate, abs(truth["motor_velocity"] - truth["output_velocity"]))
        assert truth["time"] == pytest.approx(fbk.hardware_receive_time[0] - 1e-3)
    assert worst <= resolution * 1.01  # two readings, each within half a count
    assert rate * 1e-3 > 4 * resolution  # so a 1 ms lag would show


def _locked_cycle(frequency, **parameters):
    """Deflection (feedback) and true spring torque over the last two of three cycles."""
    stand = TestStand("locked", seed=6, **parameters)
    group = stand.make_group(command_lifetime=0)
    n = int(round(100 / frequency))
    cmd = hebi.GroupCommand(1)
    d, tau = [], []
    for j in range(3 * n):
        cmd.effort = 3.0 * math.sin(2 * math.pi * j / n)
        group.send_command(cmd)
        d.append(group.get_next_feedback().deflection[0])
        tau.append(stand.truth()["spring_torque"])
    return np.array(d[n:]), np.array(tau[n:]), 100.0 / n


def test_the_rubbers_loop_is_the_standard_linear_solids():
    """A spring-and-damper fit of the loop gives the SLS's storage stiffness and damping at the
    frequency driven, k + k_M (wT)^2 / (1 + (wT)^2) and k_M T / (1 + (wT)^2); the loop's area
    is pi A^2 times the loss stiffness."""
    k, k_m, relax = 11.0, 3.0, 0.08
    d, tau, f = _locked_cycle(1.5, spring_stiffness=k, maxwell_stiffness=k_m, relaxation_time=relax)
    wt = 2 * math.pi * f * relax
    X = np.column_stack([d, np.gradient(d, 0.01)])
    (k_fit, c_fit), *_ = np.linalg.lstsq(X, tau, rcond=None)
    assert k_fit == pytest.approx(k + k_m * wt**2 / (1 + wt**2), rel=0.005)
    assert c_fit == pytest.approx(k_m * relax / (1 + wt**2), rel=0.03)
    one = slice(0, len(d) // 2)
    dc, tc = np.r_[d[one], d[0]], np.r_[tau[one], tau[0]]
    area = np.sum(0.5 * (tc[1:] + tc[:-1]) * np.diff(dc))
    amplitude = (d.max() - d.min()) / 2
    assert area == pytest.approx(math.pi * amplitude**2 * k_m * wt / (1 + wt**2), rel=0.03)
    # without the Maxwell branch the loop closes up
    d, tau, _ = _locked_cycle(1.5, spring_stiffness=k, maxwell_stiffness=0.0)
    dc, tc = np.r_[d[one], d[0]], np.r_[tau[one], tau[0]]
    assert abs(np.sum(0.5 * (tc[1:] + tc[:-1]) * np.diff(dc))) < 0.03 * area


def test_a_held_pendulum_balances_gravity_with_the_true_spring():
    """Static: k_true times the deflection is m g L sin(theta), whatever the firmware's k."""
    mass, length, k = 1.0, 0.25, 10.5
    stand = TestStand(
        "pendulum",
        mass=mass,
        length=length,
        spring_stiffness=k,
        firmware_spring_constant=12.0,
        noise=False,
    )
    group = stand.make_group(command_lifetime=0)
    gains = hebi.GroupCommand(1)
    gains.position_kp = 5.0
    group.send_command(gains)
    cmd = hebi.GroupCommand(1)
    cmd.position = 1.0
    rows = []
    for _ in range(500):
        group.send_command(cmd)
        fbk = group.get_next_feedback()
        rows.append((fbk.position[0], fbk.deflection[0], fbk.velocity[0]))
    position, deflection, velocity = np.array(rows[-100:]).T
    assert np.abs(velocity).max() < 0.05  # settled, but for a slight sway
    gravity = mass * 9.81 * length * np.sin(position)
    assert k * deflection.mean() == pytest.approx(gravity.mean(), rel=0.003)
    assert 12.0 * deflection.mean() > 1.1 * gravity.mean()  # what the firmware would report
