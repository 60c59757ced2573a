"""The live viewer's server listens on the loopback interface only and ends with its starter."""

import os
import signal
import subprocess
import sys
import time
import urllib.request

import psutil
import pytest

from seasnake_edu.viz import MeshcatServer

STARTER = """
import sys, time
from seasnake_edu.viz import live_viewer
viewer = live_viewer(open_browser=False)
print("server", viewer.server.pid, flush=True)
if sys.argv[1] == "wait":
    time.sleep(120)
"""


def _gone(pid, seconds=10.0):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.1)
    return False


def test_the_server_listens_on_loopback_only_and_close_stops_it():
    with MeshcatServer() as server:
        listening = [
            c.laddr
            for c in psutil.Process(server.pid).net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN
        ]
        assert len(listening) == 2, listening  # the web page and websocket, and ZeroMQ
        assert all(addr.ip == "127.0.0.1" for addr in listening), listening
        assert server.web_url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(server.web_url, timeout=10) as page:  # the viewer is served
            assert page.status == 200 and b"MeshCat" in page.read()
    assert _gone(server.pid)


@pytest.mark.parametrize("how", ["exit", "kill"])
def test_the_server_ends_with_the_process_that_started_it(how):
    starter = subprocess.Popen(
        [sys.executable, "-c", STARTER, "wait" if how == "kill" else "exit"],
        stdout=subprocess.PIPE,
        text=True,
    )
    line = ""
    while not line.startswith("server"):
        line = starter.stdout.readline()
        assert line or starter.poll() is None, "the starter ended before its server started"
    pid = int(line.split()[1])
    assert psutil.pid_exists(pid)
    if how == "kill":  # no exit hooks run: the server must notice by itself
        os.kill(starter.pid, signal.SIGKILL)
    starter.wait(timeout=30)
    starter.stdout.close()
    assert _gone(pid), f"the server (pid {pid}) outlived its starter ({how})"


def test_only_loopback_addresses_are_accepted():
    with pytest.raises(ValueError, match="loopback"):
        MeshcatServer(host="0.0.0.0")
    with pytest.raises(ValueError, match="loopback"):
        MeshcatServer(host="example.org")
