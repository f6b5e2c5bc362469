"""What one campaign simulates: the closed loop to rebuild on a worker, and one run's outcome.

A :class:`RunSpec` holds everything a worker process needs to rebuild the
closed loop of :mod:`controllers.simulator` (robot description and its
content digest, constraint box, gains, set-point, disturbance, step and run
length) as plain, picklable values. Its :meth:`RunSpec.digest` is the part of
the campaign key that comes from these settings: two specs with the same
digest simulate the same closed loop bit for bit.

A :class:`RunRecord` is the compact outcome of one run (numbers only), the
row that :class:`feasibility.campaign.store.ResultStore` writes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..errors import InputError

__all__ = ["RunSpec", "RunRecord", "Chunk", "ChunkResult", "RECORD_FIELDS", "samples_digest"]

#: Version of the record layout and the key derivation; part of every digest.
SCHEMA = "ptc-campaign-2"

#: Numeric outcome fields of :class:`RunRecord`, in store order, with their meaning.
RECORD_FIELDS: dict[str, str] = {
    "t_stop_s": "time the run stopped (t_final_s if it completed) [s]",
    "final_norm_e_rad": "||e|| at the end [rad]",
    "final_norm_edot_rad_s": "||e_dot|| at the end [rad/s]",
    "max_norm_e_rad": "max over t >= t0 + T of ||e|| [rad]",
    "max_norm_edot_rad_s": "max over t >= t0 + T of ||e_dot|| [rad/s]",
    "max_norm_x": "max over t >= t0 + T of ||[e, e_dot]|| (Theorem 2's quantity)",
    "norm_e_at_T_rad": "||e|| at the first step at or after t0 + T [rad]",
    "norm_edot_at_T_rad_s": "||e_dot|| at the first step at or after t0 + T [rad/s]",
    "min_position_margin_rad": "min over t, i of the distance of q to the position box (negative: left it) [rad]",
    "min_velocity_margin_rad_s": "min over t, i of the distance of q_dot to the velocity box [rad/s]",
    "max_saturation_excess_Nm": "max over t, i of tau beyond [u-, u+] (0 if never) [N m]",
    "min_barrier_margin_rad_s": "min over t of varpi - ||chi|| [rad/s]",
    "min_slack": "min over t of the slack y",
    "min_dynamic_bound_margin": "min over t of Phi0 - D chi",
    "max_abs_u_Nm": "max over t, i of |u_i| [N m]",
}


def _canonical(obj: Any) -> str:
    # repr of a float round-trips exactly, so equal JSON text means bitwise equal numbers
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=True)


def _sha256_file(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def samples_digest(Q0: np.ndarray, V0: np.ndarray) -> str:
    """SHA-256 of the initial states (shape and float64 bytes): the part of the campaign key from the samples.

    Parameters
    ----------
    Q0, V0
        Initial positions [rad] and velocities [rad/s], ``(N, n)``.
    """
    Q = np.ascontiguousarray(Q0, dtype=np.float64)
    V = np.ascontiguousarray(V0, dtype=np.float64)
    h = hashlib.sha256(f"{Q.shape}{V.shape}".encode())
    h.update(Q.tobytes())
    h.update(V.tobytes())
    return h.hexdigest()


@dataclass(frozen=True)
class RunSpec:
    """How to rebuild the set-point closed loop on a worker (picklable, numbers and strings only).

    Build it with :meth:`from_robot`. Every run of a campaign tracks the
    set-point :math:`q^*` with the ABF law (eq. ``ptcuel_ControlPolicy``) from
    its own initial state at :math:`t_0 = 0` to :attr:`t_final_s` with the
    fixed RK4 step :attr:`dt_s`.

    Parameters
    ----------
    robot_name
        Robot name (a built-in name or the URDF's robot name).
    urdf_path
        Absolute path of the description on the client.
    urdf_sha256
        SHA-256 of the description's bytes; a worker refuses a file that differs.
    gravity_m_s2
        Magnitude of gravity [m/s^2].
    builtin
        Whether the robot is a built-in one (a worker loads it by name).
    urdf_text
        The description itself, so that workers without the file (no shared
        file system) can rebuild the robot.
    box
        The constraint box, as :meth:`feasibility.box.ConstraintBox.to_dict` writes it.
    gains
        The controller gains, as :meth:`controllers.gains.ABFGains.to_dict` writes them
        (``T_s`` is the prescribed time).
    q_star_rad
        Set-point [rad].
    t_final_s
        End of every run [s].
    dt_s
        RK4 step [s]; divides ``sample_period_s``.
    disturbance
        :meth:`controllers.plant.Disturbance.to_dict`, or ``None`` for none.
    sample_period_s
        Sample period of the held random inputs [s].
    adaptation
        ``"closed-form"`` or ``"literal"`` (see :class:`controllers.abf.ABFController`).
    c
        Safety margin of every run [rad/s]; ``None``: per run, as
        :meth:`controllers.abf.ABFController.start` chooses it.
    """

    robot_name: str
    urdf_path: str
    urdf_sha256: str
    gravity_m_s2: float
    builtin: bool
    urdf_text: str = field(repr=False)
    box: dict[str, Any] = field(repr=False)
    gains: dict[str, Any] = field(repr=False)
    q_star_rad: tuple[float, ...]
    t_final_s: float
    dt_s: float
    disturbance: dict[str, Any] | None = field(default=None, repr=False)
    sample_period_s: float = 1e-3
    adaptation: str = "closed-form"
    c: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t_final_s) and self.t_final_s > 0):
            raise InputError("t_final_s", self.t_final_s, "must be a positive time [s]")
        if not (math.isfinite(self.dt_s) and 0 < self.dt_s <= self.sample_period_s):
            raise InputError("dt_s", self.dt_s, f"must lie in (0, {self.sample_period_s}] s (the sample period)")
        m = round(self.sample_period_s / self.dt_s)
        if abs(self.sample_period_s / m - self.dt_s) > 1e-12 * self.sample_period_s:
            raise InputError("dt_s", self.dt_s, f"must divide the sample period {self.sample_period_s} s")
        if self.adaptation not in ("closed-form", "literal"):
            raise InputError("adaptation", self.adaptation, 'use "closed-form" or "literal"')
        object.__setattr__(self, "q_star_rad", tuple(float(x) for x in self.q_star_rad))

    @classmethod
    def from_robot(
        cls,
        robot: Any,
        box: Any,
        gains: Any,
        t_final_s: float,
        dt_s: float,
        *,
        q_star: Sequence[float] | None = None,
        disturbance: Any = None,
        sample_period_s: float = 1e-3,
        adaptation: str = "closed-form",
        c: float | None = None,
    ) -> "RunSpec":
        """Spec from the toolkit's objects.

        Parameters
        ----------
        robot
            A :class:`feasibility.robot.Robot` (built-in or from a URDF).
        box
            Its :class:`feasibility.box.ConstraintBox`.
        gains
            :class:`controllers.gains.ABFGains`.
        t_final_s
            End of every run [s].
        dt_s
            RK4 step [s] (fixed for the whole campaign: the simulator's default
            step depends on the batch, see :func:`feasibility.campaign.worker.resolve_step`).
        q_star
            Set-point [rad]; default the origin.
        disturbance
            :class:`controllers.plant.Disturbance`; default none.
        sample_period_s
            Sample period of the held random inputs [s].
        adaptation
            ``"closed-form"`` or ``"literal"``.
        c
            Safety margin [rad/s]; default per run.
        """
        path = Path(robot.urdf_path)
        q_s = np.zeros(robot.n) if q_star is None else np.asarray(q_star, float).reshape(-1)
        if q_s.size != robot.n:
            raise InputError("q_star", q_s.tolist(), f"needs {robot.n} values (one per joint of {robot.name})")
        if box.n != robot.n:
            raise InputError("box", box.name, f"has {box.n} joints but {robot.name} has {robot.n}")
        return cls(
            robot_name=robot.name, urdf_path=str(path), urdf_sha256=_sha256_file(path),
            gravity_m_s2=float(robot.gravity_m_s2), builtin=bool(robot.is_builtin),
            urdf_text=path.read_text(), box=box.to_dict(), gains=gains.to_dict(), q_star_rad=tuple(q_s.tolist()),
            t_final_s=float(t_final_s), dt_s=float(dt_s),
            disturbance=None if disturbance is None else disturbance.to_dict(),
            sample_period_s=float(sample_period_s), adaptation=adaptation, c=c,
        )

    def replace(self, **changes: Any) -> "RunSpec":
        """Copy with some fields changed (e.g. ``dt_s`` for a step-halving level).

        Parameters
        ----------
        **changes
            Field names and their new values.
        """
        return dataclasses.replace(self, **changes)

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.q_star_rad)

    @property
    def T_s(self) -> float:
        """Prescribed time [s]."""
        return float(self.gains["T_s"])

    @property
    def has_random_inputs(self) -> bool:
        """Whether the disturbance has a held random part (run ``i`` then draws from ``SeedSequence([seed, i])``)."""
        return self.disturbance is not None and any(b > 0 for b in self.disturbance["uniform_bound_Nm"])

    def settings(self) -> dict[str, Any]:
        """The settings the digest covers (labels such as names and sources left out)."""
        box = {k: v for k, v in self.box.items() if k not in ("name", "source")}
        gains = {k: v for k, v in self.gains.items() if k not in ("name", "source")}
        dist = None if self.disturbance is None else {k: v for k, v in self.disturbance.items() if k != "name"}
        return {
            "schema": SCHEMA, "urdf_sha256": self.urdf_sha256, "gravity_m_s2": self.gravity_m_s2,
            "box": box, "gains": gains, "q_star_rad": list(self.q_star_rad), "t_final_s": self.t_final_s,
            "dt_s": self.dt_s, "disturbance": dist, "sample_period_s": self.sample_period_s,
            "adaptation": self.adaptation, "c": self.c,
        }

    def digest(self) -> str:
        """SHA-256 of :meth:`settings` (canonical JSON): the campaign key's part from the settings."""
        return hashlib.sha256(_canonical(self.settings()).encode()).hexdigest()

    def describe(self) -> dict[str, Any]:
        """JSON-ready description (the settings plus the labels), stored with the campaign."""
        return {**self.settings(), "robot": self.robot_name, "urdf_path": self.urdf_path,
                "box_name": self.box.get("name"), "gains_name": self.gains.get("name")}


@dataclass(frozen=True)
class RunRecord:
    """Outcome of one run: numbers only (the store's row).

    Attributes
    ----------
    sample_id
        Index of the initial state in the campaign's samples.
    seed
        The campaign's seed: the run's random inputs (if any) are drawn from
        ``SeedSequence([seed, sample_id])``, the rule of
        :meth:`controllers.simulator.Simulator.run_batch` with ``run_ids``.
    dt_s
        RK4 step of the run [s].
    completed
        Whether the run reached ``t_final_s`` (no stop event).
    stop_reason
        ``""`` or the stop event (``"barrier_violation"``, ``"slack_exhausted"``, ``"non_finite"``).
    values
        The numbers of :data:`RECORD_FIELDS`, by name.
    metrics
        The run's :class:`controllers.result.Metrics` as :meth:`~controllers.result.Metrics.to_dict` writes it.
    """

    sample_id: int
    seed: int
    dt_s: float
    completed: bool
    stop_reason: str
    values: dict[str, float]
    metrics: dict[str, Any] = field(repr=False, default_factory=dict)


@dataclass(frozen=True)
class Chunk:
    """A group of runs sent to one worker as one task.

    Attributes
    ----------
    sample_ids
        Sample ids of the runs, ``(k,)``.
    q0, v0
        Their initial states [rad], [rad/s], ``(k, n)``.
    seed
        The campaign's seed (run ``i`` draws from ``SeedSequence([seed, i])``).
    """

    sample_ids: tuple[int, ...]
    q0: np.ndarray
    v0: np.ndarray
    seed: int

    @property
    def size(self) -> int:
        """Number of runs."""
        return len(self.sample_ids)


@dataclass(frozen=True)
class ChunkResult:
    """What a worker sends back for one :class:`Chunk`.

    Attributes
    ----------
    records
        One :class:`RunRecord` per run, in the chunk's order.
    wall_s
        Time the worker spent on the chunk [s] (simulation and set-up).
    setup_s
        Part of it spent building or loading the closed loop [s] (0 when cached).
    worker
        Host name and process id of the worker.
    """

    records: tuple[RunRecord, ...]
    wall_s: float
    setup_s: float
    worker: str
