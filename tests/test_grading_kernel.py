"""One submission's kernel: errors, hangs, crashes and broken kernels cost only their cells."""

import nbformat
import pytest

from seasnake_edu.grading.checks import StudentError
from seasnake_edu.grading.kernel import MAX_OUTPUT_CHARS, KernelStudent, Limits, SubmissionKernel

CELLS = [
    "import numpy as np\nbase = 3",  # 0 ok
    "1 / 0",  # 1 error, kept
    "import signal\nsignal.signal(signal.SIGINT, signal.SIG_IGN)\nlost = 1\nwhile True:\n    pass",
    "kept = base + 1\ndef slow(n):\n    while n:\n        pass\n    return 7",  # 3 ok
    "import os\nos._exit(3)",  # 4 kernel died
    "hog = []\nwhile True:\n    hog.append(bytearray(2**26))",  # 5 out of memory
    "import json\njson.loads = lambda *a, **k: {}",  # 6: the kernel can no longer read messages
    "after = kept * 2",  # 7: must still run
]


@pytest.fixture(scope="module")
def graded():
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in CELLS])
    # run as the test's own user: outside the worker's namespace (see sandbox.py) another
    # user may not reach the interpreter
    kernel = SubmissionKernel(nb, Limits(cell_timeout=4, total_timeout=200, memory_mb=1500))
    records = kernel.run_cells()
    yield kernel, {r.index: r for r in records}, nb
    kernel.close()


def test_each_bad_cell_is_recorded_and_skipped(graded):
    _, rec, _ = graded
    statuses = [rec[i].status for i in range(len(CELLS))]
    assert statuses[:6] == ["ok", "error", "timeout", "ok", "kernel died", "out of memory"]
    # cell 6 looked fine, but broke the kernel: found when cell 7 could not run
    assert rec[6].status == "broke the kernel" and rec[7].status == "ok"


def test_later_cells_see_earlier_good_cells_only(graded):
    kernel, _, _ = graded
    student = KernelStudent(kernel)
    assert student.eval("[base, kept, after]") == [3, 4, 8]
    with pytest.raises(StudentError, match="NameError"):
        student.eval("lost")


def test_a_hanging_call_fails_alone(graded):
    kernel, _, _ = graded
    student = KernelStudent(kernel)
    with pytest.raises(StudentError, match="timeout"):
        student.call("slow", 1)
    assert student.call("slow", 0) == 7  # restarted and replayed
    assert student.eval("after") == 8


def test_outputs_of_the_grader_stay_out_of_the_notebook(graded):
    _, _, nb = graded
    text = "".join(o.get("text", "") for c in nb.cells for o in c.get("outputs", []))
    assert "seasnake_reply" not in text and len(text) < 2000


def test_requests_must_name_a_function():
    kernel = SubmissionKernel(nbformat.v4.new_notebook(), Limits())
    try:
        with pytest.raises(ValueError, match="function name"):
            KernelStudent(kernel).call("not a name")
        with pytest.raises(ValueError, match="expression string"):
            KernelStudent(kernel).eval(3)
    finally:
        kernel.close()


def test_kernel_runs_under_its_limits(graded):
    kernel, _, _ = graded
    student = KernelStudent(kernel)
    rlimit = "__import__('resource').getrlimit(__import__('resource').RLIMIT_AS)"
    assert student.eval(rlimit) == [1500 * 2**20] * 2
    status = student.eval("open('/proc/self/status').read()")
    assert "NoNewPrivs:\t1" in status
    assert student.eval("__import__('os').getcwd()") == kernel.home


def test_an_output_flood_is_cut_and_grading_goes_on():
    flood = "while True:\n    print('x' * 10000)"
    nb = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_code_cell(flood), nbformat.v4.new_code_cell("after = 1")]
    )
    with SubmissionKernel(nb, Limits(cell_timeout=15, total_timeout=100)) as kernel:
        kernel.run_cells()
        kept = sum(len(o.get("text", "")) for o in nb.cells[0].outputs)
        assert kept <= MAX_OUTPUT_CHARS + 20_000
        assert KernelStudent(kernel).eval("after") == 1


@pytest.mark.parametrize("figures", [True, False])
def test_a_kernel_without_figures_draws_none(figures):
    import dataclasses

    from seasnake_edu.grading.kernel import Placement

    plot = "import matplotlib.pyplot as plt\nplt.plot([0, 1], [1, 0])\nplt.show()\ndone = 1"
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(plot)])
    placement = dataclasses.replace(Placement.temporary(), figures=figures)
    with SubmissionKernel(nb, Limits(cell_timeout=60, total_timeout=100), placement) as kernel:
        kernel.run_cells()
        assert KernelStudent(kernel).eval("done") == 1
    images = [o for o in nb.cells[0].outputs if "image/png" in o.get("data", {})]
    assert len(images) == (1 if figures else 0)
