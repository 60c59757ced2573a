"""Unit quaternions (w, x, y, z), batched over leading axes.

A quaternion ``q`` here maps vectors from a body frame into the world frame:
``v_world = rotation_matrix(q) @ v_body`` (the same convention as hebi-py's
``orientation`` feedback and as Pinocchio's ``Quaternion`` once reordered).

Examples
--------
>>> import numpy as np
>>> q = from_axis_angle([0, 0, 1], np.pi / 2)
>>> np.round(rotation_matrix(q) @ [1, 0, 0], 12)
array([0., 1., 0.])
"""

from __future__ import annotations

import numpy as np


def normalize(q: np.ndarray) -> np.ndarray:
    """``q / |q|`` over the last axis (a zero quaternion becomes the identity)."""
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    out = np.where(n > 1e-300, q / np.where(n > 1e-300, n, 1.0), 0.0)
    if np.any(n <= 1e-300):
        out[..., 0] = np.where(n[..., 0] <= 1e-300, 1.0, out[..., 0])
    return out


def multiply(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product ``p ⊗ q`` (apply q first, then p)."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ],
        axis=-1,
    )


def conjugate(q: np.ndarray) -> np.ndarray:
    """The inverse of a unit quaternion."""
    q = np.array(q, dtype=float)
    q[..., 1:] *= -1
    return q


def from_axis_angle(axis, angle) -> np.ndarray:
    """Rotation by ``angle`` about ``axis`` (need not be unit length)."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    half = 0.5 * np.asarray(angle, dtype=float)[..., None]
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)


def from_rotation_vector(rv: np.ndarray) -> np.ndarray:
    """``exp`` of a rotation vector (axis times angle), exact for any angle."""
    rv = np.asarray(rv, dtype=float)
    angle = np.linalg.norm(rv, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(|v|/2)/|v| -> 1/2 as |v| -> 0 (Taylor series below 1e-6 rad).
    small = angle < 1e-6
    safe = np.where(small, 1.0, angle)
    k = np.where(small, 0.5 - angle**2 / 48.0, np.sin(half) / safe)
    return np.concatenate([np.cos(half), k * rv], axis=-1)


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 4) quaternions -> (..., 3, 3) rotation matrices (normalised first)."""
    w, x, y, z = np.moveaxis(normalize(q), -1, 0)
    R = np.empty(np.shape(w) + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def from_rotation_matrix(R: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 4) unit quaternions with w >= 0.

    Shepperd's method: of ``4w², 4x², 4y², 4z²`` (the trace and the diagonal give
    them) the largest fixes one component accurately, and the off-diagonal sums and
    differences divided by it give the other three, so no component is found as a
    small difference of large ones. (A few microseconds for one matrix, where
    building a ``scipy.spatial.transform.Rotation`` costs about a hundred.)

    Examples
    --------
    >>> import numpy as np
    >>> q = from_axis_angle([1, 2, 3], 2.5)
    >>> bool(np.allclose(from_rotation_matrix(rotation_matrix(q)), q))
    True
    """
    R = np.asarray(R, dtype=float)
    if R.shape[-2:] != (3, 3):
        raise ValueError(f"R must have shape (..., 3, 3), got {R.shape}")
    m = R.reshape(-1, 3, 3)
    r00, r11, r22 = m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]
    four_sq = np.stack(
        [1 + r00 + r11 + r22, 1 + r00 - r11 - r22, 1 - r00 + r11 - r22, 1 - r00 - r11 + r22],
        axis=1,
    )  # 4w², 4x², 4y², 4z²
    k = np.argmax(four_sq, axis=1)
    big = 0.5 * np.sqrt(np.maximum(four_sq[np.arange(len(m)), k], 1e-300))  # 2|c| of the largest
    d21, d02, d10 = m[:, 2, 1] - m[:, 1, 2], m[:, 0, 2] - m[:, 2, 0], m[:, 1, 0] - m[:, 0, 1]
    s01, s02, s12 = m[:, 0, 1] + m[:, 1, 0], m[:, 0, 2] + m[:, 2, 0], m[:, 1, 2] + m[:, 2, 1]
    # Row c: 4·c·(w, x, y, z) for the largest component c (each row is one of Shepperd's cases).
    cases = np.stack(
        [
            np.stack([4 * big**2, d21, d02, d10], axis=1),
            np.stack([d21, 4 * big**2, s01, s02], axis=1),
            np.stack([d02, s01, 4 * big**2, s12], axis=1),
            np.stack([d10, s02, s12, 4 * big**2], axis=1),
        ],
        axis=1,
    )
    q = cases[np.arange(len(m)), k] / (4 * big)[:, None]
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[q[:, 0] < 0] *= -1
    return q.reshape(R.shape[:-2] + (4,))


def integrate_body_rate(q: np.ndarray, omega: np.ndarray, dt) -> np.ndarray:
    """Quaternion after turning at constant body-frame rate ``omega`` for ``dt``.

    ``q_k = q_{k-1} ⊗ exp(ω Δt / 2)``, which is the report's eq. (4.5),
    ``q_k = exp(-½ Ψ Δt) q_{k-1}`` with Ψ of eq. (4.6) (Van der Merwe, Wan &
    Julier 2004), written as a product: exact for constant ω.
    """
    dt = np.asarray(dt, dtype=float)
    return multiply(q, from_rotation_vector(np.asarray(omega) * dt[..., None]))


def euler_zyx(q: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (radians) of ``R = Rz(yaw) Ry(pitch) Rx(roll)``: (..., 3)."""
    R = rotation_matrix(q)
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    pitch = np.arcsin(np.clip(-R[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def euler_errors_deg(q_est: np.ndarray, q_true: np.ndarray) -> np.ndarray:
    """Absolute roll, pitch, yaw differences in degrees, wrapped to [0, 180]: (..., 3).

    This is how the report compares the head orientation with motion capture
    (both converted to Euler angles, Figs. 4.5-4.6 and Tables 4.1-4.6).
    """
    d = euler_zyx(q_est) - euler_zyx(q_true)
    d = (d + np.pi) % (2 * np.pi) - np.pi
    return np.degrees(np.abs(d))
