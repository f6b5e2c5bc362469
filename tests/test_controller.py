"""Tests of the ABF control law (controllers.gains, controllers.abf, controllers.reference).

Reference values come from the paper's printed formulas evaluated by hand in
the tests, from :mod:`feasibility.tbg` (an independent implementation of the
generators) and from the paper's printed bounds (Sec. V-B).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from controllers import ABFController, ABFGains, FourierReference, SymbolicLaw, kappa_lower_bound, tbg_values
from controllers.abf import ParameterLayout
from feasibility import tbg
from feasibility.box import ConstraintBox
from feasibility.errors import ControllerError, SimulationError

PI = math.pi


def r2_box() -> ConstraintBox:
    # paper Sec. V-D (comparison study): theta = +-2pi/3, nu = +-pi/3, u = +-25
    return ConstraintBox.symmetric(2 * PI / 3, PI / 3, 25.0, 2)


def r2_gains(**kw) -> ABFGains:
    # paper Sec. V-D, "Proposed" gains for the R2
    args = dict(Kp=[2400.0, 1000.0], varrho=8.0, varpi=2.0, T_s=2.0, gamma=1.0, alpha=0.4)
    args.update(kw)
    return ABFGains(**args)


def r2_reference() -> FourierReference:
    # q_r = [0.3 sin t, 0.3 cos t] (paper Sec. V-D)
    return FourierReference.sinusoid([0.3, 0.3], 1.0, [0.0, PI / 2])


# --- reference -----------------------------------------------------------------------


def test_sinusoid_reference_matches_closed_form():
    # closed form of q_r = [0.3 sin t, 0.3 cos t] and its derivatives
    ref = r2_reference()
    t = np.array([0.0, 0.7, 2.3])
    q, qd, qdd = ref.evaluate(t)
    np.testing.assert_allclose(q, np.c_[0.3 * np.sin(t), 0.3 * np.cos(t)], atol=1e-15)
    np.testing.assert_allclose(qd, np.c_[0.3 * np.cos(t), -0.3 * np.sin(t)], atol=1e-15)
    np.testing.assert_allclose(qdd, np.c_[-0.3 * np.sin(t), -0.3 * np.cos(t)], atol=1e-15)


def test_reference_symbolic_matches_numeric():
    rng = np.random.default_rng(1)
    ref = FourierReference(1.3, rng.normal(size=3), rng.normal(size=(3, 4)), rng.normal(size=(3, 4)))
    t = ca.SX.sym("t")
    p = ca.SX.sym("p", FourierReference.n_parameters(3, 4))
    f = ca.Function("f", [t, p], list(FourierReference.sx(t, p, 3, 4)))
    for tt in (0.0, 0.4, 5.1):
        for a, b in zip(f(tt, ref.parameters()), ref.evaluate(tt)):
            np.testing.assert_allclose(np.array(a).ravel(), b, atol=1e-12)


def test_fourier_fit_recovers_a_known_series():
    ref = FourierReference(2.0, [0.1, -0.2], [[0.3, 0.0], [0.0, 0.05]], [[0.0, 0.1], [0.2, 0.0]])
    t = np.linspace(0, PI, 400, endpoint=False)
    fit, resid = FourierReference.fit(t, ref.evaluate(t)[0], PI, 2)
    assert resid < 1e-12
    np.testing.assert_allclose(fit.A, ref.A, atol=1e-12)
    np.testing.assert_allclose(fit.B, ref.B, atol=1e-12)


# --- TBG --------------------------------------------------------------------------


@pytest.mark.parametrize("t", [0.0, 0.3, 1.0, 1.99, 2.0, 3.5])
def test_tbg_values_match_feasibility_tbg(t):
    # oracle: feasibility.tbg, an independent implementation of eqs. ptcuel_tbg_h1/h2
    T, t0 = 2.0, 0.0
    expected = [f(t, T, t0) for f in (tbg.h1, tbg.h1_dot, tbg.h1_ddot, tbg.h2, tbg.h2_dot, tbg.h2_ddot)]
    np.testing.assert_allclose(tbg_values(t, t0, T), expected, atol=1e-14)


def test_tbg_symbolic_matches_numeric():
    from controllers.abf import tbg_values_sx

    t, t0, T = ca.SX.sym("t"), ca.SX.sym("t0"), ca.SX.sym("T")
    f = ca.Function("f", [t, t0, T], list(tbg_values_sx(t, t0, T)))
    for tt in (0.5, 1.2, 2.7, 4.0):
        np.testing.assert_allclose(np.array([float(x) for x in f(tt, 0.5, 3.0)]), tbg_values(tt, 0.5, 3.0), atol=1e-14)


# --- gains ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "field, value",
    [("varrho", 0.0), ("varrho", -1.0), ("varpi", 0.0), ("gamma", -2.0), ("T_s", 0.0), ("alpha", 0.0), ("varpi", math.inf)],
)
def test_non_positive_gains_are_rejected(field, value):
    with pytest.raises(ControllerError) as info:
        r2_gains(**{field: value})
    assert field in str(info.value) and "(0, inf)" in str(info.value) or "alpha" in str(info.value)


def test_non_positive_kp_is_rejected_naming_the_joint():
    with pytest.raises(ControllerError, match=r"Kp \(joint 'joint2'\)"):
        r2_gains(Kp=[10.0, -1.0])


def test_alpha_above_inverse_norm_of_D_is_rejected():
    # eq. ptcuel_Yupdate: 0 < alpha <= 1/||D|| = 1/sqrt(2)
    r2_gains(alpha=1 / math.sqrt(2))
    with pytest.raises(ControllerError, match="0.707107"):
        r2_gains(alpha=0.71)


def test_kappa_lower_bound_closed_form_and_rejection():
    # eq. ptcuel_dynamicStateBounds: kappa > max (nu+ - nu-)/(theta+ - theta-) = (pi/3)/(2pi/3) = 0.5
    box = r2_box()
    assert kappa_lower_bound(box) == pytest.approx(0.5, abs=1e-15)
    with pytest.raises(ControllerError, match=r"kappa = 0.5: must exceed .*\(0.5, inf\)"):
        ABFController(r2_gains(kappa=0.5), box, r2_reference())
    with pytest.raises(ControllerError, match="kappa"):
        ABFController(r2_gains(kappa=0.3), box, r2_reference())
    assert ABFController(r2_gains(kappa=0.51), box, r2_reference()).kappa == 0.51
    assert ABFController(r2_gains(), box, r2_reference()).kappa == pytest.approx(1.0)


def test_theorem2_bounds_match_the_papers_printed_values():
    # paper Sec. V-B: varpi/Kp_min = 11.2 deg (iiwa14) and 0.7 deg (UR5e)
    iiwa = ABFGains(Kp=[1600, 8000, 2200, 4000, 800, 1200, 128], varrho=10.5, varpi=25.0, T_s=4.0)
    ur5e = ABFGains(Kp=[400, 3600, 2400, 400, 400, 1200], varrho=4.5, varpi=5.0, T_s=3.0)
    assert round(math.degrees(iiwa.e_bound_rad), 1) == 11.2
    assert round(math.degrees(ur5e.e_bound_rad), 1) == 0.7
    # Theorem 2: epsilon = sqrt((varpi/Kpmin)^2 + (varpi (Kpmax/Kpmin + 1))^2), by hand for the R2 gains
    g = r2_gains()
    assert g.epsilon() == pytest.approx(math.hypot(2 / 1000, 2 * (2400 / 1000 + 1)), rel=1e-15)


# --- initial state and safety margin ------------------------------------------------


def test_initial_state_outside_box_is_rejected():
    ctrl = ABFController(r2_gains(), r2_box(), r2_reference())
    with pytest.raises(ControllerError, match=r"q0 \(joint 'joint1'\) = 2.2.*\[-2.0944, 2.0944\] rad"):
        ctrl.start(0.0, [2.2, 0.0], [0.0, 0.0])
    with pytest.raises(ControllerError, match=r"v0 \(joint 'joint2'\).*rad/s"):
        ctrl.start(0.0, [0.0, 0.0], [0.0, 1.2])


def test_c_max_closed_form_at_rest():
    # At t0 with v0 = 0 and q_r'(0) = [0.3, 0]: Phi0(t0) = [e0' - e~-, e~+ - e0'], with
    # e~+ = min(nu+ - q_r', kappa (theta+ - q)), e~- = max(nu- - q_r', kappa (theta- - q)); here the
    # velocity branch is active on both sides (kappa = 1, q far from the limits), so
    # Phi0(t0) = [v0 - nu-, nu+ - v0] = [pi/3, pi/3] for both joints: c_max = pi/3.
    ctrl = ABFController(r2_gains(), r2_box(), r2_reference())
    q0 = np.array([0.0, 0.3]) + math.radians(30)
    assert ctrl.c_max(0.0, q0, np.zeros(2)) == pytest.approx(PI / 3, rel=1e-14)
    # near the upper position limit the kappa branch is active: kappa (theta+ - q1) - e0'_1
    q0b = np.array([2.0, 0.3])
    expected = 1.0 * (2 * PI / 3 - 2.0) - (0.0 - 0.3)
    assert ctrl.c_max(0.0, q0b, np.zeros(2)) == pytest.approx(expected, rel=1e-14)


def test_safety_margin_that_makes_phi_negative_is_rejected_with_range():
    ctrl = ABFController(r2_gains(), r2_box(), r2_reference())
    q0 = np.array([0.0, 0.3]) + math.radians(30)
    with pytest.raises(ControllerError, match=r"c = 2.0: makes Phi\(t0\) negative.*\(0, 1.0472\] rad/s"):
        ctrl.start(0.0, q0, np.zeros(2), c=2.0)  # the proof's c = varpi = 2
    st = ctrl.start(0.0, q0, np.zeros(2))
    assert st.c == pytest.approx(PI / 6)  # default: half of c_max, below varpi
    assert ctrl.start(0.0, q0, np.zeros(2), c=1.0).c == 1.0


# --- the law ----------------------------------------------------------------------


def test_chi_and_input_vanish_at_t0():
    # eq. ptcuel_filteredError: chi(t0) = 0, hence K(t0) = 0 and tau(t0) = 0
    ctrl = ABFController(r2_gains(), r2_box(), r2_reference())
    q0, v0 = np.array([0.5, 0.8]), np.array([0.1, -0.2])
    st = ctrl.start(0.0, q0, v0)
    out = ctrl.control(0.0, q0, v0, st)
    np.testing.assert_allclose(out.chi, 0.0, atol=1e-15)
    assert out.K == 0.0
    np.testing.assert_allclose(out.u, 0.0, atol=1e-15)


def test_law_value_by_hand():
    # Evaluate eq. ptcuel_ControlPolicy by hand at t = T (TBG terms vanish):
    # eps = e, epsdot = edot, chi = edot + Kp e, Gamma = 4 max(1, |e|, |edot|, |e||edot|),
    # tau = -varrho (Gamma + |xi| sqrt 2) chi / (varpi - |chi|), u = clip(tau, -25, 25).
    g = r2_gains(Kp=[3.0, 5.0], varpi=10.0)
    ref = FourierReference.set_point([0.0, 0.0])
    ctrl = ABFController(g, r2_box(), ref)
    st = ctrl.start(0.0, [0.2, -0.1], [0.0, 0.0])
    xi = np.array([0.1, -0.2, 0.3, 0.0])
    q, v = np.array([0.01, -0.02]), np.array([0.3, 0.4])
    out = ctrl.control(2.0, q, v, st.with_z(xi))
    chi = v + np.array([3.0, 5.0]) * q
    Gamma = 4 * max(1, np.linalg.norm(q), np.linalg.norm(v), np.linalg.norm(q) * np.linalg.norm(v))
    tau = -8.0 * (Gamma + np.linalg.norm(xi) * math.sqrt(2)) * chi / (10.0 - np.linalg.norm(chi))
    np.testing.assert_allclose(out.chi, chi, rtol=1e-15)
    np.testing.assert_allclose(out.tau, tau, rtol=1e-14)
    np.testing.assert_allclose(out.u, np.clip(tau, -25, 25), rtol=1e-14)
    assert out.K == pytest.approx(8.0 * np.linalg.norm(chi) / (10.0 - np.linalg.norm(chi)), rel=1e-14)
    # closed-form adaptive law (eq. ptcuel_StateConstrainLaw): xi' = -gamma xi + gamma alpha D chi
    np.testing.assert_allclose(ctrl.rate(2.0, q, v, None, st, out), -xi + 0.4 * np.r_[-chi, chi], rtol=1e-14)


def test_input_is_saturated_into_the_box():
    ctrl = ABFController(r2_gains(varpi=1000.0, varrho=1000.0), r2_box(), FourierReference.set_point([0.0, 0.0]))
    st = ctrl.start(0.0, [0.5, -0.5], [0.0, 0.0])
    out = ctrl.control(0.3, [0.5, -0.5], [0.0, 0.0], st)
    assert np.all(np.abs(out.tau) > 25)
    np.testing.assert_allclose(np.abs(out.u), 25.0)


def test_barrier_violation_raises():
    ctrl = ABFController(r2_gains(varpi=0.1), r2_box(), FourierReference.set_point([0.0, 0.0]))
    st = ctrl.start(0.0, [0.1, 0.1], [0.0, 0.0])
    with pytest.raises(SimulationError, match="barrier violation"):
        ctrl.control(1.0, [0.3, 0.3], [0.0, 0.0], st)
    out = ctrl.control(1.0, [0.3, 0.3], [0.0, 0.0], st, on_barrier="flag")
    assert out.barrier_margin < 0 and np.all(np.isnan(out.u))


@pytest.mark.parametrize("adaptation", ["closed-form", "literal"])
def test_symbolic_law_matches_numpy_law(adaptation):
    # two-path consistency: casadi expressions vs the numpy implementation
    rng = np.random.default_rng(7)
    box = r2_box()
    ctrl = ABFController(r2_gains(Kp=[40.0, 25.0], varpi=100.0), box, r2_reference(), adaptation=adaptation)
    law = SymbolicLaw(2, 1, adaptation)
    t, q, v = ca.SX.sym("t"), ca.SX.sym("q", 2), ca.SX.sym("v", 2)
    z, p, qdd = ca.SX.sym("z", 4), ca.SX.sym("p", law.layout.size), ca.SX.sym("qdd", 2)
    T = law.terms(t, q, v, z, p)
    f = ca.Function("f", [t, q, v, z, p, qdd], [T["u"], T["tau"], T["chi"], T["y"], T["xi"], law.rate(T, qdd)])
    for _ in range(5):
        q0 = rng.uniform(-1, 1, 2)
        st = ctrl.start(0.0, q0, rng.uniform(-0.5, 0.5, 2))
        pv = ParameterLayout(2, 1).pack(ctrl, st)
        tt = rng.uniform(0, 3)
        qq, vv = q0 + rng.normal(scale=0.01, size=2), rng.uniform(-0.5, 0.5, 2)
        zz = st.z + rng.normal(scale=0.05, size=4) if adaptation == "literal" else rng.normal(scale=0.05, size=4)
        aa = rng.normal(size=2)
        sym = [np.array(x).ravel() for x in f(tt, qq, vv, zz, pv, aa)]
        out = ctrl.control(tt, qq, vv, st.with_z(zz))
        rate = ctrl.rate(tt, qq, vv, aa, st.with_z(zz), out)
        for a, b in zip(sym, (out.u, out.tau, out.chi, out.y, out.xi, rate)):
            np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)


def test_literal_law_reproduces_closed_form_xi_rate():
    # Differentiating xi = D chi + Upsilon^2 - Phi along the literal law gives
    # xi' = -gamma xi + gamma alpha D chi (eq. ptcuel_StateConstrainLaw). Check with
    # central finite differences along a smooth artificial trajectory.
    box = r2_box()
    ref = r2_reference()
    g = r2_gains(Kp=[20.0, 10.0])
    lit = ABFController(g, box, ref, adaptation="literal")
    q_of = lambda t: np.array([0.5 + 0.1 * np.sin(2 * t), 0.8 - 0.05 * t**2])  # noqa: E731
    v_of = lambda t: np.array([0.2 * np.cos(2 * t), -0.1 * t])  # noqa: E731
    a_of = lambda t: np.array([-0.4 * np.sin(2 * t), -0.1])  # noqa: E731
    st = lit.start(0.0, q_of(0.0), v_of(0.0))
    t1, dt = 0.4, 1e-5
    ups = st.z + 0.01
    out = lit.control(t1, q_of(t1), v_of(t1), st.with_z(ups))
    ups_dot = lit.rate(t1, q_of(t1), v_of(t1), a_of(t1), st.with_z(ups), out)
    xi = lambda t, u: lit.control(t, q_of(t), v_of(t), st.with_z(u)).xi  # noqa: E731
    xi_dot_fd = (xi(t1 + dt, ups + dt * ups_dot) - xi(t1 - dt, ups - dt * ups_dot)) / (2 * dt)
    expected = -g.gamma * out.xi + g.gamma * g.alpha * np.r_[-out.chi, out.chi]
    np.testing.assert_allclose(xi_dot_fd, expected, rtol=1e-5, atol=1e-6)


def test_literal_law_needs_acceleration():
    lit = ABFController(r2_gains(varpi=100.0), r2_box(), r2_reference(), adaptation="literal")
    st = lit.start(0.0, [0.5, 0.8], [0.0, 0.0])
    out = lit.control(0.1, [0.5, 0.8], [0.0, 0.0], st)
    with pytest.raises(ControllerError, match="qdd"):
        lit.rate(0.1, [0.5, 0.8], [0.0, 0.0], None, st, out)
