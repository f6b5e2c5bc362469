"""From a user's URDF to a viable set of initial conditions, checked by simulation.

The worked example of the user guide. Loads ``docs/examples/my_arm.urdf`` with
the box of ``docs/examples/my_arm.toml``, computes the bounds of its dynamics,
applies Theorem 1 at a few prescribed times, draws the slice
:math:`q_1 = 0,\\ \\dot q(t_0) = 0` of the viable set :math:`\\mathcal S(T;u^*)`
in the shoulder-elbow plane with the largest ball about :math:`q^* = 0` that
it contains, and finally simulates the paper's controller from states on the
boundary (and inside) of the set and checks Theorem 2's claims run by run.

Run as ``python docs/examples/worked_example.py [OUTDIR]``; the figure is
written to ``OUTDIR/worked_example.png`` (default ``docs/_static/examples``).
"""

from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from feasibility.bounds import BoundSettings, compute_bounds  # noqa: E402
from feasibility.box import ConstraintBox  # noqa: E402
from feasibility.conditions import SystemBounds, theorem1  # noqa: E402
from feasibility.dynamics import Dynamics  # noqa: E402
from feasibility.errors import InfeasibleError  # noqa: E402
from feasibility.robot import Robot  # noqa: E402
from feasibility.viable_set import ViableSet  # noqa: E402
from controllers import ABFController, ABFGains, FourierReference, Simulator  # noqa: E402

HERE = Path(__file__).resolve().parent
GRID = 101  # points per joint of the slice
VERIFY_T_S = (0.5, 4.0)  # prescribed times of the closed-loop check [s]
# Controller constants for this arm (a user's choice: the paper gives none for
# a new robot): Kp [1/s], varrho [N m], varpi [rad/s].
GAINS = dict(Kp=[100.0, 100.0, 100.0], varrho=5.0, varpi=2.0, gamma=1.0, alpha=0.4)


CONFIG = tomllib.loads((HERE / "my_arm.toml").read_text())
T_VALUES_S = tuple(CONFIG["report"]["T"])  # prescribed times [s], as python -m feasibility.report reads them


def load_robot_and_box() -> tuple[Robot, ConstraintBox]:
    """The robot and box that ``my_arm.toml`` describes (the same layering as ``--config``)."""
    config = CONFIG
    robot = Robot.from_urdf(HERE / "my_arm.urdf", gravity_m_s2=config["robot"]["gravity"])
    table = {k: v for k, v in config["box"].items() if k != "preset"}
    box = ConstraintBox.from_mapping(table, robot.n, base=robot.box(config["box"]["preset"]),
                                     joint_names=robot.joint_names)
    return robot, box


def main(out_dir: Path) -> Path:
    robot, box = load_robot_and_box()
    fmt = lambda a: "[" + ", ".join(f"{x:g}" for x in a) + "]"  # noqa: E731
    print(f"robot {robot.name}: joints {robot.joint_names}, damping {fmt(robot.damping)} N m s/rad")
    print(f"box {box.name!r}: |q| <= {fmt(box.theta_max)} rad, |qdot| <= {fmt(box.nu_max)} rad/s,")
    print(f"  |u| <= {fmt(box.u_max)} N m")

    bounds = compute_bounds(Dynamics.load(robot), box, BoundSettings(n_samples=2048, n_starts=8, seed=0))
    for name, value in bounds.values().items():
        print(f"  {name:6s} = {value:10.5g}   ({getattr(bounds, name).guarantee})")
    system = SystemBounds.from_bounds(bounds, source="sampled + local optimum (estimates)")

    print(f"{'T [s]':>6s} {'sigma [1/s]':>11s} {'eta [N m]':>9s} {'radius [deg]':>12s} {'limited by':>15s} "
          f"{'u_min [N m]':>11s} {'d_bar [N m]':>11s}")
    sets: dict[float, ViableSet] = {}
    for T in T_VALUES_S:
        try:
            result = theorem1(system, box, T, qdot0_zero=True)
            vs = ViableSet.build(system, box, T)
        except InfeasibleError as exc:
            print(f"{T:6.2f}  infeasible: {exc}")
            continue
        r = vs.radius()
        sets[T] = vs
        print(f"{T:6.2f} {result.sigma:11.4g} {result.eta:9.4g} {math.degrees(r.radius_rad):12.2f} "
              f"{r.limited_by:>15s} {result.u_min:11.4g} {result.d_bar:11.4g}")

    q2 = np.linspace(box.theta_min[1], box.theta_max[1], GRID)
    q3 = np.linspace(box.theta_min[2], box.theta_max[2], GRID)
    fig, ax = plt.subplots(figsize=(6.4, 5.4))
    colours = plt.cm.viridis(np.linspace(0.15, 0.85, max(len(sets), 1)))
    for colour, (T, vs) in zip(colours, sorted(sets.items(), reverse=True)):
        inside = np.array([[vs.contains(np.array([0.0, a, b]), np.zeros(3)).inside for a in q2] for b in q3])
        ax.contourf(np.degrees(q2), np.degrees(q3), inside.astype(float), levels=[0.5, 1.5], colors=[colour],
                    alpha=0.45)
        ax.contour(np.degrees(q2), np.degrees(q3), inside.astype(float), levels=[0.5], colors=[colour])
        r = math.degrees(vs.radius().radius_rad)
        ax.add_patch(plt.Circle((0, 0), r, fill=False, ls="--", color=colour))
        ax.plot([], [], color=colour, label=f"T = {T:g} s (ball radius {r:.1f} deg)")
    ax.set_xlim(np.degrees(box.theta_min[1]), np.degrees(box.theta_max[1]))
    ax.set_ylim(np.degrees(box.theta_min[2]), np.degrees(box.theta_max[2]))
    ax.set_aspect("equal")
    ax.set_xlabel("shoulder $q_2$ [deg]")
    ax.set_ylabel("elbow $q_3$ [deg]")
    ax.set_title(r"my_arm: $\mathcal{S}(T;u^*)$ at $q_1 = 0$, $\dot q(t_0) = 0$ (frame: position box)", fontsize=10)
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "worked_example.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    print(f"figure: {path.name}")
    verify(robot, box, system)
    return path


def verify(robot: Robot, box: ConstraintBox, system: SystemBounds, boundary: int = 8, inside: int = 4) -> None:
    """Simulate the controller from the boundary and the inside of S(T; u*) and check Theorem 2 per run."""
    dyn = Dynamics.load(robot)
    q_star = np.zeros(robot.n)
    print(f"closed-loop check: {boundary} boundary + {inside} inside states per T; Kp = {GAINS['Kp']} 1/s,")
    print(f"  varrho = {GAINS['varrho']} N m, varpi = {GAINS['varpi']} rad/s; runs passing each check, and the")
    print("  smallest margin to the position [rad] and velocity [rad/s] limits over all runs:")
    print(f"{'T [s]':>6s} {'runs':>5s} {'converged':>10s} {'position':>9s} {'velocity':>9s} {'barrier':>8s} "
          f"{'pos. margin':>12s} {'vel. margin':>12s}")
    for T in VERIFY_T_S:
        vs = ViableSet.build(system, box, T)
        edge, core = vs.boundary_points(boundary, seed=0), vs.sample(inside, seed=1)
        q0 = np.vstack([edge.q, core.q])
        v0 = np.vstack([edge.qdot, core.qdot])
        gains = ABFGains(T_s=T, name="my-arm", source="worked example", **GAINS)
        sim = Simulator(dyn, ABFController(gains, box, FourierReference.set_point(q_star, name="set-point")))
        batch = sim.run_batch(q0, v0, T + 2.0, threads=2)
        checks = {
            "converged": batch.completed & (batch.max_norm_x <= gains.epsilon()),
            "position": batch.min_position_margin_rad >= 0,
            "velocity": batch.min_velocity_margin_rad_s >= 0,
            "barrier": batch.completed,
        }
        counts = " ".join(f"{int(np.sum(v)):>{w}d}" for v, w in zip(checks.values(), (10, 9, 9, 8)))
        print(f"{T:6.2f} {batch.size:5d} {counts} {float(np.min(batch.min_position_margin_rad)):12.3g} "
              f"{float(np.min(batch.min_velocity_margin_rad_s)):12.3g}")


if __name__ == "__main__":
    default = HERE.parent / "_static" / "examples"
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else default)
