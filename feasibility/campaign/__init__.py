"""Verification campaigns beyond one machine: executors, a result store that resumes, progress.

A campaign is many closed-loop runs of one set-point loop
(:class:`~feasibility.campaign.spec.RunSpec`) from many initial states. It is
sent in chunks to an executor (:mod:`feasibility.campaign.executor`: this
machine's cores, or a ``dask.distributed`` cluster), every finished chunk is
written to an SQLite store (:mod:`feasibility.campaign.store`) as soon as it
returns, and running the same campaign again resumes from the store
(:func:`~feasibility.campaign.runner.run_campaign`). Per-run results do not
depend on the executor, the number of workers, the chunking or interruptions.

* :mod:`feasibility.campaign.spec` -- :class:`RunSpec`, :class:`RunRecord`.
* :mod:`feasibility.campaign.worker` -- :func:`run_chunk`, the per-process closed-loop cache.
* :mod:`feasibility.campaign.executor` -- :class:`LocalExecutor`, :class:`DaskExecutor`.
* :mod:`feasibility.campaign.store` -- :class:`ResultStore`.
* :mod:`feasibility.campaign.progress` -- :class:`Progress`.
* :mod:`feasibility.campaign.runner` -- :func:`run_campaign`, :class:`CampaignResult`, :class:`BatchRunner`.
* ``python -m feasibility.campaign`` -- a boundary-sample campaign of a viable set (:mod:`feasibility.campaign.cli`).
"""

from .executor import DaskExecutor, Executor, LocalExecutor, make_executor
from .progress import Progress
from .runner import DEFAULT_CHUNK_RUNS, BatchRunner, CampaignResult, run_campaign
from .spec import RECORD_FIELDS, Chunk, ChunkResult, RunRecord, RunSpec, samples_digest
from .store import ResultStore, campaign_key
from .worker import resolve_step, run_chunk

__all__ = [
    "RunSpec", "RunRecord", "Chunk", "ChunkResult", "RECORD_FIELDS", "samples_digest",
    "run_chunk", "resolve_step",
    "Executor", "LocalExecutor", "DaskExecutor", "make_executor",
    "ResultStore", "campaign_key",
    "Progress",
    "run_campaign", "CampaignResult", "BatchRunner", "DEFAULT_CHUNK_RUNS",
]
