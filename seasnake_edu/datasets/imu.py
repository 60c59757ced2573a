"""One module's IMU, tilted by hand: a small trial for a first Kalman filter.

A single SEA module is held and rocked about its roll and pitch axes (a few
tenths of a radian, at a fraction of a hertz to about one hertz) with a little
heading change and a little hand shake. Its accelerometer reads the specific
force ``Rᵀ(p̈ − g)`` and its gyro the body angular velocity, both in the module's
axes, with white noise, per-axis biases (the gyro's drifting as a random walk)
and lost data. The truth is the module's roll and pitch (``R = Rz(yaw) Ry(pitch)
Rx(roll)``, as :func:`~seasnake_edu.estimation.quaternion.euler_zyx`).

The motion is smooth and seeded: a sum of three sines per angle with random
amplitudes, frequencies and phases. Roll and pitch stay within ±31° (the default
``amplitude``), so
that a filter whose model takes the gyro's x and y readings as the rates of roll
and pitch (small angles, little yaw) is a fair approximation: that is the linear
model of the lab. Noise levels are those of :class:`~seasnake_edu.datasets.SensorNoise`
(assumptions, of the order of MEMS IMUs).

Examples
--------
>>> trial = tilt_trial(seed=1, duration=2.0)
>>> trial.accelerometer.shape, trial.n_steps, round(trial.dt, 3)
((100, 3), 100, 0.02)
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..estimation import quaternion as quat
from ..estimation.chain import angular_rate
from .synthetic import GRAVITY, SensorNoise, _rot


@dataclass(frozen=True)
class ImuTrial:
    """One module's IMU readings and its true tilt.

    Attributes
    ----------
    name : str
    dt : float
        Sample period, s.
    time : (T,) array
    accelerometer, gyro : (T, 3) arrays
        m/s² and rad/s in the module's axes; NaN where a reading was lost.
    true_roll, true_pitch : (T,) arrays
        rad.
    true_orientation : (T, 4) array
        w-x-y-z, world frame.
    true_gyro_bias : (T, 3) array
        rad/s.
    info : dict
        How the trial was made.
    """

    name: str
    dt: float
    time: np.ndarray
    accelerometer: np.ndarray
    gyro: np.ndarray
    true_roll: np.ndarray
    true_pitch: np.ndarray
    true_orientation: np.ndarray
    true_gyro_bias: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        return self.time.shape[0]

    def head(self, seconds: float) -> ImuTrial:
        """The first ``seconds`` of the trial."""
        k = max(1, int(round(seconds / self.dt)))
        arrays = ("time", "accelerometer", "gyro", "true_roll", "true_pitch")
        arrays += ("true_orientation", "true_gyro_bias")
        return replace(self, **{a: getattr(self, a)[:k] for a in arrays})

    def with_lost_packets(self, fraction: float, seed: int = 0) -> ImuTrial:
        """Whole samples (accelerometer and gyro together) lost with probability ``fraction``."""
        if not 0.0 <= fraction <= 1.0:
            raise ValueError(f"fraction must be in [0, 1], got {fraction!r}")
        lost = np.random.default_rng([seed, 2]).random(self.n_steps) < fraction
        acc, gyr = self.accelerometer.copy(), self.gyro.copy()
        acc[lost] = np.nan
        gyr[lost] = np.nan
        return replace(self, accelerometer=acc, gyro=gyr, info=dict(self.info, lost=fraction))

    def with_lost_readings(self, fraction: float, seed: int = 0) -> ImuTrial:
        """Each sensor's reading (accelerometer or gyro, all three axes) lost on its own with
        probability ``fraction``: a sample may carry one sensor without the other."""
        if not 0.0 <= fraction <= 1.0:
            raise ValueError(f"fraction must be in [0, 1], got {fraction!r}")
        rng = np.random.default_rng([seed, 3])
        acc, gyr = self.accelerometer.copy(), self.gyro.copy()
        acc[rng.random(self.n_steps) < fraction] = np.nan
        gyr[rng.random(self.n_steps) < fraction] = np.nan
        info = dict(self.info, lost_readings=fraction)
        return replace(self, accelerometer=acc, gyro=gyr, info=info)


class _Motion:
    """Roll, pitch, yaw and position of the module as smooth functions of time."""

    def __init__(self, rng, amplitude, shake):
        # Three sines per angle: amplitudes (rad), frequencies (Hz), phases.
        self.amp = rng.uniform(0.25, 0.6, (3, 3)) * np.array([[1.0], [1.0], [0.25]]) * amplitude
        self.freq = rng.uniform(0.08, 0.8, (3, 3))
        self.phase = rng.uniform(0, 2 * np.pi, (3, 3))
        self.shake_amp = shake * rng.uniform(0.5, 1.0, (3, 2))  # m
        self.shake_freq = rng.uniform(0.4, 1.2, (3, 2))
        self.shake_phase = rng.uniform(0, 2 * np.pi, (3, 2))
        self.yaw0 = rng.uniform(-np.pi, np.pi)

    def angles(self, t):
        t = np.asarray(t, dtype=float)[..., None, None]
        a = (self.amp * np.sin(2 * np.pi * self.freq * t + self.phase)).sum(axis=-1)
        a[..., 2] += self.yaw0
        return a  # (..., 3): roll, pitch, yaw

    def rotation(self, t):
        roll, pitch, yaw = np.moveaxis(self.angles(t), -1, 0)
        return _rot(2, yaw) @ _rot(1, pitch) @ _rot(0, roll)

    def position(self, t):
        t = np.asarray(t, dtype=float)[..., None, None]
        w = 2 * np.pi * self.shake_freq
        return (self.shake_amp * np.sin(w * t + self.shake_phase)).sum(axis=-1)

    def acceleration(self, t):
        t = np.asarray(t, dtype=float)[..., None, None]
        w = 2 * np.pi * self.shake_freq
        return (-self.shake_amp * w**2 * np.sin(w * t + self.shake_phase)).sum(axis=-1)


def tilt_trial(
    seed=0,
    duration=20.0,
    dt=0.02,
    amplitude=0.3,
    shake=0.004,
    noise=None,
    packet_loss=0.0,
    name=None,
) -> ImuTrial:
    """A seeded trial of one module rocked by hand, with its IMU readings and true tilt.

    Parameters
    ----------
    seed : int
        Seeds the motion and the sensor errors.
    duration, dt : float
        Length and sample period, s.
    amplitude : float
        Scale of the roll and pitch motion (rad; each angle is three sines of
        0.25–0.6 times this, so at most 1.8 times it; yaw a quarter of that).
    shake : float
        Amplitude of the hand's shake (m, per axis): linear acceleration that the
        accelerometer reads on top of gravity.
    noise : SensorNoise, optional
        Sensor noise and biases (its ``packet_loss`` is not used here).
    packet_loss : float
        Share of samples lost whole (both sensors NaN).
    name : str, optional

    Returns
    -------
    ImuTrial

    Examples
    --------
    >>> import numpy as np
    >>> trial = tilt_trial(seed=2, duration=5.0, packet_loss=0.1)
    >>> float(np.nanmean(np.linalg.norm(trial.accelerometer, axis=1))) > 9.5  # gravity
    True
    >>> 0.05 < float(np.isnan(trial.gyro[:, 0]).mean()) < 0.15
    True
    """
    if not (duration > 0 and dt > 0 and dt <= duration):
        raise ValueError(f"need 0 < dt <= duration, got dt={dt!r}, duration={duration!r}")
    if not (np.isfinite(amplitude) and 0 <= amplitude <= 0.6):
        raise ValueError(f"amplitude must be in [0, 0.6] rad, got {amplitude!r}")
    if not (np.isfinite(shake) and shake >= 0):
        raise ValueError(f"shake must be >= 0 m, got {shake!r}")
    noise = SensorNoise() if noise is None else noise
    rng = np.random.default_rng([seed, 7])
    motion = _Motion(rng, amplitude, shake)
    t = np.arange(int(round(duration / dt))) * dt
    h = 1e-4
    R = motion.rotation(t)
    gyro_true = angular_rate(motion.rotation(t - h), motion.rotation(t + h), 2 * h)
    acc_true = np.einsum("tji,tj->ti", R, motion.acceleration(t) - GRAVITY)
    T = len(t)
    acc = (
        acc_true
        + noise.accelerometer_bias_std * rng.normal(size=(1, 3))
        + noise.accelerometer_std * rng.normal(size=(T, 3))
    )
    bias = noise.gyro_bias_std * rng.normal(size=(1, 3)) + np.cumsum(
        noise.gyro_bias_walk * np.sqrt(dt) * rng.normal(size=(T, 3)), axis=0
    )
    gyro = gyro_true + bias + noise.gyro_std * rng.normal(size=(T, 3))
    angles = motion.angles(t)
    trial = ImuTrial(
        name=name or f"tilt_seed{seed}",
        dt=float(dt),
        time=t,
        accelerometer=acc,
        gyro=gyro,
        true_roll=angles[:, 0],
        true_pitch=angles[:, 1],
        true_orientation=quat.from_rotation_matrix(R),
        true_gyro_bias=bias,
        info={"seed": seed, "amplitude": amplitude, "shake": shake, "noise": noise.__dict__},
    )
    return trial.with_lost_packets(packet_loss, seed) if packet_loss > 0 else trial
