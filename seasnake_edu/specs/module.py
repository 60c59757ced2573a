"""Mechanical parameters of the SEA Snake module and its head and tail.

Values are from Table B.1 of the report (``REPORT``), from the public
kinematics of the robot, or marked as assumptions.
"""

import math
from dataclasses import dataclass

from ._sourced import sourced

REPORT = "Table B.1 of the report"
PUBLIC_KINEMATICS = (
    "biorobotics/ReUSnakeStateEstimation SnakeKinematics.cpp and sea_snake.urdf.xacro "
    "(1.075 in = 0.0273 m, 1.441 in = 0.0366 m)"
)


@dataclass(frozen=True)
class ModuleSpec:
    """A one-degree-of-freedom SEA module: a cylinder with its joint across it.

    The joint axis sits ``input_to_joint`` behind the input face and
    ``joint_to_output`` before the output face; their sum is the module's length.
    """

    type: str = sourced("SEA", "name of this module type (used by Assembly)")
    diameter: float = sourced(0.051, f"{REPORT} (diameter: 5.1 cm)")
    length: float = sourced(0.0639, f"{REPORT} (module: 6.4 cm); {PUBLIC_KINEMATICS}")
    mass: float = sourced(0.205, f"{REPORT} (module: 205 g)")
    input_to_joint: float = sourced(0.0273, PUBLIC_KINEMATICS)
    joint_to_output: float = sourced(0.0366, PUBLIC_KINEMATICS)
    joint_limit: float = sourced(math.pi / 2, "Fig. B.1 of the report (±90°)")
    max_torque: float = sourced(7.0, f"{REPORT} (max torque: 7 N·m)")
    max_speed: float = sourced(33 * 2 * math.pi / 60, f"{REPORT} (max speed: 33 RPM)")
    gear_ratio: float = sourced(349.0, "section B.1.1 of the report (349:1)")
    spring_constant: float = sourced(12.0, "section B.1.4 of the report (12 N·m/rad)")
    max_deflection: float = sourced(0.6, "section B.1.4 of the report (≈0.6 rad)")
    bus_voltage: float = sourced(48.0, f"{REPORT} (power: 48 V)")
    resting_current: float = sourced(0.040, f"{REPORT} (current, resting: 40 mA)")
    max_current: float = sourced(
        0.600,
        f"{REPORT} (current, max: 600 mA; listed under Power with the 48 V bus, read as "
        "the module's draw from the bus; the winding's limit is ThermalSpec.max_current)",
    )
    input_mass_fraction: float = sourced(
        0.4273,
        "assumption: mass split between the input side and the output side of the "
        "joint in proportion to their lengths (0.0273 / 0.0639)",
    )

    def __post_init__(self):
        for name in ("diameter", "length", "mass", "input_to_joint", "joint_to_output"):
            if not getattr(self, name) > 0:
                raise ValueError(f"ModuleSpec.{name} must be positive, got {getattr(self, name)}")
        if abs(self.input_to_joint + self.joint_to_output - self.length) > 1e-9:
            raise ValueError(
                "ModuleSpec.length must equal input_to_joint + joint_to_output "
                f"({self.input_to_joint} + {self.joint_to_output} != {self.length})"
            )
        if not 0 < self.input_mass_fraction < 1:
            raise ValueError("ModuleSpec.input_mass_fraction must lie in (0, 1)")

    @property
    def max_speed_rpm(self) -> float:
        return self.max_speed * 60 / (2 * math.pi)


# Head and tail: Table B.1 gives the 16-module robot as 1.174 m and 3.657 kg,
# so head + tail = 1.174 - 16 x 0.0639 = 0.1516 m and 3.657 - 16 x 0.205 = 0.377 kg.
_END_LENGTH = (1.174 - 16 * 0.0639) / 2
_END_MASS = (3.657 - 16 * 0.205) / 2
_END_SOURCE = (
    f"{REPORT}: full robot minus 16 modules (1.174 m - 16 x 0.0639 m; 3.657 kg - 16 x 0.205 kg), "
    "assumption: split equally between head and tail"
)


@dataclass(frozen=True)
class EndSpec:
    """A passive end piece (head or tail): a cylinder fixed to the chain."""

    type: str = sourced("head", "name of this end type (head or tail)")
    diameter: float = sourced(0.051, f"{REPORT} (same diameter as a module)")
    length: float = sourced(_END_LENGTH, _END_SOURCE)
    mass: float = sourced(_END_MASS, _END_SOURCE)

    def __post_init__(self):
        for name in ("diameter", "length", "mass"):
            if not getattr(self, name) > 0:
                raise ValueError(f"EndSpec.{name} must be positive, got {getattr(self, name)}")


@dataclass(frozen=True)
class JointLimits:
    """Position, velocity and effort limits of a module's joint (URDF ``<limit>``)."""

    lower: float = sourced(-math.pi / 2, "Fig. B.1 of the report (±90°)")
    upper: float = sourced(math.pi / 2, "Fig. B.1 of the report (±90°)")
    velocity: float = sourced(33 * 2 * math.pi / 60, f"{REPORT} (max speed: 33 RPM)")
    effort: float = sourced(7.0, f"{REPORT} (max torque: 7 N·m)")

    @classmethod
    def of(cls, module: ModuleSpec) -> "JointLimits":
        return cls(-module.joint_limit, module.joint_limit, module.max_speed, module.max_torque)


SEA_SNAKE_MODULE = ModuleSpec()
SEA_SNAKE_HEAD = EndSpec(type="head")
SEA_SNAKE_TAIL = EndSpec(type="tail")
SEA_SNAKE_JOINT_LIMITS = JointLimits()
