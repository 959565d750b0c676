"""control.experiments.sweep / youbot sweep: the design, one run, the table, resuming, the Dask cluster."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import youbot_model as ym
from control.apps.cli import main as youbot
from control.experiments import sweep
from control.experiments.sweep import RunSpec, Span
from control.sim.logs import jsonable

ROOT = Path(__file__).resolve().parents[1]

#: A tiny sweep: one bandwidth the 2.5 ms loop holds with either gains, one it does not hold
#: (the torque chatters at the limits), 0.1 s each.
TINY = {"bandwidth_rad_s": (20.0, 3000.0), "period_s": (2.5e-3,)}
SETTINGS = {"duration_s": 0.1}


def _sweep(argv):
    """The exit status of ``youbot sweep ARGV`` (a usage error's too: argparse exits)."""
    try:
        return youbot(["sweep", *argv])
    except SystemExit as exc:
        return int(exc.code or 0)


def _comparable(rows):
    """The rows as text without the wall time, sorted by run id (NaN == NaN)."""
    return sorted(tuple(sweep.format_value(r[c]) for c in sweep.COLUMNS if c != "wall_time_s") for r in rows)


def test_grid_and_random_designs_are_deterministic():
    a = sweep.grid({"bandwidth_rad_s": Span(5, 2000, 25), "perturb": (0.0, 0.5)})
    assert len(a) == 25 * 2 * 2 * 2  # bandwidth × gains × default periods × perturb
    assert [s.run_id for s in a] == [s.run_id for s in sweep.grid({"perturb": (0.0, 0.5)})]
    assert len({s.run_id for s in a}) == len(a)
    assert {s.bandwidth_rad_s for s in a} >= {5.0, 100.0, 2000.0}  # geometric, rounded values
    r1 = sweep.random_design(30, {"gamma": Span(10, 1000)}, seed=3)
    r2 = sweep.random_design(30, {"gamma": Span(10, 1000)}, seed=3)
    assert r1 == r2 and r1 != sweep.random_design(30, {"gamma": Span(10, 1000)}, seed=4)
    assert all(10 <= s.gamma <= 1000 and 5 <= s.bandwidth_rad_s <= 2000 for s in r1)
    assert {s.gains for s in r1} == {"inertia", "diagonal"}
    # the id depends on the parameters only, not on how the design was made
    spec = RunSpec(bandwidth_rad_s=100.0, gains="diagonal", period_s=2.5e-3)
    assert spec.run_id == RunSpec(period_s=0.0025, gains="diagonal", bandwidth_rad_s=1e2).run_id
    assert spec.run_id != dataclasses.replace(spec, seed=1).run_id


def test_values_from_the_command_line():
    assert sweep.parse_values("5:2000:3", "bandwidth_rad_s") == Span(5.0, 2000.0, 3, True)
    assert Span(5.0, 2000.0, 3).values() == (5.0, 100.0, 2000.0)
    assert sweep.parse_values("0:0.5:3", "perturb").values() == (0.0, 0.25, 0.5)
    assert sweep.parse_values("10:1000:3:lin", "gamma").values() == (10.0, 505.0, 1000.0)
    assert sweep.parse_values("0.001, 0.0025", "period_s") == (1e-3, 2.5e-3)
    assert sweep.parse_values("inertia", "gains") == ("inertia",)
    for text, axis in (("-5", "bandwidth_rad_s"), ("5:x:3", "bandwidth_rad_s"), ("0.5", "zeta"),
                       ("0:10:3", "bandwidth_rad_s"), ("1.5", "perturb"), ("1", "period_s")):
        with pytest.raises(ym.OptionError):
            sweep.parse_values(text, axis)
    with pytest.raises(ym.UnknownNameError):
        sweep.grid({"scenario": ("nosuch",)})
    with pytest.raises(ym.UnknownNameError):
        sweep.grid({"bandwidth": (10.0,)})


def test_a_run_that_raises_is_an_unstable_row_with_its_message():
    row = sweep.run_one(RunSpec(bandwidth_rad_s=2e5, duration_s=0.01))  # design_gains refuses > 1e5
    assert row["stable"] is False and row["completed"] is False
    assert "bandwidth" in row["error"] and "\n" not in row["error"]
    assert np.isnan(row["final_joint_error_rad"]) and row["run_id"] == RunSpec(bandwidth_rad_s=2e5,
                                                                               duration_s=0.01).run_id


def test_joint_by_joint_gains_feed_back_k_diag_M():
    """The diagonal runs' controller: the same law with K_v = k diag M̂(q) instead of k M̂(q)."""
    robot = ym.load()
    model = robot.model
    from youbot_model.perturb import perturbed_model

    believed = perturbed_model(model, 0.5, 0)
    spec = RunSpec(gains="diagonal", bandwidth_rad_s=40.0, period_s=1e-3)
    diag = sweep.make_sweep_controller(spec, model, believed)
    full = sweep.make_sweep_controller(dataclasses.replace(spec, gains="inertia"), model, believed)
    q = ym.pose("capture_start", model)
    lam, K = diag.feedback_matrices(q)
    _, K_full = full.feedback_matrices(q)
    assert np.allclose(K, np.diag(np.diag(K_full))) and not np.allclose(K, K_full)
    rng = np.random.default_rng(2)
    q_d, dq, dq_d = q + rng.uniform(-1e-3, 1e-3, 5), rng.uniform(-0.01, 0.01, 5), rng.uniform(-0.01, 0.01, 5)
    tau_d = diag.torque(q, dq, q_d, dq_d, np.zeros(5), 1e-3)
    tau_f = full.torque(q, dq, q_d, dq_d, np.zeros(5), 1e-3)
    r = lam * (q_d - q) + (dq_d - dq)
    assert np.all(np.abs(tau_f) < model.effortLimit)  # unsaturated: the difference is the feedback's
    assert np.allclose(tau_d - tau_f, (K - K_full) @ r, rtol=1e-9, atol=1e-12)
    assert diag.options.shaping == "diagonal" and full.options.shaping == "inertia"


def test_the_table_streams_and_an_interrupted_sweep_resumes(tmp_path):
    specs = sweep.grid(TINY, **SETTINGS)
    assert len(specs) == 4
    full = sweep.run_sweep(specs, tmp_path / "full.csv", workers=1, progress=False)
    assert full.ran == 4 and full.pending == 0 and len(full.rows) == 4
    assert sorted(r["stable"] for r in full.rows) == [False, False, True, True]
    high = [r for r in full.rows if r["bandwidth_rad_s"] == 3000]
    assert all(not r["stable"] and r["torque_chatter"] > 0.05 for r in high)

    # interrupted after two rows (as by Ctrl-C), then killed in the middle of writing a third
    table = tmp_path / "runs.csv"
    seen = []

    def stop_after_two(row):
        seen.append(row["run_id"])
        assert sweep.read_table(table)[-1]["run_id"] == row["run_id"]  # written and flushed first
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sweep.run_sweep(specs, table, workers=1, progress=False, on_row=stop_after_two)
    assert [r["run_id"] for r in sweep.read_table(table)] == seen
    with open(table, "a") as f:
        f.write(sweep.table_line(full.rows[0])[:40])  # a torn last line
    resumed = sweep.run_sweep(specs, table, workers=1, progress=False)
    assert (resumed.ran, resumed.skipped, resumed.pending) == (2, 2, 0)
    ids = [r["run_id"] for r in sweep.read_table(table)]
    assert len(ids) == len(set(ids)) == 4  # every run exactly once
    assert _comparable(resumed.rows) == _comparable(full.rows)
    # nothing left to do; --limit runs part of a sweep
    assert sweep.run_sweep(specs, table, workers=1, progress=False).ran == 0
    part = sweep.run_sweep(specs, tmp_path / "part.csv", workers=1, progress=False, limit=1)
    assert (part.ran, part.pending) == (1, 3)
    with pytest.raises(sweep.TableError):
        (tmp_path / "other.csv").write_text("a,b\n1,2\n")
        sweep.run_sweep(specs, tmp_path / "other.csv", workers=1, progress=False)


def test_a_dask_cluster_gives_the_same_table_as_local_processes(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    specs = sweep.grid(TINY, **SETTINGS)
    local = sweep.run_sweep(specs, tmp_path / "local.csv", workers=2, progress=False)
    assert local.ran == 4
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, host="127.0.0.1",
                                  protocol="tcp", dashboard_address=None) as cluster:  # fmt: skip
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        remote = sweep.run_sweep(specs, tmp_path / "dask.csv", scheduler=cluster.scheduler_address,
                                 progress=False)  # fmt: skip
    assert (remote.ran, remote.lost, remote.pending) == (4, 0, 0)
    assert _comparable(remote.rows) == _comparable(local.rows)
    assert [r["run_id"] for r in remote.rows] == [r["run_id"] for r in local.rows]


def _rows(bands):
    """Synthetic rows: stable where ``bands[(gains, period)]`` says (bandwidth interval)."""
    rows = []
    for spec in sweep.grid({"bandwidth_rad_s": Span(5, 2000, 13), "perturb": (0.0, 0.5)}):
        lo, hi = bands[(spec.gains, spec.period_s)]
        row = {**spec.params(), **dict.fromkeys(sweep.RESULTS, 0.0), "error": ""}
        row.update(stable=lo <= spec.bandwidth_rad_s <= hi, final_joint_error_rad=10.0 / spec.bandwidth_rad_s)
        rows.append(row)
    return rows


def test_summary_bands_and_maps(tmp_path):
    v = Span(5, 2000, 13).values()
    rows = _rows({("inertia", 1e-3): (5, 1000), ("diagonal", 1e-3): (5, 60),
                  ("inertia", 2.5e-3): (5, 400), ("diagonal", 2.5e-3): (20, 30)})  # fmt: skip
    rows[0]["stable"] = False  # one unstable run of two at a bandwidth: that bandwidth is not stable
    assert (rows[0]["gains"], rows[0]["period_s"], rows[0]["bandwidth_rad_s"]) == ("inertia", 1e-3, v[0])
    s = sweep.summarize(rows)
    assert s["by"] == "perturb" and s["n_runs"] == len(rows) == 13 * 8
    assert s["bandwidth_grid_rad_s"] == list(v)
    band = {(b["gains"], b["period_s"]): b for b in s["bands"]}
    b = band[("inertia", 1e-3)]
    assert b["band_rad_s"] == [v[1], v[10]] and b["first_unstable_above_rad_s"] == v[11]
    assert b["by_perturb"]["0.5"]["band_rad_s"] == [v[0], v[10]]
    assert not b["lower_edge_at_grid_min"] and b["last_unstable_below_rad_s"] == v[0]
    assert band[("diagonal", 1e-3)]["band_rad_s"] == [v[0], v[4]]
    assert band[("inertia", 2.5e-3)]["band_rad_s"] == [v[0], v[8]]
    assert band[("diagonal", 2.5e-3)]["band_rad_s"] == [v[3], v[3]]
    ratios = {r["period_s"]: r for r in s["ratios"]}
    assert ratios[1e-3]["span_ratio"] == pytest.approx((v[10] / v[1]) / (v[4] / v[0]))
    assert ratios[2.5e-3]["span_ratio"] == pytest.approx(v[8] / v[0])
    assert ratios[2.5e-3]["width_ratio"] == float("inf")
    files = sweep.plot_maps(rows, tmp_path)
    names = sorted(f.name for f in files)
    assert names == sorted(["error_map_inertia_1ms.png", "error_map_diagonal_1ms.png", "stable_fraction.png",
                            "error_map_inertia_2.5ms.png", "error_map_diagonal_2.5ms.png"])  # fmt: skip
    assert all(f.read_bytes()[:4] == b"\x89PNG" for f in files)
    json.dumps(jsonable(s), allow_nan=False)
    # a random design's second axis is binned (here 8 geometric bins of gamma)
    index, labels = sweep.y_cells(list(np.geomspace(10.0, 1000.0, 30)), "gamma")
    assert len(labels) == 8 and (index(10.0), index(1000.0)) == (0, 7) and labels[0] == "10–17.8"


def test_the_tool_runs_resumes_and_writes_the_maps(tmp_path, capsys):
    argv = ["--bandwidth", "20,3000", "--period", "0.0025", "--gains", "inertia", "--duration", "0.05",
            "--workers", "1", "--no-progress", "--out", str(tmp_path)]  # fmt: skip
    assert _sweep(argv) == 0
    assert "2 run now" in capsys.readouterr().out
    assert _sweep(argv) == 0
    assert "0 run now, 2 already in" in capsys.readouterr().out
    for name in ("runs.csv", "summary.json", "stable_fraction.png", "error_map_inertia_2.5ms.png"):
        assert (tmp_path / name).is_file(), name
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["n_runs"] == 2 and summary["bands"][0]["band_rad_s"] == [20.0, 20.0]
    assert _sweep([*argv, "--bandwidth", "20,100,3000", "--limit", "0", "--no-maps"]) == 1  # pending


def test_user_errors_exit_2_with_one_line(capsys):
    for argv in (["--scenario", "nosuch"], ["--workers", "0"], ["--period", "1"], ["--gains", "joint"],
                 ["--map-y", "bandwidth"], ["--bandwidth", "5:2000"], ["--perturb", "0,2"]):  # fmt: skip
        assert _sweep([*argv, "--dry-run"]) == 2, argv
        err = capsys.readouterr().err
        assert err.strip().count("\n") == 0 and "error" in err, (argv, err)
    for argv in (["--bandwidth", "-5"], ["--zeta", "0.5"]):  # the tool itself, as a user runs it
        run = subprocess.run([sys.executable, str(ROOT / "tools" / "sweep.py"), *argv, "--dry-run"],
                             capture_output=True, text=True)  # fmt: skip
        assert run.returncode == 2, (argv, run.stdout, run.stderr)
        assert "Traceback" not in run.stderr and run.stderr.strip().count("\n") == 0, run.stderr


def test_every_runs_options_are_checked_before_the_sweep(tmp_path, capsys):
    # --duration 1e9 is beyond what a simulation accepts: one line, exit 2, no run, no table
    argv = ["--bandwidth", "20,200", "--period", "0.001", "--gains", "inertia,diagonal", "--duration", "1e9",
            "--workers", "1", "--no-progress", "--out", str(tmp_path)]  # fmt: skip
    assert _sweep(argv) == 2
    captured = capsys.readouterr()
    assert captured.err.strip().count("\n") == 0 and "duration" in captured.err, captured.err
    assert "raised" not in captured.out
    assert not (tmp_path / "runs.csv").exists()
    with pytest.raises(ym.OptionError, match="duration"):
        sweep.run_sweep(sweep.grid(TINY, duration_s=1e9), tmp_path / "t.csv", workers=1)


def test_a_table_another_sweep_writes_is_refused(tmp_path, capsys):
    import os

    table = tmp_path / "runs.csv"
    argv = ["--bandwidth", "20", "--period", "0.0025", "--gains", "inertia", "--duration", "0.05",
            "--workers", "1", "--no-progress", "--no-maps", "--out", str(tmp_path)]  # fmt: skip
    # another sweep holds the table: flock locks belong to open files, so one held here blocks a
    # sweep run in this process as it would one in another process
    with sweep.TableLock(table):
        assert table.with_name("runs.csv.lock").read_text().strip() == str(os.getpid())
        assert _sweep(argv) == 2
        err = capsys.readouterr().err
        busy = f"table {table} is being written by another sweep (pid {os.getpid()})"
        assert err == f"youbot sweep: error: {busy}\n"
        with pytest.raises(sweep.TableBusyError, match=r"is being written by another sweep \(pid \d+\)"):
            sweep.run_sweep(sweep.grid(TINY, **SETTINGS), table, workers=1)
    assert not table.exists() or len(sweep.read_table(table)) == 0
    assert _sweep(argv) == 0  # the lock went with its holder
    assert len(sweep.read_table(table)) == 1
