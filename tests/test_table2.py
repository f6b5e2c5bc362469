"""Table II (tab:ptcuel_feasible_metrics) and the paper's other printed feasibility numbers.

Reference values: the paper's printed numbers (copied in ``feasibility.paper``
and restated here where a test depends on them), the closed-form R2 bounds of
``test_conditions.py``, and, for the IIWA 14, the bounds computed by
``feasibility.bounds`` (local optima, an input to the audit, not an expected
value). Every Table II number is asserted against the toolkit's own verdict:
a number called reproduced is within the printed rounding, one called not
reproduced is not, under any reading.
"""

from __future__ import annotations

import json
import math

import pytest
import sympy as sp
from test_conditions import G_MAX_TEXTBOOK, M_MAX, R2_BOUNDS, R2_BOUNDS_SCRIPT, R2_BOX

from feasibility import conditions as fc
from feasibility import paper, table2
from feasibility.box import paper_box
from feasibility.tbg import derive_constants

IIWA_BOX = paper_box("iiwa14", None, 7)


@pytest.fixture(scope="module")
def iiwa_bounds() -> fc.SystemBounds:
    """IIWA 14 bounds over Table II's box from feasibility.bounds (about 10 s, once)."""
    from support import load_dynamics

    from feasibility.bounds import compute_bounds
    from feasibility.errors import NativeBuildError

    try:
        dyn = load_dynamics("iiwa14")
    except NativeBuildError as exc:  # pragma: no cover - depends on the machine
        pytest.skip(f"native dynamics not available: {exc}")
    return fc.SystemBounds.from_bounds(compute_bounds(dyn, IIWA_BOX))


# --- printed constants and header values ----------------------------------------------------

@pytest.mark.parametrize("name, equal", [("k1", False), ("k2", True), ("k3", True), ("k4", True)])
def test_printed_k_constants_against_the_suprema(name, equal):
    # paper Section II-C prints k1 = 2, k2 = 15/8, k3 = 10 sqrt(3)/3, k4 = (152 sqrt(19) + 224)/225
    printed = sp.sympify(paper.TBG_CONSTANTS[name])
    derived = derive_constants()[name][0]
    assert (sp.simplify(printed - derived) == 0) is equal
    if name == "k1":
        assert derived == sp.Rational(16, 81)


@pytest.mark.parametrize("robot, box, u, nu", [("r2", R2_BOX, 35.4, 1.4810), ("iiwa14", IIWA_BOX, 227.6, 2.7706)])
def test_table2_header(robot, box, u, nu):
    # Table II header values, copied here: R2 35.4 N m / 1.4810 rad/s, IIWA 14 227.6 N m / 2.7706 rad/s
    h = table2.table2_header(robot, box)
    assert h.u_star_verdict == "reproduced" and h.nu_plus_verdict == "reproduced"
    assert abs(h.u_star_Nm - u) <= 0.05 and abs(h.nu_plus_rad_s - nu) <= 0.00005
    assert h.paper_u_star.value == u and h.paper_nu_plus.value == nu


@pytest.mark.parametrize("example", paper.ULTIMATE_BOUND_EXAMPLES, ids=lambda g: g.robot)
def test_printed_ultimate_bounds_follow(example):
    # Section V-B: 11.2 deg (IIWA 14) and 0.7 deg (UR5e); both follow from varpi / Kp_min
    ub = fc.ultimate_bound(example.varpi, example.Kp)
    assert example.printed_bound_deg.matches(ub.e_bound_deg)
    assert ub.e_bound_rad == example.varpi / min(example.Kp)


def test_paper_number_rounding():
    n = paper.PaperNumber("67.5", "deg", "test")
    assert n.decimals == 1 and n.tolerance == pytest.approx(0.05)
    assert n.matches(67.54) and not n.matches(67.56)
    assert paper.PaperNumber("30", "deg", "t").tolerance == 0.5
    assert not n.matches(float("nan"))


# --- Table II: every number against its verdict ---------------------------------------------

def _assert_verdicts_consistent(rows):
    for row in rows:
        assert row.paper is not None
        for key, verdict in row.verdicts.items():
            printed = getattr(row.paper, key)
            values = dict(row.alternatives[key])
            assert len(values) == verdict.readings_tried
            within = {name for name, v in values.items() if v is not None and printed.matches(v)}
            primary_name = row.reading[key]
            primary = values[primary_name]
            assert primary == getattr(row, key)
            if verdict.status == "reproduced":
                assert abs(primary - printed.value) <= printed.tolerance * (1 + 1e-9)
            elif verdict.status == "reproduced under alternative reading":
                assert primary_name not in within
                assert verdict.reading.name in within
                assert abs(values[verdict.reading.name] - printed.value) <= printed.tolerance * (1 + 1e-9)
            else:
                assert verdict.status == "not reproduced"
                assert not within
                finite = [abs(v - printed.value) for v in values.values() if v is not None]
                assert abs(verdict.nearest_value - printed.value) == pytest.approx(min(finite))
                assert abs(verdict.nearest_value - printed.value) > printed.tolerance


def test_table2_r2_verdicts_are_consistent():
    rows = table2.table2_rows("r2", R2_BOUNDS, R2_BOX)
    assert [r.T_s for r in rows] == [1.7, 2.7, 3.2]
    _assert_verdicts_consistent(rows)


def test_table2_r2_script_gravity_verdicts_are_consistent():
    _assert_verdicts_consistent(table2.table2_rows("r2", R2_BOUNDS_SCRIPT, R2_BOX))


def test_table2_iiwa14_verdicts_are_consistent(iiwa_bounds):
    rows = table2.table2_rows("iiwa14", iiwa_bounds, IIWA_BOX)
    assert [r.T_s for r in rows] == [2.5, 3.7, 5.0]
    _assert_verdicts_consistent(rows)


def test_table2_r2_primary_values_hand_evaluation():
    # The printed formulas for R2 (closed-form bounds), written out:
    # radius: the norm inequality allows T^2 (u* - eta)/(k3 M_max) >> 120 deg, so the box (2 pi/3 = 120 deg) sets it;
    # u_min = eta + M_max (k3/T^2) * max ||q|| over the box at rest = eta + M_max k3/T^2 * sqrt(2) 2 pi/3.
    k3 = 10 * math.sqrt(3) / 3
    nu = math.sqrt(2) * math.pi / 3
    for row in table2.table2_rows("r2", R2_BOUNDS, R2_BOX):
        T = row.T_s
        s = 2 * max(nu, 15 / 8 / T * 2 * math.pi / 3 + math.pi / 3) / (4 * math.pi / 3)
        eta = R2_BOUNDS.C_max * nu**2 + s * M_MAX * nu + G_MAX_TEXTBOOK
        assert math.degrees(T**2 * (25 * math.sqrt(2) - eta) / (k3 * M_MAX)) > 700
        assert row.radius_deg == pytest.approx(120.0, rel=1e-14)
        assert row.verdicts["radius_deg"].status == "not reproduced"
        u_min = eta + M_MAX * k3 / T**2 * math.sqrt(2) * 2 * math.pi / 3
        assert row.u_min_Nm == pytest.approx(u_min, rel=1e-13)
        assert row.d_bar_Nm == pytest.approx(25 * math.sqrt(2) - u_min, rel=1e-13)


def test_constants_choice_does_not_change_table2():
    # k1 is the only constant that differs and none of radius, u_min, d_bar uses it
    for row in table2.table2_rows("r2", R2_BOUNDS, R2_BOX):
        for key in ("radius_deg", "u_min_Nm", "d_bar_Nm"):
            vals = dict(row.alternatives[key])
            for name, v in vals.items():
                if "constants=derived" in name:
                    assert vals[name.replace("constants=derived", "constants=printed")] == v


def test_diagnostics_from_the_printed_column():
    rows = table2.table2_rows("r2", R2_BOUNDS, R2_BOX)
    # printed radius / T^2: 30/1.7^2, 75/2.7^2, 105/3.2^2 deg/s^2
    assert [r.diagnostics["printed_radius_over_T2_deg_s2"] for r in rows] == pytest.approx(
        [30 / 1.7**2, 75 / 2.7**2, 105 / 3.2**2])
    # printed u_min + d_bar: 13.3 + 20.0, 18.6 + 15.7, 21.3 + 8.5 against u* = 35.4
    assert [r.diagnostics["printed_u_min_plus_d_bar_Nm"] for r in rows] == pytest.approx([33.3, 34.3, 29.8])


def test_rows_to_dict_and_custom_times():
    rows = table2.table2_rows("r2", R2_BOUNDS, R2_BOX, T_values=[1.7, 4.0])
    d = rows[0].to_dict()
    assert {"T_s", "radius_deg", "u_min_Nm", "d_bar_Nm", "paper", "verdict"} <= set(d)
    assert set(d["paper"]) == {"radius_deg", "u_min_Nm", "d_bar_Nm"}
    assert set(d["verdict"]) == {"radius_deg", "u_min_Nm", "d_bar_Nm"}
    json.dumps([r.to_dict() for r in rows])
    assert rows[1].paper is None and rows[1].verdicts == {} and rows[1].to_dict()["paper"] is None
    with pytest.raises(Exception, match="T_values"):
        table2.table2_rows("ur5e", R2_BOUNDS, R2_BOX)


def test_inconsistencies_list():
    items = table2.inconsistencies()
    text = " ".join(items)
    assert "16/81" in text and "'+ t'" in text
    # the sums quoted there, recomputed from the printed table
    for robot in ("r2", "iiwa14"):
        for row in paper.TABLE2[robot].rows:
            s = row.u_min_Nm.value + row.d_bar_Nm.value
            assert f"{s:.1f}" in text
    assert all(isinstance(i, str) and i for i in items)


def test_every_reading_is_declared_once():
    for readings in (table2.RADIUS_READINGS, table2.AUTHORITY_READINGS):
        names = [r.name for r in readings]
        assert len(names) == len(set(names))
        assert all(r.describe() for r in readings)
    assert table2.RADIUS_READINGS[0].name == "sigma=lower,nu=box,cap=box,constants=derived"
    assert table2.AUTHORITY_READINGS[0].name == "sigma=lower,nu=box,over=S_rest,constants=derived"
