"""Run a campaign: chunks to an executor, each result into the store as it returns, resume, interrupts.

:func:`run_campaign` is the whole loop. It computes the campaign key
(:func:`~feasibility.campaign.store.campaign_key`), reads which samples the
store already holds, sends only the others in chunks, writes every chunk
the moment it returns, and reads the result back from the store. Running the
same campaign again therefore resumes where it stopped, and a campaign whose
settings differ gets another key and starts afresh. On SIGINT or SIGTERM it
stops sending work, saves what has finished and returns an incomplete result
(a second SIGINT aborts at once).

Every run's outcome depends only on the spec, its initial state and its seed
(run ``i`` draws its random inputs from ``SeedSequence([seed, i])``), not on the chunking, the
executor or the number of workers, so the result is bitwise the same with
``local``, with ``dask`` on any number of workers, and after a resume.

:class:`BatchRunner` wraps it behind the signature of
:meth:`controllers.simulator.Simulator.run_batch`, so that code written for a
simulator's batches runs them as campaigns.
"""

from __future__ import annotations

import logging
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import numpy as np

from controllers.result import BatchResult, Metrics

from ..errors import InputError
from .executor import Executor, LocalExecutor
from .progress import Mode, Progress
from .spec import RECORD_FIELDS, Chunk, ChunkResult, RunRecord, RunSpec, samples_digest
from .store import ResultStore, campaign_key

__all__ = ["CampaignResult", "run_campaign", "BatchRunner", "DEFAULT_CHUNK_RUNS"]

log = logging.getLogger(__name__)

#: Default runs per chunk, chosen from ``benchmarks/campaign.py`` (see the docs' campaign guide).
DEFAULT_CHUNK_RUNS = 64


@dataclass(frozen=True)
class CampaignResult:
    """The runs of one campaign, by sample id, read back from the store.

    Attributes
    ----------
    key
        The campaign key.
    spec
        The closed loop.
    seed
        The campaign's seed.
    q0, v0
        The initial states, ``(N, n)``.
    records
        The stored runs, sorted by sample id (all ``N`` if :attr:`complete`).
    complete
        Whether every sample has a run.
    computed
        Runs computed by this call.
    reused
        Runs read from the store (finished earlier).
    wall_s
        Wall time of this call [s].
    interrupted
        Name of the signal that stopped it (``"SIGINT"``, ``"SIGTERM"``), or ``None``.
    executor
        :meth:`~feasibility.campaign.executor.Executor.describe` of the executor.
    store
        Path of the store.
    """

    key: str
    spec: RunSpec = field(repr=False)
    seed: int
    q0: np.ndarray = field(repr=False)
    v0: np.ndarray = field(repr=False)
    records: tuple[RunRecord, ...] = field(repr=False)
    complete: bool
    computed: int
    reused: int
    wall_s: float
    interrupted: str | None = None
    executor: dict[str, Any] = field(default_factory=dict)
    store: str = ":memory:"

    @property
    def size(self) -> int:
        """Number of samples of the campaign."""
        return int(self.q0.shape[0])

    def column(self, name: str) -> np.ndarray:
        """One outcome field over the stored runs (by sample id).

        Parameters
        ----------
        name
            A key of :data:`~feasibility.campaign.spec.RECORD_FIELDS`, or
            ``"completed"``, ``"dt_s"``, ``"seed"``, ``"sample_id"``.
        """
        if name in RECORD_FIELDS:
            return np.array([r.values[name] for r in self.records], float)
        if name in ("completed", "dt_s", "seed", "sample_id"):
            return np.array([getattr(r, name) for r in self.records])
        raise InputError("name", name, f"use one of {sorted(RECORD_FIELDS)} or completed, dt_s, seed, sample_id")

    def to_batch(self):
        """The runs as a :class:`controllers.result.BatchResult` (the shape a simulator's batch has).

        Raises
        ------
        feasibility.errors.InputError
            If the campaign is incomplete (interrupted).
        """
        if not self.complete:
            raise InputError("campaign", self.key[:12], f"has {len(self.records)} of {self.size} runs; run it again "
                             "to finish it before reading it as a batch")
        col = self.column
        metrics = []
        for r in self.records:
            m = dict(r.metrics)
            metrics.append(Metrics(**{k: (np.asarray(v, float) if isinstance(v, list) else v) for k, v in m.items()}))
        return BatchResult(
            q0=self.q0, v0=self.v0, completed=col("completed").astype(bool), t_stop_s=col("t_stop_s"),
            stop_reason=tuple(r.stop_reason for r in self.records), max_norm_e_rad=col("max_norm_e_rad"),
            max_norm_edot_rad_s=col("max_norm_edot_rad_s"), max_norm_x=col("max_norm_x"),
            final_norm_e_rad=col("final_norm_e_rad"), final_norm_edot_rad_s=col("final_norm_edot_rad_s"),
            norm_e_at_T_rad=col("norm_e_at_T_rad"), norm_edot_at_T_rad_s=col("norm_edot_at_T_rad_s"),
            min_position_margin_rad=col("min_position_margin_rad"),
            min_velocity_margin_rad_s=col("min_velocity_margin_rad_s"),
            max_saturation_excess_Nm=col("max_saturation_excess_Nm"),
            min_barrier_margin=col("min_barrier_margin_rad_s"), min_slack=col("min_slack"),
            min_dynamic_bound_margin=col("min_dynamic_bound_margin"), max_abs_u_Nm=col("max_abs_u_Nm"),
            metrics=tuple(metrics),
            info={"dt_s": self.spec.dt_s, "runs": self.size, "campaign": self.key, "store": self.store,
                  "computed": self.computed, "reused": self.reused, "wall_s": self.wall_s, **self.executor},
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no per-run rows: export those with the store)."""
        done = self.column("completed").astype(bool) if self.records else np.zeros(0, bool)
        return {
            "campaign": self.key, "store": self.store, "samples": self.size, "stored": len(self.records),
            "complete": self.complete, "computed": self.computed, "reused": self.reused,
            "interrupted": self.interrupted, "wall_s": self.wall_s, "executor": self.executor,
            "completed_runs": int(done.sum()), "seed": self.seed, "settings": self.spec.describe(),
        }


class _Stop:
    """SIGINT/SIGTERM turned into a flag while the campaign runs (main thread only)."""

    def __init__(self, enabled: bool) -> None:
        self.signal: str | None = None
        self._old: dict[int, Any] = {}
        self.enabled = enabled and threading.current_thread() is threading.main_thread()

    def _handler(self, signum: int, frame: Any) -> None:
        name = signal.Signals(signum).name
        if self.signal is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt  # a second Ctrl-C: stop at once
        self.signal = name
        log.warning("%s: stopping after saving the chunks that have finished (Ctrl-C again to abort)", name)

    def __enter__(self) -> "_Stop":
        if self.enabled:
            for s in (signal.SIGINT, signal.SIGTERM):
                self._old[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, h in self._old.items():
            signal.signal(s, h)


def _chunks(todo: np.ndarray, Q0: np.ndarray, V0: np.ndarray, seed: int, size: int) -> Iterator[Chunk]:
    for a in range(0, todo.size, size):
        ids = todo[a : a + size]
        yield Chunk(sample_ids=tuple(int(i) for i in ids), q0=Q0[ids], v0=V0[ids],
                    seed=int(seed))


def run_campaign(
    spec: RunSpec,
    Q0: np.ndarray,
    V0: np.ndarray,
    *,
    seed: int = 0,
    executor: Executor | None = None,
    store: ResultStore | None = None,
    chunk_runs: int | None = None,
    progress: Mode = "auto",
    json_output: bool = False,
    progress_every_s: float = 10.0,
    on_chunk: Callable[[ChunkResult, int], None] | None = None,
    handle_signals: bool = True,
) -> CampaignResult:
    """Run (or resume) the campaign of ``spec`` over the initial states ``Q0, V0``.

    Parameters
    ----------
    spec
        The closed loop.
    Q0, V0
        Initial states [rad], [rad/s], ``(N, n)``; sample id ``i`` is row ``i``.
    seed
        The campaign's seed (run ``i`` draws its random inputs from ``SeedSequence([seed, i])``).
    executor
        Where to run; default :class:`~feasibility.campaign.executor.LocalExecutor`.
    store
        Where to record; default an in-memory store (nothing kept).
    chunk_runs
        Runs per chunk; default :data:`DEFAULT_CHUNK_RUNS`, lowered so that
        every worker thread gets at least two chunks.
    progress
        Progress display (:class:`~feasibility.campaign.progress.Progress`).
    json_output
        The caller prints JSON (no bar then).
    progress_every_s
        Seconds between progress lines when there is no bar.
    on_chunk
        Called after each chunk is stored with its result and the runs stored so far.
    handle_signals
        Turn SIGINT/SIGTERM into "stop after saving" while running (main thread only).
    """
    Q0 = np.ascontiguousarray(np.atleast_2d(np.asarray(Q0, float)))
    V0 = np.ascontiguousarray(np.atleast_2d(np.asarray(V0, float)))
    if Q0.shape != V0.shape or Q0.shape[1] != spec.n:
        raise InputError("Q0/V0", (Q0.shape, V0.shape), f"need two arrays of shape (N, {spec.n})")
    if not np.all(np.isfinite(Q0)) or not np.all(np.isfinite(V0)):
        raise InputError("Q0/V0", "non-finite", "initial states must be finite numbers")
    if not (isinstance(seed, (int, np.integer)) and 0 <= int(seed) < 2**63):
        raise InputError("seed", seed, "must be a non-negative whole number")
    if chunk_runs is not None and not (isinstance(chunk_runs, (int, np.integer)) and chunk_runs >= 1):
        raise InputError("--chunk-runs", chunk_runs, "must be a positive whole number of runs")
    own_exec = executor is None
    executor = executor if executor is not None else LocalExecutor()
    own_store = store is None
    store = store if store is not None else ResultStore(":memory:")
    start = time.perf_counter()
    N = Q0.shape[0]
    key = campaign_key(spec, int(seed), samples_digest(Q0, V0))
    try:
        reused = store.open_campaign(key, spec, int(seed), N)
        done = store.finished(key)
        todo = np.array([i for i in range(N) if i not in done], dtype=np.int64)
        if reused:
            log.info("campaign %s: %d of %d runs already in %s", key[:12], reused, N, store.path)
        size = int(chunk_runs or DEFAULT_CHUNK_RUNS)
        if todo.size:
            size = max(1, min(size, math.ceil(todo.size / (2 * executor.parallelism))))
        bar = Progress(N, reused, mode=progress, json_output=json_output, every_s=progress_every_s)
        computed = 0
        with _Stop(handle_signals) as stop:
            it = executor.run(spec, _chunks(todo, Q0, V0, int(seed), size))
            try:
                for chunk, result in it:
                    store.write_chunk(key, result, chunk.q0, chunk.v0)
                    computed += chunk.size
                    bar.update(chunk.size)
                    if on_chunk is not None:
                        on_chunk(result, reused + computed)
                    if stop.signal is not None:
                        break
            finally:
                close = getattr(it, "close", None)
                if close is not None:
                    close()
                bar.close()
        records = tuple(store.records(key))
        res = CampaignResult(key=key, spec=spec, seed=int(seed), q0=Q0, v0=V0, records=records,
                             complete=len(records) == N, computed=computed, reused=reused,
                             wall_s=time.perf_counter() - start, interrupted=stop.signal,
                             executor=executor.describe(), store=store.path)
        if stop.signal is not None:
            log.warning("campaign %s interrupted by %s: %d of %d runs saved in %s; run it again to resume",
                        key[:12], stop.signal, len(records), N, store.path)
        return res
    finally:
        if own_store:
            store.close()
        if own_exec:
            executor.close()


class BatchRunner:
    """:meth:`controllers.simulator.Simulator.run_batch` as a campaign (executor, store, progress).

    Code that takes a simulator and calls its ``run_batch`` (the verification's
    step check, falsification, outcome maps) can take a runner instead.

    Parameters
    ----------
    spec
        The closed loop; ``t_final_s`` and ``dt_s`` are replaced per call.
    executor
        Where to run; default local.
    store
        Where to record; default in memory.
    chunk_runs
        Runs per chunk (default :data:`DEFAULT_CHUNK_RUNS`).
    progress
        Progress display mode.
    json_output
        The caller prints JSON.
    progress_every_s
        Seconds between progress lines when there is no bar.
    """

    def __init__(self, spec: RunSpec, executor: Executor | None = None, store: ResultStore | None = None, *,
                 chunk_runs: int | None = None, progress: Mode = "auto", json_output: bool = False,
                 progress_every_s: float = 10.0) -> None:
        self.spec = spec
        self.executor = executor if executor is not None else LocalExecutor()
        self.store = store if store is not None else ResultStore(":memory:")
        self.chunk_runs = chunk_runs
        self.progress: Mode = progress
        self.json_output = json_output
        self.progress_every_s = float(progress_every_s)
        self.last: CampaignResult | None = None

    def run_batch(self, Q0: np.ndarray, V0: np.ndarray, t_final_s: float, *, dt_s: float | None = None,
                  seed: int = 0, threads: int | None = None, **_ignored: Any):
        """Like :meth:`controllers.simulator.Simulator.run_batch`, through the campaign machinery.

        Parameters
        ----------
        Q0, V0
            Initial states, ``(N, n)``.
        t_final_s
            End time [s].
        dt_s
            Common step; default :func:`~feasibility.campaign.worker.resolve_step` over ``Q0, V0``.
        seed
            Seed of the random inputs.
        threads
            Ignored (the executor decides).
        **_ignored
            Other ``run_batch`` options: ``chunk_samples`` and ``progress`` are
            not used; ``keep_trajectories=True``, ``t0_s != 0``, a ``c``
            other than the spec's and ``run_ids`` other than ``0..N-1`` are refused.

        Returns
        -------
        controllers.result.BatchResult
            With ``info["campaign"]`` the key and ``info["dt_s"]`` the step.

        Raises
        ------
        feasibility.errors.SimulationError
            If an interrupt stopped the campaign (its finished runs are stored).
        """
        from ..errors import SimulationError
        from .worker import resolve_step

        # options a campaign cannot honour are refused, not dropped
        if _ignored.get("keep_trajectories"):
            raise InputError("keep_trajectories", True, "a campaign stores per-run records only; use Simulator.run")
        if _ignored.get("t0_s", 0.0) != 0.0:
            raise InputError("t0_s", _ignored["t0_s"], "campaign runs start at t0 = 0")
        ids = _ignored.get("run_ids")
        if ids is not None and list(np.asarray(ids).reshape(-1)) != list(range(np.atleast_2d(Q0).shape[0])):
            raise InputError("run_ids", list(ids)[:8], "a campaign's runs are its sample ids 0..N-1; pass the whole batch")
        if _ignored.get("c") is not None and _ignored["c"] != self.spec.c:
            raise InputError("c", _ignored["c"], "set the safety margin in the RunSpec (c=...)")
        spec = self.spec.replace(t_final_s=float(t_final_s))
        h = resolve_step(spec, Q0, V0) if dt_s is None else float(dt_s)
        spec = spec.replace(dt_s=h)
        res = run_campaign(spec, Q0, V0, seed=seed, executor=self.executor, store=self.store,
                           chunk_runs=self.chunk_runs, progress=self.progress, json_output=self.json_output,
                           progress_every_s=self.progress_every_s)
        self.last = res
        if res.interrupted:
            raise SimulationError(f"campaign {res.key[:12]} interrupted by {res.interrupted}: {len(res.records)} of "
                                  f"{res.size} runs saved in {res.store}; run the same command again to resume")
        return res.to_batch()
