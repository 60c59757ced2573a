"""Lab 3 submissions for the grader: plausible wrong answers and answers that call the library.

Each builder takes the solved notebook (``LabMaster.instructor_notebook()``) and changes what
a student would have written; the expected points per question say which questions it loses.
"""

from __future__ import annotations

import nbformat

from .lab01_cases import add_cell, append_to

FULL = {"q1": 3, "q2": 4, "q3": 4, "q4": 5, "q5": 3}
ZERO = dict.fromkeys(FULL, 0)

# the deflection the wrong way round: output minus motor side
WRONG_SIGN = """
def spring_state(motor_position, position, spring_constant):
    deflection = np.asarray(position, dtype=float) - np.asarray(motor_position, float) / GEAR_RATIO
    return {"deflection": deflection, "torque": np.asarray(spring_constant, float) * deflection}
"""

# a spring without a damper: the static fit reported as the "damped" one
NO_HYSTERESIS_MODEL = """
def fit_damped_spring(deflection, torque, dt):
    d = np.asarray(deflection, dtype=float)
    tau = np.asarray(torque, dtype=float)
    k = d @ tau / (d @ d)
    rms = float(np.sqrt(np.mean((tau - k * d) ** 2)))
    return {"k": float(k), "c": 0.0, "rms": rms, "k_static": float(k), "rms_static": rms}
"""

# every answer of the taught questions through the library's calibration
LIBRARY_ANSWERS = """
from seasnake_edu.actuator import OnlineSpringEstimator, fit_spring_constant


def calibrate_spring(log, mass, length):
    t, pos, vel, cmd, defl = (np.asarray(log[n], dtype=float) for n in
                              ("time", "position", "velocity", "position_command", "deflection"))
    ok = np.isfinite(t) & np.isfinite(pos) & np.isfinite(vel) & np.isfinite(cmd) & np.isfinite(defl)
    t, pos, vel, cmd, defl = t[ok], pos[ok], vel[ok], cmd[ok], defl[ok]
    new = np.r_[True, np.diff(cmd) != 0]
    hold = np.cumsum(new) - 1
    static = (t - t[new][hold] >= 1.0) & (np.abs(vel) < 0.05)
    d = [defl[static & (hold == h)].mean() for h in np.unique(hold[static])]
    tau = [np.mean(mass * GRAVITY * length * np.sin(pos[static & (hold == h)]))
           for h in np.unique(hold[static])]
    k, std, _ = fit_spring_constant(d, tau)
    return {"k": k, "std": std, "deflection": d, "torque": tau}


def loop_energy(deflection, torque):  # the loop of what the static spring leaves
    d, tau = np.asarray(deflection, dtype=float), np.asarray(torque, dtype=float)
    k, _, _ = fit_spring_constant(d, tau)
    excess = tau - k * d
    d, excess = np.r_[d, d[:1]], np.r_[excess, excess[:1]]
    return float(np.sum(0.5 * (excess[1:] + excess[:-1]) * np.diff(d)))


def fit_damped_spring(deflection, torque, dt):
    d, tau = np.asarray(deflection, dtype=float), np.asarray(torque, dtype=float)
    k_static, _, _ = fit_spring_constant(d, tau)
    X = np.column_stack([d, np.gradient(d, dt)])
    (k, c), *_ = np.linalg.lstsq(X, tau, rcond=None)
    return {"k": k, "c": c, "rms": np.sqrt(np.mean((tau - X @ [k, c]) ** 2)),
            "k_static": k_static, "rms_static": np.sqrt(np.mean((tau - k_static * d) ** 2))}


def online_spring_estimate(log, k0, std0):
    est = OnlineSpringEstimator(k0=k0, var0=std0**2, torque_noise=0.4, process_noise=4e-6,
                                max_speed=0.2, min_deflection=0.03)
    out = {"k": [], "std": [], "used": []}
    for d, rate, i, pwm in zip(log["deflection"], log["deflection_velocity"],
                               log["motor_winding_current"], log["pwm_command"]):
        used = abs(pwm) < 0.95 and abs(d) < 0.5 and est.update(TORQUE_PER_AMP * i, d, rate)
        out["k"].append(est.k)
        out["std"].append(est.std)
        out["used"].append(bool(used))
    return out
"""


def answers_only(nb):
    """The notebook's answers without its experiments: the first cell (imports and constants),
    the cell of the motor's torque constant, and every answer cell.

    A grade depends only on the answers (the tests run their own experiments), and each
    submission runs its cells in two kernels, so the wrong submissions below leave out the
    experiments and figures (the build checks run the whole notebook).
    """
    code = [c for c in nb.cells if c.cell_type == "code"]
    keep = [code[0]] + [c for c in code if c.source.startswith("TORQUE_PER_AMP =")]
    keep += [c for c in code if "solution" in c.metadata.get("tags", [])]
    out = nbformat.v4.new_notebook(metadata=nb.metadata)
    out.cells = [c for c in nb.cells if any(c is k for k in keep)]
    return out


def cases(solution):
    """(name, notebook, expected points) of the wrong and library-calling submissions.

    ``solution`` returns a fresh copy of the solved notebook (``instructor_notebook``). The
    solution and the untouched notebook are graded whole by the build checks
    (``tests/test_labs_build.py``).
    """
    # Two mistakes in one notebook (each submission costs two kernels, so they share one): the
    # deflection's sign flipped loses Q1, whose functions nothing graded later uses; the model
    # without a damper loses Q3's two fit tests and keeps its two loop-energy tests.
    wrong = append_to(answers_only(solution()), "def spring_state", WRONG_SIGN)
    wrong = append_to(wrong, "def fit_damped_spring", NO_HYSTERESIS_MODEL)
    library = add_cell(answers_only(solution()), LIBRARY_ANSWERS)
    return [
        ("wrong_sign_no_damper", wrong, {**FULL, "q1": 0, "q3": 2}),
        # Q2-Q4 through fit_spring_constant and OnlineSpringEstimator: unavailable while graded
        ("library", library, {**FULL, "q2": 0, "q3": 0, "q4": 0}),
    ]
