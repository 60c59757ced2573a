"""Vectorised forward kinematics of the snake chain and its body frames.

The measurement model evaluates the kinematics for every sigma point at three
instants (for the finite differences), i.e. a few hundred chains per filter
step; Pinocchio, called once per chain, would cost milliseconds. These numpy
versions do the whole batch at once. They follow the frame convention of
``DESIGN.md`` and are checked against :class:`~seasnake_edu.kinematics.SnakeKinematics`
in the tests::

    B_i     = I_i · Trans(-0.0273, 0, 0) · Rot_y(θ_i)
    I_{i+1} = B_i · Trans(-0.0366, 0, 0) · Rot_x(+π/2)

Examples
--------
>>> import numpy as np
>>> R, p = chain_frames(np.zeros((2, 16)))
>>> R.shape, p.shape
((2, 16, 3, 3), (2, 16, 3))
>>> round(float(p[0, 1, 0]), 4)  # module 2's joint: one module length behind module 1's
-0.0912
"""

from __future__ import annotations

import numpy as np

from ..specs import SEA_SNAKE_MODULE

BODY_FRAMES = ("virtual_chassis", "head_orientation_centre", "head")
"""Body frames the estimator can work in (the report's section 4.1):

``"virtual_chassis"``: origin at the modules' mean, axes along their principal
directions (Rollinson, Buchan & Choset 2012); ``"head_orientation_centre"``:
origin at the modules' mean, axes of the head; ``"head"``: the head frame.
"""

_TWIST = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # Rot_x(+π/2)


def chain_frames(q, input_to_joint=None, joint_to_output=None):
    """Module body frames in the head frame for a batch of joint vectors.

    Parameters
    ----------
    q : (..., N) array
        Joint angles (radians), any leading batch shape.
    input_to_joint, joint_to_output : float, optional
        Module geometry; default ``specs.SEA_SNAKE_MODULE``.

    Returns
    -------
    R : (..., N, 3, 3) array
        Orientation of each module's body frame in the head frame.
    p : (..., N, 3) array
        Position of each body frame (the joint centre) in the head frame.
    """
    a = SEA_SNAKE_MODULE.input_to_joint if input_to_joint is None else input_to_joint
    b = SEA_SNAKE_MODULE.joint_to_output if joint_to_output is None else joint_to_output
    q = np.asarray(q, dtype=float)
    batch = q.shape[:-1]
    n = q.shape[-1]
    # Work on axis vectors laid out (3, *batch) so each update is a few vector operations;
    # with B_i = I_i · Rot_y(θ_i) and I_{i+1} = B_i · Rot_x(π/2), the columns go
    #   B_i   = (c x − s z,  y,  s x + c z)      of I_i = (x, y, z)
    #   I_i+1 = (B_i.x,  B_i.z,  −y)
    qt = np.moveaxis(q, -1, 0)
    c, s = np.cos(qt), np.sin(qt)
    shape = (3,) + batch
    x = np.zeros(shape)
    y = np.zeros(shape)
    z = np.zeros(shape)
    x[0], y[1], z[2] = 1.0, 1.0, 1.0
    xs, ys, zs, inx = [], [], [], []
    for i in range(n):
        ci, si = c[i], s[i]
        bx = ci * x - si * z
        bz = si * x + ci * z
        inx.append(x)
        xs.append(bx)
        ys.append(y)
        zs.append(bz)
        x, y, z = bx, bz, -y
    X, Y, Z = np.stack(xs, -1), np.stack(ys, -1), np.stack(zs, -1)  # (3, *batch, n)
    R = np.moveaxis(np.stack([X, Y, Z], axis=-1), 0, -2)  # (*batch, n, 3, 3)
    # Positions: every module moves the chain by -a along I_i's x, then -b along B_i's x.
    shift = -a * np.stack(inx, -1)
    shift[..., 1:] -= b * X[..., :-1]
    p = np.moveaxis(np.cumsum(shift, axis=-1), 0, -1)
    return R, p


def angular_rate(R_before, R_after, step):
    """Angular velocity in the frame's own axes (..., 3) from its rotations ``step`` s apart.

    The skew part of ``R_beforeᵀ R_after`` over ``step``: a central difference when the two
    rotations straddle the instant of interest, exact to first order in the angle turned.

    Examples
    --------
    >>> import numpy as np
    >>> c, s = np.cos(0.002), np.sin(0.002)  # 0.002 rad about z in 0.01 s
    >>> rate = angular_rate(np.eye(3), np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), 0.01)
    >>> np.round(rate, 6).tolist()
    [0.0, 0.0, 0.2]
    """
    M = np.swapaxes(R_before, -1, -2) @ R_after
    skew = np.stack(
        [M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]],
        axis=-1,
    )
    return 0.5 * skew / step


def _sign(x):
    s = np.sign(x)
    return np.where(s == 0, 1.0, s)


def virtual_chassis_fast(points, previous=None, tol=1e-4):
    """The virtual chassis of a batch of point sets: rotations (B, 3, 3) and origins (B, 3).

    The same frame as :func:`seasnake_edu.kinematics.virtual_chassis` (same
    sign rules; x toward the head, or continuous with ``previous``), computed
    from the eigenvectors of the 3×3 scatter matrices, which is several times
    faster than a batched SVD of the points.

    Parameters
    ----------
    points : (B, M, 3) array
    previous : (3, 3) or (B, 3, 3) array, optional
        Rotations whose axis signs (and, where spreads are equal, whose axes
        within the degenerate plane) are kept.
    """
    P = np.asarray(points, dtype=float)
    c = P.mean(axis=-2)
    X = P - c[..., None, :]
    C = np.swapaxes(X, -1, -2) @ X
    lam, V = np.linalg.eigh(C)  # ascending
    V = V[..., ::-1].copy()
    s = np.sqrt(np.clip(lam[..., ::-1], 0.0, None))
    scale = np.maximum(s[..., 0], 1e-12)
    if previous is None:
        ref = np.broadcast_to(np.eye(3), V.shape)
    else:
        ref = np.broadcast_to(np.asarray(previous, dtype=float), V.shape)
    # y and z equally spread (a straight line): take y as the previous y
    # projected off x, the rotation within that plane closest to the previous frame.
    degenerate_yz = s[..., 1] - s[..., 2] <= tol * scale
    if np.any(degenerate_yz):
        x = V[degenerate_yz, :, 0]
        y = (
            ref[degenerate_yz, :, 1]
            - np.einsum("bi,bi->b", ref[degenerate_yz, :, 1], x)[:, None] * x
        )
        norm = np.linalg.norm(y, axis=-1, keepdims=True)
        fallback = ref[degenerate_yz, :, 2]
        y = np.where(norm > 1e-9, y / np.where(norm > 1e-9, norm, 1.0), fallback)
        V[degenerate_yz, :, 1] = y
    if previous is None:
        sx = _sign(np.einsum("...i,...i->...", X[..., 0, :], V[..., :, 0]))
        V[..., :, 0] *= sx[..., None]
        proj = np.einsum("...mi,...i->...m", X, V[..., :, 1])
        sy = _sign(np.sum(np.sign(proj) * proj**2, axis=-1))
        sy = np.where(degenerate_yz, 1.0, sy)
    else:
        V[..., :, 0] *= _sign(np.einsum("...i,...i->...", V[..., :, 0], ref[..., :, 0]))[..., None]
        sy = _sign(np.einsum("...i,...i->...", V[..., :, 1], ref[..., :, 1]))
    V[..., :, 1] *= sy[..., None]
    V[..., :, 2] = np.cross(V[..., :, 0], V[..., :, 1])
    # x and y equally spread (a flat circle) is rare in gaits: defer to the reference code.
    degenerate_xy = s[..., 0] - s[..., 1] <= tol * scale
    if np.any(degenerate_xy):
        from ..kinematics import virtual_chassis

        flat_V, flat_P = V.reshape(-1, 3, 3), P.reshape((-1,) + P.shape[-2:])
        flat_ref = ref.reshape(-1, 3, 3)
        for b in np.flatnonzero(degenerate_xy.ravel()):
            prev = None if previous is None else _as_transform(flat_ref[b])
            flat_V[b] = virtual_chassis(flat_P[b], previous=prev, tol=tol)[:3, :3]
        V = flat_V.reshape(V.shape)
    return V, c


def _as_transform(R):
    T = np.eye(4)
    T[:3, :3] = R
    return T


def body_frame(R_mod, p_mod, kind="virtual_chassis", previous=None):
    """The body frame of a batch of snake shapes: rotation (B, 3, 3), origin (B, 3).

    ``R_mod``, ``p_mod`` are module frames in the head frame (from
    :func:`chain_frames`); ``kind`` is one of :data:`BODY_FRAMES`.
    """
    batch = p_mod.shape[:-2]
    if kind == "virtual_chassis":
        return virtual_chassis_fast(p_mod, previous)
    eye = np.broadcast_to(np.eye(3), batch + (3, 3))
    if kind == "head_orientation_centre":
        return eye, p_mod.mean(axis=-2)
    if kind == "head":
        return eye, np.zeros(batch + (3,))
    raise ValueError(f"body_frame must be one of {BODY_FRAMES}, got {kind!r}")
