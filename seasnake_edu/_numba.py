"""numba's ``njit`` when numba is installed, else a decorator that leaves the function as it is.

numba is a dependency, but the compiled kernels' numpy references still work without it;
modules that compile check :data:`AVAILABLE` and warn when it is False.
"""

from __future__ import annotations

try:
    from numba import njit

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only where numba is missing
    AVAILABLE = False

    def njit(*args, **kwargs):
        def wrap(fn):
            return fn

        return wrap


__all__ = ["AVAILABLE", "njit"]
