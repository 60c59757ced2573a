"""Shapes that do not define every axis of the virtual chassis: the reference frame does."""

import numpy as np

from seasnake_edu.kinematics import virtual_chassis


def _random_rotation(rng):
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q * np.sign(np.linalg.det(Q))


def test_first_frame_of_a_straight_line_does_not_depend_on_rounding(rng):
    line = np.c_[-0.0639 * np.arange(12), np.zeros(12), np.zeros(12)]
    np.testing.assert_allclose(virtual_chassis(line)[:3, :3], np.eye(3), atol=1e-12)
    for _ in range(20):
        Q = _random_rotation(rng)
        P = line @ Q.T + rng.normal(size=3)
        T = virtual_chassis(P)
        for _ in range(5):  # noise far below any spread must not turn or flip the frame
            noisy = virtual_chassis(P + rng.normal(scale=1e-15, size=P.shape))
            np.testing.assert_allclose(noisy, T, atol=1e-9)
        R = T[:3, :3]
        np.testing.assert_allclose(R[:, 0], Q[:, 0], atol=1e-12)  # along the line, to the head
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) > 0


def test_first_frame_of_a_circle_takes_its_plane_axes_from_the_head_frame(rng):
    a = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    circle = np.c_[np.cos(a), np.sin(a), np.zeros_like(a)] * 0.2
    np.testing.assert_allclose(virtual_chassis(circle)[:3, :3], np.eye(3), atol=1e-9)
    Q = _random_rotation(rng)
    R = virtual_chassis(circle @ Q.T)[:3, :3]
    np.testing.assert_allclose(abs(R[:, 2] @ Q[:, 2]), 1.0, atol=1e-9)  # z normal to the plane
    for shift in (1, 5):  # whichever module is at the head, the frame is the same
        rolled = virtual_chassis(np.roll(circle, shift, axis=0) @ Q.T)
        np.testing.assert_allclose(rolled[:3, :3], R, atol=1e-9)
        noisy = virtual_chassis(np.roll(circle, shift, axis=0) @ Q.T + 1e-15 * rng.normal())
        np.testing.assert_allclose(noisy[:3, :3], R, atol=1e-9)
