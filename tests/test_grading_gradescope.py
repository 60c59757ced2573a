"""The Gradescope autograder zip, run in Gradescope's layout under a scratch root.

Gradescope unpacks the zip into ``/autograder/source``, puts the submission in
``/autograder/submission``, runs ``/autograder/source/run_autograder`` and reads
``/autograder/results/results.json`` (its "autograder specifications"). Here the
layout lives under a temporary folder (``AUTOGRADER_ROOT``), and the results are
checked against the documented format.
"""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import nbformat

from seasnake_edu.grading.bundle import write_gradescope
from seasnake_edu.grading.master import LabMaster

from .test_grading_master import GOOD

TOP_LEVEL = {
    "score",
    "execution_time",
    "output",
    "output_format",
    "test_output_format",
    "test_name_format",
    "visibility",
    "stdout_visibility",
    "extra_data",
    "tests",
    "leaderboard",
}
PER_TEST = {
    "score",
    "max_score",
    "status",
    "name",
    "name_format",
    "number",
    "output",
    "output_format",
    "tags",
    "visibility",
    "extra_data",
}
VISIBILITY = {"hidden", "after_due_date", "after_published", "visible"}


def check_results_format(results: dict):
    """Assert ``results`` is a results.json Gradescope accepts; return the total score."""
    assert set(results) <= TOP_LEVEL, set(results) - TOP_LEVEL
    assert isinstance(results["score"], (int, float))
    assert isinstance(results.get("output", ""), str)
    for key in ("visibility", "stdout_visibility"):
        assert results.get(key, "visible") in VISIBILITY, (key, results.get(key))
    total = 0.0
    for test in results.get("tests", []):
        assert set(test) <= PER_TEST, set(test) - PER_TEST
        assert isinstance(test["name"], str) and test["name"]
        assert isinstance(test["score"], (int, float)) and isinstance(
            test["max_score"], (int, float)
        )
        assert 0 <= test["score"] <= test["max_score"]
        assert test.get("status", "passed") in ("passed", "failed")
        assert test.get("visibility", "visible") in VISIBILITY
        assert isinstance(test.get("output", ""), str)
        total += test["score"]
    if results.get("tests"):
        assert abs(total - results["score"]) < 1e-9, (total, results["score"])
    json.dumps(results, allow_nan=False)  # strict JSON: no NaN or infinity
    return results["score"]


def _run_autograder(tmp_path, notebook):
    (tmp_path / "lab00_demo.py").write_text(GOOD)
    master = LabMaster(tmp_path / "lab00_demo.py")
    root = tmp_path / "autograder"
    source, submission, results = root / "source", root / "submission", root / "results"
    for folder in (source, submission, results):
        folder.mkdir(parents=True)
    with zipfile.ZipFile(write_gradescope(master, tmp_path / "ag.zip")) as z:
        z.extractall(source)
    (source / "run_autograder").chmod(0o755)
    if notebook is not None:
        nbformat.write(notebook(master), str(submission / "submission.ipynb"))
    # the package is installed here already; on Gradescope setup.sh installs it from the zip
    env = {**os.environ, "AUTOGRADER_ROOT": str(root)}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    done = subprocess.run(
        ["bash", str(source / "run_autograder")],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads((results / "results.json").read_text()), source


def test_the_autograder_grades_a_submission_in_gradescopes_layout(tmp_path):
    results, source = _run_autograder(tmp_path, lambda m: m.instructor_notebook())
    assert check_results_format(results) == 3
    assert [(t["max_score"], t["visibility"]) for t in results["tests"]] == [
        (1, "visible"),
        (2, "after_published"),
    ]
    assert oct((source / "grader" / "tests.py").stat().st_mode & 0o077) == "0o0"


def test_a_missing_notebook_is_reported_not_scored_silently(tmp_path):
    results, _ = _run_autograder(tmp_path, None)
    assert check_results_format(results) == 0
    assert results["output"].startswith("NOT GRADED")


def test_setup_installs_the_package_from_inside_the_zip(tmp_path):
    (tmp_path / "lab00_demo.py").write_text(GOOD)
    with zipfile.ZipFile(
        write_gradescope(LabMaster(tmp_path / "lab00_demo.py"), tmp_path / "z")
    ) as z:
        setup = z.read("setup.sh").decode()
        names = set(z.namelist())
    assert "pip install /autograder/source/package" in setup
    assert {
        "package/pyproject.toml",
        "package/README.md",
        "package/seasnake_edu/__init__.py",
    } <= names
