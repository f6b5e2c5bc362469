"""Verification of the viable set :math:`\\mathcal S(T;u^*)` by closed-loop simulation.

Theorem 2 claims that from every initial state in :math:`\\mathcal S(T;u^*)`
(Theorem 1) the ABF controller reaches :math:`\\|[e^\\top, \\dot e^\\top]\\| \\le
\\epsilon` by :math:`T` and stays there, with
:math:`\\epsilon = ((\\varpi/K_{p_{\\min}})^2 + (\\varpi(1 + K_{p_{\\max}}/K_{p_{\\min}}))^2)^{1/2}`,
while :math:`q \\in [\\theta^-, \\theta^+]`, :math:`\\dot q \\in [\\nu^-, \\nu^+]`,
:math:`u \\in [u^-, u^+]` and :math:`\\|\\chi\\| < \\varpi` throughout.

:func:`verify_viable_set` samples initial states on the boundary of the set
(ray exits along random directions, :meth:`feasibility.viable_set.ViableSet.boundary_points`)
and inside it, tracks the set-point :math:`q^*` for :math:`T` plus a margin,
and checks each claim per run. :func:`falsify` then searches the boundary for
the worst initial state with Nelder-Mead over the sphere of directions.

The paper gives no controller gains for its Table II runs; :func:`default_gains`
states the ones used here (the paper's comparison-study gains of the same
robot) and every entry point lets the user set them.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .errors import InputError

__all__ = ["VerificationResult", "default_gains", "verify_viable_set", "falsify", "CHECKS"]

log = logging.getLogger(__name__)

#: Per-run checks and what each means.
CHECKS = {
    "converged": "max over t >= T of ||[e, e_dot]|| <= epsilon (Theorem 2)",
    "position": "q within [theta-, theta+] for all t",
    "velocity": "q_dot within [nu-, nu+] for all t",
    "input": "u within [u-, u+] for all t (holds by construction: u = Pi(tau) tau)",
    "barrier": "||chi|| < varpi for all t (no barrier violation; the run completed)",
}

_DEFAULT_GAINS = {
    # paper Sec. V-D (comparison study), "Proposed" gains of the same robot
    "r2": dict(Kp=[2400.0, 1000.0], varrho=8.0, varpi=2.0, gamma=1.0, alpha=0.4),
    "r2-rods": dict(Kp=[2400.0, 1000.0], varrho=8.0, varpi=2.0, gamma=1.0, alpha=0.4),
    "iiwa14": dict(Kp=[1600.0, 8000.0, 2200.0, 4000.0, 800.0, 1200.0, 128.0], varrho=10.5, varpi=25.0, gamma=1.0, alpha=0.4),
    "ur5e": dict(Kp=[400.0, 3600.0, 2400.0, 400.0, 400.0, 1200.0], varrho=4.5, varpi=5.0, gamma=1.0, alpha=0.4),
    "fr3": dict(Kp=[340.0, 324.0, 128.0, 224.0, 196.0, 64.0, 64.0], varrho=10.5, varpi=25.0, gamma=1.0, alpha=0.4),
}


def default_gains(robot_name: str, T_s: float, **overrides: Any):
    """Gains for the verification runs: the paper's Sec. V gains of that robot (Table II gives none).

    Parameters
    ----------
    robot_name
        Built-in robot name.
    T_s
        Prescribed time [s].
    **overrides
        Fields of :class:`controllers.gains.ABFGains` to change.
    """
    from controllers.gains import ABFGains

    base = dict(_DEFAULT_GAINS.get(robot_name, {}))
    if not base and "Kp" not in overrides:
        raise InputError("robot", robot_name, "no default gains for this robot; give Kp, varrho and varpi")
    base.update(overrides)
    return ABFGains(T_s=T_s, name=f"verification-{robot_name}",
                    source="paper Sec. V gains of the same robot (Table II states none)", **base)


@dataclass(frozen=True)
class VerificationResult:
    """Outcome of :func:`verify_viable_set`.

    Attributes
    ----------
    robot, T_s
        Robot and prescribed time [s].
    samples
        Number of runs (boundary + inside).
    passed, failed
        Runs that passed every check, and the others.
    checks
        Per check: pass count and fraction.
    worst
        The worst run (largest :math:`\\max_{t\\ge T}\\|[e,\\dot e]\\|/\\epsilon`, failures first).
    epsilon
        Theorem 2's :math:`\\epsilon`.
    e_bound_rad, edot_bound_rad_s
        Its two parts, :math:`\\varpi/K_{p_{\\min}}` [rad] and
        :math:`\\varpi(1 + K_{p_{\\max}}/K_{p_{\\min}})` [rad/s].
    achieved
        Achieved :math:`\\|e\\|`, :math:`\\|\\dot e\\|` at and after :math:`T` (max over runs) and
        the tightest :math:`\\epsilon` the runs support.
    diagnosis
        Where failures come from, as far as can be told.
    batch
        The :class:`controllers.result.BatchResult`.
    viable_set
        The set's summary.
    gains
        The controller gains used (:meth:`controllers.gains.ABFGains.to_dict`).
    falsification
        The falsification search's outcome, if run.
    settings
        Sample counts, seed, simulated margin, box, step, wall time.
    """

    robot: str
    T_s: float
    samples: int
    passed: int
    failed: int
    checks: dict[str, Any]
    worst: dict[str, Any]
    epsilon: float
    e_bound_rad: float
    edot_bound_rad_s: float
    achieved: dict[str, Any]
    diagnosis: tuple[str, ...]
    batch: Any = field(repr=False, default=None)
    viable_set: dict[str, Any] = field(default_factory=dict)
    gains: dict[str, Any] = field(default_factory=dict)
    falsification: dict[str, Any] | None = None
    settings: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the CLI's ``--json``)."""
        return {
            "robot": self.robot, "T_s": self.T_s, "samples": self.samples, "passed": self.passed,
            "failed": self.failed, "checks": self.checks, "worst": self.worst, "epsilon": self.epsilon,
            "e_bound_rad": self.e_bound_rad, "edot_bound_rad_s": self.edot_bound_rad_s,
            "achieved": self.achieved, "diagnosis": list(self.diagnosis), "viable_set": self.viable_set,
            "gains": self.gains, "falsification": self.falsification, "settings": self.settings,
            "check_definitions": CHECKS,
        }


def _per_run(batch, epsilon: float) -> dict[str, np.ndarray]:
    return {
        "converged": batch.completed & (batch.max_norm_x <= epsilon),
        "position": batch.min_position_margin_rad >= 0,
        "velocity": batch.min_velocity_margin_rad_s >= 0,
        "input": np.ones(batch.size, bool),
        "barrier": batch.completed.copy(),
    }


def build_viable_set(robot, box, T_s: float, *, q_star=None, sigma: Any = "lower", bound_settings=None,
                     progress: Callable[[str], None] | None = None):
    """:math:`\\mathcal S(T;u^*)` from the toolkit's bounds (local optimisation)."""
    from . import conditions
    from .bounds import compute_bounds
    from .dynamics import Dynamics
    from .viable_set import ViableSet

    dyn = Dynamics.load(robot)
    bounds = compute_bounds(dyn, box, bound_settings, progress=progress)
    system = conditions.SystemBounds.from_bounds(bounds, source="local optimisation (lower estimates)")
    return ViableSet.build(system, box, T_s, q_star=q_star, sigma=sigma), dyn


def _simulator(dyn, gains, box, q_star: np.ndarray):
    from controllers import ABFController, FourierReference, Simulator

    ref = FourierReference.set_point(q_star, name="set-point")
    return Simulator(dyn, ABFController(gains, box, ref))


def verify_viable_set(
    robot_name: str,
    T_s: float,
    *,
    samples: int = 200,
    inside: int = 20,
    seed: int = 0,
    margin_s: float = 2.0,
    gains=None,
    box_name: str | None = None,
    q_star=None,
    sigma: Any = "lower",
    bound_settings=None,
    threads: int = 2,
    falsify_evals: int = 0,
    progress: Callable[[str], None] | None = None,
) -> VerificationResult:
    """Simulate from the boundary (and the inside) of :math:`\\mathcal S(T;u^*)` and check Theorem 2.

    Parameters
    ----------
    robot_name
        Built-in robot name.
    T_s
        Prescribed time [s].
    samples
        Number of boundary points (position slice at :math:`\\dot q = 0`).
    inside
        Number of points drawn uniformly from the inside.
    seed
        Seed of the samples.
    margin_s
        Simulated time after :math:`T` [s].
    gains
        :class:`controllers.gains.ABFGains` (``T_s`` is replaced); default :func:`default_gains`.
    box_name
        Constraint box; default the robot's default box.
    q_star
        Set-point; default the origin.
    sigma
        :math:`\\sigma` of Theorem 1 (``"lower"``, ``"mid"`` or a number).
    bound_settings
        Settings of :func:`feasibility.bounds.compute_bounds`; default its defaults.
    threads
        Threads of the batch simulation.
    falsify_evals
        If positive, run :func:`falsify` with this many simulations.
    progress
        Called with a message at each stage; default logging at INFO.
    """
    from .robot import Robot

    say = progress or (lambda msg: log.info(msg))
    robot = Robot.from_name(robot_name)
    box = robot.box(box_name)
    say(f"bounds and viable set of {robot_name} at T = {T_s} s")
    vs, dyn = build_viable_set(robot, box, T_s, q_star=q_star, sigma=sigma, progress=say)
    g = default_gains(robot_name, T_s) if gains is None else gains.replace(T_s=T_s)
    q_s = np.asarray(vs.q_star, float)
    pts_b = vs.boundary_points(samples, seed)
    Q0 = [np.asarray(pts_b.q)]
    V0 = [np.asarray(pts_b.qdot)]
    kinds = ["boundary"] * samples
    if inside > 0:
        pts_i = vs.sample(inside, seed + 1)
        Q0.append(np.asarray(pts_i.q))
        V0.append(np.asarray(pts_i.qdot))
        kinds += ["inside"] * inside
    Q0a, V0a = np.vstack(Q0), np.vstack(V0)
    sim = _simulator(dyn, g, box, q_s)
    say(f"simulating {Q0a.shape[0]} runs of {T_s + margin_s:g} s")
    start = time.perf_counter()
    batch = sim.run_batch(Q0a, V0a, T_s + margin_s, threads=threads)
    wall = time.perf_counter() - start
    eps = g.epsilon()
    per = _per_run(batch, eps)
    ok_all = np.logical_and.reduce(list(per.values()))
    N = batch.size
    checks = {k: {"passed": int(v.sum()), "fraction": float(v.mean()), "definition": CHECKS[k]} for k, v in per.items()}
    score = np.where(batch.completed, batch.max_norm_x / eps, np.inf)
    order = np.lexsort((-score, ok_all))
    w = int(order[0])
    worst = _run_summary(batch, w, kinds[w], per, eps)
    done = batch.completed
    achieved = {
        "max_norm_e_at_T_rad": float(np.max(batch.norm_e_at_T_rad[done])) if done.any() else math.nan,
        "max_norm_edot_at_T_rad_s": float(np.max(batch.norm_edot_at_T_rad_s[done])) if done.any() else math.nan,
        "max_norm_e_after_T_rad": float(np.max(batch.max_norm_e_rad[done])) if done.any() else math.nan,
        "max_norm_edot_after_T_rad_s": float(np.max(batch.max_norm_edot_rad_s[done])) if done.any() else math.nan,
        "tightest_epsilon_supported": float(np.max(batch.max_norm_x[done])) if done.any() else math.nan,
        "bound_e_rad (varpi/Kp_min)": g.e_bound_rad,
        "bound_edot_rad_s (varpi(1+Kp_max/Kp_min))": g.edot_bound_rad_s,
        "saturated_runs": int(np.sum(batch.max_saturation_excess_Nm > 0)),
        "min_barrier_margin_rad_s": float(np.min(batch.min_barrier_margin)),
        "max_abs_u_Nm": float(np.max(batch.max_abs_u_Nm)),
    }
    diagnosis = _diagnose(batch, per, kinds, eps, g, box, q_s)
    res = VerificationResult(
        robot=robot_name, T_s=T_s, samples=N, passed=int(ok_all.sum()), failed=int(N - ok_all.sum()),
        checks=checks, worst=worst, epsilon=eps, e_bound_rad=g.e_bound_rad, edot_bound_rad_s=g.edot_bound_rad_s,
        achieved=achieved, diagnosis=diagnosis, batch=batch, viable_set=vs.to_dict(), gains=g.to_dict(),
        settings={"boundary_samples": samples, "inside_samples": inside, "seed": seed, "margin_s": margin_s,
                  "box": box.name, "dt_s": batch.info.get("dt_s"), "wall_s": wall,
                  "sampling": pts_b.how, "q_star": q_s.tolist(),
                  "radius_qdot0_rad": float(vs.radius().radius_rad)},
    )
    if falsify_evals > 0:
        fz = falsify(vs, sim, g, T_s, margin_s, start_q=Q0a[w] if kinds[w] == "boundary" else None,
                     evals=falsify_evals, seed=seed)
        res = VerificationResult(**{**res.__dict__, "falsification": fz})
    return res


def _run_summary(batch, i: int, kind: str, per: dict[str, np.ndarray], eps: float) -> dict[str, Any]:
    return {
        "index": i, "kind": kind, "q0_rad": batch.q0[i].tolist(), "v0_rad_s": batch.v0[i].tolist(),
        "failed_checks": [k for k, v in per.items() if not v[i]],
        "stop_reason": batch.stop_reason[i] or None, "t_stop_s": float(batch.t_stop_s[i]),
        "max_norm_x_after_T": float(batch.max_norm_x[i]), "ratio_to_epsilon": float(batch.max_norm_x[i] / eps),
        "norm_e_at_T_rad": float(batch.norm_e_at_T_rad[i]), "norm_edot_at_T_rad_s": float(batch.norm_edot_at_T_rad_s[i]),
        "min_position_margin_rad": float(batch.min_position_margin_rad[i]),
        "min_velocity_margin_rad_s": float(batch.min_velocity_margin_rad_s[i]),
        "min_barrier_margin_rad_s": float(batch.min_barrier_margin[i]),
        "max_saturation_excess_Nm": float(batch.max_saturation_excess_Nm[i]),
    }


def _diagnose(batch, per, kinds, eps, g, box, q_star=None) -> tuple[str, ...]:
    out: list[str] = []
    kinds_a = np.array(kinds)
    q_star = np.zeros(batch.q0.shape[1]) if q_star is None else np.asarray(q_star)
    # peak velocity the TBG reference itself demands from rest: sup|h1_dot| |e0_i| = (15/8)|e0_i|/T
    demand = (15.0 / 8.0) * np.abs(batch.q0 - q_star) / g.T_s + np.abs(batch.v0)
    over = np.any(demand > np.minimum(-box.nu_min, box.nu_max), axis=1)
    if over.any():
        vel_bad = ~per["velocity"]
        out.append(f"in {int(over.sum())} of {batch.size} runs the TBG reference alone asks for a joint speed "
                   f"(15/8)|e0_i|/T above nu+ ({int((over & vel_bad).sum())} of them left the velocity box): "
                   "Theorem 1's set does not bound the initial offset by nu+ T k2^-1 (its C4 reduces to the position "
                   "box at t0), so the set admits states the SIT constraints cannot serve: theory/bounds, not "
                   "implementation")
    for k, v in per.items():
        bad = ~v
        if not bad.any():
            continue
        where = f"{int(bad.sum())} runs ({int((bad & (kinds_a == 'boundary')).sum())} on the boundary, " \
                f"{int((bad & (kinds_a == 'inside')).sum())} inside)"
        if k == "barrier":
            sat = bad & (batch.max_saturation_excess_Nm > 0)
            out.append(f"barrier violated in {where}; {int(sat.sum())} of them saturated first. The proof bounds "
                       "||chi|| with u = tau (it assumes Pi has a positive lower bound r on its eigenvalues and a "
                       "bound mu on the lumped uncertainty that the input can dominate); when tau saturates, "
                       "the input cannot grow with K(t) and the barrier is not protected: theory (an unproved "
                       "assumption) rather than bounds or implementation")
        elif k == "velocity":
            out.append(f"velocity box left in {where}: the law has no term acting on the velocity bounds "
                       "(kappa, c and nu+- do not enter tau), so nothing in the controller enforces them; "
                       "the viable set bounds the TBG demand only. Theory/design")
        elif k == "position":
            out.append(f"position box left in {where}: as for the velocity box, the law does not act on it")
        elif k == "converged":
            out.append(f"||[e, e_dot]|| above epsilon after T in {where}")
    if not out:
        out.append("no failures: every run met every check")
    return tuple(out)


def falsify(vs, sim, gains, T_s: float, margin_s: float, *, start_q=None, evals: int = 40, seed: int = 0) -> dict[str, Any]:
    """Search the boundary (position slice, :math:`\\dot q = 0`) for the worst initial state.

    The boundary is parameterised by the direction :math:`d` on the unit sphere
    of position space, the state being the ray exit :math:`q^* + r(d)\\,d`
    (:meth:`~feasibility.viable_set.ViableSet.radius_along`). Nelder-Mead
    (scipy) maximises the badness
    :math:`\\max(\\max_{t \\ge T}\\|[e, \\dot e]\\|/\\epsilon,\\ 1 - \\min_t(\\varpi - \\|\\chi\\|)/\\varpi,\\
    1 - \\min \\text{box margins})`, with a stopped run scored 10.

    Parameters
    ----------
    vs
        The viable set (:class:`feasibility.viable_set.ViableSet`).
    sim
        Simulator of the set-point loop (:class:`controllers.simulator.Simulator`).
    gains
        The controller gains (for :math:`\\epsilon` and :math:`\\varpi`).
    T_s
        Prescribed time [s].
    margin_s
        Simulated time after :math:`T` [s].
    start_q
        Initial state to start the search from (its direction from
        :math:`q^*` is used); default a random direction.
    evals
        Largest number of simulations.
    seed
        Seed of the random starting direction.
    """
    from scipy.optimize import minimize

    n = vs.n
    q_s = np.asarray(vs.q_star, float)
    eps = gains.epsilon()
    history: list[dict[str, Any]] = []

    def state(d: np.ndarray) -> np.ndarray:
        d = d / max(np.linalg.norm(d), 1e-12)
        r = vs.radius_along(d) * (1 - 1e-9)
        return q_s + r * d

    def badness(d: np.ndarray) -> float:
        q0 = state(d)
        try:
            res = sim.run(q0, np.zeros(n), T_s + margin_s, record_every=1000)
        except Exception as exc:  # noqa: BLE001 - a failing start is reported, not fatal
            history.append({"q0_rad": q0.tolist(), "error": str(exc)})
            return -10.0
        if not res.completed:
            score = 10.0
        else:
            m = res.metrics
            b = sim.controller.box
            margins = min(np.min(res.q - b.theta_min), np.min(b.theta_max - res.q))
            score = max(m.max_norm_x / eps, 1 - float(np.min(gains.varpi - np.linalg.norm(res.chi, axis=1))) / gains.varpi,
                        1 - margins)
        history.append({"q0_rad": q0.tolist(), "score": score, "completed": res.completed})
        return -score

    rng = np.random.default_rng(seed)
    d0 = (start_q - q_s) if start_q is not None else rng.standard_normal(n)
    t0 = time.perf_counter()
    opt = minimize(badness, d0 / np.linalg.norm(d0), method="Nelder-Mead",
                   options={"maxfev": int(evals), "xatol": 1e-3, "fatol": 1e-6})
    best = max((h for h in history if "score" in h), key=lambda h: h["score"], default=None)
    return {
        "method": "Nelder-Mead over boundary directions (position slice, q_dot = 0)",
        "evaluations": len(history), "wall_s": time.perf_counter() - t0,
        "worst": best, "worst_score": None if best is None else best["score"],
        "score_definition": "max(max_{t>=T}||[e,e_dot]||/epsilon, 1 - min(varpi-||chi||)/varpi, 1 - min position margin); 10 if the run stopped",
        "violates": None if best is None else bool(best["score"] > 1.0),
        "errors": [h["error"] for h in history if "error" in h][:3],
    }
