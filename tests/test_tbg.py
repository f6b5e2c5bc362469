"""Time-based generators: polynomials, derivatives, the constants k1..k4 and the reference bounds.

References: the boundary conditions of Section II-C (checked here with sympy,
independently of the module's own derivation), hand derivations of each
supremum (in the comments), dense sampling as an oracle, and finite differences.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from numpy.testing import assert_allclose

from feasibility import tbg
from feasibility.errors import InputError

TAU, T_SYM = sp.symbols("tau T", positive=True)
# eqs. ptcuel_tbg_h1 / ptcuel_tbg_h2 as printed, with tau = t - t0 for the printed "t"
H1_PRINTED = -6 * TAU**5 / T_SYM**5 + 15 * TAU**4 / T_SYM**4 - 10 * TAU**3 / T_SYM**3 + 1
H2_PRINTED = -3 * TAU**5 / T_SYM**4 + 8 * TAU**4 / T_SYM**3 - 6 * TAU**3 / T_SYM**2 + TAU


def _at(expr, k, where):
    return sp.simplify(sp.diff(expr, TAU, k).subs(TAU, where))


def test_printed_polynomials_satisfy_the_boundary_conditions_sympy():
    # Section II-C: h1(t0) = dh2(t0) = 1, h2(t0) = dh1(t0) = ddh_j(t0) = 0, all zero at t0 + T.
    assert [_at(H1_PRINTED, k, 0) for k in range(3)] == [1, 0, 0]
    assert [_at(H2_PRINTED, k, 0) for k in range(3)] == [0, 1, 0]
    for k in range(3):
        assert _at(H1_PRINTED, k, T_SYM) == 0
        assert _at(H2_PRINTED, k, T_SYM) == 0


def test_module_derivation_recovers_the_printed_quintics():
    d = tbg.derive_polynomials()
    # compare with the printed forms written in this test file
    assert sp.simplify(d["h1"].subs({d["tau"]: TAU, d["T"]: T_SYM}) - H1_PRINTED) == 0
    assert sp.simplify(d["h2"].subs({d["tau"]: TAU, d["T"]: T_SYM}) - H2_PRINTED) == 0
    # the literal "+ t" of eq. ptcuel_tbg_h2 differs by t0
    assert d["matches"] == {"h1": True, "h2": True, "h2_literal": False}


@pytest.mark.parametrize("T", [0.7, 2.0, 5.0])
def test_numeric_generators_and_derivatives_match_sympy(T):
    t0 = 0.4
    ts = t0 + np.linspace(0.0, 0.999, 37) * T
    funcs = [(tbg.h1, H1_PRINTED, 0), (tbg.h1_dot, H1_PRINTED, 1), (tbg.h1_ddot, H1_PRINTED, 2),
             (tbg.h2, H2_PRINTED, 0), (tbg.h2_dot, H2_PRINTED, 1), (tbg.h2_ddot, H2_PRINTED, 2)]
    for f, expr, k in funcs:
        ref = sp.lambdify(TAU, sp.diff(expr, TAU, k).subs(T_SYM, T))
        assert_allclose(f(ts, T, t0), np.broadcast_to(ref(ts - t0), ts.shape), rtol=1e-12, atol=1e-12)


def test_generators_vanish_from_the_prescribed_time_on():
    T = 1.3
    ts = np.array([T, T + 1e-9, 2 * T, 100.0])
    for f in (tbg.h1, tbg.h1_dot, tbg.h1_ddot, tbg.h2, tbg.h2_dot, tbg.h2_ddot):
        assert np.all(f(ts, T) == 0.0)
    # continuity at T (values, first and second derivatives tend to zero)
    for f in (tbg.h1, tbg.h1_dot, tbg.h1_ddot, tbg.h2, tbg.h2_dot, tbg.h2_ddot):
        assert abs(f(T * (1 - 1e-6), T)) < 1e-4


def test_scalar_in_scalar_out():
    assert isinstance(tbg.h1(0.3, 1.0), float)
    assert tbg.h1(0.0, 1.0) == 1.0 and tbg.h2_dot(0.0, 1.0) == 1.0


# Hand derivations (s = (t - t0)/T, P1 = 1 - 10 s^3 + 15 s^4 - 6 s^5, P2 = s - 6 s^3 + 8 s^4 - 3 s^5):
#  k1: P2' = (1 - s)^2 (1 + 2 s - 15 s^2), root s = 1/3; P2(1/3) = 48/243 = 16/81; P2 >= 0 on [0, 1].
#  k2: P1' = -30 s^2 (1 - s)^2, extreme at s = 1/2: 30/16 = 15/8.
#  k3: P1'' = -60 s (1 - s)(1 - 2 s); at s = 1/2 - sqrt(3)/6, s(1 - s) = 1/6 and 1 - 2 s = sqrt(3)/3,
#      so |P1''| = 60 sqrt(3)/18 = 10 sqrt(3)/3.
#  k4: P2'' = -12 s (5 s - 3)(s - 1); P2''' = 0 at s = (8 -+ sqrt(19))/15; at s = (8 - sqrt(19))/15 the value
#      is (152 sqrt(19) + 224)/225 (the larger one; the other is (152 sqrt(19) - 224)/225).
EXACT = {
    "k1": sp.Rational(16, 81),
    "k2": sp.Rational(15, 8),
    "k3": 10 * sp.sqrt(3) / 3,
    "k4": (152 * sp.sqrt(19) + 224) / 225,
}
ARGMAX = {"k1": sp.Rational(1, 3), "k2": sp.Rational(1, 2), "k3": sp.Rational(1, 2) - sp.sqrt(3) / 6,
          "k4": (8 - sp.sqrt(19)) / 15}


@pytest.mark.parametrize("name", ["k1", "k2", "k3", "k4"])
def test_derived_constants_equal_hand_derivation_exactly(name):
    value, s_at = tbg.derive_constants()[name]
    assert sp.simplify(value - EXACT[name]) == 0
    assert sp.simplify(s_at - ARGMAX[name]) == 0


def test_unit_coefficients_are_suprema():
    d = tbg.derive_constants()
    assert d["sup_P1"][0] == 1 and d["sup_dP2"][0] == 1


@pytest.mark.parametrize("name", ["k2", "k3", "k4"])
def test_printed_constants_are_the_suprema(name):
    # paper Section II-C: k2 = 15/8, k3 = 10 sqrt(3)/3, k4 = (152 sqrt(19) + 224)/225
    assert sp.simplify(tbg.printed_constants_exact()[name] - EXACT[name]) == 0


def test_printed_k1_is_not_the_supremum():
    assert sp.simplify(tbg.printed_constants_exact()["k1"] - EXACT["k1"]) != 0
    assert tbg.PRINTED_CONSTANTS.k1 == 2.0 and not tbg.PRINTED_CONSTANTS.k1_times_T
    derived = tbg.tbg_constants("derived")
    assert derived.k1_times_T and math.isclose(derived.k1, 16 / 81, rel_tol=1e-15)


def test_constants_against_dense_sampling_oracle():
    T = 1.0
    s = np.linspace(0, 1, 200_001)[:-1]
    k = tbg.tbg_constants("derived")
    assert_allclose(np.max(np.abs(tbg.h2(s, T))), k.k1, rtol=1e-9)
    assert_allclose(np.max(np.abs(tbg.h1_dot(s, T))), k.k2, rtol=1e-9)
    assert_allclose(np.max(np.abs(tbg.h1_ddot(s, T))), k.k3, rtol=1e-8)
    assert_allclose(np.max(np.abs(tbg.h2_ddot(s, T))), k.k4, rtol=1e-8)


@pytest.mark.parametrize("T", [0.5, 1.7, 3.2, 8.0])
def test_derived_bounds_hold_on_random_references(T):
    rng = np.random.default_rng(12)
    ts = np.linspace(0, T, 2001)
    for _ in range(20):
        e0, ed0 = rng.normal(size=3), rng.normal(size=3)
        ref = tbg.error_reference(ts, T, e0, ed0)
        b = tbg.reference_bounds(float(np.linalg.norm(e0)), float(np.linalg.norm(ed0)), T)
        assert np.max(np.linalg.norm(ref.e, axis=1)) <= b.e_bar * (1 + 1e-12)
        assert np.max(np.linalg.norm(ref.e_dot, axis=1)) <= b.e_d_bar * (1 + 1e-12)
        assert np.max(np.linalg.norm(ref.e_ddot, axis=1)) <= b.e_dd_bar * (1 + 1e-12)


def test_printed_e_bar_fails_for_long_prescribed_times():
    # e0 = 0, |e_dot0| = 1: sup |e^d| = sup |h2| = 16 T/81; the printed bound 2/T is smaller once T > sqrt(81/8)
    T = 5.0
    ts = np.linspace(0, T, 4001)
    ref = tbg.error_reference(ts, T, [0.0], [1.0])
    printed = tbg.reference_bounds(0.0, 1.0, T, "printed").e_bar
    assert math.isclose(printed, 2 / T)
    assert np.max(np.abs(ref.e)) > printed
    assert math.isclose(np.max(np.abs(ref.e)), 16 * T / 81, rel_tol=1e-5)
    assert math.isclose(math.sqrt(81 / 8), 3.181980515, rel_tol=1e-9)


def test_error_reference_initial_values_and_finite_differences():
    T, t0 = 2.0, 0.3
    e0, ed0 = np.array([0.5, -0.2]), np.array([0.1, 0.4])
    ref0 = tbg.error_reference(t0, T, e0, ed0, t0)
    assert_allclose(ref0.e[0], e0, atol=1e-15)
    assert_allclose(ref0.e_dot[0], ed0, atol=1e-15)
    assert_allclose(ref0.e_ddot[0], 0.0, atol=1e-15)
    h = 1e-6
    ts = t0 + np.array([0.3, 0.9, 1.5])
    r = tbg.error_reference(ts, T, e0, ed0, t0)
    rp, rm = tbg.error_reference(ts + h, T, e0, ed0, t0), tbg.error_reference(ts - h, T, e0, ed0, t0)
    assert_allclose((rp.e - rm.e) / (2 * h), r.e_dot, atol=1e-8)
    assert_allclose((rp.e_dot - rm.e_dot) / (2 * h), r.e_ddot, atol=1e-7)
    after = tbg.error_reference([t0 + T, t0 + 2 * T], T, e0, ed0, t0)
    assert np.all(after.e == 0) and np.all(after.e_dot == 0) and np.all(after.e_ddot == 0)
    assert not after.e.flags.writeable


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), "2", None, True])
def test_bad_prescribed_time_is_rejected(bad):
    with pytest.raises(InputError, match="T_s"):
        tbg.h1(0.1, bad)
    with pytest.raises(InputError, match="T_s"):
        tbg.reference_bounds(1.0, 0.0, bad)


def test_time_before_t0_and_bad_choice_are_rejected():
    with pytest.raises(InputError, match="t0"):
        tbg.h1(-0.1, 1.0)
    with pytest.raises(InputError, match="constants"):
        tbg.tbg_constants("guessed")
    with pytest.raises(InputError, match="e_dot0"):
        tbg.error_reference(0.0, 1.0, [1.0, 2.0], [1.0])
