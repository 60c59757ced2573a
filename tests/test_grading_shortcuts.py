"""Questions graded without the library's answer: declarations, patched sources, stubs, and
lab submissions that answer by calling the library."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import nbformat
import pytest

from seasnake_edu.grading import shortcuts
from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.grading.sandbox import detect_mode

from .grading_cases.lab01_cases import FULL, add_cell

ROOT = Path(__file__).resolve().parents[1]


def test_patch_source_replaces_functions_and_every_method_of_a_class():
    source = textwrap.dedent("""
        def f(x):
            return x

        class K:
            def __init__(self):
                self.a = 1

            @property
            def p(self):
                return 2

        def g():
            return 3
    """)
    text = shortcuts.patch_source(source, {"f": "m.f", "K": "m.K"})
    namespace = {}
    exec(compile(text, "patched", "exec"), namespace)
    for call in (lambda: namespace["f"](1), namespace["K"]):
        with pytest.raises(shortcuts.ShortcutError, match="m.[fK] is unavailable"):
            call()
    assert namespace["g"]() == 3  # what is not named stays
    with pytest.raises(ValueError, match="not defined"):
        shortcuts.patch_source(source, {"h": "m.h"})


def test_plan_reads_references_as_the_students_code_would():
    # the package attribute virtual_chassis is the function (not the module of that name)
    plan = shortcuts.plan(["seasnake_edu.kinematics.virtual_chassis", "pinocchio"])
    targets = {Path(o.target).name: o for o in plan}
    patched = targets["virtual_chassis.py"].files[""]
    assert "def virtual_chassis(" in patched and "ShortcutError" in patched
    assert "def virtual_chassis_sequence" in patched  # the rest of the module is kept
    assert "__init__.py" in targets["pinocchio"].files
    method = shortcuts.plan(["seasnake_edu.kinematics.SnakeKinematics.body_frames"])
    assert Path(method[0].target).name == "snake_kinematics.py"
    assert shortcuts.plan(["no_such_package_here"]) == []  # nothing to take away
    for bad, match in (
        ("seasnake_edu.kinematics.nothing", "has no attribute"),
        ("seasnake_edu", "name a function or class"),
        ("not a name", "dotted name"),
    ):
        with pytest.raises(ValueError, match=match):
            shortcuts.plan([bad])


def test_a_package_stub_imports_and_refuses_every_attribute(tmp_path):
    (overlay,) = shortcuts.plan(["pinocchio"])
    (source, target), *_ = shortcuts.write([overlay], tmp_path / "files")
    (tmp_path / "site").mkdir()
    os.symlink(source, tmp_path / "site" / "pinocchio")
    code = (
        "import pinocchio as pin\n"
        "try:\n    pin.forwardKinematics\nexcept Exception as e:\n    print(type(e).__name__, e)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": f"{tmp_path / 'site'}:{ROOT}"},
        timeout=60,
    )
    assert done.stdout.startswith("ShortcutError pinocchio.forwardKinematics is unavailable")


def test_masters_declare_what_a_question_teaches(tmp_path):
    from .test_grading_master import GOOD

    text = GOOD.replace('check("q1")', 'teaches("q1", "pinocchio")\ncheck("q1")')
    (tmp_path / "lab00_demo.py").write_text(text)
    lab = LabMaster(tmp_path / "lab00_demo.py")
    assert lab.teaches == {"q1": ["pinocchio"]} and lab.grader_spec()["teaches"] == lab.teaches
    for bad, match in (
        ('teaches("q9", "pinocchio")', "no test"),
        ('teaches("q1")', "with strings"),
        ('teaches("one", "pinocchio")', "look like"),
    ):
        (tmp_path / "lab00_demo.py").write_text(GOOD.replace('check("q1")', bad))
        with pytest.raises(ValueError, match=match):
            LabMaster(tmp_path / "lab00_demo.py")


LAB01_LIBRARY_ANSWERS = """
from seasnake_edu.kinematics import SnakeKinematics as SK
from seasnake_edu.description import snake as make_snake

def snake_fk(q):
    return SK(make_snake(len(q))).body_frames(q)

def tail_position(q):
    return SK(make_snake(len(q))).frame(q, "tail")[:3, 3]

def module_jacobian(q, i):
    return SK(make_snake(len(q))).jacobian(q, f"SA{int(i):02d}")[:3]

def tail_jacobian(q):
    return SK(make_snake(len(q))).jacobian(q, "tail")[:3]

def chain_fk(q, twists, start):  # the chain as an assembly on a weightless base, through SK
    from seasnake_edu.description import Assembly, BoxSpec, Part
    from seasnake_edu.description.transforms import rot_x
    parts = [Part("base", "base", BoxSpec((1e-3, 1e-3, 1e-3), 1e-6))]
    for k in range(len(q)):
        mount = np.asarray(start, dtype=float) if k == 0 else rot_x(twists[k - 1])
        parts.append(Part(f"SA{k + 1:02d}", "module", SEA_SNAKE_MODULE, parts[-1].name, mount))
    return SK(Assembly(parts)).body_frames(q)

straight_rank = int(np.linalg.matrix_rank(tail_jacobian(np.zeros(6))))
"""

LAB01_PINOCCHIO_DIRECT = """
import pinocchio as pin

def snake_fk(q):  # Pinocchio itself, without the course's wrapper: the joints' frames
    model = pin.buildModelFromXML(snake(len(q), tail=False).to_urdf())
    data = model.createData()
    pin.forwardKinematics(model, data, np.asarray(q, dtype=float))
    return np.array([data.oMi[j].homogeneous for j in range(1, model.njoints)])

def joint_origin(urdf_text, joint_name):  # Pinocchio reads the URDF instead
    model = pin.buildModelFromXML(urdf_text)
    return model.jointPlacements[model.getJointId(joint_name)].homogeneous
"""


needs_jail = pytest.mark.skipif(
    detect_mode() == "none",
    reason="library references are blocked in the jail of modes root and userns; "
    "this machine has neither",
)


@pytest.mark.slow
@needs_jail
def test_lab01_answers_that_call_the_library_get_nothing_for_those_questions(tmp_path):
    master = LabMaster(ROOT / "solutions" / "lab01_kinematics.py")
    subs = []
    for name, code in (("library", LAB01_LIBRARY_ANSWERS), ("direct", LAB01_PINOCCHIO_DIRECT)):
        nbformat.write(
            add_cell(master.instructor_notebook(), code), str(tmp_path / f"{name}.ipynb")
        )
        subs.append(tmp_path / f"{name}.ipynb")
    bundle = write_bundle(master, tmp_path / "bundle")
    rows = grade_batch(bundle, subs, tmp_path / "out", Settings(jobs=2), progress=False)
    library, direct = (r["questions"] for r in rows)
    # chain_fk through SnakeKinematics loses its two tests; two_arms (q7's other half) stands
    want = {**FULL, "q3": 0, "q4": 0, "q5": 0, "q6": 0, "q7": 2}
    assert library == want, rows[0]["result"]["tests"]
    # snake_fk and joint_origin shortcut through Pinocchio directly; q4-q6 build on snake_fk
    want = {**FULL, "q2": 0, "q3": 0, "q4": 0, "q5": 0, "q6": 0}
    assert direct == want, rows[1]["result"]["tests"]
    message = rows[0]["result"]["tests"]["test_q3_a_bent_pose"]["message"]
    assert "ShortcutError" in message and "write it yourself" in message


LAB02_LIBRARY_ANSWERS = """
import numpy as np
import seasnake_edu.kinematics as K
from seasnake_edu.gaits import Gait, Wave
from seasnake_edu.kinematics import virtual_chassis as vc
from seasnake_edu.kinematics.virtual_chassis import virtual_chassis_sequence as seq

def gait_angles(t, n_modules, dorsal, lateral, phase):
    return Gait("mine", Wave(*dorsal), Wave(*lateral), phase).angles(t, int(n_modules))

def principal_axes(points):
    P = np.asarray(points, dtype=float)
    T = vc(P)
    spreads = np.linalg.norm((P - T[:3, 3]) @ T[:3, :3], axis=0)
    return {"center": T[:3, 3], "spreads": spreads, "axes": T[:3, :3]}

def my_virtual_chassis(points):
    return K.virtual_chassis(points)

def chassis_sequence(points_seq):
    return seq(points_seq)

def in_chassis(points, T_vc):
    P = np.asarray(points, dtype=float)
    F = np.tile(np.eye(4), (len(P), 1, 1))
    F[:, :3, 3] = P
    return K.in_virtual_chassis(F, T_vc)[:, :3, 3]

def steady_chassis_sequence(points_seq):
    return seq(points_seq)
"""


@pytest.mark.slow
@needs_jail
def test_lab02_answers_that_call_the_library_get_nothing_for_those_questions(tmp_path):
    master = LabMaster(ROOT / "solutions" / "lab02_virtual_chassis.py")
    sub = tmp_path / "library.ipynb"
    nbformat.write(add_cell(master.instructor_notebook(), LAB02_LIBRARY_ANSWERS), str(sub))
    bundle = write_bundle(master, tmp_path / "bundle")
    (row,) = grade_batch(bundle, [sub], tmp_path / "out", Settings(), progress=False)
    # wobble_chassis was computed by the solution's own cells before the last one: Q6 keeps it
    full = master.questions
    want = {**full, "q1": 0, "q2": 0, "q3": 0, "q4": 0, "q5": 0, "q7": 0}
    assert row["questions"] == want, row["result"]["tests"]
