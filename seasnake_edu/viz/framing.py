"""Where the camera starts and what the robot stands on, in every meshcat view.

meshcat's own start (a camera 3 m away looking at the world origin, a 20 m grid of 0.5 m
squares) suits a robot the size of a person at the origin. A snake 1 m long, somewhere on
the floor, then shows small and off-centre. These functions aim the camera at the robot,
fit it in the view, and lay a floor of 0.1 m squares under it.

meshcat 0.3.2's orbit controls always turn about the world origin, so the camera's target
is made the origin: the user's scene (``/meshcat``) is shifted by ``−target``. The robot's
coordinates, as sent, stay what they are; only the picture moves.

Examples
--------
>>> import numpy as np
>>> from seasnake_edu.viz import OfflineViewer
>>> from seasnake_edu.viz.framing import frame_view
>>> viewer = OfflineViewer()
>>> points = np.array([[0.0, 0.0, 0.03], [-1.0, 0.2, 0.03]])  # a snake lying along x
>>> position, target = frame_view(viewer, points, ground=0.0)
>>> bool(np.allclose(target[:2], [-0.5, 0.1]))
True
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

#: meshcat's default camera: a perspective camera with a vertical field of view of 75°.
MESHCAT_FOV_DEG = 75.0
#: The width/height ratio a view is fitted for: a notebook cell (about 2.2) and a browser
#: window (1.6–2) are wider, a projector (1.33) narrower; 1.5 keeps the robot in view on all.
FIT_ASPECT = 1.5

_GROUND_PATH = "ground"


def _points(points) -> np.ndarray:
    P = np.asarray(points, dtype=float)
    if P.ndim < 2 or P.shape[-1] != 3 or P.size == 0:
        raise ValueError(f"points must have shape (..., 3) with at least one point, got {P.shape}")
    P = P.reshape(-1, 3)
    if not np.all(np.isfinite(P)):
        raise ValueError("points must be finite")
    return P


def camera_for(
    points,
    elevation_deg: float = 30.0,
    azimuth_deg: float = 25.0,
    aspect: float = FIT_ASPECT,
    fov_deg: float = MESHCAT_FOV_DEG,
    margin: float = 1.15,
    min_distance: float = 0.35,
):
    """A camera position and target that fit ``points`` in view.

    The camera looks at the centre of the points' bounding box, from the side of their
    longest horizontal spread (a snake is seen broadside), turned ``azimuth_deg`` off the
    perpendicular and raised ``elevation_deg`` above the horizontal, at the least distance
    at which every point lies inside the view (of width/height ``aspect``) with ``margin``.

    Parameters
    ----------
    points : (..., 3) array
        World points (z up) that must be seen, e.g. every link's origin in every frame.
    elevation_deg, azimuth_deg : float
        The camera's direction: height above the horizontal, and turn from broadside.
    aspect, fov_deg : float
        The view's width/height ratio and vertical field of view (meshcat's: 75°).
    margin : float
        The distance is multiplied by this (> 1 leaves room around the robot).
    min_distance : float
        The camera stays at least this far (m) from the target.

    Returns
    -------
    position, target : (3,) arrays

    Examples
    --------
    >>> import numpy as np
    >>> position, target = camera_for([[0, 0, 0], [1, 0, 0]], azimuth_deg=0)
    >>> bool(np.isclose(position[0], 0.5)), bool(position[1] < 0), bool(position[2] > 0)
    (True, True, True)
    """
    P = _points(points)
    if not 0 < elevation_deg < 90:
        raise ValueError(f"elevation_deg must lie in (0, 90), got {elevation_deg}")
    if not (aspect > 0 and 0 < fov_deg < 180 and margin >= 1 and min_distance > 0):
        raise ValueError("aspect, fov_deg, margin and min_distance must be positive (margin ≥ 1)")
    lo, hi = P.min(axis=0), P.max(axis=0)
    target = (lo + hi) / 2
    xy = P[:, :2] - target[:2]
    # The longest horizontal spread: the principal axis of the points seen from above.
    if np.ptp(xy, axis=0).max() > 1e-9:
        _, vecs = np.linalg.eigh(xy.T @ xy)
        long_axis = vecs[:, -1]
    else:
        long_axis = np.array([1.0, 0.0])
    side = np.array([long_axis[1], -long_axis[0]])  # broadside, to the right of the long axis
    if side[1] > 0:  # look from −y rather than +y, as meshcat and the figures do
        side = -side
    az, el = np.deg2rad(azimuth_deg), np.deg2rad(elevation_deg)
    c, s = np.cos(az), np.sin(az)
    horizontal = np.array([c * side[0] - s * side[1], s * side[0] + c * side[1]])
    back = np.array([*(np.cos(el) * horizontal), np.sin(el)])  # from the target to the camera
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    up = np.cross(back, right)
    rel = P - target
    x, y, z = rel @ right, rel @ up, rel @ back
    tan_v = np.tan(np.deg2rad(fov_deg) / 2)
    tan_h = aspect * tan_v
    distance = max(np.max(z + np.abs(x) / tan_h), np.max(z + np.abs(y) / tan_v))
    distance = max(margin * distance, min_distance)
    return target + distance * back, target


def set_camera(visualizer, position, target=(0.0, 0.0, 0.0)) -> None:
    """Start the camera at ``position`` looking at ``target`` (world x, y, z; z up).

    Works on a live ``meshcat.Visualizer`` and on an :class:`~seasnake_edu.viz.OfflineViewer`.
    The scene under ``/meshcat`` is shifted by ``−target`` so that meshcat's orbit controls,
    which turn about the origin, turn about the target.
    """
    position = np.asarray(position, dtype=float)
    target = np.asarray(target, dtype=float)
    if position.shape != (3,) or target.shape != (3,):
        raise ValueError("position and target must be 3-vectors")
    if not (np.all(np.isfinite(position)) and np.all(np.isfinite(target))):
        raise ValueError("position and target must be finite")
    if np.linalg.norm(position - target) < 1e-6:
        raise ValueError("the camera position must differ from its target")
    root = visualizer["/meshcat"]
    shift = np.eye(4)
    shift[:3, 3] = -target
    root.set_transform(shift)
    x, y, z = position - target
    # The camera sits under /Cameras/default/rotated, a y-up frame (x, z, −y of the world).
    visualizer["/Cameras/default"].set_transform(np.eye(4))
    visualizer["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])


def _checker_png(size: int = 64, light=(214, 214, 210), dark=(178, 180, 176)) -> bytes:
    """A PNG of 2 × 2 squares (``size`` pixels a side), written with zlib alone."""
    half = size // 2
    ij = np.indices((size, size)) // half
    mask = (ij[0] + ij[1]) % 2 == 0
    img = np.where(mask[..., None], np.array(light, np.uint8), np.array(dark, np.uint8))
    raw = b"".join(b"\x00" + img[r].tobytes() for r in range(size))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", size, size, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


def add_ground(visualizer, points, height: float = 0.0, square: float = 0.1, border: float = 0.3):
    """Lay a floor of ``square``-metre squares under ``points`` at z = ``height``.

    The floor covers the points' horizontal extent and ``border`` metres around it, in
    whole pairs of squares, so its pattern is anchored to the world (a robot that moves
    is seen to move over it). meshcat's own grid and axes are hidden: the grid is 20 m
    of 0.5 m squares about the origin, and a renderer without a GPU drops its lines that
    pass behind the camera, so it shows as a strip in the distance.

    Returns
    -------
    (x_min, x_max, y_min, y_max) of the floor, in metres.
    """
    import meshcat.geometry as g

    P = _points(points)
    if not (square > 0 and border >= 0 and np.isfinite(height)):
        raise ValueError("square must be positive, border non-negative and height finite")
    cell = 2 * square  # the texture holds 2 × 2 squares
    lo = np.floor((P[:, :2].min(axis=0) - border) / cell) * cell
    hi = np.ceil((P[:, :2].max(axis=0) + border) / cell) * cell
    size = hi - lo
    repeat = np.rint(size / cell).astype(int)
    texture = g.ImageTexture(
        image=g.PngImage(_checker_png()),
        wrap=[1000, 1000],  # three.js RepeatWrapping
        repeat=[int(repeat[0]), int(repeat[1])],
        magFilter=1003,  # NearestFilter: sharp edges between squares
    )
    thickness = 0.002
    floor = visualizer[f"/meshcat/{_GROUND_PATH}"]
    floor.set_object(
        g.Box([float(size[0]), float(size[1]), thickness]),
        g.MeshLambertMaterial(color=0xFFFFFF, map=texture),
    )
    pose = np.eye(4)
    pose[:3, 3] = [*((lo + hi) / 2), height - thickness / 2]
    floor.set_transform(pose)
    visualizer["/Grid"].set_property("visible", False)
    visualizer["/Axes"].set_property("visible", False)
    return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


def frame_view(visualizer, points, ground: float | None = 0.0, **camera):
    """Aim the camera at ``points`` (see :func:`camera_for`) and lay the floor under them.

    Parameters
    ----------
    visualizer : meshcat.Visualizer or OfflineViewer
    points : (..., 3) array
        World points that must be in view.
    ground : float or None
        Height of the floor (m); ``None`` for no floor. The camera's view then includes
        the floor's near edge below the points.
    **camera
        Passed to :func:`camera_for`.

    Returns
    -------
    position, target : (3,) arrays
    """
    P = _points(points)
    if ground is not None:
        add_ground(visualizer, P, height=ground)
        # keep a little floor in view below the robot
        P = np.vstack([P, np.c_[P[:, :2], np.full(len(P), ground)]])
    position, target = camera_for(P, **camera)
    set_camera(visualizer, position, target)
    return position, target
