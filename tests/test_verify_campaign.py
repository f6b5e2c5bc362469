"""A verification's batches as campaigns: the same runs in this process, on dask, and after a resume.

The oracle of every comparison is the verification run in this process with
the simulator's own ``run_batch`` (no campaign): an independent path through
the batching (one compiled map of the whole batch against chunks rebuilt on a
worker from a :class:`~feasibility.campaign.spec.RunSpec`).
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest

from feasibility.campaign import LocalExecutor, ResultStore
from feasibility.paper.setting import paper_context
from feasibility.verification import verify_set
from feasibility.verification.batches import Campaigns, CampaignSimulator

ROOT = Path(__file__).resolve().parents[1]


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    return env


def _runs(d: dict) -> str:
    """The per-run records of a verification as JSON text (equal text: bitwise equal numbers)."""
    return json.dumps(d["runs"], sort_keys=True)


@pytest.fixture(scope="module")
def ctx():
    return paper_context("r2", 1.7, margin_s=1.0)


@pytest.mark.parametrize("disturbance", ["none", "dbar"])
def test_verification_as_campaigns_gives_the_in_process_runs(ctx, disturbance):
    s = ctx.initial_set("formula")
    kw = dict(samples=10, inside=2, seed=3, disturbance=disturbance, falsify_evals=8, step_halvings=2)
    direct = verify_set(ctx, s, **kw)
    camp = Campaigns(LocalExecutor(2), ResultStore(":memory:"), chunk_runs=3, progress="off")
    via = verify_set(ctx.with_campaigns(camp), s, **kw)
    assert isinstance(ctx.with_campaigns(camp).simulator(), CampaignSimulator)
    first = camp.summary()
    assert first["computed"] > 0
    a, b = direct.to_dict(), via.to_dict()
    assert _runs(a) == _runs(b)
    assert (a["passed"], a["failed"]) == (b["passed"], b["failed"])
    fa, fb = a["falsification"], b["falsification"]
    assert (fa["worst_margin"], fa["worst_state"], fa["failing_margin"]) == \
        (fb["worst_margin"], fb["worst_state"], fb["failing_margin"])
    # a store holding them: the same verification again computes nothing
    again = verify_set(ctx.with_campaigns(camp), s, **kw)
    assert _runs(again.to_dict()) == _runs(a)
    second = camp.summary()
    assert second["computed"] == first["computed"] and second["reused"] == 2 * first["reused"] + first["computed"]


_CLI = [sys.executable, "-m", "feasibility.verify", "--robot", "r2", "--T", "1.7", "--margin", "1",
        "--samples", "12", "--inside", "2", "--falsify", "8", "--step-halvings", "1", "--seed", "2", "--json"]


def _verify(*extra: str, timeout: float = 600) -> dict:
    p = subprocess.run([*_CLI, *extra], env=_env(), capture_output=True, text=True, timeout=timeout)
    assert p.returncode in (0, 1), p.stderr
    return json.loads(p.stdout)


@pytest.mark.slow
def test_verify_on_a_dask_local_cluster_of_two_workers_gives_the_local_result():
    pytest.importorskip("distributed")
    local = _verify("--executor", "local")
    dask = _verify("--executor", "dask", "--workers", "2", "--chunk-runs", "3")
    assert dask["execution"]["executor"] == "dask"
    assert _runs(local) == _runs(dask)
    assert local["falsification"]["worst_margin"] == dask["falsification"]["worst_margin"]


def _stored(path: Path) -> int:
    if not path.exists():
        return 0
    try:
        with sqlite3.connect(path, timeout=30) as db:
            return int(db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
    except sqlite3.OperationalError:
        return 0


@pytest.mark.slow
def test_verify_stopped_by_sigterm_resumes_from_its_store_to_the_uninterrupted_result(tmp_path):
    store = tmp_path / "runs.sqlite"
    args = ["--samples", "600", "--inside", "0", "--falsify", "0", "--threads", "1", "--chunk-runs", "4"]
    proc = subprocess.Popen([*_CLI, *args, "--store", str(store)], env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while _stored(store) < 8 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 143, err
    saved = _stored(store)
    assert saved >= 8 and "run it again to resume" in err
    assert "[campaign]" in err and "runs/s" in err  # --json: no bar, progress lines on stderr
    resumed = _verify(*args, "--store", str(store))
    plain = _verify(*args)  # uninterrupted, no store
    assert _runs(resumed) == _runs(plain)
    ex, ex0 = resumed["execution"], plain["execution"]
    assert ex["reused"] >= saved and ex["computed"] + ex["reused"] == ex0["computed"]
    # each (campaign, sample) once: the store holds exactly the runs of the uninterrupted verification
    assert _stored(store) == ex0["computed"]
