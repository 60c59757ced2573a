"""``seasnake-edu shapes``: a gait's shapes seen from the head and from the virtual chassis.

Kinematics only (no physics): the snake is posed along the gait, as in Fig. 4.2 of the
report, and drawn twice, once held by its head and once held by its virtual chassis.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def register(sub):
    p = sub.add_parser(
        "shapes",
        help="a gait's shapes seen from the head and from the virtual chassis (no physics)",
        description=(
            "Pose the snake along a gait (kinematics only) and write a self-contained meshcat "
            "HTML animation (two copies: held by the head, held by the virtual chassis) and a "
            "figure of the joint angles and shapes."
        ),
    )
    p.add_argument("--gait", default="sidewinding", help="a gait of seasnake_edu.gaits.LIBRARY")
    p.add_argument(
        "--seconds", type=float, default=None, help="how long to animate (default: two gait cycles)"
    )
    p.add_argument("--modules", type=int, default=16, help="number of modules (default 16)")
    p.add_argument("--fps", type=float, default=30.0, help="animation frames per second")
    p.add_argument("--out", type=Path, default=Path("shapes_out"), help="output folder")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from .. import gaits
    from ..description import snake, trans
    from ..kinematics import SnakeKinematics, in_virtual_chassis, virtual_chassis_sequence
    from ..specs import SEA_SNAKE_MODULE
    from ..viz import OfflineViewer, RobotScene
    from ..viz.figures import shape_figure

    gait = gaits.get(args.gait)
    if args.fps <= 0:
        raise ValueError(f"--fps must be positive, got {args.fps}")
    seconds = 2 * min(gait.period, 5.0) if args.seconds is None else args.seconds
    if not np.isfinite(seconds) or seconds <= 0:
        raise ValueError(f"--seconds must be positive, got {args.seconds}")
    robot = snake(args.modules)
    kin = SnakeKinematics(robot)
    t = np.arange(0, seconds, 1 / args.fps)
    q = gait.angles(t, robot.n_joints)
    print(f"{robot}: {gait.name} for {seconds:.1f} s ({len(t)} frames)")

    link_frames = [kin.frames(qk) for qk in q]
    body = np.array([[f[n] for n in robot.module_names] for f in link_frames])
    chassis = virtual_chassis_sequence(body[:, :, :3, 3])
    in_vc = in_virtual_chassis(body, chassis)

    viewer = OfflineViewer(title=f"SEA Snake: {gait.name}")
    left = RobotScene(viewer, robot, prefix="from_head")
    right = RobotScene(viewer, robot, prefix="from_chassis")
    left.add_triad("virtual_chassis")
    right.add_triad("virtual_chassis")
    lift = trans(0, 0, 0.1)
    head_world = [trans(0.55, 0.35, 0) @ lift for _ in t]
    chassis_world = [trans(0, -0.35, 0) @ lift @ np.linalg.inv(C) for C in chassis]
    import meshcat.animation

    animation = meshcat.animation.Animation(default_framerate=args.fps)
    for scene, world in ((left, head_world), (right, chassis_world)):
        extra = {"virtual_chassis": chassis}
        scene.set_pose(link_frames[0], world[0], {"virtual_chassis": chassis[0]})
        scene.record(animation, link_frames, world=world, extra=extra)
    viewer.visualizer.set_animation(animation, play=True, repetitions=1000)
    # Frame both copies over the whole animation, with the floor just under the lower one.
    origins = np.array([[f[n][:3, 3] for n in robot.module_names] for f in link_frames])
    points = np.concatenate(
        [
            np.einsum("tij,tnj->tni", np.asarray(world)[:, :3, :3], origins)
            + np.asarray(world)[:, None, :3, 3]
            for world in (head_world, chassis_world)
        ]
    ).reshape(-1, 3)
    radius = SEA_SNAKE_MODULE.diameter / 2
    viewer.frame(points, ground=float(points[:, 2].min() - radius))
    html_path = viewer.save(args.out / f"snake_{gait.name}.html")

    fig = shape_figure(
        t,
        q,
        body[:, :, :3, 3],
        in_vc[:, :, :3, 3],
        title=f"{gait.name}: {robot.n_joints} modules",
        period=gait.period,
    )
    png_path = args.out / f"snake_{gait.name}.png"
    fig.savefig(png_path, dpi=110)
    print(
        f"wrote {html_path} (open it in a browser: left, seen from the head; "
        "right, from the virtual chassis)"
    )
    print(f"wrote {png_path}")
    return 0
