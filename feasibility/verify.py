"""Command line: run the paper's scenarios and verify viable sets by simulation.

Usage::

    python -m feasibility.verify --list
    python -m feasibility.verify --scenario r2-sinusoid [--json] [--out DIR]
    python -m feasibility.verify --robot r2 --T 1.7 [--set formula|sound|paper|validated | --radius-deg R]
                                 [--disturbance none|dbar] [--samples 200] [--inside 20] [--falsify 40]
                                 [--executor local|dask] [--scheduler ADDRESS] [--workers N]
                                 [--store runs.sqlite] [--json] [--out DIR]

``--scenario`` simulates one of :data:`feasibility.paper.scenarios.SCENARIOS` and
prints its steady-state metrics beside the paper's with a verdict.
``--robot/--T`` samples initial states on the boundary (and inside) of a
set, tracks the set-point and checks Theorem 2's claims run by run (see
:mod:`feasibility.verification`). The exit status is 0 when every run passed
every check (and the falsification found nothing), 1 when any failed, 2 on
bad input. ``--out`` writes ``result.json``, ``summary.txt`` (the printed
summary) and a figure.

Every closed-loop batch (samples, step check, falsification, bisection,
fresh samples) runs as a campaign (:mod:`feasibility.verification.batches`):
on this machine's cores by default, on a dask cluster with ``--executor
dask``, each finished chunk recorded in ``--store`` if given. The same command
run again with the same store reads the finished batches back instead of
recomputing them; the result is bitwise the same.
"""

from __future__ import annotations

if __name__ == "__main__":  # an interrupt while the libraries below load: one line, not a traceback
    from feasibility._signals import quiet_until_main

    quiet_until_main()

import argparse
import json
import logging
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from ._json import to_jsonable
from .cli import add_robot_arguments
from .errors import InputError
from .output import OutputDir

log = logging.getLogger(__name__)


#: Files ``--out`` writes (an existing folder holding only these may be replaced).
_OUTPUT_FILES = ("*.json", "*.txt", "*.png", "*.csv", "*.md", "*.tex")


def _jsonable(x: Any) -> Any:
    return to_jsonable(x, nonfinite="null")


def _fmt(v: list[float]) -> str:
    return "[" + ", ".join(f"{x:.4g}" for x in v) + "]"


def _studies() -> dict[str, Any]:
    """Studies of several runs each (name -> module with ``run(name, t_final_s=)``), beside the scenarios."""
    from .paper import fr3_experiment

    return {name: fr3_experiment for name in fr3_experiment.experiment_names()}


def _study(args: argparse.Namespace, module: Any) -> int:
    res = module.run(args.scenario, t_final_s=args.t_final)
    d = _jsonable(res.to_dict())
    if args.out:
        with args.out_dir as od:
            out = od.tmp
            (out / f"{args.scenario}.json").write_text(json.dumps(d, indent=1))
            (out / f"{args.scenario}.txt").write_text(res.table_text() + "\n")
            res.plot().savefig(out / f"{args.scenario}.png", dpi=110)
    print(json.dumps(d, indent=1) if args.json else res.table_text())
    return 0


def _scenario(args: argparse.Namespace) -> int:
    from .paper.scenarios import SCENARIOS
    from .paper.scenarios import run as run_scenario

    from .paper import comparison

    if args.scenario in comparison.names():  # the comparison study's iiwa14-comparison replaces the ABF-only one
        res = comparison.run(args.scenario, t_final_s=args.t_final)
        if args.out:
            with args.out_dir as od:
                comparison.save(args.scenario, od.tmp, result=res)
        print(json.dumps(_jsonable(res.to_dict()), indent=1) if args.json else comparison.text(res), end="\n" if args.json else "")
        return 0
    studies = _studies()
    if args.scenario in studies:
        return _study(args, studies[args.scenario])
    if args.scenario not in SCENARIOS:
        known = sorted({*SCENARIOS, *studies, *comparison.names()})
        raise InputError("--scenario", args.scenario, f"unknown scenario; choose one of {', '.join(known)} (--list)")
    sr = run_scenario(args.scenario, t_final_s=args.t_final)
    d = sr.to_dict()
    if args.out:
        with args.out_dir as od:
            out = od.tmp
            (out / f"{args.scenario}.json").write_text(json.dumps(_jsonable(d), indent=1))
            fig = sr.result.plot("overview", title=f"{args.scenario}: {sr.verdict}")
            fig.savefig(out / f"{args.scenario}.png", dpi=110)
            if sr.reference_info.get("path"):
                _path_plot(sr, out / f"{args.scenario}-path.png")
    if args.json:
        print(json.dumps(_jsonable(d), indent=1))
        return 0
    print(f"scenario {d['scenario']} ({d['section']}), robot {d['robot']}, T = {d['T_s']} s, run {d['t_final_s']} s")
    print(f"completed: {d['completed']}, constraints satisfied: {d['constraints_satisfied']}")
    for ev in d["events"]:
        print(f"  event {ev['kind']}: first at t = {ev['t_s']:.4g} s, {ev['count']} steps, worst {ev['worst']:.4g}")
    for name, c in d["comparison"].items():
        print(f"  {name} (x{c['scale']:g}): ours {_fmt(c['ours_printed_units'])}  paper {_fmt(c['paper_printed_units'])}")
    if d["cartesian_pct"] is not None:
        print(f"  Cartesian max error [% of coordinate]: ours {_fmt(d['cartesian_pct'])}  paper {d['paper']['cartesian_pct']}")
    print(f"verdict: {d['verdict']}")
    for r in d["reasons"]:
        print(f"  - {r}")
    return 0


def _path_plot(sr, path_png: Path) -> None:
    import pinocchio as pin

    from controllers.plotting import plot_path

    from .robot import Robot

    robot = Robot.from_name(sr.scenario.robot)
    model, data = robot.model, robot.model.createData()
    fid = model.nframes - 1
    res = sr.result
    idx = slice(None, None, max(1, res.t_s.size // 4000))
    act, ref = [], []
    for q, qr in zip(res.q[idx], res.q_ref[idx]):
        pin.framesForwardKinematics(model, data, q)
        act.append(data.oMf[fid].translation.copy())
        pin.framesForwardKinematics(model, data, qr)
        ref.append(data.oMf[fid].translation.copy())
    p = sr.reference_info["path"]
    fig = plot_path(np.array(ref), np.array(act),
                    title=f"{sr.scenario.name}: tricuspid a = {p['size_m']} m, period {p['period_s']} s, start {np.round(p['start_m'], 3).tolist()} m")
    fig.savefig(path_png, dpi=110)


def _gains_overrides(args: argparse.Namespace) -> dict[str, Any]:
    over: dict[str, Any] = {}
    if args.Kp:
        over["Kp"] = args.Kp
    for k in ("varrho", "varpi", "gamma", "alpha"):
        if getattr(args, k) is not None:
            over[k] = getattr(args, k)
    return over


def _paper_row(robot_name: str, T_s: float):
    """The Table II column of ``robot_name`` at ``T_s`` (the printed radius and d_bar)."""
    from .paper import TABLE2

    if robot_name not in TABLE2:
        raise InputError("--set", "paper", f"Table II prints no radii for robot {robot_name!r} (only for "
                         f"{', '.join(TABLE2)}); use --radius-deg R for a ball of your choice")
    rows = TABLE2[robot_name].rows
    for row in rows:
        if abs(row.T_s.value - T_s) <= 1e-9:
            return row
    raise InputError("--T", T_s, f"Table II prints radii of {robot_name} at T = "
                     f"{', '.join(r.T_s.text for r in rows)} s only; use one of these or --radius-deg R")


#: Simulated seconds of one batch (runs x (T + margin)) above which a command asks for --allow-long:
#: about 7 min of a 7-joint arm on two cores at the measured ~20 ms per simulated second and run.
_LONG_BATCH_SIM_S = 2.0e4


def _check_cost(args: argparse.Namespace) -> None:
    if not (math.isfinite(args.T) and args.T > 0):
        raise InputError("--T", args.T, "give the prescribed time as a positive number of seconds, e.g. --T 1.7")
    if not (math.isfinite(args.margin) and args.margin > 0):
        raise InputError("--margin", args.margin, "give a positive simulated time after T [s], e.g. --margin 2")
    runs = args.samples + (args.inside or 0)
    sim_s = runs * (args.T + args.margin)
    if sim_s > _LONG_BATCH_SIM_S and not args.allow_long:
        raise InputError("--T/--samples", f"{runs} runs of {args.T + args.margin:g} s",
                         f"about {sim_s:.3g} simulated seconds per batch (a 7-joint arm takes ~20 ms per simulated "
                         f"second and run here, so roughly {sim_s * 0.02 / 60:.3g} min); lower --T, --margin or "
                         "--samples, or add --allow-long to run it")


def _check_counts(args: argparse.Namespace) -> None:
    for flag, v, low in (("--samples", args.samples, 1), ("--inside", args.inside, 0), ("--falsify", args.falsify, 0),
                         ("--fresh-samples", args.fresh_samples, 0), ("--directions", args.directions, 0),
                         ("--step-halvings", args.step_halvings, 0)):
        if v is not None and v < low:
            raise InputError(flag, v, f"give an integer >= {low}")
    if args.radius_deg is not None and not (math.isfinite(args.radius_deg) and args.radius_deg >= 0):
        raise InputError("--radius-deg", args.radius_deg, "give a finite, non-negative radius in degrees, e.g. 30")
    if args.radius_deg is not None and args.set not in (None, "ball"):
        raise InputError("--radius-deg", args.radius_deg, f"is a set of its own; drop --set {args.set}")
    if args.d_bar is not None and not (math.isfinite(args.d_bar) and args.d_bar >= 0):
        raise InputError("--d-bar", args.d_bar, "give a finite, non-negative disturbance bound [N m]")
    if args.d_bar is not None and args.disturbance != "dbar":
        raise InputError("--d-bar", args.d_bar, "only applies with --disturbance dbar")
    if not (0.0 < args.beta < 1.0):
        raise InputError("--beta", args.beta, "give a number strictly between 0 and 1, e.g. 0.01")
    if not (math.isfinite(args.tol_deg) and args.tol_deg > 0):
        raise InputError("--tol-deg", args.tol_deg, "give a positive bisection tolerance [deg], e.g. 0.5")


_NO_FALSIFICATION = {"evals": 0, "worst_margin": None, "worst_state": None, "failing_margin": None,
                     "violates": None, "method": "not run (--falsify 0)"}


def _verify(args: argparse.Namespace) -> int:
    from .campaign.cli import campaigns_from_args

    # bad flags and a bad store path fail before the long part; --json: no bar, progress lines on stderr
    with campaigns_from_args(args, json_output=args.json) as campaigns:
        return _verify_on(args, campaigns)


def _verify_on(args: argparse.Namespace, campaigns: Any) -> int:
    from .cli import load_config, robot_and_box
    from .verification import VerificationContext, validated_set, verify_set

    if args.reference_speed:
        if args.set not in (None, "sound"):
            raise InputError("--reference-speed", True, f"selects --set sound; drop --set {args.set}")
        args.set = "sound"
    _check_counts(args)
    _check_cost(args)
    name = "ball" if args.radius_deg is not None else (args.set or "formula")
    robot, box = robot_and_box(args, load_config(args.config))
    args.robot = robot.name
    row = _paper_row(robot.name if robot.is_builtin else f"{robot.name} (URDF)", args.T) if name == "paper" else None
    from .paper.setting import run_gains

    gains = run_gains(robot, args.T, **_gains_overrides(args))
    say = (lambda m: None) if args.json else (lambda m: print(f"... {m}", file=sys.stderr))
    ctx = VerificationContext.build(robot, args.T, box=box, gains=gains, margin_s=args.margin, progress=say)
    ctx = ctx.with_campaigns(campaigns)
    d_bar = args.d_bar
    if row is not None and d_bar is None and args.disturbance == "dbar":
        d_bar = row.d_bar_Nm.value  # the printed d_bar of that Table II column
    if name == "validated":
        falsify = 40 if args.falsify is None else args.falsify
        fresh = args.samples if args.fresh_samples is None else args.fresh_samples
        vset = validated_set(ctx, samples=args.samples, falsify_evals=falsify, seed=args.seed,
                             disturbance=args.disturbance, d_bar_Nm=d_bar, tol_deg=args.tol_deg, fresh_samples=fresh,
                             beta=args.beta, directions=args.directions, step_halvings=args.step_halvings,
                             progress=say)
        d = _validated_dict(vset, robot.name, args.T)
        res = vset.final
        ok = res is not None and res.all_passed and vset.certificate is not None \
            and vset.certificate.failure_probability_bound is not None
    else:
        if name == "ball":
            s = ctx.initial_set("ball", math.radians(args.radius_deg))
        elif name == "paper":
            s = ctx.initial_set("paper", math.radians(row.radius_deg.value))
        else:
            s = ctx.initial_set(name)
        res = verify_set(ctx, s, samples=args.samples, inside=args.inside, seed=args.seed,
                         disturbance=args.disturbance, d_bar_Nm=d_bar, falsify_evals=args.falsify or 0,
                         step_halvings=args.step_halvings, progress=say)
        d = _jsonable(res.to_dict())
        if d["falsification"] is None:
            d["falsification"] = dict(_NO_FALSIFICATION)
        if row is not None:
            d["set"]["source"] = row.radius_deg.where
        ok = res.all_passed
    d["exit_status"] = 0 if ok else 1
    d["execution"] = campaigns.summary()
    text = _verification_text(args, d)
    if args.out:
        with args.out_dir as od:
            out = od.tmp
            (out / "result.json").write_text(json.dumps(d, indent=1))
            (out / "summary.txt").write_text(text + "\n")
            if res is not None:
                from controllers.plotting import plot_batch_errors

                fig = plot_batch_errors(res.batch, res.epsilon, np.array(ctx.q_star),
                                        title=f"{args.robot}, T = {args.T} s, set {d['set']['name']}: "
                                              f"{d['passed']}/{d['samples']} passed")
                fig.savefig(out / "errors_vs_offset.png", dpi=110)
    print(json.dumps(d, indent=1) if args.json else text)
    return 0 if ok else 1


def _validated_dict(v, robot_name: str, T_s: float) -> dict[str, Any]:
    """The stable JSON of a validated set: the fresh-sample verification plus the construction."""
    R = v.radius_rad
    passing = [h for h in v.bisection if h["passes"]]
    at_R = [h for h in passing if abs(math.radians(h["radius_deg"]) - R) < 1e-12]
    if v.final is not None:
        d = _jsonable(v.final.to_dict())
    else:
        last = min(v.bisection, key=lambda h: h["radius_deg"])
        d = {"robot": robot_name, "T_s": T_s, "samples": 0, "passed": 0, "failed": 0,
             "disturbance": {"name": v.disturbance, "d_bar_Nm": last["d_bar_Nm"]}, "runs": [], "failure_classes": {}}
    d["set"] = {"name": "validated", "radius_deg": math.degrees(R), "radius_rad": R,
                "description": "largest ball of offsets at rest (cut by the position box) that the bisection's "
                               "samples and falsification do not refute"}
    fz = at_R[0]["falsification"] if at_R else None
    d["falsification"] = _jsonable(fz) if fz else dict(_NO_FALSIFICATION)
    d["certificate"] = None if v.certificate is None else _jsonable(v.certificate.to_dict())
    d["validated"] = _jsonable({"bisection": [{k: x for k, x in h.items() if k != "falsification"}
                                              for h in v.bisection],
                                "closed_loop_runs": v.closed_loop_runs, "star": v.star, "settings": v.settings,
                                "wall_s": v.wall_s})
    return d


def _verification_text(args: argparse.Namespace, d: dict[str, Any]) -> str:
    def g(x: Any) -> str:
        return "n/a" if x is None else f"{x:.4g}"

    st = d["set"]
    dist = d.get("disturbance") or {}
    dtxt = "no disturbance" if dist.get("name") in (None, "none") else \
        f"disturbance {dist['name']} (d_bar = {g(dist.get('d_bar_Nm'))} N m)"
    tried = (d.get("validated") or {}).get("bisection") or []
    if st["name"] == "validated" and d["samples"] == 0 and tried:
        low = min(tried, key=lambda h: h["radius_deg"])
        lines = [f"{args.robot}, T = {args.T} s, set validated, {dtxt}: no radius passed (the smallest tried, "
                 f"{low['radius_deg']:.4g} deg: {low['passed']}/{low['passed'] + low['failed']} passed)"]
    else:
        lines = [f"{args.robot}, T = {args.T} s, set {st['name']} (radius {g(st['radius_deg'])} deg), {dtxt}: "
                 f"{d['passed']} of {d['samples']} runs passed every check"]
    if st.get("description"):
        lines.append(f"  set: {st['description']}")
    if dist.get("note"):
        lines.append(f"  note: {dist['note']}")
    for k, c in (d.get("checks") or {}).items():
        lines.append(f"  {k:21s} {c['passed']:5d}/{d['samples']}  smallest margin {g(c['smallest_margin']):>9s}  "
                     f"{c['definition']}")
    a = d.get("achieved")
    if a:
        lines.append(f"  epsilon (Theorem 2) = {d['epsilon']:.6g}; varpi/Kp_min = {d['e_bound_rad']:.4g} rad, "
                     f"varpi(1+Kp_max/Kp_min) = {d['edot_bound_rad_s']:.4g} rad/s")
        lines.append(f"  achieved ({a['runs_reaching_T']} runs reaching T): max ||e|| at T = "
                     f"{g(a['max_norm_e_at_T_rad'])} rad, after T = {g(a['max_norm_e_after_T_rad'])} rad; max ||e_dot|| "
                     f"after T = {g(a['max_norm_edot_after_T_rad_s'])} rad/s; tightest epsilon "
                     f"{g(a['tightest_epsilon_supported'])}")
    w = d.get("worst")
    if w:
        lines.append(f"  worst run #{w['index']} ({w['kind']}): smallest margin {g(w['smallest_margin'])} "
                     f"({w['smallest_margin_family']}), failed {w['failed_checks']}, stop {w['stop_reason']}, "
                     f"max_(t>=T) ||[e,e_dot]|| = {g(w['max_norm_x_after_T'])}, q0 = {_fmt(w['q0_rad'])}")
    steps = (d.get("settings") or {}).get("step_convergence")
    if steps:
        lv = ", ".join(f"{x['dt_s']:.4g} s ({x['runs']} runs"
                       + ("" if x["changed"] is None else f", {x['changed']} changed") + ")" for x in steps["levels"])
        lines.append(f"  step convergence: {lv}; verdicts taken at each run's finest step"
                     + (f"; still changing: {steps['unconverged_runs']}" if steps["unconverged_runs"] else ""))
    if d.get("failure_classes"):
        lines.append("  failure classes (cause: theory / bounds / implementation / not determined):")
        for nm, c in d["failure_classes"].items():
            lines.append(f"  - [{c['cause']}] {nm} ({c['runs']} runs: {c['boundary']} boundary, {c['inside']} inside): "
                         f"{c['statement']}")
    f = d["falsification"]
    if f.get("evals"):
        lines.append(f"  falsification ({f['evals']} runs, {f['method']}): worst margin {g(f['worst_margin'])} at a "
                     f"converged step, failing claim: {f['failing_margin'] or 'none'}; worst q0 = {_fmt(f['worst_state'])}"
                     + (f", constant disturbance {_fmt(f['worst_disturbance_Nm'])} N m"
                        if f.get("worst_disturbance_Nm") else ""))
    else:
        lines.append("  falsification: not run")
    if "validated" in d:
        v = d["validated"]
        lines.append(f"  validated radius {g(st['radius_deg'])} deg after {len(v['bisection'])} radii "
                     f"({v['closed_loop_runs']} closed-loop runs, {v['wall_s']:.1f} s):")
        for h in v["bisection"]:
            lines.append(f"    R = {h['radius_deg']:8.4g} deg: {h['passed']}/{h['passed'] + h['failed']} passed, "
                         f"falsification worst margin {g(h['falsification_worst_margin'])}"
                         f" ({h['falsification_failing_margin'] or 'no failure'}) -> "
                         f"{'pass' if h['passes'] else 'fail'}")
        c = d.get("certificate")
        lines.append(f"  certificate: {c['statement']}" if c else "  certificate: none (no radius passed)")
        if v.get("star"):
            r = v["star"]["radii_deg"]
            lines.append(f"  star-shaped set: {len(r)} directions, radii {min(r):.4g} to {max(r):.4g} deg")
    ex = d.get("execution")
    if ex:
        lines.append(f"  runs: {ex['computed']} computed, {ex['reused']} read from the store"
                     f" ({ex['store'] if ex['store'] not in (None, ':memory:') else 'no --store'}), "
                     f"{ex['batches']} batches on {ex['executor']}")
    lines.append(f"  exit status {d['exit_status']} ({'every run passed' if d['exit_status'] == 0 else 'failures'})")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m feasibility.verify``."""
    p = argparse.ArgumentParser(prog="python -m feasibility.verify", description=__doc__.split("\n\n")[0])
    p.add_argument("--list", action="store_true", help="list the scenarios")
    p.add_argument("--scenario", help="run one scenario")
    p.add_argument("--t-final", type=float, default=None, help="override a scenario's run length [s]")
    add_robot_arguments(p)
    p.add_argument("--T", type=float, help="prescribed time [s]")
    p.add_argument("--samples", type=int, default=200, help="boundary samples (default 200)")
    p.add_argument("--inside", type=int, default=20, help="samples inside the set (default 20)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--margin", type=float, default=2.0, help="simulated time after T [s] (default 2)")
    p.add_argument("--allow-long", action="store_true",
                   help="run a batch estimated far beyond this machine (more than 2e4 simulated seconds)")
    p.add_argument("--Kp", type=float, nargs="+", help="diagonal of Kp (default: the paper's gains of that robot)")
    p.add_argument("--varrho", type=float)
    p.add_argument("--varpi", type=float)
    p.add_argument("--gamma", type=float)
    p.add_argument("--alpha", type=float)
    p.add_argument("--set", choices=("formula", "sound", "paper", "validated"),
                   help="set of initial states: formula (Theorem 1 as printed, default), sound (with the toolkit's "
                        "reference-speed rows), paper (the ball of the radius printed in Table II), validated (the "
                        "largest ball simulation does not refute)")
    p.add_argument("--radius-deg", type=float, help="verify the ball ||q0 - q*|| <= R [deg] at rest instead of a named set")
    p.add_argument("--disturbance", choices=("none", "dbar"), default="none",
                   help="none (default) or dbar: constant, sinusoidal and held uniform disturbances of norm up to the "
                        "set's d_bar")
    p.add_argument("--d-bar", type=float, help="d_bar [N m] for --disturbance dbar (default Theorem 1's for the set; "
                                               "the printed value for --set paper)")
    p.add_argument("--falsify", type=int, default=None,
                   help="runs of the falsification search (default 0: off; 40 per radius for --set validated)")
    p.add_argument("--fresh-samples", type=int, help="fresh boundary samples of the certificate (default --samples)")
    p.add_argument("--beta", type=float, default=0.01, help="confidence parameter of the certificate (default 0.01)")
    p.add_argument("--tol-deg", type=float, default=0.5, help="bisection tolerance of --set validated [deg] (default 0.5)")
    p.add_argument("--directions", type=int, default=0,
                   help="also bisect along this many seeded directions (star-shaped validated set; default 0)")
    p.add_argument("--reference-speed", action="store_true", help="the same as --set sound")
    p.add_argument("--step-halvings", type=int, default=3,
                   help="largest number of step halvings of the step-convergence check (default 3; 0: off)")
    from .campaign.cli import add_executor_arguments

    add_executor_arguments(p.add_argument_group("where the runs go (see python -m feasibility.campaign)"))
    p.add_argument("--json", action="store_true", help="print JSON")
    p.add_argument("--out", help="directory for result.json and plots")
    args = p.parse_args(argv)
    # a folder that cannot be written is found before any work; the files appear all at once or not at all
    args.out_dir = OutputDir(args.out, flag="--out", owned_patterns=_OUTPUT_FILES) if args.out else None
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    if args.list:
        from .paper.scenarios import SCENARIOS

        for name, s in SCENARIOS.items():
            print(f"{name:30s} {s.robot:8s} T = {s.T_s:g} s, {s.t_final_s:g} s run; {s.section}")
        for name, module in _studies().items():
            print(f"{name:30s} {module.__name__.rsplit('.', 1)[-1]} (a study of several runs)")
        from .paper.comparison import names as comparison_names

        for name in comparison_names():
            if name not in SCENARIOS:
                print(f"{name:30s} comparison study (Sec. V-D)")
        return 0
    if args.scenario:
        return _scenario(args)
    if args.robot or args.urdf or args.config:
        if args.T is None:
            raise InputError("--T", None, "verifying a viable set needs a prescribed time, e.g. --T 1.7")
        return _verify(args)
    p.print_help()
    return 2


if __name__ == "__main__":
    from .cli import run_cli

    sys.exit(run_cli(main))
