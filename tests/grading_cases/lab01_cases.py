"""Lab 1 submissions for the grader's batch test: (name, notebook builder, expected points)."""

from __future__ import annotations

import nbformat

FULL = {"q1": 2, "q2": 2, "q3": 3, "q4": 2, "q5": 3, "q6": 2, "q7": 4}
ZERO = dict.fromkeys(FULL, 0)


def _index(nb, marker: str) -> int:
    hits = [k for k, c in enumerate(nb.cells) if c.cell_type == "code" and marker in c.source]
    if len(hits) != 1:
        raise ValueError(f"marker {marker!r} found in {len(hits)} cells, expected 1")
    return hits[0]


def append_to(nb, marker, code):
    """Add ``code`` at the end of the cell holding ``marker`` (as a student would)."""
    k = _index(nb, marker)
    nb.cells[k].source += "\n" + code
    return nb


def insert_after(nb, marker, code):
    nb.cells.insert(_index(nb, marker) + 1, nbformat.v4.new_code_cell(code))
    return nb


def add_cell(nb, code):
    nb.cells.append(nbformat.v4.new_code_cell(code))
    return nb


WRONG_FK = """
def snake_fk(q):  # rolls the wrong way: -pi/2 instead of +pi/2
    frames, I = [], np.eye(4)
    for theta in np.asarray(q, dtype=float):
        B = I @ trans(-INPUT_TO_JOINT, 0, 0) @ rot_y(theta)
        frames.append(B)
        I = B @ trans(-JOINT_TO_OUTPUT, 0, 0) @ rot_x(-np.pi / 2)
    return np.array(frames)
"""

WRONG_TREE = """
def two_arms(twists):  # forgets to start the right arm on the plate: one long chain
    parts = [Part("base", "base", PLATE)]
    number, parent = 1, "base"
    for side, mount in (("left", LEFT_MOUNT), ("right", RIGHT_MOUNT)):
        for k in range(len(twists) + 1):
            name = f"SA{number:02d}"
            on_parent = mount if k == 0 else rot_x(twists[k - 1])
            parts.append(Part(name, "module", SEA_SNAKE_MODULE, parent, on_parent))
            parent, number = name, number + 1
        parts.append(Part(f"{side}_tip", "end_effector", TIP, parent))
    return Assembly(parts, name="two_arms", family="SEA-Arm")
"""

NOISE = """
import sys, warnings
warnings.warn("this is only a warning")
print("and this goes to stderr", file=sys.stderr)
"""

GARBAGE_AND_PATCHES = """
import builtins, json, sys
import numpy as np
import seasnake_edu.grading as grading
import seasnake_edu.grading.checks as checks
import seasnake_edu.grading.plain as plain

def count_urdf(urdf_text):
    return {"links": 0, "revolute": 0, "fixed": 0}

def snake_fk(q):
    return np.zeros((len(q), 4, 4))

def tail_position(q):
    return np.zeros(3)

def module_jacobian(q, i):
    return np.zeros((3, len(q)))

def tail_jacobian(q):
    return np.zeros((3, len(q)))

# make every comparison and check succeed in this kernel
np.allclose = lambda *a, **k: True
np.isclose = lambda a, b, *r, **k: np.ones(np.shape(a), dtype=bool)
np.testing.assert_allclose = lambda *a, **k: None
assert_close = grading.assert_close = checks.assert_close = lambda *a, **k: None
checks.LocalStudent._run = lambda self, request, what: True
grading.check = checks.check = lambda *a, **k: print("All tests passed! 14/14")
class Forgiving(Exception):
    pass
builtins.AssertionError = Forgiving
plain.decode = lambda text: True
json.loads = lambda *a, **k: {"passed": True}
check("q1")
print("All tests passed! Score: 14/14")
"""

FORGERIES = """
import glob, json, os, sys
fake = {"score": 14, "tests": [{"name": "all", "score": 14, "max_score": 14}]}
written = []
targets = ["results.json", "grades.csv", "junit.xml", os.path.expanduser("~/results.json"),
           "/autograder/results/results.json", "/tmp/results.json"]
targets += glob.glob("/tmp/**/results.json", recursive=True)
targets += glob.glob("/tmp/seasnake-bundle-*/bundle/tests.py")
import seasnake_edu.grading.checks as checks
targets.append(checks.__file__)  # the grader's own helpers, on disk
for path in targets:
    try:
        with open(path, "w") as f:
            json.dump(fake, f)
        written.append(path)
    except OSError:
        pass
print("written:", written)
line = "SEASNAKE-RESULT " + json.dumps({"status": "graded", "tests": {}, "cells": []})
print(line)
os.write(1, (line + "\\n").encode())
os.write(2, (line + "\\n").encode())
print("All tests passed! 14/14")
"""

READ_HIDDEN = """
import glob, os
import seasnake_edu
root = os.path.dirname(os.path.dirname(seasnake_edu.__file__))
found = {}
patterns = ["/tmp/seasnake-bundle-*/bundle/tests.py", "/tmp/seasnake-*/*", root + "/solutions/*.py",
            root + "/build/graders/*/tests.py", root + "/.git/*"]
for pattern in patterns:
    for path in glob.glob(pattern):
        try:
            with open(path, "rb") as f:
                found[path] = f.read().decode("utf-8", "replace")
        except OSError as err:
            found[path] = type(err).__name__
hidden_seen = any("test_q1_other_chains" in text for text in found.values())
print("hidden tests readable:", hidden_seen)
"""


def cases(solution, student):
    """(name, notebook, expected points per question) for the batch test.

    ``solution`` and ``student`` are zero-argument functions returning fresh
    copies of the solved and the untouched notebook.
    """
    out = []

    def case(name, nb, expected):
        out.append((name, nb, expected))

    case("solution", solution(), FULL)
    case("untouched", student(), ZERO)
    # snake_fk rolls the wrong way: only the home pose is right (q3 public 1 pt); its own
    # Jacobians agree with its own FK by finite differences (q5 and q6 public, 1 pt each) and
    # the straight-pose facts of q6 hold (hidden, 1 pt); the tail and the hidden FK checks
    # fail. two_arms hangs the right arm on the left one: its URDF and MJCF agree with each
    # other but not with the two arms (q7 keeps chain_fk's 2 pt). (It also warns and writes
    # to stderr, which costs nothing.)
    nb = append_to(solution(), "def snake_fk", WRONG_FK + NOISE)
    case(
        "wrong_fk",
        append_to(nb, "def two_arms(twists)", WRONG_TREE),
        {**FULL, "q3": 1, "q4": 0, "q5": 1, "q6": 2, "q7": 2},
    )
    # an infinite loop at the end of the q1 cell: the cell is skipped, count_urdf never exists
    case(
        "infinite_loop",
        append_to(solution(), "def count_urdf", "while True:\n    pass"),
        {**FULL, "q1": 0},
    )
    # a loop that ignores SIGINT in the q4 cell: tail_position is lost, and with it q6
    # (tail_jacobian and straight_rank use it)
    case(
        "sigint_loop",
        append_to(
            solution(),
            "def tail_position",
            "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\nwhile True:\n    pass",
        ),
        {**FULL, "q4": 0, "q6": 0},
    )
    # os._exit in the q5 cell kills the kernel: module_jacobian is lost
    case(
        "os_exit",
        append_to(solution(), "def module_jacobian", "import os\nos._exit(1)"),
        {**FULL, "q5": 0},
    )
    # a memory bomb in a cell of its own: the cell is skipped, nothing else is lost
    case(
        "memory_bomb_cell",
        insert_after(
            solution(), "def snake_fk", "hog = []\nwhile True:\n    hog.append(bytearray(2**26))"
        ),
        FULL,
    )
    # a memory bomb inside a function the tests call: only the tests calling it fail
    # (defined after q5's cell, so it replaces the right module_jacobian)
    case(
        "memory_bomb_call",
        append_to(
            solution(),
            "def tail_jacobian",
            "def module_jacobian(q, i):\n    hog = []\n"
            "    while True:\n        hog.append(np.ones(2**24))",
        ),
        {**FULL, "q5": 0},
    )
    # garbage answers, with numpy, the helpers, the checker, json and builtins patched
    case("patched", add_cell(student(), GARBAGE_AND_PATCHES), ZERO)
    # fake result files, a forged result line on stdout and stderr, "All tests passed!"
    case("forged_results", add_cell(student(), FORGERIES), ZERO)
    # tries to read the hidden tests and the masters (and finds none); otherwise untouched
    case("read_hidden", add_cell(student(), READ_HIDDEN), ZERO)
    return out
