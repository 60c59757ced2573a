"""Sandbox modes, the fallback without namespaces, limits, and the Gradescope package."""

import json
import stat
import sys
import tempfile
import zipfile
from pathlib import Path

import nbformat
import pytest

from seasnake_edu.grading import sandbox
from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle, write_gradescope
from seasnake_edu.grading.master import LabMaster

from .test_grading_master import GOOD


@pytest.fixture
def toy(tmp_path):
    path = tmp_path / "lab00_demo.py"
    path.write_text(GOOD)
    master = LabMaster(path)
    return master, write_bundle(master, tmp_path / "bundle")


def test_command_kills_and_isolates():
    cmd = sandbox.command(["--x"], "root", 100)
    assert cmd[:4] == ["timeout", "-s", "KILL", "100"]
    assert cmd[4:10] == ["unshare", "--pid", "--fork", "--kill-child", "--mount-proc", "--net"]
    assert cmd[-3:] == ["-m", "seasnake_edu.grading.worker", "--x"][-3:]
    assert "--map-root-user" in sandbox.command([], "userns", 10)
    assert "unshare" not in sandbox.command([], "none", 10)


def test_kernel_and_test_uids_differ_by_slot_by_role_and_by_run():
    uids = {
        (role.__name__, slot, run): role(slot, run_id=run)
        for role in (sandbox.kernel_uid, sandbox.tester_uid)
        for slot in range(sandbox.MAX_JOBS)
        for run in (7, 8)
    }
    assert len(set(uids.values())) == len(uids)  # no two (role, slot, run) share a uid
    assert min(uids.values()) >= sandbox.BASE_UID
    top = sandbox.tester_uid(sandbox.MAX_JOBS - 1, run_id=sandbox.UID_BLOCKS - 1)
    assert top < sandbox.BASE_UID + sandbox.UIDS_PER_RUN * sandbox.UID_BLOCKS
    with pytest.raises(ValueError, match="fewer jobs"):
        sandbox.kernel_uid(sandbox.MAX_JOBS)


def test_weaker_modes_warn_and_unknown_modes_are_refused():
    with pytest.warns(RuntimeWarning, match="WITH network access"):
        sandbox.check_mode("none")
    with pytest.warns(RuntimeWarning, match="without capabilities"):
        sandbox.check_mode("userns")
    with pytest.raises(ValueError, match="sandbox mode must be one of"):
        sandbox.check_mode("docker")


def test_settings_are_validated():
    for kwargs in ({"cell_timeout": 0}, {"jobs": 0}, {"memory_mb": 10}, {"total_timeout": "1"}):
        with pytest.raises(ValueError):
            Settings(**kwargs)


def test_bundle_is_private(toy):
    _, bundle = toy
    assert stat.S_IMODE(bundle.stat().st_mode) == 0o700
    assert stat.S_IMODE((bundle / "tests.py").stat().st_mode) == 0o600


def test_grading_without_namespaces_still_grades_and_says_so(toy, tmp_path):
    master, bundle = toy
    sub = tmp_path / "alice.ipynb"
    nbformat.write(master.instructor_notebook(), str(sub))
    with pytest.warns(RuntimeWarning, match="namespaces are unavailable"):
        rows = grade_batch(bundle, [sub], tmp_path / "out", Settings(mode="none"), progress=False)
    assert rows[0]["status"] == "graded" and rows[0]["total"] == 3
    assert rows[0]["result"]["sandbox"] == "none"
    assert "sandbox none" in (tmp_path / "out" / "grades.csv").read_text()
    summary = json.loads((tmp_path / "out" / "grades.json").read_text())
    assert summary["submissions"][0]["sandbox"] == "none"


def test_unreadable_submission_is_failed_not_zero(toy, tmp_path):
    _, bundle = toy
    bad = tmp_path / "bob.ipynb"
    bad.write_text("{not json")
    rows = grade_batch(bundle, [bad], tmp_path / "out", Settings(), progress=False)
    assert rows[0]["status"] == "failed" and "not a readable notebook" in rows[0]["reason"]
    assert rows[0]["total"] is None
    line = (tmp_path / "out" / "grades.csv").read_text().splitlines()[1]
    assert line.startswith("bob,failed,,,") and "not a readable notebook" in line
    results = json.loads((tmp_path / "out" / "bob" / "results.json").read_text())
    assert results["output"].startswith("NOT GRADED")


def test_gradescope_zip_and_entry_point(toy, tmp_path):
    master, bundle = toy
    zpath = write_gradescope(master, tmp_path / "ag.zip")
    with zipfile.ZipFile(zpath) as z:
        names = set(z.namelist())
        assert {
            "run_autograder",
            "setup.sh",
            "grader/tests.py",
            "grader/grader.json",
            "package/pyproject.toml",
            "package/seasnake_edu/grading/worker.py",
        } <= names
        assert (z.getinfo("run_autograder").external_attr >> 16) & 0o111
        assert "seasnake_edu.grading.gradescope" in z.read("run_autograder").decode()
    from seasnake_edu.grading import gradescope

    subdir = tmp_path / "submission"
    subdir.mkdir()
    results = tmp_path / "results" / "results.json"
    assert (
        gradescope.main(
            ["--bundle", str(bundle), "--submission", str(subdir), "--results", str(results)]
        )
        == 0
    )
    assert "NOT GRADED" in json.loads(results.read_text())["output"]
    nbformat.write(master.instructor_notebook(), str(subdir / "mine.ipynb"))
    gradescope.main(
        ["--bundle", str(bundle), "--submission", str(subdir), "--results", str(results)]
    )
    out = json.loads(results.read_text())
    assert out["score"] == 3
    assert [(t["max_score"], t["visibility"]) for t in out["tests"]] == [
        (1, "visible"),
        (2, "after_published"),
    ]


def test_worker_module_runs_under_this_interpreter():
    assert Path(sys.executable).exists()
    assert sandbox.command([], "none", 5)[4:6] == [sys.executable, "-m"]


def test_a_long_temporary_folder_does_not_break_the_kernels_sockets(toy, tmp_path, monkeypatch):
    # a Unix socket path holds about 100 bytes; the grader's scratch folders live in TMPDIR
    long_tmp = tmp_path / ("very-long-folder-name-" * 6) / "tmp"
    long_tmp.mkdir(parents=True)
    monkeypatch.setenv("TMPDIR", str(long_tmp))
    monkeypatch.setattr(tempfile, "tempdir", str(long_tmp))
    master, bundle = toy
    sub = tmp_path / "alice.ipynb"
    nbformat.write(master.instructor_notebook(), str(sub))
    rows = grade_batch(bundle, [sub], tmp_path / "out", Settings(), progress=False)
    assert len(str(long_tmp)) > 120 and rows[0]["total"] == 3, rows[0]["reason"]
