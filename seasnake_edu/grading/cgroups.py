"""A memory and process limit for everything a submission runs, through Linux cgroups.

``RLIMIT_AS`` limits one process: four children of 600 MB each fit under a
"2 GB" limit. A cgroup limits them together. :func:`create` makes one cgroup
per submission, with

* ``memory.max`` (v2) or ``memory.limit_in_bytes`` (v1): the memory of the
  kernel and all its children, files it writes to tmpfs included; beyond it the
  kernel's OOM killer ends one of them (the kernel dies, the grader goes on);
* ``pids.max``: processes and threads together.

Both cgroup v2 (the unified hierarchy) and v1's ``memory`` and ``pids``
hierarchies (hybrid machines) are supported. The kernel's launcher joins the
cgroup itself before it becomes the kernel (see :mod:`.launcher`), so nothing
the submission starts escapes it; the grader's own processes stay outside.
Needs root (or a delegated cgroup); where neither works :func:`create`
raises :class:`CgroupUnavailable` saying why.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path("/sys/fs/cgroup")
GROUP = "seasnake-grading"


class CgroupUnavailable(RuntimeError):
    """No memory and pids cgroups can be made here; the message says why."""


def _own_path(controller: str | None, proc_cgroup: str) -> str:
    for line in proc_cgroup.splitlines():
        _, controllers, path = line.split(":", 2)
        if controller is None and controllers == "":
            return path
        if controller is not None and controller in controllers.split(","):
            return path
    raise CgroupUnavailable(f"this process is in no {controller or 'v2'} cgroup")


@dataclass
class SubmissionCgroup:
    """One submission's cgroup(s). ``procs`` are the ``cgroup.procs`` files to join."""

    version: int
    dirs: list[Path]

    @property
    def procs(self) -> list[str]:
        return [str(d / "cgroup.procs") for d in self.dirs]

    def _read(self, name) -> str | None:
        for d in self.dirs:
            if (d / name).is_file():
                return (d / name).read_text()
        return None

    def peak_memory(self) -> int | None:
        """Largest memory use seen (bytes), where the kernel reports it."""
        text = self._read("memory.peak" if self.version == 2 else "memory.max_usage_in_bytes")
        return int(text) if text and text.strip().isdigit() else None

    def oom_kills(self) -> int:
        """Processes the memory limit has killed."""
        text = self._read("memory.events" if self.version == 2 else "memory.oom_control") or ""
        for line in text.splitlines():
            key, _, value = line.partition(" ")
            if key == "oom_kill" and value.strip().isdigit():
                return int(value)
        return 0

    def remove(self, timeout: float = 30.0) -> bool:
        """Kill whatever is left in the cgroup and remove it; False if it outlived ``timeout``
        (a process that is slow to die, such as one the memory limit has just ended)."""
        deadline = time.monotonic() + timeout
        for d in self.dirs:
            while d.exists():
                kill = d / "cgroup.kill"
                try:
                    if kill.exists():
                        kill.write_text("1")
                    else:
                        for pid in (d / "cgroup.procs").read_text().split():
                            try:
                                os.kill(int(pid), signal.SIGKILL)
                            except ProcessLookupError:
                                pass
                    d.rmdir()
                except OSError:
                    if time.monotonic() > deadline:
                        break
                    time.sleep(0.05)
        return not any(d.exists() for d in self.dirs)


def _v1_parent(root: Path, controller: str, proc_cgroup: str) -> Path:
    """Where this process's v1 ``controller`` hierarchy keeps the grading cgroups."""
    own = _own_path(controller, proc_cgroup).lstrip("/")
    return root / controller / own / GROUP


def sweep(root=ROOT, proc_cgroup=None):
    """Remove the empty cgroups that grading runs no longer running have left behind.

    A submission's cgroup is named ``<pid of its grading run>-...``; it is removed
    only if that process is gone and nothing is left in it. Looks only where
    :func:`create` puts them.
    """
    root = Path(root)
    try:
        proc_cgroup = proc_cgroup or Path("/proc/self/cgroup").read_text()
        if (root / "cgroup.controllers").is_file():
            parents = [root / GROUP]
        else:
            parents = [_v1_parent(root, c, proc_cgroup) for c in ("memory", "pids")]
    except (OSError, CgroupUnavailable):
        return []
    removed = []
    for group in parents:
        for d in group.iterdir() if group.is_dir() else ():
            if not d.is_dir():
                continue
            pid = d.name.split("-", 1)[0]
            if not pid.isdigit() or Path(f"/proc/{pid}").exists():
                continue
            try:
                if not (d / "cgroup.procs").read_text().strip():
                    d.rmdir()
                    removed.append(d)
            except OSError:
                pass
    return removed


def _write(path: Path, value: str):
    try:
        path.write_text(value)
    except OSError as err:
        raise CgroupUnavailable(f"cannot write {value.strip()!r} to {path}: {err}") from None


def _make(parent: Path, name: str) -> Path:
    d = parent / name
    try:
        d.mkdir(exist_ok=True)
    except OSError as err:
        raise CgroupUnavailable(f"cannot create the cgroup {d}: {err}") from None
    return d


def _v2(root: Path, name: str, memory_bytes: int, pids: int, own: str) -> SubmissionCgroup:
    if own != "/":
        # a cgroup that holds processes cannot hand controllers to children
        # ("no internal processes"), so the group hangs off the root only
        raise CgroupUnavailable(
            f"cgroup v2: the grader runs in {own}, not the root cgroup; run it as root "
            "outside any service cgroup (or in a container whose cgroup is delegated)"
        )
    available = (root / "cgroup.controllers").read_text().split()
    missing = [c for c in ("memory", "pids") if c not in available]
    if missing:
        raise CgroupUnavailable(f"cgroup v2 lacks the controllers {missing}")
    _write(root / "cgroup.subtree_control", "+memory +pids")
    group = _make(root, GROUP)
    _write(group / "cgroup.subtree_control", "+memory +pids")
    d = _make(group, name)
    _write(d / "memory.max", f"{memory_bytes}\n")
    if (d / "memory.swap.max").exists():
        _write(d / "memory.swap.max", "0\n")
    _write(d / "pids.max", f"{pids}\n")
    return SubmissionCgroup(2, [d])


def _v1(root: Path, name: str, memory_bytes: int, pids: int, proc_cgroup: str):
    dirs = []
    for controller in ("memory", "pids"):
        group = _v1_parent(root, controller, proc_cgroup)
        dirs.append(_make(_make(group.parent, GROUP), name))
    memory, pid_dir = dirs
    _write(memory / "memory.limit_in_bytes", f"{memory_bytes}\n")
    if (memory / "memory.memsw.limit_in_bytes").exists():  # memory and swap together
        try:
            (memory / "memory.memsw.limit_in_bytes").write_text(f"{memory_bytes}\n")
        except OSError:  # swap accounting off: memory alone is limited
            pass
    _write(pid_dir / "pids.max", f"{pids}\n")
    return SubmissionCgroup(1, dirs)


def create(name: str, memory_bytes: int, pids: int, root=ROOT, proc_cgroup=None):
    """A new cgroup ``name`` limiting memory (bytes) and process count, or raise
    :class:`CgroupUnavailable`.

    ``root`` and ``proc_cgroup`` (the text of ``/proc/self/cgroup``) are for tests.
    """
    if not isinstance(name, str) or not name or "/" in name:
        raise ValueError(f"a cgroup name is one path component, got {name!r}")
    if memory_bytes <= 0 or pids <= 0:
        raise ValueError(f"limits must be positive, got {memory_bytes} bytes and {pids} pids")
    root = Path(root)
    if proc_cgroup is None:
        try:
            proc_cgroup = Path("/proc/self/cgroup").read_text()
        except OSError as err:
            raise CgroupUnavailable(f"no /proc/self/cgroup ({err})") from None
    if (root / "cgroup.controllers").is_file():
        return _v2(root, name, memory_bytes, pids, _own_path(None, proc_cgroup))
    if (root / "memory" / "cgroup.procs").is_file() and (root / "pids" / "cgroup.procs").is_file():
        return _v1(root, name, memory_bytes, pids, proc_cgroup)
    raise CgroupUnavailable(f"no cgroup v2 nor v1 memory and pids hierarchies under {root}")


def join(procs_files):
    """Move this process into the cgroups whose ``cgroup.procs`` files are given."""
    for path in procs_files:
        with open(path, "w") as f:
            f.write("0\n")
