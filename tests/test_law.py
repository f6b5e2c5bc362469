"""The controller interface (``controllers.law``): any law on the same simulator.

References, none produced by the code under test:

* the ABF runs below were recorded, bit for bit (``float.hex``), with the
  simulator as it was before the interface existed (commit 9b8e4c5), by a
  script kept out of the repository; the interface must not change a single
  bit of them (same platform and C compiler; the compiled loop's C source is
  unchanged, so its cached library is reused);
* closed forms of a user's own PD law on a unit-inertia joint (a damped
  oscillator; constant saturated torque; the time a ramp reaches a limit);
* the authors' own discrete scheme for the Cao-Cao-Song law
  (:func:`feasibility.yecao_authors.run_yecao_authors_r2`, itself checked
  against their Octave run in ``tests/test_yecao.py``) at decreasing steps;
* the published citation of Huang et al. (2023).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from numpy.testing import assert_allclose
from test_simulator import R2ClosedForm, r2_fd_numpy, r2_setup

from controllers import (
    ControlLaw,
    Disturbance,
    FourierReference,
    Huang2023Law,
    LawOutput,
    LawStart,
    LawUnavailableError,
    Simulator,
    SymbolicForm,
)
from feasibility.box import ConstraintBox
from feasibility.errors import ControllerError, InputError


def _hex(values) -> np.ndarray:
    return np.array([float.fromhex(v) for v in values])


# ---------------------------------------------------------------------------
# The ABF law runs unchanged (recorded before the interface, commit 9b8e4c5)
# ---------------------------------------------------------------------------

_SIN_DIST = dict(constant_Nm=[0.1, 0.0], sin_amplitude_Nm=[0.0, 0.2], sin_omega_rad_s=[0.0, 1.0],
                 sin_phase_rad=[0.0, 0.0])


@pytest.fixture(scope="module")
def r2() -> R2ClosedForm:
    return R2ClosedForm()


def test_abf_compiled_rk4_closed_form_is_bit_for_bit_unchanged(r2) -> None:
    ctrl, q0, v0 = r2_setup()
    sim = Simulator(r2, ctrl, Disturbance(uniform_bound_Nm=[0.0, 0.0], **_SIN_DIST))
    r = sim.run(q0, v0, 2.5)
    assert r.dt_s == float.fromhex("0x1.0624dd2f1a9fcp-10") and r.t_s.size == 2501
    assert np.array_equal(r.q[-1], _hex(["0x1.6f4326602b3e4p-3", "-0x1.ec7448453c0f2p-3"]))
    assert np.array_equal(r.v[-1], _hex(["-0x1.ec3c17d4c5a4dp-3", "-0x1.6fae7f5a1fd4fp-3"]))
    assert np.array_equal(r.u[1200], _hex(["0x1.6a3261995a9f5p+3", "0x1.23cf8fe23005dp+1"]))
    assert np.array_equal(r.xi[-1], _hex(["0x1.77e0a487f4306p-3", "0x1.36909149d66e9p-5",
                                          "-0x1.77e0a487f4306p-3", "-0x1.36909149d66e9p-5"]))
    assert np.array_equal(r.metrics.rmse_e_deg, _hex(["0x1.8f764818e8fa3p-7", "0x1.ad905bc328eedp-8"]))
    assert [(e.kind, e.count, e.worst) for e in r.events] == [("slack_exhausted", 922, -0.2118930652845331)]
    assert r.info["law"] == "abf" and "gains" in r.info and "c_max" in r.info


def test_abf_compiled_rk4_literal_law_is_bit_for_bit_unchanged(r2) -> None:
    ctrl, q0, v0 = r2_setup("literal")
    r = Simulator(r2, ctrl).run(q0, v0, 1.0)
    assert r.t_s.size == 615
    assert np.array_equal(r.q[-1], _hex(["0x1.f3e8b8740850ep-2", "0x1.5b5f36237a87fp-1"]))
    assert np.array_equal(r.y[-1], _hex(["0x1.da012d15cd623p-2", "0x1.88b6d73518c1dp-12",
                                         "0x1.2b29b352d8718p-1", "0x1.0bfcc4ca5b66ep+0"]))
    ev = r.event("slack_exhausted")
    assert ev is not None and ev.stopped_run and ev.t_s == 0.6140000000000004


def test_abf_python_loop_is_bit_for_bit_unchanged(r2) -> None:
    ctrl, q0, v0 = r2_setup()
    sim = Simulator(r2, ctrl, Disturbance(uniform_bound_Nm=[0.0, 0.0], **_SIN_DIST), compiled=False)
    r = sim.run_python(q0, v0, 0.3, forward_dynamics=r2_fd_numpy)
    assert r.t_s.size == 301
    assert np.array_equal(r.q[-1], _hex(["0x1.093730fb7984cp-1", "0x1.97ac8e7114d3dp-1"]))
    assert np.array_equal(r.u[-1], _hex(["0x1.1d4839e377e69p+3", "0x1.24b63d7f4aa58p-1"]))
    assert r.K[-1] == float.fromhex("0x1.17a06883e0819p+1")


def test_abf_batches_with_random_disturbance_are_bit_for_bit_unchanged(r2) -> None:
    ctrl, q0, v0 = r2_setup()
    Q0 = np.array([q0, q0 + [0.05, -0.05], q0 + [-0.1, 0.02]])
    sim = Simulator(r2, ctrl, Disturbance(uniform_bound_Nm=[0.0, 0.0], **_SIN_DIST))
    b = sim.run_batch(Q0, np.zeros((3, 2)), 2.3, seed=1)
    assert np.array_equal(b.max_norm_e_rad, _hex(["0x1.fb43725ba25b3p-13", "0x1.fb56fd24c78c9p-13",
                                                  "0x1.fb0ede00df99cp-13"]))
    assert np.array_equal(b.max_abs_u_Nm, _hex(["0x1.07363b5612e16p+4", "0x1.00bd2b317ef56p+4",
                                                "0x1.1ce5104b0872ep+4"]))
    assert np.array_equal(b.min_barrier_margin, _hex(["0x1.4f06670a80d4cp+0", "0x1.525b97d5524b8p+0",
                                                      "0x1.451d2df418f6fp+0"]))
    simr = Simulator(r2, ctrl, Disturbance(uniform_bound_Nm=[0.3, 0.3], seed=4, **_SIN_DIST))
    br = simr.run_batch(Q0, np.zeros((3, 2)), 2.1, seed=2)
    assert np.array_equal(br.final_norm_e_rad, _hex(["0x1.f1e14391ace07p-13", "0x1.fb78d360dbdc3p-13",
                                                     "0x1.fb6a785fe62f8p-13"]))
    rr = simr.run(q0, v0, 2.1)
    assert np.array_equal(rr.q[-1], _hex(["0x1.08f717be30123p-2", "-0x1.366ca65e9152bp-3"]))


def test_abf_radau_is_unchanged_to_rounding(r2) -> None:
    # The adaptive run steps with scipy's Radau, whose float arithmetic is scipy's and numpy's: with the
    # packages of 2026-12-22 (scipy 1.17.1, numpy 2.4.6) the recorded end moved by 3 and 5 ulps
    # (6.4e-16 and 6.7e-16 relative). The law's own arithmetic is held bit for bit by the fixed-step
    # runs above; here a few ulps of the integrator's rounding are allowed, far below what any change
    # of the law would move.
    ctrl, q0, v0 = r2_setup()
    sim = Simulator(r2, ctrl, Disturbance(uniform_bound_Nm=[0.0, 0.0], **_SIN_DIST), compiled=False)
    r = sim.run_adaptive(q0, v0, 0.05)
    assert r.t_s.size == 51
    assert_allclose(r.q[-1], _hex(["0x1.0bf9e4a110608p-1", "0x1.a571b1d6f3ba3p-1"]), rtol=1e-14, atol=0.0)


# ---------------------------------------------------------------------------
# A user's own law through the interface: PD on a unit-inertia joint
# ---------------------------------------------------------------------------


class _UnitJoint:
    """One joint with :math:`\\ddot q = u - d` (unit inertia, no gravity, no friction)."""

    n = 1

    def __init__(self) -> None:
        q, v, u = ca.SX.sym("q"), ca.SX.sym("v"), ca.SX.sym("u")
        self.M = ca.Function("M", [q], [ca.SX(1)])
        self.C = ca.Function("C", [q, v], [ca.SX(0)])
        self.G = ca.Function("G", [q], [ca.SX(0)])
        self.F = ca.Function("F", [v], [ca.SX(0)])
        self.fd = ca.Function("fd", [q, v, u], [u])


class _PDForm(SymbolicForm):
    n = 1
    state_size = 0  # type: ignore[assignment]
    parameter_size = 2 + 6  # type: ignore[assignment]  # kp, kd, box
    diagnostic_sizes = {}  # type: ignore[assignment]

    def terms(self, t, q, v, z, p):
        return {"tau": -p[0] * q - p[1] * v, "barrier_margin": ca.SX(1.0)}

    def rate(self, terms, qdd):
        return ca.SX.zeros(0, 1)

    def reference(self, t, p):
        return ca.SX.zeros(1), ca.SX.zeros(1)

    def limits(self, p):
        return {k: p[2 + i] for i, k in enumerate(("theta_min", "theta_max", "nu_min", "nu_max", "u_min", "u_max"))}

    def window_start(self, p):
        return ca.SX(1.0)


class _PDLaw(ControlLaw):
    """:math:`\\tau = -k_p q - k_d \\dot q` toward :math:`q_r = 0`, without its own limits."""

    name = "pd"

    def __init__(self, kp: float, kd: float, box: ConstraintBox) -> None:
        self.kp, self.kd, self._box = kp, kd, box

    n = 1  # type: ignore[assignment]
    state_size = 0  # type: ignore[assignment]
    T_s = 1.0  # type: ignore[assignment]

    @property
    def box(self):
        return self._box

    @property
    def reference(self):
        return FourierReference(1.0, [0.0], [[0.0]], [[0.0]], name="zero")

    def symbolic(self, H):
        return _PDForm()

    def symbolic_key(self, H):
        return ("pd", H)

    def start(self, t0_s, q0, v0, c=None):
        return LawStart(t0_s, np.zeros(0))

    def parameters(self, start, H):
        b = self._box
        return np.concatenate([[self.kp, self.kd], b.theta_min, b.theta_max, b.nu_min, b.nu_max, b.u_min, b.u_max])

    def evaluate(self, t_s, q, v, z, start):
        return LawOutput(np.array([-self.kp * q[0] - self.kd * v[0]]), 1.0)

    def rate(self, t_s, q, v, qdd, z, start, out):
        return np.zeros(0)

    def settings(self):
        return {"kp": self.kp, "kd": self.kd}


@pytest.mark.parametrize("method", ["rk4", "python-rk4", "Radau"])
def test_a_users_pd_law_follows_the_damped_oscillator_closed_form(method: str) -> None:
    # q'' + 2 q' + 26 q = 0, q(0) = 0.1, q'(0) = 0: q = 0.1 e^{-t} (cos 5t + sin(5t)/5)
    law = _PDLaw(26.0, 2.0, ConstraintBox.symmetric(10.0, 10.0, 100.0, 1))
    sim = Simulator(_UnitJoint(), law, compiled=False)
    kw = {"forward_dynamics": lambda q, v, u: u} if method == "python-rk4" else {}
    if method == "python-rk4":
        r = sim.run_python([0.1], [0.0], 2.0, dt_s=1e-3, **kw)
    else:
        r = sim.run([0.1], [0.0], 2.0, dt_s=1e-3, method=method)
    t = r.t_s
    exact = 0.1 * np.exp(-t) * (np.cos(5 * t) + np.sin(5 * t) / 5)
    assert_allclose(r.q[:, 0], exact, rtol=0, atol=1e-9)  # RK4 at h = 1 ms: global error ~h^4
    assert r.completed and r.events == () and r.info["law"] == "pd"
    assert r.chi.shape == (t.size, 0) and np.all(np.isnan(r.K))


def test_torque_of_a_law_without_limits_is_saturated_at_the_box() -> None:
    # from q = 1, v = 0 the PD demand -kp q = -1000 N m is clipped to u- = -2 N m until q'(t) has grown:
    # with kd = 0, q(t) = 1 - t^2 while -kp q(t) <= -2, i.e. for t < sqrt(1 - 2/kp)
    law = _PDLaw(1000.0, 0.0, ConstraintBox.symmetric(10.0, 10.0, 2.0, 1))
    r = Simulator(_UnitJoint(), law, compiled=False).run([1.0], [0.0], 0.5, dt_s=1e-3)
    assert_allclose(r.q[:, 0], 1.0 - r.t_s**2, rtol=0, atol=1e-12)
    assert np.all(r.u == -2.0) and np.all(r.tau <= -2.0)
    sat = r.event("saturation")
    assert sat is not None and sat.count == 500 and not sat.stopped_run


def test_velocity_limit_is_recorded_not_clipped_and_stops_only_on_request() -> None:
    # same saturated ramp: q' = -2 t reaches nu- = -0.5005 rad/s at t = 0.25025 s
    box = ConstraintBox.symmetric(10.0, 0.5005, 2.0, 1)
    law = _PDLaw(1000.0, 0.0, box)
    r = Simulator(_UnitJoint(), law, compiled=False).run([1.0], [0.0], 0.5, dt_s=1e-3)
    ev = r.event("velocity_violation")
    assert ev is not None and not ev.stopped_run and r.completed
    assert_allclose(ev.t_s, 0.251, atol=1e-9)  # first sample strictly beyond the limit
    assert_allclose(r.v[-1, 0], -1.0, atol=1e-12)  # not clipped: the plant kept its equation of motion
    for method in ("rk4", "python-rk4"):
        sim = Simulator(_UnitJoint(), law, compiled=False, state_limits="stop")
        rs = (sim.run_python([1.0], [0.0], 0.5, dt_s=1e-3, forward_dynamics=lambda q, v, u: u)
              if method == "python-rk4" else sim.run([1.0], [0.0], 0.5, dt_s=1e-3))
        stop = rs.event("velocity_limit")
        assert stop is not None and stop.stopped_run and not rs.completed, method
        assert_allclose(stop.t_s, 0.25, atol=1e-9)  # the step starting at 0.25 s leaves the box
        assert rs.v[-1, 0] >= -0.5005


def test_state_limits_option_is_checked() -> None:
    law = _PDLaw(1.0, 1.0, ConstraintBox.symmetric(1.0, 1.0, 1.0, 1))
    with pytest.raises(InputError, match=r"state_limits = 'clip'.*\"record\" or \"stop\""):
        Simulator(_UnitJoint(), law, compiled=False, state_limits="clip")  # type: ignore[arg-type]
    sim = Simulator(_UnitJoint(), law, compiled=False, state_limits="stop")
    with pytest.raises(InputError, match="state_limits"):
        sim.run([0.1], [0.0], 0.1, method="Radau")


# ---------------------------------------------------------------------------
# Huang et al. (2023): refuses
# ---------------------------------------------------------------------------


def test_huang2023_refuses_with_its_citation_in_one_line() -> None:
    with pytest.raises(LawUnavailableError) as exc:
        Huang2023Law()
    msg = str(exc.value)
    assert "\n" not in msg
    assert "huang2023" in msg and "Nonlinear Dynamics, 2023" in msg and "Model-free adaptive trajectory" in msg
    assert "no published text of its control law" in msg
    assert isinstance(exc.value, ControllerError)


# ---------------------------------------------------------------------------
# Cao-Cao-Song (yecao) on the shared simulator
# ---------------------------------------------------------------------------


def test_yecao_refuses_to_start_outside_its_barrier() -> None:
    from feasibility.yecao_authors import AuthorsR2Dynamics, authors_law

    sim = Simulator(AuthorsR2Dynamics(), authors_law(), compiled=False)
    # q_r(0) = [0, 0.3]; |e_1(0)| = 0.31 rad >= F1 = 0.3 rad
    with pytest.raises(ControllerError, match=r"q0/v0 .*joint 1.*\|e_1\(0\)\| = 0\.31 rad >= F1_rad = 0\.3.*cannot start"):
        sim.run([0.31, 0.3], [0.0, 0.0], 0.1)
    with pytest.raises(ControllerError, match=r"c = 0\.1: the safety margin c belongs to the ABF law"):
        sim.run([0.15, 0.4], [0.0, 0.0], 0.1, c=0.1)


def test_yecao_batch_equals_single_runs() -> None:
    """A batch (casadi map over runs) and single runs are the same arithmetic: equal to rounding."""
    from feasibility.yecao_authors import (
        AuthorsR2Dynamics,
        authors_disturbance,
        authors_law,
    )

    sim = Simulator(AuthorsR2Dynamics(), authors_law(), authors_disturbance(), compiled=False)
    Q0 = np.array([[0.15, 0.4], [0.1, 0.35]])
    b = sim.run_batch(Q0, np.zeros((2, 2)), 0.05, dt_s=5e-4, chunk_samples=25, keep_trajectories=True)
    assert np.all(b.completed)
    for i in range(2):
        single = sim.run(Q0[i], [0.0, 0.0], 0.05, dt_s=5e-4, chunk_samples=25)
        assert_allclose(b.trajectories[i].q[-1], single.q[-1], rtol=0, atol=1e-13)
        assert_allclose(b.trajectories[i].v[-1], single.v[-1], rtol=0, atol=1e-11)


@pytest.mark.slow
def test_yecao_on_shared_simulator_is_the_limit_of_the_authors_scheme() -> None:
    """The continuous-time law on the shared simulator is what the authors' scheme converges to.

    The authors' scheme (semi-implicit Euler, law updated once per step) is
    first order: its distance to the converged continuous-time solution
    halves with the step. The shared simulator runs the same model, gains,
    centres and disturbance with RK4 at 0.5 ms (its default step,
    :math:`h\\rho \\le 1` with :math:`\\rho \\approx 1/w_1 = 1000` 1/s).
    Observed (max over 0-5 s of |q_authors - q_toolkit| on the 1 ms grid):
    5.4e-3, 2.4e-3, 1.2e-3 rad at h = 1, 0.5, 0.25 ms; the Richardson
    extrapolation of the two finest removes the O(h) term.
    """
    from feasibility.yecao_authors import (
        AuthorsR2Dynamics,
        authors_disturbance,
        authors_law,
        run_yecao_authors_r2,
    )

    sim = Simulator(AuthorsR2Dynamics(), authors_law(), authors_disturbance())
    res = sim.run([0.15, 0.4], [0.0, 0.0], 5.0, dt_s=5e-4)
    assert res.completed and res.events == ()  # no saturation at 1e4 N m, no barrier reached
    gaps, grids = [], []
    for h in (1e-3, 5e-4, 2.5e-4):
        k = int(round(1e-3 / h))
        run = run_yecao_authors_r2(n_steps=int(round(5.0 / h)), step_s=h)
        q = run.q_rad[k - 1 :: k]
        assert_allclose(run.t_s[k - 1 :: k], res.t_s[1:], atol=1e-12)
        gaps.append(float(np.max(np.abs(q - res.q[1:]))))
        grids.append(q)
    ratios = [gaps[0] / gaps[1], gaps[1] / gaps[2]]
    assert all(1.7 < r < 2.5 for r in ratios), (gaps, ratios)  # first order toward the same solution
    assert gaps[0] < 1e-2  # at the authors' step, within 0.01 rad (0.57 deg) over the whole run
    richardson = 2 * grids[2] - grids[1]
    assert float(np.max(np.abs(richardson - res.q[1:]))) < 0.2 * gaps[2]
    late = res.t_s[1:] >= 2.0
    assert float(np.max(np.abs(richardson[late] - res.q[1:][late]))) < 2e-5
