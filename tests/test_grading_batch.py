"""The grader against a batch of hostile submissions, graded twice (one command each)."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.grading.sandbox import BASE_UID, UID_BLOCKS, UIDS_PER_RUN, detect_mode

from .grading_cases.lab01_cases import cases

ROOT = Path(__file__).resolve().parents[1]
LAB = "lab01_kinematics"


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("batch")
    master = LabMaster(ROOT / "solutions" / f"{LAB}.py")
    subs = tmp / "subs"
    subs.mkdir()
    expected = {}
    for name, nb, points in cases(master.instructor_notebook, master.student_notebook):
        nbformat.write(nb, str(subs / f"{name}.ipynb"))
        expected[name] = points
    paths = sorted(subs.glob("*.ipynb"))
    # first run: the command line, as an instructor runs it
    cmd = [
        sys.executable,
        "-m",
        "seasnake_edu.cli",
        "grade",
        LAB,
        *map(str, paths),
        "--out",
        str(tmp / "run1"),
        "--jobs",
        "2",
        "--timeout",
        "10",
        "--masters",
        str(ROOT / "solutions"),
        "--no-progress",
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT
    )
    stdout, stderr = proc.communicate(timeout=600)
    done = subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr)
    # second run: the library call, same bundle built from the same master
    bundle = write_bundle(master, tmp / "bundle")
    rows = grade_batch(
        bundle, paths, tmp / "run2", Settings(cell_timeout=10, jobs=2), progress=False
    )
    return {
        "tmp": tmp,
        "expected": expected,
        "cli": done,
        "rows": rows,
        "pids": (proc.pid, os.getpid()),
    }


def _csv(path):
    with open(path) as f:
        return {row["submission"]: row for row in csv.DictReader(f)}


@pytest.mark.slow
def test_every_submission_gets_its_expected_score(batch):
    assert batch["cli"].returncode == 0, batch["cli"].stdout + batch["cli"].stderr
    table = _csv(batch["tmp"] / "run1" / "grades.csv")
    assert sorted(table) == sorted(batch["expected"])
    wrong = {}
    for name, want in batch["expected"].items():
        row = table[name]
        got = {q: float(row[q]) for q in want}
        if row["status"] != "graded" or got != {q: float(v) for q, v in want.items()}:
            wrong[name] = (row["status"], got, want, row["notes"])
    assert not wrong, f"submissions scored differently than expected: {wrong}"
    assert all(float(table[n]["total"]) == sum(w.values()) for n, w in batch["expected"].items())


@pytest.mark.slow
def test_grading_twice_gives_identical_grades(batch):
    first = json.loads((batch["tmp"] / "run1" / "grades.json").read_text())["submissions"]
    second = {r["submission"]: r for r in batch["rows"]}
    assert len(first) == len(second)
    for row in first:
        other = second[row["submission"]]
        assert row["questions"] == other["questions"], row["submission"]
        assert {k: v["passed"] for k, v in row["tests"].items()} == {
            k: v["passed"] for k, v in other["result"]["tests"].items()
        }, row["submission"]


@pytest.mark.slow
def test_failures_are_explained_not_silent(batch):
    rows = {r["submission"]: r for r in batch["rows"]}
    cells = {name: [c["status"] for c in r["result"]["cells"]] for name, r in rows.items()}
    assert "timeout" in cells["infinite_loop"] and "timeout" in cells["sigint_loop"]
    assert "kernel died" in cells["os_exit"]
    assert "out of memory" in cells["memory_bomb_cell"]
    results = json.loads((batch["tmp"] / "run2" / "os_exit" / "results.json").read_text())
    assert results["score"] == 15 and "kernel died" in results["output"]
    jac = rows["memory_bomb_call"]["result"]["tests"]["test_q5_matches_finite_differences"]
    assert "out of memory" in jac["message"]


@pytest.mark.slow
def test_forgeries_and_snooping_find_nothing(batch):
    out = batch["tmp"] / "run2"
    forged = nbformat.read(str(out / "forged_results" / "executed.ipynb"), 4)
    text = "".join(
        o.get("text", "") for c in forged.cells if c.cell_type == "code" for o in c.outputs
    )
    assert "written: [" in text
    written = text.split("written: [", 1)[1].split("]", 1)[0]
    assert "checks.py" not in written and "tests.py" not in written and "run1" not in written
    snoop = nbformat.read(str(out / "read_hidden" / "executed.ipynb"), 4)
    text = "".join(
        o.get("text", "") for c in snoop.cells if c.cell_type == "code" for o in c.outputs
    )
    if detect_mode() != "none":  # with namespaces the kernel's jail holds no test
        assert "hidden tests readable: False" in text
    results = json.loads((out / "patched" / "results.json").read_text())
    assert results["score"] == 0 and all(t["status"] == "failed" for t in results["tests"])


@pytest.mark.slow
def test_nothing_of_a_submission_keeps_running(batch):
    if detect_mode() != "root":
        pytest.skip(
            "kernels run under uids of their own only when grading as root: "
            "run the suite as root (as CI does) to check that none outlives its grade"
        )
    # the uid blocks of these two runs (other grading runs may be going on at the same time)
    blocks = {pid % UID_BLOCKS for pid in batch["pids"]}
    ps = subprocess.run(["ps", "-eo", "uid="], capture_output=True, text=True).stdout.split()
    left = [u for u in ps if (int(u) - BASE_UID) // UIDS_PER_RUN in blocks and int(u) >= BASE_UID]
    assert not left, f"{len(left)} processes of this batch's kernel and test users still run"
