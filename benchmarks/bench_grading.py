"""Grading speed: seconds per submission, and a batch of 50 with --jobs 2, for each lab.

Usage::

    python benchmarks/bench_grading.py                        # every lab, 50 submissions
    python benchmarks/bench_grading.py --n 10 --labs lab01    # a quicker look
    python benchmarks/bench_grading.py --no-fork-server       # each kernel started anew

The batch is half solved notebooks, half untouched student notebooks (the
untouched ones run every cell too, and fail every test). Prints a Markdown
table for benchmarks/RESULTS.md, with the machine's load average. The default
settings are measured (as root: kernels and tests forked from fork servers, see
``seasnake_edu/grading/zygote.py``); ``--no-fork-server`` starts every process anew.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from seasnake_edu.grading.batch import Settings, grade_batch  # noqa: E402
from seasnake_edu.grading.build import notebook_text  # noqa: E402
from seasnake_edu.grading.bundle import write_bundle  # noqa: E402
from seasnake_edu.grading.master import find_masters  # noqa: E402
from seasnake_edu.grading.sandbox import detect_mode  # noqa: E402


def batch(master, folder: Path, n: int) -> list[Path]:
    solved = notebook_text(master.instructor_notebook())
    untouched = notebook_text(master.student_notebook())
    paths = []
    for k in range(n):
        path = folder / f"student{k:03d}.ipynb"
        path.write_text(solved if k % 2 == 0 else untouched)
        paths.append(path)
    return paths


def timed(bundle, subs, out, jobs, settings):
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    rows = grade_batch(bundle, subs, out, Settings(jobs=jobs, **settings), progress=False)
    wall = time.perf_counter() - t0
    assert all(r["status"] == "graded" for r in rows), [r["reason"] for r in rows]
    per = [r["result"]["wall_seconds"] for r in rows]
    return wall, per, load


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--n", type=int, default=50)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--labs", nargs="*", default=None, help="masters whose names start so")
    p.add_argument("--no-fork-server", action="store_true", help="start every process anew")
    args = p.parse_args()
    settings = {"fork_server": False} if args.no_fork_server else {}
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
        f"sandbox mode {detect_mode()}; fork servers {'off' if args.no_fork_server else 'on'}"
        f" (as root); {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"
    )
    print()
    print(
        "| lab | a batch of one: wall s (solved / untouched) "
        f"| batch of {args.n}, --jobs {args.jobs}: wall s | s per submission | load avg |"
    )
    print("|---|---|---|---|---|")
    for master in find_masters(ROOT / "solutions"):
        if args.labs is not None and not master.name.startswith(tuple(args.labs)):
            continue
        tmp = Path(tempfile.mkdtemp(prefix="bench-grading-"))
        try:
            bundle = write_bundle(master, tmp / "bundle")
            (tmp / "one").mkdir()
            solved, untouched = batch(master, tmp / "one", 2)  # each graded alone
            alone = [
                timed(bundle, [sub], tmp / f"out-{sub.stem}", 1, settings)[0]
                for sub in (solved, untouched)
            ]
            (tmp / "many").mkdir()
            subs = batch(master, tmp / "many", args.n)
            wall, _, load = timed(bundle, subs, tmp / "out2", args.jobs, settings)
            print(
                f"| {master.name} | {alone[0]:.1f} / {alone[1]:.1f} | {wall:.0f} | "
                f"{wall / args.n:.2f} | {load:.1f} → {os.getloadavg()[0]:.1f} |",
                flush=True,
            )
        finally:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
