"""The report's estimation tables and figures beside ours: text, Markdown and PNGs.

:func:`load_trials` makes the trial set (seeds of one or more trial kinds, synthetic or
recorded from the simulator, with or without the motion-capture error floor of
:mod:`seasnake_edu.datasets.error_floor`); :func:`format_text` and :func:`format_markdown`
lay out a table of :func:`~seasnake_edu.estimation.experiments.table_report` rows (our
mean ± sample standard deviation over the trials and min-max, the report's numbers, the
in-shape verdict of :data:`~seasnake_edu.estimation.experiments.SHAPE_RULE`); the
``figure_*`` functions draw the report's Figs. 4.7 and 4.9 and the actuator's Figs.
B.8-B.10 and say, measured, whether each is in shape; :func:`write_page` writes it all as
one Markdown page. ``seasnake-edu estimate`` runs them.

Examples
--------
>>> trials = load_trials("synthetic", duration=0.5, seeds=2)
>>> [t.info["seed"] for t in trials]
[0, 1]
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import experiments as E

ERROR_FLOORS = ("auto", "none", "markers", "backlash", "both")
"""``--error-floor`` choices: ``auto`` is ``both`` for simulator trials and ``none`` for
synthetic ones (these test the mathematics; their truth is exact by design)."""


def error_floor_for(name, source):
    """The :class:`~seasnake_edu.datasets.error_floor.ErrorFloor` of an ``--error-floor``
    choice."""
    from ..datasets.error_floor import ErrorFloor

    if name not in ERROR_FLOORS:
        raise ValueError(f"error floor must be one of {ERROR_FLOORS}, got {name!r}")
    if name == "auto":
        name = "both" if source == "simulator" else "none"
    full = ErrorFloor()
    return {
        "none": ErrorFloor.none(),
        "markers": ErrorFloor(full.marker_offset_std, full.marker_jitter_std, 0.0),
        "backlash": ErrorFloor(0.0, 0.0, full.encoder_backlash),
        "both": full,
    }[name]


SYNTHETIC_MODES = ("earlier", "moving")
"""Synthetic trials for :func:`load_trials`: ``"earlier"``, :func:`synthetic_trial`'s defaults
(prescribed world motion, motion-independent noise); ``"moving"``, ``world_motion="friction"``
with :data:`~seasnake_edu.datasets.MOVING_NOISE` (noise growing with each module's rate)."""


def load_trials(source="synthetic", duration=30.0, seeds=5, kinds=("mixed",), error_floor="auto",
                synthetic="earlier"):  # fmt: skip
    """``seeds`` seeds (0, 1, ...) of each trial kind, from the kinematics or the simulator.

    Simulator trials are recorded once and cached on disk
    (:func:`~seasnake_edu.datasets.mocap_trial`); the error floor is applied after, with
    the trial's seed, so the cache serves every floor. Seeds 10-12 of the simulator's
    mixed trials tuned its estimator noise; seeds 0-9 are held out. ``synthetic`` picks the
    synthetic trials' world motion and sensor noise (:data:`SYNTHETIC_MODES`).
    """
    from ..datasets import synthetic_trial
    from ..datasets.error_floor import with_error_floor

    if source not in ("synthetic", "simulator"):
        raise ValueError(f"source must be 'synthetic' or 'simulator', got {source!r}")
    if not (isinstance(seeds, int) and seeds >= 1):
        raise ValueError(f"seeds must be an integer >= 1, got {seeds!r}")
    if not duration > 0:
        raise ValueError(f"duration must be > 0 s, got {duration!r}")
    kinds = [kinds] if isinstance(kinds, str) else list(kinds)
    if not kinds:
        raise ValueError("give at least one trial kind")
    if synthetic not in SYNTHETIC_MODES:
        raise ValueError(f"synthetic must be one of {SYNTHETIC_MODES}, got {synthetic!r}")
    synthetic_args = {}
    if synthetic == "moving":
        from ..datasets import MOVING_NOISE

        synthetic_args = {"world_motion": "friction", "noise": MOVING_NOISE}
    floor = error_floor_for(error_floor, source)
    trials = []
    for kind in kinds:
        for seed in range(seeds):
            if source == "synthetic":
                t = with_error_floor(
                    synthetic_trial(kind, seed=seed, duration=duration, **synthetic_args),
                    floor,
                    seed,
                )
            else:
                from ..datasets import mocap_trial

                t = mocap_trial(kind, seed=seed, duration=duration, error_floor=floor)
            trials.append(t)
    return trials


CAUSES_MEASURED_ON = ("simulator", "all_states")
"""The trials' source and the process-noise form on which :data:`NOT_IN_SHAPE_CAUSES` were
measured (the page of ``seasnake-edu estimate report --source simulator``)."""

WHY_NOT = "Why not (as measured on five 20 s simulator trials, benchmarks/RESULTS.md):"
"""The heading of the causes: they were measured on those trials, and a shorter or smaller
run's rows may miss the report's shape for other reasons."""

NOT_IN_SHAPE_CAUSES = {
    ("4.2", "*"): (
        "yaw is not worse without the state-based adjustment, paired trial by trial. Here the "
        "adjustment changes the accelerometers' weight and the process gains on ω̇ and θ̈ only "
        "(the gyros' deviation is the same in both rows), while the report credits it with "
        "trusting the gyros more in fast motions. Roll and pitch are alike, as the report's."
    ),
    ("4.3", "50% Missing"): (
        "roll is 1.27 times the baseline's, just under the rule's 1.3 (the report's 1.75), and "
        "yaw 1.7 times but within the spread between trials (the paired 95 % interval of the "
        "difference includes 0)."
    ),
    ("4.4", "Missing 4 Modules"): (
        "pitch is worse: the silent joints' shape error seen through the virtual chassis, "
        "which is computed from the joint angles; in the head frame the same runs cost "
        "nothing (3.1 / 2.6 / 7.7° silent against 2.7 / 2.6 / 7.3° clean). Yaw is "
        "alike: the report lost its yaw (59°), ours drifts on some trials only. The silent "
        "joints' band is over-confident (Fig. 4.7)."
    ),
    ("4.5", "Outlier Detection OFF"): (
        "pitch is 1.8 times the clean one's; the report's 1.24 times is just under the rule's "
        "1.3, so the report's is 'alike'. Yaw is alike because one trial of five loses it "
        "(87°) and the spread is as large as the mean."
    ),
    ("4.6", "*"): (
        "the head-fixed frames are better in roll than the virtual chassis, not worse. It is "
        "not the error floor (without it: 2.6 against 4.3°) nor the frame's arithmetic: on "
        "synthetic trials with perfect sensors the chassis is far better (roll 0.9 against "
        "9.0° in the head frame), as in the report. What costs the chassis its roll is in "
        "the simulated trials (their motion or their IMUs). Yaw is alike: the SSUKF's yaw in "
        "the chassis varies between trials by as much as its mean."
    ),
    ("4.9", "1 IMUs"): (
        "with the head's IMU alone the estimator loses roll in some gaits even when the "
        "accelerometers read gravity only (11.6°), which no sensor error explains; the "
        "report's roll and pitch stay flat."
    ),
    ("4.9", "2 IMUs"): "as with 1 IMU: roll is lost in some gaits, with no sensor error.",
    ("4.9", "4 IMUs"): "yaw is alike because one trial of five loses it (94°).",
    ("Fig. 4.9", "*"): (
        "the rows of Table 4.9: with the head's IMU alone, or two, the estimator loses roll in "
        "some gaits even when the accelerometers read gravity only, and with four one trial "
        "of five loses its yaw."
    ),
    ("Fig. 4.7", "*"): (
        "the band is over-confident because of a slow, gait-shaped error of the estimate "
        "that no white noise describes, not the sensors' noise: with the simulator's true IMU "
        "readings the band still covers 74–81 %, and no sigma-point scaling, accelerometer "
        "floor or process noise on the joints' angle, rate or acceleration brings the "
        "SSUKF's above 84 % (the UKF's 94 %, with a band 18° wide). On synthetic trials the "
        "EKF covers 98.6 % with the silent joints' process noise. Reading the silent joints' "
        "commanded angles (SIMULATOR_NOISE_DRIVEN_SILENT) covers 95 % with a 2.4° error, "
        "but misleads the "
        "filter when modules reboot and go limp, so it is not the default."
    ),
}
"""Why rows and figures are not in shape, as measured on :data:`CAUSES_MEASURED_ON` (the
measurements are in the repository's ``benchmarks/RESULTS.md``, section Estimation). Keyed by
(table or figure, row label, or ``"*"`` for every row)."""


def causes_not_in_shape(table, labels, source, process_noise="all_states") -> list[tuple]:
    """The causes measured for the rows (or the figure) not in shape: ``(names, cause)`` pairs,
    rows of one cause together.

    ``labels`` are the labels of the rows not in shape (for a figure, ``["*"]``, named by
    ``table``). For trials and settings other than :data:`CAUSES_MEASURED_ON`, or rows without
    a measured cause, the cause says so rather than guess.

    Examples
    --------
    >>> causes_not_in_shape("4.9", ["4 IMUs"], "simulator")[0][0]
    ['4 IMUs']
    >>> [names for names, _ in causes_not_in_shape("4.2", ["EKF", "UKF"], "simulator")]
    [['EKF', 'UKF']]
    >>> causes_not_in_shape("4.9", ["4 IMUs"], "synthetic")[0][1][:33]
    'not measured for synthetic trials'
    """
    if (source, process_noise) != CAUSES_MEASURED_ON:
        unmeasured = (
            f"not measured for {source} trials with process noise {process_noise} (causes "
            f"are measured for {CAUSES_MEASURED_ON[0]} trials with {CAUSES_MEASURED_ON[1]})."
        )
        causes = dict.fromkeys(labels, unmeasured)
    else:
        causes = {
            label: NOT_IN_SHAPE_CAUSES.get(
                (table, label), NOT_IN_SHAPE_CAUSES.get((table, "*"), "no cause measured yet.")
            )
            for label in labels
        }
    by_cause = {}
    for label, cause in causes.items():
        by_cause.setdefault(cause, []).append(table if label == "*" else label)
    return [(names, cause) for cause, names in by_cause.items()]


def _cause_bullets(causes) -> list[str]:
    return [f"- **{', '.join(names)}**: {cause}" for names, cause in causes]


TITLES = {
    "4.1": "Filter Performance Comparison",
    "4.2": "Filter Performance - Without Dynamic Noise Adjustment",
    "4.3": "SSUKF Performance - Missing Data",
    "4.4": "SSUKF Performance - Dropped Modules",
    "4.5": "SSUKF Performance - Corrupted IMU Data",
    "4.6": "SSUKF Performance - Different Body Frames",
    "4.9": "SSUKF Performance - Number of IMUs (Fig. 4.9)",
}


def _cell(row, k):
    if row.ours is None:
        return "—"
    return f"{row.mean[k]:.1f} ± {row.spread[k]:.1f}"


def _report_cells(row):
    if row.report is not None:
        return " / ".join(f"{v:.1f}" for v in row.report)
    if row.report_change is not None:  # Fig. 4.9: a trend, no numbers
        return "/".join(row.report_change)
    return "—"


def _shape_cell(row):
    if row.in_shape is None:
        return row.why if row.ours is None or row.reference is None else f"n/a: {row.why}"
    return row.why + ("" if row.reference is None else f" (vs {row.reference})")


def format_text(table, rows) -> str:
    """A table as text: ours mean ± sd per axis, the report's roll / pitch / yaw, in shape."""
    n = next((len(r.ours) for r in rows if r.ours is not None), 0)
    width = max(len(r.label) for r in rows) + 2
    head = f"{'':<{width}}{'Roll':>13}{'Pitch':>13}{'Yaw':>13}   {'report R / P / Y':<20} in shape"
    lines = [
        f"Table {table}: {TITLES[table]}",
        f"Euler angle errors (degrees): ours mean ± sd over {n} trial(s); the report's",
        head,
    ]
    for r in rows:
        cells = "".join(f"{_cell(r, k):>13}" for k in range(3))
        lines.append(f"{r.label:<{width}}{cells}   {_report_cells(r):<20} {_shape_cell(r)}")
    return "\n".join(lines)


def format_markdown(table, rows) -> str:
    """A table as Markdown, with min-max beside the mean ± sd."""
    lines = [
        f"| Table {table} — {TITLES[table]} | Roll | Pitch | Yaw | min–max (R; P; Y) "
        "| report R / P / Y | in shape |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r.ours is None:
            rng = "—"
        else:
            lo, hi = r.ours.min(axis=0), r.ours.max(axis=0)
            rng = "; ".join(f"{a:.1f}–{b:.1f}" for a, b in zip(lo, hi, strict=True))
        cells = " | ".join(_cell(r, k) for k in range(3))
        lines.append(f"| {r.label} | {cells} | {rng} | {_report_cells(r)} | {_shape_cell(r)} |")
    return "\n".join(lines)


@dataclass
class Figure:
    """One of the report's figures beside ours."""

    number: str
    report: str  # the report's figure, in a sentence
    ours: str  # what our PNG shows, measured
    path: Path | None
    in_shape: bool
    why: str
    extra: dict = field(default_factory=dict)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_silent_joint(ex: E.Experiments, out: Path, module=7, skip=5.0) -> Figure:
    """Figs. 4.7-4.8: the silent module's joint angle, its estimate and 3σ band, and the
    error, on the first trial; scored on every trial.

    In shape (the report: mean absolute error 3°, "as much as 10° at times", the
    uncertainty "appropriately captured") when the mean absolute error is at most 6° (twice
    the report's) and at least 90 % of the steps lie within the filter's 3σ band.
    """
    mae, within, runs = ex.silent_joint(module, skip)
    trial, run = ex.trials[0], runs[0]
    i = module - 1
    t = trial.time - trial.time[0]
    est, sd = np.degrees(run.joint_angles[:, i]), np.degrees(run.joint_angle_std[:, i])
    true = np.degrees(trial.true_joint_angles[:, i])
    plt = _pyplot()
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    ax[0].fill_between(t, est - 3 * sd, est + 3 * sd, color="C0", alpha=0.25, label="estimate ± 3σ")
    ax[0].plot(t, true, "k", lw=1.2, label="true")
    ax[0].plot(t, est, "C0--", lw=1.0, label="estimate")
    ax[0].set_ylabel(f"joint {module} angle (deg)")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].fill_between(t, -3 * sd, 3 * sd, color="C0", alpha=0.25, label="± 3σ")
    ax[1].plot(t, est - true, "C3", lw=1.0, label="error")
    ax[1].axvline(min(skip, trial.duration / 4), color="0.5", ls=":", lw=1)
    ax[1].set_ylabel("error (deg)")
    ax[1].set_xlabel("time (s)")
    ax[1].legend(loc="upper right", fontsize=8)
    dropped = ", ".join(map(str, ex.modules))
    fig.suptitle(
        f"Figs. 4.7-4.8: module {module} silent (modules {dropped} give no feedback); "
        f"{trial.name} seed {trial.info.get('seed', 0)}\nthe true angle should stay in the "
        "shaded 3σ band"
    )
    fig.tight_layout()
    path = out / "fig_4_7_silent_joint.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    ok = bool(mae.mean() <= 6.0 and within.mean() >= 0.90)
    measured = (
        f"mean absolute error {mae.mean():.1f} ± {_sd(mae):.1f}° over {len(mae)} trials "
        f"(after {skip:g} s), {100 * within.mean():.0f} ± {100 * _sd(within):.0f} % of the "
        "steps within 3σ"
    )
    why = (
        "yes"
        if ok
        else "no: "
        + "; ".join(
            s
            for s, bad in (
                (f"error {mae.mean():.1f}° > 6° (twice the report's 3°)", mae.mean() > 6.0),
                (
                    f"the 3σ band holds only {100 * within.mean():.0f} % of the steps "
                    "(over-confident)",
                    within.mean() < 0.90,
                ),
            )
            if bad
        )
    )
    return Figure(
        "4.7",
        "The actual and the estimated angle of joint 7 while modules 3, 6, 7 and 12 give no "
        "feedback for the whole trial (Fig. 4.8: the error with its 3σ bounds, mean absolute "
        "error 3°, up to 10° at times, the bounds holding it).",
        measured,
        path,
        ok,
        why,
        {"mae": mae, "within": within},
    )


def _sd(x):
    x = np.asarray(x, dtype=float)
    return float(x.std(ddof=1)) if x.size > 1 else 0.0


def figure_imus(rows_by_setting: dict, out: Path) -> Figure:
    """Fig. 4.9: errors against the number of IMUs (from the head back), mean ± sd over the
    trials, one panel per axis; one line per setting (e.g. the simulator's exact truth and
    with the error floor). The verdict is that of the first setting's rows."""
    plt = _pyplot()
    fig, ax = plt.subplots(1, 3, figsize=(10, 3.6), sharex=True)
    first = None
    for k, (name, rows) in enumerate(rows_by_setting.items()):
        first = first or rows
        n = np.array([int(r.label.split()[0]) for r in rows])
        m = np.array([r.mean for r in rows])
        s = np.array([r.spread for r in rows])
        for a in range(3):
            ax[a].errorbar(n, m[:, a], yerr=s[:, a], marker="o", capsize=3, color=f"C{k}",
                           label=name)  # fmt: skip
    for a, axis in enumerate(E.AXES):
        ax[a].set_xscale("log", base=2)
        ax[a].set_xticks([1, 2, 4, 8, 16], ["1", "2", "4", "8", "16"])
        ax[a].set_xlabel("IMUs used (from the head back)")
        ax[a].set_title(axis)
        ax[a].set_ylim(bottom=0)
    ax[0].set_ylabel("mean absolute error (deg)")
    ax[0].legend(fontsize=8)
    fig.suptitle("Fig. 4.9: head orientation error against the number of IMUs (mean ± sd); "
                 "the report: roll/pitch flat, yaw falling", fontsize=10)  # fmt: skip
    fig.tight_layout()
    path = out / "fig_4_9_imus.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    verdicts = [r for r in first if r.in_shape is not None]
    ok = all(r.in_shape for r in verdicts)
    bad = [f"{r.label}: {r.why[4:]}" for r in verdicts if not r.in_shape]
    desc = "; ".join(
        f"{name}: "
        + ", ".join(
            f"{r.label.split()[0]} → {r.mean[0]:.1f}/{r.mean[1]:.1f}/{r.mean[2]:.1f}" for r in rows
        )
        for name, rows in rows_by_setting.items()
    )
    return Figure(
        "4.9",
        "The head's roll, pitch and yaw errors with the IMUs of the first n modules only "
        "(1 to 16, from the head back): roll and pitch improve very little, yaw greatly, "
        "roughly as √n up to about 8 IMUs.",
        f"roll/pitch/yaw mean errors (deg) by IMU count, {desc}",
        path,
        ok,
        "yes" if ok else "no: " + "; ".join(bad),
    )


def figure_b8(out: Path) -> Figure:
    """Fig. B.8: the firmware's proportional output against the error, with dead zone, punch
    and output limits (the example gains of
    :data:`~seasnake_edu.specs.actuator.STAND_PUNCH_GAINS`), beside a plain P loop.

    In shape when, measured on the :class:`~seasnake_edu.actuator.PID` itself: the output
    is 0 inside the dead zone, ``kp·e + punch·sign(e)`` outside it up to the limits, clipped
    at the limits, and odd in the error.
    """
    from ..actuator import PID
    from ..specs.actuator import STAND_PUNCH_GAINS

    g = STAND_PUNCH_GAINS.position
    kp, dz, punch, hi = g.kp, g.dead_zone, g.punch, g.max_output
    # even counts: no sample falls on the dead zone's edge, where rounding picks a side
    e = np.linspace(-2.5, 2.5, 5000)
    e_zoom = np.linspace(-0.05, 0.05, 2000)

    def output(err):
        pid = PID(shape=(err.size,), kp=kp, dead_zone=dz, punch=punch, min_output=-hi,
                  max_output=hi)  # fmt: skip
        return pid.update(target=err, measured=np.zeros_like(err), dt=1e-3)

    u, u_zoom = output(e), output(e_zoom)
    expected = np.clip(np.where(np.abs(e) > dz, kp * e + punch * np.sign(e), 0.0), -hi, hi)
    dev = float(np.max(np.abs(u - expected)))
    inside = float(np.max(np.abs(u_zoom[np.abs(e_zoom) <= dz * 0.999])))
    odd = float(np.max(np.abs(u + u[::-1])))
    ok = dev < 1e-9 and inside == 0.0 and odd < 1e-9 and float(u.max()) == hi
    plt = _pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(11, 3.8))
    for a, x, y in ((ax[0], e, u), (ax[1], e_zoom, u_zoom)):
        a.plot(x, np.clip(kp * x, -hi, hi) if a is ax[0] else kp * x, "r--", lw=1,
               label="plain P (kp·e)")  # fmt: skip
        a.plot(x, punch * np.sign(x) * (np.abs(x) > dz), "b:", lw=1.2, label="punch")
        a.plot(x, y, "k", lw=1.5, label="firmware output")
        a.axvspan(-dz, dz, color="0.85", label="dead zone")
        a.set_xlabel("position error (rad)")
        a.grid(alpha=0.3)
    ax[0].set_ylabel("P output (N·m)")
    ax[0].set_title(f"whole range: clipped at ±{hi:g} N·m")
    ax[1].set_title(f"near zero: 0 inside ±{dz:g} rad, then kp·dz + punch")
    ax[1].legend(fontsize=8, loc="upper left")
    fig.suptitle(f"Fig. B.8: the modified proportional controller (kp {kp:g}, dead zone {dz:g} "
                 f"rad, punch {punch:g} N·m)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    path = out / "fig_B_8_deadzone_punch.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Figure(
        "B.8",
        "The output of the firmware's proportional controller against the error: the "
        "theoretical P line (dashed red), a dead zone where the error counts as zero, a "
        "punch offset in the error's direction (blue dotted), the maximum output limits "
        "(the actual output, solid black).",
        f"the simulator's PID on the example gains: largest deviation from kp·e + "
        f"punch·sign(e) outside ±{dz:g} rad, clipped at ±{hi:g} N·m: {dev:.1e} N·m; "
        f"largest output inside the dead zone {inside:.1e}; odd to {odd:.1e}",
        path,
        bool(ok),
        "yes" if ok else "no: the output departs from the dead-zone/punch law (measured above)",
    )


def figure_b9(out: Path, target=0.5, seconds=1.0) -> Figure:
    """Fig. B.9: a position step of an unloaded module on the simulated test stand.

    In shape (the report: the position moves to the target, the velocity is one pulse, the
    torque "mostly reflect[s] the static friction of the module's shaft seals") when the
    final position is within 5 % of the step, the overshoot is under 20 %, the velocity
    does not reverse by more than a fifth of its peak, and the torque after the move is
    small: its mean magnitude over the last 20 % of the record under 0.2 N·m.
    """
    from ..actuator.experiments import position_step

    r = position_step(target, seconds, load="free")
    t = r["time"] - r["time"][0]
    pos, vel, eff = r["position"], r["velocity"], r["effort"]
    final_err = abs(pos[-1] - target) / abs(target)
    overshoot = max(0.0, (pos.max() - target) / target)
    peak = float(np.abs(vel).max())
    reverse = float(max(0.0, -vel.min()) / peak) if peak > 0 else 0.0
    k10, k90 = np.argmax(pos >= 0.1 * target), np.argmax(pos >= 0.9 * target)
    rise = float(t[k90] - t[k10])
    tail = float(np.abs(eff[int(0.8 * len(eff)) :]).mean())
    checks = (
        (final_err <= 0.05, f"final error {100 * final_err:.1f} % > 5 %"),
        (overshoot < 0.2, f"overshoot {100 * overshoot:.0f} % ≥ 20 %"),
        (reverse <= 0.2, f"velocity reverses by {100 * reverse:.0f} % of its peak"),
        (tail < 0.2, f"torque after the move {tail:.2f} N·m ≥ 0.2"),
    )
    ok = all(c for c, _ in checks)
    plt = _pyplot()
    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(6.5, 6))
    ax[0].plot(t, pos, label="position")
    ax[0].plot(t, r["position_command"], "--", label="command")
    ax[0].set_ylabel("position (rad)")
    ax[0].legend(fontsize=8)
    ax[1].plot(t, vel)
    ax[1].set_ylabel("velocity (rad/s)")
    ax[2].plot(t, eff)
    ax[2].set_ylabel("torque (N·m)")
    ax[2].set_xlabel("time (s)")
    fig.suptitle(f"Fig. B.9: a {target:g} rad position step, unloaded module (simulated stand)",
                 fontsize=10)  # fmt: skip
    fig.tight_layout()
    path = out / "fig_B_9_position_step.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Figure(
        "B.9",
        "Angular position (top), velocity (middle) and torque (bottom) of an unloaded module "
        "after a step of the position target; the torque mostly shows the shaft seals' "
        "static friction.",
        f"10-90 % rise {1000 * rise:.0f} ms, overshoot {100 * overshoot:.1f} %, final error "
        f"{100 * final_err:.1f} % of the step, peak velocity {peak:.2f} rad/s, reversal "
        f"{100 * reverse:.0f} % of it, peak torque {np.abs(eff).max():.2f} N·m, "
        f"{tail:.3f} N·m after the move",
        path,
        ok,
        "yes" if ok else "no: " + "; ".join(msg for c, msg in checks if not c),
    )


def figure_b10(out: Path, cycles=6, on=10.0, off=10.0, effort=6.0) -> Figure:
    """Fig. B.10: the winding temperature estimate and the dissipated power while the motor is
    stalled again and again (simulated locked stand).

    In shape (the report: the estimated winding temperature climbs during each stall and
    cools between them, the power is dissipated during the stalls) when in every cycle the
    estimate rises during the stall and falls during the rest, the power during the rests
    is under 5 % of that during the stalls, and the estimate stays within 5 °C of the true
    winding temperature.
    """
    from ..actuator.experiments import repeated_stall

    r = repeated_stall(cycles, on, off, effort)
    t = r["time"] - r["time"][0]
    est, true, power = r["winding_estimate"], r["winding_true"], r["power"]
    period = on + off
    phase = np.mod(t, period)
    rises, falls = [], []
    for c in range(cycles):
        k = (t >= c * period) & (t < (c + 1) * period)
        on_k, off_k = np.flatnonzero(k & (phase < on)), np.flatnonzero(k & (phase >= on))
        rises.append(est[on_k[-1]] - est[on_k[0]])
        falls.append(est[off_k[-1]] - est[off_k[0]])
    p_on, p_off = power[phase < on].mean(), power[phase >= on + 0.5].mean()
    track = float(np.abs(est - true).max())
    checks = (
        (min(rises) > 0, "the estimate does not rise in every stall"),
        (max(falls) < 0, "the estimate does not fall in every rest"),
        (p_off < 0.05 * p_on, f"rest power {p_off:.2f} W ≥ 5 % of stall power {p_on:.1f} W"),
        (track <= 5.0, f"estimate off the true winding by up to {track:.1f} °C"),
    )
    ok = all(c for c, _ in checks)
    plt = _pyplot()
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    ax[0].plot(t, est, label="firmware estimate")
    ax[0].plot(t, true, "--", label="true (simulator)")
    ax[0].set_ylabel("winding temperature (°C)")
    ax[0].legend(fontsize=8)
    ax[1].plot(t, power)
    ax[1].set_ylabel("dissipated power (W)")
    ax[1].set_xlabel("time (s)")
    fig.suptitle(f"Fig. B.10: {cycles} stalls of {on:g} s at {effort:g} N·m, {off:g} s rests "
                 "(simulated locked stand)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    path = out / "fig_B_10_thermal.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Figure(
        "B.10",
        "Top: the estimated temperature of the motor windings from the thermal model while "
        "the motor is repeatedly stalled; bottom: the dissipated power from the measured "
        "current and the windings' resistance.",
        f"the estimate rises {min(rises):.0f}-{max(rises):.0f} °C in each stall and falls "
        f"{-max(falls):.0f}-{-min(falls):.0f} °C in each rest, from {est[0]:.0f} to a peak of "
        f"{est.max():.0f} °C; power {p_on:.1f} W in stalls, {p_off:.3f} W at rest; estimate "
        f"within {track:.2f} °C of the true winding",
        path,
        ok,
        "yes" if ok else "no: " + "; ".join(msg for c, msg in checks if not c),
    )


def write_page(out: Path, header: list[str], tables: dict, figures: list[Figure],
               source=None, process_noise="all_states") -> Path:  # fmt: skip
    """One Markdown page: the settings, the rule, each table, each figure beside the
    report's; with the trials' ``source``, why each row or figure not in shape is not
    (:func:`causes_not_in_shape`)."""
    lines = ["# The report's estimation results, reproduced", "", *header, ""]
    if tables:
        lines += ["## Tables", "", E.SHAPE_RULE, ""]
        for tid, rows in tables.items():
            lines += [format_markdown(tid, rows), ""]
            n_ok = sum(1 for r in rows if r.in_shape)
            n_all = sum(1 for r in rows if r.in_shape is not None)
            lines += [f"In shape: {n_ok} of {n_all} compared rows.", ""]
            off = [r.label for r in rows if r.in_shape is False]
            if source is not None and off:
                causes = causes_not_in_shape(tid, off, source, process_noise)
                lines += [WHY_NOT, "", *_cause_bullets(causes)]
                lines.append("")
    if figures:
        lines += ["## Figures", "", "| figure | the report's | ours (measured) | in shape |",
                  "|---|---|---|---|"]  # fmt: skip
        for f in figures:
            lines.append(f"| {f.number} | {f.report} | {f.ours} | {f.why} |")
        lines.append("")
        off = [f for f in figures if not f.in_shape]
        if source is not None and off:
            lines += [WHY_NOT, ""]
            for f in off:
                causes = causes_not_in_shape(f"Fig. {f.number}", ["*"], source, process_noise)
                lines += _cause_bullets(causes)
            lines.append("")
        for f in figures:
            lines += [f"### Fig. {f.number}", "", f"![Fig. {f.number}, ours]({f.path.name})", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def cpu_clock():
    """Process CPU time and wall time, s."""
    return time.process_time(), time.perf_counter()
