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
    """The next float below ``x`` (one ulp outward for a lower end)."""
    return np.nextafter(x, -np.inf)


def up(x: np.ndarray) -> np.ndarray:
    """The next float above ``x`` (one ulp outward for an upper end)."""
    return np.nextafter(x, np.inf)


def from_point(x: np.ndarray | float) -> Pair:
    """The degenerate interval ``[x, x]`` of float values (exact: no rounding)."""
    arr = np.asarray(x, dtype=float)
    return arr, arr


def hull(a: Pair, b: Pair) -> Pair:
    """Smallest interval holding both."""
    return np.minimum(a[0], b[0]), np.maximum(a[1], b[1])


def mag(a: Pair) -> np.ndarray:
    """Magnitude :math:`\\max(|\\underline a|, |\\overline a|)`."""
    return np.maximum(np.abs(a[0]), np.abs(a[1]))


# --- arithmetic -----------------------------------------------------------------------------
def add(a: Pair, b: Pair) -> Pair:
    """:math:`[a] + [b]`, rounded outward."""
    return down(a[0] + b[0]), up(a[1] + b[1])


def sub(a: Pair, b: Pair) -> Pair:
    """:math:`[a] - [b]`, rounded outward."""
    return down(a[0] - b[1]), up(a[1] - b[0])


def neg(a: Pair) -> Pair:
    """:math:`-[a]` (exact)."""
    return -a[1], -a[0]


def scale(c: float, a: Pair) -> Pair:
    """:math:`c\\,[a]` for a float constant ``c``, rounded outward."""
    if c >= 0.0:
        return down(c * a[0]), up(c * a[1])
    return down(c * a[1]), up(c * a[0])


def mul(a: Pair, b: Pair) -> Pair:
    """:math:`[a][b]`: extreme of the four end products, rounded outward."""
    p1, p2, p3, p4 = a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    # 0 * inf gives nan; an unbounded factor makes the product unbounded
    if np.isnan(lo).any() or np.isnan(hi).any():
        lo = np.where(np.isnan(lo), -np.inf, lo)
        hi = np.where(np.isnan(hi), np.inf, hi)
    return down(lo), up(hi)


def div(a: Pair, b: Pair) -> Pair:
    """:math:`[a]/[b]`; the whole real line where :math:`0 \\in [b]`."""
    zero = (b[0] <= 0.0) & (b[1] >= 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        q1, q2, q3, q4 = a[0] / b[0], a[0] / b[1], a[1] / b[0], a[1] / b[1]
    lo = np.minimum(np.minimum(q1, q2), np.minimum(q3, q4))
    hi = np.maximum(np.maximum(q1, q2), np.maximum(q3, q4))
    lo = np.where(zero | np.isnan(lo), -np.inf, down(lo))
    hi = np.where(zero | np.isnan(hi), np.inf, up(hi))
    return lo, hi


def sqr(a: Pair) -> Pair:
    """:math:`[a]^2` (tight: :math:`[0, \\cdot]` when :math:`0 \\in [a]`), rounded outward."""
    l2, h2 = a[0] * a[0], a[1] * a[1]
    lo = np.where(a[0] >= 0.0, l2, np.where(a[1] <= 0.0, h2, 0.0))
    hi = np.maximum(l2, h2)
    return np.maximum(down(lo), 0.0), up(hi)


def sqrt(a: Pair) -> Pair:
    """:math:`\\sqrt{[a]}` over the non-negative part of ``[a]``; ``nan`` if all of it is negative."""
    lo = np.maximum(a[0], 0.0)
    with np.errstate(invalid="ignore"):
        hi = np.where(a[1] < 0.0, np.nan, a[1])
        return np.maximum(down(np.sqrt(lo)), 0.0), up(np.sqrt(hi))


def inv(a: Pair) -> Pair:
    """:math:`1/[a]`."""
    one = np.ones_like(a[0])
    return div((one, one), a)


def fabs(a: Pair) -> Pair:
    """:math:`|[a]|` (exact)."""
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
    """:math:`\\sin[a]`, rigorous (Arb end values, range test for the extrema)."""
    return sin_cos(a)[0]


def cos(a: Pair) -> Pair:
    """:math:`\\cos[a]`, rigorous (Arb end values, range test for the extrema)."""
    return sin_cos(a)[1]


# --- a small value class for readable code and tests -----------------------------------
@dataclass(frozen=True)
class Interval:
    """An array of intervals ``[lo, hi]`` (read-only arrays of one shape).

    Arithmetic operators and :meth:`sin`, :meth:`cos`, :meth:`sqrt` round
    outward, so the result contains every exact result for operands inside
    the operand intervals.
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
        """The degenerate interval ``[x, x]``."""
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
        """Elementwise ``lo <= x <= hi``."""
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
        """Enclosures of the outputs for inputs anywhere in the input intervals."""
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
_U = 2.0**-53


@dataclass(frozen=True)
class AffineForm:
    """First-order Taylor models of ``N`` boxes: :math:`f(q) \\in c + g^\\top (q - q_c) \\pm e`.

    For every point :math:`q` with :math:`|q_i - q_{c,i}| \\le r_i` the exact
    value lies within ``e`` of the affine function. Arrays: ``c`` ``(N, m)``,
    ``g`` ``(N, m, d)``, ``e`` ``(N, m)`` (``m`` outputs, ``d`` active
    inputs). ``share`` ``(N, m, d)`` splits the nonlinear part of ``e``
    among the inputs (a heuristic for where to split a box; not part of the
    guarantee).
    """

    c: np.ndarray
    g: np.ndarray
    e: np.ndarray
    share: np.ndarray

    def interval(self, r: np.ndarray) -> Pair:
        """Interval enclosure ``c -/+ (|g| r + e)`` for radii ``r`` of shape ``(N, d)``."""
        rho = SAFE * (np.einsum("nmd,nd->nm", np.abs(self.g), r) + self.e) + TINY
        return down(self.c - rho), up(self.c + rho)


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


IntervalFunction.affine = _affine  # type: ignore[attr-defined]
