#!/usr/bin/env python3
# A loop paced by sleep(), not by feedback (as HEBI's command examples with a plain sleep):
# on the real-time clock the snake moves while the script sleeps, and once the script stops
# commanding, the command lifetime runs out and the modules go limp.
from math import pi
from time import sleep, time

import numpy as np

import seasnake_edu.sim as hebi

lookup = hebi.Lookup()
sleep(0.2)  # (HEBI's examples wait 2 s for the module list; the simulated one is there)

family_name = "SEA-Snake"
group = lookup.get_group_from_family(family_name)
if group is None:
    print("Group not found: Did you forget to set the module family above?")
    exit(1)

group.command_lifetime = 200  # [ms]
group_command = hebi.GroupCommand(group.size)
amp = 0.4  # [rad]
freq = 2 * pi * 0.5  # [rad/s]
phase = np.arange(group.size) * pi / 4

duration = 1.5  # [s]
start = time()
t = 0.0
while t < duration:
    group_command.position = amp * np.sin(freq * t + phase)
    group.send_command(group_command)
    sleep(0.01)
    t = time() - start

fbk = group.get_next_feedback()
error = np.abs(fbk.position - amp * np.sin(freq * (time() - start) + phase))
print(f"tracking error while commanded: max {error.max():.3f} rad")
assert error.max() < 0.25, error

# Stop commanding: after command_lifetime the modules report no target any more (limp).
sleep(0.4)
fbk = group.get_next_feedback()
print(f"targets after the lifetime: {int(np.isfinite(fbk.position_command).sum())} set")
assert not np.isfinite(fbk.position_command).any()
print(f"simulated time now {float(fbk.hardware_receive_time[0]):.2f} s")
