"""A live meshcat viewer whose server listens on this machine only and ends with its starter.

Examples
--------
>>> from seasnake_edu.viz.live import MeshcatServer
>>> with MeshcatServer() as server:            # doctest: +SKIP
...     print(server.web_url)                  # http://127.0.0.1:7000/static/
"""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
import tempfile
import weakref

from ._loopback_server import loopback_host

_STARTUP_SECONDS = 30.0


class MeshcatServer:
    """meshcat's server in a child process, bound to a loopback address.

    The server stops when :meth:`close` is called, when this Python process exits (an
    ``atexit`` hook), and also when this process dies without running its exit hooks (a
    killed kernel): the child watches a pipe from this process and its parent's id.

    Parameters
    ----------
    host : str
        A loopback address (127.0.0.0/8, ``::1`` or ``localhost``); anything else is a
        ``ValueError``.

    Attributes
    ----------
    zmq_url, web_url : str
        Where meshcat's Python client connects, and the page to open in a browser.
    pid : int
        The server's process id.
    """

    def __init__(self, host: str = "127.0.0.1"):
        self.host = loopback_host(host)
        self._log = tempfile.TemporaryFile()
        self._process = subprocess.Popen(
            [sys.executable, "-m", "seasnake_edu.viz._loopback_server", "--host", self.host,
             "--parent", str(os.getpid())],
            stdin=subprocess.PIPE,  # closes when this process ends: the server then stops
            stdout=subprocess.PIPE,
            stderr=self._log,
            start_new_session=True,  # an interrupt in a notebook cell does not reach it
        )  # fmt: skip
        self.pid = self._process.pid
        try:
            self.zmq_url = self._read_line("zmq_url=")
            self.web_url = self._read_line("web_url=")
        except Exception:
            self.close()
            raise
        self._finalizer = weakref.finalize(self, _stop, self._process)
        atexit.register(self.close)

    def _read_line(self, prefix: str) -> str:
        line = self._process.stdout.readline().decode("utf-8", "replace").strip()
        if not line.startswith(prefix):
            self._process.wait(timeout=_STARTUP_SECONDS)
            self._log.seek(0)
            raise RuntimeError(
                f"the meshcat server did not start (exit code {self._process.returncode}): "
                + self._log.read().decode("utf-8", "replace")[-2000:]
            )
        return line[len(prefix) :]

    @property
    def running(self) -> bool:
        return self._process.poll() is None

    def close(self) -> None:
        """Stop the server (idempotent)."""
        _stop(self._process)
        atexit.unregister(self.close)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        state = "running" if self.running else "stopped"
        return f"MeshcatServer({self.web_url!r}, pid={self.pid}, {state})"


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is not None:
        return
    for stream in (process.stdin, process.stdout):
        if stream is not None:
            stream.close()
    process.terminate()
    try:
        process.wait(timeout=5)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def live_viewer(open_browser: bool = True, host: str = "127.0.0.1"):
    """A live meshcat viewer: a server on this machine only (prints its URL) and a client.

    The returned ``meshcat.Visualizer`` carries its server as ``.server``; the server stops
    with ``viewer.server.close()`` or when this process ends, however it ends.

    Parameters
    ----------
    open_browser : bool
        Open the viewer's page in the default browser.
    host : str
        The loopback address the server listens on.
    """
    import meshcat

    class LiveVisualizer(meshcat.Visualizer):  # meshcat's class has __slots__: room for .server
        server: MeshcatServer

    server = MeshcatServer(host=host)
    try:
        vis = LiveVisualizer(zmq_url=server.zmq_url)
    except Exception:
        server.close()
        raise
    vis.server = server
    if open_browser:
        vis.open()
    return vis
