"""Helpers shared by the tests (imported as ``support``; pytest puts this folder on sys.path)."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from feasibility.dynamics import Dynamics
from feasibility.robot import Robot

#: ``../shared`` beside the repository (paper, reference models); may be absent.
SHARED = Path(__file__).resolve().parents[1].parent / "shared"


@lru_cache(maxsize=None)
def load_dynamics(name: str) -> Dynamics:
    """Dynamics of a built-in robot (cached across tests)."""
    return Dynamics.load(Robot.from_name(name))
