"""Interval evaluation of casadi SX Functions with outward rounding.

An interval :math:`[x] = [\\underline x, \\overline x]` encloses every real
number between its ends. Evaluating the instruction list of a casadi SX
Function with interval operations gives, for every output, an interval that
contains the exact real value of that output for every input point inside the
input intervals (the *inclusion property*).

Rounding is outward by construction: the four basic operations and the square
root are correctly rounded in IEEE 754 double precision, so their float result
is within half a unit in the last place (ulp) of the exact value, and each
computed end is moved one float further out (:func:`numpy.nextafter`), which
contains the exact value. Sine and cosine are not correctly rounded by the C
library, so their values at the interval ends come from Arb ball arithmetic
(python-flint), which returns a ball guaranteed to contain the exact value;
the extrema inside the interval are found by a range test that errs on the
wide side.

Everything is vectorised: an interval array is a pair ``(lo, hi)`` of numpy
arrays of one shape, and one pass over the instruction list evaluates many
boxes at once.

Besides values, :meth:`IntervalFunction.jet` evaluates first-order
forward-mode derivatives in interval arithmetic: for each output an interval
enclosure of the value and of its gradient with respect to chosen input
entries over the whole box. That is what a centred (mean-value) form needs,

.. math::

    f(x) \\in f(c) + \\sum_i [\\partial_i f]([x])\\,([x_i] - c_i)
    \\quad\\text{for all } x \\in [x].
"""

from __future__ import annotations

import functools
import itertools
import logging
import math
from dataclasses import dataclass
from typing import Sequence

import casadi as ca
import flint
import numpy as np

__all__ = [
    "Interval",
    "IntervalFunction",
    "AffineForm",
    "TrigPolynomial",
    "trig_degrees",
    "sin_cos",
    "UnsupportedOperation",
    "add",
    "sub",
    "mul",
    "div",
    "neg",
    "sqr",
    "sqrt",
    "sin",
    "cos",
    "scale",
    "hull",
    "mag",
    "from_point",
    "down",
    "up",
]

log = logging.getLogger(__name__)

Pair = tuple[np.ndarray, np.ndarray]

_TWO_PI = 2.0 * math.pi


class UnsupportedOperation(NotImplementedError):
    """A casadi operation the interval evaluator has no enclosure for.

    Parameters
    ----------
    op
        casadi operation name (``"OP_TANH"``, ...).
    function
        Name of the casadi Function that holds it.
    """

    def __init__(self, op: str, function: str) -> None:
        super().__init__(
            f"operation {op} in casadi Function {function!r} has no interval enclosure here; "
            "supported: +, -, *, /, neg, sq, twice, sqrt, sin, cos, fabs, inv"
        )
        self.op = op
        self.function = function


# --- rounding ---------------------------------------------------------------------------
def down(x: np.ndarray) -> np.ndarray:
    """The next float below ``x`` (one ulp outward for a lower end).

    Parameters
    ----------
    x
        Floats.
    """
    return np.nextafter(x, -np.inf)


def up(x: np.ndarray) -> np.ndarray:
    """The next float above ``x`` (one ulp outward for an upper end).

    Parameters
    ----------
    x
        Floats.
    """
    return np.nextafter(x, np.inf)


def from_point(x: np.ndarray | float) -> Pair:
    """The degenerate interval ``[x, x]`` of float values (exact: no rounding).

    Parameters
    ----------
    x
        Floats.
    """
    arr = np.asarray(x, dtype=float)
    return arr, arr


def hull(a: Pair, b: Pair) -> Pair:
    """Smallest interval holding both.

    Parameters
    ----------
    a, b
        ``(lo, hi)`` pairs of arrays (broadcast together).
    """
    return np.minimum(a[0], b[0]), np.maximum(a[1], b[1])


def mag(a: Pair) -> np.ndarray:
    """Magnitude :math:`\\max(|\\underline a|, |\\overline a|)`.

    Parameters
    ----------
    a
        ``(lo, hi)`` pair of arrays.
    """
    return np.maximum(np.abs(a[0]), np.abs(a[1]))


# --- arithmetic -----------------------------------------------------------------------------
def add(a: Pair, b: Pair) -> Pair:
    """:math:`[a] + [b]`, rounded outward.

    Parameters
    ----------
    a, b
        ``(lo, hi)`` pairs of arrays (broadcast together).
    """
    return down(a[0] + b[0]), up(a[1] + b[1])


def sub(a: Pair, b: Pair) -> Pair:
    """:math:`[a] - [b]`, rounded outward.

    Parameters
    ----------
    a, b
        ``(lo, hi)`` pairs of arrays (broadcast together).
    """
    return down(a[0] - b[1]), up(a[1] - b[0])


def neg(a: Pair) -> Pair:
    """:math:`-[a]` (exact).

    Parameters
    ----------
    a
        ``(lo, hi)`` pair of arrays.
    """
    return -a[1], -a[0]


def scale(c: float, a: Pair) -> Pair:
    """:math:`c\\,[a]` for a float constant ``c``, rounded outward.

    Parameters
    ----------
    c
        Float factor (exact).
    a
        ``(lo, hi)`` pair of arrays.
    """
    if c >= 0.0:
        return down(c * a[0]), up(c * a[1])
    return down(c * a[1]), up(c * a[0])


def mul(a: Pair, b: Pair) -> Pair:
    """:math:`[a][b]`: extreme of the four end products, rounded outward.

    Parameters
    ----------
    a, b
        ``(lo, hi)`` pairs of arrays (broadcast together).
    """
    p1, p2, p3, p4 = a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    # 0 * inf gives nan; an unbounded factor makes the product unbounded
    if np.isnan(lo).any() or np.isnan(hi).any():
        lo = np.where(np.isnan(lo), -np.inf, lo)
        hi = np.where(np.isnan(hi), np.inf, hi)
    return down(lo), up(hi)


def div(a: Pair, b: Pair) -> Pair:
    """:math:`[a]/[b]`; the whole real line where :math:`0 \\in [b]`.

    Parameters
    ----------
    a, b
        ``(lo, hi)`` pairs of arrays (broadcast together).
    """
    zero = (b[0] <= 0.0) & (b[1] >= 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        q1, q2, q3, q4 = a[0] / b[0], a[0] / b[1], a[1] / b[0], a[1] / b[1]
    lo = np.minimum(np.minimum(q1, q2), np.minimum(q3, q4))
    hi = np.maximum(np.maximum(q1, q2), np.maximum(q3, q4))
    lo = np.where(zero | np.isnan(lo), -np.inf, down(lo))
    hi = np.where(zero | np.isnan(hi), np.inf, up(hi))
    return lo, hi


def sqr(a: Pair) -> Pair:
    """:math:`[a]^2` (tight: :math:`[0, \\cdot]` when :math:`0 \\in [a]`), rounded outward.

    Parameters
    ----------
    a
        ``(lo, hi)`` pair of arrays.
    """
    l2, h2 = a[0] * a[0], a[1] * a[1]
    lo = np.where(a[0] >= 0.0, l2, np.where(a[1] <= 0.0, h2, 0.0))
    hi = np.maximum(l2, h2)
    return np.maximum(down(lo), 0.0), up(hi)


def sqrt(a: Pair) -> Pair:
    """:math:`\\sqrt{[a]}` over the non-negative part of ``[a]``; ``nan`` if all of it is negative.

    Parameters
    ----------
    a
        ``(lo, hi)`` pair of arrays.
    """
    lo = np.maximum(a[0], 0.0)
    with np.errstate(invalid="ignore"):
        hi = np.where(a[1] < 0.0, np.nan, a[1])
        return np.maximum(down(np.sqrt(lo)), 0.0), up(np.sqrt(hi))


def inv(a: Pair) -> Pair:
    """:math:`1/[a]`.

    Parameters
    ----------
    a
        ``(lo, hi)`` pair of arrays.
    """
    one = np.ones_like(a[0])
    return div((one, one), a)


def fabs(a: Pair) -> Pair:
    """:math:`|[a]|` (exact).

    Parameters
    ----------
    a
        ``(lo, hi)`` pair of arrays.
    """
    lo = np.where(a[0] >= 0.0, a[0], np.where(a[1] <= 0.0, -a[1], 0.0))
    return lo, mag(a)


# --- sine and cosine ---------------------------------------------------------------------------
# Arb balls at the interval ends, cached by float value: the boxes of a
# branch and bound share their ends on a dyadic grid, so most look-ups hit.
_TRIG_CACHE: dict[float, tuple[float, float, float, float]] = {}
_TRIG_CACHE_MAX = 2_000_000


def _ball_to_floats(b: flint.arb) -> tuple[float, float]:
    """Float ends that contain the ball ``b``.

    ``float(mid)`` is within half an ulp of the exact midpoint and
    ``float(rad)`` is at least half the exact radius, so
    ``mid -/+ (2 rad + 4 ulp)`` (itself rounded by at most one ulp) contains
    the ball.
    """
    m = float(b.mid())
    r = float(b.rad())
    slack = 2.0 * r + 4.0 * float(np.spacing(abs(m))) + 5e-324
    return max(m - slack, -1.0), min(m + slack, 1.0)


def _trig_ends(x: float) -> tuple[float, float, float, float]:
    hit = _TRIG_CACHE.get(x)
    if hit is None:
        s, c = flint.arb(x).sin_cos()
        hit = (*_ball_to_floats(s), *_ball_to_floats(c))
        if len(_TRIG_CACHE) >= _TRIG_CACHE_MAX:
            _TRIG_CACHE.clear()
        _TRIG_CACHE[x] = hit
    return hit


def _trig_table(values: np.ndarray) -> np.ndarray:
    """``(..., 4)`` array of rigorous ``[sin lo, sin hi, cos lo, cos hi]`` at float ``values``."""
    flat = values.reshape(-1)
    uniq, inverse = np.unique(flat, return_inverse=True)
    table = np.empty((uniq.size, 4))
    for i, x in enumerate(uniq.tolist()):
        if math.isfinite(x):
            table[i] = _trig_ends(x)
        else:
            table[i] = (-1.0, 1.0, -1.0, 1.0)
    return table[inverse].reshape(values.shape + (4,))


def _contains_phase(lo: np.ndarray, hi: np.ndarray, phase: float) -> np.ndarray:
    """Whether ``[lo, hi]`` may contain a point ``phase + 2 k pi`` (errs towards True).

    The shift ``tau`` exceeds the float error of the test, so a point that is
    inside is never reported outside.
    """
    tau = 1e-12 * (1.0 + np.maximum(np.abs(lo), np.abs(hi)))
    with np.errstate(invalid="ignore"):
        k = np.ceil((lo - tau - phase) / _TWO_PI)
        return (phase + _TWO_PI * k <= hi + tau) | ~np.isfinite(lo) | ~np.isfinite(hi)


def sin_cos(a: Pair) -> tuple[Pair, Pair]:
    """Enclosures of :math:`\\sin[a]` and :math:`\\cos[a]` together.

    The end values come from Arb balls; a maximum (minimum) of the function
    inside the interval sets the upper (lower) end to 1 (-1).

    Parameters
    ----------
    a
        ``(lo, hi)`` pair of arrays.
    """
    lo, hi = np.asarray(a[0], dtype=float), np.asarray(a[1], dtype=float)
    tl, th = _trig_table(lo), _trig_table(hi)
    s_lo = np.minimum(tl[..., 0], th[..., 0])
    s_hi = np.maximum(tl[..., 1], th[..., 1])
    c_lo = np.minimum(tl[..., 2], th[..., 2])
    c_hi = np.maximum(tl[..., 3], th[..., 3])
    wide = ~(hi - lo < _TWO_PI)
    s_hi = np.where(_contains_phase(lo, hi, 0.5 * math.pi) | wide, 1.0, s_hi)
    s_lo = np.where(_contains_phase(lo, hi, -0.5 * math.pi) | wide, -1.0, s_lo)
    c_hi = np.where(_contains_phase(lo, hi, 0.0) | wide, 1.0, c_hi)
    c_lo = np.where(_contains_phase(lo, hi, math.pi) | wide, -1.0, c_lo)
    return (s_lo, s_hi), (c_lo, c_hi)


def sin(a: Pair) -> Pair:
    """:math:`\\sin[a]`, rigorous (Arb end values, range test for the extrema).

    Parameters
    ----------
    a
        ``(lo, hi)`` pair of arrays.
    """
    return sin_cos(a)[0]


def cos(a: Pair) -> Pair:
    """:math:`\\cos[a]`, rigorous (Arb end values, range test for the extrema).

    Parameters
    ----------
    a
        ``(lo, hi)`` pair of arrays.
    """
    return sin_cos(a)[1]


# --- a small value class for readable code and tests -----------------------------------
@dataclass(frozen=True)
class Interval:
    """An array of intervals ``[lo, hi]`` (read-only arrays of one shape).

    Arithmetic operators and :meth:`sin`, :meth:`cos`, :meth:`sqrt` round
    outward, so the result contains every exact result for operands inside
    the operand intervals.

    Parameters
    ----------
    lo, hi
        Lower and upper ends (broadcast to one shape; ``lo <= hi``).
    """

    lo: np.ndarray
    hi: np.ndarray

    def __post_init__(self) -> None:
        lo = np.array(self.lo, dtype=float)
        hi = np.array(self.hi, dtype=float)
        lo, hi = np.broadcast_arrays(lo, hi)
        lo, hi = lo.copy(), hi.copy()
        if np.any(lo > hi):
            raise ValueError(f"interval with lo > hi: lo={lo}, hi={hi}; give lo <= hi")
        lo.setflags(write=False)
        hi.setflags(write=False)
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @classmethod
    def point(cls, x: np.ndarray | float) -> "Interval":
        """The degenerate interval ``[x, x]``.

        Parameters
        ----------
        x
            Floats.
        """
        return cls(x, x)

    @property
    def pair(self) -> Pair:
        """``(lo, hi)`` for the functional interface."""
        return self.lo, self.hi

    @property
    def mid(self) -> np.ndarray:
        """Midpoint (rounded to nearest)."""
        return 0.5 * (self.lo + self.hi)

    @property
    def width(self) -> np.ndarray:
        """``hi - lo`` (rounded to nearest)."""
        return self.hi - self.lo

    def contains(self, x: np.ndarray | float) -> np.ndarray:
        """Elementwise ``lo <= x <= hi``.

        Parameters
        ----------
        x
            Values to test.
        """
        return (self.lo <= x) & (x <= self.hi)

    @staticmethod
    def _as_pair(x: "Interval | float | np.ndarray") -> Pair:
        return x.pair if isinstance(x, Interval) else from_point(x)

    def __add__(self, other: "Interval | float") -> "Interval":
        return Interval(*add(self.pair, self._as_pair(other)))

    __radd__ = __add__

    def __sub__(self, other: "Interval | float") -> "Interval":
        return Interval(*sub(self.pair, self._as_pair(other)))

    def __rsub__(self, other: "Interval | float") -> "Interval":
        return Interval(*sub(self._as_pair(other), self.pair))

    def __mul__(self, other: "Interval | float") -> "Interval":
        return Interval(*mul(self.pair, self._as_pair(other)))

    __rmul__ = __mul__

    def __truediv__(self, other: "Interval | float") -> "Interval":
        return Interval(*div(self.pair, self._as_pair(other)))

    def __rtruediv__(self, other: "Interval | float") -> "Interval":
        return Interval(*div(self._as_pair(other), self.pair))

    def __neg__(self) -> "Interval":
        return Interval(*neg(self.pair))

    def sqr(self) -> "Interval":
        """Square."""
        return Interval(*sqr(self.pair))

    def sqrt(self) -> "Interval":
        """Square root."""
        return Interval(*sqrt(self.pair))

    def sin(self) -> "Interval":
        """Sine."""
        return Interval(*sin(self.pair))

    def cos(self) -> "Interval":
        """Cosine."""
        return Interval(*cos(self.pair))


# --- casadi instruction lists --------------------------------------------------------------
def _op_names() -> dict[int, str]:
    return {getattr(ca, name): name for name in dir(ca) if name.startswith("OP_")}


_OPS = _op_names()
_BINARY = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_DIV}
_UNARY = {ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_SQRT, ca.OP_SIN, ca.OP_COS, ca.OP_FABS, ca.OP_INV}
_SUPPORTED = _BINARY | _UNARY | {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}


class IntervalFunction:
    """Interval evaluation of a casadi SX Function.

    Parameters
    ----------
    function
        A casadi Function with an SX instruction list (``Function.is_a("SXFunction")``).

    Raises
    ------
    UnsupportedOperation
        If the graph holds an operation with no interval enclosure here.
    TypeError
        If ``function`` is not an SX Function.

    Notes
    -----
    Inputs are given per Function input as ``(lo, hi)`` arrays of shape
    ``(N, nnz_in)`` (``N`` boxes); outputs come back per Function output as
    ``(lo, hi)`` of shape ``(N, nnz_out)`` in column-major nonzero order.
    """

    def __init__(self, function: ca.Function) -> None:
        if not isinstance(function, ca.Function) or not function.is_a("SXFunction"):
            raise TypeError(f"function must be a casadi SX Function, got {function!r}; build it from SX expressions")
        self.function = function
        self.name = function.name()
        prog = []
        for k in range(function.n_instructions()):
            op = function.instruction_id(k)
            if op not in _SUPPORTED:
                raise UnsupportedOperation(_OPS.get(op, str(op)), self.name)
            args = tuple(function.instruction_input(k))
            res = tuple(function.instruction_output(k))
            const = float(function.instruction_constant(k)) if op == ca.OP_CONST else 0.0
            prog.append((op, args, res, const))
        self._prog = prog
        self.sz_w = function.sz_w()
        self.n_in = function.n_in()
        self.n_out = function.n_out()
        self.nnz_in = [function.nnz_in(i) for i in range(self.n_in)]
        self.nnz_out = [function.nnz_out(i) for i in range(self.n_out)]

    # -- values -------------------------------------------------------------------------------
    def __call__(self, *inputs: Pair) -> list[Pair]:
        """Enclosures of the outputs for inputs anywhere in the input intervals.

        Parameters
        ----------
        *inputs
            One ``(lo, hi)`` pair of shape ``(N, nnz_in)`` per Function input.
        """
        if len(inputs) != self.n_in:
            raise ValueError(f"{self.name}: expected {self.n_in} inputs, got {len(inputs)}")
        ins = [(np.atleast_2d(np.asarray(lo, float)), np.atleast_2d(np.asarray(hi, float))) for lo, hi in inputs]
        N = max(x[0].shape[0] for x in ins)
        outs = [(np.empty((N, m)), np.empty((N, m))) for m in self.nnz_out]
        w: list = [None] * self.sz_w
        trig: dict[int, tuple[Pair, Pair]] = {}
        for op, args, res, const in self._prog:
            if op == ca.OP_CONST:
                w[res[0]] = const
            elif op == ca.OP_INPUT:
                lo, hi = ins[args[0]]
                w[res[0]] = (np.broadcast_to(lo[:, args[1]], (N,)), np.broadcast_to(hi[:, args[1]], (N,)))
            elif op == ca.OP_OUTPUT:
                x = w[args[0]]
                lo_out, hi_out = outs[res[0]]
                if isinstance(x, float):
                    lo_out[:, res[1]] = x
                    hi_out[:, res[1]] = x
                else:
                    lo_out[:, res[1]], hi_out[:, res[1]] = x
            else:
                w[res[0]] = self._apply(op, [w[a] for a in args], args, trig)
        return outs

    @staticmethod
    def _apply(op: int, xs: list, args: tuple, trig: dict) -> "Pair | float":
        if all(isinstance(x, float) for x in xs):
            # constant folding in interval arithmetic keeps rigour
            xs = [from_point(x) for x in xs]
        a = xs[0]
        if op == ca.OP_ADD:
            b = xs[1]
            if isinstance(a, float):
                a, b = b, a
            if isinstance(b, float):
                return down(a[0] + b), up(a[1] + b)
            return add(a, b)
        if op == ca.OP_SUB:
            b = xs[1]
            if isinstance(a, float):
                return down(a - b[1]), up(a - b[0])
            if isinstance(b, float):
                return down(a[0] - b), up(a[1] - b)
            return sub(a, b)
        if op == ca.OP_MUL:
            b = xs[1]
            if isinstance(a, float):
                return scale(a, b)
            if isinstance(b, float):
                return scale(b, a)
            return mul(a, b)
        if op == ca.OP_DIV:
            b = xs[1]
            return div(from_point(a) if isinstance(a, float) else a, from_point(b) if isinstance(b, float) else b)
        if op == ca.OP_NEG:
            return neg(a)
        if op == ca.OP_TWICE:
            return 2.0 * a[0], 2.0 * a[1]  # exact unless overflow, which gives inf
        if op == ca.OP_SQ:
            return sqr(a)
        if op == ca.OP_SQRT:
            return sqrt(a)
        if op in (ca.OP_SIN, ca.OP_COS):
            key = args[0]
            sc = trig.get(key)
            if sc is None or sc[2] is not a:
                s, c = sin_cos(a)
                sc = (s, c, a)
                trig[key] = sc
            return sc[0] if op == ca.OP_SIN else sc[1]
        if op == ca.OP_FABS:
            return fabs(a)
        if op == ca.OP_INV:
            return inv(a)
        raise UnsupportedOperation(_OPS.get(op, str(op)), "?")  # pragma: no cover

    # -- first-order Taylor models -----------------------------------------------------------
    def affine(self, centre: Sequence[np.ndarray], radius: Sequence[np.ndarray],
               active: Sequence[tuple[int, int]]) -> list[AffineForm]:
        """First-order Taylor models of the outputs over boxes.

        Parameters
        ----------
        centre, radius
            Per Function input, arrays of shape ``(N, nnz_in)`` (or ``(1,
            nnz_in)`` to broadcast): the box is ``centre -/+ radius``. Centres
            are exact floats; radii are upper bounds.
        active
            The input entries ``(input index, nonzero index)`` that become the
            variables of the model (gradient columns, in this order). Other
            inputs enter through their interval only (their radius goes into the
            error term).

        Returns
        -------
        list of AffineForm
            One per output: for every input point in the box
            :math:`f \\in c + \\sum_j g_j (x_j - x_{c,j}) \\pm e`.

        Notes
        -----
        Products and squares add the product of the operand spreads
        :math:`\\rho_a \\rho_b` to the error, sine and cosine add
        :math:`\\rho^2/2` (a bound of the Lagrange remainder), and each rounded
        operation adds :math:`2^{-53}` times the magnitudes involved; every error
        sum is scaled by :data:`SAFE` to cover its own rounding. Division, square
        root and the rest pass through interval arithmetic and keep no linear
        part.
        """
        return _affine(self, centre, radius, active)

    # -- first-order jets ----------------------------------------------------------------------
    def jet(self, inputs: Sequence[Pair], active: Sequence[tuple[int, int]]) -> tuple[list[Pair], list[Pair]]:
        """Enclosures of the outputs and of their gradients over the input box.

        Parameters
        ----------
        inputs
            ``(lo, hi)`` arrays of shape ``(N, nnz_in)`` per Function input.
        active
            The input entries to differentiate by, as ``(input index, nonzero
            index)``; entry ``j`` of ``active`` is gradient column ``j``.

        Returns
        -------
        values, gradients
            Per output: value enclosure ``(lo, hi)`` of shape ``(N, nnz_out)``
            and gradient enclosure of shape ``(N, nnz_out, len(active))``:
            for every point of the box the exact partial derivative lies in it.
        """
        ins = [(np.atleast_2d(np.asarray(lo, float)), np.atleast_2d(np.asarray(hi, float))) for lo, hi in inputs]
        N = max(x[0].shape[0] for x in ins)
        d = len(active)
        seed = {key: j for j, key in enumerate(active)}
        vals = [(np.empty((N, m)), np.empty((N, m))) for m in self.nnz_out]
        grads = [(np.zeros((N, m, d)), np.zeros((N, m, d))) for m in self.nnz_out]
        w: list = [None] * self.sz_w  # entries: float constant, or (value pair, grad pair | None)
        for op, args, res, const in self._prog:
            if op == ca.OP_CONST:
                w[res[0]] = const
            elif op == ca.OP_INPUT:
                lo, hi = ins[args[0]]
                v = (np.broadcast_to(lo[:, args[1]], (N,)), np.broadcast_to(hi[:, args[1]], (N,)))
                j = seed.get((args[0], args[1]))
                g = None
                if j is not None:
                    e = np.zeros((N, d))
                    e[:, j] = 1.0
                    g = (e, e)
                w[res[0]] = (v, g)
            elif op == ca.OP_OUTPUT:
                x = w[args[0]]
                vl, vh = vals[res[0]]
                gl, gh = grads[res[0]]
                if isinstance(x, float):
                    vl[:, res[1]] = x
                    vh[:, res[1]] = x
                else:
                    (vl[:, res[1]], vh[:, res[1]]) = x[0]
                    if x[1] is not None:
                        gl[:, res[1], :], gh[:, res[1], :] = x[1]
            else:
                w[res[0]] = self._apply_jet(op, [w[a] for a in args])
        return vals, grads

    @staticmethod
    def _apply_jet(op: int, xs: list):
        if all(isinstance(x, float) for x in xs):
            v = IntervalFunction._apply(op, xs, (), {})
            return (v if not isinstance(v, float) else from_point(v)), None
        xs = [(from_point(x), None) if isinstance(x, float) else x for x in xs]
        (a, ga) = xs[0]

        def col(p: Pair) -> Pair:
            return np.asarray(p[0])[..., None], np.asarray(p[1])[..., None]

        if op in (ca.OP_ADD, ca.OP_SUB):
            (b, gb) = xs[1]
            v = add(a, b) if op == ca.OP_ADD else sub(a, b)
            if gb is None:
                return v, ga
            gb2 = gb if op == ca.OP_ADD else neg(gb)
            return v, gb2 if ga is None else (add(ga, gb) if op == ca.OP_ADD else sub(ga, gb))
        if op == ca.OP_MUL:
            (b, gb) = xs[1]
            v = mul(a, b)
            t1 = None if gb is None else mul(col(a), gb)
            t2 = None if ga is None else mul(col(b), ga)
            g = t1 if t2 is None else (t2 if t1 is None else add(t1, t2))
            return v, g
        if op == ca.OP_DIV:
            (b, gb) = xs[1]
            v = div(a, b)
            num = ga
            if gb is not None:
                t = mul(col(v), gb)
                num = neg(t) if num is None else sub(num, t)
            return v, (None if num is None else div(num, col(b)))
        if op == ca.OP_NEG:
            return neg(a), (None if ga is None else neg(ga))
        if op == ca.OP_TWICE:
            return (2.0 * a[0], 2.0 * a[1]), (None if ga is None else (2.0 * ga[0], 2.0 * ga[1]))
        if op == ca.OP_SQ:
            v = sqr(a)
            return v, (None if ga is None else mul(col((2.0 * a[0], 2.0 * a[1])), ga))
        if op == ca.OP_SQRT:
            v = sqrt(a)
            return v, (None if ga is None else div(ga, col((2.0 * v[0], 2.0 * v[1]))))
        if op in (ca.OP_SIN, ca.OP_COS):
            s, c = sin_cos(a)
            if op == ca.OP_SIN:
                return s, (None if ga is None else mul(col(c), ga))
            return c, (None if ga is None else mul(col(neg(s)), ga))
        if op == ca.OP_FABS:
            sign = (np.where(a[0] > 0.0, 1.0, -1.0), np.where(a[1] < 0.0, -1.0, 1.0))
            return fabs(a), (None if ga is None else mul(col(sign), ga))
        if op == ca.OP_INV:
            v = inv(a)
            return v, (None if ga is None else neg(mul(col(sqr(v)), ga)))
        raise UnsupportedOperation(_OPS.get(op, str(op)), "?")  # pragma: no cover


# --- first-order Taylor models (affine forms) -------------------------------------------
#: Factor applied to every computed non-negative error term: a float
#: expression of fewer than 2**12 rounded operations on non-negative numbers
#: is at least (1 - 2**-53)**(2**12) > 1/SAFE times its exact value.
SAFE = 1.0 + 2.0**-40
#: Absolute slack per operation for underflow (far above the gradual-underflow error).
TINY = 1e-300
#: An output of a trigonometric polynomial is contracted as if it did not depend on a variable when
#: its coefficients of nonzero frequency in that variable sum to at most this times the largest total
#: magnitude of an output (:meth:`TrigPolynomial._groups`); they join the error bounds.
GROUP_DROP_REL = 1e-9
_U = 2.0**-53


@dataclass(frozen=True)
class AffineForm:
    """First-order Taylor models of ``N`` boxes: :math:`f(q) \\in c + g^\\top (q - q_c) \\pm e`.

    For every point :math:`q` with :math:`|q_i - q_{c,i}| \\le r_i` the exact
    value lies within ``e`` of the affine function.

    Parameters
    ----------
    c
        Centre values ``(N, m)`` (``m`` outputs).
    g
        Gradients ``(N, m, d)`` (``d`` variables).
    e
        Error bounds ``(N, m)``.
    share
        ``(N, m, d)``: how the nonlinear part of ``e`` splits among the
        variables (a heuristic for where to split a box; not part of the
        guarantee).
    h
        Optional mixed second derivatives ``(N, m, d, d)`` (symmetric, zero
        diagonal). When given, the model is the multi-affine function

        .. math::

            f(q) \\in c + g^\\top\\delta + \\sum_{i<j} h_{ij}\\,\\delta_i\\delta_j \\pm e,

        affine in each :math:`\\delta_i` separately, and ``e`` does not count
        the mixed terms.
    q
        Optional pure second derivatives ``(N, m, d)``. When given, the model
        also holds :math:`\\tfrac12\\sum_i q_i\\,\\delta_i^2`, ``c`` is the value
        at the centre (not shifted by the mean of that term) and ``e`` does
        not count it:

        .. math::

            f(q) \\in c + g^\\top\\delta + \\sum_{i<j} h_{ij}\\,\\delta_i\\delta_j
                + \\tfrac12\\sum_i q_i\\,\\delta_i^2 \\pm e.

        With :math:`\\tau_i = \\delta_i^2` taken as a variable of its own the
        model is affine in each pair :math:`(\\delta_i, \\tau_i)`.
    h3
        Optional ``(N, m, P)`` coefficients of the products
        :math:`\\delta_i\\delta_j\\delta_k`, :math:`i < j < k`, in the order of
        :func:`triples`; the model then also holds
        :math:`\\sum_{i<j<k} h3_{ijk}\\,\\delta_i\\delta_j\\delta_k`, still affine in
        each :math:`\\delta_i` separately.
    """

    c: np.ndarray
    g: np.ndarray
    e: np.ndarray
    share: np.ndarray
    h: np.ndarray | None = None
    q: np.ndarray | None = None
    h3: np.ndarray | None = None

    def interval(self, r: np.ndarray) -> Pair:
        """Interval enclosure ``c -/+ (|g| r + e)``.

        Parameters
        ----------
        r
            Radii of the box, ``(N, d)``.
        """
        rho = np.einsum("nmd,nd->nm", np.abs(self.g), r) + self.e
        if self.h is not None:
            rho = rho + 0.5 * np.einsum("nmij,ni,nj->nm", np.abs(self.h), r, r)
        if self.q is not None:
            rho = rho + 0.5 * np.einsum("nmd,nd->nm", np.abs(self.q), r * r)
        if self.h3 is not None:
            rho = rho + np.einsum("nmp,np->nm", np.abs(self.h3), triple_products(r))
        rho = SAFE * SAFE * rho + TINY
        return down(self.c - rho), up(self.c + rho)


@functools.cache
def triples(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index arrays ``(i, j, k)`` of the triples :math:`i < j < k` of ``d`` variables (the layout of :attr:`AffineForm.h3`)."""
    t = np.array(list(itertools.combinations(range(d), 3)), dtype=int).reshape(-1, 3)
    return t[:, 0], t[:, 1], t[:, 2]


def triple_products(x: np.ndarray) -> np.ndarray:
    """``(..., P)`` products :math:`x_ix_jx_k` over the triples of :func:`triples` of ``x`` ``(..., d)``."""
    i, j, k = triples(x.shape[-1])
    return x[..., i] * x[..., j] * x[..., k]


def _rho(g: np.ndarray | None, r: np.ndarray) -> np.ndarray | float:
    if g is None:
        return 0.0
    return SAFE * np.einsum("nd,nd->n", np.abs(g), r)


class _Aff:
    """One register of the affine evaluator: centre, gradient (or None), error, |g| r, error shares (or None)."""

    __slots__ = ("c", "g", "e", "rg", "sh")

    def __init__(self, c, g, e, rg, sh=None):
        self.c, self.g, self.e, self.rg, self.sh = c, g, e, rg, sh

    def weights(self, r: np.ndarray):
        """Share of the spread ``|g| r + e`` per input (None when zero)."""
        w = None if self.g is None else np.abs(self.g) * r
        if self.sh is not None:
            w = self.sh if w is None else w + self.sh
        return w


def _col(x):
    return np.asarray(x)[..., None]


def _lin(*terms):
    """Sum of ``coefficient * share`` terms, skipping None shares."""
    out = None
    for coef, sh in terms:
        if sh is None:
            continue
        t = _col(coef) * sh
        out = t if out is None else out + t
    return out


def _affine_op(op: int, xs: list, r: np.ndarray, N: int) -> _Aff:
    a = xs[0]
    if op in (ca.OP_ADD, ca.OP_SUB):
        b = xs[1]
        sign = 1.0 if op == ca.OP_ADD else -1.0
        c = a.c + sign * b.c
        if a.g is None and b.g is None:
            g = None
        elif b.g is None:
            g = a.g
        elif a.g is None:
            g = sign * b.g
        else:
            g = a.g + sign * b.g
        rg = _rho(g, r)
        e = SAFE * (a.e + b.e + _U * (np.abs(c) + rg)) + TINY
        sh = a.sh if b.sh is None else (b.sh if a.sh is None else a.sh + b.sh)
        return _Aff(c, g, e, rg, sh)
    if op == ca.OP_MUL:
        b = xs[1]
        c = a.c * b.c
        ta = None if b.g is None else _col(a.c) * b.g
        tb = None if a.g is None else _col(b.c) * a.g
        g = ta if tb is None else (tb if ta is None else ta + tb)
        rg = _rho(g, r)
        aac, abc = np.abs(a.c), np.abs(b.c)
        rho_a, rho_b = a.rg + a.e, b.rg + b.e
        e = aac * b.e + abc * a.e + rho_a * rho_b + _U * (np.abs(c) + 3.0 * (aac * b.rg + abc * a.rg))
        # rho_a rho_b = sum_i (w_a,i rho_b + rho_a w_b,i) / 2
        sh = _lin((aac, b.sh), (abc, a.sh), (0.5 * rho_b, a.weights(r)), (0.5 * rho_a, b.weights(r)))
        return _Aff(c, g, SAFE * e + TINY, rg, sh)
    if op == ca.OP_NEG:
        return _Aff(-a.c, None if a.g is None else -a.g, a.e, a.rg, a.sh)
    if op == ca.OP_TWICE:
        return _Aff(2.0 * a.c, None if a.g is None else 2.0 * a.g, 2.0 * a.e, 2.0 * a.rg,
                    None if a.sh is None else 2.0 * a.sh)
    if op == ca.OP_SQ:
        rho = a.rg + a.e
        half = 0.5 * rho * rho  # (a - c)^2 lies in [0, rho^2]: centre it
        c = a.c * a.c + half
        g = None if a.g is None else _col(2.0 * np.asarray(a.c)) * a.g
        rg = _rho(g, r)
        aac = np.abs(a.c)
        e = 2.0 * aac * a.e + half + _U * (2.0 * np.abs(c) + 3.0 * aac * a.rg)
        sh = _lin((2.0 * aac, a.sh), (0.5 * rho, a.weights(r)))
        return _Aff(c, g, SAFE * e + TINY, rg, sh)
    if op in (ca.OP_SIN, ca.OP_COS):
        (s_lo, s_hi), (k_lo, k_hi) = sin_cos(from_point(a.c))
        if op == ca.OP_COS:  # cos(c + t) = cos c - sin c t + ...
            (s_lo, s_hi), (k_lo, k_hi) = (k_lo, k_hi), (-s_hi, -s_lo)
        s_mid, k_mid = 0.5 * (s_lo + s_hi), 0.5 * (k_lo + k_hi)
        s_rad = np.maximum(up(s_hi - s_mid), up(s_mid - s_lo))
        k_rad = np.maximum(up(k_hi - k_mid), up(k_mid - k_lo))
        rho = a.rg + a.e
        g = None if a.g is None else _col(k_mid) * a.g
        rg = _rho(g, r)
        # |second derivative| <= 1: Lagrange remainder rho^2 / 2
        e = s_rad + k_rad * rho + np.abs(k_mid) * a.e + 0.5 * rho * rho + _U * (np.abs(s_mid) + 3.0 * rg)
        sh = _lin((np.abs(k_mid), a.sh), (0.5 * rho + k_rad, a.weights(r)))
        return _Aff(s_mid, g, SAFE * e + TINY, rg, sh)
    # other operations: through intervals, keeping no linear part
    pairs = []
    rho_total = 0.0
    w_total = None
    for x in xs:
        rho = SAFE * (x.rg + x.e) + TINY
        pairs.append((down(x.c - rho), up(x.c + rho)))
        rho_total = rho_total + rho
        w = x.weights(r)
        if w is not None:
            w_total = w if w_total is None else w_total + w
    lo, hi = IntervalFunction._apply(op, pairs, (), {})
    lo, hi = np.broadcast_to(lo, (N,)), np.broadcast_to(hi, (N,))
    c = 0.5 * lo + 0.5 * hi
    e = SAFE * np.maximum(hi - c, c - lo) + TINY
    sh = None
    if w_total is not None:
        with np.errstate(invalid="ignore", divide="ignore"):
            sh = np.nan_to_num(_col(e / rho_total) * w_total, nan=0.0, posinf=0.0)
    return _Aff(c, None, e, 0.0, sh)


def _affine(self: IntervalFunction, centre: Sequence[np.ndarray], radius: Sequence[np.ndarray],
            active: Sequence[tuple[int, int]]) -> list[AffineForm]:
    """The evaluation behind :meth:`IntervalFunction.affine`."""
    cen = [np.atleast_2d(np.asarray(x, float)) for x in centre]
    rad = [np.atleast_2d(np.asarray(x, float)) for x in radius]
    N = max(x.shape[0] for x in cen)
    d = len(active)
    seed = {key: j for j, key in enumerate(active)}
    r = np.empty((N, d))
    for (i, k), j in seed.items():
        r[:, j] = np.broadcast_to(rad[i][:, k], (N,))
    outs_c = [np.empty((N, m)) for m in self.nnz_out]
    outs_g = [np.zeros((N, m, d)) for m in self.nnz_out]
    outs_e = [np.empty((N, m)) for m in self.nnz_out]
    outs_s = [np.zeros((N, m, d)) for m in self.nnz_out]
    w: list = [None] * self.sz_w
    zero = np.zeros(N)
    for op, args, res, const in self._prog:
        if op == ca.OP_CONST:
            w[res[0]] = _Aff(np.full(N, const), None, zero, 0.0)
        elif op == ca.OP_INPUT:
            i, k = args
            c = np.broadcast_to(cen[i][:, k], (N,))
            j = seed.get((i, k))
            if j is None:
                w[res[0]] = _Aff(c, None, np.broadcast_to(rad[i][:, k], (N,)), 0.0)
            else:
                g = np.zeros((N, d))
                g[:, j] = 1.0
                w[res[0]] = _Aff(c, g, zero, r[:, j] * SAFE)
        elif op == ca.OP_OUTPUT:
            x = w[args[0]]
            o, k = res
            outs_c[o][:, k] = x.c
            outs_e[o][:, k] = x.e
            if x.g is not None:
                outs_g[o][:, k, :] = x.g
            if x.sh is not None:
                outs_s[o][:, k, :] = x.sh
        else:
            w[res[0]] = _affine_op(op, [w[a] for a in args], r, N)
    return [AffineForm(c, g, e, sh) for c, g, e, sh in zip(outs_c, outs_g, outs_e, outs_s)]



# --- trigonometric polynomials ---------------------------------------------------------
def trig_degrees(function: ca.Function) -> np.ndarray | None:
    """Structural degree of each output in each input entry, or None if not a trigonometric polynomial.

    The single input ``q`` must enter only through ``sin(q_i)`` and
    ``cos(q_i)``, combined by ``+``, ``-``, ``*``, squares and constants. The
    degree of each output nonzero in each :math:`q_i` is then at most the
    returned count (sine or cosine: 1, sums: maximum, products: sum), and
    the output is a trigonometric polynomial of that degree in :math:`q_i`.

    Parameters
    ----------
    function
        casadi SX Function with one input and one output.

    Returns
    -------
    ndarray or None
        ``(nnz_out, nnz_in)`` integer degrees; None when the structure does not hold.
    """
    if function.n_in() != 1 or function.n_out() != 1 or not function.is_a("SXFunction"):
        return None
    n = function.nnz_in(0)
    w: list = [None] * function.sz_w()
    out = np.zeros((function.nnz_out(0), n), dtype=int)
    zero = np.zeros(n, dtype=int)
    for k in range(function.n_instructions()):
        op = function.instruction_id(k)
        a = function.instruction_input(k)
        r = function.instruction_output(k)
        if op == ca.OP_CONST:
            w[r[0]] = zero
        elif op == ca.OP_INPUT:
            w[r[0]] = ("input", a[1])
        elif op in (ca.OP_SIN, ca.OP_COS):
            x = w[a[0]]
            if not isinstance(x, tuple):
                if isinstance(x, np.ndarray) and not x.any():
                    w[r[0]] = zero  # sine of a constant
                    continue
                return None
            deg = zero.copy()
            deg[x[1]] = 1
            w[r[0]] = deg
        elif op == ca.OP_OUTPUT:
            x = w[a[0]]
            if isinstance(x, tuple):
                return None
            out[r[1]] = x
        else:
            xs = [w[i] for i in a]
            if any(isinstance(x, tuple) for x in xs):
                return None  # the input used outside a sine or cosine
            if op in (ca.OP_ADD, ca.OP_SUB):
                w[r[0]] = np.maximum(xs[0], xs[1])
            elif op == ca.OP_MUL:
                w[r[0]] = xs[0] + xs[1]
            elif op == ca.OP_SQ:
                w[r[0]] = 2 * xs[0]
            elif op in (ca.OP_NEG, ca.OP_TWICE):
                w[r[0]] = xs[0]
            else:
                return None
    return out


def _arb_to_mid_rad(x: flint.arb) -> tuple[float, float]:
    m = float(x.mid())
    return m, 2.0 * float(x.rad()) + float(np.spacing(abs(m))) + 5e-324


_KTRIG_CACHE: dict[tuple[float, int], np.ndarray] = {}


def _trig_harmonics(values: np.ndarray, K: int) -> np.ndarray:
    """``(N, 2K+1)`` basis ``[1, cos x, sin x, ..., cos Kx, sin Kx]`` at float ``values``.

    Entries are midpoints of Arb balls computed at 113 bits, rounded to
    floats: within :math:`2^{-53}` (ball radius, checked) plus half an ulp
    of the exact values, so within :math:`2^{-52}`.
    """
    uniq, inv_idx = np.unique(values, return_inverse=True)
    table = np.empty((uniq.size, 2 * K + 1))
    for i, x in enumerate(uniq.tolist()):
        hit = _KTRIG_CACHE.get((x, K))
        if hit is None:
            row = [1.0]
            with flint.ctx.workprec(max(flint.ctx.prec, 113)):
                ax = flint.arb(x)
                for k in range(1, K + 1):
                    s, c = (ax * k).sin_cos()
                    if not (float(s.rad()) <= _U and float(c.rad()) <= _U):
                        raise RuntimeError("Arb ball of a harmonic wider than 2**-53")  # pragma: no cover
                    row += [float(c.mid()), float(s.mid())]
            hit = np.array(row)
            if len(_KTRIG_CACHE) > _TRIG_CACHE_MAX:
                _KTRIG_CACHE.clear()
            _KTRIG_CACHE[(x, K)] = hit
        table[i] = hit
    return table[inv_idx.reshape(-1)]


def _basis_derivative(K: int, order: int) -> np.ndarray:
    """Matrix ``D`` with ``phi^(order) = D phi`` on the basis ``[1, cos, sin, ..., cos K, sin K]``."""
    B = 2 * K + 1
    D = np.zeros((B, B))
    D[0, 0] = 1.0 if order == 0 else 0.0
    for k in range(1, K + 1):
        c, s = 2 * k - 1, 2 * k
        # d/dx [cos kx, sin kx] = k [-sin kx, cos kx]
        R = np.array([[0.0, -k], [k, 0.0]])
        P = np.linalg.matrix_power(R, order)
        D[c, c], D[c, s] = P[0, 0], P[0, 1]
        D[s, c], D[s, s] = P[1, 0], P[1, 1]
    return D


def _contract_dense(mid: np.ndarray, tables: list[list[np.ndarray]], order: int) -> dict[tuple[int, ...], np.ndarray]:
    """Float derivatives ``{beta: (N, m)}``, :math:`|\\beta| \\le` order, of the trigonometric polynomials
    with coefficients ``mid`` ``(m, B_1, ..., B_d)``; ``tables[a][o]`` ``(N, B_a)`` holds the
    ``o``-th derivative of variable ``a``'s basis at the ``N`` points."""
    d = mid.ndim - 1
    N = tables[0][0].shape[0]
    # the last t variables at once, all boxes and derivative orders in one matrix
    # product (their Kronecker basis, <= 256 long); the box index stays last
    sizes = list(mid.shape[1:])
    t, width = 1, sizes[-1]
    while t < d and width * sizes[d - 1 - t] <= 256:
        width *= sizes[d - 1 - t]
        t += 1
    first = list(range(d - t, d))
    combos = _multi_indices(t, order)
    kron = []
    for beta in combos:
        Kb = tables[first[0]][beta[0]].T  # (B, N)
        for axis, o in zip(first[1:], beta[1:]):
            Kb = (Kb[:, None, :] * tables[axis][o].T[None, :, :]).reshape(-1, N)
        kron.append(Kb)
    Y = (mid.reshape(-1, width) @ np.concatenate(kron, axis=1)).reshape(-1, len(combos), N)  # (rest, C, N)
    rest_shape = mid.shape[: 1 + d - t]
    # strided views, not copies: splitting the leading axis keeps them views, and einsum takes strides
    parts: dict[tuple[int, ...], np.ndarray] = {
        beta: Y[:, c, :].reshape(rest_shape + (N,)) for c, beta in enumerate(combos)
    }
    for axis in range(d - t - 1, -1, -1):
        new: dict[tuple[int, ...], np.ndarray] = {}
        for beta, X in parts.items():
            for o in range(order + 1 - sum(beta)):
                phiT = tables[axis][o].T  # (B, N)
                new[(o,) + beta] = np.einsum("...bn,bn->...n", X, phiT)
        parts = new
    return {beta: X.T for beta, X in parts.items()}


class TrigPolynomial:
    """Exact trigonometric-polynomial form of a casadi Function, with rigorous coefficients.

    .. math::

        f(q) = \\sum_\\alpha a_\\alpha \\prod_{m} \\varphi_{\\alpha_m}(q_{i_m}),
        \\qquad \\varphi \\in \\{1, \\cos kx, \\sin kx\\}

    The structural degree :math:`D_m` in each variable (:func:`trig_degrees`)
    makes the discrete Fourier transform on :math:`2D_m + 1` points per
    variable exact; the samples are rigorous enclosures of ``f`` at float grid
    points, the 1-D interpolation matrices are inverted in Arb ball
    arithmetic, so every coefficient is enclosed in ``mid -/+ rad``.
    Frequencies whose coefficients are all negligible are dropped and their
    total magnitude kept as a uniform error ``tau``.

    Parameters
    ----------
    function
        casadi SX Function of one input ``q`` that is a trigonometric
        polynomial in it (:func:`trig_degrees` not None).
    dims
        Input entries the polynomial is taken in (default: every entry with a
        positive degree).
    chunk
        Grid points evaluated per pass.
    drop_rel
        A frequency of one variable is dropped when, for every output, the
        magnitudes of its coefficients sum to at most ``drop_rel`` times the
        largest total magnitude of an output; what is dropped (midpoints and
        radii) becomes a uniform absolute error.
    drop_rule
        What the test above sums: ``"midpoint"`` the coefficient midpoints
        (a frequency whose coefficients are all rounding noise is dropped
        however many there are), ``"enclosure"`` midpoints plus radii (the
        earlier rule, which keeps noise frequencies of many-variable
        polynomials). Either way the dropped part is bounded by its
        midpoints plus radii.
    drop_constant_axes
        Remove a variable whose degree falls to 0 from :attr:`dims` (the
        polynomial does not depend on it up to the uniform error).

    Raises
    ------
    ValueError
        If ``function`` is not a trigonometric polynomial.
    """

    def __init__(self, function: ca.Function, dims: Sequence[int] | None = None, chunk: int = 16384,
                 drop_rel: float = 1e-9, drop_rule: str = "midpoint", drop_constant_axes: bool = True) -> None:
        if drop_rule not in ("midpoint", "enclosure"):
            raise ValueError(f"drop_rule={drop_rule!r}: give 'midpoint' or 'enclosure'")
        deg = trig_degrees(function)
        if deg is None:
            raise ValueError(
                f"casadi Function {function.name()!r} is not a trigonometric polynomial of its input; "
                "use IntervalFunction.affine instead"
            )
        D_all = deg.max(axis=0)
        self.dims = list(dims) if dims is not None else [i for i in range(deg.shape[1]) if D_all[i] > 0]
        self.n_in = deg.shape[1]
        self.m = deg.shape[0]
        D = [int(max(D_all[i], 0)) for i in self.dims]
        self.function = function
        #: input entries removed for degree 0, with their structural degree (a
        #: derivative in one is at most that degree times ``tau``)
        self.constant_dims: dict[int, int] = {}
        grids = [np.array([2.0 * math.pi * s / (2 * Dm + 1) for s in range(2 * Dm + 1)]) for Dm in D]
        # rigorous samples on the grid
        mesh = np.stack(np.meshgrid(*grids, indexing="ij"), axis=-1).reshape(-1, len(D)) if D else np.zeros((1, 0))
        ifun = IntervalFunction(function)
        P = mesh.shape[0]
        mid = np.empty((P, self.m))
        rad = np.empty((P, self.m))
        for start in range(0, P, chunk):
            q = np.zeros((min(chunk, P - start), self.n_in))
            q[:, self.dims] = mesh[start:start + chunk]
            (A,) = ifun.affine([q], [np.zeros_like(q)], [])
            mid[start:start + chunk] = A.c
            rad[start:start + chunk] = A.e
        X = mid.reshape([2 * Dm + 1 for Dm in D] + [self.m])
        R = rad.reshape(X.shape)
        # inverse interpolation matrices, one variable at a time
        for axis, (Dm, grid) in enumerate(zip(D, grids)):
            B = 2 * Dm + 1
            rows = []
            for x in grid.tolist():
                ax = flint.arb(x)
                row = [flint.arb(1)]
                for k in range(1, Dm + 1):
                    s, c = (ax * k).sin_cos()
                    row += [c, s]
                rows.append(row)
            Zinv = flint.arb_mat(rows).inv()  # coefficients = Zinv @ samples
            Zm = np.empty((B, B))
            Zr = np.empty((B, B))
            for i in range(B):
                for j in range(B):
                    Zm[i, j], Zr[i, j] = _arb_to_mid_rad(Zinv[i, j])
            Xm = np.moveaxis(X, axis, -1)
            Xr = np.moveaxis(R, axis, -1)
            Ym = Xm @ Zm.T
            Yr = (Xr @ np.abs(Zm).T + (np.abs(Xm) + Xr) @ Zr.T + _gamma_f(B + 2) * (np.abs(Xm) @ np.abs(Zm).T))
            X = np.moveaxis(Ym, -1, axis)
            R = np.moveaxis(SAFE * Yr + TINY, -1, axis)
        # coefficients: (m, B_1, ..., B_d)
        mid = np.moveaxis(X, -1, 0)
        rad = np.moveaxis(R, -1, 0)
        mag_all = np.abs(mid) + rad
        total = mag_all.reshape(self.m, -1).sum(axis=1)
        tau = np.zeros(self.m)
        K = list(D)
        for axis in range(len(D)):
            while K[axis] > 0:
                k = K[axis]
                sl = [slice(None)] * (len(D) + 1)
                sl[axis + 1] = slice(2 * k - 1, 2 * k + 1)
                part = (np.abs(mid[tuple(sl)]) + rad[tuple(sl)]).reshape(self.m, -1).sum(axis=1)
                tested = part if drop_rule == "enclosure" else np.abs(mid[tuple(sl)]).reshape(self.m, -1).sum(axis=1)
                if np.all(tested <= drop_rel * total.max() + 1e-300):
                    tau = tau + SAFE * part
                    keep = [slice(None)] * (len(D) + 1)
                    keep[axis + 1] = slice(0, 2 * k - 1)
                    mid, rad = mid[tuple(keep)], rad[tuple(keep)]
                    K[axis] -= 1
                else:
                    break
        if drop_constant_axes and any(k == 0 for k in K):
            keep_axes = [a for a in range(len(K)) if K[a] > 0]
            drop_axes = tuple(a + 1 for a in range(len(K)) if K[a] == 0)
            mid, rad = mid.squeeze(axis=drop_axes), rad.squeeze(axis=drop_axes)
            self.constant_dims = {self.dims[a]: D[a] for a in range(len(K)) if K[a] == 0}
            self.dims = [self.dims[a] for a in keep_axes]
            D = [D[a] for a in keep_axes]
            K = [K[a] for a in keep_axes]
        self.degree = D
        self._setup(mid, rad, SAFE * tau + TINY, K)

    def _setup(self, mid: np.ndarray, rad: np.ndarray, tau: np.ndarray, K: list[int]) -> None:
        self.K = list(K)
        self.m = mid.shape[0]
        self.mid = np.ascontiguousarray(mid)
        self.rad = np.ascontiguousarray(rad)
        self.tau = tau
        d = len(K)
        self.d = d
        self.kvec = [np.array([0.0] + [float(k) for k in range(1, Km + 1) for _ in (0, 1)]) for Km in K]
        self._mag_cache: dict[int, dict[tuple[int, ...], np.ndarray]] = {}
        self._rad_cache: dict[int, dict[tuple[int, ...], np.ndarray]] = {}
        self._fourier_cache: dict[int, dict[tuple[int, ...], np.ndarray]] = {}
        self._weights_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        # float operations along one contraction path: a sum of at most all the
        # terms (whatever the summation order), d products per term, basis errors
        self._L = int(np.prod([len(k) for k in self.kvec])) + 6 * d + 8
        self._grouping_cache: tuple[list[tuple[np.ndarray, tuple[int, ...], np.ndarray]], np.ndarray] | None = None
        #: the derivative form this polynomial is contracted through (:meth:`contract_through`), or None
        self._through: tuple["TrigPolynomial", np.ndarray, np.ndarray, np.ndarray] | None = None
        self._errors_cache: dict[int, dict[tuple[int, ...], np.ndarray]] = {}

    def _mag_moments_to(self, order: int) -> dict[tuple[int, ...], np.ndarray]:
        """:math:`K_\\beta = \\sum_\\alpha |a_\\alpha| \\prod_m k_m^{\\beta_m}` for :math:`|\\beta| \\le` order (rounding and remainder bounds)."""
        if order not in self._mag_cache:
            self._mag_cache[order] = self._moments(np.abs(self.mid) + self.rad, order)
        return self._mag_cache[order]

    def _fourier_moments_to(self, order: int) -> dict[tuple[int, ...], np.ndarray]:
        """:math:`\\sum_k |c_k| \\prod_m |k_m|^{\\beta_m}` over the complex Fourier coefficients :math:`c_k`.

        :math:`f = \\sum_k c_k e^{i k\\cdot q}`, so these bound
        :math:`|\\partial^\\beta f|` everywhere, as :meth:`_mag_moments_to`
        does: a pair :math:`a\\cos kq + b\\sin kq` counts
        :math:`\\sqrt{a^2+b^2}` instead of :math:`|a|+|b|`, and a sum of
        angles such as :math:`\\cos(q_1+q_2)` counts 1 instead of 2. Where the
        coefficient radii dominate, the complex form can count up to
        :math:`\\sqrt2` more; each moment is the smaller of the two. Used for
        the remainder of the Taylor models; the float errors of the
        contraction, which runs in the real basis, keep the real moments.
        """
        if order not in self._fourier_cache:
            real = self._mag_moments_to(order)
            fourier = self._moments(self._fourier_magnitudes(), order)
            self._fourier_cache[order] = {beta: np.minimum(fourier[beta], real[beta]) for beta in fourier}
        return self._fourier_cache[order]

    def _remainder_weights(self, order: int) -> tuple[np.ndarray, np.ndarray]:
        """The multi-indices ``(P, d)`` of :meth:`_fourier_moments_to` of exactly ``order``, and ``(P, m, d)`` weights.

        The remainder of a Taylor model attributes :math:`K_\\beta r^\\beta/\\beta!` to
        each variable :math:`i` of :math:`\\beta` with the share :math:`\\beta_i/|\\beta|`;
        the weights are :math:`K_\\beta\\,\\beta_i/(|\\beta|\\,\\beta!)`, so that the
        remainder's parts over boxes are one product with the :math:`r^\\beta`.
        """
        if order not in self._weights_cache:
            moments = self._fourier_moments_to(order)
            betas = tuple(beta for beta in moments if sum(beta) == order)
            plan = _centre_plan(betas, False, False)  # every term kept whole: its coef and weights
            K = np.stack([moments[beta] for beta in betas])  # (P, m)
            Z = (plan.coef[:, None] * K)[:, :, None] * plan.weights[:, None, :]
            self._weights_cache[order] = (plan.exps, Z)
        return self._weights_cache[order]

    def _fourier_magnitudes(self) -> np.ndarray:
        """Upper bounds of :math:`|c_k|`, laid out like :attr:`mid` (slot ``2j-1`` of an axis: :math:`+j`, ``2j``: :math:`-j`).

        Along each axis :math:`a\\cos jq + b\\sin jq = \\tfrac12(a - ib)e^{ijq} + \\tfrac12(a + ib)e^{-ijq}`.
        Halving is exact in floats; each axis adds at most one rounded
        addition to every real and imaginary part, of a sum whose magnitudes
        are at most those of the same transform applied to :math:`|a|`. The
        coefficient radii pass through the transform's magnitudes (the same
        transform of the radii with every sign positive, and a factor
        :math:`\\sqrt2` for the two parts of a complex number).
        """
        re = self.mid.astype(float)
        im = np.zeros_like(re)
        absT = np.abs(self.mid) + self.rad
        for axis, Km in enumerate(self.K):
            ax = axis + 1
            if Km == 0:
                continue
            re, im, absT = (np.moveaxis(x, ax, -1) for x in (re, im, absT))
            nre, nim, nabs = re.copy(), im.copy(), absT.copy()
            for j in range(1, Km + 1):
                c, s = 2 * j - 1, 2 * j
                # (x - i y) / 2 and (x + i y) / 2 for x, y the complex coefficients of cos and sin
                nre[..., c] = 0.5 * (re[..., c] + im[..., s])
                nim[..., c] = 0.5 * (im[..., c] - re[..., s])
                nre[..., s] = 0.5 * (re[..., c] - im[..., s])
                nim[..., s] = 0.5 * (im[..., c] + re[..., s])
                nabs[..., c] = nabs[..., s] = 0.5 * (absT[..., c] + absT[..., s])
            re, im, absT = (np.moveaxis(x, -1, ax) for x in (nre, nim, nabs))
        d = max(len(self.K), 1)
        # |c| <= |c(mid)| + sqrt(2) * (transformed radii) + rounding of d additions and of the modulus
        exact = np.hypot(re, im) * (1.0 + 4 * _U)
        err = math.sqrt(2.0) * _gamma_f(d + 2) * absT
        radii = self.rad.copy()
        for axis, Km in enumerate(self.K):
            if Km == 0:
                continue
            radii = np.moveaxis(radii, axis + 1, -1)
            out = radii.copy()
            for j in range(1, Km + 1):
                c, s = 2 * j - 1, 2 * j
                out[..., c] = out[..., s] = 0.5 * (radii[..., c] + radii[..., s])
            radii = np.moveaxis(out, -1, axis + 1)
        return SAFE * (exact + err + math.sqrt(2.0) * radii)

    def _rad_moments_to(self, order: int) -> dict[tuple[int, ...], np.ndarray]:
        """The same moments of the coefficient radii and of the coefficients the grouped contraction leaves out."""
        if order not in self._rad_cache:
            self._rad_cache[order] = self._moments(self.rad + self._grouping()[1], order)
        return self._rad_cache[order]

    @classmethod
    def from_coefficients(cls, mid: np.ndarray, rad: np.ndarray, tau: np.ndarray, K: Sequence[int],
                          dims: Sequence[int], n_in: int) -> "TrigPolynomial":
        """A trigonometric polynomial from coefficient enclosures.

        Parameters
        ----------
        mid, rad
            Coefficients ``(m, 2K_1+1, ..., 2K_d+1)``: each exact coefficient is within ``rad`` of ``mid``.
        tau
            ``(m,)`` uniform bound of the part of each output not represented.
        K
            Degree in each variable.
        dims
            Input entries of the variables.
        n_in
            Number of input entries.
        """
        self = cls.__new__(cls)
        self.dims = list(dims)
        self.n_in = n_in
        self.function = None
        self.constant_dims = {}
        self.degree = list(K)
        self._setup(np.asarray(mid, float), np.asarray(rad, float), np.asarray(tau, float), list(K))
        return self

    def derivative(self, axis: int) -> "TrigPolynomial":
        """The partial derivative with respect to variable ``axis`` (exact on the coefficients for degrees up to 2).

        Parameters
        ----------
        axis
            Position of the variable in :attr:`dims`.
        """
        D1 = _basis_derivative(self.K[axis], 1)
        # coefficients of d/dx sum_j a_j phi_j = sum_j a_j (D1 phi)_j: new a = D1^T a along the axis
        mid = np.moveaxis(np.moveaxis(self.mid, axis + 1, -1) @ D1, -1, axis + 1)
        absD = np.abs(D1)
        rad = np.moveaxis(np.moveaxis(self.rad, axis + 1, -1) @ absD, -1, axis + 1)
        exact = all(float(k).is_integer() and (k == 0 or (int(k) & (int(k) - 1)) == 0) for k in self.kvec[axis])
        if not exact:  # multiplication by a k that is not a power of two rounds
            rad = rad + _U * np.abs(mid)
        # the represented remainder: each dropped frequency is at most the degree bound D of the source
        tau = self.tau * max(self.degree[axis], 1) if self.degree else self.tau
        out = TrigPolynomial.from_coefficients(mid, SAFE * rad + TINY, SAFE * tau + TINY, self.K, self.dims, self.n_in)
        out.degree = list(self.degree)
        out.constant_dims = dict(self.constant_dims)
        return out

    @property
    def n_terms(self) -> int:
        """Number of coefficients kept per output."""
        return int(np.prod([2 * k + 1 for k in self.K]))

    def _moments(self, A: np.ndarray, order: int) -> dict[tuple[int, ...], np.ndarray]:
        """``{beta: (m,) array}`` of :math:`\\sum_\\alpha A_\\alpha \\prod_m k_{\\alpha_m}^{\\beta_m}`, :math:`|\\beta| \\le` order.

        Contracted one axis at a time (last first), sharing the partial sums
        of the multi-indices with a common tail.
        """
        parts: dict[tuple[int, ...], np.ndarray] = {(): A}
        for axis in range(self.d - 1, -1, -1):
            new: dict[tuple[int, ...], np.ndarray] = {}
            for beta, T in parts.items():
                for o in range(order + 1 - sum(beta)):
                    new[(o,) + beta] = T @ (self.kvec[axis] ** o)
            parts = new
        scale = SAFE * (1.0 + _gamma_f(self._L_guess(A)))
        return {beta: scale * T for beta, T in parts.items()}

    def _L_guess(self, A: np.ndarray) -> int:
        return int(np.prod(A.shape[1:])) + 4

    #: Contract the outputs in the groups of :meth:`_groups` (False: all outputs over all variables
    #: at once, for comparison; the error bounds then still count the left-out coefficients).
    group_outputs = True
    #: Fewer coefficients than this are contracted all at once: the groups' own overheads then
    #: outweigh what they save (``benchmarks/contraction.py``, run with every form grouped: on
    #: UR5e's M, 13 125 coefficients, grouped took 1.27 times as long as all at once; on iiwa14's,
    #: 87 500, all at once took 1.75 times as long as grouped).
    group_min_size = 50_000

    #: Largest intermediate product of :meth:`_contract` (floats) before the boxes are taken in
    #: chunks; beyond a few tens of MB the copies cost more than the arithmetic.
    contract_floats = 2**21

    def _groups(self) -> list[tuple[np.ndarray, tuple[int, ...], np.ndarray]]:
        """The outputs grouped by the variables they depend on: ``(outputs, axes, coefficients)``.

        An output does not depend on a variable when its coefficients of
        nonzero frequency in it sum, in magnitude, to at most
        :data:`GROUP_DROP_REL` times the largest total magnitude of an
        output; those coefficients leave the contraction and join the radii
        of the moments (:meth:`_rad_moments_to`), so every bound still holds.
        In a serial arm an entry of :math:`M` depends only on the joints
        beyond its own, and the contraction of each group runs over its own
        variables only.
        """
        return self._grouping()[0]

    def _grouping(self) -> tuple[list[tuple[np.ndarray, tuple[int, ...], np.ndarray]], np.ndarray]:
        """The groups of :meth:`_groups` and the magnitudes of the coefficients they leave out (like ``mid``)."""
        if self._grouping_cache is None:
            mag = np.abs(self.mid)
            floor = GROUP_DROP_REL * float(mag.reshape(self.m, -1).sum(axis=1).max())
            active = np.ones((self.m, self.d), bool)
            for axis in range(self.d):
                moved = np.moveaxis(mag, axis + 1, 1)
                active[:, axis] = moved[:, 1:].reshape(self.m, -1).sum(axis=1) > floor
            kept = np.zeros_like(self.mid)
            groups = []
            for pattern in sorted({tuple(row) for row in active.tolist()}, key=lambda t: (-sum(t), t)):
                outputs = np.flatnonzero(np.all(active == np.array(pattern, bool), axis=1))
                axes = tuple(a for a in range(self.d) if pattern[a])
                # the outputs' coefficients at frequency 0 of the variables they do not depend on
                freq0 = (slice(None),) + tuple(slice(None) if active_a else 0 for active_a in pattern)
                sub = np.ascontiguousarray(self.mid[outputs][freq0])
                groups.append((outputs, axes, sub))
                view = np.zeros((len(outputs),) + self.mid.shape[1:])
                view[freq0] = sub
                kept[outputs] = view
            self._grouping_cache = (groups, np.abs(self.mid - kept))
        return self._grouping_cache

    def contraction_cost(self, order: int) -> int:
        """Floats multiplied in the first products of the grouped contraction to a derivative order.

        A measure of the cost of :meth:`taylor_model`'s contraction (not of a
        contraction through a source), for choosing between ways to evaluate.

        Parameters
        ----------
        order
            Highest total order of the derivatives contracted.
        """
        return sum(sub.size * len(_multi_indices(len(axes), order)) for _, axes, sub in self._groups() if axes)

    def contract_through(self, source: "TrigPolynomial", weights: np.ndarray, axes: np.ndarray,
                         outputs: np.ndarray) -> None:
        """Evaluate this polynomial's derivatives from those of ``source``, of which it is a sum of first derivatives.

        Parameters
        ----------
        source
            A polynomial in the same variables (:attr:`dims`, :attr:`K`).
        weights, axes, outputs
            ``(m, T)``: output ``o`` of this polynomial is
            :math:`\\sum_t w_{ot}\\,\\partial_{a_{ot}} s_{p_{ot}}` up to its coefficient
            radii: ``weights`` :math:`w`, ``axes`` :math:`a` (positions in :attr:`dims`)
            and ``outputs`` :math:`p` of ``source``. A term whose weight is 0 is unused.

        Notes
        -----
        The derivatives of order :math:`\\le p` at the box centres then come from the
        contraction of ``source`` to order :math:`p + 1`. Where ``source`` has
        fewer outputs than this polynomial (the Christoffel symbols of
        :math:`M`: 196 from 28 on a 7-joint arm), that contraction is the
        cheaper one. The polynomial :math:`P` the combination evaluates is the
        combination of ``source``'s coefficient midpoints. This polynomial's
        coefficient radii must bound its distance from :math:`P`, as they bound
        the exact function's. Its own coefficients still give the remainder
        moments. The float error of a derivative is
        :math:`\\sum_t |w_t|\\,((\\gamma_s + \\gamma_2(1 + \\gamma_s)) K^s_{\\beta + e_{a_t}} + L^s_{\\beta + e_{a_t}})`,
        with :math:`\\gamma_s` and :math:`K^s` the rounding factor and magnitude moments of
        ``source`` (its contraction) and :math:`L^s` the moments of the coefficients
        its grouped contraction leaves out. The :math:`\\gamma_2` term covers the
        two float additions of the combination, whose terms are each at most
        :math:`(1 + \\gamma_s) K^s`.
        """
        weights, axes, outputs = (np.asarray(a) for a in (weights, axes, outputs))
        if weights.ndim != 2 or weights.shape[0] != self.m or axes.shape != weights.shape or outputs.shape != weights.shape:
            raise ValueError(f"weights, axes and outputs must all be ({self.m}, T); got "
                             f"{weights.shape}, {axes.shape}, {outputs.shape}")
        if list(source.dims) != list(self.dims) or list(source.K) != list(self.K):
            raise ValueError("contract_through: the source must have the same variables and degrees")
        used = weights != 0
        if np.any(used & ((axes < 0) | (axes >= self.d) | (outputs < 0) | (outputs >= source.m))):
            raise ValueError("contract_through: an axis or source output is out of range")
        self._through = (source, weights.astype(float), np.where(used, axes, 0).astype(int),
                         np.where(used, outputs, 0).astype(int))
        self._errors_cache = {}

    def _contract_through(self, centre: np.ndarray, order: int) -> dict[tuple[int, ...], np.ndarray]:
        """:meth:`_contract` by way of the source's contraction (:meth:`contract_through`)."""
        source, w, axes, outputs = self._through
        S = source._contract(centre, order + 1)
        N, d, ms = centre.shape[0], self.d, source.m
        unit = np.eye(d, dtype=int)
        flat = axes * ms + outputs  # (m, T): the column of term t in the stacked first derivatives
        out = {}
        for beta in _multi_indices(d, order):
            X = np.stack([S[tuple(np.array(beta) + unit[a])] for a in range(d)], axis=1).reshape(N, d * ms)
            acc = w[None, :, 0] * X[:, flat[:, 0]]
            for t in range(1, w.shape[1]):
                acc = acc + w[None, :, t] * X[:, flat[:, t]]
            out[beta] = acc
        return out

    def _errors_to(self, order: int) -> dict[tuple[int, ...], np.ndarray]:
        """Bounds ``{beta: (m,)}`` of the distance of the contracted derivatives from the exact ones, :math:`|\\beta| \\le` order.

        The coefficient radii (and what the grouped contraction leaves out) and
        the float rounding; through a source, as in :meth:`contract_through`.
        """
        if order not in self._errors_cache:
            if self._through is None:
                mag, rad = self._mag_moments_to(order), self._rad_moments_to(order)
                g = _gamma_f(self._L)
                self._errors_cache[order] = {beta: rad[beta] + g * mag[beta] for beta in rad}
            else:
                source, w, axes, outputs = self._through
                own = self._moments(self.rad, order)
                smag = source._mag_moments_to(order + 1)
                sleft = source._moments(source._grouping()[1], order + 1)
                gs = _gamma_f(source._L)
                factor = gs + _gamma_f(2) * (1.0 + gs)
                unit = np.eye(self.d, dtype=int)
                errs = {}
                for beta, r in own.items():
                    shifted = [tuple(np.array(beta) + unit[a]) for a in range(self.d)]
                    # (d, ms): the bound of each first derivative of each source output at beta
                    per = factor * np.stack([smag[b] for b in shifted]) + np.stack([sleft[b] for b in shifted])
                    e = r.copy()
                    for t in range(w.shape[1]):
                        e = e + np.abs(w[:, t]) * per[axes[:, t], outputs[:, t]]
                    errs[beta] = SAFE * e + TINY
                self._errors_cache[order] = errs
        return self._errors_cache[order]

    def _contract(self, centre: np.ndarray, order: int = 2) -> dict[tuple[int, ...], np.ndarray]:
        """Float derivatives ``{beta: (N, m)}`` at the centres for :math:`|\\beta| \\le` order, of the grouped coefficients."""
        N, d = centre.shape[0], self.d
        if d == 0:
            return {(): np.broadcast_to(self.mid, (N, self.m)).copy()}
        if self._through is not None:
            return self._contract_through(centre, order)
        groups = self._groups()
        dense = (not self.group_outputs or self.mid.size < self.group_min_size
                 or (len(groups) == 1 and len(groups[0][1]) == d))
        # floats per box of the largest first product: its coefficients times the derivative orders
        largest = self.mid.size if dense else max(sub.size for _, _, sub in groups)
        per_box = largest * len(_multi_indices(min(d, 4), order)) // 256 + 1
        chunk = max(1, self.contract_floats // per_box)
        if N > chunk:
            parts = [self._contract(centre[i:i + chunk], order) for i in range(0, N, chunk)]
            return {beta: np.concatenate([p[beta] for p in parts]) for beta in parts[0]}
        tables = []
        for a in range(d):
            phi = _trig_harmonics(centre[:, a], self.K[a])  # (N, B)
            tables.append([phi @ _basis_derivative(self.K[a], o).T for o in range(order + 1)])
        if dense:
            return _contract_dense(self.mid, tables, order)
        out = {beta: np.zeros((N, self.m)) for beta in _multi_indices(d, order)}
        for outputs, axes, sub in groups:
            if not axes:
                out[(0,) * d][:, outputs] = sub.reshape(1, -1)
                continue
            for beta_s, X in _contract_dense(sub, [tables[a] for a in axes], order).items():
                beta = [0] * d
                for a, o in zip(axes, beta_s):
                    beta[a] = o
                out[tuple(beta)][:, outputs] = X
        return out

    def taylor_model(self, centre: np.ndarray, radius: np.ndarray, mixed: bool = False,
                     third: bool = False, diagonal: bool = False, centre_order: int = 3,
                     economize: bool = True) -> AffineForm:
        """First-order Taylor model over boxes from the exact second-order expansion at the centres.

        Parameters
        ----------
        centre, radius
            ``(N, d)`` in the variables :attr:`dims`.
        mixed
            Keep the mixed second derivatives as the multi-affine part
            ``h`` of the model instead of counting
            :math:`\\sum_{i<j}|f_{ij}|r_ir_j` in ``e``.
        third
            Bound the third-order terms by the third derivatives at the
            centres, :math:`\\sum_{|\\beta|=3}|\\partial^\\beta f(c)|\\,r^\\beta/\\beta!`, and
            the rest by the fourth-derivative moments
            :math:`\\sum_{|\\beta|=4}K_\\beta r^\\beta/\\beta!` (tighter on wide boxes
            than the third-derivative moments everywhere).
        centre_order
            With ``third``, the highest order :math:`p \\ge 3` whose terms are
            bounded at the centres, :math:`\\sum_{3 \\le |\\beta| \\le p}|\\partial^\\beta f(c)|\\,r^\\beta/\\beta!`;
            the remainder is then the moments of order :math:`p + 1`. On wide
            boxes the moments, which bound the derivatives everywhere, are
            what dominates ``e``; one more order at the centre costs a larger
            contraction.
        diagonal
            Keep the pure second derivatives as the part ``q`` of the model
            (:class:`AffineForm`): ``c`` is then :math:`f(c)` and ``e`` drops
            :math:`\\tfrac14\\sum_i |f_{ii}| r_i^2`.
        economize
            With ``third``, move the part of each term of order 3 to
            ``centre_order`` that is constant, affine or (with ``mixed``)
            bilinear over the box into ``c``, ``g`` or ``h``
            (:func:`_economized`), so that only the rest counts in ``e``.

        Returns
        -------
        AffineForm
            :math:`f(c + \\delta) \\in c' + g^\\top\\delta \\pm e` for :math:`|\\delta_i| \\le r_i`, where

            .. math::

                c' = f(c) + \\tfrac14\\sum_i f_{ii} r_i^2,\\quad g = \\nabla f(c),\\quad
                e = \\tfrac14\\sum_i |f_{ii}| r_i^2 + \\sum_{i<j} |f_{ij}| r_i r_j
                    + \\tfrac16 \\sum_{ijl} K_{ijl} r_i r_j r_l + \\varepsilon,

            :math:`K_{ijl} = \\sum_\\alpha |a_\\alpha| k_{\\alpha_i}k_{\\alpha_j}k_{\\alpha_l}` bounds the
            third derivatives everywhere, and :math:`\\varepsilon` collects the
            coefficient radii, the dropped frequencies and float rounding.
            With ``mixed`` the term :math:`\\sum_{i<j}|f_{ij}|r_ir_j` leaves
            ``e`` and :math:`h_{ij} = f_{ij}(c)` (float; its error stays in
            :math:`\\varepsilon`) is returned instead. With ``diagonal``,
            :math:`c' = f(c)`, the term :math:`\\tfrac14\\sum_i |f_{ii}| r_i^2`
            leaves ``e`` and :math:`q_i = f_{ii}(c)` (float; its error stays
            in :math:`\\varepsilon`) is returned, the model holding
            :math:`\\tfrac12\\sum_i q_i\\delta_i^2`. With ``economize`` (and
            ``third``), :math:`c'`, :math:`g` and :math:`h` also hold the parts of
            the terms of order 3 and up that are constant, affine or bilinear
            on the box, and :math:`g` is then not the gradient.
        """
        N, d, m = centre.shape[0], self.d, self.m
        if third and centre_order < 3:
            raise ValueError(f"centre_order must be at least 3, got {centre_order}")
        top = centre_order if third else 2
        T = self._contract(centre, top)
        errs = self._errors_to(top)  # coefficient radii and float rounding of each derivative
        e = np.broadcast_to(self.tau, (N, m)).copy()
        zero = (0,) * d
        f0 = T[zero]
        e += errs[zero]
        g = np.empty((N, m, d))
        H = np.empty((N, m, d, d))
        share = np.zeros((N, m, d))
        unit = np.eye(d, dtype=int)
        for i in range(d):
            bi = tuple(unit[i])
            g[:, :, i] = T[bi]
            e_i = errs[bi] * radius[:, None, i]
            e += e_i
            for j in range(i, d):
                bij = tuple(unit[i] + unit[j])
                H[:, :, i, j] = H[:, :, j, i] = T[bij]
                err_ij = errs[bij]
                w = (0.5 if i == j else 1.0) * err_ij * radius[:, None, i] * radius[:, None, j]
                e += w
        # second-order part: diagonal terms H_ii d_i^2 / 2 in [0, H_ii r_i^2 / 2], centred
        r2 = radius * radius
        diag = 0.25 * np.einsum("nmii,ni->nmi", np.abs(H), r2)
        if diagonal:
            c = f0
        else:
            c = f0 + 0.25 * np.einsum("nmii,ni->nm", H, r2)
        if mixed:
            off_i = 0.0
        else:
            off = np.abs(H) * radius[:, None, :, None] * radius[:, None, None, :]
            off_i = 0.5 * (off.sum(axis=3) - np.einsum("nmii->nmi", off))
        # what e counts of the second-order part; the split score counts the diagonal either way
        counted = off_i if diagonal else diag + off_i
        share += diag + off_i
        # terms of order 3 and up: the remainder from the moments; or, with third, orders 3 to
        # centre_order bounded at the centre (float value, coefficient radii and rounding) and the
        # next order's remainder from the moments
        # the moments of order top + 1 at once (r3_mom[n, :, i] = sum over beta of prod_r * Z[beta, :, i])
        betas, Z = self._remainder_weights(top + 1)
        prod_all = np.prod(radius[:, None, :] ** betas[None, :, :], axis=2)  # (N, P)
        r3 = (prod_all @ Z.reshape(len(betas), -1)).reshape(N, m, d)
        c_add = np.zeros((N, m))
        g_add = np.zeros((N, m, d))
        h_add = np.zeros((N, m, d, d)) if mixed else None
        n_tri = len(triples(d)[0]) if mixed and economize else 0
        h3 = np.zeros((N, m, n_tri)) if n_tri else None
        moved = np.zeros((N, m))  # magnitudes moved into c, g, h (for their rounding)
        centre_betas = tuple(beta for beta in T if sum(beta) >= 3) if third else ()
        if centre_betas:
            plan = _centre_plan(centre_betas, mixed, economize)
            Tc = np.stack([T[beta] for beta in centre_betas])  # (P, N, m)
            err = np.stack([errs[beta] for beta in centre_betas])  # (P, m)
            absT = np.abs(Tc)
            full = np.prod(radius[None, :, :] ** plan.exps[:, None, :], axis=2)  # (P, N): r^beta
            main = plan.main_factor[:, None] * np.prod(radius[None, :, :] ** plan.main_exps[:, None, :], axis=2)
            odd_r = np.prod(radius[None, :, :] ** plan.odd[:, None, :], axis=2)  # prod of r_i over odd powers
            left = full * plan.left_factor[:, None]
            # |T| enters the term of beta scaled: 1 (kept whole), left / r^beta (economized), 0 (h3)
            scale = np.where(plan.kind[:, None] == _KEPT, 1.0, left / np.maximum(full, 1e-300))
            scale[plan.kind == _TRIPLE] = 0.0
            # each term coef (|T| scale + err) r^beta is attributed to the variables of beta by their order
            P = len(centre_betas)
            a = (plan.coef[:, None] * full * scale)[:, :, None] * absT  # (P, N, m)
            r3 += (a.reshape(P, -1).T @ plan.weights).reshape(N, m, d)
            r3 += ((plan.coef[:, None] * full).T @ (err[:, :, None] * plan.weights[:, None, :]).reshape(P, -1)
                   ).reshape(N, m, d)
            # the parts moved into c, g, h (economized) and h3 (products of three distinct first powers)
            econ = plan.kind == _ECONOMIZED
            if econ.any():
                part = (plan.coef[econ, None] * main[econ])[:, :, None] * Tc[econ]  # (P_e, N, m)
                moved += np.einsum("pn,pnm->nm", odd_r[econ], np.abs(part))
                placed = (plan.place[econ].T @ part.reshape(part.shape[0], -1)).reshape(-1, N, m)  # (1 + d + pairs, N, m)
                c_add += placed[0]
                g_add += np.moveaxis(placed[1 : 1 + d], 0, -1)
                if mixed:
                    iu, ju = np.triu_indices(d, 1)
                    pairs = np.moveaxis(placed[1 + d :], 0, -1)
                    h_add[:, :, iu, ju] += pairs
                    h_add[:, :, ju, iu] += pairs
            triple = plan.kind == _TRIPLE
            if triple.any():
                part = plan.coef[triple, None, None] * Tc[triple]
                h3[:, :, plan.triple_slot[triple]] += np.moveaxis(part, 0, -1)
                moved += np.einsum("pn,pnm->nm", odd_r[triple], np.abs(part))
        share += r3
        c = c + c_add
        g = g + g_add
        # the float sums of the moved parts: gamma_4 of each magnitude, over the box
        e = e + _gamma_f(4 + len(centre_betas) + len(betas)) * moved
        rounding = _U * (np.abs(c) + np.abs(f0)) + _gamma_f(d + 3) * diag.sum(axis=2)
        e = e + np.sum(counted + r3, axis=2) + rounding
        h = None
        idx = np.arange(d)
        if mixed:
            h = H.copy() + h_add
            h[:, :, idx, idx] = 0.0
        q = H[:, :, idx, idx].copy() if diagonal else None
        return AffineForm(c, g, SAFE * SAFE * e + TINY, share, h, q, h3)

    def values(self, q: np.ndarray) -> np.ndarray:
        """Float values at configurations (for checks).

        Parameters
        ----------
        q
            ``(N, d)`` values of the variables :attr:`dims`.
        """
        return self._contract(q, 0)[(0,) * self.d]


_KEPT, _ECONOMIZED, _TRIPLE = 0, 1, 2


@dataclass(frozen=True)
class _CentrePlan:
    """How :meth:`TrigPolynomial.taylor_model` treats each term of order 3 and up bounded at the centre.

    Per multi-index :math:`\\beta` (rows): ``kind`` (kept whole in ``e``,
    economized into ``c``, ``g`` or ``h`` by :func:`_economized`, or a product
    of three distinct first powers kept in ``h3``); the exponents of
    :math:`r^\\beta`, of the kept part's factor (``main_exps``, with
    ``main_factor``) and of the odd powers; ``left_factor`` (what is left, over
    :math:`r^\\beta`); ``coef`` :math:`1/\\beta!`; ``weights`` :math:`\\beta_i/|\\beta|`;
    ``place`` the one-hot column of ``c``, ``g_i`` or ``h_{ij}`` (``i < j``) it
    moves into; ``triple_slot`` its place in ``h3``.
    """

    kind: np.ndarray
    exps: np.ndarray
    main_exps: np.ndarray
    odd: np.ndarray
    main_factor: np.ndarray
    left_factor: np.ndarray
    coef: np.ndarray
    weights: np.ndarray
    place: np.ndarray
    triple_slot: np.ndarray


@functools.lru_cache(maxsize=64)
def _centre_plan(betas: tuple[tuple[int, ...], ...], mixed: bool, economize: bool) -> _CentrePlan:
    """The :class:`_CentrePlan` of the multi-indices ``betas`` (the rules of :func:`_economized`)."""
    P, d = len(betas), len(betas[0])
    iu, ju = np.triu_indices(d, 1)
    pair = {(int(i), int(j)): k for k, (i, j) in enumerate(zip(iu, ju))}
    slot = {t: k for k, t in enumerate(zip(*(a.tolist() for a in triples(d))))} if mixed and economize else {}
    kind = np.full(P, _KEPT)
    main_exps = np.zeros((P, d))
    main_factor, left_factor = np.zeros(P), np.ones(P)
    place = np.zeros((P, 1 + d + iu.size))
    triple_slot = np.full(P, -1)
    unit = np.ones((1, d))
    for p, beta in enumerate(betas):
        if not economize:
            continue
        # at unit radii _economized gives the factors of r^beta (left) and of r^(beta - odd) (main)
        odd, main, left = _economized(beta, unit)
        if len(odd) == 3 and odd in slot and sum(beta) == 3:
            kind[p], triple_slot[p] = _TRIPLE, slot[odd]
        elif len(odd) <= 1 or (len(odd) == 2 and mixed):
            kind[p] = _ECONOMIZED
            main_factor[p], left_factor[p] = float(main[0]), float(left[0])
            main_exps[p] = [b - 1 if i in odd else b for i, b in enumerate(beta)]
            place[p, 0 if not odd else 1 + odd[0] if len(odd) == 1 else 1 + d + pair[odd]] = 1.0
    exps = np.array(betas, dtype=float)
    coef = np.array([1.0 / math.prod(math.factorial(b) for b in beta) for beta in betas])
    weights = exps / exps.sum(axis=1, keepdims=True)
    return _CentrePlan(kind, exps, main_exps, (exps % 2 == 1).astype(float), main_factor, left_factor, coef,
                       weights, place, triple_slot)


def _economized(beta: tuple[int, ...], radius: np.ndarray) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """The part of :math:`\\delta^\\beta` on the box :math:`|\\delta_i| \\le r_i` that is multi-affine in the odd powers.

    Returns ``(odd, main, left)``: the variables of odd power, and ``(N,)``
    arrays with :math:`\\delta^\\beta = \\mathrm{main}\\prod_{i \\in \\mathrm{odd}}\\delta_i + \\rho`,
    :math:`|\\rho| \\le \\mathrm{left}`, for every point of the box.

    Notes
    -----
    The even powers together lie in :math:`[0, R_e]`, :math:`R_e = \\prod r_i^{\\beta_i}`
    over them: their product is :math:`R_e/2 \\pm R_e/2`. An odd power 1 is kept,
    and :math:`\\delta^3 = \\tfrac34 r^2\\delta \\pm \\tfrac14 r^3` (Chebyshev:
    :math:`x^3 - \\tfrac34 x = T_3(x)/4` on :math:`[-1, 1]`). With :math:`c = \\prod(3/4)` over
    the cubes, the kept part is at most :math:`c\\,r^\\beta` (times :math:`\\tfrac12` with even
    powers) and the rest at most :math:`r^\\beta (1 - c)`, or :math:`r^\\beta(1 - c/2)`
    with even powers. Powers above 4 are not split (``main`` 0, ``left`` the whole
    :math:`r^\\beta`).
    """
    N = radius.shape[0]
    full = np.prod(radius ** np.array(beta), axis=1)
    if max(beta) > 4:
        return (), np.zeros(N), full
    odd = tuple(i for i, b in enumerate(beta) if b % 2 == 1)
    even = [i for i, b in enumerate(beta) if b and b % 2 == 0]
    cubes = sum(1 for b in beta if b == 3)
    cfac = 0.75 ** cubes
    half = 0.5 if even else 1.0
    main = half * cfac * np.prod(radius ** np.array([b - 1 if b % 2 else b for b in beta]), axis=1)
    left = full * (1.0 - half * cfac)
    # the float products: a few ulps each, rounded outward (left up; main is exact up to its own error,
    # which the caller counts through the magnitude it moves)
    return odd, main, left * (1.0 + 8.0 * _U)


def _gamma_f(k: int) -> float:
    return k * _U / (1.0 - k * _U)


@functools.cache
def _multi_indices(d: int, order: int) -> tuple[tuple[int, ...], ...]:
    return tuple(beta for beta in itertools.product(range(order + 1), repeat=d) if sum(beta) <= order)
