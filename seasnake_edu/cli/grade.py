"""``seasnake-edu grade LAB SUBMISSION... --out DIR``: grade a class's notebooks."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path


def register(sub):
    p = sub.add_parser(
        "grade",
        help="grade submitted notebooks of a lab",
        description="Grade each submitted notebook in its own sandboxed kernel (time and memory "
        "limits, no network) with the lab's public and hidden tests. Writes DIR/grades.csv, "
        "DIR/grades.json and, per submission, results.json (Gradescope format) and "
        "executed.ipynb.",
    )
    p.add_argument(
        "lab",
        help="a lab name (lab01_kinematics: its master in --masters is used) "
        "or the folder of a grader bundle (from `seasnake-edu labs build`)",
    )
    p.add_argument(
        "submissions", nargs="+", type=Path, help="notebooks (.ipynb), or folders searched for them"
    )
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--jobs", type=int, default=1, help="submissions graded at once (default 1)")
    p.add_argument(
        "--timeout",
        type=float,
        default=60.0,
        help="seconds allowed per cell and per test request (default 60)",
    )
    p.add_argument(
        "--total-timeout",
        type=float,
        default=600.0,
        help="seconds allowed for all cells, and again for all tests (default 600)",
    )
    p.add_argument(
        "--memory-mb",
        type=int,
        default=2048,
        help="memory of each kernel process and, as root, of all a submission's processes "
        "together, in MB (default 2048)",
    )
    p.add_argument(
        "--masters",
        type=Path,
        default=Path("solutions"),
        help="folder of lab masters, for a lab given by name (default: solutions)",
    )
    p.add_argument(
        "--sandbox",
        choices=("root", "userns", "none"),
        default=None,
        help="isolation (default: the strongest this machine allows)",
    )
    p.add_argument(
        "--secret",
        type=Path,
        default=None,
        metavar="FILE",
        help="instructor secret that fixes the hidden cases, for a lab given by name "
        "(default: $SEASNAKE_EDU_SECRET, else the public default)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="grade on a Dask distributed cluster (tcp://HOST:8786): one task per submission, "
        "each graded in a sandbox on its worker's machine",
    )
    p.add_argument(
        "--no-fork-server",
        action="store_true",
        help="start every kernel and test process anew, instead of forking them from servers "
        "that have the course's imports done (as root; slower, the same isolation)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _notebooks(paths) -> list[Path]:
    found = []
    for p in paths:
        if p.is_dir():
            found += sorted(q for q in p.rglob("*.ipynb") if ".ipynb_checkpoints" not in q.parts)
        elif p.exists():
            found.append(p)
        else:
            raise FileNotFoundError(f"submission {p} does not exist")
    if not found:
        raise ValueError("no notebooks (.ipynb) among the submissions given")
    return found


def run(args: argparse.Namespace) -> int:
    from ..grading.batch import Settings, grade_batch
    from ..grading.bundle import write_bundle
    from ..grading.master import LabMaster

    settings = Settings(
        cell_timeout=args.timeout,
        total_timeout=args.total_timeout,
        memory_mb=args.memory_mb,
        jobs=args.jobs,
        mode=args.sandbox,
        **({"fork_server": False} if args.no_fork_server else {}),
    )
    submissions = _notebooks(args.submissions)
    with tempfile.TemporaryDirectory(prefix="seasnake-grader-") as tmp:
        bundle = Path(args.lab)
        if not bundle.is_dir():
            master = args.masters / f"{args.lab}.py"
            if not master.is_file():
                raise FileNotFoundError(
                    f"{args.lab} is neither a grader bundle folder nor a lab "
                    f"master in {args.masters}"
                )
            from ..grading.build import case_digest

            digest, source = case_digest(args.secret)
            print(f"hidden cases: {source}")
            bundle = write_bundle(LabMaster(master), Path(tmp) / "bundle", digest)
        rows = grade_batch(
            bundle,
            submissions,
            args.out,
            settings,
            progress=not args.no_progress,
            scheduler=args.scheduler,
        )
    graded = sum(r["status"] == "graded" for r in rows)
    for r in rows:
        if r["status"] != "graded":
            print(f"NOT GRADED {r['submission']}: {r['reason']}")
    print(f"graded {graded} of {len(rows)} submissions; wrote {args.out / 'grades.csv'}")
    return 0 if graded == len(rows) else 1
