"""control.sim: the plants, the closed loop and its logs (layer L2).

Two plants with one interface (:class:`~control.sim.plants.Plant`): Pinocchio's ABA with implicit
friction (:class:`~control.sim.plants.PinocchioPlant`) and MuJoCo as an independent engine
(:class:`~control.sim.plants.MuJoCoPlant`); :func:`~control.sim.simulation.simulate` closes the
loop of a controller, a reference and a plant at a sampled period; :mod:`~control.sim.logs`
reads and checks every log layout; :mod:`~control.sim.hand` is a simulated human hand pushing
the tool; :mod:`~control.sim.budget` estimates a log's memory before a run (held to the memory
budget).  Imports only :mod:`control.core` and :mod:`youbot_model`.
"""

from control.sim.logs import Log, jsonable, load_log
from control.sim.plants import KINDS, MuJoCoPlant, PinocchioPlant, Plant, make_plant
from control.sim.simulation import Disturbance, PayloadEvent, SimConfig, SimResult, simulate

__all__ = [
    "KINDS",
    "Disturbance",
    "Log",
    "MuJoCoPlant",
    "PayloadEvent",
    "PinocchioPlant",
    "Plant",
    "SimConfig",
    "SimResult",
    "jsonable",
    "load_log",
    "make_plant",
    "simulate",
]
