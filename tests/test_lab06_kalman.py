"""Lab 6 graded end to end: wrong answers lose exactly their questions, answers that call the
library's filters and outlier tests get nothing for the questions that teach them (and pass
where nothing is blocked).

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

from .grading_cases.lab06_cases import (
    LIBRARY_ANSWERS,
    WRONG_EXPECTED,
    ZERO,
    library_answers,
    wrong_answers,
)

ROOT = Path(__file__).resolve().parents[1]
MASTER = ROOT / "solutions" / "lab06_kalman.py"


def _lab_trial():
    """Record (or load) the notebook's simulator trial outside the jail, so that the package's
    trial cache holds it for the graded kernels (which see the package read-only)."""
    from seasnake_edu.datasets import mocap_trial

    return mocap_trial("sidewinding+pause+turn_in_place+slithering", seed=0, duration=10.0)


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lab06")
    _lab_trial()
    master = LabMaster(MASTER)
    subs = {
        "wrong": wrong_answers(master.instructor_notebook),
        "library": library_answers(master.student_notebook),
    }
    paths = []
    for name, nb in subs.items():
        nbformat.write(nb, str(tmp / f"{name}.ipynb"))
        paths.append(tmp / f"{name}.ipynb")
    bundle = write_bundle(master, tmp / "bundle")
    rows = grade_batch(bundle, paths, tmp / "out", Settings(jobs=2), progress=False)
    return {r["submission"]: r for r in rows}


@pytest.mark.slow
def test_nan_as_zero_and_naive_distances_lose_exactly_those_questions(graded):
    row = graded["wrong"]
    assert row["status"] == "graded", row
    assert row["questions"] == WRONG_EXPECTED, row["result"]["tests"]
    tests = row["result"]["tests"]
    failed = sorted(name for name, t in tests.items() if not t["passed"])
    assert failed == [
        "test_q2_hidden_lossy_trial",
        "test_q2_partial_update",
        "test_q5_hidden_speed",
        "test_q5_woodbury_is_faster",
    ], failed
    assert "rows 1 and 3 missing" in tests["test_q2_partial_update"]["message"]
    assert "times faster" in tests["test_q5_woodbury_is_faster"]["message"]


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
    message = row["result"]["tests"]["test_q3_short_trial"]["message"]
    assert "ShortcutError" in message and "write it yourself" in message, message


def test_answers_through_the_library_pass_where_nothing_is_blocked():
    """The same library answers, run in this process (no jail): they pass the public tests,
    so the zero above is the blocking's doing, not the answers' being wrong."""
    import numpy as np

    master = LabMaster(MASTER)
    provided = next(
        c.source for c in master.instructor_notebook().cells if "def tilt_model(" in c.source
    )
    namespace = {"np": np}
    exec(compile(provided, "provided", "exec"), namespace)
    exec(compile(LIBRARY_ANSWERS, "library_answers", "exec"), namespace)
    tests = {}
    exec(compile(master.test_module(), "tests", "exec"), tests)
    student = LocalStudent(namespace)
    for name in (
        "test_q1_predict_and_update",
        "test_q1_tilt_filter_is_consistent",
        "test_q2_partial_update",
        "test_q3_short_trial",
        "test_q5_distances_agree",
        "test_q6_flags_of_known_distances",
    ):
        tests[name](student)
