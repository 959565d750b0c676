"""The log and the metrics of a kinematic run (:func:`~control.experiments.kinematic.simulate_kinematic`).

:class:`KinematicLog` records one row per logged step (joint state, tool pose, desired pose,
guidance status, the world-aligned Jacobian of the solved joints); its :meth:`~KinematicLog.finish`
adds the position error ``p_d − p`` [m], the orientation error ``log(R_d Rᵀ)`` [rad] and the
latter in the realisable directions (:func:`realisable_orientation_error`).  :func:`run_metrics`
turns the log into the run's numbers.  Units: SI (m, rad, s), world frame.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin

from control.core.guidance import GuidanceStatus, JacobianGuidance

__all__ = ["KinematicLog", "realisable_orientation_error", "run_metrics"]


class KinematicLog:
    """The log of a kinematic run, filled one row per logged step (preallocated for ``rows``).

    Args:
        rows: the number of rows to hold; n: the number of solved joints; moving: a moving base
            (log ``base_pose`` too).
    """

    def __init__(self, rows: int, n: int, moving: bool):
        z = np.zeros
        self.k = 0
        self.t, self.status, self.sigma = z(rows), z(rows, dtype=np.int64), z(rows)
        self.q, self.dq = z((rows, n)), z((rows, n))
        self.p, self.R, self.p_d, self.R_d = z((rows, 3)), z((rows, 3, 3)), z((rows, 3)), z((rows, 3, 3))
        self.task, self.J = z((rows, 6)), z((rows, 6, n))
        self.base = z((rows, 3)) if moving else None

    def record(self, t: float, q: np.ndarray, dq: np.ndarray, g: Any, problem: Any) -> None:
        """One row: time t [s], joint state (q [rad], q̇ [rad/s]), the guidance result ``g`` and
        the run's world poses (``problem.world_pose(t)``, ``problem.world_sample(t)``)."""
        k = self.k
        self.t[k], self.q[k], self.dq[k] = t, q, dq
        self.status[k], self.sigma[k], self.task[k] = int(g.status), g.sigma_min, g.task_error
        p, R, pose = problem.world_pose(t)
        self.p[k], self.R[k] = p, R
        s = problem.world_sample(t)
        self.p_d[k], self.R_d[k] = s.p, s.R
        g_ = problem.g
        Jf = g_.last_jacobian()[:, g_.v_indices]
        if pose is not None:  # B → world axes
            c, sn = math.cos(pose[2]), math.sin(pose[2])
            Rb = np.array([[c, -sn, 0.0], [sn, c, 0.0], [0.0, 0.0, 1.0]])
            Jf = np.vstack((Rb @ Jf[:3], Rb @ Jf[3:]))
            if self.base is None:
                raise ValueError("record: a base pose for a log made with moving=False")
            self.base[k] = pose
        self.J[k] = Jf
        self.k += 1

    def finish(self, guidance: JacobianGuidance) -> dict[str, Any]:
        """The log's arrays (:class:`~control.experiments.kinematic.KinematicResult`), cut to the
        recorded rows, with the position and orientation errors."""
        k = self.k
        log: dict[str, Any] = {
            "t": self.t[:k], "q": self.q[:k], "dq": self.dq[:k], "p": self.p[:k], "R": self.R[:k],
            "p_d": self.p_d[:k], "R_d": self.R_d[:k], "task_error": self.task[:k],
            "status": self.status[:k], "sigma_min": self.sigma[:k], "joint_names": guidance.joint_names,
        }  # fmt: skip
        if self.base is not None:
            log["base_pose"] = self.base[:k]
        log["position_error"] = log["p_d"] - log["p"]
        e_R = np.array([pin.log3(Rd @ R.T) for Rd, R in zip(log["R_d"], log["R"], strict=True)]).reshape(k, 3)
        log["orientation_error"] = e_R
        log["realisable_orientation_error"] = realisable_orientation_error(e_R, self.J[:k])
        return log


def realisable_orientation_error(e_R: np.ndarray, J: np.ndarray) -> np.ndarray:
    """e_R without its component along the unrealisable rotation axis b of each J (6, n).

    ``b = ν_ω/|ν_ω|`` with ν the left null vector of J (the smallest left singular vector);
    nothing is removed where J has rank 6.
    """
    if J.shape[0] == 0:
        return e_R.copy()
    U, s, _ = np.linalg.svd(J, full_matrices=True)
    nu_w = U[:, 3:, 5]
    norm = np.linalg.norm(nu_w, axis=1)
    deficient = (s[:, 5] < 1e-9 if s.shape[1] >= 6 else np.ones(len(J), bool)) & (norm > 1e-12)
    b = np.where(deficient[:, None], nu_w / np.where(norm > 0, norm, 1.0)[:, None], 0.0)
    return e_R - np.sum(b * e_R, axis=1)[:, None] * b


def _first_times(log: dict[str, Any]) -> dict[str, float | None]:
    out = {}
    for flag in GuidanceStatus:
        if flag == GuidanceStatus.OK:
            continue
        hit = np.nonzero(log["status"] & int(flag))[0]
        out[f"first_{flag.name}_s"] = float(log["t"][hit[0]]) if hit.size else None
    return out


def run_metrics(log: dict[str, Any], stop: str | None, wall: float, updates: int, k: int) -> dict[str, Any]:
    """The metrics of :func:`~control.experiments.kinematic.simulate_kinematic` from its finished
    ``log``, the stop reason, the wall time [s], the number of guidance updates and the last step."""
    ep = np.linalg.norm(log["position_error"], axis=1)
    eR = np.linalg.norm(log["orientation_error"], axis=1)
    eRr = np.linalg.norm(log["realisable_orientation_error"], axis=1)
    return {
        "steps": int(k),
        "completed": stop is None,
        "stop_reason": stop,
        "t_end": float(log["t"][-1]),
        "finite": bool(np.isfinite(log["q"]).all() and np.isfinite(log["dq"]).all()),
        "max_position_error_m": float(ep.max()),
        "max_orientation_error_rad": float(eR.max()),
        "max_realisable_orientation_error_rad": float(eRr.max()),
        **_first_times(log),
        "wall_time_s": wall,
        "us_per_update": 1e6 * wall / max(updates, 1),
    }
