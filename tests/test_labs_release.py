"""Hidden cases fixed by an instructor secret, and the release students get."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from seasnake_edu.cli import main
from seasnake_edu.grading import checks
from seasnake_edu.grading.build import BuildCheckError, case_digest, release_labs
from seasnake_edu.grading.bundle import write_bundle
from seasnake_edu.grading.master import LabMaster

from .test_grading_master import GOOD

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def restore_digest():
    yield
    checks.use_secret(checks.PUBLIC_DEFAULT)


def _hidden_lengths(digest):
    """The snake lengths lab 1's hidden q4 test draws under ``digest``."""
    checks.use_secret(digest)
    rng = checks.hidden_rng("q4")
    return (1, int(rng.integers(2, 9)), int(rng.integers(9, 21)))


def test_a_secret_changes_the_hidden_cases_and_nothing_else(tmp_path, restore_digest):
    a, b = checks.secret_digest(b"course A"), checks.secret_digest(b"course B")
    assert a != b and checks.PUBLIC_DEFAULT not in (a, b)
    draws = {d: [_hidden_lengths(d) for _ in range(2)] for d in (a, b, checks.PUBLIC_DEFAULT)}
    assert all(x[0] == x[1] for x in draws.values()), "a digest gives the same cases every time"
    seeds = {checks.use_secret(d) or checks.hidden_seed("q4") for d in (a, b)}
    assert len(seeds) == 2
    master = LabMaster(ROOT / "solutions" / "lab01_kinematics.py")
    bundle = write_bundle(master, tmp_path / "bundle", a)
    text = (bundle / "tests.py").read_text()
    assert f'use_secret("{a}")' in text and "course A" not in text
    public = write_bundle(master, tmp_path / "public")
    assert f'use_secret("{checks.PUBLIC_DEFAULT}")' in (public / "tests.py").read_text()
    for bad in ("", "xyz", "0" * 63):
        with pytest.raises(ValueError, match="64 hex digits"):
            checks.use_secret(bad)
    with pytest.raises(ValueError, match="non-empty"):
        checks.secret_digest(b"  ")


def test_the_secret_comes_from_a_file_or_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv("SEASNAKE_EDU_SECRET", raising=False)
    digest, source = case_digest()
    assert digest is None and "public default" in source
    secret = tmp_path / "secret.txt"
    secret.write_bytes(b"let me in\n")
    assert case_digest(secret) == (
        checks.secret_digest(b"let me in\n"),
        f"the instructor secret in {secret}",
    )
    monkeypatch.setenv("SEASNAKE_EDU_SECRET", "from the environment")
    assert case_digest()[0] == checks.secret_digest(b"from the environment")
    assert case_digest(secret)[0] == checks.secret_digest(b"let me in\n")  # the file wins
    with pytest.raises(FileNotFoundError, match="does not exist"):
        case_digest(tmp_path / "missing")


def test_labs_build_says_where_the_hidden_cases_come_from(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("SEASNAKE_EDU_SECRET", raising=False)
    masters = tmp_path / "masters"
    masters.mkdir()
    (masters / "lab00_demo.py").write_text(GOOD)
    secret = tmp_path / "secret"
    secret.write_text("s3cret")
    args = ["labs", "build", "--masters", str(masters), "--labs", str(tmp_path / "labs")]
    args += ["--graders", str(tmp_path / "graders"), "--no-check"]
    assert main(args) == 0
    assert "hidden cases: the public default" in capsys.readouterr().out
    assert main([*args, "--secret", str(secret)]) == 0
    assert f"hidden cases: the instructor secret in {secret}" in capsys.readouterr().out
    tests = (tmp_path / "graders" / "lab00_demo" / "tests.py").read_text()
    assert checks.secret_digest(b"s3cret") in tests


def test_the_release_holds_the_student_notebooks_and_nothing_hidden(tmp_path, capsys):
    out = tmp_path / "release"
    assert main(["labs", "release", str(out), "--masters", str(ROOT / "solutions")]) == 0
    names = sorted(p.name for p in out.iterdir())
    masters = sorted(ROOT.joinpath("solutions").glob("lab*.py"))
    assert names == ["README.md", *(f"{m.stem}.ipynb" for m in masters)]
    assert len(masters) >= 5
    for path in out.glob("*.ipynb"):
        master = LabMaster(ROOT / "solutions" / f"{path.stem}.py")
        text = path.read_text()
        nb = json.loads(text)
        tags = {t for c in nb["cells"] for t in c.get("metadata", {}).get("tags", [])}
        assert tags <= {"starter", "public_test"}
        assert not [t.name for t in master.tests if t.hidden and t.name in text]
        solution_lines = {
            line.strip()
            for c in master.nb.cells
            if c.metadata.get("tags") == ["solution"]
            for line in c.source.splitlines()
            if len(line.strip()) > 30
        }
        starter_lines = {
            line.strip()
            for c in master.nb.cells
            for line in c.source.splitlines()
            if c.metadata.get("tags") != ["solution"]
        }
        leaked = [s for s in solution_lines - starter_lines if json.dumps(s)[1:-1] in text]
        assert not leaked, leaked
        assert all(not c.get("outputs") for c in nb["cells"] if c["cell_type"] == "code")
    assert re.search(r"lab01_kinematics\.ipynb", (out / "README.md").read_text())


def test_a_release_that_would_show_a_hidden_test_is_refused(tmp_path):
    masters = tmp_path / "masters"
    masters.mkdir()
    text = GOOD.replace("# # A lab", "# # A lab\n# (graded by test_q2_hidden_check)")
    (masters / "lab00_demo.py").write_text(text)
    with pytest.raises(BuildCheckError, match="hidden test test_q2_hidden_check"):
        release_labs(masters, tmp_path / "out")


def test_hidden_rng_is_a_numpy_generator(restore_digest):
    assert isinstance(checks.hidden_rng("q1"), np.random.Generator)
    with pytest.raises(ValueError, match="label"):
        checks.hidden_seed("")
