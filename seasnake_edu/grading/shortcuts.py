"""Questions that teach something the library already does: graded without the library's answer.

A test cell of a lab master says what its question asks the student to write::

    teaches("q3", "seasnake_edu.kinematics.SnakeKinematics", "pinocchio")

While the grader calls the student's code for that question, those references
are unavailable to it. The tests of the question talk to a second kernel of the
same submission, which runs the same cells in a jail (see :mod:`.jail`) where

* a function or class of a pure-Python module is replaced *in the module's
  source file*, by one whose every function raises :class:`ShortcutError`: an
  alias, an instance, a re-import or a reload all meet the replacement;
* anything else (a compiled function such as ``pinocchio.forwardKinematics``,
  or a whole package such as ``pinocchio``) makes its top-level package a stub:
  it still imports, and any of its attributes raises :class:`ShortcutError`.

The notebook's other cells, and the other questions' tests, run in the
submission's first kernel with the library intact. In sandbox mode ``none``
(no jail) nothing is blocked, and the grader notes so beside the grade.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
from dataclasses import dataclass, field
from pathlib import Path

MESSAGE = (
    "{ref} is unavailable while this question is graded: the question asks you to write it yourself"
)

PACKAGE_STUB = '''"""{name}, made unavailable while a question that teaches it is graded."""


def __getattr__(attr):
    if attr.startswith("__"):
        raise AttributeError(attr)
    from seasnake_edu.grading.shortcuts import ShortcutError, MESSAGE

    raise ShortcutError(MESSAGE.format(ref="{name}." + attr))
'''


class ShortcutError(RuntimeError):
    """The code under test used what its question asks the student to write."""


def teaches(question: str, *references: str) -> None:
    """Declare (in a lab master's test cell) what ``question`` asks the student to write.

    In the notebook this does nothing; the grader reads it from the master and,
    while it grades ``question``, makes ``references`` unavailable to the
    submission (see :mod:`seasnake_edu.grading.shortcuts`).

    Examples
    --------
    >>> teaches("q3", "seasnake_edu.kinematics.SnakeKinematics", "pinocchio")
    """
    import re

    if not isinstance(question, str) or not re.fullmatch(r"q\d+", question):
        raise ValueError(f"question must look like 'q1', 'q2', ...; got {question!r}")
    if not references or not all(isinstance(r, str) and r for r in references):
        raise ValueError(f"teaches({question!r}, ...) needs references as dotted names")


@dataclass
class Overlay:
    """A file or folder of the machine, and what the jail shows in its place."""

    target: str
    files: dict[str, str] = field(default_factory=dict)  # folder: {name: text}; file: {"": text}


def _resolve(ref: str):
    """(rest, object) for a dotted name, read as the student's code would: attribute by
    attribute from the top-level module, importing a submodule only where no attribute is."""
    parts = ref.split(".")
    if not all(p.isidentifier() for p in parts):
        raise ValueError(f"{ref!r} is not a dotted name")
    try:
        obj = importlib.import_module(parts[0])
    except ImportError as err:
        raise ValueError(f"{ref}: cannot import {parts[0]} ({err})") from None
    for k, attr in enumerate(parts[1:], start=1):
        try:
            obj = getattr(obj, attr)
            continue
        except AttributeError:
            pass
        try:
            obj = importlib.import_module(".".join(parts[: k + 1]))
        except ImportError:
            raise ValueError(f"{ref}: {'.'.join(parts[:k])} has no attribute {attr}") from None
    return parts[1:], obj


def _source_target(obj):
    """(file, qualname) of a function or class defined in a pure-Python file, or None."""
    if not (inspect.isfunction(obj) or inspect.isclass(obj)):
        return None
    try:
        path = inspect.getsourcefile(obj)
    except TypeError:
        return None
    if path is None or not path.endswith(".py") or "<locals>" in obj.__qualname__:
        return None
    return str(Path(path).resolve()), obj.__qualname__


def _raise(ref: str) -> ast.stmt:
    message = MESSAGE.format(ref=ref)
    code = (
        "raise __import__('seasnake_edu.grading.shortcuts', fromlist=['ShortcutError'])"
        f".ShortcutError({message!r})"
    )
    return ast.parse(code).body[0]


def patch_source(source: str, targets: dict[str, str]) -> str:
    """``source`` with every function named in ``targets`` (qualname: reference), and every
    method of every class named there, raising :class:`ShortcutError`.

    Examples
    --------
    >>> text = patch_source("def f(x):\\n    return x\\n", {"f": "mod.f"})
    >>> "ShortcutError" in text and "return x" not in text
    True
    """
    tree = ast.parse(source)
    found = set()

    def owner(qualname):
        for t in targets:
            if qualname == t or qualname.startswith(t + "."):
                return t
        return None

    def visit(body, prefix):
        for node in body:
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                continue
            qualname = prefix + node.name
            hit = owner(qualname)
            if hit is not None:
                found.add(hit)
            if isinstance(node, ast.ClassDef):
                visit(node.body, qualname + ".")
            elif hit is not None:
                node.body = [_raise(targets[hit])]

    visit(tree.body, "")
    missing = sorted(set(targets) - found)
    if missing:
        raise ValueError(f"not defined at the top of the source: {missing}")
    return ast.unparse(tree) + "\n"


def plan(references) -> list[Overlay]:
    """What to show instead of ``references`` (dotted names) in a kernel's jail.

    Imports the modules named (in the grader, never the kernel).
    """
    sources: dict[str, dict[str, str]] = {}
    packages: set[str] = set()
    for ref in references:
        if not isinstance(ref, str) or not all(p.isidentifier() for p in ref.split(".")):
            raise ValueError(f"{ref!r} is not a dotted name")
        if "." not in ref and importlib.util.find_spec(ref) is None:
            continue  # a package this machine lacks: there is nothing to take away
        rest, obj = _resolve(ref)
        target = _source_target(obj) if rest else None
        if target is not None:
            path, qualname = target
            sources.setdefault(path, {})[qualname] = ref
            continue
        top = ref.split(".")[0]
        if top == "seasnake_edu":
            raise ValueError(
                f"{ref}: name a function or class of seasnake_edu (its package is the grader's)"
            )
        packages.add(top)
    overlays = []
    for path, targets in sorted(sources.items()):
        overlays.append(Overlay(path, {"": patch_source(Path(path).read_text(), targets)}))
        for level in ("", 1, 2):  # compiled copies of the original, which Python could load
            cached = importlib.util.cache_from_source(path, optimization=level)
            if Path(cached).is_file():
                overlays.append(Overlay(cached, {"": ""}))
    for name in sorted(packages):
        spec = importlib.util.find_spec(name)
        stub = PACKAGE_STUB.format(name=name)
        if spec.submodule_search_locations:
            folder = str(Path(list(spec.submodule_search_locations)[0]).resolve())
            overlays.append(Overlay(folder, {"__init__.py": stub}))
        else:
            overlays.append(Overlay(str(Path(spec.origin).resolve()), {"": stub}))
    return overlays


def write(overlays, folder) -> list[tuple[str, str]]:
    """Write the overlays' files under ``folder``; returns (source, target) pairs to bind."""
    folder = Path(folder)
    folder.mkdir(mode=0o755, parents=True, exist_ok=True)
    binds = []
    for k, overlay in enumerate(overlays):
        source = folder / f"{k}-{Path(overlay.target).name}"
        if "" in overlay.files:
            source.write_text(overlay.files[""])
            source.chmod(0o644)
        else:
            source.mkdir(mode=0o755)
            for name, text in overlay.files.items():
                (source / name).write_text(text)
                (source / name).chmod(0o644)
        binds.append((str(source), overlay.target))
    return binds
