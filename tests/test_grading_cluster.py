"""Grading on a Dask distributed cluster (a LocalCluster on loopback) gives the local grades."""

import json

import distributed
import nbformat
import pytest

from seasnake_edu.grading import cluster as cluster_module
from seasnake_edu.grading.batch import Settings, grade_batch
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.master import LabMaster

from .test_grading_master import GOOD


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        silence_logs=50,
    ) as c:
        yield c


@pytest.mark.slow
def test_a_cluster_grades_like_this_machine(cluster, tmp_path):
    (tmp_path / "lab00_demo.py").write_text(GOOD)
    master = LabMaster(tmp_path / "lab00_demo.py")
    bundle = write_bundle(master, tmp_path / "bundle")
    subs = []
    for name, nb in (("alice", master.instructor_notebook()), ("bob", master.student_notebook())):
        nbformat.write(nb, str(tmp_path / f"{name}.ipynb"))
        subs.append(tmp_path / f"{name}.ipynb")
    bad = tmp_path / "carol.ipynb"
    bad.write_text("{not a notebook")
    subs.append(bad)
    remote = grade_batch(
        bundle,
        subs,
        tmp_path / "remote",
        Settings(),
        progress=False,
        scheduler=cluster.scheduler_address,
    )
    local = grade_batch(bundle, subs, tmp_path / "local", Settings(jobs=2), progress=False)
    assert [r["total"] for r in remote] == [r["total"] for r in local] == [3, 0, None]
    assert remote[2]["status"] == "failed" and "not a readable notebook" in remote[2]["reason"]
    assert remote[0]["result"]["sandbox"] == local[0]["result"]["sandbox"]
    assert remote[0]["result"]["host"]
    executed = nbformat.read(str(tmp_path / "remote" / "alice" / "executed.ipynb"), 4)
    assert all(
        c.metadata["grading"]["status"] == "ok" for c in executed.cells if c.cell_type == "code"
    )
    results = json.loads((tmp_path / "remote" / "bob" / "results.json").read_text())
    assert results["score"] == 0 and len(results["tests"]) == 2


def test_an_unreachable_scheduler_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setattr(cluster_module, "CONNECT_TIMEOUT", 2)
    (tmp_path / "lab00_demo.py").write_text(GOOD)
    bundle = write_bundle(LabMaster(tmp_path / "lab00_demo.py"), tmp_path / "bundle")
    sub = tmp_path / "a.ipynb"
    sub.write_text("{}")
    with pytest.raises(OSError, match="127.0.0.1:1"):
        grade_batch(
            bundle,
            [sub],
            tmp_path / "out",
            Settings(),
            progress=False,
            scheduler="tcp://127.0.0.1:1",
        )
