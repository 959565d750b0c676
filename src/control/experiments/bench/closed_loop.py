"""The closed loop: simulated seconds per wall-clock second of ``frantic``, and a cProfile of it.

:func:`closed_loop` runs :func:`control.experiments.scenarios.run_scenario` (everything the loop
does per period included: reference sampling, logging, metrics); :func:`profile_report` prints where the
control step and the loop spend their time.
"""

from __future__ import annotations

from typing import Any

from control.experiments.bench.cases import PERIOD, Case
from control.experiments.scenarios import run_scenario

__all__ = ["closed_loop", "profile_report"]


def closed_loop(plant: str, duration: float, robot: Any = None, tool: str | None = None,
                **controller_options: Any) -> dict[str, float]:  # fmt: skip
    """``frantic`` at :data:`~control.experiments.bench.cases.PERIOD` on ``plant`` for
    ``duration`` simulated seconds: the real-time factor, the wall time [s] and per period [µs],
    stability and the final joint error [rad].  ``robot``, ``tool``: another arm and its tool
    frame (:func:`control.experiments.scenarios.run_scenario`'s)."""
    arm = {} if robot is None else {"robot": robot, "tool": tool}
    res = run_scenario("frantic", plant=plant, duration=duration, progress=False,
                       controller_options=controller_options or None, **arm)  # fmt: skip
    mt = res.metrics
    steps = round(mt["duration_s"] / PERIOD)
    return {"realtime_factor": float(mt["realtime_factor"]), "wall_time_s": float(mt["wall_time_s"]),
            "simulated_s": float(mt["duration_s"]),
            "us_per_period": float(mt["wall_time_s"] / steps * 1e6), "stable": bool(mt["stable"]),
            "final_joint_error_rad": float(mt["final_joint_error_rad"])}  # fmt: skip


def profile_report(case: Case, top: int, sim_duration: float) -> str:
    """The ``top`` cProfile entries (by own time) of 3000 control steps of ``case`` and of
    ``sim_duration`` simulated seconds of ``frantic`` on the Pinocchio plant, as text."""
    import cProfile
    import io
    import pstats

    qs, dqs, ss, N = case.q_list, case.dq_list, case.samples, case.N
    g, ctrl = case.guidance, case.ctrl
    text = io.StringIO()
    pr = cProfile.Profile()
    pr.enable()
    for i in range(3000):
        q, dq = qs[i % N], dqs[i % N]
        res = g.update(q, dq, ss[i % N])
        ctrl.torque(q, dq, g.target_configuration(q, res.e_q), res.dq_d, res.ddq_d, PERIOD)
    pr.disable()
    text.write(f"--- cProfile: 3000 control steps, {case.base} (top {top} by own time)\n")
    pstats.Stats(pr, stream=text).sort_stats("tottime").print_stats(top)
    pr = cProfile.Profile()
    pr.enable()
    run_scenario("frantic", plant="pinocchio", duration=sim_duration, progress=False)
    pr.disable()
    text.write(f"--- cProfile: frantic, Pinocchio plant, {sim_duration:g} s (top {top} by own time)\n")
    pstats.Stats(pr, stream=text).sort_stats("tottime").print_stats(top)
    return text.getvalue()
