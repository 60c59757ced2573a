"""meshcat's server bound to the loopback interface, ending with the process that started it.

Run by :class:`seasnake_edu.viz.live.MeshcatServer` as
``python -m seasnake_edu.viz._loopback_server --host 127.0.0.1 --parent PID``.

meshcat 0.3.2's own server binds its ZeroMQ socket to 127.0.0.1 but serves the viewer's
web page and websocket on every interface, so anyone on the network could watch the scene
(or a class's lab network could reach every student's laptop). Here the web server is bound
to the loopback address too. The server also stops when its starter has gone, however it
ended (a notebook kernel shut down or killed, a demo interrupted, a grader's kernel ended):
it watches its standard input, a pipe from the starter that closes when the starter exits,
and its parent process id.
"""

from __future__ import annotations

import argparse
import ipaddress
import os
import sys

_NOT_LOOPBACK = "host must be a loopback address such as 127.0.0.1, got {!r}"


def loopback_host(host: str) -> str:
    """``host`` if it is a loopback address (127.0.0.0/8, ::1, localhost); else ValueError."""
    if host == "localhost":
        return "127.0.0.1"
    try:
        address = ipaddress.ip_address(host)
    except ValueError:
        raise ValueError(_NOT_LOOPBACK.format(host)) from None
    if not address.is_loopback:
        raise ValueError(_NOT_LOOPBACK.format(host))
    return str(address)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1", help="loopback address to listen on")
    parser.add_argument("--parent", type=int, required=True, help="process id of the starter")
    args = parser.parse_args(argv)
    host = loopback_host(args.host)

    import tornado.ioloop
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        def make_app(self):
            app = super().make_app()
            listen = app.listen

            def listen_on_host(port, **kwargs):
                kwargs["address"] = host
                return listen(port, **kwargs)

            app.listen = listen_on_host
            return app

    bridge = LoopbackBridge(host=host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    loop = tornado.ioloop.IOLoop.current()

    def check_parent():
        if os.getppid() != args.parent:
            loop.stop()

    def on_stdin(fd, events):
        if not os.read(fd, 4096):  # end of file: the starter's end of the pipe has closed
            loop.stop()

    stdin = sys.stdin.fileno()
    loop.add_handler(stdin, on_stdin, tornado.ioloop.IOLoop.READ | tornado.ioloop.IOLoop.ERROR)
    tornado.ioloop.PeriodicCallback(check_parent, 500).start()
    check_parent()
    try:
        loop.start()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
