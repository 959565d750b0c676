"""``youbot validate``: the thesis' formulas (PoE, Lagrange) against Pinocchio, quantity by quantity.

For every model variant (or one robot given with ``--robot NAME|URDF`` or ``--urdf``),
:func:`youbot_model.validate.validate_model`
compares the numpy implementation of the thesis (forward kinematics, Jacobians, M, C, g) with
Pinocchio on random states and prints one row per quantity with its maximum error and tolerance;
for the youBot it also fits gravity on the basis of thesis eq. (65) and prints the coefficients
beside thesis eq. (66) and the hardware values.  Exit status 0 when every check passes, 1 when
one fails, 2 for a user error (one line: e.g. a continuous joint, which the thesis' formulas do
not model — lock it with ``--lock`` —, or inverted joint limits).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pinocchio as pin

import youbot_model as ym
from control.apps.parser import MAX_STATES, non_negative_int, state_count
from control.sim.logs import jsonable
from youbot_model import validate as val
from youbot_model.exceptions import OptionError

__all__ = ["HELP", "MAX_STATES", "NAME", "add_arguments", "check_table", "gravity_table", "run"]

NAME = "validate"
HELP = "thesis formulas (PoE, Lagrange) vs Pinocchio, per quantity"



def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``youbot validate``."""
    p.add_argument("--base", action="append", choices=ym.BASES, help="variant(s); default all")
    p.add_argument("--params", action="append", help="kuka, thesis or a parameter file; default both")
    p.add_argument("--robot", metavar="NAME|URDF",
                   help="validate another serial arm instead: an example-robot-data name (ur5, panda, "
                        "xarm7, ...) or a URDF path (youbot_model.load_robot)")
    p.add_argument("--urdf", help="validate any serial arm given as a URDF instead")
    p.add_argument("--tool", help=f"tool frame (default {ym.TOOL_FRAME}; the model's last frame for "
                                  "--robot and --urdf)")
    p.add_argument("--lock", action="append", default=[], help="joint of --robot/--urdf to lock at zero")
    p.add_argument("--states", type=state_count, default=50,
                   help=f"random states, at most {MAX_STATES} (default 50)")
    p.add_argument("--seed", type=non_negative_int, default=0)
    p.add_argument("--json", help="also write the results to this JSON file")


def _targets(args: argparse.Namespace) -> list[tuple[str, pin.RobotWrapper, str, bool]]:
    """(label, robot, tool frame, is_youbot) for each model to validate."""
    if args.robot and args.urdf:
        raise OptionError("--robot and --urdf name the robot twice; give one")
    if args.robot and args.robot != "youbot":
        robot = ym.load_robot(args.robot, tool=args.tool, lock=tuple(args.lock), check_physical=False)
        return [(str(args.robot), robot, robot.tool_frame, False)]
    if args.urdf:
        robot = ym.load_urdf(args.urdf, fixed_joints=tuple(args.lock), geometry=False,
                             check_physical=False)  # fmt: skip
        tool = args.tool or robot.model.frames[len(robot.model.frames) - 1].name
        return [(str(args.urdf), robot, tool, False)]
    out = []
    for base in args.base or list(ym.BASES):
        for params in args.params or list(ym.PARAM_SETS):
            out.append((f"base={base} params={params}", ym.load(base, params), args.tool or
                        ym.TOOL_FRAME, True))  # fmt: skip
    return out


def check_table(checks: list[val.Check]) -> str:
    """The checks as a text table: quantity, max error, tolerance, pass/FAIL."""
    rows = [f"  {'quantity':<56} {'max error':>10} {'tolerance':>9}  result"]
    for c in checks:
        rows.append(f"  {c.quantity:<56} {c.max_error:>10.2e} {c.tolerance:>9.1e}  "
                    f"{'pass' if c.passed else 'FAIL'}")  # fmt: skip
    return "\n".join(rows)


def gravity_table(fit: val.GravityFit) -> str:
    """The gravity coefficients [N·m] on the basis of thesis eq. (65) beside eq. (66) and the
    hardware's."""
    basis = ["sin(θ2+θ3+θ4)", "sin(θ2+θ3)", "sin(θ2)"]
    rows = [
        "  gravity on the basis of thesis eq. 65, coefficients [N*m] "
        f"(fit residual {fit.residual:.1e} N*m; |g| on the vertical axes {fit.other_joints:.1e} N*m)",
        f"  {'joint':<12} {'term':<15} {'model':>9} {'eq. 66':>9} {'diff':>9} {'hardware':>9} {'diff':>9}",
    ]
    for k in range(3):
        for j in range(3 - k):
            m, e, h = fit.W[k, j], val.THESIS_EQ66_NM[k, j], val.THESIS_HARDWARE_NM[k, j]
            rows.append(f"  arm_joint_{k + 2:<2} {basis[j]:<15} {m:>9.4f} {e:>9.4f} {m - e:>9.4f} "
                        f"{h:>9.4f} {m - h:>9.4f}")  # fmt: skip
    return "\n".join(rows)


def run(args: argparse.Namespace) -> int:
    """Validate every target; 0 when all checks pass, else 1."""
    report, ok = [], True
    for label, robot, tool, is_youbot in _targets(args):
        checks = val.validate_model(robot.model, tool, n_states=args.states, seed=args.seed)
        ok &= all(c.passed for c in checks)
        print(f"{label}: nq={robot.model.nq}, tool frame {tool}, {args.states} random states")
        print(check_table(checks))
        entry = {"model": label, "tool_frame": tool, "n_states": args.states,
                 "checks": [{**c._asdict(), "passed": c.passed} for c in checks]}  # fmt: skip
        if is_youbot and robot.model.existJointName("arm_joint_2"):
            fit = val.gravity_coefficients(robot.model, seed=args.seed)
            print(gravity_table(fit))
            entry["gravity"] = {
                "W_model_Nm": fit.W, "W_eq66_Nm": val.THESIS_EQ66_NM,
                "W_hardware_Nm": val.THESIS_HARDWARE_NM,
                "fit_residual_Nm": fit.residual, "vertical_axes_max_Nm": fit.other_joints,
            }
        print()
        report.append(entry)
    print("all checks passed" if ok else "SOME CHECKS FAILED")
    if args.json:
        Path(args.json).write_text(json.dumps(jsonable({"passed": ok, "models": report}), indent=1))
    return 0 if ok else 1
