"""Per-submission cgroups: the files written on v2 and v1 hierarchies, and a real limit as root."""

import os
import subprocess
import sys

import pytest

from seasnake_edu.grading import cgroups


def _fake_v2(tmp_path):
    root = tmp_path / "cg2"
    root.mkdir()
    (root / "cgroup.controllers").write_text("cpuset cpu io memory pids\n")
    (root / "cgroup.subtree_control").write_text("")
    return root


def test_v2_limits_memory_and_processes_below_the_root(tmp_path):
    root = _fake_v2(tmp_path)
    group = cgroups.create("sub-1", 256 * 2**20, 100, root=root, proc_cgroup="0::/\n")
    d = root / cgroups.GROUP / "sub-1"
    assert group.version == 2 and group.dirs == [d]
    assert (d / "memory.max").read_text() == f"{256 * 2**20}\n"
    assert (d / "pids.max").read_text() == "100\n"
    assert (root / cgroups.GROUP / "cgroup.subtree_control").read_text() == "+memory +pids"
    assert group.procs == [str(d / "cgroup.procs")]


def test_v2_refuses_clearly_when_the_grader_is_not_in_the_root_cgroup(tmp_path):
    root = _fake_v2(tmp_path)
    with pytest.raises(cgroups.CgroupUnavailable, match="runs in /user.slice/x.scope"):
        cgroups.create("s", 2**20, 10, root=root, proc_cgroup="0::/user.slice/x.scope\n")


def test_v2_without_the_memory_controller_is_unavailable(tmp_path):
    root = _fake_v2(tmp_path)
    (root / "cgroup.controllers").write_text("cpu io pids\n")
    with pytest.raises(cgroups.CgroupUnavailable, match="memory"):
        cgroups.create("s", 2**20, 10, root=root, proc_cgroup="0::/\n")


def test_v1_uses_the_memory_and_pids_hierarchies_below_the_graders_own_groups(tmp_path):
    root = tmp_path / "cg1"
    for controller in ("memory", "pids"):
        (root / controller / "a" / "b").mkdir(parents=True)
        (root / controller / "cgroup.procs").write_text("")
    proc = "9:name=systemd:/\n8:pids:/\n4:memory:/a/b\n0::/\n"
    group = cgroups.create("sub-2", 2**30, 50, root=root, proc_cgroup=proc)
    memory = root / "memory" / "a" / "b" / cgroups.GROUP / "sub-2"
    pids = root / "pids" / cgroups.GROUP / "sub-2"
    assert group.version == 1 and group.dirs == [memory, pids]
    assert (memory / "memory.limit_in_bytes").read_text() == f"{2**30}\n"
    assert (pids / "pids.max").read_text() == "50\n"
    (memory / "memory.oom_control").write_text("oom_kill_disable 0\nunder_oom 0\noom_kill 3\n")
    (memory / "memory.max_usage_in_bytes").write_text("12345\n")
    assert group.oom_kills() == 3 and group.peak_memory() == 12345


def test_no_hierarchy_and_bad_arguments_say_what_is_wrong(tmp_path):
    with pytest.raises(cgroups.CgroupUnavailable, match="no cgroup v2 nor v1"):
        cgroups.create("s", 2**20, 10, root=tmp_path, proc_cgroup="0::/\n")
    with pytest.raises(ValueError, match="one path component"):
        cgroups.create("a/b", 2**20, 10, root=tmp_path, proc_cgroup="0::/\n")
    with pytest.raises(ValueError, match="positive"):
        cgroups.create("s", 0, 10, root=tmp_path, proc_cgroup="0::/\n")


def _real_group():
    if os.geteuid() != 0:
        pytest.skip("creating cgroups needs root; run the suite as root (as CI does)")
    try:
        return cgroups.create(f"test-{os.getpid()}", 64 * 2**20, 32)
    except cgroups.CgroupUnavailable as err:
        pytest.skip(f"no cgroups on this machine: {err}")


HOLD = (
    "import sys; from seasnake_edu.grading import cgroups; cgroups.join(sys.argv[1:]); "
    "x = b'1' * ({mb} * 2**20); print(len(x) // 2**20)"
)


def test_a_real_cgroup_stops_what_joins_it_at_its_memory_limit():
    group = _real_group()
    try:
        small = subprocess.run(
            [sys.executable, "-c", HOLD.format(mb=16), *group.procs], capture_output=True
        )
        big = subprocess.run(
            [sys.executable, "-c", HOLD.format(mb=200), *group.procs], capture_output=True
        )
        assert small.returncode == 0 and small.stdout.strip() == b"16", small.stderr
        assert big.returncode != 0, "200 MB were held under a 64 MB limit"
        assert group.oom_kills() >= 1 or b"MemoryError" in big.stderr
    finally:
        group.remove()
    assert not any(d.exists() for d in group.dirs)


def test_sweep_removes_only_empty_cgroups_of_runs_that_are_gone():
    if os.geteuid() != 0:
        pytest.skip("creating cgroups needs root; run the suite as root (as CI does)")
    try:
        stale = cgroups.create("999999999-gone-0", 2**24, 8)  # no such process
    except cgroups.CgroupUnavailable as err:
        pytest.skip(f"no cgroups on this machine: {err}")
    live = cgroups.create(f"{os.getpid()}-sweep-0", 2**24, 8)
    try:
        removed = cgroups.sweep()
        assert set(stale.dirs) <= set(removed)
        assert not any(d.exists() for d in stale.dirs)
        assert all(d.exists() for d in live.dirs), "a running grader's cgroup was swept"
    finally:
        stale.remove()
        live.remove()
