"""The instructor demos: what `course/demos/*.ipynb` and ``seasnake-edu demo VARIANT`` show.

Each demo talks to the simulated robot through hebi-py's API (``seasnake_edu.sim``), as a
lab does, and draws with matplotlib (and meshcat for 3-D). In a notebook the figures are
redrawn in place while the simulation runs (:class:`LiveFigure`); in a terminal they are
drawn once at the end and saved.

- :func:`snake_demo`: a gait on the 16-module snake, with live joint angles, torques and
  winding temperatures, then an offline 3-D animation;
- :func:`gait_explorer_run`: one short run of a gait built from slider values;
- :func:`estimator_demo`: the SSUKF on the simulated snake beside the truth, with a module
  unplugged mid-run and its joint tracked with its 2σ band;
- :func:`bench_step` and :func:`bench_stalls`: one module on the bench, a position step
  with the gains given and repeated stalls with thermal derating.

Examples
--------
>>> from seasnake_edu.viz.demos import bench_step
>>> r = bench_step(kp=4.0, seconds=0.3)              # doctest: +SKIP
>>> round(float(r["position"][-1]), 1)               # doctest: +SKIP
0.5
"""

from __future__ import annotations

import numpy as np


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def in_notebook() -> bool:
    """True inside a Jupyter kernel (where figures can be redrawn in place)."""
    try:
        from IPython import get_ipython
    except ImportError:  # pragma: no cover - IPython comes with the package's Jupyter
        return False
    shell = get_ipython()
    return shell is not None and "IPKernelApp" in getattr(shell, "config", {})


class LiveFigure:
    """A matplotlib figure shown once in a notebook and redrawn in place by :meth:`update`.

    Outside a notebook it only keeps the figure (save it at the end). ``every`` is the
    least simulated time (s) between two redraws, so a fast simulation is not slowed by
    drawing.
    """

    def __init__(self, fig, every: float = 0.5):
        if not every > 0:
            raise ValueError(f"every must be positive (s), got {every}")
        self.fig, self.every = fig, float(every)
        self._due = 0.0
        self._handle = None
        if in_notebook():
            from IPython.display import display

            self._handle = display(fig, display_id=True)

    def due(self, t: float) -> bool:
        """True when a redraw is due at simulated time ``t`` (then the next is scheduled)."""
        if t >= self._due:
            self._due = t + self.every
            return True
        return False

    def update(self) -> None:
        if self._handle is not None:
            self._handle.update(self.fig)

    def close(self, path=None) -> None:
        """Show the final figure, save it to ``path`` if given, and close it."""
        self.update()
        if path is not None:
            from pathlib import Path

            Path(path).parent.mkdir(parents=True, exist_ok=True)
            self.fig.savefig(path, dpi=110)
        _plt().close(self.fig)


def show_page(html: str, height: int = 420):
    """Display a self-contained page (a 3-D animation) in a notebook, as an iframe."""
    import html as html_lib

    from IPython.display import HTML

    doc = html_lib.escape(html, quote=True)
    return HTML(
        f'<div style="width:100%; height:{int(height)}px"><iframe srcdoc="{doc}" '
        'style="width:100%; height:100%; border:none"></iframe></div>'
    )


def _check(name, value, low, high):
    value = float(value)
    if not (np.isfinite(value) and low <= value <= high):
        raise ValueError(f"{name} must lie in [{low}, {high}], got {value}")
    return value


# --------------------------------------------------------------------------- the snake in 3-D


def snake_demo(gait="sidewinding", seconds: float = 10.0, n_modules: int = 16, seed: int = 0,
               every: float = 0.5):  # fmt: skip
    """Run ``gait`` on the simulated snake with live plots; return the run and its 3-D page.

    The live figure has three panels (joint angles, commanded dashed; torques; winding
    temperatures, the hottest in red), redrawn every ``every`` s of simulated time.

    Returns
    -------
    run : seasnake_edu.sim.gait_runner.GaitRun
    html : str
        The offline 3-D animation (:func:`~seasnake_edu.viz.animation_html`), body frames
        and the virtual chassis as triads.
    """
    from .. import gaits, sim
    from .meshcat_scene import animation_html

    gait = gaits.get(gait) if isinstance(gait, str) else gait
    seconds = _check("seconds", seconds, 0.1, 600)
    if not 2 <= int(n_modules) <= 64:
        raise ValueError(f"n_modules must lie in 2..64, got {n_modules}")
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    axes[0].set_ylabel("joint angle (rad)")
    axes[1].set_ylabel("torque (N·m)")
    axes[2].set_ylabel("winding (°C)")
    axes[2].set_xlabel("time (s)")
    axes[0].set_xlim(0, seconds)
    fig.suptitle(f"{gait.name} on {n_modules} modules: what the modules report, live")
    n = int(n_modules)
    shown = sorted(set(np.linspace(0, n - 1, min(4, n)).round().astype(int).tolist()))
    lines = {
        "angle": [axes[0].plot([], [], label=f"SA{i + 1:02d}")[0] for i in shown],
        "torque": [axes[1].plot([], [])[0] for _ in shown],
        "hottest": axes[2].plot([], [], color="C3", label="hottest module")[0],
        "mean": axes[2].plot([], [], color="0.5", label="mean of all")[0],
    }
    axes[0].legend(loc="upper right", ncol=len(shown), fontsize="small")
    axes[2].legend(loc="upper left", fontsize="small")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    live = LiveFigure(fig, every=every)
    log = {"t": [], "q": [], "tau": [], "temp": []}

    def on_feedback(t, fbk):
        log["t"].append(t)
        log["q"].append(np.array(fbk.position)[shown])
        log["tau"].append(np.array(fbk.effort)[shown])
        log["temp"].append(np.array(fbk.motor_winding_temperature))
        if live.due(t):
            _redraw(lines, axes, log)
            live.update()

    robot = sim.start(n_modules=n, seed=seed)
    try:
        group = sim.Lookup().get_group_from_family("SEA-Snake")
        run = sim.gait_runner.run_gait(group, gait, seconds, robot=robot, on_feedback=on_feedback)
    finally:
        robot.close()
    _redraw(lines, axes, log)
    live.close()
    html = animation_html(
        robot.assembly,
        run.frame_times,
        run.link_frames,
        run.link_names,
        title=f"SEA Snake: {gait.name}",
        extra={"virtual_chassis": run.chassis_frames},
    )
    return run, html


def _redraw(lines, axes, log):
    if not log["t"]:
        return
    t = np.asarray(log["t"])
    q, tau, temp = (np.asarray(log[k]) for k in ("q", "tau", "temp"))
    for k, line in enumerate(lines["angle"]):
        line.set_data(t, q[:, k])
    for k, line in enumerate(lines["torque"]):
        line.set_data(t, tau[:, k])
    lines["hottest"].set_data(t, np.nanmax(temp, axis=1))
    lines["mean"].set_data(t, np.nanmean(temp, axis=1))
    for ax in axes:
        ax.relim()
        ax.autoscale_view(scalex=False)


# ------------------------------------------------------------------------------ gait explorer


def explorer_gait(base="sidewinding", lateral_amplitude=None, dorsal_amplitude=None,
                  spatial=None, temporal=None, phase=None):  # fmt: skip
    """A gait of the library with some of its gait-equation parameters replaced.

    ``spatial`` (rad per module) and ``temporal`` (rad/s) are set for both waves; ``phase``
    is the lateral wave's lead δ (rad). ``None`` keeps the library's value.
    """
    from dataclasses import replace

    from .. import gaits

    g = gaits.get(base)
    waves = {"lateral": g.lateral, "dorsal": g.dorsal}
    for name, amplitude in (("lateral", lateral_amplitude), ("dorsal", dorsal_amplitude)):
        changes = {}
        if amplitude is not None:
            changes["amplitude"] = _check(f"{name}_amplitude", amplitude, 0.0, 1.5)
        if spatial is not None:
            changes["spatial"] = _check("spatial", spatial, 0.0, 3.0)
        if temporal is not None:
            changes["temporal"] = _check("temporal", temporal, -20.0, 20.0)
        waves[name] = replace(waves[name], **changes)
    kw = {"phase": _check("phase", phase, -np.pi, np.pi)} if phase is not None else {}
    return replace(g, name=f"{g.name} (explored)", **waves, **kw)


def gait_explorer_run(gait, seconds: float = 3.0, n_modules: int = 10, seed: int = 0):
    """Run ``gait`` briefly on the simulated snake; return ``(figure, distance in m)``.

    The figure: the path of the centre of mass seen from above with the final shape, and
    the joint angles of three modules. Its title gives the distance and speed.
    """
    from .. import sim

    seconds = _check("seconds", seconds, 0.2, 60)
    robot = sim.start(n_modules=int(n_modules), seed=seed)
    try:
        group = sim.Lookup().get_group_from_family("SEA-Snake")
        run = sim.gait_runner.run_gait(group, gait, seconds, robot=robot, fps=10.0)
    finally:
        robot.close()
    plt = _plt()
    fig, (top, angles) = plt.subplots(1, 2, figsize=(11, 4.2))
    com = run.com
    top.plot(com[:, 0], com[:, 1], color="C0", label="centre of mass")
    top.plot(*com[0, :2], "o", color="C0")
    final = run.link_frames[-1][:, :3, 3]
    top.plot(final[:, 0], final[:, 1], "-", color="#b01818", linewidth=3, label="final shape")
    top.set_aspect("equal", adjustable="datalim")
    top.set(xlabel="x (m)", ylabel="y (m)", title="top view: where the snake went")
    top.legend(fontsize="small")
    top.grid(alpha=0.3)
    for i in sorted({0, run.position.shape[1] // 2, run.position.shape[1] - 1}):
        angles.plot(run.time, run.position[:, i], label=f"SA{i + 1:02d}")
    angles.set(xlabel="time (s)", ylabel="joint angle (rad)", title="joint angles")
    angles.legend(fontsize="small")
    angles.grid(alpha=0.3)
    distance = float(np.hypot(*run.displacement[:2]))
    fig.suptitle(f"{gait.name}: {distance:.2f} m in {seconds:g} s ({distance / seconds:.2f} m/s)")
    fig.tight_layout()
    return fig, distance


# ----------------------------------------------------------------------------- live estimator

_RAMP = 1.0  # s over which the estimator demo's gait grows to its full amplitude
FEEDBACK_HZ = 50.0  # the rate the estimator's simulator noise was fitted at (datasets.mocap_trial)


def estimator_demo(seconds: float = 12.0, n_modules: int = 16, unplug_module: int = 7,
                   unplug_at: float = 4.0, unplug_for: float = 5.0, gait="sidewinding",
                   filter: str = "ssukf", packet_loss: float = 0.05, seed: int = 0,
                   every: float = 0.5, path=None, use_commands: bool = True):  # fmt: skip
    """The estimator beside the truth, live, with one module unplugged mid-run.

    The simulated snake runs ``gait`` with ``packet_loss`` of its data lost; module
    ``unplug_module`` (1 = next to the head) goes silent and limp at ``unplug_at`` s for
    ``unplug_for`` s. A :class:`~seasnake_edu.estimation.SnakeEstimator` runs on the
    feedback alone; the live figure shows the silent joint's true angle, its estimate and
    the estimate's 2σ band, and the head's tilt error against the truth. With
    ``use_commands`` the commanded joint velocities are blended into the prediction
    (eq. 4.12), except for modules whose feedback is missing (a limp joint does not follow
    its command).

    Returns
    -------
    dict of arrays: ``time``, ``true_angle``, ``estimate``, ``std`` (of the unplugged
    joint), ``silent`` (bool per step), ``tilt_error_deg``. The figure is saved to
    ``path`` if given.
    """
    from .. import gaits, sim
    from ..estimation import SnakeEstimator, quaternion
    from ..estimation.snake_model import SIMULATOR_NOISE

    gait = gaits.get(gait) if isinstance(gait, str) else gait
    seconds = _check("seconds", seconds, 0.5, 300)
    n = int(n_modules)
    if not 1 <= int(unplug_module) <= n:
        raise ValueError(f"unplug_module must be a module 1..{n}, got {unplug_module}")
    m = int(unplug_module) - 1
    _check("unplug_for", unplug_for, 0.1, 300)
    faults = sim.Faults(
        packet_loss=_check("packet_loss", packet_loss, 0.0, 0.5),
        resets=((float(unplug_at), f"SA{m + 1:02d}"),),
        reset_duration=(float(unplug_for), float(unplug_for)),
    )
    plt = _plt()
    fig, (ax_q, ax_e) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    (true_line,) = ax_q.plot([], [], color="k", label="true angle")
    (est_line,) = ax_q.plot([], [], color="C1", label=f"{filter.upper()} estimate")
    ax_q.axvspan(unplug_at, unplug_at + unplug_for, color="0.85", label="unplugged")
    ax_q.set(ylabel="joint angle (rad)", title=f"module SA{m + 1:02d}: silent while unplugged")
    ax_q.legend(loc="upper right", fontsize="small")
    (tilt_line,) = ax_e.plot([], [], color="C0")
    ax_e.set(xlabel="time (s)", ylabel="head tilt error (deg)",
             title="the head's tilt error: estimated against true gravity direction")  # fmt: skip
    ax_e.set_xlim(0, seconds)
    for ax in (ax_q, ax_e):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    live = LiveFigure(fig, every=every)
    band = [None]
    log = {k: [] for k in ("time", "true_angle", "estimate", "std", "silent", "tilt_error_deg")}

    def redraw():
        t = np.asarray(log["time"])
        est, sd = np.asarray(log["estimate"]), np.asarray(log["std"])
        true_line.set_data(t, log["true_angle"])
        est_line.set_data(t, est)
        tilt_line.set_data(t, log["tilt_error_deg"])
        if band[0] is not None:
            band[0].remove()
        band[0] = ax_q.fill_between(t, est - 2 * sd, est + 2 * sd, color="C1", alpha=0.25)
        for ax in (ax_q, ax_e):
            ax.relim()
            ax.autoscale_view(scalex=False)

    robot = sim.start(n_modules=n, seed=seed, faults=faults, feedback_frequency=FEEDBACK_HZ)
    try:
        group = sim.Lookup().get_group_from_family("SEA-Snake")
        dt = 1.0 / float(group.feedback_frequency)
        yaw0 = float(quaternion.euler_zyx(robot.truth().head_orientation)[2])
        est = SnakeEstimator(n, filter=filter, noise=SIMULATOR_NOISE, initial_head_yaw=yaw0)
        cmd = sim.GroupCommand(n)
        fbk = group.get_next_feedback()
        for k in range(int(round(seconds / dt))):
            t = k * dt
            ramp = min(t / _RAMP, 1.0)  # the gait's amplitude grows over the first second
            q_cmd = ramp * gait.angles(np.array([t]), n)[0]
            qd_cmd = (ramp * gait.angles(np.array([t + 1e-3]), n)[0] - q_cmd) / 1e-3
            cmd.position, cmd.velocity = q_cmd, qd_cmd
            group.send_command(cmd)
            fbk = group.get_next_feedback(reuse_fbk=fbk)
            if use_commands:
                # a silent module's joint is limp: its command says nothing of its motion
                blend = np.where(np.isfinite(fbk.position), qd_cmd, np.nan)
                est.update(fbk.position, fbk.accelerometer, fbk.gyro, dt, blend, q_cmd)
            else:
                est.update(fbk.position, fbk.accelerometer, fbk.gyro, dt)
            truth = robot.truth()
            # tilt error: the angle between the estimated and the true direction of gravity
            # in the head frame (yaw, unobservable from gravity, left out)
            R_est = quaternion.rotation_matrix(np.asarray(est.head_orientation))
            R_true = quaternion.rotation_matrix(np.asarray(truth.head_orientation))
            cos_tilt = float(np.clip(R_est[2] @ R_true[2], -1.0, 1.0))
            log["time"].append(t)
            log["true_angle"].append(float(truth.joint_angles[m]))
            log["estimate"].append(float(est.joint_angles[m]))
            log["std"].append(float(est.joint_angle_std[m]))
            log["silent"].append(not np.isfinite(fbk.position[m]))
            log["tilt_error_deg"].append(float(np.degrees(np.arccos(cos_tilt))))
            if live.due(t):
                redraw()
                live.update()
    finally:
        robot.close()
    redraw()
    live.close(path)
    return {k: np.asarray(v) for k, v in log.items()}


# --------------------------------------------------------------------------- the bench module


def bench_step(kp: float = 4.0, kd: float = 0.0, ki: float = 0.0, dead_zone: float = 0.0,
               punch: float = 0.0, target: float = 0.5, seconds: float = 1.0,
               load: str = "inertia", feedback_frequency: float = 500.0,
               seed: int = 0) -> dict:  # fmt: skip
    """A position step on the simulated test stand with the position gains given.

    The gains are sent as a hebi-py command (``position_kp``, ``position_kd``,
    ``position_ki``, ``position_dead_zone``, ``position_punch``), as a tuning script does on
    a module; ``kd`` and ``ki`` act per 1 ms firmware tick (lecture 4).

    Returns
    -------
    dict of arrays: ``time``, ``position``, ``effort``, and the gains used.
    """
    import seasnake_edu.sim as hebi

    from ..actuator import TestStand

    _check("kp", kp, 0.0, 200.0)
    _check("seconds", seconds, 0.05, 30.0)
    with TestStand(load, seed=seed, feedback_frequency=feedback_frequency) as stand:
        stand.group.command_lifetime = 0
        gains = hebi.GroupCommand(1)
        gains.position_kp, gains.position_kd, gains.position_ki = kp, kd, ki
        gains.position_dead_zone, gains.position_punch = dead_zone, punch
        stand.group.send_command_with_acknowledgement(gains)
        cmd = hebi.GroupCommand(1)
        cmd.position = float(target)
        stand.group.send_command(cmd)
        rows = []
        for _ in range(int(round(seconds * feedback_frequency))):
            f = stand.group.get_next_feedback()
            rows.append((f.hardware_receive_time[0], f.position[0], f.effort[0]))
    t, pos, eff = np.array(rows).T
    used = {"kp": kp, "kd": kd, "ki": ki, "dead_zone": dead_zone, "punch": punch}
    return {"time": t - t[0], "position": pos, "effort": eff, "target": float(target),
            "gains": used}  # fmt: skip


def step_figure(results):
    """Position and torque of one or more :func:`bench_step` results, one colour each."""
    plt = _plt()
    fig, (ax_p, ax_t) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for k, r in enumerate(results):
        g = r["gains"]
        label = ", ".join(f"{name} {value:g}" for name, value in g.items() if value)
        ax_p.plot(r["time"], r["position"], color=f"C{k}", label=label or "no gains")
        ax_t.plot(r["time"], r["effort"], color=f"C{k}")
    ax_p.axhline(results[-1]["target"], color="k", linestyle="--", linewidth=0.8, label="target")
    ax_p.set(ylabel="position (rad)", title="position step: overshoot, ringing, steady error")
    ax_t.set(xlabel="time (s)", ylabel="torque (N·m)")
    ax_p.legend(fontsize="small")
    for ax in (ax_p, ax_t):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def bench_stalls(cycles: int = 6, effort: float = 6.0, on: float = 10.0, off: float = 10.0):
    """Repeated stalls against a locked output (Fig. B.10); returns ``(figure, record)``.

    The figure: winding temperature (firmware estimate and truth) with the temperature where
    the firmware starts derating its current limit, and the sensed torque against the
    command. The torque sags first as copper's resistance rises with temperature (the same
    PWM drives less current), then falls faster once the estimate passes the derating start.
    """
    from ..actuator import experiments
    from ..specs import SEA_SNAKE_DRIVETRAIN

    if not 1 <= int(cycles) <= 50:
        raise ValueError(f"cycles must lie in 1..50, got {cycles}")
    effort = _check("effort", effort, 0.0, 8.0)
    r = experiments.repeated_stall(int(cycles), on=on, off=off, effort=effort)
    thermal = SEA_SNAKE_DRIVETRAIN.thermal
    plt = _plt()
    fig, (ax_t, ax_e) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    ax_t.plot(r["time"], r["winding_estimate"], label="firmware estimate")
    ax_t.plot(r["time"], r["winding_true"], "--", label="true")
    ax_t.axhline(thermal.derating_start, color="C3", linewidth=0.8, label="derating starts")
    ax_t.axhline(thermal.winding_limit, color="k", linewidth=0.8, label="winding limit")
    ax_t.set(ylabel="winding (°C)", title=f"{int(cycles)} stalls of {on:g} s at {effort:g} N·m")
    ax_t.legend(fontsize="small", loc="upper left")
    derating = r["winding_estimate"] > thermal.derating_start
    ax_e.plot(r["time"], r["effort"], color="C2", label="sensed torque")
    ax_e.fill_between(r["time"], 0, effort, where=derating, color="C3", alpha=0.2,
                      label="current limit derated")  # fmt: skip
    ax_e.axhline(effort, color="k", linestyle="--", linewidth=0.8, label="commanded")
    ax_e.set(xlabel="time (s)", ylabel="torque (N·m)")
    ax_e.legend(fontsize="small", loc="lower right")
    for ax in (ax_t, ax_e):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig, r
