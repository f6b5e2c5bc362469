"""Symmetries of the dynamics terms (feasibility.symmetry) and the searches that use them.

References: a polynomial whose coefficients are counted by hand; Pinocchio's
numerical M, G and Coriolis slices at seeded configurations (Weyl's
inequality for the eigenvalues and singular values); the URDF of iiwa14,
whose links' centres of mass lie in the plane x = 0 of their frames except
for 0.3 mm (link 2) and 0.1 mm (link 5); a search without the symmetries.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from support import load_dynamics

from feasibility.bounds import coriolis_slices
from feasibility.certified import CertifySettings, _Builder, certify_bounds
from feasibility.interval import TrigPolynomial
from feasibility.paper.boxes import box_for
from feasibility.symmetry import find_symmetry, parity_masses


def _problems(robot: str):
    dyn = load_dynamics(robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        box = box_for(dyn.robot)
    build = _Builder(dyn, box, None, CertifySettings(), lambda msg: None)
    return dyn, {"M": build.eigen(True), "C": build.coriolis(), "G": build.gravity()}


def test_parity_masses_sum_the_coefficients_by_the_variables_in_sine() -> None:
    # f = 1 + 2 cos q0 + 3 sin q0 cos q1 - 4 sin q0 sin q1 + 5 sin q1 (slots: 0 const, 1 cos, 2 sin);
    # counted by hand: no sine 1 + 2 = 3, sine in q0 only 3, in q1 only 5, in both 4.
    mid = np.zeros((1, 3, 3))
    mid[0, 0, 0], mid[0, 1, 0], mid[0, 2, 1], mid[0, 2, 2], mid[0, 0, 2] = 1, 2, 3, -4, 5
    tp = TrigPolynomial.from_coefficients(mid, np.zeros_like(mid), np.zeros(1), [1, 1], [0, 1], 2)
    np.testing.assert_allclose(parity_masses(tp)[0], [3.0, 3.0, 5.0, 4.0], rtol=1e-12)


def test_iiwa14_has_the_mirror_flip_and_the_shoulder_half_turn_and_fr3_no_flip() -> None:
    # iiwa14: every link symmetric about x = 0 of its frame but for sub-millimetre offsets (URDF), so
    # q -> -q on all searched joints holds with a small nonzero margin; joint 2's axis meets joint 1's
    # at a right angle, so q2 -> q2 + pi holds to rounding. FR3's links are not mirror-symmetric.
    dyn, problems = _problems("iiwa14")
    p = problems["M"]
    tp, layout = p.form
    sym = find_symmetry(tp, layout, dyn.n, p.lo, p.hi, tolerance=1e-2)
    assert sym.generators == ((0, 1, 2, 3, 4),) and sym.turns == (0,)
    assert 1e-4 < sym.margin < 1e-2
    assert sym.share(p.lo, p.hi) == pytest.approx(0.5 * (p.hi[0] - (p.hi[0] - math.pi)) / (p.hi[0] - p.lo[0]))
    dyn3, problems3 = _problems("fr3")
    p3 = problems3["M"]
    sym3 = find_symmetry(*p3.form, dyn3.n, p3.lo, p3.hi, tolerance=1e-2)
    assert sym3 is None or sym3.generators == ()


@pytest.mark.parametrize("robot, keys", [("iiwa14", "MCG"), ("ur5e", "MCG"), ("fr3", "C")])
def test_a_point_and_its_fold_differ_by_at_most_the_margin_pinocchio(robot: str, keys: str) -> None:
    # Pinocchio's M, G and Coriolis slices at 300 seeded configurations of the box and at their images
    # in the part searched: eigenvalues of M, |G| and the singular values of the three unfoldings of the
    # slice tensor (each invariant under the sign patterns, 1-Lipschitz in the Frobenius norm) move by
    # at most the margin. FR3's C folds by a half-turn of q3 with a flip of q2.
    dyn, problems = _problems(robot)
    n = dyn.n
    rng = np.random.default_rng(7)
    slices = coriolis_slices(dyn)
    for key in keys:
        p = problems[key]
        tp, layout = p.form
        sym = find_symmetry(tp, layout, n, p.lo, p.hi, tolerance=1e-1 if robot != "fr3" else 1e-2)
        assert sym is not None, (robot, key)
        if robot == "fr3":
            assert sym.generators == () and sym.turns == (1,) and sym.turn_flips == ((0,),)
        dims = list(tp.dims)
        rlo, rhi = sym.reduced_box(p.lo, p.hi)
        for _ in range(300):
            q = np.zeros(n)
            q[dims] = rng.uniform(p.lo, p.hi)
            y = sym.fold(q[dims])
            assert np.all(y >= rlo) and np.all(y <= rhi)
            r = q.copy()
            r[dims] = y
            if key == "M":
                a, b = (np.linalg.eigvalsh(dyn.numeric("M", x)) for x in (q, r))
            elif key == "G":
                a, b = (np.linalg.norm(dyn.numeric("G", x)) for x in (q, r))
            else:
                T = [np.array(slices(x)).reshape(n, n, n) for x in (q, r)]  # (i, k, j)
                a, b = ([np.linalg.svd(np.moveaxis(t, m, 0).reshape(n, -1), compute_uv=False) for m in range(3)]
                        for t in T)
                a, b = np.concatenate(a), np.concatenate(b)
            assert np.max(np.abs(np.asarray(a) - np.asarray(b))) <= sym.margin, (robot, key, q)


def test_fold_takes_each_coordinate_to_its_flip_or_half_turn() -> None:
    dyn, problems = _problems("iiwa14")
    p = problems["C"]
    sym = find_symmetry(*p.form, dyn.n, p.lo, p.hi, tolerance=1e-2)
    rng = np.random.default_rng(3)
    rlo, rhi = sym.reduced_box(p.lo, p.hi)
    for x in rng.uniform(p.lo, p.hi, (2000, p.lo.size)):
        y = sym.fold(x)
        assert np.all(y >= rlo) and np.all(y <= rhi)
        images = np.stack([x, -x, x + math.pi, -x + math.pi])
        assert np.all(np.min(np.abs(images - y), axis=0) <= 1e-12)


def test_search_on_the_folded_box_agrees_with_the_whole_box_and_takes_fewer_boxes() -> None:
    # iiwa14's G_max to 1e-2 with and without the symmetries (the reference: the search of the whole box):
    # each proven end lies above the other's attained end, the folded search says what it did.
    dyn = load_dynamics("iiwa14")
    box = box_for(dyn.robot)
    runs = [certify_bounds(dyn, box, budget_s=120.0, rel_gap={"G_max": 1e-2}, names=("G_max",),
                           settings=CertifySettings(symmetries=flag))["G_max"] for flag in (True, False)]
    folded, whole = runs
    assert folded.converged and whole.converged
    assert folded.enclosure[1] >= whole.enclosure[0] and whole.enclosure[1] >= folded.enclosure[0]
    assert folded.boxes < whole.boxes
    assert "symmetries of the dynamics" in folded.note and "symmetries" not in whole.note


def test_ur5_urdf_box_is_cut_by_periodicity_and_folds_within_the_margin_pinocchio() -> None:
    # UR5 of example-robot-data: most of its URDF limits are +-2 pi, twice a period of the dynamics,
    # so those intervals are cut to 2 pi exactly (no margin); the shoulder and wrist half-turns halve
    # two of them again. Pinocchio's eigenvalues of M at 300 seeded configurations of the whole box and
    # at their images differ by at most the margin.
    import sys
    from pathlib import Path

    from feasibility.dynamics import Dynamics
    from feasibility.robot import Robot

    robots = next((Path(p) / "cmeel.prefix" / "share" / "example-robot-data" / "robots" for p in sys.path
                   if (Path(p) / "cmeel.prefix" / "share" / "example-robot-data" / "robots").is_dir()), None)
    if robots is None:
        pytest.skip("example-robot-data is not installed (pip install '.[test]')")
    robot = Robot.from_urdf(robots / "ur_description" / "urdf" / "ur5_robot.urdf")
    dyn = Dynamics.load(robot)
    box = robot.box("urdf")
    p = _Builder(dyn, box, None, CertifySettings(), lambda msg: None).eigen(True)
    tp, layout = p.form
    wide = [a for a in range(tp.d) if p.hi[a] - p.lo[a] > 2 * math.pi]
    assert len(wide) >= 3
    sym = find_symmetry(tp, layout, dyn.n, p.lo, p.hi, tolerance=1e-3)
    assert set(wide) <= set(sym.periods) and sym.margin < 1e-6
    assert sym.share(p.lo, p.hi) <= 0.5 ** len(wide)
    rlo, rhi = sym.reduced_box(p.lo, p.hi)
    rng = np.random.default_rng(11)
    dims = list(tp.dims)
    for _ in range(300):
        q = np.zeros(dyn.n)
        q[dims] = rng.uniform(p.lo, p.hi)
        r = q.copy()
        r[dims] = sym.fold(q[dims])
        assert np.all(r[dims] >= rlo) and np.all(r[dims] <= rhi)
        a, b = (np.linalg.eigvalsh(dyn.numeric("M", x)) for x in (q, r))
        assert np.max(np.abs(a - b)) <= sym.margin + 1e-12 * np.max(np.abs(a))
