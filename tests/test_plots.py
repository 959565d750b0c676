"""Plots: every figure for logs of the three variants, their content, and malformed logs."""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from control.sim.logs import load_log
from control.viz import plots
from viz_logs import synthetic_log
from youbot_model.exceptions import LogError, OptionError, UnknownNameError

ROOT = Path(__file__).resolve().parents[1]
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> dict[str, Path]:
    """Closed-loop layout logs of the 5-, 6- and 8-joint variants (cheap, no controller)."""
    return {base: synthetic_log(tmp_path_factory.mktemp(base), base, duration=3.0, dt=0.01)
            for base in ("fixed", "yaw", "planar")}  # fmt: skip


@pytest.fixture(scope="module")
def runs(logs, tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, Path]]:
    """The command-line tools as a user runs them, two at a time (matplotlib is slow here):
    ``tools/plots.py LOG --out DIR`` for each variant, and a short closed-loop
    ``tools/simulate.py ... --html FILE --plots DIR``."""
    jobs = {}
    for base, log in logs.items():
        out = tmp_path_factory.mktemp(f"plots_{base}")
        jobs[base] = ([str(ROOT / "tools" / "plots.py"), str(log), "--out", str(out)], out)
    sim = tmp_path_factory.mktemp("sim")
    simulate = [str(ROOT / "tools" / "simulate.py"), "line300", "--duration", "0.3", "--out", str(sim),
                "--html", str(sim / "playback.html"), "--plots", str(sim / "plots")]  # fmt: skip
    jobs["simulate"] = (simulate, sim)

    def run(argv: list[str]) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, *argv], capture_output=True, text=True, timeout=300)

    with ThreadPoolExecutor(max_workers=2) as pool:
        done = dict(zip(jobs, pool.map(run, [argv for argv, _ in jobs.values()]), strict=True))
    return {name: (done[name], out) for name, (_, out) in jobs.items()}


@pytest.mark.parametrize("base, nv", [("fixed", 5), ("yaw", 6), ("planar", 8)])
def test_every_figure_for_every_variant(logs, runs, base, nv):
    log = load_log(logs[base])
    assert log.nv == nv and log.base == base
    run, out = runs[base]
    assert run.returncode == 0, run.stderr
    files = [Path(line) for line in run.stdout.split()]
    assert [f.name for f in files] == [f"{name}.png" for name in plots.FIGURES]
    assert sorted(out.iterdir()) == sorted(files)
    for f in files:
        data = f.read_bytes()
        assert len(data) > 10_000 and data.startswith(PNG), f


def test_the_figures_show_what_they_say(logs):
    """Log scales, units in the labels, ±limit lines at the effort limits, one line per joint."""
    log = load_log(logs["yaw"])
    m = log.n
    ax = plots._BUILDERS["joint_error"](log, m).axes[0]
    assert ax.get_yscale() == "log" and "[rad]" in ax.get_ylabel() and "[s]" in ax.get_xlabel()
    assert len(ax.get_lines()) == log.nv

    fig = plots._BUILDERS["torques"](log, m)
    limit = log["effort_limit"]
    for k, ax in enumerate(fig.axes[: log.nv]):
        levels = sorted(line.get_ydata()[0] for line in ax.get_lines())
        assert levels == pytest.approx([-limit[k], limit[k]]) and ax.get_ylabel() == "τ [N·m]"

    fig = plots._BUILDERS["tool_path_xyz"](log, m)
    assert [a.get_ylabel() for a in fig.axes] == ["x [mm]", "y [mm]", "z [mm]", "‖p_d − p‖ [mm]"]
    actual = fig.axes[0].get_lines()[1].get_ydata()
    assert actual[0] == pytest.approx(log["tool_pos"][0, 0] * 1e3)  # metres → millimetres

    # weights: the shared structure gives mass, first moment, inertia, then friction panels
    fig = plots._BUILDERS["weights"](log, m)
    titles = [a.get_title() for a in fig.axes]
    assert titles[:3] == ["shared π: mass m", "shared π: first moment m·c", "shared π: rotational inertia I"]
    assert "viscous" in titles[3] and "Coulomb" in titles[4]
    mass = fig.axes[0]
    assert mass.get_yscale() == "log" and len(mass.get_lines()) == log.nv
    # the synthetic weights start 50 % off and decay towards the truth: so does the plotted error
    err = mass.get_lines()[1].get_ydata()
    assert err[0] == pytest.approx(0.5) and err[-1] < 0.1 * err[0]


def test_kinematic_logs_plot_what_they_have(tmp_path):
    from control.experiments.kinematic import freedoms_pose_tracking

    res = freedoms_pose_tracking(duration=0.3, dt=2e-3)
    files = plots.plot_log(res, tmp_path)
    assert [f.stem for f in files] == ["tool_path_3d", "tool_path_xyz", "joint_error", "summary"]
    log = load_log(res)
    assert log.kind == "kinematic" and log.base == "planar" and log.nv == 8


def test_bad_options_and_logs(logs, tmp_path):
    with pytest.raises(OptionError, match="format"):
        plots.plot_log(logs["fixed"], tmp_path, formats=("gif",))
    with pytest.raises(UnknownNameError, match="figure 'nope'"):
        plots.plot_log(logs["fixed"], tmp_path, figures=("nope",))
    arrays = dict(np.load(logs["fixed"]))
    with pytest.raises(LogError, match="field 't': missing"):
        plots.plot_log({k: v for k, v in arrays.items() if k != "t"}, tmp_path)
    with pytest.raises(LogError, match="field 'weights'"):
        plots.plot_log({**arrays, "weights": arrays["weights"][:-3]}, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_simulate_flags_and_the_plot_tool(logs, runs, tmp_path):
    run, out = runs["simulate"]
    assert run.returncode == 0, run.stderr
    assert (out / "playback.html").stat().st_size > 500_000 and (out / "log.npz").is_file()
    assert {p.stem for p in (out / "plots").glob("*.png")} == set(plots.FIGURES)
    assert "plots: 7 files" in run.stdout and "playback:" in run.stdout

    bad = tmp_path / "bad.npz"
    arrays = dict(np.load(logs["fixed"]))
    np.savez(bad, **{k: v for k, v in arrays.items() if k != "q"})
    tool = str(ROOT / "tools" / "plots.py")
    run = subprocess.run([sys.executable, tool, str(bad), "--out", str(tmp_path / "p")], capture_output=True,
                         text=True)  # fmt: skip
    assert run.returncode == 2 and "field 'q': missing" in run.stderr and "Traceback" not in run.stderr

    from control.apps.cli import main

    # PNG and SVG through the command line, for the 8-joint log
    argv = ["plot", str(logs["planar"]), "--out", str(tmp_path / "svg"), "--format", "svg", "--format", "png",
            "--figure", "summary", "--figure", "weights"]  # fmt: skip
    assert main(argv) == 0
    files = sorted((tmp_path / "svg").iterdir())
    assert [p.name for p in files] == ["summary.png", "summary.svg", "weights.png", "weights.svg"]
    svg = files[1].read_bytes()
    assert svg.lstrip().startswith(b"<?xml") and b"<svg" in svg and len(svg) > 10_000


# ------------------------------------------------------------------ logs with nothing to draw


def _variant(src: Path, out: Path, drop: tuple[str, ...] = (), **change) -> Path:
    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files if k not in drop}
    out.mkdir()
    np.savez(out / "log.npz", **{**arrays, **change})
    return out / "log.npz"


def _plot_cli(capsys, *argv: str) -> tuple[int, str, list[str]]:
    from control.apps.cli import main

    code = main(["plot", *argv])
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    return code, out.out, out.err.strip().splitlines()


def test_an_all_nan_log_is_refused_not_drawn_blank(logs, tmp_path, capsys):
    with np.load(logs["fixed"]) as z:
        nan = {k: np.full(z[k].shape, np.nan) for k in z.files
               if k != "t" and z[k].dtype.kind == "f" and z[k].shape[:1] == z["t"].shape}  # fmt: skip
    log = _variant(logs["fixed"], tmp_path / "nan", **nan)
    code, out, err = _plot_cli(capsys, str(log), "--out", str(tmp_path / "f"))
    assert code == 2 and out == "" and len(err) == 1, err
    assert "field 'q': no figure to draw: the first sample (t = 0.0 s)" in err[0]
    assert not (tmp_path / "f").exists() or not list((tmp_path / "f").iterdir())


def test_a_figure_the_log_has_no_fields_for_is_refused(logs, tmp_path, capsys):
    log = _variant(logs["fixed"], tmp_path / "noweights", drop=("weights", "t_w"))
    code, out, err = _plot_cli(capsys, str(log), "--out", str(tmp_path / "f"), "--figure", "weights")
    assert code == 2 and out == "" and len(err) == 1, err
    assert "no figure to draw: this closed-loop log lacks the fields of weights" in err[0]
    with pytest.raises(LogError, match="lacks the fields of weights"):
        plots.plot_log(log, tmp_path / "g", figures=("weights",))
    written = plots.plot_log(log, tmp_path / "g", figures=("weights", "torques"))
    assert written == [tmp_path / "g" / "torques.png"]


def test_non_finite_tool_paths_leave_their_figures_out(logs, tmp_path):
    with np.load(logs["fixed"]) as z:
        shape = z["tool_pos"].shape
    log = _variant(logs["fixed"], tmp_path / "nopath", tool_pos=np.full(shape, np.nan))
    names = [p.stem for p in plots.plot_log(log, tmp_path / "f")]
    assert "tool_path_3d" not in names and "tool_path_xyz" not in names and "summary" in names


def test_unlimited_joints_are_drawn_without_a_limit_line(logs, tmp_path):
    with np.load(logs["fixed"]) as z:
        limit = z["effort_limit"].copy()
    limit[1] = np.inf
    log = _variant(logs["fixed"], tmp_path / "inf", effort_limit=limit)
    files = plots.plot_log(log, tmp_path / "f", figures=("torques", "summary"))
    assert [f.read_bytes()[:8] for f in files] == [PNG, PNG]
