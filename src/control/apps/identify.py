"""``youbot identify``: the arm's base parameters, friction and a physically consistent model from a log.

Usage::

    youbot identify LOG [--holdout LOG2] [--out PARAMS.yaml] [--json FILE]
                        [--cutoff HZ] [--order N] [--trim S] [--decimate K]
                        [--coulomb-width W] [--prior EPS] [--base-params P]
                        [--physical] [--noise-std X ...] [--states N] [--friction MODEL|auto]
                        [--stick-velocity V ...] [--excitation-period T|DESIGN.json]
    youbot identify --synthesize DIR [--source inverse-dynamics|mujoco|pinocchio] [--excitation DESIGN.csv]
                        [--perturb P] [--noise F] [--seed S]
                        [--duration T] [options above]

LOG is a ``log.npz`` (``youbot simulate ... --out DIR``; arrays t, q, dq, tau), a CSV with a
header row and the columns ``t``, ``q1..q5``, optional ``dq1..dq5`` and ``tau1..tau5`` (or
``arm_joint_<i>_position`` / ``_velocity`` / ``_effort``), or a real arm's recording of
``sensor_msgs/JointState``: a ``rostopic echo -p`` CSV, a ROS 1 ``.bag`` or a ROS 2 bag directory
(``--topic`` picks the topic; joints by name); see :func:`youbot_model.identify.load_recording`.
The recording's sample times and joint limits are checked (:mod:`youbot_model.identify.checks`;
``--force`` turns a failed check into a warning line, and also goes past the memory budget of
``--synthesize``, below), ``--convention thesis`` reads angles with
the thesis' zero.  The command prints the base parameters with their
standard errors, the friction, the per-joint RMS (on LOG, and on LOG2 against the noise floor
when it is known), the physical-consistency test, writes the identified robot as a parameter file
(default ``identified.yaml`` beside LOG) and runs the model checks of ``youbot validate``
(:func:`youbot_model.validate.validate_model`) on ``youbot_model.load("fixed", params=PARAMS)``.

``--robot NAME|URDF`` (and ``--tool FRAME``) identifies another arm
(:func:`youbot_model.load_robot`): its bodies, every one whole (no known gripper share), its
joints picked by name from a CSV or a bag; the parameter-file write-back is the youBot's, so
``--out`` is refused (exit 2) and no parameter file is written: the identified model is checked
in memory (:meth:`~youbot_model.identify.IdentificationResult.physical_model`) and ``--json``
holds its parameters.

``--friction MODEL`` picks the friction model (:mod:`youbot_model.identify.friction`: viscous +
Coulomb, + Stribeck, asymmetric Coulomb, each also stiction-aware, ``+stick``); the default
``auto`` fits them all and selects one on LOG2 (else by cross-validation on alternate 2 s blocks
of LOG), and the report gives every model's held-out RMS per joint.  ``--stick-velocity`` sets the stick band
instead of the data's choice; ``--excitation-period T`` (or a design's JSON) refuses a log
shorter than one period.  A joint that never moves, or sticks throughout, is refused (exit 2).

``--synthesize DIR`` first writes the acceptance experiment's data
(:func:`control.experiments.identification.synthesize`): a true robot whose inertial parameters
and friction differ from nominal by up to ``--perturb`` (default 50 %), driven along the
``frantic`` excitation (seed 0 for DIR/train.npz, seed 1 for the held-out DIR/holdout.npz, 30 s
at 1 kHz), torques by inverse dynamics plus Gaussian noise of ``--noise`` (default 1 %) of each
joint's effort limit; then identifies DIR/train.npz with DIR/holdout.npz held out.  With
``--source mujoco`` (or ``pinocchio``) the two runs are recorded on that engine instead
(:func:`control.experiments.identification.record`: the URDF's robot under a PD + bias
controller, the recorded torque plus the same noise), along ``frantic`` or ``--excitation
DESIGN.csv``.

The size options are bounded before any work: ``--states`` as ``youbot validate``'s (at most
:data:`control.apps.parser.MAX_STATES`), and ``--synthesize``'s ``--duration`` by the memory
budget (:mod:`youbot_model.budget`, 2 GB: about 430 s; the estimate is
:data:`SYNTH_BYTES_PER_SAMPLE` per millisecond of ``--duration``), which ``--force`` goes past.

Exit status: 0 when the identified model passes the model checks, 1 when one fails, 2 for a user
error (one line on stderr, e.g. an unreadable log or, with ``--physical``, a WLS estimate that is
not physically consistent).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin

import youbot_model as ym
from control.apps.parser import (
    MAX_STATES,
    non_negative_float,
    non_negative_int,
    positive_float,
    positive_int,
    state_count,
)
from control.apps.play import add_recording_arguments, add_robot_arguments, robot_option, warn
from control.apps.signals import critical_section
from control.apps.validate import check_table
from control.experiments.identification import SOURCES, record, synthesize
from control.sim.logs import jsonable
from youbot_model import identify as idf
from youbot_model.budget import MEMORY_BUDGET, check_memory, format_size
from youbot_model.validate import validate_model

__all__ = ["FORCE_HELP", "HELP", "NAME", "SYNTH_BYTES_PER_SAMPLE", "add_arguments", "excitation_period",
           "friction_table", "report", "rms_table", "run"]

NAME = "identify"
HELP = "base parameters, friction and a physical model identified from a log"


#: Estimated peak memory of ``--synthesize`` per sample of ``--duration`` at 1 kHz [bytes]: its
#: two logs and their identification (peak resident memory measured: 217 MB at 10 s, 356 MB at
#: 40 s, i.e. 4.6 kB per millisecond).
SYNTH_BYTES_PER_SAMPLE = 4600.0

#: What ``--force`` does in ``youbot identify`` (the end of its ``--help``): two things.
FORCE_HELP = ("--force does two things here: a failed check of the recording (limits, stamps, gaps,\n"
              "sample periods) becomes a warning and the run goes on, and --synthesize's --duration\n"
              f"goes past the {format_size(MEMORY_BUDGET)} memory budget.")

def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot identify``."""
    p.add_argument("log", nargs="?", metavar="LOG",
                   help="identification log (.npz, .csv, rostopic CSV, .bag or a ROS 2 bag directory)")
    p.add_argument("--holdout", metavar="LOG2", help="a different run to measure the prediction RMS on")
    p.add_argument("--out", metavar="PARAMS.yaml", help="parameter file to write (default identified.yaml "
                   "beside LOG)")  # fmt: skip
    p.add_argument("--json", metavar="FILE", help="also write the results to this JSON file")
    p.add_argument("--cutoff", type=non_negative_float, default=idf.DEFAULT_CUTOFF,
                   help=f"Butterworth cut-off [Hz] (default {idf.DEFAULT_CUTOFF:g}; 0: no filter)")
    p.add_argument("--order", type=positive_int, default=idf.DEFAULT_ORDER,
                   help="Butterworth order (default 4)")
    p.add_argument("--trim", type=non_negative_float, help="time dropped at both ends [s] (default 3/cutoff)")
    p.add_argument("--decimate", type=positive_int,
                   help="fit every k-th sample (default: ~2.5 x cutoff per s)")
    p.add_argument("--coulomb-width", type=positive_float, default=idf.COULOMB_WIDTH,
                   help=f"w of tanh(dq/w) [rad/s] (default {idf.COULOMB_WIDTH:g})")
    p.add_argument("--prior", type=positive_float, default=3.0, help="log-Cholesky prior weight (default 3)")
    p.add_argument("--base-params", default="kuka", help="nominal parameter set: kuka, thesis or a file "
                   "(the prior, and copied into PARAMS)")  # fmt: skip
    p.add_argument("--whole-bodies", action="store_true",
                   help="identify body 5 whole (default: its gripper, from --base-params, is known)")
    p.add_argument("--physical", action="store_true",
                   help="refuse (exit 2) a WLS estimate that is not physically consistent")
    p.add_argument("--noise-std", type=non_negative_float, nargs="+", metavar="X",
                   help="torque noise std per joint [N*m] (one value for all, or one per joint), the "
                        "noise floor when LOG2 does not record it")  # fmt: skip
    p.add_argument("--friction", choices=("auto", *idf.FRICTION_MODELS), default="auto",
                   help="friction model (default auto: every one is fitted and the held-out log, else "
                        "cross-validation on alternate 2 s blocks of LOG, selects)")  # fmt: skip
    p.add_argument("--stick-velocity", type=positive_float, nargs="+", metavar="V",
                   help="stick band |dq| < V [rad/s] (one value, or one per joint; default: chosen from "
                        "the data)")  # fmt: skip
    p.add_argument("--excitation-period", metavar="T|DESIGN.json",
                   help="the excitation's period [s] (or the JSON of youbot identify design): a log shorter "
                        "than one period is refused")  # fmt: skip
    p.add_argument("--states", type=state_count, default=50,
                   help=f"random states of the model checks, at most {MAX_STATES} (default 50)")
    add_robot_arguments(p, "to identify (every body whole; no parameter file: --out is the youBot's)")
    add_recording_arguments(p)
    g = p.add_argument_group("synthetic data (the acceptance experiment)")
    g.add_argument("--synthesize", metavar="DIR", help="write DIR/train.npz and DIR/holdout.npz, then "
                   "identify them")  # fmt: skip
    g.add_argument("--perturb", type=non_negative_float,
                   help="parameter error of the true robot (default 0.5; --source inverse-dynamics only)")
    g.add_argument("--noise", type=non_negative_float, default=0.01,
                   help="torque noise, fraction of effort (default 0.01)")
    g.add_argument("--seed", type=non_negative_int, default=3,
                   help="seed of the true robot (noise: seed+10, seed+20)")
    g.add_argument("--source", choices=SOURCES, default="inverse-dynamics",
                   help="the torques: inverse dynamics of the perturbed robot (default), or a closed-loop "
                        "run of the URDF's robot on MuJoCo (friction loss: a true stiction) or on the "
                        "Pinocchio plant")  # fmt: skip
    g.add_argument("--excitation", metavar="DESIGN.csv",
                   help="with --source mujoco|pinocchio: drive both runs along this designed excitation "
                        "(youbot identify design; the held-out run half a period later) instead of "
                        "frantic seeds 0 and 1")  # fmt: skip
    g.add_argument("--duration", type=positive_float, default=30.0,
                   help=f"length of each run [s] (default 30), held to the {format_size(MEMORY_BUDGET)} "
                        "memory budget (about 430 s; --force goes past it)")  # fmt: skip
    p.epilog = FORCE_HELP


def _other_arm(args: argparse.Namespace) -> pin.RobotWrapper | None:
    """The arm of ``--robot`` (None: the youBot), its youBot-only options refused."""
    arm = robot_option(args)
    if arm is None:
        return None
    if args.out:
        raise ym.OptionError("--out writes a youBot parameter file; with --robot no parameter file is "
                             "written (--json FILE holds the identified parameters)")  # fmt: skip
    if args.base_params != "kuka" or args.synthesize:
        raise ym.OptionError("--base-params and --synthesize are the youBot's; they do not apply with "
                             "--robot")  # fmt: skip
    return arm


def _noise_floor(ev: idf.Evaluation, given: list[float] | None, n: int) -> np.ndarray | None:
    """The noise floor per joint [N*m]: the held-out log's own, else ``--noise-std``, else None."""
    if ev.noise_std is not None:
        return ev.noise_std
    if given is None:
        return None
    if len(given) not in (1, n):
        raise ym.OptionError(f"--noise-std: expected 1 or {n} values [N*m], got {len(given)}")
    return np.broadcast_to(np.asarray(given, dtype=float), (n,)).copy()


def _name_width(res: idf.IdentificationResult) -> int:
    """The width of the joint-name column: 12 (the youBot's), or the longest name of another arm."""
    return max(12, *(len(n) for n in list(res.model.names)[1:]))


def report(res: idf.IdentificationResult, truth: tuple[np.ndarray, np.ndarray] | None) -> str:
    """The identification as text: the log and its processing, the base parameters with their
    standard errors (beside the true ones when ``truth`` = (parameters, friction) is known), the
    friction, the consistency test and the physical fit's status."""
    s = res.settings
    rec = res.recording
    h = float(np.median(np.diff(rec.t)))
    filt = "none" if s.cutoff is None else (
        f"zero-phase Butterworth, order {s.order}, cut-off {s.cutoff:g} Hz (q, dq, tau and the Coulomb "
        "regressor); ddq = Savitzky-Golay derivative of the filtered dq")  # fmt: skip
    out = [f"identification log {res.source}: {rec.t.size} samples at {1 / h:.6g} Hz, {res.n} joints",
           f"  filter: {filt}",
           f"  trim {s.trim:g} s at each end; fit every {s.decimate}th sample: {res.n_samples} samples per "
           f"joint; Coulomb law tanh(dq/{s.coulomb_width:g} rad/s)",
           f"\nbase parameters ({res.base.rank}) by weighted least squares (condition {res.condition:.3g}); "
           "units kg, kg*m, kg*m^2"]  # fmt: skip
    tb = None if truth is None else res.base.regroup @ truth[0]
    head = f"  {'#':>3} {'parameter':<24} {'WLS':>12} {'std. error':>11} {'physical':>12}"
    out.append(head + ("" if tb is None else f" {'true':>12} {'(WLS-true)/se':>13}"))
    rows = zip(res.labels, res.base_values, res.base_stderr, res.physical_base_values, strict=True)
    for i, (lb, v, e, p) in enumerate(rows):
        row = f"  {i:>3} {lb:<24} {v:>12.5g} {e:>11.3g} {p:>12.5g}"
        if tb is not None:
            row += f" {tb[i]:>12.5g} {(v - tb[i]) / e:>13.2f}"
        out.append(row)
    n = res.n
    out.append(f"\nfriction (thesis eq. 41; model {res.friction_model.name}): d [N*m*s/rad], f [N*m]")
    w = _name_width(res)
    head = f"  {'joint':<{w}} {'d WLS':>9} {'se':>8} {'d phys':>9} {'f WLS':>9} {'se':>8} {'f phys':>9}"
    out.append(head + ("" if truth is None else f" {'d true':>9} {'f true':>9}"))
    for j, name in enumerate(res.model.names[1:]):
        row = f"  {name:<{w}}"
        for k in (j, n + j):
            row += f" {res.friction[k]:>9.4f} {res.friction_stderr[k]:>8.2g} {res.physical_friction[k]:>9.4f}"
        if truth is not None:
            row += f" {truth[1][j]:>9.4f} {truth[1][n + j]:>9.4f}"
        out.append(row)
    c = res.consistency
    verdict = "consistent" if c.consistent else f"NOT physically consistent ({c.body} responsible)"
    out.append(f"\nphysical consistency of the WLS estimate: d^2 = {c.distance2:.4g} vs chi2({c.dof}) "
               f"{idf.CONSISTENCY_LEVEL:.1%} bound {c.threshold:.4g}: {verdict}; largest move {c.worst} "
               f"({c.worst_z:+.2f} se)")  # fmt: skip
    part = "arm_link_5 with the gripper known" if np.any(res.known) else "every body whole"
    out.append(f"physical fit (log-Cholesky, Levenberg-Marquardt; {part}): {res.physical_status}")
    return "\n".join(out)


def rms_table(res: idf.IdentificationResult, holdout: dict[str, idf.Evaluation] | None,
              floor: np.ndarray | None) -> str:  # fmt: skip
    """The per-joint torque RMS [N*m] as text: the fit's sigma, on the training log, on the
    held-out log (``holdout``: ``"base"`` and ``"physical"`` evaluations) and against the noise
    floor ``floor`` [N*m] when known."""
    tr = res.training
    out = ["\nper-joint torque RMS [N*m]"]
    w = _name_width(res)
    head = f"  {'joint':<{w}} {'fit sigma':>9} {'train RMS':>9}"
    if holdout:
        head += f" {'held-out base':>13} {'held-out phys':>13}"
    if floor is not None:
        head += f" {'noise floor':>11} {'base/floor':>10} {'phys/floor':>10}"
    out.append(head)
    for j, name in enumerate(res.model.names[1:]):
        row = f"  {name:<{w}} {res.sigma[j]:>9.4g} {tr.rms[j]:>9.4g}"
        if holdout:
            row += f" {holdout['base'].rms[j]:>13.4g} {holdout['physical'].rms[j]:>13.4g}"
        if floor is not None:
            row += f" {floor[j]:>11.4g}"
            if holdout:
                for key in ("base", "physical"):
                    ratio = holdout[key].rms[j] / floor[j] if floor[j] > 0 else math.inf
                    row += f" {ratio:>10.4f}"
        out.append(row)
    where = "; a stiction-aware model's on each joint's samples outside its stick band"
    out.append("  (fit sigma: on the filtered torques; RMS: measured minus predicted torque, unfiltered"
               + (where if res.friction_model.stick else "") + ")")  # fmt: skip
    if holdout and res.friction_model.stick:
        ev = holdout["physical"]
        if ev.stuck_fraction is not None and ev.in_static_band is not None:
            out.append("  held-out samples stuck: " + ", ".join(f"{v:.1%}" for v in ev.stuck_fraction)
                       + "; of them within the static band +-fs (3 noise std): "
                       + ", ".join("-" if math.isnan(v) else f"{v:.1%}"
                                   for v in ev.in_static_band))  # fmt: skip
    return "\n".join(out)


def excitation_period(value: str | None) -> float | None:
    """``--excitation-period``: a period [s], or the ``period_s`` of a design's JSON file.

    Raises:
        OptionError: neither a positive number nor a readable JSON with a positive period.
    """
    if value is None:
        return None
    try:
        T = float(value)
    except ValueError:
        path = Path(value)
        try:
            doc = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ym.OptionError(f"--excitation-period: expected a period [s] or a design's JSON file, got "
                                 f"{value!r} ({type(exc).__name__}: {exc})") from None  # fmt: skip
        entry = doc.get("period_s", doc.get("period")) if isinstance(doc, dict) else None
        if not isinstance(entry, (int, float)) or isinstance(entry, bool):
            raise ym.OptionError(f"--excitation-period: {value}: expected a period_s entry, a number > 0 "
                                 f"[s], got {entry!r}") from None  # fmt: skip
        T = float(entry)
    if not (math.isfinite(T) and T > 0):
        raise ym.OptionError(f"--excitation-period: expected a period > 0 [s], got {value!r}")
    return T


def friction_table(res: idf.IdentificationResult, floor: np.ndarray | None) -> str:
    """The friction models fitted, their scores and (with a held-out log) their per-joint
    held-out RMS, against the noise floor ``floor`` [N*m] when known; then the selected law per
    joint and the stick band."""
    n, fm = res.n, res.friction_model
    how = {"held-out": "on the held-out log (score: mean over joints of RMS / the best model's RMS)",
           "cross-validation": "by two-fold cross-validation on the training log (score: mean over joints "
                               "of RMS / the best model's RMS)",
           "given": "as asked (--friction)",
           "too short": "the thesis' law: the log is too short to cross-validate the others; give "
                        "--holdout LOG2"}[res.selected_on]  # fmt: skip
    out = [f"\nfriction models (selected: {fm.name}, {how})"]
    held = any(c.holdout_rms is not None for c in res.candidates)
    unit = "RMS / noise floor" if floor is not None else "RMS [N*m]"
    if held:
        out.append(f"  held-out torque {unit} per joint on its samples outside its stick band, and over "
                   "every sample")  # fmt: skip
    head = f"  {'model':<26} {'coef.':>5} {'score':>8}"
    if held:
        head += "  " + " ".join(f"{f'j{j + 1}':>7}" for j in range(n)) + "   all samples"
    out.append(head)
    scale = floor if floor is not None else np.ones(n)
    for c in res.candidates:
        mark = "*" if c.model.name == fm.name else " "
        score = f"{c.score:.4f}" if math.isfinite(c.score) else "-"
        row = f"{mark} {c.model.name:<26} {c.parameters:>5} {score:>8}"
        if c.holdout_rms is not None and c.holdout_rms_all is not None:
            row += "  " + " ".join(f"{v:>7.3f}" for v in c.holdout_rms / scale)
            row += "   " + " ".join(f"{v:.2f}" for v in c.holdout_rms_all / scale)
        out.append(row)
    law = "F = d dq + [f + (fs - f) exp(-(dq/vs)^2)] tanh(dq/w) + delta |tanh(dq/w)|"
    out.append(f"\nselected friction law {fm.name}: {law}  (w = {res.settings.coulomb_width:g} rad/s)")
    w = _name_width(res)
    out.append(f"  {'joint':<{w}} {'d':>8} {'f':>8} {'fs':>8} {'vs':>8} {'delta':>8} {'v_stick':>9} "
               f"{'stuck':>7}")  # fmt: skip
    vs = res.stribeck_velocity
    for j, name in enumerate(res.model.names[1:]):
        fs = res.static_friction[j] if res.static_friction is not None else math.nan
        v_stick = res.stick.velocity[j] if res.stick is not None else math.nan
        stuck = res.stick.stuck_fraction[j] if res.stick is not None else math.nan
        vs_text = "-" if vs is None else format(vs[j], ".4f")
        out.append(f"  {name:<{w}} {res.physical_friction[j]:>8.4f} {res.physical_friction[n + j]:>8.4f} "
                   f"{fs:>8.4f} {vs_text:>8} {res.asymmetry[j]:>8.4f} "
                   f"{v_stick:>9.3g} {stuck:>7.1%}")  # fmt: skip
    out.append("  (d [N*m*s/rad], f fs delta [N*m], vs v_stick [rad/s]; stuck: samples at rest in the stick "
               "band; fs of a +stick model: its static band)")  # fmt: skip
    return "\n".join(out)


def run(args: argparse.Namespace) -> int:
    """Identify LOG (or the synthetic data), write the parameter file, check the model; 0 when the
    model checks pass, else 1."""
    log, holdout = args.log, args.holdout
    arm = _other_arm(args)
    if args.synthesize:
        if log is not None:
            raise ym.OptionError("give either LOG or --synthesize DIR, not both")
        check_memory(args.duration * 1000.0, SYNTH_BYTES_PER_SAMPLE,
                     f"--duration {args.duration:g} s of synthetic data at 1 kHz (samples)",
                     math.inf if args.force else MEMORY_BUDGET)  # fmt: skip
        if args.source == "inverse-dynamics":
            if args.excitation:
                raise ym.OptionError("--excitation drives an engine's run: give --source mujoco or pinocchio")
            perturb = 0.5 if args.perturb is None else args.perturb
            written = synthesize(Path(args.synthesize), perturb, args.noise, args.seed, args.duration)
        else:
            if args.perturb is not None:
                raise ym.OptionError("--perturb makes the inverse-dynamics robot; an engine's run records "
                                     "the URDF's robot (--source mujoco|pinocchio)")  # fmt: skip
            written = record(Path(args.synthesize), args.source, args.noise, args.seed, args.duration,
                             args.excitation)  # fmt: skip
        for w in written:
            ref = (f"frantic excitation seed {w.reference_seed}" if w.reference_seed >= 0
                   else str(args.excitation))  # fmt: skip
            print(f"wrote {w.path}: {w.samples} samples ({args.source}), {ref}, noise {args.noise:g} x "
                  "effort")  # fmt: skip
        log, holdout = str(written[0].path), holdout or str(written[1].path)
    elif log is None:
        raise ym.OptionError("missing LOG (or --synthesize DIR)")
    model = ym.load("fixed", params=args.base_params).model if arm is None else arm.model
    read = {"topic": args.topic, "convention": args.convention, "model": model, "force": args.force,
            "joint_names": None if arm is None else tuple(list(model.names)[1:])}  # fmt: skip
    rec = idf.load_recording(log, **read)
    warn(f"youbot {NAME}", rec.notes)
    whole = args.whole_bodies or arm is not None
    held = None
    if holdout is not None:
        held = idf.load_recording(holdout, **read)
        warn(f"youbot {NAME}", held.notes)
    res = idf.identify(rec, model, cutoff=args.cutoff or None, order=args.order, trim=args.trim,
                       decimate=args.decimate, coulomb_width=args.coulomb_width, prior=args.prior,
                       gripper=None if whole else args.base_params, physical=args.physical,
                       friction=args.friction, holdout=held, stick_velocity=args.stick_velocity,
                       excitation_period=excitation_period(args.excitation_period))  # fmt: skip
    print(report(res, idf.stored_truth(log)))
    evals = None
    floor = None
    if held is not None:
        evals = {k: res.predict(held, k) for k in ("base", "physical")}
        floor = _noise_floor(evals["physical"], args.noise_std, res.n)
        print(f"\nheld-out log {holdout}: {evals['physical'].t.size} samples")
    print(friction_table(res, floor))
    print(rms_table(res, evals, floor))

    out: Path | None = None
    if arm is None:
        path = Path(args.out) if args.out else Path(log).resolve().parent / "identified.yaml"
        idf.write_params(res, path, args.base_params)
        out, identified, tool = path, ym.load("fixed", params=path).model, ym.TOOL_FRAME
        print(f"\nwrote {out}; youbot_model.load('fixed', params='{out}') is the identified robot")
    else:
        identified, tool = res.physical_model(), arm.tool_frame
        print(f"\nthe identified {arm.robot_name} (physical parameters; no parameter file for another arm: "
              f"--json holds them)")  # fmt: skip
    checks = validate_model(identified, tool, n_states=args.states)
    ok = all(c.passed for c in checks)
    print(f"model checks of tools/validate_model.py on it ({args.states} random states):")
    print(check_table(checks))
    print("all checks passed" if ok else "SOME CHECKS FAILED")
    if args.json:
        doc = {"identification": res.to_dict(), "training_rms_Nm": res.training.rms.tolist(),
               "params_file": None if out is None else str(out),
               "robot": "youbot" if arm is None else arm.robot_name, "joint_names": list(model.names)[1:],
               "validation": {"passed": ok, "checks": [{**c._asdict(), "passed": c.passed} for c in checks]}}
        if evals is not None:
            noise = None if floor is None else floor.tolist()
            doc["holdout"] = {"log": str(holdout), "noise_floor_Nm": noise,
                              **{f"rms_{k}_Nm": v.rms.tolist() for k, v in evals.items()}}
            if floor is not None:
                doc["holdout"].update({f"ratio_{k}": (v.rms / floor).tolist() for k, v in evals.items()})
        with critical_section():  # a signal meanwhile is acted on after the write: never a truncated file
            Path(args.json).write_text(json.dumps(jsonable(doc), indent=1) + "\n")  # fmt: skip
    return 0 if ok else 1
