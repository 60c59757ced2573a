#!/usr/bin/env python3
# An arm from a robot config file (as HEBI's kits/arms/ex_gravity_compensation.py and
# ex_home_arm.py): hebi.config.load_config, hebi.arm.create_from_config, a Goal home, then
# the arm's own thread (arm.start / arm.stop) holds it while the main program switches the
# suction cup through its I/O board. Run it with:
#   python -m seasnake_edu.sim --robot arm4 02_arm_from_config.py
import os
from time import sleep

import numpy as np

import seasnake_edu.sim as hebi

lookup = hebi.Lookup()
config_file = os.path.join(os.path.dirname(os.path.realpath(__file__)), "config",
                           "sea_arm_4.cfg.yaml")  # fmt: skip
config = hebi.config.load_config(config_file)
arm = hebi.arm.create_from_config(config, lookup)
home = np.array(config.user_data["home_position"])

goal = hebi.arm.Goal(arm.size)
goal.add_waypoint(t=config.user_data["travel_time"], position=home)
arm.update()
arm.set_goal(goal)
while not arm.at_goal:
    if arm.update():
        arm.send()
print(f"home reached: {np.round(arm.last_feedback.position, 3)}")

# The arm's thread keeps updating and sending while this program does other things.
arm.start()
cup = lookup.get_group_from_names([config.user_data["suction_family"]],
                                  [config.user_data["suction_name"]])  # fmt: skip
vacuum = hebi.GroupCommand(cup.size)
vacuum.io.b.set_int(1, 1)  # pin b1 high: vacuum on
cup.send_command(vacuum)
sleep(0.3)
pin = cup.get_next_feedback().io.b.get_int(1)[0]
vacuum.io.b.set_int(1, 0)
cup.send_command(vacuum)
sleep(0.2)
with arm.lock:  # the thread writes the feedback; read it under the arm's lock
    held = arm.last_feedback.position.copy()
arm.stop()
print(f"suction pin b1 read back while on: {pin}")
print(f"held by the arm's thread: {np.round(held, 3)}")
assert pin == 1, pin
assert np.abs(held - home).max() < 0.02, held
