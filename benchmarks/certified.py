"""Gap against time of the certified enclosures (feasibility.certified), methods side by side.

``python benchmarks/certified.py [--robots iiwa14,ur5e,fr3] [--budget-s 120] [--bounds G_max,M_max,C_max,M_min]
[--methods second-order,first-order] [--processes 1,2]``

For each robot and each of Ḡ, M̄, C̄ and M_ (or those of ``--bounds``) it runs
the branch and bound of every method in turn (``second-order``: the default
settings; ``second-order-centred``: the same without the Loewner bound of
the pure second-order terms of M, on M̄ and M_; ``second-order-unfolding``:
the same without the sextic form of C̄, on C̄ only; ``second-order-third``:
the same with only the third-order terms bounded at the box centres, the
fourth-order remainder from the coefficient moments, on M̄, M_ and C̄;
``second-order-whole-box``: the same without the symmetries of the dynamics
(:mod:`feasibility.symmetry`), the whole box searched;
``first-order``: the earlier method), each at every process count of ``--processes``, in this
process, each with its own time budget (set-up included) and the target gap of
:data:`feasibility.certified.TARGET_GAPS` (1% for Ḡ and M̄, 5% for C̄, a
proven lower end of M_ at least half the attained value), seeded with the
attained configurations of :func:`feasibility.bounds.compute_bounds`. It
prints the relative gap reached at a few times, the final enclosure, the
boxes bounded, and when the target was reached. Wall-clock numbers: the
machine's load changes them, and the methods of one robot are measured under
the same load.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import sys
import time
import warnings

import numpy as np

from feasibility.bounds import compute_bounds
from feasibility.certified import TARGET_GAPS, CertifySettings, certify_bounds
from feasibility.dynamics import Dynamics
from feasibility.paper.boxes import box_for
from feasibility.robot import Robot

#: Times of the table's columns [s]; those past the longest budget are left out
CHECKPOINTS_S = (3, 10, 30, 60, 120, 300, 600, 1200, 3600)
QUANTITIES = ("G_max", "M_max", "C_max", "M_min")
#: Settings of each method name
METHODS = {
    "second-order": CertifySettings(),
    "second-order-centred": CertifySettings(loewner=()),
    "second-order-unfolding": CertifySettings(sextic=False),
    "second-order-third": CertifySettings(fourth_order=()),
    "second-order-whole-box": CertifySettings(symmetries=False),
    "first-order": CertifySettings(model="first-order", sextic=False),
}
#: Bounds on which a method differs from ``second-order`` (it is run only on those)
ONLY_ON = {"second-order-centred": ("M_max", "M_min"), "second-order-unfolding": ("C_max",),
           "second-order-third": ("M_max", "M_min", "C_max")}


def gap_at(history: tuple[tuple[float, float], ...], t: float) -> float | None:
    """Relative gap reached by time ``t`` [s] of the search (None before the first record)."""
    best = None
    for ts, gap in history:
        if ts <= t:
            best = gap
    return best


def checkpoints(budget_s: float) -> tuple[float, ...]:
    """The columns of :data:`CHECKPOINTS_S` within a budget [s] (at least the first)."""
    return tuple(t for t in CHECKPOINTS_S if t <= budget_s) or CHECKPOINTS_S[:1]


def run_robot(name: str, budget_s: float, methods: list[str], witnesses_on: bool,
              quantities: tuple[str, ...] = QUANTITIES, processes: tuple[int, ...] = (1,)) -> list[tuple]:
    """Rows ``(robot, bound, method, gaps at checkpoints, final gap, enclosure, time, converged)``."""
    robot = Robot.from_name(name)
    dyn = Dynamics.load(robot)
    box = box_for(robot)  # the paper's box for the paper's robots
    print(f"robot {robot.name}, box {box.name!r}: theta in "
          f"[{np.degrees(box.theta_min).round(1).tolist()}, {np.degrees(box.theta_max).round(1).tolist()}] deg",
          flush=True)
    witnesses = None
    if witnesses_on:
        start = time.perf_counter()
        witnesses = compute_bounds(dyn, box)
        print(f"compute_bounds (sampling + IPOPT) in {time.perf_counter() - start:.1f} s: "
              + ", ".join(f"{k} = {v:.6g}" for k, v in witnesses.values().items()), flush=True)
    rows = []
    for quantity in quantities:
        for method, procs in itertools.product(methods, processes):
            if quantity not in ONLY_ON.get(method, (quantity,)):
                continue
            settings = dataclasses.replace(METHODS[method], processes=procs)
            label = method if processes == (1,) else f"{method} x{procs}"
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                res = certify_bounds(dyn, box, witnesses, budget_s=budget_s, rel_gap=TARGET_GAPS,
                                     names=(quantity,), settings=settings)
            b = res[quantity]
            # the search history starts after the set-up: shift it to the bound's wall time
            setup = b.time_s - (b.history[-1][0] if b.history else 0.0)
            hist = tuple((t + setup, g) for t, g in b.history)
            gaps = [gap_at(hist, t) if t <= b.time_s + 1e-9 else None for t in checkpoints(budget_s)]
            rows.append((robot.name, quantity, label, gaps, b.gap, b.enclosure, b.time_s, b.converged, b.boxes))
            print(f"  {quantity} {label}: enclosure [{b.enclosure[0]:.6g}, {b.enclosure[1]:.6g}], gap {b.gap:.3g}, "
                  f"{b.boxes} boxes, {b.time_s:.1f} s (set-up {setup:.1f} s), target {TARGET_GAPS[quantity]:g} "
                  f"{'reached' if b.converged else 'not reached'}", flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="iiwa14,ur5e,fr3")
    parser.add_argument("--budget-s", type=float, default=120.0, help="budget of each bound and method [s]")
    parser.add_argument("--methods", default="second-order,first-order",
                        help=f"comma-separated, of {', '.join(METHODS)}")
    parser.add_argument("--bounds", default=",".join(QUANTITIES), help="comma-separated, of " + ", ".join(QUANTITIES))
    parser.add_argument("--no-witnesses", action="store_true", help="skip compute_bounds")
    parser.add_argument("--processes", default="1",
                        help="comma-separated process counts; each method runs at each (CertifySettings.processes)")
    args = parser.parse_args(argv)
    try:
        processes = tuple(int(p) for p in args.processes.split(","))
    except ValueError:
        parser.error(f"--processes: {args.processes!r} is not a comma-separated list of whole numbers")
    if min(processes) < 1:
        parser.error(f"--processes: {args.processes!r}: give counts of at least 1")
    methods = args.methods.split(",")
    bounds = tuple(args.bounds.split(","))
    for m in methods:
        if m not in METHODS:
            parser.error(f"--methods: {m!r} is not one of {', '.join(METHODS)}")
    for b in bounds:
        if b not in QUANTITIES:
            parser.error(f"--bounds: {b!r} is not one of {', '.join(QUANTITIES)}")
    rows = []
    for name in args.robots.split(","):
        rows += run_robot(name, args.budget_s, methods, not args.no_witnesses, bounds, processes)
    print()
    head = "".join(f"{f'{t:g} s':>10s}" for t in checkpoints(args.budget_s))
    print(f"{'robot':8s} {'bound':6s} {'method':26s}{head}{'final':>10s}  time [s]    boxes  enclosure")
    for robot, quantity, method, gaps, gap, enc, t, conv, boxes in rows:
        cells = "".join(f"{'-' if g is None else f'{g:.2e}':>10s}" for g in gaps)
        mark = "*" if conv else " "
        print(f"{robot:8s} {quantity:6s} {method:26s}{cells}{gap:>9.2e}{mark}  {t:8.1f} {boxes:8d}  "
              f"[{enc[0]:.6g}, {enc[1]:.6g}]")
    print("* target gap reached (search stopped); '-' the search had ended before that time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
