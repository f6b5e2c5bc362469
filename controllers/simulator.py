"""Closed-loop simulation of a control law on a rigid-body plant.

The closed loop (plant eq. ``ptcuel_eom`` with any law behind the interface of
:mod:`controllers.law`: the ABF law of :mod:`controllers.abf`, the
Cao-Cao-Song law of :mod:`controllers.yecao`, a user's own) is built once as a casadi expression, with every gain, limit, initial error,
reference coefficient and disturbance parameter a run-time parameter, and
compiled to C. Many initial states then run as one batch
(``Function.map(N, "thread", 2)``). The integrators live in
:mod:`controllers.integrators`, behind one interface
(:class:`~controllers.integrators.Integrator`); :class:`Simulator` picks one by
the ``method`` name:

``"rk4"`` (default, :class:`~controllers.integrators.CompiledRK4`)
    classical fixed-step Runge-Kutta, the controller evaluated at every stage.
``"python-rk4"`` (:class:`~controllers.integrators.PythonRK4`)
    the same scheme as a plain Python loop: the law's numpy form
    (for the ABF law :class:`~controllers.abf.ABFController`) and Pinocchio's ``aba`` at each
    stage. The oracle for the compiled loop, and the benchmark's baseline.
``"Radau"``, ``"BDF"``, ``"LSODA"`` (:class:`~controllers.integrators.ScipyAdaptive`)
    scipy's adaptive (stiff-capable) methods with the casadi right-hand side
    and Jacobian, and the barrier as a terminal event.

This module keeps the symbolic closed loop (:class:`ClosedLoop`), its
compilation (:func:`compile_function`) and the :class:`Simulator` facade.

**Time base and default step.** Random inputs (held disturbance, noise) change
once per sample period :math:`\\Delta t` (``sample_period_s``, default
1 ms; ``T_s`` names the prescribed time :math:`T` throughout). The step is
:math:`h = \\Delta t/m` with the smallest integer :math:`m` such that
:math:`h\\rho \\le 1`, where :math:`\\rho` is the spectral radius of the
closed loop's Jacobian at the initial state: the fastest mode, typically
:math:`\\max(K_{p,\\max},\\ 4\\varrho\\lambda_{\\max}(M^{-1})/\\varpi)`, from
:math:`\\dot\\varepsilon = \\chi - K_p\\varepsilon` and
:math:`M\\dot\\chi \\approx -(4\\varrho/\\varpi)\\chi`. :math:`h\\rho = 1` lies
well inside RK4's stability region (which reaches :math:`h|\\lambda| \\approx 2.8`
on both axes) and resolves the mode (one-step error of
:math:`e^{-1}` about 2 %). The rule sees the loop at :math:`\\chi = 0` only;
near the barrier the gain :math:`\\varrho/(\\varpi - \\|\\chi\\|)` stiffens it
much further, and a run that comes close to the barrier needs a finer step
(pass ``dt_s``; :func:`feasibility.verification.step_converged_batch` halves
the step until the verdicts stop changing).

**Events and stopping.** The barrier :math:`\\|\\chi\\| < \\varpi` is checked at
every RK4 stage; where it fails the gain :math:`K(t)` would change sign, so the
run stops at the start of that step and reports a ``barrier_violation`` (it is
not integrated through). The literal adaptive law also stops where an entry of
:math:`\\Upsilon` reaches 0 (``slack_exhausted``). Constraint violations,
saturation and dynamic-bound crossings are recorded (first time, count, worst
value) at every step without stopping; with ``state_limits="stop"`` a step
that leaves the position or velocity box stops the run instead. Every law
(:class:`~controllers.law.ControlLaw`) gets the same treatment: its torque is
saturated to the box, its state limits recorded, its barrier checked (see
:mod:`controllers.law`).
"""

from __future__ import annotations

import logging
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Any, Callable, Protocol, Sequence

import casadi as ca
import numpy as np

from feasibility import cache, native
from feasibility.errors import InputError, NativeBuildError

from .abf import ABFController, ABFLaw, SymbolicLaw
from .integrators import (
    ADAPTIVE_METHODS,
    CompiledRK4,
    Integrator,
    PythonRK4,
    RunContext,
    ScipyAdaptive,
    build_step,
    integrator_for,
    pinocchio_forward_dynamics,
    run_batch,
)
from .integrators.accumulators import Accumulators
from .law import ControlLaw, StateLimits, SymbolicForm, saturate_sx
from .plant import Disturbance, GravityCompensation, MeasurementNoise, Payload
from .result import BatchResult, SimulationResult

__all__ = ["Simulator", "ClosedLoop", "DynamicsLike", "compile_function"]

log = logging.getLogger(__name__)

#: Samples per call of the compiled output block (:meth:`ClosedLoop.output_block`).
OUTPUT_BLOCK = 500


class DynamicsLike(Protocol):
    """What the simulator needs of a dynamics object (e.g. :class:`feasibility.dynamics.Dynamics`)."""

    n: int
    M: ca.Function
    C: ca.Function
    G: ca.Function
    F: ca.Function
    fd: ca.Function


# ---------------------------------------------------------------------------
# compilation
# ---------------------------------------------------------------------------


def _cache_root() -> Path:
    path = cache.cache_root() / "closed_loop"
    path.mkdir(parents=True, exist_ok=True)
    return path


def _library_name(fn_name: str, key: str) -> str:
    # the function's name only as a readable prefix, and only if it is a plain identifier
    prefix = fn_name if fn_name.isidentifier() and len(fn_name) <= 40 else "function"
    return f"{prefix}-{key}.so"


def compile_function(fn: ca.Function, *, opt: str = "-O2") -> ca.Function:
    """Compile a casadi Function to a shared library (cached by the hash of its C code) and load it.

    The library is a :mod:`feasibility.cache` entry: its name is the hash of
    the C code, the flag and the compiler's identity; it is written atomically
    with its digest and verified before it is loaded, and rebuilt (with a
    warning naming it) if it is damaged. The compiler runs in its own process
    group, which is ended if the build is interrupted. Falls back to the
    uncompiled function (casadi's virtual machine) if no C compiler works; a
    warning is logged.

    Parameters
    ----------
    fn
        The function to compile.
    opt
        Optimisation flag passed to the C compiler (``$CC``, default ``gcc``).

    Returns
    -------
    casadi.Function
        The loaded shared library (``casadi.external``), or ``fn`` itself.
    """
    with tempfile.TemporaryDirectory() as tmp:
        cname = f"{fn.name()}.c"
        cg = ca.CodeGenerator(cname, {"with_header": False})
        cg.add(fn)
        cg.generate(tmp + os.sep)
        src = Path(tmp, cname).read_text()
    cc = os.environ.get("CC", "gcc")
    key = cache.content_key(src, opt, native.toolchain_id(cc))
    so = _cache_root() / _library_name(fn.name(), key)

    def build(out: Path) -> None:
        start = time.perf_counter()
        with tempfile.TemporaryDirectory(dir=_cache_root(), prefix=".src-") as src_dir:
            c_path = Path(src_dir, "function.c")
            c_path.write_text(src)
            cmd = [cc, opt, "-fPIC", "-shared", "-o", str(out), str(c_path), "-lm"]
            native.run_build([[cmd]], label=f"the compiled function {fn.name()}")
        log.info("compiled %s in %.1f s", fn.name(), time.perf_counter() - start)

    try:
        cache.build_file(so, build)
    except NativeBuildError as exc:
        log.warning("could not compile %s (%s); using casadi's virtual machine", fn.name(), str(exc)[:200])
        return fn
    return ca.external(fn.name(), str(so))


# ---------------------------------------------------------------------------
# the symbolic closed loop
# ---------------------------------------------------------------------------


class ClosedLoop:
    """The closed loop as casadi Functions, for one plant and one law form.

    The state is ``[q, v, z]`` with the law state ``z``; the parameter vector
    is ``[law parameters, disturbance parameters]``. The law's demand
    :math:`\\tau` is saturated to the box (:func:`controllers.law.saturate_sx`)
    before it reaches the plant, for every law.

    Parameters
    ----------
    dynamics
        Plant dynamics (:class:`DynamicsLike`).
    H
        Number of reference harmonics the loop accepts.
    adaptation
        ``"closed-form"`` or ``"literal"`` (the ABF law's form; ignored when
        ``form`` is given).
    payload
        Optional payload (needs ``dynamics.robot.model``).
    form
        The law's symbolic form (:meth:`controllers.law.ControlLaw.symbolic`);
        default the ABF law's :class:`~controllers.abf.SymbolicLaw`.
    state_limits
        ``"record"`` (default: a state outside the box is an event, the run
        goes on) or ``"stop"`` (the run stops at the first step outside it).
    compensation
        The robot's own gravity (and friction) compensation added to the
        saturated torque (:class:`~controllers.plant.GravityCompensation`), or
        ``None`` (default: the plant receives the controller's torque only).
    """

    def __init__(self, dynamics: DynamicsLike, H: int, adaptation: str = "closed-form", payload: Payload | None = None,
                 *, form: SymbolicForm | None = None, state_limits: StateLimits = "record",
                 compensation: GravityCompensation | None = None) -> None:
        if state_limits not in ("record", "stop"):
            raise InputError("state_limits", state_limits, 'use "record" or "stop"')
        self.dynamics = dynamics
        self.n = n = int(dynamics.n)
        self.H = H
        self.payload = payload
        self.compensation = compensation
        self.law: SymbolicForm = form if form is not None else SymbolicLaw(n, H, adaptation)  # type: ignore[arg-type]
        self.adaptation = getattr(self.law, "adaptation", adaptation)
        self.state_limits = state_limits
        self.n_ctrl = self.law.parameter_size
        self.n_p = self.n_ctrl + 4 * n
        self.nx = 2 * n + self.law.state_size
        self.acc = Accumulators(n)
        self.n_aug = self.nx + self.acc.size
        self._compiled: dict[tuple, ca.Function] = {}

        t = ca.SX.sym("t")
        x = ca.SX.sym("x", self.nx)
        w = ca.SX.sym("w", n)
        nz = ca.SX.sym("nz", 2 * n)
        p = ca.SX.sym("p", self.n_p)
        xdot, terms = self._rhs(t, x, w, nz, p)
        self.rhs = ca.Function("cl_rhs", [t, x, w, nz, p], [xdot], ["t", "x", "w", "nz", "p"], ["xdot"])
        self.rhs_jac = ca.Function("cl_jac", [t, x, w, nz, p], [ca.jacobian(xdot, x)])
        diag = list(self.law.diagnostic_sizes)
        self.outputs = ca.Function(
            "cl_out", [t, x, nz, p],
            [terms["u"], terms["tau"], *[terms[k] for k in diag], terms["barrier_margin"]],
            ["t", "x", "nz", "p"], ["u", "tau", *diag, "barrier_margin"],
        )
        self.margin_fn = ca.Function("cl_margin", [t, x, nz, p], [terms["barrier_margin"]])
        self.step = self._build_step()

    # --- plant --------------------------------------------------------------------
    def _fd(self, q: ca.SX, v: ca.SX, u_net: ca.SX) -> ca.SX:
        if self.payload is None:
            return self.dynamics.fd(q, v, u_net)
        if not hasattr(self, "_payload_fn"):
            model = self.dynamics.robot.model  # type: ignore[attr-defined]
            qs, vs = ca.SX.sym("q", self.n), ca.SX.sym("v", self.n)
            self._payload_fn = ca.Function("payload", [qs, vs], list(self.payload.sx_terms(model, qs, vs)))
        dM, dh = self._payload_fn(q, v)
        Mq = self.dynamics.M(q) + dM
        rhs = u_net - ca.mtimes(self.dynamics.C(q, v), v) - self.dynamics.G(q) - self.dynamics.F(v) - dh
        return ca.solve(Mq, rhs)

    def _rhs(self, t: ca.SX, x: ca.SX, w: ca.SX, nz: ca.SX, p: ca.SX) -> tuple[ca.SX, dict[str, ca.SX]]:
        n = self.n
        q, v, z = x[0:n], x[n : 2 * n], x[2 * n :]
        pc, pd = p[: self.n_ctrl], p[self.n_ctrl :]
        terms = self.law.terms(t, q + nz[:n], v + nz[n:], z, pc)
        lim = self.law.limits(pc)
        terms = dict(terms, u=saturate_sx(terms["tau"], lim["u_min"], lim["u_max"]))
        d = Disturbance.continuous_sx(t, pd, n) + w
        if self.compensation is None:
            qdd = self._fd(q, v, terms["u"] - d)
        else:
            comp = self.compensation.torque_sx(self.dynamics, q + nz[:n], v + nz[n:])
            qdd = self._fd(q, v, terms["u"] + comp - d)
        zdot = self.law.rate(terms, qdd)
        return ca.vertcat(v, qdd, zdot), terms

    # --- one RK4 step with bookkeeping -------------------------------------------
    def _build_step(self) -> ca.Function:
        return build_step(self.n, self.H, self.n_p, self.law, self.acc, self._rhs, self.law.positive_state,
                          stop_at_state_limits=self.state_limits == "stop")

    # --- compiled blocks ----------------------------------------------------------
    def chunk(self, m: int, r: int, compiled: bool = True, final_only: bool = False) -> ca.Function:
        """``(xa, W[n x r], NZ[2n x r], h, p) -> XA[n_aug x r]``: ``r`` sample periods of ``m`` RK4 steps each.

        Parameters
        ----------
        m
            RK4 steps per sample period.
        r
            Sample periods per call.
        compiled
            Compile to C (:func:`compile_function`); ``False`` keeps casadi's
            virtual machine.
        final_only
            Return only the augmented state after the last sample period,
            ``XA[n_aug x 1]`` (batches: copying every intermediate state of
            every run out of casadi costs more than integrating them).
        """
        key = (m, r, compiled, final_only)
        if key in self._compiled:
            return self._compiled[key]
        xa = ca.MX.sym("xa", self.n_aug)
        w = ca.MX.sym("w", self.n)
        nz = ca.MX.sym("nz", 2 * self.n)
        h = ca.MX.sym("h")
        p = ca.MX.sym("p", self.n_p)
        cur = xa
        for _ in range(m):
            cur = self.step(cur, w, nz, h, p)
        sample = ca.Function(f"cl_sample{m}", [xa, w, nz, h, p], [cur])
        acc = sample.mapaccum(r)
        XA0 = ca.MX.sym("xa0", self.n_aug)
        W = ca.MX.sym("W", self.n, r)
        NZ = ca.MX.sym("NZ", 2 * self.n, r)
        hh = ca.MX.sym("h")
        pp = ca.MX.sym("p", self.n_p)
        X = acc(XA0, W, NZ, ca.repmat(hh, 1, r), ca.repmat(pp, 1, r))
        if final_only:
            X = X[:, r - 1]
        name = f"cl_chunk_m{m}_r{r}" + ("_final" if final_only else "")
        fn = ca.Function(name, [XA0, W, NZ, hh, pp], [X], ["xa", "W", "NZ", "h", "p"], ["XA"])
        if compiled:
            fn = compile_function(fn)
        self._compiled[key] = fn
        return fn

    def output_block(self, B: int = OUTPUT_BLOCK, compiled: bool = True) -> ca.Function:
        """``(t[1 x B], X[nx x B], NZ[2n x B], p) -> (u, tau, chi, K, xi, y, barrier_margin)`` for ``B`` samples.

        :attr:`outputs` mapped over ``B`` samples that share one parameter
        vector, compiled once (cached on disk like :meth:`chunk`): the
        post-processing of a run evaluates the law at every recorded sample,
        which in casadi's virtual machine costs more than the integration.

        Parameters
        ----------
        B
            Samples per call.
        compiled
            Compile to C (:func:`compile_function`); ``False`` keeps casadi's
            virtual machine.
        """
        key = ("out", B, compiled)
        if key in self._compiled:
            return self._compiled[key]
        mapped = self.outputs.map(B, [False, False, False, True], [False] * self.outputs.n_out())
        args = mapped.mx_in()
        fn = ca.Function(f"cl_out_b{B}", args, mapped.call(args), self.outputs.name_in(), self.outputs.name_out())
        if compiled:
            fn = compile_function(fn)
        self._compiled[key] = fn
        return fn

    def evaluate_outputs(self, t_s: np.ndarray, X: np.ndarray, NZ: np.ndarray | None, p: np.ndarray,
                         compiled: bool = True) -> tuple[np.ndarray, ...]:
        """The law's outputs at many samples of one run.

        Parameters
        ----------
        t_s
            Sample times [s], ``(m,)``.
        X
            States ``[q, v, z]`` at those times, ``(m, nx)``.
        NZ
            Measurement noise ``[n_q, n_v]`` seen at each sample, ``(m, 2n)``, or ``None`` (none).
        p
            The run's parameter vector, ``(n_p,)``.
        compiled
            Use the compiled block (:meth:`output_block`).

        Returns
        -------
        tuple of numpy.ndarray
            ``u``, ``tau``, the law's diagnostics in the order of
            :attr:`~controllers.law.SymbolicForm.diagnostic_sizes` (ABF:
            ``chi, K, xi, y``), ``barrier_margin``; one row per sample, scalars
            as ``(m,)`` (ABF: ``(m, n)``, ``(m, n)``, ``(m, n)``, ``(m,)``,
            ``(m, 2n)``, ``(m, 2n)``, ``(m,)``).
        """
        t = np.asarray(t_s, float).reshape(-1)
        m = t.size
        B = OUTPUT_BLOCK
        fn = self.output_block(B, compiled)
        nb = max(1, -(-m // B))
        T = np.zeros((1, nb * B))
        T[0, :m] = t
        XX = np.zeros((self.nx, nb * B))
        XX[:, :m] = np.asarray(X, float).T
        if m < nb * B:
            XX[:, m:] = XX[:, m - 1 : m]  # repeat a valid state: padding must not produce NaNs
            T[0, m:] = t[-1]
        NN = np.zeros((2 * self.n, nb * B))
        if NZ is not None:
            NN[:, :m] = np.asarray(NZ, float).T
        pp = np.asarray(p, float).reshape(-1, 1)
        parts: list[list[np.ndarray]] = [[] for _ in range(self.outputs.n_out())]
        for b in range(nb):
            sl = slice(b * B, (b + 1) * B)
            out = fn(T[:, sl], XX[:, sl], NN[:, sl], pp)
            for k, o in enumerate(out):
                parts[k].append(np.array(o))
        res = []
        for k, chunks in enumerate(parts):
            a = np.hstack(chunks)[:, :m].T
            res.append(a.reshape(-1) if self.outputs.size1_out(k) * self.outputs.size2_out(k) == 1 else a)
        return tuple(res)

    def evaluate_named(self, t_s: np.ndarray, X: np.ndarray, NZ: np.ndarray | None, p: np.ndarray,
                       compiled: bool = True) -> dict[str, np.ndarray]:
        """:meth:`evaluate_outputs` as a dict by output name (``u``, ``tau``, the law's diagnostics, ``barrier_margin``).

        Parameters
        ----------
        t_s
            Sample times [s], ``(m,)``.
        X
            States ``[q, v, z]`` at those times, ``(m, nx)``.
        NZ
            Measurement noise at each sample, ``(m, 2n)``, or ``None``.
        p
            The run's parameter vector, ``(n_p,)``.
        compiled
            Use the compiled block (:meth:`output_block`).
        """
        vals = self.evaluate_outputs(t_s, X, NZ, p, compiled)
        return {self.outputs.name_out(k): v for k, v in enumerate(vals)}


# ---------------------------------------------------------------------------
# the user-facing simulator
# ---------------------------------------------------------------------------


_LOOP_CACHE: dict[tuple[Any, ...], ClosedLoop] = {}


class Simulator:
    """Closed-loop simulator for one robot, controller and plant setting.

    The integrators live in :mod:`controllers.integrators`; the simulator
    holds their common :class:`~controllers.integrators.RunContext` and
    delegates each run to the one its ``method`` names.

    Parameters
    ----------
    dynamics
        Plant dynamics (e.g. ``Dynamics.load(robot)``).
    controller
        The control law: an :class:`~controllers.abf.ABFController` (run as
        :class:`~controllers.abf.ABFLaw`) or any
        :class:`~controllers.law.ControlLaw` (e.g.
        :class:`~controllers.yecao.YeCaoLaw`). Its box is imposed as in
        :mod:`controllers.law`: torque saturated, position and velocity
        recorded (``state_limits``).
    disturbance
        External disturbance; default none.
    noise
        Measurement noise; default none.
    payload
        Payload on the last link; default none.
    sample_period_s
        Sample period :math:`\\Delta t` of the held random inputs and of
        recording [s].
    compiled
        Compile the closed loop to C (default); ``False`` uses casadi's
        virtual machine.
    state_limits
        At a position or velocity limit: ``"record"`` (default; an event, the
        state is not clipped) or ``"stop"`` (the run stops there).
    compensation
        The robot's own gravity (and friction) compensation from its model,
        added to the controller's saturated torque
        (:class:`~controllers.plant.GravityCompensation`); default none.

    Attributes
    ----------
    controller
        What was passed as ``controller``.
    law
        The :class:`~controllers.law.ControlLaw` the loop runs.
    """

    def __init__(
        self,
        dynamics: DynamicsLike,
        controller: ABFController | ControlLaw,
        disturbance: Disturbance | None = None,
        noise: MeasurementNoise | None = None,
        payload: Payload | None = None,
        *,
        sample_period_s: float = 1e-3,
        compiled: bool = True,
        state_limits: StateLimits = "record",
        compensation: GravityCompensation | None = None,
    ) -> None:
        n = int(dynamics.n)
        law = ABFLaw(controller) if isinstance(controller, ABFController) else controller
        if not isinstance(law, ControlLaw):
            raise InputError("controller", type(controller).__name__, "give an ABFController or a controllers.law.ControlLaw")
        if law.n != n:
            raise InputError("controller", law.n, f"has {law.n} joints but the plant has {n}")
        if state_limits not in ("record", "stop"):
            raise InputError("state_limits", state_limits, 'use "record" or "stop"')
        self.dynamics = dynamics
        self.controller = controller
        self.law = law
        self.state_limits = state_limits
        self.disturbance = disturbance if disturbance is not None else Disturbance.none(n)
        self.noise = noise
        self.payload = payload
        self.compensation = compensation
        self.n = n
        self.compiled = compiled
        if not (math.isfinite(sample_period_s) and sample_period_s > 0):
            raise InputError("sample_period_s", sample_period_s, "must be a positive time [s]")
        self.sample_period_s = float(sample_period_s)
        for label, obj in (("disturbance", self.disturbance), ("noise", noise)):
            if obj is None:
                continue
            if obj.n != n:
                raise InputError(label, obj.n, f"has {obj.n} joints but the plant has {n}")
            if (label == "noise" or obj.has_random_part) and abs(obj.sample_period_s - self.sample_period_s) > 1e-12:  # type: ignore[union-attr]
                raise InputError(f"{label}.sample_period_s", obj.sample_period_s,
                                 f"must equal the simulator's sample period {self.sample_period_s}")
        H = max(1, law.reference.harmonics)
        key: tuple = (id(dynamics), law.symbolic_key(H), None if payload is None else repr(payload.to_dict()),
                      state_limits)
        if compensation is not None:
            key = key + (compensation.key(),)
        if key not in _LOOP_CACHE:
            _LOOP_CACHE[key] = ClosedLoop(dynamics, H, payload=payload, form=law.symbolic(H), state_limits=state_limits,
                                          compensation=compensation)
        self.loop = _LOOP_CACHE[key]
        self.context = RunContext(self.loop, law, self.disturbance, noise, payload, self.sample_period_s,
                                  compiled, dynamics, compensation)

    # --- step size ------------------------------------------------------------------
    def spectral_radius(self, q0: np.ndarray, v0: np.ndarray, t0_s: float = 0.0) -> float:
        """:math:`\\rho` of the closed-loop Jacobian at the initial state [1/s] (the fastest mode).

        Parameters
        ----------
        q0
            Initial joint positions [rad].
        v0
            Initial joint velocities [rad/s].
        t0_s
            Initial time [s].
        """
        return self.context.spectral_radius(q0, v0, t0_s)

    def default_step(self, q0: np.ndarray, v0: np.ndarray, t0_s: float = 0.0) -> tuple[float, int]:
        """Default step :math:`h = \\Delta t/m` with :math:`h\\rho \\le 1` (module docstring); returns ``(h, m)``.

        Parameters
        ----------
        q0
            Initial joint positions [rad].
        v0
            Initial joint velocities [rad/s].
        t0_s
            Initial time [s].
        """
        return self.context.default_step(q0, v0, t0_s)

    # --- runs ---------------------------------------------------------------------
    def run(
        self,
        q0: Sequence[float],
        v0: Sequence[float],
        t_final_s: float,
        *,
        t0_s: float = 0.0,
        c: float | None = None,
        dt_s: float | None = None,
        method: str | Integrator = "rk4",
        record_every: int = 1,
        chunk_samples: int = 200,
        rtol: float = 1e-8,
        atol: float = 1e-10,
    ) -> SimulationResult:
        """Simulate one run from ``(q0, v0)`` at ``t0_s`` to ``t_final_s``.

        Parameters
        ----------
        q0, v0
            Initial true state [rad], [rad/s].
        t_final_s
            End time [s].
        t0_s
            Initial time [s].
        c
            Safety margin of the ABF law (see :meth:`ABFController.start`); other laws refuse it.
        dt_s
            Step [s], must divide the sample period; default from the fastest
            mode (fixed-step methods only).
        method
            ``"rk4"`` (compiled), ``"python-rk4"`` (plain loop), ``"Radau"``,
            ``"BDF"`` or ``"LSODA"``, or an
            :class:`~controllers.integrators.Integrator` (whose own settings
            then replace the four below).
        record_every
            Record one sample every ``record_every`` sample periods (``"rk4"``).
        chunk_samples
            Sample periods per compiled call (``"rk4"``; larger amortises the
            call overhead).
        rtol, atol
            Tolerances of the adaptive methods.
        """
        if isinstance(method, Integrator):
            integrator = method
        elif method == CompiledRK4.name:
            integrator = CompiledRK4(record_every=record_every, chunk_samples=chunk_samples)
        elif method in ADAPTIVE_METHODS:
            integrator = ScipyAdaptive(method, rtol=rtol, atol=atol)
        else:
            integrator = integrator_for(method)
        return integrator.run(self.context, q0, v0, t_final_s, t0_s=t0_s, c=c, dt_s=dt_s)

    def run_batch(
        self,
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
        """Run many initial states with one compiled, threaded map (:func:`controllers.integrators.run_batch`).

        Parameters
        ----------
        Q0, V0
            Initial states, ``(N, n)``.
        t_final_s
            End time [s].
        t0_s
            Initial time [s].
        c
            Safety margin of every run (ABF law only; see :meth:`ABFController.start`).
        dt_s
            Common step; default the smallest default step over the batch.
        seed
            Run ``i`` draws its random inputs from ``SeedSequence([seed, run_ids[i]])``.
        run_ids
            Identity of each run in its random inputs; default ``0 .. N-1``.
        threads
            Threads of the map.
        chunk_samples
            Sample periods per compiled call.
        keep_trajectories
            Record every ``chunk_samples``-th sample of each run (coarse).
        progress
            Called with the fraction done after each call.
        """
        return run_batch(self.context, Q0, V0, t_final_s, t0_s=t0_s, c=c, dt_s=dt_s, seed=seed, run_ids=run_ids,
                         threads=threads, chunk_samples=chunk_samples, keep_trajectories=keep_trajectories, progress=progress)

    def python_forward_dynamics(self) -> Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]:
        """``qdd = f(q, v, u_net)`` by Pinocchio's ``aba`` (with the model's damping and the payload)."""
        return pinocchio_forward_dynamics(self.context)

    def run_python(
        self,
        q0: Sequence[float],
        v0: Sequence[float],
        t_final_s: float,
        *,
        t0_s: float = 0.0,
        c: float | None = None,
        dt_s: float | None = None,
        forward_dynamics: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None,
    ) -> SimulationResult:
        """The same RK4 scheme as a plain Python loop (:class:`~controllers.integrators.PythonRK4`).

        Metrics come from the samples (one per sample period), events from the
        samples and stages.

        Parameters
        ----------
        q0, v0
            Initial true state [rad], [rad/s].
        t_final_s
            End time [s].
        t0_s
            Initial time [s].
        c
            Safety margin of the ABF law (see :meth:`ABFController.start`); other laws refuse it.
        dt_s
            Step [s], must divide the sample period; default from the fastest mode.
        forward_dynamics
            ``qdd = f(q, v, u_net)``; default :meth:`python_forward_dynamics`
            (Pinocchio's ``aba``).
        """
        return PythonRK4(forward_dynamics).run(self.context, q0, v0, t_final_s, t0_s=t0_s, c=c, dt_s=dt_s)

    def run_adaptive(
        self,
        q0: Sequence[float],
        v0: Sequence[float],
        t_final_s: float,
        *,
        t0_s: float = 0.0,
        c: float | None = None,
        method: str = "Radau",
        rtol: float = 1e-8,
        atol: float = 1e-10,
    ) -> SimulationResult:
        """scipy ``solve_ivp`` with the casadi right-hand side and Jacobian (:class:`~controllers.integrators.ScipyAdaptive`).

        Held random inputs make the right-hand side piecewise constant in
        time, so the integration restarts at every sample period when there
        are any; otherwise it runs in one call. The barrier
        :math:`\\varpi - \\|\\chi\\| = 0` is a terminal event.

        Parameters
        ----------
        q0, v0
            Initial true state [rad], [rad/s].
        t_final_s
            End time [s].
        t0_s
            Initial time [s].
        c
            Safety margin of the ABF law (see :meth:`ABFController.start`); other laws refuse it.
        method
            ``"Radau"``, ``"BDF"``, ``"LSODA"`` (with the Jacobian) or any
            other ``solve_ivp`` method.
        rtol, atol
            Relative and absolute tolerances of ``solve_ivp``.
        """
        return ScipyAdaptive(method, rtol=rtol, atol=atol).run(self.context, q0, v0, t_final_s, t0_s=t0_s, c=c)
