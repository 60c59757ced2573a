"""A seeded fuzz of random, bad and extreme command streams: no crash, no NaN in the physics."""

import mujoco
import numpy as np
import pytest

import seasnake_edu.sim as hebi

N = 8


def random_command(rng):
    """A command that is valid, extreme, or bad (bad ones must raise ValueError/TypeError)."""
    cmd = hebi.GroupCommand(N)
    kind = rng.integers(0, 10)
    if kind == 0:
        cmd.position = rng.uniform(-10, 10, N)  # far outside the joint range
    elif kind == 1:
        cmd.velocity = rng.choice([-1e6, 1e6, 0.0], N)
    elif kind == 2:
        cmd.effort = rng.uniform(-1e4, 1e4, N)
    elif kind == 3:
        values = rng.uniform(-1.5, 1.5, N)
        values[rng.random(N) < 0.5] = np.nan  # some modules not commanded
        cmd.position = values
        cmd.velocity = rng.uniform(-5, 5, N)
    elif kind == 4:
        cmd.position_kp = rng.uniform(0, 1e4, N)
        cmd.position_kd = rng.uniform(0, 1e2, N)
        cmd.position = rng.uniform(-1.5, 1.5, N)
    elif kind == 5:
        cmd.control_strategy = int(rng.integers(0, 5))
        cmd.position = rng.uniform(-1.5, 1.5, N)
        cmd.effort = rng.uniform(-7, 7, N)
    elif kind == 6:
        cmd.position = rng.uniform(-1.5, 1.5, N)
        cmd.velocity = rng.uniform(-3, 3, N)
        cmd.effort = rng.uniform(-7, 7, N)
    elif kind == 7:  # bad values: these must be refused when set
        field = rng.choice(["position", "velocity", "effort"])
        bad = rng.choice([np.inf, -np.inf])
        setattr(cmd, field, np.full(N, bad))
    elif kind == 8:
        return hebi.GroupCommand(int(rng.integers(1, 20)))  # wrong size unless lucky
    else:
        cmd.position = np.zeros(N)
    return cmd


def test_fuzzed_command_streams_never_crash_nor_put_nan_in_the_state():
    faults = hebi.Faults(packet_loss=0.05, reset_rate=0.05, corrupt_imu={"SA03": "sign_flip"})
    robot = hebi.start(n_modules=N, seed=11, faults=faults)
    group = hebi.Lookup().get_group_from_family("*")
    rng = np.random.default_rng(2024)
    refused = accepted = 0
    try:
        for _ in range(400):
            try:
                cmd = random_command(rng)
                group.send_command(cmd)
                accepted += 1
            except (ValueError, TypeError):
                refused += 1
            for _ in range(int(rng.integers(1, 4))):
                fbk = group.get_next_feedback()
                assert fbk is not None
            d = robot.data
            assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
            assert np.isfinite(d.ctrl).all() and np.isfinite(d.qfrc_applied).all()
        assert refused > 20 and accepted > 200, (refused, accepted)
        assert d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == len(robot.trips)
        motors = [robot.model.joint(f"{name}_motor").id for name in robot.names]
        limits = robot.model.jnt_range[motors]
        qpos = d.qpos[robot.world.motor_qpos]
        assert np.all(np.abs(qpos) < limits[:, 1] + 0.1), "joints stay near their range"
    finally:
        robot.close()


def test_strategy_3_with_the_default_gains_never_blows_up_the_physics():
    """Switching strategy without retuning shakes the springs hard, yet the integration never
    diverges: no divergence rollback (``robot.trips``, its RuntimeWarning, the modules tripped
    to limp) hides a blow-up, and the state stays finite and below the divergence speed."""
    import warnings

    from seasnake_edu import gaits
    from seasnake_edu.sim.robot import MAX_SPEED

    robot = hebi.start(n_modules=16, seed=0)
    group = hebi.Lookup().get_group_from_family("*")
    switch = hebi.GroupCommand(16)
    switch.control_strategy = 3
    group.send_command(switch)
    gait = gaits.get("sidewinding")
    cmd = hebi.GroupCommand(16)
    times = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            for k in range(300):
                t = k / 100
                cmd.position = gait.angles(t, 16) * min(t, 1.0)
                cmd.velocity = gait.velocities(t, 16) * min(t, 1.0)
                group.send_command(cmd)
                fbk = group.get_next_feedback()
                times.append(fbk.hardware_receive_time[0])
                assert np.isfinite(robot.data.qpos).all() and np.isfinite(robot.data.qvel).all()
                assert np.abs(robot.data.qvel).max() < MAX_SPEED
        np.testing.assert_array_equal(robot.bank.strategy, 3)
        diverged = [str(w.message) for w in caught if "diverged" in str(w.message)]
        assert not diverged and robot.trips == [], (diverged, robot.trips)
        assert robot.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0
        assert robot.bank.driven.all(), "no module was tripped to limp"
        assert np.all(np.diff(times) > 0), "simulated time never jumps back"
    finally:
        robot.close()


class RunawayBank:
    """Wraps the real actuator bank; from ``t_runaway`` on its torques are absurd (1e5 N·m)."""

    def __init__(self, bank, t_runaway):
        self.bank, self.t, self.clock = bank, t_runaway, 0.0

    def step(self, dt, *state):
        self.clock += dt
        tau = self.bank.step(dt, *state)
        return tau if self.clock < self.t else np.full_like(tau, 1e5)

    def __getattr__(self, name):
        return getattr(self.bank, name)


@pytest.mark.filterwarnings("ignore:MuJoCo:RuntimeWarning")
def test_a_diverging_integration_trips_every_module_and_brings_the_robot_to_rest():
    from seasnake_edu.actuator import ActuatorBank

    bank = RunawayBank(ActuatorBank(6, seed=0), t_runaway=0.3)
    robot = hebi.start(n_modules=6, seed=0, bank=bank)
    group = hebi.Lookup().get_group_from_family("*")
    cmd = hebi.GroupCommand(6)
    cmd.position = 0.3
    try:
        with pytest.warns(RuntimeWarning, match="diverged"):
            for _ in range(35):
                group.send_command(cmd)
                fbk = group.get_next_feedback()
        assert robot.trips and robot.trips[0] == pytest.approx(0.3, abs=0.011)
        assert np.isfinite(robot.data.qpos).all()
        assert np.abs(robot.data.qvel).max() <= 200.0
        assert not robot.bank.bank.driven.any(), "every module was tripped to limp"
        assert fbk.hardware_receive_time[0] == pytest.approx(0.35)
    finally:
        robot.close()
