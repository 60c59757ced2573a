"""Lab 2: its header and its claims, its gait and degenerate-shape tests against the library,
and a plausible wrong submission graded end to end."""

import importlib.util
import re
from pathlib import Path

import nbformat
import numpy as np
import pytest

from seasnake_edu import gaits
from seasnake_edu.description import snake
from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.checks import LocalStudent
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.kinematics import SnakeKinematics, virtual_chassis_sequence

from .grading_cases.lab01_cases import append_to
from .test_lab01_kinematics import header_points

ROOT = Path(__file__).resolve().parents[1]
MASTER = LabMaster(ROOT / "solutions" / "lab02_virtual_chassis.py")


def test_header_gives_every_question_its_points_the_time_and_the_note():
    points, total = header_points(MASTER)
    assert points == MASTER.questions
    assert total == sum(MASTER.questions.values())
    text = MASTER.nb.cells[0].source
    assert re.search(r"\*\*Time:\*\* about [234] hours", text)
    assert "**Hand in:**" in text and "lab02_virtual_chassis.ipynb" in text
    note = ROOT / "course/notes/02_virtual_chassis.md"
    assert "`course/notes/02_virtual_chassis.md`" in text and note.is_file()
    assert "labs/lab02_virtual_chassis.ipynb" in note.read_text()


def _sidewinding():
    cone = gaits.get("conical_sidewinding")
    return gaits.Gait("flat", cone.dorsal, cone.lateral, cone.phase)  # without the taper


def test_the_shape_versus_motion_ratio_the_lab_states_is_what_the_library_measures():
    t = np.linspace(0, _sidewinding().period, 60, endpoint=False)
    P = SnakeKinematics(snake(16)).body_positions(_sidewinding().angles(t, 16))
    V = virtual_chassis_sequence(P)
    S = np.einsum("tji,tmj->tmi", V[:, :3, :3], P - V[:, None, :3, 3])

    def wobble(X):
        return np.sqrt(np.mean(np.sum((X - X.mean(axis=0)) ** 2, axis=-1)))

    ratio = wobble(P) / wobble(S)
    assert round(2 * ratio) / 2 == 5.5, ratio
    text = " ".join(c.source for c in MASTER.nb.cells if c.cell_type == "markdown")
    assert "about five and a half times less in the\nvirtual chassis" in text.replace("# ", "")
    note = (ROOT / "course/notes/02_virtual_chassis.md").read_text()
    assert "about 5.5 times less" in note
    assert f"RMS {wobble(S):.3f} m against {wobble(P):.3f} m" in note


@pytest.fixture(scope="module")
def lab_tests(tmp_path_factory):
    """The grader's test module of lab 2 (public and hidden tests), imported here."""
    bundle = write_bundle(MASTER, tmp_path_factory.mktemp("lab02") / "bundle")
    spec = importlib.util.spec_from_file_location("lab02_grader_tests", bundle / "tests.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def library_gait(t, n_modules, dorsal, lateral, phase):
    return gaits.Gait("x", gaits.Wave(*dorsal), gaits.Wave(*lateral), phase).angles(t, n_modules)


def old_gait(t, n_modules, dorsal, lateral, phase):
    """The lab's former gait: one wave, the offset on odd modules, no axis signs."""
    i = np.arange(1, n_modules + 1)
    return dorsal[1] * np.sin(dorsal[3] * t + dorsal[2] * i + phase * (i % 2))


def _sign_only_svd(points_seq):
    """Q4's frames from a plain SVD (no reference frame for equal spreads)."""
    frames = []
    for P in np.asarray(points_seq, dtype=float):
        c = P.mean(axis=0)
        _, _, Vt = np.linalg.svd(P - c, full_matrices=False)
        x, y = Vt[0], Vt[1]
        if frames:
            x = x if x @ frames[-1][:3, 0] > 0 else -x
            y = y if y @ frames[-1][:3, 1] > 0 else -y
        else:
            x = x if x @ (P[0] - c) > 0 else -x
            s = (P - c) @ y
            y = y if np.sum(np.sign(s) * s**2) >= 0 else -y
        T = np.eye(4)
        T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, np.cross(x, y), c
        frames.append(T)
    return np.array(frames)


GAIT_TESTS = ("test_q1_gait_equation", "test_q1_other_waves")
STEADY_TESTS = ("test_q7_straight_snake_carried", "test_q7_lines_and_loops")
STEADY_TESTS += ("test_q7_a_gait_that_stops_and_starts",)


def test_gait_and_steady_frame_tests_pass_for_the_library(lab_tests):
    student = LocalStudent(
        {"gait_angles": library_gait, "steady_chassis_sequence": virtual_chassis_sequence}
    )
    for name in GAIT_TESTS + STEADY_TESTS:
        getattr(lab_tests, name)(student)


def test_gait_and_steady_frame_tests_catch_the_old_gait_and_sign_continuity_alone(lab_tests):
    student = LocalStudent({"gait_angles": old_gait, "steady_chassis_sequence": _sign_only_svd})
    for name in GAIT_TESTS + STEADY_TESTS:
        with pytest.raises(AssertionError, match="gait_angles|steady_chassis_sequence|rotations"):
            getattr(lab_tests, name)(student)


OLD_GAIT = """
def gait_angles(t, n_modules, dorsal, lateral, phase):  # the former lab's gait
    i = np.arange(1, int(n_modules) + 1)
    return dorsal[1] * np.sin(dorsal[3] * t + dorsal[2] * i + phase * (i % 2))
"""

SIGN_ONLY = """
def steady_chassis_sequence(points_seq):  # Q4 again: equal spreads are left to the SVD
    return chassis_sequence(points_seq)
"""


@pytest.mark.slow
def test_a_submission_with_the_old_gait_and_no_steady_frame_loses_exactly_those(tmp_path):
    nb = append_to(MASTER.instructor_notebook(), "def gait_angles", OLD_GAIT)
    nb = append_to(nb, "def steady_chassis_sequence", SIGN_ONLY)
    sub = tmp_path / "old_gait.ipynb"
    nbformat.write(nb, str(sub))
    bundle = write_bundle(MASTER, tmp_path / "bundle")
    (row,) = grade_batch(bundle, [sub], tmp_path / "out", Settings(), progress=False)
    # q1 lost; the wobble of a wrong gait misses the hidden reference (q6 keeps its public
    # point); Q4's frames fail every degenerate case of q7. The rest is untouched.
    want = {**MASTER.questions, "q1": 0, "q6": 1, "q7": 0}
    assert row["questions"] == want, row["result"]["tests"]
