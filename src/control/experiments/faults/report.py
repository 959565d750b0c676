"""The matrices as Markdown (:func:`render_markdown`, :func:`render_summary`, :func:`render_table`)
and the ``faults.json`` document they are rendered from (:func:`faults_document`, checked on
loading by :func:`load_doc`).

Every function here returns a string or a document; none writes a file.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from control.core.safety import KINDS
from control.experiments.faults.catalogue import FAULTS, PERIOD, PERTURB, Matrix
from youbot_model.exceptions import LogError

__all__ = ["faults_document", "format_cell", "load_doc", "matrix_entry", "render_markdown", "render_summary",
           "render_table"]


def format_cell(x: object) -> str:
    """A table cell: ``—`` for None, a float in ``.2e`` notation, anything else as ``str``."""
    return "—" if x is None else f"{x:.2e}" if isinstance(x, float) else str(x)


def _events(row: dict[str, Any]) -> str:
    parts = [f"{k} {row[f'safety_{k}']}" for k in KINDS if row.get(f"safety_{k}")]
    if row.get("dropped_samples"):
        parts.insert(0, f"dropped {row['dropped_samples']}")
    return ", ".join(parts) or "none"


def _criterion_text(m: dict[str, Any]) -> str:
    """The a-priori paragraph of one matrix (what was fixed before its runs)."""
    c = m["criterion"]
    lo, hi = c["mode_gain_range"]
    dlo, dhi = c["mode_gain_design_range"]
    worst = max(c["faults"].items(), key=lambda kv: kv[1]["demand_ratio"])
    gm_ok = c["delay_margin"] >= c["delay_margin_required"]
    how = ("chosen a priori: the largest multiple of 5 rad/s whose one-period-delayed loop keeps a gain "
           f"margin ≥ {c['delay_margin_required']:g} for every mode gain s in [{dlo:.2f}, {dhi:.2f}]"
           if m["bandwidth_chosen"] else "fixed (the hardware demo's)")  # fmt: skip
    return (
        f"Task: {m['reference']}; the adaptive controller, every body's mass, lever and inertia off by up to "
        f"±{c['perturb'] * 100:g} %, friction unknown, T = {c['period_s'] * 1e3:g} ms, {m['duration_s']:g} s "
        f"per run. ω = {c['bandwidth']:g} rad/s, {how}. The mode gains are the eigenvalues of M⁻¹M̂ "
        f"(K_v = k M̂ with the believed M̂): [{lo:.2f}, {hi:.2f}] for this seed along the reference and at "
        f"200 random configurations, widened to at least [1 − p, 1 + p]. The delayed loop's gain margin: "
        f"{c['delay_margin_nominal']:.2f} at s = 1 (`design_gains(..., delay_steps=1)`), "
        f"{c['delay_margin']:.2f} at the worst s ({'≥' if gm_ok else '<'} "
        f"{c['delay_margin_required']:g}).\n\n"
        f"A-priori criterion (computed before any run; `a priori` column): the predicted peak demand "
        f"(inverse "
        f"dynamics of the fault's reference with its payload, friction and push, plus the feedback's noise "
        f"part, 5σ, and the hold torque ĝ for the hold faults) ≤ {c['demand_fraction'] * 100:g} % of every "
        f"effort limit, the reference's peak |q̇| ≤ {c['velocity_fraction'] * 100:g} % of every velocity "
        f"limit "
        f"and that gain margin ≥ {c['delay_margin_required']:g}. Here: worst demand "
        f"{worst[1]['demand_ratio']:.2f} ({worst[0]}, {worst[1]['joint']}), worst velocity "
        f"{c['velocity_ratio']:.2f} ({c['velocity_joint']}), gain margin {c['delay_margin']:.2f}: "
        + ("**met**." if c["passed"] else "**not met** — the linear bounds below assume an unsaturated "
           "loop, so rows beyond the criterion are expected to fail them.") + "\n")


def _row(m: dict[str, Any], fault: str, plant: str) -> dict[str, Any] | None:
    return next((r for r in m["runs"] if r["fault"] == fault and r["plant"] == plant), None)


def _derivation_notes(m: dict[str, Any]) -> str:
    """What changed in the noise and friction derivations, and why (the primary matrix)."""
    def fig(fault: str, plant: str) -> str:
        r = _row(m, fault, plant)
        if r is None or r.get("bound") is None:
            return "not run"
        return (f"{r['measured']:.3e} rad against {r['bound']:.3e} (the bound "
                f"{r['bound'] / r['measured']:.4g}× the measurement), {'pass' if r['passed'] else 'FAIL'}")

    return (
        "Two bound derivations were corrected after the first run of this matrix; both corrections are "
        "a priori (from the models and the fault-free run, not from the faulty run) and neither has a "
        "fitted factor:\n\n"
        "- `noise`: the first derivation took the feedback noise through one decoupled mode with a "
        "correct model (P = M⁻¹M̂ = I): σ_e = 7.9e-5 rad, a bound of 1.30e-3 rad on the Pinocchio plant, "
        "which that run exceeded by 1.5 % (1.32e-3 rad). It omitted the coupling: with the ±50 % model "
        "the feedback M̂ (b e_m + a ė_m) reaches every joint's acceleration through P, whose rows have "
        "ℓ2 norms of 1.7-1.9 at arm_joint_3-5 (against 1). The corrected derivation "
        "(`noise_propagation`) runs the noise through the coupled sampled loop frozen at every 20th "
        "reference configuration — P scales the noise input and the loop's own feedback alike — and "
        "takes each joint's σ_e from its discrete Lyapunov equation and the quantisation's ℓ1 gain from "
        "its impulse response, the maximum over the reference. σ_e rises only to 8.5e-5 rad (a loop "
        "with more gain also tracks more of what it measures, the complementary sensitivity barely "
        "changes); scaling the input by P's row norm with the loop left at P = I would give 1.5e-4 rad, "
        "which is not how the loop propagates it. A check, not an input of the bound: with the weights "
        "frozen and the plant's friction off, the noise-induced error (noise run minus fault-free run) "
        "has standard deviations of 7.6-8.8e-5 rad per joint, 7.9-8.5e-5 predicted. Not bounded: the "
        "adaptation integrates the noise (weights adapting, the noise-induced error peaks at 1.08e-3 rad "
        "on arm_joint_3; frozen, at 6.3e-4 rad), and with the plant's unmodelled Coulomb friction the "
        "noise moves the stick-slip at the velocity reversals (weights frozen, friction on: standard "
        "deviations of 1.1-1.2e-4 rad at arm_joint_3 and 4). No honest a-priori bound of either is "
        f"derived here. Now: Pinocchio {fig('noise', 'pinocchio')}; MuJoCo {fig('noise', 'mujoco')} — "
        "the Pinocchio margin is too thin to show that those effects are bounded.\n"
        "- `friction`: the first derivation charged every joint the extra Coulomb friction through "
        "|M⁻¹|, the held arm_joint_5 (q̇_d ≡ 0) too: 0.5 N·m through its 2e-4 kg·m², 2.7e3 rad/s², a "
        "bound of 0.64 rad that could not fail (measured 1.3e-3 rad). A Coulomb friction opposes motion "
        "and supplies only the torque that holds a joint at rest: when that torque, |RNEA_j(q_d, q̇_d, "
        "q̈_d) − τ_j| along the fault-free run, is below the fault-free c_j, the joint is held already "
        "and a larger c changes nothing. The corrected bound charges the moving joints (s − 1)(d |q̇_d| "
        "+ c), the held joint nothing; the moving joints' friction still reaches it through |M⁻¹|. Now: "
        f"Pinocchio {fig('friction', 'pinocchio')}; MuJoCo {fig('friction', 'mujoco')} — still "
        "conservative (every sign aligned, adaptation off), but no longer a bound that cannot fail.\n\n"
        "The stress matrix (frantic, at the torque limits) is reported, not required: its a-priori "
        "criterion is not met, and each of its failures was predicted before the run by the demand "
        "check (predicted peak demand beyond an effort limit) or, for `delay`, by the delayed loop's "
        "gain margin.\n")


def render_table(rows: Sequence[dict[str, Any]], reasons: bool = True) -> str:
    """One matrix as markdown: a row per fault × plant (with the fault's a-priori demand ratio and
    worst joint), then each fault's bound reason (from the first plant's row) and the totals."""
    head = ("| fault | plant | a priori | outcome (expected) | measured [rad] | bound [rad] | events "
            "| non-finite τ | τ over limit | q over limit | result |")
    lines = [head, "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r.get("measure") is None:
            what = f"raised at t = {r['raised_t_s']:.4g} s ({r['raised_kind']}, joint {r['raised_joint']})"
        else:
            what = ("max error " if r["measure"] == "max_joint_error_rad" else "max error to governed q_d ") \
                + format_cell(r["measured"])
        pri = f"{r['apriori_demand_ratio']:.2f} {r['apriori_joint']}" if "apriori_demand_ratio" in r else "—"
        result = "pass" if r["passed"] else "**FAIL**: " + "; ".join(r["failures"])
        lines.append(f"| {r['fault']} | {r['plant']} | {pri} | {r['outcome']} ({r['expected']}) | {what} "
                     f"| {format_cell(r.get('bound'))} | {_events(r)} | "
                     f"{r['non_finite_torques']} | {r['torque_limit_violations']} | "
                     f"{r['position_limit_violations']} | {result} |")  # fmt: skip
    lines.append("")
    if reasons:
        seen: dict[str, dict] = {}
        for r in rows:
            seen.setdefault(r["fault"], r)
        lines.append("Faults and bounds (the numbers of the first plant's row):")
        lines.append("")
        for name, r in seen.items():
            lines.append(f"- `{name}`: {r['description']}. Bound: {r['reason']}.")
        lines.append("")
    lines.append(_totals(rows))
    return "\n".join(lines) + "\n"


def _totals(rows: Sequence[dict[str, Any]]) -> str:
    n_fail = sum(not r["passed"] for r in rows)
    return (f"{len(rows)} runs, {n_fail} failed; non-finite torques "
            f"{sum(r['non_finite_torques'] for r in rows)}, torque-limit violations "
            f"{sum(r['torque_limit_violations'] for r in rows)}, position-limit violations "
            f"{sum(r['position_limit_violations'] for r in rows)} across all runs.")  # fmt: skip


def render_markdown(doc: dict[str, Any]) -> str:
    """docs/faults.md: every matrix of ``doc`` (a faults.json) with its a-priori paragraph, its
    table with every bound's reason, and (primary) the notes on the corrected derivations."""
    parts = []
    for m in doc["matrices"]:
        notes = f"\n{_derivation_notes(m)}" if m["name"] == "primary" else ""
        parts.append(f"## {m['title']}\n\n{_criterion_text(m)}\n{render_table(m['runs'])}{notes}")
    return "\n".join(parts)


def _why(c: dict[str, Any], f: str) -> str:
    """A failed stress fault with the a-priori figure that predicted it."""
    if f == "delay":
        return f"`delay` (delayed-loop gain margin {c['delay_margin_nominal']:.2f} at s = 1)"
    x = c["faults"][f]
    return f"`{f}` (a priori {x['demand_ratio']:.2f}× the limit of {x['joint']})"


def render_summary(doc: dict[str, Any], link: str = "docs/faults.md") -> str:
    """The short form of ``doc`` (a faults.json): the primary matrix's table (without the reasons)
    and notes, and one paragraph per other matrix linking to ``link`` (the full
    :func:`render_markdown`)."""
    out = []
    for m in doc["matrices"]:
        if m["name"] == "primary":
            out.append(f"**{m['title']}**\n\n{_criterion_text(m)}\n{render_table(m['runs'], reasons=False)}"
                       f"\n{_derivation_notes(m)}")
        else:
            rows, c = m["runs"], m["criterion"]
            fails = sorted({r["fault"] for r in rows if not r["passed"]}, key=list(FAULTS).index)

            out.append(f"**{m['title']}** ([{link}]({link}), with every bound's derivation): "
                       f"ω = {c['bandwidth']:g} rad/s, the a-priori criterion "
                       f"{'met' if c['passed'] else 'not met'}. " + _totals(rows)
                       + (f" Failed: {', '.join(_why(c, f) for f in fails)}." if fails else "") + "\n")
    return "\n".join(out)


def matrix_entry(matrix: Matrix, criterion: dict[str, Any], rows: list[dict[str, Any]], duration: float,
                 wall: float) -> dict[str, Any]:  # fmt: skip
    """One matrix of a faults.json: its name, title, task, whether ω was chosen a priori and
    whether it is checked, the ``duration`` [s] per run, its ``criterion``
    (:func:`~control.experiments.faults.criterion.a_priori`), its wall time ``wall`` [s] and its
    ``rows`` (:func:`~control.experiments.faults.runner.run_matrix`)."""
    return {"name": matrix.name, "title": matrix.title, "reference": matrix.reference_name,
            "bandwidth_chosen": matrix.bandwidth is None, "checked": matrix.checked,
            "duration_s": duration, "criterion": criterion, "wall_time_s": wall, "runs": rows}  # fmt: skip


def faults_document(matrices: list[dict[str, Any]], seed: int, wall: float) -> dict[str, Any]:
    """A faults.json document: the controller, period [s], model error and ``seed`` of every run,
    the total wall time ``wall`` [s] and the ``matrices`` (:func:`matrix_entry`)."""
    return {"controller": "adaptive", "period_s": PERIOD, "perturb": PERTURB, "seed": seed,
            "wall_time_s": wall, "matrices": matrices}  # fmt: skip


def _field(obj: Any, key: str, kind: type | tuple[type, ...], path: Path, where: str, what: str) -> Any:
    """``obj[key]`` of type ``kind``, or :class:`LogError` naming the file and ``where.key``."""
    name = f"{where}.{key}" if where else key
    if key not in obj:
        raise LogError(f"missing; expected {what}", path, name)
    v = obj[key]
    ok = isinstance(v, bool) if kind is bool else isinstance(v, kind) and not isinstance(v, bool)
    if not ok:  # (a JSON true is not a number here)
        raise LogError(f"expected {what}, got {json.dumps(v)[:60]}", path, name)
    return v


def load_doc(path: str | Path) -> dict[str, Any]:
    """A ``faults.json`` (as ``youbot faults`` writes it), checked before it is rendered or judged.

    Checked: a JSON object whose ``matrices`` is a list; each matrix an object with ``name``,
    ``title``, ``reference`` (strings), ``checked``, ``bandwidth_chosen`` (booleans),
    ``duration_s`` (a number), ``criterion`` (an object with a boolean ``passed``) and ``runs``
    (a list of objects with ``fault``, ``plant`` (strings), ``passed`` (a boolean) and
    ``failures`` (a list)); and that every matrix renders (:func:`render_markdown`,
    :func:`render_summary`: every field they read is there).  An empty ``matrices`` list is
    well-formed (``youbot faults --from-json`` judges it: nothing checked, exit status 1).

    Raises:
        LogError: the file is not UTF-8 JSON, or a field is missing or of the wrong kind (the message
            names the file and the field, e.g. ``matrices[0].runs[3].passed``).
        OSError: the file cannot be read.
    """
    path = Path(path)
    data = path.read_bytes()
    try:
        text = data.decode("utf-8-sig")  # (a UTF-8 byte-order mark is allowed)
    except UnicodeDecodeError as exc:
        raise LogError(f"not UTF-8 text (byte {exc.start}: {data[exc.start:exc.start + 1]!r}); expected a "
                       "faults.json written by youbot faults", path) from None
    try:
        doc = json.loads(text)
    except ValueError as exc:  # (JSONDecodeError; an integer of too many digits)
        raise LogError(f"not JSON ({exc}); expected a faults.json written by youbot faults", path) from None
    except RecursionError:
        raise LogError("not a faults.json: JSON nested too deeply", path) from None
    if not isinstance(doc, dict):
        kinds = {list: "array", str: "string", int: "number", float: "number", bool: "boolean"}
        got = kinds.get(type(doc), "null")
        raise LogError(f"expected a JSON object (a faults.json), got a JSON {got}: "
                       f"{json.dumps(doc)[:60]}", path)  # fmt: skip
    mats = _field(doc, "matrices", list, path, "", "the list of fault matrices")
    for i, m in enumerate(mats):
        where = f"matrices[{i}]"
        if not isinstance(m, dict):
            raise LogError(f"expected a matrix (an object), got {json.dumps(m)[:60]}", path, where)
        for key, kind, what in (("name", str, "a matrix name"), ("title", str, "a title"),
                                ("reference", str, "the task's description"),
                                ("checked", bool, "true or false (whether the matrix decides the verdict)"),
                                ("bandwidth_chosen", bool, "true or false"),
                                ("duration_s", (int, float), "a duration [s]"),
                                ("criterion", dict, "the a-priori criterion (an object)"),
                                ("runs", list, "the list of runs")):  # fmt: skip
            _field(m, key, kind, path, where, what)
        _field(m["criterion"], "passed", bool, path, f"{where}.criterion", "true or false")
        for k, r in enumerate(m["runs"]):
            at = f"{where}.runs[{k}]"
            if not isinstance(r, dict):
                raise LogError(f"expected a run (an object), got {json.dumps(r)[:60]}", path, at)
            for key, kind, what in (("fault", str, "a fault name"), ("plant", str, "a plant name"),
                                    ("passed", bool, "true or false"), ("failures", list, "a list")):
                _field(r, key, kind, path, at, what)
        try:
            one = {**doc, "matrices": [m]}
            render_markdown(one)
            render_summary(one)
        except KeyError as exc:
            raise LogError(f"missing field {exc.args[0]!r} (read when rendering the table); expected a "
                           "faults.json written by youbot faults", path, where) from None
        except (TypeError, ValueError, IndexError, AttributeError, ZeroDivisionError) as exc:
            raise LogError(f"a field of the wrong kind ({exc}); expected a faults.json written by "
                           "youbot faults", path, where) from None
    return doc
