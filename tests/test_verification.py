"""Tests of the verification of sets of initial states (feasibility.verification) and its CLI.

Small runs of R2 only; the committed reports under reports/verification/ hold
the large ones. Independent sources used: the TBG bound max_t |h1_dot| = k2/T,
k2 = 15/8 (paper eq. ptcuel_tbg_bounds, Sec. II-C), the R2 gravity of Cao,
Cao & Song (shared/reference/r2-cao-model.md), the paper's Sec. V-D R2 gains
and box, full-trajectory samples of the plain simulator run against the
in-loop accumulators, and the binomial "rule of three".
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from controllers.plant import Disturbance
from feasibility.verification import (
    CAUSES, MARGINS, InitialSet, certificate_bound, dbar_models, make_gains,
    reference_demand, run_margins, validated_set, verify_set,
)
from feasibility.verification.disturbances import worst_constant_direction
from feasibility.verification.sets import box_exit
from feasibility.paper.gains import paper_gains
from feasibility.paper.setting import paper_context
from feasibility.errors import InputError
from feasibility.verify import main

# paper Sec. V-D: R2 box theta+- = +-2 pi/3, nu+- = +-pi/3, |u| <= 25 N m; gains Kp = diag(2400, 1000), varpi = 2
NU_R2 = math.pi / 3
K2 = 15 / 8


@pytest.fixture(scope="module")
def ctx17():
    return paper_context("r2", 1.7, margin_s=1.0)


@pytest.fixture(scope="module")
def ctx32():
    return paper_context("r2", 3.2, margin_s=1.0)


@pytest.fixture(scope="module")
def small_formula(ctx17):
    return verify_set(ctx17, ctx17.initial_set("formula"), samples=6, inside=2, seed=3, falsify_evals=12,
                      step_halvings=1)


def test_counts_and_epsilon(small_formula):
    r = small_formula
    assert r.samples == 8 and r.passed + r.failed == 8
    assert set(r.checks) == set(MARGINS)
    # Theorem 2's epsilon from the paper's Sec. V-D R2 gains: sqrt((2/1000)^2 + (2 (1 + 2400/1000))^2)
    assert r.epsilon == pytest.approx(np.hypot(2 / 1000, 2 * 3.4), rel=1e-12)
    assert r.e_bound_rad == pytest.approx(2 / 1000, rel=1e-12)


def test_boundary_samples_lie_on_the_viable_set_boundary(ctx17, small_formula):
    vs = ctx17.formula
    for q in small_formula.batch.q0[:6]:
        assert vs.contains(q, np.zeros(2)).inside
        d = (q - vs.q_star) / np.linalg.norm(q - vs.q_star)
        assert not vs.contains(q + 1e-6 * d, np.zeros(2)).inside


def test_formula_set_fails_the_velocity_box_as_the_reference_predicts(small_formula):
    # the printed set at T = 1.7 s is the whole position box (2 pi/3): the TBG reference alone needs
    # (15/8)(2 pi/3)/1.7 = 2.31 rad/s > nu+ = pi/3 at the corners (eq. ptcuel_tbg_bounds), so the
    # falsifier must find a negative velocity margin and name it
    f = small_formula.falsification
    assert f["evals"] == 12 and f["worst_margin"] < 0 and f["failing_margin"] == "velocity"
    assert f["confirmation"]["verdict_converged"]
    assert "velocity box, reference too fast" in small_formula.failure_classes
    for c in small_formula.failure_classes.values():
        assert c["cause"] in CAUSES or c["cause"] == ""


def test_failure_classes_cover_the_failed_checks(small_formula):
    b, cls = small_formula.batch, small_formula.failure_classes
    vel = sum(c["runs"] for k, c in cls.items() if k.startswith("velocity box"))
    assert vel == int(np.sum(b.min_velocity_margin_rad_s < 0))
    pos = sum(c["runs"] for k, c in cls.items() if k.startswith("position box"))
    assert pos == int(np.sum(b.min_position_margin_rad < 0))


def test_margins_agree_with_full_trajectories(ctx17):
    # two paths: in-loop accumulators (every RK4 step) against the recorded trajectory of Simulator.run
    sim = ctx17.simulator()
    Q0 = np.array([[0.9, -0.4], [-0.2, 1.1]])
    b = sim.run_batch(Q0, np.zeros_like(Q0), ctx17.t_final_s)
    rm = run_margins(b, ctx17.box, ctx17.gains, ctx17.t_final_s)
    box = ctx17.box
    for i, q0 in enumerate(Q0):
        tr = sim.run(q0, np.zeros(2), ctx17.t_final_s)
        pos = np.min(np.minimum(tr.q - box.theta_min, box.theta_max - tr.q)) / (2 * math.pi / 3)
        vel = np.min(np.minimum(tr.v - box.nu_min, box.nu_max - tr.v)) / NU_R2
        after = tr.t_s >= 1.7 - 1e-9
        e = np.linalg.norm(tr.q - tr.q_ref, axis=1)[after]
        assert rm.values["position"][i] == pytest.approx(pos, abs=1e-4)
        assert rm.values["velocity"][i] == pytest.approx(vel, abs=1e-4)
        assert rm.values["error_bound"][i] == pytest.approx(1 - e.max() / (2 / 1000), abs=1e-3)
        assert rm.values["input"][i] == pytest.approx(1 - np.max(np.abs(tr.u)) / 25.0, abs=1e-6)


def test_step_check_takes_each_verdict_at_the_finest_step(ctx17):
    # two paths: the merged batch of the step check against a direct batch at half the default step
    from feasibility.verification import step_converged_batch

    sim = ctx17.simulator()
    Q0 = np.array([[0.9, -0.4], [-0.2, 1.1], [2.0, 2.0]])
    verdicts = lambda b: run_margins(b, ctx17.box, ctx17.gains, ctx17.t_final_s).passes()  # noqa: E731
    b, st = step_converged_batch(sim, Q0, np.zeros_like(Q0), ctx17.t_final_s, verdicts, halvings=1)
    assert st["levels"][1]["runs"] == 3
    direct = sim.run_batch(Q0, np.zeros_like(Q0), ctx17.t_final_s, dt_s=st["default_dt_s"] / 2)
    np.testing.assert_allclose(b.max_norm_x, direct.max_norm_x, rtol=1e-12)
    np.testing.assert_allclose(b.min_velocity_margin_rad_s, direct.min_velocity_margin_rad_s, rtol=1e-12)


def test_runs_stopped_before_T_have_null_metrics(ctx17):
    # a constant 60 N m on joint 1 exceeds |u1| <= 25 N m: the loop reaches the barrier within milliseconds
    r = verify_set(ctx17, ctx17.initial_set("ball", 0.3), samples=2, inside=0, step_halvings=1,
                   disturbance=[Disturbance.constant([60.0, 30.0])])
    assert r.passed == 0
    for run in r.runs:
        assert run["t_stop_s"] < 1.7 and not run["reached_T"]
        assert run["max_norm_x_after_T"] is None and run["max_norm_e_after_T_rad"] is None
        assert run["margins"]["epsilon"] is None and run["margins"]["barrier"] < 0
    assert r.achieved["tightest_epsilon_supported"] is None
    d = json.loads(json.dumps(r.to_dict(), default=lambda x: None))
    assert d["runs"][0]["max_norm_x_after_T"] is None


def test_validated_radius_matches_the_reference_speed_limit(ctx32):
    # for R2 the velocity box binds: the TBG reference from rest peaks at (k2/T)|e0_i| (eq. ptcuel_tbg_bounds),
    # so offsets beyond nu+ T / k2 = (pi/3)(3.2)(8/15) rad = 102.4 deg leave the box along the joint axes
    v = validated_set(ctx32, samples=8, falsify_evals=0, tol_deg=1.0, fresh_samples=8, beta=0.05, step_halvings=1)
    limit = math.degrees(NU_R2 * 3.2 / K2)
    assert abs(v.radius_deg - limit) < 2.0
    assert v.certificate is not None and v.certificate.failures == 0
    assert v.certificate.failure_probability_bound == pytest.approx(1 - 0.05 ** (1 / 8), rel=1e-12)
    assert v.closed_loop_runs >= 8 * len(v.bisection)


def test_star_radii_follow_the_per_joint_speed_limit(ctx32):
    # the per-joint limit |e0_i| <= nu+ T / k2 (eq. ptcuel_tbg_bounds) gives 102.4 deg along a joint axis and
    # 102.4 sqrt 2 = 144.8 deg along the diagonal (inside the box's diagonal exit, 120 sqrt 2 = 169.7 deg)
    from feasibility.verification import star_radii

    limit = math.degrees(NU_R2 * 3.2 / K2)
    radii, runs = star_radii(ctx32, np.array([[1.0, 0.0], [1.0, 1.0]]), tol_deg=0.5, step_halvings=1)
    np.testing.assert_allclose(np.degrees(radii), [limit, limit * math.sqrt(2)], atol=2.0)
    assert runs >= 2


def test_outcome_map_classes_the_grid(ctx32):
    from feasibility.verification.outcome_map import outcome_map

    om = outcome_map(ctx32, points=5, step_halvings=1)
    assert om.outcome.shape == (5, 5) and sum(om.counts.values()) == 25
    # grid -120, -60, 0, 60, 120 deg: at 60 deg the reference needs (15/8)(pi/3)/3.2 = 0.61 rad/s < nu+ = 1.05,
    # at 120 deg 1.23 rad/s > nu+ (eq. ptcuel_tbg_bounds)
    assert np.all(om.outcome[1:4, 1:4] == "pass")
    edge = np.concatenate([om.outcome[0], om.outcome[-1], om.outcome[:, 0], om.outcome[:, -1]])
    assert np.all(np.isin(edge, ["velocity", "position"]))


def test_smallest_T_for_an_offset_respects_the_speed_limit():
    # from rest the reference peaks at (k2/T)|e0_i| (eq. ptcuel_tbg_bounds): a 30 deg offset along joint 1
    # needs T >= k2 (pi/6) / nu+ = 0.9375 s to stay in the velocity box, whatever the tracking error adds
    from feasibility.verification import smallest_T_for_offset

    from feasibility.paper.boxes import box_for
    from feasibility.robot import Robot

    paper = dict(box=box_for(Robot.from_name("r2")), gains=paper_gains("r2", 1.0))
    r = smallest_T_for_offset("r2", math.radians(30), 0.5, 1.7, tol_s=0.2, samples=4, falsify_evals=0,
                              step_halvings=1, margin_s=0.5, context_kwargs=paper)
    assert r["T_s"] is not None and K2 * (math.pi / 6) / NU_R2 - 0.2 <= r["T_s"] <= 1.7
    assert r["bracket_s"][1] - r["bracket_s"][0] <= 0.2 + 1e-12


def test_certificate_bound_follows_the_rule_of_three():
    # with beta = e^-3 the bound is ~ 3/M for large M (Hanley & Lippman-Hand, JAMA 1983)
    assert certificate_bound(1000, math.exp(-3)) == pytest.approx(3 / 1000, rel=2e-3)
    with pytest.raises(ValueError, match="beta"):
        certificate_bound(10, 1.0)


def test_dbar_models_stay_within_the_bound():
    models = dbar_models(5.0, 2, 1.7, np.array([1.0, -1.0]), seed=4)
    t = np.linspace(0, 5, 2001)
    for m in models:
        d = np.array([m.continuous(tt) for tt in t]) + (m.held_values(t.size) if m.has_random_part else 0)
        assert np.max(np.linalg.norm(d, axis=1)) <= 5.0 + 1e-9
    assert np.linalg.norm(models[0].constant_Nm) == pytest.approx(5.0)


def test_worst_constant_direction_opposes_gravity_at_the_set_point(ctx17):
    # R2 gravity at q = 0 from the closed form of Cao, Cao & Song (shared/reference/r2-cao-model.md)
    m1, m2, l1, l2, grav = 2.0, 0.85, 0.35, 0.31, 9.8
    G = np.array([(m1 * l1 + m2 * l1) * grav + m2 * l2 * grav, m2 * l2 * grav])
    np.testing.assert_allclose(worst_constant_direction(ctx17.dyn, np.zeros(2)), -G / np.linalg.norm(G), rtol=1e-9)


def test_ball_is_cut_by_the_position_box(ctx17):
    box = ctx17.box
    lo, hi = -np.ones(2) * 2, np.ones(2) * 2
    # q* = 0, direction (1, 1)/sqrt 2 leaves [-2, 2]^2 at t = 2 sqrt 2
    assert box_exit(np.zeros(2), np.array([1.0, 1.0]) / math.sqrt(2), lo, hi) == pytest.approx(2 * math.sqrt(2))
    # paper Sec. V-D box: |q_i| <= 2 pi/3 = 120 deg; a 150 deg ball is cut along the axes, not along the diagonal
    # (the diagonal leaves the box at 120 sqrt 2 = 170 deg)
    s = InitialSet.ball(math.radians(150), np.zeros(2), box)
    assert s.radius_along([1.0, 0.0]) == pytest.approx(2 * math.pi / 3)
    assert s.radius_along([1.0, 1.0]) == pytest.approx(math.radians(150))
    assert s.radius_rad == pytest.approx(2 * math.pi / 3)


def test_reference_demand_matches_the_closed_forms(ctx17):
    # speed: max_t |h1_dot| = k2/T = 15/(8T) at t = T/2 (eq. ptcuel_tbg_bounds); torque at t0 with q_dot(t0) = 0
    # is the gravity G(q0), here from the R2 closed form of Cao, Cao & Song (shared/reference/r2-cao-model.md)
    box = ctx17.box
    Q0 = np.array([[0.9, -0.4], [-0.2, 1.1]])
    d = reference_demand(ctx17.dyn, box, np.zeros(2), Q0, np.zeros_like(Q0), 1.7, samples=201)
    np.testing.assert_allclose(d.speed_ratio, K2 * np.max(np.abs(Q0), axis=1) / 1.7 / NU_R2, rtol=1e-12)
    m1, m2, l1, l2, grav = 2.0, 0.85, 0.35, 0.31, 9.8
    G = np.stack([(m1 * l1 + m2 * l1) * grav * np.cos(Q0[:, 0]) + m2 * l2 * grav * np.cos(Q0.sum(axis=1)),
                  m2 * l2 * grav * np.cos(Q0.sum(axis=1))], axis=1)
    ratio = np.max(np.where(G >= 0, G / box.u_max, G / box.u_min), axis=1)
    np.testing.assert_allclose(d.gravity_ratio_t0, ratio, rtol=1e-9)
    assert np.all(d.torque_ratio >= d.gravity_ratio_t0 - 1e-12)


def test_gains_start_from_the_papers_and_take_changes():
    # paper Sec. V-B: iiwa14 Kp = diag(1600, 8000, ...), varpi = 25
    g = make_gains(2.5, paper_gains("iiwa14", 1.0), varpi=10.0)
    assert g.varpi == 10.0 and g.T_s == 2.5 and g.Kp[1] == 8000.0
    assert paper_gains("my-arm", 1.0) is None
    with pytest.raises(InputError, match="Kp, varrho, varpi"):
        make_gains(2.5)


# ---------------------------------------------------------------------------
# the CLI: the stable JSON interface and the exit status
# ---------------------------------------------------------------------------


def test_cli_validated_json_interface(capsys):
    rc = main(["--robot", "r2", "--T", "3.2", "--set", "validated", "--samples", "4", "--falsify", "12",
               "--tol-deg", "8", "--fresh-samples", "5", "--margin", "0.5", "--step-halvings", "1", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert d["set"]["name"] == "validated" and isinstance(d["set"]["radius_deg"], float)
    for key in ("samples", "passed", "failed", "disturbance", "falsification", "certificate"):
        assert key in d
    for key in ("evals", "worst_margin", "worst_state", "failing_margin"):
        assert key in d["falsification"]
    c = d["certificate"]
    assert c["fresh_samples"] == 5 and c["beta"] == 0.01 and d["samples"] == 5
    if d["failed"] == 0:
        assert c["failure_probability_bound"] == pytest.approx(1 - 0.01 ** (1 / 5), rel=1e-12)
    assert rc == (0 if d["failed"] == 0 and c["failure_probability_bound"] is not None else 1)
    assert d["disturbance"]["name"] == "none"


def test_cli_validated_set_without_a_passing_radius_says_so(capsys):
    # R2 at T = 1.7 s under d_bar: 72/200 runs pass even at 0.33 deg (reports/verification/table.md), so with a
    # coarse bisection no radius passes; the result names the robot and the smallest radius tried
    argv = ["--robot", "r2", "--T", "1.7", "--set", "validated", "--disturbance", "dbar", "--samples", "4",
            "--falsify", "0", "--tol-deg", "20", "--margin", "0.5", "--step-halvings", "1", "--fresh-samples", "4"]
    assert main(argv) == 1
    first = capsys.readouterr().out.splitlines()[0]
    assert "no radius passed (the smallest tried" in first and "0 of 0" not in first
    assert main([*argv, "--json"]) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["robot"] == "r2" and d["T_s"] == 1.7 and d["certificate"] is None and d["samples"] == 0


def test_cli_exit_status_follows_the_runs(capsys):
    # the printed set at T = 1.7 s fails the velocity box (see above): exit 1; a 10 deg ball at T = 3.2 s
    # asks the reference for at most (15/8)(0.175)/3.2 = 0.10 rad/s << nu+ = 1.05 rad/s: exit 0
    assert main(["--robot", "r2", "--T", "1.7", "--samples", "3", "--inside", "0", "--margin", "0.5"]) == 1
    out = capsys.readouterr().out
    assert "exit status 1" in out and "falsification: not run" in out
    assert main(["--robot", "r2", "--T", "3.2", "--radius-deg", "10", "--samples", "3", "--inside", "0",
                 "--margin", "0.5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["set"]["name"] == "ball" and d["set"]["radius_deg"] == pytest.approx(10.0)
    assert d["failed"] == 0 and d["falsification"]["evals"] == 0


def test_cli_paper_set_uses_the_printed_radius_and_d_bar(capsys):
    # Table II, R2, column 1: T = 1.7 s, radius 30 deg, d_bar = 20.0 N m
    main(["--robot", "r2", "--T", "1.7", "--set", "paper", "--disturbance", "dbar", "--samples", "3", "--inside", "0",
          "--margin", "0.5", "--step-halvings", "1", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert d["set"]["radius_deg"] == pytest.approx(30.0) and d["disturbance"]["d_bar_Nm"] == pytest.approx(20.0)
    assert "Table II" in d["set"]["source"]


def test_cli_out_is_whole_or_absent(tmp_path, capsys):
    from feasibility.cli import run_cli
    from feasibility.output import MANIFEST

    out = tmp_path / "v"
    argv = ["--robot", "r2", "--T", "3.2", "--radius-deg", "10", "--samples", "2", "--inside", "0", "--margin", "0.5",
            "--step-halvings", "0", "--out", str(out)]
    assert run_cli(main, argv) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted([MANIFEST, "result.json", "summary.txt", "errors_vs_offset.png"])
    assert json.loads((out / "result.json").read_text())["set"]["radius_deg"] == pytest.approx(10.0)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".partial")]  # no temporary folder left
    assert run_cli(main, argv) == 0  # its own folder may be replaced
    # a folder holding a file the command did not write is refused before any run, and left as it was
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.odt").write_text("keep")
    capsys.readouterr()
    assert run_cli(main, [*argv[:-1], str(mine)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "notes.odt" in err[0]
    assert sorted(p.name for p in mine.iterdir()) == ["notes.odt"]


@pytest.mark.parametrize("args, needle", [
    (["--robot", "r2"], "--T"),
    (["--robot", "r2", "--T", "-1"], "--T = -1"),
    (["--robot", "nope", "--T", "1"], "unknown robot"),
    (["--robot", "ur5e", "--T", "3", "--set", "paper"], "--set"),
    (["--robot", "r2", "--T", "2.0", "--set", "paper"], "--T"),
    (["--robot", "r2", "--T", "2.0", "--radius-deg", "-5"], "--radius-deg"),
    (["--robot", "r2", "--T", "2.0", "--d-bar", "3"], "--d-bar"),
    (["--robot", "r2", "--T", "2.0", "--set", "validated", "--beta", "1.5"], "--beta"),
])
def test_verify_cli_bad_input_one_line(args, needle):
    proc = subprocess.run([sys.executable, "-m", "feasibility.verify", *args], capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and needle in errors[0]


@pytest.mark.parametrize("argv", [["--T", "1e9"], ["--T", "1.7", "--samples", "10000000"]])
def test_runaway_batches_are_refused_with_the_estimate(argv, capsys):
    # 220 runs of 1e9 s, or 1e7 runs: far beyond the 2e4 simulated seconds a batch may take without --allow-long
    from feasibility.cli import run_cli

    assert run_cli(main, ["--robot", "r2", *argv, "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "simulated seconds" in err[0] and "--allow-long" in err[0]
