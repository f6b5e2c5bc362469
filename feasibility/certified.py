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

holds entrywise; on the exact trigonometric form of a term the default
model also keeps the mixed second-order terms
:math:`\\sum_{i<j} H_{ij}\\delta_i\\delta_j`, which leaves it affine in each
:math:`\\delta_i` separately. The quantity bounded (:math:`\\lambda_{\\max}`,
:math:`-\\lambda_{\\min}`, :math:`\\|\\cdot\\|_2`, the tensor norm of the
Coriolis slices) is convex in :math:`X`, hence in each :math:`\\delta_i`, so
over the model its maximum is attained at one of the :math:`2^d` vertices of
the radius box; the remainder adds at most a norm of the entrywise bound
:math:`E` (Weyl's inequality, Gershgorin's discs in the eigenbasis, or the
comparison matrix there). For :math:`\\lambda_{\\min}` of :math:`M` the pure
second-order terms :math:`\\tfrac12 Q_i\\delta_i^2` are kept out of :math:`E`: the
positive semidefinite part of :math:`-Q_i`, times :math:`r_i^2/2`, is subtracted
from every vertex matrix (a Loewner-order bound). Eigenvalues of the float vertex matrices are made
rigorous by a residual bound. Boxes are processed best first (largest upper
bound) in batches and split along the dimension with the largest share of
the remainder; a box whose upper bound is within the requested relative gap
of the best attained value is set aside. See
``docs/derivations/certified.rst`` for the derivations.

The work is split into one builder per quantity (``_Builder``: the
trigonometric form of :math:`M` is built once and shared by
:math:`\\overline M`, :math:`\\underline M` and the Christoffel symbols of
:math:`\\overline C`), the quantities (bounds on boxes, values at points), and
one branch and bound for all.

Structure used: a term that does not depend on a joint (casadi's structural
:func:`casadi.depends_on`) is bounded without that dimension; and
:math:`M(q)` and the Coriolis matrix do not depend on the coordinate of a
joint attached to the fixed base, because moving that joint moves the whole
arm rigidly and kinetic energy (hence :math:`M` and its Christoffel-type
factorisation) is invariant under rigid motions. That joint is fixed at 0
(``use_base_invariance``). Where the term's exact trigonometric form is
symmetric under flips or half-turns of joint angles that map the box onto
itself, only the part of the box they fold it onto is searched, the bounded
departure from symmetry added to every bound (:mod:`feasibility.symmetry`,
``symmetries``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import heapq
import itertools
import logging
import math
import multiprocessing
import time
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import casadi as ca
import numpy as np
from threadpoolctl import threadpool_limits

from ._arrays import readonly_vector as _ro
from .box import ConstraintBox
from .symmetry import Symmetry, find_symmetry
from .interval import (
    SAFE,
    TINY,
    AffineForm,
    IntervalFunction,
    TrigPolynomial,
    down,
    triple_products,
    trig_degrees,
    up,
)

__all__ = [
    "CertifiedBound",
    "certify_bounds",
    "format_certified",
    "CertifySettings",
    "TARGET_GAPS",
    "eig_bounds",
    "extreme_eig_perturbed",
]

log = logging.getLogger(__name__)

_U = 2.0**-53
NAMES = ("M_max", "M_min", "m_max", "m_min", "C_max", "G_max", "F_max")
#: Relative gaps that make a certified bound good enough to replace the
#: attained one in the theory: 1% for the suprema of M and G, 5% for C, and
#: a proven lower end of M_min at least half the attained value.
TARGET_GAPS: dict[str, float] = {"M_max": 1e-2, "M_min": 0.5, "C_max": 5e-2, "G_max": 1e-2}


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
        Wall time [s], set-up (trigonometric forms) included.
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
    model
        ``"second-order"``: on a trigonometric form keep the mixed second
        derivatives in the vertex maximisation (the model is multi-affine,
        so a convex quantity is still largest at a vertex), drop rounding-noise
        frequencies and joints a term does not depend on, and bound C over
        normalised velocity vertices. ``"first-order"``: the earlier method
        (mixed terms in the remainder, velocity boxes divided by their
        smallest norm), kept for comparison.
    loewner
        The eigenvalue bounds (``"M_min"``, ``"M_max"``) whose second-order
        model keeps the pure second-order terms :math:`\\tfrac12 Q_i\\delta_i^2`
        out of the entrywise remainder and bounds them in the Loewner order:
        the positive semidefinite part of :math:`\\pm Q_i`, times
        :math:`r_i^2/2`, is added to every vertex matrix (see the derivation
        page). On :math:`\\overline M` it pays once the terms of order 3 and 4
        are economized (FR3 reached 1% in 98.9 s against 108.9 s).
    sextic
        Refine the :math:`\\overline C` bound of boxes near the threshold with
        the sextic form of the slice tensor (:func:`_sextic_norm_upper`),
        1 to 6% above the tensor norm at the measured maximisers against 15 to
        30% for the unfolding norms, at some 30 times their cost.
    processes
        Processes that bound the boxes of each batch (the search itself stays
        in one process, so the result does not depend on this number up to
        float rounding). Above 1 the extra processes are forked (Linux,
        macOS); where ``fork`` is not available the search runs in one.
    fourth_order
        The bounds (of ``"M_max"``, ``"M_min"``, ``"C_max"``, ``"G_max"``)
        whose second-order model on a trigonometric form bounds the terms of
        order 3 and 4 at the box centres and the fifth-order remainder by the
        coefficient moments; the others bound order 3 at the centres and the
        fourth-order remainder by the moments. The moments hold everywhere
        and dominate the remainder on wide boxes; the deeper expansion costs
        a larger contraction. Measured to pay on M and C, not on G.
    perron_score
        The bounds (of ``"M_max"``, ``"M_min"``, ``"C_max"``) whose split score
        weights each entry's share of the remainder by the direction that sets
        the box's bound: for M, the Perron vector of the comparison matrix at
        the box's vertex of largest bound, taken to joint coordinates; for C,
        the alternating-power vectors of the remainder's majorant tensor. The
        others sum the shares over the entries.
    symmetries
        Search only part of the box when the dynamics term on its exact
        trigonometric form is symmetric under flips :math:`q_a \\to -q_a` of
        joint angles that map the box onto itself (an arm with
        mirror-symmetric links) or under half-turns :math:`q_a \\to q_a + \\pi`
        (a joint whose axis meets the previous one at a right angle), the
        departure from symmetry bounded and added to every bound
        (:mod:`feasibility.symmetry`).
    symmetry_share
        Symmetries are used while their margins add up to at most this share
        of the target gap (the relative gap times the magnitude of the best
        value at the witnesses and the box centre).
    """

    batch: int = 256
    max_vertices_dim: int = 8
    max_grid_points: int = 400_000
    max_sphere_dims: int = 8
    coriolis: str = "christoffel"
    use_base_invariance: bool = True
    history_every_s: float = 1.0
    model: str = "second-order"
    loewner: tuple[str, ...] = ("M_min", "M_max")
    sextic: bool = True
    processes: int = 1
    fourth_order: tuple[str, ...] = ("M_max", "M_min", "C_max")
    perron_score: tuple[str, ...] = ("M_max", "M_min", "C_max")
    symmetries: bool = True
    symmetry_share: float = 0.1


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
                          largest: bool, comparison: bool = True) -> np.ndarray:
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
    comparison
        Also use the comparison-matrix bound (one more eigenvalue problem per matrix).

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
    :math:`\\|E\\|_2` would count it in full. The smaller of that and the
    comparison-matrix bound

    .. math::

        \\lambda_{\\max}(\\hat\\Lambda + F') \\le \\lambda_{\\max}(\\hat\\Lambda + \\hat E),
        \\qquad x^\\top(\\hat\\Lambda + F')x \\le |x|^\\top(\\hat\\Lambda + \\hat E)|x|,

    (the optimal diagonal scaling of Gershgorin's discs; its float
    eigenvalue made rigorous by :func:`lambda_max_upper`) is returned.
    """
    Eh, lam_s = _rotated_majorant(lam, X, eps, f_norm, E, largest)
    best = _gershgorin_upper(Eh, lam_s, largest)
    if not comparison:
        return best
    return np.minimum(best, _comparison_upper(Eh, lam_s))


def _rotated_majorant(lam: np.ndarray, X: np.ndarray, eps: np.ndarray, f_norm: np.ndarray, E: np.ndarray,
                      largest: bool) -> tuple[np.ndarray, np.ndarray]:
    """:math:`\\hat E` and :math:`\\sigma\\hat\\lambda` of :func:`extreme_eig_perturbed`."""
    absX = np.abs(X) + f_norm[..., None, None]
    Eh = np.swapaxes(absX, -1, -2) @ E @ absX
    Eh = SAFE * (SAFE * Eh + eps[..., None, None]) + TINY
    return Eh, (1.0 if largest else -1.0) * lam


def _gershgorin_upper(Eh: np.ndarray, lam_s: np.ndarray, largest: bool) -> np.ndarray:
    """The scaled Gershgorin bound of :func:`extreme_eig_perturbed`."""
    n = lam_s.shape[-1]
    t = n - 1 if largest else 0
    row_t = Eh[..., t, :]
    off_t = np.sum(row_t, axis=-1) - row_t[..., t]
    mask = np.ones(n, dtype=bool)
    mask[t] = False
    Eo = Eh[..., mask, :]  # rows j != t
    rest_o = np.sum(Eo[..., mask], axis=-1)  # columns k != t (the diagonal k = j included)
    col_t = Eo[..., t]
    sig = _SIGMAS.reshape((-1,) + (1,) * lam_s.ndim)  # (S, ..., 1)
    # each disc is lambda + (non-negative sum); 4u of every magnitude covers the rounding
    grow = 1.0 + 8.0 * _U
    lt = lam_s[..., t]
    disc_t = lt + grow * (row_t[..., t] + sig[..., 0] * off_t) + 4.0 * _U * np.abs(lt)
    lo_ = lam_s[..., mask]
    disc_o = np.max(lo_ + grow * (rest_o + col_t / sig) + 4.0 * _U * np.abs(lo_), axis=-1)
    return up(up(np.min(np.maximum(disc_t, disc_o), axis=0)))


def _comparison_matrix(Eh: np.ndarray, lam_s: np.ndarray) -> np.ndarray:
    """The comparison matrix :math:`\\sigma\\hat\\Lambda + \\hat E` of :func:`extreme_eig_perturbed`."""
    return Eh + lam_s[..., None] * np.eye(lam_s.shape[-1])


def _comparison_upper(Eh: np.ndarray, lam_s: np.ndarray) -> np.ndarray:
    """The comparison-matrix bound of :func:`extreme_eig_perturbed`:
    :math:`x^\\top(\\hat\\Lambda + F')x \\le |x|^\\top(\\hat\\Lambda + \\hat E)|x|` for every unit :math:`x`."""
    B = _comparison_matrix(Eh, lam_s)
    return up(lambda_max_upper(B) + 4.0 * _U * np.max(np.abs(np.einsum("...ii->...i", B)), axis=-1))


def lambda_max_upper(B: np.ndarray) -> np.ndarray:
    """Rigorous upper bounds of :math:`\\lambda_{\\max}` of symmetric float matrices ``B`` ``(..., n, n)``.

    Notes
    -----
    With :math:`\\mu` the float largest eigenvalue plus a margin of
    :math:`10^{-12}` of the matrix's size, the float matrix
    :math:`C = \\mathrm{fl}(\\mu I - B)` differs from :math:`\\mu I - B` on its
    diagonal only, by at most :math:`2u|C_{ii}|`. When the float Cholesky
    factorization of :math:`C` runs to completion, its factor satisfies
    :math:`\\hat L\\hat L^\\top = C + \\Delta` with
    :math:`|\\Delta| \\le \\gamma_{n+1}|\\hat L||\\hat L|^\\top` (Higham, *Accuracy and
    Stability of Numerical Algorithms*, Theorem 10.3; its error analysis uses
    only that every pivot is positive, which a completed run shows, and
    :math:`\\gamma_{2n+4}` is used), so :math:`\\lambda_{\\min}(C) \\ge -\\gamma\\|\\hat L\\|_F^2` and

    .. math::

        \\lambda_{\\max}(B) \\le \\mu + \\gamma\\|\\hat L\\|_F^2 + 2u\\max_i |C_{ii}|.

    One symmetric eigenvalue problem without vectors and one Cholesky
    factorization, where :func:`eig_bounds` needs the eigenvectors and their
    residual. A batch whose factorization fails (a margin too small) is
    bounded by :func:`eig_bounds` instead; a matrix with a non-finite entry
    gets an infinite bound.
    """
    n = B.shape[-1]
    shape = B.shape[:-2]
    B = B.reshape(-1, n, n)
    out = np.full(B.shape[0], np.inf)
    ok = np.isfinite(B).all(axis=(-2, -1))
    if not ok.any():
        return out.reshape(shape)
    Bf = B[ok]
    size = np.max(np.sum(np.abs(Bf), axis=-1), axis=-1)
    mu = np.linalg.eigvalsh(Bf)[:, -1]
    mu = mu + 1e-12 * (size + np.abs(mu)) + TINY
    C = -Bf
    diag = np.einsum("nii->ni", C)
    diag += mu[:, None]  # the diagonal view: C = fl(mu I - B)
    try:
        L = np.linalg.cholesky(C)
    except np.linalg.LinAlgError:
        _, zmax, zeps, _ = eig_bounds(Bf)
        out[ok] = up(up(zmax + zeps) + 4.0 * _U * np.abs(zmax))
        return out.reshape(shape)
    fro2 = np.sum(L * L, axis=(-2, -1))
    slack = SAFE * (_gamma(2 * n + 4) * SAFE * fro2 + 2.0 * _U * np.max(np.abs(diag), axis=-1))
    out[ok] = up(up(mu + slack) + TINY)
    return out.reshape(shape)


def _sym_majorant_norm(E: np.ndarray) -> np.ndarray:
    """Upper bound of :math:`\\|B\\|_2` for every matrix with :math:`|B| \\le E` (``(..., n, m)``).

    :math:`\\|B\\|_2 \\le \\||B|\\|_2 \\le \\|E\\|_2 \\le \\min(\\|E\\|_F, \\sqrt{\\|E\\|_1\\|E\\|_\\infty})`.
    """
    fro = np.sqrt(np.sum(E * E, axis=(-2, -1)))
    one = np.max(np.sum(E, axis=-2), axis=-1)
    inf = np.max(np.sum(E, axis=-1), axis=-1)
    return SAFE * np.minimum(fro, np.sqrt(one * inf)) + TINY




# --- where the searched coordinates sit in a configuration ------------------------------
@dataclass(frozen=True)
class _Embedding:
    """The searched joints ``dims`` of a configuration; the other joints are held at ``fixed`` [rad]."""

    fixed: np.ndarray
    dims: tuple[int, ...]

    @property
    def d(self) -> int:
        """Number of searched joints."""
        return len(self.dims)

    def full(self, x: np.ndarray) -> np.ndarray:
        """Configurations ``(N, n)`` from searched coordinates ``(N, d)``."""
        q = np.broadcast_to(self.fixed, (x.shape[0], self.fixed.size)).copy()
        q[:, list(self.dims)] = x
        return q


# --- models of one dynamics term on boxes -------------------------------------------------
class _TermModel:
    """Taylor models of a term over boxes of the searched joints, outputs in the quantity's layout.

    ``diagonal``: the models carry the pure second derivatives ``q``
    (:class:`feasibility.interval.AffineForm`), which the quantity bounds itself.
    """

    diagonal = False

    def affine(self, centre: np.ndarray, radius: np.ndarray) -> AffineForm:
        """Model of the term on the boxes ``centre -/+ radius`` (``(N, d)``)."""
        raise NotImplementedError

    @property
    def method(self) -> str:
        """Plain words for the result's ``method``."""
        raise NotImplementedError


def _select(A: AffineForm, index: np.ndarray) -> AffineForm:
    """The outputs ``index`` (any shape, flattened) of a model."""
    k = index.reshape(-1)
    return AffineForm(A.c[:, k], A.g[:, k], A.e[:, k], A.share[:, k], None if A.h is None else A.h[:, k],
                      None if A.q is None else A.q[:, k], None if A.h3 is None else A.h3[:, k])


class _TrigTerm(_TermModel):
    """The exact trigonometric-polynomial form, expanded to second order at the box centres.

    ``index`` picks and orders its outputs; ``mixed`` keeps the mixed second
    derivatives as a multi-affine part (:meth:`feasibility.interval.TrigPolynomial.taylor_model`).
    """

    def __init__(self, tp: TrigPolynomial, index: np.ndarray, mixed: bool, diagonal: bool = False,
                 centre_order: int = 3) -> None:
        self.tp = tp
        self.index = index
        self.mixed = mixed
        self.diagonal = diagonal
        self.centre_order = centre_order

    def affine(self, centre, radius):
        A = self.tp.taylor_model(centre, radius, mixed=self.mixed, third=self.mixed, diagonal=self.diagonal,
                                 centre_order=self.centre_order)
        return _select(A, self.index)

    @property
    def method(self) -> str:
        if self.mixed:
            return ("exact trigonometric-polynomial form, second-order expansion with the mixed terms kept "
                    "multi-affine, " + ("the pure second-order terms bounded in the Loewner order, "
                                        if self.diagonal else "") +
                    ("third- and fourth-order terms" if self.centre_order == 4 else "third-order terms")
                    + " at the centre")
        return "exact trigonometric-polynomial form, second-order expansion"


class _GraphTerm(_TermModel):
    """First-order Taylor models along the casadi graph of a term ``f(q)`` (or ``f(q, e_k)`` for every ``k``).

    ``slices``: evaluate ``f(q, e_k)`` for the unit vectors ``e_k`` and order
    the outputs ``(k, i, j)``; otherwise a matrix output is ordered ``(i, j)``.
    """

    def __init__(self, f: ca.Function, emb: _Embedding, n: int, slices: bool = False) -> None:
        self.f = f
        self.iF = IntervalFunction(f)
        self.emb = emb
        self.n = n
        self.slices = slices

    def affine(self, centre, radius):
        N, n, emb = centre.shape[0], self.n, self.emb
        active = [(0, i) for i in emb.dims]
        if not self.slices:
            qc = emb.full(centre)
            rad = np.zeros_like(qc)
            rad[:, list(emb.dims)] = radius
            (A,) = self.iF.affine([qc], [rad], active)
            m = A.c.shape[1]
            if m == n * n:  # column-major nonzeros of a dense matrix -> (i, j)
                perm = np.arange(n * n).reshape(n, n).T.reshape(-1)
                A = _select(A, perm)
            return A
        qc = np.repeat(emb.full(centre), n, axis=0)
        rad = np.zeros_like(qc)
        if emb.d:
            rad[:, list(emb.dims)] = np.repeat(radius, n, axis=0)
        V = np.tile(np.eye(n), (N, 1))
        (A,) = self.iF.affine([qc, V], [rad, np.zeros_like(V)], active)
        # rows (box, k), columns (j, i) column-major -> (box, k, i, j)
        d = emb.d
        c = A.c.reshape(N, n, n, n).swapaxes(2, 3).reshape(N, n**3)
        g = A.g.reshape(N, n, n, n, d).swapaxes(2, 3).reshape(N, n**3, d)
        e = A.e.reshape(N, n, n, n).swapaxes(2, 3).reshape(N, n**3)
        share = A.share.reshape(N, n, n, n, d).swapaxes(2, 3).reshape(N, n**3, d)
        return AffineForm(c, g, e, share)

    @property
    def method(self) -> str:
        return "first-order Taylor models along the casadi graph"


# --- the maximised quantities ----------------------------------------------------------------
def _vertex_offsets(A: AffineForm, radius: np.ndarray, signs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The model's variation at every vertex of the radius box, and the bound of its float rounding.

    Returns ``(N, V, m)`` values of :math:`\\sum_i g_i s_i r_i + \\sum_{i<j} h_{ij} s_i s_j r_i r_j`
    (:math:`+ \\sum_{i<j<k} h3_{ijk} s_is_js_k r_ir_jr_k` with ``h3``)
    for the sign vectors ``signs`` ``(V, d)``, and ``(N, m)`` rounding bounds
    (a sum of rounded products, Higham's :math:`\\gamma`).
    """
    d = radius.shape[1]
    # the terms (g_i r_i, h_ij r_i r_j, h3_ijk r_i r_j r_k) side by side against their sign products,
    # one matrix product per box (any order of its sums is within gamma of the term count)
    parts = [A.g * radius[:, None, :]]
    signed = [signs]
    if A.h is not None and d >= 2:
        iu, ju = np.triu_indices(d, 1)
        parts.append(A.h[:, :, iu, ju] * (radius[:, iu] * radius[:, ju])[:, None, :])
        signed.append(signs[:, iu] * signs[:, ju])
    if A.h3 is not None and A.h3.shape[-1]:
        parts.append(A.h3 * triple_products(radius)[:, None, :])
        signed.append(triple_products(signs))
    X = np.concatenate(parts, axis=-1) if len(parts) > 1 else parts[0]  # (N, m, terms)
    # (N, V, m) with the vertex index fastest in memory (the layout the tensor norms' einsums run fastest on)
    off = np.matmul(X, np.concatenate(signed, axis=1).T).transpose(0, 2, 1)
    mag = np.sum(np.abs(X), axis=-1)
    return off, SAFE * _gamma(2 * X.shape[-1] + 6) * mag + TINY


def _spread(A: AffineForm, radius: np.ndarray) -> np.ndarray:
    """Entrywise bound ``(N, m)`` of the model's variation over the radius box."""
    s = np.einsum("nmd,nd->nm", np.abs(A.g), radius)
    if A.h is not None:
        s = s + 0.5 * np.einsum("nmij,ni,nj->nm", np.abs(A.h), radius, radius)
    if A.q is not None:
        s = s + 0.5 * np.einsum("nmd,nd->nm", np.abs(A.q), radius * radius)
    if A.h3 is not None:
        s = s + np.einsum("nmp,np->nm", np.abs(A.h3), triple_products(radius))
    return SAFE * SAFE * s + TINY


def _psd_part(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The positive part of symmetric float matrices ``S`` ``(..., n, n)`` as a Loewner bound.

    Returns float matrices :math:`P` and bounds :math:`B \\ge 0` such that for every
    :math:`t \\in [0, 1]`, :math:`tS \\preceq P + W` for some :math:`W` with :math:`|W| \\le B`.

    Notes
    -----
    With :math:`S \\approx V\\Lambda V^\\top` (float), :math:`Y = V\\max(\\Lambda, 0)^{1/2}` and
    :math:`Z = V\\max(-\\Lambda, 0)^{1/2}` (float matrices, whatever their rounding),
    :math:`F = S - YY^\\top + ZZ^\\top` holds exactly, so

    .. math::

        tS = P - (1-t)\\,YY^\\top - t\\,ZZ^\\top + (YY^\\top - P) + tF,
        \\qquad P = \\mathrm{fl}(YY^\\top),

    where both Gram matrices are positive semidefinite; :math:`B` bounds
    :math:`|YY^\\top - P| + |F|`, with :math:`\\gamma_{n+3}|Y||Y|^\\top` for each float
    product (Higham, eq. 3.13) and the rounding of the two sums.
    """
    n = S.shape[-1]
    lam, V = np.linalg.eigh(S)
    Y = V * np.sqrt(np.maximum(lam, 0.0))[..., None, :]
    Z = V * np.sqrt(np.maximum(-lam, 0.0))[..., None, :]
    P = Y @ np.swapaxes(Y, -1, -2)
    Nn = Z @ np.swapaxes(Z, -1, -2)
    aY, aZ = np.abs(Y), np.abs(Z)
    gram = aY @ np.swapaxes(aY, -1, -2) + aZ @ np.swapaxes(aZ, -1, -2)
    F = np.abs((S - P) + Nn)
    B = SAFE * (F + _gamma(n + 3) * (2.0 * gram + np.abs(S) + np.abs(P) + np.abs(Nn))) + TINY
    return P, B


def _signs(d: int) -> np.ndarray:
    return np.array(list(itertools.product((-1.0, 1.0), repeat=d))).reshape(-1, d)


class _Quantity:
    """A maximisation problem over a box of searched coordinates: bound on sub-boxes, value at points.

    Parameters
    ----------
    model
        Taylor models of the term on boxes.
    emb
        Where the searched joints sit in a configuration.
    settings
        Branch-and-bound settings.
    d
        Number of searched coordinates (default: the searched joints).
    """

    name = ""
    kind = "sup"

    def __init__(self, model: _TermModel, emb: _Embedding, settings: CertifySettings, d: int | None = None) -> None:
        self.model = model
        self.emb = emb
        self.settings = settings
        self.d = emb.d if d is None else d
        self.use_vertices = emb.d <= settings.max_vertices_dim
        self.signs = _signs(emb.d) if self.use_vertices else np.zeros((0, emb.d))

    @property
    def method(self) -> str:
        """Plain words for the result's ``method``."""
        return self.model.method

    def roots(self, lo: np.ndarray, hi: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """The boxes of searched coordinates whose union is searched, from the joint box of the searched joints."""
        return [(lo, hi)]

    def configuration(self, x: np.ndarray) -> np.ndarray:
        """The configuration ``(n,)`` [rad] of a point ``(d,)`` of the search."""
        return self.emb.full(x[None, : self.emb.d])[0]

    def start(self, q: np.ndarray, v: np.ndarray | None) -> np.ndarray:
        """A witness configuration ``q`` (and velocity ``v``) as a point of the search."""
        return np.asarray(q, float)[list(self.emb.dims)]

    def upper(self, centre: np.ndarray, radius: np.ndarray, threshold: float = math.inf,
              values: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Rigorous upper bounds of the maximised quantity on boxes; and split scores ``(N, d)``.

        ``threshold``: the search's set-aside threshold, and ``values``: the
        float values (:meth:`value`) at the centres, if known; a quantity may
        spend more on the boxes whose bound it can likely bring below the
        threshold.
        """
        raise NotImplementedError

    def value(self, x: np.ndarray) -> np.ndarray:
        """Float values at points ``(N, d)`` (witness candidates)."""
        raise NotImplementedError

    def attained_lower(self, x: np.ndarray) -> float:
        """Rigorous lower bound of the maximised quantity at one point ``(d,)``."""
        raise NotImplementedError

    def _score(self, A: AffineForm, radius: np.ndarray) -> np.ndarray:
        h = 0.0 if A.h is None else np.einsum("nmij,nj->ni", np.abs(A.h), radius)
        return np.sum(A.share, axis=1) + 1e-9 * radius * (np.sum(np.abs(A.g), axis=1) + h)


class _Eigen(_Quantity):
    """:math:`\\lambda_{\\max}(M)` (``largest``) or :math:`-\\lambda_{\\min}(M)` on the box."""

    def __init__(self, model: _TermModel, emb: _Embedding, settings: CertifySettings, fM: ca.Function, n: int,
                 largest: bool) -> None:
        super().__init__(model, emb, settings)
        self.fM, self.n, self.largest = fM, n, largest
        self.comparison = settings.model == "second-order"
        self.name = "M_max" if largest else "M_min"
        self.kind = "sup" if largest else "inf"

    @property
    def method(self) -> str:
        return self.model.method + ", vertex maximisation, rigorous eigenvalue residual bounds" + (
            ", comparison-matrix eigenvalue bound" if self.comparison else "")

    def _loewner_shift(self, A: AffineForm, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The matrix added to every vertex for the pure second-order terms, and the bound of its error.

        With :math:`\\sigma = +1` for :math:`\\lambda_{\\max}` and :math:`-1` for :math:`-\\lambda_{\\min}`,
        :math:`\\sigma\\tfrac12\\sum_i Q_i\\delta_i^2 \\preceq \\sum_i \\tfrac12 r_i^2 P_i + W`,
        :math:`P_i` the positive part of :math:`\\sigma Q_i` (:func:`_psd_part`, :math:`t = \\delta_i^2/r_i^2`);
        returns :math:`\\sigma\\sum_i \\tfrac12 r_i^2 P_i` and an entrywise bound of :math:`W` plus rounding.
        """
        N, n, d = A.c.shape[0], self.n, radius.shape[1]
        sgn = 1.0 if self.largest else -1.0
        Qm = np.moveaxis(A.q.reshape(N, n, n, d), -1, 1)  # (N, d, n, n), symmetric: upper-triangle outputs
        P, B = _psd_part(sgn * Qm)
        w = 0.5 * radius * radius
        S = np.einsum("nd,ndij->nij", w, P)
        err = np.einsum("nd,ndij->nij", w, B + _gamma(d + 3) * np.abs(P))
        return sgn * S, SAFE * SAFE * err + TINY

    def _sharpen(self, bound: np.ndarray, at: tuple[np.ndarray, np.ndarray], lam: np.ndarray, X: np.ndarray,
                 eps: np.ndarray, fn: np.ndarray, E: np.ndarray, above: Callable[[np.ndarray], np.ndarray]) -> None:
        """Lower Weyl's vertex bounds ``bound`` ``(N, V)`` by Gershgorin's and the comparison bound where that can
        lower a box's bound (in place).

        ``at``: the vertices above the threshold; ``lam``, ``X``, ``eps``, ``fn``: :func:`eig_bounds` of the vertex
        matrices, ``E`` ``(N, n, n)`` the boxes' majorants. First at each box's vertex of largest float extreme
        eigenvalue among those; then at its other vertices whose bound is still above both the threshold and
        that vertex's bound, each bound where the one before leaves it there (the other vertices cannot hold
        the box's largest bound, so the box's bound is the same as with every bound at every vertex).
        """
        N, V = bound.shape
        cand = np.zeros((N, V), dtype=bool)
        cand[at] = True
        boxes = np.nonzero(cand.any(axis=1))[0]
        if not boxes.size:
            return
        t = -1 if self.largest else 0
        ext = (1.0 if self.largest else -1.0) * lam[..., t]
        top = np.argmax(np.where(cand, ext, -np.inf), axis=1)[boxes]

        def sharpen(where: tuple[np.ndarray, np.ndarray], floor: np.ndarray | None) -> None:
            Eh, lam_s = _rotated_majorant(lam[where], X[where], eps[where], fn[where], E[where[0]], self.largest)
            bound[where] = np.minimum(bound[where], _gershgorin_upper(Eh, lam_s, self.largest))
            if not self.comparison:
                return
            keep = above(bound[where])
            if floor is not None:
                keep &= bound[where] > floor
            if keep.any():
                sub = (where[0][keep], where[1][keep])
                bound[sub] = np.minimum(bound[sub], _comparison_upper(Eh[keep], lam_s[keep]))

        sharpen((boxes, top), None)
        floor = np.full(N, np.inf)
        floor[boxes] = bound[boxes, top]
        cand[boxes, top] = False
        cand &= bound > floor[:, None]
        rest = np.nonzero(cand)
        if rest[0].size:
            sharpen(rest, floor[rest[0]])

    def _perron_score(self, A: AffineForm, radius: np.ndarray, bound: np.ndarray, lam: np.ndarray, X: np.ndarray,
                      eps: np.ndarray, fn: np.ndarray, E: np.ndarray) -> np.ndarray:
        """Split scores ``(N, d)``: each entry's remainder share weighted by the direction that sets the box's bound.

        At each box's vertex of largest bound, the Perron vector :math:`z` of the comparison matrix
        :math:`\\sigma\\hat\\Lambda + \\hat E` gives the eigen-directions its bound comes from; in joint
        coordinates their weights are :math:`w = |X||z|`, and variable :math:`k` scores
        :math:`\\sum_{ij} w_iw_j\\,\\mathrm{share}_{ij,k}` (a heuristic: any choice of split keeps the search sound).
        """
        N, n = bound.shape[0], self.n
        v = np.argmax(np.where(np.isfinite(bound), bound, -np.inf), axis=1)
        rows = np.arange(N)
        Eh, lam_s = _rotated_majorant(lam[rows, v], X[rows, v], eps[rows, v], fn[rows, v], E, self.largest)
        B = _comparison_matrix(Eh, lam_s)
        B = np.where(np.isfinite(B), B, 0.0)
        z = np.abs(np.linalg.eigh(B)[1][:, :, -1])
        w = np.einsum("nij,nj->ni", np.abs(X[rows, v]), z)
        share = A.share.reshape(N, n, n, -1)
        score = np.einsum("ni,nj,nijk->nk", w, w, share)
        return score + 1e-9 * self._score(A, radius)

    def upper(self, centre, radius, threshold=math.inf, values=None):
        N, n = centre.shape[0], self.n
        A = self.model.affine(centre, radius)
        Mc = A.c.reshape(N, n, n)
        E = A.e.reshape(N, n, n)
        score = None
        if A.q is not None and self.use_vertices:
            shift, serr = self._loewner_shift(A, radius)
            Mc = Mc + shift
            E = E + serr + _U * np.abs(Mc)
        if self.use_vertices:
            off, err = _vertex_offsets(A, radius, self.signs)
            V = off.shape[1]
            Av = Mc[:, None] + off.reshape(N, V, n, n)
            E = E + err.reshape(N, n, n) + _U * np.abs(Mc) + _U * np.max(np.abs(Av), axis=1)
            lmin, lmax, eps, X, lam, fn = eig_bounds(Av, full=True)
            E = np.maximum(E, E.swapaxes(1, 2))
            ext = up(lmax + eps) if self.largest else up(eps - lmin)
            # both bound the perturbed extreme eigenvalue at a vertex, which is largest at a vertex: the box
            # bound is the largest over the vertices of the smaller of the two. Weyl's at every vertex; the
            # Gershgorin bound only where it is above the threshold (everywhere if none)
            bound = up(ext + _sym_majorant_norm(E)[:, None])
            above = (lambda b: b > threshold) if math.isfinite(threshold) else (lambda b: np.ones(b.shape, bool))
            self._sharpen(bound, np.nonzero(above(bound)), lam, X, eps, fn, E, above)
            ub = np.max(bound, axis=1)
            if self.name in self.settings.perron_score:
                score = self._perron_score(A, radius, bound, lam, X, eps, fn, E)
        else:
            lmin, lmax, eps, X, lam, fn = eig_bounds(Mc, full=True)
            E = E + _spread(A, radius).reshape(N, n, n)
            E = np.maximum(E, E.swapaxes(1, 2))
            ext = up(lmax + eps) if self.largest else up(eps - lmin)
            weyl = up(ext + _sym_majorant_norm(E))
            # both are rigorous (every float step rounded up): keep the smaller
            ub = np.minimum(weyl, extreme_eig_perturbed(lam, X, eps, fn, E, self.largest, self.comparison))
        return np.where(np.isnan(ub), np.inf, ub), self._score(A, radius) if score is None else score

    def value(self, x):
        N, n = x.shape[0], self.n
        Ms = np.array(self.fM.map(N)(self.emb.full(x).T)).reshape(n, N, n).transpose(1, 0, 2)
        lam = np.linalg.eigvalsh(Ms)
        return lam[:, -1] if self.largest else -lam[:, 0]

    def attained_lower(self, x):
        n = self.n
        A = self.model.affine(x[None, :], np.zeros((1, self.d)))
        Mc = A.c.reshape(1, n, n)
        E = A.e.reshape(1, n, n)
        E = np.maximum(E, E.swapaxes(1, 2))
        lmin, lmax, eps, _ = eig_bounds(Mc)
        # a lower bound of the maximised quantity at x (Weyl, point enclosure)
        weyl = (lmax - eps - _sym_majorant_norm(E)) if self.largest else (-lmin - eps - _sym_majorant_norm(E))
        return float(down(down(weyl))[0])


class _Gravity(_Quantity):
    """:math:`\\|G(q)\\|_2` on the box."""

    name = "G_max"

    def __init__(self, model: _TermModel, emb: _Embedding, settings: CertifySettings, fG: ca.Function, n: int) -> None:
        super().__init__(model, emb, settings)
        self.fG, self.n = fG, n

    @property
    def method(self) -> str:
        return self.model.method + ", vertex maximisation of the Euclidean norm"

    def upper(self, centre, radius, threshold=math.inf, values=None):
        A = self.model.affine(centre, radius)
        if self.d == 0:
            norms = np.sqrt(np.sum(A.c * A.c, axis=1))
            e = A.e + _U * np.abs(A.c)
        elif self.use_vertices:
            off, err = _vertex_offsets(A, radius, self.signs)
            Gv = A.c[:, None, :] + off
            norms = np.max(np.sqrt(np.sum(Gv * Gv, axis=2)), axis=1)
            e = A.e + err + _U * (np.abs(A.c) + np.max(np.abs(Gv), axis=1))
        else:
            norms = np.sqrt(np.sum(A.c * A.c, axis=1)) + np.sqrt(np.sum(_spread(A, radius) ** 2, axis=1))
            e = A.e + _U * np.abs(A.c)
        ub = up(up(SAFE * (SAFE * norms + SAFE * np.sqrt(np.sum(e * e, axis=1)) + TINY)))
        return np.where(np.isnan(ub), np.inf, ub), self._score(A, radius)

    def value(self, x):
        N = x.shape[0]
        Gs = np.array(self.fG.map(N)(self.emb.full(x).T)).T
        return np.linalg.norm(Gs, axis=1)

    def attained_lower(self, x):
        A = self.model.affine(x[None, :], np.zeros((1, self.d)))
        # |y| >= |c| - |y - c|; the float norm of c is within a relative (n+1)u of the exact one
        nc = np.sqrt(np.sum(A.c * A.c)) * (1.0 - _gamma(2 * self.n + 4))
        return float(down(down(nc - SAFE * np.sqrt(np.sum(A.e * A.e)) - TINY)))


def _unfolding_grams(T: np.ndarray) -> np.ndarray:
    """The Gram matrices ``(..., 3, n, n)`` of the three unfoldings of float tensors ``(..., k, i, j)``."""
    P1 = np.einsum("...kij,...kil->...jl", T, T)  # sum_k C_k^T C_k
    P2 = np.einsum("...kij,...klj->...il", T, T)  # sum_k C_k C_k^T
    P3 = np.einsum("...kij,...lij->...kl", T, T)  # Gram matrix of the slices
    return np.stack([P1, P2, P3], axis=-3)


def _unfold_norm_upper(T: np.ndarray, P: np.ndarray | None = None) -> np.ndarray:
    """Rigorous upper bound of :math:`\\|T\\|_\\sigma` for float tensors ``(..., k, i, j)``: the smallest unfolding norm.

    ``P``: their :func:`_unfolding_grams`, if already computed.
    """
    n = T.shape[-1]
    if P is None:
        P = _unfolding_grams(T)
    fro2 = np.sum(T * T, axis=(-3, -2, -1))
    # each Gram entry is a sum of n^2 rounded products: error <= gamma |T||T| <= gamma ||T||_F^2
    lam = lambda_max_upper(P) + _gamma(n * n + 1) * SAFE * fro2[..., None]
    return SAFE * np.sqrt(np.maximum(np.min(lam, axis=-1), 0.0)) + TINY


@functools.cache
def _multisets3(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The index triples ``a <= b <= c`` of ``range(n)`` and how many orderings each has."""
    trip = np.array([t for t in itertools.combinations_with_replacement(range(n), 3)], dtype=int)
    mult = np.array([6 // math.prod(math.factorial(t.count(x)) for x in set(t)) for t in map(tuple, trip)], float)
    return trip, mult


#: Largest measured ratio of the smallest unfolding norm to the tensor norm of the Coriolis slices
#: (1.30 at 3000 seeded UR5e configurations, 1.26 on iiwa14, 1.17 on FR3): a box whose
#: unfolding bound, divided by it, is still above the threshold is not refined. It does not bear on soundness.
UNFOLD_EXCESS = 1.3

#: Vertex tensors of a box refined by the sextic form first (those of largest unfolding bound); the
#: others only if these fall below the threshold. It does not bear on soundness.
SEXTIC_FIRST = 2


@functools.cache
def _sextic_plan(n: int) -> tuple[np.ndarray, ...]:
    """The triples of :func:`_multisets3`, the pairs ``a <= b`` (``px``, ``py``), and for each triple
    ``(a, b, c)`` the pair and the third index of its three products ``Q_ab C_c, Q_ac C_b, Q_bc C_a``
    (``pc``, ``cc``, each ``(T, 3)``)."""
    trip, mult = _multisets3(n)
    pairs = list(itertools.combinations_with_replacement(range(n), 2))
    index = {p: i for i, p in enumerate(pairs)}
    pc = np.array([[index[(a, b)], index[(a, c)], index[(b, c)]] for a, b, c in trip.tolist()])
    cc = np.array([[c, b, a] for a, b, c in trip.tolist()])
    px = np.array([p[0] for p in pairs])
    py = np.array([p[1] for p in pairs])
    return trip, mult, px, py, pc, cc


def _sextic_norm_upper(T: np.ndarray) -> np.ndarray:
    """Rigorous upper bound of :math:`\\|T\\|_\\sigma` for float tensors ``(..., k, i, j)`` from the sextic form.

    With :math:`A(u) = \\sum_k u_k C_k`, :math:`\\|T\\|_\\sigma = \\max_{\\|u\\|=1}\\|A(u)\\|_2` and
    :math:`\\|A\\|_2^6 \\le \\operatorname{tr}((A^\\top A)^3) = \\|A A^\\top A\\|_F^2`.
    :math:`A A^\\top A = \\sum_{abc} u_a u_b u_c H_{abc}`, :math:`H_{abc} = C_a C_b^\\top C_c`, is
    linear in :math:`u \\otimes u \\otimes u` (unit, symmetric), so with :math:`H` averaged over
    the orderings of :math:`(a, b, c)`, :math:`\\|T\\|_\\sigma^6 \\le \\lambda_{\\max}(K)`,
    :math:`K = \\sum_{abc} \\operatorname{vec} H_{abc} \\operatorname{vec} H_{abc}^\\top`
    (:math:`n^2 \\times n^2`), the average computed as
    :math:`(Q_{ab}C_c + Q_{ac}C_b + Q_{bc}C_a)/6` with :math:`Q_{ab} = C_aC_b^\\top + C_bC_a^\\top`
    (two sums of :math:`n` products, three additions, two roundings of the weights).
    Float errors: :math:`|\\hat H - H| \\le \\gamma_{3n+10}\\,\\overline H`
    with :math:`\\overline H` the same products of :math:`|C_k|`; then
    :math:`\\|\\hat K - K\\|_2 \\le \\epsilon(2F + \\epsilon) + \\gamma_{m}F^2`,
    :math:`F = \\|\\overline H\\|_F`, :math:`\\epsilon = \\gamma_{3n+10} F`.
    """
    shape = T.shape[:-3]
    n = T.shape[-1]
    C = T.reshape((-1, n, n, n))
    chunk = max(1, 2**22 // n**5)  # R holds n^4 (n + 1) / 2 floats a tensor
    if C.shape[0] > chunk:
        return np.concatenate([_sextic_norm_upper(C[i:i + chunk]) for i in range(0, C.shape[0], chunk)]).reshape(shape)
    if C.shape[0] == 0:
        return np.zeros(shape)
    trip, mult, px, py, pc, cc = _sextic_plan(n)
    w = np.sqrt(mult) / 6.0
    N = C.shape[0]
    Cf = C.reshape(N, n * n, n)
    P = (Cf @ np.swapaxes(Cf, -1, -2)).reshape(N, n, n, n, n)  # [a, i, b, k]: (C_a C_b^T)_ik
    Qp = P[:, px, :, py] + P[:, py, :, px]  # (pairs, N, i, k): C_a C_b^T + C_b C_a^T for a <= b
    Ct = np.ascontiguousarray(C.transpose(0, 2, 1, 3)).reshape(N, n, n * n)  # [k, (c, l)]
    R = (np.ascontiguousarray(Qp.transpose(1, 0, 2, 3)).reshape(N, -1, n) @ Ct).reshape(N, len(px), n, n, n)
    # R[:, p, i, c, l] = (Q_p C_c)_il; the average over the orderings of (a, b, c) is
    # (Q_ab C_c + Q_ac C_b + Q_bc C_a) / 6
    Hs = R[:, pc[:, 0], :, cc[:, 0]] + R[:, pc[:, 1], :, cc[:, 1]] + R[:, pc[:, 2], :, cc[:, 2]]  # (T, N, i, l)
    Hs = Hs.reshape(len(trip), N, n * n) * w[:, None, None]
    K = np.einsum("tna,tnb->nab", Hs, Hs, optimize=True)
    # sum over all orderings of ||C_a||_F^2 ||C_b||_F^2 ||C_c||_F^2 bounds ||H-bar||_F^2 (Frobenius submultiplicative)
    F = SAFE * np.sum(C * C, axis=(1, 2, 3)) ** 1.5
    eps_h = _gamma(3 * n + 10) * SAFE * F
    err_k = eps_h * (2.0 * F + eps_h) + _gamma(len(trip) + 2) * SAFE * F * F
    lam = SAFE * (np.maximum(lambda_max_upper(K), 0.0) + err_k)
    out = SAFE * lam ** (1.0 / 6.0) * (1.0 + 4 * _U) + TINY
    return out.reshape(shape)


def _tensor_majorant_norm(E: np.ndarray) -> np.ndarray:
    """Upper bound of :math:`\\|B\\|_\\sigma` for every tensor with :math:`|B| \\le E` (``(..., k, i, j)``).

    :math:`|\\sum B_{kij} y_i x_j v_k| \\le \\sum E_{kij}|y_i||x_j||v_k|`, so :math:`\\|B\\|_\\sigma \\le \\|E\\|_\\sigma`,
    bounded by the smallest of the Frobenius norm, the largest row sum of the
    unfoldings' Gram matrices (Gershgorin, non-negative entries) and the
    unfolding norms themselves (:func:`_unfold_norm_upper`).
    """
    n = E.shape[-1]
    fro = np.sqrt(np.sum(E * E, axis=(-3, -2, -1)))
    P = _unfolding_grams(E)
    rows = np.min(np.max(np.sum(P, axis=-1), axis=-1), axis=-1)
    out = np.asarray(SAFE * SAFE * np.minimum(fro, np.sqrt(SAFE * rows)) + TINY).reshape(-1)
    finite = np.isfinite(out)  # an infinite or NaN remainder stays so (the eigensolver would not converge)
    if finite.any():
        flat, grams = E.reshape(-1, n, n, n)[finite], P.reshape(-1, 3, n, n)[finite]
        out[finite] = np.minimum(out[finite], _unfold_norm_upper(flat, grams))
    return out.reshape(E.shape[:-3])


def _hopm(T: np.ndarray, iters: int = 30) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Alternating power iterations for :math:`\\max y^\\top (\\sum_k v_k C_k) x`; value and unit ``v, x, y``."""
    N = T.shape[0]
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


class _Coriolis(_Quantity):
    """:math:`\\max_{\\|v\\|=1}\\|C(q, v)\\|_2` on the box: the spectral norm of the slice tensor.

    With :math:`T_{ijk} = (C_k)_{ij}`, :math:`C(q,v) = \\sum_k v_k C_k(q)`, the
    quantity is :math:`\\|T\\|_\\sigma = \\max_{\\|x\\|=\\|y\\|=\\|v\\|=1} \\sum T_{ijk} y_i x_j v_k`,
    bounded here by the spectral norms of the three unfoldings of :math:`T`.
    """

    name = "C_max"

    def __init__(self, model: _TermModel, emb: _Embedding, settings: CertifySettings, fC: ca.Function, n: int,
                 d: int | None = None) -> None:
        super().__init__(model, emb, settings, d)
        self.fC, self.n = fC, n

    @property
    def method(self) -> str:
        return self.model.method + ", vertex maximisation, unfolding norms of the slice tensor" + (
            ", sextic form near the threshold" if self.settings.sextic else "")

    def _vertex_tensors(self, centre: np.ndarray, radius: np.ndarray) -> tuple[AffineForm, np.ndarray, np.ndarray]:
        """The model, the float vertex tensors ``(N, V, k, i, j)`` of its affine part and the remainder ``(N, k, i, j)``."""
        N, n = centre.shape[0], self.n
        A = self.model.affine(centre, radius)
        e = A.e.reshape(N, n, n, n)
        if self.use_vertices and self.d:
            off, err = _vertex_offsets(A, radius, self.signs)
            Tv = A.c[:, None, :] + off
            e = e + (err + _U * (np.abs(A.c) + np.max(np.abs(Tv), axis=1))).reshape(e.shape)
            return A, Tv.reshape(N, -1, n, n, n), e
        if self.d:
            e = e + _spread(A, radius).reshape(e.shape)
        return A, A.c.reshape(N, 1, n, n, n), e

    def upper(self, centre, radius, threshold=math.inf, values=None):
        # boxes in chunks: the vertex tensors of a whole batch would not stay in cache
        chunk = max(1, 2**20 // (max(self.signs.shape[0], 1) * self.n**3))
        if centre.shape[0] > chunk:
            parts = [self.upper(centre[i:i + chunk], radius[i:i + chunk], threshold,
                                None if values is None else values[i:i + chunk])
                     for i in range(0, centre.shape[0], chunk)]
            return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
        N = centre.shape[0]
        A, Tv, e = self._vertex_tensors(centre, radius)
        per_vertex = _unfold_norm_upper(Tv)
        rem = _tensor_majorant_norm(e)
        if self.settings.sextic and np.isfinite(threshold) and values is not None:
            per_vertex, rem = self._sharpen(A, Tv, e, per_vertex, rem, threshold, values)
        ub = up(up(SAFE * (np.max(per_vertex, axis=1) + rem)))
        score = self._score(A, radius) if self.d else np.zeros((N, 0))
        if self.d and self.name in self.settings.perron_score:
            n = self.n
            ef = np.where(np.isfinite(e), e, 0.0)
            _, v, x, y = _hopm(ef)
            share = A.share.reshape(N, n, n, n, -1)
            score = np.einsum("nkijd,nk,ni,nj->nd", share, np.abs(v), np.abs(y), np.abs(x)) + 1e-9 * score
        return np.where(np.isnan(ub), np.inf, ub), score

    def _sharpen(self, A: AffineForm, Tv: np.ndarray, e: np.ndarray, per_vertex: np.ndarray, rem: np.ndarray,
                 threshold: float, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The sextic-form bound (:func:`_sextic_norm_upper`) on the remainder and the vertices near ``threshold``.

        Returns the vertex bounds and the remainder's tensor-norm bounds
        ``rem``, both lowered on the boxes refined (``e`` the remainder tensors).

        It costs some 30 times the unfolding bound per vertex tensor, so it is
        spent only on boxes that it is likely to set aside: those whose
        unfolding bound, scaled by the ratio of the tensor norm at the box
        centre (``values``, the alternating power method) to the unfolding
        bound there, would be below ``threshold``. The prediction
        only chooses where to spend; every bound kept is rigorous.
        """
        top = np.max(per_vertex, axis=1)
        pick = np.flatnonzero((top + rem > threshold) & (top / UNFOLD_EXCESS + rem <= threshold))
        if not pick.size:
            return per_vertex, rem
        Tc = A.c[pick].reshape(-1, self.n, self.n, self.n)
        share = np.clip(values[pick] / _unfold_norm_upper(Tc), 1.0 / UNFOLD_EXCESS, 1.0)
        pick = pick[top[pick] * share + rem[pick] <= threshold]
        if not pick.size:
            return per_vertex, rem
        rem = rem.copy()
        rem[pick] = np.minimum(rem[pick], _sextic_norm_upper(e[pick]))
        out = per_vertex.copy()
        sub = out[pick]
        Tp = Tv[pick]
        limit = (threshold - rem[pick])[:, None]
        above = sub > limit
        # first the vertices of largest unfolding bound: a box that one of them keeps above the
        # threshold is not set aside whatever the others give, and they keep their unfolding bounds
        rank = np.empty_like(sub, dtype=int)
        np.put_along_axis(rank, np.argsort(-sub, axis=1), np.arange(sub.shape[1])[None, :], axis=1)
        first = above & (rank < SEXTIC_FIRST)
        sub[first] = np.minimum(sub[first], _sextic_norm_upper(Tp[first]))
        rest = above & ~first & ~np.any(first & (sub > limit), axis=1)[:, None]
        sub[rest] = np.minimum(sub[rest], _sextic_norm_upper(Tp[rest]))
        out[pick] = sub
        return out, rem

    def slices(self, x: np.ndarray) -> np.ndarray:
        """Float slices ``(N, k, i, j)`` of :math:`C(q, e_k)` at points ``(N, d_q)``."""
        N, n = x.shape[0], self.n
        qq = np.repeat(self.emb.full(x), n, axis=0)
        V = np.tile(np.eye(n), (N, 1))
        out = np.array(self.fC.map(N * n)(qq.T, V.T))  # (n, N*n*n): column (b*n + k)*n + j
        return out.reshape(n, N, n, n).transpose(1, 2, 0, 3)

    def value(self, x):
        T = self.slices(x)
        val, *_ = _hopm(T)
        # a local maximum of the multilinear form; the slice norms are attained values too
        single = np.max(np.linalg.norm(T, ord=2, axis=(2, 3)), axis=1)
        return np.maximum(val, single)

    def attained_lower(self, x):
        n, dq = self.n, self.emb.d
        A = self.model.affine(x[None, :dq], np.zeros((1, dq)))
        T, E = A.c.reshape(n, n, n), A.e.reshape(n, n, n)
        _, v, xx, y = _hopm(T[None])
        v, xx, y = v[0], xx[0], y[0]
        s = float(np.einsum("kij,i,j,k->", T, y, xx, v))
        mag = float(np.einsum("kij,i,j,k->", np.abs(T), np.abs(y), np.abs(xx), np.abs(v)))
        err = float(np.einsum("kij,i,j,k->", E, np.abs(y), np.abs(xx), np.abs(v)))
        lower = s - _gamma(n**3 + 3 * n + 4) * SAFE * mag - SAFE * err
        norms = np.linalg.norm(v) * np.linalg.norm(xx) * np.linalg.norm(y) * (1.0 + _gamma(3 * n + 6))
        return float(down(down(lower / norms)))


class _CoriolisSphere(_Coriolis):
    """:math:`\\|C(q, u)\\|_2` over the box and the unit sphere, branching over both.

    A unit :math:`u` whose largest entry in magnitude is :math:`u_j` is
    :math:`v/\\|v\\|` with :math:`v = u/|u_j|` on the face :math:`v_j = \\pm 1` of the cube
    :math:`[-1, 1]^n`; :math:`\\|C(q, -v)\\| = \\|C(q, v)\\|`, so the faces
    :math:`v_j = 1` suffice. The search coordinates are ``(q, v)``.

    ``second_order``: on a sub-box, :math:`\\|C(q, u)\\|_2 \\le \\rho\\max_{a,b}\\|C(q_a, w_b)\\|_2`
    over the vertices :math:`q_a` and the normalised vertices :math:`w_b = v_b/\\|v_b\\|`, with
    :math:`\\rho = 1 + \\sum_k r_k^2/(2\\min\\|v\\|^2)` (see the derivation page);
    otherwise the earlier :math:`\\max_{a,b}\\|C(q_a, v_b)\\|_2/\\min\\|v\\|`.
    """

    def __init__(self, model: _TermModel, emb: _Embedding, settings: CertifySettings, fC: ca.Function, n: int,
                 second_order: bool) -> None:
        super().__init__(model, emb, settings, fC, n, d=emb.d + n)
        self.second_order = second_order
        self.qsigns = _signs(emb.d)
        self.vsigns = _signs(n - 1) if second_order else _signs(n)

    @property
    def method(self) -> str:
        return self.model.method + (
            ", vertex maximisation over (q, v) boxes, sphere split by cube faces"
            + (", normalised vertices (second order)" if self.second_order else "")
        )

    def roots(self, lo, hi):
        out = []
        for j in range(self.n):
            vlo, vhi = -np.ones(self.n), np.ones(self.n)
            vlo[j] = 1.0
            out.append((np.concatenate([lo, vlo]), np.concatenate([hi, vhi])))
        return out

    def start(self, q, v):
        v = np.eye(self.n)[0] if v is None else np.asarray(v, float)
        j = int(np.argmax(np.abs(v)))
        return np.concatenate([np.asarray(q, float)[list(self.emb.dims)], v / v[j]])

    def _velocity_vertices(self, vc: np.ndarray, vr: np.ndarray) -> np.ndarray:
        """Vertices ``(N, V, n)`` of the velocity boxes (one per free sign pattern)."""
        N, n = vc.shape
        if not self.second_order:
            return vc[:, None, :] + self.vsigns[None] * vr[:, None, :]
        # the face coordinate (zero width) gets no sign of its own: 2**(n-1) distinct vertices
        face = np.argmin(vr, axis=1)
        free = np.array([[k for k in range(n) if k != j] for j in range(n)])[face]  # (N, n-1)
        out = np.repeat(vc[:, None, :], self.vsigns.shape[0], axis=1)
        rows = np.arange(N)[:, None, None]
        cols = np.arange(self.vsigns.shape[0])[None, :, None]
        vr_free = np.take_along_axis(vr, free, axis=1)
        out[rows, cols, free[:, None, :]] += self.vsigns[None] * vr_free[:, None, :]
        return out

    def upper(self, centre, radius, threshold=math.inf, values=None):
        chunk = max(1, 65536 // (self.qsigns.shape[0] * self.vsigns.shape[0]))
        if centre.shape[0] > chunk:
            parts = [self.upper(centre[i:i + chunk], radius[i:i + chunk]) for i in range(0, centre.shape[0], chunk)]
            return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
        N, n, dq = centre.shape[0], self.n, self.emb.d
        qc, qr = centre[:, :dq], radius[:, :dq]
        vc, vr = centre[:, dq:], radius[:, dq:]
        A = self.model.affine(qc, qr)
        if dq:
            off, err = _vertex_offsets(A, qr, self.qsigns)
            Tq = A.c[:, None, :] + off
            e = A.e + err + _U * (np.abs(A.c) + np.max(np.abs(Tq), axis=1))
        else:
            Tq = A.c[:, None, :]
            e = A.e + _U * np.abs(A.c)
        Tq = Tq.reshape(N, -1, n, n, n)
        e = e.reshape(N, n, n, n)
        vv = self._velocity_vertices(vc, vr)
        K = np.einsum("nakij,nbk->nabij", Tq, vv)
        KtK = np.einsum("nabij,nabil->nabjl", K, K)
        fro2 = np.sum(K * K, axis=(-2, -1))
        # K and K^T K are sums of n rounded products: gamma terms in the Frobenius norm
        absK = np.einsum("nakij,nbk->nabij", np.abs(Tq), np.abs(vv))
        kerr = _gamma(n + 2) * SAFE * np.sqrt(np.sum(absK * absK, axis=(-2, -1)))
        lam = lambda_max_upper(KtK) + _gamma(n + 2) * SAFE * fro2
        norms = SAFE * np.sqrt(np.maximum(lam, 0.0)) + kerr + TINY  # >= ||C(q_a, v_b)||_2
        vmag = np.maximum(np.abs(vc - vr), np.abs(vc + vr))
        vmig = np.where((vc - vr) * (vc + vr) <= 0, 0.0, np.minimum(np.abs(vc - vr), np.abs(vc + vr)))
        vmin = np.sqrt(np.sum(vmig * vmig, axis=1)) * (1.0 - _gamma(n + 2))
        Emat = np.einsum("nkij,nk->nij", e, vmag)
        rem = SAFE * SAFE * np.sqrt(np.sum(Emat * Emat, axis=(1, 2))) + TINY
        if self.second_order:
            vnorm = np.sqrt(np.sum(vv * vv, axis=2)) * (1.0 - _gamma(n + 2))  # <= ||v_b||
            top = np.max(up(norms / vnorm[:, None, :]).reshape(N, -1), axis=1)
            ratio = up(1.0 + SAFE * np.sum(vr * vr, axis=1) / (2.0 * vmin * vmin))
            ub = up(SAFE * (top * ratio + up(rem / vmin)))
            # whatever the velocity patch, the unfolding norms of the q-box bound it too
            unfold = np.max(_unfold_norm_upper(Tq), axis=1) + _tensor_majorant_norm(e)
            ub = np.minimum(ub, up(up(SAFE * unfold)))
            vscore = top[:, None] * vr * vr / (2.0 * vmin[:, None] ** 2)
        else:
            top = np.max(norms.reshape(N, -1), axis=1)
            ub = up(up(SAFE * (top + rem)) / vmin)
            vscore = top[:, None] * (np.abs(vc) * vr + vr * vr) / np.sum(vc * vc, axis=1, keepdims=True)
        share = A.share.reshape(N, n, n, n, dq)
        qscore = np.einsum("nkijd,nk->nd", share, vmag) if dq else np.zeros((N, 0))
        score = np.concatenate([qscore, vscore], axis=1) + 1e-12 * radius
        return np.where(np.isnan(ub), np.inf, ub), score

    def value(self, x):
        dq = self.emb.d
        T = self.slices(x[:, :dq])
        u = x[:, dq:] / np.linalg.norm(x[:, dq:], axis=1, keepdims=True)
        Cu = np.einsum("nkij,nk->nij", T, u)
        return np.linalg.norm(Cu, ord=2, axis=(1, 2))


# --- the trigonometric forms of M -----------------------------------------------------------
def _upper_triangle_index(n: int) -> np.ndarray:
    """``(n, n)``: output of ``M_ij`` in the list of the upper triangle ``[M_ij for j for i <= j]``."""
    tri: dict[tuple[int, int], int] = {}
    for j in range(n):
        for i in range(j + 1):
            tri[(i, j)] = len(tri)
    return np.array([[tri[(min(i, j), max(i, j))] for j in range(n)] for i in range(n)])


#: Contraction cost (:meth:`feasibility.interval.TrigPolynomial.contraction_cost`, order 4) of the Christoffel
#: symbols above which they are contracted through M: measured faster on FR3 (3.3 against 6.8 ms a box, cost
#: 2.3e8) and iiwa14 (0.91 against 1.05 ms, 2.6e7), slower on UR5e (0.35 against 0.27 ms, 1.6e6)
CONTRACT_THROUGH_MIN = 10_000_000


def _christoffel(tpM: TrigPolynomial, n: int, through: bool = True) -> tuple[TrigPolynomial, np.ndarray]:
    """Christoffel symbols :math:`\\Gamma_{ijk}` (:math:`j \\le k`) of :math:`M` as one trigonometric polynomial.

    .. math::

        \\Gamma_{ijk} = \\tfrac12(\\partial_k M_{ij} + \\partial_j M_{ik} - \\partial_i M_{jk})

    Returns the polynomial and the ``(k, i, j)`` index of :math:`(C_k)_{ij} = \\Gamma_{i,\\min(j,k),\\max(j,k)}`.
    With ``through``, where the contraction of the symbols themselves costs
    more than :data:`CONTRACT_THROUGH_MIN`, their derivatives at box centres
    are contracted through ``tpM`` instead
    (:meth:`feasibility.interval.TrigPolynomial.contract_through`).
    """
    tri = _upper_triangle_index(n)
    pos = {q: a for a, q in enumerate(tpM.dims)}
    dM = {q: tpM.derivative(a) for q, a in pos.items()}
    zero = np.zeros(tpM.mid.shape[1:])

    def term(m: int, o: int) -> tuple[np.ndarray, np.ndarray, float]:
        if m in dM:
            return dM[m].mid[o], dM[m].rad[o], float(dM[m].tau[o])
        # a joint the kept polynomial does not depend on: only the dropped part varies with it
        # (a trigonometric polynomial of degree D with coefficient sum tau has |derivative| <= D tau)
        return zero, zero, float(tpM.constant_dims.get(m, 0) * tpM.tau[o])

    keys, mids, rads, taus = [], [], [], []
    weights, axes, outputs = [], [], []  # the same sum, term by term, for the contraction through M
    for i in range(n):
        for j in range(n):
            for k in range(j, n):
                # Gamma_ijk = (d_k M_ij + d_j M_ik - d_i M_jk) / 2: (weight, derivative axis, entry of M)
                terms = ((0.5, k, tri[i, j]), (0.5, j, tri[i, k]), (-0.5, i, tri[j, k]))
                (A, rA, tA), (B, rB, tB), (Cm, rC, tC) = (term(m, o) for _, m, o in terms)
                keys.append((i, j, k))
                mids.append(0.5 * ((A + B) - Cm))
                rads.append(SAFE * (0.5 * (rA + rB + rC) + _U * (np.abs(A) + np.abs(B) + np.abs(Cm))) + TINY)
                taus.append(SAFE * 0.5 * (tA + tB + tC) + TINY)
                weights.append([wt if m in pos else 0.0 for wt, m, _ in terms])
                axes.append([pos.get(m, 0) for _, m, _ in terms])
                outputs.append([o for _, _, o in terms])
    tp = TrigPolynomial.from_coefficients(np.array(mids), np.array(rads), np.array(taus), tpM.K, tpM.dims, tpM.n_in)
    if through and tp.contraction_cost(4) > CONTRACT_THROUGH_MIN:
        # derivatives at the box centres from M's contraction, one order up: 28 outputs instead of 196 on 7 joints
        tp.contract_through(tpM, np.array(weights), np.array(axes), np.array(outputs))
    index = {key: a for a, key in enumerate(keys)}
    slices = np.array([[[index[(i, min(j, k), max(j, k))] for j in range(n)] for i in range(n)] for k in range(n)])
    return tp, slices
class _Folded(_Quantity):
    """A quantity searched over the part of its box that its symmetries fold the box onto.

    Every bound is the inner quantity's bound plus the symmetries' margin, so
    it holds for the rest of the box too (:mod:`feasibility.symmetry`).
    """

    def __init__(self, inner: _Quantity, symmetry: Symmetry, share: float) -> None:
        self.inner, self.symmetry, self.share = inner, symmetry, share
        self.model, self.emb, self.settings, self.d = inner.model, inner.emb, inner.settings, inner.d
        self.use_vertices, self.signs = inner.use_vertices, inner.signs
        self.name, self.kind = inner.name, inner.kind
        self.margin = float(up(np.float64(symmetry.margin)))

    @property
    def method(self) -> str:
        return self.inner.method + f", {self.share:.3g} of the box searched by symmetries of the dynamics"

    def configuration(self, x):
        return self.inner.configuration(x)

    def start(self, q, v):
        return self.symmetry.fold(self.inner.start(q, v))

    def upper(self, centre, radius, threshold=math.inf, values=None):
        ub, score = self.inner.upper(centre, radius, threshold - self.margin, values)
        return up(ub + self.margin), score

    def value(self, x):
        return self.inner.value(x)

    def attained_lower(self, x):
        return self.inner.attained_lower(x)


def _symmetry(problem: _Problem, rel_gap: float) -> Symmetry | None:
    """The symmetries a search may use (:attr:`CertifySettings.symmetries`), or None."""
    quantity = problem.quantity
    if problem.form is None or not quantity.settings.symmetries:
        return None
    tp, layout = problem.form
    points = np.array([0.5 * (problem.lo + problem.hi)] + list(problem.starts)).reshape(-1, quantity.d)
    values = quantity.value(points)
    best = int(np.argmax(values))
    tolerance = quantity.settings.symmetry_share * rel_gap * abs(float(values[best]))
    return find_symmetry(tp, layout, layout.shape[0], problem.lo, problem.hi, tolerance, points[best])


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


def _serve(quantity: _Quantity, conn) -> None:
    """A forked process's loop: bound the boxes it receives until it receives ``None``."""
    try:
        while True:
            msg = conn.recv()
            if msg is None:
                return
            try:
                conn.send(("ok", quantity.upper(*msg)))
            except Exception as exc:  # noqa: BLE001 - sent back and raised in the search
                conn.send(("error", f"{type(exc).__name__}: {exc}"))
    except (EOFError, KeyboardInterrupt):
        return
    finally:
        conn.close()


class _Bounder:
    """``quantity.upper`` on batches of boxes, split over ``processes`` (this one and forked ones).

    Each batch is cut into contiguous chunks; chunk 0 is bounded here, the
    others in the forked processes, and the results are put back in order.
    A context manager: leaving it stops the processes.
    """

    def __init__(self, quantity: _Quantity, processes: int) -> None:
        self.quantity = quantity
        self.children: list[tuple[Any, Any]] = []
        if processes > 1:
            try:
                ctx = multiprocessing.get_context("fork")
            except ValueError:
                log.warning("no fork on this platform: the certified search runs in one process")
                return
            for _ in range(processes - 1):
                parent, child = ctx.Pipe()
                proc = ctx.Process(target=_serve, args=(quantity, child), daemon=True)
                proc.start()
                child.close()
                self.children.append((proc, parent))

    def __enter__(self) -> "_Bounder":
        return self

    def __exit__(self, *exc) -> None:
        for proc, conn in self.children:
            try:
                conn.send(None)
            except (BrokenPipeError, OSError):
                pass
        for proc, conn in self.children:
            proc.join(timeout=5.0)
            if proc.is_alive():
                proc.terminate()
            conn.close()
        self.children = []

    def __call__(self, centre: np.ndarray, radius: np.ndarray, threshold: float,
                 values: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        k = len(self.children) + 1
        if k == 1 or centre.shape[0] < 2 * k:
            return self.quantity.upper(centre, radius, threshold, values)
        chunks = [(centre[idx], radius[idx], threshold, None if values is None else values[idx])
                  for idx in np.array_split(np.arange(centre.shape[0]), k)]
        for (_, conn), chunk in zip(self.children, chunks[1:]):
            conn.send(chunk)
        parts = [self.quantity.upper(*chunks[0])]
        for proc, conn in self.children:
            status, result = conn.recv()
            if status != "ok":
                raise RuntimeError(f"a certified-search process failed: {result}")
            parts.append(result)
        return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _branch_and_bound(problem: _Quantity, roots: list[tuple[np.ndarray, np.ndarray]], budget_s: float,
                      rel_gap: float, starts: list[np.ndarray], say: Callable[[str], None]) -> _Outcome:
    """Best-first branch and bound of ``sup problem`` over the union of the ``roots`` boxes."""
    processes = problem.settings.processes if problem.d else 1
    # one BLAS thread a process (the forked ones inherit it): BLAS threads would compete with the processes
    blas = threadpool_limits(limits=1) if processes > 1 else contextlib.nullcontext()
    with blas, _Bounder(problem, processes) as bounder:
        return _best_first(problem, roots, budget_s, rel_gap, starts, bounder)


def _best_first(problem: _Quantity, roots: list[tuple[np.ndarray, np.ndarray]], budget_s: float,
                rel_gap: float, starts: list[np.ndarray], bounder: _Bounder) -> _Outcome:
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

    def centres_of(blo: np.ndarray, bhi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        centre = np.clip(0.5 * blo + 0.5 * bhi, blo, bhi)
        radius = np.maximum(up(bhi - centre), up(centre - blo)) if d else np.zeros((blo.shape[0], 0))
        return centre, radius

    rlo = np.array([r[0] for r in roots]).reshape(len(roots), d)
    rhi = np.array([r[1] for r in roots]).reshape(len(roots), d)
    ub0, score0 = bounder(*centres_of(rlo, rhi), math.inf, None)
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
        centres, radii = centres_of(clo, chi)
        vals = problem.value(centres)
        j = int(np.argmax(vals))
        if vals[j] > L:
            L, Lq = float(vals[j]), centres[j].copy()
        threshold = L + rel_gap * abs(L)
        ub, score = bounder(centres, radii, threshold, vals)
        ub = np.minimum(ub, np.concatenate([parent_ub, parent_ub]))
        boxes += len(ub)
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


@dataclass(frozen=True)
class _Problem:
    """One search, ready to run: the quantity, its root box and its witness points."""

    quantity: _Quantity
    lo: np.ndarray
    hi: np.ndarray
    starts: tuple[np.ndarray, ...]
    note: str
    #: the exact trigonometric form of the term and the output index of each entry of the quantity,
    #: indexed by joints, where the search coordinates are that form's variables (for its symmetries)
    form: tuple[TrigPolynomial, np.ndarray] | None = None


#: Trigonometric forms of M and their Christoffel symbols, by dynamics object and settings
_MASS_FORMS: dict[tuple, tuple[Any, Any]] = {}
_MASS_FORMS_MAX = 8


class _Builder:
    """Builds the search of each quantity for one robot and box; the trigonometric form of M is built once.

    Parameters
    ----------
    dyn
        :class:`feasibility.dynamics.Dynamics` of the robot.
    box
        Constraint box (``theta_min``, ``theta_max`` [rad]).
    witnesses
        :class:`feasibility.bounds.DynamicsBounds` or None.
    settings
        Branch-and-bound settings.
    say
        Progress messages.
    """

    def __init__(self, dyn, box: ConstraintBox, witnesses, settings: CertifySettings,
                 say: Callable[[str], None]) -> None:
        self.dyn, self.settings, self.witnesses, self.say = dyn, settings, witnesses, say
        n = self.n = dyn.n
        self.lo = np.asarray(box.theta_min, float)
        self.hi = np.asarray(box.theta_max, float)
        self.q = ca.SX.sym("q", n)
        self.base = _base_joints(dyn) if settings.use_base_invariance else []
        # M and C of a configuration with the base joints at 0 (rigid-motion invariance)
        self.q_inv = ca.vertcat(*[ca.SX(0.0) if i in self.base else self.q[i] for i in range(n)])
        self.fixed = 0.5 * (self.lo + self.hi)
        self.fixed[self.base] = 0.0
        self.fixed.setflags(write=False)
        self.inv_note = (
            f"joint(s) {[i + 1 for i in self.base]} attached to the base dropped from M and C (rigid-motion invariance)"
            if self.base else ""
        )
        self._mass_form: TrigPolynomial | None = None
        self._mass_form_built = False

    @property
    def second_order(self) -> bool:
        return self.settings.model == "second-order"

    def _centre_order(self, name: str) -> int:
        """The highest order of the trigonometric expansion of ``name`` bounded at the box centres."""
        return 4 if name in self.settings.fourth_order else 3

    def _witness(self, name: str) -> tuple[np.ndarray | None, np.ndarray | None]:
        b = None if self.witnesses is None else getattr(self.witnesses, name)
        if b is None or b.q is None:
            return None, None
        return np.asarray(b.q, float), (None if b.v is None else np.asarray(b.v, float))

    def _problem(self, quantity: _Quantity, name: str, note: str,
                 form: tuple[TrigPolynomial, np.ndarray] | None = None) -> _Problem:
        dims = list(quantity.emb.dims)
        q, v = self._witness(name)
        starts = () if q is None else (quantity.start(np.clip(q, self.lo, self.hi), v),)
        return _Problem(quantity, self.lo[dims], self.hi[dims], starts, note, form)

    def _trig_form(self, f: ca.Function, dims: list[int]) -> TrigPolynomial | None:
        """The exact trigonometric-polynomial form of ``f`` in ``dims`` when it exists and its grid is small enough."""
        deg = trig_degrees(f)
        if deg is None or not dims:
            return None
        D = deg.max(axis=0)
        if any(D[i] == 0 for i in dims) or any(D[i] > 0 for i in range(deg.shape[1]) if i not in dims):
            return None
        points = int(np.prod([2 * D[i] + 1 for i in dims]))
        if points > self.settings.max_grid_points:
            log.info("%s: trigonometric grid of %d points is too large; using graph Taylor models", f.name(), points)
            return None
        if self.second_order:
            return TrigPolynomial(f, dims)
        return TrigPolynomial(f, dims, drop_rule="enclosure", drop_constant_axes=False)

    def mass_form(self) -> TrigPolynomial | None:
        """The trigonometric form of the upper triangle of :math:`M` (built on first use), or None.

        It does not depend on the box, so it is kept for later calls with the
        same dynamics object and settings (a few most recent ones).
        """
        if not self._mass_form_built:
            s = self.settings
            key = (id(self.dyn), tuple(self.base), s.model, s.max_grid_points)
            hit = _MASS_FORMS.get(key)
            if hit is not None and hit[0] is self.dyn:
                self._mass_form = hit[1]
            else:
                n = self.n
                Mexpr = self.dyn.M(self.q_inv)
                upper = ca.vertcat(*[Mexpr[i, j] for j in range(n) for i in range(j + 1)])
                self.say("building the trigonometric-polynomial form of M")
                self._mass_form = self._trig_form(ca.Function("M_upper", [self.q], [upper]),
                                                  _depends(Mexpr, self.q, n))
                while len(_MASS_FORMS) >= _MASS_FORMS_MAX:
                    _MASS_FORMS.pop(next(iter(_MASS_FORMS)))
                # the entry holds the dynamics object, so its id cannot be reused while cached
                _MASS_FORMS[key] = (self.dyn, self._mass_form)
            self._mass_form_built = True
        return self._mass_form

    def _christoffel_form(self, tpM: TrigPolynomial) -> tuple[TrigPolynomial, np.ndarray]:
        """The Christoffel symbols of the trigonometric form of M (kept with it, like :meth:`mass_form`)."""
        key = ("christoffel", id(tpM))
        hit = _MASS_FORMS.get(key)
        if hit is not None and hit[0] is tpM:
            return hit[1]
        self.say("building the Christoffel symbols of M")
        form = _christoffel(tpM, self.n)
        while len(_MASS_FORMS) >= _MASS_FORMS_MAX:
            _MASS_FORMS.pop(next(iter(_MASS_FORMS)))
        _MASS_FORMS[key] = (tpM, form)
        return form

    def eigen(self, largest: bool) -> _Problem:
        """The search of :math:`\\lambda_{\\max}(M)` or of :math:`-\\lambda_{\\min}(M)`."""
        n = self.n
        name = "M_max" if largest else "M_min"
        fM = ca.Function("M_inv", [self.q], [self.dyn.M(self.q_inv)])
        tp = self.mass_form()
        form = None
        if tp is not None:
            emb = _Embedding(self.fixed, tuple(tp.dims))
            form = (tp, _upper_triangle_index(n))
            model: _TermModel = _TrigTerm(tp, _upper_triangle_index(n), self.second_order,
                                          diagonal=self.second_order and name in self.settings.loewner,
                                          centre_order=self._centre_order(name))
        else:
            emb = _Embedding(self.fixed, tuple(_depends(self.dyn.M(self.q_inv), self.q, n)))
            model = _GraphTerm(fM, emb, n)
        self.say(f"certifying {name} over {emb.d} joints")
        return self._problem(_Eigen(model, emb, self.settings, fM, n, largest), name, self.inv_note, form)

    def problem(self, name: str) -> _Problem:
        """The search of the bound ``name`` (``"M_max"``, ``"M_min"``, ``"C_max"`` or ``"G_max"``)."""
        if name in ("M_max", "M_min"):
            return self.eigen(name == "M_max")
        return self.coriolis() if name == "C_max" else self.gravity()

    def gravity(self) -> _Problem:
        """The search of :math:`\\|G(q)\\|_2`."""
        fG = ca.Function("G", [self.q], [self.dyn.G(self.q)])
        dims = _depends(self.dyn.G(self.q), self.q, self.n)
        self.say("building the trigonometric-polynomial form of G")
        tp = self._trig_form(fG, dims)
        form = None
        if tp is not None:
            emb = _Embedding(self.fixed, tuple(tp.dims))
            form = (tp, np.arange(self.n))
            model: _TermModel = _TrigTerm(tp, np.arange(self.n), self.second_order,
                                          centre_order=self._centre_order("G_max"))
        else:
            emb = _Embedding(self.fixed, tuple(dims))
            model = _GraphTerm(fG, emb, self.n)
        self.say(f"certifying G_max over {emb.d} joints")
        return self._problem(_Gravity(model, emb, self.settings, fG, self.n), "G_max", "", form)

    def _christoffel_check(self, tp: TrigPolynomial, index: np.ndarray, fC: ca.Function) -> tuple[float, float]:
        """Largest deviation of Pinocchio's C from the Christoffel factorisation at seeded states, and the scale of C."""
        n = self.n
        rng = np.random.default_rng(12345)
        N = 256
        Q = rng.uniform(self.lo, self.hi, (N, n))
        Q[:, self.base] = self.fixed[self.base]
        V = rng.normal(size=(N, n))
        Cp = np.array(fC.map(N)(Q.T, V.T)).reshape(n, N, n).transpose(1, 0, 2)
        T = tp.values(Q[:, tp.dims])[:, index]  # (N, k, i, j)
        Cc = np.einsum("nkij,nk->nij", T, V)
        return float(np.max(np.abs(Cp - Cc))), float(np.max(np.abs(Cp)))

    def coriolis(self) -> _Problem:
        """The search of :math:`\\max_{\\|v\\|=1}\\|C(q, v)\\|_2`."""
        n, s = self.n, self.settings
        v = ca.SX.sym("v", n)
        Cexpr = self.dyn.C(self.q_inv, v)
        fC = ca.Function("C_inv", [self.q, v], [Cexpr])
        emb = _Embedding(self.fixed, tuple(_depends(Cexpr, self.q, n)))
        model: _TermModel = _GraphTerm(fC, emb, n, slices=True)
        note = self.inv_note
        form = None
        tpM = self.mass_form() if s.coriolis == "christoffel" else None
        if tpM is not None:
            tp, index = self._christoffel_form(tpM)
            dev, scale = self._christoffel_check(tp, index, fC)
            if dev <= 1e-6 * scale:
                emb = _Embedding(self.fixed, tuple(tp.dims))
                model = _TrigTerm(tp, index, self.second_order, centre_order=self._centre_order("C_max"))
                form = (tp, index)
                note = "; ".join(x for x in (self.inv_note, (
                    f"C bounded as the Christoffel-symbol factorisation of M; Pinocchio's C equals it "
                    f"(largest deviation {dev:.1e} at 256 sampled states, |C| up to {scale:.2g})")) if x)
            else:
                log.warning("C differs from the Christoffel factorisation of M by %.3g: using the graph of C", dev)
        if emb.d + n - 1 <= s.max_sphere_dims:
            quantity: _Quantity = _CoriolisSphere(model, emb, s, fC, n, self.second_order)
            form = None  # the search runs over velocity directions too
        else:
            quantity = _Coriolis(model, emb, s, fC, n)
        self.say(f"certifying C_max over {emb.d} joints")
        return self._problem(quantity, "C_max", note, form)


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


def _run(problem: _Problem, budget_s: float, rel_gap: float, say: Callable[[str], None],
         setup_s: float = 0.0) -> CertifiedBound:
    """The search of one bound within ``budget_s`` [s], of which ``setup_s`` went to building its problem."""
    quantity = problem.quantity
    roots = quantity.roots(problem.lo, problem.hi)
    starts = list(problem.starts)
    notes = [problem.note] if problem.note else []
    symmetry = _symmetry(problem, rel_gap)
    if symmetry is not None:
        described = symmetry.describe(problem.lo, problem.hi)
        say(f"{quantity.name}: {described}")
        notes.append(described)
        quantity = _Folded(quantity, symmetry, symmetry.share(problem.lo, problem.hi))
        roots = [symmetry.reduced_box(lo, hi) for lo, hi in roots]
        starts = [symmetry.fold(x) for x in starts]
    out = _branch_and_bound(quantity, roots, max(budget_s - setup_s, 1e-3), rel_gap, starts, say)
    lo, hi = _enclosure(quantity.kind, out.lower, out.upper)
    sign = 1.0 if quantity.kind == "sup" else -1.0
    history = tuple((t, g) for t, g in out.history)
    gap = _gap(lo, hi, quantity.kind) if lo <= hi else 0.0
    finite = math.isfinite(out.upper)
    if lo > hi:  # the attained end was bounded more loosely than the proven end: both are sound
        lo, hi = hi, lo
    if not out.converged:
        spent = f" ({setup_s:.1f} s of it building the models)" if setup_s >= 0.05 else ""
        notes.append(
            f"time budget {budget_s:g} s{spent} ran out at relative gap {gap:.3g} > {rel_gap:g}: "
            f"the proven end is still a rigorous bound, only loose (a larger budget narrows it)"
        )
        warnings.warn(
            f"{quantity.name}: time budget {budget_s:g} s{spent} ran out at relative gap {gap:.3g} "
            f"(asked {rel_gap:g}); "
            f"the proven end {out.upper * sign:.6g} is still a rigorous bound. Give more --budget-s or a smaller box.",
            UserWarning,
            stacklevel=3,
        )
    if not finite:
        notes.append("the interval evaluation overflowed: no bound")
    wq = None if out.witness is None else quantity.configuration(out.witness)
    return CertifiedBound(
        quantity.name, quantity.kind, (lo, hi), gap, finite, out.converged, out.boxes, out.time_s,
        "; ".join(notes), wq, quantity.method, history,
    )
def _friction(dyn) -> CertifiedBound:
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




def _rel_gap_of(rel_gap: float | Mapping[str, float], name: str) -> float:
    return float(rel_gap[name]) if isinstance(rel_gap, Mapping) else float(rel_gap)


def certify_bounds(
    dyn,
    box: ConstraintBox | None = None,
    witnesses=None,
    *,
    budget_s: float = 60.0,
    rel_gap: float | Mapping[str, float] = 1e-3,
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
        Time budget [s] of each bound, set-up included (M_max, M_min, C_max
        and G_max each get this much).
    rel_gap
        Relative gap at which a search stops: one number, or one per name
        (e.g. :data:`TARGET_GAPS`).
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
        When a search stops on its time budget above its relative gap; its
        proven end is still rigorous.

    Notes
    -----
    The enclosures hold for the exported casadi graphs evaluated in exact
    real arithmetic, i.e. for the model with the float parameters it holds.
    """
    from .errors import InputError

    if not budget_s > 0:
        raise InputError("budget_s", budget_s, "give a positive time budget in seconds")
    for name in names:
        if name not in NAMES:
            raise InputError("names", name, f"give some of {', '.join(NAMES)}")
        if name in ("M_max", "M_min", "C_max", "G_max") and not _rel_gap_of(rel_gap, name) > 0:
            raise InputError("rel_gap", rel_gap, "give a positive relative gap, e.g. 1e-3")
    s = settings or CertifySettings()
    if s.model not in ("second-order", "first-order"):
        raise InputError("model", s.model, "give 'second-order' or 'first-order'")
    for field, allowed in (("loewner", ("M_max", "M_min")), ("fourth_order", ("M_max", "M_min", "C_max", "G_max")),
                           ("perron_score", ("M_max", "M_min", "C_max"))):
        chosen = getattr(s, field)
        if any(name not in allowed for name in chosen):
            listed = ", ".join(repr(a) for a in allowed[:-1]) + f" and {allowed[-1]!r}"
            raise InputError(field, chosen, f"give a tuple of {listed} (or an empty tuple)")
    if not (isinstance(s.processes, int) and s.processes >= 1):
        raise InputError("processes", s.processes, "give a whole number of processes, at least 1")
    box = box if box is not None else dyn.robot.default_box()
    say = progress or (lambda msg: log.info(msg))
    build = _Builder(dyn, box, witnesses, s, say)
    out: dict[str, CertifiedBound] = {}
    for name in ("M_max", "M_min", "C_max", "G_max"):
        if name not in names:
            continue
        start = time.perf_counter()
        problem = build.problem(name)
        setup_s = time.perf_counter() - start
        res = _run(problem, budget_s, _rel_gap_of(rel_gap, name), say, setup_s)
        out[name] = dataclasses.replace(res, time_s=time.perf_counter() - start)
    if "M_min" in out:
        out["m_max"] = _reciprocal("m_max", "sup", out["M_min"])
    if "M_max" in out:
        out["m_min"] = _reciprocal("m_min", "inf", out["M_max"])
    if "F_max" in names:
        out["F_max"] = _friction(dyn)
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
