"""Command line: a boundary-sample campaign of a viable set, on this machine or a dask cluster.

Usage::

    python -m feasibility.campaign --robot r2 --T 1.7 [--samples 200] [--inside 20] [--seed 0] [--margin 2]
                                   [--executor local|dask] [--scheduler ADDRESS] [--workers N]
                                   [--store runs.sqlite] [--chunk-runs 64] [--dt 0.0005]
                                   [--export runs.parquet] [--json] [--progress-every 10]
    python -m feasibility.campaign --store runs.sqlite --list

It builds :math:`\\mathcal S(T;u^*)` from the toolkit's bounds, samples
initial states on its boundary (and inside it), and simulates the set-point
loop from each as one campaign (:func:`feasibility.campaign.runner.run_campaign`).
With ``--store`` every finished chunk is recorded at once, and the same
command run again resumes; SIGINT or SIGTERM stops after saving what
finished (exit status 130 or 143). The printed summary counts the runs that
meet each claim of Theorem 2.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..cli import add_robot_arguments, dump_json, load_config, progress_printer, robot_and_box, run_cli
from ..errors import InputError

__all__ = ["main", "theorem2_counts", "add_executor_arguments", "executor_from_args", "campaigns_from_args"]


def add_executor_arguments(p: Any) -> None:
    """The flags that choose where runs go and where they are recorded (shared by the commands).

    ``--executor``, ``--scheduler``, ``--workers``, ``--threads``,
    ``--store``, ``--chunk-runs`` and ``--progress-every``.

    Parameters
    ----------
    p
        An :class:`argparse.ArgumentParser` or argument group.
    """
    p.add_argument("--executor", default="local", help="'local' (default: this machine's cores) or 'dask'")
    p.add_argument("--scheduler", help="dask scheduler address (tcp://host:8786); default a local cluster")
    p.add_argument("--workers", type=int, default=2, help="worker processes of the local dask cluster (default 2)")
    p.add_argument("--threads", type=int, help="threads of the local executor (default: all cores)")
    p.add_argument("--store", type=Path, help="SQLite result store; running again resumes (default: none)")
    p.add_argument("--chunk-runs", type=int, help="runs per chunk (default 64)")
    p.add_argument("--progress-every", type=float, default=10.0,
                   help="seconds between progress lines when there is no bar (default 10)")


def executor_from_args(args: argparse.Namespace) -> tuple[Any, Any]:
    """The executor and the store (``None`` without ``--store``) that :func:`add_executor_arguments`' flags name.

    Every flag is checked before anything starts (a bad store path fails
    before the long part).

    Parameters
    ----------
    args
        Parsed arguments.
    """
    from .executor import make_executor
    from .store import ResultStore

    if args.executor not in ("local", "dask"):
        raise InputError("--executor", args.executor, "use 'local' or 'dask'")
    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", args.workers, "must be a positive whole number of worker processes")
    if args.chunk_runs is not None and args.chunk_runs < 1:
        raise InputError("--chunk-runs", args.chunk_runs, "must be a positive whole number of runs")
    if not args.progress_every > 0:
        raise InputError("--progress-every", args.progress_every, "must be a positive number of seconds")
    store = ResultStore(args.store) if args.store is not None else None
    try:
        executor = make_executor(args.executor, scheduler=args.scheduler, workers=args.workers, threads=args.threads)
    except BaseException:
        if store is not None:
            store.close()
        raise
    return executor, store


def campaigns_from_args(args: argparse.Namespace, *, json_output: bool = False, quiet: bool = False) -> Any:
    """The :class:`~feasibility.verification.batches.Campaigns` that :func:`add_executor_arguments`' flags name.

    Use it as a context manager: leaving it closes the executor and the
    store (an in-memory one without ``--store``).

    Parameters
    ----------
    args
        Parsed arguments.
    json_output
        The command prints JSON (no bar; progress lines on standard error).
    quiet
        No progress at all.
    """
    from ..verification.batches import Campaigns

    executor, store = executor_from_args(args)
    return Campaigns(executor, store, chunk_runs=args.chunk_runs, json_output=json_output,
                     progress="off" if quiet else "auto", progress_every_s=args.progress_every)


def theorem2_counts(result: Any, epsilon: float) -> dict[str, int]:
    """Runs meeting each per-run claim of Theorem 2 (as :mod:`feasibility.verification` checks them).

    Parameters
    ----------
    result
        A :class:`~feasibility.campaign.runner.CampaignResult`.
    epsilon
        Theorem 2's :math:`\\epsilon` of the gains.
    """
    done = result.column("completed").astype(bool)
    conv = done & (result.column("max_norm_x") <= epsilon)
    pos = result.column("min_position_margin_rad") >= 0
    vel = result.column("min_velocity_margin_rad_s") >= 0
    return {"runs": int(done.size), "converged": int(conv.sum()), "position": int(pos.sum()),
            "velocity": int(vel.sum()), "barrier": int(done.sum()), "all": int((conv & pos & vel & done).sum())}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m feasibility.campaign", description=__doc__.split("\n\n")[0])
    add_robot_arguments(p)
    p.add_argument("--T", type=float, help="prescribed time [s]")
    p.add_argument("--samples", type=int, default=200, help="boundary samples (default 200)")
    p.add_argument("--inside", type=int, default=20, help="samples inside the set (default 20)")
    p.add_argument("--seed", type=int, default=0, help="seed of the samples and of the runs' random inputs")
    p.add_argument("--margin", type=float, default=2.0, help="simulated time after T [s] (default 2)")
    p.add_argument("--dt", type=float, help="RK4 step [s] (default: the simulator's rule, once for the campaign)")
    p.add_argument("--Kp", type=float, nargs="+", help="diagonal of Kp (default: the paper's gains of that robot)")
    p.add_argument("--varrho", type=float)
    p.add_argument("--varpi", type=float)
    x = p.add_argument_group("campaign")
    add_executor_arguments(x)
    x.add_argument("--export", type=Path, help="write this campaign's runs to a Parquet file")
    x.add_argument("--list", action="store_true", help="list the campaigns in --store and exit")
    p.add_argument("--json", action="store_true", help="print JSON")
    return p


def _list(store_path: Path | None, as_json: bool) -> int:
    from .store import ResultStore

    if store_path is None:
        raise InputError("--list", True, "needs --store PATH")
    if not store_path.is_file():
        raise InputError("--store", str(store_path), "file not found; give the path of an existing store")
    with ResultStore(store_path) as st:
        rows = st.campaigns()
    if as_json:
        print(dump_json(rows))
        return 0
    for r in rows:
        s = r["settings"]
        print(f"{r['key'][:16]}  {r['stored']}/{r['samples']} runs  seed {r['seed']}  {s.get('robot')}  "
              f"T = {s['gains']['T_s']} s  t_final = {s['t_final_s']} s  dt = {s['dt_s']} s  ({r['created_utc']})")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.verbose:
        import logging

        logging.getLogger("feasibility").setLevel(logging.INFO)
    if args.list:
        return _list(args.store, args.json)
    from ..paper.setting import run_gains
    from ..verification import build_viable_set
    from .runner import run_campaign
    from .spec import RunSpec
    from .worker import resolve_step

    for flag, value in (("--samples", args.samples), ("--inside", args.inside)):
        if value < 0:
            raise InputError(flag, value, "must be a non-negative number of samples")
    if args.samples + args.inside == 0:
        raise InputError("--samples", args.samples, "give at least one boundary or inside sample")
    if args.T is None or not args.T > 0:
        raise InputError("--T", args.T, "give the prescribed time in seconds (a positive number)")
    if not args.margin > 0:
        raise InputError("--margin", args.margin, "must be a positive time [s]")
    if args.seed < 0:
        raise InputError("--seed", args.seed, "must be a non-negative whole number")
    executor, store = executor_from_args(args)  # bad flags and a bad store path fail before the long part
    try:
        say = progress_printer(not args.json)
        config = load_config(args.config)
        robot, box = robot_and_box(args, config)
        overrides = {k: v for k, v in (("Kp", args.Kp), ("varrho", args.varrho), ("varpi", args.varpi)) if v is not None}
        gains = run_gains(robot, args.T, **overrides)
        say(f"bounds and viable set of {robot.name} at T = {args.T} s")
        vs = build_viable_set(robot, box, args.T)[0]
        pts = vs.boundary_points(args.samples, args.seed) if args.samples else None
        Q = [np.asarray(pts.q)] if pts is not None else []
        V = [np.asarray(pts.qdot)] if pts is not None else []
        if args.inside:
            ins = vs.sample(args.inside, args.seed + 1)
            Q.append(np.asarray(ins.q))
            V.append(np.asarray(ins.qdot))
        Q0, V0 = np.vstack(Q), np.vstack(V)
        t_final = args.T + args.margin
        spec = RunSpec.from_robot(robot, box, gains, t_final, args.dt if args.dt is not None else 1e-3,
                                  q_star=np.asarray(vs.q_star, float))
        if args.dt is None:
            spec = spec.replace(dt_s=resolve_step(spec, Q0, V0))
        say(f"campaign of {Q0.shape[0]} runs of {t_final:g} s at dt = {spec.dt_s:.4g} s on {executor.describe()}")
        res = run_campaign(spec, Q0, V0, seed=args.seed, executor=executor, store=store, chunk_runs=args.chunk_runs,
                           json_output=args.json, progress_every_s=args.progress_every)
        if args.export is not None and store is not None:
            store.to_parquet(args.export, res.key)
        elif args.export is not None:
            raise InputError("--export", str(args.export), "needs --store PATH (the runs are exported from it)")
    finally:
        executor.close()
        if store is not None:
            store.close()
    eps = gains.epsilon()
    out = res.to_dict()
    out["epsilon"] = eps
    out["theorem2_counts"] = theorem2_counts(res, eps)
    out["how"] = ("closed-loop simulation (fixed-step RK4) from boundary and inside samples: evidence with run "
                  "counts, not a proof")
    if args.json:
        print(dump_json(_finite(out)))
    else:
        c = out["theorem2_counts"]
        print(f"campaign {res.key[:16]}: {len(res.records)}/{res.size} runs stored "
              f"({res.computed} computed now, {res.reused} read from the store) in {res.wall_s:.1f} s")
        print(f"Theorem 2 (epsilon = {eps:.4g}): all claims {c['all']}/{c['runs']}, converged {c['converged']}, "
              f"position box {c['position']}, velocity box {c['velocity']}, no barrier stop {c['barrier']}")
        print(out["how"])
    if res.interrupted:
        print(f"interrupted by {res.interrupted}: {len(res.records)} of {res.size} runs saved"
              + (f" in {res.store}; run the same command again to resume" if store is not None else
                 " (no --store: nothing kept)"), file=sys.stderr)
        return 128 + int(getattr(signal, res.interrupted))
    return 0


def _finite(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_finite(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run_cli(main))
