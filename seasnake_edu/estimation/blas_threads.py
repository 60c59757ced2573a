"""One BLAS thread while the estimator works, whatever the process uses otherwise.

The filters multiply and factor matrices of a few dozen to a hundred rows (61 states and
112 measurements for 16 modules). OpenBLAS, numpy's and scipy's BLAS, splits such products
over all the cores by default; at these sizes the threads' start and hand-over cost more
than the work, and on a machine whose cores are busy with anything else the worker threads
wait for a core on every call. In a plain ``python`` process on a 2-core machine shared with
other jobs, ``SnakeEstimator(16).update`` ran at about 60 Hz with OpenBLAS's default threads
against about 640 Hz with one.

Setting ``OPENBLAS_NUM_THREADS=1`` before numpy is imported would fix that for the whole
process, including the user's own large products that do gain from the threads. Instead,
:func:`single_blas_thread` (a decorator; :class:`one_blas_thread` as a ``with`` block)
lowers every loaded BLAS library to one thread only for the
duration of an estimator call (:meth:`SnakeEstimator.update`, the filters' ``predict`` and
``update``, the outlier tests) and puts back the count it found on the way out: the rest of
the process keeps its settings. The libraries are found by ``threadpoolctl`` (once, at the
first call); a call costs a few microseconds (two ctypes calls per library), nested calls
nothing. The count of threads is a setting of the library, not of a Python thread: code that
runs BLAS in another Python thread *while* an estimator call is under way gets one thread too.

Set :data:`ENABLED` to False (or use :func:`thread_control`) to leave BLAS alone, e.g. to
compare; the results are the same either way (``tests/test_estimation_threads.py``).

Examples
--------
>>> import numpy as np
>>> @single_blas_thread
... def gram(A):
...     return A @ A.T
>>> gram(np.eye(3)).shape
(3, 3)
>>> with thread_control(False):
...     gram(np.eye(2)).shape
(2, 2)
"""

from __future__ import annotations

import functools
import threading
import warnings
from contextlib import contextmanager

__all__ = [
    "ENABLED",
    "single_blas_thread",
    "one_blas_thread",
    "thread_control",
    "blas_thread_counts",
]

ENABLED = True
"""Whether estimator calls lower BLAS to one thread (see the module docstring)."""

_lock = threading.Lock()
_depth = 0  # estimator calls under way (nested or in several Python threads)
_saved: list[tuple[object, int]] = []  # (library controller, its thread count before)
_libraries = None  # threadpoolctl's controllers of the loaded BLAS libraries, found once


def _blas_libraries():
    """threadpoolctl's controllers of the BLAS libraries loaded now (an empty list without it)."""
    global _libraries
    if _libraries is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:  # a declared dependency; without it BLAS keeps its threads
            warnings.warn(
                "threadpoolctl is not installed: BLAS keeps its default threads in the "
                "estimator, which can make it ten times slower on a busy machine "
                "(pip install threadpoolctl)",
                RuntimeWarning,
                stacklevel=3,
            )
            _libraries = []
        else:
            import numpy  # noqa: F401  (numpy's and scipy's BLAS must be loaded to be found)
            import scipy.linalg  # noqa: F401

            _libraries = list(ThreadpoolController().select(user_api="blas").lib_controllers)
    return _libraries


def _enter():
    global _depth
    with _lock:
        _depth += 1
        if _depth == 1:
            for lib in _blas_libraries():
                n = lib.get_num_threads()
                if n is not None and n > 1:
                    lib.set_num_threads(1)
                    _saved.append((lib, n))


def _exit():
    global _depth
    with _lock:
        _depth -= 1
        if _depth == 0:
            while _saved:
                lib, n = _saved.pop()
                lib.set_num_threads(n)


class one_blas_thread:  # noqa: N801  (used like a function: ``with one_blas_thread():``)
    """Context manager: BLAS on one thread inside the block (when :data:`ENABLED`).

    The thread counts found on entry are restored on exit, also when the block raises.
    Module-level functions use this in their body rather than :func:`single_blas_thread`:
    the grader's shortcut check (:mod:`seasnake_edu.grading.shortcuts`) finds a function
    through its source file, which a decorator's wrapper would hide.

    Examples
    --------
    >>> import numpy as np
    >>> with one_blas_thread():
    ...     inside = set(blas_thread_counts().values())
    >>> inside <= {1}
    True
    """

    __slots__ = ("_entered",)

    def __enter__(self):
        self._entered = ENABLED
        if self._entered:
            _enter()
        return self

    def __exit__(self, *exc):
        if self._entered:
            _exit()
        return False


def single_blas_thread(func):
    """Decorate ``func`` so that BLAS runs on one thread while it runs (when :data:`ENABLED`).

    The thread counts found on entry are restored on exit, also when ``func`` raises.
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        if not ENABLED:
            return func(*args, **kwargs)
        _enter()  # within an enclosing call only a count goes up
        try:
            return func(*args, **kwargs)
        finally:
            _exit()

    return wrapper


@contextmanager
def thread_control(enabled):
    """Within the block, estimator calls lower BLAS to one thread or leave it alone.

    Parameters
    ----------
    enabled : bool
        True: one BLAS thread during estimator calls (the default behaviour);
        False: BLAS keeps whatever thread count the process has.
    """
    if not isinstance(enabled, bool):
        raise TypeError(f"enabled must be True or False, got {enabled!r}")
    global ENABLED
    before, ENABLED = ENABLED, enabled
    try:
        yield
    finally:
        ENABLED = before


def blas_thread_counts():
    """Thread count of each loaded BLAS library now, as ``{file path: threads}``.

    Examples
    --------
    >>> counts = blas_thread_counts()
    >>> all(isinstance(n, int) and n >= 1 for n in counts.values())
    True
    """
    return {lib.filepath: lib.get_num_threads() for lib in _blas_libraries()}
