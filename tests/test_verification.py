"""Tests of the viable-set verification (feasibility.verification) and its CLI.

Small runs only; the committed reports under reports/verification/ hold the
200-sample runs.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from feasibility.verification import CHECKS, default_gains, verify_viable_set
from feasibility.verify import main


@pytest.fixture(scope="module")
def small_r2():
    return verify_viable_set("r2", 1.7, samples=6, inside=2, seed=3, margin_s=1.0, falsify_evals=3)


def test_counts_and_checks_are_consistent(small_r2):
    r = small_r2
    assert r.samples == 8 and r.passed + r.failed == 8
    assert set(r.checks) == set(CHECKS)
    per_run_all = np.ones(8, bool)
    b = r.batch
    per_run_all &= b.completed & (b.max_norm_x <= r.epsilon)
    per_run_all &= b.min_position_margin_rad >= 0
    per_run_all &= b.min_velocity_margin_rad_s >= 0
    assert r.passed == int(per_run_all.sum())
    # Theorem 2's epsilon from the gains (paper Sec. V-D R2 gains): sqrt((2/1000)^2 + (2 (1 + 2.4))^2)
    assert r.epsilon == pytest.approx(np.hypot(2 / 1000, 2 * 3.4), rel=1e-12)
    assert r.achieved["tightest_epsilon_supported"] == pytest.approx(float(np.max(b.max_norm_x[b.completed])))


def test_boundary_samples_lie_on_the_viable_set_boundary(small_r2):
    from feasibility.robot import Robot
    from feasibility.verification import build_viable_set

    robot = Robot.from_name("r2")
    vs, _ = build_viable_set(robot, robot.default_box(), 1.7)
    q0 = small_r2.batch.q0[:6]
    for q in q0:
        assert vs.contains(q, np.zeros(2)).inside
        d = (q - vs.q_star) / np.linalg.norm(q - vs.q_star)
        assert not vs.contains(q + 1e-6 * d, np.zeros(2)).inside


def test_falsification_reports_its_search(small_r2):
    f = small_r2.falsification
    assert f["evaluations"] >= 3 and f["worst"] is not None and isinstance(f["violates"], bool)


def test_default_gains_can_be_overridden():
    g = default_gains("iiwa14", 2.5, varpi=10.0)
    assert g.varpi == 10.0 and g.T_s == 2.5 and g.Kp[1] == 8000.0


def test_cli_json_has_the_documented_keys(capsys):
    assert main(["--robot", "r2", "--T", "1.7", "--samples", "3", "--inside", "0", "--margin", "0.5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("samples", "passed", "failed", "checks", "worst"):
        assert key in d
    assert d["samples"] == 3
