"""Playback: the self-contained HTML in a real browser, the live server, malformed logs.

The browser test opens the exported page from disk in headless Chromium with every host name
unresolvable and an unreachable proxy (so the page can only draw what it carries), and takes
screenshots with Chromium's virtual clock advanced by a chosen time:

* *the robot is drawn*: the page against the same page with the robot (and the desired-point
  marker) hidden — the pixels that differ are the robot; there must be thousands;
* *the animation plays*: the unmodified page after 0.5 s and after 2.5 s of browser time differs,
  and only where the robot is (not noise, not the controls);
* *it plays the log's time line*: a read-only reporter script reads meshcat's animation clock and
  the joint nodes' world positions from the page (``--dump-dom``): the clock has advanced
  between the two times, and every joint is where the log's forward kinematics puts it at the
  clock's time (5 mm); set with meshcat's own time slider (``animator.seek``), the same holds.

(Chromium's virtual clock only roughly paces the animation's clock, which reads
``performance.now()``, so the checks use the time the page reports, never the budget.)

Skipped, with the reason printed, only where no Chromium is installed; a failure under CI.
"""

from __future__ import annotations

import html as html_module
import io
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.sim.logs import load_log
from control.viz import playback as viz
from procs import alive
from viz_logs import synthetic_log
from youbot_model.exceptions import LogError, OptionError

ROOT = Path(__file__).resolve().parents[1]
PLAYBACK = ROOT / "tools" / "playback.py"
SIZE = (800, 600)
TOP_BAR = 30  # rows of meshcat's "Open Controls" bar, excluded from the pixel counts


@pytest.fixture(scope="module")
def log8(tmp_path_factory) -> Path:
    """An 8-joint (planar base) log with large motion: the base drives, every joint swings."""
    return synthetic_log(tmp_path_factory.mktemp("log8"), "planar", duration=8.0, dt=0.02)


@pytest.fixture(scope="module")
def page(log8) -> Path:
    path = log8.parent / "playback.html"
    info = viz.write_html(log8, path)
    assert info.frames == 241 and info.fps == 30.0 and info.duration == pytest.approx(8.0)
    return path


def _chromium() -> str:
    exe = next(filter(None, map(shutil.which, ("chromium", "chromium-browser", "google-chrome"))), None)
    if exe is None:
        reason = ("headless Chromium is not installed (Debian: apt-get install chromium chromium-driver; "
                  ".ci/run installs it)")  # fmt: skip
        if os.environ.get("CI"):
            pytest.fail(reason + " — but this is CI, where .ci/run must have installed it")
        print(f"SKIPPED: {reason}")
        pytest.skip(reason)
    return exe


def _with_script(page: Path, name: str, js: str) -> Path:
    """A copy of ``page`` running ``js`` after the viewer's own scripts."""
    html = page.read_text()
    i = html.rindex("</body>")
    out = page.with_name(name)
    out.write_text(html[:i] + f"<script>{js}</script>" + html[i:])
    return out


#: Every animation frame: hide the robot and the marker (the page's background, grid, paths).
HIDE = """
(function hide() {
    for (const p of [["meshcat", "robot"], ["meshcat", "markers"]]) {
        viewer.scene_tree.find(p).object.visible = false;
    }
    viewer.set_dirty();
    requestAnimationFrame(hide);
})();
"""


def _seek(t: float) -> str:
    """Every frame, once the animation is loaded: pause it at t [s] with meshcat's controls."""
    return SEEK.replace("TIME", repr(float(t)))


SEEK = """
(function s() {
    if (viewer.animator.actions.length) { viewer.animator.pause(); viewer.animator.seek(TIME); }
    requestAnimationFrame(s);
})();
"""


#: Every frame: write the animation's time [s] and the joint nodes' world positions (three.js
#: frame, y up) into a hidden <pre id="report"> (read-only: it drives nothing).
REPORT = """
(function r() {
    let el = document.getElementById("report");
    if (!el) {
        el = document.createElement("pre");
        el.id = "report";
        el.style.display = "none";
        document.body.appendChild(el);
    }
    const a = viewer.animator;
    const t = a.actions.length ? a.actions[0].time : -1;
    const clock = performance.now() / 1000;  // the page's own clock [s]
    if (t > 0 && !window.__first) window.__first = {t: t, clock: clock};
    const first = window.__first || {t: -1, clock: clock};
    const out = {t: t, playing: a.playing, p: {}, t_first: first.t, clock: clock - first.clock};
    const robot = viewer.scene_tree.find(["meshcat", "robot"]);
    for (const [name, node] of Object.entries(robot.children)) {
        const v = new MeshCat.THREE.Vector3();
        node.object.getWorldPosition(v);
        out.p[name] = [v.x, v.y, v.z];
    }
    el.textContent = JSON.stringify(out);
    requestAnimationFrame(r);
})();
"""


def _shoot(exe: str, html: Path, budget_ms: int, tmp: Path) -> tuple[np.ndarray, dict | None]:
    """(RGB screenshot (H, W, 3), the page's report or None) of ``html`` after ``budget_ms`` of
    (virtual) browser time."""
    from PIL import Image

    png = tmp / f"{html.stem}_{budget_ms}.png"
    profile = tmp / f"profile_{html.stem}_{budget_ms}"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-extensions", "--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-server=127.0.0.1:9",
           f"--user-data-dir={profile}", f"--window-size={SIZE[0]},{SIZE[1]}",
           f"--virtual-time-budget={budget_ms}", f"--screenshot={png}", "--dump-dom",
           html.as_uri()]  # fmt: skip
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert png.is_file(), f"no screenshot (exit {run.returncode}): {run.stderr[-2000:]}"
    shutil.rmtree(profile, ignore_errors=True)
    img = np.asarray(Image.open(png).convert("RGB"), dtype=np.int32)
    assert img.shape == (SIZE[1], SIZE[0], 3)
    report = re.search(r'<pre id="report"[^>]*>(.*?)</pre>', run.stdout, re.S)
    return img[TOP_BAR:], (json.loads(html_module.unescape(report.group(1))) if report else None)


def _differs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pixels whose colours differ by more than 40 (sum over R, G, B of 0..255)."""
    return np.abs(a - b).sum(axis=2) > 40


def _fk_positions(log_path: Path, t: float) -> dict[str, np.ndarray]:
    """World positions [m] of every joint at time t [s] of the log (q interpolated linearly)."""
    log = load_log(log_path)
    model = log.robot().model
    q = np.array([np.interp(t, log.t, log["q"][:, j]) for j in range(log.nv)])[None]
    data = model.createData()
    pin.forwardKinematics(model, data, log.configurations(model, q)[0])
    return {model.names[j]: data.oMi[j].translation.copy() for j in range(1, model.njoints)}


def test_playback_html_draws_the_robot_and_plays_its_timeline(page, log8, tmp_path):
    exe = _chromium()
    # the robot-less page, paused with meshcat's time slider at 6 s (the nodes still move)
    hidden = _with_script(page, "hidden.html", HIDE + _seek(6.0) + REPORT)
    reporting = _with_script(page, "reporting.html", REPORT)
    jobs = [(page, 500), (reporting, 2500), (hidden, 500), (reporting, 500)]
    with ThreadPoolExecutor(max_workers=2) as pool:
        shots = list(pool.map(lambda j: _shoot(exe, j[0], j[1], tmp_path), jobs))
    (early, _), (late, report), (background, report_seeked), (_, report_early) = shots
    canvas = early.shape[0] * early.shape[1]

    # the robot is drawn: thousands of pixels differ from the robot-less page
    robot_early, robot_late = _differs(early, background), _differs(late, background)
    assert robot_early.sum() > 2000 and robot_late.sum() > 2000, (robot_early.sum(), robot_late.sum())
    assert robot_early.sum() < 0.3 * canvas  # and it is a robot, not a blank or broken page
    # in the youBot's colours: orange links (the base is dark grey)
    orange = (early[..., 0] > 180) & (early[..., 1] > 80) & (early[..., 1] < 190) & (early[..., 2] < 90)
    assert (orange & robot_early).sum() > 300

    # the animation plays by itself: the robot moves between 0.5 s and 2.5 s of browser time ...
    moved = _differs(early, late)
    assert moved.sum() > 1500, moved.sum()
    # ... and what changed is the robot (and the marker), not the background, paths or controls
    assert (moved & ~(robot_early | robot_late)).sum() <= 0.02 * moved.sum()

    # the animation clock runs (meshcat's own state, read from the page): within the page that
    # ran longest, it advanced by more than 0.5 s, at the page's own clock rate (two browser
    # processes start at different moments, so their times are not compared with each other)
    t0, t1 = report_early["t"], report["t"]
    assert report["playing"] and 0.0 < t0 <= 8.0 and 0.0 < t1 <= 8.0, (t0, t1)
    advanced = t1 - report["t_first"]
    assert advanced > 0.5 and advanced == pytest.approx(report["clock"], rel=0.2, abs=0.05), report
    # ... and every joint is drawn where the log's forward kinematics puts it at that time
    for rep, t in ((report_early, t0), (report, t1)):
        fk = _fk_positions(log8, t)
        for name, (x, y, z) in rep["p"].items():
            if name in fk:  # three.js is y up: (x, y, z)_three = (x, z, -y)_world
                assert np.linalg.norm(np.array([x, -z, y]) - fk[name]) < 5e-3, (name, t)
    assert {"base_yaw", *ym.ARM_JOINTS} <= set(report["p"])  # (base_x, base_y carry no geometry)

    # and meshcat's time slider (the animation controls) puts the robot at the time it is set to
    assert report_seeked["t"] == pytest.approx(6.0) and not report_seeked["playing"]
    fk = _fk_positions(log8, 6.0)
    for name, (x, y, z) in report_seeked["p"].items():
        assert np.linalg.norm(np.array([x, -z, y]) - fk[name]) < 5e-3, name


def test_playback_html_is_self_contained(page):
    html = page.read_text()
    assert len(html) > 500_000  # the viewer's JavaScript is inlined
    urls = set(re.findall(r"\b(?:https?|wss?|ftp)://[^\s\"'`<>()\\]+", html))
    # an XML namespace name (never fetched) and the template of Viewer.connect()'s websocket, which
    # the static page never calls
    assert urls <= {"http://www.w3.org/1999/xhtml", "ws://${location.host}"}, urls
    assert not re.search(r"<(script|link|img|iframe)\b[^>]*\b(src|href)\s*=", html, re.I)
    assert "viewer.connect(" not in html  # no websocket to a server
    assert html.count('fetch("data:application/octet-binary;base64,') > 20  # the scene, inline


def test_window_and_speed_options(log8, tmp_path):
    info = viz.write_html(log8, tmp_path / "w.html", speed=2.0, start=1.0, stop=3.0)
    assert (info.start, info.stop, info.frames) == (1.0, 3.0, 31) and info.duration == pytest.approx(1.0)
    info = viz.write_html(log8, tmp_path / "f.html", speed=0.5)  # slow motion: the log's 50 Hz limit
    assert info.fps == pytest.approx(25.0) and info.frames == 401 and info.duration == pytest.approx(16.0)
    for bad in ({"speed": 0.0}, {"start": 9.0}, {"start": 2.0, "stop": 1.0}, {"stop": -1.0}, {"fps": -3}):
        with pytest.raises(OptionError):
            viz.write_html(log8, tmp_path / "x.html", **bad)


def test_kinematic_logs_play(tmp_path):
    from control.experiments.kinematic import object_capture_line

    res = object_capture_line(duration=0.6, dt=2e-3)
    info = viz.write_html(res, tmp_path / "k.html")
    log = load_log(res)
    assert log.kind == "kinematic" and log.base == "fixed" and "base_pose" in log
    assert info.frames == 19 and (tmp_path / "k.html").stat().st_size > 500_000


# ------------------------------------------------------------------------ live server


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    """Whether something accepts connections on 127.0.0.1:port."""
    try:
        socket.create_connection(("127.0.0.1", port), timeout=2).close()
    except OSError:
        return False
    return True


def test_live_server_serves_the_page_and_stops_on_ctrl_c(log8):
    port = _free_port()
    proc = subprocess.Popen([sys.executable, str(PLAYBACK), str(log8), "--port", str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        lines = []
        for line in proc.stdout:
            lines.append(line)
            if line.startswith("open "):
                break
        url = lines[-1].split()[1]
        assert url == f"http://127.0.0.1:{port}/static/", lines
        with urllib.request.urlopen(url, timeout=10) as r:
            assert r.status == 200 and b"MeshCat.Viewer" in r.read()
        with urllib.request.urlopen(url + "main.min.js", timeout=10) as r:
            assert r.status == 200 and len(r.read()) > 500_000
        assert _listening(port)
        proc.send_signal(signal.SIGINT)  # Ctrl-C
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err  # 128 + SIGINT, like every youbot tool
    assert "stopped" in out and "Traceback" not in err
    assert err.strip().splitlines() == ["youbot play: interrupted (SIGINT)"], err
    assert not _listening(port)  # the server child is gone too


def test_a_taken_port_is_a_one_line_error(log8):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        run = subprocess.run([sys.executable, str(PLAYBACK), str(log8), "--port", str(port)],
                             capture_output=True, text=True, timeout=60)  # fmt: skip
    assert run.returncode == 2
    assert run.stderr.strip().count("\n") == 0 and "Traceback" not in run.stderr
    assert f"port {port} on 127.0.0.1 is already in use" in run.stderr


def test_zmq_url_draws_into_a_running_server(log8):
    import meshcat

    with viz.MeshcatServer() as server:
        assert viz.serve(log8, zmq_url=server.zmq_url, out=io.StringIO()) == 0
        html = meshcat.Visualizer(zmq_url=server.zmq_url).static_html()  # meshcat's own export
        with urllib.request.urlopen(server.web_url, timeout=10) as r:
            assert r.status == 200
    # the server holds the same scene that write_html records without one
    window = viz._RecordingWindow()
    viz.draw(meshcat.Visualizer(window=window), log8)
    assert html.count('fetch("data:') == len(window.commands)
    with pytest.raises(OptionError, match="no meshcat server answered"):
        viz.serve(log8, zmq_url=f"tcp://127.0.0.1:{_free_port()}", connect_timeout=0.5)


# ------------------------------------------------------------------------ malformed logs


def _run(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(PLAYBACK), *argv], capture_output=True, text=True, timeout=60)


def test_malformed_logs_name_the_missing_field(log8, tmp_path, capsys):
    from control.apps.cli import main

    arrays = dict(np.load(log8))
    no_q = tmp_path / "no_q.npz"
    np.savez(no_q, **{k: v for k, v in arrays.items() if k != "q"})
    run = _run(str(no_q), "--html", str(tmp_path / "x.html"))
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "field 'q': missing (joint positions [rad]" in run.stderr and run.stderr.count("\n") == 1

    no_path = tmp_path / "no_tool.npz"
    np.savez(no_path, **{k: v for k, v in arrays.items() if k != "tool_pos_d"})
    with pytest.raises(LogError, match="field 'tool_pos_d': missing") as exc:
        viz.write_html(no_path, tmp_path / "x.html")
    assert exc.value.field == "tool_pos_d"

    short = tmp_path / "short.npz"
    np.savez(short, **{**arrays, "q": arrays["q"][:-7]})
    with pytest.raises(LogError, match=r"field 'q': has 394 rows, expected 401"):
        load_log(short)

    truncated = tmp_path / "truncated" / "log.npz"
    truncated.parent.mkdir()
    truncated.write_bytes(log8.read_bytes()[: log8.stat().st_size // 2])
    assert main(["play", str(truncated.parent), "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert "truncated" in err and str(truncated) in err and err.count("\n") == 1

    assert main(["play", str(tmp_path / "nothing.npz")]) == 2
    assert "no such log file" in capsys.readouterr().err
    assert not (tmp_path / "x.html").exists()


def _server_children(pid: int) -> list[int]:
    """The child processes of ``pid`` running control.viz.server (from /proc)."""
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            kids = (task / "children").read_text().split()
        except OSError:
            continue
        for k in kids:
            try:
                cmd = Path(f"/proc/{k}/cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            if b"control.viz.server" in cmd:
                out.append(int(k))
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig", [signal.SIGHUP, signal.SIGKILL])
def test_the_server_dies_with_youbot_play(log8, sig):
    # the terminal closing (SIGHUP) or a SIGKILL ends `youbot play` without its cleanup: the
    # meshcat server (in its own session) must not outlive it and hold its ports
    port = _free_port()
    proc = subprocess.Popen([sys.executable, str(PLAYBACK), str(log8), "--port", str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    server = []
    try:
        for line in proc.stdout:
            if line.startswith("open "):
                break
        server = _server_children(proc.pid)
        assert len(server) == 1 and _listening(port)
        proc.send_signal(sig)
        proc.wait(timeout=20)
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and alive(server[0]):
            time.sleep(0.05)
        assert not alive(server[0]), f"the server {server[0]} outlived its parent ({sig.name})"
        while time.monotonic() < deadline and _listening(port):  # its sockets go as it is reaped
            time.sleep(0.05)
        assert not _listening(port), f"port {port} still taken 5 s after {sig.name}"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in server:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)



@pytest.fixture(scope="module")
def nan_log(tmp_path_factory) -> Path:
    """A 5-joint log whose joint 3 (column 3) is NaN at sample 20 (t = 0.4 s) and +inf at 30."""
    tmp = tmp_path_factory.mktemp("nan")
    src = synthetic_log(tmp / "src", "fixed", duration=1.0, dt=0.02)
    arrays = dict(np.load(src, allow_pickle=False))
    arrays["q"][20, 3], arrays["q"][30, 3] = np.nan, np.inf
    np.savez(tmp / "log.npz", **arrays)
    (tmp / "result.json").write_text((src.parent / "result.json").read_text())
    return tmp / "log.npz"


@pytest.mark.parametrize("call", ["write_html", "static_html", "serve"])
def test_the_playback_api_refuses_a_non_finite_sample_naming_index_time_and_joint(call, nan_log, tmp_path):
    # the library used to stop the animation silently at the first NaN sample (only the tool
    # checked); every entry point now raises before drawing or starting a server
    import threading

    from youbot_model.exceptions import NonFiniteError

    log = load_log(nan_log)
    name = log.joint_names[3]
    args = {"write_html": (tmp_path / "p.html",), "static_html": (), "serve": ()}[call]
    stop = threading.Event()
    stop.set()  # (without the check, serve would draw, then return at once)
    opts = {"serve": {"stop": stop, "out": io.StringIO()}}.get(call, {})
    with pytest.raises(NonFiniteError, match=rf"field 'q': non-finite value at sample 20 of 51 "
                                             rf"\(t = 0\.4 s\), joint {name} \(column 3\)"):  # fmt: skip
        getattr(viz, call)(log, *args, **opts)
    assert not (tmp_path / "p.html").exists()
    arrays = dict(np.load(nan_log, allow_pickle=False))
    arrays["q"][20, 3] = 0.0  # the infinity at sample 30 is named too
    with pytest.raises(NonFiniteError, match=rf"sample 30 of 51 \(t = 0\.6 s\), joint {name}"):
        getattr(viz, call)(load_log(arrays), *args, **opts)


def test_a_figure_is_written_whole_or_not_at_all(log8, tmp_path, monkeypatch):
    # `youbot simulate --plots DIR` with DIR outside --out writes the figures straight into DIR:
    # a savefig that dies half-way must leave the previous figure, not half a new one, and no
    # temporary file behind
    from matplotlib.figure import Figure

    from control.viz import plots

    out = tmp_path / "figures"
    out.mkdir()
    (out / "joint_error.png").write_bytes(b"the previous figure")
    real = Figure.savefig

    def dies_half_way(self, fname, *args, **kwargs):
        if "joint_error" in str(fname):
            Path(fname).write_bytes(b"\x89PNG half")
            raise OSError(28, "No space left on device")
        return real(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", dies_half_way)
    with pytest.raises(OSError, match="No space left"):
        plots.plot_log(log8, out, figures=("tool_path_xyz", "joint_error"))
    assert (out / "joint_error.png").read_bytes() == b"the previous figure"
    assert sorted(p.name for p in out.iterdir()) == ["joint_error.png", "tool_path_xyz.png"]
    assert (out / "tool_path_xyz.png").read_bytes()[:4] == b"\x89PNG"  # the one before it: whole
