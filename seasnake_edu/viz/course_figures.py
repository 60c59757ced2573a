"""The lecture notes' figures, drawn from the library's own models (matplotlib).

Each ``figure_*`` function returns a :class:`matplotlib.figure.Figure`; :func:`write_figures`
saves them all as PNGs (``seasnake-edu course figures DIR``). Geometry comes from the
kinematics (:class:`~seasnake_edu.kinematics.SnakeKinematics`, the virtual chassis, the gait
library) and numbers from :mod:`seasnake_edu.specs`, so a figure changes when a model does.

Examples
--------
>>> from seasnake_edu.viz.course_figures import FIGURES
>>> sorted(FIGURES)[:2]
['control_strategies', 'estimator_flow']
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..description import snake
from ..description.transforms import rot_x, trans
from ..specs import SEA_SNAKE_DRIVETRAIN, SEA_SNAKE_MODULE

_AXIS = ("#d62728", "#2ca02c", "#1f77b4")  # x red, y green, z blue
_BOX = {"boxstyle": "round,pad=0.35", "facecolor": "#f4f4f0", "edgecolor": "#444444"}


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _equal_3d(ax, points, pad=0.02, zoom=1.0):
    lo, hi = points.min(axis=0) - pad, points.max(axis=0) + pad
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1), zoom=zoom)


def _triad(ax, T, scale, label=None, width=2.0, label_offset=(0.0, 0.0, 0.0)):
    for k in range(3):
        d = T[:3, k] * scale
        ax.quiver(*T[:3, 3], *d, color=_AXIS[k], linewidth=width, arrow_length_ratio=0.15)
    if label:
        ax.text(*(T[:3, 3] + np.asarray(label_offset)), label, fontsize=10)


def input_frames(body_frames) -> np.ndarray:
    """The input frames ``I_i`` of a snake's modules from their body frames ``B_i``.

    ``I_1`` is the head frame (the identity); ``I_{i+1} = B_i · Trans(−0.0366, 0, 0) ·
    Rot_x(+π/2)`` (the frame convention of lecture 1).
    """
    B = np.asarray(body_frames, dtype=float)
    out = [np.eye(4)]
    for Bi in B[:-1]:
        out.append(Bi @ trans(-SEA_SNAKE_MODULE.joint_to_output) @ rot_x(np.pi / 2))
    return np.array(out)


def figure_module_frames():
    """Three modules: input frames ``I_i``, body frames ``B_i`` and the joint axes."""
    from ..kinematics import SnakeKinematics

    plt = _plt()
    q = np.array([0.5, -0.6, 0.45])
    B = SnakeKinematics(snake(3)).body_frames(q)
    I = input_frames(B)
    s = SEA_SNAKE_MODULE
    fig = plt.figure(figsize=(9, 6.5))
    ax = fig.add_subplot(projection="3d")
    for i, Bi in enumerate(B):
        ends = np.array([Bi[:3, 3] + Bi[:3, 0] * s.input_to_joint, Bi[:3, 3]])
        ends = np.vstack([ends, Bi[:3, 3] - Bi[:3, 0] * s.joint_to_output])
        ax.plot(*ends.T, color="#b01818", linewidth=14, alpha=0.25, solid_capstyle="butt")
        axis = np.array([Bi[:3, 3] - 0.045 * Bi[:3, 1], Bi[:3, 3] + 0.045 * Bi[:3, 1]])
        ax.plot(*axis.T, "k--", linewidth=1.2)
        _triad(ax, Bi, 0.03, f"$B_{i + 1}$", label_offset=(0.004, 0, 0.022))
        _triad(ax, I[i], 0.018, f"$I_{i + 1}$", width=1.2, label_offset=(0.006, 0, -0.02))
    ax.plot([0, 0.05], [0, 0], [0, 0], color="#333333", linewidth=14, alpha=0.35)  # the head
    points = np.vstack([B[:, :3, 3], I[:, :3, 3], [[0.05, 0, 0]]])
    _equal_3d(ax, points, pad=0.01, zoom=1.25)
    ax.view_init(elev=24, azim=-58)
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
    ax.set_title(
        "Module frames: input $I_i$ (small) and body $B_i$ (large) triads; dashed: joint axes "
        "(body $y$)\n$B_i = I_i\\,$Trans$(-0.0273,0,0)\\,$Rot$_y(\\theta_i)$,  "
        "$I_{i+1} = B_i\\,$Trans$(-0.0366,0,0)\\,$Rot$_x(\\pi/2)$;  "
        f"θ = {np.round(q, 2).tolist()} rad\n"
        "x red, y green, z blue; the head (grey) at the origin, +x forward",
        fontsize=10,
    )
    return fig


def figure_virtual_chassis():
    """A sidewinding snake, its head frame and its virtual chassis (principal axes)."""
    from .. import gaits
    from ..kinematics import SnakeKinematics, virtual_chassis

    plt = _plt()
    n = 16
    gait = gaits.get("sidewinding")
    q = gait.angles(np.array([0.3]), n)[0]
    B = SnakeKinematics(snake(n)).body_frames(q)
    P = B[:, :3, 3]
    C = virtual_chassis(P)
    spread = np.linalg.svd(P - P.mean(axis=0), compute_uv=False) / np.sqrt(n)
    fig = plt.figure(figsize=(11, 4.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*P.T, "-o", color="#b01818", markersize=4, linewidth=2)
    _triad(ax, np.eye(4), 0.12, "head frame", label_offset=(0.0, 0.0, 0.08))
    for k in range(3):  # the chassis axes, each as long as twice the spread along it
        d = C[:3, k] * max(2 * spread[k], 0.04)
        ax.quiver(*C[:3, 3], *d, color=_AXIS[k], linewidth=3, arrow_length_ratio=0.12)
    ax.text(*(C[:3, 3] + [0, 0, -0.12]), "virtual chassis", fontsize=10)
    _equal_3d(ax, np.vstack([P, [[0.1, 0, 0]]]), pad=0.0, zoom=1.3)
    ax.view_init(elev=35, azim=-60)
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
    ax.set_title("Sidewinding pose in the head frame", fontsize=10)
    ax2 = fig.add_subplot(1, 2, 2)
    local = (P - C[:3, 3]) @ C[:3, :3]
    ax2.plot(local[:, 0], local[:, 1], "-o", color="#b01818", markersize=4, linewidth=2)
    ax2.plot(local[0, 0], local[0, 1], "o", color="k", markersize=7, label="module 1 (head end)")
    for k, name in ((0, "x: largest spread"), (1, "y: second")):
        tip = np.eye(2)[k] * max(1.2 * spread[k], 0.05)
        ax2.annotate(
            "",
            xy=tip,
            xytext=(0, 0),
            arrowprops={"arrowstyle": "->", "color": _AXIS[k], "linewidth": 2.5},
        )
        ax2.text(*(tip + [0.01, 0.012]), name, color=_AXIS[k])
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set(xlabel="x of the chassis (m)", ylabel="y of the chassis (m)")
    ax2.set_title("The same shape in its virtual chassis (top view)", fontsize=10)
    ax2.legend(loc="lower right", fontsize=8)
    ax2.grid(alpha=0.3)
    fig.suptitle(
        "The virtual chassis: origin at the modules' centroid, axes along their principal "
        "spreads (x toward the head)",
        fontsize=11,
    )
    fig.tight_layout()
    return fig


def _box(ax, xy, text, **style):
    return ax.text(*xy, text, ha="center", va="center", fontsize=9, bbox={**_BOX, **style})


def _arrow(ax, start, end, text=None, offset=(0.0, 0.025), style="->", colour="#222222"):
    ax.annotate(
        "",
        xy=end,
        xytext=start,
        arrowprops={"arrowstyle": style, "color": colour, "linewidth": 1.3, "shrinkA": 0},
    )
    if text:
        mid = (np.asarray(start) + np.asarray(end)) / 2 + offset
        ax.text(*mid, text, ha="center", va="bottom", fontsize=8, color=colour)


def figure_sea_model():
    """The SEA as two masses and a spring, with the rotor's inertia reflected through the gear."""
    plt = _plt()
    d = SEA_SNAKE_DRIVETRAIN
    N, Jm, k = d.gear.ratio, d.motor.rotor_inertia, d.spring.stiffness
    reflected = N**2 * Jm
    fig, ax = plt.subplots(figsize=(10, 4.2))
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 4.2)
    ax.axis("off")
    ax.add_patch(plt.Rectangle((0.6, 1.6), 2.2, 1.4, facecolor="#d9d9e8", edgecolor="k"))
    ax.text(1.7, 2.55, "$N^2 J_m$", ha="center", fontsize=14)
    ax.text(1.7, 2.0, f"{reflected:.4f} kg·m²", ha="center", fontsize=9)
    ax.add_patch(plt.Rectangle((7.0, 1.6), 2.2, 1.4, facecolor="#e8dcd9", edgecolor="k"))
    ax.text(8.1, 2.55, "$J_L$", ha="center", fontsize=14)
    ax.text(8.1, 2.0, "output + load", ha="center", fontsize=9)
    zig_x = np.linspace(2.8, 7.0, 15)
    zig_y = 2.3 + 0.25 * np.r_[0, (-1) ** np.arange(13), 0]
    ax.plot(zig_x, zig_y, color="k", linewidth=1.5)
    ax.text(4.9, 2.75, f"rubber spring  $k$ = {k:g} N·m/rad", ha="center", fontsize=10)
    _arrow(ax, (0.1, 2.3), (0.6, 2.3))
    ax.text(0.1, 2.45, "$\\eta N K_t\\, i$", fontsize=11)
    ax.annotate(
        "", xy=(10.0, 2.3), xytext=(9.2, 2.3), arrowprops={"arrowstyle": "->", "linewidth": 1.3}
    )
    ax.text(9.3, 2.45, "$\\tau_{load}$", fontsize=11)
    ax.text(1.7, 1.25, "gear-side encoder: $\\theta_g$", ha="center", fontsize=9)
    ax.text(8.1, 1.25, "output encoder: $\\theta_o$", ha="center", fontsize=9)
    ax.text(
        5.0,
        0.55,
        "$N^2 J_m\\,\\ddot\\theta_g = \\eta N K_t\\, i - k(\\theta_g - \\theta_o) - "
        "\\tau_{friction}$        $J_L\\,\\ddot\\theta_o = k(\\theta_g - \\theta_o) - \\tau_{load}$"
        "\nsensed torque: effort $\\approx k \\cdot$ deflection,  deflection "
        "$= \\theta_g - \\theta_o$",
        ha="center",
        fontsize=10,
    )
    ax.set_title(
        "The series-elastic module as two masses and a spring\n"
        f"the rotor's $J_m$ = {Jm:.1e} kg·m², seen through the {N:g}:1 gear, is "
        f"$N^2 J_m$ = {reflected:.4f} kg·m² at the spring",
        fontsize=10,
    )
    return fig


def _loop_row(ax, y, loops, adder, right_of_adder):
    """Boxes for the loops at height ``y``, arrows into an adder at ``adder``."""
    for x, text in loops:
        _box(ax, (x, y[text]), text)
        _arrow(ax, (x + 0.85, y[text]), (adder[0] - 0.18, adder[1]))
    ax.add_patch(_circle(adder))
    ax.text(*adder, "Σ", ha="center", va="center", fontsize=11)
    _arrow(ax, (adder[0] + 0.18, adder[1]), right_of_adder)


def _circle(xy):
    import matplotlib.patches as mpatches

    return mpatches.Circle(xy, 0.18, facecolor="white", edgecolor="k")


def figure_control_strategies():
    """HEBI's control strategies as block diagrams: the cascade (Strategy 2), 3 and 4."""
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(10, 9.5))
    for ax in axes:
        ax.set_xlim(0, 10)
        ax.set_ylim(0, 3)
        ax.axis("off")

    # Strategy 2: the cascade: position and velocity outputs add to the effort target.
    ax = axes[0]
    _box(ax, (1.3, 2.3), "position PID\n$r_\\theta - \\theta_o$")
    _box(ax, (1.3, 1.2), "velocity PID\n$r_{\\dot\\theta} - \\dot\\theta$")
    ax.text(1.3, 0.35, "effort target $r_\\tau$", ha="center", fontsize=9)
    ax.add_patch(_circle((3.3, 1.5)))
    ax.text(3.3, 1.5, "Σ", ha="center", va="center", fontsize=11)
    _arrow(ax, (2.25, 2.3), (3.15, 1.6))
    _arrow(ax, (2.25, 1.2), (3.12, 1.45))
    _arrow(ax, (2.0, 0.45), (3.2, 1.35))
    _box(ax, (5.0, 1.5), "effort PID\n(torque set-point − $k\\,\\delta$)")
    _arrow(ax, (3.48, 1.5), (4.0, 1.5))
    ax.text(3.3, 1.85, "torque set-point", ha="center", fontsize=8)
    _box(ax, (7.0, 1.5), "motor, gear\n$N$ = 349")
    _arrow(ax, (5.95, 1.5), (6.35, 1.5), "PWM", offset=(0, 0.05))
    _box(ax, (8.8, 1.5), "spring $k$\n→ output")
    _arrow(ax, (7.65, 1.5), (8.2, 1.5))
    ax.annotate(
        "",
        xy=(5.0, 1.05),
        xytext=(8.8, 1.05),
        arrowprops={"arrowstyle": "->", "color": "#1f77b4", "connectionstyle": "bar,fraction=-0.1"},
    )
    ax.text(6.9, 0.5, "sensed torque $k\\,\\delta$ (deflection)", color="#1f77b4", fontsize=8)
    ax.text(
        6.9, 2.55, "output angle and velocity (to the outer loops)", color="#1f77b4", fontsize=8
    )
    ax.set_title(
        "Strategy 2, the report's cascade (B.3.3): position and velocity loops set the torque; "
        "the inner effort loop tracks it from the spring",
        fontsize=10,
    )

    # Strategy 3: all three outputs add up to the PWM.
    ax = axes[1]
    for y, text in ((2.4, "position PID"), (1.5, "velocity PID"), (0.6, "effort PID")):
        _box(ax, (1.8, y), text)
        _arrow(ax, (2.75, y), (4.33, 1.5 + 0.35 * (y - 1.5) / 0.9))
    ax.add_patch(_circle((4.5, 1.5)))
    ax.text(4.5, 1.5, "Σ", ha="center", va="center", fontsize=11)
    _box(ax, (6.6, 1.5), "motor, gear, spring")
    _arrow(ax, (4.68, 1.5), (5.6, 1.5), "PWM", offset=(0, 0.05))
    ax.set_title(
        "Strategy 3: the three loops in parallel, their outputs summed into the PWM "
        "(HEBI's persisted default for the SEA Snake)",
        fontsize=10,
    )

    # Strategy 4: position to the effort target; velocity and effort outputs summed.
    ax = axes[2]
    _box(ax, (1.3, 2.3), "position PID")
    ax.add_patch(_circle((3.2, 2.3)))
    ax.text(3.2, 2.3, "Σ", ha="center", va="center", fontsize=11)
    _arrow(ax, (2.2, 2.3), (3.02, 2.3))
    ax.text(3.2, 2.75, "+ effort target", ha="center", fontsize=8)
    _box(ax, (4.9, 2.3), "effort PID")
    _arrow(ax, (3.38, 2.3), (4.2, 2.3))
    _box(ax, (4.9, 0.8), "velocity PID\n(motor-side velocity)")
    ax.add_patch(_circle((6.9, 1.5)))
    ax.text(6.9, 1.5, "Σ", ha="center", va="center", fontsize=11)
    _arrow(ax, (5.6, 2.3), (6.75, 1.62))
    _arrow(ax, (5.95, 0.8), (6.75, 1.38))
    _box(ax, (8.8, 1.5), "motor, gear,\nspring")
    _arrow(ax, (7.08, 1.5), (8.05, 1.5), "PWM", offset=(0, 0.05))
    ax.set_title(
        "Strategy 4: position loop into the effort target; the velocity loop drives the PWM "
        "beside the effort loop",
        fontsize=10,
    )
    fig.suptitle(
        "HEBI's control strategies (each loop one PID with HEBI's gains, ticking at 1 kHz)",
        fontsize=11,
    )
    fig.tight_layout()
    return fig


def figure_estimator_flow():
    """The state estimator's data flow: predict, predicted measurements, checks, update."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(10.5, 5.2))
    ax.set_xlim(0, 10.5)
    ax.set_ylim(0, 5)
    ax.axis("off")
    _box(ax, (1.4, 4.2), "modules (N)\nencoders θ, accelerometers,\ngyros: 7N numbers, 100 Hz")
    _box(ax, (1.4, 2.0), "commands\n$\\dot\\theta_{cmd}$ (optional)")
    _box(ax, (4.3, 4.2), "drop missing rows\nof z, h(x), R\n(lost packets, silent modules)")
    _box(ax, (7.3, 4.2), "outlier test: leave-one-out\nMahalanobis $d^{-s}$ (eq. 4.20),\n"
         "Woodbury (eq. 4.21)")  # fmt: skip
    _box(ax, (9.4, 2.6), "update\nEKF / UKF / SSUKF")
    _box(ax, (7.3, 1.0), "state $x = [a, q, \\omega, \\dot\\omega, \\theta, \\dot\\theta, "
         "\\ddot\\theta]$\n(body frame: head or virtual chassis)")  # fmt: skip
    _box(ax, (4.3, 1.0), "predict: process model\n(eqs. 4.4–4.12)")
    _box(ax, (4.3, 2.6), "predicted measurements h(x):\nforward kinematics W, V\n"
         "(eqs. 4.14–4.19)")  # fmt: skip
    _arrow(ax, (2.65, 4.2), (3.1, 4.2), "z")
    _arrow(ax, (5.55, 4.2), (5.9, 4.2))
    _arrow(ax, (8.7, 3.9), (9.3, 3.0), "sensors kept")
    _arrow(ax, (9.4, 2.2), (8.9, 1.35))
    _arrow(ax, (5.95, 1.0), (5.45, 1.0), "$x_{k-1}$")
    _arrow(ax, (4.3, 1.45), (4.3, 2.05), "$x_k^-$", offset=(0.3, 0.0))
    _arrow(ax, (5.8, 2.9), (6.9, 3.7), "h(x), S")
    _arrow(ax, (2.3, 1.8), (3.15, 1.15))
    ax.set_title(
        "The state estimator at each feedback: predict the state, predict the sensors from it, "
        "drop what is missing, set aside liars, update",
        fontsize=10,
    )
    return fig


def figure_gait_shapes():
    """Shapes of the library's gaits: top and side views over one cycle, in the chassis."""
    from .. import gaits
    from ..kinematics import SnakeKinematics, in_virtual_chassis, virtual_chassis_sequence

    plt = _plt()
    n = 16
    kin = SnakeKinematics(snake(n))
    names = ("slithering", "sidewinding", "rolling")
    fig, axes = plt.subplots(2, len(names), figsize=(12, 5.8))
    for col, name in enumerate(names):
        gait = gaits.get(name)
        period = gait.period if np.isfinite(gait.period) else 1.0
        t = np.linspace(0, period, 4, endpoint=False)
        q = gait.angles(t, n)
        B = np.array([kin.body_frames(qk) for qk in q])
        C = virtual_chassis_sequence(B[:, :, :3, 3])
        P = in_virtual_chassis(B, C)[:, :, :3, 3]
        for k in range(len(t)):
            colour = plt.cm.viridis(k / len(t))
            label = f"t = {t[k]:.2f} s"
            axes[0, col].plot(P[k, :, 0], P[k, :, 1], "-o", ms=2, color=colour, label=label)
            axes[1, col].plot(P[k, :, 0], P[k, :, 2], "-o", ms=2, color=colour)
        axes[0, col].set_title(f"{name}: top view (x–y)", fontsize=10)
        axes[1, col].set_title(f"{name}: side view (x–z)", fontsize=10)
        for row in range(2):
            axes[row, col].set_aspect("equal", adjustable="datalim")
            axes[row, col].grid(alpha=0.3)
            axes[row, col].set_xlabel("x of the chassis (m)")
        axes[0, col].set_ylabel("y (m)")
        axes[1, col].set_ylabel("z (m)")
        axes[0, col].legend(fontsize=7, loc="upper right")
    fig.suptitle(
        "Gait shapes over one cycle (16 modules, seen from the virtual chassis): lateral waves "
        "for slithering,\nlateral and dorsal for sidewinding; rolling holds one arc, still in "
        "the chassis, which rolls with it",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def figure_gait_equation():
    """The gait equation on 10 modules: the joint angles over a cycle, and the bends in each
    plane (the axis signs undone), for the SEA Snake's sidewinding."""
    from .. import gaits

    plt = _plt()
    n = 10
    gait = gaits.get("sidewinding")
    t = np.linspace(0.0, gait.period, 120)
    q = gait.angles(t, n)
    signs = gaits.axis_signs(n)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 3.8))
    image = left.imshow(
        q.T,
        aspect="auto",
        origin="lower",
        cmap="RdBu",
        extent=(0.0, gait.period, 0.5, n + 0.5),
        vmin=-0.55,
        vmax=0.55,
    )
    fig.colorbar(image, ax=left, label="joint angle θ_i (rad)")
    left.set(xlabel="time t (s)", ylabel="module i (1 = head)")
    left.set_title("θ_i: the axis signs flip every second joint of each plane", fontsize=10)
    for m, style in ((1, "-"), (3, "-"), (2, "--"), (4, "--")):
        plane = "dorsal" if m % 2 else "lateral"
        right.plot(t, signs[m - 1] * q[:, m - 1], style, label=f"module {m} ({plane})")
    right.set(xlabel="time t (s)", ylabel="bend φ_i = s_i θ_i (rad)")
    right.set_title("φ_i: each wave reaches the next module of its plane later", fontsize=10)
    right.legend(fontsize=8, ncol=2)
    right.grid(alpha=0.3)
    fig.suptitle(
        f"The gait equation: sidewinding on {n} modules (A_d {gait.dorsal.amplitude:g}, "
        f"A_l {gait.lateral.amplitude:g} rad, Ω {gait.lateral.spatial:g} rad/module, "
        f"ω {gait.lateral.temporal:.2f} rad/s, δ π/4)",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def figure_gait_parameters():
    """Sidewinding shapes on 10 modules, seen from above in the virtual chassis, as the
    amplitudes, the spatial frequency and the phase change (what Lab 7's sweep changes)."""
    from dataclasses import replace

    from .. import gaits
    from ..kinematics import SnakeKinematics, in_virtual_chassis, virtual_chassis

    plt = _plt()
    n = 10
    kin = SnakeKinematics(snake(n))
    base = gaits.get("sidewinding")

    def scaled(k):
        return replace(
            base,
            dorsal=replace(base.dorsal, amplitude=base.dorsal.amplitude * k),
            lateral=replace(base.lateral, amplitude=base.lateral.amplitude * k),
        )

    def spatial(w):
        return replace(
            base, dorsal=replace(base.dorsal, spatial=w), lateral=replace(base.lateral, spatial=w)
        )

    rows = {
        "amplitudes ×": [(k, scaled(k)) for k in (0.6, 1.0, 1.6)],
        "Ω (rad/module)": [(w, spatial(w)) for w in (0.4, 0.6, 0.8)],
        "δ (rad)": [(d, replace(base, phase=d)) for d in (np.pi / 8, np.pi / 4, np.pi / 2)],
    }
    fig, axes = plt.subplots(1, len(rows), figsize=(12, 3.9))
    for ax, (label, variants) in zip(axes, rows.items(), strict=True):
        for k, (value, gait) in enumerate(variants):
            B = kin.body_frames(gait.angles(0.0, n))
            P = in_virtual_chassis(B, virtual_chassis(B[:, :3, 3]))[:, :3, 3]
            colour = plt.cm.viridis(k / len(variants))
            ax.plot(P[:, 0], P[:, 1], "-o", ms=3, color=colour, label=f"{label} {value:.2f}")
            ax.plot(P[0, 0], P[0, 1], "s", color=colour, ms=6)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set(xlabel="x of the chassis (m)", ylabel="y (m)")
        ax.set_title(f"changing {label.split(' ')[0]}", fontsize=10)
        ax.legend(fontsize=7, loc="lower right")
        ax.grid(alpha=0.3)
    fig.suptitle(
        "Sidewinding on 10 modules at t = 0, seen from above in the virtual chassis (head "
        "square): larger amplitudes and a lower Ω make longer, wider waves",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


#: Every figure: its file name (without ``.png``) and the function that draws it.
def _arm_chain_points(kin, q):
    """An arm's joint centres and end effector (m), from its kinematics at angles q."""
    return np.vstack([kin.body_positions(q), kin.frame(q, "end_effector")[:3, 3]])


def figure_arm_manipulability():
    """The arm of four modules on a plate: velocity ellipsoids at three poses (unit joint
    speeds), and Yoshikawa's manipulability as joint 3 straightens the arm."""
    from ..description import arm
    from ..kinematics import SnakeKinematics

    plt = _plt()
    kin = SnakeKinematics(arm(4))
    poses = {
        "bent": [0.3, 0.6, 0.9, 0.5],
        "nearly straight": [0.3, 0.15, 0.1, 0.05],
        "straight (singular)": [0.3, 0.0, 0.0, 0.0],
    }
    fig = plt.figure(figsize=(11.5, 4.6))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 30), np.linspace(0, np.pi, 16))
    sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])
    everything = []
    for k, (label, q) in enumerate(poses.items()):
        points = np.vstack([[0.0, 0.0, 0.01], _arm_chain_points(kin, q)])
        J = kin.jacobian(q, "end_effector")[:3]
        U, s, _ = np.linalg.svd(J)
        w = float(np.prod(s))
        ax3.plot(*points.T, "o-", color=f"C{k}", label=f"{label}: w = {w * 1e6:.0f} cm³/rad³")
        shell = np.einsum("ij,jkl->ikl", U * (0.25 * s), sphere) + points[-1][:, None, None]
        ax3.plot_surface(*shell, color=f"C{k}", alpha=0.3, linewidth=0)
        everything += [points, shell.reshape(3, -1).T]
    _equal_3d(ax3, np.vstack(everything), pad=0.01)
    ax3.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)")
    ax3.set_title("Velocity ellipsoids (0.25 s of unit joint speeds):\nflat when the arm is "
                  "straight", fontsize=10)  # fmt: skip
    ax3.legend(fontsize=7, loc="upper left")
    ax = fig.add_subplot(1, 2, 2)
    sweep = np.linspace(-np.pi / 2, np.pi / 2, 121)
    w = [np.sqrt(max(np.linalg.det(J @ J.T), 0.0)) for J in
         (kin.jacobian([0.3, 0.6, a, 0.5], "end_effector")[:3] for a in sweep)]  # fmt: skip
    ax.plot(sweep, np.array(w) * 1e6)
    ax.set(xlabel="joint 3 angle θ3 (rad), the others (0.3, 0.6, ·, 0.5)",
           ylabel="manipulability w = √det(J_v J_vᵀ) (cm³/rad³)")  # fmt: skip
    ax.set_title("Manipulability along a sweep of joint 3", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def figure_arm_sag():
    """The pick-and-place arm held by position control alone: the springs deflect by
    τ_g / k and the cup sags; each spring's share of the sag is its deflection times its
    lever (J_v δ)."""
    import pinocchio as pin

    from ..description import suction_arm
    from ..kinematics import SnakeKinematics

    plt = _plt()
    robot = suction_arm(4)
    kin = SnakeKinematics(robot)
    model = pin.buildModelFromXML(robot.to_urdf())
    k = SEA_SNAKE_MODULE.spring_constant
    q = np.array([0.0, 0.3, -0.6, 0.4])
    tau = pin.computeGeneralizedGravity(model, model.createData(), q)
    sagged = q - tau / k  # the output turns by -δ, δ = τ / k
    J = kin.jacobian(q, "end_effector")[:3]
    fig, (side, bars) = plt.subplots(1, 2, figsize=(11.5, 4.2))
    for label, angles, style in (
        ("commanded", q, "o-"),
        ("sagged (×5)", q + 5 * (sagged - q), "o--"),
    ):
        p = _arm_chain_points(kin, angles)
        side.plot(p[:, 0], p[:, 2], style, label=label)
    side.add_patch(plt.Rectangle((-0.06, 0.0), 0.12, 0.13, color="0.8", label="pedestal"))
    side.set(xlabel="x (m)", ylabel="z (m)")
    side.set_aspect("equal", adjustable="datalim")
    side.set_title("Side view: the sag, drawn 5 times larger", fontsize=10)
    side.legend(fontsize=8)
    side.grid(alpha=0.3)
    shares = J * (-tau / k)  # column j: the cup's displacement from spring j
    names = [f"joint {j + 1}\nτ = {tau[j]:.2f} N·m" for j in range(len(q))]
    x = np.arange(len(q))
    bars.bar(x - 0.2, shares[2] * 1e3, 0.4, color="C3", label="vertical (z)")
    bars.bar(x + 0.2, shares[0] * 1e3, 0.4, color="C0", label="along x")
    bars.set_xticks(x, names)
    bars.axhline(0.0, color="k", lw=0.8)
    bars.set(ylabel="the cup's displacement (mm)")
    total = np.linalg.norm(shares.sum(axis=1)) * 1e3
    bars.set_title(f"Each spring's share, J_v (−τ/k) with k = {k:g} N·m/rad: {total:.1f} mm "
                   "in all", fontsize=10)  # fmt: skip
    bars.legend(fontsize=8)
    bars.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


FIGURES = {
    "module_frames": figure_module_frames,
    "virtual_chassis": figure_virtual_chassis,
    "sea_model": figure_sea_model,
    "control_strategies": figure_control_strategies,
    "estimator_flow": figure_estimator_flow,
    "gait_shapes": figure_gait_shapes,
    "gait_equation": figure_gait_equation,
    "gait_parameters": figure_gait_parameters,
    "arm_manipulability": figure_arm_manipulability,
    "arm_sag": figure_arm_sag,
}


def write_figures(directory, names=None, dpi: int = 100) -> list[Path]:
    """Draw the figures (all, or those in ``names``) and save them as ``DIR/<name>.png``.

    Examples
    --------
    >>> import tempfile
    >>> paths = write_figures(tempfile.mkdtemp(), names=["sea_model"])  # doctest: +SKIP
    """
    plt = _plt()
    names = list(FIGURES) if names is None else list(names)
    unknown = sorted(set(names) - set(FIGURES))
    if unknown:
        raise ValueError(f"unknown figure(s) {unknown}; known: {sorted(FIGURES)}")
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name in names:
        fig = FIGURES[name]()
        path = directory / f"{name}.png"
        # fixed metadata, so that a figure redrawn from the same models is the same file
        fig.savefig(path, dpi=dpi, metadata={"Software": None})
        plt.close(fig)
        written.append(path)
    return written
