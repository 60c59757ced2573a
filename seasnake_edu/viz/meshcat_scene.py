"""Self-contained HTML animations of a run (the live viewer is in :mod:`.live`)."""

from __future__ import annotations

import numpy as np

from .framing import add_ground, camera_for
from .meshcat_html import OfflineViewer
from .scene import RobotScene


def animation_html(
    assembly,
    frame_times,
    link_frames,
    link_names=None,
    title="seasnake_edu",
    extra=None,
    camera=None,
    ground: float | None = 0.0,
) -> str:
    """A self-contained HTML page animating ``assembly`` through ``link_frames``.

    Parameters
    ----------
    assembly : Assembly
    frame_times : (F,) array
        Seconds of each frame.
    link_frames : (F, L, 4, 4) array
        World pose of every link at each frame (``assembly.links`` order).
    link_names : list of str, optional
        Default: the assembly's link names.
    extra : dict of name -> (F, 4, 4), optional
        More frames to draw as triads and animate (e.g. ``{"virtual_chassis": ...}``).
    camera : (position, target), optional
        Where the camera starts (world coordinates, z up). By default it is aimed at the
        robot and fitted to the whole motion (:func:`~seasnake_edu.viz.framing.camera_for`).
    ground : float or None
        Height of the floor drawn under the robot (m; the simulator's floor is z = 0);
        ``None`` for none.

    Examples
    --------
    >>> import numpy as np
    >>> from seasnake_edu.description import snake
    >>> robot = snake(2)
    >>> frames = np.tile(np.eye(4), (3, len(robot.links), 1, 1))
    >>> html = animation_html(robot, [0.0, 0.1, 0.2], frames)
    >>> html.startswith("<!DOCTYPE html>")
    True
    """
    import meshcat.animation

    link_names = [link.name for link in assembly.links] if link_names is None else list(link_names)
    frame_times = np.asarray(frame_times, dtype=float)
    link_frames = np.asarray(link_frames, dtype=float)
    if link_frames.ndim != 4 or link_frames.shape[1:] != (len(link_names), 4, 4):
        raise ValueError(
            f"link_frames must have shape (F, {len(link_names)}, 4, 4), got {link_frames.shape}"
        )
    if len(frame_times) != len(link_frames):
        raise ValueError("frame_times and link_frames must have the same length")
    extra = {k: np.asarray(v, dtype=float) for k, v in (extra or {}).items()}
    for name, seq in extra.items():
        if seq.shape != (len(frame_times), 4, 4):
            raise ValueError(f"extra[{name!r}] must have shape ({len(frame_times)}, 4, 4)")
    viewer = OfflineViewer(title=title)
    scene = RobotScene(viewer, assembly)
    for name in extra:
        scene.add_triad(name)
    poses = [dict(zip(link_names, frames, strict=True)) for frames in link_frames]
    scene.set_pose(poses[0], extra={k: v[0] for k, v in extra.items()})
    if len(frame_times) > 1:
        span = max(frame_times[-1] - frame_times[0], 1e-9)
        fps = max(1, round((len(frame_times) - 1) / span))
        anim = meshcat.animation.Animation(default_framerate=fps)
        scene.record(anim, poses, extra=extra)
        viewer.visualizer.set_animation(anim, play=True, repetitions=1000)
    points = _outline(assembly, link_names, link_frames)
    if ground is not None:
        add_ground(viewer.visualizer, points, height=ground)
    if camera is None:
        if ground is not None:  # keep the floor under the robot in view
            points = np.vstack([points, np.c_[points[:, :2], np.full(len(points), ground)]])
        camera = camera_for(points)
    viewer.set_camera(*camera)
    return viewer.html()


def _outline(assembly, link_names, link_frames) -> np.ndarray:
    """World points that outline the robot over the run: each housing's two end faces."""
    by_name = {link.name: link for link in assembly.links}
    local = []  # (link index, point in the link's frame)
    for i, name in enumerate(link_names):
        link = by_name.get(name)
        local.append((i, np.zeros(3)))
        for geom in link.geoms if link is not None else ():
            half = geom.size[1] / 2 if geom.shape == "cylinder" else 0.0
            for end in (-half, half):  # a cylinder runs along its pose's z
                local.append((i, geom.pose[:3, :3] @ [0.0, 0.0, end] + geom.pose[:3, 3]))
    index = np.array([i for i, _ in local])
    P = np.array([p for _, p in local])
    frames = link_frames[:, index]
    R, t = frames[..., :3, :3], frames[..., :3, 3]
    return (np.einsum("fkij,kj->fki", R, P) + t).reshape(-1, 3)
