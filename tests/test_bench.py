"""The benchmark (``youbot bench``) runs and reports what it promises; nothing about speed."""

from __future__ import annotations

import json
import math

from control.apps import cli


def main(argv: list[str]) -> int:
    """``youbot bench ARGV``'s exit status (argparse's usage errors included)."""
    try:
        return cli.main(["bench", *argv])
    except SystemExit as exc:
        return int(exc.code or 0)

KEYS = ("control_step_us_median", "control_step_us_p99", "reference_step_us_median", "speedup_vs_reference",
        "regressor_us_median", "sim_realtime_factor", "sim_realtime_factor_mujoco",
        "mobile_control_step_us_median", "mobile_control_step_us_p99", "mobile_reference_step_us_median",
        "mobile_speedup_vs_reference", "mobile_regressor_us_median", "kinematics_us_median",
        "reference_kinematics_us_median", "plant_step_pinocchio_us_median", "plant_step_mujoco_us_median",
        "reference_plant_step_us_median", "control_step_thesis_fln_us_median",
        "torque_thesis_fln_us_median", "thesis_fln_step_ratio", "thesis_fln_torque_ratio",
        "mobile_control_step_thesis_fln_us_median")  # fmt: skip


def test_quick_benchmark_writes_the_json_keys(tmp_path, capsys):
    out = tmp_path / "bench.json"
    assert main(["--quick", "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    for key in KEYS:
        assert key in res, key
        value = res[key]
        assert isinstance(value, (int, float)) and math.isfinite(value) and value > 0, (key, value)
    assert res["quick"] is True
    assert set(res["models"]) == {"fixed", "planar"}
    assert res["models"]["fixed"]["nv"] == 5 and res["models"]["planar"]["nv"] == 8
    for model in res["models"].values():
        for stats in (*model["fast"].values(), *model["reference"].values()):
            assert 0 < stats["min_us"] <= stats["median_us"] <= stats["p99_us"] <= stats["max_us"]
        # the reference formulas compute the same step (torque, targets, J̇q̇)
        assert all(v < 1e-9 for v in model["agreement"].values()), model["agreement"]
    machine = res["machine"]
    assert machine["cores"] >= 1 and machine["cpu"]
    assert {"python", "numpy", "pinocchio", "mujoco"} <= set(machine["versions"])
    text = capsys.readouterr().out
    assert "machine:" in text and "closed loop: frantic" in text and "NOT a measurement" in text
    assert "thesis-fln (functional-link network, numpy)" in text  # its row beside the regressor law's


def test_bad_arguments_exit_with_status_2(capsys):
    assert main(["--repeat", "1"]) == 2
    assert main(["--no-such-option"]) == 2
    assert "error" in capsys.readouterr().err
