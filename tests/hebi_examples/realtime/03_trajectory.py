#!/usr/bin/env python3
# A trajectory through waypoints played on the modules (as HEBI's basic/05_trajectory.py),
# with hebi-py's own trajectory module; get_next_feedback paces the loop.
from time import sleep, time

import numpy as np

import seasnake_edu.sim as hebi

lookup = hebi.Lookup()
sleep(0.2)

group = lookup.get_group_from_names(["SEA-Snake"], ["SA07", "SA08", "SA09", "SA10"])
if group is None:
    print("Group not found: Did you forget to set the module family and names above?")
    exit(1)

num_joints = group.size
group_feedback = hebi.GroupFeedback(num_joints)
if group.get_next_feedback(reuse_fbk=group_feedback) is None:
    print("Error getting feedback.")
    exit(1)

positions = np.zeros((num_joints, 3), dtype=np.float64)
current_pos = group_feedback.position
positions[:, 0] = current_pos
positions[:, 1] = current_pos + np.array([0.5, -0.5, 0.5, -0.5])
positions[:, 2] = current_pos
time_vector = [0, 0.75, 1.5]
trajectory = hebi.trajectory.create_trajectory(time_vector, positions)

group_command = hebi.GroupCommand(num_joints)
duration = trajectory.duration
errors = []
start = time()
t = time() - start
while t < duration:
    group.get_next_feedback(reuse_fbk=group_feedback)
    t = time() - start
    pos, vel, acc = trajectory.get_state(min(t, duration))
    errors.append(np.abs(group_feedback.position - pos).max())
    group_command.position = pos
    group_command.velocity = vel
    group.send_command(group_command)

print(f"{len(errors)} steps in {duration:.2f} s; largest tracking error {max(errors):.3f} rad")
# about one step per sample at 100 Hz (fewer when the computer is busy: a late loop gets
# the latest sample, as on real modules)
assert 0.5 * 100 * duration <= len(errors) <= 1.1 * 100 * duration
assert max(errors) < 0.25
assert np.allclose(current_pos, positions[:, 0])  # a copy: not changed by the feedback
