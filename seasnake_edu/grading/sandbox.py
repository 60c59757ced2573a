"""Isolation of a submission: Linux namespaces, a hard time limit, unprivileged users.

Each submission's grading process runs as::

    timeout -s KILL T unshare --pid --fork --kill-child --mount-proc --net \
        python -m seasnake_edu.grading.worker ...

* ``--pid --fork --kill-child --mount-proc``: the worker is PID 1 of a new PID
  namespace, so when it ends (or is killed at ``T``) every process the
  submission started ends with it; nothing is left running.
* ``--net``: a network namespace with only a loopback interface (down): no
  network at all. The kernel talks to the grader over ``ipc`` sockets.
* a private mount namespace (implied by ``--mount-proc``), used below.
* ``timeout -s KILL``: the hard limit for the whole submission.

Modes, chosen by :func:`detect_mode` in this order:

Inside, the worker (:mod:`.worker`) builds the jails of :mod:`.jail` in a
private tmpfs: the kernel sees an allow-list of the filesystem (the system, the
interpreter, the package, its own work area and scratch space), never the
tests, the masters, the submissions or the output folder.

``"root"``
    Run by root: the namespaces and jails above; the submission's processes in
    a cgroup of their own (memory and process count for all of them, see
    :mod:`.cgroups`); the kernel runs as an unprivileged user and the tests as
    another (one pair of uids per parallel slot, see :func:`kernel_uid` and
    :func:`tester_uid`), so the kernel cannot read the tests, write the
    grader's files, or signal or trace the grader or the tests. Kernels and
    tests are forked from the batch's fork servers (:mod:`.zygote`) into these
    namespaces, jails and users, unless ``Settings(fork_server=False)``.
``"userns"``
    Not root, but unprivileged user namespaces are allowed: the same
    namespaces and jails inside ``unshare --user --map-root-user``. The kernel
    keeps the grading user's uid without any capability, in a jail without the
    tests; there are no cgroups (memory is limited per process) and no second
    uid, so the kernel and the tests differ by capabilities, not by user.
``"none"``
    Neither works (``unshare`` missing, namespaces disabled, not Linux): no
    isolation beyond a process group, a wall-clock kill and resource limits;
    the kernel has the network and the grading user's files. The grader says
    so in a warning on every run and in each submission's status.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings
from functools import cache

#: In ``"root"`` mode kernels and tests run as uids from ``BASE_UID`` on (:func:`kernel_uid`).
BASE_UID = 61000
#: uids per grading run (half for kernels, half for tests); runs at the same time use
#: different blocks.
UIDS_PER_RUN = 64
UID_BLOCKS = 512
#: Submissions graded at once, at most: one kernel uid and one tests uid each.
MAX_JOBS = UIDS_PER_RUN // 2


def kernel_uid(slot: int, run_id: int | None = None) -> int:
    """The uid of parallel slot ``slot``'s kernels in one grading run.

    Each slot of a run has its own uid, so two kernels graded at once cannot
    read each other's files; the run's block of uids follows from its process
    id, so two grading runs on one machine do not (in all likelihood) share one.
    """
    if not 0 <= slot < MAX_JOBS:
        raise ValueError(f"slot must be in [0, {MAX_JOBS}), got {slot}; use fewer jobs")
    run_id = os.getpid() if run_id is None else run_id
    return BASE_UID + UIDS_PER_RUN * (run_id % UID_BLOCKS) + slot


def tester_uid(slot: int, run_id: int | None = None) -> int:
    """The uid that runs slot ``slot``'s tests: neither root nor any kernel's."""
    return kernel_uid(slot, run_id) + MAX_JOBS


_NS_FLAGS = ["--pid", "--fork", "--kill-child", "--mount-proc", "--net"]

MODE_WARNINGS = {
    "userns": (
        "grading without root: kernels run in their own namespaces and jail, but as the "
        "grading user (without capabilities) and with memory limited per process only. "
        "Grade as root for full isolation."
    ),
    "none": (
        "Linux namespaces are unavailable (no unshare, or not permitted): submissions run "
        "with time and memory limits only, WITH network access and the grading user's files. "
        "Grade on Linux as root for isolation."
    ),
}


def _prefix(mode: str) -> list[str]:
    if mode == "root":
        return ["unshare", *_NS_FLAGS]
    if mode == "userns":
        return ["unshare", "--user", "--map-root-user", *_NS_FLAGS]
    return []


@cache
def available(mode: str) -> bool:
    """Can this machine run a worker in ``mode`` (``"root"`` or ``"userns"``)?"""
    if not sys.platform.startswith("linux") or shutil.which("unshare") is None:
        return False
    if mode == "root" and os.geteuid() != 0:
        return False
    try:
        done = subprocess.run([*_prefix(mode), "true"], capture_output=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0


@cache
def detect_mode() -> str:
    """The strongest isolation this machine allows: ``"root"``, ``"userns"`` or ``"none"``."""
    return next((mode for mode in ("root", "userns") if available(mode)), "none")


def check_mode(mode: str | None) -> str:
    """Validate a requested mode (None: detect) and warn when isolation is weaker."""
    allowed = ("root", "userns", "none")
    if mode is None:
        mode = detect_mode()
    elif mode not in allowed:
        raise ValueError(f"sandbox mode must be one of {allowed}, got {mode!r}")
    if mode in MODE_WARNINGS:
        warnings.warn(MODE_WARNINGS[mode], RuntimeWarning, stacklevel=2)
    return mode


def command(worker_args: list[str], mode: str, hard_timeout: float) -> list[str]:
    """The full command that runs the worker under ``mode`` with a hard kill at the limit."""
    worker = [sys.executable, "-m", "seasnake_edu.grading.worker", *worker_args]
    kill = ["timeout", "-s", "KILL", f"{hard_timeout:.0f}"] if shutil.which("timeout") else []
    return [*kill, *_prefix(mode), *worker]
