"""Where a meshcat page's camera is, and where a world point lands in its screenshot."""

from __future__ import annotations

import base64
import re

import numpy as np

MESHCAT_FOV_DEG = 75.0  # meshcat's default perspective camera (vertical field of view)


def commands(html: str) -> list[dict]:
    import umsgpack

    block = html[html.index("var commands = [") :]
    block = block[: block.index("];")]
    return [
        umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'"([A-Za-z0-9+/=]+)"', block)
    ]


def camera_of(html: str):
    """(position, target) in world coordinates, read back from the page's commands."""
    target = np.zeros(3)
    local = np.array([3.0, 1.0, 0.0])  # meshcat's default, in the camera's y-up frame
    for c in commands(html):
        if c["type"] == "set_transform" and c["path"] == "/meshcat":
            target = -np.array(c["matrix"]).reshape(4, 4).T[:3, 3]
        if c["type"] == "set_property" and c["path"].startswith("/Cameras/default/rotated"):
            if c["property"] == "position":
                local = np.array(c["value"], dtype=float)
    offset = np.array([local[0], -local[2], local[1]])  # the y-up frame back to z up
    return target + offset, target


def project(points, position, target, width: int, height: int) -> np.ndarray:
    """Pixel (column, row) of world points seen by a camera at ``position`` aiming at ``target``."""
    P = np.atleast_2d(np.asarray(points, dtype=float))
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rel = P - position
    depth = rel @ forward
    tan_v = np.tan(np.deg2rad(MESHCAT_FOV_DEG) / 2)
    x = (rel @ right) / (depth * tan_v * width / height)
    y = (rel @ up) / (depth * tan_v)
    return np.stack([(x + 1) / 2 * width, (1 - y) / 2 * height], axis=-1)


def robot_red(img: np.ndarray) -> np.ndarray:
    """Pixels of the housings' red (lit or shaded), not the floor's grey or the sky's blue."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r >= 80) & (r > 1.8 * g) & (r > 1.8 * b)


def floor_grey(img: np.ndarray) -> np.ndarray:
    r, g, b = (img[..., k].astype(int) for k in range(3))
    mean = (r + g + b) / 3
    return (abs(r - g) < 20) & (abs(g - b) < 25) & (mean > 110) & (mean < 245)


def near(mask: np.ndarray, pixels, radius: int = 3) -> np.ndarray:
    """For each pixel (column, row), whether ``mask`` holds within ``radius`` of it."""
    H, W = mask.shape
    hits = []
    for col, row in np.rint(pixels).astype(int):
        r0, r1 = max(row - radius, 0), min(row + radius + 1, H)
        c0, c1 = max(col - radius, 0), min(col + radius + 1, W)
        hits.append(r0 < r1 and c0 < c1 and bool(mask[r0:r1, c0:c1].any()))
    return np.array(hits)
