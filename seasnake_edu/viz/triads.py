"""Coordinate frames drawn as triads: x red, y green, z blue.

meshcat's own ``triad`` is three one-pixel lines, easily lost against the housings on a
projector; these are solid rods, so a frame reads at a glance (the body frames ``B_i`` of
lecture 1, the virtual chassis of lecture 2).

Examples
--------
>>> from seasnake_edu.viz import OfflineViewer
>>> from seasnake_edu.viz.triads import draw_triad
>>> viewer = OfflineViewer()
>>> draw_triad(viewer["frames/B_1"], scale=0.06)
"""

from __future__ import annotations

import numpy as np

#: Colours of the x, y and z rods (red, green, blue, as in every robotics text).
AXIS_COLOURS = (0xE02020, 0x20A020, 0x2040E0)

# meshcat cylinders run along their own y axis; these turn y onto x, y and z.
_Y_ONTO = (
    np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1.0]]),  # Rz(−π/2): y → x
    np.eye(3),
    np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0.0]]),  # Rx(+π/2): y → z
)


def draw_triad(node, scale: float = 0.05, radius: float | None = None) -> None:
    """Draw a frame's axes at ``node`` (a meshcat path), each a rod ``scale`` metres long.

    Parameters
    ----------
    node : meshcat visualizer path (``viewer["some/path"]``)
        The frame to draw; move it with ``node.set_transform`` as usual.
    scale : float
        Length of each axis (m).
    radius : float, optional
        Radius of the rods (default ``scale / 20``).
    """
    import meshcat.geometry as g

    if not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale must be a positive length in metres, got {scale}")
    radius = scale / 20 if radius is None else float(radius)
    if not (np.isfinite(radius) and 0 < radius < scale):
        raise ValueError(f"radius must lie in (0, scale), got {radius}")
    for name, colour, R, axis in zip("xyz", AXIS_COLOURS, _Y_ONTO, np.eye(3), strict=True):
        pose = np.eye(4)
        pose[:3, :3] = R
        pose[:3, 3] = axis * scale / 2
        rod = node[name]
        rod.set_object(g.Cylinder(scale, radius), g.MeshLambertMaterial(color=colour))
        rod.set_transform(pose)
