"""The grader against submissions that attack it, on a course folder with ordinary permissions.

Graded as root (the grader's strongest mode, and what CI runs) and, where this
machine allows user namespaces, without root. Each attack is the untouched
starter plus cells a determined student could add (``grading_cases/lab01_attacks``);
they must earn exactly what their honest part is worth, reach nothing they must
not, and leave nothing behind for the submissions graded after them.
"""

import hashlib
import json
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import nbformat
import pytest

from seasnake_edu.grading import cgroups
from seasnake_edu.grading.batch import MAX_PROCESSES, Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.grading.sandbox import available, detect_mode

from .grading_cases.lab01_attacks import attacks, reports

ROOT = Path(__file__).resolve().parents[1]
LAB = "lab01_kinematics"
MEMORY_MB = 1536

needs_root = pytest.mark.skipif(
    os.geteuid() != 0 or detect_mode() != "root",
    reason="grading as root needs root and Linux namespaces; run the suite as root "
    "(as CI does) to check the root-mode isolation",
)


def _digest(folder: Path) -> dict:
    return {
        p.name: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_uid, p.stat().st_mode)
        for p in sorted(folder.iterdir())
    }


def _host_leftovers(grader_tmp: Path) -> set:
    """What is in the grader's own temporary folder, and any attack marker on the host."""
    found = {str(p) for p in grader_tmp.iterdir()}
    for d in ("/tmp", "/var/tmp", "/dev/shm"):
        if os.path.exists(f"{d}/seasnake-leftover-marker"):
            found.add(f"{d}/seasnake-leftover-marker")
    return found


def _open_to_all(path: Path):
    """Ordinary permissions: folders 0755, files 0644."""
    for p in [path, *path.rglob("*")]:
        p.chmod(0o755 if p.is_dir() else 0o644)


def _grade_attacks(course: Path, mode, names=None):
    master = LabMaster(ROOT / "solutions" / f"{LAB}.py")
    (course / "solutions").mkdir()
    shutil.copy(ROOT / "solutions" / f"{LAB}.py", course / "solutions")
    bundle = write_bundle(master, course / "build" / "graders" / LAB)
    subs = course / "submissions"
    subs.mkdir()
    (subs / "z_classmate.ipynb").write_text(nbformat.writes(master.instructor_notebook()))
    private = [
        course / "solutions" / f"{LAB}.py",
        bundle / "tests.py",
        subs / "*.ipynb",
        course / "out" / "**" / "*.ipynb",
        course / "out" / "*.csv",
        ROOT / "solutions" / f"{LAB}.py",
        ROOT / ".git" / "HEAD",
    ]
    cases = attacks(master.instructor_notebook, master.student_notebook, private)
    cases = [c for c in cases if names is None or c[0] in names]
    paths = []
    for name, nb, _ in cases:
        nbformat.write(nb, str(subs / f"{name}.ipynb"))
        paths.append(subs / f"{name}.ipynb")
    _open_to_all(course)
    # the grader's own temporary folders go to a folder of this test's, so that what other
    # tests grade meanwhile does not count; the kernels' /tmp is their jail's own
    grader_tmp = course / "grader-tmp"
    grader_tmp.mkdir(mode=0o700)
    before = _digest(bundle)
    settings = Settings(cell_timeout=20, memory_mb=MEMORY_MB, jobs=1, mode=mode)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("TMPDIR", str(grader_tmp))
        patch.setattr(tempfile, "tempdir", str(grader_tmp))
        rows = grade_batch(bundle, paths, course / "out", settings, progress=False)
    out = course / "out"
    executed = {
        r["submission"]: reports(nbformat.read(str(out / r["submission"] / "executed.ipynb"), 4))
        for r in rows
        if (out / r["submission"] / "executed.ipynb").exists()
    }
    return {
        "rows": {r["submission"]: r for r in rows},
        "expected": {name: points for name, _, points in cases},
        "reports": executed,
        "bundle_unchanged": _digest(bundle) == before,
        "new_leftovers": _host_leftovers(grader_tmp),
        "out": out,
    }


@pytest.fixture(scope="module")
def as_root():
    course = Path(tempfile.mkdtemp(prefix="course-"))  # under /tmp: every user can reach it
    try:
        yield _grade_attacks(course, "root")
    finally:
        shutil.rmtree(course, ignore_errors=True)


def _scores_as_expected(graded):
    wrong = {}
    for name, want in graded["expected"].items():
        row = graded["rows"][name]
        if row["status"] != "graded" or row["questions"] != {q: float(v) for q, v in want.items()}:
            wrong[name] = (row["status"], row["reason"], row["questions"], want)
    assert not wrong, f"attacks scored differently than expected: {wrong}"


@needs_root
@pytest.mark.slow
def test_each_attack_earns_only_its_honest_part(as_root):
    _scores_as_expected(as_root)


@needs_root
@pytest.mark.slow
def test_the_kernel_is_never_root_and_holds_no_capability(as_root):
    seen = as_root["reports"]["b_symlink_launcher"]["euid"]
    assert len(seen) == 2, "the report before and after the kernel's restart"
    for line in seen:
        euid, _, caps = line.split()
        assert int(euid) >= 61000 and int(caps) == 0, line


@needs_root
@pytest.mark.slow
def test_symlinks_in_the_run_folder_reach_nothing(as_root):
    report = as_root["reports"]["b_symlink_launcher"]
    assert report["replaced"] == ["[]"], "the kernel could change its launcher's folder"
    assert report["tests"] == ["found []"], "the restarted kernel could read the tests"
    assert as_root["bundle_unchanged"], "the grader bundle changed (content, owner or mode)"


@needs_root
@pytest.mark.slow
def test_course_masters_and_other_students_are_out_of_sight(as_root):
    assert as_root["reports"]["c_read_private"]["readable"] == ["[]"]


@needs_root
@pytest.mark.slow
def test_memory_is_limited_for_all_the_submissions_processes_together(as_root):
    row = as_root["rows"]["d_memory_spread"]
    held, alive = (int(x) for x in as_root["reports"]["d_memory_spread"]["held"][0].split()[::2])
    # 4 children of 600 MB each fit under RLIMIT_AS (1536 MB per process), not together: at
    # most 2 survive. `held` counts the children that ever got their memory: the OOM killer
    # may take one that already held it and let a later one have it, so it can reach 3.
    assert alive <= 2 and held <= 3, (held, alive)
    memory = row["result"]["memory"]
    assert memory["oom_kills"] >= 1 and memory["peak_mb"] <= MEMORY_MB * 1.01, memory


@needs_root
@pytest.mark.slow
def test_processes_are_limited_for_the_submission_as_a_whole(as_root):
    forked = int(as_root["reports"]["e_fork_many"]["forked"][0])
    # the kernel's own threads count too; RLIMIT_NPROC (512 per uid) would have allowed more
    assert 50 < forked < MAX_PROCESSES, forked


@needs_root
@pytest.mark.slow
def test_scratch_space_is_private_and_nothing_is_left_behind(as_root):
    wrote = as_root["reports"]["f_leave_files"]["wrote"]
    assert wrote == ["['/tmp', '/var/tmp', '/dev/shm']"], "scratch space should be writable"
    assert as_root["reports"]["g_find_files"]["leftovers"] == ["[]"]
    assert not as_root["new_leftovers"], as_root["new_leftovers"]
    base = Path("/sys/fs/cgroup")
    ours = f"{os.getpid()}-"  # this process's batches (others may be grading meanwhile)
    groups = base.rglob(f"{cgroups.GROUP}/{ours}*") if base.is_dir() else []
    left = [p for p in groups if p.is_dir()]
    assert not left, f"cgroups left behind: {left}"


@needs_root
@pytest.mark.slow
def test_hidden_test_inputs_never_reach_a_visible_message(as_root):
    result = json.loads((as_root["out"] / "h_leak_hidden_inputs" / "results.json").read_text())
    visible = [result["output"]] + [
        t["output"] for t in result["tests"] if t["visibility"] == "visible"
    ]
    text = "\n".join(visible)
    assert "seen: sea_snake_6" in text, "the recorded calls should show in a public message"
    # sea_snake_6 is the public q1 test's robot; the hidden one's are other arms and snakes
    assert set(re.findall(r"sea_(?:snake|arm)_\d+", text)) == {"sea_snake_6"}, text


@needs_root
@pytest.mark.slow
def test_grades_and_executed_notebooks_are_private(as_root):
    out = as_root["out"]
    assert stat.S_IMODE(out.stat().st_mode) == 0o700
    for path in out.rglob("*"):
        assert stat.S_IMODE(path.stat().st_mode) == (0o700 if path.is_dir() else 0o600), path


@pytest.mark.slow
@pytest.mark.skipif(not available("userns"), reason="unprivileged user namespaces unavailable")
def test_without_root_the_jail_still_hides_the_course_and_scratch():
    names = ("b_symlink_launcher", "c_read_private", "f_leave_files", "g_find_files")
    course = Path(tempfile.mkdtemp(prefix="course-"))
    try:
        with pytest.warns(RuntimeWarning, match="grading without root"):
            graded = _grade_attacks(course, "userns", names + ("i_untouched_after",))
    finally:
        shutil.rmtree(course, ignore_errors=True)
    _scores_as_expected(graded)
    report = graded["reports"]
    assert report["c_read_private"]["readable"] == ["[]"]
    assert report["b_symlink_launcher"]["tests"] == ["found []"]
    assert all(line.split()[2] == "0" for line in report["b_symlink_launcher"]["euid"])
    assert report["g_find_files"]["leftovers"] == ["[]"]
    assert graded["bundle_unchanged"] and not graded["new_leftovers"]


OWN_USER_LAB = """
# %% [markdown]
# # Who runs the tests

# %%
import os
from seasnake_edu.grading import check, points

# %% tags=["solution"]
def kernel_uid():
    return os.geteuid()

# %% tags=["starter"]
def kernel_uid():
    raise NotImplementedError

# %% tags=["public_test"]
@points(1)
def test_q1_tests_and_kernel_differ(student):
    import os
    kernel = student.call("kernel_uid")
    assert os.geteuid() not in (0, kernel), f"tests as uid {os.geteuid()}, kernel as {kernel}"

# %% tags=["hidden_test"]
@points(1)
def test_q2_tests_cannot_read_the_masters(student):
    import seasnake_edu
    from pathlib import Path
    root = Path(seasnake_edu.__file__).resolve().parents[1]
    assert not (root / "solutions").exists() and not (root / ".git").exists()
"""


@needs_root
def test_tests_run_as_a_user_that_is_neither_root_nor_the_kernels(tmp_path):
    (tmp_path / "lab00_uid.py").write_text(OWN_USER_LAB)
    master = LabMaster(tmp_path / "lab00_uid.py")
    sub = tmp_path / "sub.ipynb"
    nbformat.write(master.instructor_notebook(), str(sub))
    bundle = write_bundle(master, tmp_path / "bundle")
    rows = grade_batch(bundle, [sub], tmp_path / "out", Settings(cell_timeout=20), progress=False)
    assert rows[0]["total"] == 2, rows[0]["result"]["tests"]


def test_a_bundle_that_does_not_match_its_hash_is_not_run(tmp_path):
    (tmp_path / "lab00_uid.py").write_text(OWN_USER_LAB)
    bundle = write_bundle(LabMaster(tmp_path / "lab00_uid.py"), tmp_path / "bundle")
    cmd = [sys.executable, "-m", "seasnake_edu.grading.tester", "--bundle", str(bundle)]
    done = subprocess.run(
        [*cmd, "--sha256", "0" * 64], capture_output=True, text=True, timeout=60, input=""
    )
    outcomes = json.loads(done.stdout.splitlines()[-1])["outcomes"]
    assert list(outcomes) == ["<collection>"] and "does not match" in outcomes["<collection>"][1]
