"""Outlier detection by leave-one-sensor-out Mahalanobis distances (report §4.3, Algorithm 1).

For each sensor ``s`` (a block of measurement rows, e.g. one accelerometer's
x-y-z), ``d^{-s}`` is the Mahalanobis distance of the innovation with that
sensor's rows removed (eq. 4.20). A sensor whose removal makes the distance
drop far below that of the others is an outlier: the distances of the
presumed inliers give a mean μ and deviation σ, and a sensor is flagged when
``w^{-s} = (d^{-s} − μ)² / σ²`` exceeds a threshold ζ.

Removing a block from S and inverting costs one inversion per sensor. With
``S⁻¹`` partitioned as ``[[A, B], [Bᵀ, C]]`` (C the block of sensor s), the
Woodbury identity gives ``[S^{-s}]⁻¹ = A − B C⁻¹ Bᵀ`` (eq. 4.21). Writing
``u = S⁻¹ r`` for the full residual r, the distance then collapses to

    d^{-s} = rᵀ S⁻¹ r − u_sᵀ C⁻¹ u_s,

one solve with S in all and a k×k solve per sensor (k = 3 for an IMU axis
triple): this is the ``"woodbury"`` method. ``"naive"`` removes the rows and
inverts for each sensor, as eq. (4.20) is written, for teaching and checking.

Examples
--------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> A = rng.normal(size=(9, 9)); S = A @ A.T + 9 * np.eye(9)
>>> r = rng.normal(size=9)
>>> blocks = [np.arange(0, 3), np.arange(3, 6), np.arange(6, 9)]
>>> d_fast = leave_one_out_distances(r, S, blocks)
>>> d_slow = leave_one_out_distances(r, S, blocks, method="naive")
>>> bool(np.allclose(d_fast, d_slow))
True
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .blas_threads import one_blas_thread
from .linalg import spd_inverse

METHODS = ("woodbury", "naive")


def _check(residual, S, blocks):
    r = np.asarray(residual, dtype=float)
    S = np.asarray(S, dtype=float)
    if r.ndim != 1:
        raise ValueError(f"residual must be a 1-D array, got shape {r.shape}")
    m = r.shape[0]
    if S.shape != (m, m):
        raise ValueError(f"S must be ({m}, {m}) to match the residual, got {S.shape}")
    if not (np.isfinite(r).all() and np.isfinite(S).all()):
        raise ValueError("residual and S must be finite (drop missing rows first)")
    try:
        idx = [np.asarray(b, dtype=int).ravel() for b in blocks]
    except (TypeError, ValueError) as err:
        raise TypeError(f"blocks must be a list of integer index arrays: {err}") from None
    if not idx:
        return r, S, idx
    # All blocks checked at once (one pass over their concatenated rows, not one per block).
    sizes = np.array([b.size for b in idx])
    owner = np.repeat(np.arange(len(idx)), sizes)
    flat = np.concatenate(idx)
    bad = np.flatnonzero(sizes == 0)
    if bad.size:
        raise ValueError(f"block {bad[0]} is empty")
    outside = (flat < 0) | (flat >= m)
    if outside.any():
        k = owner[np.argmax(outside)]
        raise ValueError(f"block {k} has indices outside 0..{m - 1}: {idx[k]}")
    key = np.sort(owner * m + flat)  # a repeat within a block is a repeated key
    repeated = np.flatnonzero(key[1:] == key[:-1])
    if repeated.size:
        k = key[repeated[0]] // m
        raise ValueError(f"block {k} repeats an index: {idx[k]}")
    return r, S, idx


def leave_one_out_distances(residual, S, blocks, method="woodbury") -> np.ndarray:
    """Mahalanobis distance of the residual with each block of rows left out.

    Parameters
    ----------
    residual : (m,) array
        Innovation ``z − ẑ`` (the sign does not matter).
    S : (m, m) array
        Its covariance (symmetric positive definite).
    blocks : list of index arrays
        One per sensor: the rows that sensor contributes.
    method : {"woodbury", "naive"}
        Low-rank update of one inverse, or one inversion per sensor.

    Returns
    -------
    (len(blocks),) array
        ``d^{-s}`` for each sensor, eq. (4.20).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    r, S, idx = _check(residual, S, blocks)
    with one_blas_thread():  # small matrices: BLAS threads cost more than they give
        return _distances(r, S, idx, method)


def _distances(r, S, idx, method, Sinv=None):
    """:func:`leave_one_out_distances` on checked inputs (the filters' fast path).

    ``Sinv``, when the caller has it already, saves the one factorisation.
    """
    if Sinv is None:
        try:
            if method == "woodbury":
                Sinv = spd_inverse(S)
            else:  # only the check that S is positive definite
                sla.cho_factor(S, lower=True, check_finite=False)
        except np.linalg.LinAlgError:
            raise ValueError("S must be positive definite") from None
    if method == "naive":
        out = np.empty(len(idx))
        everything = np.arange(r.size)
        for k, b in enumerate(idx):
            keep = np.setdiff1d(everything, b)
            if keep.size == 0:
                out[k] = 0.0
                continue
            Sk = S[np.ix_(keep, keep)]
            out[k] = r[keep] @ np.linalg.solve(Sk, r[keep])
        return out
    if isinstance(idx, np.ndarray):
        return _woodbury_same_size(r, Sinv, idx)
    if len(idx) == 0:
        return np.zeros(0)
    from . import outlier_kernel  # here: numba is imported only when first needed

    if outlier_kernel.AVAILABLE:  # one compiled call for blocks of any sizes
        flat = np.concatenate(idx)
        starts = np.zeros(len(idx) + 1, dtype=np.int64)
        np.cumsum([b.size for b in idx], out=starts[1:])
        out = np.empty(len(idx))
        outlier_kernel.woodbury_distances(r, Sinv, flat, starts, out)
        return out
    # numpy: one batched solve per block size (e.g. the encoders' 1, the IMUs' 3)
    sizes = np.array([b.size for b in idx])
    out = np.empty(len(idx))
    for k in np.unique(sizes):
        members = np.flatnonzero(sizes == k)
        out[members] = _woodbury_same_size(r, Sinv, np.stack([idx[i] for i in members]))
    return out


def _woodbury_same_size(r, Sinv, B):
    """Woodbury distances for blocks of one size, the rows of ``B`` (K, k): batched solves."""
    u = Sinv @ r
    C = Sinv[B[:, :, None], B[:, None, :]]
    us = u[B]
    return r @ u - np.einsum("bi,bi->b", us, np.linalg.solve(C, us[..., None])[..., 0])


def outlier_scores(distances, n_discard=None) -> np.ndarray:
    """``w^{-s} = (d^{-s} − μ)² / σ²`` with μ, σ from the presumed inliers.

    The ``n_discard`` sensors with the smallest leave-one-out distances (the
    likeliest outliers) are left out of μ and σ. The report discards "4
    sensors, or one quarter of the robot's sensors"; the default (None) is one
    quarter of the sensors tested, which keeps the statistics clean when all
    of a quarter of the modules' IMUs are bad (4 modules = 8 sensors of 32).
    """
    d = np.asarray(distances, dtype=float)
    if d.ndim != 1:
        raise ValueError(f"distances must be 1-D, got shape {d.shape}")
    if n_discard is None:
        n_discard = -(-d.size // 4)  # a quarter, rounded up
    if not isinstance(n_discard, (int, np.integer)) or n_discard < 0:
        raise ValueError(f"n_discard must be a non-negative integer, got {n_discard!r}")
    if d.size - n_discard < 2:
        raise ValueError(
            f"need at least 2 presumed inliers: {d.size} sensors, n_discard={n_discard}"
        )
    inliers = np.sort(d)[n_discard:]
    mu = inliers.mean()
    # A floor on σ so identical distances (σ = 0) give finite scores.
    sigma = max(inliers.std(), 1e-9 * max(abs(mu), 1.0))
    return (d - mu) ** 2 / sigma**2


def detect_outliers(
    residual, S, blocks, threshold=50.0, n_discard=None, method="woodbury", groups=None
):
    """Which sensors are outliers (Algorithm 1): a boolean array, one entry per block.

    Parameters
    ----------
    residual, S, blocks, method
        As for :func:`leave_one_out_distances`.
    threshold : float
        ζ: a sensor is an outlier when its score exceeds it. The report finds
        10–50 works regardless of sensor type or motion (§4.3.2).
    n_discard : int, optional
        Sensors left out of each group's inlier statistics (default: a quarter
        of the group, see :func:`outlier_scores`); lowered so that two remain,
        and a group of fewer than three sensors flags nothing.
    groups : list of index lists, optional
        Sensors of one kind whose distances are compared with each other (the
        report compares "similar sensors", e.g. all accelerometers, all gyros);
        default: all blocks form one group.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(1)
    >>> S = np.eye(96)
    >>> r = rng.normal(size=96); r[6:9] += 40.0     # sensor 2 of 32 is corrupted
    >>> blocks = [np.arange(3 * k, 3 * k + 3) for k in range(32)]
    >>> flagged = detect_outliers(r, S, blocks)
    >>> bool(flagged[2]), int(flagged.sum()) <= 2   # found; at most a chance inlier besides
    (True, True)
    """
    if not threshold > 0:
        raise ValueError(f"threshold must be > 0, got {threshold!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    with one_blas_thread():  # small matrices: BLAS threads cost more than they give
        d = _distances(*_check(residual, S, blocks), method)
    if groups is None:
        return _flag(d, threshold, n_discard)
    flags = np.zeros(d.size, dtype=bool)
    for g in groups:
        g = np.asarray(g, dtype=int)
        if g.size and (g.min() < 0 or g.max() >= d.size):
            raise ValueError(f"groups must index the {d.size} blocks, got {g}")
        flags[g] = _flag(d[g], threshold, n_discard)
    return flags


def _flag(d, threshold, n_discard):
    if d.size < 3:
        return np.zeros(d.size, dtype=bool)
    n = -(-d.size // 4) if n_discard is None else int(n_discard)
    w = outlier_scores(d, min(n, d.size - 2))
    return w > threshold
