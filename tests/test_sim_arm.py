"""The simulated pick-and-place arm: descriptions, ground truth, SEA sag, suction, blocks."""

import doctest
import math

import numpy as np
import pytest

import seasnake_edu.sim as hebi
from seasnake_edu.description import suction_arm
from seasnake_edu.kinematics import SnakeKinematics
from seasnake_edu.sim import arm as arm_module
from seasnake_edu.sim import io as io_module

BLOCK = arm_module.BLOCK.size


def polar(radius, angle, yaw=0.0):
    return (radius * math.cos(angle), radius * math.sin(angle), yaw)


class Planner:
    """Closed-form angles that put an arm4's cup lip at a point, pointing straight down.

    The geometry is read off Pinocchio's FK of the URDF at q = 0 (not from the simulator).
    """

    def __init__(self, assembly):
        self.kin = SnakeKinematics(assembly)
        q0 = np.zeros(4)
        joints = self.kin.body_positions(q0)
        self.a, self.h = joints[1, 0], joints[1, 2]
        self.l1, self.l2 = np.linalg.norm(np.diff(joints[1:], axis=0), axis=1)
        self.w = np.linalg.norm(self.kin.frame(q0, "end_effector")[:3, 3] - joints[3])

    def angles(self, x, y, z):
        tx, tz = math.hypot(x, y) - self.a, z + self.w - self.h
        c = (tx * tx + tz * tz - self.l1**2 - self.l2**2) / (2 * self.l1 * self.l2)
        assert abs(c) <= 1, "target out of the test's reach"
        elbow = -math.acos(c)
        shoulder = math.atan2(tz, tx) - math.atan2(
            self.l2 * math.sin(elbow), self.l1 + self.l2 * math.cos(elbow)
        )
        return np.array([math.atan2(y, x), shoulder, elbow, -math.pi / 2 - shoulder - elbow])

    def gravity(self, q):
        import pinocchio as pin

        data = self.kin.model.createData()
        return pin.computeGeneralizedGravity(self.kin.model, data, np.asarray(q, float))


class Driver:
    """Moves the arm through the hebi API: position + gravity feed-forward, smooth steps."""

    def __init__(self, robot, feed_forward=True):
        self.robot = robot
        self.plan = Planner(robot.assembly)
        self.group = hebi.Lookup().get_group_from_family("SEA-Arm")
        self.cup = hebi.Lookup().get_group_from_names(["SEA-Arm-IO"], ["Suction"])
        self.cmd = hebi.GroupCommand(self.group.size)
        self.feed_forward = feed_forward
        self.q = self.group.get_next_feedback().position.copy()

    def hold(self, q, samples):
        self.cmd.position = q
        self.cmd.effort = self.plan.gravity(q) if self.feed_forward else np.nan
        for _ in range(samples):
            self.group.send_command(self.cmd)
            fbk = self.group.get_next_feedback()
        return fbk

    def move(self, point, samples=40, settle=15):
        start, goal = self.q.copy(), self.plan.angles(*point)
        for k in range(1, samples + 1):
            s = k / samples
            self.hold(start + (3 * s * s - 2 * s**3) * (goal - start), 1)
        self.q = goal
        return self.hold(goal, settle)

    def vacuum(self, on):
        cmd = hebi.GroupCommand(1)
        cmd.io.b.set_int(1, int(on))
        self.cup.send_command(cmd)
        return self.hold(self.q, 5)


def cup_to_block(truth, name):
    return np.linalg.inv(truth.end_effector_pose) @ truth.blocks[name]


# ------------------------------------------------------------------ descriptions
@pytest.mark.parametrize("n", [4, 6])
def test_hrdf_in_hebi_py_and_urdf_in_pinocchio_give_one_fk(n):
    robot_model = pytest.importorskip("hebi.robot_model")
    assembly = suction_arm(n)
    model = robot_model.import_from_hrdf_string(assembly.to_hrdf())
    kin = SnakeKinematics(assembly)
    assert model.dof_count == n
    rng = np.random.default_rng(n)
    for q in rng.uniform(-math.pi / 2, math.pi / 2, (25, n)):
        np.testing.assert_allclose(
            model.get_end_effector(q), kin.frame(q, "end_effector"), atol=1e-12
        )


def test_frames_of_the_arm():
    kin = SnakeKinematics(suction_arm(4))
    home = kin.frame(np.zeros(4), "end_effector")
    # level along +x, cup axis +x; joint 1 turns about +z through the origin
    np.testing.assert_allclose(home[:3, 2], [1, 0, 0], atol=1e-12)
    turned = kin.frame(np.array([0.5, 0, 0, 0]), "end_effector")
    reach, height = home[0, 3], home[2, 3]
    np.testing.assert_allclose(
        turned[:3, 3], [reach * math.cos(0.5), reach * math.sin(0.5), height], atol=1e-12
    )
    lifted = kin.frame(np.array([0, 0.2, 0, 0]), "end_effector")
    assert lifted[2, 3] > home[2, 3]  # a positive pitch lifts the arm
    # pointing down when the pitches sum to -π/2
    down = kin.frame(np.array([0.3, 0.4, -0.9, -math.pi / 2 + 0.5]), "end_effector")
    np.testing.assert_allclose(down[:3, 2], [0, 0, -1], atol=1e-12)


# ------------------------------------------------------------------ the robot
def test_arm_is_found_by_lookup_and_truth_matches_fk_at_the_measured_angles():
    robot = hebi.start(robot="arm5", seed=3, noise=False)
    try:
        lookup = hebi.Lookup()
        assert [e.name for e in lookup.entrylist] == [f"SA0{i}" for i in range(1, 6)] + ["Suction"]
        group = lookup.get_group_from_family("SEA-Arm")
        assert group.size == 5 and robot.family == "SEA-Arm"
        assert lookup.get_group_from_names(["SEA-Arm"], ["SA02", "SA05"]).size == 2
        kin = SnakeKinematics(robot.assembly)
        cmd = hebi.GroupCommand(5)
        rng = np.random.default_rng(0)
        for target in rng.uniform(-1.0, 1.0, (3, 5)):
            cmd.position = target
            for _ in range(40):
                group.send_command(cmd)
                fbk = group.get_next_feedback()
            truth = robot.truth()
            np.testing.assert_allclose(fbk.position, truth.joint_angles, atol=2e-3)
            # the tip seen by "motion capture" is the description's FK at the output angles
            np.testing.assert_allclose(
                truth.end_effector_pose, kin.frame(fbk.position, "end_effector"), atol=6e-4
            )
            np.testing.assert_allclose(
                truth.end_effector_pose, kin.frame(truth.joint_angles, "end_effector"),
                atol=1e-9,
            )  # fmt: skip
    finally:
        robot.close()


def test_springs_sag_under_gravity_and_the_effort_feed_forward_removes_most_of_it():
    sags = {}
    for ff in (False, True):
        robot = hebi.start(robot="arm4", seed=0, noise=False)
        try:
            drive = Driver(robot, feed_forward=ff)
            q = np.array([0.3, 0.5, -0.6, 0.4])
            fbk = drive.hold(q, 150)
            truth = robot.truth()
            commanded = drive.plan.kin.frame(q, "end_effector")[:3, 3]
            sags[ff] = commanded[2] - truth.end_effector_pose[2, 3]
            if not ff:  # the springs carry the gravity torque: deflection = τ / k
                tau = drive.plan.gravity(truth.joint_angles)
                np.testing.assert_allclose(truth.deflections[1:], tau[1:] / 12.0, rtol=0.1)
                assert np.all(fbk.deflection[1:3] > 0.01)
        finally:
            robot.close()
    assert sags[False] > 0.005  # several mm, measurable with a ruler
    assert abs(sags[True]) < 0.1 * sags[False]


def test_suction_picks_and_places_a_block_through_the_io_board():
    blocks = [polar(0.165, -0.6, 0.3), polar(0.17, 0.5)]
    robot = hebi.start(robot="arm4", seed=1, blocks=blocks)
    try:
        drive = Driver(robot)
        x, y, _ = blocks[0]
        drive.move((x, y, BLOCK + 0.03))
        drive.vacuum(True)  # on, above the block: nothing to hold yet
        assert robot.truth().holding is None and robot.truth().suction
        drive.move((x, y, BLOCK - 0.001), settle=5)  # pressed onto it: it grips
        gripped = robot.truth()
        assert gripped.holding == "block1"
        grip = cup_to_block(gripped, "block1")
        drive.move((x, y, BLOCK + 0.06))
        lifted = robot.truth()
        # held where it touched: its top on the lip, 6 cm up (less the arm's sag)
        top = lifted.blocks["block1"][2, 3] + BLOCK / 2
        assert top == pytest.approx(lifted.end_effector_pose[2, 3], abs=arm_module.SUCTION_RANGE)
        assert lifted.blocks["block1"][2, 3] - BLOCK / 2 > 0.05
        # the weld keeps the block where it was gripped (the contact may press it flush)
        held = cup_to_block(lifted, "block1")
        np.testing.assert_allclose(held[:3, 3], grip[:3, 3], atol=1e-3)
        turn = np.clip((np.trace(grip[:3, :3].T @ held[:3, :3]) - 1) / 2, -1, 1)
        assert math.acos(turn) < math.radians(1.0)
        assert lifted.blocks["block2"][2, 3] == pytest.approx(BLOCK / 2, abs=1e-3)
        # onto block 2 (a two-block tower), then let go
        x2, y2, _ = blocks[1]
        drive.move((x2, y2, 2 * BLOCK + 0.03))
        drive.move((x2, y2, 2 * BLOCK + 0.002))
        drive.vacuum(False)
        drive.move((x2, y2, 2 * BLOCK + 0.05))
        drive.hold(drive.q, 50)
        done = robot.truth()
        assert done.holding is None and not done.suction
        np.testing.assert_allclose(done.blocks["block1"][:3, 3], [x2, y2, 1.5 * BLOCK], atol=4e-3)
        assert done.blocks["block1"][2, 2] > 0.999  # flat on the other block
    finally:
        robot.close()


def test_a_tower_of_three_stands():
    blocks = [polar(0.165, -0.7, 0.2), polar(0.165, 0.7, -0.1), polar(0.165, 0.0)]
    robot = hebi.start(robot="arm4", seed=2, blocks=blocks)
    try:
        drive = Driver(robot)
        tx, ty, _ = blocks[2]
        for level, (x, y, _) in enumerate(blocks[:2], start=2):
            drive.move((x, y, BLOCK + 0.02))
            assert robot.suction(True) is None  # simulator-only switch
            drive.move((x, y, BLOCK - 0.001), settle=5)
            drive.move((x, y, level * BLOCK + 0.02))  # lift clear of the tower, then over it
            drive.move((tx, ty, level * BLOCK + 0.02))
            drive.move((tx, ty, level * BLOCK + 0.001))
            assert robot.suction(False) is None
            drive.move((tx, ty, level * BLOCK + 0.025))
        drive.hold(drive.q, 100)
        truth = robot.truth()
        heights = sorted(p[2, 3] for p in truth.block_poses)
        np.testing.assert_allclose(heights, [0.5 * BLOCK, 1.5 * BLOCK, 2.5 * BLOCK], atol=2e-3)
        for pose in truth.block_poses:
            assert np.hypot(pose[0, 3] - tx, pose[1, 3] - ty) < 0.006
    finally:
        robot.close()


def test_the_weld_holds_the_block_where_it_touched():
    """A block pressed on the cup at a 20° tilt is welded there, not pulled into line."""
    import mujoco

    robot = hebi.start(robot="arm4", blocks=[polar(0.165, 0.0, 0.7)])
    try:
        m, d = robot.model, robot.data
        cup = robot.truth().end_effector_pose
        c, s = math.cos(0.35), math.sin(0.35)
        R = cup[:3, :3] @ np.diag([1.0, -1.0, -1.0]) @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        a = robot._block_qpos[0]
        d.qpos[a : a + 3] = cup[:3, 3] - R[:, 2] * (BLOCK / 2 + 0.001)
        d.qpos[a + 3 : a + 7] = arm_module._quat_wxyz(R)
        mujoco.mj_forward(m, d)
        assert robot.suction(True) == "block1"
        mujoco.mj_forward(m, d)
        rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert rows.sum() == 6 and np.abs(d.efc_pos[rows]).max() < 1e-12
    finally:
        robot.close()


def test_the_cup_grips_only_what_it_touches():
    robot = hebi.start(robot="arm4", seed=0, blocks=[polar(0.16, 0.2)])
    try:
        drive = Driver(robot)
        x, y, _ = robot.truth().block_poses[0][:3, 3]
        drive.move((x, y, BLOCK + 0.012))  # 12 mm above the top: too far
        assert robot.suction(True) is None
        drive.hold(drive.q, 20)
        assert robot.truth().holding is None
        drive.move(polar(0.16, 0.45)[:2] + (BLOCK + 0.001,))  # at its height, beside it
        assert robot.truth().holding is None
        assert robot.suction(False) is None
    finally:
        robot.close()


def test_place_blocks_before_the_first_feedback():
    robot = hebi.start(robot="arm6", seed=0)
    try:
        assert robot.truth().block_poses.shape == (0, 4, 4)
        group = hebi.Lookup().get_group_from_family("SEA-Arm")
        robot.place_blocks([polar(0.2, -0.5), polar(0.21, 0.4, 1.0)])
        poses = robot.truth().blocks
        assert sorted(poses) == ["block1", "block2"]
        np.testing.assert_allclose(poses["block2"][:3, 3], [*polar(0.21, 0.4)[:2], BLOCK / 2])
        assert poses["block2"][0, 0] == pytest.approx(math.cos(1.0))
        group.get_next_feedback()  # the group made before still drives the robot
        assert robot.time > 0
        with pytest.raises(RuntimeError, match="before the first feedback"):
            robot.place_blocks([polar(0.2, 0.0)])
    finally:
        robot.close()


# ------------------------------------------------------------------ bad input
def test_bad_input_names_what_is_allowed():
    with pytest.raises(ValueError, match=r"unknown robot 'arm9'.*'snake', 'arm4', 'arm5', 'arm6'"):
        hebi.start(robot="arm9")
    with pytest.raises(TypeError, match="robot must be a name"):
        hebi.start(robot=4)
    with pytest.raises(ValueError, match="blocks are for the arms"):
        hebi.start(n_modules=4, blocks=[(0.2, 0.0)])
    with pytest.raises(ValueError, match="own assembly"):
        hebi.start(robot="arm4", assembly=suction_arm(4))
    cases = [
        ([(0.5, 0.0)], ValueError, r"out of reach: .* 0\.15\d-0\.18\d m"),
        ([(-0.16, 0.02)], ValueError, "out of reach"),
        ([(0.05, 0.0)], ValueError, "overlaps the pedestal"),
        ([polar(0.165, 0.0), polar(0.165, 0.2)], ValueError, "blocks 1 and 2 overlap"),
        ([(0.165, 0.0, 0.0, 1.0)], ValueError, r"\(x, y\) or \(x, y, yaw\)"),
        ([("0.16", 0.0)], TypeError, "x must be a real number"),
        ([(0.165, math.nan)], ValueError, "must be finite"),
        ("0.16 0.0", TypeError, "list of"),
        ([0.16], TypeError, "block 1 must be a tuple"),
        ([polar(0.165, a) for a in np.linspace(-1.4, 1.4, 7)], ValueError, "at most 6"),
    ]
    for blocks, error, match in cases:
        with pytest.raises(error, match=match):
            hebi.start(robot="arm4", blocks=blocks)
    robot = hebi.start(robot="arm4")
    try:
        with pytest.raises(TypeError, match="True or False"):
            robot.suction("on")
        cmd = hebi.GroupCommand(1)
        with pytest.raises(ValueError, match="int 1-8"):
            cmd.io.b.set_int(9, 1)
        with pytest.raises(TypeError, match="takes ints"):
            cmd.io.b.set_int(1, 0.5)
    finally:
        robot.close()


def test_reach_check_agrees_with_the_planner():
    robot = hebi.start(robot="arm4")
    try:
        plan = Planner(robot.assembly)
        lo, hi = robot._reach.radius_range(BLOCK)
        # the figures the module's notes give
        np.testing.assert_allclose([lo, hi], [0.151, 0.182], atol=1e-3)
        np.testing.assert_allclose(robot._reach.radius_range(3 * BLOCK), [0.150, 0.170], atol=1e-3)
        for r in np.linspace(lo, hi, 5):
            q = plan.angles(r, 0.0, BLOCK)
            assert np.all(np.abs(q) <= math.pi / 2)
            lip = plan.kin.frame(q, "end_effector")
            np.testing.assert_allclose(lip[:3, 3], [r, 0, BLOCK], atol=1e-9)
        assert robot.reachable(0.165, 0.0) and not robot.reachable(hi + 0.01, 0.0)
        assert not robot.reachable(lo - 0.01, 0.0)
    finally:
        robot.close()


def test_the_examples_in_the_docstrings_run():
    from seasnake_edu.description import builders

    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    finder = doctest.DocTestFinder()
    tests = finder.find(arm_module) + finder.find(io_module)
    tests += finder.find(builders.suction_arm, "suction_arm", module=builders)
    for test in tests:
        runner.run(test)
    assert runner.tries >= 10 and runner.failures == 0
