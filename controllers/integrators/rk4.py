"""Compiled fixed-step RK4: one run, or many runs as one threaded map.

The step (:func:`build_step`) is classical Runge-Kutta with the controller
evaluated at every stage; it checks the barrier :math:`\\|\\chi\\| < \\varpi` at
every stage, stops the run at the start of a step where it fails (the gain
:math:`K(t)` would change sign), and updates the running statistics of
:mod:`controllers.integrators.accumulators`. The closed loop composes ``m``
steps per sample period and ``r`` sample periods per compiled call
(:meth:`controllers.simulator.ClosedLoop.chunk`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import casadi as ca
import numpy as np

from feasibility.errors import InputError

from ..law import SymbolicForm
from ..result import BatchResult, SimulationResult
from .accumulators import BIG, STOP_CODES, Accumulators
from .base import Integrator, RunContext, RunSetup, result_outputs

__all__ = ["build_step", "CompiledRK4", "run_batch"]

RightHandSide = Callable[[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX], tuple[ca.SX, dict[str, ca.SX]]]


def build_step(n: int, H: int, n_p: int, law: SymbolicForm, acc: Accumulators, rhs: RightHandSide,
               literal: bool, *, stop_at_state_limits: bool = False) -> ca.Function:
    """``(xa, w, nz, h, p) -> xa_next``: one RK4 step of the closed loop with its bookkeeping.

    .. math::

        x_{k+1} = x_k + \\tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4)

    with the four stages of classical Runge-Kutta; the step is taken only if
    the law's barrier margin (ABF: :math:`\\varpi - \\|\\chi\\|`) is positive at
    every stage (and, for a law singular at :math:`z_i = 0` such as the literal
    ABF law, every entry of :math:`z` stays positive), the new state is finite
    and, with ``stop_at_state_limits``, inside the box; otherwise the state is
    frozen and the stop recorded.

    Parameters
    ----------
    n
        Number of joints.
    H
        Number of reference harmonics.
    n_p
        Length of the parameter vector ``p``.
    law
        The law's symbolic form (its reference, limits, window and monitors
        read ``p``).
    acc
        The accumulator layout appended to the state.
    rhs
        ``(t, x, w, nz, p) -> (xdot, terms)``, the closed loop's right-hand
        side and the law's terms (``barrier_margin``, ``tau``, the applied
        ``u``, and what :meth:`~controllers.law.SymbolicForm.monitors` reads).
    literal
        Whether the law is singular where an entry of its state reaches 0
        (:attr:`~controllers.law.SymbolicForm.positive_state`; stop there).
    stop_at_state_limits
        Stop the run at the first step whose new state leaves the position
        or velocity box (codes 4, 5) instead of only recording it.
    """
    A = acc
    nx = 2 * n + law.state_size
    xa = ca.SX.sym("xa", nx + A.size)
    w = ca.SX.sym("w", n)
    nz = ca.SX.sym("nz", 2 * n)
    h = ca.SX.sym("h")
    p = ca.SX.sym("p", n_p)
    x, a = xa[:nx], xa[nx:]
    t = A.get(a, "t")
    k1, T1 = rhs(t, x, w, nz, p)
    x2 = x + 0.5 * h * k1
    k2, T2 = rhs(t + 0.5 * h, x2, w, nz, p)
    x3 = x + 0.5 * h * k2
    k3, T3 = rhs(t + 0.5 * h, x3, w, nz, p)
    x4 = x + h * k3
    k4, T4 = rhs(t + h, x4, w, nz, p)
    x_new = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)

    margin = ca.fmin(ca.fmin(T1["barrier_margin"], T2["barrier_margin"]), ca.fmin(T3["barrier_margin"], T4["barrier_margin"]))
    barrier_ok = margin > 0
    if literal:
        zmin = ca.mmin(ca.vertcat(x[2 * n :], x2[2 * n :], x3[2 * n :], x4[2 * n :], x_new[2 * n :]))
        slack_ok = zmin > 0
    else:
        slack_ok = ca.SX(1)
    finite = ca.sum1(ca.fabs(x_new)) < BIG
    stopped = A.get(a, "stopped")
    running = stopped < 0.5
    pc = p[: law.parameter_size]
    L = law.limits(pc)
    t_new = t + h
    qn, vn = x_new[:n], x_new[n : 2 * n]
    pos_margin = ca.mmin(ca.vertcat(qn - L["theta_min"], L["theta_max"] - qn))
    vel_margin = ca.mmin(ca.vertcat(vn - L["nu_min"], L["nu_max"] - vn))
    ok = ca.logic_and(ca.logic_and(barrier_ok, slack_ok), finite)
    code = ca.if_else(ca.logic_not(barrier_ok), 1, ca.if_else(ca.logic_not(slack_ok), 2, 3))
    if stop_at_state_limits:
        pos_ok, vel_ok = pos_margin >= 0, vel_margin >= 0
        code = ca.if_else(ok, ca.if_else(ca.logic_not(pos_ok), 4, 5), code)
        ok = ca.logic_and(ok, ca.logic_and(pos_ok, vel_ok))
    advance = ca.logic_and(running, ok)
    stop_now = ca.logic_and(running, ca.logic_not(ok))

    qr, qdr = law.reference(t_new, pc)
    e, ed = qn - qr, vn - qdr
    ne, ned = ca.norm_2(e), ca.norm_2(ed)
    nx_ = ca.sqrt(ca.sumsqr(e) + ca.sumsqr(ed))
    in_win = t_new >= law.window_start(pc) - 1e-9

    out = []
    upd: dict[str, ca.SX] = {}
    upd["t"] = ca.if_else(advance, t_new, t)
    upd["stopped"] = ca.if_else(stop_now, 1, stopped)
    upd["t_stop"] = ca.if_else(stop_now, t, A.get(a, "t_stop"))
    upd["stop_code"] = ca.if_else(stop_now, code, A.get(a, "stop_code"))
    win = ca.logic_and(advance, in_win)
    upd["cnt"] = A.get(a, "cnt") + ca.if_else(win, 1, 0)
    for name, val in (("max_abs_e", ca.fabs(e)), ("max_abs_ed", ca.fabs(ed))):
        upd[name] = ca.if_else(win, ca.fmax(A.get(a, name), val), A.get(a, name))
    for name, val in (("sum_abs_e", ca.fabs(e)), ("sum_sq_e", e**2), ("sum_abs_ed", ca.fabs(ed)), ("sum_sq_ed", ed**2)):
        upd[name] = A.get(a, name) + ca.if_else(win, val, ca.SX.zeros(n))
    for name, val in (("max_norm_e", ne), ("max_norm_ed", ned), ("max_norm_x", nx_)):
        upd[name] = ca.if_else(win, ca.fmax(A.get(a, name), val), A.get(a, name))
    first_T = ca.logic_and(win, A.get(a, "seen_T") < 0.5)
    upd["norm_e_T"] = ca.if_else(first_T, ne, A.get(a, "norm_e_T"))
    upd["norm_ed_T"] = ca.if_else(first_T, ned, A.get(a, "norm_ed_T"))
    upd["seen_T"] = ca.if_else(first_T, 1, A.get(a, "seen_T"))

    def track_min(prefix: str, value: ca.SX, t_at: ca.SX, min_name: str) -> None:
        viol = ca.logic_and(advance, value < 0)
        upd[min_name] = ca.if_else(advance, ca.fmin(A.get(a, min_name), value), A.get(a, min_name))
        upd[f"t_{prefix}"] = ca.if_else(ca.logic_and(viol, A.get(a, f"t_{prefix}") < 0), t_at, A.get(a, f"t_{prefix}"))
        upd[f"n_{prefix}"] = A.get(a, f"n_{prefix}") + ca.if_else(viol, 1, 0)

    track_min("pos", pos_margin, t_new, "min_pos")
    track_min("vel", vel_margin, t_new, "min_vel")
    mon = law.monitors(T1)
    track_min("slack", mon["slack"] if mon["slack"] is not None else ca.SX(BIG), t, "min_slack")
    track_min("dyn", mon["dynamic_bound"] if mon["dynamic_bound"] is not None else ca.SX(BIG), t, "min_dyn")
    excess = ca.mmax(ca.vertcat(T1["tau"] - L["u_max"], L["u_min"] - T1["tau"]))
    sat = ca.logic_and(advance, excess > 0)
    upd["max_sat"] = ca.if_else(sat, ca.fmax(A.get(a, "max_sat"), excess), A.get(a, "max_sat"))
    upd["t_sat"] = ca.if_else(ca.logic_and(sat, A.get(a, "t_sat") < 0), t, A.get(a, "t_sat"))
    upd["n_sat"] = A.get(a, "n_sat") + ca.if_else(sat, 1, 0)
    upd["min_barrier"] = ca.fmin(A.get(a, "min_barrier"), ca.if_else(running, margin, BIG))
    upd["max_abs_u"] = ca.if_else(advance, ca.fmax(A.get(a, "max_abs_u"), ca.mmax(ca.fabs(T1["u"]))), A.get(a, "max_abs_u"))
    gain = mon["gain"] if mon["gain"] is not None else ca.SX(0)
    upd["max_K"] = ca.if_else(advance, ca.fmax(A.get(a, "max_K"), gain), A.get(a, "max_K"))

    for name in A.slices:
        out.append(upd[name])
    x_out = ca.if_else(advance, x_new, x)
    xa_out = ca.vertcat(x_out, *out)
    return ca.Function("cl_step", [xa, w, nz, h, p], [xa_out], ["xa", "w", "nz", "h", "p"], ["xa_next"])


def _result(ctx: RunContext, REC: np.ndarray, NZ: np.ndarray, s: RunSetup, h: float, m: int, t_final_s: float,
            t0_s: float, wall: float) -> SimulationResult:
    n, nx = ctx.n, ctx.loop.nx
    A = ctx.loop.acc
    t = REC[:, nx + A.slices["t"].start]
    final = REC[-1, nx:].copy()
    # drop repeated samples after a stop
    keep = np.concatenate([[True], np.diff(t) > 0])
    REC, t = REC[keep], t[keep]
    X = REC[:, :nx]
    idx = np.minimum(np.round((t - t0_s) / ctx.sample_period_s).astype(int), NZ.shape[0] - 1)
    nzs = NZ[idx] if ctx.noise is not None else np.zeros((t.size, 2 * n))
    named = ctx.loop.evaluate_named(t, X, nzs if ctx.noise is not None else None, s.p, ctx.compiled)
    qr, qdr, _ = ctx.law.reference.evaluate(t)
    events, completed = A.events(final)
    metrics = A.metrics(final, t0_s + ctx.law.T_s)
    return SimulationResult(
        t_s=t, q=X[:, :n], v=X[:, n : 2 * n], q_ref=qr, v_ref=qdr, **result_outputs(named, t.size, n),
        events=events, metrics=metrics, completed=completed, t_final_s=t_final_s, dt_s=h,
        method=CompiledRK4.name, info=ctx.info(s, h, m, wall),
    )


@dataclass(frozen=True)
class CompiledRK4(Integrator):
    """Compiled fixed-step RK4 (the default method, ``"rk4"``).

    Parameters
    ----------
    record_every
        Record one sample every ``record_every`` sample periods.
    chunk_samples
        Sample periods per compiled call (larger amortises the call overhead).
    """

    record_every: int = 1
    chunk_samples: int = 200

    name = "rk4"

    def run(self, context: RunContext, q0: Sequence[float], v0: Sequence[float], t_final_s: float, *,
            t0_s: float = 0.0, c: float | None = None, dt_s: float | None = None) -> SimulationResult:
        """Simulate one run (see :meth:`Integrator.run`).

        Parameters
        ----------
        context
            The simulator's fixed parts.
        q0, v0
            Initial true state [rad], [rad/s].
        t_final_s
            End time [s].
        t0_s
            Initial time [s].
        c
            Safety margin (see :meth:`ABFController.start`).
        dt_s
            Step [s], must divide the sample period; default from the fastest mode.
        """
        ctx = context
        n = ctx.n
        n_samples = ctx.n_samples(t0_s, t_final_s)
        W, NZ = ctx.random_inputs(n_samples + 1, None, None)
        s = ctx.setup(q0, v0, t0_s, c, NZ[0] if ctx.noise is not None else None)
        h, m = ctx.steps(s.x0[:n], s.x0[n : 2 * n], t0_s, dt_s)
        stride = max(1, int(self.record_every))
        r = self.chunk_samples
        fn = ctx.loop.chunk(m, r, ctx.compiled)
        xa = np.concatenate([s.x0, ctx.loop.acc.initial(t0_s)]).reshape(-1, 1)
        pd = s.p.reshape(-1, 1)
        n_chunks = int(math.ceil(n_samples / r))
        # random inputs as (channels, samples) arrays, padded to whole chunks, so
        # that the loop below only slices numpy arrays and calls compiled code
        WT = np.zeros((n, n_chunks * r))
        NZT = np.zeros((2 * n, n_chunks * r))
        WT[:, :n_samples] = W[:n_samples].T
        NZT[:, :n_samples] = NZ[:n_samples].T
        rec = [xa[:, 0].copy()]
        stop_row = ctx.loop.nx + ctx.loop.acc.slices["stopped"].start
        start = time.perf_counter()
        for b in range(n_chunks):
            sl = slice(b * r, (b + 1) * r)
            XAn = np.array(fn(xa, WT[:, sl], NZT[:, sl], h, pd))
            xa = XAn[:, -1:]
            n_valid = min(r, n_samples - b * r)
            k = b * r + 1 + np.arange(n_valid)
            cols = np.flatnonzero((k % stride == 0) | (k == n_samples))
            rec.append(XAn[:, cols].T)
            if XAn[stop_row, -1] > 0.5:
                # the frozen state holds the stop time and the accumulators; keep it
                # even if the stride skipped it (the result reads its events from it)
                rec.append(XAn[:, -1:].T)
                break
        wall = time.perf_counter() - start
        REC = np.vstack([rec[0].reshape(1, -1)] + rec[1:])
        return _result(ctx, REC, NZ, s, h, m, t_final_s, t0_s, wall)


def _run_ids(run_ids: Sequence[int] | None, N: int) -> list[int]:
    if run_ids is None:
        return list(range(N))
    ids = [int(i) for i in np.asarray(run_ids).reshape(-1)]
    if len(ids) != N or len(set(ids)) != N or min(ids, default=0) < 0:
        raise InputError("run_ids", list(run_ids)[:8], f"need {N} distinct non-negative integers (one per run)")
    return ids


def run_batch(
    context: RunContext,
    Q0: np.ndarray,
    V0: np.ndarray,
    t_final_s: float,
    *,
    t0_s: float = 0.0,
    c: float | None = None,
    dt_s: float | None = None,
    seed: int = 0,
    run_ids: Sequence[int] | None = None,
    threads: int = 2,
    chunk_samples: int = 50,
    keep_trajectories: bool = False,
    progress: Callable[[float], None] | None = None,
) -> BatchResult:
    """Run many initial states with one compiled, threaded map of the RK4 loop.

    Parameters
    ----------
    context
        The simulator's fixed parts.
    Q0, V0
        Initial states, ``(N, n)``.
    t_final_s
        End time [s].
    t0_s
        Initial time [s].
    c
        Safety margin of every run (see :meth:`ABFController.start`).
    dt_s
        Common step; default the smallest default step over (up to eight of) the batch.
    seed
        Run ``i`` draws its random inputs from ``SeedSequence([seed, run_ids[i]])``.
    run_ids
        Identity of each run in its random inputs, ``(N,)`` distinct non-negative
        integers; default ``0 .. N-1``. A run's inputs depend on ``seed`` and its
        id only, so a subset of a batch (a step-halving level, a chunk of a
        campaign) run with the ids it had in the batch sees the same inputs.
    threads
        Threads of the map.
    chunk_samples
        Sample periods per compiled call.
    keep_trajectories
        Record every ``chunk_samples``-th sample of each run (coarse).
    progress
        Called with the fraction done after each call.
    """
    ctx = context
    n = ctx.n
    Q0 = np.atleast_2d(np.asarray(Q0, float))
    V0 = np.atleast_2d(np.asarray(V0, float))
    if Q0.shape != V0.shape or Q0.shape[1] != n:
        raise InputError("Q0/V0", (Q0.shape, V0.shape), f"need two arrays of shape (N, {n})")
    N = Q0.shape[0]
    n_samples = ctx.n_samples(t0_s, t_final_s)
    ids = _run_ids(run_ids, N)
    random = ctx.disturbance.has_random_part or ctx.noise is not None
    rngs_d = [np.random.default_rng(np.random.SeedSequence([seed, i, 0])) for i in ids] if random else [None] * N
    rngs_n = [np.random.default_rng(np.random.SeedSequence([seed, i, 1])) for i in ids] if random else [None] * N
    setups = []
    first_noise = []
    for i in range(N):
        nz0 = ctx.noise.samples(1, rngs_n[i])[0] if ctx.noise is not None else None
        first_noise.append(nz0)
        setups.append(ctx.setup(Q0[i], V0[i], t0_s, c, nz0))
    if dt_s is None:
        ms = [ctx.default_step(Q0[i], V0[i], t0_s)[1] for i in range(min(N, 8))]
        m = max(ms)
        h = ctx.sample_period_s / m
    else:
        h, m = ctx.steps(Q0[0], V0[0], t0_s, dt_s)
    r = max(1, int(chunk_samples))
    fn = ctx.loop.chunk(m, r, ctx.compiled, final_only=True)
    fmap = fn.map(N, "thread", max(1, int(threads)))
    XA = np.stack([np.concatenate([s.x0, ctx.loop.acc.initial(t0_s)]) for s in setups], axis=1)
    P = np.stack([s.p for s in setups], axis=1)
    n_chunks = int(math.ceil(n_samples / r))
    traj: list[list[np.ndarray]] = [[XA[:, i].copy()] for i in range(N)] if keep_trajectories else []
    nzW = np.zeros((n, r * N))
    nzN = np.zeros((2 * n, r * N))
    stop_row = ctx.loop.nx + ctx.loop.acc.slices["stopped"].start
    start = time.perf_counter()
    for b in range(n_chunks):
        if random:
            for i in range(N):
                Wi, NZi = ctx.random_inputs(r, rngs_d[i], rngs_n[i])
                if b == 0 and ctx.noise is not None:
                    NZi[0] = first_noise[i]
                nzW[:, i * r : (i + 1) * r] = Wi.T
                nzN[:, i * r : (i + 1) * r] = NZi.T
        rem = n_samples - b * r
        if rem >= r:
            XA = np.array(fmap(XA, nzW, nzN, h, P))
        else:
            # last, partial chunk: stop at t_final_s, not at the chunk's end
            f_all = ctx.loop.chunk(m, r, ctx.compiled).map(N, "thread", max(1, int(threads)))
            XA = np.array(f_all(XA, nzW, nzN, h, P))[:, rem - 1 :: r]
        if keep_trajectories:
            for i in range(N):
                traj[i].append(XA[:, i].copy())
        if progress is not None:
            progress((b + 1) / n_chunks)
        if np.all(XA[stop_row] > 0.5):
            break
    wall = time.perf_counter() - start
    return _batch_result(ctx, XA, Q0, V0, setups, traj, h, m, t_final_s, t0_s, wall)


def _batch_result(ctx: RunContext, XA: np.ndarray, Q0: np.ndarray, V0: np.ndarray, setups: list[RunSetup],
                  traj: list[list[np.ndarray]], h: float, m: int, t_final_s: float, t0_s: float,
                  wall: float) -> BatchResult:
    A, nx, n = ctx.loop.acc, ctx.loop.nx, ctx.n
    N = XA.shape[1]
    col = lambda name: XA[nx + A.slices[name].start]  # noqa: E731
    stopped = col("stopped") > 0.5
    reasons = tuple(STOP_CODES.get(int(round(c)), "non_finite") if s else "" for s, c in zip(stopped, col("stop_code")))
    t_stop = np.where(stopped, col("t_stop"), t_final_s)
    qr, qdr, _ = ctx.law.reference.evaluate(col("t"))
    qf, vf = XA[:n].T, XA[n : 2 * n].T
    metrics = tuple(A.metrics(XA[nx:, i], t0_s + ctx.law.T_s) for i in range(N))
    trajectories = None
    if traj:
        results = []
        for i in range(N):
            REC = np.array(traj[i])
            final_i = REC[-1, nx:].copy()
            tt = REC[:, nx + A.slices["t"].start]
            keep = np.concatenate([[True], np.diff(tt) > 0])
            REC, tt = REC[keep], tt[keep]
            q_r, v_r, _ = ctx.law.reference.evaluate(tt)
            named = ctx.loop.evaluate_named(tt, REC[:, :nx], None, setups[i].p, ctx.compiled)
            ev, comp = A.events(final_i)
            results.append(SimulationResult(
                t_s=tt, q=REC[:, :n], v=REC[:, n : 2 * n], q_ref=q_r, v_ref=v_r, **result_outputs(named, tt.size, n),
                events=ev, metrics=metrics[i], completed=comp, t_final_s=t_final_s,
                dt_s=h, method=CompiledRK4.name, info={"q0": Q0[i].tolist(), "v0": V0[i].tolist()},
            ))
        trajectories = tuple(results)
    info = ctx.info(setups[0], h, m, wall)
    info.pop("q0"), info.pop("v0")
    info.update(runs=N, wall_s=wall)
    return BatchResult(
        q0=Q0, v0=V0, completed=~stopped, t_stop_s=t_stop, stop_reason=reasons,
        max_norm_e_rad=col("max_norm_e"), max_norm_edot_rad_s=col("max_norm_ed"), max_norm_x=col("max_norm_x"),
        final_norm_e_rad=np.linalg.norm(qf - qr, axis=1), final_norm_edot_rad_s=np.linalg.norm(vf - qdr, axis=1),
        norm_e_at_T_rad=col("norm_e_T"), norm_edot_at_T_rad_s=col("norm_ed_T"),
        min_position_margin_rad=col("min_pos"), min_velocity_margin_rad_s=col("min_vel"),
        max_saturation_excess_Nm=col("max_sat"), min_barrier_margin=col("min_barrier"),
        min_slack=col("min_slack"), min_dynamic_bound_margin=col("min_dyn"), max_abs_u_Nm=col("max_abs_u"),
        metrics=metrics, trajectories=trajectories, info=info,
    )
