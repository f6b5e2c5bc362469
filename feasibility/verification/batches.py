"""Where a verification's closed-loop batches run: in this process, or as campaigns.

Every closed-loop batch of a verification is one call of a simulator's
``run_batch``: the boundary and inside samples, each level of the step check
(:func:`~feasibility.verification.runs.step_converged_batch`), each
generation of the falsification search and its confirmation, the validated
set's bisection and fresh samples, the outcome maps. When the
:class:`~feasibility.verification.core.VerificationContext` carries a
:class:`Campaigns`, :meth:`~feasibility.verification.core.VerificationContext.simulator`
returns a :class:`CampaignSimulator`, whose ``run_batch`` runs the batch as
one campaign (:class:`feasibility.campaign.runner.BatchRunner`): in chunks on
the executor (this machine's cores, or a dask cluster), each chunk recorded in
the store as it returns.

A campaign's runs are the runs the simulator itself would make: the same
closed loop rebuilt from a :class:`~feasibility.campaign.spec.RunSpec`, the
same default-step rule over the batch, and run ``i`` of a batch drawing its
random inputs from ``SeedSequence([seed, i])``. So a verification gives
bitwise the same per-run results in this process, on a dask cluster of any
size, and when a stopped command is run again with the same ``--store``:
every batch it had finished is read back (its campaign key covers the
settings, the seed and the initial states), the rest is computed.
"""

from __future__ import annotations

import signal
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SimulationError

__all__ = ["Campaigns", "CampaignSimulator"]

#: Batches with fewer runs than this show no progress (a falsification generation, one confirmation run).
PROGRESS_MIN_RUNS = 32


@dataclass
class Campaigns:
    """Executor, store and progress of the campaigns a verification's batches become.

    Attributes
    ----------
    executor
        A :class:`feasibility.campaign.executor.Executor`.
    store
        A :class:`feasibility.campaign.store.ResultStore`; ``None``: one in
        memory (nothing kept).
    chunk_runs
        Runs per chunk (default :data:`feasibility.campaign.runner.DEFAULT_CHUNK_RUNS`).
    progress
        Progress mode of the batches of at least :data:`PROGRESS_MIN_RUNS` runs
        (:class:`feasibility.campaign.progress.Progress`).
    json_output
        The command prints JSON (no bar then; lines on standard error).
    progress_every_s
        Seconds between progress lines when there is no bar.
    batches
        Runs, computed and reused runs of each batch so far (filled as they run).
    """

    executor: Any
    store: Any = None
    chunk_runs: int | None = None
    progress: str = "auto"
    json_output: bool = False
    progress_every_s: float = 10.0
    batches: list[dict[str, Any]] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        if self.store is None:
            from ..campaign.store import ResultStore

            self.store = ResultStore(":memory:")

    def close(self) -> None:
        """Close the executor and the store."""
        try:
            self.executor.close()
        finally:
            self.store.close()

    def __enter__(self) -> "Campaigns":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def simulator(self, simulator: Any, robot: Any, box: Any, gains: Any, q_star: np.ndarray,
                  disturbance: Any = None) -> "CampaignSimulator":
        """``simulator`` with its batches run as campaigns of the same closed loop.

        Parameters
        ----------
        simulator
            The in-process :class:`controllers.simulator.Simulator` (kept for
            everything but batches: the controller, the default step).
        robot
            The :class:`feasibility.robot.Robot` it simulates.
        box
            Constraint box of the law.
        gains
            Controller gains.
        q_star
            Set-point [rad].
        disturbance
            Its :class:`controllers.plant.Disturbance`, or ``None``.
        """
        from ..campaign.spec import RunSpec

        # dt_s and t_final_s are placeholders: BatchRunner sets both per batch
        spec = RunSpec.from_robot(robot, box, gains, 1.0, simulator.sample_period_s, q_star=q_star,
                                  disturbance=disturbance, sample_period_s=simulator.sample_period_s)
        return CampaignSimulator(simulator, spec, self)

    def summary(self) -> dict[str, Any]:
        """Runs computed and read back from the store, over every batch so far, with the executor and store."""
        return {"batches": len(self.batches), "computed": sum(b["computed"] for b in self.batches),
                "reused": sum(b["reused"] for b in self.batches), "store": getattr(self.store, "path", None),
                **self.executor.describe()}


class CampaignSimulator:
    """A simulator whose ``run_batch`` runs a campaign; every other attribute is the simulator's.

    Parameters
    ----------
    simulator
        The in-process simulator of the same closed loop.
    spec
        The closed loop as a :class:`~feasibility.campaign.spec.RunSpec`.
    campaigns
        Executor, store and progress settings.
    """

    def __init__(self, simulator: Any, spec: Any, campaigns: Campaigns) -> None:
        self._simulator = simulator
        self.spec = spec
        self.campaigns = campaigns

    def __getattr__(self, name: str) -> Any:
        return getattr(self._simulator, name)

    def run_batch(self, Q0: np.ndarray, V0: np.ndarray, t_final_s: float, *, dt_s: float | None = None,
                  seed: int = 0, threads: int | None = None, **options: Any):
        """:meth:`controllers.simulator.Simulator.run_batch` as one campaign (same runs, same results).

        Parameters
        ----------
        Q0, V0
            Initial states, ``(N, n)``.
        t_final_s
            End time [s].
        dt_s
            Common step; default the simulator's rule over the batch.
        seed
            Seed of the random inputs.
        threads
            Ignored: the executor decides.
        **options
            Other ``run_batch`` options (see :meth:`feasibility.campaign.runner.BatchRunner.run_batch`).

        Raises
        ------
        KeyboardInterrupt
            (or what the SIGTERM handler raises) when SIGINT or SIGTERM stopped
            the campaign: its finished chunks are in the store, and the same
            command run again resumes from them.
        """
        from ..campaign.runner import BatchRunner

        c = self.campaigns
        N = int(np.atleast_2d(Q0).shape[0])
        runner = BatchRunner(self.spec, c.executor, c.store, chunk_runs=c.chunk_runs,
                             progress=c.progress if N >= PROGRESS_MIN_RUNS else "off",  # type: ignore[arg-type]
                             json_output=c.json_output, progress_every_s=c.progress_every_s)
        try:
            return runner.run_batch(Q0, V0, t_final_s, dt_s=dt_s, seed=seed, threads=threads, **options)
        except SimulationError:
            last = runner.last
            if last is None or last.interrupted is None:
                raise
            # its finished runs are in the store; stop the command the way the signal would have
            # (the caller's handler is back in place: run_cli exits 130 or 143)
            signal.raise_signal(getattr(signal, last.interrupted))
            raise
        finally:
            if runner.last is not None:
                c.batches.append({"runs": N, "computed": runner.last.computed, "reused": runner.last.reused})
