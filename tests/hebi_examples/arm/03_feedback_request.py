#!/usr/bin/env python3
# Feedback only when asked (as HEBI's advanced/demos/sweeping_arm_2.py): with the feedback
# frequency at 0 no feedback comes, send_feedback_request() makes the module send one.
import seasnake_edu.sim as hebi

lookup = hebi.Lookup()
group = lookup.get_group_from_names(["SEA-Snake"], ["SA01"])
if group is None:
    print("Group not found: Did you forget to set the module family and name above?")
    exit(1)

group.feedback_frequency = 0.0
unasked = group.get_next_feedback(timeout_ms=50)
print(f"feedback without a request: {unasked}")
answers = 0
for _ in range(5):
    group.send_feedback_request()
    if group.get_next_feedback(timeout_ms=50) is not None:
        answers += 1
print(f"answers to 5 requests: {answers}")
group.feedback_frequency = 100.0
assert unasked is None and answers == 5, (unasked, answers)
