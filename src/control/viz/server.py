"""A meshcat server listening on one address only (``python -m control.viz.server HOST PORT``).

meshcat 0.3.2's own server (``python -m meshcat.servers.zmqserver``) has no ``--port`` and its
web server listens on every interface.  This wrapper serves the same viewer files and the same
ZeroMQ protocol, but on ``HOST`` only and on ``PORT`` exactly (0: the first free port from 7000
up, meshcat's default behaviour).  It prints ``zmq_url=...`` and
``web_url=...`` on two lines of stdout (meshcat's convention), or ``error=port-in-use`` and
exits with status 3 when the port is taken.  Used by :func:`control.viz.playback.serve`.

The server dies with its parent, however the parent ends (SIGKILL, or SIGHUP when its terminal
closes; the server runs in its own session, so the terminal's signals do not reach it): it asks the
kernel for SIGTERM on the parent's death (``prctl(PR_SET_PDEATHSIG)``,
:func:`youbot_model.lifetime.die_with_parent`) and, as a fallback, watches its parent id
(:func:`youbot_model.lifetime.watch_parent`).  The optional third argument is the parent's pid
(so a parent that died before the server started is noticed too).
"""

from __future__ import annotations

import errno
import os
import signal
import sys
import warnings

import tornado.web

with warnings.catch_warnings():  # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop
    warnings.simplefilter("ignore", DeprecationWarning)
    from meshcat.servers import zmqserver

from youbot_model.lifetime import die_with_parent, watch_parent

__all__ = ["BoundBridge", "main"]


class _BoundApplication(tornado.web.Application):
    """A tornado application whose ``listen`` binds one address only."""

    address = "127.0.0.1"

    def listen(self, port, address=None, **kwargs):
        return super().listen(port, address=self.address, **kwargs)


class BoundBridge(zmqserver.ZMQWebSocketBridge):
    """meshcat's ZeroMQ ↔ websocket bridge with the web server bound to ``host``."""

    def make_app(self) -> tornado.web.Application:
        app = _BoundApplication([
            (r"/static/(.*)", zmqserver.StaticFileHandlerNoCache,
             {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML}),
            (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
        ])  # fmt: skip
        app.address = self.host
        return app


def main(argv: list[str] | None = None) -> int:
    """Serve until interrupted or until the parent dies; ``argv`` is ``[HOST, PORT]`` or
    ``[HOST, PORT, PARENT_PID]`` (the protocol of :class:`control.viz.playback.MeshcatServer`,
    which starts this module as its child).

    Returns the exit status: 0 after an interrupt, 3 when the port is taken, 1 for another
    socket error, 2 when ``argv`` is not ``HOST PORT [PARENT_PID]``; the parent's death ends the
    server by SIGTERM."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if (len(argv) not in (2, 3) or not argv[1].isdigit() or int(argv[1]) > 65535
            or (len(argv) == 3 and not argv[2].isdigit())):  # fmt: skip
        print(f"error=usage: HOST PORT [PARENT_PID] (PORT 0..65535), got {argv!r}", flush=True)
        return 2
    host, port = argv[0], int(argv[1])
    if len(argv) == 3:
        parent = int(argv[2])
        die_with_parent(signal.SIGTERM)
        if os.getppid() != parent:  # the parent died before the request took effect
            return 0
        watch_parent(parent)
    try:
        bridge = BoundBridge(host=host, port=port or None)
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            print("error=port-in-use", flush=True)
            return 3
        print(f"error={exc}", flush=True)
        return 1
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
