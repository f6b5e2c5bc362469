"""Figures and the summary table of reports/verification/ (run after regenerate.py).

Usage (from the repository root)::

    nice -n 10 python reports/verification/figures.py [--points 61] [--no-maps] [--store maps.sqlite] [--executor dask]

Writes, from the committed ``result.json`` files:

* ``table.md``: per robot and T, the four sets' radii and pass counts with and without disturbance;
* ``ROBOT-radius_vs_T.png``: radius against T of the four sets (formula and sound on a grid of T);
* ``r2-T<T>/outcome_map.png`` and ``outcome_map.json``: the plane of initial offsets of R2 on a
  ``points x points`` grid, each point run (step-converged) and classed, with the four sets drawn over it
  and a star-shaped validated set from 72 directions in the plane; copies go to ``docs/_static/verification/``.
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
STATIC = ROOT / "docs" / "_static" / "verification"
TIMES = {"r2": (1.7, 2.7, 3.2), "iiwa14": (2.5, 3.7, 5.0)}
SETS = ("formula", "sound", "paper", "validated")


def _load(robot: str, T: float, s: str, dist: str) -> dict | None:
    p = HERE / f"{robot}-T{T:g}" / (s + ("" if dist == "none" else "-dbar")) / "result.json"
    return json.loads(p.read_text()) if p.exists() else None


def _cell(d: dict | None) -> str:
    if d is None:
        return "not run"
    if not d["samples"] and d.get("validated"):
        h = min(d["validated"]["bisection"], key=lambda x: x["radius_deg"])
        return (f"no radius passed (smallest tried {h['radius_deg']:.2g} deg: {h['passed']}/{h['passed'] + h['failed']}, "
                f"falsifier {h['falsification_worst_margin']:+.3g} ({h['falsification_failing_margin']}))")
    txt = f"{d['passed']}/{d['samples']}"
    c = d.get("certificate")
    if c is not None:
        p = c.get("failure_probability_bound")
        txt += f" fresh, p <= {p:.3g} at 1 - beta = {1 - c['beta']:g}" if p is not None else " fresh, no certificate"
    f = d.get("falsification") or {}
    if f.get("evals"):
        txt += f", falsifier {f['worst_margin']:+.3g}" + (f" ({f['failing_margin']})" if f.get("failing_margin") else "")
    return txt


def _d_bar(d: dict) -> str:
    v = (d.get("disturbance") or {}).get("d_bar_Nm")
    if v is None and d.get("validated"):
        v = min(d["validated"]["bisection"], key=lambda x: x["radius_deg"])["d_bar_Nm"]
    return "" if v is None else f"{v:.3g}"


def table_csv() -> str:
    """The same rows as :func:`table`, as CSV (the docs page includes it)."""
    rows = table().splitlines()[2:]
    out = ['"robot","T [s]","set","radius [deg]","passed, no disturbance","d_bar [N m]","passed, d_bar disturbance"']
    for r in rows:
        cells = [c.strip() for c in r.strip("|").split("|")]
        out.append(",".join('"' + c.replace('"', "'") + '"' for c in cells))
    return "\n".join(out)


def table() -> str:
    lines = ["| robot | T [s] | set | radius [deg] | passed, no disturbance | d_bar [N m] | passed, d_bar disturbance |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for robot, times in TIMES.items():
        for T in times:
            for s in SETS:
                d0, d1 = _load(robot, T, s, "none"), _load(robot, T, s, "dbar")
                if d0 is None and d1 is None:
                    continue
                r0 = (d0 or d1)["set"]["radius_deg"]
                r1 = d1["set"]["radius_deg"] if d1 else None
                rad = f"{r0:.1f}" + ("" if r1 is None or abs(r1 - r0) < 0.05 else f" ({r1:.1f} with d_bar)")
                db = "" if d1 is None else _d_bar(d1)
                lines.append(f"| {robot} | {T:g} | {s} | {rad} | {_cell(d0)} | {db} | {_cell(d1)} |")
    return "\n".join(lines)


def radius_curves(robot: str) -> None:
    from feasibility.paper import TABLE2
    from feasibility.paper.setting import paper_context
    from feasibility.verification.plots import plot_radius_vs_T

    from feasibility.viable_set import ViableSet

    Ts = np.linspace(min(TIMES[robot]) * 0.8, max(TIMES[robot]) * 1.1, 25)
    ctx = paper_context(robot, float(TIMES[robot][0]), margin_s=1.0)  # the bounds do not depend on T
    system, box = ctx.formula.bounds, ctx.box
    formula, sound = [], []
    for T in Ts:
        formula.append(math.degrees(ViableSet.build(system, box, float(T)).radius().radius_rad))
        sound.append(math.degrees(ViableSet.build(system, box, float(T), reference_speed=True).radius().radius_rad))
    curves = {"formula": (Ts, formula), "sound": (Ts, sound),
              "paper": ([r.T_s.value for r in TABLE2[robot].rows], [r.radius_deg.value for r in TABLE2[robot].rows])}
    for dist in ("none", "dbar"):
        pts = [(T, _load(robot, T, "validated", dist)) for T in TIMES[robot]]
        pts = [(T, d["set"]["radius_deg"]) for T, d in pts if d]
        if pts:
            curves["validated" if dist == "none" else "validated, d_bar"] = ([p[0] for p in pts], [p[1] for p in pts])
    fig = plot_radius_vs_T(curves, title=f"{robot}: radius of each set (validated: simulation, not proof)")
    fig.savefig(HERE / f"{robot}-radius_vs_T.png", dpi=110)
    STATIC.mkdir(parents=True, exist_ok=True)
    shutil.copy(HERE / f"{robot}-radius_vs_T.png", STATIC / f"{robot}-radius_vs_T.png")


def outcome_maps(points: int, compute: bool, campaigns=None) -> None:
    """Compute (``compute``: if missing) and draw the R2 outcome maps (their batches as ``campaigns`` if given)."""
    from feasibility.paper import TABLE2
    from feasibility.paper.setting import paper_context
    from feasibility.verification import star_radii
    from feasibility.verification.outcome_map import OutcomeMap, outcome_map
    from feasibility.verification.plots import plot_outcome_map

    for row in TABLE2["r2"].rows:
        T = row.T_s.value
        ctx = paper_context("r2", T, margin_s=2.0).with_campaigns(campaigns)
        out = HERE / f"r2-T{T:g}"
        out.mkdir(exist_ok=True)
        path = out / "outcome_map.json"
        phi = np.linspace(0, 2 * math.pi, 72, endpoint=False)
        D = np.stack([np.cos(phi), np.sin(phi)], axis=1)
        if not path.exists():
            if not compute:
                continue
            t0 = time.perf_counter()
            om = outcome_map(ctx, points=points, step_halvings=2)
            radii, star_runs = star_radii(ctx, D, tol_deg=0.5, step_halvings=2)
            d = om.to_dict()
            d["star"] = {"directions": D.tolist(), "radii_deg": np.degrees(radii).tolist(),
                         "closed_loop_runs": star_runs}
            d["wall_s_total"] = time.perf_counter() - t0
            path.write_text(json.dumps(d))
            print(f"r2 T = {T:g}: {om.counts}, {om.runs} + {star_runs} runs, {d['wall_s_total']:.0f} s", flush=True)
        d = json.loads(path.read_text())
        om = OutcomeMap.from_dict(d)
        radii = np.radians(d["star"]["radii_deg"])
        val = _load("r2", T, "validated", "none")
        sets = {"formula": ctx.initial_set("formula"), "sound": ctx.initial_set("sound"),
                "paper": ctx.initial_set("paper", math.radians(row.radius_deg.value)),
                "validated": None if val is None else ctx.initial_set("validated", math.radians(val["set"]["radius_deg"]))}
        fig = plot_outcome_map(om, sets, title=f"R2, T = {T:g} s: outcome of {om.runs} step-converged runs on a "
                                                f"{len(om.e1_rad)} x {len(om.e1_rad)} grid (q_dot0 = 0), no disturbance",
                               star=(np.array(d["star"]["directions"]), radii, "validated star (72 directions)"))
        fig.savefig(out / "outcome_map.png", dpi=110, bbox_inches="tight")
        STATIC.mkdir(parents=True, exist_ok=True)
        shutil.copy(out / "outcome_map.png", STATIC / f"r2-T{T:g}-outcome_map.png")


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--points", type=int, default=61)
    p.add_argument("--no-maps", action="store_true")
    p.add_argument("--maps-only", action="store_true", help="compute and draw the outcome maps only")
    p.add_argument("--no-curves", action="store_true")
    from feasibility.campaign.cli import add_executor_arguments, campaigns_from_args

    add_executor_arguments(p.add_argument_group("where the outcome maps' runs go"))
    a = p.parse_args()
    with campaigns_from_args(a) as campaigns:
        return _main(a, campaigns)


def _main(a: argparse.Namespace, campaigns) -> int:
    if a.maps_only:
        outcome_maps(a.points, compute=True, campaigns=campaigns)
        return 0
    (HERE / "table.md").write_text(table() + "\n")
    (HERE / "table.csv").write_text(table_csv() + "\n")
    if not a.no_curves:
        for robot in TIMES:
            radius_curves(robot)
    outcome_maps(a.points, compute=not a.no_maps, campaigns=campaigns)
    return 0


if __name__ == "__main__":
    sys.exit(main())
