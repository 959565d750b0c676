"""``youbot reproduce``: a short run writes a page with one row per thesis item, whose numbers agree
with independent computations (Table 3-1 against the thesis' table, eq. (66) by hand from the
parameters), and figures that exist."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest

import youbot_model as ym
from control.apps.cli import main
from control.core.thesis_fln import ThesisFLNController

#: The items the page must have, in its order (the thesis' chapters 3 and 4).
ITEMS = [
    "Table 3-1",
    "Table 3-2",
    "Table 3-3",
    "Eq. (66)",
    "Fig. 4-3",
    "Fig. 4-4",
    "Fig. 4-5",
    "Fig. 4-6",
    "Eq. (68)",
    "Figs. 4-7, 4-8",
    "Fig. 4-9",
    "Fig. 4-9, at the limit",
    "Fig. 4-10",
    "Fig. 4-11",
    "Fig. 4-12",
    "Eq. (10) spikes",
    "Fig. 4-13",
    "Fig. 4-14",
    "Fig. 4-15",
    "Eq. (72)",
    "Fig. 4-16",
    "The thesis' controller beside ours",
]


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    status = main(
        [
            "reproduce",
            "--quick",
            "--controllers",
            "adaptive",
            "--params",
            "thesis",
            "--dpi",
            "40",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    return out, (out / "reproduction.md").read_text()


def _section(text: str, key: str) -> str:
    start = text.index(f"\n## {key}:")
    end = text.find("\n## ", start + 1)
    return text[start : end if end > 0 else None]


def _table_rows(section: str) -> list[list[str]]:
    rows = [line.strip().strip("|").split(" | ") for line in section.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in r] for r in rows[1:]]  # without the header


def _vector(cell: str) -> np.ndarray:
    return np.array([float(x) for x in cell.strip("[]").split(",")])


def test_the_page_has_one_row_and_one_section_per_item_with_a_verdict(page):
    out, text = page
    summary = re.findall(
        r"^\| \[(.+?)\]\(#[\w-]+\) \| .+? \| \*\*(reproduced|better|differs)\*\* \|$", text, re.M
    )
    assert [k for k, _ in summary] == ITEMS
    for key in ITEMS:
        section = _section(text, key)
        assert "**The thesis:**" in section and re.search(
            r"\*\*Verdict: (reproduced|better|differs)\.\*\*", section
        )
    figures = re.findall(r"!\[[^]]*\]\((figures/reproduction/[\w.]+\.png)\)", text)
    assert len(figures) >= 15
    for f in figures:
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f
    # every closed-loop entry names its controller and parameter set
    for key in ("Fig. 4-4", "Fig. 4-5", "Fig. 4-9", "Fig. 4-10", "Fig. 4-16"):
        assert any(r[:2] == ["adaptive", "thesis"] for r in _table_rows(_section(text, key))), key


def test_table_3_1_as_printed_is_the_thesis_table(page, thesis_ref):
    rows = {r[0]: r for r in _table_rows(_section(page[1], "Table 3-1"))}
    table = np.array(thesis_ref["table_3_1_twists_mm"]["xi"])  # rows of the JSON: the joints
    names = ["base_x", "base_y", "base_yaw", *ym.ARM_JOINTS]
    for name, xi in zip(names, table, strict=True):
        assert np.allclose(_vector(rows[name][2]), xi, atol=1e-6), (name, rows[name][2])  # params=thesis
    assert np.allclose(
        _vector(rows["tool g_st(0) [mm]"][2]), thesis_ref["table_3_1_twists_mm"]["tool_at_zero_mm"]
    )
    kuka = np.array([_vector(rows[n][4]) for n in names])
    assert np.abs(kuka - table).max() > 50.0  # the URDF's numbers are printed, not the table again


def _by_hand_gravity(params: str) -> dict[tuple[str, int], float]:
    """Eq. (65)'s weights from masses × levers at the extended arm: the bodies beyond a pitch joint
    pull with their centre's height above it, those beyond the next pitch joint at that joint."""
    model = ym.load("yaw", params).model
    data = model.createData()
    pin.forwardKinematics(model, data, ym.pose("candle", model))
    g = -model.gravity.linear[2]
    jid = {n: model.getJointId(n) for n in ("arm_joint_2", "arm_joint_3", "arm_joint_4")}
    z = {n: data.oMi[j].translation[2] for n, j in jid.items()}
    bodies = [
        (model.inertias[j].mass, data.oMi[j].act(model.inertias[j].lever)[2], j)
        for j in range(jid["arm_joint_2"], model.njoints)
    ]
    pitch = ["arm_joint_2", "arm_joint_3", "arm_joint_4"]
    out = {}
    for k, first in enumerate(pitch):  # the term sin(θ_first + …) of arm joint 2, 3, 4 rows
        nxt = pitch[k + 1] if k < 2 else None
        lever = [
            m * (min(zc, z[nxt]) - z[first]) if nxt else m * (zc - z[first])
            for m, zc, j in bodies
            if j >= jid[first]
        ]
        coef = -g * sum(lever)
        for row in pitch[: k + 1]:
            out[(row, 2 - k)] = coef  # column 0: sin(θ2+θ3+θ4), 1: sin(θ2+θ3), 2: sin(θ2)
    return out


def test_eq_66_as_printed_matches_masses_times_levers_and_the_thesis(page, thesis_ref):
    rows = _table_rows(_section(page[1], "Eq. (66)"))
    terms = ["sin(θ2+θ3+θ4)", "sin(θ2+θ3)", "sin(θ2)"]
    ours = {"thesis": _by_hand_gravity("thesis"), "kuka": _by_hand_gravity("kuka")}
    wg = np.array(thesis_ref["eq_65_66_gravity_basis"]["Wg_T_times_1e7"]) * 10.0  # [N·m]
    assert len(rows) == 6
    for joint, term, eq66, _hardware, ours_thesis, ours_kuka in rows:
        col = terms.index(term)
        row = int(joint[-1]) - 2
        assert float(ours_thesis) == pytest.approx(ours["thesis"][(joint, col)], rel=1e-3), (joint, term)
        assert float(eq66) == pytest.approx(wg[row + 2, col], rel=1e-3)
        # the KUKA centres lie off the arm plane: the fit is close to the extended-arm levers, not equal
        assert float(ours_kuka) == pytest.approx(ours["kuka"][(joint, col)], rel=0.05), (joint, term)
    hw = dict(zip(terms, [-77970861 / 50000000, -692273061 / 250000000, -493626447 / 100000000], strict=True))
    assert all(float(r[3]) == pytest.approx(hw[r[1]], rel=1e-3) for r in rows)
    # the about −2.02 / −3.04 / −5.30 N·m of arm joint 2
    assert [round(float(r[4]), 2) for r in rows[:3]] == [-2.02, -3.04, -5.30]


@pytest.mark.parametrize("argv", [["--controllers", "no-such"], ["--params", "nope"], ["--controllers", ","]])
def test_unknown_names_are_one_line_user_errors(argv, capsys, tmp_path):
    assert main(["reproduce", "--quick", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("youbot reproduce: error: ")
    assert not (tmp_path / "reproduction.md").exists()


def _markdown_tables(section: str) -> list[list[list[str]]]:
    """Every table of ``section``, each as its rows of cells (header included, rule left out)."""
    tables, current = [], []
    for line in section.splitlines():
        if line.startswith("| "):
            current.append([c.strip() for c in line.strip().strip("|").split(" | ")])
        elif line.startswith("|---"):
            continue
        elif current:
            tables.append(current)
            current = []
    return tables + ([current] if current else [])


def test_the_thesis_controller_beside_ours(page):
    section = _section(page[1], "The thesis' controller beside ours")
    runs, counts, steps = _markdown_tables(section)
    # the quick run: line300 on the Pinocchio plant, for both controllers (whatever --controllers says)
    assert [(r[0], r[2], r[3]) for r in runs[1:]] == [("line300", "pinocchio", "thesis-fln"),
                                                     ("line300", "pinocchio", "adaptive")]  # fmt: skip
    for r in runs[1:]:
        final, worst = float(r[4]), float(r[5])
        assert r[1] == "5" and 0 < final <= worst < 0.1 and r[6] in ("yes", "no"), r
    assert "**Quick run**" in section
    # the counts: the regressor law's by hand (10 inertial parameters per body, viscous and Coulomb
    # per joint, all adapting); the network's from a controller built here
    by = {(int(r[0]), r[1]): (int(r[2]), int(r[3])) for r in counts[1:]}
    assert set(by) == {(5, "thesis-fln"), (5, "adaptive"), (6, "thesis-fln"), (6, "adaptive")}
    for base in ("fixed", "yaw"):
        model = ym.load(base).model
        n = model.nv
        assert by[(n, "adaptive")] == (12 * n, 12 * n)
        fln = ThesisFLNController(model)
        assert by[(n, "thesis-fln")] == (sum(fln.n_weights.values()), int((fln.gamma_vector > 0).sum()))
        assert 0 < by[(n, "thesis-fln")][1] < by[(n, "thesis-fln")][0]
        ratio = by[(n, "thesis-fln")][0] / by[(n, "adaptive")][0]
        assert f"{ratio:.0f}× ({n} joints)" in section.split("**Verdict:")[1]  # the verdict's own numbers
    # the step times: three rows per arm, measured (positive, finite), not typed in
    assert [(r[0], r[1]) for r in steps[1:]] == [(j, c) for j in ("5", "6")
                                                 for c in ("adaptive", "adaptive", "thesis-fln")]  # fmt: skip
    assert [r[2] for r in steps[2:4]] == ["Python", "numpy"]  # the first: compiled (or no kernel)
    assert len(steps) == 1 + 6
    for r in steps[1:]:
        assert all(np.isfinite(float(x)) and float(x) > 0 for x in r[3:]), r


def _small_rep(names: list[str]):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from control.experiments.reproduction import Entry, Reproduction

    figs = {}
    for n in names:
        fig, ax = plt.subplots(figsize=(1, 1))
        ax.plot([0, 1], [0, len(n)])
        figs[n] = fig
    entry = Entry("Table 3-1", "a test", "a claim", ("a",), [(1,)], "reproduced", "why", figs)
    return Reproduction([entry], ("adaptive",), ("thesis",), True, 0.0)


def test_an_error_in_the_page_write_leaves_the_previous_page_and_figures(tmp_path, monkeypatch):
    import control.apps.reproduce as reproduce_app

    fig_dir = tmp_path / reproduce_app.FIGURE_DIR
    reproduce_app.write(_small_rep(["old.png", "kept.png"]), tmp_path, "first")
    (fig_dir / "notes.txt").write_text("a user's file")
    before = {p.name: p.read_bytes() for p in fig_dir.iterdir()}
    page_before = (tmp_path / "reproduction.md").read_text()
    assert set(before) == {"old.png", "kept.png", "notes.txt"} and "old.png" in page_before

    def fail(path, text, encoding="utf-8"):
        raise OSError("disk full")

    monkeypatch.setattr(reproduce_app, "atomic_write_text", fail)
    with pytest.raises(OSError, match="disk full"):
        reproduce_app.write(_small_rep(["new.png", "kept.png"]), tmp_path, "second")
    assert (tmp_path / "reproduction.md").read_text() == page_before
    assert {p.name: p.read_bytes() for p in fig_dir.iterdir()} == before
    assert not [p for p in fig_dir.parent.iterdir() if p.name.startswith(".")]  # no temporary left
    monkeypatch.undo()
    # a write that succeeds: the stale figure goes with the swap, the user's file stays
    reproduce_app.write(_small_rep(["new.png", "kept.png"]), tmp_path, "third")
    assert {p.name for p in fig_dir.iterdir()} == {"new.png", "kept.png", "notes.txt"}
    assert "new.png" in (tmp_path / "reproduction.md").read_text()


def test_the_workspace_limit_verdict_is_better_only_when_flagged_and_nothing_diverges():
    from control.experiments.reproduction.workspace_limit import limit_verdict

    def row(c, p, flag, diverged_at, stable):
        return ("toolkit", c, p, 0.1, flag, 0.2, 0.01, diverged_at, 0.01, stable)

    held = [row("adaptive", "kuka", 4.4, None, True), row("adaptive", "thesis", 4.41, None, True)]
    assert limit_verdict(held)[0] == "better"
    # flagged everywhere, but one controller diverges after the flag: not better, and it says which
    verdict, reason = limit_verdict([*held, row("thesis-fln", "kuka", 4.4, 4.53, False)])
    assert verdict == "differs" and "thesis-fln/kuka (at 4.53 s) diverged after the flag" in reason
    assert "adaptive" not in reason
    # not flagged in one run (stable or not): differs, naming it
    verdict, reason = limit_verdict([held[0], row("adaptive", "thesis", "—", None, True)])
    assert verdict == "differs" and "did not flag the limit in adaptive/thesis" in reason
    assert limit_verdict([])[0] == "differs"
