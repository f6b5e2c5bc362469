"""Regenerate reports/verification/: every set of each robot and time, with and without disturbance.

Usage (from the repository root)::

    nice -n 10 python reports/verification/regenerate.py r2 [--samples 200 --inside 20 --falsify 40 ...]
    nice -n 10 python reports/verification/regenerate.py iiwa14 --samples 50 --inside 10 --falsify 20 ...

Each run is one ``python -m feasibility.verify`` command line (printed and
stored in ``runs.json`` with its wall time and exit status); the outputs go to
``ROBOT-T<T>/<set>[-dbar]/``. ``table.md`` is written from the results.
``--store PATH`` is passed to every command (with ``--executor`` and
``--workers``): a regeneration stopped midway and started again reads every
batch it had finished from the store.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
TIMES = {"r2": (1.7, 2.7, 3.2), "iiwa14": (2.5, 3.7, 5.0)}
SETS = ("formula", "sound", "paper", "validated")


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("robot", choices=sorted(TIMES))
    p.add_argument("--samples", type=int, default=200)
    p.add_argument("--inside", type=int, default=20)
    p.add_argument("--falsify", type=int, default=40)
    p.add_argument("--fresh-samples", type=int, default=200)
    p.add_argument("--tol-deg", type=float, default=0.5)
    p.add_argument("--margin", type=float, default=2.0)
    p.add_argument("--times", type=float, nargs="+")
    p.add_argument("--sets", nargs="+", default=list(SETS))
    p.add_argument("--disturbances", nargs="+", default=["none", "dbar"])
    p.add_argument("--store", help="SQLite result store shared by every command (resumes a stopped regeneration)")
    p.add_argument("--executor", default="local", help="local (default) or dask")
    p.add_argument("--workers", type=int, default=2, help="workers of a local dask cluster")
    a = p.parse_args()
    log_path = HERE / f"runs-{a.robot}.json"
    log = json.loads(log_path.read_text()) if log_path.exists() else []
    for T in a.times or TIMES[a.robot]:
        for s in a.sets:
            for dist in a.disturbances:
                out = HERE / f"{a.robot}-T{T:g}" / (s + ("" if dist == "none" else "-dbar"))
                cmd = ["python", "-m", "feasibility.verify", "--robot", a.robot, "--T", f"{T:g}", "--set", s,
                       "--disturbance", dist, "--samples", str(a.samples), "--seed", "0", "--margin", f"{a.margin:g}",
                       "--out", str(out.relative_to(HERE.parent.parent))]
                if s == "validated":
                    cmd += ["--falsify", str(a.falsify), "--fresh-samples", str(a.fresh_samples),
                            "--tol-deg", f"{a.tol_deg:g}"]
                else:
                    cmd += ["--inside", str(a.inside), "--falsify", str(a.falsify)]
                if a.store:
                    cmd += ["--store", a.store]
                if a.executor != "local":
                    cmd += ["--executor", a.executor, "--workers", str(a.workers)]
                print(" ".join(cmd), flush=True)
                t0 = time.perf_counter()
                proc = subprocess.run([sys.executable, *cmd[1:]], capture_output=True, text=True,
                                      cwd=HERE.parent.parent)
                wall = time.perf_counter() - t0
                if proc.returncode == 2:
                    print(proc.stderr, file=sys.stderr)
                log = [r for r in log if r["out"] != str(out.relative_to(HERE))]
                log.append({"command": " ".join(cmd), "out": str(out.relative_to(HERE)), "exit_status": proc.returncode,
                            "wall_s": round(wall, 1)})
                log_path.write_text(json.dumps(log, indent=1))
                print(f"  exit {proc.returncode}, {wall:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
