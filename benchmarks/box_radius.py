"""How large a box the one-box bound of a certified search can set aside, robot by robot and method by method.

``python benchmarks/box_radius.py [--robots fr3] [--bound M_min] [--radii 0.05,0.1,0.2,0.3] [--boxes 20]
[--seed 1]``

For each robot (the paper's box for the paper's robots) and each radius it
draws ``--boxes`` seeded boxes inside the box, in the searched coordinates of
the bound (``M_min``, ``M_max``, ``C_max`` or ``G_max`` of
:mod:`feasibility.certified`), each of that half-width in every coordinate (a
coordinate narrower than that is taken whole). It bounds the maximised
quantity (:math:`-\\lambda_{\\min}(M)` for ``M_min``) on each box once, as the
search would, without branching and without the symmetries: with the default
settings, and on ``M_min`` and ``M_max`` also without the Loewner bound of the
pure second-order terms (``centred``).

The reference value ``L`` is the attained value of
:func:`feasibility.bounds.compute_bounds` (local optimisation: a lower
estimate of the supremum), or the float value at a box centre where that is
larger. It prints the median bound and the share of boxes whose bound is at
most the set-aside threshold of the bound's target gap, :math:`L + g|L|` with
:math:`g` from :data:`feasibility.certified.TARGET_GAPS` (for ``M_min``: a proven
:math:`\\lambda_{\\min}` of half the attained value). A search whose boxes must be
that small to be set aside needs about :math:`\\prod_i w_i / (2r)` of them,
:math:`w_i` the widths of the box (the last column). A bound already below the
threshold is not sharpened further, so the medians there are looser than the
search can make them. The bounds are rigorous; the shares are a property of
the method on that robot. A :math:`\\overline C` searched over velocity
directions as well (few joints) is not covered.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings

import numpy as np

from feasibility.bounds import compute_bounds
from feasibility.certified import TARGET_GAPS, CertifySettings, _Builder
from feasibility.dynamics import Dynamics
from feasibility.paper.boxes import box_for
from feasibility.robot import Robot

METHODS = {"default": CertifySettings(symmetries=False), "centred": CertifySettings(symmetries=False, loewner=())}
BOUNDS = ("M_min", "M_max", "C_max", "G_max")


def run_robot(name: str, bound: str, radii: list[float], boxes: int, seed: int) -> list[tuple]:
    """Rows ``(robot, method, radius, median bound, reference value, share set aside, boxes of that size)``."""
    robot = Robot.from_name(name)
    dyn = Dynamics.load(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the paper's box against the description's limits: reported elsewhere
        box = box_for(robot)
    attained = getattr(compute_bounds(dyn, box), bound).value
    reference = -attained if bound == "M_min" else attained  # of the maximised quantity
    rows = []
    methods = list(METHODS) if bound in ("M_min", "M_max") else ["default"]
    for method in methods:
        problem = _Builder(dyn, box, None, METHODS[method], lambda msg: None).problem(bound)
        quantity = problem.quantity
        roots = quantity.roots(problem.lo, problem.hi)
        if len(roots) != 1 or quantity.d != problem.lo.size:
            print(f"{robot.name} {bound}: searched over velocity directions too ({quantity.method}); "
                  "not covered by this benchmark", flush=True)
            return rows
        rng = np.random.default_rng(seed)
        lo, hi = roots[0]
        widths = hi - lo
        for r in radii:
            # boxes inside the box: a coordinate narrower than 2r is taken whole
            radius = np.minimum(np.full((boxes, quantity.d), r), 0.5 * widths)
            centres = lo + radius + (widths - 2.0 * radius) * rng.random((boxes, quantity.d))
            values = quantity.value(centres)
            L = float(max(reference, np.max(values)))
            threshold = L + TARGET_GAPS[bound] * abs(L)
            ub, _ = quantity.upper(centres, radius, threshold, values)  # as the search calls it
            need = math.prod(max(1.0, w / (2.0 * r)) for w in widths)
            rows.append((robot.name, method, r, float(np.median(ub)), L, float(np.mean(ub <= threshold)), need))
            print(f"{robot.name} {bound} {method} r={r:g}: share {rows[-1][5]:.2f}", flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", default="fr3")
    parser.add_argument("--bound", default="M_min", choices=BOUNDS)
    parser.add_argument("--radii", default="0.05,0.1,0.2,0.3", help="comma-separated half-widths [rad]")
    parser.add_argument("--boxes", type=int, default=20, help="boxes per radius")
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
    rows = []
    for name in args.robots.split(","):
        rows += run_robot(name, args.bound, radii, args.boxes, args.seed)
    print()
    print(f"{'robot':8s} {'bound':6s} {'method':8s} {'radius':>7s} {'median bound':>13s} {'reference':>13s} "
          f"{'set aside':>9s} {'boxes of that size':>19s}")
    for robot, method, r, ub, L, share, need in rows:
        print(f"{robot:8s} {args.bound:6s} {method:8s} {r:7.3g} {ub:13.3e} {L:13.3e} {share:9.2f} {need:19.3g}")
    gap = TARGET_GAPS[args.bound]
    print(f"bound, reference: of the maximised quantity (-lambda_min(M) for M_min); set aside: share of boxes "
          f"whose bound is at most reference + {gap:g} |reference|")
    return 0


if __name__ == "__main__":
    sys.exit(main())
