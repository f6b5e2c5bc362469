"""Figures of the feasibility report (the only module of ``feasibility`` that imports matplotlib).

Each function takes plain arrays, draws on a given or new axes and returns the
figure, so the maths stays in the computing modules.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["plot_radius_vs_T", "plot_authority_vs_T", "plot_viable_region_2d", "save"]


def _axes(ax: plt.Axes | None) -> tuple[plt.Figure, plt.Axes]:
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 4))
        return fig, ax
    return ax.figure, ax


def plot_radius_vs_T(
    T_s: Sequence[float],
    radius_deg: Sequence[float],
    *,
    label: str = "toolkit",
    paper_T_s: Sequence[float] = (),
    paper_radius_deg: Sequence[float] = (),
    extra: dict[str, tuple[Sequence[float], Sequence[float]]] | None = None,
    title: str = "",
    ax: plt.Axes | None = None,
) -> plt.Figure:
    """Viable radius :math:`\\max\\|q(t_0) - q^*\\|` [deg] against the prescribed time T [s].

    Parameters
    ----------
    T_s, radius_deg
        The toolkit's curve.
    label
        Legend label of that curve.
    paper_T_s, paper_radius_deg
        The paper's printed points (Table II), drawn as markers.
    extra
        Further curves by label, each ``(T_s, radius_deg)``.
    title
        Axes title.
    ax
        Axes to draw on (a new figure when ``None``).
    """
    fig, ax = _axes(ax)
    ax.plot(T_s, radius_deg, lw=2, label=label)
    for name, (tt, rr) in (extra or {}).items():
        ax.plot(tt, rr, lw=1.2, ls="--", label=name)
    if len(paper_T_s):
        ax.plot(paper_T_s, paper_radius_deg, "ko", ms=6, label="paper, Table II")
    ax.set_xlabel("prescribed time T [s]")
    ax.set_ylabel("viable radius ‖q(t0) − q*‖ [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_authority_vs_T(
    T_s: Sequence[float],
    u_min_Nm: Sequence[float],
    d_bar_Nm: Sequence[float],
    u_star_Nm: float,
    *,
    paper_T_s: Sequence[float] = (),
    paper_u_min_Nm: Sequence[float] = (),
    paper_d_bar_Nm: Sequence[float] = (),
    title: str = "",
    ax: plt.Axes | None = None,
) -> plt.Figure:
    """Minimum control authority :math:`u_{\\min}` and largest disturbance :math:`\\bar d` [N m] against T [s].

    Parameters
    ----------
    T_s, u_min_Nm, d_bar_Nm
        The toolkit's curves.
    u_star_Nm
        The available authority :math:`u^*`, drawn as a horizontal line.
    paper_T_s, paper_u_min_Nm, paper_d_bar_Nm
        The paper's printed points.
    title
        Axes title.
    ax
        Axes to draw on.
    """
    fig, ax = _axes(ax)
    ax.plot(T_s, u_min_Nm, lw=2, color="C0", label="u_min (toolkit)")
    ax.plot(T_s, d_bar_Nm, lw=2, color="C1", label="d̄ (toolkit)")
    ax.axhline(u_star_Nm, color="0.4", ls=":", label=f"u* = {u_star_Nm:.1f} N m")
    if len(paper_T_s):
        ax.plot(paper_T_s, paper_u_min_Nm, "o", color="C0", mfc="none", ms=7, label="u_min (paper)")
        ax.plot(paper_T_s, paper_d_bar_Nm, "s", color="C1", mfc="none", ms=7, label="d̄ (paper)")
    ax.set_xlabel("prescribed time T [s]")
    ax.set_ylabel("torque [N m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_viable_region_2d(
    q1_deg: np.ndarray,
    q2_deg: np.ndarray,
    regions: dict[str, np.ndarray],
    *,
    box_deg: tuple[Sequence[float], Sequence[float]],
    q_star_deg: Sequence[float] = (0.0, 0.0),
    circles_deg: dict[str, float] | None = None,
    title: str = "",
    ax: plt.Axes | None = None,
) -> plt.Figure:
    """Viable regions of a 2-DOF robot in joint space (q̇(t0) = 0), one outline per prescribed time.

    Parameters
    ----------
    q1_deg, q2_deg
        Grid axes [deg].
    regions
        Label -> boolean array of shape ``(len(q2_deg), len(q1_deg))``: membership of each grid point.
    box_deg
        Position box ``(lower, upper)`` [deg].
    q_star_deg
        Reference point [deg].
    circles_deg
        Circles to draw by label (e.g. the paper's radii), radius [deg].
    title
        Axes title.
    ax
        Axes to draw on.
    """
    fig, ax = _axes(ax)
    for i, (name, inside) in enumerate(regions.items()):
        color = f"C{i}"
        ax.contourf(q1_deg, q2_deg, inside.astype(float), levels=[0.5, 1.5], colors=[color], alpha=0.15)
        ax.contour(q1_deg, q2_deg, inside.astype(float), levels=[0.5], colors=[color])
        ax.plot([], [], color=color, lw=6, alpha=0.4, label=name)
    lo, hi = box_deg
    ax.add_patch(plt.Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False, ls="--", color="0.3"))
    phi = np.linspace(0, 2 * np.pi, 361)
    for i, (name, r) in enumerate((circles_deg or {}).items()):
        ax.plot(q_star_deg[0] + r * np.cos(phi), q_star_deg[1] + r * np.sin(phi), color="k", ls=":",
                lw=1 + 0.5 * i, label=name)
    ax.plot(*q_star_deg, "k+", ms=10, label="q*")
    ax.set_xlabel("q1 [deg]")
    ax.set_ylabel("q2 [deg]")
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def save(fig: plt.Figure, path: str | Path) -> Path:
    """Save a figure as PNG (150 dpi) and close it.

    Parameters
    ----------
    fig
        The figure.
    path
        Output file; its folder is created if missing.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path
