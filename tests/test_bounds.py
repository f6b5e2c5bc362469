"""Dynamics bounds over the box: closed forms (R2) and seeded sampling oracles (7-DOF arms)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from numpy.testing import assert_allclose
from scipy.optimize import minimize_scalar

from feasibility.bounds import BoundSettings, compute_bounds, coriolis_slices, sample_box
from feasibility.paper.boxes import box_for

from support import load_dynamics

# R2 parameters, /work/shared/reference/r2-cao-model.md (Cao, Cao & Song 2022).
M1, M2, L1, L2, I1, I2, G0 = 2.0, 0.85, 0.35, 0.31, 0.061125, 0.02042, 9.8


def _r2_closed_form_bounds(q2_max: float) -> dict[str, float]:
    """Bounds of the R2 over |q1|, |q2| <= q2_max < pi, derived by hand.

    With s = cos q2, M = [[a + 2bs, c + bs], [c + bs, c]] where
    a = m1 l1^2 + m2 (l1^2 + l2^2) + I1 + I2, b = m2 l1 l2, c = m2 l2^2 + I2, so
    tr = a + c + 2bs and det = ac - c^2 - b^2 s^2. The eigenvalues
    (tr +- sqrt(tr^2 - 4 det))/2 are extremal at an end of s in [cos q2_max, 1]
    or where d(lambda)/ds = 0; the stationary points solve
    16 b^2 D = D'^2 with D = tr^2 - 4 det (squared form, checked below).
    C = h [[-v2, -(v1 + v2)], [v1, 0]] with h = b sin q2, so C_max = b max|sin q2| kappa,
    kappa = max over unit v of the spectral norm of that 2x2 matrix (1-D maximisation).
    G_max = sqrt((A + B)^2 + B^2), A = (m1 + m2) l1 g, B = m2 l2 g, at q = 0.
    """
    s = sp.symbols("s", real=True)
    a = sp.nsimplify(M1 * L1**2 + M2 * (L1**2 + L2**2) + I1 + I2)
    b = sp.nsimplify(M2 * L1 * L2)
    c = sp.nsimplify(M2 * L2**2 + I2)
    tr = a + c + 2 * b * s
    det = a * c - c**2 - b**2 * s**2
    D = sp.expand(tr**2 - 4 * det)
    lam_hi = (tr + sp.sqrt(D)) / 2
    lam_lo = (tr - sp.sqrt(D)) / 2
    s_lo = math.cos(q2_max)
    candidates = [s_lo, 1.0]
    for root in sp.solve(sp.Eq(16 * b**2 * D, sp.diff(D, s) ** 2), s):
        r = complex(root)
        if abs(r.imag) < 1e-12 and s_lo <= r.real <= 1:
            candidates.append(r.real)
    hi = max(float(lam_hi.subs(s, x)) for x in candidates)
    lo = min(float(lam_lo.subs(s, x)) for x in candidates)

    def neg_sigma2(psi: float) -> float:
        f = 2 + math.sin(psi)
        d = (1 + math.cos(psi) + math.sin(psi)) / 2
        return -(f + math.sqrt(max(f * f - 4 * d * d, 0.0))) / 2

    grid = np.linspace(0, 2 * np.pi, 2001)
    psi0 = grid[np.argmin([neg_sigma2(p) for p in grid])]
    res = minimize_scalar(neg_sigma2, bounds=(psi0 - 0.01, psi0 + 0.01), method="bounded", options={"xatol": 1e-12})
    kappa = math.sqrt(-res.fun)
    sin_max = 1.0 if q2_max >= math.pi / 2 else math.sin(q2_max)
    A, B = (M1 + M2) * L1 * G0, M2 * L2 * G0
    return {
        "M_max": hi, "M_min": lo, "m_max": 1 / lo, "m_min": 1 / hi,
        "C_max": float(b) * sin_max * kappa, "G_max": math.hypot(A + B, B), "F_max": 0.0,
    }


@pytest.fixture(scope="module")
def r2_bounds():
    dyn = load_dynamics("r2")
    return compute_bounds(dyn, box_for(dyn.robot))


def test_r2_bounds_equal_closed_form(r2_bounds) -> None:
    expected = _r2_closed_form_bounds(2 * math.pi / 3)
    for name, value in expected.items():
        assert_allclose(getattr(r2_bounds, name).value, value, rtol=1e-6, atol=1e-12, err_msg=name)


def test_r2_bounds_small_box_closed_form() -> None:
    # |q2| <= pi/4 < pi/2: sin is not saturated, so C_max scales with sin(pi/4).
    dyn = load_dynamics("r2")
    box = box_for(dyn.robot).replace(theta_min=[-math.pi / 4] * 2, theta_max=[math.pi / 4] * 2)
    bounds = compute_bounds(dyn, box)
    for name, value in _r2_closed_form_bounds(math.pi / 4).items():
        assert_allclose(getattr(bounds, name).value, value, rtol=1e-6, atol=1e-12, err_msg=name)


def test_bound_results_say_how_they_were_obtained(r2_bounds) -> None:
    for name in ("M_max", "M_min", "C_max", "G_max"):
        b = getattr(r2_bounds, name)
        assert not b.certified
        assert "local optimum" in b.method
        assert "estimate" in b.guarantee
        assert b.n_starts == BoundSettings().n_starts and len(b.statuses) == b.n_starts
        assert b.n_samples >= BoundSettings().n_samples
        assert b.time_s > 0
    assert r2_bounds.F_max.guarantee == "exact"
    d = r2_bounds.to_dict()
    assert set(d) == {"robot", "box", "bounds"}
    assert set(d["box"]) >= {"theta_min", "theta_max", "nu_min", "nu_max", "u_min", "u_max"}
    for name in ("M_max", "M_min", "m_max", "m_min", "C_max", "G_max", "F_max"):
        assert {"value", "q", "method"} <= set(d["bounds"][name])


def test_coriolis_slices_reassemble_C() -> None:
    # C(q, v) = sum_k v_k C_k(q) since C is linear in v.
    dyn = load_dynamics("iiwa14")
    rng = np.random.default_rng(5)
    Ck = coriolis_slices(dyn)
    for _ in range(5):
        q, v = rng.uniform(-2, 2, 7), rng.uniform(-1, 1, 7)
        slices = np.array(Ck(q)).reshape(7, 7, 7)  # [i, k, j]
        assert_allclose(np.einsum("k,ikj->ij", v, slices), dyn.numeric("C", q, v), atol=1e-12)


@pytest.mark.parametrize("name", ["iiwa14", "ur5e", "fr3"])
def test_bounds_attained_and_not_exceeded_by_100k_samples(name: str) -> None:
    # Oracle: 100 000 seeded uniform random configurations (independent of the
    # Sobol sampling and the optimiser), evaluated through the batch-mapped functions.
    dyn = load_dynamics(name)
    box = box_for(dyn.robot)
    b = compute_bounds(dyn, box)
    model, data = dyn.robot.model, dyn.robot.model.createData()
    import pinocchio as pin

    def eig(q):
        M = pin.crba(model, data, q)
        return np.linalg.eigvalsh(np.triu(M) + np.triu(M, 1).T)

    # attained at the reported configuration (Pinocchio numerics as the oracle)
    assert box.contains(b.M_max.q) and box.contains(b.M_min.q) and box.contains(b.G_max.q)
    assert_allclose(eig(b.M_max.q)[-1], b.M_max.value, rtol=1e-9)
    assert_allclose(eig(b.M_min.q)[0], b.M_min.value, rtol=1e-9)
    assert_allclose(np.linalg.norm(pin.computeGeneralizedGravity(model, data, b.G_max.q)), b.G_max.value, rtol=1e-9)
    C = pin.computeCoriolisMatrix(model, data, b.C_max.q, b.C_max.v)
    assert_allclose(np.linalg.norm(b.C_max.v), 1.0, rtol=1e-12)
    assert_allclose(np.linalg.norm(C, 2), b.C_max.value, rtol=1e-9)

    rng = np.random.default_rng(2024)
    N = 100_000
    Q = rng.uniform(box.theta_min, box.theta_max, size=(N, box.n))
    n = box.n
    Ms = np.array(dyn.M.map(N, "serial")(Q.T)).reshape(n, N, n).transpose(1, 0, 2)
    lam = np.linalg.eigvalsh(Ms)
    assert lam[:, -1].max() <= b.M_max.value * (1 + 1e-9)
    assert lam[:, 0].min() >= b.M_min.value * (1 - 1e-9)
    Gs = np.array(dyn.G.map(N, "serial")(Q.T)).T
    assert np.linalg.norm(Gs, axis=1).max() <= b.G_max.value * (1 + 1e-9)
    V = rng.normal(size=(N, n))
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    Cs = np.array(dyn.C.map(N, "serial")(Q.T, V.T)).reshape(n, N, n).transpose(1, 0, 2)
    assert np.linalg.norm(Cs, ord=2, axis=(1, 2)).max() <= b.C_max.value * (1 + 1e-9)


def test_sampling_is_seeded_and_inside_box() -> None:
    box = box_for(load_dynamics("iiwa14").robot)
    A, B = sample_box(box, 256, seed=3), sample_box(box, 256, seed=3)
    assert_allclose(A, B)
    assert np.all(A >= box.theta_min) and np.all(A <= box.theta_max)
    assert not np.allclose(A, sample_box(box, 256, seed=4))


def _slow_nlp_solver():
    """The bounds' IPOPT solver on a 40-variable multimodal problem: milliseconds a solve."""
    import casadi as ca

    from feasibility.bounds import _Ipopt

    x = ca.SX.sym("x", 40)
    return _Ipopt({"x": x, "f": ca.sum1(ca.sin(x) ** 2 * ca.cos(3 * x)) + 1e-3 * ca.sumsqr(x - 1)}, 1e-12)


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_a_signal_during_the_ipopt_starts_stops_the_search(signame: str) -> None:
    # casadi runs Python's signal handlers inside IPOPT's iterations and turns what they raise into a
    # failed solve ("NonIpopt_Exception_Thrown"); the search would go on. With the bounds' solver (each
    # solve under deferred_signals), a signal sent from another thread 0.3 s into 5 s of seeded solves
    # reaches the handler in place after the solve it interrupted: the loop stops within a second of it,
    # and no solve ends in that failure.
    import signal
    import threading
    import time

    class Stop(BaseException):
        pass

    def handler(signum, frame):
        raise Stop()

    signum = getattr(signal, signame)
    previous = signal.signal(signum, handler)
    solver = _slow_nlp_solver()
    statuses, sent = [], []
    timer = threading.Timer(0.3, lambda: (sent.append(time.perf_counter()), signal.pthread_kill(
        threading.main_thread().ident, signum)))
    start = time.perf_counter()
    try:
        with pytest.raises(Stop):
            timer.start()
            for i in range(100_000):
                solver(x0=3.0 * np.random.default_rng(i).normal(size=40))
                statuses.append(solver.stats()["return_status"])
                if time.perf_counter() - start > 5.0:
                    break
        stopped = time.perf_counter()
    finally:
        timer.cancel()
        signal.signal(signum, previous)
    assert sent and stopped - sent[0] < 1.0, (sent, stopped)
    assert "NonIpopt_Exception_Thrown" not in statuses
    assert signal.getsignal(signum) is previous


def test_deferred_signals_leaves_the_handlers_as_they_were() -> None:
    # A block without a signal changes nothing: the handlers after it are the ones before, and an ignored
    # signal stays ignored inside it.
    import signal

    from feasibility._signals import deferred_signals

    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    old_term = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        with deferred_signals() as deliver:
            assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGINT) is not before[signal.SIGINT]
            deliver()
        assert signal.getsignal(signal.SIGINT) is before[signal.SIGINT]
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGTERM, old_term)
    assert {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)} == before
