"""The firmware tick, motor electrics and rubber hysteresis of :class:`ActuatorBank`, compiled.

The numpy implementation in :mod:`~seasnake_edu.actuator.bank` and
:func:`~seasnake_edu.actuator.pid.pid_step` is the readable reference; the functions here do
the same arithmetic, in the same order, element by element in one numba-compiled call, so
that a 1 kHz tick costs a few microseconds instead of a hundred numpy calls. The two give
bit-identical results (``tests/test_actuator_kernel.py`` runs both side by side).

The bank keeps its state in a few preallocated arrays that the kernel updates in place:

``B`` (rows ``B_*``, n)
    per-module values: the engine's state as last read, the sensed values, PWM, current,
    hysteresis torque, the motor torque, and what :meth:`ActuatorBank._refresh` and the thermal
    model precompute (targets, strategy masks, current limit, 1/R).
``L`` (rows ``L_*``, 3, n)
    the gains of the position, velocity and effort loops (and values derived from them) and
    the loops' state (integral, filtered target, previous error, measurement and output).
``F`` (2, ``F_COUNT``) int
    which PID terms are active anywhere, for the (position, velocity) block and the effort
    loop, as :func:`~seasnake_edu.actuator.pid.derived_gains` records them.
``C`` (``C_COUNT``,), ``I`` (``I_COUNT``,) int
    scalars: encoder resolution, noise levels, bus voltage, K_e N, eta N K_t, the hysteresis
    decay over the current step, the firmware's clock; ticks and steps since the last thermal
    update, the position in the noise block.

The sensor noise comes from a block of standard normals drawn ahead by numpy from the bank's
generator and consumed in the order the reference draws them, so the streams are the same.
If numba cannot be imported, :data:`AVAILABLE` is False and the bank uses the numpy path.
"""

from __future__ import annotations

import numpy as np

from .._numba import AVAILABLE, njit  # noqa: F401  (AVAILABLE: read by the users of the kernel)

# rows of B
(B_OUT_ANGLE, B_OUT_VEL, B_MOTOR_ANGLE, B_MOTOR_VEL, B_POSITION, B_VELOCITY, B_DEFLECTION,
 B_EFFORT, B_SENSED_CURRENT, B_PWM, B_PWM_VOLTS, B_EFFORT_TARGET, B_CURRENT, B_HYSTERESIS,
 B_I2_TRUE, B_I2_SENSED, B_TAU, B_SPRING, B_EFF_BASE, B_EFF_OFF, B_P_TO_EFFORT, B_V_TO_EFFORT,
 B_V_TO_PWM, B_P_TO_PWM, B_DIRECT, B_PWM_DIRECT, B_POWERED, B_CURRENT_LIMIT, B_NEG_CURRENT_LIMIT,
 B_INV_RESISTANCE, B_POS_TARGET, B_VEL_TARGET, B_EFFORT_LOOP_OFF, B_T_WINDING, B_T_HOUSING,
 B_E_WINDING, B_E_HOUSING, B_SENSED_HOUSING, B_SPRING_RATE, B_COUNT) = range(40)  # fmt: skip
# (B_MOTOR_ANGLE is the spring's input; B_SPRING_RATE the rate of the spring's deflection, which
# feeds the rubber's hysteresis: motor-side minus output velocity, or 0 while the gear's play
# is open; see tick_mujoco)

# rows of L: gains (as pid.GAIN_FIELDS, then derived), then the loop state
(L_KP, L_KI, L_KD, L_FF, L_DEAD_ZONE, L_I_CLAMP, L_PUNCH, L_MIN_TARGET, L_MAX_TARGET,
 L_TARGET_LOWPASS, L_MIN_OUTPUT, L_MAX_OUTPUT, L_OUTPUT_LOWPASS, L_DOE, L_1MA, L_1MB,
 L_NEG_I_CLAMP, L_INTEGRAL, L_TARGET, L_ERROR, L_MEASURED, L_OUTPUT,
 L_COUNT) = range(23)  # fmt: skip
L_GAIN_KEYS = ("kp", "ki", "kd", "feed_forward", "dead_zone", "i_clamp", "punch", "min_target",
               "max_target", "target_lowpass", "min_output", "max_output", "output_lowpass",
               "_doe", "_1ma", "_1mb", "_neg_i_clamp")  # fmt: skip
L_STATE = L_INTEGRAL  # the five state rows follow, in pid_step's order

# columns of F
F_KEYS = ("_clip_t", "_clip_o", "_filter_t", "_filter_y", "_has_dz", "_has_kd", "_has_ki",
          "_has_ff", "_has_punch")  # fmt: skip
(F_CLIP_T, F_CLIP_O, F_FILTER_T, F_FILTER_Y, F_HAS_DZ, F_HAS_KD, F_HAS_KI, F_HAS_FF,
 F_HAS_PUNCH, F_COUNT) = range(10)  # fmt: skip

# entries of C (floats) and I (integers)
(C_RES, C_INV_RES, C_ENC_NOISE, C_VEL_NOISE, C_CUR_NOISE, C_VOLTS, C_KE_N, C_KT_EFF, C_DECAY,
 C_MAXWELL_GAIN, C_DT, C_SINCE, C_TICK, C_TICK_DUE, C_TICK_TOL, C_R_WH, C_R_HA, C_CAP_W,
 C_CAP_H, C_AMBIENT, C_R25, C_ALPHA, C_T_REF, C_MAX_CURRENT, C_WINDING_LIMIT, C_DERATING_SPAN,
 C_TEMP_NOISE, C_RATIO, C_MOTOR_RES, C_VOLTAGE_NOISE, C_BOARD_BASE, C_VEL_FROM_MOTOR,
 C_COUNT) = range(33)  # fmt: skip
I_TICKS, I_I2_STEPS, I_NOISE_POS, I_NOISY, I_THERMAL_TICKS, I_COUNT = range(6)

# modes of a call, and the statuses it returns
FULL, FIRMWARE_ONLY = 0, 2
OK, NOT_FINITE, BAD_DT, NEW_DT, NEED_NOISE = range(5)


@njit(cache=True, inline="always")
def _maximum(a, b):
    """np.maximum of two floats (a NaN in either gives NaN)."""
    if a >= b or a != a:
        return a
    return b


@njit(cache=True, inline="always")
def _minimum(a, b):
    """np.minimum of two floats (a NaN in either gives NaN)."""
    if a <= b or a != a:
        return a
    return b


@njit(cache=True)
def _pid(L, F, f, r0, r1, B, target_row, measured, off_rows):
    """pid_step on the loops in rows r0..r1-1 of L (block flags F[f]), in place.

    The targets are rows ``target_row``, ``target_row + 1``, ... of B (one per loop),
    ``measured`` (3, n) holds the measurements and ``off_rows`` (3, n) 1.0 where a loop is
    switched off, both indexed by loop row. Each loop's output lands in ``L[L_OUTPUT]``.
    """
    n = L.shape[2]
    clip_t, clip_o = F[f, F_CLIP_T], F[f, F_CLIP_O]
    filter_t, filter_y = F[f, F_FILTER_T], F[f, F_FILTER_Y]
    has_dz, has_kd, has_ff, has_punch = (
        F[f, F_HAS_DZ],
        F[f, F_HAS_KD],
        F[f, F_HAS_FF],
        F[f, F_HAS_PUNCH],
    )
    use_i = F[f, F_HAS_KI] != 0
    if not use_i:
        for r in range(r0, r1):
            for j in range(n):
                if L[L_INTEGRAL, r, j] != 0.0:
                    use_i = True
    for r in range(r0, r1):
        for j in range(n):
            target = B[target_row + r - r0, j]
            m = measured[r, j]
            integral0 = L[L_INTEGRAL, r, j]
            target0 = L[L_TARGET, r, j]
            error0 = L[L_ERROR, r, j]
            measured0 = L[L_MEASURED, r, j]
            output0 = L[L_OUTPUT, r, j]
            if clip_t:
                rr = _maximum(target, L[L_MIN_TARGET, r, j])
                rr = _minimum(rr, L[L_MAX_TARGET, r, j])
            else:
                rr = target
            if filter_t:
                t = rr
                rr = L[L_TARGET_LOWPASS, r, j] * t
                rr += L[L_1MA, r, j] * target0
                if target0 != target0:
                    rr = t
            e = rr - m
            if has_dz:
                e *= 1.0 if abs(e) > L[L_DEAD_ZONE, r, j] else 0.0
            rest = L[L_KP, r, j] * e
            if has_kd:
                de = e - error0
                dm = m - measured0
                if error0 != error0:
                    de = 0.0
                    dm = 0.0
                deriv = de + dm
                deriv *= L[L_DOE, r, j]
                deriv -= dm
                rest += L[L_KD, r, j] * deriv
            if has_ff:
                rest += L[L_FF, r, j] * rr
            if has_punch:
                rest += L[L_PUNCH, r, j] * np.sign(e)
            if use_i:
                integral = L[L_KI, r, j] * e
                integral += integral0
                integral = _maximum(integral, L[L_NEG_I_CLAMP, r, j])
                integral = _minimum(integral, L[L_I_CLAMP, r, j])
                if clip_o:
                    lo = _minimum(L[L_MIN_OUTPUT, r, j] - rest, 0.0)
                    hi = _maximum(L[L_MAX_OUTPUT, r, j] - rest, 0.0)
                    integral = _maximum(integral, lo)
                    integral = _minimum(integral, hi)
                u = rest + integral
            else:
                integral = integral0
                u = rest
            if clip_o:
                u = _maximum(u, L[L_MIN_OUTPUT, r, j])
                u = _minimum(u, L[L_MAX_OUTPUT, r, j])
            if filter_y:
                y = L[L_OUTPUT_LOWPASS, r, j] * u
                y += L[L_1MB, r, j] * output0
            else:
                y = u
            if off_rows[r, j] != 0.0:
                integral = 0.0
                rr = np.nan
                e = np.nan
                m = np.nan
                y = 0.0
            L[L_INTEGRAL, r, j] = integral
            L[L_TARGET, r, j] = rr
            L[L_ERROR, r, j] = e
            L[L_MEASURED, r, j] = m
            L[L_OUTPUT, r, j] = y


@njit(cache=True)
def _firmware(B, L, F, C, noise, pos, noisy, work):
    """One firmware tick (ActuatorBank._firmware): sense, PID cascade, PWM."""
    n = B.shape[1]
    res, inv_res = C[C_RES], C[C_INV_RES]
    enc, veln, curn = C[C_ENC_NOISE], C[C_VEL_NOISE], C[C_CUR_NOISE]
    meas, off = work[0], work[1]  # (3, n) each: measurements and "loop off" flags
    motor_vel = C[C_VEL_FROM_MOTOR] != 0.0
    for j in range(n):
        a0 = B[B_OUT_ANGLE, j]
        a1 = B[B_MOTOR_ANGLE, j]
        vel = B[B_OUT_VEL, j]
        loop_vel = B[B_MOTOR_VEL, j] if motor_vel else vel
        cur = B[B_CURRENT, j]
        if noisy:
            a0 = a0 + enc * noise[pos + j]
            a1 = a1 + enc * noise[pos + n + j]
            vel = vel + veln * noise[pos + 2 * n + j]
            loop_vel = loop_vel + veln * noise[pos + 2 * n + j]
            cur = cur + curn * noise[pos + 3 * n + j]
        a0 *= inv_res
        a1 *= inv_res
        out = np.rint(a0) * res
        inp = np.rint(a1) * res
        deflection = inp - out
        effort = B[B_SPRING, j] * deflection
        B[B_POSITION, j] = out
        B[B_VELOCITY, j] = vel
        B[B_DEFLECTION, j] = deflection
        B[B_EFFORT, j] = effort
        B[B_SENSED_CURRENT, j] = cur
        meas[0, j] = out
        meas[1, j] = loop_vel
        meas[2, j] = effort
        pt, vt = B[B_POS_TARGET, j], B[B_VEL_TARGET, j]
        off[0, j] = 1.0 if pt != pt else 0.0
        off[1, j] = 1.0 if vt != vt else 0.0
        off[2, j] = B[B_EFFORT_LOOP_OFF, j]
    _pid(L, F, 0, 0, 2, B, B_POS_TARGET, meas, off)
    for j in range(n):
        out_p = L[L_OUTPUT, 0, j]
        out_v = L[L_OUTPUT, 1, j]
        eff_t = B[B_EFF_BASE, j] + B[B_P_TO_EFFORT, j] * out_p
        eff_t += B[B_V_TO_EFFORT, j] * out_v
        eff_t += B[B_EFF_OFF, j]
        B[B_EFFORT_TARGET, j] = eff_t
    # the effort loop's target is the effort target just computed (row B_EFFORT_TARGET)
    _pid(L, F, 1, 2, 3, B, B_EFFORT_TARGET, meas, off)
    volts = C[C_VOLTS]
    for j in range(n):
        out_p = L[L_OUTPUT, 0, j]
        out_v = L[L_OUTPUT, 1, j]
        pwm = L[L_OUTPUT, 2, j] + B[B_V_TO_PWM, j] * out_v
        pwm += B[B_P_TO_PWM, j] * out_p
        if B[B_DIRECT, j] != 0.0:
            pwm = B[B_PWM_DIRECT, j]
        pwm = _maximum(pwm, -1.0)
        pwm = _minimum(pwm, 1.0)
        pwm *= B[B_POWERED, j]
        B[B_PWM, j] = pwm
        B[B_PWM_VOLTS, j] = pwm * volts
        cur = B[B_SENSED_CURRENT, j]
        B[B_I2_SENSED, j] += cur * cur


@njit(cache=True)
def _electrics(B, C):
    """Motor current, heat accumulator, hysteresis and torque of one physics step."""
    n = B.shape[1]
    ke_n, kt_eff = C[C_KE_N], C[C_KT_EFF]
    decay, gain = C[C_DECAY], C[C_MAXWELL_GAIN]
    finite = True
    for j in range(n):
        mv = B[B_MOTOR_VEL, j]
        current = B[B_PWM_VOLTS, j] - ke_n * mv
        current *= B[B_INV_RESISTANCE, j]
        current = _maximum(current, B[B_NEG_CURRENT_LIMIT, j])
        current = _minimum(current, B[B_CURRENT_LIMIT, j])
        current *= B[B_POWERED, j]
        B[B_CURRENT, j] = current
        B[B_I2_TRUE, j] += current * current
        h = B[B_HYSTERESIS, j] * decay
        h += gain * B[B_SPRING_RATE, j]
        B[B_HYSTERESIS, j] = h
        tau = kt_eff * current
        B[B_TAU, j] = tau
        if not (abs(tau) < np.inf):
            finite = False
    return finite


FEEDBACK_FIELDS = (
    "position", "velocity", "effort", "deflection", "deflection_velocity", "motor_position",
    "motor_velocity", "motor_current", "motor_winding_current", "motor_winding_voltage",
    "motor_winding_temperature", "motor_housing_temperature", "motor_sensor_temperature",
    "board_temperature", "processor_temperature", "voltage", "position_command",
    "velocity_command", "effort_command", "inner_effort_command", "pwm_command",
)  # fmt: skip
"""The GroupFeedback fields :func:`feedback` writes, in the order of its ``out`` tuple."""


@njit(cache=True)
def feedback(B, C, w, backlash, position, velocity, effort, out):
    """ActuatorBank.fill_feedback into the arrays ``out`` (see :data:`FEEDBACK_FIELDS`).

    ``w`` (3, n): the feedback stream's normals (zeros without noise); ``backlash``: the
    gear's play at each motor (computed by numpy, whose tanh this does not repeat); the
    targets. Each value is stored with the field's dtype, rounded as numpy's astype rounds.
    """
    vn, ratio, res = C[C_VEL_NOISE], C[C_RATIO], C[C_MOTOR_RES]
    for j in range(B.shape[1]):
        mv, ma = B[B_MOTOR_VEL, j], B[B_MOTOR_ANGLE, j]
        pwm, cur = B[B_PWM, j], B[B_SENSED_CURRENT, j]
        voltage = C[C_VOLTS] + C[C_VOLTAGE_NOISE] * w[2, j]
        board = C[C_BOARD_BASE] + 0.1 * (B[B_T_HOUSING, j] - C[C_AMBIENT])
        out[0][j] = B[B_POSITION, j]
        out[1][j] = B[B_VELOCITY, j]
        out[2][j] = B[B_EFFORT, j]
        out[3][j] = B[B_DEFLECTION, j]
        out[4][j] = (mv - B[B_OUT_VEL, j]) + vn * w[0, j]
        out[5][j] = np.rint((ma + backlash[j]) * ratio / res) * res
        out[6][j] = (mv + vn * w[1, j]) * ratio
        out[7][j] = pwm * cur
        out[8][j] = cur
        out[9][j] = pwm * voltage
        out[10][j] = B[B_E_WINDING, j]
        out[11][j] = B[B_SENSED_HOUSING, j]
        out[12][j] = B[B_SENSED_HOUSING, j]
        out[13][j] = board
        out[14][j] = board + 5.0
        out[15][j] = voltage
        out[16][j] = position[j]
        out[17][j] = velocity[j]
        out[18][j] = effort[j]
        out[19][j] = B[B_EFFORT_TARGET, j]
        out[20][j] = pwm


@njit(cache=True)
def stage_targets(out, position, position_set, velocity, velocity_set, effort, effort_set,
                  pwm, pwm_set):  # fmt: skip
    """A command's targets into ``out`` (4, n) as float64, NaN where not set.

    Returns 0, or 1 + the index of a target (position, velocity, effort) holding an infinite
    value, or 4 for a PWM duty cycle beyond ±1 (the caller then raises the reference's error).
    """
    nan = np.nan
    for j in range(out.shape[1]):
        p, v, e, w = float(position[j]), float(velocity[j]), float(effort[j]), float(pwm[j])
        if abs(p) == np.inf:
            return 1
        if abs(v) == np.inf:
            return 2
        if abs(e) == np.inf:
            return 3
        out[0, j] = p if position_set[j] else nan
        out[1, j] = v if velocity_set[j] else nan
        out[2, j] = e if effort_set[j] else nan
        w = w if pwm_set[j] else nan
        if abs(w) > 1.0:
            return 4
        out[3, j] = w
    return 0


@njit(cache=True)
def refresh(B, position, velocity, effort, pwm, strategy, driven, spring):
    """ActuatorBank._refresh into the rows of B: which loops run, what feeds what."""
    nan = np.nan
    for j in range(B.shape[1]):
        strat, drv = strategy[j], driven[j]
        cascade = strat >= 2 and drv
        pos_t = position[j] if cascade else nan
        vel_t = velocity[j] if cascade else nan
        eff_cmd = effort[j] if cascade else nan
        s2, s3, s4 = strat == 2, strat == 3, strat == 4
        pos_on, vel_on, eff_on = pos_t == pos_t, vel_t == vel_t, eff_cmd == eff_cmd
        effort_on = eff_on or ((s2 or s4) and pos_on) or (s2 and vel_on)
        direct = strat == 1 and drv
        pwm_on = direct and pwm[j] == pwm[j]
        B[B_POS_TARGET, j] = pos_t
        B[B_VEL_TARGET, j] = vel_t
        B[B_EFF_BASE, j] = eff_cmd if eff_on else 0.0
        B[B_EFF_OFF, j] = 0.0 if effort_on else nan
        B[B_P_TO_EFFORT, j] = 1.0 if (s2 or s4) else 0.0
        B[B_V_TO_EFFORT, j] = 1.0 if s2 else 0.0
        B[B_V_TO_PWM, j] = 1.0 if (s3 or s4) else 0.0
        B[B_P_TO_PWM, j] = 1.0 if s3 else 0.0
        B[B_DIRECT, j] = 1.0 if direct else 0.0
        B[B_PWM_DIRECT, j] = pwm[j] if pwm_on else 0.0
        B[B_POWERED, j] = 1.0 if drv and (pos_on or vel_on or effort_on or pwm_on) else 0.0
        B[B_EFFORT_LOOP_OFF, j] = 0.0 if effort_on else 1.0
        B[B_SPRING, j] = spring[j]


@njit(cache=True)
def _thermal(B, C, I, noise, pos, noisy):
    """ActuatorBank._thermal_update: the plant's and the firmware's two-node models (see
    :class:`~seasnake_edu.actuator.thermal.TwoNodeThermal`), then the derated current limit."""
    n = B.shape[1]
    elapsed = I[I_TICKS] * C[C_TICK]
    steps = max(I[I_I2_STEPS], 1)
    ticks = I[I_TICKS]
    r_wh, r_ha, cap_w, cap_h = C[C_R_WH], C[C_R_HA], C[C_CAP_W], C[C_CAP_H]
    r25, alpha, t_ref = C[C_R25], C[C_ALPHA], C[C_T_REF]
    for j in range(n):
        # the plant
        current = np.sqrt(B[B_I2_TRUE, j] / steps)
        tw, th = B[B_T_WINDING, j], B[B_T_HOUSING, j]
        to_housing = (tw - th) / r_wh
        power = (current * current) * (r25 * (1.0 + alpha * (tw - t_ref)))
        tw = tw + elapsed * (power - to_housing) / cap_w
        to_ambient = (th - C[C_AMBIENT]) / r_ha
        th = th + elapsed * (to_housing - to_ambient) / cap_h
        B[B_T_WINDING, j], B[B_T_HOUSING, j] = tw, th
        housing = th
        if noisy:
            housing = th + C[C_TEMP_NOISE] * noise[pos + j]
        B[B_SENSED_HOUSING, j] = housing
        # the firmware's estimate, against the housing sensor
        current = np.sqrt(B[B_I2_SENSED, j] / ticks)
        ew = B[B_E_WINDING, j]
        to_housing = (ew - B[B_E_HOUSING, j]) / r_wh
        power = (current * current) * (r25 * (1.0 + alpha * (ew - t_ref)))
        ew = ew + elapsed * (power - to_housing) / cap_w
        B[B_E_WINDING, j], B[B_E_HOUSING, j] = ew, housing
        frac = (C[C_WINDING_LIMIT] - ew) / C[C_DERATING_SPAN]
        limit = C[C_MAX_CURRENT] * _minimum(_maximum(frac, 0.0), 1.0)
        B[B_CURRENT_LIMIT, j] = limit
        B[B_NEG_CURRENT_LIMIT, j] = -limit
        B[B_INV_RESISTANCE, j] = 1.0 / (r25 * (1.0 + alpha * (tw - t_ref)))
        B[B_I2_TRUE, j] = 0.0
        B[B_I2_SENSED, j] = 0.0
    I[I_I2_STEPS] = 0
    I[I_TICKS] = 0


@njit(cache=True)
def _tick(dt, mode, B, L, F, C, I, noise, work):
    """Schedule and run one step after the state was read (see :func:`tick_mujoco`)."""
    n = B.shape[1]
    if mode == FIRMWARE_ONLY or mode == FULL:
        if mode == FULL:
            if dt != C[C_DT]:
                return NEW_DT
            since = C[C_SINCE] + dt
            due = since >= C[C_TICK_DUE]
        else:
            due = True
        if due:
            noisy = I[I_NOISY] != 0
            heat = I[I_TICKS] + 1 >= I[I_THERMAL_TICKS]
            if noisy and I[I_NOISE_POS] + (5 if heat else 4) * n > noise.size:
                return NEED_NOISE
            if mode == FULL:
                C[C_SINCE] = min(since - C[C_TICK], C[C_TICK])
            _firmware(B, L, F, C, noise, I[I_NOISE_POS], noisy, work)
            if noisy:
                I[I_NOISE_POS] += 4 * n
            I[I_TICKS] += 1
            if heat:  # the noise stream: the tick's 4 n values, then the housing sensor's n
                _thermal(B, C, I, noise, I[I_NOISE_POS], noisy)
                if noisy:
                    I[I_NOISE_POS] += n
            if mode == FIRMWARE_ONLY:
                return OK
        else:
            C[C_SINCE] = since
    finite = _electrics(B, C)
    I[I_I2_STEPS] += 1
    return OK if finite else NOT_FINITE


@njit(cache=True)
def tick_arrays(dt, mode, B, L, F, C, I, noise, work, x):
    """One bank step from state arrays ``x`` (5, n): the spring's input angle (the motor side),
    the motor-side velocity, output angle, output velocity, and the rate of the spring's
    deflection (read in ``FULL`` mode only). Returns a status (``OK``, ...)."""
    if mode == FULL and not (0.0 < dt <= C[C_TICK_TOL]):
        return BAD_DT  # before reading: a rejected step changes nothing
    n = B.shape[1]
    if mode == FULL:
        for j in range(n):
            B[B_MOTOR_ANGLE, j] = x[0, j]
            B[B_MOTOR_VEL, j] = x[1, j]
            B[B_OUT_ANGLE, j] = x[2, j]
            B[B_OUT_VEL, j] = x[3, j]
            B[B_SPRING_RATE, j] = x[4, j]
    return _tick(dt, mode, B, L, F, C, I, noise, work)


# rows of the ``drive`` array of tick_mujoco: what MuJoCo's model says of each motor side
# (the gear's play: the spring's dead band, lowest and highest deflection without torque)
(DRIVE_INERTIA, DRIVE_FRICTION, DRIVE_STIFFNESS, DRIVE_DAMPING, DRIVE_PLAY_LOW, DRIVE_PLAY_HIGH,
 DRIVE_COUNT) = range(7)  # fmt: skip


@njit(cache=True, inline="always")
def spring_input(motor_angle, output_angle, low, high):
    """The spring's input angle when the gear's play lets the motor side move within
    ``[low, high]`` of the output without deflecting the spring (``low <= 0 <= high``).

    The spring's input (the gear output) is light: inside the play it follows the output (no
    torque); beyond it the spring deflects by the motor side's angle past the play's edge. With
    no play (``low == high == 0``) it is the motor side itself, bit for bit.
    """
    if low == 0.0 and high == 0.0:
        return motor_angle
    d = motor_angle - output_angle
    if d > high:
        return output_angle + (d - high)
    if d < low:
        return output_angle + (d - low)
    return output_angle


@njit(cache=True)
def motor_friction(dt, inertia, friction, force, motor_velocity):
    """The gear's Coulomb friction on a motor side with no other constraint, for one step.

    ``force`` is every other generalised force on the motor-side hinge (motor torque, spring);
    the friction is what would stop the hinge within this step (stiction), at most
    ``friction`` either way (sliding). MuJoCo's own damping of the hinge, implicit in its
    integrator, does not change the force that stops it.
    """
    stop = -(force + inertia * motor_velocity / dt)
    if stop > friction:
        return friction
    if stop < -friction:
        return -friction
    return stop


@njit(cache=True)
def tick_mujoco(dt, mode, B, L, F, C, I, noise, work, qpos, qvel, qfrc, idx, drive):
    """One bank step reading MuJoCo's ``qpos``/``qvel`` and writing ``qfrc_applied``.

    ``idx`` (4, n): the motor-side hinges' qpos and dof addresses, then the output hinges'.
    ``drive`` (``DRIVE_COUNT``, n): each motor side's inertia, Coulomb friction, the stiffness
    and damping of its spring, and the gear's play, the spring's dead band (see
    :class:`MujocoCoupling`). With play, the firmware senses the spring's input
    (:func:`spring_input`) and the spring pushes the motor side only beyond the play.
    ``mode``: ``FULL`` (read the state, run the firmware when a tick is due, the electrics)
    or ``FIRMWARE_ONLY`` (one firmware tick on the state last read).
    When the electrics ran, writes the generalised forces of :meth:`MujocoCoupling.apply`:
    the motor torque less the rubber's hysteresis torque, plus the gear friction, at the
    motor-side dofs, the hysteresis torque at the output dofs. Returns ``OK``,
    ``NOT_FINITE`` (a torque is not finite), or, with nothing changed but what is said,
    ``BAD_DT``, ``NEW_DT`` (the caller sets ``C_DECAY``/``C_MAXWELL_GAIN``/``C_DT``) or
    ``NEED_NOISE`` (refill the noise block); every 10th firmware tick also runs the thermal
    models.
    """
    if mode == FULL and not (0.0 < dt <= C[C_TICK_TOL]):
        return BAD_DT  # before reading: a rejected step changes nothing
    n = B.shape[1]
    if mode == FULL:
        for j in range(n):
            qm, qo = qpos[idx[0, j]], qpos[idx[2, j]]
            vm, vo = qvel[idx[1, j]], qvel[idx[3, j]]
            low, high = drive[DRIVE_PLAY_LOW, j], drive[DRIVE_PLAY_HIGH, j]
            inp = spring_input(qm, qo, low, high)
            B[B_MOTOR_ANGLE, j] = inp
            B[B_MOTOR_VEL, j] = vm
            B[B_OUT_ANGLE, j] = qo
            B[B_OUT_VEL, j] = vo
            # the rubber deflects only while the play is closed
            engaged = (low == 0.0 and high == 0.0) or inp != qo
            B[B_SPRING_RATE, j] = vm - vo if engaged else 0.0
    status = _tick(dt, mode, B, L, F, C, I, noise, work)
    if status == OK or status == NOT_FINITE:
        for j in range(n):
            vm = B[B_MOTOR_VEL, j]
            tau = B[B_TAU, j] - B[B_HYSTERESIS, j]
            spring = drive[DRIVE_STIFFNESS, j] * (B[B_MOTOR_ANGLE, j] - B[B_OUT_ANGLE, j])
            spring += drive[DRIVE_DAMPING, j] * (vm - B[B_OUT_VEL, j])
            tau += motor_friction(
                dt, drive[DRIVE_INERTIA, j], drive[DRIVE_FRICTION, j], tau - spring, vm
            )
            qfrc[idx[1, j]] = tau
            qfrc[idx[3, j]] = B[B_HYSTERESIS, j]
    return status
