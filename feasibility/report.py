"""The feasibility report: what the theory guarantees for a robot, a box and T.

``python -m feasibility.report --robot iiwa14`` (or ``--urdf PATH``) prints the
robot, the box, the dynamics bounds, :math:`u^*`, :math:`\\nu^+`, the
:math:`\\sigma` range, :math:`T^*` (Lemma 1) and, per prescribed time, the
viable radius, :math:`u_{\\min}` and :math:`\\bar d` (Theorem 1). For one of
the paper's built-in robots the paper audit is attached as its own section:
Table II beside the printed numbers with a verdict per number, the header
check, the gains behind :math:`\\epsilon` and the inconsistencies found on
the way (:mod:`feasibility.paper.audit`).

This module assembles and formats; the maths lives in
:mod:`feasibility.bounds`, :mod:`feasibility.conditions` and
:mod:`feasibility.viable_set`, the figures in :mod:`feasibility.plotting`.
"""

from __future__ import annotations

if __name__ == "__main__":  # an interrupt while the libraries below load: one line, not a traceback
    from feasibility._signals import quiet_until_main

    quiet_until_main()

import argparse
import contextlib
import csv
import io
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from . import conditions, plotting
from .diagnosis import Diagnosis, diagnose, scaled_box
from .bounds import BoundSettings, DynamicsBounds, compute_bounds, format_bounds
from .box import ConstraintBox
from .certified import TARGET_GAPS, CertifySettings, certify_bounds
from .cli import add_robot_arguments, dump_json, load_config, progress_printer, robot_and_box, run_cli
from .dynamics import Dynamics
from .errors import FeasibilityError, InfeasibleError, InputError
from .output import MANIFEST, OutputDir
from .paper.audit import PaperAudit, paper_audit, table2_times
from .paper.boxes import box_for
from .paper import fr3_experiment
from .paper.gains import paper_gains
from .problem import FeasibilityProblem
from .verification import VerificationContext, verify_set
from .robot import BUILTIN_ROBOTS, Robot
from .viable_set import ViableSet

__all__ = ["FeasibilityReport", "TPoint", "build_report", "render", "write_outputs", "main"]

FORMATS = ("text", "markdown", "json", "latex", "csv")

# Table II's quantities and their labels in text/markdown and in LaTeX.
_TABLE2_LABELS = {"radius_deg": "radius [deg]", "u_min_Nm": "u_min [N m]", "d_bar_Nm": "d̄ [N m]"}
_TABLE2_LATEX = {"radius_deg": "radius [deg]", "u_min_Nm": "$u_{\\min}$ [N m]", "d_bar_Nm": "$\\bar d$ [N m]"}
# Columns of the per-T table of every report (Theorem 1, the formulas as printed, and the sound reading).
_THEOREM1_LABELS = {"radius_deg": "radius [deg]", "u_min_Nm": "u_min [N m]", "d_bar_Nm": "d̄ [N m]",
                    "radius_sound_deg": "radius, sound [deg]", "u_min_sound_Nm": "u_min, sound [N m]",
                    "d_bar_sound_Nm": "d̄, sound [N m]"}

# What --out writes (an existing folder holding only these may be replaced).
_OUTPUT_FILES = ("report.md", "report.json", "table2.csv", "table2.tex", "*.png", MANIFEST)

_NO_GAINS = "no controller gains were given, so epsilon = 0 (the most conservative T*); give --epsilon to use yours"


@dataclass(frozen=True)
class TPoint:
    """Theorem 1 at one prescribed time (printed-formula reading), or why it fails.

    Attributes
    ----------
    T_s
        Prescribed time [s].
    theorem1
        The result, or ``None`` when the conditions fail.
    radius
        Largest :math:`\\|q(t_0) - q^*\\|` with :math:`\\dot q(t_0) = 0`, or ``None``.
    error
        The failed condition's message (what would make it feasible), or ``None``.
    sound
        The same quantities under the toolkit's sound reading (the TBG reference's speed
        kept inside the velocity box, :meth:`feasibility.viable_set.ViableSet.build` with
        ``reference_speed=True``): ``radius_deg``, ``u_min_Nm``, ``d_bar_Nm``, ``limited_by``.
    """

    T_s: float
    theorem1: conditions.Theorem1Result | None
    radius: conditions.RadiusResult | None
    error: str | None = None
    sound: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        out: dict[str, Any] = {"T_s": self.T_s, "feasible": self.error is None, "error": self.error}
        if self.theorem1 is not None:
            t = self.theorem1
            out.update(sigma=t.sigma, sigma_range=[t.sigma_range.lower, t.sigma_range.upper], eta_Nm=t.eta,
                       rhs_rad_s2=t.rhs, e_dd_max=t.e_dd_max, u_min_Nm=t.u_min, d_bar_Nm=t.d_bar)
        if self.radius is not None:
            out.update(radius_deg=math.degrees(self.radius.radius_rad), radius_limited_by=self.radius.limited_by)
        out["sound_reading"] = self.sound
        return out


@dataclass(frozen=True)
class FeasibilityReport:
    """Everything the report shows, computed once; :func:`render` formats it.

    Attributes
    ----------
    robot
        The robot.
    box
        The constraint box.
    bounds
        The dynamics bounds.
    system
        The bound values the conditions use.
    T_values
        Prescribed times of the table [s].
    sigma_choice
        Where in :math:`[\\underline\\sigma, \\bar\\sigma)` :math:`\\sigma` is taken.
    u_star, nu_plus
        :math:`u^*` [N m] and :math:`\\nu^+` [rad/s].
    lemma
        Lemma 1 (:math:`T^*`) with the :math:`\\epsilon` of ``gains``.
    lemma_error
        Why Lemma 1 could not be evaluated, or ``None``.
    gains
        Where :math:`\\epsilon` comes from: ``{"name", "epsilon", ...}`` (``name`` is
        ``None`` when no gains were given and :math:`\\epsilon = 0`, ``"user"`` for a given value).
    ultimate
        Theorem 2's bounds for the gains behind :math:`\\epsilon`, or ``None``.
    points
        Theorem 1 at each T.
    sweep
        T grid [s] and radius [deg], :math:`u_{\\min}`, :math:`\\bar d` [N m] along it (``None`` where infeasible).
    audit
        The paper audit (:class:`~feasibility.paper.audit.PaperAudit`) for one of the
        paper's robots, else ``None``.
    certified
        Certified bound enclosures and the quantities from their upper ends, when asked for.
    timings
        Seconds per stage.
    compensated
        For the paper's FR3: Theorem 1 for its experiment's gravity-compensated plant
        (:func:`feasibility.paper.fr3_experiment.compensated_feasibility`), else ``None``.
    simulated
        Closed-loop runs from the boundary of each set shown (``--simulate N``):
        ``{"how": ..., "rows": [{"T_s", "set", "radius_deg", "passed", "samples"}]}``, or ``None``.
    diagnosis
        Whether some prescribed time gives a nonempty set, from which :math:`T`
        on, and the levers that would fill an empty one
        (:func:`feasibility.diagnosis.diagnose`).
    """

    robot: Robot
    box: ConstraintBox
    bounds: DynamicsBounds
    system: conditions.SystemBounds
    T_values: tuple[float, ...]
    sigma_choice: str
    u_star: float
    nu_plus: float
    lemma: conditions.Lemma1Result | None
    lemma_error: str | None
    gains: dict[str, Any] | None
    ultimate: conditions.UltimateBound | None
    points: tuple[TPoint, ...]
    sweep: dict[str, list[float | None]]
    audit: PaperAudit | None = None
    certified: dict[str, Any] | None = None
    timings: dict[str, float] = field(default_factory=dict)
    diagnosis: Diagnosis | None = None
    simulated: dict[str, Any] | None = None
    compensated: Any = None

    @property
    def has_paper_table(self) -> bool:
        """Whether the paper audit holds a printed Table II column for this robot."""
        return self.audit is not None and self.audit.has_table

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``--format json``."""
        bounds = self.bounds.to_dict()
        out: dict[str, Any] = {
            "robot": self.robot.name,
            "urdf": str(self.robot.urdf_path),
            "box": bounds["box"],
            "bounds": bounds["bounds"],
            "u_star": self.u_star,
            "nu_plus": self.nu_plus,
            "sigma_choice": self.sigma_choice,
            "sigma_range": [
                {"T_s": p.T_s, "lower": p.theorem1.sigma_range.lower, "upper": p.theorem1.sigma_range.upper}
                if p.theorem1 is not None else {"T_s": p.T_s, "error": p.error}
                for p in self.points
            ],
            "T_star": None if self.lemma is None else self.lemma.T_star_s,
            "T_sufficient": None if self.lemma is None else self.lemma.T_sufficient_s,
            "lemma1": None if self.lemma is None else _lemma_dict(self.lemma),
            "lemma1_error": self.lemma_error,
            "gains": self.gains,
            "theorem2": None if self.ultimate is None else _dataclass_dict(self.ultimate),
            "theorem1": [p.to_dict() for p in self.points],
        }
        a = self.audit
        if a is not None:
            out["table2"] = [dict(row.to_dict(), sound_reading=p.sound) for row, p in zip(a.rows, self.points)]
        out["sweep"] = self.sweep
        if a is not None:
            out["inconsistencies"] = list(a.inconsistencies)
        out["timings_s"] = self.timings
        if a is not None and a.header is not None:
            out["table2_header"] = a.header.to_dict()
        if self.certified is not None:
            out["certified"] = self.certified
        if self.simulated is not None:
            out["simulated"] = self.simulated
        if self.compensated is not None:
            out["gravity_compensated"] = self.compensated.to_dict()
        if self.diagnosis is not None:
            d = self.diagnosis
            out["diagnosis"] = {
                "feasible_for_some_T": d.feasible_for_some_T, "T_min_s": d.T_min_s, "u_needed_Nm": d.u_needed_Nm,
                "sigma_limit": d.sigma_limit, "sigma_upper": d.sigma_upper, "failing": d.failing,
                "levers": [dict(_dataclass_dict(lv), command=_lever_command(self, lv)) for lv in d.levers],
            }
        return out


def _dataclass_dict(obj: Any) -> dict[str, Any]:
    out = {}
    for name in obj.__dataclass_fields__:
        value = getattr(obj, name)
        if isinstance(value, np.ndarray):
            value = value.tolist()
        out[name] = value
    return out


def _lemma_dict(lemma: conditions.Lemma1Result) -> dict[str, Any]:
    return _dataclass_dict(lemma)


def _check_T_values(T_values: Sequence[Any]) -> tuple[float, ...]:
    out = []
    for T in T_values:
        try:
            value = float(T)
        except (TypeError, ValueError):
            raise InputError("--T", T, "prescribed times must be numbers in seconds, e.g. --T 2.5 3.7") from None
        if not math.isfinite(value) or value <= 0:
            raise InputError("--T", T, "a prescribed time must be a positive finite number of seconds")
        out.append(value)
    if not out:
        raise InputError("--T", list(T_values), "give at least one prescribed time")
    return tuple(out)


def default_T_values(robot: Robot, diagnosis: Diagnosis) -> tuple[float, ...]:
    """Table II's times for the built-in R2 and iiwa14; otherwise a sweep from the smallest feasible T.

    The sweep starts 1 % above the infimum :math:`T_{\\min}` of the prescribed
    times with a nonempty set (:func:`feasibility.diagnosis.diagnose`), rounded
    up to the millisecond, and takes 1, 1.5, 2 and 3 times that. Empty when no
    prescribed time gives a nonempty set.

    Parameters
    ----------
    robot
        The robot.
    diagnosis
        The diagnosis of the report's problem.
    """
    printed = table2_times(robot)
    if printed is not None:
        return printed
    if diagnosis.T_min_s is None:
        return ()
    T0 = max(1.01 * diagnosis.T_min_s, 1e-3)
    return tuple(math.ceil(T0 * f * 1000.0) / 1000.0 for f in (1.0, 1.5, 2.0, 3.0))


def _theorem1_at(problem: FeasibilityProblem, T: float, sigma: Any) -> TPoint:
    try:
        t1 = problem.theorem1(T, sigma=sigma, qdot0_zero=True)
        radius = problem.largest_offset(T, sigma=sigma)
    except InfeasibleError as exc:
        return TPoint(T, None, None, str(exc))
    vs = ViableSet.from_problem(problem, T, sigma=sigma, reference_speed=True)
    r = vs.radius()
    u_min = conditions.min_control_authority(problem.bounds, vs.eta, vs.e_dd_max(qdot0_zero=True))
    sound = {"radius_deg": math.degrees(r.radius_rad), "limited_by": r.limited_by, "u_min_Nm": u_min,
             "d_bar_Nm": conditions.max_disturbance(vs.u_star, u_min),
             "how": "S of eq. ptcuel_analytical_viable_set plus (k2/T)|q_i - q*_i| + |qdot_i| <= nu_i; "
                    "u_min = eta + M_max max(e_dd) over that set at rest; d_bar = u* - u_min"}
    return TPoint(T, t1, radius, sound=sound)


def _sweep(problem: FeasibilityProblem, T_values: Sequence[float], sigma: Any,
           n: int = 41) -> dict[str, list[float | None]]:
    if not T_values:
        return {"T_s": [], "radius_deg": [], "u_min_Nm": [], "d_bar_Nm": [], "radius_sound_deg": []}
    T_lo, T_hi = 0.5 * min(T_values), 1.5 * max(T_values)
    grid = np.linspace(T_lo, T_hi, n)
    radius, u_min, d_bar, sound = [], [], [], []
    for T in grid:
        p = _theorem1_at(problem, float(T), sigma)
        radius.append(None if p.radius is None else math.degrees(p.radius.radius_rad))
        sound.append(None if p.sound is None else p.sound["radius_deg"])
        u_min.append(None if p.theorem1 is None else p.theorem1.u_min)
        d_bar.append(None if p.theorem1 is None else p.theorem1.d_bar)
    return {"T_s": [float(t) for t in grid], "radius_deg": radius, "u_min_Nm": u_min, "d_bar_Nm": d_bar,
            "radius_sound_deg": sound}


def build_report(
    robot: Robot,
    box: ConstraintBox | None = None,
    T_values: Sequence[Any] | None = None,
    *,
    sigma: str = "lower",
    bound_settings: BoundSettings | None = None,
    epsilon: float | None = None,
    certified: bool = False,
    budget_s: float = 60.0,
    processes: int = 1,
    simulate: int = 0,
    controller_gains: Any = None,
    progress: Callable[[str], None] | None = None,
    campaigns: Any = None,
) -> FeasibilityReport:
    """Compute every quantity of the report.

    Parameters
    ----------
    robot
        The robot.
    box
        Constraint box; when ``None``, the paper's default box of one of the paper's
        built-in robots, else the description's limits.
    T_values
        Prescribed times [s]; Table II's times (built-in R2, iiwa14) or a sweep when ``None``.
    sigma
        Where :math:`\\sigma` is taken in its range: ``"lower"`` (the printed choice
        :math:`\\underline\\sigma`, default), ``"mid"`` or a number.
    bound_settings
        Settings of the bound search.
    epsilon
        :math:`\\epsilon` of Lemma 1 / Theorem 2; by default from the paper's gains for
        one of the paper's robots, else 0 (the most conservative T*).
    certified
        Also compute certified enclosures of the bounds and Theorem 1 from their upper ends.
    budget_s
        Time budget per certified bound [s].
    processes
        Processes that bound the boxes of each certified search (forked; the
        same result as one, :attr:`feasibility.certified.CertifySettings.processes`).
    simulate
        Boundary samples per set and prescribed time for the simulated check of
        each set the report shows (0: none). Needs controller ``gains``; for the
        paper's robots the paper's gains by default.
    controller_gains
        Controller gains (:class:`controllers.gains.ABFGains`) for ``simulate``.
    progress
        Callback for progress messages.
    campaigns
        :class:`feasibility.verification.batches.Campaigns` for the batches of
        ``simulate`` (executor, store); default in this process.
    """
    say = progress or (lambda msg: None)
    timings: dict[str, float] = {}
    box = box if box is not None else box_for(robot)
    start = time.perf_counter()
    say(f"loading dynamics of {robot.name}")
    dyn = Dynamics.load(robot)
    timings["dynamics"] = time.perf_counter() - start
    start = time.perf_counter()
    bounds = compute_bounds(dyn, box, bound_settings, progress=say)
    timings["bounds"] = time.perf_counter() - start
    system = conditions.SystemBounds.from_bounds(bounds, source="local optimisation (lower estimates)")
    problem = FeasibilityProblem.build(system, box)
    diagnosis = diagnose(problem)
    T_tuple = _check_T_values(T_values) if T_values is not None else default_T_values(robot, diagnosis)

    start = time.perf_counter()
    say("feasibility quantities (Lemma 1, Theorem 1, Theorem 2)")
    audit = paper_audit(robot, system, box, T_tuple, with_gains=epsilon is None)
    ultimate = None
    if audit is not None and audit.ultimate is not None:
        ultimate = audit.ultimate
        epsilon = ultimate.epsilon
        gains = audit.gains_dict()
    elif epsilon is None:
        epsilon = 0.0
        gains = {"name": None, "epsilon": 0.0, "where": _NO_GAINS}
    else:
        gains = {"name": "user", "epsilon": float(epsilon)}
    lemma, lemma_error = None, None
    try:
        lemma = problem.lemma1(epsilon)
    except FeasibilityError as exc:
        lemma_error = str(exc)
    points = tuple(_theorem1_at(problem, T, sigma) for T in T_tuple)
    sweep = _sweep(problem, T_tuple, sigma)
    timings["theory"] = time.perf_counter() - start

    compensated = None
    if audit is not None and robot.is_builtin and robot.name == "fr3":
        # the experiment's robot adds its own gravity compensation (Sec. V-C): Theorem 1 for that plant
        say("Theorem 1 for the gravity-compensated FR3 of the experiment")
        compensated = fr3_experiment.compensated_feasibility(T_s=4.0, plant_bounds=system)
    simulated = None
    if simulate:
        start = time.perf_counter()
        simulated = _simulated(robot, box, system, sigma, points, audit, simulate, controller_gains, say, campaigns)
        timings["simulated"] = time.perf_counter() - start
    cert = None
    if certified:
        start = time.perf_counter()
        cert = _certified_part(dyn, box, bounds, points, sigma, budget_s, processes, say)
        timings["certified"] = time.perf_counter() - start
    return FeasibilityReport(
        robot=robot, box=box, bounds=bounds, system=system, T_values=T_tuple, sigma_choice=str(sigma),
        u_star=problem.u_star, nu_plus=problem.nu_plus, lemma=lemma,
        lemma_error=lemma_error, gains=gains, ultimate=ultimate, points=points, sweep=sweep, audit=audit,
        certified=cert, timings=timings, diagnosis=diagnosis, simulated=simulated, compensated=compensated,
    )


def _simulated(robot: Robot, box: ConstraintBox, system: conditions.SystemBounds, sigma: str,
               points: Sequence[TPoint], audit: PaperAudit | None, samples: int, gains: Any,
               say: Callable[[str], None], campaigns: Any = None) -> dict[str, Any]:
    """Simulate the controller from ``samples`` boundary states of each set at each feasible T (on the report's bounds)."""
    base = gains if gains is not None else paper_gains(robot.name, 1.0) if robot.is_builtin else None
    how = (f"{samples} seeded boundary states per set (q̇(t0) = 0 for the balls), the controller simulated to T + 1 s "
           "with one step halving; 'passed' = every check of Theorem 2 and every box held (evidence, not proof)")
    if base is None:
        return {"how": how, "rows": [], "note": "no controller gains were given (give gains to simulate)"}
    printed = {row.T_s: row.paper.radius_deg.value for row in audit.rows if row.paper is not None} if audit else {}
    rows = []
    for p in points:
        if p.error is not None:
            continue
        say(f"simulating from the sets at T = {p.T_s:g} s")
        ctx = VerificationContext.build(robot, p.T_s, box=box, gains=base, margin_s=1.0, system=system,
                                        sigma=sigma).with_campaigns(campaigns)
        sets = [("formula", ctx.initial_set("formula")), ("sound", ctx.initial_set("sound"))]
        if p.T_s in printed:
            sets.append(("paper", ctx.initial_set("paper", math.radians(printed[p.T_s]))))
        for name, iset in sets:
            res = verify_set(ctx, iset, samples=samples, inside=0, seed=0, falsify_evals=0, step_halvings=1)
            rows.append({"T_s": p.T_s, "set": name, "passed": res.passed, "samples": res.samples})
    return {"how": how, "rows": rows}


def _certified_part(dyn: Dynamics, box: ConstraintBox, bounds: DynamicsBounds, base: Sequence[TPoint],
                    sigma: str, budget_s: float, processes: int, say: Callable[[str], None]) -> dict[str, Any]:
    say(f"certified enclosures (budget {budget_s:g} s per bound, {processes} process(es))")
    # each search stops at its bound's target gap (as `feasibility.bounds --certified` does)
    cert = certify_bounds(dyn, box, bounds, budget_s=budget_s, rel_gap=TARGET_GAPS, progress=say,
                          settings=CertifySettings(processes=processes))
    names = ("M_max", "M_min", "C_max", "G_max", "F_max")
    out: dict[str, Any] = {
        "bounds": {name: c.to_dict() for name, c in cert.items()},
        "all_certified": all(c.certified for c in cert.values()),
        "all_converged": all(cert[name].certified and cert[name].converged for name in names),
        "target_gaps": dict(TARGET_GAPS),
    }
    if not out["all_converged"]:
        missing = [f"{name} (gap {cert[name].gap:.2%})" for name in names
                   if not (cert[name].certified and cert[name].converged)]
        out["theorem1"] = []
        out["note"] = ("the theory on certified ends is offered only when every bound converges within the budget; "
                       f"not converged: {', '.join(missing)} (raise --budget-s)")
        return out
    # the proven ends: the top of each supremum's enclosure, the bottom of M_'s
    system = conditions.SystemBounds(**{name: cert[name].proven for name in names},
                                     source="certified enclosures (proven ends)")
    problem = FeasibilityProblem.build(system, box)
    points = [_theorem1_at(problem, b.T_s, sigma) for b in base]  # base: the report's points, sampled bounds
    moves = []
    for p, b in zip(points, base):
        row: dict[str, Any] = {"T_s": p.T_s}
        for key in ("radius_deg", "u_min_Nm", "d_bar_Nm"):
            new, old = p.to_dict().get(key), b.to_dict().get(key)
            row[key] = {"sampled": old, "certified": new,
                        "change": None if new is None or old is None else new - old}
        moves.append(row)
    out["theorem1"] = [p.to_dict() for p in points]
    out["moves"] = moves
    return out


# --- formatting -----------------------------------------------------------------------------

def _fmt(x: float | None, digits: int = 1) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


def _simulated_cell(simulated: dict[tuple[float, str], str], T_s: float, sets: Sequence[str]) -> str:
    """``formula 3/20, paper 20/20``: the simulated check of the named sets at ``T_s`` (``—`` if none ran)."""
    parts = [f"{name} {simulated[(T_s, name)]}" for name in sets if (T_s, name) in simulated]
    return ", ".join(parts) or "—"


def _table2_records(audit: PaperAudit) -> list[dict[str, Any]]:
    """Table II rows of the paper audit: toolkit value, printed value, difference and verdict per quantity."""
    records = []
    for row in audit.rows:
        d = row.to_dict()
        rec = {"T_s": d["T_s"]}
        for key in _TABLE2_LABELS:
            ours = d[key]
            theirs = (d.get("paper") or {}).get(key)
            rec[key] = ours
            rec[f"paper_{key}"] = theirs
            rec[f"diff_{key}"] = None if (ours is None or theirs is None) else ours - theirs
            rec[f"verdict_{key}"] = (d.get("verdict") or {}).get(key, "no paper value")
        records.append(rec)
    return records


def _theorem1_records(report: FeasibilityReport) -> list[dict[str, Any]]:
    """One record per prescribed time: Theorem 1 under the formulas as printed and under the sound reading."""
    records = []
    for p in report.points:
        snd = p.sound or {}
        records.append({
            "T_s": p.T_s,
            "radius_deg": None if p.radius is None else math.degrees(p.radius.radius_rad),
            "u_min_Nm": None if p.theorem1 is None else p.theorem1.u_min,
            "d_bar_Nm": None if p.theorem1 is None else p.theorem1.d_bar,
            "radius_sound_deg": snd.get("radius_deg"),
            "u_min_sound_Nm": snd.get("u_min_Nm"),
            "d_bar_sound_Nm": snd.get("d_bar_Nm"),
        })
    return records


def _robot_arguments(report: FeasibilityReport) -> list[str]:
    """The command-line words that select this report's robot and named box."""
    r = report.robot
    words = ["--robot", r.name] if r.is_builtin else ["--urdf", str(r.source_path or r.urdf_path)]
    if r.locked_joints:
        words += ["--lock-joints"] + [f"{name}={value:.6g}" for name, value in r.locked_joints]
    return words


def _values(flag: str, x: Any) -> str:
    # --flag=v1,v2,... (the = keeps argparse from reading a leading minus as an option); exact values,
    # so that a limit taken from the description is given back as it is
    return f"{flag}=" + ",".join(repr(float(v)) for v in x)


def _box_arguments(box: ConstraintBox) -> list[str]:
    """Every limit of ``box`` as command-line overrides, so that a command reproduces it whatever the base box."""
    return [_values(f"--{field.replace('_', '-')}", getattr(box, field))
            for field in ("theta_min", "theta_max", "nu_min", "nu_max", "u_min", "u_max")]


def _lever_command(report: FeasibilityReport, lever: Any) -> str | None:
    """A command line that applies one lever (torque and velocity scales, prescribed time), or ``None``."""
    base = ["python", "-m", "feasibility.report"] + _robot_arguments(report)
    if lever.name in ("torque", "velocity") and lever.factor is not None:
        return " ".join(base + _box_arguments(scaled_box(report.box, lever)))
    if lever.name == "prescribed time" and lever.threshold is not None:
        T = math.ceil(1.01 * lever.threshold * 1000.0) / 1000.0
        return " ".join(base + _box_arguments(report.box) + ["--T", f"{T:g}"])
    return None


def _diagnosis_lines(report: FeasibilityReport) -> list[str]:
    d = report.diagnosis
    if d is None:
        return []
    if d.feasible_for_some_T:
        lines = [f"S(T;u*) is nonempty for every prescribed time T > {d.T_min_s:.4g} s: from there on "
                 f"σ_ < σ̄ = {d.sigma_upper:.4g} 1/s (σ_ falls to {d.sigma_limit:.4g} 1/s as T grows)."]
        bad = [p.T_s for p in report.points if p.error is not None]
        if bad:
            lines.append(f"Infeasible among the times asked for: {', '.join(f'{T:g}' for T in bad)} s; "
                         f"for example: {_lever_command(report, d.lever('prescribed time'))}")
        return lines
    lines = [f"S(T;u*) is empty for every prescribed time: {d.failing}.",
             "Each change below alone, the rest of the box kept, would make it nonempty for large T "
             "(computed from Theorem 1 with the bounds above; 1 % past each threshold in the command):"]
    for lv in d.levers:
        cmd = _lever_command(report, lv)
        lines.append(f"- {lv.name}: {lv.statement}" + ("" if lv.exact else " (a necessary condition only)")
                     + (f"; command: {cmd}" if cmd else ""))
    return lines


def _markdown_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    out = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def _epsilon_text(report: FeasibilityReport, L: conditions.Lemma1Result) -> str:
    name = (report.gains or {}).get("name")
    if name is None:
        return f"ε = {L.epsilon:.4g}: no controller gains were given, so ε = 0 (the most conservative T*; " \
               "give --epsilon to use the ε of your gains)"
    if name == "user":
        return f"ε = {L.epsilon:.4g} (given)"
    return f"ε = {L.epsilon:.4g} from the gains {name} (see the paper audit below)"


def _sections(report: FeasibilityReport) -> list[tuple[str, list[str]]]:
    """Title and body lines of each section, shared by text and markdown."""
    r, box = report.robot, report.box
    secs: list[tuple[str, list[str]]] = []
    desc = BUILTIN_ROBOTS[r.name][2] if r.is_builtin else "user robot description"
    secs.append(("Robot", [
        f"{r.name}: {desc}", f"description file: {r.urdf_path.name}, {r.n} joints, gravity {r.gravity_m_s2} m/s^2",
        f"viscous damping: {', '.join(f'{x:g}' for x in r.damping)} N m s/rad",
    ]))
    box_rows = [[name, f"{math.degrees(box.theta_min[i]):.1f}", f"{math.degrees(box.theta_max[i]):.1f}",
                 f"{box.nu_min[i]:.4g}", f"{box.nu_max[i]:.4g}", f"{box.u_min[i]:.4g}", f"{box.u_max[i]:.4g}"]
                for i, name in enumerate(box.joint_names)]
    secs.append((f"Constraint box '{box.name}'", [f"source: {box.source}", "TABLE",
                 _markdown_table(["joint", "θ− [deg]", "θ+ [deg]", "ν− [rad/s]", "ν+ [rad/s]", "u− [N m]", "u+ [N m]"],
                                 box_rows)]))
    secs.append(("Dynamics bounds", [
        "Found by seeded Sobol sampling and multi-start IPOPT: each value is attained at the configuration shown, "
        "so a supremum is estimated from below and an infimum from above, not certified.",
        "PRE", format_bounds(report.bounds)]))
    lines = [f"u* = min(‖u−‖, ‖u+‖) = {report.u_star:.4g} N m (Lemma 1)",
             f"ν+ = ‖ν_q+‖ = {report.nu_plus:.5g} rad/s (Section III)"]
    for p in report.points:
        if p.theorem1 is not None:
            sr = p.theorem1.sigma_range
            lines.append(f"T = {p.T_s:g} s: σ range [{sr.lower:.4g}, {sr.upper:.4g}) 1/s, σ = {p.theorem1.sigma:.4g} "
                         f"({report.sigma_choice}), η = {p.theorem1.eta:.4g} N m")
        else:
            lines.append(f"T = {p.T_s:g} s: infeasible: {p.error}")
    if report.lemma is not None:
        L = report.lemma
        lines.append(f"T* (Lemma 1) = {L.T_star_s:.4g} s with {_epsilon_text(report, L)}; "
                     f"f̄ = {L.f_bar:.4g}, ḡ = {L.g_bar:.4g}; the Appendix's sufficient T = {L.T_sufficient_s:.4g} s")
        lines.append(f"distance to the ε-set: {L.how}")
        if L.T_star_s == 0.0:
            lines.append("T* = 0: the ε-ball of Theorem 2 contains the whole state box, "
                         "so Lemma 1 puts no lower limit on T (ε is very loose)")
    else:
        lines.append(f"T* (Lemma 1): not available: {report.lemma_error}")
    secs.append(("Feasibility quantities", lines))
    secs.append(("Feasibility over T", _diagnosis_lines(report)))

    body = []
    for rec, p in zip(_theorem1_records(report), report.points):
        snd = p.sound or {}
        body.append([f"{rec['T_s']:g}", _fmt(rec["radius_deg"], 2),
                     "—" if p.radius is None else p.radius.limited_by,
                     _fmt(rec["u_min_Nm"], 2), _fmt(rec["d_bar_Nm"], 2), _fmt(rec["radius_sound_deg"], 2),
                     snd.get("limited_by", "—"), _fmt(rec["u_min_sound_Nm"], 2), _fmt(rec["d_bar_sound_Nm"], 2)])
    if body:
        secs.append(("Theorem 1 at each T", [
            f"Viable radius ‖q(t0) − q*‖ with q̇(t0) = 0, minimum control authority u_min and tolerable disturbance "
            f"d̄ = u* − u_min. First the formulas as printed (σ = {report.sigma_choice}, ν+ = ‖ν_q+‖, radius capped by "
            "the position box, u_min = η + M_max max(ē_dd) over S at rest). Then the sound reading: the set S of eq. "
            "ptcuel_analytical_viable_set with the rows (k2/T)|q_i − q*_i| + |q̇_i| ≤ ν_i added, so that the TBG "
            "reference's speed stays inside the velocity box (without them the controller cannot keep the velocity "
            "constraint from much of S).",
            "TABLE", _markdown_table(["T [s]", "radius [deg]", "limited by", "u_min [N m]", "d̄ [N m]",
                                      "sound radius [deg]", "limited by", "sound u_min [N m]", "sound d̄ [N m]"], body)]))
    if report.simulated is not None:
        sim = report.simulated
        body = [[f"{r['T_s']:g}", r["set"], f"{r['passed']}/{r['samples']}"] for r in sim["rows"]]
        secs.append(("Simulated from each set", [sim["how"] + "."] + ([sim["note"]] if sim.get("note") else [])
                     + (["TABLE", _markdown_table(["T [s]", "set", "passed/runs"], body)] if body else [])))
    if report.certified is not None:
        c = report.certified
        lines = [f"all bounds certified: {c['all_certified']}; all converged within the budget: {c['all_converged']}",
                 "targets: " + ", ".join(f"{k} {v:g}" for k, v in c["target_gaps"].items())
                 + " (relative gap; for M_min the proven lower end's shortfall from the attained value)"]
        if c.get("note"):
            lines.append(c["note"])
        for name, d in c["bounds"].items():
            lines.append(f"{name}: enclosure [{d['enclosure'][0]:.6g}, {d['enclosure'][1]:.6g}], gap {d['gap']:.2%}, "
                         f"certified {d['certified']}")
        for p in c["theorem1"]:
            if p.get("feasible"):
                snd = p.get("sound_reading") or {}
                lines.append(f"T = {p['T_s']:g} s from certified upper ends: radius {p['radius_deg']:.2f} deg, "
                             f"u_min {p['u_min_Nm']:.2f} N m, d̄ {p['d_bar_Nm']:.2f} N m; sound reading: radius "
                             f"{snd.get('radius_deg', 0.0):.2f} deg, u_min {snd.get('u_min_Nm', 0.0):.2f} N m")
            else:
                lines.append(f"T = {p['T_s']:g} s from certified upper ends: infeasible: {p['error']}")
        if c.get("moves"):
            keys = ("radius_deg", "u_min_Nm", "d_bar_Nm")
            body = [[f"{mv['T_s']:g}"] + [f"{_fmt(mv[k]['sampled'], 2)} → {_fmt(mv[k]['certified'], 2)}" for k in keys]
                    for mv in c["moves"]]
            lines += ["Table II from the sampled bounds → from the certified ends:", "TABLE",
                      _markdown_table(["T [s]", "radius [deg]", "u_min [N m]", "d̄ [N m]"], body)]
        secs.append(("Certified mode", lines))
    if report.audit is not None:
        secs.extend(_audit_sections(report, report.audit))
    return secs


def _audit_sections(report: FeasibilityReport, audit: PaperAudit) -> list[tuple[str, list[str]]]:
    """The paper audit: Table II with verdicts, its header, the gains behind epsilon, the inconsistencies."""
    secs: list[tuple[str, list[str]]] = []
    note: list[str] = []
    if audit.header is not None:
        h = audit.header
        note.append(f"Table II header: u* = {h.paper_u_star.text} N m ({h.u_star_verdict}), "  # type: ignore[union-attr]
                    f"ν+ = {h.paper_nu_plus.text} rad/s ({h.nu_plus_verdict})")  # type: ignore[union-attr]
    # passed/runs of the simulated check (--simulate) by (T, set), shown beside the radii it tested
    simulated = {(r["T_s"], r["set"]): f"{r['passed']}/{r['samples']}"
                 for r in (report.simulated or {}).get("rows", [])}
    if audit.has_table:
        body = []
        for rec in _table2_records(audit):
            for key, label in _TABLE2_LABELS.items():
                row = [f"{rec['T_s']:g}", label, _fmt(rec[key], 2), _fmt(rec[f"paper_{key}"], 1),
                       _fmt(rec[f"diff_{key}"], 2), rec[f"verdict_{key}"]]
                if simulated:
                    row.append(_simulated_cell(simulated, rec["T_s"], ("formula", "paper")) if key == "radius_deg"
                               else "")
                body.append(row)
        note += [
            "Reading used for the toolkit column: the formulas as printed (σ = σ_, ν+ = ‖ν_q+‖, derived TBG "
            "constants, radius capped by the position box, q̇(t0) = 0, q* = 0). Verdicts: 'reproduced' means "
            "within half a unit of the paper's last printed digit; alternative readings tried are in the JSON output.",
            "TABLE", _markdown_table(["T [s]", "quantity", "toolkit", "paper", "diff", "verdict"]
                                     + (["simulated: passed/runs"] if simulated else []), body)]
        why: dict[str, list[str]] = {}
        for row in audit.rows:
            for key, detail in (row.to_dict().get("details") or {}).items():
                if detail.get("note"):
                    why.setdefault(detail["note"], []).append(f"{key} at T = {row.T_s:g} s")
        if why:
            note += ["Why (from the audit):"] + [f"- {', '.join(where)}: {text}" for text, where in why.items()]
        sound_rows = []
        for p, row in zip(report.points, audit.rows):
            ref = row.paper
            if p.sound is None or ref is None:
                continue
            sound_rows.append([f"{p.T_s:g}", _fmt(p.sound["radius_deg"], 2), p.sound["limited_by"],
                               _fmt(p.sound["u_min_Nm"], 2), _fmt(p.sound["d_bar_Nm"], 2),
                               f"{ref.radius_deg.text} / {ref.u_min_Nm.text} / {ref.d_bar_Nm.text}"]
                              + ([_simulated_cell(simulated, p.T_s, ("sound",))] if simulated else []))
        if sound_rows:
            note += [
                "Nearest sound reading beside the printed column (not a reading of the paper's text, and not "
                "fitted to its numbers):",
                "TABLE", _markdown_table(["T [s]", "radius [deg]", "limited by", "u_min [N m]", "d̄ [N m]",
                                          "paper radius / u_min / d̄"]
                                         + (["simulated: passed/runs"] if simulated else []), sound_rows)]
        from .paper.implied import comparison_lines, summary_records

        implied_rows = [row.implied for row in audit.rows if row.implied is not None]
        if implied_rows:
            comparisons = next(row.comparisons for row in audit.rows if row.implied is not None)
            body = [[f"{r['T_s']:g}", _TABLE2_LABELS[r["number"]], r["quantity"] or "none",
                     "—" if r["value"] is None else f"{r['value']:.4g} {r['unit']}",
                     "—" if r["ratio"] is None else f"{r['ratio']:.3g}",
                     "—" if r["admissible"] is None else ("yes" if r["admissible"] else
                                                          f"no (off by {r['distance']:.2g})"),
                     r["rows"] or "—"]
                    for r in summary_records(implied_rows, comparisons)]
            note += [
                "What each printed number would need (primary reading, one quantity changed at a time, the others "
                "at the toolkit's values; the quantity closest to admissible, then the smallest change; every "
                "quantity and its rounding interval are in the JSON under table2[*].implied):",
                "TABLE", _markdown_table(["T [s]", "printed number", "quantity", "implied value", "ratio to toolkit",
                                          "admissible", "across rows"], body)]
            note += comparison_lines(comparisons) or ["- no row stands apart from the others"]
    if note:
        secs.append(("Paper audit: Table II", note))
    if audit.gains is not None and audit.ultimate is not None:
        g, u = audit.gains, audit.ultimate
        secs.append(("Paper audit: gains behind ε", [
            f"{audit.gains_key} ({g.where}): Kp = diag({', '.join(f'{k:g}' for k in g.Kp)}), ϖ = {g.varpi:g}, "
            f"ϱ = {g.varrho:g}",
            f"Theorem 2 with these gains: ‖e‖ < ϖ/Kp_min = {math.degrees(u.e_bound_rad):.3g} deg, "
            f"‖ė‖ < ϖ(1 + Kp_max/Kp_min) = {u.e_dot_bound_rad_s:.4g} rad/s, ε = {u.epsilon:.4g}"]))
    if report.compensated is not None:
        secs.append(("Paper audit: the experiment's gravity-compensated plant (Sec. V-C)",
                     ["PRE", report.compensated.text()]))
    secs.append(("Paper audit: inconsistencies of the paper found on the way",
                 [f"- {s}" for s in audit.inconsistencies]))
    return secs


def render(report: FeasibilityReport, fmt: str = "text") -> str:
    """Format the report.

    Parameters
    ----------
    report
        The computed report.
    fmt
        ``text``, ``markdown``, ``json``, ``latex`` or ``csv`` (Table II only).
    """
    if fmt not in FORMATS:
        raise InputError("--format", fmt, f"choose one of {', '.join(FORMATS)}")
    if fmt == "json":
        return dump_json(report.to_dict())
    if fmt == "csv":
        recs = _table2_records(report.audit) if report.audit is not None else _theorem1_records(report)
        buf = io.StringIO()
        fields = list(recs[0]) if recs else ["T_s", *_THEOREM1_LABELS]
        writer = csv.DictWriter(buf, fieldnames=fields)
        writer.writeheader()
        for rec in recs:
            writer.writerow({k: ("" if v is None else v) for k, v in rec.items()})
        return buf.getvalue()
    if fmt == "latex":
        return _latex(report)
    out = []
    for title, lines in _sections(report):
        out.append(f"## {title}\n" if fmt == "markdown" else f"{title}\n{'=' * len(title)}")
        mode = None
        for line in lines:
            if line in ("TABLE", "PRE"):
                mode = line
                continue
            if mode == "PRE":
                out.append(f"```\n{line}\n```\n" if fmt == "markdown" else line)
            elif mode == "TABLE":
                out.append(_text_table(line) if fmt == "text" else line + "\n")
            else:
                out.append(line + "\n" if fmt == "markdown" and not line.startswith("- ") else line)
            mode = None
        out.append("")
    return "\n".join(out)


def _text_table(md: str) -> str:
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in md.splitlines() if not line.startswith("|---")]
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _latex(report: FeasibilityReport) -> str:
    if report.audit is None:
        lines = ["% Theorem 1 at each prescribed time (formulas as printed, then the sound reading)",
                 "\\begin{tabular}{|c|c|c|c|c|c|c|}", "\\hline",
                 "$T$ [s] & radius [deg] & $u_{\\min}$ [N m] & $\\bar d$ [N m] & sound radius [deg] & "
                 "sound $u_{\\min}$ [N m] & sound $\\bar d$ [N m] \\\\ \\hline"]
        for rec in _theorem1_records(report):
            cells = [f"{rec['T_s']:g}"] + [_fmt(rec[key], 2) for key in _THEOREM1_LABELS]
            lines.append(" & ".join(cells) + " \\\\ \\hline")
        lines.append("\\end{tabular}")
        return "\n".join(lines) + "\n"
    recs = _table2_records(report.audit)
    lines = ["% Table II as computed by the toolkit (printed-formula reading) beside the paper's values",
             "\\begin{tabular}{|c|c|c|c|c|}", "\\hline",
             "$T$ [s] & quantity & toolkit & paper & verdict \\\\ \\hline"]
    for rec in recs:
        for key, label in _TABLE2_LATEX.items():
            verdict = rec[f"verdict_{key}"].split(" (")[0]
            lines.append(f"{rec['T_s']:g} & {label} & {_fmt(rec[key], 2)} & {_fmt(rec[f'paper_{key}'], 1)} & "
                         f"{verdict} \\\\ \\hline")
    lines.append("\\end{tabular}")
    return "\n".join(lines) + "\n"


def write_outputs(report: FeasibilityReport, out_dir: Path, progress: Callable[[str], None] | None = None) -> list[Path]:
    """Write ``report.md``, ``report.json``, ``table2.csv``, ``table2.tex`` and the figures.

    Parameters
    ----------
    report
        The computed report.
    out_dir
        Output folder (created if missing).
    progress
        Callback for progress messages.

    Returns
    -------
    list of Path
        The files written.
    """
    say = progress or (lambda msg: None)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, fmt in (("report.md", "markdown"), ("report.json", "json"), ("table2.csv", "csv"),
                      ("table2.tex", "latex")):
        path = out_dir / name
        path.write_text(render(report, fmt))
        written.append(path)
    sw = report.sweep
    if not sw["T_s"]:
        return written  # no prescribed time gives a nonempty set: nothing to draw
    say("figures")
    T = np.array(sw["T_s"])
    def curve(key: str) -> np.ndarray:  # None (infeasible T) becomes a gap in the plot
        return np.array([np.nan if x is None else x for x in sw[key]], dtype=float)

    rad, umin, dbar = curve("radius_deg"), curve("u_min_Nm"), curve("d_bar_Nm")
    paper_rows = [row for row in report.audit.rows if row.paper is not None] if report.audit is not None else []
    pT = [row.T_s for row in paper_rows]
    sound = curve("radius_sound_deg")
    fig = plotting.plot_radius_vs_T(T, rad, label="toolkit (formula as printed, box cap)", paper_T_s=pT,
                                    extra={"toolkit, reference speed within ν (sound reading)": (T, sound)},
                                    paper_radius_deg=[row.paper.radius_deg.value for row in paper_rows],
                                    title=f"{report.robot.name}: viable radius, q̇(t0) = 0")
    written.append(plotting.save(fig, out_dir / "radius_vs_T.png"))
    fig = plotting.plot_authority_vs_T(T, umin, dbar, report.u_star, paper_T_s=pT,
                                       paper_u_min_Nm=[row.paper.u_min_Nm.value for row in paper_rows],
                                       paper_d_bar_Nm=[row.paper.d_bar_Nm.value for row in paper_rows],
                                       title=f"{report.robot.name}: u_min and d̄ (Theorem 1)")
    written.append(plotting.save(fig, out_dir / "authority_vs_T.png"))
    if report.robot.n == 2:
        written.append(_region_figure(report, out_dir))
    return written


def _region_figure(report: FeasibilityReport, out_dir: Path) -> Path:
    box = report.box
    q1 = np.linspace(box.theta_min[0], box.theta_max[0], 121)
    q2 = np.linspace(box.theta_min[1], box.theta_max[1], 121)
    # prescribed times whose viable radius is 1/4, 1/2 and 3/4 of the box's half-range, then the table's times
    half = float(np.min(box.theta_max - box.theta_min)) / 2
    problem = FeasibilityProblem.build(report.system, box)
    Ts = []
    for frac in (0.25, 0.5, 0.75):
        try:
            Ts.append(round(problem.smallest_T(frac * half).T_s, 3))
        except FeasibilityError:
            pass
    Ts = sorted(set(Ts) | set(report.T_values))
    regions = {}
    for T in Ts:
        try:
            vs = ViableSet.from_problem(problem, T, sigma=report.sigma_choice)
        except FeasibilityError:
            continue
        inside = np.array([[bool(vs.contains(np.array([a, b]), np.zeros(2))) for a in q1] for b in q2])
        regions[f"S, T = {T:g} s"] = inside
    printed = [row for row in report.audit.rows if row.paper is not None] if report.audit is not None else []
    circles = {f"paper radius, T = {row.T_s:g} s": row.paper.radius_deg.value for row in printed}  # type: ignore[union-attr]
    fig = plotting.plot_viable_region_2d(
        np.degrees(q1), np.degrees(q2), regions, box_deg=(np.degrees(box.theta_min), np.degrees(box.theta_max)),
        circles_deg=circles, title=f"{report.robot.name}: viable set at q̇(t0) = 0 (toolkit)"
                                   + (" and the paper's radii" if circles else ""))
    fig.set_size_inches(8, 5)
    return plotting.save(fig, out_dir / "viable_region.png")


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m feasibility.report --robot NAME [--T ...] [--format ...] [--out DIR]``."""
    parser = argparse.ArgumentParser(prog="python -m feasibility.report", description=__doc__.split("\n")[0])
    add_robot_arguments(parser)
    parser.add_argument("--T", nargs="+", metavar="T_S", help="prescribed times [s] (default: Table II's for r2 and iiwa14, else a sweep)")
    parser.add_argument("--format", default="text", help=f"output format: {', '.join(FORMATS)}")
    parser.add_argument("--out", type=Path, help="directory for the tables and figures")
    parser.add_argument("--sigma", default="lower", help="sigma within its range: lower (printed), mid, or a number")
    parser.add_argument("--epsilon", type=float, help="epsilon of Lemma 1 (default: from the paper's gains for the paper's robots, else 0)")
    parser.add_argument("--samples", type=int, default=BoundSettings.n_samples, help="Sobol samples for the bounds")
    parser.add_argument("--starts", type=int, default=BoundSettings.n_starts, help="IPOPT starts per bound")
    parser.add_argument("--seed", type=int, default=0, help="sampling seed")
    parser.add_argument("--certified", action="store_true", help="add certified bounds and the quantities from them")
    parser.add_argument("--budget-s", type=float, default=60.0, help="time budget per certified bound [s]")
    parser.add_argument("--processes", type=int, default=1,
                        help="processes bounding the boxes of each certified search (forked; same result)")
    parser.add_argument("--simulate", type=int, default=0, metavar="N",
                        help="simulate the controller from N boundary states of each set at each T (default 0: off)")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    from .campaign.cli import add_executor_arguments, campaigns_from_args

    add_executor_arguments(parser.add_argument_group("where the runs of --simulate go (see python -m feasibility.campaign)"))
    args = parser.parse_args(argv)
    if args.format not in FORMATS:
        raise InputError("--format", args.format, f"choose one of {', '.join(FORMATS)}")
    if not args.processes >= 1:
        raise InputError("--processes", args.processes, "give at least 1 process, e.g. --processes 2")
    if not args.budget_s > 0:
        raise InputError("--budget-s", args.budget_s, "give a positive time budget in seconds, e.g. --budget-s 120")
    if args.simulate < 0 or args.simulate > 10000:
        raise InputError("--simulate", args.simulate, "give a number of boundary states from 0 to 10000 per set")
    config = load_config(args.config)
    robot, box = robot_and_box(args, config)
    rep_cfg = config.get("report", {})
    T_values = args.T if args.T is not None else rep_cfg.get("T")
    if T_values is not None:
        T_values = _check_T_values(T_values)  # before the bounds are computed
    sigma: Any = args.sigma
    if sigma not in ("lower", "mid"):
        try:
            sigma = float(sigma)
        except ValueError:
            raise InputError("--sigma", sigma, "give 'lower', 'mid' or a number in 1/s") from None
    if not args.simulate and (args.store is not None or args.executor != "local" or args.scheduler):
        flag, value = (("--store", str(args.store)) if args.store is not None else
                       ("--executor", args.executor) if args.executor != "local" else ("--scheduler", args.scheduler))
        raise InputError(flag, value, "only applies to the simulated check; add --simulate N")
    say = progress_printer(not args.quiet)
    with contextlib.ExitStack() as stack:
        out = None
        if args.out is not None:  # checked (and its temporary folder made) before any computation
            out = stack.enter_context(OutputDir(args.out, flag="--out", owned_patterns=_OUTPUT_FILES))
        campaigns = None
        if args.simulate:
            campaigns = stack.enter_context(campaigns_from_args(args, json_output=args.format == "json",
                                                                quiet=args.quiet))
        report = build_report(
            robot, box, T_values, sigma=sigma, epsilon=args.epsilon,
            bound_settings=BoundSettings(args.samples, args.starts, args.seed),
            certified=args.certified, budget_s=args.budget_s, processes=args.processes, simulate=args.simulate,
            progress=say,
            campaigns=campaigns,
        )
        print(render(report, args.format))
        if out is not None:
            assert out.tmp is not None
            written = write_outputs(report, out.tmp, say)
    if args.out is not None:
        for path in written:
            say(f"wrote {Path(args.out) / path.name}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
