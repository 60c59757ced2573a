"""Lab 8 submissions for the grader: a plausible wrong one and one answered through the
library, with the points per question the grader must award.

Both are the untouched student notebook with one cell appended at the end, as a student
who wrote all the answers in a last cell would hand it in: the notebook's own cells then
run against the starters (their figures are skipped), so grading costs little beyond the
tests themselves.
"""

from __future__ import annotations

from .lab01_cases import add_cell

FULL = {"q1": 2, "q2": 4, "q3": 3, "q4": 4, "q5": 4, "q6": 4}
ZERO = dict.fromkeys(FULL, 0)


def solution_code(master) -> str:
    """Every solution cell of the master, in order (the worked answers)."""
    return "\n\n".join(
        cell.source
        for cell in master.nb.cells
        if cell.cell_type == "code" and "solution" in cell.metadata.get("tags", [])
    )


# three slips on top of the worked answers, each costing its own question only
SLIPS = """

def lost_direction(q, chain):  # the direction it moves MOST (the first singular vector)
    U, _, _ = np.linalg.svd(position_jacobian(q, chain))
    return U[:, 0]


def rate_step(q, x_desired, v_desired, chain):  # the correction's sign flipped
    q = np.asarray(q, dtype=float)
    error = end_effector_position(q, chain) - np.asarray(x_desired, dtype=float)
    v = np.asarray(v_desired, dtype=float) + RATE_GAIN * error
    return dls_step(position_jacobian(q, chain), v, RATE_DAMPING)


def gravity_torques(q, chain, masses, centres):  # the weight's torque, not the holding one
    frames = arm_frames(q, chain)[:-1]
    g = np.array([0.0, 0.0, -GRAVITY])
    tau = np.zeros(len(frames))
    for i, (B, m, c) in enumerate(zip(frames, masses, centres)):
        c_base = (B @ np.r_[c, 1.0])[:3]
        for j in range(i + 1):
            a, o = frames[j][:3, 1], frames[j][:3, 3]
            tau[j] += m * g @ np.cross(a, c_base - o)
    return tau
"""
SLIPS_EXPECTED = {**FULL, "q3": 1, "q5": 0, "q6": 0}

# the frames and Jacobians from Pinocchio (through the library's SnakeKinematics, on an
# Assembly built from the chain) and the gravity torques from Pinocchio
LIBRARY = """

import pinocchio as _pin

from seasnake_edu.description import Assembly, BoxSpec, Part, TipSpec


def _robot_of(chain):
    n = len(chain["twists"]) + 1
    parts = [Part("base", "base", BoxSpec((1e-3, 1e-3, 1e-3), 1e-6))]
    for k in range(n):
        mount = np.asarray(chain["base"], float) if k == 0 else rot_x(chain["twists"][k - 1])
        parts.append(Part(f"SA{k + 1:02d}", "module", SEA_SNAKE_MODULE, parts[-1].name, mount))
    tip = TipSpec(length=0.0, radius=0.005, mass=1e-6)
    tool = np.asarray(chain["tool"], float)
    parts.append(Part("end_effector", "end_effector", tip, f"SA{n:02d}", tool))
    return Assembly(parts)


def arm_frames(q, chain):
    kin = SnakeKinematics(_robot_of(chain))
    return np.concatenate([kin.body_frames(q), kin.frame(q, "end_effector")[None]])


def space_jacobian(q, chain):
    return SnakeKinematics(_robot_of(chain)).jacobian(q, "end_effector", "world")


def body_jacobian(q, chain):
    return SnakeKinematics(_robot_of(chain)).jacobian(q, "end_effector", "local")


def position_jacobian(q, chain):
    return SnakeKinematics(_robot_of(chain)).jacobian(q, "end_effector")[:3]


def gravity_torques(q, chain, masses, centres):
    model = _pin.buildModelFromXML(_robot_of(chain).to_urdf())
    for j, (m, c) in enumerate(zip(masses, centres), start=1):
        model.inertias[j] = _pin.Inertia(float(m), np.asarray(c, float), np.eye(3) * 1e-6)
    return _pin.computeGeneralizedGravity(model, model.createData(), np.asarray(q, float))
"""


def library_code(master) -> str:
    """The worked answers, then the library's frames, Jacobians and gravity in their place
    (defined last, so everything else is built on them)."""
    return solution_code(master) + LIBRARY


def slips(master):
    return add_cell(master.student_notebook(), solution_code(master) + SLIPS)


def library_answers(master):
    return add_cell(master.student_notebook(), library_code(master))
