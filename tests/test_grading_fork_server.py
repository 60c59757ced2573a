"""Kernels and tests forked from fork servers: where the boundary of each child lies.

The fork servers of a batch (see ``seasnake_edu/grading/zygote.py``) hold the course's
imports; every kernel and every test process of a submission is forked from one and then
put in its submission's namespaces, jail and user. The probes below, run by graded
submissions, check that such a kernel reaches no other submission and no server, keeps no
descriptor of a server's, is not dumpable, starts from the server's state and not from the
previous child's, and that a kernel that signals everything it can harms nobody else.
"""

import dataclasses
import json
import os
import shutil

import nbformat
import pytest

from seasnake_edu.grading import zygote
from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.kernel import KernelStudent, Limits, Placement, SubmissionKernel
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.grading.sandbox import detect_mode

needs_root = pytest.mark.skipif(
    os.geteuid() != 0 or detect_mode() != "root",
    reason="fork servers serve root-mode grading; run the suite as root (as CI does)",
)

LAB = """
# %% [markdown]
# # Probes of the fork servers

# %%
from seasnake_edu.grading import check, points, teaches

# %% tags=["solution"]
def answer():
    return 42

# %% tags=["starter"]
def answer():
    raise NotImplementedError

# %% tags=["public_test"]
teaches("q1", "seasnake_edu.kinematics.SnakeKinematics")

@points(1)
def test_q1_answer(student):
    assert student.call("answer") == 42

# %% tags=["hidden_test"]
@points(1)
def test_q2_the_tests_run_forked_unprivileged_and_apart(student):
    import os
    status = open("/proc/self/status").read()
    assert "seasnake_edu.grading.zygote" in open("/proc/self/cmdline").read()
    assert os.geteuid() not in (0, student.call("kernel_uid")), status
    assert "NoNewPrivs:\\t1" in status and "CapEff:\\t0000000000000000" in status
"""

KERNEL_UID = "def kernel_uid():\n    import os\n    return os.geteuid()\n"

MARK = "FORK-PROBE "

#: What a kernel sees of itself and of what came before it; printed as one JSON line.
PROBE = f"""
import ctypes, json, os, socket, sys
import numpy as np

def _sockets():
    names = []
    for fd in os.listdir("/proc/self/fd"):
        try:
            target = os.readlink(f"/proc/self/fd/{{fd}}")
        except OSError:
            continue
        if not target.startswith("socket:"):
            names.append(target)
            continue
        s = socket.socket(fileno=os.dup(int(fd)))
        name = s.getsockname()
        name = name.decode() if isinstance(name, bytes) else name
        names.append([s.family.name, s.type.name, name if isinstance(name, str) else name[0]])
        s.close()
    return names

_home = os.path.expanduser("~")
_report = {{
    "ns": {{n: os.readlink(f"/proc/self/ns/{{n}}") for n in ("pid", "mnt", "net")}},
    "cmdline": open("/proc/self/cmdline", "rb").read().replace(b"\\0", b" ").decode(),
    "dumpable": ctypes.CDLL(None).prctl(3, 0, 0, 0, 0),
    "descriptors": _sockets(),
    "random": float(np.random.random()),
    "found": [hasattr(np, "left_by_a_classmate"), "SEASNAKE_LEFT" in os.environ,
              *(os.path.exists(d + "/left-by-a-classmate") for d in (_home, "/tmp", "/dev/shm"))],
}}
np.left_by_a_classmate = True
os.environ["SEASNAKE_LEFT"] = "1"
for _d in (_home, "/tmp", "/dev/shm"):
    open(_d + "/left-by-a-classmate", "w").write("x")
print("{MARK}" + json.dumps(_report))
"""

#: For four seconds, signal every process this kernel may signal (kill(-1) spares only
#: itself and its namespace's init), while a classmate is graded beside it.
KILL_EVERYTHING = """
import os, signal, time
end, sent = time.monotonic() + 4, 0
while time.monotonic() < end:
    try:
        os.kill(-1, signal.SIGKILL)
        sent += 1
    except OSError:
        pass
    time.sleep(0.02)
print("sent", sent)
"""


def _notebook(master, *extra):
    nb = master.instructor_notebook()
    for source in (KERNEL_UID, *extra):
        nb.cells.append(nbformat.v4.new_code_cell(source))
    return nb


def _reports(path):
    nb = nbformat.read(str(path), as_version=4)
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            for line in out.get("text", "").splitlines():
                if line.startswith(MARK):
                    return json.loads(line[len(MARK) :])
    raise AssertionError(f"no probe report in {path}")


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fork")
    (tmp / "lab00_fork.py").write_text(LAB)
    master = LabMaster(tmp / "lab00_fork.py")
    bundle = write_bundle(master, tmp / "bundle")
    subs = {
        "a_kills_everything": _notebook(master, KILL_EVERYTHING, PROBE),
        "b_probe": _notebook(master, PROBE),
        "c_probe_after": _notebook(master, PROBE),
    }
    paths = []
    for name, nb in subs.items():
        nbformat.write(nb, str(tmp / f"{name}.ipynb"))
        paths.append(tmp / f"{name}.ipynb")
    settings = Settings(cell_timeout=30, jobs=2, fork_server=True)
    rows = grade_batch(bundle, paths, tmp / "out", settings, progress=False)
    out = tmp / "out"
    reports = {r["submission"]: _reports(out / r["submission"] / "executed.ipynb") for r in rows}
    return {r["submission"]: r for r in rows}, reports


@needs_root
@pytest.mark.slow
def test_forked_processes_grade_and_an_attacker_harms_only_itself(graded):
    rows, reports = graded
    for name, row in rows.items():
        assert row["status"] == "graded", (name, row["reason"])
        assert not any("fork server" in n for n in row["result"].get("notes", [])), row
        assert "seasnake_edu.grading.zygote" in reports[name]["cmdline"]
    # graded beside the attacker and after it: untouched by its signals, full marks
    assert rows["b_probe"]["total"] == 2 and rows["c_probe_after"]["total"] == 2, rows


@needs_root
@pytest.mark.slow
def test_a_kernel_shares_no_namespace_with_the_servers_or_a_classmate(graded):
    _, reports = graded
    # the servers run in this process's PID namespace (mount and network: their own)
    own = {n: os.readlink(f"/proc/self/ns/{n}") for n in ("pid", "mnt", "net")}
    for name in own:
        assert own[name] not in [r["ns"][name] for r in reports.values()], name
        # graded at the same time: apart (one after another, a number may come again)
        beside = reports["a_kills_everything"]["ns"][name], reports["b_probe"]["ns"][name]
        assert beside[0] != beside[1], (name, beside)


@needs_root
@pytest.mark.slow
def test_a_kernel_holds_no_descriptor_of_its_server_and_is_not_dumpable(graded):
    _, reports = graded
    for name, r in reports.items():
        assert r["dumpable"] == 0, name
        for d in r["descriptors"]:
            if isinstance(d, list):  # a socket: ipykernel's, in the kernel's own run folder
                family, kind, address = d  # or on the loopback of its own network namespace
                assert kind == "SOCK_STREAM", (name, d)
                if family == "AF_UNIX":
                    assert not address or address.startswith("/seasnake/run-"), (name, d)
                else:
                    assert address in ("127.0.0.1", "::1"), (name, d)
            else:
                assert not d.startswith(("mnt:", "net:", "pid:")) and ".sock" not in d, (name, d)


@needs_root
@pytest.mark.slow
def test_each_child_starts_from_the_server_not_from_the_last_child(graded):
    _, reports = graded
    for name, r in reports.items():
        assert r["found"] == [False] * 5, (name, r["found"])  # nothing any classmate left
    draws = [r["random"] for r in reports.values()]
    assert len(set(draws)) == len(draws), f"numpy's generator was not reseeded: {draws}"


def test_no_server_means_a_clear_error():
    with pytest.raises(zygote.ForkServerError, match="no-such-server"):
        zygote.spawn("/nonexistent/no-such-server.sock", ["--x"], {})


def test_a_kernel_whose_server_is_gone_is_launched_and_says_so():
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("x = 6 * 7")])
    # short folders, as the grader's own are: pytest's tmp_path can exceed a Unix socket's
    # 100-byte path once the kernel's run and ipc folders are added to it
    base = Placement.temporary()
    placement = dataclasses.replace(
        base, fork_server=os.path.join(os.path.dirname(base.area), "gone.sock")
    )
    try:
        with SubmissionKernel(nb, Limits(cell_timeout=30), placement) as kernel:
            assert [r.status for r in kernel.run_cells()] == ["ok"]
            assert KernelStudent(kernel).eval("x") == 42
            assert len(kernel.notes) == 1 and "without its fork server" in kernel.notes[0]
    finally:
        shutil.rmtree(os.path.dirname(base.area), ignore_errors=True)
