"""``youbot bench --against DIR``: the side-by-side comparison of two checkouts' benchmarks."""

from __future__ import annotations

import pytest

from control.apps.cli import main
from control.experiments.bench.compare import compare, render_comparison, side_by_side
from youbot_model.exceptions import OptionError


def test_compare_takes_the_median_over_rounds_of_common_medians():
    old = [{"a_us_median": 10.0, "b_us_median": 4.0, "gone_us_median": 1.0, "a_us_p99": 99.0},
           {"a_us_median": 30.0, "b_us_median": 6.0, "gone_us_median": 1.0},
           {"a_us_median": 20.0, "b_us_median": 5.0, "gone_us_median": 1.0}]  # fmt: skip
    new = [{"b_us_median": 2.0, "a_us_median": 22.0, "new_us_median": 3.0},
           {"b_us_median": 3.0, "a_us_median": 18.0, "new_us_median": 3.0},
           {"b_us_median": 4.0, "a_us_median": 40.0, "new_us_median": 3.0}]  # fmt: skip
    rows = compare(old, new)
    assert [r.key for r in rows] == ["b_us_median", "a_us_median"]  # in the current order, common only
    b, a = rows
    assert (b.baseline_us, b.current_us, b.ratio) == (5.0, 3.0, 0.6)
    assert (a.baseline_us, a.current_us, a.ratio) == (20.0, 22.0, 1.1)
    text = render_comparison(rows, 3)
    assert "median of 3 interleaved rounds" in text
    assert f"geometric mean of all ratios: {(0.6 * 1.1) ** 0.5:.3f}" in text


def test_side_by_side_refuses_what_is_not_a_checkout(tmp_path):
    with pytest.raises(OptionError, match=r"tools/bench\.py"):
        side_by_side(tmp_path)


def test_the_tool_reports_a_bad_baseline_in_one_line(tmp_path, capsys):
    assert main(["bench", "--against", str(tmp_path), "--quick"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("youbot bench: error: --against") and str(tmp_path) in err[0]
