"""``youbot identify design``: an optimal excitation for identification, written as a CSV to play.

Usage::

    youbot identify design [--robot NAME|URDF] [--out design.csv] [--period T] [--harmonics L]
                           [--seed S] [--iterations K] [--starts N] [--randoms N] [--rate HZ]
                           [--margin F] [--vmax V] [--amax A] [--effort-scale F]

Designs the rest-to-rest finite Fourier series (Swevers et al. 1997) of ``L`` harmonics of the
period ``T`` whose base-parameter-plus-friction regressor is best conditioned, within the joint
limits less ``--margin`` of each range, ``|q̇| ≤ --vmax`` (default the URDF's velocity limits),
``|q̈| ≤ --amax`` and ``--effort-scale`` of the URDF's effort limits on the nominal model's
torque (:func:`control.core.trajectories.design.design_excitation`).  Every written sample is
inside every limit (the motion is shrunk about its offset until it is).  It prints the condition
number of the design, the median of ``--randoms`` random excitations of the same period and
harmonics scaled into the same limits, and that of today's ``frantic`` (one period after its
fade-in, in frantic's own limits), and how much of each limit the design uses.

It writes ``--out`` (default ``design.csv``): the header ``t, q1..qn, dq1..dqn, ddq1..ddqn`` and
one period at ``--rate`` samples per second, both ends included (the last row repeats the first:
a driver that repeats the table skips it), which ``youbot simulate frantic --trajectory FILE``
plays; and beside it the JSON sidecar (``design.json``: period, harmonics, coefficients,
condition numbers, limits, margins).  Both are written atomically.

``--robot`` takes the youBot (default) or any serial arm of :func:`youbot_model.load_robot`
(``ur5``, ``panda``, a URDF path).  ``--iterations`` is the optimiser's budget per start
(default 30: the youBot takes about 10 s); more iterations condition better, slower.  One period
is at most :data:`MAX_SAMPLES` samples.  Exit status 0, 2 for a user error (one line on stderr).

The command is typed ``youbot identify design``; the command table names it ``identify-design``.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from control.apps.parser import arg_type, non_negative_int, positive_float, positive_int
from youbot_model.exceptions import OptionError

__all__ = ["HELP", "MAX_CONDITION", "MAX_SAMPLES", "NAME", "PROG", "add_arguments", "run"]

NAME = "identify-design"
#: How the command is typed (its usage lines and errors say so).
PROG = "youbot identify design"
HELP = "an optimal excitation for identification (typed: youbot identify design)"

#: The most samples of one period (``--period`` times ``--rate``): a million rows at 1 kHz is a
#: 1000 s period; more is a typo that would fill the disk.
MAX_SAMPLES = 1_000_000
#: Largest condition number of a design the command accepts (beyond it a parameter is not excited).
MAX_CONDITION = 1e8

_harmonics = arg_type(int, lambda v: v >= 2, "an integer >= 2")
_margin = arg_type(float, lambda v: math.isfinite(v) and 0.0 <= v < 0.5, "a fraction in [0, 0.5)")
_scale = arg_type(float, lambda v: math.isfinite(v) and 0.0 < v <= 1.0, "a fraction in (0, 1]")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot identify design``."""
    p.add_argument("--robot", metavar="NAME|URDF", default="youbot",
                   help="the arm: youbot (default), an example-robot-data name (ur5, panda, ...) or a URDF "
                        "path")
    p.add_argument("--out", metavar="FILE.csv", default="design.csv",
                   help="the trajectory CSV (default design.csv); the JSON sidecar goes beside it")
    p.add_argument("--period", type=positive_float, default=10.0, help="period T [s] (default 10)")
    p.add_argument("--harmonics", type=_harmonics, default=5, help="harmonics L >= 2 (default 5)")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the first random excitation (the others: seed+1, ...)")
    p.add_argument("--iterations", type=non_negative_int, default=30,
                   help="optimiser iterations per start (default 30; 0: the best random excitation)")
    p.add_argument("--starts", type=positive_int, default=2,
                   help="optimiser starts: the best random excitations (default 2)")
    p.add_argument("--randoms", type=positive_int, default=5,
                   help="random excitations compared with (default 5; the median is reported)")
    p.add_argument("--rate", type=positive_float, default=1000.0, help="samples per second of the CSV [Hz]")
    p.add_argument("--margin", type=_margin, default=0.1,
                   help="fraction of each joint range kept free at both ends (default 0.1)")
    p.add_argument("--vmax", type=positive_float, metavar="V",
                   help="velocity bound [rad/s] (default and cap: the URDF's velocity limits)")
    p.add_argument("--amax", type=positive_float, default=3.0, metavar="A",
                   help="acceleration bound [rad/s^2] (default 3)")
    p.add_argument("--effort-scale", type=_scale, default=0.9, metavar="F",
                   help="fraction of the URDF's effort limits the nominal torque may use (default 0.9)")


def _frantic_condition(model: pin.Model, times: np.ndarray) -> float:
    """κ of today's ``frantic`` over one period after its fade-in."""
    from control.core.trajectories.design import regressor_condition
    from control.experiments.setups import frantic_reference

    ref = frantic_reference(model)
    return regressor_condition(model, ref.sample_many(ref.fade + times * (ref.period / times[-1])))


def run(args: argparse.Namespace) -> int:
    """Design, print, write; returns the exit status."""
    import youbot_model as ym
    from control.core.trajectories.design import design_excitation, design_limits, write_design

    product = args.period * args.rate
    if not math.isfinite(product) or product > MAX_SAMPLES:
        raise OptionError(f"--period {args.period:g} s at --rate {args.rate:g} Hz is more than {MAX_SAMPLES} "
                          "samples (lower the rate or the period)")  # fmt: skip
    steps = round(product)
    if steps > MAX_SAMPLES:
        raise OptionError(f"--period {args.period:g} s at --rate {args.rate:g} Hz is {steps} samples; at "
                          f"most {MAX_SAMPLES} (lower the rate or the period)")  # fmt: skip
    if steps < 2 * args.harmonics + 1:
        raise OptionError(f"--period {args.period:g} s at --rate {args.rate:g} Hz is {steps} samples; "
                          f"{args.harmonics} harmonics need at least {2 * args.harmonics + 1}")  # fmt: skip
    if str(args.out).lower().endswith(".json"):
        raise OptionError(f"--out {args.out}: the trajectory is a CSV file (its JSON sidecar goes beside it)")
    if Path(args.out).is_dir():
        raise OptionError(f"--out {args.out}: a directory; expected the CSV file to write")
    if not Path(args.out).resolve().parent.is_dir():
        raise OptionError(f"--out {args.out}: its directory does not exist")
    robot = ym.load_robot(args.robot)
    model = robot.model
    label = str(getattr(robot, "robot_name", args.robot))
    limits = design_limits(model, margin=args.margin, velocity=args.vmax, acceleration=args.amax,
                           effort_scale=args.effort_scale)  # fmt: skip
    design = design_excitation(model, args.period, args.harmonics, limits=limits, seed=args.seed,
                               iterations=args.iterations, starts=args.starts, randoms=args.randoms,
                               rate=args.rate)  # fmt: skip
    if not design.check().inside():  # the shrink guarantees it; a failure here is a bug, not the user's
        raise RuntimeError("the designed excitation left a limit on the output grid")
    if not (math.isfinite(design.condition) and design.condition <= MAX_CONDITION):
        raise OptionError(f"the limits leave no room to excite every parameter: the best design's "
                          f"condition number is {design.condition:.3g} (at most {MAX_CONDITION:g}); widen "
                          "--vmax, --amax, --margin or --effort-scale")  # fmt: skip
    frantic = _frantic_condition(model, design.times)
    csv_path, json_path = write_design(design, args.out, {
        "robot": label, "condition": {"frantic": frantic},
        "command": {k: v for k, v in vars(args).items() if k in _RECORDED}})  # fmt: skip
    ratio = design.random_condition / design.condition
    print(f"{PROG}: {label} ({model.nv} joints), T = {design.period:g} s, L = {design.harmonics} harmonics, "
          f"{design.times.size} samples at {args.rate:g} Hz")  # fmt: skip
    seeds = design.random_seeds
    print(f"  condition designed       {design.condition:.4g}")
    each = ", ".join(f"{c:.3g}" for c in design.random_conditions)
    print(f"  condition random median  {design.random_condition:.4g}  ({len(seeds)} seeds "
          f"{seeds[0]}..{seeds[-1]}: {each}; designed {ratio:.3g}x lower)")  # fmt: skip
    print(f"  condition frantic        {frantic:.4g}  (its own limits, one period after the fade-in)")
    usage = design.margins.usage
    print("  limits used (largest fraction, joint): " + ", ".join(
        f"{k} {100 * f:.1f} % (joint {j})" for k, (f, j) in usage.items() if math.isfinite(f)))  # fmt: skip
    m = design.margins
    print(f"  smallest margins: position {m.position.min():.3g} rad, velocity {m.velocity.min():.3g} rad/s, "
          f"acceleration {m.acceleration.min():.3g} rad/s^2, effort {np.min(m.effort):.3g} N*m "
          f"(motion shrunk by {design.shrink:.6g} to fit every sample)")  # fmt: skip
    print(f"  wrote {csv_path} and {json_path}")
    return 0


_RECORDED = ("robot", "period", "harmonics", "seed", "iterations", "starts", "randoms", "rate", "margin",
             "vmax", "amax", "effort_scale")  # fmt: skip
