"""The snake drawn from module body frames alone (what a student's own FK produces).

Each module becomes one cylinder on its body frame's x axis, from its input face
(``input_to_joint`` ahead of the joint) to its output face (``joint_to_output``
behind), with the head in front of module 1. A sequence of frames becomes an
animation. Everything is recorded offline (:class:`OfflineViewer`): no server.

Examples
--------
>>> import numpy as np
>>> from seasnake_edu.description import snake
>>> from seasnake_edu.kinematics import SnakeKinematics
>>> frames = SnakeKinematics(snake(6)).body_frames(np.zeros(6))
>>> html = snake_html(frames)
>>> html.startswith("<!DOCTYPE html>")
True
"""

from __future__ import annotations

import numpy as np

from ..description.transforms import rot_z, trans
from ..specs import SEA_SNAKE_HEAD, SEA_SNAKE_MODULE
from .meshcat_html import OfflineViewer
from .triads import draw_triad

_COLOURS = (0xB22222, 0xE06030)


def _frames(frames) -> np.ndarray:
    F = np.asarray(frames, dtype=float)
    if F.ndim not in (3, 4) or F.shape[-2:] != (4, 4):
        raise ValueError(f"frames must have shape (N, 4, 4) or (T, N, 4, 4), got {F.shape}")
    if not np.all(np.isfinite(F)):
        raise ValueError("frames must be finite")
    return F[None] if F.ndim == 3 else F


def _module_pose(body_frame, module=SEA_SNAKE_MODULE):
    """Pose of a module's cylinder (meshcat cylinders run along y) from its body frame."""
    centre = (module.input_to_joint - module.joint_to_output) / 2
    return body_frame @ trans(centre) @ rot_z(np.pi / 2)


def _chassis(chassis, n_times):
    if chassis is None:
        return None
    C = np.asarray(chassis, dtype=float)
    C = C[None] if C.shape == (4, 4) else C
    if C.ndim != 3 or C.shape[1:] != (4, 4) or len(C) not in (1, n_times):
        raise ValueError(
            f"chassis must have shape (4, 4) or ({n_times}, 4, 4) to match frames, got {C.shape}"
        )
    if not np.all(np.isfinite(C)):
        raise ValueError("chassis must be finite")
    return np.broadcast_to(C, (n_times, 4, 4))


def _head_frames(F, head, module):
    """The head frame I_1 at each time: given, the identity, or in line with module 1."""
    if head is not None:
        Hd = np.asarray(head, dtype=float)
        Hd = Hd[None] if Hd.shape == (4, 4) else Hd
        if Hd.ndim != 3 or Hd.shape[1:] != (4, 4) or len(Hd) not in (1, len(F)):
            raise ValueError(f"head must have shape (4, 4) or ({len(F)}, 4, 4), got {Hd.shape}")
        if not np.all(np.isfinite(Hd)):
            raise ValueError("head must be finite")
        return np.broadcast_to(Hd, (len(F), 4, 4))
    joint_1 = np.array([-module.input_to_joint, 0.0, 0.0])
    if np.allclose(F[:, 0, :3, 3], joint_1, atol=1e-9) and np.allclose(
        F[:, 0, :3, 1], [0.0, 1.0, 0.0], atol=1e-9
    ):
        return np.broadcast_to(np.eye(4), (len(F), 4, 4))  # frames in the head frame
    return F[:, 0] @ trans(module.input_to_joint)  # I_1 ≈ B_1 · Trans(+0.0273): θ_1 unknown


def snake_viewer(
    frames,
    fps: float = 20.0,
    title: str = "SEA Snake",
    triads: bool = True,
    chassis=None,
    head=None,
) -> OfflineViewer:
    """An :class:`OfflineViewer` holding the modules at ``frames`` ((N,4,4) or (T,N,4,4)).

    Parameters
    ----------
    frames : (N, 4, 4) or (T, N, 4, 4) array
        Module body frames ``B_i`` (one pose, or one per animation frame).
    fps : float
        Frames per second of the animation.
    triads : bool
        Draw each body frame ``B_i`` as a triad (x red along the module, y green on the
        joint axis, z blue).
    chassis : (4, 4) or (T, 4, 4) array, optional
        A virtual chassis (or any body frame) in the same coordinates, drawn as a larger
        triad.
    head : (4, 4) or (T, 4, 4) array, optional
        The head frame ``I_1`` in the same coordinates. By default it is the identity when
        the frames are in the head frame (module 1's joint where the head puts it), and
        otherwise the head is drawn in line with module 1 (the frames do not hold joint
        1's angle).

    The camera is aimed at the snake and fitted to its whole motion, with a floor of
    0.1 m squares just under its lowest module.
    """
    import meshcat.animation
    import meshcat.geometry as g

    F = _frames(frames)
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be positive, got {fps}")
    C = _chassis(chassis, len(F))
    s, h = SEA_SNAKE_MODULE, SEA_SNAKE_HEAD
    H = _head_frames(F, head, s)
    head_pose = trans(h.length / 2) @ rot_z(np.pi / 2)  # the head's cylinder in its frame
    viewer = OfflineViewer(title=title)
    node = viewer["snake/head"]
    node.set_object(g.Cylinder(h.length, h.diameter / 2), g.MeshLambertMaterial(color=0x333333))
    node.set_transform(H[0] @ head_pose)
    names = [f"SA{i + 1:02d}" for i in range(F.shape[1])]
    for i, name in enumerate(names):
        node = viewer[f"snake/{name}"]
        material = g.MeshLambertMaterial(color=_COLOURS[i % 2])
        node.set_object(g.Cylinder(s.length, s.diameter / 2), material)
        node.set_transform(_module_pose(F[0, i]))
        if triads:
            draw_triad(viewer[f"frames/{name}"], scale=0.05)
            viewer[f"frames/{name}"].set_transform(F[0, i])
    if C is not None:
        draw_triad(viewer["frames/chassis"], scale=0.15)
        viewer["frames/chassis"].set_transform(C[0])
    if len(F) > 1:
        anim = meshcat.animation.Animation(default_framerate=fps)
        for t in range(len(F)):
            with anim.at_frame(viewer.visualizer, t) as frame:
                frame["snake/head"].set_transform(H[t] @ head_pose)
                for i, name in enumerate(names):
                    frame[f"snake/{name}"].set_transform(_module_pose(F[t, i]))
                    if triads:
                        frame[f"frames/{name}"].set_transform(F[t, i])
                if C is not None:
                    frame["frames/chassis"].set_transform(C[t])
        viewer.visualizer.set_animation(anim, play=True, repetitions=1000)
    # The outline to keep in view: every module's two faces, the head's two ends.
    faces = [s.input_to_joint, -s.joint_to_output]
    points = np.concatenate(
        [F[..., :3, 3] + F[..., :3, 0] * d for d in faces]
        + [H[:, None, :3, 3] + H[:, None, :3, 0] * d for d in (0.0, h.length)],
        axis=1,
    ).reshape(-1, 3)
    viewer.frame(points, ground=float(points[:, 2].min() - s.diameter / 2))
    return viewer


def snake_html(frames, fps: float = 20.0, triads: bool = True, chassis=None, head=None) -> str:
    """A self-contained HTML page of the snake at ``frames``, (N, 4, 4) or (T, N, 4, 4)."""
    return snake_viewer(frames, fps, triads=triads, chassis=chassis, head=head).html()


def show_snake(
    frames, fps: float = 20.0, height: int = 400, triads: bool = True, chassis=None, head=None
):
    """Display the snake in a notebook: an interactive 3-D view that works offline.

    ``frames`` are module body frames, (N, 4, 4) or (T, N, 4, 4); each is drawn as a
    triad unless ``triads`` is false; ``chassis`` adds a virtual chassis' triad
    (see :func:`snake_viewer`).
    """
    return snake_viewer(frames, fps, triads=triads, chassis=chassis, head=head).show(height=height)
