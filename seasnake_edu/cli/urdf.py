"""``seasnake-edu urdf``: write the URDF (or HRDF, MJCF) of a snake, an arm or a hexapod."""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub):
    p = sub.add_parser(
        "urdf",
        help="write a robot description (URDF, HRDF or MJCF)",
        description="Write the description of a snake, an arm or a hexapod of SEA modules.",
    )
    p.add_argument("--shape", choices=("snake", "arm", "suction-arm", "hexapod"), default="snake")
    p.add_argument(
        "--modules",
        type=int,
        default=None,
        help="number of modules (snake: 16, arm and suction-arm: 4; hexapod: per leg, 3)",
    )
    p.add_argument("--format", choices=("urdf", "hrdf", "mjcf"), default="urdf")
    p.add_argument("--tip", default=None, help="HRDF of a tree: the branch's tip (e.g. foot1)")
    p.add_argument(
        "-o", "--output", type=Path, default=None, help="file to write (default: stdout)"
    )
    p.add_argument(
        "--all",
        type=Path,
        default=None,
        metavar="DIR",
        help="write the standard descriptions (16-module snake, 4-module arms, hexapod) "
        "into DIR, as committed in the repository's urdf/ folder",
    )
    p.set_defaults(func=run)


def build(shape: str, modules: int | None):
    from .. import description

    if shape == "snake":
        return description.snake(16 if modules is None else modules)
    if shape == "arm":
        return description.arm(4 if modules is None else modules)
    if shape == "suction-arm":
        return description.suction_arm(4 if modules is None else modules)
    return description.hexapod(3 if modules is None else modules)


def run(args: argparse.Namespace) -> int:
    if args.all is not None:
        from ..description import standard_files

        args.all.mkdir(parents=True, exist_ok=True)
        for name, text in standard_files().items():
            (args.all / name).write_text(text)
            print(f"wrote {args.all / name}")
        return 0
    robot = build(args.shape, args.modules)
    if args.format == "urdf":
        text = robot.to_urdf()
    elif args.format == "hrdf":
        text = robot.to_hrdf(tip=args.tip)
    else:
        text = robot.to_mjcf()
    if args.output is None:
        print(text, end="")
    else:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(text)
        print(f"wrote {args.output} ({robot})")
    return 0
