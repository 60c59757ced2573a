"""The SEA module's actuator: spring, motor and gear, firmware PID with HEBI's gain semantics,
control strategies, thermal model, and a single-module test stand.

- :class:`PID` — one firmware loop with every HEBI gain (:mod:`.pid` gives the rules).
- :class:`ActuatorBank` — N modules' electronics, sensors and firmware, vectorised, coupled
  to a physics engine that integrates two hinges per module whose parameters come from
  :func:`mujoco_joint_params` (motor side, then the rubber spring); :class:`MujocoCoupling`
  does that coupling for the named hinges of a MuJoCo model. A bank's 1 kHz step (firmware
  tick, motor electrics, hysteresis, thermal models) and its feedback run in the numba-compiled
  :mod:`.kernel` (a few µs per tick; compiled once and cached on disk, ~6 s the first time);
  the numpy code in :mod:`.bank` and :mod:`.pid` is the readable reference and gives the same
  results bit for bit. Without numba the bank warns and runs the numpy code (about ten times
  slower per tick); ``ActuatorBank(..., compiled=False)`` chooses it explicitly.
- :mod:`.spring` — the rubber's hysteresis (standard linear solid) and spring calibration
  (:func:`fit_spring_constant`, :class:`OnlineSpringEstimator`).
- :mod:`.thermal` — the two-node winding/housing model and the current derating.
- :class:`TestStand` — one module on a bench in MuJoCo behind ``seasnake_edu.sim.Group``;
  :mod:`.experiments` runs the report's position step (Fig. B.9) and repeated stalls
  (Fig. B.10) on it.
- :mod:`.loop` — your own controller in the loop through hebi-py's API
  (:func:`run_controller`, at the group's feedback rate, up to every 1 ms firmware tick on the
  stand; :func:`pid_controller`), and what to measure of a response (:func:`step_metrics`,
  :func:`oscillation`).

Examples
--------
>>> from seasnake_edu.actuator import PID, mujoco_joint_params
>>> PID(kp=1.0).update(target=0.5, measured=0.0)
0.5
"""

from .bank import ActuatorBank, mujoco_joint_params
from .coupling import MujocoCoupling
from .loop import oscillation, pid_controller, run_controller, step_metrics
from .pid import DEFAULT_GAINS, GAIN_FIELDS, PID, pid_step, validate_gains
from .spring import OnlineSpringEstimator, fit_spring_constant, maxwell_update, sls_torque
from .stand import LOADS, TestStand
from .thermal import TwoNodeThermal, current_limit, winding_resistance

__all__ = [
    "ActuatorBank",
    "mujoco_joint_params",
    "MujocoCoupling",
    "PID",
    "pid_step",
    "validate_gains",
    "GAIN_FIELDS",
    "DEFAULT_GAINS",
    "TestStand",
    "OnlineSpringEstimator",
    "fit_spring_constant",
    "maxwell_update",
    "sls_torque",
    "LOADS",
    "run_controller",
    "pid_controller",
    "step_metrics",
    "oscillation",
    "TwoNodeThermal",
    "current_limit",
    "winding_resistance",
]
