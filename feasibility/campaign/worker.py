"""The worker side of a campaign: rebuild the closed loop once per process, run chunks of initial states.

:func:`run_chunk` is the task every executor sends. The first call in a
worker process rebuilds the robot, its dynamics (:meth:`feasibility.dynamics.Dynamics.load`,
cached on disk by content) and the compiled closed loop
(:class:`controllers.simulator.Simulator`, compiled C cached on disk by the
hash of its code) from the :class:`~feasibility.campaign.spec.RunSpec`, and
keeps the simulator in a module-level cache keyed by the spec's digest; later
chunks of the same campaign reuse it. Workers that share the cache folder
(``$FEASIBILITY_CACHE_DIR``, default ``~/.cache/ptc-feasibility``) on a shared
file system load what another worker built; a worker without it builds once.

Each chunk is one threaded :meth:`~controllers.simulator.Simulator.run_batch`
with ``run_ids`` the chunk's sample ids, so that run ``i`` draws its random
inputs (if any) from ``SeedSequence([seed, i])`` whatever chunk it is in:
its result depends neither on which runs share its chunk nor on the thread
count, and equals what one batch of all the samples gives.
"""

from __future__ import annotations

import hashlib
import logging
import os
import socket
import time
from pathlib import Path
from typing import Any

import numpy as np

from controllers import ABFController, ABFGains, Disturbance, FourierReference, Simulator

from ..errors import InputError
from .spec import RECORD_FIELDS, Chunk, ChunkResult, RunRecord, RunSpec

__all__ = ["run_chunk", "simulator_for", "resolve_step", "records_from_batch", "clear_cache"]

log = logging.getLogger(__name__)

#: Simulators built in this process, by spec digest.
_SIMULATORS: dict[str, Any] = {}

# BatchResult attribute of each record field (the record names the unit of the barrier margin)
_BATCH_FIELD = {name: name for name in RECORD_FIELDS}
_BATCH_FIELD["min_barrier_margin_rad_s"] = "min_barrier_margin"


def _robot(spec: RunSpec):
    from ..native import cache_dir
    from ..robot import Robot

    if spec.builtin:
        robot = Robot.from_name(spec.robot_name)
    else:
        path = Path(spec.urdf_path)
        if not path.is_file() or hashlib.sha256(path.read_bytes()).hexdigest() != spec.urdf_sha256:
            # no shared file system (or another file there): write the client's copy, keyed by content
            path = cache_dir() / "campaign_urdf" / f"{spec.urdf_sha256[:20]}" / Path(spec.urdf_path).name
            if not path.is_file():
                path.parent.mkdir(parents=True, exist_ok=True)
                tmp = path.with_name(f"{path.name}.tmp{os.getpid()}")
                tmp.write_text(spec.urdf_text)
                os.replace(tmp, path)
        robot = Robot.from_urdf(path, name=spec.robot_name, gravity_m_s2=spec.gravity_m_s2)
    digest = hashlib.sha256(Path(robot.urdf_path).read_bytes()).hexdigest()
    if digest != spec.urdf_sha256:
        raise InputError("robot", spec.robot_name,
                         f"the description on this worker ({robot.urdf_path}, sha256 {digest[:12]}) differs from the "
                         f"client's (sha256 {spec.urdf_sha256[:12]}); install the same toolkit version on every worker")
    return robot


def simulator_for(spec: RunSpec):
    """The simulator of ``spec``, built on the first call in this process and cached by digest.

    Parameters
    ----------
    spec
        The closed loop to rebuild.

    Returns
    -------
    simulator, setup_s
        The :class:`controllers.simulator.Simulator` and the seconds spent
        building it (0 when it came from the cache).
    """
    key = spec.digest()
    sim = _SIMULATORS.get(key)
    if sim is not None:
        return sim, 0.0
    start = time.perf_counter()

    from ..box import ConstraintBox
    from ..dynamics import Dynamics

    robot = _robot(spec)
    fields = ("theta_min", "theta_max", "nu_min", "nu_max", "u_min", "u_max")
    box = ConstraintBox(**{f: np.asarray(spec.box[f], float) for f in fields}, name=str(spec.box.get("name", "custom")),
                        source=str(spec.box.get("source", "")), joint_names=robot.joint_names)
    gains = ABFGains.from_dict(dict(spec.gains))
    dist = None
    if spec.disturbance is not None:
        d = spec.disturbance
        dist = Disturbance(np.asarray(d["constant_Nm"], float), np.asarray(d["sin_amplitude_Nm"], float),
                           np.asarray(d["sin_omega_rad_s"], float), np.asarray(d["sin_phase_rad"], float),
                           np.asarray(d["uniform_bound_Nm"], float), sample_period_s=float(d["sample_period_s"]),
                           seed=int(d["seed"]), name=str(d.get("name", "custom")))
    ref = FourierReference.set_point(np.asarray(spec.q_star_rad, float), name="set-point")
    ctrl = ABFController(gains, box, ref, adaptation=spec.adaptation)  # type: ignore[arg-type]
    sim = Simulator(Dynamics.load(robot), ctrl, dist, sample_period_s=spec.sample_period_s)
    _SIMULATORS[key] = sim
    setup = time.perf_counter() - start
    log.info("built the closed loop of %s (%s) in %.2f s", spec.robot_name, key[:12], setup)
    return sim, setup


def clear_cache() -> None:
    """Forget the simulators built in this process (tests, long-lived workers)."""
    _SIMULATORS.clear()


def resolve_step(spec: RunSpec, Q0: np.ndarray, V0: np.ndarray) -> float:
    """The simulator's default step for a whole campaign (:meth:`controllers.simulator.Simulator.default_step`).

    :math:`h = T_s/m` with the smallest :math:`m` such that :math:`h\\rho \\le 1`
    at each of the first eight initial states (the rule
    :meth:`~controllers.simulator.Simulator.run_batch` applies to a batch),
    taken once over the campaign's samples so that it does not depend on the
    chunking.

    Parameters
    ----------
    spec
        The closed loop (its ``dt_s`` is ignored).
    Q0, V0
        The campaign's initial states [rad], [rad/s], ``(N, n)``.
    """
    sim, _ = simulator_for(spec)
    Q0 = np.atleast_2d(np.asarray(Q0, float))
    V0 = np.atleast_2d(np.asarray(V0, float))
    m = max(sim.default_step(Q0[i], V0[i])[1] for i in range(min(Q0.shape[0], 8)))
    return float(sim.sample_period_s / m)


def records_from_batch(batch: Any, sample_ids: Any, seed: int, dt_s: float) -> list[RunRecord]:
    """One :class:`~feasibility.campaign.spec.RunRecord` per run of a :class:`controllers.result.BatchResult`.

    Parameters
    ----------
    batch
        The batch.
    sample_ids
        Sample id of each run, ``(N,)``.
    seed
        The campaign's seed.
    dt_s
        The batch's step [s].
    """
    cols = {name: np.asarray(getattr(batch, attr), float) for name, attr in _BATCH_FIELD.items()}
    out = []
    for j, sid in enumerate(sample_ids):
        out.append(RunRecord(
            sample_id=int(sid), seed=int(seed), dt_s=float(dt_s), completed=bool(batch.completed[j]),
            stop_reason=str(batch.stop_reason[j]), values={k: float(v[j]) for k, v in cols.items()},
            metrics=batch.metrics[j].to_dict(),
        ))
    return out


def run_chunk(spec: RunSpec, chunk: Chunk, threads: int = 1) -> ChunkResult:
    """Simulate one chunk of runs (the task of every executor).

    Parameters
    ----------
    spec
        The closed loop.
    chunk
        The runs' sample ids, initial states and the campaign's seed.
    threads
        Threads of the compiled map inside this task.
    """
    start = time.perf_counter()
    sim, setup = simulator_for(spec)
    Q0 = np.atleast_2d(np.asarray(chunk.q0, float))
    V0 = np.atleast_2d(np.asarray(chunk.v0, float))
    b = sim.run_batch(Q0, V0, spec.t_final_s, c=spec.c, dt_s=spec.dt_s, seed=chunk.seed, run_ids=chunk.sample_ids,
                      threads=max(1, int(threads)))
    records = records_from_batch(b, chunk.sample_ids, chunk.seed, spec.dt_s)
    return ChunkResult(records=tuple(records), wall_s=time.perf_counter() - start, setup_s=setup,
                       worker=f"{socket.gethostname()}:{os.getpid()}")
