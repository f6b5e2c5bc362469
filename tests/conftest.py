"""Shared fixtures: robots and their dynamics, loaded once per test session."""

from __future__ import annotations

import pytest
from support import load_dynamics

from feasibility.dynamics import Dynamics
from feasibility.robot import BUILTIN_ROBOTS


@pytest.fixture(params=sorted(BUILTIN_ROBOTS))
def builtin_dynamics(request: pytest.FixtureRequest) -> Dynamics:
    """Each built-in robot's dynamics in turn."""
    return load_dynamics(request.param)
