"""How large a box the one-box bound of M_ can prove, robot by robot and method by method.

``python benchmarks/box_radius.py [--robots fr3] [--radii 0.05,0.1,0.2,0.3] [--boxes 20] [--fraction 0.5]
[--seed 1]``

For each robot (the paper's box for the paper's robots) and each radius it
draws ``--boxes`` seeded box centres in the searched coordinates of
:math:`\\underline M` (:mod:`feasibility.certified`), gives every box that
half-width in every coordinate, and bounds :math:`-\\lambda_{\\min}(M)` on it
once, without branching, with the default settings (``loewner``: the pure
second-order terms in the Loewner order) and without the Loewner bound
(``centred``). It prints the median bound, the float value at the centres, and
the share of boxes on which the bound proves :math:`\\lambda_{\\min}` at least
``--fraction`` times the smallest value found at the centres: a search whose
boxes must be that small to be set aside needs about
:math:`\\prod_i w_i / (2r)` of them, :math:`w_i` the widths of the box. The
bounds are rigorous; the shares are a property of the method on that robot.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings

import numpy as np

from feasibility.certified import CertifySettings, _Builder
from feasibility.dynamics import Dynamics
from feasibility.paper.boxes import box_for
from feasibility.robot import Robot

METHODS = {"loewner": CertifySettings(), "centred": CertifySettings(loewner=())}


def run_robot(name: str, radii: list[float], boxes: int, fraction: float, seed: int) -> list[tuple]:
    """Rows ``(robot, method, radius, median bound, median value, share proven, boxes needed)``."""
    robot = Robot.from_name(name)
    dyn = Dynamics.load(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the paper's box against the description's limits: reported elsewhere
        box = box_for(robot)
    rows = []
    for method, settings in METHODS.items():
        problem = _Builder(dyn, box, None, settings, lambda msg: None).eigen(False)
        quantity = problem.quantity
        rng = np.random.default_rng(seed)
        widths = problem.hi - problem.lo
        for r in radii:
            centres = problem.lo + widths * rng.random((boxes, quantity.d))
            radius = np.full((boxes, quantity.d), r)
            values = quantity.value(centres)  # -lambda_min at the centres
            target = fraction * float(np.max(values))  # -fraction * (smallest lambda_min found)
            ub, _ = quantity.upper(centres, radius, threshold=target)
            need = math.prod(max(1.0, w / (2.0 * r)) for w in widths)
            rows.append((robot.name, method, r, float(np.median(ub)), float(np.median(values)),
                         float(np.mean(ub <= target)), need))
            print(f"{robot.name} {method} r={r:g}: share {rows[-1][5]:.2f}", flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="fr3")
    parser.add_argument("--radii", default="0.05,0.1,0.2,0.3", help="comma-separated half-widths [rad]")
    parser.add_argument("--boxes", type=int, default=20, help="boxes per radius")
    parser.add_argument("--fraction", type=float, default=0.5, help="share of the smallest eigenvalue to prove")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    try:
        radii = [float(r) for r in args.radii.split(",")]
    except ValueError:
        parser.error(f"--radii: {args.radii!r} is not a comma-separated list of numbers")
    if min(radii) <= 0:
        parser.error(f"--radii: {args.radii!r}: give positive half-widths")
    if args.boxes < 1:
        parser.error(f"--boxes: {args.boxes}: give at least 1")
    if not 0 < args.fraction < 1:
        parser.error(f"--fraction: {args.fraction}: give a number between 0 and 1")
    rows = []
    for name in args.robots.split(","):
        rows += run_robot(name, radii, args.boxes, args.fraction, args.seed)
    print()
    print(f"{'robot':8s} {'method':8s} {'radius':>7s} {'median bound':>13s} {'median value':>13s} "
          f"{'proven':>7s} {'boxes of that size':>19s}")
    for robot, method, r, ub, val, share, need in rows:
        print(f"{robot:8s} {method:8s} {r:7.3g} {ub:13.3e} {val:13.3e} {share:7.2f} {need:19.3g}")
    print("bound, value: of -lambda_min(M) [kg m^2]; proven: share of boxes whose bound proves "
          f"lambda_min >= {args.fraction:g} x the smallest value at the centres")
    return 0


if __name__ == "__main__":
    sys.exit(main())
