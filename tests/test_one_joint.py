"""A one-joint arm (a pendulum) through the whole chain, against its closed forms.

Pendulum: a point-offset rigid body of mass m = 2 kg whose centre of mass is
l = 0.5 m below a horizontal revolute axis, with I_yy = 0.05 kg m^2 about its
centre of mass. Closed forms (Newton-Euler by hand):
M(q) = I_yy + m l^2 = 0.55 kg m^2 for every q, C = 0, and |G(q)| = m g l |sin q|,
whose supremum over q in [-2, 2] (which holds pi/2) is m g l = 9.80665 N m.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from feasibility.bounds import BoundSettings, compute_bounds
from feasibility.dynamics import Dynamics
from feasibility.report import build_report, render
from feasibility.robot import Robot

URDF = """<?xml version="1.0"?>
<robot name="pendulum">
  <link name="base"/>
  <link name="arm">
    <inertial><origin xyz="0 0 -0.5"/><mass value="2.0"/>
      <inertia ixx="0.05" iyy="0.05" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="3.0" effort="30.0"/>
  </joint>
</robot>
"""
M_CLOSED = 0.05 + 2.0 * 0.5**2
FAST = BoundSettings(n_samples=256, n_starts=2)


@pytest.fixture(scope="module")
def pendulum(tmp_path_factory) -> Robot:
    path = tmp_path_factory.mktemp("pendulum") / "pendulum.urdf"
    path.write_text(URDF)
    return Robot.from_urdf(path)


def test_one_joint_dynamics_are_one_by_one_matrices(pendulum) -> None:
    dyn = Dynamics.load(pendulum)
    q = np.array([0.7])
    M = dyn.numeric("M", q)
    assert M.shape == (1, 1) and M[0, 0] == pytest.approx(M_CLOSED, rel=1e-12)
    assert dyn.numeric("C", q, np.array([1.3])).shape == (1, 1)
    g = dyn.numeric("G", q)
    assert g.shape == (1,) and abs(g[0]) == pytest.approx(2.0 * pendulum.gravity_m_s2 * 0.5 * math.sin(0.7), rel=1e-9)


def test_one_joint_bounds_and_report_match_the_closed_forms(pendulum) -> None:
    b = compute_bounds(Dynamics.load(pendulum), pendulum.default_box(), FAST)
    assert b.M_max.value == pytest.approx(M_CLOSED, rel=1e-9)
    assert b.M_min.value == pytest.approx(M_CLOSED, rel=1e-9)
    assert b.C_max.value == pytest.approx(0.0, abs=1e-9)
    assert b.G_max.value == pytest.approx(2.0 * pendulum.gravity_m_s2 * 0.5, rel=1e-6)
    rep = build_report(pendulum, bound_settings=FAST)
    assert rep.points and "Theorem 1 at each T" in render(rep, "text")
