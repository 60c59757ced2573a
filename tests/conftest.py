"""Shared fixtures for the test suite."""

import os
import sys

if "numpy" not in sys.modules:
    # As the estimate CLI and the benchmarks do: the filters work on small matrices, where a
    # multi-threaded BLAS only adds overhead, and on a shared machine (or under ``pytest -n``)
    # its threads contend for the cores: one estimator run took ~14 s instead of ~0.4 s.
    for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

# Figures drawn by tests never need a screen.
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
