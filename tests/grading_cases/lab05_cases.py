"""Lab 5 submissions built from the solved notebook: each appends one cell, as a student who
got one thing wrong would have written it. (name, code, expected points per question)."""

from __future__ import annotations

FULL = {"q1": 3, "q2": 5, "q3": 3, "q4": 4, "q5": 3}

# one node too few: the winding is fitted as if it lost its heat straight to the room (the
# housing's temperature left out of its equation), so R_wh comes out as about R_wh + R_ha
SINGLE_NODE_FIT = """
def fit_two_node(time, winding, housing, power, ambient):
    t, w, h, p = (np.asarray(x, dtype=float) for x in (time, winding, housing, power))
    dt = np.diff(t)

    def mean(x):
        return 0.5 * (x[1:] + x[:-1])

    use = np.isfinite(dt + np.diff(w) + np.diff(h) + mean(p)) & (dt > 0)
    rows = np.column_stack([mean(p), -(mean(w) - ambient)])[use]
    (inv_cw, inv_cw_rwh), *_ = np.linalg.lstsq(rows, (np.diff(w) / dt)[use], rcond=None)
    c_w, r_wh = 1.0 / inv_cw, inv_cw / inv_cw_rwh
    rows = np.column_stack([mean(w) - mean(h), -(mean(h) - ambient)])[use]
    (inv_ch_rwh, inv_ch_rha), *_ = np.linalg.lstsq(rows, (np.diff(h) / dt)[use], rcond=None)
    c_h = 1.0 / (inv_ch_rwh * r_wh)
    r_ha = 1.0 / (inv_ch_rha * c_h)
    return {"r_wh": r_wh, "r_ha": r_ha, "c_w": c_w, "c_h": c_h,
            "tau_w": c_w * r_wh, "tau_h": c_h * r_ha}
"""

# the derating read the wrong way round: the share of the span already heated through, so
# the current limit rises as the winding heats
INVERTED_DERATING = """
def derated_current(winding_temperature, start=DERATING_START, limit=WINDING_LIMIT,
                    max_current=MAX_CURRENT):
    share = (np.asarray(winding_temperature, dtype=float) - start) / (limit - start)
    return max_current * np.clip(share, 0.0, 1.0)
"""

# the library's thermal model stepped until the winding gets there, and the firmware's own
# derating behind the lab's signature
LIBRARY = """
from seasnake_edu.actuator.thermal import TwoNodeThermal as _Model, current_limit as _limit
from seasnake_edu.specs.actuator import MotorSpec as _Motor, ThermalSpec as _Thermal

def hold_time(current, params, temperature=DERATING_START):
    p = params
    thermal = _Thermal(winding_to_housing=p["r_wh"], housing_to_ambient=p["r_ha"],
                       winding_capacitance=p["c_w"], housing_capacitance=p["c_h"],
                       ambient=p["ambient"])
    motor = _Motor(resistance=p["r25"], resistance_temperature_coefficient=p["alpha"])
    model, t, dt = _Model(1, thermal, motor), 0.0, 1e-3
    while model.winding[0] < temperature:
        model.step(np.array([current]), dt)
        t += dt
        if t > 1e5:
            return np.inf
    return t

def derated_current(winding_temperature, start=DERATING_START, limit=WINDING_LIMIT,
                    max_current=MAX_CURRENT):
    spec = _Thermal(derating_start=start, winding_limit=limit, max_current=max_current)
    return _limit(np.asarray(winding_temperature, dtype=float), spec)
"""

CASES = [
    ("single_node_fit", SINGLE_NODE_FIT, {**FULL, "q2": 0}),
    ("inverted_derating", INVERTED_DERATING, {**FULL, "q4": 0}),
    # the taught questions that call the library get nothing; the others keep their points
    ("library_thermal", LIBRARY, {**FULL, "q3": 0, "q4": 0}),
]
