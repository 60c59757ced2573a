"""Inertial sensors of the SEA Snake module (3-axis accelerometer and gyro).

The report describes the module's IMU as "a single chip solution with 3-axis
gyro, 3-axis accelerometer, and 3-axis magnetometer" (section B.2.4 of the
report): an InvenSense MPU-9150/9250-class part. Noise densities and
tolerances are from the MPU-9250 product specification (PS-MPU-9250A-01,
rev. 1.1, tables 1-3); per-sample noise is density x sqrt(bandwidth) of the
chip's digital low-pass filter.

Examples
--------
>>> from seasnake_edu.specs import SEA_SNAKE_IMU
>>> round(SEA_SNAKE_IMU.gyro_noise_std, 4)  # rad/s per sample
0.0017
"""

import math
from dataclasses import dataclass

from ._sourced import sourced

MPU9250 = "InvenSense MPU-9250 product specification PS-MPU-9250A-01 rev. 1.1"
G = 9.80665


@dataclass(frozen=True)
class ImuSpec:
    """Noise, bias and drift of a module's MEMS accelerometer and gyro (SI units)."""

    accel_noise_density: float = sourced(
        300e-6 * G, f"{MPU9250}, table 2: accelerometer noise power spectral density 300 µg/√Hz"
    )
    gyro_noise_density: float = sourced(
        math.radians(0.01), f"{MPU9250}, table 1: gyro rate noise spectral density 0.01 °/s/√Hz"
    )
    bandwidth: float = sourced(
        92.0, f"{MPU9250}, register 26 (DLPF_CFG = 2: 92 Hz gyro bandwidth), used for both sensors"
    )
    accel_bias_std: float = sourced(
        0.060 * G / 3,
        f"{MPU9250}, table 2: zero-g initial tolerance ±60 mg, taken as 3σ",
    )
    gyro_bias_std: float = sourced(
        math.radians(0.5),
        f"assumption: residual of a stationary zero-rate calibration, a tenth of the "
        f"±5 °/s initial tolerance of {MPU9250}, table 1",
    )
    gyro_bias_random_walk: float = sourced(
        math.radians(0.01),
        "assumption: gyro bias random walk 0.01 °/s/√s (consumer MEMS gyros drift by "
        "tenths of °/s over minutes; the datasheet gives no figure)",
    )
    accel_range: float = sourced(16 * G, f"{MPU9250}, table 2: largest full scale ±16 g")
    gyro_range: float = sourced(
        math.radians(2000), f"{MPU9250}, table 1: largest full scale ±2000 °/s"
    )

    def __post_init__(self):
        for name in (
            "accel_noise_density",
            "gyro_noise_density",
            "bandwidth",
            "accel_bias_std",
            "gyro_bias_std",
            "gyro_bias_random_walk",
            "accel_range",
            "gyro_range",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"ImuSpec.{name} must be a finite number >= 0, got {value}")

    @property
    def accel_noise_std(self) -> float:
        """Accelerometer white noise per sample (m/s²)."""
        return self.accel_noise_density * math.sqrt(self.bandwidth)

    @property
    def gyro_noise_std(self) -> float:
        """Gyro white noise per sample (rad/s)."""
        return self.gyro_noise_density * math.sqrt(self.bandwidth)


SEA_SNAKE_IMU = ImuSpec()
