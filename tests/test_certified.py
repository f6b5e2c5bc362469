"""Certified enclosures of the dynamics bounds (feasibility.certified).

References: the closed-form R2 dynamics of Cao, Cao & Song (2022) as written
in ``r2-cao-model.md`` (extremes found in mpmath at 200 bits), mpmath
eigenvalues, and dense seeded sampling of the three 7- and 6-joint arms.
"""

from __future__ import annotations

import itertools
import json
import math
import time
import warnings

import mpmath
import numpy as np
import pytest
from support import load_dynamics

from feasibility.bounds import coriolis_slices
from feasibility.certified import (
    TARGET_GAPS,
    CertifiedBound,
    CertifySettings,
    _Builder,
    _christoffel,
    _hopm,
    _vertex_offsets,
    _psd_part,
    _run,
    _sextic_norm_upper,
    _tensor_majorant_norm,
    _unfold_norm_upper,
    certify_bounds,
    eig_bounds,
    extreme_eig_perturbed,
    format_certified,
    lambda_max_upper,
)
from feasibility.errors import InputError
from feasibility.paper.boxes import box_for

mpmath.mp.prec = 200

# R2 parameters (r2-cao-model.md)
M1, M2, L1, L2, I1, I2, G = 2.0, 0.85, 0.35, 0.31, 0.061125, 0.02042, 9.8


def _golden(f, a: mpmath.mpf, b: mpmath.mpf, maximise: bool, grid: int = 2000, iters: int = 200) -> mpmath.mpf:
    """Extreme of a smooth function on [a, b]: grid bracket, then golden-section search, in mpmath."""
    sgn = 1 if maximise else -1
    xs = [a + (b - a) * k / grid for k in range(grid + 1)]
    k = max(range(grid + 1), key=lambda i: sgn * f(xs[i]))
    lo, hi = xs[max(k - 1, 0)], xs[min(k + 1, grid)]
    phi = (mpmath.sqrt(5) - 1) / 2
    for _ in range(iters):
        x1, x2 = hi - phi * (hi - lo), lo + phi * (hi - lo)
        if sgn * f(x1) >= sgn * f(x2):
            hi = x2
        else:
            lo = x1
    return max(sgn * f(x) for x in (lo, hi, xs[k])) * sgn


def _r2_eigs(kappa: mpmath.mpf) -> tuple[mpmath.mpf, mpmath.mpf]:
    """Eigenvalues of the Cao R2 mass matrix as functions of kappa = cos q2 (closed form)."""
    a = M1 * L1**2 + M2 * (L1**2 + L2**2) + I1 + I2
    b = M2 * L1 * L2
    c = M2 * L2**2 + I2
    m11, m12, m22 = mpmath.mpf(a) + 2 * b * kappa, mpmath.mpf(c) + b * kappa, mpmath.mpf(c)
    disc = mpmath.sqrt((m11 - m22) ** 2 + 4 * m12**2)
    return (m11 + m22 - disc) / 2, (m11 + m22 + disc) / 2


_REFS: dict[tuple[float, float], dict[str, float]] = {}


def _r2_references(box) -> dict[str, float]:
    key = (float(box.theta_min[1]), float(box.theta_max[1]))
    if key not in _REFS:
        _REFS[key] = _r2_references_uncached(box)
    return _REFS[key]


def _r2_references_uncached(box) -> dict[str, float]:
    lo2, hi2 = mpmath.mpf(box.theta_min[1]), mpmath.mpf(box.theta_max[1])
    assert lo2 < 0 < hi2 and -lo2 < mpmath.pi and hi2 < mpmath.pi

    def lam_max(q2):
        return _r2_eigs(mpmath.cos(q2))[1]

    def lam_min(q2):
        return _r2_eigs(mpmath.cos(q2))[0]

    M_max = _golden(lam_max, lo2, hi2, True)
    M_min = _golden(lam_min, lo2, hi2, False)
    # C = h [[-v2, -(v1+v2)], [v1, 0]], h = m2 l1 l2 sin q2: |h| peaks at q2 = pi/2 (inside the box)
    assert hi2 > mpmath.pi / 2

    def knorm(theta):
        v1, v2 = mpmath.cos(theta), mpmath.sin(theta)
        fro2 = v2**2 + (v1 + v2) ** 2 + v1**2
        det = v1 * (v1 + v2)
        return mpmath.sqrt((fro2 + mpmath.sqrt(fro2**2 - 4 * det**2)) / 2)

    C_max = M2 * L1 * L2 * _golden(knorm, mpmath.mpf(0), mpmath.pi, True)
    A, B = (M1 + M2) * L1 * G, M2 * L2 * G
    G_max = mpmath.sqrt((mpmath.mpf(A) + B) ** 2 + mpmath.mpf(B) ** 2)  # at q = 0, inside the box
    return {"M_max": float(M_max), "M_min": float(M_min), "C_max": float(C_max), "G_max": float(G_max),
            "m_max": float(1 / M_min), "m_min": float(1 / M_max), "F_max": 0.0}


@pytest.fixture(scope="module", params=["second-order", "first-order"])
def r2_results(request):
    dyn = load_dynamics("r2")
    box = box_for(dyn.robot)
    start = time.perf_counter()
    res = certify_bounds(dyn, box, budget_s=30.0, rel_gap=1e-4, settings=CertifySettings(model=request.param))
    print(f"\nR2 certified bounds ({request.param}) in {time.perf_counter() - start:.2f} s")
    print(format_certified(res))
    return box, res


@pytest.mark.parametrize("name", ["M_max", "M_min", "m_max", "m_min", "C_max", "G_max", "F_max"])
def test_r2_enclosure_contains_closed_form_value_and_is_narrow(r2_results, name: str) -> None:
    # Closed forms of r2-cao-model.md; relative width of the enclosure at most 1e-3.
    box, res = r2_results
    ref = _r2_references(box)[name]
    b = res[name]
    assert b.certified and b.converged
    lo, hi = b.enclosure
    assert lo <= ref <= hi, (name, lo, ref, hi)
    assert hi - lo <= 1e-3 * max(abs(ref), 1e-300) or ref == hi == lo == 0.0


def test_r2_attained_ends_are_values_at_witness_configurations(r2_results) -> None:
    # The attained end must not exceed the value at the reported configuration (closed form).
    box, res = r2_results
    kappa = mpmath.cos(mpmath.mpf(res["M_max"].witness_q[1]))
    assert res["M_max"].enclosure[0] <= float(_r2_eigs(kappa)[1])
    kappa = mpmath.cos(mpmath.mpf(res["M_min"].witness_q[1]))
    assert res["M_min"].enclosure[1] >= float(_r2_eigs(kappa)[0])


# ------------------------------------------------------------------ rigorous eigenvalues
def test_eig_bounds_contain_mpmath_eigenvalues() -> None:
    rng = np.random.default_rng(7)
    A = rng.normal(size=(30, 6, 6))
    A = A + np.swapaxes(A, 1, 2)
    A[:5] *= 1e-8  # tiny and
    A[5:10] += 1e3 * np.eye(6)  # shifted spectra
    lmin, lmax, eps, _ = eig_bounds(A)
    for k in range(A.shape[0]):
        ev = mpmath.eigsy(mpmath.matrix(A[k].tolist()), eigvals_only=True)
        ev = sorted(ev[i] for i in range(6))
        assert abs(ev[0] - mpmath.mpf(lmin[k])) <= eps[k]
        assert abs(ev[-1] - mpmath.mpf(lmax[k])) <= eps[k]
        assert eps[k] < 1e-12 * max(1.0, abs(float(ev[-1])), abs(float(ev[0])))


@pytest.mark.parametrize("largest", [True, False])
def test_perturbed_extreme_eigenvalue_bound_holds_for_sampled_perturbations(largest: bool) -> None:
    # Every |P| <= E keeps lambda_max(A + P) below the bound (lambda_min above); numpy eigenvalues
    # of A + P with a 1e-12 margin serve as the reference (their error is ~1e-15 here).
    rng = np.random.default_rng(11)
    n = 5
    A = rng.normal(size=(40, n, n))
    A = A + np.swapaxes(A, 1, 2) + np.diag(np.arange(n) * 3.0)
    E = np.abs(rng.normal(size=(40, n, n))) * 10.0 ** rng.integers(-6, 0, (40, 1, 1))
    E = np.maximum(E, np.swapaxes(E, 1, 2))
    _, _, eps, X, lam, fn = eig_bounds(A, full=True)
    bound = extreme_eig_perturbed(lam, X, eps, fn, E, largest)
    for _ in range(200):
        P = rng.uniform(-1, 1, E.shape) * E
        P = np.triu(P) + np.swapaxes(np.triu(P, 1), 1, 2)
        ev = np.linalg.eigvalsh(A + P)
        val = ev[:, -1] if largest else -ev[:, 0]
        assert np.all(val <= bound + 1e-12)


def test_perturbed_bound_is_sharp_for_perturbation_away_from_extreme_eigenvector() -> None:
    # A = diag(1e-4, 1, 2, 3), P couples only the three large directions: Weyl would lose
    # ||E||_2 = 0.3 on lambda_min; the eigenvector-aware bound loses (almost) nothing.
    A = np.diag([1e-4, 1.0, 2.0, 3.0])[None]
    E = np.zeros((1, 4, 4))
    E[0, 1:, 1:] = 0.1
    _, _, eps, X, lam, fn = eig_bounds(A, full=True)
    lower = -extreme_eig_perturbed(lam, X, eps, fn, E, largest=False)[0]
    assert 1e-4 - 1e-9 <= lower <= 1e-4 + 1e-12


def test_lambda_max_upper_bounds_mpmath_eigenvalues_closely() -> None:
    # Seeded symmetric matrices of sizes 1e-6 to 1e3, two of them with a double largest eigenvalue and one
    # with a cluster 1e-13 apart: each bound is at least the largest eigenvalue (mpmath, 200 bits) and
    # within 1e-10 of the matrix's size above it.
    rng = np.random.default_rng(31)
    n = 7
    A = rng.normal(size=(30, n, n))
    A = A + np.swapaxes(A, 1, 2)
    A *= 10.0 ** rng.uniform(-6, 3, (30, 1, 1))
    Q, _ = np.linalg.qr(rng.normal(size=(3, n, n)))
    for k, top in enumerate(([2.0, 2.0], [5.0, 5.0], [1.0, 1.0 - 1e-13])):
        d = np.concatenate([top, rng.uniform(-3, 0.5, n - 2)])
        A[k] = (Q[k] * d) @ Q[k].T
        A[k] = 0.5 * (A[k] + A[k].T)
    bound = lambda_max_upper(A)
    for k in range(A.shape[0]):
        ev = mpmath.eigsy(mpmath.matrix(A[k].tolist()), eigvals_only=True)
        top = max(ev[i] for i in range(n))
        size = float(np.max(np.sum(np.abs(A[k]), axis=1)))
        assert mpmath.mpf(float(bound[k])) >= top
        assert bound[k] - float(top) <= 1e-10 * size


def test_lambda_max_upper_falls_back_when_the_factorization_fails(monkeypatch) -> None:
    # Float eigenvalues 1% low make mu I - B indefinite, so the Cholesky check fails and the batch
    # goes to eig_bounds: the bounds still hold (against numpy's eigenvalues, error ~1e-15 here).
    # A non-finite matrix gets an infinite bound without reaching the eigensolvers.
    rng = np.random.default_rng(32)
    A = rng.normal(size=(6, 5, 5))
    A = A + np.swapaxes(A, 1, 2) + 10.0 * np.eye(5)
    A[5, 0, 1] = A[5, 1, 0] = np.inf
    exact = np.linalg.eigvalsh(A[:5])[:, -1]
    low = np.linalg.eigvalsh
    monkeypatch.setattr(np.linalg, "eigvalsh", lambda B: low(B) * 0.99)
    bound = lambda_max_upper(A)
    assert np.all(bound[:5] >= exact) and np.all(bound[:5] <= exact + 1e-10)
    assert bound[5] == np.inf


def test_psd_part_is_a_loewner_bound_mpmath() -> None:
    # For t in [0, 1]: t S - P = W - (positive semidefinite) with |W| <= B, so lambda_max(t S - P)
    # <= ||B||_2; mpmath eigenvalues at 200 bits are the reference. S has both signs of
    # eigenvalues and tiny ones; P = 0 (or the full S) would fail for some t.
    rng = np.random.default_rng(21)
    n = 5
    S = rng.normal(size=(12, n, n))
    S = S + np.swapaxes(S, 1, 2)
    S[:4] *= 1e-9
    P, B = _psd_part(S)
    for k in range(S.shape[0]):
        bnorm = mpmath.mpf(float(np.linalg.norm(B[k], 2))) * (1 + mpmath.mpf(2) ** -40)
        for t in (0.0, 0.3, 1.0):
            D = mpmath.matrix(n, n)
            for i in range(n):
                for j in range(n):
                    D[i, j] = mpmath.mpf(t) * mpmath.mpf(S[k, i, j]) - mpmath.mpf(P[k, i, j])
            ev = mpmath.eigsy(D, eigvals_only=True)
            assert max(ev[i] for i in range(n)) <= bnorm
        assert float(np.max(B[k])) < 1e-12 * max(1.0, float(np.max(np.abs(S[k]))))
    # the positive part is not the trivial bound: for t = 1 the negative eigenvalues are dropped
    lam = np.linalg.eigvalsh(S[5])
    np.testing.assert_allclose(np.linalg.eigvalsh(P[5]), np.sort(np.maximum(lam, 0.0)), atol=1e-12)


def test_vertex_values_of_the_model_match_exact_rational_sums_within_their_rounding_bound() -> None:
    # The model's variation at a vertex s of the box, sum g_i s_i r_i + sum_{i<j} h_ij s_i s_j r_i r_j
    # + sum_{i<j<k} h3_ijk s_i s_j s_k r_i r_j r_k (AffineForm's definition), summed exactly in rationals
    # from the float coefficients, lies within the returned rounding bound of the float values, at
    # every vertex of every box; the bound is not vacuous (below 1e-12 of the terms' magnitudes).
    from fractions import Fraction
    from itertools import combinations

    from feasibility.interval import AffineForm, triples

    rng = np.random.default_rng(5)
    N, m, d = 3, 4, 4
    h = rng.normal(size=(N, m, d, d))
    h = h + np.swapaxes(h, 2, 3)
    h[:, :, np.arange(d), np.arange(d)] = 0.0
    trip = list(zip(*triples(d)))
    A = AffineForm(rng.normal(size=(N, m)), rng.normal(size=(N, m, d)) * 10.0 ** rng.integers(-6, 3, size=(N, m, d)),
                   np.zeros((N, m)), np.zeros((N, m, d)), h, None, rng.normal(size=(N, m, len(trip))))
    radius = rng.uniform(0.05, 1.5, size=(N, d))
    signs = np.array([[1.0 if (v >> i) & 1 else -1.0 for i in range(d)] for v in range(2 ** d)])
    off, err = _vertex_offsets(A, radius, signs)
    assert off.shape == (N, 2 ** d, m) and err.shape == (N, m)
    for n in range(N):
        r = [Fraction(float(x)) for x in radius[n]]
        for v, sv in enumerate(signs):
            s = [Fraction(int(x)) for x in sv]
            for k in range(m):
                exact = sum(Fraction(float(A.g[n, k, i])) * s[i] * r[i] for i in range(d))
                exact += sum(Fraction(float(A.h[n, k, i, j])) * s[i] * s[j] * r[i] * r[j]
                             for i, j in combinations(range(d), 2))
                exact += sum(Fraction(float(A.h3[n, k, p])) * s[i] * s[j] * s[l] * r[i] * r[j] * r[l]
                             for p, (i, j, l) in enumerate(trip))
                assert abs(Fraction(float(off[n, v, k])) - exact) <= Fraction(float(err[n, k]))
    iu, ju = np.triu_indices(d, 1)
    ti, tj, tl = triples(d)
    magnitude = (np.einsum("nmd,nd->nm", np.abs(A.g), radius)
                 + np.einsum("nmp,np->nm", np.abs(A.h[:, :, iu, ju]), radius[:, iu] * radius[:, ju])
                 + np.einsum("nmp,np->nm", np.abs(A.h3), radius[:, ti] * radius[:, tj] * radius[:, tl]))
    assert np.all(err < 1e-12 * magnitude)


def test_r2_box_lower_bound_of_lambda_min_against_closed_form() -> None:
    # Each sub-box of q2: the proven lower bound of lambda_min (Loewner bound of the pure
    # second-order term) lies below the closed-form minimum over the sub-box (mpmath golden
    # section), and within 0.3 % of it on boxes of half-width 0.05 rad.
    dyn = load_dynamics("r2")
    build = _Builder(dyn, box_for(dyn.robot), None, CertifySettings(), lambda msg: None)
    q = build.eigen(False).quantity
    assert q.model.diagonal and q.d == 1
    rng = np.random.default_rng(31)
    for radius in (0.05, 0.3, 1.0):
        centre = rng.uniform(-2.0, 2.0, (8, 1))
        ub, _ = q.upper(centre, np.full((8, 1), radius))
        for i in range(8):
            a, b = mpmath.mpf(centre[i, 0] - radius), mpmath.mpf(centre[i, 0] + radius)
            ref = _golden(lambda x: _r2_eigs(mpmath.cos(x))[0], a, b, False, grid=400, iters=80)
            assert -ub[i] <= ref, (radius, centre[i], -ub[i], ref)
            if radius == 0.05:
                assert float(ref) + ub[i] <= 3e-3 * float(ref)


# ------------------------------------------------------------------ soundness on real arms
N_SAMPLES = 100_000


def _slice_tensors(dyn, Q: np.ndarray) -> np.ndarray:
    """The Coriolis slice tensors ``(N, k, i, j)`` (slice k is dC/dv_k) at configurations ``(N, n)``."""
    n, N = dyn.n, Q.shape[0]
    out = np.array(coriolis_slices(dyn).map(N)(Q.T))  # (n, N*n*n): block (b, k) holds C_k(q_b)
    return out.reshape(n, N, n, n).transpose(1, 2, 0, 3)


def _sample_values(dyn, box, rng) -> dict[str, np.ndarray]:
    n = dyn.n
    Q = rng.uniform(box.theta_min, box.theta_max, (N_SAMPLES, n))
    V = rng.normal(size=(N_SAMPLES, n))
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    Ms = np.array(dyn.M.map(N_SAMPLES)(Q.T)).reshape(n, N_SAMPLES, n).transpose(1, 0, 2)
    lam = np.linalg.eigvalsh(Ms)
    Gs = np.array(dyn.G.map(N_SAMPLES)(Q.T)).T
    Cs = np.array(dyn.C.map(N_SAMPLES)(Q.T, V.T)).reshape(n, N_SAMPLES, n).transpose(1, 0, 2)
    Fs = np.array(dyn.F.map(N_SAMPLES)(V.T)).T
    return {
        "M_max": lam[:, -1], "M_min": lam[:, 0], "m_max": 1.0 / lam[:, 0], "m_min": 1.0 / lam[:, -1],
        "G_max": np.linalg.norm(Gs, axis=1), "C_max": np.linalg.norm(Cs, ord=2, axis=(1, 2)),
        "F_max": np.linalg.norm(Fs, axis=1),
    }


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["iiwa14", "ur5e", "fr3"])
def test_no_sampled_value_beyond_the_proven_end(robot: str) -> None:
    # 100 000 seeded configurations (and unit velocities for C and F): none may exceed a proven
    # supremum bound or fall below a proven infimum bound.
    dyn = load_dynamics(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        box = box_for(dyn.robot)
        start = time.perf_counter()
        res = certify_bounds(dyn, box, budget_s=2.0, rel_gap=1e-3)
    print(f"\n{robot}: certified bounds in {time.perf_counter() - start:.1f} s")
    print(format_certified(res))
    values = _sample_values(dyn, box, np.random.default_rng(2024))
    for name, b in res.items():
        v = values[name]
        lo, hi = b.enclosure
        if b.kind == "sup":
            assert np.all(v <= hi), (name, v.max(), hi)
        else:
            assert np.all(v >= lo), (name, v.min(), lo)
        assert b.certified or math.isinf(b.proven)


@pytest.mark.slow
def test_ur5e_coriolis_enclosure_through_the_sextic_form_holds_for_samples() -> None:
    # C_max on UR5e to its 5% target: the unfolding norms alone stop at 16.9% (their floor at the
    # maximiser, benchmarks/certified.py), so a gap below 16% means the sextic form set boxes aside.
    # No ||C(q, v)|| at 100 000 seeded configurations and unit velocities exceeds the proven end, nor
    # the tensor norm (alternating power method) at the witness and 20 000 configurations within 0.1 rad
    # of it, the largest of which is at least the attained end.
    dyn = load_dynamics("ur5e")
    box = box_for(dyn.robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = certify_bounds(dyn, box, budget_s=90.0, rel_gap={"C_max": 0.05}, names=("C_max",))
    b = res["C_max"]
    print(f"\nur5e C_max {b.enclosure}, gap {b.gap:.3f}, {b.boxes} boxes, {b.time_s:.1f} s")
    assert b.certified and b.gap < 0.16
    assert np.all(_sample_values(dyn, box, np.random.default_rng(2025))["C_max"] <= b.enclosure[1])
    n, N = dyn.n, 20000
    rng = np.random.default_rng(2026)
    Q = np.clip(b.witness_q + rng.uniform(-0.1, 0.1, (N, n)), box.theta_min, box.theta_max)
    Q[0] = b.witness_q  # the attained end is a rigorous lower bound of the value there
    tau = _hopm(_slice_tensors(dyn, Q), iters=100)[0]
    assert b.enclosure[0] <= tau.max() * (1 + 1e-9) and np.all(tau <= b.enclosure[1])


@pytest.mark.parametrize("robot, name, gap", [("iiwa14", "G_max", 1e-2), ("ur5e", "C_max", 0.1)])
def test_two_processes_give_the_one_process_search(robot: str, name: str, gap: float) -> None:
    # The search stays in one process and only the bounding of each batch is split, so two processes
    # visit the same boxes and end at the same enclosure as one (the reference: the one-process run).
    dyn = load_dynamics(robot)
    box = box_for(dyn.robot)
    runs = [certify_bounds(dyn, box, budget_s=120.0, rel_gap={name: gap}, names=(name,),
                           settings=CertifySettings(processes=p))[name] for p in (1, 2)]
    assert all(b.converged for b in runs)
    assert runs[1].boxes == runs[0].boxes
    np.testing.assert_allclose(runs[1].enclosure, runs[0].enclosure, rtol=1e-12)


def test_short_budget_warns_and_keeps_a_rigorous_upper_end() -> None:
    dyn = load_dynamics("iiwa14")
    with pytest.warns(UserWarning, match="time budget"):
        res = certify_bounds(dyn, budget_s=0.5, rel_gap=1e-6, names=("G_max",))
    b = res["G_max"]
    assert b.certified and not b.converged and "budget" in b.note
    assert b.gap > 1e-6


def test_result_dictionary_and_text() -> None:
    dyn = load_dynamics("r2")
    res = certify_bounds(dyn, budget_s=5.0, rel_gap=1e-3, names=("G_max", "F_max"))
    d = res["G_max"].to_dict()
    assert set(d) >= {"enclosure", "gap", "certified", "boxes", "time_s"}
    text = format_certified(res)
    assert "G_max" in text and "F_max" in text
    # no bound: JSON null instead of inf (the CLI writes strict JSON)
    loose = CertifiedBound("m_max", "sup", (1.0, math.inf), math.inf, False, False, 1, 0.1)
    assert loose.to_dict()["enclosure"] == [1.0, None] and loose.to_dict()["gap"] is None
    json.dumps(loose.to_dict(), allow_nan=False)


@pytest.mark.parametrize("robot", ["iiwa14", "ur5e"])
def test_box_bounds_hold_for_dense_samples_of_each_box(robot: str) -> None:
    # Soundness of one bounding step of each quantity (second-order model, Christoffel C) on
    # seeded sub-boxes of half-width 0.3 rad: no float value at 3000 seeded points of a box
    # (numpy eigenvalues, norms, the alternating power method for C) exceeds its bound.
    dyn = load_dynamics(robot)
    build = _Builder(dyn, box_for(dyn.robot), None, CertifySettings(), lambda msg: None)
    rng = np.random.default_rng(99)
    for problem in (build.eigen(True), build.eigen(False), build.gravity(), build.coriolis()):
        q = problem.quantity
        lo, hi = problem.lo, problem.hi
        centre = rng.uniform(lo + 0.3, hi - 0.3, (6, q.d))
        radius = np.full((6, q.d), 0.3)
        ub, _ = q.upper(centre, radius)
        for i in range(6):
            x = centre[i] + radius[i] * rng.uniform(-1, 1, (3000, q.d))
            vals = q.value(x)
            assert np.all(vals <= ub[i]), (robot, q.name, float(vals.max()), float(ub[i]))


def test_christoffel_symbols_contracted_through_m_match_their_own_contraction_on_iiwa14() -> None:
    # iiwa14's Christoffel symbols are contracted through M (their contraction costs more than
    # CONTRACT_THROUGH_MIN); on seeded boxes of half-width 0.3 rad their Taylor models (as the C_max search
    # builds them) agree with those of the symbols' own coefficients, an independent evaluation: centre
    # values within the two models' bounds, gradients and mixed terms to 1e-12 of the largest entry,
    # bounds within 1%. The search's soundness with them: test_box_bounds_hold_for_dense_samples_of_each_box.
    dyn = load_dynamics("iiwa14")
    build = _Builder(dyn, box_for(dyn.robot), None, CertifySettings(), lambda msg: None)
    tpM = build.mass_form()
    through, index = _christoffel(tpM, dyn.n)
    own, index_own = _christoffel(tpM, dyn.n, through=False)
    assert through._through is not None and own._through is None
    np.testing.assert_array_equal(index, index_own)
    lo = np.asarray(box_for(dyn.robot).theta_min)[tpM.dims] + 0.3
    hi = np.asarray(box_for(dyn.robot).theta_max)[tpM.dims] - 0.3
    centre = np.random.default_rng(11).uniform(lo, hi, (16, tpM.d))
    radius = np.full_like(centre, 0.3)
    A = through.taylor_model(centre, radius, mixed=True, third=True, centre_order=4)
    B = own.taylor_model(centre, radius, mixed=True, third=True, centre_order=4)
    scale = float(np.abs(B.c).max())
    assert np.all(np.abs(A.c - B.c) <= A.e + B.e)
    assert np.abs(A.g - B.g).max() <= 1e-12 * scale and np.abs(A.h - B.h).max() <= 1e-12 * scale
    np.testing.assert_allclose(A.e, B.e, rtol=1e-2)


def test_fourth_order_at_the_centre_tightens_wide_boxes_of_fr3_mass_matrix() -> None:
    # On FR3's M, boxes of half-width 0.3 rad at seeded centres: bounding the fourth-order terms at
    # the centre (remainder of order 5 from the moments) leaves a smaller remainder than bounding
    # them by the fourth-order moments, which hold everywhere (measured: 1.56 -> 0.83 in spectral
    # norm on the search's widest boxes); both stay sound against 2000 seeded points of each box.
    dyn = load_dynamics("fr3")
    rng = np.random.default_rng(7)
    ub_of, e_of = {}, {}
    for order in ((), ("M_max",)):
        build = _Builder(dyn, box_for(dyn.robot), None, CertifySettings(fourth_order=order), lambda msg: None)
        problem = build.eigen(True)
        q = problem.quantity
        centre = np.random.default_rng(7).uniform(problem.lo + 0.3, problem.hi - 0.3, (8, q.d))
        radius = np.full((8, q.d), 0.3)
        ub_of[order], _ = q.upper(centre, radius)
        e_of[order] = np.linalg.norm(q.model.affine(centre, radius).e.reshape(8, q.n, q.n), 2, axis=(1, 2))
        for i in range(8):
            vals = q.value(centre[i] + radius[i] * rng.uniform(-1, 1, (2000, q.d)))
            assert np.all(vals <= ub_of[order][i])
    assert np.all(e_of[("M_max",)] < 0.8 * e_of[()]), (e_of[("M_max",)], e_of[()])
    assert np.all(ub_of[("M_max",)] < ub_of[()])


def _ur5e_eigen_boxes(largest: bool, seed: int, count: int, width: float):
    """UR5e's eigenvalue search, a seeded generator, and ``count`` seeded boxes of half-width ``width`` [rad]."""
    dyn = load_dynamics("ur5e")
    q = _Builder(dyn, box_for(dyn.robot), None, CertifySettings(), lambda msg: None).eigen(largest).quantity
    rng = np.random.default_rng(seed)
    return q, rng, rng.uniform(-1.5, 1.5, (count, q.d)), np.full((count, q.d), width)


@pytest.mark.parametrize("largest", [True, False])
def test_eigen_box_bound_with_a_threshold_changes_only_boxes_set_aside(largest: bool) -> None:
    # With a threshold, the Gershgorin and comparison bounds run only at the vertices whose Weyl bound
    # is above it. A box whose full bound (no threshold) is above the threshold keeps exactly that bound;
    # one below keeps a bound below the threshold, never below the full one; and no value at 1000 seeded
    # points of a box exceeds its bound (UR5e, boxes of half-width 0.3 rad, the threshold the median).
    q, rng, centre, radius = _ur5e_eigen_boxes(largest, seed=23, count=16, width=0.3)
    full, _ = q.upper(centre, radius)
    threshold = float(np.median(full))
    gated, _ = q.upper(centre, radius, threshold, q.value(centre))
    above = full > threshold
    assert above.any() and (~above).any()
    assert np.array_equal(gated[above], full[above])
    assert np.all(gated[~above] <= threshold) and np.all(gated[~above] >= full[~above])
    for i in range(16):
        vals = q.value(centre[i] + radius[i] * rng.uniform(-1, 1, (1000, q.d)))
        assert np.all(vals <= gated[i])


@pytest.mark.parametrize("largest", [True, False])
def test_eigen_box_bound_skips_only_vertices_that_cannot_set_it(largest: bool) -> None:
    # The Gershgorin and comparison bounds are computed first at each box's vertex of largest float
    # extreme eigenvalue, then only at vertices still above that vertex's bound. The box bound equals
    # the largest over all vertices of the smaller of Weyl's and extreme_eig_perturbed's bound (every
    # bound at every vertex), computed here from the same vertex matrices (UR5e, 12 seeded boxes).
    q, _, centre, radius = _ur5e_eigen_boxes(largest, seed=24, count=12, width=0.2)
    got, _ = q.upper(centre, radius)
    calls = []

    def every_vertex(bound, at, lam, X, eps, fn, E, above):
        calls.append(1)
        bound[...] = np.minimum(bound, extreme_eig_perturbed(lam, X, eps, fn, E[:, None], largest, True))

    q._sharpen = every_vertex
    want, _ = q.upper(centre, radius)
    assert calls
    assert np.array_equal(got, want)


@pytest.mark.parametrize("name", ["M_max", "M_min", "C_max"])
def test_perron_split_score_leaves_the_bound_unchanged(name: str) -> None:
    # The split score weighted by the direction that sets the bound (the comparison matrix's Perron
    # vector for M, the remainder's alternating-power vectors for C) only chooses where to split: the
    # box bounds equal those with the plain score, and the scores are finite, non-negative and not all
    # equal to the plain choice on these boxes (iiwa14, 64 seeded boxes of 0.15 rad).
    dyn = load_dynamics("iiwa14")
    builds = [_Builder(dyn, box_for(dyn.robot), None, CertifySettings(perron_score=ps), lambda msg: None)
              for ps in ((), (name,))]
    qs = [(b.coriolis() if name == "C_max" else b.eigen(name == "M_max")).quantity for b in builds]
    rng = np.random.default_rng(25)
    centre = rng.uniform(-1.5, 1.5, (64, qs[0].d))
    radius = np.full((64, qs[0].d), 0.15)
    (u0, s0), (u1, s1) = (q.upper(centre, radius) for q in qs)
    assert np.array_equal(u0, u1)
    assert s1.shape == s0.shape and np.all(np.isfinite(s1)) and np.all(s1 >= 0)
    assert np.any(np.argmax(s1, axis=1) != np.argmax(s0, axis=1))


def test_coriolis_bound_without_vertices_holds_for_dense_samples() -> None:
    # The first-order bound of C (no vertex enumeration: more joints than max_vertices_dim), taken in
    # chunks of boxes: no alternating-power value at 2000 seeded points of a box exceeds it.
    dyn = load_dynamics("ur5e")
    build = _Builder(dyn, box_for(dyn.robot), None, CertifySettings(max_vertices_dim=2), lambda msg: None)
    q = build.coriolis().quantity
    assert not q.use_vertices
    rng = np.random.default_rng(41)
    centre = rng.uniform(-1.0, 1.0, (3, q.d))
    ub, _ = q.upper(centre, np.full((3, q.d), 0.1))
    for i in range(3):
        x = centre[i] + 0.1 * rng.uniform(-1, 1, (2000, q.d))
        assert np.all(q.value(x) <= ub[i])


def test_sextic_tensor_norm_bound_is_exact_for_rank_one_tensors() -> None:
    # T_kij = v_k y_i x_j has the tensor norm |v||y||x| (closed form); the sextic bound is then exact
    # up to its rounding allowance, and the unfolding norms are exact as well.
    rng = np.random.default_rng(5)
    for n in (2, 5, 7):
        v, y, x = rng.normal(size=(3, n))
        T = np.einsum("k,i,j->kij", v, y, x)
        exact = np.linalg.norm(v) * np.linalg.norm(y) * np.linalg.norm(x)
        b = float(_sextic_norm_upper(T[None])[0])
        assert exact <= b <= exact * (1 + 1e-9), (n, b, exact)


def test_unfolding_norm_bound_is_the_smallest_unfolding_norm_from_the_singular_values() -> None:
    # Reference: numpy's singular values of the three unfoldings (an independent computation from the
    # Gram matrices' eigenvalue bound). The bound lies at or above the smallest, within 1e-10 of it, for
    # seeded tensors of 2 to 7 joints, a rank-one tensor and the zero tensor (bounded by about 1e-150).
    rng = np.random.default_rng(9)
    for n in (2, 3, 6, 7):
        T = rng.normal(size=(16, n, n, n))
        T[0] = np.einsum("k,i,j->kij", *rng.normal(size=(3, n)))
        T[1] = 0.0
        unfold = [T.reshape(16, n, n * n), T.transpose(0, 2, 1, 3).reshape(16, n, n * n),
                  T.transpose(0, 3, 1, 2).reshape(16, n, n * n)]
        ref = np.min([np.linalg.norm(u, ord=2, axis=(1, 2)) for u in unfold], axis=0)
        b = _unfold_norm_upper(T)
        assert np.all(b >= ref) and np.all(b <= ref * (1 + 1e-10) + 1e-140), np.max(b / np.maximum(ref, 1e-300))


def test_remainder_tensor_norm_bound_is_near_the_norm_and_holds_for_signed_tensors() -> None:
    # For 20 seeded non-negative 7x7x7 tensors E (|normal| entries), the bound of the norm of every B
    # with |B| <= E lies between the alternating power method's value for E (a lower estimate of its
    # norm) and 1.05 times it (1.035 measured; the Frobenius and row-sum bounds alone reach 1.12).
    # Neither E nor any of 199 seeded sign patterns B = S * E of one of them reaches above it.
    rng = np.random.default_rng(8)
    E = np.abs(rng.normal(size=(20, 7, 7, 7)))
    b = _tensor_majorant_norm(E)
    val = _hopm(E, iters=300)[0]
    assert np.all(val <= b) and np.all(b <= 1.05 * val), np.max(b / val)
    B = rng.choice([-1.0, 1.0], size=(200, 7, 7, 7)) * E[0]
    B[0] = E[0]
    assert np.all(_hopm(B, iters=200)[0] <= b[0])
    # an infinite remainder stays infinite (the others are bounded as before), not an eigensolver error
    E[3, 0, 0, 0] = np.inf
    b_inf = _tensor_majorant_norm(E)
    assert np.isinf(b_inf[3]) and np.array_equal(np.delete(b_inf, 3), np.delete(b, 3))


def test_sextic_tensor_norm_bound_is_the_sixth_root_of_the_naive_sextic_matrix_eigenvalue() -> None:
    # Oracle: K built term by term from its definition, H_abc = C_a C_b^T C_c averaged over the six
    # orderings of each multiset {a, b, c}, weighted by the number of orderings; the bound lies at or
    # just above lambda_max(K)^(1/6) (its rounding allowance only).
    rng = np.random.default_rng(8)
    n = 4
    T = rng.normal(size=(5, n, n, n))
    bound = _sextic_norm_upper(T)
    for t, b in zip(T, bound):
        K = np.zeros((n * n, n * n))
        for trip in itertools.combinations_with_replacement(range(n), 3):
            orders = set(itertools.permutations(trip))
            H = sum(t[a] @ t[b].T @ t[c] for a, b, c in orders) / len(orders)
            K += len(orders) * np.outer(H.ravel(), H.ravel())
        exact = np.linalg.eigvalsh(K)[-1] ** (1 / 6)
        assert exact <= b <= exact * (1 + 1e-9)


def test_sextic_tensor_norm_bound_holds_against_a_dense_search() -> None:
    # Two joints: the tensor norm is max over the unit circle of ||sum_k u_k C_k||_2, found on a grid of
    # 20 001 angles (error O(h^2) below the maximum); three and six joints: the alternating power method
    # from 20 starts (a local maximum, so a lower estimate). The bound is never below either.
    rng = np.random.default_rng(6)
    th = np.linspace(0.0, np.pi, 20001)
    U = np.stack([np.cos(th), np.sin(th)], axis=1)
    for _ in range(20):
        T = rng.normal(size=(2, 2, 2))
        grid = np.max(np.linalg.norm(np.einsum("kij,mk->mij", T, U), ord=2, axis=(1, 2)))
        assert _sextic_norm_upper(T[None])[0] >= grid
    for n in (3, 6):
        T = rng.normal(size=(10, n, n, n))
        U = rng.normal(size=(20000, n))
        U /= np.linalg.norm(U, axis=1, keepdims=True)
        sampled = np.max(np.linalg.norm(np.einsum("tkij,mk->tmij", T, U), ord=2, axis=(2, 3)), axis=1)
        best = np.maximum(sampled, _hopm(T, iters=200)[0])
        assert np.all(_sextic_norm_upper(T) >= best)


@pytest.mark.parametrize("robot", ["iiwa14", "ur5e"])
def test_sextic_bound_is_near_the_tensor_norm_of_the_coriolis_slices(robot: str) -> None:
    # At the 20 of 2000 seeded configurations with the largest ||C||, the sextic bound exceeds the
    # alternating power method's value (an attained lower end) by at most 8%; the unfolding norms by
    # at least 12% (15 to 30% measured, the floor that kept C_max above its 5% target).
    dyn = load_dynamics(robot)
    box = box_for(dyn.robot)
    rng = np.random.default_rng(12)
    T = _slice_tensors(dyn, rng.uniform(box.theta_min, box.theta_max, (2000, dyn.n)))
    val = _hopm(T, iters=300)[0]
    top = np.argsort(-val)[:20]
    sextic = _sextic_norm_upper(T[top])
    assert np.all(sextic >= val[top])
    assert np.max(sextic / val[top]) <= 1.08
    assert np.min(_unfold_norm_upper(T[top]) / val[top]) >= 1.12


def test_refined_coriolis_box_bound_is_sharper_and_holds_for_dense_samples() -> None:
    # The sextic refinement of one C_max bounding step on seeded iiwa14 boxes of half-width 0.05 rad:
    # tighter than the unfolding bound, and no alternating-power value at 2000 seeded points of the
    # box exceeds it.
    dyn = load_dynamics("iiwa14")
    q = _Builder(dyn, box_for(dyn.robot), None, CertifySettings(), lambda msg: None).coriolis().quantity
    rng = np.random.default_rng(17)
    centre = rng.uniform(-1.5, 1.5, (4, q.d))
    radius = np.full((4, q.d), 0.05)
    ub, _ = q.upper(centre, radius)
    for i in range(4):
        c, r = centre[i:i + 1], radius[i:i + 1]
        refined = q.upper(c, r, float(ub[i]) * (1 - 1e-9), q.value(c))[0][0]
        assert refined < ub[i]
        x = centre[i] + radius[i] * rng.uniform(-1, 1, (2000, q.d))
        assert np.all(q.value(x) <= refined), (float(q.value(x).max()), float(refined))


def test_bounds_cli_json_has_the_certified_fields() -> None:
    # The JSON of --certified: every bound carries enclosure, gap, certified, converged, time_s;
    # the R2 enclosures contain the closed-form values of r2-cao-model.md.
    import contextlib
    import io

    from feasibility.bounds import main

    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        assert main(["--robot", "r2", "--certified", "--budget-s", "5", "--json", "--samples", "256",
                     "--starts", "2"]) == 0
    data = json.loads(out.getvalue())
    ref = _r2_references(box_for(load_dynamics("r2").robot))
    for name in ("M_max", "M_min", "m_max", "m_min", "C_max", "G_max", "F_max"):
        entry = data["bounds"][name]
        assert {"enclosure", "gap", "certified", "converged", "time_s", "sampled_time_s", "certificate"} <= set(entry)
        lo, hi = entry["enclosure"]
        assert entry["certified"] and lo <= ref[name] <= hi, (name, lo, ref[name], hi)
    assert data["bounds"]["M_max"]["converged"] and data["bounds"]["M_max"]["gap"] <= TARGET_GAPS["M_max"]


@pytest.mark.parametrize("flag, value", [("--budget-s", "0"), ("--rel-gap", "-1"), ("--processes", "0")])
def test_bounds_cli_rejects_bad_certified_flags(flag: str, value: str, capsys) -> None:
    from feasibility.bounds import main
    from feasibility.cli import run_cli

    assert run_cli(main, ["--robot", "r2", "--certified", flag, value]) == 2
    err = capsys.readouterr().err
    assert flag in err and value in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("kwargs", [{"budget_s": 0.0}, {"rel_gap": -1.0}, {"names": ("M_sup",)},
                                    {"settings": CertifySettings(model="third-order")},
                                    {"settings": CertifySettings(loewner=("C_max",))},
                                    {"settings": CertifySettings(processes=0)},
                                    {"settings": CertifySettings(fourth_order=("F_max",))},
                                    {"settings": CertifySettings(perron_score=("G_max",))}])
def test_bad_settings_are_rejected(kwargs) -> None:
    with pytest.raises(InputError):
        certify_bounds(load_dynamics("r2"), **kwargs)


def test_coriolis_slices_reference_agrees_with_bound_module_slices() -> None:
    # The certified C bound evaluates C(q, e_k); the bounds module stacks dC/dv_k: same matrices.
    dyn = load_dynamics("iiwa14")
    n = dyn.n
    q = np.linspace(-1.0, 1.0, n)
    S = np.array(coriolis_slices(dyn)(q)).reshape(n, n, n, order="F")  # (i, j, k)
    for k in range(n):
        np.testing.assert_allclose(S[:, :, k], np.array(dyn.C(q, np.eye(n)[k])), rtol=1e-12, atol=1e-12)


def test_a_budget_spent_on_building_the_models_is_said_in_the_note() -> None:
    # certify_bounds charges the building of a bound's models (the trigonometric form of M: seconds on a
    # 7-joint arm, nothing once cached) to its budget and passes that time on; the note gives the budget as
    # asked and what the building took of it. Given here, so the test does not depend on the cache.
    dyn = load_dynamics("iiwa14")
    problem = _Builder(dyn, box_for(dyn.robot), None, CertifySettings(), lambda msg: None).eigen(True)
    with pytest.warns(UserWarning, match=r"time budget 0\.3 s \(0\.2 s of it building the models\)"):
        b = _run(problem, 0.3, 1e-9, lambda msg: None, setup_s=0.2)
    assert b.certified and not b.converged
    assert "time budget 0.3 s (0.2 s of it building the models) ran out" in b.note
    assert "a larger budget narrows it" in b.note
