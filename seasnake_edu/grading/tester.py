"""Run a lab's tests in a process of their own, as a user that is neither root nor the kernel's.

The grading worker starts it as::

    python -m seasnake_edu.grading.tester --bundle /tests --sha256 HEX [--jail DIR --uid G]

It enters its jail (the allow-list of :mod:`.jail` with the bundle bound in,
read-only), becomes user ``G``, checks that the bundle's files hash to what the
grader recorded before any of it is imported, and runs the tests with pytest:
every public test before any hidden one, so nothing a student's code records
while a hidden test calls it can reach a message the student sees.

The tests' ``student`` handle talks to the worker over this process's stdin and
stdout, one JSON object a line: ``{"request": {...}, "what": "..."}`` out,
``{"value": ...}`` or ``{"error": "..."}`` back; the last line out is
``{"outcomes": {test: [passed, message]}}``. Only plain values cross (see
:mod:`.plain`); the worker alone talks to the kernel.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import os
import sys
from pathlib import Path

BUNDLE_FILES = ("grader.json", "tests.py", "pytest.ini")


def bundle_hash(folder) -> str:
    """SHA-256 over the bundle's files (names and contents)."""
    h = hashlib.sha256()
    for name in BUNDLE_FILES:
        data = (Path(folder) / name).read_bytes()
        h.update(f"{name}\0{len(data)}\0".encode())
        h.update(data)
    return h.hexdigest()


def _parse(argv):
    p = argparse.ArgumentParser(prog="python -m seasnake_edu.grading.tester")
    p.add_argument("--bundle", required=True, type=Path)
    p.add_argument("--sha256", required=True)
    p.add_argument("--jail", default=None)
    p.add_argument("--uid", type=int, default=None)
    return p.parse_args(argv)


class RemoteStudent:
    """The ``student`` handle of the tests: requests go to the worker, plain values come back."""

    def __init__(self, send, receive):
        self._send, self._receive = send, receive
        self.question = None  # set by the test runner: the worker picks the kernel by it

    def _ask(self, request, what):
        from .checks import StudentError

        self._send({"request": request, "what": what, "question": self.question})
        answer = self._receive()
        if "error" in answer:
            raise StudentError(answer["error"])
        return answer["value"]

    def call(self, name, *args):
        from . import plain

        if not isinstance(name, str) or not name.isidentifier():
            raise ValueError(f"call() needs a function name, got {name!r}")
        request = {"kind": "call", "name": name, "args": plain.to_plain(list(args))}
        return self._ask(request, f"{name}(...)")

    def eval(self, expr):
        if not isinstance(expr, str):
            raise ValueError(f"eval() needs an expression string, got {expr!r}")
        return self._ask({"kind": "eval", "expr": expr}, repr(expr))


def readable(message: str) -> str:
    """A test failure as a student should read it: no exception class paths, no pytest echo."""
    for prefix in ("seasnake_edu.grading.checks.StudentError: ", "AssertionError: "):
        if message.startswith(prefix):
            message = message[len(prefix) :]
    return message.split("\nassert ")[0].strip()[:1000]


def run_tests(bundle: Path, student) -> dict:
    """Run the bundle's tests (public first) against ``student``: ``{name: (passed, message)}``."""
    import pytest

    spec = json.loads((bundle / "grader.json").read_text())
    hidden = {t["name"]: bool(t["hidden"]) for t in spec["tests"]}

    class Collector:
        """pytest plugin: the ``student`` fixture, the order of the tests, their outcomes."""

        def __init__(self):
            self.outcomes = {}

        @pytest.fixture
        def student(self):
            return student

        def pytest_runtest_setup(self, item):
            from .checks import TEST_NAME

            m = TEST_NAME.match(item.name)
            student.question = m.group(1) if m else None

        def pytest_collection_modifyitems(self, items):
            items.sort(key=lambda item: hidden.get(item.name, True))  # stable: public first

        def pytest_runtest_logreport(self, report):
            name = report.nodeid.split("::")[-1]
            if report.when == "call" or (report.when == "setup" and report.outcome != "passed"):
                message = ""
                if report.outcome != "passed":
                    crash = getattr(report.longrepr, "reprcrash", None)
                    message = crash.message if crash is not None else str(report.longrepr)[-500:]
                self.outcomes[name] = (report.outcome == "passed", readable(message))

        def pytest_collectreport(self, report):
            if report.outcome == "failed":
                self.outcomes["<collection>"] = (False, str(report.longrepr)[-2000:])

    sys.dont_write_bytecode = True
    collector = Collector()
    args = [
        "-q",
        "-p",
        "no:cacheprovider",
        "--noconftest",
        "-c",
        str(bundle / "pytest.ini"),
        "--rootdir",
        str(bundle),
        "-W",
        "ignore",
        # a failure's message is all that is kept (its crash line): no traceback with source,
        # which pytest would read and parse again for every failing test
        "--tb=line",
        str(bundle / "tests.py"),
    ]
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        pytest.main(args, plugins=[collector])
    return collector.outcomes


def main(argv=None):
    args = _parse(sys.argv[1:] if argv is None else argv)
    from . import jail

    # the protocol keeps this process's original stdin and stdout on descriptors of its
    # own; the tests and pytest get /dev/null on 0 and 1
    out = os.fdopen(os.dup(1), "w", encoding="utf-8")
    inp = os.fdopen(os.dup(0), "r", encoding="utf-8")
    devnull = os.open(os.devnull, os.O_RDWR)
    os.dup2(devnull, 0)
    os.dup2(devnull, 1)
    os.close(devnull)
    if args.jail is not None:
        jail.enter(args.jail)
    jail.no_new_privileges()
    if args.uid is not None:
        jail.drop_to_user(args.uid)

    def send(obj):
        out.write(json.dumps(obj, allow_nan=True) + "\n")
        out.flush()

    def receive():
        line = inp.readline()
        if not line:
            raise SystemExit("the grading worker went away")
        return json.loads(line)

    if bundle_hash(args.bundle) != args.sha256:
        outcomes = {"<collection>": (False, "the grader bundle does not match its hash")}
    else:
        outcomes = run_tests(args.bundle, RemoteStudent(send, receive))
    send({"outcomes": outcomes})


if __name__ == "__main__":
    main()
