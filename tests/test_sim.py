"""The simulated robot behind the hebi-py API: lookup, groups, feedback, commands, logs."""

import time

import numpy as np
import pytest

import seasnake_edu.sim as hebi
from seasnake_edu.sim.lookup import latest_robot


@pytest.fixture
def robot():
    r = hebi.start(n_modules=6, seed=1)
    yield r
    r.close()


@pytest.fixture
def group(robot):
    return hebi.Lookup().get_group_from_family("SEA-Snake")


# ------------------------------------------------------------------ lookup
def test_lookup_lists_the_robot_in_chain_order(robot):
    entries = list(hebi.Lookup().entrylist)
    assert [e.name for e in entries] == ["SA01", "SA02", "SA03", "SA04", "SA05", "SA06"]
    assert {e.family for e in entries} == {"SEA-Snake"}
    macs = [e.mac_address for e in entries]
    assert len(set(macs)) == 6
    assert all(len(m.split(":")) == 6 and m.startswith("D8:80:39") for m in macs)


def test_lookup_finds_the_robot_started_last_and_forgets_closed_ones(robot):
    other = hebi.start(n_modules=3, seed=2)
    assert latest_robot() is other
    assert hebi.Lookup().get_group_from_family("*").size == 3
    other.close()
    assert latest_robot() is robot
    assert hebi.Lookup().get_group_from_family("SEA-Snake").size == 6


def test_groups_from_names_and_macs_keep_the_requested_order(robot):
    lookup = hebi.Lookup()
    g = lookup.get_group_from_names(["SEA-Snake"], ["SA03", "SA01"])
    assert g.size == 2
    info = g.request_info()
    assert list(info.name) == ["SA03", "SA01"]
    macs = [robot.macs[4], robot.macs[0]]
    g2 = lookup.get_group_from_macs(macs)
    assert list(g2.request_info().name) == ["SA05", "SA01"]


def test_missing_modules_give_none_after_the_timeout(robot):
    lookup = hebi.Lookup()
    t0 = time.monotonic()
    assert lookup.get_group_from_names(["SEA-Snake"], ["SA01", "SA42"], timeout_ms=100) is None
    assert time.monotonic() - t0 >= 0.09
    assert lookup.get_group_from_family("Other-Family", timeout_ms=0) is None
    assert lookup.get_group_from_macs(["00:00:00:00:00:00"], timeout_ms=0) is None
    with pytest.raises(ValueError, match="timeout_ms"):
        lookup.get_group_from_family("SEA-Snake", timeout_ms=-1)
    with pytest.raises(TypeError, match="names"):
        lookup.get_group_from_names("SEA-Snake", [1, 2])


# ---------------------------------------------------------------- feedback
def test_feedback_fields_match_hebi_py_in_name_dtype_and_shape(group):
    import hebi as real

    ours = group.get_next_feedback()
    theirs = real.GroupFeedback(group.size)
    fields = [
        "position", "velocity", "effort", "position_command", "velocity_command",
        "effort_command", "deflection", "deflection_velocity", "motor_position",
        "motor_velocity", "motor_current", "motor_winding_current",
        "motor_winding_temperature", "motor_housing_temperature", "board_temperature",
        "voltage", "accelerometer", "gyro", "orientation", "hardware_receive_time",
        "hardware_transmit_time", "receive_time", "transmit_time",
    ]  # fmt: skip
    for name in fields:
        a, b = np.asarray(getattr(ours, name)), np.asarray(getattr(theirs, name))
        assert a.dtype == b.dtype, f"{name}: {a.dtype} != hebi-py's {b.dtype}"
        assert a.shape == b.shape, f"{name}: {a.shape} != hebi-py's {b.shape}"


def test_lock_step_feedback_advances_one_period_and_carries_simulated_time(robot):
    group = hebi.Lookup().get_group_from_family("SEA-Snake")
    group.feedback_frequency = 200.0
    times = [group.get_next_feedback().hardware_receive_time[0] for _ in range(50)]
    np.testing.assert_allclose(np.diff(times), 1 / 200.0, atol=1e-9)
    assert robot.time == pytest.approx(times[-1])
    group.feedback_frequency = 1000.0
    t0 = group.get_next_feedback().hardware_receive_time[0]
    t1 = group.get_next_feedback().hardware_receive_time[0]
    assert t1 - t0 == pytest.approx(1e-3)


def test_realtime_mode_paces_to_the_wall_clock():
    r = hebi.start(n_modules=2, realtime=True)
    try:
        group = hebi.Lookup().get_group_from_family("*")
        t0 = time.perf_counter()
        for _ in range(20):
            group.get_next_feedback()
        assert time.perf_counter() - t0 >= 0.18  # 20 periods of 10 ms
    finally:
        r.close()


def test_a_robot_at_rest_reads_gravity_up_in_every_module():
    r = hebi.start(n_modules=8, noise=False)
    try:
        group = hebi.Lookup().get_group_from_family("*")
        for _ in range(50):
            fbk = group.get_next_feedback()
        truth = r.truth()
        acc = np.asarray(fbk.accelerometer, dtype=float)
        world = np.einsum("nij,nj->ni", truth.body_frames[:, :3, :3], acc)
        np.testing.assert_allclose(world, np.tile([0, 0, 9.81], (8, 1)), atol=0.02)
        np.testing.assert_allclose(fbk.gyro, 0, atol=1e-3)
    finally:
        r.close()


def test_orientation_is_the_module_attitude_w_x_y_z():
    r = hebi.start(n_modules=4, noise=False)
    try:
        group = hebi.Lookup().get_group_from_family("*")
        cmd = hebi.GroupCommand(4)
        cmd.position = [0.4, -0.3, 0.2, 0.5]
        for _ in range(100):
            group.send_command(cmd)
            fbk = group.get_next_feedback()
        q = np.asarray(fbk.orientation, dtype=float)
        R = r.truth().body_frames[:, :3, :3]
        w, x, y, z = q.T
        # rotation matrix of a w-x-y-z quaternion, written out
        Rq = np.stack([
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ], 1)  # fmt: skip
        np.testing.assert_allclose(Rq, R, atol=1e-5)
    finally:
        r.close()


def test_same_seed_repeats_exactly_and_another_seed_differs():
    def run(seed):
        r = hebi.start(n_modules=4, seed=seed, faults="typical")
        g = hebi.Lookup().get_group_from_family("*")
        cmd = hebi.GroupCommand(4)
        cmd.position = 0.3
        out = []
        for _ in range(30):
            g.send_command(cmd)
            f = g.get_next_feedback()
            out.append(np.concatenate([f.position, f.accelerometer.ravel(), f.gyro.ravel()]))
        r.close()
        return np.array(out)

    a, b, c = run(5), run(5), run(6)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(np.nan_to_num(a), np.nan_to_num(c))


# ---------------------------------------------------------------- commands
def test_encoders_track_position_commands_with_default_gains():
    r = hebi.start(n_modules=8, seed=0)
    try:
        group = hebi.Lookup().get_group_from_family("*")
        targets = np.array([0.5, -0.4, 0.3, 0.6, -0.5, 0.2, -0.3, 0.4])
        cmd = hebi.GroupCommand(8)
        cmd.position = targets
        for _ in range(200):
            group.send_command(cmd)
            fbk = group.get_next_feedback()
        np.testing.assert_allclose(fbk.position, targets, atol=0.05)
        np.testing.assert_allclose(r.truth().joint_angles, targets, atol=0.05)
    finally:
        r.close()


def test_commands_expire_after_the_lifetime_and_the_joints_go_limp(robot, group):
    cmd = hebi.GroupCommand(group.size)
    cmd.position = 0.5
    group.send_command(cmd)
    for _ in range(20):  # 200 ms < 250 ms lifetime
        group.get_next_feedback()
    assert np.all(robot.bank.driven)
    for _ in range(10):
        group.get_next_feedback()
    assert not np.any(robot.bank.driven), "after 250 ms without a command the modules are limp"
    assert np.all(robot.bank.current == 0)


def test_a_real_hebi_group_command_is_accepted(robot, group):
    import hebi as real

    cmd = real.GroupCommand(group.size)
    cmd.position = [0.3] * group.size
    for _ in range(150):
        group.send_command(cmd)
        fbk = group.get_next_feedback()
    np.testing.assert_allclose(fbk.position, 0.3, atol=0.05)


def test_bad_commands_raise_and_leave_the_state_untouched(robot, group):
    before = robot.data.qpos.copy()
    with pytest.raises(ValueError, match="modules"):
        group.send_command(hebi.GroupCommand(3))
    with pytest.raises(TypeError):
        group.send_command("not a command")
    cmd = hebi.GroupCommand(group.size)
    with pytest.raises(ValueError, match="finite"):
        cmd.position = [np.inf] * group.size
    with pytest.raises(TypeError):
        cmd.velocity = "fast"
    np.testing.assert_array_equal(robot.data.qpos, before)
    with pytest.raises(ValueError, match="advance"):
        robot.advance(float("nan"))


def test_a_group_of_some_modules_commands_only_those(robot):
    lookup = hebi.Lookup()
    whole = lookup.get_group_from_family("SEA-Snake")
    head = lookup.get_group_from_names("SEA-Snake", ["SA02"])
    cmd = hebi.GroupCommand(6)
    cmd.position = 0.2
    whole.send_command(cmd)
    one = hebi.GroupCommand(1)
    one.position = -0.5
    head.send_command(one)
    for _ in range(100):
        fbk = head.get_next_feedback()
    assert fbk.size == 1 and fbk.position[0] == pytest.approx(-0.5, abs=0.05)
    others = robot.truth().joint_angles[[0, 2, 3, 4, 5]]
    np.testing.assert_allclose(others, 0.2, atol=0.06)


def test_gains_round_trip_through_request_info(robot, group):
    cmd = hebi.GroupCommand(group.size)
    cmd.position_kp = 4.0
    assert group.send_command_with_acknowledgement(cmd)
    info = group.request_info()
    np.testing.assert_allclose(info.position_kp, 4.0)
    assert np.all(np.isfinite(info.spring_constant))


# --------------------------------------------------------------------- logs
def test_a_log_reads_back_with_the_feedback_field_names(tmp_path, robot, group):
    path = group.start_log(str(tmp_path / "logs"), "run", mkdirs=True)
    seen = []
    for _ in range(25):
        seen.append(np.array(group.get_next_feedback().position))
    log = group.stop_log()
    assert path.endswith("run.hebilog")
    again = hebi.load_log(path)
    assert len(again) == 25 and again.number_of_modules == 6
    np.testing.assert_array_equal(again.position, np.array(seen))
    assert again.accelerometer.shape == (25, 6, 3)
    first = next(iter(log.feedback_iterate))
    assert first.position.dtype == np.float64 and first.time[0] == pytest.approx(0.0)
    with pytest.raises(OSError):
        group.start_log(str(tmp_path / "missing" / "dir"))
    with pytest.raises(OSError):
        hebi.load_log(str(tmp_path / "nothing.hebilog"))


def test_feedback_handlers_see_every_feedback(group):
    got = []
    group.add_feedback_handler(lambda f: got.append(f.hardware_receive_time[0]))
    for _ in range(5):
        group.get_next_feedback()
    group.clear_feedback_handlers()
    group.get_next_feedback()
    assert len(got) == 5


def test_truth_virtual_chassis_follows_the_body():
    r = hebi.start(n_modules=10, noise=False)
    try:
        group = hebi.Lookup().get_group_from_family("*")
        for _ in range(20):
            group.get_next_feedback()
        truth = r.truth()
        vc = truth.virtual_chassis
        np.testing.assert_allclose(vc[:3, 3], truth.body_positions.mean(axis=0), atol=1e-12)
        # a snake lying straight along world x, head at +x: chassis x = world x, z = up
        np.testing.assert_allclose(vc[:3, 0], [1, 0, 0], atol=1e-3)
        np.testing.assert_allclose(vc[:3, 2], [0, 0, 1], atol=1e-3)
        np.testing.assert_allclose(truth.head_pose[:3, 3], truth.head_position)
        assert truth.time == pytest.approx(r.time - 1e-3), "the sample is taken a tick before"
    finally:
        r.close()


def test_a_real_hebi_command_drives_a_group_of_some_modules(robot):
    import hebi as real

    group = hebi.Lookup().get_group_from_names("SEA-Snake", ["SA05", "SA02"])
    cmd = real.GroupCommand(2)
    cmd.position = [0.4, -0.3]
    cmd.position_kp = [12.0, 12.0]
    for _ in range(150):
        group.send_command(cmd)
        fbk = group.get_next_feedback()
    np.testing.assert_allclose(fbk.position, [0.4, -0.3], atol=0.05)
    info = robot.info()
    assert info["position_kp"][4] == pytest.approx(12.0) == info["position_kp"][1]
    assert info["position_kp"][0] != pytest.approx(12.0), "other modules keep their gains"


def test_other_assemblies_run_behind_the_same_api():
    from seasnake_edu.description import arm

    r = hebi.start(assembly=arm(4), seed=0)
    try:
        group = hebi.Lookup().get_group_from_family("SEA-Arm")
        assert group.size == 4 and r.world.free_dof is None, "an arm's base is fixed"
        cmd = hebi.GroupCommand(4)
        cmd.position = [0.3, -0.2, 0.2, 0.1]
        for _ in range(150):
            group.send_command(cmd)
            fbk = group.get_next_feedback()
        np.testing.assert_allclose(fbk.position, [0.3, -0.2, 0.2, 0.1], atol=0.05)
    finally:
        r.close()


def test_reset_module_now(robot, group):
    robot.reset_module("SA04", duration=0.3)
    lost = [bool(np.isnan(group.get_next_feedback().position[3])) for _ in range(40)]
    assert all(lost[:29]) and not any(lost[31:]), "silent for 0.3 s, then back"
    with pytest.raises(ValueError, match="unknown module"):
        robot.reset_module("SA77")
    with pytest.raises(ValueError, match="duration"):
        robot.reset_module(0, duration=0.0)


def test_the_true_deflection_has_the_sign_of_the_feedbacks():
    """Ground truth and feedback agree on HEBI's deflection (motor side - output), to the
    encoders' resolution, while the modules push against gravity and each other."""
    from seasnake_edu.specs.actuator import SEA_SNAKE_DRIVETRAIN

    r = hebi.start(n_modules=6, noise=False)
    try:
        group = hebi.Lookup().get_group_from_family("*")
        cmd = hebi.GroupCommand(6)
        cmd.effort = [0.8, -0.8, 0.8, -0.8, 0.8, -0.8]
        for _ in range(40):
            group.send_command(cmd)
            fbk = group.get_next_feedback()
        truth = r.truth()
        resolution = SEA_SNAKE_DRIVETRAIN.encoder.resolution
        assert np.abs(truth.deflections).max() > 20 * resolution, "the springs must be wound"
        np.testing.assert_allclose(fbk.deflection, truth.deflections, atol=2.5 * resolution)
        # MuJoCo's spring tendons, whose lengths are of the sample instant (the position stage)
        springs = [r.model.tendon(f"{name}_spring").id for name in r.names]
        np.testing.assert_allclose(r.data.ten_length[springs], truth.deflections, atol=1e-12)
    finally:
        r.close()


def test_the_head_twist_is_of_the_same_instant_as_the_gyros():
    """Module 1's noise-free gyro is the head's angular velocity plus its own joint's rate
    about its axis: the ground truth's twist, joint rates and IMUs are one instant's."""
    from seasnake_edu import gaits

    r = hebi.start(n_modules=6, noise=False)
    try:
        group = hebi.Lookup().get_group_from_family("*")
        gait, cmd = gaits.get("sidewinding"), hebi.GroupCommand(6)
        axis = next(link.axis for link in r.assembly.links if link.name == "SA01")
        worst = 0.0
        for k in range(150):
            cmd.position = gait.angles(k / 100, 6) * min(k / 100, 1.0)
            group.send_command(cmd)
            group.get_next_feedback()
            if k > 50:
                truth = r.truth()
                R = truth.body_frames[0, :3, :3]
                expected = truth.head_angular_velocity + R @ axis * truth.joint_velocities[0]
                worst = max(worst, float(np.abs(R @ truth.gyro[0] - expected).max()))
        assert worst < 1e-6, f"head twist and gyro differ by up to {worst:.2e} rad/s"
    finally:
        r.close()
