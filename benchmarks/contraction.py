"""The contraction of the trigonometric forms, grouped by the variables each output depends on, against all at once.

``python benchmarks/contraction.py [--robots iiwa14,ur5e,fr3] [--boxes 512] [--order 4] [--repeat 3]``

For each robot, the exact trigonometric forms the certified bounds use
(:math:`M`, its Christoffel symbols :math:`\\Gamma` and :math:`G`, over the
joints of the paper's box each depends on) are contracted to their derivatives
of order up to ``--order`` at the same seeded box centres, once with the
outputs in their groups (:meth:`feasibility.interval.TrigPolynomial._groups`,
the default) and once with every output over every variable
(``TrigPolynomial.group_outputs = False``), alternating, ``--repeat`` times;
the best time of each is kept (a form of fewer than
``TrigPolynomial.group_min_size`` coefficients is contracted all at once
either way). It prints both, their ratio (all at once over
grouped: above 1 the grouping is faster) and the largest difference between
the two results against the largest value (float rounding only; the
left-out coefficients sum to at most ``GROUP_DROP_REL`` of an output's).
Wall-clock numbers: the machine's load changes them; the ratio is measured
within one run.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from feasibility.certified import CertifySettings, _Builder
from feasibility.dynamics import Dynamics
from feasibility.interval import TrigPolynomial
from feasibility.paper.boxes import box_for
from feasibility.robot import Robot


def forms(name: str) -> list[tuple[str, TrigPolynomial]]:
    """The trigonometric forms of M, Γ and G of a built-in robot over its paper box."""
    robot = Robot.from_name(name)
    dyn = Dynamics.load(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the paper's FR3 box is wider than the URDF's limits
        build = _Builder(dyn, box_for(robot), None, CertifySettings(), lambda msg: None)
        tpM = build.mass_form()
        tpC, _ = build._christoffel_form(tpM)
        tpG = build.gravity().quantity.model.tp  # the built-in arms' G has a trigonometric form
    return [("M", tpM), ("Gamma", tpC), ("G", tpG)]


def time_contraction(tp: TrigPolynomial, centres: np.ndarray, order: int, grouped: bool) -> tuple[float, dict]:
    tp.group_outputs = grouped  # on this form only
    try:
        start = time.perf_counter()
        out = tp._contract(centres, order)
        return time.perf_counter() - start, out
    finally:
        del tp.group_outputs


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="iiwa14,ur5e,fr3")
    parser.add_argument("--boxes", type=int, default=512)
    parser.add_argument("--order", type=int, default=4)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    if args.boxes < 1 or args.order < 0 or args.repeat < 1:
        parser.error("--boxes and --repeat must be at least 1, --order at least 0")
    print(f"{'robot':8s} {'form':6s} {'outputs':>7s} {'vars':>4s} {'groups':>6s} "
          f"{'all at once [s]':>15s} {'grouped [s]':>11s} {'ratio':>6s} {'max diff / max':>14s}")
    for name in args.robots.split(","):
        for label, tp in forms(name):
            rng = np.random.default_rng(2026)
            centres = rng.uniform(-2.0, 2.0, (args.boxes, tp.d))
            best = {True: np.inf, False: np.inf}
            results = {}
            for _ in range(args.repeat):
                for grouped in (False, True):
                    t, results[grouped] = time_contraction(tp, centres, args.order, grouped)
                    best[grouped] = min(best[grouped], t)
            diff = max(float(np.max(np.abs(results[True][b] - results[False][b]))) for b in results[False])
            scale = max(float(np.max(np.abs(results[False][b]))) for b in results[False])
            print(f"{name:8s} {label:6s} {tp.m:7d} {tp.d:4d} {len(tp._groups()):6d} "
                  f"{best[False]:15.3f} {best[True]:11.3f} {best[False] / best[True]:6.2f} {diff / scale:14.1e}",
                  flush=True)


if __name__ == "__main__":
    main()
