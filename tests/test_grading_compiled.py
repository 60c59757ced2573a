"""Jailed kernels and tests load the package's compiled kernels instead of compiling them."""

import json
import os
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from seasnake_edu.grading import compiled
from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.master import LabMaster
from seasnake_edu.grading.sandbox import detect_mode

ROOT = Path(__file__).resolve().parents[1]

# numba's own counters: a kernel loaded from disk is a hit, one compiled afresh a miss
STATS = """
from seasnake_edu.actuator import TestStand
from seasnake_edu.actuator import kernel
TestStand(load="locked").group.get_next_feedback()
stats = kernel.tick_mujoco.stats
print("NUMBA", {"hits": sum(stats.cache_hits.values()), "misses": sum(stats.cache_misses.values())})
"""

SMALL = """
from seasnake_edu.actuator import kernel
kernel.motor_friction(1e-3, 0.02, 0.05, 0.1, 0.0)
stats = kernel.motor_friction.stats
print("NUMBA", {"hits": sum(stats.cache_hits.values()), "misses": sum(stats.cache_misses.values())})
"""


def _stats(text: str) -> dict:
    line = next(x for x in text.splitlines() if x.startswith("NUMBA "))
    return json.loads(line[len("NUMBA ") :].replace("'", '"'))


def test_every_kernel_is_compiled_once_warm():
    assert compiled.warm() == []
    assert compiled.missing() == []
    assert len(compiled._dispatchers()) >= 15  # the actuator's, the model's, the outlier test's


def test_a_copy_of_the_cache_is_found_through_numba_cache_dir(tmp_path):
    folders = compiled.ready_folders()
    dest = compiled.copy_cache(tmp_path / "copy", folders)
    names = {p.name for p in dest.rglob("*.nbi")}
    assert any(n.startswith("kernel.tick_mujoco-") for n in names)
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA")}
    env[compiled.ENV] = str(dest)
    out = subprocess.run(
        [sys.executable, "-c", STATS], env=env, capture_output=True, text=True, check=True
    )
    assert _stats(out.stdout) == {"hits": 1, "misses": 0}
    for cache, want in (
        (dest, {"hits": 1, "misses": 0}),
        (tmp_path / "empty", {"hits": 0, "misses": 1}),
    ):
        env[compiled.ENV] = str(cache)  # and the counter does tell a compile apart
        out = subprocess.run(
            [sys.executable, "-c", SMALL], env=env, capture_output=True, text=True, check=True
        )
        assert _stats(out.stdout) == want


@pytest.mark.skipif(
    detect_mode() not in ("root", "userns"), reason="jails need Linux namespaces (CI has them)"
)
def test_a_jailed_kernel_loads_the_compiled_kernels(tmp_path):
    master = LabMaster(ROOT / "solutions" / "lab01_kinematics.py")
    bundle = write_bundle(master, tmp_path / "bundle")
    nb = master.student_notebook()
    nb.cells.append(nbformat.v4.new_code_cell(STATS))
    sub = tmp_path / "student.ipynb"
    sub.write_text(nbformat.writes(nb))
    rows = grade_batch(bundle, [sub], tmp_path / "out", Settings(jobs=1), progress=False)
    assert rows[0]["status"] == "graded", rows[0]
    executed = nbformat.read(str(tmp_path / "out" / "student" / "executed.ipynb"), 4)
    text = "".join(
        o.get("text", "") for c in executed.cells if c.cell_type == "code" for o in c.outputs
    )
    assert _stats(text) == {"hits": 1, "misses": 0}


LOAD_SAVED = """
from seasnake_edu.grading import compiled
from seasnake_edu.actuator import kernel
loaded = compiled.load_saved()
ready = len(kernel.tick_mujoco.overloads)  # before any call
kernel.motor_friction(1e-3, 0.02, 0.05, 0.1, 0.0)
stats = kernel.motor_friction.stats
print("NUMBA", {"loaded": loaded, "ready": ready, "misses": sum(stats.cache_misses.values())})
"""


def test_the_saved_kernels_load_without_a_call_and_compile_nothing(tmp_path):
    # what a fork server does once for its children
    dest = compiled.copy_cache(tmp_path / "copy", compiled.ready_folders())
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA")}
    env[compiled.ENV] = str(dest)
    out = subprocess.run(
        [sys.executable, "-c", LOAD_SAVED], env=env, capture_output=True, text=True, check=True
    )
    stats = _stats(out.stdout)
    assert stats["loaded"] >= len(compiled._dispatchers()) and stats["ready"] >= 1, stats
    assert stats["misses"] == 0, stats
