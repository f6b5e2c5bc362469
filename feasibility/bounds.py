"""Bounds of the dynamics over the constraint box (Properties 2 and 3).

The paper's theory needs positive constants with, for :math:`q` in the box
:math:`[\\theta_q^-, \\theta_q^+]`,

.. math::

    \\underline{M} I \\le M(q) \\le \\overline{M} I, \\quad
    \\underline{m} I \\le M(q)^{-1} \\le \\overline{m} I, \\quad
    \\|C(q,\\dot q)\\| \\le \\overline{C}\\|\\dot q\\|, \\quad
    \\|G(q)\\| \\le \\overline{G}, \\quad \\|F(\\dot q)\\| \\le \\overline{F}\\|\\dot q\\|.

The toolkit computes

* :math:`\\overline M = \\max_q \\lambda_{\\max}(M(q))`, :math:`\\underline M = \\min_q \\lambda_{\\min}(M(q))`,
  :math:`\\overline m = 1/\\underline M`, :math:`\\underline m = 1/\\overline M`;
* :math:`\\overline C = \\max_{q,\\ \\|v\\|=1} \\|C(q, v)\\|_2`;
* :math:`\\overline G = \\max_q \\|G(q)\\|_2`;
* :math:`\\overline F = \\max_{v \\ne 0} \\|F(v)\\|/\\|v\\|`.

Each is found by seeded space-filling (Sobol) sampling of the box followed by
multi-start local optimisation with IPOPT on a smooth formulation
(:math:`\\lambda_{\\max} = \\max_{\\|x\\|=1} x^\\top M x`, :math:`\\|C\\|_2 =
\\max_{\\|x\\|=\\|y\\|=1} y^\\top C x`). Such a value is attained at the reported
configuration, so it is a **lower estimate of the supremum** (an upper estimate
of the infimum), never a certificate. For a damping term linear in
:math:`v`, :math:`\\overline F` is exact: the spectral norm of its Jacobian.

**Gravity-compensated plants.** A robot that adds its own gravity
compensation :math:`\\hat G(q)` to the commanded torque leaves the controller
the residual :math:`G - \\hat G`: :func:`residual_gravity_bound` bounds it
(exactly zero for an exact model) and :func:`gravity_compensated` puts it in
place of :math:`\\overline G`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any, Callable

import casadi as ca
import numpy as np
from scipy.stats import qmc

from ._arrays import readonly_vector as _ro
from ._signals import deferred_signals
from .box import ConstraintBox
from .dynamics import Dynamics
from .errors import InputError

__all__ = ["BoundResult", "DynamicsBounds", "BoundSettings", "compute_bounds", "residual_gravity_bound", "gravity_compensated"]

log = logging.getLogger(__name__)

LOCAL_OPTIMUM = "local optimum (IPOPT multi-start from seeded Sobol samples)"


@dataclass(frozen=True)
class BoundResult:
    """One bound of the dynamics and how it was obtained.

    Parameters
    ----------
    name
        ``"M_max"``, ``"M_min"``, ``"m_max"``, ``"m_min"``, ``"C_max"``, ``"G_max"`` or ``"F_max"``.
    value
        The bound (SI units: kg m^2, 1/(kg m^2), kg m^2 [per rad], N m, N m s/rad).
    kind
        ``"sup"`` (an estimate of a supremum) or ``"inf"`` (of an infimum).
    method
        How the value was found.
    q
        Configuration [rad] that attains ``value`` (``None`` when no
        configuration is involved).
    v
        Unit velocity direction that attains it (``C_max`` and ``F_max`` only).
    best_sampled
        Best value among the space-filling samples, before local optimisation.
    n_samples
        Number of samples.
    n_starts
        Number of local optimisation starts.
    statuses
        IPOPT return statuses, one per start.
    time_s
        Wall time [s].
    certified
        Whether the value is a proven bound over the whole box. Sampling and
        local optimisation never are.
    """

    name: str
    value: float
    kind: str
    method: str
    q: np.ndarray | None = None
    v: np.ndarray | None = None
    best_sampled: float | None = None
    n_samples: int = 0
    n_starts: int = 0
    statuses: tuple[str, ...] = ()
    time_s: float = 0.0
    certified: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _ro(self.q))
        object.__setattr__(self, "v", _ro(self.v))
        if not np.isfinite(self.value):
            raise ValueError(f"bound {self.name} is not finite: {self.value!r}")

    @property
    def guarantee(self) -> str:
        """Plain words for what the value guarantees."""
        if self.certified:
            return "certified over the whole box"
        side = "lower" if self.kind == "sup" else "upper"
        if self.method.startswith("exact") or self.method.startswith("closed form"):
            return "exact"
        article = "an" if side == "upper" else "a"
        return f"attained value: {article} {side} estimate of the {'supremum' if self.kind == 'sup' else 'infimum'}"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (``value``, ``q``, ``method``, ... )."""
        return {
            "value": float(self.value),
            "kind": self.kind,
            "q": None if self.q is None else [float(x) for x in self.q],
            "v": None if self.v is None else [float(x) for x in self.v],
            "method": self.method,
            "guarantee": self.guarantee,
            "certified": self.certified,
            "best_sampled": self.best_sampled,
            "n_samples": self.n_samples,
            "n_starts": self.n_starts,
            "statuses": list(self.statuses),
            "time_s": self.time_s,
        }


@dataclass(frozen=True)
class DynamicsBounds:
    """All bounds of Properties 2-3 for one robot and box.

    Parameters
    ----------
    robot
        Robot name.
    box
        The constraint box the bounds hold over.
    M_max, M_min
        :math:`\\overline M` and :math:`\\underline M` [kg m^2].
    m_max, m_min
        :math:`\\overline m = 1/\\underline M` and :math:`\\underline m = 1/\\overline M` [1/(kg m^2)].
    C_max
        :math:`\\overline C` [kg m^2].
    G_max
        :math:`\\overline G` [N m].
    F_max
        :math:`\\overline F` [N m s].
    """

    robot: str
    box: ConstraintBox
    M_max: BoundResult
    M_min: BoundResult
    m_max: BoundResult
    m_min: BoundResult
    C_max: BoundResult
    G_max: BoundResult
    F_max: BoundResult

    NAMES = ("M_max", "M_min", "m_max", "m_min", "C_max", "G_max", "F_max")

    def values(self) -> dict[str, float]:
        """The bound values by name."""
        return {name: getattr(self, name).value for name in self.NAMES}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary ``{"robot", "box", "bounds"}`` (the stable CLI schema)."""
        return {
            "robot": self.robot,
            "box": self.box.to_dict(),
            "bounds": {name: getattr(self, name).to_dict() for name in self.NAMES},
        }


@dataclass(frozen=True)
class BoundSettings:
    """Settings of the bound search.

    Parameters
    ----------
    n_samples
        Number of Sobol samples of the box (rounded up to a power of two).
    n_starts
        Number of IPOPT starts per bound (from the best distinct samples).
    seed
        Seed of the scrambled Sobol sequence.
    tol
        IPOPT tolerance.
    """

    n_samples: int = 4096
    n_starts: int = 8
    seed: int = 0
    tol: float = 1e-10

    def __post_init__(self) -> None:
        from .errors import InputError

        if self.n_samples < 1:
            raise InputError("n_samples", self.n_samples, "must be at least 1")
        if self.n_starts < 1:
            raise InputError("n_starts", self.n_starts, "must be at least 1")


def sample_box(box: ConstraintBox, n_samples: int, seed: int) -> np.ndarray:
    """Seeded scrambled Sobol samples of the position box, shape ``(N, n)``, corners of the unit cube included."""
    m = int(np.ceil(np.log2(max(n_samples, 2))))
    unit = qmc.Sobol(d=box.n, scramble=True, seed=seed).random_base2(m)
    return box.theta_min + unit * (box.theta_max - box.theta_min)


def _batch(f: ca.Function, n_out_rows: int, *args: np.ndarray) -> np.ndarray:
    """Evaluate ``f`` column-wise on ``(N, n)`` arrays; returns ``(N, rows, cols)``."""
    N = args[0].shape[0]
    fm = f.map(N, "serial")
    out = np.array(fm(*[a.T for a in args]))
    cols = out.shape[1] // N
    return out.reshape(n_out_rows, N, cols).transpose(1, 0, 2)


class _Ipopt:
    """casadi's IPOPT solver, each solve with SIGINT and SIGTERM held until it ends.

    casadi runs Python's signal handlers inside IPOPT's iterations and turns
    what they raise into a failed solve, and the search would go on; held by
    :func:`~feasibility._signals.deferred_signals`, a signal reaches its
    handler when the solve under way ends.
    """

    def __init__(self, nlp: dict, tol: float) -> None:
        opts = {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.sb": "yes",
            "ipopt.tol": tol,
            "ipopt.max_iter": 300,
        }
        self._solver = ca.nlpsol("bound", "ipopt", nlp, opts)

    def __call__(self, **kwargs: Any) -> dict:
        with deferred_signals():
            return self._solver(**kwargs)

    def stats(self) -> dict:
        return self._solver.stats()


def _starts(values: np.ndarray, k: int, largest: bool) -> np.ndarray:
    order = np.argsort(-values if largest else values)
    return order[:k]


def _eig_bound(dyn: Dynamics, box: ConstraintBox, Q: np.ndarray, s: BoundSettings, largest: bool) -> BoundResult:
    start = time.perf_counter()
    n = box.n
    Ms = _batch(dyn.M, n, Q)
    eigs = np.linalg.eigh(Ms)
    lam = eigs.eigenvalues[:, -1] if largest else eigs.eigenvalues[:, 0]
    vecs = eigs.eigenvectors[:, :, -1] if largest else eigs.eigenvectors[:, :, 0]
    best_sampled = float(lam.max() if largest else lam.min())
    q, x = ca.SX.sym("q", n), ca.SX.sym("x", n)
    quad = ca.mtimes([x.T, dyn.M(q), x])
    solver = _Ipopt({"x": ca.vertcat(q, x), "f": -quad if largest else quad, "g": ca.dot(x, x) - 1}, s.tol)
    lbx = np.concatenate([box.theta_min, -1.01 * np.ones(n)])
    ubx = np.concatenate([box.theta_max, 1.01 * np.ones(n)])
    best_q, best_val, statuses = Q[np.argmax(lam) if largest else np.argmin(lam)], best_sampled, []
    for idx in _starts(lam, s.n_starts, largest):
        sol = solver(x0=np.concatenate([Q[idx], vecs[idx]]), lbx=lbx, ubx=ubx, lbg=0, ubg=0)
        statuses.append(solver.stats()["return_status"])
        qs = np.clip(np.array(sol["x"]).ravel()[:n], box.theta_min, box.theta_max)
        ev = np.linalg.eigvalsh(dyn.numeric("M", qs))
        val = float(ev[-1] if largest else ev[0])
        if (val > best_val) if largest else (val < best_val):
            best_val, best_q = val, qs
    return BoundResult(
        "M_max" if largest else "M_min", best_val, "sup" if largest else "inf", LOCAL_OPTIMUM, q=best_q,
        best_sampled=best_sampled, n_samples=len(Q), n_starts=len(statuses), statuses=tuple(statuses),
        time_s=time.perf_counter() - start,
    )


def _sup_norm(G: ca.Function, box: ConstraintBox, Q: np.ndarray, s: BoundSettings) -> BoundResult:
    """:math:`\\sup_{q\\in\\text{box}}\\lVert G(q)\\rVert_2` of a torque function ``G(q) -> (n, 1)``: samples, then IPOPT."""
    start = time.perf_counter()
    n = box.n
    Gs = _batch(G, n, Q)[:, :, 0]
    norms = np.linalg.norm(Gs, axis=1)
    best_idx = int(np.argmax(norms))
    best_sampled = float(norms[best_idx])
    q = ca.SX.sym("q", n)
    g = G(q)
    solver = _Ipopt({"x": q, "f": -ca.dot(g, g)}, s.tol)
    best_q, best_val, statuses = Q[best_idx], best_sampled, []
    for idx in _starts(norms, s.n_starts, True):
        sol = solver(x0=Q[idx], lbx=box.theta_min, ubx=box.theta_max)
        statuses.append(solver.stats()["return_status"])
        qs = np.clip(np.array(sol["x"]).ravel(), box.theta_min, box.theta_max)
        val = float(np.linalg.norm(np.array(G(qs)).reshape(-1)))
        if val > best_val:
            best_val, best_q = val, qs
    return BoundResult(
        "G_max", best_val, "sup", LOCAL_OPTIMUM, q=best_q, best_sampled=best_sampled, n_samples=len(Q),
        n_starts=len(statuses), statuses=tuple(statuses), time_s=time.perf_counter() - start,
    )


def _gravity_bound(dyn: Dynamics, box: ConstraintBox, Q: np.ndarray, s: BoundSettings) -> BoundResult:
    return _sup_norm(dyn.G, box, Q, s)


def residual_gravity_bound(residual: ca.Function | None, box: ConstraintBox,
                           settings: BoundSettings | None = None) -> BoundResult:
    """:math:`\\bar G` of a gravity-compensated plant: the bound of the residual gravity over the box.

    A robot that adds its own gravity compensation :math:`\\hat G(q)` to the
    commanded torque (:class:`controllers.plant.GravityCompensation`) leaves the
    controller the residual of eq. ``ptcuel_eom``

    .. math::

        \\bar G_{\\mathrm{res}} = \\sup_{q\\in[\\theta^-, \\theta^+]}\\lVert G(q) - \\hat G(q)\\rVert_2 ,

    zero (exactly) when the compensation model is the plant's, otherwise
    estimated like :math:`\\bar G` (space-filling samples and local
    optimisation: a lower estimate of the supremum).

    Parameters
    ----------
    residual
        ``r(q) = G(q) - Ĝ(q)`` as a casadi Function ``(n, 1) -> (n, 1)`` [N m],
        or ``None`` for an exact compensation model.
    box
        Constraint box the bound holds over.
    settings
        Sampling and optimisation settings.
    """
    if residual is None:
        return BoundResult("G_max", 0.0, "sup", "exact (the compensation model is the plant's gravity)")
    if residual.n_in() != 1 or residual.size1_in(0) != box.n or residual.size1_out(0) != box.n:
        raise InputError("residual", residual.name(), f"give a casadi Function q ({box.n}, 1) -> ({box.n}, 1) [N m]")
    s = settings or BoundSettings()
    return _sup_norm(residual, box, sample_box(box, s.n_samples, s.seed), s)


def gravity_compensated(bounds: Any, G_residual: BoundResult, *, friction_compensated: bool = False) -> Any:
    """The :class:`feasibility.problem.SystemBounds` of a plant that compensates its own gravity.

    :math:`\\bar M, \\underline M, \\bar C` stay those of the plant;
    :math:`\\bar G` becomes the bound of the residual
    (:func:`residual_gravity_bound`) and, with ``friction_compensated``,
    :math:`\\bar F = 0` (an exact friction model). The ``source`` says so.

    .. math::

        \\lVert G(q) - \\hat G(q)\\rVert \\le \\bar G_{\\mathrm{res}}
        \\quad\\text{(Property 3 for the residual of eq. ptcuel_eom)}

    Parameters
    ----------
    bounds
        The plant's bounds: a :class:`DynamicsBounds` or a
        :class:`feasibility.problem.SystemBounds`.
    G_residual
        The residual gravity bound (:func:`residual_gravity_bound`).
    friction_compensated
        Whether the robot also compensates its friction exactly.
    """
    from .problem import SystemBounds

    sb = bounds if isinstance(bounds, SystemBounds) else SystemBounds.from_bounds(bounds)
    what = "gravity" + (" and friction" if friction_compensated else "")
    source = (f"gravity-compensated plant ({what} compensated by the robot): G_max = {G_residual.value:.6g} N m "
              f"is the residual G - G_model ({G_residual.guarantee}); M, C{'' if friction_compensated else ', F'} "
              f"from {sb.source or 'the plant'}")
    return SystemBounds(sb.M_max, sb.M_min, sb.C_max, float(G_residual.value),
                        0.0 if friction_compensated else sb.F_max, source=source)


def coriolis_slices(dyn: Dynamics) -> ca.Function:
    """``Ck(q)``: the matrices :math:`C_k(q) = \\partial C/\\partial v_k`, stacked as ``(n, n*n)``.

    :math:`C(q, v)` is linear in :math:`v`, so :math:`C(q, v) = \\sum_k v_k C_k(q)`.
    """
    n = dyn.n
    q, v = ca.SX.sym("q", n), ca.SX.sym("v", n)
    C = dyn.C(q, v)
    blocks = [ca.substitute(ca.jacobian(C[:, j], v), v, ca.DM.zeros(n)) for j in range(n)]
    # blocks[j][i, k] = dC[i, j]/dv_k; rearrange to [C_1 | C_2 | ... ] with (C_k)[i, j]
    slices = []
    for k in range(n):
        Ck = ca.horzcat(*[blocks[j][:, k] for j in range(n)])
        slices.append(Ck)
    return ca.Function("Ck", [q], [ca.horzcat(*slices)], ["q"], ["Ck"])


def _coriolis_bound(dyn: Dynamics, box: ConstraintBox, Q: np.ndarray, s: BoundSettings) -> BoundResult:
    start = time.perf_counter()
    n = box.n
    rng = np.random.default_rng(s.seed)
    slices = _batch(coriolis_slices(dyn), n, Q).reshape(len(Q), n, n, n).transpose(0, 2, 1, 3)
    # slices[p, k] = C_k(q_p); sample a few unit v per configuration
    n_dirs = 8
    V = rng.normal(size=(len(Q), n_dirs, n))
    V /= np.linalg.norm(V, axis=2, keepdims=True)
    Cs = np.einsum("pdk,pkij->pdij", V, slices)
    norms = np.linalg.norm(Cs, ord=2, axis=(2, 3))
    flat = norms.reshape(-1)
    best_flat = int(np.argmax(flat))
    best_sampled = float(flat[best_flat])
    per_q = norms.max(axis=1)
    q, v, x, y = (ca.SX.sym(name, n) for name in "qvxy")
    obj = ca.mtimes([y.T, dyn.C(q, v), x])
    g = ca.vertcat(ca.dot(v, v) - 1, ca.dot(x, x) - 1, ca.dot(y, y) - 1)
    solver = _Ipopt({"x": ca.vertcat(q, v, x, y), "f": -obj, "g": g}, s.tol)
    big = 1.01 * np.ones(3 * n)
    lbx = np.concatenate([box.theta_min, -big])
    ubx = np.concatenate([box.theta_max, big])
    best_q, best_v = Q[best_flat // n_dirs], V.reshape(-1, n)[best_flat]
    best_val, statuses = best_sampled, []
    for idx in _starts(per_q, s.n_starts, True):
        d = int(np.argmax(norms[idx]))
        v0 = V[idx, d]
        U, _, Vt = np.linalg.svd(Cs[idx, d])
        sol = solver(x0=np.concatenate([Q[idx], v0, Vt[0], U[:, 0]]), lbx=lbx, ubx=ubx, lbg=0, ubg=0)
        statuses.append(solver.stats()["return_status"])
        z = np.array(sol["x"]).ravel()
        qs = np.clip(z[:n], box.theta_min, box.theta_max)
        vs = z[n : 2 * n] / np.linalg.norm(z[n : 2 * n])
        val = float(np.linalg.norm(dyn.numeric("C", qs, vs), 2))
        if val > best_val:
            best_val, best_q, best_v = val, qs, vs
    return BoundResult(
        "C_max", best_val, "sup", LOCAL_OPTIMUM, q=best_q, v=best_v, best_sampled=best_sampled,
        n_samples=len(Q) * n_dirs, n_starts=len(statuses), statuses=tuple(statuses),
        time_s=time.perf_counter() - start,
    )


def _friction_bound(dyn: Dynamics) -> BoundResult:
    start = time.perf_counter()
    n = dyn.n
    v = ca.SX.sym("v", n)
    J = ca.jacobian(dyn.F(v), v)
    if ca.depends_on(J, v):
        raise NotImplementedError("F_max for a damping term that is not linear in v")
    Jn = np.array(ca.Function("J", [v], [J])(np.zeros(n)))
    U, svals, Vt = np.linalg.svd(Jn)
    return BoundResult(
        "F_max", float(svals[0]), "sup", "exact (F linear in v: spectral norm of dF/dv)",
        v=Vt[0], time_s=time.perf_counter() - start,
    )


def compute_bounds(
    dynamics: Dynamics,
    box: ConstraintBox | None = None,
    settings: BoundSettings | None = None,
    progress: Callable[[str], None] | None = None,
) -> DynamicsBounds:
    """Compute the bounds :math:`\\overline M, \\underline M, \\overline m, \\underline m, \\overline C, \\overline G, \\overline F` over a constraint box.

    Parameters
    ----------
    dynamics
        The robot's dynamics functions (:meth:`feasibility.dynamics.Dynamics.load`).
    box
        Constraint box; the robot's default box when ``None``.
    settings
        Sampling and optimisation settings.
    progress
        Called with a short message before each bound (for progress output).

    Returns
    -------
    DynamicsBounds
        The bounds; each says how it was obtained.
    """
    box = box if box is not None else dynamics.robot.default_box()
    dynamics.robot.check_box(box)
    s = settings or BoundSettings()
    say = progress or (lambda msg: log.info(msg))
    Q = sample_box(box, s.n_samples, s.seed)
    say(f"M_max: {len(Q)} samples + {s.n_starts} IPOPT starts")
    M_max = _eig_bound(dynamics, box, Q, s, largest=True)
    say("M_min")
    M_min = _eig_bound(dynamics, box, Q, s, largest=False)
    say("C_max")
    C_max = _coriolis_bound(dynamics, box, Q, s)
    say("G_max")
    G_max = _gravity_bound(dynamics, box, Q, s)
    F_max = _friction_bound(dynamics)
    m_max = BoundResult("m_max", 1.0 / M_min.value, "sup", f"1/M_min ({M_min.guarantee})", q=M_min.q)
    m_min = BoundResult("m_min", 1.0 / M_max.value, "inf", f"1/M_max ({M_max.guarantee})", q=M_max.q)
    return DynamicsBounds(dynamics.robot.name, box, M_max, M_min, m_max, m_min, C_max, G_max, F_max)


_LABELS = {
    "M_max": ("M̄", "kg m^2"), "M_min": ("M_", "kg m^2"), "m_max": ("m̄", "1/(kg m^2)"),
    "m_min": ("m_", "1/(kg m^2)"), "C_max": ("C̄", "kg m^2"), "G_max": ("Ḡ", "N m"), "F_max": ("F̄", "N m s/rad"),
}


def format_bounds(bounds: DynamicsBounds) -> str:
    """Plain-text table of the bounds: value, attaining configuration [deg], method."""
    lines = [f"bounds over box {bounds.box.name!r} for {bounds.robot}:"]
    for name in DynamicsBounds.NAMES:
        b = getattr(bounds, name)
        label, unit = _LABELS[name]
        where = "" if b.q is None else " at q = [" + ", ".join(f"{np.degrees(x):.1f}" for x in b.q) + "] deg"
        lines.append(f"  {label:2s} {name:6s} = {b.value:12.6g} {unit:11s} {b.guarantee}{where}")
        lines.append(f"  {'':9s} method: {b.method}" + (f", {b.time_s:.2f} s" if b.time_s else ""))
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """``python -m feasibility.bounds --robot NAME [--box NAME] [--json]``."""
    import argparse

    from .cli import (
        add_robot_arguments,
        dump_json,
        load_config,
        progress_printer,
        robot_and_box,
    )

    parser = argparse.ArgumentParser(prog="python -m feasibility.bounds", description=__doc__.split("\n")[0])
    add_robot_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--samples", type=int, default=BoundSettings.n_samples, help="Sobol samples of the box")
    parser.add_argument("--starts", type=int, default=BoundSettings.n_starts, help="IPOPT starts per bound")
    parser.add_argument("--seed", type=int, default=0, help="sampling seed")
    parser.add_argument("--certified", action="store_true", help="also compute certified enclosures")
    parser.add_argument("--budget-s", type=float, default=60.0, help="time budget per certified bound [s]")
    parser.add_argument("--rel-gap", type=float, default=None,
                        help="relative gap at which each certified search stops (default: 1%% for M_max and G_max, "
                             "5%% for C_max, 50%% for M_min)")
    parser.add_argument("--processes", type=int, default=1,
                        help="processes bounding the boxes of the certified search (forked; same result)")
    args = parser.parse_args(argv)
    if args.certified:
        from .errors import InputError

        if not args.budget_s > 0:
            raise InputError("--budget-s", args.budget_s, "give a positive time budget in seconds, e.g. --budget-s 60")
        if args.rel_gap is not None and not args.rel_gap > 0:
            raise InputError("--rel-gap", args.rel_gap, "give a positive relative gap, e.g. --rel-gap 0.01")
        if not args.processes >= 1:
            raise InputError("--processes", args.processes, "give at least 1 process, e.g. --processes 2")
    config = load_config(args.config)
    robot, box = robot_and_box(args, config)
    say = progress_printer(True)
    say(f"loading dynamics of {robot.name}")
    dyn = Dynamics.load(robot)
    bounds = compute_bounds(dyn, box, BoundSettings(args.samples, args.starts, args.seed), progress=say)
    data = bounds.to_dict()
    text = format_bounds(bounds)
    if args.certified:
        from .certified import TARGET_GAPS, CertifySettings, certify_bounds, format_certified

        rel_gap = TARGET_GAPS if args.rel_gap is None else args.rel_gap
        cert = certify_bounds(dyn, box, bounds, budget_s=args.budget_s, rel_gap=rel_gap, progress=say,
                              settings=CertifySettings(processes=args.processes))
        for name, c in cert.items():
            entry = data["bounds"][name]
            entry["sampled_time_s"] = entry.pop("time_s")
            full = c.to_dict()
            for key in ("enclosure", "gap", "certified", "converged", "time_s"):
                entry[key] = full.pop(key)
            entry["certificate"] = full
        text += "\n" + format_certified(cert)
    print(dump_json(data) if args.json else text)
    return 0


if __name__ == "__main__":
    import sys

    from .cli import run_cli

    sys.exit(run_cli(main))
