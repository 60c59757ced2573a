"""Lab 4 submissions built from the solved notebook: each appends one cell, as a student who
got one thing wrong would have written it. (name, code, expected points per question)."""

from __future__ import annotations

FULL = {"q1": 3, "q2": 3, "q3": 2, "q4": 3, "q5": 4, "q6": 2}

# the solution's PID without the dead zone (everything else right)
NO_DEAD_ZONE = """
def pid_update(gains, state, target, measured, dt=TICK):
    g = {**GAIN_DEFAULTS, **gains}
    ticks = dt / TICK
    r = np.asarray(target, dtype=float)
    e = r - np.asarray(measured, dtype=float)
    if state is None:
        integral, e_prev = np.zeros_like(e), np.full_like(e, np.nan)
    else:
        integral, e_prev = (np.asarray(s, dtype=float) for s in state)
    de = np.where(np.isnan(e_prev), 0.0, e - e_prev)
    rest = g["kp"] * e + g["kd"] / ticks * de + g["feed_forward"] * r + g["punch"] * np.sign(e)
    integral = np.clip(integral + g["ki"] * ticks * e, -g["i_clamp"], g["i_clamp"])
    low = np.minimum(g["min_output"] - rest, 0.0)
    high = np.maximum(g["max_output"] - rest, 0.0)
    integral = np.clip(integral, low, high)
    return np.clip(rest + integral, g["min_output"], g["max_output"]), (integral, e)
"""

# the solution's PID with the integral clamp but without the anti-windup rule
NO_ANTI_WINDUP = """
def pid_update(gains, state, target, measured, dt=TICK):
    g = {**GAIN_DEFAULTS, **gains}
    ticks = dt / TICK
    r = np.asarray(target, dtype=float)
    e = r - np.asarray(measured, dtype=float)
    e = np.where(np.abs(e) > g["dead_zone"], e, 0.0)
    if state is None:
        integral, e_prev = np.zeros_like(e), np.full_like(e, np.nan)
    else:
        integral, e_prev = (np.asarray(s, dtype=float) for s in state)
    de = np.where(np.isnan(e_prev), 0.0, e - e_prev)
    rest = g["kp"] * e + g["kd"] / ticks * de + g["feed_forward"] * r + g["punch"] * np.sign(e)
    integral = np.clip(integral + g["ki"] * ticks * e, -g["i_clamp"], g["i_clamp"])
    return np.clip(rest + integral, g["min_output"], g["max_output"]), (integral, e)
"""

# the library's PID behind the lab's signature, its state kept as plain numbers
LIBRARY = """
from seasnake_edu.actuator import PID as _LibraryPID

def pid_update(gains, state, target, measured, dt=TICK):
    target = np.asarray(target, dtype=float)
    pid = _LibraryPID(shape=target.shape, **{**GAIN_DEFAULTS, **gains})
    if state is not None:
        s = np.asarray(state, dtype=float).reshape((5,) + (target.shape or (1,)))
        pid._integral, pid._target, pid._error, pid._measured, pid._output = s
    out = pid.update(target, measured, dt)
    state = np.array([pid._integral, pid._target, pid._error, pid._measured, pid._output])
    return out, state
"""

CASES = [
    ("no_dead_zone", NO_DEAD_ZONE, {**FULL, "q2": 0}),
    ("no_anti_windup", NO_ANTI_WINDUP, {**FULL, "q4": 0}),
    # the taught questions get nothing; Q5 (tuning) and Q6 may use the library
    ("library_pid", LIBRARY, {**FULL, "q1": 0, "q2": 0, "q3": 0, "q4": 0}),
]
