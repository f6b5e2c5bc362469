"""Joint reference trajectories :math:`q_r(t)` with analytic derivatives.

Every reference is a truncated Fourier series

.. math::

    q_r(t) = a_0 + \\sum_{k=1}^{H} A_k \\cos(k\\omega t) + B_k \\sin(k\\omega t),

which covers the paper's references exactly: a set-point :math:`q^*`
(:math:`H = 0`, Theorem 1 and Table II), the R2 sinusoid
:math:`q_r = [0.3\\sin t, 0.3\\cos t]` (Sec. V-D, :math:`H = 1`) and, fitted to
inverse-kinematics samples, the periodic tricuspid paths of Sec. V-B. One form
means one compiled closed loop serves every scenario: the coefficients are
run-time parameters. :math:`\\dot q_r` and :math:`\\ddot q_r` (Assumption 3) are
the term-by-term derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import casadi as ca
import numpy as np

from feasibility._arrays import readonly as _ro
from feasibility.errors import InputError

__all__ = ["FourierReference"]


@dataclass(frozen=True)
class FourierReference:
    """A joint reference as a truncated Fourier series.

    Parameters
    ----------
    omega_rad_s
        Fundamental angular frequency :math:`\\omega` in [rad/s].
    a0
        Mean value per joint [rad], shape ``(n,)``.
    A, B
        Cosine and sine coefficients [rad], shape ``(n, H)``.
    name
        Label for reports.
    description
        Free text for reports (not compared).
    """

    omega_rad_s: float
    a0: np.ndarray
    A: np.ndarray
    B: np.ndarray
    name: str = "reference"
    description: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        a0 = np.array(self.a0, dtype=float).reshape(-1)
        n = a0.size
        A = np.array(self.A, dtype=float).reshape(n, -1)
        B = np.array(self.B, dtype=float).reshape(n, -1)
        if A.shape != B.shape:
            raise InputError("B", B.shape, f"must have the shape of A {A.shape}")
        if not np.all(np.isfinite(a0)) or not np.all(np.isfinite(A)) or not np.all(np.isfinite(B)):
            raise InputError("reference coefficients", "non-finite", "give finite numbers")
        if not np.isfinite(self.omega_rad_s) or (A.shape[1] > 0 and self.omega_rad_s <= 0):
            raise InputError("omega_rad_s", self.omega_rad_s, "must be a positive finite frequency [rad/s]")
        object.__setattr__(self, "a0", _ro(a0))
        object.__setattr__(self, "A", _ro(A))
        object.__setattr__(self, "B", _ro(B))
        object.__setattr__(self, "omega_rad_s", float(self.omega_rad_s))

    # --- constructors -------------------------------------------------------------
    @classmethod
    def set_point(cls, q_star: Sequence[float], harmonics: int = 0, name: str = "set-point") -> "FourierReference":
        """Constant reference :math:`q_r = q^*` (Theorem 1), with ``harmonics`` zero terms.

        Parameters
        ----------
        q_star
            Set-point :math:`q^*` [rad], one value per joint.
        harmonics
            Number of zero harmonics to carry (for a shared compiled loop).
        name
            Label for reports.
        """
        q = np.array(q_star, dtype=float).reshape(-1)
        z = np.zeros((q.size, harmonics))
        return cls(1.0, q, z, z.copy(), name=name, description=f"q* = {np.round(q, 6).tolist()} rad")

    @classmethod
    def sinusoid(
        cls,
        amplitude: Sequence[float],
        omega_rad_s: float,
        phase_rad: Sequence[float] | float = 0.0,
        offset: Sequence[float] | float = 0.0,
        name: str = "sinusoid",
    ) -> "FourierReference":
        """:math:`q_{r,i} = o_i + a_i \\sin(\\omega t + \\phi_i)`.

        The paper's R2 reference :math:`[0.3\\sin t, 0.3\\cos t]` is
        ``sinusoid([0.3, 0.3], 1.0, [0, pi/2])``.

        Parameters
        ----------
        amplitude
            :math:`a` [rad], one value per joint.
        omega_rad_s
            :math:`\\omega` [rad/s], common to all joints.
        phase_rad
            :math:`\\phi` [rad], per joint or one for all.
        offset
            :math:`o` [rad], per joint or one for all.
        name
            Label for reports.
        """
        amp = np.array(amplitude, dtype=float).reshape(-1)
        n = amp.size
        ph = np.broadcast_to(np.array(phase_rad, dtype=float), (n,))
        off = np.broadcast_to(np.array(offset, dtype=float), (n,))
        A = (amp * np.sin(ph)).reshape(n, 1)
        B = (amp * np.cos(ph)).reshape(n, 1)
        return cls(omega_rad_s, off.copy(), A, B, name=name)

    @classmethod
    def fit(
        cls,
        t_s: np.ndarray,
        q: np.ndarray,
        period_s: float,
        harmonics: int,
        name: str = "fitted",
    ) -> tuple["FourierReference", float]:
        """Least-squares Fourier fit of periodic samples.

        Parameters
        ----------
        t_s
            Sample times [s], shape ``(m,)``, covering at least one period.
        q
            Samples [rad], shape ``(m, n)``.
        period_s
            Period [s].
        harmonics
            Number of harmonics :math:`H`.
        name
            Label for reports.

        Returns
        -------
        reference, max_residual_rad
            The series and the largest absolute residual at the samples.
        """
        t = np.asarray(t_s, dtype=float).reshape(-1)
        Q = np.asarray(q, dtype=float).reshape(t.size, -1)
        w = 2.0 * np.pi / period_s
        k = np.arange(1, harmonics + 1)
        basis = np.hstack([np.ones((t.size, 1)), np.cos(np.outer(t, k) * w), np.sin(np.outer(t, k) * w)])
        coef, *_ = np.linalg.lstsq(basis, Q, rcond=None)
        resid = float(np.max(np.abs(basis @ coef - Q)))
        a0 = coef[0]
        A = coef[1 : harmonics + 1].T
        B = coef[harmonics + 1 :].T
        return cls(w, a0, A, B, name=name), resid

    # --- properties ---------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.a0.size)

    @property
    def harmonics(self) -> int:
        """Number of harmonics :math:`H`."""
        return int(self.A.shape[1])

    def with_harmonics(self, H: int) -> "FourierReference":
        """Same reference padded with zero harmonics up to ``H`` (for a shared compiled loop).

        Parameters
        ----------
        H
            Number of harmonics of the result (at least :attr:`harmonics`).
        """
        if H < self.harmonics:
            raise InputError("H", H, f"must be at least the reference's {self.harmonics} harmonics")
        pad = np.zeros((self.n, H - self.harmonics))
        return FourierReference(
            self.omega_rad_s, self.a0, np.hstack([self.A, pad]), np.hstack([self.B, pad]),
            name=self.name, description=self.description,
        )

    def parameters(self) -> np.ndarray:
        """Flat parameter vector ``[omega, a0, vec(A), vec(B)]`` (column-major) for the compiled loop."""
        return np.concatenate([[self.omega_rad_s], self.a0, self.A.reshape(-1, order="F"), self.B.reshape(-1, order="F")])

    # --- evaluation ---------------------------------------------------------------
    def evaluate(self, t_s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:math:`q_r, \\dot q_r, \\ddot q_r` at time(s) ``t_s``.

        Parameters
        ----------
        t_s
            Time [s], a scalar or ``(m,)``.

        Returns
        -------
        q_r, qd_r, qdd_r
            [rad], [rad/s], [rad/s^2]: shape ``(n,)`` for a scalar time, else ``(m, n)``.
        """
        t = np.asarray(t_s, dtype=float)
        scalar = t.ndim == 0
        t = t.reshape(-1)
        H = self.harmonics
        if H == 0:
            q = np.tile(self.a0, (t.size, 1))
            z = np.zeros_like(q)
            out = (q, z, z.copy())
        else:
            k = np.arange(1, H + 1) * self.omega_rad_s
            arg = np.outer(t, k)
            c, s = np.cos(arg), np.sin(arg)
            q = self.a0 + c @ self.A.T + s @ self.B.T
            qd = (-s * k) @ self.A.T + (c * k) @ self.B.T
            qdd = (-c * k**2) @ self.A.T + (-s * k**2) @ self.B.T
            out = (q, qd, qdd)
        if scalar:
            return tuple(x[0] for x in out)  # type: ignore[return-value]
        return out

    @staticmethod
    def sx(t: ca.SX, params: ca.SX, n: int, H: int) -> tuple[ca.SX, ca.SX, ca.SX]:
        """Symbolic :math:`q_r, \\dot q_r, \\ddot q_r` from a parameter vector (see :meth:`parameters`).

        Parameters
        ----------
        t
            Time [s] (casadi scalar).
        params
            ``[omega, a0, vec(A), vec(B)]``, length :meth:`n_parameters`.
        n
            Number of joints.
        H
            Number of harmonics.
        """
        w = params[0]
        a0 = params[1 : 1 + n]
        if H == 0:
            z = ca.SX.zeros(n, 1)
            return a0, z, z
        A = ca.reshape(params[1 + n : 1 + n + n * H], n, H)
        B = ca.reshape(params[1 + n + n * H : 1 + n + 2 * n * H], n, H)
        k = ca.DM(np.arange(1, H + 1)).T * w  # 1 x H
        arg = t * k
        c, s = ca.cos(arg), ca.sin(arg)
        q = a0 + ca.mtimes(A, c.T) + ca.mtimes(B, s.T)
        qd = ca.mtimes(A, (-s * k).T) + ca.mtimes(B, (c * k).T)
        qdd = ca.mtimes(A, (-c * k**2).T) + ca.mtimes(B, (-s * k**2).T)
        return q, qd, qdd

    @staticmethod
    def n_parameters(n: int, H: int) -> int:
        """Length of :meth:`parameters`, :math:`1 + n + 2nH`.

        Parameters
        ----------
        n
            Number of joints.
        H
            Number of harmonics.
        """
        return 1 + n + 2 * n * H
