"""The course image's repo2docker configuration (`.binder/`): what it installs runs here."""

import ast
import importlib.util
import os
import re
import shlex
import subprocess
from pathlib import Path

from packaging.requirements import Requirement
from packaging.specifiers import SpecifierSet

ROOT = Path(__file__).resolve().parents[1]
BINDER = ROOT / ".binder"


def test_the_python_version_is_one_the_package_supports():
    (line,) = (BINDER / "runtime.txt").read_text().split()
    version = re.fullmatch(r"python-(3\.\d+)", line)
    assert version, f"runtime.txt must read python-3.X, got {line!r}"
    pyproject = (ROOT / "pyproject.toml").read_text()
    (requires,) = re.findall(r'^requires-python = "([^"]+)"', pyproject, flags=re.M)
    assert SpecifierSet(requires).contains(version.group(1) + ".0")


def test_every_requirement_parses_and_is_installed_here():
    lines = [
        ln.split("#")[0].strip() for ln in (BINDER / "requirements.txt").read_text().splitlines()
    ]
    requirements = [Requirement(ln) for ln in lines if ln]
    assert {r.name for r in requirements} >= {"jupyterlab", "ipywidgets"}
    for r in requirements:
        from importlib.metadata import version

        assert r.specifier.contains(version(r.name)), f"{r} is not what this environment has"


def _commands(script: str) -> list[list[str]]:
    lines = [ln.strip() for ln in script.splitlines()]
    return [shlex.split(ln) for ln in lines if ln and not ln.startswith("#")]


def test_post_build_installs_the_package_and_warms_its_compiled_kernels():
    post = BINDER / "postBuild"
    assert os.access(post, os.X_OK), "repo2docker runs postBuild only if it is executable"
    script = post.read_text()
    assert script.startswith("#!/usr/bin/env bash")
    subprocess.run(["bash", "-n", str(post)], check=True)  # valid shell
    commands = _commands(script)
    assert ["set", "-euo", "pipefail"] in commands, "a failing step must fail the build"
    installs = [c for c in commands if c[:4] == ["python", "-m", "pip", "install"]]
    assert installs and installs[0][-2:] == ["-e", "."], "the package from this repository"
    (warm,) = [c for c in commands if c[:2] == ["python", "-c"]]
    tree = ast.parse(warm[2])
    calls = [n.func for n in ast.walk(tree) if isinstance(n, ast.Call) and hasattr(n.func, "attr")]
    assert any(f.attr == "warm" and getattr(f.value, "id", "") == "compiled" for f in calls)
    assert any(isinstance(n, ast.Assert) for n in ast.walk(tree)), "missing kernels fail it"
    from seasnake_edu.grading import compiled

    assert callable(compiled.warm) and compiled.KERNEL_MODULES
    for module in compiled.KERNEL_MODULES:  # the kernels it compiles exist
        assert importlib.util.find_spec(module) is not None, module
