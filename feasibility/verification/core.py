"""Verification of a set of initial states by closed-loop simulation: sample, simulate, summarise.

:class:`VerificationContext` holds what every run of one robot at one
prescribed time shares (box, dynamics, the toolkit's bounds, Theorem 1's sets,
gains). :func:`verify_set` samples a set (:class:`.sets.InitialSet`) on its
boundary and inside, simulates the set-point loop from every sample, with or
without disturbances of norm up to the set's :math:`\\bar d`, takes each
verdict at a step where it no longer changes under halving, and summarises the
margins of every claim (:mod:`.margins`), the failure classes
(:mod:`.failures`) and, if asked, a falsification search
(:mod:`.falsification`). Passing runs are evidence, with their count; they are
not a proof.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import InputError
from . import failures as _failures
from .disturbances import d_bar_of_offset, dbar_models, worst_constant_direction
from .falsification import falsify
from .margins import MARGINS, run_margins
from .runs import build_viable_set, make_simulator, reference_demand, stack_batches, step_converged_batch
from .sets import InitialSet

__all__ = ["VerificationContext", "VerificationResult", "verify_set", "verify_viable_set", "CHECKS"]

log = logging.getLogger(__name__)

#: Per-run checks (one per margin family of :data:`.margins.MARGINS`).
CHECKS = MARGINS


def _none_if_nan(x: float) -> float | None:
    x = float(x)
    return None if not math.isfinite(x) else x


@dataclass(frozen=True)
class VerificationContext:
    """What the runs of one robot at one prescribed time share.

    Attributes
    ----------
    robot_name
        Robot name.
    T_s
        Prescribed time [s].
    box
        Constraint box.
    dyn
        Plant dynamics (:class:`feasibility.dynamics.Dynamics`).
    formula
        Theorem 1's set as printed (:class:`feasibility.viable_set.ViableSet`).
    sound
        The same with the toolkit's reference-speed rows.
    gains
        Controller gains (:class:`controllers.gains.ABFGains`, ``T_s`` set).
    margin_s
        Simulated time after :math:`T` [s].
    robot
        The :class:`feasibility.robot.Robot` (needed to run batches as campaigns).
    campaigns
        :class:`.batches.Campaigns` to run every batch as a campaign
        (executor, store, progress), or ``None`` to run them in this process
        (:meth:`with_campaigns`).
    """

    robot_name: str
    T_s: float
    box: Any
    dyn: Any = field(repr=False)
    formula: Any = field(repr=False)
    sound: Any = field(repr=False)
    gains: Any
    margin_s: float = 2.0
    robot: Any = field(default=None, repr=False)
    campaigns: Any = field(default=None, repr=False)

    @classmethod
    def build(cls, robot: Any, T_s: float, *, box: Any = None, gains: Any = None, q_star: Any = None,
              sigma: Any = "lower", bound_settings: Any = None, margin_s: float = 2.0,
              progress: Callable[[str], None] | None = None, system: Any = None) -> "VerificationContext":
        """Bounds, Theorem 1's sets and the gains for ``robot`` at ``T_s``.

        Parameters
        ----------
        robot
            Built-in robot name or a :class:`feasibility.robot.Robot`.
        T_s
            Prescribed time [s].
        box
            Constraint box; default the description's own limits (:meth:`feasibility.robot.Robot.default_box`).
        gains
            :class:`controllers.gains.ABFGains` (``T_s`` is replaced); required (the paper's robots: 
            :func:`feasibility.paper.gains.paper_gains`).
        q_star
            Set-point [rad]; default the origin.
        sigma
            :math:`\\sigma` of Theorem 1 (``"lower"``, ``"mid"`` or a number).
        bound_settings
            Settings of :func:`feasibility.bounds.compute_bounds`.
        margin_s
            Simulated time after :math:`T` [s].
        progress
            Called with a message at each stage.
        system
            The :class:`~feasibility.conditions.SystemBounds` behind the sets;
            default computed with ``bound_settings``.
        """
        from ..robot import Robot
        from ..viable_set import ViableSet

        rob = robot if isinstance(robot, Robot) else Robot.from_name(robot)
        box = rob.default_box() if box is None else box
        if not (math.isfinite(float(margin_s)) and margin_s > 0):
            raise InputError("margin", margin_s, "give a positive simulated time after T [s]")
        vs, dyn, system = build_viable_set(rob, box, T_s, q_star=q_star, sigma=sigma, bound_settings=bound_settings,
                                           progress=progress, system=system)
        sound = ViableSet.build(system, box, T_s, q_star=q_star, sigma=sigma, reference_speed=True)
        if gains is None:
            raise InputError("gains", None, "give the controller gains (controllers.gains.ABFGains; "
                             "for the paper's robots feasibility.paper.gains.paper_gains)")
        g = gains.replace(T_s=T_s)
        return cls(robot_name=rob.name, T_s=float(T_s), box=box, dyn=dyn, formula=vs, sound=sound, gains=g,
                   margin_s=float(margin_s), robot=rob)

    def with_campaigns(self, campaigns: Any) -> "VerificationContext":
        """The same context with every batch run as a campaign (``None``: in this process).

        Parameters
        ----------
        campaigns
            A :class:`.batches.Campaigns`, or ``None``.
        """
        if campaigns is not None and self.robot is None:
            raise InputError("campaigns", "robot", "this context has no robot; build it with VerificationContext.build")
        return dataclasses.replace(self, campaigns=campaigns)

    @property
    def q_star(self) -> np.ndarray:
        """Set-point [rad]."""
        return np.asarray(self.formula.q_star, float)

    @property
    def t_final_s(self) -> float:
        """End time of every run [s]."""
        return self.T_s + self.margin_s

    def initial_set(self, name: str, radius_rad: float | None = None) -> InitialSet:
        """``formula``, ``sound``, or a ball of offsets of ``radius_rad`` named ``name``.

        Parameters
        ----------
        name
            ``formula`` (Theorem 1's set as printed), ``sound`` (with the
            reference-speed rows) or any name for a ball.
        radius_rad
            Radius of the ball [rad] (required unless ``name`` is ``formula`` or ``sound``).
        """
        if name == "formula" and radius_rad is None:
            return InitialSet.from_viable_set(self.formula, "formula")
        if name == "sound" and radius_rad is None:
            return InitialSet.from_viable_set(self.sound, "sound")
        if radius_rad is None:
            raise InputError("radius", None, f"the set {name!r} needs a radius, e.g. --radius-deg 30")
        return InitialSet.ball(radius_rad, self.q_star, self.box, name=name)

    def d_bar_Nm(self, s: InitialSet) -> float:
        """Theorem 1's :math:`\\bar d` for the set at rest (eq. ``ptcuel_max_disturbances``).

        .. math::

            \\bar d = u^* - \\eta - \\bar M \\frac{k_3}{T^2} \\sup_{q_0 \\in S}\\lVert q_0 - q^*\\rVert

        (for Theorem 1's sets the supremum is capped by their norm inequality,
        :meth:`feasibility.viable_set.ViableSet.e_dd_max`).

        Parameters
        ----------
        s
            The set.
        """
        vs = self.sound if s.name == "sound" else self.formula
        if s.name in ("formula", "sound"):
            return float(vs.u_star - (vs.eta + vs.bounds.M_max * vs.e_dd_max(qdot0_zero=True)))
        return d_bar_of_offset(vs.u_star, vs.eta, vs.bounds.M_max, vs.constants.k3, s.max_offset_rad, self.T_s)

    def simulator(self, disturbance: Any = None) -> Any:
        """The set-point loop (:func:`feasibility.verification.runs.make_simulator`).

        Parameters
        ----------
        disturbance
            A :class:`controllers.plant.Disturbance`; default none.

        Returns
        -------
        controllers.simulator.Simulator or feasibility.verification.batches.CampaignSimulator
            The latter when the context has :attr:`campaigns`; its batches give
            the same per-run results.
        """
        sim = make_simulator(self.dyn, self.gains, self.box, self.q_star, disturbance)
        if self.campaigns is None:
            return sim
        return self.campaigns.simulator(sim, self.robot, self.box, self.gains, self.q_star, disturbance)


@dataclass(frozen=True)
class VerificationResult:
    """Outcome of :func:`verify_set`.

    Attributes
    ----------
    robot, T_s
        Robot and prescribed time [s].
    set
        The verified set (:meth:`.sets.InitialSet.to_dict`).
    samples
        Number of runs (boundary + inside).
    passed, failed
        Runs that passed every check, and the others.
    disturbance
        The disturbance of the runs: name, :math:`\\bar d` and the models.
    checks
        Per check: pass count, fraction, smallest margin and definition.
    worst
        The run with the smallest margin.
    epsilon
        Theorem 2's :math:`\\epsilon`.
    e_bound_rad, edot_bound_rad_s
        Its two parts, :math:`\\varpi/K_{p_{\\min}}` [rad] and :math:`\\varpi(1 + K_{p_{\\max}}/K_{p_{\\min}})` [rad/s].
    achieved
        Achieved error norms at and after :math:`T` (max over the runs that reached :math:`T`; ``None`` if none did).
    diagnosis
        One sentence per failure class.
    failure_classes
        Per class its runs, cause (a key of :data:`.failures.CAUSES`) and evidence.
    runs
        Per run: kind, :math:`q_0`, verdict, margins (``None`` where undefined) and metrics after :math:`T`
        (``None`` for a run stopped before :math:`T`).
    batch
        The :class:`controllers.result.BatchResult`.
    gains
        The controller gains (:meth:`controllers.gains.ABFGains.to_dict`).
    falsification
        The falsification search's outcome (:meth:`.falsification.FalsificationResult.to_dict`), if run.
    settings
        Sample counts, seed, simulated margin, box, steps, wall time.
    """

    robot: str
    T_s: float
    set: dict[str, Any]
    samples: int
    passed: int
    failed: int
    disturbance: dict[str, Any]
    checks: dict[str, Any]
    worst: dict[str, Any]
    epsilon: float
    e_bound_rad: float
    edot_bound_rad_s: float
    achieved: dict[str, Any]
    diagnosis: tuple[str, ...]
    failure_classes: dict[str, Any] = field(default_factory=dict)
    runs: tuple[dict[str, Any], ...] = field(default=(), repr=False)
    batch: Any = field(repr=False, default=None)
    gains: dict[str, Any] = field(default_factory=dict)
    falsification: dict[str, Any] | None = None
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def all_passed(self) -> bool:
        """Whether every run passed every check and the falsification (if run) found no failure."""
        return self.failed == 0 and not (self.falsification and self.falsification.get("violates"))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the CLI's ``--json``)."""
        return {
            "robot": self.robot, "T_s": self.T_s, "set": self.set, "samples": self.samples, "passed": self.passed,
            "failed": self.failed, "disturbance": self.disturbance, "checks": self.checks, "worst": self.worst,
            "epsilon": self.epsilon, "e_bound_rad": self.e_bound_rad, "edot_bound_rad_s": self.edot_bound_rad_s,
            "achieved": self.achieved, "diagnosis": list(self.diagnosis), "failure_classes": self.failure_classes,
            "cause_definitions": _failures.CAUSES, "gains": self.gains, "falsification": self.falsification,
            "settings": self.settings, "check_definitions": CHECKS, "runs": list(self.runs),
        }


# ---------------------------------------------------------------------------
# sample -> simulate -> summarise
# ---------------------------------------------------------------------------


def _sample(s: InitialSet, samples: int, inside: int, seed: int) -> tuple[np.ndarray, list[str], dict[str, str]]:
    if samples < 1 or inside < 0:
        raise InputError("samples" if samples < 1 else "inside", samples if samples < 1 else inside,
                         "give at least one boundary sample and a non-negative number of inside samples")
    Qb, how_b = s.boundary_points(samples, seed)
    Q, kinds, how = [Qb], ["boundary"] * samples, {"boundary": how_b}
    if inside > 0:
        Qi, how_i = s.inside_points(inside, seed + 1)
        Q.append(Qi)
        kinds += ["inside"] * inside
        how["inside"] = how_i
    return np.vstack(Q), kinds, how


def _disturbances(ctx: VerificationContext, s: InitialSet, disturbance: Any, d_bar_Nm: float | None,
                  seed: int) -> tuple[list[Any], dict[str, Any]]:
    """The disturbance models of the runs and their description."""
    if disturbance is None or disturbance == "none":
        return [None], {"name": "none", "d_bar_Nm": 0.0, "models": []}
    if disturbance == "dbar":
        db_formula = ctx.d_bar_Nm(s)
        db = db_formula if d_bar_Nm is None else float(d_bar_Nm)
        if not math.isfinite(db):
            raise InputError("d_bar", db, "give a finite disturbance bound [N m]")
        used = max(db, 0.0)
        w = worst_constant_direction(ctx.dyn, ctx.q_star)
        models = dbar_models(used, ctx.box.n, ctx.T_s, w, seed=seed)
        return models, {
            "name": "dbar", "d_bar_Nm": used,
            "d_bar_source": ("Theorem 1's d_bar = u* - eta - M_bar k3 R/T^2 of the set" if d_bar_Nm is None
                             else "given (e.g. the value printed in Table II)"),
            "d_bar_theorem1_Nm": db_formula,
            "note": (None if db >= 0 else f"d_bar = {db:.4g} N m < 0: the set is not covered by Theorem 1 at this u*; "
                     "the runs are undisturbed"),
            "models": [m.to_dict() for m in models],
            "assignment": "run i carries model i mod 3 (constant against G(q*), sinusoid, held uniform)",
            "constant_direction": w.tolist()}
    models = list(disturbance) if isinstance(disturbance, Sequence) else [disturbance]
    return models, {"name": ",".join(m.name for m in models), "d_bar_Nm": None,
                    "models": [m.to_dict() for m in models],
                    "assignment": f"run i carries model i mod {len(models)}"}


def _merge_steps(parts: list[tuple[np.ndarray, dict[str, Any]]], N: int) -> dict[str, Any]:
    dt = np.zeros(N)
    unconv: list[int] = []
    changed: list[int] = []
    flips: dict[str, dict[str, int]] = {}
    for idx, st in parts:
        dt[idx] = st["dt_s_per_run"]
        unconv += [int(idx[i]) for i in st["unconverged_runs"]]
        changed += [int(idx[i]) for i in st["changed_from_default_step"]]
        for k, v in st["flips_by_check"].items():
            f = flips.setdefault(k, {"fail_only_at_default_step": 0, "pass_only_at_default_step": 0})
            for kk in f:
                f[kk] += v[kk]
    st0 = parts[0][1]
    levels = st0["levels"] if len(parts) == 1 else [lv for _, st in parts for lv in st["levels"]]
    return {"default_dt_s": min(st["default_dt_s"] for _, st in parts),
            "finest_dt_s": min(st["finest_dt_s"] for _, st in parts), "levels": levels,
            "dt_s_per_run": dt.tolist(), "unconverged_runs": sorted(unconv), "changed_from_default_step": sorted(changed),
            "flips_by_check": flips, "parts": len(parts)}


def _simulate(ctx: VerificationContext, Q0: np.ndarray, models: list[Any], *, halvings: int, threads: int, seed: int,
              say: Callable[[str], None]) -> tuple[Any, dict[str, Any]]:
    N = Q0.shape[0]
    verdicts = lambda b: run_margins(b, ctx.box, ctx.gains, ctx.t_final_s).passes()  # noqa: E731
    parts_b, parts_s = [], []
    for j, model in enumerate(models):
        idx = np.arange(j, N, len(models))
        if idx.size == 0:
            continue
        sim = ctx.simulator(model)
        b, st = step_converged_batch(sim, Q0[idx], np.zeros_like(Q0[idx]), ctx.t_final_s, verdicts,
                                     halvings=halvings, threads=threads, seed=seed, progress=say)
        parts_b.append((idx, b))
        parts_s.append((idx, st))
    batch = parts_b[0][1] if len(parts_b) == 1 else stack_batches(parts_b, N)
    return batch, _merge_steps(parts_s, N)


def _run_record(i: int, kind: str, batch: Any, rm: Any, ok: np.ndarray, passes: dict[str, np.ndarray]) -> dict[str, Any]:
    reached = bool(rm.reached_T[i])
    after = (lambda x: float(x) if reached else None)  # noqa: E731
    return {
        "index": i, "kind": kind, "q0_rad": batch.q0[i].tolist(), "passed": bool(ok[i]),
        "failed_checks": [k for k, v in passes.items() if not v[i]],
        "stop_reason": batch.stop_reason[i] or None, "t_stop_s": float(batch.t_stop_s[i]), "reached_T": reached,
        "max_norm_e_after_T_rad": after(batch.max_norm_e_rad[i]),
        "max_norm_edot_after_T_rad_s": after(batch.max_norm_edot_rad_s[i]),
        "max_norm_x_after_T": after(batch.max_norm_x[i]),
        "norm_e_at_T_rad": after(batch.norm_e_at_T_rad[i]),
        "margins": rm.row(i),
    }


def _summarise(ctx: VerificationContext, s: InitialSet, Q0: np.ndarray, kinds: list[str], batch: Any,
               steps: dict[str, Any]) -> dict[str, Any]:
    g, box = ctx.gains, ctx.box
    rm = run_margins(batch, box, g, ctx.t_final_s)
    passes = rm.passes()
    ok = rm.passed()
    N = batch.size
    smallest, fam = rm.smallest()
    checks = {k: {"passed": int(v.sum()), "fraction": float(v.mean()),
                  "smallest_margin": _none_if_nan(np.nanmin(rm.values[k])) if np.any(np.isfinite(rm.values[k])) else None,
                  "definition": CHECKS[k]} for k, v in passes.items()}
    w = int(np.argmin(np.where(np.isfinite(smallest), smallest, np.inf)))
    worst = dict(_run_record(w, kinds[w], batch, rm, ok, passes), smallest_margin=_none_if_nan(smallest[w]),
                 smallest_margin_family=fam[w])
    reached = rm.reached_T

    def _max(x: np.ndarray, mask: np.ndarray) -> float | None:
        return float(np.max(x[mask])) if mask.any() else None

    tight = _max(batch.max_norm_x, reached)
    achieved = {
        "runs_reaching_T": int(reached.sum()), "completed_runs": int(batch.completed.sum()),
        "max_norm_e_at_T_rad": _max(batch.norm_e_at_T_rad, reached),
        "max_norm_edot_at_T_rad_s": _max(batch.norm_edot_at_T_rad_s, reached),
        "max_norm_e_after_T_rad": _max(batch.max_norm_e_rad, reached),
        "max_norm_edot_after_T_rad_s": _max(batch.max_norm_edot_rad_s, reached),
        "tightest_epsilon_supported": tight,
        "tightest_epsilon_supported_by_passing_runs": _max(batch.max_norm_x, ok & reached),
        "tightest_epsilon_over_theorem_2_epsilon": None if tight is None else tight / g.epsilon(),
        "saturated_runs": int(np.sum(batch.max_saturation_excess_Nm > 0)),
        "min_barrier_margin_rad_s": float(np.min(batch.min_barrier_margin)),
        "max_abs_u_Nm": float(np.max(batch.max_abs_u_Nm)),
    }
    demand = reference_demand(ctx.dyn, box, ctx.q_star, Q0, np.zeros_like(Q0), ctx.T_s)
    norm_ratio = None
    if s.name in ("formula", "sound"):
        vs = ctx.sound if s.name == "sound" else ctx.formula
        norm_ratio = vs.a_q * np.linalg.norm(Q0 - ctx.q_star, axis=1) / vs.rhs
    sim = ctx.simulator()
    c_max = np.array([sim.controller.c_max(0.0, Q0[i], np.zeros(box.n)) for i in range(N)])
    return {"rm": rm, "passes": passes, "ok": ok, "checks": checks, "worst": worst, "achieved": achieved,
            "demand": demand, "norm_ratio": norm_ratio, "c_max": c_max, "w": w}


def verify_set(ctx: VerificationContext, initial_set: InitialSet, *, samples: int = 200, inside: int = 20,
               seed: int = 0, disturbance: Any = "none", d_bar_Nm: float | None = None, falsify_evals: int = 0,
               step_halvings: int = 3, threads: int = 2,
               progress: Callable[[str], None] | None = None) -> VerificationResult:
    """Sample ``initial_set``, simulate the set-point loop from every sample and check Theorem 2's claims.

    Parameters
    ----------
    ctx
        Robot, time, box, bounds and gains (:meth:`VerificationContext.build`).
    initial_set
        The set to verify (e.g. :meth:`VerificationContext.initial_set`).
    samples
        Boundary samples (ray exits along seeded uniform directions).
    inside
        Samples inside the set.
    seed
        Seed of the samples, the held disturbance and the falsification.
    disturbance
        ``"none"``, ``"dbar"`` (three models of norm at most the set's
        :math:`\\bar d`: constant against :math:`G(q^*)`, sinusoid, held
        uniform; run :math:`i` carries model :math:`i \\bmod 3`; the
        falsification searches the constant's direction), or one or more
        :class:`controllers.plant.Disturbance` (run :math:`i` carries model
        :math:`i \\bmod k`).
    d_bar_Nm
        :math:`\\bar d` [N m] for ``"dbar"``; default Theorem 1's for the set (:meth:`VerificationContext.d_bar_Nm`).
    falsify_evals
        If positive, run :func:`.falsification.falsify` with this budget of runs.
    step_halvings
        Largest number of step halvings of the step check (0: off).
    threads
        Threads of the batch simulation.
    progress
        Called with a message at each stage; default logging at INFO.
    """
    say = progress or (lambda msg: log.info(msg))
    Q0, kinds, how = _sample(initial_set, int(samples), int(inside), int(seed))
    models, dist = _disturbances(ctx, initial_set, disturbance, d_bar_Nm, seed)
    say(f"simulating {Q0.shape[0]} runs of {ctx.t_final_s:g} s from the set {initial_set.name!r}"
        + ("" if dist["name"] == "none" else f" with disturbance {dist['name']}"))
    start = time.perf_counter()
    batch, steps = _simulate(ctx, Q0, models, halvings=step_halvings, threads=threads, seed=seed, say=say)
    wall = time.perf_counter() - start
    sm = _summarise(ctx, initial_set, Q0, kinds, batch, steps)
    ev = _failures.Evidence(batch=batch, passes=sm["passes"], kinds=np.array(kinds), gains=ctx.gains, box=ctx.box,
                            demand=sm["demand"], norm_ratio=sm["norm_ratio"], c_max=sm["c_max"], steps=steps,
                            disturbance=dist["name"])
    classes = _failures.classify(ev)
    fz = None
    if falsify_evals > 0:
        say(f"falsification search ({falsify_evals} runs)")
        db = float(dist["d_bar_Nm"] or 0.0) if dist["name"] == "dbar" else 0.0
        w = sm["w"]
        fz = falsify(initial_set, ctx.simulator, ctx.box, ctx.gains, ctx.t_final_s, evals=falsify_evals, seed=seed,
                     d_bar_Nm=db, start=Q0[w] if kinds[w] == "boundary" else None, dt_s=steps["finest_dt_s"],
                     threads=threads, halvings=step_halvings).to_dict()
    ok = sm["ok"]
    runs = tuple(_run_record(i, kinds[i], batch, sm["rm"], ok, sm["passes"]) for i in range(batch.size))
    g = ctx.gains
    return VerificationResult(
        robot=ctx.robot_name, T_s=ctx.T_s, set=initial_set.to_dict(), samples=int(batch.size), passed=int(ok.sum()),
        failed=int(batch.size - ok.sum()), disturbance=dist, checks=sm["checks"], worst=sm["worst"],
        epsilon=g.epsilon(), e_bound_rad=g.e_bound_rad, edot_bound_rad_s=g.edot_bound_rad_s, achieved=sm["achieved"],
        diagnosis=tuple(f"{c.name}: {c.statement}" for c in classes.values()),
        failure_classes={k: c.to_dict() for k, c in classes.items()}, runs=runs, batch=batch, gains=g.to_dict(),
        falsification=fz,
        settings={"boundary_samples": int(samples), "inside_samples": int(inside), "seed": int(seed),
                  "margin_s": ctx.margin_s, "box": ctx.box.name, "dt_s": steps["default_dt_s"], "wall_s": wall,
                  "step_convergence": steps, "sampling": how, "q_star": ctx.q_star.tolist(),
                  "viable_set": ctx.formula.to_dict(),
                  "c_rule": "c = min(varpi, c_max/2) per run (ABFController.start)"},
    )


def verify_viable_set(robot_name: Any, T_s: float, *, box: Any = None, samples: int = 200, inside: int = 20,
                      seed: int = 0, margin_s: float = 2.0, gains: Any = None, q_star: Any = None,
                      sigma: Any = "lower", reference_speed: bool = False, bound_settings: Any = None,
                      threads: int = 2, step_halvings: int = 3, falsify_evals: int = 0,
                      progress: Callable[[str], None] | None = None) -> VerificationResult:
    """Verify Theorem 1's set :math:`\\mathcal S(T;u^*)` (as printed, or with the reference-speed rows) by simulation.

    A shortcut for :meth:`VerificationContext.build` and :func:`verify_set`
    with the set ``formula`` (or ``sound`` when ``reference_speed``).

    Parameters
    ----------
    robot_name
        Built-in robot name, or a :class:`feasibility.robot.Robot`.
    T_s
        Prescribed time [s].
    box
        Constraint box; default the robot's default box.
    samples
        Boundary samples.
    inside
        Samples inside the set.
    seed
        Seed of the samples.
    margin_s
        Simulated time after :math:`T` [s].
    gains
        :class:`controllers.gains.ABFGains` (required).
    q_star
        Set-point; default the origin.
    sigma
        :math:`\\sigma` of Theorem 1.
    reference_speed
        Verify the set with the toolkit's reference-speed rows (``sound``) instead of the printed one.
    bound_settings
        Settings of :func:`feasibility.bounds.compute_bounds`.
    threads
        Threads of the batch simulation.
    step_halvings
        Largest number of step halvings of the step check.
    falsify_evals
        Budget of the falsification search (0: off).
    progress
        Called with a message at each stage.
    """
    ctx = VerificationContext.build(robot_name, T_s, box=box, gains=gains, q_star=q_star, sigma=sigma,
                                    bound_settings=bound_settings, margin_s=margin_s, progress=progress)
    s = ctx.initial_set("sound" if reference_speed else "formula")
    return verify_set(ctx, s, samples=samples, inside=inside, seed=seed, falsify_evals=falsify_evals,
                      step_halvings=step_halvings, threads=threads, progress=progress)

