"""Speed of the snake estimator and of outlier detection; the orientation-error tables.

Run from the repository root::

    python benchmarks/bench_estimation.py            # timings (a few seconds)
    python benchmarks/bench_estimation.py --tables   # and Tables 4.1-4.6 (many minutes)

BLAS is limited to one thread before numpy is imported, so the figures are for
one core.
"""

import os

for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from seasnake_edu.datasets import synthetic_trial  # noqa: E402
from seasnake_edu.estimation import SnakeEstimator, leave_one_out_distances  # noqa: E402


def time_filters(steps=400, warmup=50, n_modules=16, compiled=True):
    """Mean wall and CPU time per update (s) for each filter on a mixed-gait trial.

    CPU time (``time.process_time``) is what the step costs on one core; on a
    machine shared with other jobs the wall time is longer by the share of the
    core the process did not get. ``compiled=False`` times the numpy code of the
    measurement and process models and of the outlier test (what runs without numba).
    """
    trial = synthetic_trial("mixed", duration=(steps + warmup) * 0.02, n_modules=n_modules)
    out = {}
    for kind in ("ekf", "ukf", "ssukf"):
        est = SnakeEstimator(n_modules, filter=kind)
        est.model.compiled = compiled and est.model.compiled
        if est._outliers is not None:
            est._outliers.compiled = compiled and est._outliers.compiled
        for k in range(warmup):
            est.update(
                trial.position[k],
                trial.accelerometer[k],
                trial.gyro[k],
                trial.dt,
                trial.commanded_velocity[k],
            )
        t0, c0 = time.perf_counter(), time.process_time()
        for k in range(warmup, warmup + steps):
            est.update(
                trial.position[k],
                trial.accelerometer[k],
                trial.gyro[k],
                trial.dt,
                trial.commanded_velocity[k],
            )
        out[kind] = ((time.perf_counter() - t0) / steps, (time.process_time() - c0) / steps)
    return out


def time_outliers(m=112, n_sensors=32, repeats=200, seed=0):
    """Time (s) of the Woodbury and naive leave-one-out distances for the snake's sizes."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, m))
    S = A @ A.T + m * np.eye(m)
    r = rng.normal(size=m)
    blocks = [16 + 3 * i + np.arange(3) for i in range(n_sensors)]
    out = {}
    for method in ("woodbury", "naive"):
        leave_one_out_distances(r, S, blocks, method=method)
        c0 = time.process_time()
        for _ in range(repeats):
            leave_one_out_distances(r, S, blocks, method=method)
        out[method] = (time.process_time() - c0) / repeats
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--steps", type=int, default=400)
    p.add_argument("--tables", action="store_true", help="also compute Tables 4.1-4.6")
    p.add_argument("--duration", type=float, default=60.0)
    p.add_argument("--trials", type=int, default=3)
    args = p.parse_args(argv)
    print(
        f"# {platform.processor() or platform.machine()}, numpy {np.__version__}, "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
    )
    print(f"load average at start: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for compiled, what in ((True, "compiled models"), (False, "numpy models, as without numba")):
        print(f"\nUpdate time per step, 16 modules (one BLAS thread), {what}:")
        print(f"{'filter':<8}{'CPU ms':>9}{'CPU Hz':>9}{'wall ms':>9}{'wall Hz':>9}")
        for kind, (wall, cpu) in time_filters(args.steps, compiled=compiled).items():
            print(
                f"{kind.upper():<8}{1e3 * cpu:>9.2f}{1 / cpu:>9.0f}"
                f"{1e3 * wall:>9.2f}{1 / wall:>9.0f}"
            )
    o = time_outliers()
    print("\nLeave-one-out distances, 32 IMU sensors, 112 measurements (CPU time):")
    for method, t in o.items():
        print(f"{method:<10}{1e6 * t:>10.0f} us")
    print(f"ratio naive / woodbury: {o['naive'] / o['woodbury']:.0f}x")
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")
    if args.tables:
        from seasnake_edu.cli.estimate import print_tables

        print()
        print_tables(duration=args.duration, n_trials=args.trials)


if __name__ == "__main__":
    main()
