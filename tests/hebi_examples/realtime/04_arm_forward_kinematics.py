#!/usr/bin/env python3
# Forward kinematics in a feedback handler (as HEBI's basic/06b_kinematics_fwd_kinematics.py),
# with hebi-py's own robot model read from the arm's HRDF.
import sys
from pathlib import Path
from time import sleep

import numpy as np

import seasnake_edu.sim as hebi

lookup = hebi.Lookup()
sleep(0.2)

family_name = "SEA-Arm"
module_names = ["SA01", "SA02", "SA03", "SA04"]
group = lookup.get_group_from_names([family_name], module_names)
if group is None:
    print("Group not found: Did you forget to set the module family and names above?")
    exit(1)

hrdf = sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parents[3] / "urdf"
hrdf = Path(hrdf) / "sea_suction_arm_4.hrdf" if Path(hrdf).is_dir() else Path(hrdf)
try:
    model = hebi.robot_model.import_from_hrdf(str(hrdf))
except Exception:
    print(f"Could not load HRDF {hrdf}.")
    exit(1)

tips = []


def feedback_handler(group_fbk):
    angles = group_fbk.position
    transform = model.get_end_effector(angles)
    tips.append((angles, transform))
    print(f"x,y,z: {transform[0, 3]:.4f}, {transform[1, 3]:.4f}, {transform[2, 3]:.4f}")


# hold a pose, so that the arm does not sag limp while we look
group_command = hebi.GroupCommand(group.size)
group_command.position = [0.3, 0.4, -0.6, -0.5]
group.command_lifetime = 0  # the targets stay until changed
group.send_command(group_command)
sleep(0.5)

group.add_feedback_handler(feedback_handler)
group.feedback_frequency = 10.0  # prevent printing to the screen too much
sleep(0.5)
group.clear_feedback_handlers()
assert 3 <= len(tips) <= 7, len(tips)
angles, transform = tips[-1]
# near the pose held: the series-elastic springs sag a few hundredths under gravity
assert np.allclose(angles, [0.3, 0.4, -0.6, -0.5], atol=0.1), angles
