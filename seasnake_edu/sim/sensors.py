"""The modules' MEMS inertial sensors: noise, bias and gyro bias drift on true readings.

True readings come from MuJoCo's ``accelerometer`` and ``gyro`` sensors at
each module's IMU site (its body frame): the accelerometer reads *specific
force* (acceleration minus gravity) in module axes, so a module at rest reads
+9.81 m/s² along its upward axis; the gyro reads angular velocity in module
axes.
"""

from __future__ import annotations

import numpy as np

from ..specs import SEA_SNAKE_IMU, ImuSpec


class ImuModel:
    """Noise, constant bias and random-walk gyro bias of ``n_modules`` IMUs.

    Parameters
    ----------
    n_modules : int
    spec : ImuSpec
        Densities, tolerances and drift (:data:`seasnake_edu.specs.SEA_SNAKE_IMU`).
    rng : numpy.random.Generator
    noise : bool
        ``False`` makes the model an identity (no noise, bias nor drift): the
        readings are MuJoCo's true ones, for tests against the kinematics.

    Examples
    --------
    >>> import numpy as np
    >>> imu = ImuModel(2, rng=np.random.default_rng(0), noise=False)
    >>> acc, gyro = imu.measure(np.array([[0, 0, 9.81]] * 2), np.zeros((2, 3)), dt=0.01)
    >>> acc[0].tolist()
    [0.0, 0.0, 9.81]
    """

    def __init__(self, n_modules: int, spec: ImuSpec = SEA_SNAKE_IMU, rng=None, noise: bool = True):
        self.n = int(n_modules)
        self.spec = spec
        self.noise = bool(noise)
        self.rng = np.random.default_rng(0) if rng is None else rng
        if self.noise:
            self.accel_bias = self.rng.normal(0.0, spec.accel_bias_std, (self.n, 3))
            self.gyro_bias = self.rng.normal(0.0, spec.gyro_bias_std, (self.n, 3))
        else:
            self.accel_bias = np.zeros((self.n, 3))
            self.gyro_bias = np.zeros((self.n, 3))

    def measure(self, accel_true: np.ndarray, gyro_true: np.ndarray, dt: float):
        """Readings from true specific force and angular rate, ``dt`` s after the last sample.

        The gyro bias takes a random-walk step of std ``gyro_bias_random_walk·√dt``;
        both sensors saturate at their full scale, as the chip does.
        """
        if not self.noise:
            return accel_true.copy(), gyro_true.copy()
        s = self.spec
        # one block of standard normals, the same stream as three draws of rng.normal: the
        # bias walk (when time has passed), then the accelerometer's noise, then the gyro's
        z = self.rng.standard_normal((3 if dt > 0 else 2, self.n, 3))
        if dt > 0:
            z[0] *= s.gyro_bias_random_walk * np.sqrt(dt)
            self.gyro_bias += z[0]
        acc = accel_true + self.accel_bias
        acc += s.accel_noise_std * z[-2]
        gyro = gyro_true + self.gyro_bias
        gyro += s.gyro_noise_std * z[-1]
        # np.clip's result, without its Python wrapper (NaN passes through both the same)
        np.minimum(np.maximum(acc, -s.accel_range, out=acc), s.accel_range, out=acc)
        np.minimum(np.maximum(gyro, -s.gyro_range, out=gyro), s.gyro_range, out=gyro)
        return acc, gyro

    def reset(self, mask: np.ndarray):
        """A module reboot: its gyro is re-zeroed (a fresh calibration residual)."""
        mask = np.asarray(mask, dtype=bool)
        if self.noise and mask.any():
            self.gyro_bias[mask] = self.rng.normal(
                0.0, self.spec.gyro_bias_std, (int(mask.sum()), 3)
            )
