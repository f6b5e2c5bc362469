"""Building blocks of a verification run: gains, the viable set, the simulator, the step check.

:func:`make_gains` states the controller gains of the runs (given by the
caller: the general toolkit knows no robot's gains), :func:`build_viable_set`
builds :math:`\\mathcal S(T;u^*)` from the toolkit's bounds,
:func:`make_simulator` the set-point loop (optionally disturbed),
:func:`reference_demand` what the TBG reference itself asks of speed and torque,
and :func:`step_converged_batch` repeats runs at halved steps until their
verdicts stop changing.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np

from controllers import ABFController, FourierReference, Simulator
from controllers.abf import tbg_values
from controllers.gains import ABFGains

from ..errors import InputError

__all__ = [
    "ReferenceDemand", "make_gains", "reference_demand", "step_converged_batch", "build_viable_set",
    "make_simulator", "stack_batches",
]

log = logging.getLogger(__name__)

def make_gains(T_s: float, base: ABFGains | None = None, **overrides: Any) -> ABFGains:
    """Controller gains for the runs: ``base`` with ``overrides``, or the overrides alone.

    Parameters
    ----------
    T_s
        Prescribed time [s].
    base
        Gains to start from (``T_s`` is replaced); ``None`` needs ``Kp``, ``varrho``
        and ``varpi`` among the overrides.
    **overrides
        Fields of :class:`controllers.gains.ABFGains` to change.

    Raises
    ------
    InputError
        If no base is given and ``Kp``, ``varrho`` or ``varpi`` is missing.
    """
    if base is not None:
        return dataclasses.replace(base, T_s=T_s, **overrides) if overrides else base.replace(T_s=T_s)
    missing = [k for k in ("Kp", "varrho", "varpi") if k not in overrides]
    if missing:
        raise InputError("gains", "not given",
                         f"give the controller's {', '.join(missing)} (--Kp, --varrho, --varpi on the command line)")
    return ABFGains(T_s=T_s, name="verification", source="given by the user", **overrides)


def build_viable_set(robot, box, T_s: float, *, q_star=None, sigma: Any = "lower", bound_settings=None,
                     reference_speed: bool = False, progress: Callable[[str], None] | None = None, system=None):
    """:math:`\\mathcal S(T;u^*)` from the toolkit's bounds (local optimisation).

    Parameters
    ----------
    robot
        A :class:`feasibility.robot.Robot`.
    box
        Its constraint box.
    T_s
        Prescribed time [s].
    q_star
        Set-point [rad]; default the origin.
    sigma
        :math:`\\sigma` of Theorem 1 (``"lower"``, ``"mid"`` or a number).
    bound_settings
        Settings of :func:`feasibility.bounds.compute_bounds`.
    reference_speed
        Add the toolkit's reference-speed rows
        (:meth:`feasibility.viable_set.ViableSet.build`); ``False`` is the printed set.
    progress
        Called with a message at each stage.
    system
        The :class:`~feasibility.conditions.SystemBounds` to build on (e.g. a
        report's, computed once for all its times); default computed here
        by :func:`feasibility.bounds.compute_bounds` with ``bound_settings``.

    Returns
    -------
    viable_set, dynamics, system
        The :class:`~feasibility.viable_set.ViableSet`, the
        :class:`~feasibility.dynamics.Dynamics` it was built with and the
        :class:`~feasibility.conditions.SystemBounds` behind it.
    """
    from .. import conditions
    from ..bounds import compute_bounds
    from ..dynamics import Dynamics
    from ..viable_set import ViableSet

    dyn = Dynamics.load(robot)
    if system is None:
        bounds = compute_bounds(dyn, box, bound_settings, progress=progress)
        system = conditions.SystemBounds.from_bounds(bounds, source="local optimisation (lower estimates)")
    vs = ViableSet.build(system, box, T_s, q_star=q_star, sigma=sigma, reference_speed=reference_speed)
    return vs, dyn, system


def make_simulator(dyn, gains, box, q_star: np.ndarray, disturbance: Any = None):
    """The set-point loop: the ABF law tracking :math:`q^*` on the plant ``dyn``.

    Parameters
    ----------
    dyn
        Plant dynamics (:class:`feasibility.dynamics.Dynamics`).
    gains
        Controller gains (:class:`controllers.gains.ABFGains`).
    box
        Constraint box of the law.
    q_star
        Set-point [rad].
    disturbance
        A :class:`controllers.plant.Disturbance`; default none.
    """
    ref = FourierReference.set_point(q_star, name="set-point")
    return Simulator(dyn, ABFController(gains, box, ref), disturbance=disturbance)


# ---------------------------------------------------------------------------
# what the TBG reference itself asks of the robot
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ReferenceDemand:
    """Speed and torque that the TBG reference of each run demands, against the box.

    For a set-point :math:`q^*` the controller drives :math:`q` along
    :math:`q^d(t) = q^* + h_1(t)e_0 + h_2(t)\\dot e_0` (eq. ``ptcuel_error_refs``),
    whose inverse dynamics is

    .. math::

        \\tau^d = M(q^d)\\ddot q^d + C(q^d, \\dot q^d)\\dot q^d + G(q^d) + F(\\dot q^d)
        \\qquad \\text{(eq. ptcuel_eom, } d = 0\\text{)}.

    A ratio above 1 means that even exact tracking of the reference leaves the
    velocity box (``speed_ratio``) or needs an input outside the input box
    (``torque_ratio``), joint by joint.

    Attributes
    ----------
    speed_ratio
        :math:`\\max_{t,i}` of :math:`\\dot q^d_i/\\nu^+_i` (or :math:`\\dot q^d_i/\\nu^-_i`
        where negative), ``(N,)``.
    speed_joint
        Joint (0-based) where it is attained, ``(N,)``.
    torque_ratio
        :math:`\\max_{t,i}` of :math:`\\tau^d_i/u^+_i` (or :math:`\\tau^d_i/u^-_i`), ``(N,)``.
    torque_joint
        Joint (0-based) where it is attained, ``(N,)``.
    torque_t_s
        Time of that maximum [s], ``(N,)``.
    gravity_ratio_t0
        The same ratio for :math:`G(q_0)` alone (the torque needed to hold the
        initial pose), ``(N,)``.
    samples
        Time samples on :math:`[t_0, t_0 + T]`.
    """

    speed_ratio: np.ndarray
    speed_joint: np.ndarray
    torque_ratio: np.ndarray
    torque_joint: np.ndarray
    torque_t_s: np.ndarray
    gravity_ratio_t0: np.ndarray
    samples: int


def _box_ratio(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    # x / hi where x >= 0, x / lo where x < 0 (lo < 0 < hi): 1 is the edge of the box
    return np.where(x >= 0, x / hi, x / lo)


def reference_demand(dyn, box, q_star, Q0: np.ndarray, V0: np.ndarray, T_s: float, *, t0_s: float = 0.0,
                     samples: int = 201) -> ReferenceDemand:
    """Speed and torque the TBG reference demands from each initial state (see :class:`ReferenceDemand`).

    Parameters
    ----------
    dyn
        Plant dynamics with casadi ``rnea``, ``G`` and ``F`` (:class:`feasibility.dynamics.Dynamics`).
    box
        State and input limits.
    q_star
        Set-point [rad].
    Q0, V0
        Initial states [rad], [rad/s], ``(N, n)``.
    T_s
        Prescribed time [s].
    t0_s
        Initial time [s].
    samples
        Equally spaced times on :math:`[t_0, t_0 + T]` (odd counts include the
        midpoint, where :math:`|\\dot h_1|` peaks).
    """
    Q0 = np.atleast_2d(np.asarray(Q0, float))
    V0 = np.atleast_2d(np.asarray(V0, float))
    N, n = Q0.shape
    E0 = Q0 - np.asarray(q_star, float).reshape(1, n)
    ts = t0_s + np.linspace(0.0, T_s, int(samples))
    H = np.array([tbg_values(t, t0_s, T_s) for t in ts])  # (K, 6)
    # (K, N, n) reference position, velocity, acceleration
    qd = q_star + H[:, 0, None, None] * E0 + H[:, 3, None, None] * V0
    vd = H[:, 1, None, None] * E0 + H[:, 4, None, None] * V0
    ad = H[:, 2, None, None] * E0 + H[:, 5, None, None] * V0
    K = ts.size
    flat = lambda a: a.reshape(K * N, n).T  # noqa: E731
    tau = np.array(dyn.rnea.map(K * N)(flat(qd), flat(vd), flat(ad))) + np.array(dyn.F.map(K * N)(flat(vd)))
    tau = tau.T.reshape(K, N, n)
    sp = _box_ratio(vd, box.nu_min, box.nu_max)  # (K, N, n)
    tr = _box_ratio(tau, box.u_min, box.u_max)
    sp_run = sp.max(axis=0)  # (N, n)
    tr_flat = tr.transpose(1, 0, 2).reshape(N, K * n)
    k_best = np.argmax(tr_flat, axis=1)
    g0 = np.array(dyn.G.map(N)(Q0.T)).T
    return ReferenceDemand(
        speed_ratio=sp_run.max(axis=1), speed_joint=np.argmax(sp_run, axis=1),
        torque_ratio=tr_flat.max(axis=1), torque_joint=k_best % n, torque_t_s=ts[k_best // n],
        gravity_ratio_t0=_box_ratio(g0, box.u_min, box.u_max).max(axis=1), samples=int(samples),
    )


def _merge_batch(base, new, idx: np.ndarray):
    """``base`` with the runs ``idx`` replaced by the rows of ``new`` (same order)."""
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(base):
        old = getattr(base, f.name)
        if f.name in ("info", "trajectories"):
            continue
        if f.name in ("metrics", "stop_reason"):
            lst = list(old)
            for j, i in enumerate(idx):
                lst[int(i)] = getattr(new, f.name)[j]
            changes[f.name] = tuple(lst)
        else:
            arr = np.array(old, copy=True)
            arr[idx] = np.asarray(getattr(new, f.name))
            changes[f.name] = arr
    return dataclasses.replace(base, **changes, trajectories=None)


def _take(batch: Any, idx: np.ndarray):
    """The runs ``idx`` of ``batch``."""
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(batch):
        if f.name in ("info", "trajectories"):
            continue
        v = getattr(batch, f.name)
        changes[f.name] = tuple(v[int(i)] for i in idx) if isinstance(v, tuple) else np.asarray(v)[idx]
    return dataclasses.replace(batch, **changes, trajectories=None)


def stack_batches(parts: Sequence[tuple[np.ndarray, Any]], size: int):
    """One batch of ``size`` runs from batches of disjoint runs: ``parts`` is ``(indices, batch)`` pairs.

    Parameters
    ----------
    parts
        Pairs of run indices into the result and the batch holding those runs (same order).
    size
        Number of runs of the result.
    """
    b0 = parts[0][1]
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(b0):
        if f.name in ("info", "trajectories"):
            continue
        if f.name in ("metrics", "stop_reason"):
            lst: list[Any] = [None] * size
            for idx, b in parts:
                for j, i in enumerate(idx):
                    lst[int(i)] = getattr(b, f.name)[j]
            changes[f.name] = tuple(lst)
        else:
            a0 = np.asarray(getattr(b0, f.name))
            arr = np.zeros((size,) + a0.shape[1:], a0.dtype)
            for idx, b in parts:
                arr[np.asarray(idx, int)] = np.asarray(getattr(b, f.name))
            changes[f.name] = arr
    info = dict(b0.info)
    info["parts"] = [dict(b.info, runs=len(idx)) for idx, b in parts]
    return dataclasses.replace(b0, **changes, trajectories=None, info=info)


def step_converged_batch(sim, Q0: np.ndarray, V0: np.ndarray, t_final_s: float,
                         verdicts: Callable[[Any], dict[str, np.ndarray]], *, halvings: int = 3, threads: int = 2,
                         seed: int = 0, progress: Callable[[str], None] | None = None):
    """A batch whose every verdict holds under step halving.

    The default step (:meth:`controllers.simulator.Simulator.default_step`)
    resolves the fastest mode at the initial state, where :math:`\\chi = 0`.
    Near the barrier the gain :math:`\\varrho/(\\varpi - \\|\\chi\\|)` grows
    without bound and the loop stiffens, so a fixed step can cross the
    barrier at an RK4 stage, or leave a box, where the exact solution does
    not. All runs are therefore repeated at :math:`h/2`; those whose pass/fail
    pattern (``verdicts``) changed are repeated at
    :math:`h/4`, and so on, up to ``halvings`` times. Each run's result is
    taken at the finest step it was run with.

    Parameters
    ----------
    sim
        The simulator.
    Q0, V0
        Initial states [rad], [rad/s], ``(N, n)``.
    t_final_s
        End time [s].
    verdicts
        Maps a batch to its per-check pass arrays (name to ``(N,)`` booleans),
        e.g. ``lambda b: run_margins(b, ...).passes()``.
    halvings
        Largest number of halvings (0: the default step only).
    threads
        Threads of the batch simulation.
    seed
        Seed of the random inputs (:meth:`controllers.simulator.Simulator.run_batch`).
    progress
        Called with a message per level.

    Returns
    -------
    batch, steps
        The merged :class:`~controllers.result.BatchResult` and a summary:
        the default and finest steps, runs and changed patterns per level,
        the step each run ended at, the runs whose pattern still changed at
        the last level, and the runs whose pattern at the default step
        differs from the final one.
    """
    say = progress or (lambda msg: log.info(msg))
    def outcomes(b: Any) -> tuple[list[str], np.ndarray]:
        v = verdicts(b)
        return list(v), np.stack([np.asarray(x, bool) for x in v.values()], axis=1)

    random = bool(sim.disturbance.has_random_part or sim.noise is not None)
    b0 = sim.run_batch(Q0, V0, t_final_s, threads=threads, seed=seed)
    h0 = float(b0.info["dt_s"])
    names, first = outcomes(b0)
    batch = b0
    N = b0.size
    level = np.zeros(N, int)
    levels = [{"dt_s": h0, "runs": N, "changed": None}]
    active = np.arange(N)
    for k in range(1, int(halvings) + 1):
        h = h0 / 2**k
        say(f"step check: {active.size} runs at dt = {h:.4g} s")
        if random:
            # run i draws its inputs from SeedSequence([seed, i]): re-run the whole batch so that every run
            # sees the same disturbance realisation at every step
            bk = _take(sim.run_batch(Q0, V0, t_final_s, dt_s=h, threads=threads, seed=seed), active)
        else:
            bk = sim.run_batch(Q0[active], V0[active], t_final_s, dt_s=h, threads=threads, seed=seed)
        changed = np.any(outcomes(batch)[1][active] != outcomes(bk)[1], axis=1)
        batch = _merge_batch(batch, bk, active)
        level[active] = k
        levels.append({"dt_s": h, "runs": int(active.size), "changed": int(changed.sum())})
        active = active[changed]
        if active.size == 0:
            break
    unconverged = active if halvings > 0 else np.array([], int)
    final = outcomes(batch)[1]
    flips = {name: {"fail_only_at_default_step": int(np.sum(~first[:, j] & final[:, j])),
                    "pass_only_at_default_step": int(np.sum(first[:, j] & ~final[:, j]))}
             for j, name in enumerate(names)}
    steps = {
        "default_dt_s": h0, "finest_dt_s": float(h0 / 2 ** int(level.max())), "levels": levels,
        "dt_s_per_run": (h0 / 2.0**level).tolist(), "unconverged_runs": [int(i) for i in unconverged],
        "changed_from_default_step": [int(i) for i in np.flatnonzero(np.any(first != final, axis=1))],
        "flips_by_check": flips,
    }
    return batch, steps

