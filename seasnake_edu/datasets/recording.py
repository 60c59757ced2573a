"""Motion-capture trials recorded from the simulated snake (all simulator calls live here).

A trial drives the simulated robot through hebi-py's API only (``Lookup``,
``GroupCommand``, ``get_next_feedback``), so the same loop records the real
robot; the ground truth (true joint angles, the head's motion-capture marker)
comes from the simulated robot object. Trials are cached on disk after the
first run (``$SEASNAKE_EDU_CACHE`` or ``~/.cache/seasnake_edu/trials``).

Examples
--------
>>> names = mocap_trial_names()
>>> "mixed" in names and "sidewinding_reversed" in names
True
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from .synthetic import _smooth_weights
from .trial import Trial, gait_trial_names, parse_gait_trial_name

FORMAT_VERSION = 2
"""Bumped when the recording changes, so stale cached trials are not reused (a change of the
simulated robot's model or parameters changes :func:`simulator_fingerprint` by itself)."""

_GAITS = (
    "slithering",
    "sidewinding",
    "sidewinding_reversed",
    "turn_in_place",
    "turn_in_place_reversed",
)
_SPEEDS = {"slow": 0.6, "": 1.0, "fast": 1.3}


def mocap_trial_names():
    """Names :func:`mocap_trial` knows: each gait at three speeds, and the mixed trials."""
    return gait_trial_names(_GAITS, _SPEEDS)


def _parse(name):
    return parse_gait_trial_name(name, _GAITS, _SPEEDS, mixed=_GAITS)


def simulator_fingerprint() -> str:
    """A short hash of what a recording depends on: the simulated snake's MuJoCo model, the
    drivetrain and IMU parameters and :data:`FORMAT_VERSION`; part of a cached trial's name."""
    import hashlib

    from ..description import snake
    from ..specs import SEA_SNAKE_IMU
    from ..specs.actuator import SEA_SNAKE_DRIVETRAIN

    text = "\n".join(
        (snake(16).to_mjcf(), repr(SEA_SNAKE_DRIVETRAIN), repr(SEA_SNAKE_IMU), str(FORMAT_VERSION))
    )
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def cache_dir() -> Path:
    """Where recorded trials are kept."""
    root = os.environ.get("SEASNAKE_EDU_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "seasnake_edu" / "trials"


def _scaled(gait, speed):
    return replace(
        gait,
        dorsal=replace(gait.dorsal, temporal=gait.dorsal.temporal * speed),
        lateral=replace(gait.lateral, temporal=gait.lateral.temporal * speed),
    )


class _Schedule:
    """Commanded joint angles and velocities: the gaits in turn, blended smoothly, ramped in."""

    def __init__(self, gait_names, speed, duration, ramp=1.0):
        from .. import gaits

        self.gaits = [_scaled(gaits.get(g), speed) for g in gait_names]
        self.segment = duration / len(self.gaits)
        self.ramp = ramp

    def __call__(self, t, n):
        ts = np.array([t, t + 1e-4])
        w = _smooth_weights(ts, self.gaits, self.segment)
        wdot = (w[1] - w[0]) / 1e-4
        angles = sum(w[0, k] * g.angles(t, n) for k, g in enumerate(self.gaits))
        vel = sum(
            w[0, k] * g.velocities(t, n) + wdot[k] * g.angles(t, n)
            for k, g in enumerate(self.gaits)
        )
        if self.ramp > 0 and t < self.ramp:  # start without a jolt
            s = t / self.ramp
            return s * angles, s * vel + angles / self.ramp
        return angles, vel


def record_trial(
    name, seed=0, duration=60.0, dt=0.02, n_modules=16, faults="typical", truth_log=None
):
    """Drive the simulated snake through a trial and record feedback, commands and truth.

    Parameters
    ----------
    name : str
        See :func:`mocap_trial_names`.
    seed : int
        Seeds the simulator (sensor noise, biases, lost packets).
    duration, dt : float
        Trial length and feedback period (s).
    faults : str or None
        The simulator's faults (``"typical"``: about 5 % lost packets, as the
        report's robot).
    truth_log : list, optional
        If given, the simulator's whole ground truth of every sample
        (:class:`seasnake_edu.sim.robot.Truth`: every module's body frame, the true
        joint rates, the noise-free IMU readings...) is appended to it, for fitting
        the estimator's noise to the simulator (not cached).
    """
    import seasnake_edu.sim as hebi

    gait_names, speed = _parse(name)
    if not (duration > 0 and dt > 0 and dt <= duration):
        raise ValueError(f"need 0 < dt <= duration, got dt={dt!r}, duration={duration!r}")
    schedule = _Schedule(gait_names, speed, duration)
    robot = hebi.start(n_modules=n_modules, seed=seed, faults=faults, feedback_frequency=1.0 / dt)
    try:
        group = hebi.Lookup().get_group_from_family("SEA-Snake")
        n = group.size
        cmd = hebi.GroupCommand(n)
        steps = int(round(duration / dt))
        rec = {k: np.empty((steps, n)) for k in ("position", "cmd_pos", "cmd_vel", "theta")}
        acc = np.empty((steps, n, 3))
        gyro = np.empty((steps, n, 3))
        head = np.empty((steps, 4))
        time = np.empty(steps)
        fbk = group.get_next_feedback()
        t_start = float(np.nanmax(fbk.hardware_receive_time))
        t = 0.0
        for k in range(steps):
            angles, vel = schedule(t, n)
            cmd.position = angles
            cmd.velocity = vel
            group.send_command(cmd)
            fbk = group.get_next_feedback(reuse_fbk=fbk)
            if fbk is None:
                raise RuntimeError("the simulated group stopped sending feedback")
            stamp = np.asarray(fbk.hardware_receive_time, dtype=float)
            t = (float(np.nanmax(stamp)) - t_start) if np.any(np.isfinite(stamp)) else t + dt
            truth = robot.truth()
            if truth_log is not None:
                truth_log.append(truth)
            time[k] = t
            rec["position"][k] = fbk.position
            acc[k] = fbk.accelerometer
            gyro[k] = fbk.gyro
            rec["cmd_pos"][k] = angles
            rec["cmd_vel"][k] = vel
            rec["theta"][k] = truth.joint_angles
            head[k] = truth.head_orientation
    finally:
        robot.close()
    return Trial(
        name=name,
        dt=float(dt),
        time=time,
        position=rec["position"],
        accelerometer=acc,
        gyro=gyro,
        commanded_position=rec["cmd_pos"],
        commanded_velocity=rec["cmd_vel"],
        true_joint_angles=rec["theta"],
        true_head_orientation=head,
        source="simulator",
        info={
            "gaits": gait_names,
            "speed": speed,
            "seed": seed,
            "faults": str(faults),
            "format": FORMAT_VERSION,
        },
    )


def mocap_trial(name, seed=0, duration=60.0, dt=0.02, refresh=False) -> Trial:
    """A seeded motion-capture trial from the simulator, cached on disk after the first run.

    Parameters
    ----------
    name : str
        A gait (``"slithering"``, ``"sidewinding"``, ``"sidewinding_reversed"``,
        ``"turn_in_place"``, ``"turn_in_place_reversed"``), optionally with
        ``"_slow"`` or ``"_fast"``; or ``"mixed"`` / ``"mixed_fast"``, all five
        in turn as in the report's trials (Fig. 4.4).
    seed : int
    duration, dt : float
        Length (s, the report's trials are about a minute) and feedback period.
    refresh : bool
        Record again even if a cached copy exists.

    Returns
    -------
    Trial
        With ``time``, ``dt``, ``position``, ``accelerometer``, ``gyro``,
        ``commanded_velocity``, ``true_joint_angles`` and ``true_head_orientation``.
    """
    _parse(name)  # unknown names fail before anything is simulated
    stem = f"{name}_seed{seed}_{duration:g}s_{1 / dt:g}Hz_{simulator_fingerprint()}"
    path = cache_dir() / f"{stem}.npz"
    if path.exists() and not refresh:
        try:
            return Trial.load(path)
        except (OSError, ValueError, KeyError):
            pass  # a damaged cache file is recorded again
    trial = record_trial(name, seed=seed, duration=duration, dt=dt)
    tmp = path.with_suffix(".tmp.npz")
    trial.save(tmp)
    tmp.replace(path)
    return trial
