#!/usr/bin/env python3
# A feedback handler called in the background (as HEBI's basic/02d_feedback_background.py):
# the main program only sleeps; the handler counts the feedback it gets at the set rate.
import threading
from time import sleep

import seasnake_edu.sim as hebi

lookup = hebi.Lookup()
sleep(0.2)

group = lookup.get_group_from_names(["SEA-Snake"], ["SA01", "SA02"])
if group is None:
    print("Group not found: Did you forget to set the module family and names above?")
    exit(1)

count = 0
threads = set()
latest_gyro = [0, 0, 0]
lock = threading.Lock()


def feedback_handler(group_feedback):
    global count, latest_gyro
    with lock:
        count += 1
        threads.add(threading.get_ident())
        latest_gyro = group_feedback.gyro[0].copy()


group.feedback_frequency = 50.0
group.add_feedback_handler(feedback_handler)
sleep(1.0)
with lock:
    calls_at_50 = count
    count = 0
print(f"handler calls in 1 s at 50 Hz: {calls_at_50}; gyro {latest_gyro}")
assert 40 <= calls_at_50 <= 55, calls_at_50
assert threading.get_ident() not in threads  # called from the feedback thread, not ours

group.feedback_frequency = 0.0  # no more feedback
sleep(0.1)
with lock:
    count = 0
sleep(0.3)
group.get_next_feedback(timeout_ms=0)  # (drops a sample taken just before the switch)
print(f"handler calls in 0.3 s at 0 Hz: {count}")
assert count == 0
assert group.get_next_feedback(timeout_ms=50) is None
group.clear_feedback_handlers()
