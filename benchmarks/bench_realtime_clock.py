"""How late the simulator's real-time clock hands over feedback, at 100 Hz on this machine.

A 16-module snake runs on the real-time clock (``hebi.start(realtime=True)``) while a
script does what a script for real modules does: a control loop paced by
``get_next_feedback`` sends sidewinding commands, and a feedback handler counts the
samples in the background. Reported: the clock's lateness (wall time at which each sample
was handed over, less its instant on the wall clock: max, 99th percentile, mean), its
slips (times it fell more than 0.25 s behind and dropped time), the handler's rate, and
the main loop's period (mean, max).

Run: ``python benchmarks/bench_realtime_clock.py [--seconds 20] [--modules 16]``
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout


def run(seconds: float, n_modules: int, frequency: float) -> dict:
    import seasnake_edu.sim as hebi
    from seasnake_edu import gaits
    from seasnake_edu.sim.clock import clock_of

    robot = hebi.start(n_modules=n_modules, seed=0, realtime=True)
    try:
        group = hebi.Lookup().get_group_from_family("SEA-Snake")
        group.feedback_frequency = frequency
        gait = gaits.get("sidewinding")
        count = [0]
        group.add_feedback_handler(lambda fbk: count.__setitem__(0, count[0] + 1))
        clock = clock_of(robot)
        time.sleep(0.5)  # the kernels warm up
        clock.reset_stats()
        count[0] = 0
        cmd = hebi.GroupCommand(n_modules)
        fbk = None
        periods = []
        start = last = time.perf_counter()
        while time.perf_counter() - start < seconds:
            fbk = group.get_next_feedback(reuse_fbk=fbk)
            now = time.perf_counter()
            periods.append(now - last)
            last = now
            t = now - start
            cmd.position = gait.angles(t, n_modules) * min(t, 1.0)
            group.send_command(cmd)
        wall = time.perf_counter() - start
        stats = clock.stats()
        group.clear_feedback_handlers()
        return {**stats, "handler_rate": count[0] / wall, "loop_mean": float(np.mean(periods[1:])),
                "loop_max": float(np.max(periods[1:]))}  # fmt: skip
    finally:
        robot.close()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--modules", type=int, default=16)
    parser.add_argument("--frequency", type=float, default=100.0)
    args = parser.parse_args()
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    r = run(args.seconds, args.modules, args.frequency)
    print(f"{args.modules} modules, {args.frequency:g} Hz, {args.seconds:g} s: "
          f"lateness max {r['max'] * 1e3:.2f} ms, p99 {r['p99'] * 1e3:.2f} ms, "
          f"mean {r['mean'] * 1e3:.3f} ms over {r['samples']} samples, {r['slips']} slips; "
          f"handler {r['handler_rate']:.1f} Hz; main loop period mean "
          f"{r['loop_mean'] * 1e3:.2f} ms, max {r['loop_max'] * 1e3:.2f} ms")  # fmt: skip
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
