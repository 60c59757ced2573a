"""``seasnake-edu estimate``: the report's estimation tables (4.1-4.6, Fig. 4.9) and figures
(4.7, 4.9, the actuator's B.8-B.10), ours beside the report's, with their spread.

``tables`` prints every table on ``--seeds`` seeds of each trial kind: our mean ± standard
deviation over the trials, the report's numbers, and whether the row is in shape (the rule
of :data:`seasnake_edu.estimation.experiments.SHAPE_RULE`, printed under the tables).
``figures`` draws the figures as PNGs into ``--out`` with one Markdown page (``report.md``)
describing the report's figure beside ours; ``report`` does both in one run (the runs the
tables and figures share are computed once) and puts the tables on the page too.

Simulator trials are recorded once per seed and duration and cached on disk (see
:mod:`seasnake_edu.datasets.recording`).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

ALL_TABLES = "4.1,4.2,4.3,4.4,4.5,4.6,4.9"


def register(sub):
    p = sub.add_parser(
        "estimate",
        help="the state estimator's experiments (Tables 4.1-4.6, Figs. 4.7, 4.9, B.8-B.10)",
        description="Orientation errors of the head (roll, pitch, yaw, degrees) in the layout "
        "of the report's Tables 4.1-4.6 and Fig. 4.9, with their spread over seeds and "
        "whether each row is in shape with the report's; and the report's figures.",
    )
    p.add_argument("what", choices=("tables", "figures", "report"), help="what to make")
    p.add_argument("--tables", default=ALL_TABLES, help="comma-separated tables (default: all)")
    p.add_argument(
        "--source",
        choices=("synthetic", "simulator"),
        default="synthetic",
        help="synthetic trials from the kinematics, or motion-capture trials recorded from "
        "the simulator (cached on disk after the first recording)",
    )
    p.add_argument("--duration", type=float, default=30.0, help="trial length, s (default 30)")
    p.add_argument(
        "--seeds", "--trials", dest="seeds", type=int, default=5,
        help="seeds of each trial kind (default 5)",
    )  # fmt: skip
    p.add_argument(
        "--kinds", default="mixed",
        help="comma-separated trial kinds (default: mixed, every gait in turn as the report's "
        "trials; e.g. mixed,mixed_fast)",
    )  # fmt: skip
    p.add_argument(
        "--error-floor",
        choices=("auto", "none", "markers", "backlash", "both"),
        default="auto",
        help="motion-capture marker offset/jitter and encoder backlash "
        "(datasets.error_floor); auto: both for simulator trials, none for synthetic",
    )
    p.add_argument(
        "--synthetic",
        choices=("earlier", "moving"),
        default="earlier",
        help="synthetic trials: earlier (prescribed world motion, the default) or moving "
        "(world_motion='friction' and MOVING_NOISE: noise growing with each module's rate)",
    )
    p.add_argument(
        "--process-noise",
        default=None,
        help="the estimator's process-noise form (SnakeEstimator's process_noise), "
        "default: the estimator's own",
    )
    p.add_argument("--out", type=Path, default=Path("estimate_report"),
                   help="folder for figures and report.md (figures, report)")  # fmt: skip
    p.set_defaults(func=run)


def _header(trials, source, duration, floor, estimator_args):
    names = ", ".join(f"{t.name} seed {t.info.get('seed', '?')}" for t in trials)
    from ..estimation.report import error_floor_for

    f = error_floor_for(floor, source)
    floor_text = (
        "none (exact truth and readings)"
        if f.is_none
        else "marker offset {:.1f}°/axis, jitter {:.1f}°, encoder backlash {:.1f}°".format(
            *(57.29578 * v for v in (f.marker_offset_std, f.marker_jitter_std, f.encoder_backlash))
        )
    )
    est = ", ".join(f"{k}={v}" for k, v in estimator_args.items()) or "defaults"
    return [
        f"{len(trials)} {source} trial(s) of {duration:g} s: {names}.",
        f"Error floor: {floor_text}. Estimator: {est}.",
    ]


def _constant_noise_note(ex):
    """What the accelerometers take without the state-based adjustment (Table 4.2's rows)."""
    from ..estimation.snake_model import noise_for_source

    form = ex.estimator_args.get("process_noise", "all_states")
    n = noise_for_source(ex.trials[0].source, form)
    constant = (
        n.accelerometer_std
        if n.accelerometer_std_unadjusted is None
        else (n.accelerometer_std_unadjusted)
    )
    return (
        f"Without the adjustment the accelerometers take a constant {constant:.2f} m/s² "
        f"(with it: variance {n.accelerometer_std:.2f}² + {n.accelerometer_gyro_gain:g}·|gyro|)."
    )


def compute(what, tables=ALL_TABLES, source="synthetic", duration=30.0, seeds=5, kinds="mixed",
            error_floor="auto", process_noise=None, out=None, echo=print,
            synthetic="earlier"):  # fmt: skip
    """Run ``what`` (``"tables"``, ``"figures"`` or ``"report"``); returns ``(tables, figures,
    page)``: table number -> rows, the :class:`~seasnake_edu.estimation.report.Figure` list,
    and the Markdown page's path (None for ``"tables"``)."""
    from ..estimation import experiments as E
    from ..estimation import report as R

    if what not in ("tables", "figures", "report"):
        raise ValueError(f"what must be tables, figures or report, got {what!r}")
    wanted = [t.strip() for t in tables.split(",") if t.strip()]
    unknown = [t for t in wanted if t not in E.TABLES]
    if unknown:
        raise ValueError(f"unknown table(s) {unknown}; known: {', '.join(E.TABLES)}")
    kind_list = [k.strip() for k in kinds.split(",") if k.strip()]
    c0, w0 = R.cpu_clock()
    trials = R.load_trials(source, duration, seeds, kind_list, error_floor, synthetic)
    estimator_args = {} if process_noise is None else {"process_noise": process_noise}
    ex = E.Experiments(trials, **estimator_args)
    form = process_noise or "all_states"
    header = _header(trials, source, duration, error_floor, estimator_args)
    if source == "synthetic" and synthetic == "moving":
        header[0] += " World motion from friction, noise growing with the rate (MOVING_NOISE)."
    if "4.2" in wanted:
        header.append("Table 4.2: " + _constant_noise_note(ex))
    for line in header:
        echo(line)
    results = {}
    if what in ("tables", "report"):
        for tid in wanted:
            c, w = R.cpu_clock()
            rows = E.table_report(ex, tid)
            results[tid] = rows
            echo("")
            echo(R.format_text(tid, rows))
            off = [r.label for r in rows if r.in_shape is False]
            if off:
                echo(R.WHY_NOT)
            for names, cause in R.causes_not_in_shape(tid, off, source, form) if off else ():
                echo(f"  {', '.join(names)}: {cause}")
            if tid == "4.4":
                mae, within, _ = ex.silent_joint()
                echo(
                    f"Silent module 7 (Figs. 4.7-4.8): joint angle error {mae.mean():.1f} ± "
                    f"{R._sd(mae):.1f} deg, {100 * within.mean():.0f}% of steps within 3 sigma "
                    "(the report: 3 deg)"
                )
            c1, w1 = R.cpu_clock()
            echo(f"({c1 - c:.0f} s CPU, {w1 - w:.0f} s wall)")
        echo("")
        echo(E.SHAPE_RULE)
    figures = []
    page = None
    if what in ("figures", "report"):
        out = Path(out if out is not None else "estimate_report")
        out.mkdir(parents=True, exist_ok=True)
        figures.append(R.figure_silent_joint(ex, out))
        imus = {"": E.table_report(ex, "4.9")}
        if not R.error_floor_for(error_floor, source).is_none:
            exact = E.Experiments(
                R.load_trials(source, duration, seeds, kind_list, "none", synthetic),
                **estimator_args,
            )
            imus = {"with the error floor": imus[""], "exact truth": E.table_report(exact, "4.9")}
        else:
            imus = {source: imus[""]}
        figures.append(R.figure_imus(imus, out))
        figures += [R.figure_b8(out), R.figure_b9(out), R.figure_b10(out)]
        for f in figures:
            echo(f"Fig. {f.number}: {f.path}  in shape: {f.why}")
        c1, w1 = R.cpu_clock()
        load = os.getloadavg()
        header = header + [
            f"Computed in {c1 - c0:.0f} s of CPU ({w1 - w0:.0f} s wall; load average "
            f"{load[0]:.1f} at the end) by `seasnake-edu estimate {what} --source {source} "
            f"--duration {duration:g} --seeds {seeds} --kinds {kinds}"
            + (f" --synthetic {synthetic}" if source == "synthetic" else "")
            + (f" --process-noise {process_noise}" if process_noise else "")
            + "`."
        ]
        page = R.write_page(out, header, results, figures, source, form)
        echo(f"wrote {page}")
    c1, w1 = R.cpu_clock()
    echo(f"total: {c1 - c0:.0f} s CPU, {w1 - w0:.0f} s wall")
    return results, figures, page


def print_tables(tables=ALL_TABLES, source="synthetic", duration=30.0, n_trials=5, out=print,
                 **kw):  # fmt: skip
    """Print the tables (``seasnake-edu estimate tables``); returns table number -> rows."""
    return compute("tables", tables, source, duration, n_trials, echo=out, **kw)[0]


def run(args: argparse.Namespace) -> int:
    compute(args.what, args.tables, args.source, args.duration, args.seeds, args.kinds,
            args.error_floor, args.process_noise, args.out, synthetic=args.synthetic)  # fmt: skip
    return 0
