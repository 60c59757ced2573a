"""Lab authoring and autograding.

Authoring: a lab master (``solutions/labNN_topic.py``, jupytext percent format)
holds the whole lab; :class:`LabMaster` turns it into the student notebook, the
instructor notebook and the grader bundle (see :mod:`.master`, :mod:`.build`).

Grading: :func:`grade_batch` runs each submission in its own sandboxed process
(:mod:`.sandbox`: namespaces; :mod:`.jail`: an allow-list of the filesystem;
:mod:`.cgroups`: memory and processes) and kernel (:mod:`.kernel`,
:mod:`.launcher`), and scores it with the lab's tests, run in a process of their
own (:mod:`.tester`) that sees the student's work only as plain values
(:mod:`.plain`). As root, kernels and test processes are forked from fork servers
that have the course's imports done (:mod:`.zygote`), each then put in its
submission's sandbox.

In a lab notebook::

    from seasnake_edu.grading import check, points, assert_close
    check("q1")       # run the public tests of question 1
    teaches("q3", "seasnake_edu.kinematics.SnakeKinematics")  # graded without it

Commands: ``seasnake-edu labs build`` and ``seasnake-edu grade``; the tags, the
limits, the sandbox and what happens without Linux namespaces are described
in ``labs/README.md`` and :mod:`.sandbox`.
"""

from .checks import (
    LocalStudent,
    StudentError,
    assert_close,
    check,
    hidden_rng,
    hidden_seed,
    points,
)
from .shortcuts import ShortcutError, teaches

__all__ = [
    "LocalStudent",
    "ShortcutError",
    "StudentError",
    "assert_close",
    "check",
    "hidden_rng",
    "hidden_seed",
    "points",
    "teaches",
    "LabMaster",
    "grade_batch",
    "Settings",
]


def __getattr__(name):
    if name == "LabMaster":
        from .master import LabMaster

        return LabMaster
    if name in ("grade_batch", "Settings"):
        from . import batch

        return getattr(batch, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
