"""Certified enclosures of the dynamics bounds by branch and bound.

:mod:`feasibility.bounds` finds :math:`\\overline M, \\underline M,
\\overline C, \\overline G, \\overline F` (Properties 2-3 of the paper) as values
attained at configurations: lower estimates of a supremum. This module
encloses each supremum (infimum) in an interval ``[lo, hi]``:

* ``lo`` (``hi`` for an infimum) is attained: the value at a configuration,
  bounded rigorously from the attained side;
* ``hi`` (``lo`` for an infimum) is a proven bound over the whole position
  box, obtained by interval arithmetic with outward rounding
  (:mod:`feasibility.interval`).

The box is split into sub-boxes. On each, a first-order Taylor model of the
dynamics term (:meth:`feasibility.interval.IntervalFunction.affine`)

.. math::

    X(q) \\in X_c + \\sum_i G_i\\,\\delta_i \\pm E, \\qquad
    \\delta = q - q_c,\\ |\\delta_i| \\le r_i

holds entrywise. The quantity bounded (:math:`\\lambda_{\\max}`,
:math:`-\\lambda_{\\min}`, :math:`\\|\\cdot\\|_2`, the tensor norm of the
Coriolis slices) is convex in :math:`X`, so over the affine part its maximum
is attained at one of the :math:`2^d` vertices of the radius box; the
remainder adds at most a norm of the entrywise bound :math:`E` (Weyl's
inequality). Eigenvalues of the float vertex matrices are made rigorous by a
residual bound. Boxes are processed best first (largest upper bound) in
batches and split along the dimension with the largest
:math:`r_i \\sum |G_i|`; a box whose upper bound is within the requested
relative gap of the best attained value is set aside. See
``docs/derivations/certified.rst`` for the derivations.

Structure used: a term that does not depend on a joint (casadi's structural
:func:`casadi.depends_on`) is bounded without that dimension; and
:math:`M(q)` and the Coriolis matrix do not depend on the coordinate of a
joint attached to the fixed base, because moving that joint moves the whole
arm rigidly and kinetic energy (hence :math:`M` and its Christoffel-type
factorisation) is invariant under rigid motions. That joint is fixed at 0
(``use_base_invariance``).
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable

import casadi as ca
import numpy as np

from ._arrays import readonly_vector as _ro
from .box import ConstraintBox
from .interval import (
    SAFE,
    TINY,
    AffineForm,
    IntervalFunction,
    TrigPolynomial,
    down,
    trig_degrees,
    up,
)

__all__ = ["CertifiedBound", "certify_bounds", "format_certified", "CertifySettings", "eig_bounds", "extreme_eig_perturbed"]

log = logging.getLogger(__name__)

_U = 2.0**-53
NAMES = ("M_max", "M_min", "m_max", "m_min", "C_max", "G_max", "F_max")


@dataclass(frozen=True)
class CertifiedBound:
    """An enclosure of one dynamics bound.

    Parameters
    ----------
    name
        ``"M_max"``, ``"M_min"``, ``"m_max"``, ``"m_min"``, ``"C_max"``, ``"G_max"`` or ``"F_max"``.
    kind
        ``"sup"`` or ``"inf"``: which extreme over the box is enclosed.
    enclosure
        ``(lo, hi)`` with ``lo <= extreme <= hi``. For a supremum ``lo`` is
        attained (at ``witness_q``) and ``hi`` is the proven bound; for an
        infimum the other way round.
    gap
        Relative width ``(hi - lo) / |attained end|``.
    certified
        True when the proven end is rigorous over the whole box: every part
        of the box was covered by a sub-box with a proven bound. It stays True
        when the time budget ran out; the gap then says how loose it is.
    converged
        Whether ``gap <= rel_gap`` was reached.
    boxes
        Number of sub-boxes bounded.
    time_s
        Wall time [s].
    note
        Plain words: method, assumptions, why not certified or not converged.
    witness_q
        Configuration [rad] where the attained end is attained.
    method
        Short name of the method.
    history
        ``(time_s, gap)`` pairs recorded during the search.
    """

    name: str
    kind: str
    enclosure: tuple[float, float]
    gap: float
    certified: bool
    converged: bool
    boxes: int
    time_s: float
    note: str = ""
    witness_q: np.ndarray | None = None
    method: str = ""
    history: tuple[tuple[float, float], ...] = field(default=(), repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "witness_q", _ro(self.witness_q))
        lo, hi = (float(x) for x in self.enclosure)
        if not lo <= hi:
            raise ValueError(f"enclosure of {self.name} has lo > hi: {self.enclosure!r}")
        object.__setattr__(self, "enclosure", (lo, hi))

    @property
    def proven(self) -> float:
        """The proven end: ``hi`` for a supremum, ``lo`` for an infimum."""
        return self.enclosure[1] if self.kind == "sup" else self.enclosure[0]

    @property
    def attained(self) -> float:
        """The attained end: ``lo`` for a supremum, ``hi`` for an infimum."""
        return self.enclosure[0] if self.kind == "sup" else self.enclosure[1]

    def contains(self, value: float) -> bool:
        """Whether ``value`` lies in the enclosure.

        Parameters
        ----------
        value
            The number to test.
        """
        return self.enclosure[0] <= value <= self.enclosure[1]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready ``{"enclosure": [lo, hi], "gap", "certified", "boxes", "time_s", ...}``.

        A non-finite end or gap (no bound) is ``None`` (JSON ``null``).
        """

        def num(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        return {
            "enclosure": [num(self.enclosure[0]), num(self.enclosure[1])],
            "gap": num(self.gap),
            "certified": self.certified,
            "converged": self.converged,
            "boxes": self.boxes,
            "time_s": self.time_s,
            "note": self.note,
            "method": self.method,
            "witness_q": None if self.witness_q is None else [float(x) for x in self.witness_q],
        }


@dataclass(frozen=True)
class CertifySettings:
    """Settings of the branch and bound.

    Parameters
    ----------
    batch
        Sub-boxes split per step (each gives two children, bounded together).
    max_grid_points
        Largest sampling grid for the exact trigonometric-polynomial form of
        a term (:class:`feasibility.interval.TrigPolynomial`); larger terms
        use Taylor models along the casadi graph.
    max_vertices_dim
        Up to this many active dimensions the affine part is maximised over
        all vertices; beyond, a first-order bound is used.
    max_sphere_dims
        C_max also branches over the unit velocity direction (exact in the
        limit) when the joints it depends on plus ``n - 1`` are at most this
        many; otherwise the tensor norm is bounded by the smallest norm of
        its three unfoldings (a relaxation with a gap that does not close).
    coriolis
        ``"christoffel"``: bound the Christoffel-symbol factorisation
        :math:`C_{ij} = \\sum_k \\Gamma_{ijk} v_k`,
        :math:`\\Gamma_{ijk} = \\tfrac12(\\partial_k M_{ij} + \\partial_j M_{ik} - \\partial_i M_{jk})`,
        from the exact trigonometric form of :math:`M`; Pinocchio's
        ``computeCoriolisMatrix`` is this factorisation, which is checked at
        sample configurations (falls back to ``"graph"`` if the check fails
        or :math:`M` has no trigonometric form). ``"graph"``: Taylor models
        along the casadi graph of :math:`C` (rigorous for that graph, but
        loose on deep graphs).
    use_base_invariance
        Drop the coordinate of joints attached to the fixed base from
        :math:`M` and :math:`C` (rigid-motion invariance, see the module notes).
    history_every_s
        Interval of the ``(time, gap)`` records.
    """

    batch: int = 256
    max_vertices_dim: int = 8
    max_grid_points: int = 400_000
    max_sphere_dims: int = 8
    coriolis: str = "christoffel"
    use_base_invariance: bool = True
    history_every_s: float = 1.0


# --- rigorous eigenvalue bounds of float symmetric matrices -------------------------
def _gamma(k: int) -> float:
    return k * _U / (1.0 - k * _U)


def eig_bounds(A: np.ndarray, full: bool = False):
    """Float eigenvalues of symmetric float matrices with a rigorous error bound.

    Parameters
    ----------
    A
        ``(..., n, n)`` symmetric float matrices (only the lower triangle is read).

    full
        Also return all eigenvalues and :math:`\\|F\\|_2`.

    Returns
    -------
    lam_min, lam_max, eps, X[, lam, f_norm]
        The computed extreme eigenvalues, a bound ``eps`` with
        :math:`|\\lambda_k(A) - \\hat\\lambda_k| \\le \\varepsilon` for every ``k``
        (sorted pairing), and the computed eigenvectors; with ``full`` also
        the computed eigenvalues (ascending) and the bound of
        :math:`\\|X^\\top X - I\\|_2`.

    Notes
    -----
    With :math:`R = AX - X\\hat\\Lambda`, :math:`F = X^\\top X - I` and the polar
    decomposition :math:`X = QP`,
    :math:`Q^\\top A Q - \\hat\\Lambda = Q^\\top R P^{-1} + (P-I)\\hat\\Lambda P^{-1} - \\hat\\Lambda (P-I)P^{-1}`,
    so Weyl's inequality gives
    :math:`\\varepsilon = (\\|R\\|_2 + 2\\|F\\|_2\\|\\hat\\Lambda\\|_2)/\\sqrt{1-\\|F\\|_2}`, using
    :math:`\\|P - I\\|_2 \\le \\|F\\|_2` and :math:`\\|P^{-1}\\|_2 \\le (1-\\|F\\|_2)^{-1/2}`.
    The float products carry the error :math:`\\gamma_{n+1}(|A||X| + |X||\\hat\\Lambda|)`
    and :math:`\\gamma_n |X|^\\top|X|` (Higham, *Accuracy and Stability of
    Numerical Algorithms*, eq. 3.13), bounded in the Frobenius norm.
    """
    A = np.tril(A) + np.swapaxes(np.tril(A, -1), -1, -2)
    n = A.shape[-1]
    lam, X = np.linalg.eigh(A)
    R = A @ X - X * lam[..., None, :]
    nA = np.linalg.norm(A, axis=(-2, -1))
    nX = np.linalg.norm(X, axis=(-2, -1))
    nL = np.max(np.abs(lam), axis=-1)
    r_norm = np.linalg.norm(R, axis=(-2, -1)) + _gamma(n + 1) * (nA * nX + nX * nL * math.sqrt(n))
    F = np.swapaxes(X, -1, -2) @ X - np.eye(n)
    f_norm = np.linalg.norm(F, axis=(-2, -1)) + _gamma(n + 1) * nX * nX
    f_norm = SAFE * f_norm + TINY
    with np.errstate(invalid="ignore", divide="ignore"):
        eps = SAFE * SAFE * (SAFE * r_norm + 2.0 * f_norm * nL) / np.sqrt(np.maximum(1.0 - f_norm, 0.0)) + TINY
    eps = np.where(f_norm < 0.5, eps, np.inf)
    eps = np.where(np.isfinite(lam).all(axis=-1), eps, np.inf)
    if full:
        return lam[..., 0], lam[..., -1], eps, X, lam, f_norm
    return lam[..., 0], lam[..., -1], eps, X


_SIGMAS = np.array([1.0, 0.5, 0.2, 0.1, 0.05, 0.02, 1e-2, 3e-3, 1e-3, 1e-4])


def extreme_eig_perturbed(lam: np.ndarray, X: np.ndarray, eps: np.ndarray, f_norm: np.ndarray, E: np.ndarray,
                          largest: bool) -> np.ndarray:
    """Rigorous bound of :math:`\\lambda_{\\max}(A + P)` (or :math:`-\\lambda_{\\min}`) for every :math:`|P| \\le E`.

    Parameters
    ----------
    lam, X, eps, f_norm
        From :func:`eig_bounds` (``full=True``) of the float matrices ``A`` ``(..., n, n)``.
    E
        Entrywise majorants ``(..., n, n)`` (broadcast against ``A``).
    largest
        Bound :math:`\\lambda_{\\max}` from above (True) or :math:`\\lambda_{\\min}` from below,
        returned negated (False).

    Notes
    -----
    With the polar factor :math:`Q` of :math:`X`, :math:`A + P` is similar to
    :math:`\\hat\\Lambda + F'` with :math:`|F'| \\le \\hat E = (|X| + \\eta)^\\top E (|X| + \\eta) + \\varepsilon`,
    :math:`\\eta = \\|X^\\top X - I\\|_2 \\ge \\|Q - X\\|_2`. Gershgorin's theorem for
    :math:`S^{-1}(\\hat\\Lambda + F')S`, :math:`S = \\mathrm{diag}(\\sigma, \\dots, 1, \\dots, \\sigma)` (1 at
    the extreme eigenvalue :math:`t`), bounds the extreme eigenvalue by
    :math:`\\max(\\hat\\lambda_t + \\hat E_{tt} + \\sigma\\sum_{k \\ne t}\\hat E_{tk},\\;
    \\max_{j \\ne t} \\hat\\lambda_j + \\sum_{k \\ne t}\\hat E_{jk} + \\hat E_{jt}/\\sigma)`; the
    best of a few :math:`\\sigma` is kept. A perturbation concentrated away from
    the extreme eigenvector then costs little, where Weyl's
    :math:`\\|E\\|_2` would count it in full.
    """
    n = lam.shape[-1]
    absX = np.abs(X) + f_norm[..., None, None]
    Eh = np.swapaxes(absX, -1, -2) @ E @ absX
    Eh = SAFE * (SAFE * Eh + eps[..., None, None]) + TINY
    t = n - 1 if largest else 0
    sgn = 1.0 if largest else -1.0
    lam_s = sgn * lam  # bound the largest of sgn * eigenvalues from above
    row_t = Eh[..., t, :]
    off_t = np.sum(row_t, axis=-1) - row_t[..., t]
    mask = np.ones(n, dtype=bool)
    mask[t] = False
    Eo = Eh[..., mask, :]  # rows j != t
    rest_o = np.sum(Eo[..., mask], axis=-1)  # columns k != t (the diagonal k = j included)
    col_t = Eo[..., t]
    sig = _SIGMAS.reshape((-1,) + (1,) * lam.ndim)  # (S, ..., 1)
    # each disc is lambda + (non-negative sum); 4u of every magnitude covers the rounding
    grow = 1.0 + 8.0 * _U
    lt = lam_s[..., t]
    disc_t = lt + grow * (row_t[..., t] + sig[..., 0] * off_t) + 4.0 * _U * np.abs(lt)
    lo_ = lam_s[..., mask]
    disc_o = np.max(lo_ + grow * (rest_o + col_t / sig) + 4.0 * _U * np.abs(lo_), axis=-1)
    best = np.min(np.maximum(disc_t, disc_o), axis=0)
    return up(up(best))


def _sym_majorant_norm(E: np.ndarray) -> np.ndarray:
    """Upper bound of :math:`\\|B\\|_2` for every matrix with :math:`|B| \\le E` (``(..., n, m)``).

    :math:`\\|B\\|_2 \\le \\||B|\\|_2 \\le \\|E\\|_2 \\le \\min(\\|E\\|_F, \\sqrt{\\|E\\|_1\\|E\\|_\\infty})`.
    """
    fro = np.sqrt(np.sum(E * E, axis=(-2, -1)))
    one = np.max(np.sum(E, axis=-2), axis=-1)
    inf = np.max(np.sum(E, axis=-1), axis=-1)
    return SAFE * np.minimum(fro, np.sqrt(one * inf)) + TINY


def _trig_form(f: ca.Function, dims: list[int], settings: CertifySettings) -> TrigPolynomial | None:
    """The exact trigonometric-polynomial form of ``f`` in ``dims`` when it exists and its grid is small enough."""
    deg = trig_degrees(f)
    if deg is None or not dims:
        return None
    D = deg.max(axis=0)
    if any(D[i] == 0 for i in dims) or any(D[i] > 0 for i in range(deg.shape[1]) if i not in dims):
        return None
    points = int(np.prod([2 * D[i] + 1 for i in dims]))
    if points > settings.max_grid_points:
        log.info("%s: trigonometric grid of %d points is too large; using graph Taylor models", f.name(), points)
        return None
    return TrigPolynomial(f, dims)


class _UpperTriangle:
    """Taylor models of a symmetric matrix function from those of its upper triangle, in column-major layout."""

    def __init__(self, tp: TrigPolynomial, n: int) -> None:
        self.tp = tp
        tri = {}
        for j in range(n):
            for i in range(j + 1):
                tri[(i, j)] = len(tri)
        self.index = np.array([tri[(min(i, j), max(i, j))] for j in range(n) for i in range(n)])

    def affine(self, centre: np.ndarray, radius: np.ndarray) -> AffineForm:
        A = self.tp.taylor_model(centre, radius)
        k = self.index
        return AffineForm(A.c[:, k], A.g[:, k], A.e[:, k], A.share[:, k])


class _Christoffel:
    """Christoffel symbols :math:`\\Gamma_{ijk}` (:math:`j \\le k`) of :math:`M` as one trigonometric polynomial."""

    def __init__(self, trigM: "_UpperTriangle", n: int, dims: list[int]) -> None:
        tp = trigM.tp
        tri = trigM.index.reshape(n, n).T  # tri[i, j]: output of M_ij in the upper-triangle polynomial
        pos = {q: a for a, q in enumerate(dims)}
        dM = {q: tp.derivative(a) for q, a in pos.items()}
        shape = tp.mid.shape[1:]
        zero = np.zeros(shape)

        def term(m: int, a: int, b: int) -> tuple[np.ndarray, np.ndarray, float]:
            if m not in dM:
                return zero, zero, 0.0
            o = tri[a, b]
            return dM[m].mid[o], dM[m].rad[o], float(dM[m].tau[o])

        keys, mids, rads, taus = [], [], [], []
        for i in range(n):
            for j in range(n):
                for k in range(j, n):
                    (A, rA, tA), (B, rB, tB), (Cm, rC, tC) = term(k, i, j), term(j, i, k), term(i, j, k)
                    mid = 0.5 * ((A + B) - Cm)
                    rad = 0.5 * (rA + rB + rC) + _U * (np.abs(A) + np.abs(B) + np.abs(Cm))
                    keys.append((i, j, k))
                    mids.append(mid)
                    rads.append(SAFE * rad + TINY)
                    taus.append(SAFE * 0.5 * (tA + tB + tC) + TINY)
        self.tp = TrigPolynomial.from_coefficients(np.array(mids), np.array(rads), np.array(taus), tp.K, dims, tp.n_in)
        index = {key: a for a, key in enumerate(keys)}
        # slice k, entry (i, j) = Gamma_{i, min(j,k), max(j,k)}
        self.index = np.array([[[index[(i, min(j, k), max(j, k))] for j in range(n)] for i in range(n)] for k in range(n)])


# --- the quantities -----------------------------------------------------------------------
class _Quantity:
    """A maximisation problem over a position box: bound on sub-boxes, value at points."""

    name = ""
    kind = "sup"
    method = ""

    def __init__(self, d: int, settings: CertifySettings) -> None:
        self.d = d
        self.settings = settings
        self.use_vertices = d <= settings.max_vertices_dim
        signs = np.array(list(itertools.product((-1.0, 1.0), repeat=d))) if self.use_vertices else np.zeros((0, d))
        self.signs = signs  # (V, d)

    def upper(self, centre: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rigorous upper bounds of the maximised quantity on boxes; and split scores ``(N, d)``."""
        raise NotImplementedError

    def value(self, q: np.ndarray) -> np.ndarray:
        """Float values at configurations ``(N, d)`` (witness candidates)."""
        raise NotImplementedError

    def attained_lower(self, q: np.ndarray) -> float:
        """Rigorous lower bound of the maximised quantity at one configuration ``(d,)``."""
        raise NotImplementedError


def _vertex_offsets(G: np.ndarray, radius: np.ndarray, signs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``sum_i G_i s_i r_i`` for every vertex, and the bound of their float rounding.

    ``G`` is ``(N, m, d)``; returns ``(N, V, m)`` offsets and ``(N, m)``
    rounding bounds (sum of ``d`` rounded products, Higham's gamma).
    """
    Gr = G * radius[:, None, :]
    off = np.einsum("nmd,vd->nvm", Gr, signs)
    err = _gamma(2 * G.shape[-1] + 2) * np.sum(np.abs(Gr), axis=-1)
    return off, SAFE * err + TINY


def _first_order_spread(G: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Entrywise bound of :math:`|\\sum_i G_i \\delta_i|` for :math:`|\\delta_i| \\le r_i` (``(N, m)``)."""
    return SAFE * np.einsum("nmd,nd->nm", np.abs(G), radius) + TINY


class _Eigen(_Quantity):
    """:math:`\\lambda_{\\max}(M)` (``largest``) or :math:`-\\lambda_{\\min}(M)` on the box."""

    def __init__(self, fM: ca.Function, n: int, dims: list[int], fixed: np.ndarray, largest: bool,
                 settings: CertifySettings, trig: "_UpperTriangle | None" = None) -> None:
        super().__init__(len(dims), settings)
        self.fM = fM
        self.iM = IntervalFunction(fM)
        self.trig = trig
        self.n = n
        self.dims = dims
        self.fixed = fixed
        self.largest = largest
        self.name = "M_max" if largest else "M_min"
        self.kind = "sup" if largest else "inf"
        self.method = (
            ("exact trigonometric-polynomial form, second-order expansion" if trig else "first-order Taylor models")
            + ", vertex maximisation, rigorous eigenvalue residual bounds"
        )

    def _full(self, qd: np.ndarray) -> np.ndarray:
        q = np.broadcast_to(self.fixed, (qd.shape[0], self.fixed.size)).copy()
        q[:, self.dims] = qd
        return q

    def _sign(self, x: np.ndarray) -> np.ndarray:
        return x if self.largest else -x

    def upper(self, centre, radius):
        N, n = centre.shape[0], self.n
        if self.trig is not None:
            A = self.trig.affine(centre, radius)
        else:
            qc = self._full(centre)
            rad = np.zeros_like(qc)
            rad[:, self.dims] = radius
            (A,) = self.iM.affine([qc], [rad], [(0, i) for i in self.dims])
        Mc = A.c.reshape(N, n, n).swapaxes(1, 2)  # column-major nonzeros -> (row, col)
        G = A.g.reshape(N, n, n, self.d).swapaxes(1, 2)
        E = A.e.reshape(N, n, n).swapaxes(1, 2)
        Gf = G.reshape(N, n * n, self.d)
        if self.use_vertices:
            off, err = _vertex_offsets(Gf, radius, self.signs)
            V = off.shape[1]
            Av = Mc[:, None] + off.reshape(N, V, n, n)
            E = E + err.reshape(N, n, n) + _U * np.abs(Mc) + _U * np.max(np.abs(Av), axis=1)
            lmin, lmax, eps, X, lam, fn = eig_bounds(Av, full=True)
            E = np.maximum(E, E.swapaxes(1, 2))
            ext = up(lmax + eps) if self.largest else up(eps - lmin)
            weyl = up(np.max(ext, axis=1) + _sym_majorant_norm(E))
            gersh = np.max(extreme_eig_perturbed(lam, X, eps, fn, E[:, None], self.largest), axis=1)
        else:
            lmin, lmax, eps, X, lam, fn = eig_bounds(Mc, full=True)
            spread = _first_order_spread(Gf, radius).reshape(N, n, n)
            E = E + spread
            E = np.maximum(E, E.swapaxes(1, 2))
            ext = up(lmax + eps) if self.largest else up(eps - lmin)
            weyl = up(ext + _sym_majorant_norm(E))
            gersh = extreme_eig_perturbed(lam, X, eps, fn, E, self.largest)
        # both are rigorous (every float step rounded up): keep the smaller
        ub = np.minimum(weyl, gersh)
        score = np.sum(A.share, axis=1) + 1e-9 * radius * np.sum(np.abs(Gf), axis=1)
        return np.where(np.isnan(ub), np.inf, ub), score

    def value(self, q):
        N, n = q.shape[0], self.n
        Ms = np.array(self.fM.map(N)(self._full(q).T)).reshape(n, N, n).transpose(1, 0, 2)
        lam = np.linalg.eigvalsh(Ms)
        return self._sign(lam[:, -1] if self.largest else lam[:, 0])

    def attained_lower(self, q):
        qc = self._full(q[None, :])
        (A,) = self.iM.affine([qc], [np.zeros_like(qc)], [])
        n = self.n
        Mc = A.c.reshape(1, n, n).swapaxes(1, 2)
        E = A.e.reshape(1, n, n).swapaxes(1, 2)
        E = np.maximum(E, E.swapaxes(1, 2))
        lmin, lmax, eps, _ = eig_bounds(Mc)
        # attained end: a lower bound of the maximised quantity at q (Weyl, point enclosure)
        weyl = (lmax - eps - _sym_majorant_norm(E)) if self.largest else (-lmin - eps - _sym_majorant_norm(E))
        return float(down(down(weyl))[0])


class _Gravity(_Quantity):
    """:math:`\\|G(q)\\|_2` on the box."""

    name = "G_max"
    method = "first-order Taylor models, vertex maximisation of the Euclidean norm"

    def __init__(self, fG: ca.Function, n: int, dims: list[int], fixed: np.ndarray, settings: CertifySettings,
                 trig: TrigPolynomial | None = None) -> None:
        super().__init__(len(dims), settings)
        self.fG, self.iG, self.n, self.dims, self.fixed = fG, IntervalFunction(fG), n, dims, fixed
        self.trig = trig
        if trig is not None:
            self.method = "exact trigonometric-polynomial form, second-order expansion, vertex maximisation of the Euclidean norm"

    _full = _Eigen._full

    def upper(self, centre, radius):
        N = centre.shape[0]
        if self.trig is not None:
            A = self.trig.taylor_model(centre, radius)
        else:
            qc = self._full(centre)
            rad = np.zeros_like(qc)
            rad[:, self.dims] = radius
            (A,) = self.iG.affine([qc], [rad], [(0, i) for i in self.dims])
        if self.d == 0:
            norms = np.sqrt(np.sum(A.c * A.c, axis=1))
            e = A.e + _U * np.abs(A.c)
        elif self.use_vertices:
            off, err = _vertex_offsets(A.g, radius, self.signs)
            Gv = A.c[:, None, :] + off
            norms = np.max(np.sqrt(np.sum(Gv * Gv, axis=2)), axis=1)
            e = A.e + err + _U * (np.abs(A.c) + np.max(np.abs(Gv), axis=1))
        else:
            norms = np.sqrt(np.sum(A.c * A.c, axis=1)) + np.sqrt(np.sum(_first_order_spread(A.g, radius) ** 2, axis=1))
            e = A.e + _U * np.abs(A.c)
        ub = up(up(SAFE * (SAFE * norms + SAFE * np.sqrt(np.sum(e * e, axis=1)) + TINY)))
        score = np.sum(A.share, axis=1) + 1e-9 * radius * np.sum(np.abs(A.g), axis=1)
        return np.where(np.isnan(ub), np.inf, ub), score

    def value(self, q):
        N = q.shape[0]
        Gs = np.array(self.fG.map(N)(self._full(q).T)).T
        return np.linalg.norm(Gs, axis=1)

    def attained_lower(self, q):
        qc = self._full(q[None, :])
        (A,) = self.iG.affine([qc], [np.zeros_like(qc)], [])
        # |x| >= |c| - |x - c|; the float norm of c is within a relative (n+1)u of the exact one
        nc = np.sqrt(np.sum(A.c * A.c)) * (1.0 - _gamma(2 * self.n + 4))
        return float(down(down(nc - SAFE * np.sqrt(np.sum(A.e * A.e)) - TINY)))


class _Coriolis(_Quantity):
    """:math:`\\max_{\\|v\\|=1}\\|C(q, v)\\|_2` on the box: the spectral norm of the slice tensor.

    With :math:`T_{ijk} = (C_k)_{ij}`, :math:`C(q,v) = \\sum_k v_k C_k(q)`, the
    quantity is :math:`\\|T\\|_\\sigma = \\max_{\\|x\\|=\\|y\\|=\\|v\\|=1} \\sum T_{ijk} y_i x_j v_k`,
    bounded by the spectral norms of the three unfoldings of :math:`T`.
    """

    name = "C_max"
    method = "first-order Taylor models of C(q, e_k), vertex maximisation, unfolding norms of the slice tensor"

    def __init__(self, fC: ca.Function, n: int, dims: list[int], fixed: np.ndarray, settings: CertifySettings,
                 christoffel: _Christoffel | None = None) -> None:
        super().__init__(len(dims), settings)
        self.fC, self.iC, self.n, self.dims, self.fixed = fC, IntervalFunction(fC), n, dims, fixed
        self.eye = np.eye(n)
        self.chr = christoffel
        if christoffel is not None:
            self.method = ("Christoffel symbols from the exact trigonometric form of M, second-order expansion, "
                           "vertex maximisation, unfolding norms of the slice tensor")

    _full = _Eigen._full

    def _slices_affine(self, centre, radius):
        """Taylor models of the slices: ``c`` ``(N, k, i, j)``, ``g`` ``(N, k, i, j, d)``, ``e`` like ``c``."""
        N, n = centre.shape[0], self.n
        if self.chr is not None:
            A = self.chr.tp.taylor_model(centre, radius)
            k = self.chr.index  # (k, i, j)
            return A.c[:, k], A.g[:, k], A.e[:, k], A.share[:, k]
        qc = np.repeat(self._full(centre), n, axis=0)
        rad = np.zeros_like(qc)
        if self.d:
            rad[:, self.dims] = np.repeat(radius, n, axis=0)
        V = np.tile(self.eye, (N, 1))
        (A,) = self.iC.affine([qc, V], [rad, np.zeros_like(V)], [(0, i) for i in self.dims])
        c = A.c.reshape(N, n, n, n).swapaxes(2, 3)
        g = A.g.reshape(N, n, n, n, self.d).swapaxes(2, 3)
        e = A.e.reshape(N, n, n, n).swapaxes(2, 3)
        share = A.share.reshape(N, n, n, n, self.d)
        return c, g, e, share

    @staticmethod
    def _unfold_norm_upper(T: np.ndarray) -> np.ndarray:
        """Rigorous upper bound of :math:`\\|T\\|_\\sigma` for float tensors ``(..., k, i, j)``: the smallest unfolding norm."""
        n = T.shape[-1]
        P1 = np.einsum("...kij,...kil->...jl", T, T)  # sum_k C_k^T C_k
        P2 = np.einsum("...kij,...klj->...il", T, T)  # sum_k C_k C_k^T
        P3 = np.einsum("...kij,...lij->...kl", T, T)  # Gram matrix of the slices
        P = np.stack([P1, P2, P3], axis=-3)
        _, lmax, eps, _ = eig_bounds(P)
        fro2 = np.sum(T * T, axis=(-3, -2, -1))
        # each Gram entry is a sum of n^2 rounded products: error <= gamma |T||T| <= gamma ||T||_F^2
        lam = lmax + eps + _gamma(n * n + 1) * SAFE * fro2[..., None]
        return SAFE * np.sqrt(np.maximum(np.min(lam, axis=-1), 0.0)) + TINY

    @staticmethod
    def _majorant_norm(E: np.ndarray) -> np.ndarray:
        """Upper bound of :math:`\\|B\\|_\\sigma` for every tensor with :math:`|B| \\le E`."""
        fro = np.sqrt(np.sum(E * E, axis=(-3, -2, -1)))
        P1 = np.einsum("...kij,...kil->...jl", E, E)
        P2 = np.einsum("...kij,...klj->...il", E, E)
        P3 = np.einsum("...kij,...lij->...kl", E, E)
        rows = np.minimum(np.minimum(P1.sum(-1).max(-1), P2.sum(-1).max(-1)), P3.sum(-1).max(-1))
        return SAFE * SAFE * np.minimum(fro, np.sqrt(SAFE * rows)) + TINY

    def upper(self, centre, radius):
        N, n = centre.shape[0], self.n
        c, g, e, share = self._slices_affine(centre, radius)
        if self.use_vertices and self.d:
            gf = g.reshape(N, n**3, self.d)
            off, err = _vertex_offsets(gf, radius, self.signs)
            Tv = c.reshape(N, 1, n**3) + off
            e = e + err.reshape(e.shape) + _U * (np.abs(c) + np.max(np.abs(Tv), axis=1).reshape(e.shape))
            nv = self._unfold_norm_upper(Tv.reshape(N, -1, n, n, n))
            bound = np.max(nv, axis=1)
        else:
            bound = self._unfold_norm_upper(c)
            if self.d:
                e = e + _first_order_spread(g.reshape(N, n**3, self.d), radius).reshape(e.shape)
        ub = up(up(SAFE * (bound + self._majorant_norm(e))))
        score = np.sum(share, axis=(1, 2, 3)) + 1e-9 * radius * np.sum(np.abs(g), axis=(1, 2, 3)) if self.d else np.zeros((N, 0))
        return np.where(np.isnan(ub), np.inf, ub), score

    def _slices(self, q: np.ndarray) -> np.ndarray:
        N, n = q.shape[0], self.n
        qq = np.repeat(self._full(q), n, axis=0)
        V = np.tile(self.eye, (N, 1))
        out = np.array(self.fC.map(N * n)(qq.T, V.T))  # (n, N*n*n): column (b*n + k)*n + j
        return out.reshape(n, N, n, n).transpose(1, 2, 0, 3)  # (N, k, i, j)

    @staticmethod
    def _hopm(T: np.ndarray, iters: int = 30) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Alternating power iterations for :math:`\\max y^\\top (\\sum_k v_k C_k) x`; value and unit ``v, x, y``."""
        N, n = T.shape[0], T.shape[1]
        # start from the best slice's leading singular pair
        norms = np.linalg.norm(T, ord=2, axis=(2, 3))
        k0 = np.argmax(norms, axis=1)
        U, _, Vt = np.linalg.svd(T[np.arange(N), k0])
        x, y = Vt[:, 0, :], U[:, :, 0]
        v = np.einsum("nkij,ni,nj->nk", T, y, x)
        v /= np.linalg.norm(v, axis=1, keepdims=True) + 1e-300
        for _ in range(iters):
            Cv = np.einsum("nkij,nk->nij", T, v)
            x = np.einsum("nij,ni->nj", Cv, y)
            x /= np.linalg.norm(x, axis=1, keepdims=True) + 1e-300
            y = np.einsum("nij,nj->ni", Cv, x)
            y /= np.linalg.norm(y, axis=1, keepdims=True) + 1e-300
            v = np.einsum("nkij,ni,nj->nk", T, y, x)
            v /= np.linalg.norm(v, axis=1, keepdims=True) + 1e-300
        val = np.einsum("nkij,ni,nj,nk->n", T, y, x, v)
        return val, v, x, y

    def value(self, q):
        T = self._slices(q)
        val, *_ = self._hopm(T)
        # a local maximum of the multilinear form; the slice norms are attained values too
        single = np.max(np.linalg.norm(T, ord=2, axis=(2, 3)), axis=1)
        return np.maximum(val, single)

    def attained_lower(self, q):
        n = self.n
        c, _, e, _ = self._slices_affine(q[None, :], np.zeros((1, self.d)))
        val, v, x, y = self._hopm(c)
        v, x, y = v[0], x[0], y[0]
        T, E = c[0], e[0]
        s = float(np.einsum("kij,i,j,k->", T, y, x, v))
        mag = float(np.einsum("kij,i,j,k->", np.abs(T), np.abs(y), np.abs(x), np.abs(v)))
        err = float(np.einsum("kij,i,j,k->", E, np.abs(y), np.abs(x), np.abs(v)))
        lower = s - _gamma(n**3 + 3 * n + 4) * SAFE * mag - SAFE * err
        norms = np.linalg.norm(v) * np.linalg.norm(x) * np.linalg.norm(y) * (1.0 + _gamma(3 * n + 6))
        return float(down(down(lower / norms)))


class _CoriolisSphere(_Quantity):
    """:math:`\\|C(q, u)\\|_2` over the box and the unit sphere, branching over both.

    A unit :math:`u` whose largest entry in magnitude is :math:`u_j` is
    :math:`v/\\|v\\|` with :math:`v = u/|u_j|` on the face :math:`v_j = \\pm 1` of the cube
    :math:`[-1, 1]^n`; :math:`\\|C(q, -v)\\| = \\|C(q, v)\\|`, so the faces
    :math:`v_j = 1` suffice. On a sub-box of :math:`(q, v)`,
    :math:`\\|C(q, u)\\|_2 \\le \\max \\|C(q, v)\\|_2 / \\min \\|v\\|`, and
    :math:`\\|\\sum_k v_k C_k(q)\\|_2` is convex in the affine part of :math:`q` for fixed
    :math:`v` and convex in :math:`v` for fixed :math:`q`, so its maximum over the
    product of radius boxes is at a vertex.
    """

    name = "C_max"
    method = "first-order Taylor models of C(q, e_k), vertex maximisation over (q, v) boxes, sphere split by cube faces"

    def __init__(self, coriolis: _Coriolis) -> None:
        self.cor = coriolis
        self.n = coriolis.n
        self.dq = coriolis.d
        _Quantity.__init__(self, coriolis.d + coriolis.n, coriolis.settings)
        self.qsigns = np.array(list(itertools.product((-1.0, 1.0), repeat=self.dq))).reshape(-1, self.dq)
        self.vsigns = np.array(list(itertools.product((-1.0, 1.0), repeat=self.n)))
        self.dims, self.fixed = coriolis.dims, coriolis.fixed

    def _full(self, x: np.ndarray) -> np.ndarray:
        return self.cor._full(x[:, : self.dq])

    def roots(self, lo_q: np.ndarray, hi_q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        out = []
        for j in range(self.n):
            vlo, vhi = -np.ones(self.n), np.ones(self.n)
            vlo[j] = 1.0
            out.append((np.concatenate([lo_q, vlo]), np.concatenate([hi_q, vhi])))
        return out

    def to_face(self, q: np.ndarray, v: np.ndarray | None) -> np.ndarray:
        """A witness ``(q, v)`` in the box coordinates (``v`` scaled onto its face)."""
        if v is None:
            v = np.eye(self.n)[0]
        j = int(np.argmax(np.abs(v)))
        return np.concatenate([q, v / v[j]])

    def upper(self, centre, radius):
        N, n, dq = centre.shape[0], self.n, self.dq
        qc, qr = centre[:, :dq], radius[:, :dq]
        vc, vr = centre[:, dq:], radius[:, dq:]
        c, g, e, share = self.cor._slices_affine(qc, qr)
        if dq:
            gf = g.reshape(N, n**3, dq)
            off, err = _vertex_offsets(gf, qr, self.qsigns)
            Tq = c.reshape(N, 1, n**3) + off
            e = e + err.reshape(e.shape) + _U * (np.abs(c) + np.max(np.abs(Tq), axis=1).reshape(e.shape))
        else:
            Tq = c.reshape(N, 1, n**3)
        Tq = Tq.reshape(N, -1, n, n, n)
        vv = vc[:, None, :] + self.vsigns[None] * vr[:, None, :]  # (N, Vv, n)
        K = np.einsum("nakij,nbk->nabij", Tq, vv)
        KtK = np.einsum("nabij,nabil->nabjl", K, K)
        _, lmax, eps, _ = eig_bounds(KtK)
        fro2 = np.sum(K * K, axis=(-2, -1))
        # K and K^T K are sums of n rounded products: gamma terms in the Frobenius norm
        absK = np.einsum("nakij,nbk->nabij", np.abs(Tq), np.abs(vv))
        kerr = _gamma(n + 2) * SAFE * np.sqrt(np.sum(absK * absK, axis=(-2, -1)))
        lam = lmax + eps + _gamma(n + 2) * SAFE * fro2
        norms = SAFE * np.sqrt(np.maximum(lam, 0.0)) + kerr + TINY
        top = np.max(norms.reshape(N, -1), axis=1)
        vmag = np.maximum(np.abs(vc - vr), np.abs(vc + vr))
        Emat = np.einsum("nkij,nk->nij", e, vmag)
        rem = SAFE * SAFE * np.sqrt(np.sum(Emat * Emat, axis=(1, 2))) + TINY
        vmig = np.where((vc - vr) * (vc + vr) <= 0, 0.0, np.minimum(np.abs(vc - vr), np.abs(vc + vr)))
        vmin = np.sqrt(np.sum(vmig * vmig, axis=1)) * (1.0 - _gamma(n + 2))
        ub = up(up(SAFE * (top + rem)) / vmin)
        qscore = np.einsum("nkijd,nk->nd", share, vmag) if dq else np.zeros((N, 0))
        vnorm2 = np.sum(vc * vc, axis=1, keepdims=True)
        vscore = top[:, None] * (np.abs(vc) * vr + vr * vr) / vnorm2
        score = np.concatenate([qscore, vscore], axis=1) + 1e-12 * radius
        return np.where(np.isnan(ub), np.inf, ub), score

    def value(self, x):
        n, dq = self.n, self.dq
        T = self.cor._slices(x[:, :dq])
        u = x[:, dq:] / np.linalg.norm(x[:, dq:], axis=1, keepdims=True)
        Cu = np.einsum("nkij,nk->nij", T, u)
        return np.linalg.norm(Cu, ord=2, axis=(1, 2))

    def attained_lower(self, x):
        return self.cor.attained_lower(x[: self.dq])


# --- branch and bound -----------------------------------------------------------------------
@dataclass
class _Outcome:
    lower: float
    upper: float
    witness: np.ndarray | None
    boxes: int
    time_s: float
    converged: bool
    history: list[tuple[float, float]]


def _branch_and_bound(problem: _Quantity, roots: list[tuple[np.ndarray, np.ndarray]], budget_s: float,
                      rel_gap: float, starts: list[np.ndarray], say: Callable[[str], None]) -> _Outcome:
    """Best-first branch and bound of ``sup problem`` over the union of the ``roots`` boxes."""
    start = time.perf_counter()
    d = problem.d
    settings = problem.settings
    counter = itertools.count()
    history: list[tuple[float, float]] = []

    # witness candidates: the given starts and the box centre
    cand = [0.5 * (lo + hi) for lo, hi in roots] + [s for s in starts if s is not None]
    Q = np.array(cand).reshape(len(cand), d)
    vals = problem.value(Q)
    best = int(np.argmax(vals))
    L, Lq = float(vals[best]), Q[best].copy()

    def bound_boxes(blo: np.ndarray, bhi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        centre = 0.5 * blo + 0.5 * bhi
        centre = np.clip(centre, blo, bhi)
        radius = np.maximum(up(bhi - centre), up(centre - blo)) if d else np.zeros((blo.shape[0], 0))
        ub, score = problem.upper(centre, radius)
        return ub, score, centre, radius

    rlo = np.array([r[0] for r in roots]).reshape(len(roots), d)
    rhi = np.array([r[1] for r in roots]).reshape(len(roots), d)
    ub0, score0, _, _ = bound_boxes(rlo, rhi)
    boxes = len(roots)
    heap: list = [(-float(ub0[i]), next(counter), rlo[i].copy(), rhi[i].copy(), score0[i]) for i in range(len(roots))]
    heapq.heapify(heap)
    set_aside = -np.inf
    last_hist = -np.inf

    def current_upper() -> float:
        top = -heap[0][0] if heap else -np.inf
        return max(top, set_aside)

    def gap_of(U: float) -> float:
        return (U - L) / max(abs(L), 1e-300)

    while True:
        U = current_upper()
        now = time.perf_counter() - start
        if now - last_hist >= settings.history_every_s:
            history.append((now, gap_of(U)))
            last_hist = now
        if U <= L + rel_gap * abs(L) or not heap or d == 0:
            break
        if now >= budget_s:
            break
        threshold = L + rel_gap * abs(L)
        picked = []
        while heap and len(picked) < settings.batch:
            item = heapq.heappop(heap)
            if -item[0] <= threshold:
                set_aside = max(set_aside, -item[0])
                continue
            picked.append(item)
        if not picked:
            continue
        parent_ub = np.array([-p[0] for p in picked])
        plo = np.array([p[2] for p in picked])
        phi = np.array([p[3] for p in picked])
        pscore = np.array([p[4] for p in picked])
        k = np.argmax(pscore, axis=1)
        # a dimension with no width left cannot be split: take the widest
        widths = phi - plo
        stuck = widths[np.arange(len(k)), k] <= 0
        k = np.where(stuck, np.argmax(widths, axis=1), k)
        mid = 0.5 * plo[np.arange(len(k)), k] + 0.5 * phi[np.arange(len(k)), k]
        clo = np.concatenate([plo, plo])
        chi = np.concatenate([phi, phi])
        idx = np.arange(len(k))
        chi[idx, k] = mid
        clo[len(k) + idx, k] = mid
        ub, score, centres, _ = bound_boxes(clo, chi)
        ub = np.minimum(ub, np.concatenate([parent_ub, parent_ub]))
        boxes += len(ub)
        vals = problem.value(centres)
        j = int(np.argmax(vals))
        if vals[j] > L:
            L, Lq = float(vals[j]), centres[j].copy()
        threshold = L + rel_gap * abs(L)
        for i in range(len(ub)):
            if ub[i] <= threshold:
                set_aside = max(set_aside, float(ub[i]))
            else:
                heapq.heappush(heap, (-float(ub[i]), next(counter), clo[i], chi[i], score[i]))
    U = current_upper()
    elapsed = time.perf_counter() - start
    history.append((elapsed, gap_of(U)))
    lower = problem.attained_lower(Lq)
    return _Outcome(lower, U, Lq, boxes, elapsed, bool(U <= L + rel_gap * abs(L)), history)


# --- assembling the problems -----------------------------------------------------------
def _base_joints(dyn) -> list[int]:
    """Configuration indices of joints whose parent is the fixed base."""
    model = dyn.robot.model
    return [int(model.idx_qs[j]) for j in range(1, model.njoints) if model.parents[j] == 0 and model.nqs[j] == 1]


def _depends(expr: ca.SX, q: ca.SX, n: int) -> list[int]:
    return [i for i in range(n) if ca.depends_on(expr, q[i])]


def _christoffel_check(dyn, chr_: _Christoffel, fixed: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                       base: list[int]) -> tuple[float, float]:
    """Largest deviation of Pinocchio's C from the Christoffel factorisation at seeded states, and the scale of C."""
    n = dyn.n
    rng = np.random.default_rng(12345)
    N = 256
    Q = rng.uniform(lo, hi, (N, n))
    Q[:, base] = fixed[base]
    V = rng.normal(size=(N, n))
    Cp = np.array(dyn.C.map(N)(Q.T, V.T)).reshape(n, N, n).transpose(1, 0, 2)
    vals = chr_.tp.values(Q[:, chr_.tp.dims])  # (N, outputs)
    T = vals[:, chr_.index]  # (N, k, i, j)
    Cc = np.einsum("nkij,nk->nij", T, V)
    return float(np.max(np.abs(Cp - Cc))), float(np.max(np.abs(Cp)))


def _enclosure(kind: str, lower_attained: float, upper_proven: float) -> tuple[float, float]:
    """Enclosure and gap of a supremum problem; for an infimum the negated problem is solved."""
    if kind == "sup":
        return lower_attained, upper_proven
    return -upper_proven, -lower_attained


def _gap(lo: float, hi: float, kind: str) -> float:
    ref = abs(lo if kind == "sup" else hi)
    if hi == lo:
        return 0.0
    return float((hi - lo) / ref) if ref > 0 else math.inf


def _run(problem: _Quantity, box_lo: np.ndarray, box_hi: np.ndarray, budget_s: float, rel_gap: float,
         starts: list, say: Callable[[str], None], note: str) -> CertifiedBound:
    roots = problem.roots(box_lo, box_hi) if hasattr(problem, "roots") else [(box_lo, box_hi)]
    starts = [np.clip(x, np.min([r[0] for r in roots], axis=0), np.max([r[1] for r in roots], axis=0)) for x in starts]
    out = _branch_and_bound(problem, roots, budget_s, rel_gap, starts, say)
    lo, hi = _enclosure(problem.kind, out.lower, out.upper)
    sign = 1.0 if problem.kind == "sup" else -1.0
    history = tuple((t, g) for t, g in out.history)
    gap = _gap(lo, hi, problem.kind) if lo <= hi else 0.0
    finite = math.isfinite(out.upper)
    if lo > hi:  # the attained end was bounded more loosely than the proven end: both are sound
        lo, hi = hi, lo
    notes = [note] if note else []
    if not out.converged:
        notes.append(
            f"time budget {budget_s:g} s ran out at relative gap {gap:.3g} > {rel_gap:g}: "
            f"the proven end is still a rigorous bound, only loose"
        )
        warnings.warn(
            f"{problem.name}: time budget {budget_s:g} s ran out at relative gap {gap:.3g} (asked {rel_gap:g}); "
            f"the proven end {out.upper * sign:.6g} is still a rigorous bound. Give more --budget-s or a smaller box.",
            UserWarning,
            stacklevel=3,
        )
    if not finite:
        notes.append("the interval evaluation overflowed: no bound")
    d = problem.d
    wq = None
    if out.witness is not None and hasattr(problem, "_full"):
        wq = problem._full(out.witness.reshape(1, d))[0]
    return CertifiedBound(
        problem.name, problem.kind, (lo, hi), gap, finite, out.converged, out.boxes, out.time_s,
        "; ".join(notes), wq, problem.method, history,
    )


def _friction(dyn, box: ConstraintBox) -> CertifiedBound:
    start = time.perf_counter()
    n = dyn.n
    v = ca.SX.sym("v", n)
    Fv = dyn.F(v)
    J = ca.jacobian(Fv, v)
    if ca.depends_on(J, v):
        return CertifiedBound("F_max", "sup", (0.0, math.inf), math.inf, False, False, 0, time.perf_counter() - start,
                              "F is not linear in v: no certified bound here", None, "none")
    Jn = np.array(ca.evalf(J)) if J.nnz() else np.zeros((n, n))
    if not np.any(Jn):
        return CertifiedBound("F_max", "sup", (0.0, 0.0), 0.0, True, True, 0, time.perf_counter() - start,
                              "F is identically zero (structural check)", None, "exact")
    fF = ca.Function("F", [v], [Fv])
    iF = IntervalFunction(fF)
    (A,) = iF.affine([np.zeros((1, n))], [np.ones((1, n))], [(0, i) for i in range(n)])
    if np.any(A.c != 0.0):
        return CertifiedBound("F_max", "sup", (0.0, math.inf), math.inf, False, False, 1, time.perf_counter() - start,
                              "F(0) != 0: sup |F(v)|/|v| is unbounded", None, "none")
    # F(v) = J v exactly (structural linearity, F(0) = 0); A.g is J up to the error A.e over |v_i| <= 1
    Jm = A.g[0]
    _, lmax, eps, X = eig_bounds((Jm.T @ Jm)[None])
    fro2 = float(np.sum(Jm * Jm))
    upper = SAFE * math.sqrt(max(float(lmax[0] + eps[0]) + _gamma(n + 1) * SAFE * fro2, 0.0))
    upper = upper + SAFE * float(np.sqrt(np.sum(A.e[0] ** 2))) + TINY  # |e| <= A.e on the unit cube, which holds the unit ball
    x = X[0][:, -1]
    Jx = Jm @ x
    lower = float(np.linalg.norm(Jx)) * (1.0 - _gamma(2 * n + 4)) - SAFE * float(np.sqrt(np.sum(A.e[0] ** 2)))
    lower = max(lower / (float(np.linalg.norm(x)) * (1.0 + _gamma(n + 2))), 0.0)
    lower, upper = float(down(lower)) if lower > 0 else 0.0, float(up(up(upper)))
    return CertifiedBound(
        "F_max", "sup", (lower, upper), _gap(lower, upper, "sup") if lower > 0 else (0.0 if upper <= TINY * 10 else math.inf),
        True, True, 1, time.perf_counter() - start,
        "F linear in v (structural check): spectral norm of dF/dv with a residual bound", None,
        "exact linear map, rigorous spectral norm",
    )


def _reciprocal(name: str, kind: str, src: CertifiedBound) -> CertifiedBound:
    """``1/x`` of an enclosure of a positive quantity, rounded outward."""
    lo, hi = src.enclosure
    if not lo > 0:
        return CertifiedBound(name, kind, (1.0 / hi if hi > 0 else 0.0, math.inf), math.inf, False, False, src.boxes,
                              src.time_s, f"1/{src.name}: the proven lower end of {src.name} is not positive", src.witness_q,
                              f"1/{src.name}")
    rlo, rhi = float(down(1.0 / hi)), float(up(1.0 / lo))
    return CertifiedBound(
        name, kind, (rlo, rhi), _gap(rlo, rhi, kind), src.certified, src.converged, src.boxes, src.time_s,
        f"1/{src.name}" + (f" ({src.note})" if src.note else ""), src.witness_q, f"1/{src.name}", src.history,
    )


def certify_bounds(
    dyn,
    box: ConstraintBox | None = None,
    witnesses=None,
    *,
    budget_s: float = 60.0,
    rel_gap: float = 1e-3,
    progress: Callable[[str], None] | None = None,
    settings: CertifySettings | None = None,
    names: tuple[str, ...] = ("M_max", "M_min", "C_max", "G_max", "F_max"),
) -> dict[str, CertifiedBound]:
    """Certified enclosures of ``M_max``, ``M_min``, ``C_max``, ``G_max``, ``F_max`` (and ``m_max``, ``m_min``) over the position box.

    Parameters
    ----------
    dyn
        :class:`feasibility.dynamics.Dynamics` of the robot.
    box
        Constraint box (only ``theta_min``, ``theta_max`` [rad] are used); the
        robot's default box when ``None``.
    witnesses
        :class:`feasibility.bounds.DynamicsBounds` whose configurations seed
        the attained ends (optional).
    budget_s
        Time budget [s] of each branch and bound (M_max, M_min, C_max and
        G_max each get this much).
    rel_gap
        Relative gap at which a search stops.
    progress
        Called with short messages.
    settings
        Branch-and-bound settings.
    names
        Which bounds to compute (``m_max`` and ``m_min`` follow from
        ``M_min`` and ``M_max``).

    Returns
    -------
    dict of str to CertifiedBound
        Keys ``"M_max"``, ``"M_min"``, ``"m_max"``, ``"m_min"``, ``"C_max"``,
        ``"G_max"``, ``"F_max"`` (those asked for).

    Warns
    -----
    UserWarning
        When a search stops on its time budget above ``rel_gap``; its
        proven end is still rigorous.

    Notes
    -----
    The enclosures hold for the exported casadi graphs evaluated in exact
    real arithmetic, i.e. for the model with the float parameters it holds.
    """
    from .errors import InputError

    if not budget_s > 0:
        raise InputError("budget_s", budget_s, "give a positive time budget in seconds")
    if not rel_gap > 0:
        raise InputError("rel_gap", rel_gap, "give a positive relative gap, e.g. 1e-3")
    box = box if box is not None else dyn.robot.default_box()
    s = settings or CertifySettings()
    say = progress or (lambda msg: log.info(msg))
    n = dyn.n
    lo_box = np.asarray(box.theta_min, float)
    hi_box = np.asarray(box.theta_max, float)
    q = ca.SX.sym("q", n)
    base = _base_joints(dyn) if s.use_base_invariance else []
    q_inv = ca.vertcat(*[ca.SX(0.0) if i in base else q[i] for i in range(n)])
    fixed = 0.5 * (lo_box + hi_box)
    for i in base:
        fixed[i] = 0.0
    inv_note = (
        f"joint(s) {[i + 1 for i in base]} attached to the base dropped from M and C (rigid-motion invariance)"
        if base else ""
    )

    def starts(name: str) -> list:
        if witnesses is None:
            return []
        b = getattr(witnesses, name, None)
        return [] if b is None or b.q is None else [np.asarray(b.q, float)]

    out: dict[str, CertifiedBound] = {}
    trigM = None
    if "M_max" in names or "M_min" in names:
        Mexpr = dyn.M(q_inv)
        fM = ca.Function("M_inv", [q], [Mexpr])
        dims = _depends(Mexpr, q, n)
        fMtri = ca.Function("M_upper", [q], [ca.vertcat(*[Mexpr[i, j] for j in range(n) for i in range(j + 1)])])
        say("building the trigonometric-polynomial form of M")
        tpM = _trig_form(fMtri, dims, s)
        trigM = None if tpM is None else _UpperTriangle(tpM, n)
        for largest, name in ((True, "M_max"), (False, "M_min")):
            if name not in names:
                continue
            say(f"certifying {name} over {len(dims)} joints (budget {budget_s:g} s)")
            prob = _Eigen(fM, n, dims, fixed, largest, s, trigM)
            st = [x[dims] for x in starts(name)]
            out[name] = _run(prob, lo_box[dims], hi_box[dims], budget_s, rel_gap, st, say, inv_note)
        if "M_min" in out:
            out["m_max"] = _reciprocal("m_max", "sup", out["M_min"])
        if "M_max" in out:
            out["m_min"] = _reciprocal("m_min", "inf", out["M_max"])
    if "C_max" in names:
        v = ca.SX.sym("v", n)
        Cexpr = dyn.C(q_inv, v)
        fC = ca.Function("C_inv", [q, v], [Cexpr])
        dims = _depends(Cexpr, q, n)
        chr_ = None
        c_note = inv_note
        if s.coriolis == "christoffel":
            if "M_max" not in names and "M_min" not in names:
                Mexpr = dyn.M(q_inv)
                dimsM = _depends(Mexpr, q, n)
                fMtri = ca.Function("M_upper", [q], [ca.vertcat(*[Mexpr[i, j] for j in range(n) for i in range(j + 1)])])
                tpM = _trig_form(fMtri, dimsM, s)
                trigM = None if tpM is None else _UpperTriangle(tpM, n)
            if trigM is not None:
                say("building the Christoffel symbols of M")
                chr_ = _Christoffel(trigM, n, trigM.tp.dims)
                dev, scale = _christoffel_check(dyn, chr_, fixed, lo_box, hi_box, base)
                if dev <= 1e-6 * scale:
                    dims = list(trigM.tp.dims)
                    c_note = "; ".join(x for x in (inv_note, (
                        f"C bounded as the Christoffel-symbol factorisation of M; Pinocchio's C equals it "
                        f"(largest deviation {dev:.1e} at 256 sampled states, |C| up to {scale:.2g})")) if x)
                else:
                    log.warning("C differs from the Christoffel factorisation of M by %.3g: using the graph of C", dev)
                    chr_ = None
        say(f"certifying C_max over {len(dims)} joints (budget {budget_s:g} s)")
        prob = _Coriolis(fC, n, dims, fixed, s, chr_)
        st = [x[dims] for x in starts("C_max")]
        if len(dims) + n - 1 <= s.max_sphere_dims:
            wv = getattr(getattr(witnesses, "C_max", None), "v", None)
            prob = _CoriolisSphere(prob)
            st = [prob.to_face(x, None if wv is None else np.asarray(wv, float)) for x in st]
        out["C_max"] = _run(prob, lo_box[dims], hi_box[dims], budget_s, rel_gap, st, say, c_note)
    if "G_max" in names:
        Gexpr = dyn.G(q)
        fG = ca.Function("G", [q], [Gexpr])
        dims = _depends(Gexpr, q, n)
        say("building the trigonometric-polynomial form of G")
        tpG = _trig_form(fG, dims, s)
        say(f"certifying G_max over {len(dims)} joints (budget {budget_s:g} s)")
        prob = _Gravity(fG, n, dims, fixed, s, tpG)
        st = [x[dims] for x in starts("G_max")]
        out["G_max"] = _run(prob, lo_box[dims], hi_box[dims], budget_s, rel_gap, st, say, "")
    if "F_max" in names:
        out["F_max"] = _friction(dyn, box)
    return {k: out[k] for k in NAMES if k in out}


_LABELS = {"M_max": "M̄", "M_min": "M_", "m_max": "m̄", "m_min": "m_", "C_max": "C̄", "G_max": "Ḡ", "F_max": "F̄"}


def format_certified(results: dict[str, CertifiedBound]) -> str:
    """Plain-text lines: name, enclosure, relative gap, certified or not, boxes and time.

    Parameters
    ----------
    results
        The output of :func:`certify_bounds`.
    """
    lines = ["certified enclosures (attained end, proven end):"]
    for name, b in results.items():
        status = "certified" if b.certified else "NOT certified"
        if b.certified and not b.converged:
            status += " (budget reached: proven end loose)"
        lines.append(
            f"  {_LABELS.get(name, name):2s} {name:6s} in [{b.enclosure[0]:.8g}, {b.enclosure[1]:.8g}]"
            f"  gap {b.gap:.2e}  {status}, {b.boxes} boxes, {b.time_s:.1f} s"
        )
        if b.note:
            lines.append(f"  {'':9s} {b.note}")
    return "\n".join(lines)
