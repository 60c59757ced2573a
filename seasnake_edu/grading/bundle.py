"""The grader bundle of a lab, and its Gradescope autograder package.

A bundle is a folder::

    grader.json   lab name, questions, points, and every test (name, question, points, hidden)
    tests.py      the public and hidden tests (pytest; they take a ``student`` fixture)
    pytest.ini    empty, so no project configuration leaks into grading

:func:`write_gradescope` adds what Gradescope runs: ``setup.sh`` (installs this
package from the copy inside the zip) and ``run_autograder`` (grades
``/autograder/submission/*.ipynb`` into ``/autograder/results/results.json``).
"""

from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

from .master import LabMaster

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Gradescope entry point: grade the one notebook in /autograder/submission.
# (AUTOGRADER_ROOT moves the whole layout, for trying the autograder off Gradescope.)
set -u
AG="${AUTOGRADER_ROOT:-/autograder}"
chmod -R go-rwx "$AG/source"   # the kernel's user must not read the tests
python3 -m seasnake_edu.grading.gradescope \\
    --bundle "$AG/source/grader" \\
    --submission "$AG/submission" \\
    --results "$AG/results/results.json"
"""

SETUP_SH = """#!/usr/bin/env bash
# Gradescope image setup: Python and this package with its dependencies.
set -eu
apt-get update && apt-get install -y python3 python3-pip util-linux
python3 -m pip install /autograder/source/package
"""


def write_bundle(master: LabMaster, folder, case_digest: str | None = None) -> Path:
    """Write ``master``'s grader bundle into ``folder`` (created; replaced if it exists).

    ``case_digest`` (from the instructor's secret, see :func:`~.checks.secret_digest`)
    fixes the hidden cases; the bundle is owner-only, so the digest stays the grader's.
    """
    folder = Path(folder)
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    (folder / "grader.json").write_text(json.dumps(master.grader_spec(), indent=1) + "\n")
    (folder / "tests.py").write_text(master.test_module(case_digest))
    (folder / "pytest.ini").write_text("[pytest]\n")
    _private(folder)
    return folder


def _private(path: Path):
    """Owner-only permissions: a kernel running as another user cannot read the tests."""
    path.chmod(0o700 if path.is_dir() else 0o600)
    if path.is_dir():
        for child in path.iterdir():
            _private(child)


def read_bundle(folder) -> dict:
    """A bundle's ``grader.json``, after checking the folder is a bundle."""
    folder = Path(folder)
    for name in ("grader.json", "tests.py", "pytest.ini"):
        if not (folder / name).is_file():
            raise FileNotFoundError(f"{folder} is not a grader bundle: {name} is missing")
    return json.loads((folder / "grader.json").read_text())


def _package_root() -> Path:
    import seasnake_edu

    return Path(seasnake_edu.__file__).resolve().parents[1]


def write_gradescope(master: LabMaster, zip_path, case_digest: str | None = None) -> Path:
    """Write the Gradescope autograder zip for ``master`` (bundle, package, scripts)."""
    zip_path = Path(zip_path)
    zip_path.parent.mkdir(parents=True, exist_ok=True)
    root = _package_root()
    with zipfile.ZipFile(zip_path, "w", zipfile.ZIP_DEFLATED) as z:

        def add_text(name, text, mode=0o644):
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            info.external_attr = (0o100000 | mode) << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, text)

        add_text("run_autograder", RUN_AUTOGRADER, 0o755)
        add_text("setup.sh", SETUP_SH, 0o755)
        add_text("grader/grader.json", json.dumps(master.grader_spec(), indent=1) + "\n")
        add_text("grader/tests.py", master.test_module(case_digest))
        add_text("grader/pytest.ini", "[pytest]\n")
        add_text("package/pyproject.toml", (root / "pyproject.toml").read_text())
        readme = root / "README.md"  # pyproject names it; pip refuses to build without it
        add_text("package/README.md", readme.read_text() if readme.is_file() else "seasnake_edu\n")
        for path in sorted((root / "seasnake_edu").rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                add_text(f"package/{path.relative_to(root)}", path.read_bytes())
    _private(zip_path)
    return zip_path
