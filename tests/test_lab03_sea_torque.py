"""Lab 3 graded end to end: a submission with two plausible mistakes loses exactly their
questions, and one that answers through the library's calibration gets nothing for them."""

from pathlib import Path

import nbformat
import pytest

from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.grading.sandbox import detect_mode

from .grading_cases.lab03_cases import FULL, cases

ROOT = Path(__file__).resolve().parents[1]
MASTER = ROOT / "solutions" / "lab03_sea_torque.py"
TAUGHT = [
    "seasnake_edu.actuator.fit_spring_constant",
    "seasnake_edu.actuator.OnlineSpringEstimator",
]


def test_the_calibration_questions_are_graded_without_the_librarys_calibration():
    master = LabMaster(MASTER)
    assert master.questions == FULL
    assert master.teaches == {"q2": TAUGHT, "q3": TAUGHT, "q4": TAUGHT}  # one blocked kernel
    for question in FULL:
        hidden = [t for t in master.tests if t.question == question and t.hidden]
        assert hidden, f"{question} has no hidden test"


@pytest.mark.slow
def test_wrong_and_library_answers_lose_exactly_their_questions(tmp_path):
    master = LabMaster(MASTER)
    submissions, expected = [], {}
    for name, notebook, points in cases(master.instructor_notebook):
        path = tmp_path / f"{name}.ipynb"
        nbformat.write(notebook, str(path))
        submissions.append(path)
        expected[name] = points
    bundle = write_bundle(master, tmp_path / "bundle")
    rows = grade_batch(bundle, submissions, tmp_path / "out", Settings(jobs=2), progress=False)
    got = {row["submission"]: row for row in rows}
    wrong = got["wrong_sign_no_damper"]
    assert wrong["questions"] == expected["wrong_sign_no_damper"], wrong["result"]["tests"]
    tests = wrong["result"]["tests"]
    assert "your deflection vs the module's" in tests["test_q1_agrees_with_the_module"]["message"]
    assert tests["test_q3_the_area_of_an_ellipse"]["passed"]  # the loop energy is its own
    library = got["library"]
    if detect_mode() == "none":  # no jail: nothing can be taken away (noted beside the grade)
        assert library["questions"] == FULL
        assert "not blocked" in " ".join(library["result"].get("notes", []))
        return
    assert library["questions"] == expected["library"], library["result"]["tests"]
    message = library["result"]["tests"]["test_q2_a_synthetic_staircase"]["message"]
    assert "ShortcutError" in message and "write it yourself" in message
