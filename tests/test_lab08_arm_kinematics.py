"""Lab 8 (Jacobians, inverse and differential kinematics on a module arm) graded.

The solution's full marks and the untouched notebook's zero are the build checks'
(``tests/test_labs_build.py``). Here: the header; the notebook's given helpers against the
tests' own references (so a test and the notebook agree on the arm and its masses); the
library answers passing where nothing is blocked; and one batch that grades a submission
with three slips (each costing exactly its question) and one that answers through
Pinocchio and the library's kinematics (nothing for the questions that teach them).
"""

import contextlib
import io
import re
from pathlib import Path

import nbformat
import numpy as np
import pytest

from seasnake_edu.description import arm, suction_arm
from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.checks import LocalStudent
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.grading.sandbox import detect_mode

from .grading_cases.lab08_cases import (
    FULL,
    SLIPS_EXPECTED,
    ZERO,
    library_answers,
    library_code,
    slips,
)

ROOT = Path(__file__).resolve().parents[1]
MASTER = LabMaster(ROOT / "solutions" / "lab08_arm_kinematics.py")


def test_header_gives_every_question_its_points_the_time_and_the_note():
    text = MASTER.nb.cells[0].source
    rows = re.findall(r"^\| Q(\d+) \|.*\| (\d+) \|$", text, re.M)
    assert {f"q{q}": int(p) for q, p in rows} == MASTER.questions == FULL
    total = re.search(r"^\| \| total \| (\d+) \|$", text, re.M)
    assert total and int(total.group(1)) == sum(FULL.values())
    assert re.search(r"\*\*Time:\*\* about [234] hours", text)
    assert "**Hand in:**" in text and "lab08_arm_kinematics.ipynb" in text
    note = re.search(r"`(course/notes/[^`]+\.md)`", text).group(1)
    assert note == "course/notes/07_differential_kinematics.md" and (ROOT / note).is_file()
    assert "labs/lab08_arm_kinematics.ipynb" in (ROOT / note).read_text()


@pytest.fixture(scope="module")
def given():
    """The notebook's setup cell and its given helpers (arm_chain, link_masses), run here."""
    namespace = {"__name__": "__lab08__", "NAMES": ["SA01", "SA02", "SA03", "SA04"]}
    cells = [c.source for c in MASTER.instructor_notebook().cells if c.cell_type == "code"]
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(cells[0], "setup", "exec"), namespace)
        exec(compile(next(c for c in cells if "def link_masses" in c), "masses", "exec"), namespace)
    return namespace


@pytest.fixture(scope="module")
def tests():
    namespace = {}
    exec(compile(MASTER.test_module(), "lab08 tests", "exec"), namespace)
    return namespace


ROBOTS = [arm(4), arm(5, twists=[0.3, -1.2, 2.5, np.pi]), suction_arm(4), suction_arm(6)]


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: r.name)
def test_the_notebooks_chain_and_masses_are_the_tests(given, tests, robot):
    """arm_chain (read from the URDF's text) is the tests' chain (from Pinocchio's frames),
    link_masses is Pinocchio's inertias, and the tests' frame rules are Pinocchio's FK."""
    from seasnake_edu.kinematics import SnakeKinematics

    mine, theirs = given["arm_chain"](robot), tests["_chain_of"](robot)
    for key in ("base", "tool"):
        np.testing.assert_allclose(mine[key], theirs[key], atol=1e-12)
    np.testing.assert_allclose(np.cos(mine["twists"]), np.cos(theirs["twists"]), atol=1e-12)
    np.testing.assert_allclose(np.sin(mine["twists"]), np.sin(theirs["twists"]), atol=1e-12)
    for got, want in zip(given["link_masses"](robot), tests["_arm_masses"](robot), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-12)
    q = np.random.default_rng(8).uniform(-1.5, 1.5, robot.n_joints)
    kin = SnakeKinematics(robot)
    frames = tests["_reference_frames"](q, theirs)
    np.testing.assert_allclose(frames[:-1], kin.body_frames(q), atol=1e-12)
    np.testing.assert_allclose(frames[-1], kin.frame(q, "end_effector"), atol=1e-12)


def test_the_library_answers_pass_where_nothing_is_blocked(given, tests):
    """Run in this process (no jail), the library answers pass the public tests of the
    frames, Jacobians and torques: the zero below is the blocking's doing."""
    namespace = dict(given)
    with contextlib.redirect_stdout(io.StringIO()):
        exec(compile(library_code(MASTER), "library answers", "exec"), namespace)
        given_cell = next(
            c.source for c in MASTER.nb.cells if "def end_effector_position" in c.source
        )
        exec(compile(given_cell, "given", "exec"), namespace)
    student = LocalStudent(namespace)
    for name in (
        "test_q1_home_and_bent_pose",
        "test_q2_space_jacobian_by_finite_differences",
        "test_q2_body_jacobian_by_finite_differences",
        "test_q3_position_jacobian_and_the_straight_arm",
        "test_q4_a_reachable_and_an_unreachable_target",
        "test_q5_velocity_along_the_line",
        "test_q6_gravity_torques",
    ):
        tests[name](student)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lab08")
    paths = []
    for name, nb in (("slips", slips(MASTER)), ("library", library_answers(MASTER))):
        nbformat.write(nb, str(tmp / f"{name}.ipynb"))
        paths.append(tmp / f"{name}.ipynb")
    bundle = write_bundle(MASTER, tmp / "bundle")
    rows = grade_batch(bundle, paths, tmp / "out", Settings(jobs=2), progress=False)
    return {r["submission"]: r for r in rows}


@pytest.mark.slow
def test_three_slips_lose_exactly_their_questions(graded):
    row = graded["slips"]
    assert row["status"] == "graded", row
    assert row["questions"] == SLIPS_EXPECTED, row["result"]["tests"]
    tests = row["result"]["tests"]
    failed = sorted(name for name, t in tests.items() if not t["passed"])
    assert failed == [
        "test_q3_lost_directions",
        "test_q3_position_jacobian_and_the_straight_arm",
        "test_q5_hidden_lines_on_other_arms",
        "test_q5_the_notebooks_line_on_the_arm",
        "test_q5_velocity_along_the_line",
        "test_q6_gravity_torques",
        "test_q6_gravity_torques_of_other_arms",
        "test_q6_sag_measured_and_removed_on_the_arm",
    ], failed
    assert (
        "lost direction is ±z" in tests["test_q3_position_jacobian_and_the_straight_arm"]["message"]
    )
    assert "correct toward the target" in tests["test_q5_velocity_along_the_line"]["message"]


@pytest.mark.slow
@pytest.mark.skipif(
    detect_mode() == "none",
    reason="library references are blocked in the jail of modes root and userns; "
    "this machine has neither",
)
def test_answers_through_the_library_get_nothing(graded):
    row = graded["library"]
    assert row["status"] == "graded", row
    assert row["questions"] == ZERO, row["result"]["tests"]
    message = row["result"]["tests"]["test_q1_home_and_bent_pose"]["message"]
    assert "ShortcutError" in message and "write it yourself" in message, message
