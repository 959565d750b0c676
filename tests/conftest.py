"""Shared fixtures: reference numbers and seeded random states."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session", autouse=True)
def _fln_cache(tmp_path_factory):
    """The functional-link controller's basis cache goes to a folder of the test session (and of
    the tools the tests start), never to the user's cache."""
    import os

    old = os.environ.get("YOUBOT_FLN_CACHE")
    os.environ["YOUBOT_FLN_CACHE"] = str(tmp_path_factory.getbasetemp() / "fln_cache")
    yield
    if old is None:
        os.environ.pop("YOUBOT_FLN_CACHE", None)
    else:
        os.environ["YOUBOT_FLN_CACHE"] = old


@pytest.fixture(scope="session")
def kuka_ref() -> dict:
    """KUKA's published youBot numbers (tests/data/youbot_kuka_params.json)."""
    return json.loads((DATA / "youbot_kuka_params.json").read_text())


@pytest.fixture(scope="session")
def thesis_ref() -> dict:
    """The thesis' tables (tests/data/thesis_tables.json)."""
    return json.loads((DATA / "thesis_tables.json").read_text())


def random_configurations(model, n: int, seed: int) -> np.ndarray:
    """``n`` configurations drawn uniformly inside the joint limits (infinite ones clipped to ±π)."""
    rng = np.random.default_rng(seed)
    lo = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    return rng.uniform(lo, hi, size=(n, model.nq))


def random_state(model, seed: int, speed: float, error: float):
    """A controller input ``(q, q̇, q_d, q̇_d, q̈_d)`` of ``numpy.random.default_rng(seed)``: q
    uniform inside the joint limits (infinite ones clipped to ±π), the velocities and desired
    acceleration normal with std ``speed`` [rad/s, rad/s²], q_d within a normal ``error`` [rad]."""
    rng = np.random.default_rng(seed)
    lo = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    q = rng.uniform(lo, hi)
    dq, dq_d, ddq_d = rng.normal(0, speed, (3, model.nv))
    q_d = q + rng.normal(0, error, model.nv)
    return q, dq, q_d, dq_d, ddq_d

