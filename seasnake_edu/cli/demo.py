"""``seasnake-edu demo [VARIANT]``: the instructor demos from a terminal.

``snake`` (the default): the simulated 16-module SEA Snake running a gait, in 3-D and in
plots; ``gaits``: a gait's distance against its lateral amplitude; ``estimator``: the SSUKF
with a module unplugged mid-run; ``bench``: one module on the bench, position steps with
three gain sets and repeated stalls. The notebooks in ``course/demos/`` show the same, live.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path


def register(sub):
    p = sub.add_parser(
        "demo",
        help="run a gait on the simulated snake; write a 3-D animation and plots",
        description=(
            "Start the simulated SEA Snake, run a gait through the hebi-py API, print the "
            "distance travelled, and write a self-contained meshcat HTML animation and a "
            "figure of joint angles, torques and winding temperatures. Other variants: "
            "'gaits' (distance against a gait's lateral amplitude), 'estimator' (the SSUKF "
            "with a module unplugged mid-run), 'bench' (one module: steps with three gain "
            "sets, repeated stalls with derating). The notebooks in course/demos/ show the "
            "same live."
        ),
    )
    p.add_argument(
        "variant",
        nargs="?",
        choices=VARIANTS,
        default="snake",
        help="which demo (default: snake)",
    )
    p.add_argument(
        "--gait",
        default="sidewinding",
        help="gait of the library (add _reversed to run it backwards); default sidewinding",
    )
    p.add_argument(
        "--seconds", type=float, default=None, help="simulated seconds (default 10; bench: 1)"
    )
    p.add_argument("--modules", type=int, default=16, help="number of modules (default 16)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--live",
        action="store_true",
        help="also show the run in a live meshcat viewer (paced to the wall clock)",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=Path("demo_out"),
        help="folder for what the demo writes (default ./demo_out)",
    )
    p.set_defaults(func=run)


VARIANTS = ("snake", "gaits", "estimator", "bench")


def _say(text):
    print(text, flush=True)


def run(args: argparse.Namespace) -> int:
    variant = getattr(args, "variant", "snake")
    if variant != "snake":
        return {"gaits": _gaits, "estimator": _estimator, "bench": _bench}[variant](args)
    if args.seconds is None:
        args.seconds = 10.0
    return _snake(args)


def _snake(args: argparse.Namespace) -> int:
    import numpy as np

    from .. import gaits, sim, viz
    from ..viz.framing import frame_view

    gait = gaits.get(args.gait)  # ValueError names the known gaits
    if not (args.seconds > 0 and args.seconds <= 600):
        raise ValueError(f"--seconds must lie in (0, 600], got {args.seconds}")
    if not 2 <= args.modules <= 64:
        raise ValueError(f"--modules must lie in 2..64, got {args.modules}")
    wall = time.perf_counter()
    robot = sim.start(n_modules=args.modules, seed=args.seed, realtime=args.live)
    live = None
    try:
        group = sim.Lookup().get_group_from_family("SEA-Snake")
        _say(f"started {robot}; running {gait.name} for {args.seconds:g} s")
        if args.live:  # the server listens on this machine only and stops when the demo ends
            viewer = viz.live_viewer()
            live = viz.RobotScene(viewer, robot.assembly)
            start = sim.gait_runner.link_world_frames(robot)[:, :3, 3]
            # aimed at the snake's start, with room for it to travel about a body length
            frame_view(viewer, start, ground=0.0, margin=1.8)

        def progress(t, displacement):
            d = 0.0 if displacement is None else float(np.hypot(displacement[0], displacement[1]))
            _say(f"  t = {t:5.1f} s   centre of mass moved {d:.3f} m")

        names = [k.name for k in robot.assembly.links]
        frame_due = [0.0]

        def draw(t, fbk):  # the live view at about 30 frames per second
            if t >= frame_due[0]:
                frames = sim.gait_runner.link_world_frames(robot)
                live.set_pose(dict(zip(names, frames, strict=True)))
                frame_due[0] = t + 1 / 30

        result = sim.gait_runner.run_gait(
            group, gait, args.seconds, robot=robot, progress=progress,
            on_feedback=draw if live is not None else None,
        )  # fmt: skip
    finally:
        robot.close()
        if live is not None:
            live.viewer.server.close()
    disp = result.displacement
    length = sum(
        p.spec.length for p in robot.assembly.parts if p.kind in ("module", "head", "tail")
    )
    _say(
        f"distance travelled: {result.distance:.3f} m in {result.time[-1]:.1f} s "
        f"({result.distance / length:.1f} body lengths; "
        f"dx = {disp[0]:+.3f} m, dy = {disp[1]:+.3f} m)"
    )
    args.out.mkdir(parents=True, exist_ok=True)
    html_path = args.out / "demo.html"
    html_path.write_text(
        viz.animation_html(
            robot.assembly,
            result.frame_times,
            result.link_frames,
            result.link_names,
            title=f"SEA Snake: {gait.name}",
            extra={"virtual_chassis": result.chassis_frames},
        )  # the camera is fitted to the whole run, the floor laid under it
    )
    png_path = args.out / "demo.png"
    viz.plot_run(result, png_path)
    _say(
        f"wrote the 3-D animation to {html_path} (module body frames and the virtual chassis "
        "as triads; open it in a browser, it works offline)"
    )
    _say(f"wrote joint angles, torques and winding temperatures to {png_path}")
    _say(f"done in {time.perf_counter() - wall:.1f} s of wall time")
    return 0


def _seconds(args, default, high=120.0):
    seconds = default if args.seconds is None else args.seconds
    if not 0 < seconds <= high:
        raise ValueError(f"--seconds must lie in (0, {high:g}], got {seconds}")
    return seconds


def _gaits(args: argparse.Namespace) -> int:
    """A gait's distance against its lateral amplitude, printed and drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import gaits
    from ..viz import demos

    base = gaits.get(args.gait)
    seconds = _seconds(args, 4.0)
    amplitudes = [0.5 * base.lateral.amplitude, base.lateral.amplitude,
                  1.5 * base.lateral.amplitude]  # fmt: skip
    _say(f"{base.name}: {args.modules} modules, {seconds:g} s per run")
    distances = []
    for a in amplitudes:
        gait = demos.explorer_gait(base.name, lateral_amplitude=min(a, 1.5))
        fig, distance = demos.gait_explorer_run(gait, seconds, args.modules, args.seed)
        plt.close(fig)
        distances.append(distance)
        _say(f"  lateral amplitude {a:.2f} rad: {distance:.3f} m ({distance / seconds:.3f} m/s)")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(amplitudes, distances, "o-")
    ax.set(xlabel="lateral amplitude (rad)", ylabel=f"distance in {seconds:g} s (m)",
           title=f"{base.name}: distance against the lateral wave's amplitude")  # fmt: skip
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = args.out / "gaits.png"
    args.out.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    _say(f"wrote {path} (course/demos/gait_explorer.ipynb has the same on sliders)")
    return 0


def _estimator(args: argparse.Namespace) -> int:
    """The SSUKF on the simulated snake with a module unplugged mid-run."""
    import numpy as np

    from ..viz import demos

    seconds = _seconds(args, 10.0)
    module = max(1, min(7, args.modules // 2))
    unplug_at, unplug_for = 0.3 * seconds, 0.4 * seconds
    path = args.out / "estimator.png"
    _say(f"SSUKF on {args.modules} modules for {seconds:g} s; module {module} unplugged "
         f"from {unplug_at:.1f} s to {unplug_at + unplug_for:.1f} s")  # fmt: skip
    r = demos.estimator_demo(seconds, args.modules, module, unplug_at, unplug_for,
                             seed=args.seed, path=path)  # fmt: skip
    silent = r["silent"]
    error = np.abs(r["estimate"] - r["true_angle"])
    inside = float(np.mean(error[silent] <= 2 * r["std"][silent]))
    _say(f"while silent: mean error of its joint {np.degrees(error[silent]).mean():.1f} deg, "
         f"within 2 sigma {inside:.0%} of the time")  # fmt: skip
    _say(f"head tilt error: median {np.median(r['tilt_error_deg']):.1f} deg")
    _say(f"wrote {path}")
    return 0


def _bench(args: argparse.Namespace) -> int:
    """Position steps with three gain sets, and repeated stalls, on one module."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..viz import demos

    seconds = _seconds(args, 1.0, high=30.0)
    args.out.mkdir(parents=True, exist_ok=True)
    gain_sets = ({"kp": 4.0}, {"kp": 12.0}, {"kp": 12.0, "kd": 60.0})
    steps = [demos.bench_step(seconds=seconds, **g) for g in gain_sets]
    for g, r in zip(gain_sets, steps, strict=True):
        overshoot = max(float(r["position"].max()) - r["target"], 0.0) / r["target"]
        _say(f"  step with {g}: overshoot {overshoot:.0%}, final {r['position'][-1]:.3f} rad")
    fig = demos.step_figure(steps)
    step_path = args.out / "bench_step.png"
    fig.savefig(step_path, dpi=110)
    plt.close(fig)
    cycles = 6 if args.seconds is None else max(1, int(round(seconds)))
    fig, stalls = demos.bench_stalls(cycles)
    stall_path = args.out / "bench_stalls.png"
    fig.savefig(stall_path, dpi=110)
    plt.close(fig)
    _say(f"{cycles} stalls: hottest winding {stalls['winding_true'].max():.0f} °C")
    _say(f"wrote {step_path} and {stall_path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from . import main

    sys.exit(main(["demo", *sys.argv[1:]]))
