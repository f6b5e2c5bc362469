"""Interval arithmetic, Taylor models and trigonometric-polynomial forms (feasibility.interval).

Reference values are computed independently with mpmath at 200 bits from the
exact float ends (every float is an exact rational), so a result that is
rounded to nearest instead of outward fails the containment checks.
"""

from __future__ import annotations

import itertools
import math

import casadi as ca
import mpmath
import numpy as np
import pytest

from feasibility import interval as iv
from feasibility.interval import Interval, IntervalFunction, TrigPolynomial, trig_degrees

mpmath.mp.prec = 200
RNG_SEED = 20240613


def mp(x: float) -> mpmath.mpf:
    return mpmath.mpf(float(x))


def _random_intervals(rng: np.random.Generator, n: int, scale: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    a = rng.uniform(-scale, scale, n) * 10.0 ** rng.integers(-3, 3, n)
    w = rng.uniform(0, scale, n) * 10.0 ** rng.integers(-12, 1, n) * (rng.random(n) < 0.8)
    return a, a + w


def _contains(lo: np.ndarray, hi: np.ndarray, i: int, value: mpmath.mpf) -> bool:
    return mp(lo[i]) <= value <= mp(hi[i])


# ------------------------------------------------------------------ basic operations
@pytest.mark.parametrize("op", ["add", "sub", "mul", "div"])
def test_binary_operations_contain_exact_end_results_mpmath(op: str) -> None:
    # The extrema of a +, -, *, / over a box are attained at the ends; mpmath at
    # 200 bits gives them exactly enough to expose a missing outward rounding.
    rng = np.random.default_rng(RNG_SEED)
    alo, ahi = _random_intervals(rng, 400)
    blo, bhi = _random_intervals(rng, 400)
    if op == "div":
        keep = (blo > 0) | (bhi < 0)
        alo, ahi, blo, bhi = alo[keep], ahi[keep], blo[keep], bhi[keep]
    lo, hi = getattr(iv, op)((alo, ahi), (blo, bhi))
    f = {"add": lambda x, y: x + y, "sub": lambda x, y: x - y, "mul": lambda x, y: x * y, "div": lambda x, y: x / y}[op]
    for i in range(alo.size):
        for x in (alo[i], ahi[i]):
            for y in (blo[i], bhi[i]):
                assert _contains(lo, hi, i, f(mp(x), mp(y))), (op, alo[i], ahi[i], blo[i], bhi[i])


def test_sum_of_inexact_floats_is_widened_around_exact_value_mpmath() -> None:
    # 0.1 + 0.2 is not a float: the exact sum of the two binary values lies strictly
    # inside the result, which must have two distinct ends.
    lo, hi = iv.add(iv.from_point(np.array([0.1])), iv.from_point(np.array([0.2])))
    exact = mp(0.1) + mp(0.2)
    assert mp(lo[0]) < exact < mp(hi[0])
    assert hi[0] - lo[0] <= 4 * np.spacing(0.3)


def test_product_rounding_is_outward_mpmath() -> None:
    rng = np.random.default_rng(RNG_SEED + 1)
    x = rng.uniform(-1e3, 1e3, 2000)
    y = rng.uniform(-1e3, 1e3, 2000)
    lo, hi = iv.mul(iv.from_point(x), iv.from_point(y))
    inexact = 0
    for i in range(x.size):
        exact = mp(x[i]) * mp(y[i])
        assert mp(lo[i]) <= exact <= mp(hi[i])
        inexact += mp(x[i] * y[i]) != exact
    assert inexact > 1000  # the check above met real rounding, not only exact products


def test_square_of_interval_across_zero_starts_at_zero() -> None:
    lo, hi = iv.sqr((np.array([-2.0, 1.0, -3.0]), np.array([1.0, 2.0, -1.0])))
    assert lo[0] == 0.0 and hi[0] >= 4.0
    assert lo[1] <= 1.0 <= 4.0 <= hi[1]
    assert lo[2] <= 1.0 and hi[2] >= 9.0


def test_sqrt_contains_exact_roots_mpmath() -> None:
    rng = np.random.default_rng(RNG_SEED + 2)
    a = rng.uniform(0, 100, 500)
    b = a + rng.uniform(0, 1, 500)
    lo, hi = iv.sqrt((a, b))
    for i in range(a.size):
        assert _contains(lo, hi, i, mpmath.sqrt(mp(a[i])))
        assert _contains(lo, hi, i, mpmath.sqrt(mp(b[i])))


def test_division_by_interval_holding_zero_is_unbounded() -> None:
    lo, hi = iv.div((np.array([1.0]), np.array([2.0])), (np.array([-1.0]), np.array([1.0])))
    assert lo[0] == -np.inf and hi[0] == np.inf


# ------------------------------------------------------------------ sine and cosine
def _trig_range_mpmath(fn, a: float, b: float, samples: int = 64) -> tuple[mpmath.mpf, mpmath.mpf]:
    """Range of sin/cos over [a, b]: ends, extrema inside (k pi/2 points) and samples, at 200 bits."""
    pts = [mp(a), mp(b)] + [mp(a) + (mp(b) - mp(a)) * k / samples for k in range(1, samples)]
    k0 = int(mpmath.floor(mp(a) / (mpmath.pi / 2)))
    for k in range(k0, k0 + int((b - a) / (math.pi / 2)) + 3):
        x = k * mpmath.pi / 2
        if mp(a) <= x <= mp(b):
            pts.append(x)
    vals = [fn(x) for x in pts]
    return min(vals), max(vals)


@pytest.mark.parametrize("name", ["sin", "cos"])
def test_sin_cos_contain_true_range_and_are_tight_mpmath(name: str) -> None:
    rng = np.random.default_rng(RNG_SEED + 3)
    centres = np.concatenate([rng.uniform(-7, 7, 150), rng.uniform(-1e5, 1e5, 30),
                              np.array([math.pi / 2, -math.pi / 2, math.pi, 0.0, 3 * math.pi / 2])])
    widths = np.concatenate([rng.uniform(0, 3, 180) * 10.0 ** rng.integers(-10, 1, 180), np.full(5, 1e-9)])
    a, b = centres - widths / 2, centres + widths / 2
    lo, hi = getattr(iv, name)((a, b))
    fn = getattr(mpmath, name)
    for i in range(a.size):
        tlo, thi = _trig_range_mpmath(fn, a[i], b[i])
        assert mp(lo[i]) <= tlo and thi <= mp(hi[i]), (name, a[i], b[i])
        # tight: within a few ulps of the true range (sampling finds the range
        # to within its curvature; the ends and extrema are exact)
        assert float(tlo - mp(lo[i])) <= 1e-14 + float(widths[i]) ** 2
        assert float(mp(hi[i]) - thi) <= 1e-14 + float(widths[i]) ** 2


def test_sin_of_wide_interval_is_whole_range() -> None:
    lo, hi = iv.sin((np.array([0.0]), np.array([7.0])))
    assert lo[0] == -1.0 and hi[0] == 1.0


def test_interval_class_operators_match_functions() -> None:
    x = Interval(np.array([1.0, -2.0]), np.array([2.0, -1.0]))
    y = (x * x - 1.0) / (x + 3.0)
    lo, hi = iv.div(iv.sub(iv.mul(x.pair, x.pair), iv.from_point(1.0)), iv.add(x.pair, iv.from_point(3.0)))
    np.testing.assert_array_equal(y.lo, lo)
    np.testing.assert_array_equal(y.hi, hi)
    with pytest.raises(ValueError, match="lo > hi"):
        Interval(1.0, 0.0)


# ------------------------------------------------------------------ casadi graphs
def _graph():
    x = ca.SX.sym("x", 2)
    expr = ca.vertcat(ca.sin(x[0]) * x[1] + x[0] ** 2 / (x[1] + 3.0) - ca.sqrt(x[0] + 4.0), ca.cos(x[0] * x[1]) * 2.5)
    return ca.Function("g", [x], [expr]), lambda a, b: (
        mpmath.sin(a) * b + a**2 / (b + 3) - mpmath.sqrt(a + 4), mpmath.cos(a * b) * mpmath.mpf(2.5))


def test_interval_function_encloses_graph_on_boxes_mpmath() -> None:
    f, ref = _graph()
    rng = np.random.default_rng(RNG_SEED + 4)
    c = rng.uniform(-1, 1, (60, 2))
    r = rng.uniform(0, 0.3, (60, 2))
    ((lo, hi),) = IntervalFunction(f)((c - r, c + r))
    for i in range(60):
        for _ in range(20):
            p = c[i] + r[i] * rng.uniform(-1, 1, 2)
            vals = ref(mp(p[0]), mp(p[1]))
            for k in range(2):
                assert _contains(lo[i], hi[i], k, vals[k])


def test_taylor_model_encloses_graph_on_boxes_mpmath() -> None:
    f, ref = _graph()
    rng = np.random.default_rng(RNG_SEED + 5)
    c = rng.uniform(-1, 1, (60, 2))
    r = rng.uniform(0, 0.2, (60, 2))
    (A,) = IntervalFunction(f).affine([c], [r], [(0, 0), (0, 1)])
    for i in range(60):
        for _ in range(20):
            d = r[i] * rng.uniform(-1, 1, 2)
            p = c[i] + d
            vals = ref(mp(p[0]), mp(p[1]))
            for k in range(2):
                lin = mp(A.c[i, k]) + mp(A.g[i, k, 0]) * mp(d[0]) + mp(A.g[i, k, 1]) * mp(d[1])
                assert abs(vals[k] - lin) <= mp(A.e[i, k])


def test_mixed_and_third_order_terms_shrink_the_remainder_on_wide_boxes() -> None:
    # f = cos q0 cos q1 (one coefficient, 1, at frequencies (1, 1)) at c = 0, r = 0.5, by hand:
    # diagonal part 1/4 (|f_00| + |f_11|) r^2 = 0.125 in both; the plain remainder adds the
    # third-derivative moments sum_{|b|=3} r^3 / b! = (4/3) r^3; with the third-order terms at
    # the centre (all zero there) the fourth-order moments (2/3) r^4 remain.
    x = ca.SX.sym("x", 2)
    tp = TrigPolynomial(ca.Function("f", [x], [ca.cos(x[0]) * ca.cos(x[1])]))
    c, r = np.zeros((1, 2)), np.full((1, 2), 0.5)
    plain = tp.taylor_model(c, r).e[0, 0]
    kept = tp.taylor_model(c, r, mixed=True, third=True).e[0, 0]
    np.testing.assert_allclose(plain, 0.125 + 4.0 / 3.0 * 0.5**3, rtol=1e-9)
    np.testing.assert_allclose(kept, 0.125 + 2.0 / 3.0 * 0.5**4, rtol=1e-9)
    # keeping the pure second derivatives (f_00 = f_11 = -1 at 0) removes the diagonal part
    diag = tp.taylor_model(c, r, mixed=True, third=True, diagonal=True)
    np.testing.assert_allclose(diag.e[0, 0], 2.0 / 3.0 * 0.5**4, rtol=1e-9)
    np.testing.assert_allclose(diag.q[0, 0], [-1.0, -1.0], rtol=1e-12)
    np.testing.assert_allclose(diag.c[0, 0], 1.0, rtol=1e-12)  # f(0), not shifted
    # off the centre the mixed derivative sin q0 sin q1 = 1/2 leaves e: 0.5 r0 r1 = 0.125 less
    c = np.full((1, 2), math.pi / 4)
    drop = tp.taylor_model(c, r).e[0, 0] - tp.taylor_model(c, r, mixed=True).e[0, 0]
    np.testing.assert_allclose(drop, 0.125, rtol=1e-9)


def test_trig_polynomial_drops_a_joint_it_does_not_depend_on() -> None:
    # sin^2 q1 + cos^2 q1 = 1 (closed form): structurally of degree 2 in q1, numerically constant.
    # The midpoint rule removes q1 and keeps only the rounding noise as the uniform error.
    x = ca.SX.sym("x", 2)
    f = ca.Function("f", [x], [ca.sin(x[0]) + ca.sin(x[1]) ** 2 + ca.cos(x[1]) ** 2])
    tp = TrigPolynomial(f)
    assert tp.dims == [0] and tp.constant_dims == {1: 2}
    assert tp.tau[0] < 1e-12
    kept = TrigPolynomial(f, drop_constant_axes=False)
    assert kept.dims == [0, 1]
    rng = np.random.default_rng(RNG_SEED + 7)
    q = rng.uniform(-3, 3, (20, 2))
    A = tp.taylor_model(q[:, :1], np.zeros((20, 1)))
    for i in range(20):
        exact = mpmath.sin(mp(q[i, 0])) + 1
        assert abs(exact - mp(A.c[i, 0])) <= mp(A.e[i, 0])


def test_trig_polynomial_rejects_an_unknown_drop_rule() -> None:
    with pytest.raises(ValueError, match="drop_rule"):
        TrigPolynomial(_trig_function(), drop_rule="largest")


def test_taylor_model_error_shrinks_quadratically_with_box() -> None:
    # A first-order model's remainder is O(r^2): halving the box quarters it (to within 2.5x).
    # Output 1 (a product under a cosine) keeps its linear part; output 0 holds a division
    # and a square root, which pass through plain intervals and keep an O(r) error.
    f, _ = _graph()
    c = np.array([[0.3, 0.4]])
    errs = []
    for r in (1e-2, 5e-3, 2.5e-3):
        (A,) = IntervalFunction(f).affine([c], [np.full((1, 2), r)], [(0, 0), (0, 1)])
        errs.append(A.e[0, 1])
    assert errs[0] / errs[1] > 2.5 and errs[1] / errs[2] > 2.5


def test_jet_gradient_encloses_finite_differences() -> None:
    f, _ = _graph()
    c = np.array([[0.2, 0.7]])
    r = np.full((1, 2), 0.05)
    _, ((glo, ghi),) = IntervalFunction(f).jet([(c - r, c + r)], [(0, 0), (0, 1)])
    h = 1e-6
    for p in (c[0], c[0] + 0.04, c[0] - np.array([0.03, -0.02])):
        for j in range(2):
            e = np.zeros(2)
            e[j] = h
            fd = (np.array(f(p + e)).ravel() - np.array(f(p - e)).ravel()) / (2 * h)
            assert np.all(glo[0, :, j] - 1e-6 <= fd) and np.all(fd <= ghi[0, :, j] + 1e-6)


def test_unsupported_operation_is_named() -> None:
    x = ca.SX.sym("x")
    with pytest.raises(iv.UnsupportedOperation, match="OP_TANH"):
        IntervalFunction(ca.Function("t", [x], [ca.tanh(x)]))


# ------------------------------------------------------------------ trigonometric polynomials
def _trig_function():
    q = ca.SX.sym("q", 3)
    s0, c0, s1, c1 = ca.sin(q[0]), ca.cos(q[0]), ca.sin(q[1]), ca.cos(q[1])
    # 1.5 + 2 cos q0 - 0.5 sin(2 q1) cos q0 + 0.25 cos^2 q1, written with products
    expr = ca.vertcat(1.5 + 2 * c0 - 0.5 * (2 * s1 * c1) * c0 + 0.25 * c1 * c1, s0 * s1 - 3.0)
    return ca.Function("p", [q], [expr])


def test_trig_degrees_count_structural_degree() -> None:
    deg = trig_degrees(_trig_function())
    np.testing.assert_array_equal(deg, [[1, 2, 0], [1, 1, 0]])
    x = ca.SX.sym("x", 2)
    assert trig_degrees(ca.Function("h", [x], [x[0] * ca.sin(x[1])])) is None  # x0 outside a sine


def test_trig_polynomial_recovers_known_coefficients() -> None:
    # Closed form: 1.5 + 2 cos q0 - 0.5 sin(2q1) cos q0 + 0.125 + 0.125 cos(2 q1)
    tp = TrigPolynomial(_trig_function(), dims=[0, 1])
    a, r = tp.mid[0], tp.rad[0]
    expected = np.zeros_like(a)
    expected[0, 0] = 1.625
    expected[1, 0] = 2.0  # cos q0
    expected[0, 3] = 0.125  # cos 2 q1
    expected[1, 4] = -0.5  # cos q0 sin 2q1
    assert np.all(np.abs(a - expected) <= r + 1e-300)
    assert r.max() < 1e-13


@pytest.mark.parametrize("mixed, third, diagonal, order",
                         [(False, False, False, 3), (True, False, False, 3), (True, True, False, 3),
                          (True, True, True, 3), (False, False, True, 3), (True, True, False, 4),
                          (True, True, True, 4), (True, True, False, 5)])
def test_trig_taylor_model_encloses_values_mpmath(mixed: bool, third: bool, diagonal: bool, order: int) -> None:
    # The model c + g d (+ h01 d0 d1 when mixed, + (q0 d0^2 + q1 d1^2) / 2 when diagonal) +- e
    # against the closed form in mpmath, at random points of each box and at its vertices
    # (where a remainder of order 4 or 5 is largest).
    tp = TrigPolynomial(_trig_function(), dims=[0, 1])
    rng = np.random.default_rng(RNG_SEED + 6)
    c = rng.uniform(-3, 3, (40, 2))
    rad = rng.uniform(0, 0.5, (40, 2))
    A = tp.taylor_model(c, rad, mixed=mixed, third=third, diagonal=diagonal, centre_order=order)
    assert (A.h is not None) == mixed
    assert (A.q is not None) == diagonal

    def ref(q0, q1):
        return (mpmath.mpf(1.5) + 2 * mpmath.cos(q0) - mpmath.mpf(0.5) * mpmath.sin(2 * q1) * mpmath.cos(q0)
                + mpmath.cos(q1) ** 2 / 4, mpmath.sin(q0) * mpmath.sin(q1) - 3)

    _assert_encloses_2d(A, c, rad, ref, rng)


def _assert_encloses_2d(A, c: np.ndarray, rad: np.ndarray, ref, rng: np.random.Generator) -> None:
    """The two-variable model ``A`` holds against ``ref`` (mpmath, a list of outputs) at 15 random
    points and the 4 vertices of each box: c + g d (+ h01 d0 d1) (+ (q0 d0^2 + q1 d1^2) / 2) +- e."""
    vertices = [np.array(v, float) for v in itertools.product((-1, 1), repeat=2)]
    for i in range(c.shape[0]):
        for u in [rng.uniform(-1, 1, 2) for _ in range(15)] + vertices:
            d = rad[i] * u
            vals = ref(mp(c[i, 0] + d[0]), mp(c[i, 1] + d[1]))
            for k in range(A.c.shape[1]):
                lin = mp(A.c[i, k]) + mp(A.g[i, k, 0]) * mp(d[0]) + mp(A.g[i, k, 1]) * mp(d[1])
                if A.h is not None:
                    lin += mp(A.h[i, k, 0, 1]) * mp(d[0]) * mp(d[1])
                if A.q is not None:
                    lin += (mp(A.q[i, k, 0]) * mp(d[0]) ** 2 + mp(A.q[i, k, 1]) * mp(d[1]) ** 2) / 2
                assert abs(vals[k] - lin) <= mp(A.e[i, k])


def test_grouped_contraction_encloses_outputs_that_miss_variables_mpmath() -> None:
    # Outputs that depend on q0 only, on q1 only, on both, and on neither are contracted in their
    # own groups (each over its own variables); the models, to the fourth order at the centre,
    # still hold against the closed forms in mpmath at random points and vertices of each box,
    # and their centre values and gradients match the closed-form derivatives.
    q = ca.SX.sym("q", 2)
    s0, c0, s1, c1 = ca.sin(q[0]), ca.cos(q[0]), ca.sin(q[1]), ca.cos(q[1])
    expr = ca.vertcat(c0 + s0 * c0, 2.0 * s1 * s1 - c1, s0 * c1 + c0 * c0 * s1, ca.SX(0.75) + 0 * s0)
    tp = TrigPolynomial(ca.Function("g", [q], [expr]), dims=[0, 1])
    tp.group_min_size = 0  # this form is small: without this it would be contracted all at once
    patterns = sorted(axes for _, axes, _ in tp._groups())
    assert patterns == [(), (0,), (0, 1), (1,)]

    def ref(x0, x1):
        return [mpmath.cos(x0) + mpmath.sin(x0) * mpmath.cos(x0), 2 * mpmath.sin(x1) ** 2 - mpmath.cos(x1),
                mpmath.sin(x0) * mpmath.cos(x1) + mpmath.cos(x0) ** 2 * mpmath.sin(x1), mpmath.mpf(0.75)]

    rng = np.random.default_rng(RNG_SEED + 9)
    c = rng.uniform(-3, 3, (30, 2))
    rad = rng.uniform(0, 0.6, (30, 2))
    A = tp.taylor_model(c, rad, mixed=True, third=True, centre_order=4)
    # without the economized terms the affine part is the gradient at the centre
    plain = tp.taylor_model(c, rad, mixed=True, third=True, centre_order=4, economize=False)
    vertices = [np.array(v, float) for v in itertools.product((-1, 1), repeat=2)]
    for i in range(30):
        x0, x1 = mp(c[i, 0]), mp(c[i, 1])
        for k in range(4):
            assert abs(mp(plain.g[i, k, 0]) - mpmath.diff(lambda t: ref(t, x1)[k], x0)) < 1e-12
            assert abs(mp(plain.g[i, k, 1]) - mpmath.diff(lambda t: ref(x0, t)[k], x1)) < 1e-12
        for u in [rng.uniform(-1, 1, 2) for _ in range(10)] + vertices:
            d = rad[i] * u
            vals = ref(mp(c[i, 0] + d[0]), mp(c[i, 1] + d[1]))
            for k in range(4):
                lin = (mp(A.c[i, k]) + mp(A.g[i, k, 0]) * mp(d[0]) + mp(A.g[i, k, 1]) * mp(d[1])
                       + mp(A.h[i, k, 0, 1]) * mp(d[0]) * mp(d[1]))
                assert abs(vals[k] - lin) <= mp(A.e[i, k])


def test_fourier_moments_count_a_sum_of_angles_once() -> None:
    # Closed form: f = 3 cos(2 q0 - q1) + cos q0 + sin q0 = 3 Re e^{i(2q0 - q1)} + sqrt(2) cos(q0 - pi/4);
    # its Fourier coefficients have |c| = 3/2 at +-(2, -1) and sqrt(2)/2 at +-(1, 0), so
    # sum |c_k| |k0|^a |k1|^b = 3 * 2^a + sqrt(2) * 1^a * 0^b, and |d^a_0 d^b_1 f| reaches 3 * 2^a
    # (+ sqrt(2) when b = 0) where the two cosines peak together. The real basis counts
    # 3 cos 2q0 cos q1 + 3 sin 2q0 sin q1 + cos q0 + sin q0, 6 * 2^a + 2 * 0^b.
    q = ca.SX.sym("q", 2)
    s0, c0, s1, c1 = ca.sin(q[0]), ca.cos(q[0]), ca.sin(q[1]), ca.cos(q[1])
    # cos(2 q0 - q1) = cos 2q0 cos q1 + sin 2q0 sin q1, in the sines and cosines of the inputs
    tp = TrigPolynomial(ca.Function("f", [q], [3 * ((c0 * c0 - s0 * s0) * c1 + 2 * s0 * c0 * s1) + c0 + s0]))
    fourier, real = tp._fourier_moments_to(3), tp._mag_moments_to(3)
    for (a, b), value in fourier.items():
        closed = 3.0 * 2.0**a + (math.sqrt(2.0) if b == 0 else 0.0)
        assert closed <= value[0] <= closed * (1 + 1e-10)  # the coefficient radii and safety factors
        real_closed = 6.0 * 2.0**a + (2.0 if b == 0 else 0.0)
        assert real_closed <= real[(a, b)][0] <= real_closed * (1 + 1e-10)


def test_fourier_moments_bound_sampled_derivatives_and_never_exceed_the_real_ones() -> None:
    # A random form of degree 2 in three variables: every derivative of order <= 3, sampled at
    # 4000 seeded points of the torus (through the exact derivative of the form), stays below its
    # Fourier moment, and no Fourier moment is above the real-basis one.
    rng = np.random.default_rng(RNG_SEED + 11)
    q = ca.SX.sym("q", 3)
    basis = [[ca.SX(1.0), ca.cos(x), ca.sin(x), ca.cos(x) * ca.cos(x) - ca.sin(x) * ca.sin(x), 2 * ca.sin(x) * ca.cos(x)]
             for x in (q[0], q[1], q[2])]
    terms = [float(rng.normal()) * basis[0][i] * basis[1][j] * basis[2][k]
             for i, j, k in itertools.product(range(5), repeat=3) if rng.random() < 0.3]
    tp = TrigPolynomial(ca.Function("f", [q], [ca.vertcat(sum(terms[1:], terms[0]), sum(terms[::2]))]))
    fourier, real = tp._fourier_moments_to(3), tp._mag_moments_to(3)
    Q = rng.uniform(-math.pi, math.pi, (4000, 3))
    for beta, bound in fourier.items():
        assert np.all(bound <= real[beta])
        t = tp
        for axis, order in enumerate(beta):
            for _ in range(order):
                t = t.derivative(axis)
        assert np.all(np.abs(t.values(Q)) <= bound)
    order3 = sum(fourier[b] for b in fourier if sum(b) == 3)
    assert np.all(order3 < 0.9 * sum(real[b] for b in real if sum(b) == 3))


@pytest.mark.parametrize("beta, main_closed, left_closed", [
    # closed forms on |delta| <= r, r = (0.3, 0.5, 0.7): delta^3 = 3/4 r^2 delta +- r^3/4 (Chebyshev T_3);
    # an even power lies in [0, r^k], so it is r^k/2 +- r^k/2; products multiply the kept parts
    ((3, 0, 0), 0.75 * 0.09, 0.027 / 4),
    ((2, 1, 0), 0.09 / 2, 0.09 * 0.5 / 2),
    ((0, 2, 2), 0.25 * 0.49 / 2, 0.25 * 0.49 / 2),
    ((3, 1, 0), 0.75 * 0.09, 0.027 * 0.5 / 4),
    ((1, 1, 1), 1.0, 0.0),
    ((4, 0, 0), 0.0081 / 2, 0.0081 / 2),
])
def test_economized_powers_hold_on_the_box(beta: tuple[int, ...], main_closed: float, left_closed: float) -> None:
    # delta^beta = main * prod_{odd} delta_i + rho with |rho| <= left, at 2000 seeded points and the vertices
    r = np.array([[0.3, 0.5, 0.7]])
    odd, main, left = iv._economized(beta, r)
    assert odd == tuple(i for i, b in enumerate(beta) if b % 2)
    assert main[0] == pytest.approx(main_closed, rel=1e-14)
    assert left_closed <= left[0] <= left_closed * (1 + 1e-14)
    rng = np.random.default_rng(RNG_SEED + 12)
    pts = np.concatenate([rng.uniform(-1, 1, (2000, 3)), np.array(list(itertools.product((-1, 0, 1), repeat=3)))])
    for u in pts:
        dl = [mp(x) for x in (r[0] * u)]
        exact = mpmath.fprod(x**b for x, b in zip(dl, beta))
        kept = mp(main[0]) * mpmath.fprod(dl[i] for i in odd)
        assert abs(exact - kept) <= mp(left[0])


def test_trig_taylor_model_with_triple_products_encloses_values_mpmath() -> None:
    # Three variables: the products delta_0 delta_1 delta_2 of the third-order terms are kept in h3
    # and evaluated with the model; c + g d + sum h_ij d_i d_j + h3 d_0 d_1 d_2 +- e holds against the
    # closed form in mpmath at seeded points and at the vertices of each box.
    q = ca.SX.sym("q", 3)
    s0, c0, s1, c1, s2, c2 = (f(q[i]) for i in range(3) for f in (ca.sin, ca.cos))
    tp = TrigPolynomial(ca.Function("f", [q], [s0 * s1 * s2 + 2 * c0 * s1 * c2 * c2 - c1 * s2]))
    rng = np.random.default_rng(RNG_SEED + 13)
    c = rng.uniform(-3, 3, (30, 3))
    rad = rng.uniform(0, 0.6, (30, 3))
    A = tp.taylor_model(c, rad, mixed=True, third=True, centre_order=4)
    assert A.h3 is not None and A.h3.shape == (30, 1, 1)
    assert np.all(np.abs(A.h3) > 0)

    def ref(x0, x1, x2):
        return (mpmath.sin(x0) * mpmath.sin(x1) * mpmath.sin(x2)
                + 2 * mpmath.cos(x0) * mpmath.sin(x1) * mpmath.cos(x2) ** 2 - mpmath.cos(x1) * mpmath.sin(x2))

    vertices = [np.array(v, float) for v in itertools.product((-1, 1), repeat=3)]
    for i in range(30):
        for u in [rng.uniform(-1, 1, 3) for _ in range(20)] + vertices:
            d = rad[i] * u
            dm = [mp(x) for x in d]
            val = ref(*(mp(c[i, k] + d[k]) for k in range(3)))
            lin = mp(A.c[i, 0]) + sum(mp(A.g[i, 0, k]) * dm[k] for k in range(3))
            lin += sum(mp(A.h[i, 0, a, b]) * dm[a] * dm[b] for a, b in ((0, 1), (0, 2), (1, 2)))
            lin += mp(A.h3[i, 0, 0]) * dm[0] * dm[1] * dm[2]
            assert abs(val - lin) <= mp(A.e[i, 0])


# g0 = d0 f0 + d1 f1 / 2, g1 = -d1 f0, g2 = d0 f1 / 2 - d1 f1 / 2 + d1 f0, of the outputs f of _trig_function
_THROUGH_W = np.array([[1.0, 0.5, 0.0], [-1.0, 0.0, 0.0], [0.5, -0.5, 1.0]])
_THROUGH_AXES = np.array([[0, 1, 0], [1, 0, 0], [0, 1, 1]])
_THROUGH_OUT = np.array([[0, 1, 0], [0, 0, 0], [1, 1, 0]])


def _derivative_sums(source: TrigPolynomial) -> TrigPolynomial:
    """The sums of first derivatives above as a polynomial whose radii cover its float coefficients."""
    dF = [source.derivative(a) for a in range(source.d)]
    mids, rads, taus = [], [], []
    for w, a, o in zip(_THROUGH_W, _THROUGH_AXES, _THROUGH_OUT):
        parts = [(wt, dF[ax].mid[out], dF[ax].rad[out], dF[ax].tau[out]) for wt, ax, out in zip(w, a, o) if wt]
        mid = sum(wt * m for wt, m, _, _ in parts)
        mids.append(mid)
        rads.append(iv.SAFE * (sum(abs(wt) * r for wt, _, r, _ in parts)
                               + 4 * 2.0**-53 * sum(abs(wt) * np.abs(m) for wt, m, _, _ in parts)) + 1e-300)
        taus.append(iv.SAFE * sum(abs(wt) * t for wt, _, _, t in parts) + 1e-300)
    return TrigPolynomial.from_coefficients(np.array(mids), np.array(rads), np.array(taus), source.K, source.dims,
                                            source.n_in)


@pytest.mark.parametrize("diagonal", [False, True])
def test_taylor_model_contracted_through_a_source_encloses_values_mpmath(diagonal: bool) -> None:
    # Sums of first derivatives of _trig_function's outputs, their derivatives at the box centres
    # taken from the source's contraction one order up (contract_through): the models, to the fourth
    # order at the centre, hold against the closed-form derivatives in mpmath at random points and
    # vertices of each box, and agree with the models of the same polynomial contracted itself
    # (an independent evaluation) to within the two models' bounds.
    source = TrigPolynomial(_trig_function(), dims=[0, 1])
    tp, plain = _derivative_sums(source), _derivative_sums(source)
    tp.contract_through(source, _THROUGH_W, _THROUGH_AXES, _THROUGH_OUT)
    rng = np.random.default_rng(RNG_SEED + 21)
    c = rng.uniform(-3, 3, (30, 2))
    rad = rng.uniform(0, 0.5, (30, 2))
    rad[:10] = 0.0  # points: only the coefficient radii and the float errors of the contraction count
    A = tp.taylor_model(c, rad, mixed=True, third=True, diagonal=diagonal, centre_order=4)
    B = plain.taylor_model(c, rad, mixed=True, third=True, diagonal=diagonal, centre_order=4)
    assert np.all(np.abs(A.c - B.c) <= A.e + B.e)
    np.testing.assert_allclose(A.g, B.g, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(A.e, B.e, rtol=0.05)

    def ref(x0, x1):
        d0f0 = -2 * mpmath.sin(x0) + mpmath.mpf(0.5) * mpmath.sin(2 * x1) * mpmath.sin(x0)
        d1f0 = -mpmath.cos(2 * x1) * mpmath.cos(x0) - mpmath.cos(x1) * mpmath.sin(x1) / 2
        d0f1, d1f1 = mpmath.cos(x0) * mpmath.sin(x1), mpmath.sin(x0) * mpmath.cos(x1)
        return [d0f0 + d1f1 / 2, -d1f0, d0f1 / 2 - d1f1 / 2 + d1f0]

    assert A.h is not None and (A.q is not None) == diagonal
    _assert_encloses_2d(A, c, rad, ref, rng)


def test_contract_through_rejects_mismatched_terms_and_sources() -> None:
    source = TrigPolynomial(_trig_function(), dims=[0, 1])
    tp = _derivative_sums(source)
    with pytest.raises(ValueError, match=r"weights, axes and outputs must all be \(3, T\)"):
        tp.contract_through(source, _THROUGH_W[:2], _THROUGH_AXES[:2], _THROUGH_OUT[:2])
    with pytest.raises(ValueError, match="out of range"):
        tp.contract_through(source, _THROUGH_W, _THROUGH_AXES + 2, _THROUGH_OUT)
    other = TrigPolynomial(_trig_function(), dims=[1, 0])
    with pytest.raises(ValueError, match="same variables and degrees"):
        tp.contract_through(other, _THROUGH_W, _THROUGH_AXES, _THROUGH_OUT)


def test_trig_taylor_model_rejects_a_centre_order_below_three() -> None:
    tp = TrigPolynomial(_trig_function(), dims=[0, 1])
    with pytest.raises(ValueError, match="centre_order must be at least 3, got 2"):
        tp.taylor_model(np.zeros((1, 2)), np.full((1, 2), 0.1), mixed=True, third=True, centre_order=2)


def test_trig_polynomial_rejects_non_trigonometric_function() -> None:
    x = ca.SX.sym("x", 2)
    with pytest.raises(ValueError, match="not a trigonometric polynomial"):
        TrigPolynomial(ca.Function("h", [x], [x[0] ** 2]))
