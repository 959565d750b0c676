"""``youbot play``: replay a simulation log in meshcat, live (a local server) or as one HTML file.

With ``--html FILE`` the animation is written into one self-contained page that any browser opens
from disk; otherwise a meshcat server is started on 127.0.0.1 (or ``--zmq-url`` draws into a
running one), the URL is printed, and the tool keeps serving until it is interrupted.
"""

from __future__ import annotations

import argparse

from control.apps.parser import port, positive_float, positive_int

__all__ = ["HELP", "NAME", "add_arguments", "run"]

NAME = "play"
HELP = "replay a simulation log in meshcat (live server or --html file)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot play``."""
    p.add_argument("log", metavar="LOG", help="log.npz, or the folder holding it")
    p.add_argument("--html", metavar="FILE", help="write one self-contained HTML file instead of serving")
    p.add_argument("--speed", type=positive_float, default=1.0, help="playback speed (1 = real time)")
    p.add_argument("--start", type=float, help="start of the time window [s] (default: the log's start)")
    p.add_argument("--stop", type=float, help="end of the time window [s] (default: the log's end)")
    p.add_argument("--fps", type=positive_float, default=30.0, help="animation frame rate (default 30)")
    p.add_argument("--repeat", type=positive_int, default=1, help="play the animation N times (default 1)")
    p.add_argument("--port", type=port, help="web port of the new server (default: first free from 7000)")
    p.add_argument("--zmq-url", help="draw into a running meshcat server instead, e.g. tcp://127.0.0.1:6000")


def run(args: argparse.Namespace) -> int:
    """Write the page or serve the playback; returns the exit status."""
    from control.sim.logs import load_log
    from control.viz import playback

    log = load_log(args.log)
    opts = {"speed": args.speed, "start": args.start, "stop": args.stop, "fps": args.fps,
            "repetitions": args.repeat}  # fmt: skip
    if args.html:
        info = playback.write_html(log, args.html, **opts)
        print(f"wrote {args.html}: {info.describe()}; open it in a browser (no server, no network needed)")
        return 0
    return playback.serve(log, port=args.port, zmq_url=args.zmq_url, **opts)
