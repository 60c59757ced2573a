#!/usr/bin/env python3
# A Goal of waypoints played by hebi-py's Arm (as HEBI's kits/arms/ex_home_arm.py), on the
# simulated pick-and-place arm: hebi.arm.create from the arm's HRDF, then update/send until
# the arm is at its goal. Run it with: python -m seasnake_edu.sim --robot arm4 01_arm_goal.py
import sys
from pathlib import Path

import numpy as np

import seasnake_edu.sim as hebi

hrdf = sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parents[3] / "urdf"
hrdf = Path(hrdf) / "sea_suction_arm_4.hrdf" if Path(hrdf).is_dir() else Path(hrdf)

lookup = hebi.Lookup()
arm = hebi.arm.create(
    ["SEA-Arm"],
    names=["SA01", "SA02", "SA03", "SA04"],
    hrdf_file=str(hrdf),
    lookup=lookup,
)  # gravity and dynamics compensation plugins are set up by default

# Turn left, swing right through a flowing waypoint (no velocity given), stop in front.
waypoints = np.array(
    [
        [0.5, 0.5, -0.9, -0.6],
        [-0.5, 0.7, -1.1, -0.6],
        [0.0, 0.3, -0.6, -0.4],
    ]
)
goal = hebi.arm.Goal(arm.size)  # each t is the time from the waypoint before, s
goal.add_waypoint(t=1.0, position=waypoints[0], velocity=[0.0] * arm.size)
goal.add_waypoint(t=1.0, position=waypoints[1])
goal.add_waypoint(t=1.0, position=waypoints[2], velocity=[0.0] * arm.size)

arm.update()
arm.set_goal(goal)
start = arm.last_feedback.position.copy()
closest = np.full(len(waypoints), np.inf)  # nearest approach to each waypoint, rad
while not arm.at_goal:
    if arm.update():
        arm.send()
        position = arm.last_feedback.position
        closest = np.minimum(closest, np.abs(waypoints - position).max(axis=1))

for _ in range(30):  # hold the last waypoint for 0.3 s
    if arm.update():
        arm.send()

final = arm.last_feedback.position
tip = arm.robot_model.get_end_effector(final)[:3, 3]
print(f"started at {np.round(start, 3)}")
print(f"closest approach to each waypoint (rad): {np.round(closest, 3)}")
print(f"final joint angles: {np.round(final, 3)}")
print(f"tool at x,y,z: {tip[0]:.4f}, {tip[1]:.4f}, {tip[2]:.4f}")
# gravity compensation holds the SEA springs' sag off: the arm ends on its last waypoint
assert np.abs(final - waypoints[-1]).max() < 0.02, final
assert closest.max() < 0.05, closest
