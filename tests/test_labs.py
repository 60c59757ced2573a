"""The committed student notebooks are exactly what the build writes, and hold no solution."""

import json
from pathlib import Path

import nbformat
import pytest

from seasnake_edu.grading.build import notebook_text
from seasnake_edu.grading.master import find_masters

ROOT = Path(__file__).resolve().parents[1]
MASTERS = find_masters(ROOT / "solutions")


def test_there_are_labs():
    assert [m.name for m in MASTERS] == [
        "lab01_kinematics",
        "lab02_virtual_chassis",
        "lab03_sea_torque",
        "lab04_pid",
        "lab05_thermal",
        "lab06_kalman",
        "lab07_gaits",
        "lab08_arm_kinematics",
        "lab09_capstone",
    ]


@pytest.mark.parametrize("master", MASTERS, ids=lambda m: m.name)
def test_student_notebook_is_fresh(master):
    path = ROOT / "labs" / f"{master.name}.ipynb"
    assert path.is_file(), f"{path} is missing: run `seasnake-edu labs build`"
    assert path.read_text() == notebook_text(master.student_notebook()), (
        f"{path} differs from its master: run `seasnake-edu labs build`"
    )


@pytest.mark.parametrize("master", MASTERS, ids=lambda m: m.name)
def test_student_notebook_holds_no_solution_and_no_output(master):
    nb = nbformat.read(str(ROOT / "labs" / f"{master.name}.ipynb"), 4)
    nbformat.validate(nb)
    assert master.leaks(nb) == []
    assert set(nb.metadata) == {"kernelspec", "language_info"}
    for cell in nb.cells:
        assert set(cell.metadata) <= {"tags"}
        assert set(cell.metadata.get("tags", [])) <= {"starter", "public_test"}
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None
    text = json.dumps(nb)
    for test in master.tests:
        assert (test.name in text) == (not test.hidden), test.name


@pytest.mark.parametrize("master", MASTERS, ids=lambda m: m.name)
def test_each_lab_has_learning_goals_and_four_to_eight_questions(master):
    assert 4 <= len(master.questions) <= 8
    assert "Learning goals" in master.nb.cells[0].source
    for q in master.questions:
        hidden = [t for t in master.tests if t.question == q and t.hidden]
        public = [t for t in master.tests if t.question == q and not t.hidden]
        assert hidden and public, f"{master.name} {q} needs public and hidden tests"
