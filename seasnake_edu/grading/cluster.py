"""Grading a class on a Dask distributed cluster: one task per submission.

``seasnake-edu grade LAB SUBMISSION... --scheduler tcp://HOST:8786`` (or
``grade_batch(..., scheduler=...)``) sends each submission, with the grader
bundle, to a worker of the cluster. The worker grades it exactly as a local run
does (:func:`grade_one`: its own sandbox, kernel, jail and cgroup on the
worker's machine) and returns the plain result, which the instructor's machine
turns into ``grades.csv``, ``results.json`` and the executed notebooks.

Every worker machine needs this package installed (the same version), and should
run its ``dask worker`` as root for the full isolation (see ``labs/README.md``);
each result records the sandbox mode of the machine that graded it. The bundle
travels to the workers inside the task: run the scheduler on a network only the
course's machines reach.
"""

from __future__ import annotations

import dataclasses
import os
import queue
import shutil
import tempfile
import threading
import uuid
from pathlib import Path

#: Seconds to wait for the scheduler before giving up.
CONNECT_TIMEOUT = 30

#: Parallel slots of one worker process (each gives its kernels and tests their own uids).
_slots: queue.Queue | None = None
_slots_lock = threading.Lock()


def _slot_queue() -> queue.Queue:
    global _slots
    from . import sandbox

    with _slots_lock:
        if _slots is None:
            _slots = queue.Queue()
            for k in range(sandbox.MAX_JOBS):
                _slots.put(k)
    return _slots


def grade_one(bundle_files: dict, notebook: bytes, settings: dict) -> dict:
    """Grade one submission on this machine; the task a cluster worker runs.

    Parameters
    ----------
    bundle_files : dict of str to bytes
        The grader bundle's files (see :mod:`.bundle`).
    notebook : bytes
        The submitted notebook.
    settings : dict
        :class:`~.batch.Settings` as a dict.

    Returns the worker result (plain values), with ``sandbox`` and ``host`` set.
    """
    from . import sandbox
    from .batch import Settings, _run_one
    from .tester import BUNDLE_FILES, bundle_hash

    settings = Settings(**settings)
    mode = sandbox.check_mode(settings.mode)
    work = Path(tempfile.mkdtemp(prefix="seasnake-task-"))  # 0700
    slots = _slot_queue()
    slot = slots.get()
    try:
        bundle = work / "bundle"
        bundle.mkdir(mode=0o700)
        for name in BUNDLE_FILES:
            (bundle / name).write_bytes(bundle_files[name])
            (bundle / name).chmod(0o600)
        (work / "submission.ipynb").write_bytes(notebook)
        result = _run_one(
            bundle,
            bundle_hash(bundle),
            work / "submission.ipynb",
            work / "scratch",
            settings,
            mode,
            slot,
            f"{os.getpid()}-{uuid.uuid4().hex[:8]}",
        )
    finally:
        slots.put(slot)
        shutil.rmtree(work, ignore_errors=True)
    result["sandbox"] = mode
    result["host"] = os.uname().nodename
    return result


def grade_on_cluster(scheduler, bundle: Path, submissions, settings):
    """Yield ``(index, result)`` as the cluster grades each of ``submissions``.

    ``scheduler`` is an address (``tcp://host:8786``) or a ``distributed.Client``.
    A task the cluster loses (a worker that died) yields a failed result saying so.
    """
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ImportError(
            "grading on a cluster needs Dask distributed: pip install 'seasnake_edu[cluster]'"
        ) from None
    from .tester import BUNDLE_FILES

    own = not isinstance(scheduler, Client)
    client = Client(scheduler, timeout=CONNECT_TIMEOUT) if own else scheduler
    try:
        files = client.scatter(
            {name: (Path(bundle) / name).read_bytes() for name in BUNDLE_FILES}, broadcast=True
        )
        plain = dataclasses.asdict(settings)
        futures = [
            client.submit(grade_one, files, Path(path).read_bytes(), plain, pure=False)
            for path in submissions
        ]
        index = {future.key: i for i, future in enumerate(futures)}
        for future in as_completed(futures):
            i = index[future.key]
            try:
                yield i, future.result()
            except Exception as err:  # the task, not the submission, failed
                yield (
                    i,
                    {
                        "status": "failed",
                        "reason": f"the cluster could not grade it: {type(err).__name__}: {err}"[
                            :600
                        ],
                    },
                )
    finally:
        if own:
            client.close()
