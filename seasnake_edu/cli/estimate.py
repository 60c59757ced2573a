"""``seasnake-edu estimate``: the report's orientation-error tables, from any trials."""

from __future__ import annotations

import argparse
import time

TRIAL_SETS = {
    # The report averages three motion-capture trials "driven in a wide variety of speeds
    # and directions": here, three seeds of the mixed trial (slither, sidewind both ways,
    # turn both ways) at two speeds.
    "synthetic": [("mixed", 0), ("mixed_fast", 1), ("mixed", 2)],
}


def register(sub):
    p = sub.add_parser(
        "estimate",
        help="run the state estimator's experiments (Tables 4.1-4.6)",
        description="Orientation errors of the head (roll, pitch, yaw, degrees) in the layout "
        "of the report's Tables 4.1-4.6 and Fig. 4.9.",
    )
    p.add_argument("what", choices=("tables",), help="what to compute")
    p.add_argument(
        "--tables",
        default="4.1,4.2,4.3,4.4,4.5,4.6,4.9",
        help="comma-separated table numbers (default: all)",
    )
    p.add_argument(
        "--source",
        choices=("synthetic", "simulator"),
        default="synthetic",
        help="synthetic trials from the kinematics, or motion-capture trials "
        "recorded from the simulator",
    )
    p.add_argument("--duration", type=float, default=60.0, help="trial length, s")
    p.add_argument("--trials", type=int, default=3, help="number of trials averaged")
    p.set_defaults(func=run)


def load_trials(source="synthetic", duration=60.0, n_trials=3):
    """The trials the tables are averaged over."""
    from ..datasets import synthetic_trial

    if n_trials < 1:
        raise ValueError(f"--trials must be >= 1, got {n_trials}")
    if source == "synthetic":
        base = TRIAL_SETS["synthetic"]
        specs = [(base[i % len(base)][0], i) for i in range(n_trials)]
        return [synthetic_trial(name, seed=seed, duration=duration) for name, seed in specs]
    from ..datasets import mocap_trial, mocap_trial_names

    names = [n for n in mocap_trial_names() if n.startswith("mixed")] or mocap_trial_names()
    return [mocap_trial(names[i % len(names)], seed=i) for i in range(n_trials)]


def print_tables(
    tables="4.1,4.2,4.3,4.4,4.5,4.6,4.9", source="synthetic", duration=60.0, n_trials=3, out=print
):
    from ..estimation.experiments import TABLES, dropped_joint_tracking, format_table

    wanted = [t.strip() for t in tables.split(",") if t.strip()]
    unknown = [t for t in wanted if t not in TABLES]
    if unknown:
        raise ValueError(f"unknown table(s) {unknown}; known: {', '.join(TABLES)}")
    trials = load_trials(source, duration, n_trials)
    out(
        f"{len(trials)} {source} trial(s) of {duration:g} s: "
        + ", ".join(f"{t.name} (seed {t.info.get('seed', '?')})" for t in trials)
    )
    for tid in wanted:
        title, fn = TABLES[tid]
        t0 = time.perf_counter()
        out("")
        out(format_table(f"Table {tid}: {title}", fn(trials)))
        if tid == "4.4":
            mae, within = dropped_joint_tracking(trials[0])
            out(
                f"Silent module 7 (Fig. 4.7-4.8): joint angle error {mae:.1f} deg, "
                f"{100 * within:.0f}% of steps within 3 sigma"
            )
        out(f"({time.perf_counter() - t0:.0f} s)")


def run(args: argparse.Namespace) -> int:
    print_tables(args.tables, args.source, args.duration, args.trials)
    return 0
