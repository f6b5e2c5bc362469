"""The paper's printed numbers, as data, each with the table or section it comes from.

Kashyap, Jagtap, Keshavan, "Tracking Control of Euler-Lagrangian Systems
with Prescribed State, Input, and Temporal Constraints". Values are copied
as printed (degrees stay degrees here; this module is a report edge). Each
:class:`PaperNumber` knows how many decimals the paper printed, so that a
computed value can be compared within the printed rounding: half a unit of
the last printed digit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "PaperNumber",
    "Table2PaperRow",
    "Table2Paper",
    "TABLE2",
    "TBG_CONSTANTS",
    "GainExample",
    "ULTIMATE_BOUND_EXAMPLES",
    "GAINS",
]


@dataclass(frozen=True)
class PaperNumber:
    """One printed number.

    Attributes
    ----------
    text
        The number as printed (e.g. ``"67.5"``).
    unit
        Its unit as printed (``"deg"``, ``"N m"``, ``"rad/s"``, ``"s"``, ``""``).
    where
        Table, row/column or section and equation label.
    """

    text: str
    unit: str
    where: str

    @property
    def value(self) -> float:
        """The printed value."""
        return float(self.text)

    @property
    def decimals(self) -> int:
        """Number of decimals printed."""
        return len(self.text.split(".")[1]) if "." in self.text else 0

    @property
    def tolerance(self) -> float:
        """Half a unit of the last printed digit."""
        return 0.5 * 10.0 ** (-self.decimals)

    def matches(self, computed: float) -> bool:
        """Whether ``computed`` rounds to the printed value (within half a unit of the last digit, plus 1e-9 relative slack for floating point).

        Parameters
        ----------
        computed
            The computed value, in the printed unit.
        """
        return math.isfinite(computed) and abs(computed - self.value) <= self.tolerance * (1 + 1e-9)


@dataclass(frozen=True)
class Table2PaperRow:
    """One column of Table II (one prescribed time).

    Attributes
    ----------
    T_s
        Prescribed time [s].
    d_bar_Nm
        :math:`\\bar d` [N m].
    radius_deg
        Radius :math:`\\lVert q(t_0) - q^*\\rVert` [deg].
    u_min_Nm
        :math:`u_{\\min}` [N m].
    """

    T_s: PaperNumber
    radius_deg: PaperNumber
    u_min_Nm: PaperNumber
    d_bar_Nm: PaperNumber


@dataclass(frozen=True)
class Table2Paper:
    """Table II (``tab:ptcuel_feasible_metrics``) for one robot.

    Attributes
    ----------
    robot
        Built-in robot name.
    u_star_Nm, nu_plus_rad_s
        The header values :math:`u^*` and :math:`\\nu_q^+`.
    rows
        The three prescribed times.
    box_name
        The box behind the header values (Section V-D's comparison box).
    setting
        The table's setting as printed in its caption and Section V-A.
    """

    robot: str
    u_star_Nm: PaperNumber
    nu_plus_rad_s: PaperNumber
    rows: tuple[Table2PaperRow, ...]
    box_name: str = "paper-comparison"
    setting: str = "qdot(0) = 0, q* = origin (caption of Table II; Section V-A)"


def _row(robot: str, col: int, T: str, r: str, u: str, d: str) -> Table2PaperRow:
    where = f"Table II (tab:ptcuel_feasible_metrics), {robot}, column {col}"
    return Table2PaperRow(
        T_s=PaperNumber(T, "s", where + ", T"),
        radius_deg=PaperNumber(r, "deg", where + ", ||q(t0) - q*||"),
        u_min_Nm=PaperNumber(u, "N m", where + ", u_min"),
        d_bar_Nm=PaperNumber(d, "N m", where + ", d_bar"),
    )


TABLE2: dict[str, Table2Paper] = {
    "r2": Table2Paper(
        robot="r2",
        u_star_Nm=PaperNumber("35.4", "N m", "Table II, R2 header, u*"),
        nu_plus_rad_s=PaperNumber("1.4810", "rad/s", "Table II, R2 header, nu_q^+"),
        rows=(
            _row("R2", 1, "1.7", "30", "13.3", "20.0"),
            _row("R2", 2, "2.7", "75", "18.6", "15.7"),
            _row("R2", 3, "3.2", "105", "21.3", "8.5"),
        ),
    ),
    "iiwa14": Table2Paper(
        robot="iiwa14",
        u_star_Nm=PaperNumber("227.6", "N m", "Table II, IIWA 14 header, u*"),
        nu_plus_rad_s=PaperNumber("2.7706", "rad/s", "Table II, IIWA 14 header, nu_q^+"),
        rows=(
            _row("IIWA 14", 1, "2.5", "30", "78.2", "140.8"),
            _row("IIWA 14", 2, "3.7", "67.5", "94.2", "108.9"),
            _row("IIWA 14", 3, "5.0", "120", "109.8", "94.7"),
        ),
    ),
}

#: The printed TBG constants (Section II-C, after eq. ``ptcuel_tbg_bounds``), as strings of their exact forms.
TBG_CONSTANTS: dict[str, str] = {
    "k1": "2",
    "k2": "15/8",
    "k3": "10*sqrt(3)/3",
    "k4": "(152*sqrt(19) + 224)/225",
}


@dataclass(frozen=True)
class GainExample:
    """Controller gains printed for one study.

    Attributes
    ----------
    robot
        Built-in robot name.
    Kp
        Diagonal of :math:`K_p` [1/s].
    varpi
        :math:`\\varpi`.
    varrho
        :math:`\\varrho`.
    where
        Section of the paper.
    printed_bound_deg
        The printed :math:`\\varpi/K_{p_{\\min}}` in degrees, if the paper prints one.
    """

    robot: str
    Kp: tuple[float, ...]
    varpi: float
    varrho: float
    where: str
    printed_bound_deg: PaperNumber | None = None


GAINS: dict[str, GainExample] = {
    "iiwa14-tracking": GainExample(
        "iiwa14", (1600, 8000, 2200, 4000, 800, 1200, 128), 25.0, 10.5,
        "Section V-B (numerical simulations, tricuspid path), also Section V-D",
        PaperNumber("11.2", "deg", "Section V-B, text after Table IV: varpi/Kp_min = 11.2 deg for the IIWA 14"),
    ),
    "ur5e-tracking": GainExample(
        "ur5e", (400, 3600, 2400, 400, 400, 1200), 5.0, 4.5,
        "Section V-B (numerical simulations, tricuspid path)",
        PaperNumber("0.7", "deg", "Section V-B, text after Table IV: varpi/Kp_min = 0.7 deg for the UR5e"),
    ),
    "r2-comparison": GainExample("r2", (2400, 1000), 2.0, 8.0, "Section V-D (comparison study)"),
    "fr3-experiment": GainExample("fr3", (340, 324, 128, 224, 196, 64, 64), 25.0, 10.5, "Section V-C (experiment)"),
}

#: The two printed ultimate bounds :math:`\varpi/K_{p_{\min}}` (Section V-B).
ULTIMATE_BOUND_EXAMPLES = (GAINS["iiwa14-tracking"], GAINS["ur5e-tracking"])
