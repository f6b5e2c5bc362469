"""Symmetries of a dynamics term: maps of the joint angles that leave its norm unchanged.

Two kinds are looked for on an exact trigonometric-polynomial form
(:class:`feasibility.interval.TrigPolynomial`):

* *flips* :math:`q_a \\to -q_a` of a set of coordinates. An arm whose links
  are mirror-symmetric about one plane of their frames (centre of mass in
  it, products of inertia across it zero) has :math:`M(sq) = SM(q)S` for a
  sign pattern :math:`s` and :math:`S = \\operatorname{diag}(s)`: the mirror
  image of the arm at :math:`q` is the arm at :math:`sq`;
* *half-turns* :math:`q_a \\to q_a + \\pi` of one coordinate. Where joint
  :math:`a`'s axis meets the previous joint's axis at a right angle (the
  shoulder of most arms), turning the arm beyond it by :math:`\\pi` about
  the axis reverses the previous axis and nothing else, so
  :math:`M(q + \\pi e_a) = SM(q)S`. A half-turn may come with flips of
  other coordinates (:math:`R_z(a)R_y(b)R_z(c) = R_z(a+\\pi)R_y(-b)R_z(c+\\pi)`:
  the link between is turned about its own axis, which a nearly symmetric
  link does not feel).

Then :math:`\\lambda(M)`, the Coriolis tensor norm and :math:`\\|G\\|`
take the same values at a point and its image, and a search need only cover
the part of the box that every point can be mapped into.

Real parameters are rarely exactly symmetric, and the departure is bounded
everywhere. A term :math:`\\prod_m \\varphi_m(q_m)` keeps or changes its sign
under a flip according to how many of its flipped factors are sines, and
under a half-turn according to the parity of its frequency in :math:`q_a`;
so each output :math:`X_o` splits into a part of the expected parity and one
of the other, and

.. math::

    |X_o(gq) - r_o X_o(q)| \\le 2\\Big(\\sum_{\\alpha \\text{ of wrong parity}} |a_\\alpha| + \\tau_o\\Big)
    \\quad\\text{for every } q,

:math:`r_o = \\prod s_j` over the joints indexing the entry (:math:`s_is_j` for
:math:`M_{ij}`, :math:`s_is_js_k` for :math:`\\Gamma_{ijk}`, :math:`s_i` for
:math:`G_i`), :math:`a_\\alpha` the coefficient enclosures (midpoint plus
radius) and :math:`\\tau_o` the form's uniform error. With
:math:`\\Delta(q) = X(gq) - S\\cdot X(q)` bounded entrywise so, every quantity
:math:`\\varphi` of the search (:math:`\\lambda_{\\max}`, :math:`-\\lambda_{\\min}`,
the spectral norm of a tensor, the 2-norm), invariant under :math:`S` and
1-Lipschitz in the Frobenius norm, satisfies
:math:`|\\varphi(X(gq)) - \\varphi(X(q))| \\le \\|\\Delta\\|_F`: the map's
*margin*, least over the sign patterns :math:`s`.

A group of flips is kept whole (every element's margin small) and written
in reduced form over GF(2): each generator flips one *pivot* coordinate that
no other generator flips, so the part of the box with every pivot at least
0 meets every orbit. A half-turn of a coordinate whose box is wider than
:math:`\\pi` maps :math:`[lo, hi - \\pi)` into :math:`[lo + \\pi, hi)`, so the part
with :math:`q_a \\ge hi - \\pi` is enough; the flips that go with a
half-turn change only coordinates that are neither pivots nor turned. An
interval wider than :math:`2\\pi` is first cut to :math:`2\\pi`: the forms are
exactly :math:`2\\pi`-periodic in every variable. :meth:`Symmetry.fold` maps a point
into the part searched; a bound over that part plus the margins of the maps
used bounds the whole box.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from .interval import TrigPolynomial, _gamma_f, down

#: Largest number of (flip, sign-pattern) pairs examined; beyond, no reflection is looked for.
MAX_PAIRS = 1 << 16


@dataclass(frozen=True)
class Symmetry:
    """Maps of the search box onto itself that leave the quantity unchanged up to a margin, and the part searched.

    Parameters
    ----------
    generators
        Flipped coordinates (positions in the search's coordinates) of each
        generator of a group of flips :math:`q_a \\to -q_a`.
    pivots
        The coordinate of each generator that no other generator flips.
    turns
        Coordinates reduced by the half-turn :math:`q_a \\to q_a + \\pi`.
    turn_flips
        For each half-turn, the coordinates flipped with it (symmetric about
        0, neither pivots nor turned; empty for a plain half-turn).
    periods
        Coordinates whose interval is wider than :math:`2\\pi`, cut to
        :math:`[hi_a - 2\\pi, hi_a]`: the form is :math:`2\\pi`-periodic in each
        variable, so this map is exact (no margin).
    margin
        Rigorous bound of how much the searched quantity can differ between
        a point of the box and its image in the part searched.
    joints
        The joint (configuration index) of each search coordinate, for messages.
    hi
        The upper end of the box in each search coordinate [rad].
    """

    generators: tuple[tuple[int, ...], ...]
    pivots: tuple[int, ...]
    turns: tuple[int, ...]
    turn_flips: tuple[tuple[int, ...], ...]
    periods: tuple[int, ...]
    margin: float
    joints: tuple[int, ...]
    hi: tuple[float, ...]

    def fold(self, x: np.ndarray) -> np.ndarray:
        """The image ``(d,)`` of a point of the box in the part searched (:meth:`reduced_box`).

        Parameters
        ----------
        x
            A point ``(d,)`` of the box, in the search coordinates [rad].
        """
        y = np.array(x, float)
        for flips, pivot in zip(self.generators, self.pivots):
            if y[pivot] < 0:
                y[list(flips)] = -y[list(flips)]

        def wrap(a: int) -> None:  # into [hi - 2 pi, hi] by whole turns (upwards only)
            hi = self.hi[a]
            if y[a] < hi - 2.0 * math.pi:
                y[a] = min(y[a] + 2.0 * math.pi * math.ceil((hi - 2.0 * math.pi - y[a]) / (2.0 * math.pi)), hi)

        for a, F in zip(self.turns, self.turn_flips):
            if a in self.periods:
                wrap(a)
            if y[a] < self.hi[a] - math.pi:
                y[a] = min(y[a] + math.pi, self.hi[a])
                y[list(F)] = -y[list(F)]
        for a in self.periods:
            if a not in self.turns:
                wrap(a)
        return y

    def reduced_box(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The part of the box that is searched: every pivot coordinate at least 0, every turned one at least
        :math:`hi_a - \\pi` and every cut one at least :math:`hi_a - 2\\pi` (rounded down).

        Parameters
        ----------
        lo, hi
            The box ``(d,)`` of the search coordinates [rad].
        """
        lo = np.array(lo, float)
        for a in self.pivots:
            lo[a] = max(float(lo[a]), 0.0)
        for a, turn in [(a, math.pi) for a in self.turns] + [(a, 2.0 * math.pi) for a in self.periods]:
            lo[a] = max(float(lo[a]), float(down(np.float64(hi[a] - turn))) - 4e-16 * max(1.0, abs(hi[a])))
        return lo, np.array(hi, float)

    def share(self, lo: np.ndarray, hi: np.ndarray) -> float:
        """Fraction of the volume of the box that is searched.

        Parameters
        ----------
        lo, hi
            The box ``(d,)`` of the search coordinates [rad].
        """
        rlo, rhi = self.reduced_box(lo, hi)
        return float(np.prod((rhi - rlo) / (np.asarray(hi) - np.asarray(lo))))

    def describe(self, lo: np.ndarray, hi: np.ndarray) -> str:
        """Plain words: the maps, with 1-based joint numbers, the share searched and the margin.

        Parameters
        ----------
        lo, hi
            The box ``(d,)`` of the search coordinates [rad].
        """
        parts = ["q_j -> -q_j for joints " + ", ".join(str(self.joints[a] + 1) for a in g) for g in self.generators]
        parts += [f"q_{self.joints[a] + 1} -> q_{self.joints[a] + 1} + pi"
                  + (" with q_j -> -q_j for joints " + ", ".join(str(self.joints[f] + 1) for f in F) if F else "")
                  for a, F in zip(self.turns, self.turn_flips)]
        if self.periods:
            parts.append("2 pi periodicity in joints " + ", ".join(str(self.joints[a] + 1) for a in self.periods))
        return (f"searched over {self.share(lo, hi):.3g} of the box's volume by symmetries of the dynamics "
                f"({'; '.join(parts)}); the rest differs by at most {self.margin:.2e}, added to every bound")


def parity_masses(tp: TrigPolynomial) -> np.ndarray:
    """Upper bounds ``(m, 2**d)`` of the coefficient magnitudes of each output, by the set of variables in sine.

    Column ``b`` holds the sum of :math:`|\\mathrm{mid}| + \\mathrm{rad}` over the
    terms whose factor is a sine exactly in the variables of the bits of ``b``
    (bit ``a``: variable ``a`` of :attr:`~feasibility.interval.TrigPolynomial.dims`).

    Parameters
    ----------
    tp
        The trigonometric polynomial.
    """
    terms = int(np.prod(tp.mid.shape[1:])) if tp.d else 1
    return (1.0 + _gamma_f(terms + 2)) * _classes(np.abs(tp.mid) + tp.rad) + 1e-300


def _sign_patterns(layout: np.ndarray, n: int) -> np.ndarray:
    """``(2**n, P)``: the sign :math:`r = \\prod s_j` of every entry of ``layout`` under every sign pattern of the joints."""
    S = np.array(list(itertools.product((1.0, -1.0), repeat=n)))
    pos = np.array(list(np.ndindex(*layout.shape)))  # (P, r): the joints of each entry
    return np.prod(S[:, pos], axis=-1)


def _best_margin(wrong_if_even: np.ndarray, wrong_if_odd: np.ndarray, tp: TrigPolynomial, layout: np.ndarray,
                 expected: np.ndarray, summed: int) -> float:
    """:math:`\\|\\Delta\\|_F` bound, least over the joints' sign patterns, from the outputs' wrong-parity masses.

    ``wrong_if_even`` (``wrong_if_odd``): ``(m,)`` mass of the terms that
    change sign (keep it) under the map, upper bounds from sums of at most
    ``summed`` non-negative floats each.
    """
    out = layout.reshape(-1)
    W = 2.0 * np.where(expected > 0, wrong_if_even[out], wrong_if_odd[out]) + 2.0 * tp.tau[out]  # (2^n, P)
    fro = np.sqrt(np.sum(W * W, axis=1))
    return float((1.0 + _gamma_f(summed + out.size + 8)) * np.min(fro) + 1e-300)


def _flip_margins(tp: TrigPolynomial, layout: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """The margin ``(2**d,)`` of every flip of the search coordinates (bit masks ``0 .. 2**d - 1``)."""
    d = tp.d
    masses = parity_masses(tp)  # (m, 2^d)
    bits = np.arange(1 << d)
    # the terms of class b change sign under the flip t when popcount(b & t) is odd
    odd = np.array([[bin(int(b) & int(t)).count("1") & 1 for b in bits] for t in bits], float)  # (t, b)
    changed = masses @ odd.T  # (m, t)
    kept = masses @ (1.0 - odd).T
    terms = int(np.prod(tp.mid.shape[1:]))
    return np.array([_best_margin(changed[:, t], kept[:, t], tp, layout, expected, terms + (1 << d))
                     for t in bits])


def _turn_margins(tp: TrigPolynomial, layout: np.ndarray, expected: np.ndarray, coords: list[int],
                  companions: list[int]) -> tuple[np.ndarray, list[tuple[int, ...]], np.ndarray]:
    """The margin ``(d,)`` of the best half-turn of each of ``coords`` (inf elsewhere), and the flips with it.

    The map is :math:`q_a \\to q_a + \\pi` together with :math:`q_f \\to -q_f` for
    ``f`` in a subset of ``companions`` (other than ``a``; the empty subset is
    the plain half-turn). A term changes sign under it when its frequency in
    :math:`q_a` is odd, times once for each companion in which it is a sine.
    Returns, for each ``a``, the least margin over the subsets, that subset,
    and the margin of the plain half-turn.
    """
    mag = np.abs(tp.mid) + tp.rad
    terms = int(np.prod(tp.mid.shape[1:]))
    d = tp.d
    margins = np.full(d, math.inf)
    plain = np.full(d, math.inf)
    best: list[tuple[int, ...]] = [()] * d
    for a in coords:
        # classes: sine or not in every variable (bits), and the parity of the frequency in q_a
        x = np.moveaxis(mag, a + 1, -1)
        k = np.array([0] + [j for j in range(1, tp.K[a] + 1) for _ in (0, 1)])
        sine = np.array([0] + [t for _ in range(1, tp.K[a] + 1) for t in (0, 1)])
        parts = [x[..., (k % 2 == o) & (sine == t)].sum(axis=-1) for o in (0, 1) for t in (0, 1)]
        by_axis = np.moveaxis(np.stack(parts, axis=-1).reshape(x.shape[:-1] + (2, 2)), (-2, -1), (0, a + 2))
        # by_axis: (odd, m, ..., sine_a, ...): the sine classes of the other axes follow
        masses = np.stack([_classes(by_axis[o], skip=a) for o in (0, 1)])  # (2, m, 2^d)
        bits = np.arange(1 << d)
        others = [f for f in companions if f != a]
        for F in itertools.chain.from_iterable(itertools.combinations(others, r) for r in range(len(others) + 1)):
            flip = sum(1 << f for f in F)
            par = np.array([bin(int(b) & flip).count("1") & 1 for b in bits])  # (2^d,)
            changed = masses[1][:, par == 0].sum(axis=1) + masses[0][:, par == 1].sum(axis=1)
            kept = masses[0][:, par == 0].sum(axis=1) + masses[1][:, par == 1].sum(axis=1)
            m = _best_margin(changed, kept, tp, layout, expected, terms + (1 << d))
            if not F:
                plain[a] = m
            if m < margins[a]:
                margins[a], best[a] = m, F
    return margins, best, plain


def _classes(mag: np.ndarray, skip: int | None = None) -> np.ndarray:
    """Magnitudes ``(m, B_1, ..., B_d)`` summed by the set of variables in sine: ``(m, 2**d)``, bit ``a`` variable ``a``.

    ``skip``: a variable whose axis already holds the two classes (not sine, sine).
    """
    d = mag.ndim - 1
    for a in range(d):
        if a == skip:
            continue
        x = np.moveaxis(mag, a + 1, -1)
        B = x.shape[-1]
        cos_slots = [0] + list(range(1, B, 2))  # constant and cos k q
        sin_slots = list(range(2, B, 2))
        parts = [x[..., cos_slots].sum(axis=-1), x[..., sin_slots].sum(axis=-1) if sin_slots else np.zeros(x.shape[:-1])]
        mag = np.moveaxis(np.stack(parts, axis=-1), -1, a + 1)
    # reverse the axes so that the C-order flattening puts variable 0 in the lowest bit
    return np.transpose(mag, [0] + list(range(d, 0, -1))).reshape(mag.shape[0], -1)


def _reduced_basis(group: set[int], priority: list[int]) -> tuple[list[int], list[int]]:
    """Generators of a group of bit masks in reduced form: each pivot bit is set in its own generator only.

    Pivots are taken in the order ``priority`` (coordinates listed first are preferred).
    """
    basis: list[int] = []
    pivots: list[int] = []
    for g in sorted(group):
        for b, p in zip(basis, pivots):
            if g >> p & 1:
                g ^= b
        if g == 0:
            continue
        p = next(a for a in priority if g >> a & 1)
        basis = [b ^ g if b >> p & 1 else b for b in basis]
        basis.append(g)
        pivots.append(p)
    return basis, pivots


def find_symmetry(tp: TrigPolynomial, layout: np.ndarray, n: int, lo: np.ndarray, hi: np.ndarray,
                  tolerance: float, point: np.ndarray | None = None) -> Symmetry | None:
    """Flips and half-turns of the search coordinates whose margins add up to at most ``tolerance``, or None.

    A flip may change only coordinates whose box is symmetric about 0
    (``lo == -hi``), so that it maps the box onto itself; a half-turn only a
    coordinate whose box is wider than :math:`\\pi`; an interval wider than
    :math:`2\\pi` is first cut to :math:`2\\pi` (exact, by periodicity). The group of flips is grown greedily, the flips tried in
    order of margin and one added when every element of the group it
    generates stays within the tolerance; half-turns are added in order of
    margin while the total stays within it.

    Parameters
    ----------
    tp
        Trigonometric form of the term, variables :attr:`~feasibility.interval.TrigPolynomial.dims`
        (the search coordinates).
    layout
        The output index of each entry of the quantity, an array of shape
        ``(n,) * r`` indexed by joints (``(n, n)`` for M, ``(n, n, n)`` for
        the Coriolis slices ``(k, i, j)``, ``(n,)`` for G).
    n
        Number of joints.
    lo, hi
        Box of the search coordinates [rad].
    tolerance
        Largest total margin accepted.
    point
        The best point known (search coordinates), if any: each flip is
        pivoted on the coordinate where it lies farthest from 0 relative to
        the box, so that the point and its mirror image lie apart, one of
        them outside the part searched.
    """
    d = tp.d
    if d == 0:
        return None
    width = hi - lo
    periods = [a for a in range(d) if width[a] > 2.0 * math.pi]
    if (1 << (d + n)) > MAX_PAIRS:  # too many sign patterns to look for maps: only the exact cuts
        if not periods:
            return None
        return Symmetry((), (), (), (), tuple(periods), 0.0, tuple(tp.dims), tuple(float(x) for x in hi))
    expected = _sign_patterns(layout, n)
    # a half-turn that would take off under 1% of the (cut) width is not worth its margin
    turnable = [a for a in range(d) if 1.01 * math.pi < min(width[a], 2.0 * math.pi)]
    symmetric = [a for a in range(d) if lo[a] == -hi[a] and hi[a] > 0]
    # coordinates a half-turn may flip along: symmetric, and not reduced by a half-turn themselves
    companions = [a for a in symmetric if a not in turnable]
    turn_margin, turn_flips, plain_margin = _turn_margins(tp, layout, expected, turnable, companions)
    turn_candidates = sorted((a for a in turnable if turn_margin[a] <= tolerance), key=lambda a: turn_margin[a])
    group = {0}
    flip_margin = np.zeros(1)
    if symmetric:
        flip_margin = _flip_margins(tp, layout, expected)
        allowed = sum(1 << a for a in symmetric)
        flips = sorted((t for t in range(1, 1 << d) if t & ~allowed == 0 and flip_margin[t] <= tolerance),
                       key=lambda t: (flip_margin[t], t))
        for t in flips:
            grown = group | {g ^ t for g in group}
            if t not in group and all(flip_margin[g] <= tolerance for g in grown):
                group = grown
    # pivots away from the coordinates the half-turns change
    reach = np.zeros(d) if point is None else -np.abs(np.asarray(point, float)) / np.maximum(hi, 1e-300)
    used = set(turn_candidates) | {f for a in turn_candidates for f in turn_flips[a]}
    priority = (sorted((a for a in range(d) if a not in used), key=lambda a: (reach[a], a))
                + sorted(used - set(turn_candidates)) + turn_candidates)
    basis, pivots = _reduced_basis(group, priority)
    margin = float(max(flip_margin[g] for g in group))
    turns: list[int] = []
    companion_flips: list[tuple[int, ...]] = []
    for a in turn_candidates:
        if a in pivots:
            continue
        F, cost = turn_flips[a], turn_margin[a]
        if any(f in pivots for f in F):
            F, cost = (), plain_margin[a]
        if margin + cost <= tolerance:
            turns.append(a)
            companion_flips.append(F)
            margin += float(cost)
    if not basis and not turns and not periods:
        return None
    generators = tuple(tuple(a for a in range(d) if b >> a & 1) for b in basis)
    return Symmetry(generators, tuple(pivots), tuple(turns), tuple(companion_flips), tuple(periods), float(margin),
                    tuple(tp.dims), tuple(float(x) for x in hi))
