"""Lab 1: its header, and question 7's tests against a robot built another way."""

import importlib.util
import re
from pathlib import Path

import numpy as np
import pytest

from seasnake_edu.description import Assembly, BoxSpec, Part, TipSpec, arm
from seasnake_edu.description.transforms import rot_x, trans
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.checks import LocalStudent
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.kinematics import SnakeKinematics
from seasnake_edu.specs import SEA_SNAKE_MODULE

ROOT = Path(__file__).resolve().parents[1]
MASTER = LabMaster(ROOT / "solutions" / "lab01_kinematics.py")
Q7_TESTS = ("test_q7_chain_fk", "test_q7_two_arms", "test_q7_chain_fk_any_chain")
Q7_TESTS += ("test_q7_two_arms_other_arms",)


def header_points(master):
    """{question: points} and the total, from the table in the lab's first cell."""
    text = master.nb.cells[0].source
    rows = re.findall(r"^\| Q(\d+) \|.*\| (\d+) \|$", text, re.M)
    total = re.search(r"^\| \| total \| (\d+) \|$", text, re.M)
    return {f"q{q}": int(p) for q, p in rows}, int(total.group(1)) if total else None


def test_header_gives_every_question_its_points_the_time_and_the_note():
    points, total = header_points(MASTER)
    assert points == MASTER.questions
    assert total == sum(MASTER.questions.values())
    text = MASTER.nb.cells[0].source
    assert re.search(r"\*\*Time:\*\* about [234] hours", text)
    assert "**Hand in:**" in text and "lab01_kinematics.ipynb" in text
    note = re.search(r"`(course/notes/[^`]+\.md)`", text).group(1)
    assert note == "course/notes/01_modules_and_kinematics.md" and (ROOT / note).is_file()
    assert "labs/lab01_kinematics.ipynb" in (ROOT / note).read_text()


@pytest.fixture(scope="module")
def lab_tests(tmp_path_factory):
    """The grader's test module of lab 1 (public and hidden tests), imported here."""
    bundle = write_bundle(MASTER, tmp_path_factory.mktemp("lab01") / "bundle")
    spec = importlib.util.spec_from_file_location("lab01_grader_tests", bundle / "tests.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


PLATE = BoxSpec(size=(0.10, 0.26, 0.02), mass=0.6)
TIP = TipSpec(length=0.015, radius=0.015, mass=0.05)


def library_chain_fk(q, twists, start):
    """A chain on a weightless base mounted at start, through Pinocchio."""
    parts = [Part("base", "base", BoxSpec((1e-3, 1e-3, 1e-3), 1e-6))]
    for k in range(len(q)):
        mount = np.asarray(start, dtype=float) if k == 0 else rot_x(twists[k - 1])
        parts.append(Part(f"SA{k + 1:02d}", "module", SEA_SNAKE_MODULE, parts[-1].name, mount))
    return SnakeKinematics(Assembly(parts)).body_frames(q)


def arms_from_the_arm_builder(twists, sides=(("left", 0.09), ("right", -0.09))):
    """Two copies of the library's `arm`, renamed and shifted along y onto one plate."""
    n = len(twists) + 1
    one = arm(n, twists=list(twists), end_effector=TIP)
    parts = [Part("base", "base", PLATE)]
    for k, (side, y) in enumerate(sides):
        rename = {f"SA{i:02d}": f"SA{i + k * n:02d}" for i in range(1, n + 1)}
        rename.update(base="base", end_effector=f"{side}_tip")
        for p in one.parts[1:]:
            mount = trans(0, y, 0) @ p.mount if p.parent == "base" else p.mount
            parts.append(Part(rename[p.name], p.kind, p.spec, rename[p.parent], mount))
    return Assembly(parts, name="arms")


def _files(robot):
    return {"urdf": robot.to_urdf(), "mjcf": robot.to_mjcf()}


def test_question_7_tests_pass_for_robots_built_another_way(lab_tests):
    student = LocalStudent(
        {
            "chain_fk": library_chain_fk,
            "two_arms_files": lambda twists: _files(arms_from_the_arm_builder(twists)),
        }
    )
    for name in Q7_TESTS:
        getattr(lab_tests, name)(student)


def test_question_7_tests_catch_a_robot_built_wrong(lab_tests):
    def twist_before_module_1(q, twists, start):  # a plausible slip: one roll too many
        return library_chain_fk(q, twists, np.asarray(start) @ rot_x(np.pi / 2))

    both_left = (("left", 0.09), ("right", 0.09))
    student = LocalStudent(
        {
            "chain_fk": twist_before_module_1,
            "two_arms_files": lambda t: _files(arms_from_the_arm_builder(t, both_left)),
        }
    )
    for name in Q7_TESTS:
        with pytest.raises(AssertionError, match="chain_fk|body frames|joint centres"):
            getattr(lab_tests, name)(student)
