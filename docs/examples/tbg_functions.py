"""The time-based generators h1, h2 and their derivatives.

Plots :math:`h_1, h_2` (eqs. ``ptcuel_tbg_h1``, ``ptcuel_tbg_h2``) and their
first and second derivatives for a prescribed time of 2 s, and prints the
constants :math:`k_1, \\dots, k_4` of eq. ``ptcuel_tbg_bounds`` next to the
suprema read off a dense grid of the plotted curves.

Run as ``python docs/examples/tbg_functions.py [OUTDIR]``; the figure is
written to ``OUTDIR/tbg_functions.png`` (default ``docs/_static/examples``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from feasibility import tbg  # noqa: E402

T_S = 2.0  # prescribed time [s]


def main(out_dir: Path) -> Path:
    t = np.linspace(0.0, 1.25 * T_S, 1001)
    rows = [
        ("h_1", tbg.h1, "h_2", tbg.h2, "", "s"),
        (r"\dot h_1", tbg.h1_dot, r"\dot h_2", tbg.h2_dot, "1/s", ""),
        (r"\ddot h_1", tbg.h1_ddot, r"\ddot h_2", tbg.h2_ddot, "1/s^2", "1/s"),
    ]
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.5), sharex=True)
    for ax, (n1, f1, n2, f2, u1, u2) in zip(axes, rows):
        ax.plot(t, f1(t, T_S), label=f"${n1}$" + (f" [{u1}]" if u1 else ""))
        ax.plot(t, f2(t, T_S), label=f"${n2}$" + (f" [{u2}]" if u2 else ""))
        ax.axvline(T_S, color="0.5", ls="--", lw=0.8)
        ax.axhline(0.0, color="0.8", lw=0.6)
        ax.legend(loc="upper right")
        ax.grid(alpha=0.3)
    axes[0].set_title(f"time-based generators, T = {T_S:g} s (dashed: t0 + T)")
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "tbg_functions.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)

    # The constants are suprema over s = t/T in [0, 1]; a dense grid gives
    # lower estimates that must agree with the derived values to grid accuracy.
    s = np.linspace(0.0, 1.0, 200001)
    grid = {
        "k1": np.max(np.abs(tbg.h2(s * T_S, T_S))) / T_S,
        "k2": np.max(np.abs(tbg.h1_dot(s * T_S, T_S))) * T_S,
        "k3": np.max(np.abs(tbg.h1_ddot(s * T_S, T_S))) * T_S**2,
        "k4": np.max(np.abs(tbg.h2_ddot(s * T_S, T_S))) * T_S,
    }
    derived = tbg.tbg_constants("derived")
    printed = tbg.tbg_constants("printed")
    print(f"{'':4s} {'grid sup':>10s} {'derived':>10s} {'printed':>10s}")
    for name, value in grid.items():
        print(f"{name:4s} {value:10.6f} {getattr(derived, name):10.6f} {getattr(printed, name):10.6f}")
    print(f"figure: {path.name}")
    return path


if __name__ == "__main__":
    default = Path(__file__).resolve().parents[1] / "_static" / "examples"
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else default)
