"""Meshcat playback of a simulation log: the youBot's geometry, the tool paths, an animation.

::

    from control.viz import playback as viz
    viz.write_html("out/demo/log.npz", "out/demo/playback.html")   # one file, no server
    viz.serve("out/demo/log.npz", port=7000)                        # live, until Ctrl-C

The scene (meshcat paths under ``/meshcat``; world frame, z up, metres):

* ``robot/<joint>/<geometry>``: the boxes and cylinders of the variant's visual model in their
  material colours; one node per joint carries the geometry attached to it and is animated with
  the joint's world placement ``oMi`` (the whole robot moved by ``base_pose`` for the kinematic
  logs of a moving base).
* ``paths/actual`` (blue) and ``paths/desired`` (red): the tool (``gripper_tip``) paths over the
  chosen time window, as polylines.
* ``markers/desired``: a small red sphere at the desired tool position, animated (a recording,
  which has no reference, draws only the actual path, and the sphere follows the tool).

The animation is a meshcat ``Animation`` (one clip per animated node): frame ``k`` shows the
log at simulated time ``start + k·speed/fps`` (joint positions linearly interpolated between
log samples), played at ``fps`` ≤ 30 frames per second — ``speed`` = 1 is real time, 0.5 slow
motion.  meshcat's "Open Controls → Animations" panel has play, pause, reset and a time slider
(playback seconds, i.e. simulated time ÷ speed from ``start``).

:func:`static_html` produces exactly what meshcat's ``Visualizer.static_html()`` returns (the
viewer's ``main.min.js`` inlined, every scene command as an inline ``data:`` URL) — without
starting a server: the commands are recorded in-process and packed with meshcat's own encoder.
The page needs no network.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import selectors
import signal
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np
import pinocchio as pin
import umsgpack

with warnings.catch_warnings():  # meshcat 0.3.2 imports pyzmq's deprecated zmq.eventloop.ioloop
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    from meshcat.animation import Animation, AnimationClip, AnimationTrack
    from meshcat.servers.zmqserver import VIEWER_ROOT, create_command

from control.sim.logs import Log, load_log
from youbot_model.exceptions import OptionError, PortInUseError, YoubotError
from youbot_model.files import atomic_write_text
from youbot_model.lifetime import deferred_signals

__all__ = [
    "ACTUAL_COLOR",
    "DESIRED_COLOR",
    "MeshcatServer",
    "PlaybackInfo",
    "draw",
    "serve",
    "static_html",
    "write_html",
]

#: Colours (0xRRGGBB) of the actual and the desired tool path (the thesis' blue and red).
ACTUAL_COLOR = 0x1F77B4
DESIRED_COLOR = 0xD62728
MAX_FPS = 30.0
#: The animation never has more frames than this (the frame rate is lowered instead).
MAX_FRAMES = 6000
MAX_PATH_POINTS = 4000


@dataclass(frozen=True)
class PlaybackInfo:
    """What an animation shows: simulated window (start, stop) [s], speed, frame rate [1/s]."""

    start: float
    stop: float
    speed: float
    fps: float
    frames: int

    @property
    def duration(self) -> float:
        """Playback time [s] of the animation."""
        return (self.frames - 1) / self.fps if self.frames > 1 else 0.0

    def describe(self) -> str:
        return (f"t = {self.start:.3g} … {self.stop:.3g} s at speed {self.speed:g}: {self.frames} frames "
                f"at {self.fps:.3g} fps, {self.duration:.3g} s of playback")  # fmt: skip


# ------------------------------------------------------------------------ frames


def _window(log: Log, speed: float, start: float | None, stop: float | None, fps: float):
    """(frame times [s], frame rate [1/s], number of usable leading samples)."""
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
        raise OptionError(f"speed: expected a positive playback speed (1 = real time), got {speed!r}")
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 120):
        raise OptionError(f"fps: expected a frame rate in (0, 120] [1/s], got {fps!r}")
    m = log.finite_samples("q")
    if m == 0:
        raise OptionError(f"{log.path or 'log'}: no finite joint positions to play")
    t = log.t[:m]
    t0, t1 = float(t[0]), float(t[-1])
    a = t0 if start is None else float(start)
    b = t1 if stop is None else float(stop)
    eps = 1e-9 * max(1.0, abs(t1))
    if not (math.isfinite(a) and t0 - eps <= a <= t1):
        raise OptionError(f"start: {a!r} s is outside the log's time range [{t0:g}, {t1:g}] s")
    if not (math.isfinite(b) and t0 < b <= t1 + eps) or b <= a:
        raise OptionError(f"stop: {b!r} s must be after start ({a:g} s) and within [{t0:g}, {t1:g}] s")
    b = min(b, t1)
    dt_log = float(np.median(np.diff(t))) if m > 1 else math.inf
    rate = min(float(fps), speed / dt_log) if m > 1 else float(fps)
    n = math.floor((b - a) * rate / speed + 1e-9) + 1
    if n > MAX_FRAMES:
        rate, n = (MAX_FRAMES - 1) * speed / (b - a), MAX_FRAMES
    return a + np.arange(n) * speed / rate, rate, m


def _interp(t: np.ndarray, x: np.ndarray, ts: np.ndarray) -> np.ndarray:
    """x (n, ...) sampled at t, linearly interpolated at ts."""
    flat = x.reshape(x.shape[0], -1)
    out = np.column_stack([np.interp(ts, t, flat[:, j]) for j in range(flat.shape[1])])
    return out.reshape(ts.size, *x.shape[1:])


def _base_transforms(log: Log, ts: np.ndarray, m: int) -> np.ndarray | None:
    """World ← model-root transforms (frames, 4, 4) for a moving-base kinematic log, else None."""
    if "base_pose" not in log:
        return None
    pose = _interp(log.t[:m], log["base_pose"][:m], ts)
    T = np.tile(np.eye(4), (ts.size, 1, 1))
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
    T[:, 0, 3], T[:, 1, 3] = pose[:, 0], pose[:, 1]
    return T


# ------------------------------------------------------------------------- scene


def _color(rgba: np.ndarray) -> tuple[int, float]:
    r, g, b, a = (float(np.clip(x, 0.0, 1.0)) for x in rgba)
    return (round(r * 255) << 16) | (round(g * 255) << 8) | round(b * 255), a


def _shape(geometry: Any) -> tuple[Any, np.ndarray] | None:
    """(meshcat geometry, its offset in the geometry frame) for a coal shape, None if unsupported."""
    kind = type(geometry).__name__
    if kind == "Box":
        return mg.Box((2.0 * np.asarray(geometry.halfSide)).tolist()), np.eye(4)
    if kind == "Cylinder":  # coal: axis z; three.js: axis y
        R = np.eye(4)
        R[1:3, 1:3] = [[0.0, -1.0], [1.0, 0.0]]
        return mg.Cylinder(2.0 * float(geometry.halfLength), float(geometry.radius)), R
    if kind == "Sphere":
        return mg.Sphere(float(geometry.radius)), np.eye(4)
    return None


def _js_pose(T: np.ndarray) -> tuple[list[float], list[float]]:
    """(position [m], quaternion [x, y, z, w]) of a 4×4 transform, for three.js."""
    return T[:3, 3].tolist(), pin.Quaternion(T[:3, :3]).coeffs().tolist()


def _camera(vis: meshcat.Visualizer, points: np.ndarray) -> None:
    """Aim the default camera at the scene: meshcat's orbit controls look at the world origin,
    so the camera goes on a fixed direction (front-right, above) at a distance that frames every
    point (world frame [m])."""
    reach = float(np.max(np.linalg.norm(points, axis=1))) if points.size else 0.6
    direction = np.array([1.0, -1.3, 0.85])
    p = direction / np.linalg.norm(direction) * max(1.3, 2.0 * reach)
    # The camera node is rotated (three.js: y up); its local position is (x, z, -y) of the world.
    vis["/Cameras/default/rotated/<object>"].set_property("position", [p[0], p[2], -p[1]])


def draw(vis: meshcat.Visualizer, log: object, speed: float = 1.0, start: float | None = None,
         stop: float | None = None, fps: float = MAX_FPS, repetitions: int = 1,
         play: bool = True) -> PlaybackInfo:  # fmt: skip
    """Draw the robot and the tool paths of ``log`` into ``vis`` and set the animation.

    Args:
        vis: a meshcat visualizer (connected to a server, or recording for :func:`static_html`).
        log: anything :func:`control.sim.logs.load_log` reads.
        speed: playback speed (1 = real time, 2 = twice as fast).
        start, stop: simulated time window [s] (default: the whole log).
        fps: frame rate of the animation [1/s], at most 30 is useful; lowered when the log is
            coarser or the window would need more than :data:`MAX_FRAMES` frames.
        repetitions: how many times the animation plays.
        play: start playing at once.

    Returns:
        :class:`PlaybackInfo`.

    Raises:
        LogError: the log lacks ``t``, ``q``, ``tool_pos`` or ``tool_pos_d``.
        NonFiniteError: a time or joint position that is NaN or infinite (the message names the
            sample's index, its time and the joint: the animation would stop there).
        OptionError: a speed, frame rate or window outside the log.
    """
    log = load_log(log)
    log.require("t", "q", purpose="for playback")
    log.require("tool_pos", *_reference(log), purpose="to draw the tool paths")
    log.check_finite("q", purpose="the playback would stop there")
    ts, rate, m = _window(log, speed, start, stop, fps)
    robot = log.robot()
    model, gmodel = robot.model, robot.visual_model
    data = model.createData()
    qs = log.configurations(model, _interp(log.t[:m], log["q"][:m], ts))
    base_T = _base_transforms(log, ts, m)

    # geometry, one node per joint
    root = vis["robot"]
    joints: dict[int, str] = {}
    for g in gmodel.geometryObjects:
        shape = _shape(g.geometry)
        if shape is None:
            continue
        geom, offset = shape
        color, alpha = _color(np.asarray(g.meshColor))
        material = mg.MeshPhongMaterial(color=color, opacity=alpha, transparent=alpha < 1.0)
        jname = model.names[g.parentJoint] if g.parentJoint else "universe"
        joints[g.parentJoint] = jname
        node = root[jname][g.name]
        node.set_object(geom, material)
        node.set_transform(g.placement.homogeneous @ offset)

    # the joints' world placements per frame
    poses = {j: np.empty((ts.size, 4, 4)) for j in joints}
    for k, q in enumerate(qs):
        pin.forwardKinematics(model, data, q)
        for j in joints:
            T = data.oMi[j].homogeneous
            poses[j][k] = T if base_T is None else base_T[k] @ T

    # tool paths and the desired-point marker
    window = (log.t[:m] >= ts[0] - 1e-12) & (log.t[:m] <= ts[-1] + 1e-12)
    pts = {}
    paths = (("actual", "tool_pos", ACTUAL_COLOR), ("desired", "tool_pos_d", DESIRED_COLOR))
    for name, field, color in paths:
        if field not in log:  # a recording has no reference
            continue
        p = log[field][:m][window]
        p = p[np.isfinite(p).all(axis=1)]
        if p.shape[0] > MAX_PATH_POINTS:
            p = p[np.unique(np.linspace(0, p.shape[0] - 1, MAX_PATH_POINTS).round().astype(int))]
        pts[name] = p
        if p.shape[0] >= 2:
            vis["paths"][name].set_object(mg.Line(mg.PointsGeometry(p.T.astype(np.float32)),
                                                  mg.LineBasicMaterial(color=color)))  # fmt: skip
    desired = _interp(log.t[:m], log["tool_pos_d" if "tool_pos_d" in log else "tool_pos"][:m], ts)
    marker = vis["markers"]["desired"]
    red = mg.MeshPhongMaterial(color=DESIRED_COLOR, opacity=0.8, transparent=True)
    marker.set_object(mg.Sphere(0.006), red)
    marker.set_transform(_translation(desired[0]))

    # the animation: one clip per node, integer frames at `rate`
    anim = Animation(default_framerate=rate)
    frames = list(range(ts.size))
    for j, jname in joints.items():
        node = root[jname]
        node.set_transform(poses[j][0])
        if j == 0 and base_T is None:  # the world-fixed geometry does not move
            continue
        pos, quat = zip(*(_js_pose(T) for T in poses[j]), strict=True)
        anim.clips[node.path] = AnimationClip(tracks={
            "position": AnimationTrack("position", "vector3", frames, list(pos)),
            "quaternion": AnimationTrack("quaternion", "quaternion", frames, list(quat)),
        }, fps=rate)  # fmt: skip
    anim.clips[marker.path] = AnimationClip(tracks={
        "position": AnimationTrack("position", "vector3", frames, desired.tolist())}, fps=rate)  # fmt: skip
    vis.set_animation(anim, play=play, repetitions=repetitions)

    everything = [p for p in pts.values() if p.size] + [P[:, :3, 3] for P in poses.values()]
    _camera(vis, np.vstack(everything))
    return PlaybackInfo(float(ts[0]), float(ts[-1]), float(speed), float(rate), int(ts.size))


def _reference(log: Log) -> tuple[str, ...]:
    """The desired tool path's field, which a recording lacks (then the marker follows the tool)."""
    return () if log.kind == "recording" else ("tool_pos_d",)


def _translation(p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


# --------------------------------------------------------------------- static html


class _RecordingWindow:
    """Stands in for meshcat's ``ViewerWindow``: keeps every command, in order, encoded as
    meshcat's server stores them, and renders them as the server's ``get_scene`` does."""

    def __init__(self, title: str = "MeshCat"):
        self.commands: list[bytes] = []
        self.title = title

    def send(self, command: Any) -> None:
        self.commands.append(umsgpack.packb(command.lower()))

    def get_scene(self) -> str:
        js = Path(VIEWER_ROOT, "main.min.js").read_text(encoding="utf-8")
        commands = "".join(create_command(c) for c in self.commands)
        title = self.title.replace("&", "&amp;").replace("<", "&lt;")
        # meshcat 0.3.2's template (meshcat/servers/zmqserver.py, "get_scene"), title aside.
        return f"""
    <!DOCTYPE html>
    <html>
        <head> <meta charset=utf-8> <title>{title}</title> </head>
        <body>
            <div id="meshcat-pane">
            </div>
            <script>
                {js}
            </script>
            <script>
                var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
                {commands}
            </script>
             <style>
                body {{margin: 0; }}
                #meshcat-pane {{
                    width: 100vw;
                    height: 100vh;
                    overflow: hidden;
                }}
            </style>
            <script id="embedded-json"></script>
        </body>
    </html>
"""


def static_html(log: object, **options: Any) -> tuple[str, PlaybackInfo]:
    """(self-contained HTML page, :class:`PlaybackInfo`) of the playback; options of :func:`draw`."""
    log = load_log(log)
    window = _RecordingWindow(f"youBot playback: {log.title}")
    vis = meshcat.Visualizer(window=window)
    info = draw(vis, log, **options)
    return vis.static_html(), info


def write_html(log: object, path: str | Path, **options: Any) -> PlaybackInfo:
    """Write the playback as one HTML file that opens from disk (no server, no network).

    Args:
        log: anything :func:`control.sim.logs.load_log` reads.
        path: the HTML file to write (its folder is created).
        **options: of :func:`draw` (speed, start, stop, fps, repetitions).
    """
    html, info = static_html(log, **options)
    path = Path(path)
    atomic_write_text(path, html)
    return info


# --------------------------------------------------------------------------- live


class MeshcatServer:
    """A meshcat server in a child process (:mod:`control.viz.server`), bound to ``host``.

    The child dies with this process however it ends (SIGKILL, SIGHUP of a closed terminal): it
    is given this process' pid and asks the kernel for SIGTERM on its death.

    Args:
        host: address to listen on (default loopback only).
        port: web port; None: the first free one from 7000 up.
    """

    def __init__(self, host: str = "127.0.0.1", port: int | None = None):
        if port is not None and not (isinstance(port, int) and 0 < port < 65536):
            raise OptionError(f"port: expected an integer in 1..65535, got {port!r}")
        self.host, self.port = host, port
        self.proc: subprocess.Popen | None = None
        self.zmq_url = self.web_url = ""
        self._stderr: Any = None

    def start(self, timeout: float = 30.0) -> MeshcatServer:
        """Start the child and wait for its URLs.

        Raises:
            PortInUseError: ``port`` is taken.
            YoubotError: the server did not start within ``timeout`` [s].
        """
        env = dict(os.environ)
        src = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        self._stderr = tempfile.TemporaryFile()
        cmd = [sys.executable, "-u", "-m", "control.viz.server", self.host, str(self.port or 0),
               str(os.getpid())]  # the server dies with this process
        # an interrupt after the child exists but before `proc` names it would orphan the child
        with deferred_signals():
            self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=self._stderr,
                                         stdin=subprocess.DEVNULL, env=env,
                                         start_new_session=True)  # fmt: skip
        lines = self._read_lines(2, timeout)
        if lines and lines[0] == "error=port-in-use":
            self.stop()
            raise PortInUseError(self.host, int(self.port or 0), "choose another with --port, or reuse the "
                                 "server that holds it with --zmq-url")  # fmt: skip
        urls = dict(line.split("=", 1) for line in lines if "=" in line)
        if "zmq_url" not in urls or "web_url" not in urls:
            err = self._error_text()
            self.stop()
            raise YoubotError(f"the meshcat server did not start{': ' + err if err else ''}")
        self.zmq_url, self.web_url = urls["zmq_url"], urls["web_url"]
        return self

    def _read_lines(self, count: int, timeout: float) -> list[str]:
        assert self.proc is not None and self.proc.stdout is not None
        out: list[str] = []
        sel = selectors.DefaultSelector()
        sel.register(self.proc.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + timeout
        buf = b""
        try:
            while len(out) < count:
                left = deadline - time.monotonic()
                if left <= 0 or not sel.select(left):
                    break
                chunk = os.read(self.proc.stdout.fileno(), 4096)
                if not chunk:
                    break
                buf += chunk
                while b"\n" in buf and len(out) < count:
                    line, buf = buf.split(b"\n", 1)
                    out.append(line.decode("utf-8", "replace").strip())
                    if out[-1].startswith("error="):
                        return out
        finally:
            sel.close()
        return out

    def _error_text(self) -> str:
        if self._stderr is None:
            return ""
        self._stderr.seek(0)
        lines = self._stderr.read().decode("utf-8", "replace").strip().splitlines()
        return lines[-1] if lines else ""

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def stop(self, timeout: float = 5.0) -> None:
        """Terminate the child (SIGTERM, then SIGKILL after ``timeout`` [s]) and wait for it."""
        proc, self.proc = self.proc, None
        if proc is not None:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
            if proc.stdout is not None:
                proc.stdout.close()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()


def _probe(zmq_url: str, timeout: float) -> str:
    """The web URL of the meshcat server at ``zmq_url``, or :class:`OptionError` if none answers."""
    import zmq

    ctx: zmq.Context[zmq.Socket[bytes]] = zmq.Context.instance()
    sock = ctx.socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    sock.setsockopt(zmq.SNDTIMEO, int(timeout * 1000))
    try:
        sock.connect(zmq_url)
        sock.send(b"url")
        return sock.recv().decode("utf-8")
    except zmq.ZMQError as exc:
        raise OptionError(f"zmq-url: no meshcat server answered at {zmq_url!r} within {timeout:g} s "
                          f"({exc})") from None  # fmt: skip
    finally:
        sock.close()


def _connect(zmq_url: str) -> meshcat.Visualizer:
    with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its own "You can open ..."
        return meshcat.Visualizer(zmq_url=zmq_url)


def serve(log: object, port: int | None = None, zmq_url: str | None = None, host: str = "127.0.0.1",
          out: TextIO | None = None, stop: threading.Event | None = None, connect_timeout: float = 5.0,
          **options: Any) -> int:  # fmt: skip
    """Play ``log`` live in meshcat and keep serving it until interrupted.

    Without ``zmq_url``: start a server on ``host`` (loopback by default) and ``port`` (None: the
    first free from 7000), print its URL, play, and serve until Ctrl-C (SIGINT) or SIGTERM, or
    until ``stop`` is set; then stop the server (an interrupt is raised again once the server is
    gone: the caller reports it, e.g. ``youbot play`` exits 130 or 143).  With ``zmq_url``: draw
    into that running server (its scene is replaced), print its URL and return — the server keeps
    serving.

    Args:
        log: anything :func:`control.sim.logs.load_log` reads.
        port: web port of a new server.
        zmq_url: ZeroMQ URL of a running meshcat server, e.g. ``tcp://127.0.0.1:6000``.
        host: address of a new server.
        out: where to print (default stdout).
        stop: an event that ends the serving loop (for tests and embedding).
        connect_timeout: how long to wait for a server at ``zmq_url`` [s].
        **options: of :func:`draw` (speed, start, stop, fps, repetitions).

    Returns:
        0 after ``stop`` (or at once with ``zmq_url``); 1 if the server died.

    Raises:
        PortInUseError: ``port`` is taken.
        OptionError: nothing answers at ``zmq_url``; a bad playback option.
        LogError: a malformed log (checked before any server starts).
        NonFiniteError: a NaN or infinite time or joint position (idem; as :func:`draw`).
        KeyboardInterrupt: SIGINT or SIGTERM (the caller's exception if it installed handlers,
            e.g. :class:`control.apps.signals.Interrupted`), after the server stopped.
    """
    out = out or sys.stdout
    log = load_log(log)
    log.require("t", "q", "tool_pos", *_reference(log), purpose="for playback")
    log.check_finite("q", purpose="the playback would stop there")
    if zmq_url:
        web_url = _probe(zmq_url, connect_timeout)
        vis = _connect(zmq_url)
        vis.delete()
        info = draw(vis, log, **options)
        print(f"playing {log.title}: {info.describe()}", file=out)
        print(f"open {web_url}  (the server at {zmq_url} keeps serving it)", file=out, flush=True)
        return 0
    server = MeshcatServer(host, port)
    previous = _sigterm_as_interrupt()
    try:
        server.start()
        vis = _connect(server.zmq_url)
        info = draw(vis, log, **options)
        print(f"playing {log.title}: {info.describe()}", file=out)
        print(f"open {server.web_url}  (Ctrl-C stops the server)", file=out, flush=True)
        while server.alive() and not (stop is not None and stop.is_set()):
            time.sleep(0.1)
        if stop is not None and stop.is_set():
            return 0
        print("the meshcat server stopped unexpectedly", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("stopped", file=out, flush=True)
        raise
    finally:
        server.stop()
        for signum, handler in (previous or {}).items():
            signal.signal(signum, handler)


def _sigterm_as_interrupt() -> dict[int, Any] | None:
    """Make Ctrl-C (SIGINT) and SIGTERM raise KeyboardInterrupt (main thread only).

    SIGINT is installed explicitly too: a process started in the background by a
    non-interactive shell inherits SIGINT *ignored*, and Python then keeps ignoring Ctrl-C.
    A caller's own SIGTERM handler (the ``youbot`` command's) is left in place.  Returns the
    previous handlers.
    """
    if threading.current_thread() is not threading.main_thread():
        return None
    if signal.getsignal(signal.SIGTERM) not in (signal.SIG_DFL, None):
        return None

    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    return {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
