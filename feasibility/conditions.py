"""The paper's feasibility conditions: Lemma 1, Theorem 1 and Theorem 2.

Every function here is a pure computation on a :class:`SystemBounds` (the
bounds :math:`\\bar M, \\underline M, \\bar C, \\bar G, \\bar F` of
Properties 2-3), a :class:`~feasibility.box.ConstraintBox`, the prescribed
time :math:`T` [s], the reference point :math:`q^*` [rad] and the CBF
constant :math:`\\sigma` [1/s]. Results are frozen dataclasses that carry the
inputs they were computed from and a ``how`` string.

Norms. The paper writes :math:`\\lVert\\cdot\\rVert` for "the p-norm"
(Section II-A) and :math:`\\lVert\\cdot\\rVert_\\infty` where it means the
max-norm (eqs. ``ptcuel_gamma_lower_1``-``ptcuel_e_d_max_upper``). The printed
:math:`u^* = 35.4` N m and :math:`\\nu_q^+ = 1.4810` rad/s of Table II are
2-norms, so unsubscripted norms are 2-norms here; :math:`\\bar f` takes ``p``
as a parameter as its equation does.

Units. :math:`\\sigma` is in 1/s, :math:`\\eta, u^*, u_{min}, \\bar d` in N m,
:math:`\\bar e_{dd}` and the right-hand side :math:`(u^* - \\eta)/\\bar M` of
eq. ``ptcuel_analytical_viable_set`` in rad/s^2 (with :math:`\\bar M` in
kg m^2). Lemma 1 mixes rad and rad/s in one state norm, as the paper does.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from numbers import Real
from typing import Any, Literal, Sequence

import numpy as np
from scipy.optimize import brentq

from ._arrays import readonly as _readonly
from .box import ConstraintBox
from .errors import InfeasibleError, InputError
from .tbg import TBGConstants, _check_T, tbg_constants

__all__ = [
    "SystemBounds",
    "u_star",
    "nu_plus",
    "theta_span_inf",
    "reference_point",
    "e_d_max",
    "sigma_lower",
    "sigma_upper",
    "SigmaRange",
    "sigma_range",
    "eta",
    "FGBar",
    "fg_bar",
    "Lemma1Result",
    "lemma1",
    "check_T",
    "e_dd_bound",
    "e_dd_max_over_box",
    "min_control_authority",
    "max_disturbance",
    "Theorem1Result",
    "theorem1",
    "UltimateBound",
    "ultimate_bound",
    "gain_ratio_a",
    "adaptive_gain_bound",
    "RadiusResult",
    "largest_offset",
    "TimeResult",
    "smallest_T",
    "Curve",
    "T_vs_radius",
    "u_star_vs_radius",
]

log = logging.getLogger(__name__)

SigmaChoice = float | Literal["lower", "mid"]


# ---------------------------------------------------------------------------
# Inputs
# ---------------------------------------------------------------------------


def _positive_float(name: str, value: Any, *, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise InputError(name, value, "must be a real number")
    v = float(value)
    if not math.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
        raise InputError(name, value, "must be a finite number " + (">= 0" if allow_zero else "> 0"))
    return v


@dataclass(frozen=True)
class SystemBounds:
    """Bounds on the Euler-Lagrange system matrices (Properties 2 and 3).

    .. math::

        \\underline M I \\le M(q) \\le \\bar M I,\\quad
        \\lVert C(q,\\dot q)\\rVert \\le \\bar C\\lVert\\dot q\\rVert,\\quad
        \\lVert G(q)\\rVert \\le \\bar G,\\quad
        \\lVert F(\\dot q)\\rVert \\le \\bar F\\lVert\\dot q\\rVert .

    Parameters
    ----------
    M_max
        :math:`\\bar M` [kg m^2].
    M_min
        :math:`\\underline M` [kg m^2], positive.
    C_max
        :math:`\\bar C` [kg m^2] (so that :math:`\\bar C\\lVert\\dot q\\rVert^2` is in N m).
    G_max
        :math:`\\bar G` [N m].
    F_max
        :math:`\\bar F` [N m s].
    source
        Where the numbers come from (free text).
    """

    M_max: float
    M_min: float
    C_max: float
    G_max: float
    F_max: float
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for name in ("M_max", "M_min"):
            object.__setattr__(self, name, _positive_float(name, getattr(self, name)))
        for name in ("C_max", "G_max", "F_max"):
            object.__setattr__(self, name, _positive_float(name, getattr(self, name), allow_zero=True))
        if self.M_min > self.M_max:
            raise InputError("M_min", self.M_min, f"must not exceed M_max = {self.M_max!r}")

    @property
    def m_max(self) -> float:
        """:math:`\\bar m = 1/\\underline M`, the bound :math:`M^{-1} \\le \\bar m I` of Property 2 [1/(kg m^2)]."""
        return 1.0 / self.M_min

    @classmethod
    def from_bounds(cls, b: Any, source: str | None = None) -> "SystemBounds":
        """From an object whose attributes ``M_max, M_min, C_max, G_max, F_max`` have a ``.value``.

        This is the shape of :class:`feasibility.bounds.DynamicsBounds`.

        Parameters
        ----------
        b
            An object with attributes ``M_max, M_min, C_max, G_max, F_max``, each with a ``.value`` (such as :class:`feasibility.bounds.DynamicsBounds`).
        source
            Where the numbers come from; default the type name of ``b``.
        """
        try:
            values = {name: float(getattr(b, name).value) for name in ("M_max", "M_min", "C_max", "G_max", "F_max")}
        except AttributeError as exc:
            raise InputError("bounds", type(b).__name__, "needs attributes M_max, M_min, C_max, G_max, F_max with .value") from exc
        return cls(**values, source=source if source is not None else f"{type(b).__name__}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {"M_max": self.M_max, "M_min": self.M_min, "C_max": self.C_max,
                "G_max": self.G_max, "F_max": self.F_max, "m_max": self.m_max, "source": self.source}


def reference_point(box: ConstraintBox, q_star: Any = None) -> np.ndarray:
    """The constant reference point :math:`q^*` [rad] as a read-only array.

    ``None`` gives the origin (the paper's Table II choice) if it lies in the
    position box, else the centre of the box (with a logged warning).

    Parameters
    ----------
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    q_star
        Reference point :math:`q^*` [rad]; ``None`` gives the origin (see :func:`reference_point`).
    """
    if q_star is None:
        q = np.zeros(box.n)
        if not box.contains(q):
            q = 0.5 * (box.theta_min + box.theta_max)
            log.warning("the origin is outside the position box; using its centre as q*")
    else:
        try:
            q = np.array(q_star, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise InputError("q_star", q_star, "give one position per joint [rad]") from exc
        if q.size == 1 and box.n > 1:
            q = np.full(box.n, float(q[0]))
        if q.size != box.n:
            raise InputError("q_star", q_star, f"expected {box.n} values, one per joint [rad]")
        if not np.all(np.isfinite(q)):
            raise InputError("q_star", q_star, "must be finite")
        if not box.contains(q):
            raise InputError("q_star", q_star, "must lie inside the position box [theta_min, theta_max] (Theorem 1)")
    q.setflags(write=False)
    return q


def u_star(box: ConstraintBox) -> float:
    """:math:`u^* = \\min(\\lVert u^-\\rVert_2, \\lVert u^+\\rVert_2)` [N m] (Lemma 1, Theorem 1).

    Printed as :math:`\\min(\\lVert u^-\\rVert, \\lVert u^+\\rVert)` with the
    paper's generic norm; Table II's 35.4 and 227.6 N m are 2-norms.

    Parameters
    ----------
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    """
    return float(min(np.linalg.norm(box.u_min), np.linalg.norm(box.u_max)))


def nu_plus(box: ConstraintBox) -> float:
    """:math:`\\nu_q^+ = \\lVert \\nu_q^+\\rVert_2` [rad/s] (Section II-C, below eq. ``ptcuel_tracking_errors``).

    Only the upper velocity limit enters, as printed, although
    :math:`\\lVert\\dot q\\rVert` over an asymmetric box can exceed it.

    Parameters
    ----------
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    """
    return float(np.linalg.norm(box.nu_max))


def theta_span_inf(box: ConstraintBox) -> float:
    """:math:`\\lVert\\theta_q^+ - \\theta_q^-\\rVert_\\infty` [rad] (eq. ``ptcuel_gamma_lower_1``).

    Parameters
    ----------
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    """
    return float(np.max(box.theta_max - box.theta_min))


def _inf_offset(box: ConstraintBox, q: np.ndarray) -> float:
    return float(np.max(np.maximum(box.theta_max - q, q - box.theta_min)))


def _inf_speed(box: ConstraintBox) -> float:
    return float(np.max(np.maximum(box.nu_max, -box.nu_min)))


# ---------------------------------------------------------------------------
# sigma
# ---------------------------------------------------------------------------


def e_d_max(box: ConstraintBox, T_s: float, q_star: Any = None,
            constants: "str | TBGConstants" = "derived") -> float:
    """:math:`\\bar e_{d,\\max}` [rad/s] (eq. ``ptcuel_e_d_max_upper``), evaluated over the box.

    .. math::

        \\bar e_{d,\\max} = \\max_{x(t_0)\\in\\mathcal C_1}
        \\Big(\\frac{k_2}{T}\\lVert q(t_0) - q^*\\rVert_\\infty + \\lVert\\dot q(t_0)\\rVert_\\infty\\Big).

    :math:`\\mathcal C_1` depends on the control law; it lies inside the state
    box :math:`\\mathcal X`, so the maximum is taken over :math:`\\mathcal X`,
    an upper bound. The two terms separate and the maximum is at a vertex:
    :math:`\\frac{k_2}{T}\\max_i\\max(\\theta^+_i - q^*_i, q^*_i - \\theta^-_i) +
    \\max_i\\max(\\nu^+_i, -\\nu^-_i)`.

    Parameters
    ----------
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    T_s
        Prescribed time :math:`T` [s].
    q_star
        Reference point :math:`q^*` [rad]; ``None`` gives the origin (see :func:`reference_point`).
    constants
        TBG constants, ``"derived"`` or ``"printed"`` (see :func:`feasibility.tbg.tbg_constants`).
    """
    T = _check_T(T_s)
    k = tbg_constants(constants)
    q = reference_point(box, q_star)
    return k.k2 / T * _inf_offset(box, q) + _inf_speed(box)


def sigma_lower(box: ConstraintBox, T_s: float, q_star: Any = None,
                constants: "str | TBGConstants" = "derived") -> float:
    """:math:`\\underline\\sigma` [1/s] (eqs. ``ptcuel_gamma_lower_1``-``ptcuel_e_d_max_upper``).

    .. math::

        \\underline\\sigma = \\frac{2\\max(\\nu_q^+, \\bar e_{d,\\max})}{\\lVert\\theta_q^+ - \\theta_q^-\\rVert_\\infty},

    with :math:`\\nu_q^+ = \\lVert\\nu_q^+\\rVert_2` as printed (an upper bound
    of :math:`\\lVert\\dot q\\rVert_\\infty`) and :math:`\\bar e_{d,\\max}` from
    :func:`e_d_max`.

    Parameters
    ----------
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    T_s
        Prescribed time :math:`T` [s].
    q_star
        Reference point :math:`q^*` [rad]; ``None`` gives the origin (see :func:`reference_point`).
    constants
        TBG constants, ``"derived"`` or ``"printed"`` (see :func:`feasibility.tbg.tbg_constants`).
    """
    return 2.0 * max(nu_plus(box), e_d_max(box, T_s, q_star, constants)) / theta_span_inf(box)


def sigma_upper(bounds: SystemBounds, box: ConstraintBox, u_star_Nm: float | None = None) -> float:
    """:math:`\\bar\\sigma` [1/s] (eq. ``ptcuel_sigma_bar``).

    .. math::

        \\bar\\sigma = \\frac{1}{\\bar M\\nu_q^+}\\Big(u^* - \\big(\\bar C(\\nu_q^+)^2 + \\bar F\\nu_q^+ + \\bar G\\big)\\Big).

    May be negative when :math:`u^*` cannot even hold the arm against gravity
    and Coriolis terms at full speed.

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    u_star_Nm
        :math:`u^*` [N m]; default from the box.
    """
    us = u_star(box) if u_star_Nm is None else _positive_float("u_star", u_star_Nm)
    nu = nu_plus(box)
    return (us - (bounds.C_max * nu**2 + bounds.F_max * nu + bounds.G_max)) / (bounds.M_max * nu)


@dataclass(frozen=True)
class SigmaRange:
    """The admissible range :math:`[\\underline\\sigma, \\bar\\sigma)` of Theorem 1.

    Attributes
    ----------
    lower, upper
        :math:`\\underline\\sigma` and :math:`\\bar\\sigma` [1/s].
    e_d_max
        :math:`\\bar e_{d,\\max}` [rad/s] used in ``lower``.
    nu_plus
        :math:`\\nu_q^+` [rad/s].
    theta_span_inf
        :math:`\\lVert\\theta_q^+ - \\theta_q^-\\rVert_\\infty` [rad].
    T_s
        Prescribed time [s].
    how
        How the range was obtained.
    """

    lower: float
    upper: float
    e_d_max: float
    nu_plus: float
    theta_span_inf: float
    T_s: float
    how: str

    @property
    def is_empty(self) -> bool:
        """Whether :math:`\\underline\\sigma \\ge \\bar\\sigma` (then :math:`\\mathcal S(T;u^*) = \\varnothing`)."""
        return not self.lower < self.upper

    @property
    def mid(self) -> float:
        """Midpoint of the range [1/s]."""
        return 0.5 * (self.lower + self.upper)

    def pick(self, sigma: SigmaChoice) -> float:
        """The :math:`\\sigma` to use: ``"lower"`` (:math:`\\underline\\sigma`, largest viable set), ``"mid"``, or a number in the range.

        Parameters
        ----------
        sigma
            ``"lower"`` (:math:`\\underline\\sigma`), ``"mid"`` or a number in :math:`[\\underline\\sigma, \\bar\\sigma)` [1/s].
        """
        if isinstance(sigma, str):
            if sigma == "lower":
                return self.lower
            if sigma == "mid":
                return self.mid
            raise InputError("sigma", sigma, 'use "lower", "mid" or a number in [sigma_lower, sigma_upper)')
        s = _positive_float("sigma", sigma)
        if not self.lower <= s < self.upper:
            raise InfeasibleError(
                "sigma", s, f"outside Theorem 1's range [{self.lower:.6g}, {self.upper:.6g}) 1/s",
                f"choose sigma in that range (sigma = {self.lower:.6g} gives the largest viable set)",
            )
        return s


def _sigma_fix(bounds: SystemBounds, box: ConstraintBox, T: float, q: np.ndarray, k: TBGConstants,
               us: float, sr: SigmaRange) -> str:
    nu = nu_plus(box)
    theta = sr.theta_span_inf
    half = sr.upper * theta / 2.0
    v_inf = _inf_speed(box)
    needed_u = bounds.C_max * nu**2 + bounds.F_max * nu + bounds.G_max + sr.lower * bounds.M_max * nu
    if 2.0 * nu / theta < sr.upper and v_inf < half:
        T_needed = k.k2 * _inf_offset(box, q) / (half - v_inf)
        return f"a prescribed time T > {T_needed:.6g} s, or u* > {needed_u:.6g} N m at this T, would make it nonempty"
    return f"no prescribed time makes it nonempty; u* > {needed_u:.6g} N m would (at this T)"


def sigma_range(bounds: SystemBounds, box: ConstraintBox, T_s: float, q_star: Any = None,
                constants: "str | TBGConstants" = "derived", u_star_Nm: float | None = None,
                check: bool = True) -> SigmaRange:
    """:math:`[\\underline\\sigma, \\bar\\sigma)` of Theorem 1 (eqs. ``ptcuel_gamma_strange_upper``-``ptcuel_sigma_bar``).

    Parameters
    ----------
    bounds, box
        System bounds and constraint box.
    T_s
        Prescribed time [s].
    q_star
        Reference point [rad] (default: origin).
    constants
        TBG constants, ``"derived"`` or ``"printed"`` (:math:`k_2` is the same in both).
    u_star_Nm
        :math:`u^*` [N m]; default from the box.
    check
        Raise :class:`~feasibility.errors.InfeasibleError` if the range is empty.

    Raises
    ------
    InfeasibleError
        If ``check`` and :math:`\\underline\\sigma \\ge \\bar\\sigma`; the message gives
        the smallest :math:`T` (if any) or :math:`u^*` that makes it nonempty.
    """
    T = _check_T(T_s)
    k = tbg_constants(constants)
    q = reference_point(box, q_star)
    us = u_star(box) if u_star_Nm is None else _positive_float("u_star", u_star_Nm)
    sr = SigmaRange(
        lower=sigma_lower(box, T, q, k),
        upper=sigma_upper(bounds, box, us),
        e_d_max=e_d_max(box, T, q, k),
        nu_plus=nu_plus(box),
        theta_span_inf=theta_span_inf(box),
        T_s=T,
        how="lower: eq. ptcuel_e_d_max_upper maximised over the state box (contains C1); upper: eq. ptcuel_sigma_bar",
    )
    if check and sr.is_empty:
        raise InfeasibleError(
            "sigma range", (sr.lower, sr.upper),
            f"Theorem 1 needs sigma_lower < sigma_upper, got {sr.lower:.6g} >= {sr.upper:.6g} 1/s (viable set empty)",
            _sigma_fix(bounds, box, T, q, k, us, sr),
        )
    return sr


def eta(bounds: SystemBounds, box: ConstraintBox, sigma: float, *, nu_rad_s: float | None = None) -> float:
    """:math:`\\eta` [N m] of Theorem 1.

    .. math::

        \\eta = \\bar C(\\nu_q^+)^2 + \\bar F\\nu_q^+ + \\sigma\\bar M\\nu_q^+ + \\bar G .

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    sigma
        CBF constant [1/s].
    nu_rad_s
        Speed bound to use instead of :math:`\\nu_q^+ = \\lVert\\nu_q^+\\rVert_2`
        (Section V-A's :math:`\\sqrt n\\lVert q\\rVert/T` reading, for example).
    """
    nu = nu_plus(box) if nu_rad_s is None else _positive_float("nu_rad_s", nu_rad_s, allow_zero=True)
    s = _positive_float("sigma", sigma, allow_zero=True)
    return bounds.C_max * nu**2 + bounds.F_max * nu + s * bounds.M_max * nu + bounds.G_max


# ---------------------------------------------------------------------------
# Lemma 1
# ---------------------------------------------------------------------------


def _pnorm(x: np.ndarray, p: float) -> float:
    return float(np.linalg.norm(x, ord=np.inf if math.isinf(p) else p))


def _check_p(p: Any) -> float:
    if isinstance(p, bool) or not isinstance(p, (Real, np.floating, np.integer)) or not (float(p) >= 1.0):
        raise InputError("p", p, "the norm order must be a number >= 1 (or math.inf)")
    return float(p)


@dataclass(frozen=True)
class FGBar:
    """:math:`\\bar f, \\bar g` of eq. ``ptcuel_fBar_gBar``.

    Attributes
    ----------
    f_bar
        :math:`\\bar f` (a norm of the stacked [rad/s, rad/s^2] drift bound).
    g_bar
        :math:`\\bar g = \\bar m` [1/(kg m^2)].
    p
        Norm order.
    """

    f_bar: float
    g_bar: float
    p: float


def fg_bar(bounds: SystemBounds, box: ConstraintBox, p: float = 2.0) -> FGBar:
    """:math:`\\bar f, \\bar g` (eq. ``ptcuel_fBar_gBar``).

    .. math::

        \\bar f = \\Big((\\nu_q^+)^p + \\big(\\bar m((\\bar C\\nu_q^+ + \\bar F)\\nu_q^+ + \\bar G)\\big)^p\\Big)^{1/p},
        \\qquad \\bar g = \\bar m .

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    p
        Norm order (default 2; ``math.inf`` gives the max of the two terms).
    """
    pp = _check_p(p)
    nu = nu_plus(box)
    acc = bounds.m_max * ((bounds.C_max * nu + bounds.F_max) * nu + bounds.G_max)
    return FGBar(f_bar=_pnorm(np.array([nu, acc]), pp), g_bar=bounds.m_max, p=pp)


@dataclass(frozen=True)
class Lemma1Result:
    """Lemma 1's lower bound on the prescribed time.

    Attributes
    ----------
    p
        Norm order.
    T_star_s
        :math:`T^*` [s] from eq. ``ptcuel_PT_lower_bound`` with the distance below.
    T_sufficient_s
        The Appendix's sufficient choice :math:`2\\max(\\lVert x^+\\rVert, \\lVert x^-\\rVert)/(\\bar f + \\bar g u^*)` [s].
    sufficient_covers_T_star
        Whether ``T_sufficient_s >= T_star_s``. Always true for the box
        reading: each coordinate of the farthest vertex from :math:`x_r` is at
        most :math:`|x^+_i| + |x^-_i|`, so its distance is at most
        :math:`\\lVert x^+\\rVert + \\lVert x^-\\rVert`; it can fail for a
        caller-given distance.
    distance
        :math:`\\sup|x(t_0)|_{\\mathcal B_\\epsilon(x_r)}` used.
    f_bar, g_bar, u_star
        Terms of the denominator.
    epsilon
        Prescribed bound :math:`\\epsilon`.
    how
        How the distance was obtained.
    """

    T_star_s: float
    T_sufficient_s: float
    sufficient_covers_T_star: bool
    distance: float
    f_bar: float
    g_bar: float
    u_star: float
    epsilon: float
    p: float
    how: str


def lemma1(bounds: SystemBounds, box: ConstraintBox, epsilon: float, q_star: Any = None, p: float = 2.0,
           distance: float | None = None, u_star_Nm: float | None = None) -> Lemma1Result:
    """:math:`T^*` of Lemma 1 (eq. ``ptcuel_PT_lower_bound``) and the Appendix's sufficient :math:`T`.

    .. math::

        T^* = \\sup_{x(t_0)\\in\\mathcal C_2}\\frac{|x(t_0)|_{\\mathcal S_\\epsilon(x_r)}}{\\bar f + \\bar g u^*},
        \\qquad T > \\frac{2\\max(\\lVert x^+\\rVert, \\lVert x^-\\rVert)}{\\bar f + \\bar g u^*} .

    :math:`\\mathcal C_2` is not computable in general (the paper's Remark 2).
    The computable reading used by default is the supremum over the state box
    :math:`\\mathcal X` (which contains :math:`\\mathcal C_1 \\cap \\mathcal C_2`):
    with :math:`\\mathcal S_\\epsilon(x_r) = \\mathcal B_\\epsilon(x_r)`, the
    distance of :math:`x` is :math:`\\max(0, \\lVert x - x_r\\rVert_p - \\epsilon)`,
    and its supremum over the box is at the vertex farthest from
    :math:`x_r = (q^*, 0)`. A caller can pass ``distance`` instead (for example
    the supremum over a viable set, from
    :meth:`feasibility.viable_set.ViableSet.max_distance`).

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    epsilon
        Prescribed bound :math:`\\epsilon` (Theorem 2), in the mixed state norm.
    q_star
        Reference point [rad].
    p
        Norm order of the state norm and of :math:`\\bar f`.
    distance
        Supremum of the distance to use instead of the box reading.
    u_star_Nm
        :math:`u^*` [N m]; default from the box.
    """
    pp = _check_p(p)
    eps = _positive_float("epsilon", epsilon, allow_zero=True)
    q = reference_point(box, q_star)
    us = u_star(box) if u_star_Nm is None else _positive_float("u_star", u_star_Nm)
    fg = fg_bar(bounds, box, pp)
    denom = fg.f_bar + fg.g_bar * us
    if distance is None:
        far = np.concatenate([np.maximum(box.theta_max - q, q - box.theta_min), np.maximum(box.nu_max, -box.nu_min)])
        dist = max(0.0, _pnorm(far, pp) - eps)
        how = "sup of the distance to B_eps(x_r) over the state box (vertex farthest from x_r)"
    else:
        dist = _positive_float("distance", distance, allow_zero=True)
        how = "distance given by the caller"
    x_plus = np.concatenate([box.theta_max, box.nu_max])
    x_minus = np.concatenate([box.theta_min, box.nu_min])
    T_suff = 2.0 * max(_pnorm(x_plus, pp), _pnorm(x_minus, pp)) / denom
    T_star = dist / denom
    return Lemma1Result(
        T_star_s=T_star, T_sufficient_s=T_suff, sufficient_covers_T_star=T_suff >= T_star,
        distance=dist, f_bar=fg.f_bar, g_bar=fg.g_bar, u_star=us, epsilon=eps, p=pp, how=how,
    )


def check_T(T_s: Any, lemma: Lemma1Result | None = None) -> float:
    """Validate a prescribed time [s]; with a :class:`Lemma1Result`, also :math:`T \\ge T^*`.

    Parameters
    ----------
    T_s
        Prescribed time :math:`T` [s].
    lemma
        Lemma 1's result (:func:`lemma1`); if given, :math:`T \\ge T^*` is required.

    Raises
    ------
    InputError
        If ``T_s`` is not a positive finite number.
    InfeasibleError
        If :math:`T < T^*`; the message gives :math:`T^*` and the Appendix's sufficient :math:`T`.
    """
    T = _check_T(T_s)
    if lemma is not None and T < lemma.T_star_s:
        raise InfeasibleError(
            "T", T, f"below Lemma 1's lower bound T* = {lemma.T_star_s:.6g} s (eq. ptcuel_PT_lower_bound)",
            f"choose T >= {lemma.T_star_s:.6g} s (the Appendix's sufficient choice is T > {lemma.T_sufficient_s:.6g} s)",
        )
    return T


# ---------------------------------------------------------------------------
# Theorem 1
# ---------------------------------------------------------------------------


def e_dd_bound(offset_rad: float, qdot0_norm: float, T_s: float,
               constants: "str | TBGConstants" = "derived") -> float:
    """:math:`\\frac{k_3}{T^2}\\lVert q(t_0) - q^*\\rVert + \\frac{k_4}{T}\\lVert\\dot q(t_0)\\rVert` [rad/s^2].

    The bound :math:`\\bar e_{dd}` of eq. ``ptcuel_tbg_bounds`` for one initial
    state (with :math:`\\dot q^* = 0`, so :math:`\\dot e_0 = \\dot q(t_0)`).

    Parameters
    ----------
    offset_rad
        Initial offset :math:`\\lVert q(t_0) - q^*\\rVert_2` [rad].
    qdot0_norm
        Initial speed :math:`\\lVert\\dot q(t_0)\\rVert_2` [rad/s].
    T_s
        Prescribed time :math:`T` [s].
    constants
        TBG constants, ``"derived"`` or ``"printed"`` (see :func:`feasibility.tbg.tbg_constants`).
    """
    T = _check_T(T_s)
    k = tbg_constants(constants)
    r = _positive_float("offset_rad", offset_rad, allow_zero=True)
    v = _positive_float("qdot0_norm", qdot0_norm, allow_zero=True)
    return k.k3 / T**2 * r + k.k4 / T * v


def e_dd_max_over_box(box: ConstraintBox, T_s: float, q_star: Any = None,
                      constants: "str | TBGConstants" = "derived", qdot0_zero: bool = False) -> float:
    """Maximum of :math:`\\bar e_{dd}` over the box part of the viable set [rad/s^2].

    At :math:`t_0` the CBF set :math:`\\mathcal C_4` reduces to the position
    box (see :mod:`feasibility.viable_set`), so without the norm inequality of
    eq. ``ptcuel_analytical_viable_set`` the initial states range over the
    state box, and the maximum of the convex function is at a vertex:
    :math:`\\frac{k_3}{T^2}\\lVert\\max(\\theta^+ - q^*, q^* - \\theta^-)\\rVert_2 +
    \\frac{k_4}{T}\\lVert\\max(\\nu^+, -\\nu^-)\\rVert_2` (the second term is
    dropped when ``qdot0_zero``).

    Parameters
    ----------
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    T_s
        Prescribed time :math:`T` [s].
    q_star
        Reference point :math:`q^*` [rad]; ``None`` gives the origin (see :func:`reference_point`).
    constants
        TBG constants, ``"derived"`` or ``"printed"`` (see :func:`feasibility.tbg.tbg_constants`).
    qdot0_zero
        Restrict to initial states at rest (:math:`\\dot q(t_0) = 0`).
    """
    q = reference_point(box, q_star)
    far_q = float(np.linalg.norm(np.maximum(box.theta_max - q, q - box.theta_min)))
    far_v = 0.0 if qdot0_zero else float(np.linalg.norm(np.maximum(box.nu_max, -box.nu_min)))
    return e_dd_bound(far_q, far_v, T_s, constants)


def min_control_authority(bounds: SystemBounds, eta_Nm: float, e_dd_max: float) -> float:
    """:math:`u_{\\min} = \\eta + \\bar M\\max(\\bar e_{dd})` [N m] (eq. ``ptcuel_min_control_authority``, with equality).

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    eta_Nm
        :math:`\\eta` [N m].
    e_dd_max
        :math:`\\max(\\bar e_{dd})` [rad/s^2].
    """
    return float(eta_Nm) + bounds.M_max * float(e_dd_max)


def max_disturbance(u_star_Nm: float, u_min_Nm: float) -> float:
    """:math:`\\bar d = u^* - u_{\\min}` [N m] (eq. ``ptcuel_max_disturbances``, as the Appendix derives it).

    Parameters
    ----------
    u_star_Nm
        :math:`u^*` [N m]; default from the box.
    u_min_Nm
        :math:`u_{\\min}` [N m].
    """
    return float(u_star_Nm) - float(u_min_Nm)


@dataclass(frozen=True)
class Theorem1Result:
    """Theorem 1's quantities for one prescribed time.

    Attributes
    ----------
    T_s
        Prescribed time [s].
    q_star
        Reference point [rad].
    u_star
        :math:`u^*` [N m].
    nu_plus
        :math:`\\nu_q^+` [rad/s].
    sigma
        The :math:`\\sigma` used [1/s].
    sigma_range
        The admissible range.
    eta
        :math:`\\eta` [N m].
    rhs
        :math:`(u^* - \\eta)/\\bar M` [rad/s^2], the right-hand side of eq. ``ptcuel_analytical_viable_set``.
    e_dd_max
        :math:`\\max(\\bar e_{dd})` over the viable set [rad/s^2] (eq. ``ptcuel_edd_max``).
    u_min
        :math:`u_{\\min}` [N m] (eq. ``ptcuel_min_control_authority``).
    d_bar
        :math:`\\bar d = u^* - u_{\\min}` [N m] (eq. ``ptcuel_max_disturbances``).
    constants
        TBG constants used.
    how
        How the maximum in eq. ``ptcuel_edd_max`` was evaluated.
    """

    T_s: float
    q_star: np.ndarray
    u_star: float
    nu_plus: float
    sigma: float
    sigma_range: SigmaRange
    eta: float
    rhs: float
    e_dd_max: float
    u_min: float
    d_bar: float
    constants: TBGConstants
    how: str


def _eta_check(bounds: SystemBounds, box: ConstraintBox, sigma: float, us: float) -> float:
    e = eta(bounds, box, sigma)
    if not us > e:
        nu = nu_plus(box)
        need_sigma = (us - (bounds.C_max * nu**2 + bounds.F_max * nu + bounds.G_max)) / (bounds.M_max * nu)
        raise InfeasibleError(
            "u_star", us, f"Theorem 1 needs u* > eta = {e:.6g} N m (viable set empty)",
            f"u* > {e:.6g} N m, or sigma < {need_sigma:.6g} 1/s, would make it nonempty",
        )
    return e


def theorem1(bounds: SystemBounds, box: ConstraintBox, T_s: float, *, q_star: Any = None,
             sigma: SigmaChoice = "lower", constants: "str | TBGConstants" = "derived",
             u_star_Nm: float | None = None, qdot0_zero: bool = False,
             lemma: Lemma1Result | None = None) -> Theorem1Result:
    """Theorem 1: :math:`\\sigma, \\eta`, the viable-set bound, :math:`u_{\\min}` and :math:`\\bar d`.

    .. math::

        \\max(\\bar e_{dd}) = \\max_{x(t_0)\\in\\mathcal S(T;u^*)}
        \\Big(\\frac{k_3}{T^2}\\lVert q(t_0)-q^*\\rVert + \\frac{k_4}{T}\\lVert\\dot q(t_0)\\rVert\\Big),\\quad
        u_{\\min} = \\eta + \\bar M\\max(\\bar e_{dd}),\\quad \\bar d = u^* - u_{\\min}

    (eqs. ``ptcuel_edd_max``, ``ptcuel_min_control_authority``,
    ``ptcuel_max_disturbances``). The function maximised is continuous on a
    connected set, so its maximum over :math:`\\mathcal S` is
    :math:`\\min\\big((u^*-\\eta)/\\bar M,\\ \\max_{\\text{box}}\\big)`, with the
    box maximum from :func:`e_dd_max_over_box`. Whenever the norm inequality
    of eq. ``ptcuel_analytical_viable_set`` is active somewhere in the box,
    this gives :math:`u_{\\min} = u^*` and :math:`\\bar d = 0`: the equations as
    printed leave no margin on the boundary of the set they define.

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    T_s
        Prescribed time :math:`T` [s].
    q_star
        Reference point :math:`q^*` [rad]; ``None`` gives the origin (see :func:`reference_point`).
    sigma
        ``"lower"`` (default, :math:`\\underline\\sigma`: largest viable set),
        ``"mid"`` or a number in :math:`[\\underline\\sigma, \\bar\\sigma)`.
    constants
        TBG constants, ``"derived"`` or ``"printed"`` (see :func:`feasibility.tbg.tbg_constants`).
    u_star_Nm
        :math:`u^*` [N m]; default from the box.
    qdot0_zero
        Restrict the maximum to initial states at rest (Table II's setting).
    lemma
        If given, :math:`T` is checked against Lemma 1's :math:`T^*`.

    Raises
    ------
    InfeasibleError
        If :math:`T < T^*`, the :math:`\\sigma` range is empty, or :math:`u^* \\le \\eta`.
    """
    T = check_T(T_s, lemma)
    k = tbg_constants(constants)
    q = reference_point(box, q_star)
    us = u_star(box) if u_star_Nm is None else _positive_float("u_star", u_star_Nm)
    sr = sigma_range(bounds, box, T, q, k, us)
    s = sr.pick(sigma)
    e = _eta_check(bounds, box, s, us)
    rhs = (us - e) / bounds.M_max
    box_max = e_dd_max_over_box(box, T, q, k, qdot0_zero=qdot0_zero)
    edd = min(rhs, box_max)
    u_min = min_control_authority(bounds, e, edd)
    how = ("max over S = min((u*-eta)/M_max, max over the state box"
           + (" with qdot(t0) = 0" if qdot0_zero else "") + "); "
           + ("norm inequality active: u_min = u*" if rhs <= box_max else "box limits S: norm inequality inactive"))
    return Theorem1Result(
        T_s=T, q_star=q, u_star=us, nu_plus=nu_plus(box), sigma=s, sigma_range=sr, eta=e, rhs=rhs,
        e_dd_max=edd, u_min=u_min, d_bar=max_disturbance(us, u_min), constants=k, how=how,
    )


# ---------------------------------------------------------------------------
# Theorem 2
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class UltimateBound:
    """Theorem 2's ultimate bounds.

    Attributes
    ----------
    varpi
        :math:`\\varpi`, the radius bounding :math:`\\lVert\\chi\\rVert` [rad/s].
    Kp_min, Kp_max
        Extreme diagonal entries of :math:`K_p` [1/s].
    e_bound_rad
        :math:`\\varpi/K_{p_{\\min}}` [rad] (eq. ``ptcuel_error_bounds_step_2``).
    e_dot_bound_rad_s
        :math:`\\varpi(1 + K_{p_{\\max}}/K_{p_{\\min}})` [rad/s] (eq. ``ptcuel_ultimate_rate_bound``).
    epsilon
        :math:`\\epsilon = ((\\varpi/K_{p_{\\min}})^p + (\\varpi(1 + K_{p_{\\max}}/K_{p_{\\min}}))^p)^{1/p}`.
    p
        Norm order.
    """

    varpi: float
    Kp_min: float
    Kp_max: float
    e_bound_rad: float
    e_dot_bound_rad_s: float
    epsilon: float
    p: float

    @property
    def e_bound_deg(self) -> float:
        """:math:`\\varpi/K_{p_{\\min}}` in degrees (for reports)."""
        return math.degrees(self.e_bound_rad)


def ultimate_bound(varpi: float, Kp: Sequence[float] | np.ndarray, p: float = 2.0) -> UltimateBound:
    """Prescribed bound :math:`\\epsilon` of Theorem 2 and its two parts.

    .. math::

        \\lVert e\\rVert < \\frac{\\varpi}{K_{p_{\\min}}},\\quad
        \\lVert\\dot e\\rVert < \\varpi\\Big(1 + \\frac{K_{p_{\\max}}}{K_{p_{\\min}}}\\Big),\\quad
        \\epsilon = \\Big(\\Big(\\frac{\\varpi}{K_{p_{\\min}}}\\Big)^p + \\Big(\\varpi\\Big(\\frac{K_{p_{\\max}}}{K_{p_{\\min}}}+1\\Big)\\Big)^p\\Big)^{1/p} .

    Parameters
    ----------
    varpi
        :math:`\\varpi > 0`.
    Kp
        Diagonal of :math:`K_p` (or the matrix), all entries positive.
    p
        Norm order.
    """
    w = _positive_float("varpi", varpi)
    pp = _check_p(p)
    K = np.asarray(Kp, dtype=float)
    if K.ndim == 2:
        if K.shape[0] != K.shape[1] or np.any(K - np.diag(np.diag(K))):
            raise InputError("Kp", Kp, "Theorem 2 needs a diagonal gain matrix; give its diagonal")
        K = np.diag(K)
    K = K.reshape(-1)
    if K.size == 0 or not np.all(np.isfinite(K)) or np.any(K <= 0):
        raise InputError("Kp", Kp, "the diagonal of Kp must be positive finite numbers")
    kmin, kmax = float(K.min()), float(K.max())
    a, b = w / kmin, w * (1.0 + kmax / kmin)
    return UltimateBound(varpi=w, Kp_min=kmin, Kp_max=kmax, e_bound_rad=a, e_dot_bound_rad_s=b,
                         epsilon=_pnorm(np.array([a, b]), pp), p=pp)


def gain_ratio_a(mu_bar: float, r: float, varrho: float, alpha: float) -> float:
    """:math:`a = \\max\\{\\bar\\mu/(r\\varrho + \\bar\\mu),\\ \\alpha/(r\\varrho + \\alpha)\\} < 1` (proof of Theorem 2, after eq. ``ptcuel_chi_bound``).

    Parameters
    ----------
    mu_bar
        Uncertainty bound :math:`\\bar\\mu` of eq. ``ptcuel_parameter_bounds``.
    r
        Lower bound :math:`0 < r \\le \\lambda_{\\min}(\\Pi)` of the saturation factor.
    varrho
        Gain :math:`\\varrho > 0`.
    alpha
        Constant :math:`0 < \\alpha \\le \\lVert D\\rVert^{-1}` of eq. ``ptcuel_Yupdate``.
    """
    mu = _positive_float("mu_bar", mu_bar, allow_zero=True)
    rr = _positive_float("r", r)
    if rr > 1.0:
        raise InputError("r", r, "r is a lower bound of the saturation factor, 0 < r <= 1")
    rho = _positive_float("varrho", varrho)
    al = _positive_float("alpha", alpha)
    return max(mu / (rr * rho + mu), al / (rr * rho + al))


def adaptive_gain_bound(varrho: float, a: float) -> float:
    """Upper bound :math:`\\varrho a/(1 - a)` of the adaptive gain :math:`K(t)` (Remark 6, proof of Theorem 2).

    From :math:`\\lVert\\chi\\rVert \\le a\\varpi` and
    :math:`K = \\varrho\\lVert\\chi\\rVert/(\\varpi - \\lVert\\chi\\rVert)`.

    Parameters
    ----------
    varrho
        Gain :math:`\\varrho > 0`.
    a
        Ratio :math:`a = \\lVert\\chi\\rVert_{\\max}/\\varpi \\in [0, 1)`.
    """
    rho = _positive_float("varrho", varrho)
    if isinstance(a, bool) or not isinstance(a, (Real, np.floating)) or not 0.0 <= float(a) < 1.0:
        raise InputError("a", a, "the ratio a = ||chi||/varpi must be in [0, 1)")
    return rho * float(a) / (1.0 - float(a))


# ---------------------------------------------------------------------------
# Inverse queries
# ---------------------------------------------------------------------------


def _box_radius(box: ConstraintBox, q: np.ndarray) -> float:
    return float(np.min(np.minimum(box.theta_max - q, q - box.theta_min)))


@dataclass(frozen=True)
class RadiusResult:
    """The largest ball :math:`\\lVert q - q^*\\rVert_2 \\le r` of initial positions in :math:`\\mathcal S(T;u^*)` at one speed.

    Attributes
    ----------
    T_s
        Prescribed time [s].
    qdot0_norm
        :math:`\\lVert\\dot q(t_0)\\rVert_2` [rad/s].
    radius_rad
        :math:`\\min(r_{\\text{norm}}, r_{\\text{box}})` [rad].
    norm_radius_rad
        Radius allowed by the norm inequality of eq. ``ptcuel_analytical_viable_set``:
        :math:`\\frac{T^2}{k_3}\\big(\\frac{u^*-\\eta}{\\bar M} - \\frac{k_4}{T}\\lVert\\dot q\\rVert\\big)` [rad].
    box_radius_rad
        Largest ball about :math:`q^*` inside the position box [rad].
    limited_by
        ``"norm inequality"`` or ``"position box"``.
    sigma, eta, u_star
        Values used.
    """

    T_s: float
    qdot0_norm: float
    radius_rad: float
    norm_radius_rad: float
    box_radius_rad: float
    limited_by: str
    sigma: float
    eta: float
    u_star: float

    @property
    def radius_deg(self) -> float:
        """Radius in degrees (for reports)."""
        return math.degrees(self.radius_rad)


def largest_offset(bounds: SystemBounds, box: ConstraintBox, T_s: float, *, qdot0_norm: float = 0.0,
                   q_star: Any = None, sigma: SigmaChoice = "lower", constants: "str | TBGConstants" = "derived",
                   u_star_Nm: float | None = None) -> RadiusResult:
    """Largest initial offset :math:`\\lVert q(t_0) - q^*\\rVert_2` for a given :math:`T` (Table II's radius).

    .. math::

        r = \\min\\Big(\\frac{T^2}{k_3}\\Big(\\frac{u^* - \\eta}{\\bar M} - \\frac{k_4}{T}\\lVert\\dot q(t_0)\\rVert\\Big),\\ 
        \\min_i\\min(\\theta^+_i - q^*_i,\\ q^*_i - \\theta^-_i)\\Big),

    the radius of the largest ball about :math:`q^*` whose states (at speed
    ``qdot0_norm``) all lie in :math:`\\mathcal S(T;u^*)`
    (eq. ``ptcuel_analytical_viable_set``).

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    T_s
        Prescribed time :math:`T` [s].
    qdot0_norm
        Initial speed :math:`\\lVert\\dot q(t_0)\\rVert_2` [rad/s].
    q_star
        Reference point :math:`q^*` [rad]; ``None`` gives the origin (see :func:`reference_point`).
    sigma
        ``"lower"`` (:math:`\\underline\\sigma`), ``"mid"`` or a number in :math:`[\\underline\\sigma, \\bar\\sigma)` [1/s].
    constants
        TBG constants, ``"derived"`` or ``"printed"`` (see :func:`feasibility.tbg.tbg_constants`).
    u_star_Nm
        :math:`u^*` [N m]; default from the box.

    Raises
    ------
    InfeasibleError
        If the speed alone violates the norm inequality (the message gives
        the largest viable speed), or if Theorem 1's conditions fail.
    """
    T = _check_T(T_s)
    k = tbg_constants(constants)
    q = reference_point(box, q_star)
    us = u_star(box) if u_star_Nm is None else _positive_float("u_star", u_star_Nm)
    v = _positive_float("qdot0_norm", qdot0_norm, allow_zero=True)
    sr = sigma_range(bounds, box, T, q, k, us)
    s = sr.pick(sigma)
    e = _eta_check(bounds, box, s, us)
    rhs = (us - e) / bounds.M_max
    r_norm = T**2 / k.k3 * (rhs - k.k4 / T * v)
    if r_norm < 0.0:
        raise InfeasibleError(
            "qdot0_norm", v, "the initial speed alone violates the norm inequality of eq. ptcuel_analytical_viable_set",
            f"initial speeds up to {T * rhs / k.k4:.6g} rad/s are viable at T = {T:.6g} s",
        )
    r_box = _box_radius(box, q)
    return RadiusResult(
        T_s=T, qdot0_norm=v, radius_rad=min(r_norm, r_box), norm_radius_rad=r_norm, box_radius_rad=r_box,
        limited_by="norm inequality" if r_norm <= r_box else "position box", sigma=s, eta=e, u_star=us,
    )


@dataclass(frozen=True)
class TimeResult:
    """Smallest prescribed time for a given initial offset.

    Attributes
    ----------
    offset_rad
        :math:`\\lVert q(t_0) - q^*\\rVert_2` [rad].
    qdot0_norm
        :math:`\\lVert\\dot q(t_0)\\rVert_2` [rad/s].
    T_s
        The smallest :math:`T` [s] for which the state lies in :math:`\\mathcal S(T;u^*)`.
    sigma
        :math:`\\sigma` at that :math:`T` [1/s].
    limited_by
        Which condition sets the value: ``"norm inequality"``, ``"sigma range"`` or ``"Lemma 1"``.
    how
        How it was found (closed form or root bracketing).
    """

    offset_rad: float
    qdot0_norm: float
    T_s: float
    sigma: float
    limited_by: str
    how: str


def smallest_T(bounds: SystemBounds, box: ConstraintBox, offset_rad: float, *, qdot0_norm: float = 0.0,
               q_star: Any = None, sigma: SigmaChoice = "lower", constants: "str | TBGConstants" = "derived",
               u_star_Nm: float | None = None, lemma: Lemma1Result | None = None,
               T_max_s: float = 1.0e6) -> TimeResult:
    """Smallest :math:`T` with :math:`\\frac{k_3}{T^2}r + \\frac{k_4}{T}v \\le (u^* - \\eta)/\\bar M` and a nonempty :math:`\\sigma` range.

    With ``sigma="lower"``, :math:`\\sigma = \\underline\\sigma(T)` decreases with
    :math:`T`, so the left side minus the right side decreases with
    :math:`T` and the smallest :math:`T` is found by bracketing a root
    (:func:`scipy.optimize.brentq`, relative tolerance 1e-12). With a fixed
    numeric :math:`\\sigma` the inequality is a quadratic in :math:`1/T`:
    :math:`T \\ge 2k_3 r/(-k_4 v + \\sqrt{k_4^2 v^2 + 4k_3 r c})`, with
    :math:`c = (u^* - \\eta)/\\bar M`, and :math:`\\sigma \\ge \\underline\\sigma(T)` adds
    :math:`T \\ge k_2\\Delta_\\infty/(\\sigma\\Theta/2 - V_\\infty)`. ``"mid"`` is not
    offered here (the midpoint moves with :math:`T`).

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    offset_rad
        Initial offset :math:`\\lVert q(t_0) - q^*\\rVert_2` [rad].
    qdot0_norm
        Initial speed :math:`\\lVert\\dot q(t_0)\\rVert_2` [rad/s].
    q_star
        Reference point :math:`q^*` [rad]; ``None`` gives the origin (see :func:`reference_point`).
    sigma
        ``"lower"`` (:math:`\\underline\\sigma`), ``"mid"`` or a number in :math:`[\\underline\\sigma, \\bar\\sigma)` [1/s].
    constants
        TBG constants, ``"derived"`` or ``"printed"`` (see :func:`feasibility.tbg.tbg_constants`).
    u_star_Nm
        :math:`u^*` [N m]; default from the box.
    lemma
        Lemma 1's result (:func:`lemma1`); if given, :math:`T \\ge T^*` is required.
    T_max_s
        Longest prescribed time searched [s].

    Raises
    ------
    InfeasibleError
        If the offset exceeds the position box (no :math:`T` helps), or no
        :math:`T` satisfies the conditions (the message gives the smallest
        :math:`u^*` that would).
    """
    k = tbg_constants(constants)
    q = reference_point(box, q_star)
    us = u_star(box) if u_star_Nm is None else _positive_float("u_star", u_star_Nm)
    r = _positive_float("offset_rad", offset_rad, allow_zero=True)
    v = _positive_float("qdot0_norm", qdot0_norm, allow_zero=True)
    r_box = _box_radius(box, q)
    if r > r_box:
        raise InfeasibleError("offset_rad", r, f"exceeds the largest ball in the position box ({r_box:.6g} rad)",
                              f"offsets up to {r_box:.6g} rad can be made viable by a larger T")
    nu = nu_plus(box)
    theta = theta_span_inf(box)
    base = bounds.C_max * nu**2 + bounds.F_max * nu + bounds.G_max
    delta, v_inf = _inf_offset(box, q), _inf_speed(box)
    T_floor = 0.0 if lemma is None else lemma.T_star_s
    if isinstance(sigma, str) and sigma == "lower":
        s_inf = 2.0 * max(nu, v_inf) / theta
        sbar = (us - base) / (bounds.M_max * nu)
        if not s_inf < sbar:
            raise InfeasibleError(
                "u_star", us, "no prescribed time makes the state viable: sigma_lower >= sigma_upper even as T grows",
                f"u* > {base + s_inf * bounds.M_max * nu:.6g} N m would",
            )

        def gap(T: float) -> float:
            s = 2.0 * max(nu, k.k2 * delta / T + v_inf) / theta
            return k.k3 * r / T**2 + k.k4 * v / T - (us - base - s * bounds.M_max * nu) / bounds.M_max

        # sigma_lower(T) < sigma_upper  <=>  k2 delta / T + v_inf < sigma_upper theta / 2
        T_sig = k.k2 * delta / (sbar * theta / 2.0 - v_inf)
        lo, hi = 1e-9, 1.0
        while gap(hi) > 0.0 and hi < T_max_s:
            hi *= 2.0
        if gap(hi) > 0.0:
            raise InfeasibleError("offset_rad", r, f"no prescribed time up to {T_max_s:g} s makes it viable",
                                  "reduce the offset or raise u*")
        if gap(lo) <= 0.0:
            T_norm = 0.0
        else:
            T_norm = brentq(gap, lo, hi, rtol=1e-12, xtol=1e-15)
        candidates = {"norm inequality": T_norm, "sigma range": T_sig, "Lemma 1": T_floor}
        limited_by = max(candidates, key=candidates.get)
        T_res = candidates[limited_by]
        # at T = 0 (a zero offset and speed with nothing else binding) report the large-T limit of sigma_lower
        s_res = 2.0 * max(nu, k.k2 * delta / T_res + v_inf) / theta if T_res > 0 else s_inf
        return TimeResult(offset_rad=r, qdot0_norm=v, T_s=T_res, sigma=s_res, limited_by=limited_by,
                          how="sigma = sigma_lower(T); root of the norm inequality by brentq")
    if isinstance(sigma, str):
        raise InputError("sigma", sigma, 'use "lower" or a number [1/s] for the smallest-T query')
    s = _positive_float("sigma", sigma)
    c = (us - base - s * bounds.M_max * nu) / bounds.M_max
    sbar = (us - base) / (bounds.M_max * nu)
    if c <= 0.0 or s >= sbar:
        raise InfeasibleError("sigma", s, f"u* <= eta for sigma = {s:.6g} 1/s (sigma_upper = {sbar:.6g})",
                              f"choose sigma < {sbar:.6g} 1/s or u* > {base + s * bounds.M_max * nu:.6g} N m")
    if not 2.0 * nu / theta <= s or not s * theta / 2.0 > v_inf:
        raise InfeasibleError("sigma", s, "below sigma_lower(T) for every T",
                              f"choose sigma > {2.0 * max(nu, v_inf) / theta:.6g} 1/s")
    a, b = k.k3 * r, k.k4 * v
    T_norm = 0.0 if a == 0.0 and b == 0.0 else 2.0 * a / (-b + math.sqrt(b * b + 4.0 * a * c)) if a > 0 else b / c
    T_sig = k.k2 * delta / (s * theta / 2.0 - v_inf)
    candidates = {"norm inequality": T_norm, "sigma range": T_sig, "Lemma 1": T_floor}
    limited_by = max(candidates, key=candidates.get)
    return TimeResult(offset_rad=r, qdot0_norm=v, T_s=candidates[limited_by], sigma=s, limited_by=limited_by,
                      how="fixed sigma; closed form (quadratic in 1/T)")


@dataclass(frozen=True)
class Curve:
    """A sampled relation between two quantities (for tables and plots).

    Attributes
    ----------
    x, y
        Samples (read-only arrays).
    x_name, y_name
        Quantity names with units, e.g. ``"radius_rad"``, ``"T_s"``.
    how
        How each point was computed.
    """

    x: np.ndarray
    y: np.ndarray
    x_name: str
    y_name: str
    how: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", _readonly(self.x))
        object.__setattr__(self, "y", _readonly(self.y))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary ``{x_name: [...], y_name: [...], "how": ...}``."""
        return {self.x_name: [float(v) for v in self.x], self.y_name: [float(v) for v in self.y], "how": self.how}


def T_vs_radius(bounds: SystemBounds, box: ConstraintBox, radii_rad: Sequence[float] | np.ndarray, **kwargs: Any) -> Curve:
    """Smallest :math:`T` [s] for each initial offset [rad] (``kwargs`` as in :func:`smallest_T`).

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    radii_rad
        Initial offsets [rad].
    kwargs
        Passed to :func:`smallest_T`.
    """
    radii = np.asarray(radii_rad, dtype=float).reshape(-1)
    Ts = [smallest_T(bounds, box, float(r), **kwargs).T_s for r in radii]
    return Curve(radii, Ts, "radius_rad", "T_s", "smallest_T for each radius")


def u_star_vs_radius(bounds: SystemBounds, box: ConstraintBox, T_s: float, radii_rad: Sequence[float] | np.ndarray,
                     *, qdot0_norm: float = 0.0, q_star: Any = None, constants: "str | TBGConstants" = "derived") -> Curve:
    """Smallest :math:`u^*` [N m] that makes each offset [rad] viable at a given :math:`T`.

    .. math::

        u^* \\ge \\eta(\\underline\\sigma) + \\bar M\\Big(\\frac{k_3}{T^2}r + \\frac{k_4}{T}\\lVert\\dot q(t_0)\\rVert\\Big),

    which is :math:`u_{\\min}` of eq. ``ptcuel_min_control_authority`` for the ball of
    radius :math:`r`; :math:`\\underline\\sigma` does not depend on :math:`u^*`,
    and the value exceeds :math:`\\eta`, so the :math:`\\sigma` range is then nonempty.

    Parameters
    ----------
    bounds
        System bounds (:class:`SystemBounds`).
    box
        Constraint box (:class:`~feasibility.box.ConstraintBox`).
    T_s
        Prescribed time :math:`T` [s].
    radii_rad
        Initial offsets [rad].
    qdot0_norm
        Initial speed :math:`\\lVert\\dot q(t_0)\\rVert_2` [rad/s].
    q_star
        Reference point :math:`q^*` [rad]; ``None`` gives the origin (see :func:`reference_point`).
    constants
        TBG constants, ``"derived"`` or ``"printed"`` (see :func:`feasibility.tbg.tbg_constants`).

    Raises
    ------
    InfeasibleError
        If a radius exceeds the largest ball in the position box.
    """
    T = _check_T(T_s)
    k = tbg_constants(constants)
    q = reference_point(box, q_star)
    r_box = _box_radius(box, q)
    radii = np.asarray(radii_rad, dtype=float).reshape(-1)
    if np.any(radii > r_box) or np.any(radii < 0) or not np.all(np.isfinite(radii)):
        bad = float(radii[np.argmax(~np.isfinite(radii) | (radii > r_box) | (radii < 0))])
        raise InfeasibleError("radius_rad", bad, f"outside [0, {r_box:.6g}] rad (largest ball in the position box)",
                              "no u* makes it viable; use radii within the box")
    s = sigma_lower(box, T, q, k)
    e = eta(bounds, box, s)
    us = [e + bounds.M_max * e_dd_bound(float(r), qdot0_norm, T, k) for r in radii]
    return Curve(radii, us, "radius_rad", "u_star_Nm", "u* = eta(sigma_lower) + M_max * e_dd(r) at fixed T")
