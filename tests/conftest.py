"""Shared fixtures: reference numbers and seeded random states."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def kuka_ref() -> dict:
    """KUKA's published youBot numbers (copy of ../shared/reference/youbot_kuka_params.json)."""
    return json.loads((DATA / "youbot_kuka_params.json").read_text())


@pytest.fixture(scope="session")
def thesis_ref() -> dict:
    """The thesis' tables (copy of ../shared/reference/thesis_tables.json)."""
    return json.loads((DATA / "thesis_tables.json").read_text())


def random_configurations(model, n: int, seed: int) -> np.ndarray:
    """``n`` configurations drawn uniformly inside the joint limits (infinite ones clipped to ±π)."""
    rng = np.random.default_rng(seed)
    lo = np.clip(model.lowerPositionLimit, -np.pi, np.pi)
    hi = np.clip(model.upperPositionLimit, -np.pi, np.pi)
    return rng.uniform(lo, hi, size=(n, model.nq))
