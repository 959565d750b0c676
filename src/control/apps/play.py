"""``youbot play``: replay a simulation log or a robot's recording in meshcat, live (a local
server) or as one HTML file.

With ``--html FILE`` the animation is written into one self-contained page that any browser opens
from disk; otherwise a meshcat server is started on 127.0.0.1 (or ``--zmq-url`` draws into a
running one), the URL is printed, and the tool keeps serving until it is interrupted.

LOG is a ``log.npz`` (or its folder) or a recording: a CSV, a ``rostopic echo -p`` CSV, a ROS 1
``.bag`` or a ROS 2 bag directory of ``sensor_msgs/JointState`` (``--topic``), or a ``.npz``
with just ``t`` and ``q``; a recording's tool path comes from forward kinematics, and its sample
times and joint limits are checked (exit 2 and one line; ``--force``: a warning, and go on).
A log with a non-finite time or joint position is refused, naming the first such sample's index
and time (the playback would otherwise stop there without a word).
``--robot NAME|URDF`` (and ``--tool FRAME``) is the model to draw and to compute the forward
kinematics with instead of the youBot variant the log implies (a log of another arm written by
``youbot simulate --robot`` names its robot, which is used by default); an arm other than the
youBot is drawn as cylinders along its links (:func:`control.sim.logs.link_geometry`).
:func:`add_recording_arguments`, :func:`add_robot_arguments`, :func:`robot_option` and
:func:`warn` are the options and warnings that ``youbot identify`` and ``youbot plot`` share.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable

import pinocchio as pin

import youbot_model as ym
from control.apps.parser import port, positive_float, positive_int
from youbot_model.exceptions import OptionError
from youbot_model.identify.checks import CONVENTIONS, LIMIT_TOLERANCE
from youbot_model.robots import YOUBOT

__all__ = ["HELP", "LOG_FORMATS", "NAME", "add_arguments", "add_recording_arguments", "add_robot_arguments",
           "robot_option", "run", "warn"]  # fmt: skip

NAME = "play"
HELP = "replay a simulation log or a recording in meshcat (live server or --html file)"

#: What LOG may be, for the help texts.
LOG_FORMATS = "log.npz or its folder, a CSV, a rostopic CSV, a .bag or a ROS 2 bag directory"


def add_recording_arguments(p: argparse.ArgumentParser) -> None:
    """``--topic``, ``--convention`` and ``--force``: how a robot's recording is read and checked."""
    g = p.add_argument_group("recordings (CSV, rostopic CSV, ROS bags)")
    g.add_argument("--topic", help="the sensor_msgs/JointState topic of a bag (default: its only one)")
    g.add_argument("--convention", choices=CONVENTIONS, default=CONVENTIONS[0],
                   help="angle convention of the recording: youbot_description (the driver's, default) or "
                        "thesis (zero at the candle pose; converted on reading)")  # fmt: skip
    g.add_argument("--force", action="store_true",
                   help=f"go on after a failed check (positions more than {LIMIT_TOLERANCE:g} rad outside "
                        "the limits, stamps that go backwards or repeat, gaps, implausible sample periods) "
                        "with a warning")  # fmt: skip


def add_robot_arguments(p: argparse.ArgumentParser, what: str) -> None:
    """``--robot NAME|URDF`` and ``--tool FRAME``: the model ``what`` (e.g. "to draw") instead of
    the youBot variant the log implies."""
    p.add_argument("--robot", metavar="NAME|URDF",
                   help=f"the model {what} instead of the youBot variant the log implies: an "
                        "example-robot-data name (ur5, panda, xarm7, ...) or a URDF path")  # fmt: skip
    p.add_argument("--tool", metavar="FRAME",
                   help="the tool frame of --robot (default: the model's last frame)")


def robot_option(args: argparse.Namespace) -> pin.RobotWrapper | None:
    """The robot of ``--robot``/``--tool`` (:func:`youbot_model.load_robot`), or None for the
    youBot variant the log implies (no ``--robot``, or ``--robot youbot``).

    Raises:
        OptionError: ``--tool`` without another robot.
        UnknownNameError, DescriptionError: an unknown robot name or tool frame, a bad URDF.
    """
    if not args.robot or args.robot == YOUBOT:
        if args.tool is not None:
            raise OptionError("--tool names the tool frame of --robot (another arm than the youBot)")
        return None
    return ym.load_robot(args.robot, tool=args.tool)


def warn(prog: str, notes: Iterable[str]) -> None:
    """Print each warning as one line ``PROG: warning: TEXT`` on stderr."""
    for note in notes:
        print(f"{prog}: warning: {' '.join(note.split())}", file=sys.stderr)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot play``."""
    p.add_argument("log", metavar="LOG", help=LOG_FORMATS)
    p.add_argument("--html", metavar="FILE", help="write one self-contained HTML file instead of serving")
    p.add_argument("--speed", type=positive_float, default=1.0, help="playback speed (1 = real time)")
    p.add_argument("--start", type=float, help="start of the time window [s] (default: the log's start)")
    p.add_argument("--stop", type=float, help="end of the time window [s] (default: the log's end)")
    p.add_argument("--fps", type=positive_float, default=30.0, help="animation frame rate (default 30)")
    p.add_argument("--repeat", type=positive_int, default=1, help="play the animation N times (default 1)")
    p.add_argument("--port", type=port, help="web port of the new server (default: first free from 7000)")
    p.add_argument("--zmq-url", help="draw into a running meshcat server instead, e.g. tcp://127.0.0.1:6000")
    add_robot_arguments(p, "to draw and to compute the tool path of a recording with")
    add_recording_arguments(p)


def run(args: argparse.Namespace) -> int:
    """Write the page or serve the playback; returns the exit status."""
    from control.sim.logs import load_log
    from control.viz import playback

    log = load_log(args.log, topic=args.topic, convention=args.convention, check=True, force=args.force,
                   robot=robot_option(args))  # fmt: skip
    warn(f"youbot {NAME}", log.notes)
    log.check_finite("q", purpose="the playback would stop there")
    opts = {"speed": args.speed, "start": args.start, "stop": args.stop, "fps": args.fps,
            "repetitions": args.repeat}  # fmt: skip
    if args.html:
        info = playback.write_html(log, args.html, **opts)
        print(f"wrote {args.html}: {info.describe()}; open it in a browser (no server, no network needed)")
        return 0
    return playback.serve(log, port=args.port, zmq_url=args.zmq_url, **opts)
