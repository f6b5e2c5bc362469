"""Tests of verification campaigns (feasibility.campaign): executors, the result store, resume, progress.

The reference for every per-run number is one direct
:meth:`controllers.simulator.Simulator.run_batch` of all the initial states
(the simulator's own path, which the campaign machinery only splits into
chunks, ships to workers and stores): a campaign must reproduce it bit for
bit, whatever the executor, the number of workers, the chunking or an
interruption. Small R2 campaigns (tens of runs of about 2 s).
"""

from __future__ import annotations

import io
import json
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from feasibility.campaign import (
    RECORD_FIELDS, BatchRunner, DaskExecutor, LocalExecutor, Progress, ResultStore, RunSpec, run_campaign,
)
from feasibility.campaign.worker import clear_cache, run_chunk, simulator_for
from feasibility.errors import InputError
from feasibility.robot import Robot
from feasibility.paper.gains import paper_gains

ROOT = Path(__file__).resolve().parents[1]
N = 24
T_FINAL_S = 2.0


def _spec(**gain_changes) -> RunSpec:
    robot = Robot.from_name("r2")
    gains = paper_gains("r2", 1.0, **gain_changes)
    return RunSpec.from_robot(robot, robot.default_box(), gains, T_FINAL_S, 1e-3)


def _states(n: int = N, seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-0.6, 0.6, (n, 2)), rng.uniform(-0.2, 0.2, (n, 2))


@pytest.fixture(scope="module")
def spec() -> RunSpec:
    return _spec()


@pytest.fixture(scope="module")
def direct(spec):
    """The oracle: one run_batch of every state by the simulator itself."""
    Q0, V0 = _states()
    sim, _ = simulator_for(spec)
    return sim.run_batch(Q0, V0, T_FINAL_S, dt_s=spec.dt_s, threads=2)


@pytest.fixture(scope="module")
def local(spec):
    Q0, V0 = _states()
    return run_campaign(spec, Q0, V0, seed=0, executor=LocalExecutor(2), chunk_runs=5, progress="off")


def _same_as_batch(res, batch) -> None:
    """Bitwise equality of every stored number with a BatchResult (NaN equal to NaN)."""
    assert res.complete and [r.sample_id for r in res.records] == list(range(batch.size))
    attr = {k: k for k in RECORD_FIELDS}
    attr["min_barrier_margin_rad_s"] = "min_barrier_margin"
    for name in RECORD_FIELDS:
        got, want = res.column(name), np.asarray(getattr(batch, attr[name]), float)
        assert got.tobytes() == want.tobytes(), name
    assert np.array_equal(res.column("completed").astype(bool), batch.completed)
    assert tuple(r.stop_reason for r in res.records) == tuple(batch.stop_reason)
    # JSON text (repr of floats) is equal exactly when the numbers are bitwise equal, NaN included
    assert [json.dumps(r.metrics) for r in res.records] == [json.dumps(m.to_dict()) for m in batch.metrics]


def _same_records(a, b) -> None:
    for name in RECORD_FIELDS:
        assert a.column(name).tobytes() == b.column(name).tobytes(), name
    assert [(r.sample_id, r.seed, r.dt_s, r.completed, r.stop_reason) for r in a.records] == \
        [(r.sample_id, r.seed, r.dt_s, r.completed, r.stop_reason) for r in b.records]


# ---------------------------------------------------------------------------
# executors: local and dask give the simulator's own numbers
# ---------------------------------------------------------------------------


def test_local_campaign_reproduces_one_direct_batch(local, direct):
    # chunks of 5 on 2 threads against one batch of 24: bitwise the same
    _same_as_batch(local, direct)
    assert local.computed == N and local.reused == 0


def test_dask_local_cluster_of_two_and_one_workers_gives_the_local_result(spec, local, direct):
    Q0, V0 = _states()
    for workers, chunk in ((2, 3), (1, 7)):
        with DaskExecutor(workers=workers) as ex, ResultStore(":memory:") as st:
            assert ex.scheduler.startswith("tcp://127.0.0.1:")
            res = run_campaign(spec, Q0, V0, seed=0, executor=ex, store=st, chunk_runs=chunk, progress="off")
            log = st.chunk_log(res.key)
        assert res.key == local.key and res.executor["executor"] == "dask"
        # each worker process builds its closed loop once, on its first chunk, not per task
        assert len(log) == -(-N // chunk) and 1 <= sum(c["setup_s"] > 0 for c in log) <= workers
        _same_records(res, local)
        _same_as_batch(res, direct)


def test_batch_runner_is_a_drop_in_for_run_batch(spec, direct):
    Q0, V0 = _states()
    runner = BatchRunner(spec, LocalExecutor(1), chunk_runs=4, progress="off")
    b = runner.run_batch(Q0, V0, T_FINAL_S, dt_s=spec.dt_s, threads=2)
    for name in ("max_norm_x", "min_position_margin_rad", "min_velocity_margin_rad_s", "min_barrier_margin",
                 "norm_e_at_T_rad", "final_norm_edot_rad_s"):
        assert getattr(b, name).tobytes() == getattr(direct, name).tobytes(), name
    assert b.info["dt_s"] == direct.info["dt_s"]
    assert all(m.max_abs_e_deg.tobytes() == d.max_abs_e_deg.tobytes() for m, d in zip(b.metrics, direct.metrics))
    with pytest.raises(InputError, match="keep_trajectories"):
        runner.run_batch(Q0, V0, T_FINAL_S, keep_trajectories=True)
    with pytest.raises(InputError, match="c = 0.5"):
        runner.run_batch(Q0, V0, T_FINAL_S, c=0.5)
    with pytest.raises(InputError, match="run_ids"):
        runner.run_batch(Q0[:2], V0[:2], T_FINAL_S, run_ids=[5, 7])
    # without dt_s: the step the simulator's own run_batch picks for the same states (its default rule)
    b2 = runner.run_batch(Q0, V0, T_FINAL_S)
    sim, _ = simulator_for(spec)
    assert b2.info["dt_s"] == sim.run_batch(Q0, V0, 0.01, threads=1).info["dt_s"]


def test_random_disturbance_does_not_depend_on_the_chunking():
    from controllers import Disturbance

    robot = Robot.from_name("r2")
    dist = Disturbance.uniform([0.5, 0.5])
    spec = RunSpec.from_robot(robot, robot.default_box(), paper_gains("r2", 1.0), 1.2, 1e-3, disturbance=dist)
    Q0, V0 = _states(6)
    a = run_campaign(spec, Q0, V0, seed=3, executor=LocalExecutor(2), chunk_runs=4, progress="off")
    b = run_campaign(spec, Q0, V0, seed=3, executor=LocalExecutor(1), chunk_runs=1, progress="off")
    _same_records(a, b)
    # oracle: one direct batch of all six through the simulator (run i draws from SeedSequence([3, i])),
    # and each run alone with its id
    sim, _ = simulator_for(spec)
    whole = sim.run_batch(Q0, V0, 1.2, dt_s=1e-3, seed=3, threads=1)
    assert np.array_equal(a.column("max_norm_x"), whole.max_norm_x)
    for i in (0, 5):
        one = sim.run_batch(Q0[i : i + 1], V0[i : i + 1], 1.2, dt_s=1e-3, seed=3, run_ids=[i], threads=1)
        assert a.column("max_norm_x")[i] == one.max_norm_x[0]
    # every run has its own random inputs: six copies of one state end differently
    same = run_campaign(spec, np.repeat(Q0[:1], 6, 0), np.repeat(V0[:1], 6, 0), seed=3, progress="off")
    assert len(set(same.column("max_norm_x").tolist())) == 6
    c = run_campaign(spec, Q0, V0, seed=4, progress="off")
    assert c.key != a.key and not np.array_equal(c.column("max_norm_x"), a.column("max_norm_x"))


# ---------------------------------------------------------------------------
# the store: resume, interrupts, keys
# ---------------------------------------------------------------------------

_DRIVER = textwrap.dedent('''
    import sys, time
    import numpy as np
    sys.path.insert(0, {tests!r})
    from test_campaign import _spec, _states
    from feasibility.campaign import LocalExecutor, ResultStore, run_campaign
    pause = float(sys.argv[2])
    Q0, V0 = _states()
    with ResultStore(sys.argv[1]) as store:
        res = run_campaign(_spec(), Q0, V0, seed=0, executor=LocalExecutor(1), store=store, chunk_runs=2,
                           progress="lines", progress_every_s=0.0,
                           on_chunk=(lambda r, done: time.sleep(pause)) if pause else None)
    print(res.computed, res.reused, res.interrupted)
    sys.exit(143 if res.interrupted else 0)
''')


def _driver(tmp_path: Path) -> Path:
    script = tmp_path / "driver.py"
    script.write_text(_DRIVER.format(tests=str(ROOT / "tests")))
    return script


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    return env


def _stored(path: Path) -> list[int]:
    # read with sqlite3 itself, not through ResultStore
    if not path.exists():
        return []
    with sqlite3.connect(path, timeout=30) as db:
        try:
            return [r[0] for r in db.execute("SELECT sample_id FROM runs ORDER BY sample_id")]
        except sqlite3.OperationalError:
            return []


def test_sigterm_midway_then_resume_gives_the_uninterrupted_result(tmp_path, local):
    store = tmp_path / "runs.sqlite"
    script = _driver(tmp_path)
    proc = subprocess.Popen([sys.executable, str(script), str(store), "0.4"], env=_env(), cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(_stored(store)) < 4 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, (out, err)
    first = _stored(store)
    assert 4 <= len(first) < N and len(first) % 2 == 0  # whole chunks of 2, saved before stopping
    assert "runs (" in err  # progress lines on stderr (not a terminal)
    # the same command again resumes: only the missing runs are computed
    again = subprocess.run([sys.executable, str(script), str(store), "0"], env=_env(), cwd=tmp_path,
                           capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    computed, reused, _ = again.stdout.split()
    assert (int(computed), int(reused)) == (N - len(first), len(first))
    ids = _stored(store)
    assert ids == list(range(N))  # each sample exactly once
    with ResultStore(store) as st:
        (c,) = st.campaigns()
        assert c["key"] == local.key and c["stored"] == N
        resumed = run_campaign(_spec(), *_states(), seed=0, store=st, progress="off")
    assert resumed.computed == 0 and resumed.reused == N
    _same_records(resumed, local)


def test_a_changed_setting_starts_a_new_campaign(tmp_path, spec, local):
    Q0, V0 = _states()
    with ResultStore(tmp_path / "s.sqlite") as st:
        a = run_campaign(spec, Q0, V0, store=st, progress="off")
        relabelled = spec.replace(gains={**spec.gains, "name": "renamed", "source": "elsewhere"})
        same = run_campaign(relabelled, Q0, V0, store=st, progress="off")
        assert same.key == a.key and same.computed == 0  # labels are not settings
        b = run_campaign(_spec(varrho=9.0), Q0, V0, store=st, progress="off")
        c = run_campaign(spec.replace(dt_s=5e-4), Q0, V0, store=st, progress="off")
        d = run_campaign(spec, Q0[:-1], V0[:-1], store=st, progress="off")
        e = run_campaign(spec, Q0, V0, seed=1, store=st, progress="off")
        keys = {x.key for x in (a, b, c, d, e)}
        assert len(keys) == 5
        assert all(x.computed == x.size and x.reused == 0 for x in (b, c, d, e))
        assert sorted(r["stored"] for r in st.campaigns()) == sorted([N, N, N, N - 1, N])
        # the changed gain changes the outcome (so mixing would have been wrong)
        assert not np.array_equal(b.column("min_barrier_margin_rad_s"), a.column("min_barrier_margin_rad_s"))
    _same_records(a, local)


def test_store_round_trips_bits_nan_and_exports_parquet(tmp_path, local):
    import pyarrow.parquet as pq

    path = tmp_path / "x.sqlite"
    with ResultStore(path) as st:
        res = run_campaign(local.spec, local.q0, local.v0, store=st, progress="off")
        df = st.to_frame(res.key)
        out = st.to_parquet(tmp_path / "x.parquet", res.key)
        log = st.chunk_log(res.key)
    table = pq.read_table(out).to_pydict()
    assert table["sample_id"] == list(range(N))
    assert np.asarray(table["max_norm_x"]).tobytes() == local.column("max_norm_x").tobytes()
    assert [list(q) for q in table["q0"]] == local.q0.tolist()
    assert df.shape[0] == N and df["completed"].dtype == bool
    assert sum(c["runs"] for c in log) == N
    # NaN is stored as NULL by SQLite; it must come back as NaN, not None or 0
    from feasibility.campaign.spec import ChunkResult, RunRecord

    rec = RunRecord(0, 1, 1e-3, False, "non_finite", {k: float("nan") for k in RECORD_FIELDS}, {})
    with ResultStore(tmp_path / "nan.sqlite") as st:
        st.open_campaign("k", local.spec, 0, 1)
        assert st.write_chunk("k", ChunkResult((rec,), 0.0, 0.0, "here"), np.zeros((1, 2)), np.zeros((1, 2))) == 1
        assert st.write_chunk("k", ChunkResult((rec,), 0.0, 0.0, "here"), np.zeros((1, 2)), np.zeros((1, 2))) == 0
        back = st.records("k")[0]
    assert all(np.isnan(v) for v in back.values.values()) and back.stop_reason == "non_finite"


def test_worker_without_the_urdf_file_rebuilds_it_from_the_spec(tmp_path, spec, direct):
    src = Path(Robot.from_name("r2").urdf_path)
    copy = tmp_path / "my_arm.urdf"
    copy.write_bytes(src.read_bytes())
    robot = Robot.from_urdf(copy, name="r2", gravity_m_s2=9.8)  # a user's file, same content as the built-in
    box = Robot.from_name("r2").default_box()  # the user's file has only its URDF limits; use the paper's box
    user = RunSpec.from_robot(robot, box, paper_gains("r2", 1.0), T_FINAL_S, 1e-3)
    assert not user.builtin and user.digest() == spec.digest()
    copy.unlink()  # a worker on another machine: the path does not exist there
    clear_cache()
    Q0, V0 = _states()
    from feasibility.campaign import Chunk

    out = run_chunk(user, Chunk((0, 1), Q0[:2], V0[:2], 0))
    assert out.setup_s > 0
    assert run_chunk(user, Chunk((2,), Q0[2:3], V0[2:3], 0)).setup_s == 0.0  # built once per process
    assert [r.values["max_norm_x"] for r in out.records] == direct.max_norm_x[:2].tolist()
    tampered = user.replace(urdf_sha256="0" * 64, builtin=True)
    with pytest.raises(InputError, match="differs from the client's"):
        simulator_for(tampered)


# ---------------------------------------------------------------------------
# progress and bad input
# ---------------------------------------------------------------------------


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_on_a_terminal_lines_otherwise():
    s = _Tty()
    p = Progress(10, 2, stream=s)
    assert p.mode == "bar"
    p.update(3)
    p.close()
    assert "5/10" in s.getvalue() and "run" in s.getvalue()
    s = _Tty()
    assert Progress(10, stream=s, json_output=True).mode == "lines"  # silent bar with --json
    plain = io.StringIO()
    p = Progress(10, 0, stream=plain, every_s=0.0)
    assert p.mode == "lines"
    p.update(4)
    p.close()
    lines = plain.getvalue().splitlines()
    assert lines[0].startswith("[campaign] 4/10 runs (40 %)") and "runs/s" in lines[0]
    assert "left" in lines[-1] and "done" not in lines[-1]
    slow = io.StringIO()
    p = Progress(10, 0, stream=slow, every_s=3600.0)
    p.update(1)
    assert slow.getvalue() == ""  # nothing before every_s has passed
    with pytest.raises(InputError, match="--progress"):
        Progress(1, mode="fancy")  # type: ignore[arg-type]


def test_bad_input_names_the_argument(spec):
    Q0, V0 = _states(3)
    with pytest.raises(InputError, match="Q0/V0"):
        run_campaign(spec, Q0, V0[:, :1], progress="off")
    with pytest.raises(InputError, match="Q0/V0"):
        run_campaign(spec, np.full((1, 2), np.nan), np.zeros((1, 2)), progress="off")
    with pytest.raises(InputError, match="--chunk-runs"):
        run_campaign(spec, Q0, V0, chunk_runs=0, progress="off")
    with pytest.raises(InputError, match="dt_s"):
        spec.replace(dt_s=3e-4)
    with pytest.raises(InputError, match="--store"):
        ResultStore("/nonexistent-folder/x.sqlite")
    with pytest.raises(InputError, match="--threads"):
        LocalExecutor(0)


@pytest.mark.parametrize("args,flag", [
    (["--robot", "r2", "--T", "1.7", "--executor", "spark"], "--executor"),
    (["--robot", "r2", "--T", "1.7", "--store", "/nonexistent-folder/a.sqlite"], "--store"),
    (["--list"], "--list"),
    (["--robot", "r2"], "--T"),
])
def test_cli_errors_are_one_line_with_exit_status_2(args, flag):
    p = subprocess.run([sys.executable, "-m", "feasibility.campaign", *args], env=_env(), capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 2
    err = [ln for ln in p.stderr.splitlines() if not ln.startswith("[feasibility]")]
    assert len(err) == 1 and err[0].startswith(f"error: {flag}") and "Traceback" not in p.stderr
