"""A robot (any Assembly) drawn in meshcat, posed or animated from its link frames."""

from __future__ import annotations

import numpy as np

from .triads import draw_triad

_COLORS = {"module": 0xB01818, "head": 0x303030, "tail": 0x303030, "end_effector": 0x2060C0}
_Y_TO_Z = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1.0]])  # Rx(+π/2)


class RobotScene:
    """Draws an assembly's housings in a meshcat viewer and moves them.

    Parameters
    ----------
    viewer : meshcat.Visualizer or OfflineViewer
        Where to draw (a live ``meshcat.Visualizer()`` or an :class:`OfflineViewer`).
    assembly : Assembly
        The robot; every link's geoms become meshcat shapes under ``robot/<link>``.
    frames : bool
        Also draw a triad (x red, y green, z blue) at every jointed link's frame: a
        module's body frame ``B_i``.

    Examples
    --------
    >>> import numpy as np
    >>> from seasnake_edu.description import snake
    >>> from seasnake_edu.kinematics import SnakeKinematics
    >>> from seasnake_edu.viz import OfflineViewer, RobotScene
    >>> robot = snake(4)
    >>> kin = SnakeKinematics(robot)
    >>> scene = RobotScene(OfflineViewer(), robot)
    >>> scene.set_pose(kin.frames(np.zeros(4)))
    """

    def __init__(self, viewer, assembly, frames: bool = True, prefix: str = "robot"):
        import meshcat.geometry as g

        self.viewer = viewer
        self.assembly = assembly
        self.prefix = prefix
        for link in assembly.links:
            node = viewer[f"{prefix}/{link.name}"]
            kind = link.part.kind
            for k, geom in enumerate(link.geoms):
                color = _COLORS["module"] if "side" in geom.label else _COLORS.get(kind, 0x808080)
                material = g.MeshLambertMaterial(color=color)
                if geom.shape == "cylinder":
                    shape, pose = g.Cylinder(geom.size[1], geom.size[0]), geom.pose @ _Y_TO_Z
                elif geom.shape == "box":
                    shape, pose = g.Box(list(geom.size)), geom.pose
                else:
                    shape, pose = g.Sphere(geom.size[0]), geom.pose
                node[f"geom{k}"].set_object(shape, material)
                node[f"geom{k}"].set_transform(pose)
            if frames and link.joint is not None:
                draw_triad(node["frame"], scale=0.05)

    def add_triad(self, name: str, scale: float = 0.15):
        """A larger triad (e.g. the virtual chassis) at ``<prefix>_<name>``."""
        draw_triad(self.viewer[f"{self.prefix}_{name}"], scale=scale)

    def set_pose(
        self, link_frames: dict, world: np.ndarray | None = None, extra: dict | None = None
    ):
        """Place every link at its frame (a dict name -> 4x4, e.g. ``SnakeKinematics.frames``)."""
        W = np.eye(4) if world is None else np.asarray(world, float)
        for name, T in link_frames.items():
            self.viewer[f"{self.prefix}/{name}"].set_transform(W @ T)
        for name, T in (extra or {}).items():
            self.viewer[f"{self.prefix}_{name}"].set_transform(W @ T)

    def _target(self):
        return self.viewer.visualizer if hasattr(self.viewer, "visualizer") else self.viewer

    def record(self, animation, frames_over_time, world=None, extra=None):
        """Add this robot's motion to a ``meshcat.animation.Animation`` (one frame per item).

        A viewer plays one animation at a time, so several robots (or copies)
        moving together are recorded into one animation, then played with
        ``viewer.set_animation(animation)``.
        """
        for i, link_frames in enumerate(frames_over_time):
            W = np.eye(4) if world is None else np.asarray(world[i], float)
            with animation.at_frame(self._target(), i) as frame:
                for name, T in link_frames.items():
                    frame[f"{self.prefix}/{name}"].set_transform(W @ T)
                for name, seq in (extra or {}).items():
                    frame[f"{self.prefix}_{name}"].set_transform(W @ seq[i])
        return animation
