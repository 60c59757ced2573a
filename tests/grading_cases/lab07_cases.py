"""Lab 7 submissions for the grader, built from the untouched notebook of
``solutions/lab07_gaits.py`` with one cell appended at its end, as a student who wrote every
answer in a last cell would hand it in (the notebook's runs, earlier, then skip themselves:
the functions they need were not yet written, which keeps these submissions cheap to grade).

Each appended cell holds the master's own solutions, then redefines what the submission gets
wrong or answers through the library. (name, notebook, expected points per question).
"""

from __future__ import annotations

from .lab01_cases import add_cell

FULL = {"q1": 3, "q2": 2, "q3": 3, "q4": 2, "q5": 3}

# the gait equation without the alternating axis signs (every joint turns the same way)
NO_AXIS_SIGNS = """
def gait_angles(t, n_modules, gait):
    n_modules = int(n_modules)
    t = np.asarray(t, dtype=float)
    n = np.arange(n_modules)
    cone = 1.0 - float(gait.get("cone", 0.0)) * n / max(n_modules - 1, 1)
    b_d, a_d, spatial_d, temporal_d = gait["dorsal"]
    b_l, a_l, spatial_l, temporal_l = gait["lateral"]
    tt = t[..., None]
    dorsal = b_d + cone * a_d * np.sin(spatial_d * n - temporal_d * tt)
    lateral = b_l + cone * a_l * np.sin(spatial_l * n - temporal_l * tt + gait["phase"])
    return np.clip(np.where(n % 2 == 0, dorsal, lateral), -ANGLE_LIMIT, ANGLE_LIMIT)
"""

# the turn in degrees per cycle, not radians
TURN_IN_DEGREES = """
_turn_in_radians = turn_per_cycle


def turn_per_cycle(log):
    return float(np.degrees(_turn_in_radians(log)))
"""

# the library's gait equation and the gait runner's distance behind the lab's signatures
LIBRARY_ANSWERS = """
import numpy as np

from seasnake_edu.gaits import Gait, Wave
from seasnake_edu.sim.gait_runner import GaitRun


def gait_angles(t, n_modules, gait):
    cone = float(gait.get("cone", 0.0))
    g = Gait("mine", Wave(*gait["dorsal"]), Wave(*gait["lateral"]), gait["phase"],
             taper="linear_down" if cone > 0 else "none", taper_depth=cone)
    return g.angles(np.asarray(t, dtype=float), int(n_modules))


def speed_per_cycle(log):
    time, period = np.asarray(log["time"], dtype=float), float(log["period"])
    i0 = int(np.searchsorted(time, float(log["settle"]) - 1e-9))
    k = int(np.floor((time[-1] - time[i0]) / period + 1e-9))
    i1 = int(np.argmin(np.abs(time - (time[i0] + k * period))))
    q = np.asarray(log["position"], dtype=float)
    centroids = [module_positions(log["head_pose"][i], q[i]).mean(axis=0) for i in (i0, i1)]
    run = GaitRun(None, time[[i0, i1]], *(np.zeros((2, q.shape[1])),) * 4, com=np.array(centroids))
    length = q.shape[1] * 0.0639 + (1.174 - 16 * 0.0639)
    return run.distance / (k * length)
"""


def _solutions(master) -> str:
    """The master's solution cells, one after the other."""
    cells = master.instructor_notebook().cells
    return "\n\n".join(c.source for c in cells if "solution" in c.metadata.get("tags", []))


def cases(master):
    """The graded submissions: (name, notebook, expected points)."""
    solved = _solutions(master)
    return [
        (
            "no_axis_signs_turn_in_degrees",
            add_cell(master.student_notebook(), solved + NO_AXIS_SIGNS + TURN_IN_DEGREES),
            {**FULL, "q1": 0, "q4": 0},
        ),
        (
            "library_answers",
            add_cell(master.student_notebook(), solved + LIBRARY_ANSWERS),
            {**FULL, "q1": 0, "q3": 0},
        ),
    ]
