"""Lab 7 (gaits and locomotion) graded end to end: a wrong submission loses exactly its
questions, and answers through the library's gait equation and gait runner get nothing for
the questions that teach them, though they pass where nothing is blocked.

The solution's full marks and the untouched notebook's zero are the build checks'
(``tests/test_labs_build.py``); one batch here grades the two other submissions.
"""

from pathlib import Path

import nbformat
import pytest

from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.checks import LocalStudent
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.grading.sandbox import detect_mode

from .grading_cases.lab07_cases import LIBRARY_ANSWERS, _solutions, cases

ROOT = Path(__file__).resolve().parents[1]
MASTER = ROOT / "solutions" / "lab07_gaits.py"


@pytest.fixture(scope="module")
def master():
    return LabMaster(MASTER)


@pytest.fixture(scope="module")
def graded(master, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lab07")
    expected, paths = {}, []
    for name, nb, points in cases(master):
        nbformat.write(nb, str(tmp / f"{name}.ipynb"))
        paths.append(tmp / f"{name}.ipynb")
        expected[name] = points
    bundle = write_bundle(master, tmp / "bundle")
    rows = grade_batch(bundle, paths, tmp / "out", Settings(jobs=2), progress=False)
    return {r["submission"]: r for r in rows}, expected


@pytest.mark.slow
def test_no_axis_signs_and_degrees_lose_exactly_those_questions(graded):
    rows, expected = graded
    name = "no_axis_signs_turn_in_degrees"
    row = rows[name]
    assert row["status"] == "graded", row
    assert row["questions"] == expected[name], row["result"]["tests"]
    tests = row["result"]["tests"]
    failed = sorted(t for t, outcome in tests.items() if not outcome["passed"])
    assert failed == [
        "test_q1_gait_equation",
        "test_q1_hidden_gaits_and_module_counts",
        "test_q4_a_snake_turning_at_a_known_rate",
        "test_q4_hidden_turns",
    ], failed
    assert "the axis signs" in tests["test_q1_gait_equation"]["message"]


@pytest.mark.slow
@pytest.mark.skipif(
    detect_mode() == "none",
    reason="library references are blocked in the jail of modes root and userns; "
    "this machine has neither",
)
def test_answers_through_the_library_get_nothing_for_the_taught_questions(graded):
    rows, expected = graded
    row = rows["library_answers"]
    assert row["status"] == "graded", row
    assert row["questions"] == expected["library_answers"], row["result"]["tests"]
    for test in ("test_q1_gait_equation", "test_q3_a_snake_sliding_at_a_known_speed"):
        message = row["result"]["tests"][test]["message"]
        assert "ShortcutError" in message and "write it yourself" in message, message


def test_library_answers_pass_where_nothing_is_blocked(master):
    """The same library answers, run in this process (no jail), pass the public and hidden
    tests of Q1 and Q3's synthetic test: the zeros above are the blocking's doing."""
    namespace = {}
    setup = next(c.source for c in master.instructor_notebook().cells if "N_MODULES =" in c.source)
    exec(compile(setup, "setup", "exec"), namespace)
    exec(compile(_solutions(master), "solutions", "exec"), namespace)
    exec(compile(LIBRARY_ANSWERS, "library_answers", "exec"), namespace)
    tests = {}
    exec(compile(master.test_module(), "tests", "exec"), tests)
    student = LocalStudent(namespace)
    for name in (
        "test_q1_gait_equation",
        "test_q1_hidden_gaits_and_module_counts",
        "test_q3_a_snake_sliding_at_a_known_speed",
    ):
        tests[name](student)
