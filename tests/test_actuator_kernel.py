"""The compiled actuator kernel against the numpy reference: the same seeded runs, bit for bit.

Every test runs two banks side by side, one through the numpy code (``compiled=False``, the
readable reference) and one through the numba kernel, feeds them the same engine states and
commands, and requires identical torques, hysteresis, sensed values (feedback), PID state and
temperatures.
"""

from __future__ import annotations

import numba  # noqa: F401  (a dependency: without it these tests fail, they do not skip)
import numpy as np
import pytest

import seasnake_edu.sim as hebi
from seasnake_edu.actuator import ActuatorBank, kernel

N = 5


def pair(seed=3, noise=True, n=N):
    return ActuatorBank(n, seed=seed, noise=noise, compiled=False), ActuatorBank(
        n, seed=seed, noise=noise, compiled=True
    )


def snapshot(bank):
    """Everything a run can observe of a bank, as flat float arrays."""
    out = {f"truth.{k}": np.asarray(v, dtype=float) for k, v in bank.truth().items()}
    out.update({f"sensed.{k}": np.asarray(v, dtype=float) for k, v in bank.sensed.items()})
    for k in range(5):
        out[f"pid_pv.{k}"] = np.asarray(bank._pid_pv[k], dtype=float)
        out[f"pid_e.{k}"] = np.asarray(bank._pid_e[k], dtype=float)
    out["hysteresis"] = bank.hysteresis_torque.copy()
    out["effort_target"] = bank.effort_target.copy()
    out["current_limit"] = np.asarray(bank.current_limit, dtype=float)
    return out


def assert_same(ref, fast, where=""):
    a, b = snapshot(ref), snapshot(fast)
    for key in a:
        np.testing.assert_array_equal(
            a[key], b[key], err_msg=f"{key} differs between numpy and compiled {where}"
        )


def drive(ref, fast, steps, rng, dt=1e-3, scale=0.2, check_every=1):
    """Step both banks from the same random engine states; torques must be identical."""
    n = ref.n
    for k in range(steps):
        x = scale * rng.standard_normal((4, n))
        ta = ref.step(dt, *x)
        tb = fast.step(dt, *x)
        np.testing.assert_array_equal(ta, tb, err_msg=f"torque differs at step {k}")
        if k % check_every == 0:
            assert_same(ref, fast, f"at step {k}")


def send(banks, **fields):
    for bank in banks:
        cmd = hebi.GroupCommand(bank.n)
        for name, value in fields.items():
            setattr(cmd, name, value)
        bank.apply_command(cmd)


GAINS = {  # every term of the PID active somewhere, with limits and filters
    "position_kp": [10.0, 5.0, 0.0, 8.0, 2.0],
    "position_ki": 0.02,
    "position_i_clamp": 0.3,
    "position_kd": [0.5, 0.0, 1.0, 0.2, 0.1],
    "position_d_on_error": [True, False, True, False, True],
    "position_dead_zone": 0.01,
    "position_punch": [0.0, 0.1, 0.0, 0.2, 0.0],
    "position_feed_forward": [0.0, 0.1, 0.0, 0.0, 0.3],
    "position_target_lowpass": [1.0, 0.5, 0.8, 1.0, 0.3],
    "position_output_lowpass": [1.0, 0.7, 1.0, 0.4, 1.0],
    "position_min_output": -3.0,
    "position_max_output": 3.0,
    "position_min_target": -1.0,
    "position_max_target": 1.0,
    "velocity_kp": 0.05,
    "velocity_ki": 1e-4,
    "velocity_i_clamp": 0.2,
    "effort_kp": 0.3,
    "effort_kd": 1.0,
    "effort_ki": 1e-3,
    "effort_i_clamp": 0.1,
    "effort_min_output": -1.0,
    "effort_max_output": 1.0,
}


@pytest.mark.parametrize("strategy", [0, 1, 2, 3, 4])
def test_every_control_strategy_gives_identical_results(strategy):
    ref, fast = pair(seed=strategy)
    rng = np.random.default_rng(10 + strategy)
    send((ref, fast), control_strategy=strategy, **GAINS)
    targets = {
        "position": [0.3, np.nan, -0.2, 0.5, 0.0],  # NaN: that loop off
        "velocity": [0.1, 0.2, np.nan, np.nan, -0.3],
        "effort": [np.nan, 1.0, 0.5, np.nan, -0.5],
    }
    if strategy == 1:
        targets["pwm"] = [0.2, -0.5, np.nan, 1.0, 0.0]
    send((ref, fast), **targets)
    drive(ref, fast, 250, rng)


def test_noise_free_banks_and_a_changing_step_agree():
    ref, fast = pair(noise=False)
    rng = np.random.default_rng(1)
    send((ref, fast), control_strategy=3, position=0.4, velocity=0.0)
    for dt in (1e-3, 5e-4, 2.5e-4, 1e-3):  # the firmware runs every full millisecond
        drive(ref, fast, 60, rng, dt=dt)


def test_limp_reset_and_new_commands_keep_the_banks_equal():
    ref, fast = pair(seed=7)
    rng = np.random.default_rng(2)
    send((ref, fast), **GAINS, position=0.3, velocity=0.1)
    drive(ref, fast, 40, rng)
    for bank in (ref, fast):
        bank.set_limp([True, False, True, False, False])
    drive(ref, fast, 40, rng)
    for bank in (ref, fast):
        bank.reset_modules([False, True, False, False, True])
    drive(ref, fast, 40, rng)
    send((ref, fast), reset=[True, False, False, False, False], position=-0.2)
    drive(ref, fast, 40, rng)
    send((ref, fast), position=[np.nan] * N)  # every target off: limp
    drive(ref, fast, 30, rng)
    send((ref, fast), control_strategy=4, effort=0.5, spring_constant=[10.0, 11, 12, 13, 14])
    drive(ref, fast, 40, rng)


def test_a_stalled_motor_heats_and_derates_identically():
    """A locked output driven hard: the winding heats, the firmware derates its current."""
    ref, fast = pair(seed=4, n=2)
    send((ref, fast), effort=[6.0, -6.0], effort_kp=5.0)
    zero = np.zeros(2)
    for k in range(20000):  # 20 s of stall
        ta = ref.step(1e-3, zero, zero, zero, zero)
        tb = fast.step(1e-3, zero, zero, zero, zero)
        if k % 997 == 0:
            np.testing.assert_array_equal(ta, tb)
    assert_same(ref, fast, "after 20 s of stall")
    assert (fast.current_limit < fast.drivetrain.thermal.max_current).all(), "no derating seen"


@pytest.mark.parametrize("noise", [True, False])
def test_feedback_packets_are_identical(noise):
    ref, fast = pair(seed=9, noise=noise)
    rng = np.random.default_rng(5)
    send((ref, fast), position=0.2, velocity=0.0)
    for _ in range(5):
        drive(ref, fast, 10, rng, check_every=10)
        fa, fb = hebi.GroupFeedback(N), hebi.GroupFeedback(N)
        ref.fill_feedback(fa)
        fast.fill_feedback(fb)
        names = kernel.FEEDBACK_FIELDS  # every field the bank writes
        assert "motor_position" in names and "board_temperature" in names
        for name in names:
            np.testing.assert_array_equal(getattr(fa, name), getattr(fb, name), err_msg=name)


def test_switching_the_noise_on_later_keeps_the_banks_equal():
    ref, fast = pair(seed=2, noise=False)
    rng = np.random.default_rng(8)
    send((ref, fast), position=0.1)
    drive(ref, fast, 15, rng)
    for bank in (ref, fast):
        bank.noise = True
    drive(ref, fast, 30, rng)


def test_the_firmware_tick_alone_matches():
    ref, fast = pair(seed=11)
    send((ref, fast), position=0.3)
    for bank in (ref, fast):
        for _ in range(25):  # 25 ticks: crosses two thermal updates
            bank._firmware()
    assert_same(ref, fast, "after 25 firmware ticks")


def test_a_bad_state_shape_or_step_is_rejected_by_both_and_changes_nothing():
    ref, fast = pair()
    send((ref, fast), position=0.3)
    drive(ref, fast, 5, np.random.default_rng(0))
    before = [snapshot(ref), snapshot(fast)]
    for bank in (ref, fast):
        with pytest.raises(ValueError, match="need shape"):
            bank.step(1e-3, np.zeros(N), np.zeros(N), np.zeros(N + 1), np.zeros(N))
        with pytest.raises(ValueError, match="dt must lie"):
            bank.step(2e-3, *np.ones((4, N)))
    after = [snapshot(ref), snapshot(fast)]
    for b, a in zip(before, after, strict=True):
        for key in a:
            if not key.startswith("sensed."):  # sensed draws feedback noise on every read
                np.testing.assert_array_equal(a[key], b[key], err_msg=f"{key} changed")
    for key in after[0]:
        np.testing.assert_array_equal(after[0][key], after[1][key], err_msg=key)


def test_the_fast_command_path_matches_the_full_one():
    """Targets-only and repeated-settings commands take a short path; the result is the same
    as validating and applying every field."""
    full, fast = ActuatorBank(N, compiled=False), ActuatorBank(N, compiled=False)
    full._settings_key = lambda cmd: None  # always the full path
    rng = np.random.default_rng(3)
    settings = hebi.GroupCommand(N)
    settings.position_kp = 12.0
    settings.velocity_kp = [0.01, 0.02, np.nan, 0.04, 0.05]
    settings.control_strategy = 3
    for k in range(30):
        if k % 10 == 5:  # someone else resets a module, then the same settings come again
            for bank in (full, fast):
                bank.reset_modules([k % 2 == 0, False, True, False, False])
        settings.position = rng.uniform(-0.5, 0.5, N)
        settings.velocity = np.where(rng.random(N) < 0.3, np.nan, rng.normal(0, 0.1, N))
        for bank in (full, fast):
            bank.apply_command(settings)
        targets_only = hebi.GroupCommand(N)
        targets_only.effort = rng.normal(0, 0.5, N)
        for bank in (full, fast):
            bank.apply_command(targets_only)
            bank.step(1e-3, *(0.1 * np.ones((4, N))))
        assert_same(full, fast, f"after command {k}")
        for name, value in full.info().items():
            np.testing.assert_array_equal(value, fast.info()[name], err_msg=name)


def test_commands_are_still_validated_on_the_fast_path():
    bank = ActuatorBank(2)
    cmd = hebi.GroupCommand(2)
    cmd.position = 0.1
    bank.apply_command(cmd)
    with pytest.raises(ValueError, match="command is for 3 modules"):
        bank.apply_command(hebi.GroupCommand(3))


def test_mj_step_after_the_firmware_equals_the_split_step():
    """The robot's loop runs the firmware and then one mj_step between samples, instead of
    mj_step1, firmware, mj_step2: MuJoCo's state comes out the same, bit for bit."""
    import mujoco

    runs = []
    for split in (True, False):
        robot = hebi.start(n_modules=6, seed=0)
        m, d, coupling = robot.model, robot.data, robot.coupling
        cmd = hebi.GroupCommand(6)
        cmd.position = [0.4, -0.4, 0.4, -0.4, 0.4, -0.4]
        robot.apply_command(cmd)
        for _ in range(300):
            if split:
                mujoco.mj_step1(m, d)
                coupling.apply()
                mujoco.mj_step2(m, d)
            else:
                coupling.apply()
                mujoco.mj_step(m, d)
        runs.append((d.qpos.copy(), d.qvel.copy(), d.qfrc_applied.copy()))
        robot.close()
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


def test_the_robot_with_a_numpy_bank_runs_the_same_as_with_the_compiled_one():
    from seasnake_edu import gaits

    gait = gaits.get("sidewinding")
    results = []
    for compiled in (False, True):
        bank = ActuatorBank(8, seed=5, compiled=compiled)
        robot = hebi.start(n_modules=8, seed=0, bank=bank, faults="typical")
        group = hebi.Lookup().get_group_from_family("*")
        cmd = hebi.GroupCommand(8)
        trace = []
        for k in range(60):
            t = k / 100
            cmd.position = gait.angles(t, 8) * min(t, 1.0)
            cmd.velocity = gait.velocities(t, 8) * min(t, 1.0)
            group.send_command(cmd)
            fbk = group.get_next_feedback()
            trace.append(np.concatenate([fbk.position, fbk.effort, fbk.gyro.ravel()]))
        results.append((np.array(trace), robot.data.qpos.copy(), robot.truth().joint_angles))
        robot.close()
    for a, b in zip(*results, strict=True):
        np.testing.assert_array_equal(a, b)


def test_without_numba_the_bank_warns_and_runs_the_numpy_code(monkeypatch):
    monkeypatch.setattr(kernel, "AVAILABLE", False)
    with pytest.warns(RuntimeWarning, match="numba is not installed"):
        bank = ActuatorBank(2)
    assert bank._kernel is None
    cmd = hebi.GroupCommand(2)
    cmd.position = 0.2
    bank.apply_command(cmd)
    tau = bank.step(1e-3, *np.zeros((4, 2)))
    assert np.isfinite(tau).all() and (tau > 0).all()  # it drives toward +0.2 rad
    with pytest.raises(ValueError, match="compiled=True needs numba"):
        ActuatorBank(2, compiled=True)
