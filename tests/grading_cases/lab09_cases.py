"""Lab 9 submissions built from the solved notebook: each appends one cell, as a student who
got one thing wrong would have written it. (name, code, expected points per question)."""

from __future__ import annotations

FULL = {"q1": 2, "q2": 3, "q3": 3, "q4": 3, "q5": 3, "q6": 4}

# a cubic "smoothstep" instead of the quintic: right ends and velocities at rest, but the
# acceleration jumps at both ends (the arm still stacks the tower with it)
CUBIC_SEGMENT = """
def min_jerk(start, goal, duration, t):
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    s = min(max(t / duration, 0.0), 1.0)
    change = goal - start
    position = start + change * (3 * s**2 - 2 * s**3)
    velocity = change * (6 * s - 6 * s**2) / duration
    acceleration = change * (6 - 12 * s) / duration**2
    return position, velocity, acceleration
"""

# the feed-forward without the block: 32 g on the cup is forgotten (the tower still stands,
# the torques are wrong whenever a block is held)
NO_PAYLOAD = """
_gravity_with_payload = gravity_torques

def gravity_torques(q, payload=0.0):
    return _gravity_with_payload(q, 0.0)
"""

# the library's gravity (Pinocchio) and an optimiser for the IK, on the library's kinematics
LIBRARY = """
def gravity_torques(q, payload=0.0):
    import pinocchio
    from seasnake_edu.description import suction_arm
    from seasnake_edu.kinematics import SnakeKinematics

    model = SnakeKinematics(suction_arm(4)).model
    tau = pinocchio.computeGeneralizedGravity(model, model.createData(), np.asarray(q, float))
    return np.asarray(tau) + _block_torques(q, payload)

def _block_torques(q, payload):
    joints, _, lip, axis = arm_plane(q)
    r = lip[0] + BLOCK_SIZE / 2 * axis[0]
    return np.array([0.0, *(GRAVITY * payload * (r - joints[:, 0]))])

def grasp_ik(point, q_guess=None):
    from scipy.optimize import minimize
    from seasnake_edu.description import suction_arm
    from seasnake_edu.kinematics import SnakeKinematics

    kin = SnakeKinematics(suction_arm(4))
    def cost(q):
        T = kin.frame(q, "end_effector")
        return np.sum((T[:3, 3] - point) ** 2) + 1e-2 * np.sum((T[:3, 2] - (0, 0, -1)) ** 2)
    start = np.zeros(4) if q_guess is None else np.asarray(q_guess, float)
    bounds = [(-JOINT_LIMIT, JOINT_LIMIT)] * 4
    return minimize(cost, start, bounds=bounds, method="L-BFGS-B", tol=1e-16).x
"""

CASES = [
    ("cubic_segment", CUBIC_SEGMENT, {**FULL, "q1": 0}),
    ("no_payload", NO_PAYLOAD, {**FULL, "q3": 0}),
    # the taught questions get nothing: Q4 and Q6 run the same shortcuts; Q5 is planning
    ("library", LIBRARY, {**FULL, "q2": 0, "q3": 0, "q4": 0, "q6": 0}),
]
