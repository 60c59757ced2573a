"""The instructor demos: stored without outputs, each runs top to bottom in a kernel.

Each notebook is executed with its ``parameters`` cell replaced by a short run (the
notebooks' own values are for class: 8–12 simulated seconds); each must take at most 15 s
of the kernel's CPU (its imports included). CPU time, not wall time: on a shared machine
the wall clock measures the neighbours.
"""

import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

DEMOS = Path(__file__).resolve().parents[1] / "course" / "demos"

QUICK = {
    "snake_3d.ipynb": 'GAITS = ["sidewinding"]\nSECONDS = 1.0\nMODULES = 6',
    "gait_explorer.ipynb": 'BASE = "sidewinding"\nSIM_SECONDS = 0.5\nMODULES = 6',
    "live_estimator.ipynb": (
        "SECONDS = 1.5\nMODULES = 4\nUNPLUG_MODULE = 2\nUNPLUG_AT = 0.5\nUNPLUG_FOR = 0.6\n"
        'FILTER = "ssukf"'
    ),
    "sea_bench.ipynb": "STEP_SECONDS = 0.3\nSTALL_CYCLES = 1\nSTALL_ON = 2.0\nSTALL_OFF = 1.0",
}


def test_every_demo_is_stored_without_outputs_and_has_a_quick_run():
    names = sorted(p.name for p in DEMOS.glob("*.ipynb"))
    assert names == sorted(QUICK)
    for name in names:
        nb = nbformat.read(DEMOS / name, as_version=4)
        nbformat.validate(nb)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert cell.outputs == [] and cell.execution_count is None, name
        (params,) = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
        assert set(_names(params.source)) == set(_names(QUICK[name])), name


def _names(source):
    return [ln.split("=")[0].strip() for ln in source.splitlines() if "=" in ln]


def _outputs(nb, kind):
    return [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if kind(o)]


@pytest.mark.parametrize("name", sorted(QUICK))
def test_the_demo_runs_top_to_bottom_quickly(name, tmp_path):
    nb = nbformat.read(DEMOS / name, as_version=4)
    (params,) = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    params.source = QUICK[name]
    # the kernel reports its own CPU time (all its threads) at the end
    nb.cells.append(nbformat.v4.new_code_cell("import time; print('cpu', time.process_time())"))
    start = time.perf_counter()
    client = NotebookClient(
        nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": tmp_path}}
    )
    client.execute()
    wall = time.perf_counter() - start
    cpu = float(nb.cells[-1].outputs[0]["text"].split()[1])
    assert cpu <= 15, f"{name} took {cpu:.1f} s of CPU ({wall:.1f} s of wall time)"
    errors = _outputs(nb, lambda o: o.output_type == "error")
    assert not errors, errors
    pictures = _outputs(nb, lambda o: "image/png" in o.get("data", {}))
    # a figure drawn by a slider's callback lands in its output widget's state
    widget_state = str(nb.metadata.get("widgets", {}))
    assert pictures or "image/png" in widget_state, f"{name} drew no figure"
    if name == "snake_3d.ipynb":  # the 3-D animation is shown
        pages = _outputs(nb, lambda o: "srcdoc=" in o.get("data", {}).get("text/html", ""))
        assert pages
    if name in ("gait_explorer.ipynb", "sea_bench.ipynb"):  # the sliders are shown
        widgets = _outputs(
            nb, lambda o: "application/vnd.jupyter.widget-view+json" in o.get("data", {})
        )
        assert widgets
