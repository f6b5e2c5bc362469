"""Checks of the project's own robot description files.

Reference values come from three independent places:

* the closed-form R2 dynamics of Cao, Cao & Song (IEEE T-Cyb 52(12), 2022),
  typed in below from ``shared/reference/r2-cao-model.md``;
* the published reference descriptions in ``shared/reference-models/``
  (data only, never shipped), compared through Pinocchio's rigid-body
  algorithms; these tests skip when ``../shared`` is absent;
* the paper's iiwa14 set-point (0, 0, 1.306) m (Fig. "iiwa14 set-point").
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

REPO = Path(__file__).resolve().parents[1]
ROBOT_DIR = REPO / "feasibility" / "robots"
SHARED = Path(__file__).resolve().parents[1].parent / "shared"
REFERENCE_DIR = SHARED / "reference-models"

#: project file -> number of actuated joints
PROJECT_FILES = {"r2": 2, "r2_rods": 2, "iiwa14": 7, "ur5e": 6, "fr3": 7}

#: project file -> published reference description it must reproduce
REFERENCE_FILES = {
    "r2_rods": "r2_planar.urdf",
    "iiwa14": "iiwa14_matlab.urdf",
    "ur5e": "ur5e.urdf",
    "fr3": "fr3.urdf",
}

#: XML tags a project robot file may contain (no meshes, plugins, transmissions)
ALLOWED_TAGS = {
    "robot", "link", "joint", "inertial", "origin", "mass", "inertia",
    "parent", "child", "axis", "limit", "dynamics",
}

N_STATES = 50
RTOL = 1e-9
ATOL = 1e-10

# R2 parameters of Cao, Cao & Song 2022 (r2-cao-model.md)
M1_KG, M2_KG = 2.0, 0.85
L1_M, L2_M = 0.35, 0.31
I1_KGM2, I2_KGM2 = 0.061125, 0.02042
G_MS2 = 9.8


def _load(name: str):
    model = pin.buildModelFromUrdf(str(ROBOT_DIR / f"{name}.urdf"))
    return model, model.createData()


def _load_reference(filename: str):
    path = REFERENCE_DIR / filename
    if not path.is_file():
        pytest.skip(f"reference description {path} not available (../shared absent)")
    model = pin.buildModelFromUrdf(str(path))
    return model, model.createData()


def _mass_matrix(model, data, q: np.ndarray) -> np.ndarray:
    """Joint-space inertia from CRBA, upper triangle mirrored."""
    M = pin.crba(model, data, q).copy()
    return np.triu(M) + np.triu(M, 1).T


def _random_states(model, n: int, seed: int):
    """Seeded states inside the position and velocity limits."""
    rng = np.random.default_rng(seed)
    lo = model.lowerPositionLimit
    hi = model.upperPositionLimit
    vmax = model.velocityLimit
    for _ in range(n):
        q = rng.uniform(lo, hi)
        v = rng.uniform(-vmax, vmax)
        yield q, v


# ---------------------------------------------------------------- structure


@pytest.mark.parametrize("name", sorted(PROJECT_FILES))
def test_file_contains_only_kinematic_and_inertial_tags(name: str) -> None:
    root = ET.parse(ROBOT_DIR / f"{name}.urdf").getroot()
    tags = {el.tag for el in root.iter()}
    assert tags <= ALLOWED_TAGS, f"unexpected tags {tags - ALLOWED_TAGS}"
    types = {j.get("type") for j in root.iter("joint")}
    assert types <= {"revolute", "fixed"}, types
    assert sum(j.get("type") == "revolute" for j in root.iter("joint")) == PROJECT_FILES[name]


@pytest.mark.parametrize("name", sorted(PROJECT_FILES))
def test_file_loads_as_fixed_base_revolute_chain(name: str) -> None:
    model, _ = _load(name)
    n = PROJECT_FILES[name]
    assert model.nq == model.nv == model.njoints - 1 == n
    for joint in list(model.joints)[1:]:
        # revolute joints of any axis: RX/RY/RZ or RevoluteUnaligned, 1 dof each
        assert joint.shortname().startswith("JointModelR"), joint.shortname()
        assert joint.nq == joint.nv == 1
    # fixed base: the first joint hangs off the universe, no floating joint
    assert model.parents[1] == 0


@pytest.mark.parametrize("name", sorted(PROJECT_FILES))
def test_mass_matrix_positive_definite_at_random_configurations(name: str) -> None:
    model, data = _load(name)
    for q, _ in _random_states(model, 20, seed=11):
        M = _mass_matrix(model, data, q)
        assert np.min(np.linalg.eigvalsh(M)) > 0.0
        np.linalg.cholesky(M)


def test_iiwa14_end_effector_at_paper_set_point() -> None:
    # Source: the paper's set-point P = (0, 0, 1.306) m at q = 0 (SOURCES.md:
    # base to flange 1.261 m plus 0.045 m to iiwa_link_ee).
    model, data = _load("iiwa14")
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    frame_id = model.getFrameId("iiwa_link_ee")
    assert frame_id < len(model.frames)
    np.testing.assert_allclose(data.oMf[frame_id].translation, [0.0, 0.0, 1.306], atol=1e-12)


def test_iiwa14_joint_damping_is_half_newton_metre_second() -> None:
    # Source: iiwa_stack / MATLAB parameter set, damping 0.5 per joint.
    model, _ = _load("iiwa14")
    np.testing.assert_array_equal(model.damping, np.full(7, 0.5))


def test_r2_rods_inertia_is_uniform_rod_about_mid_link() -> None:
    # Source: uniform-rod formula I = m l^2 / 12 about the COM at l / 2; the
    # published set rounds it (0.0205, 0.0068), hence the 0.5 % tolerance.
    model, _ = _load("r2_rods")
    for idx, (m, l) in enumerate([(M1_KG, L1_M), (M2_KG, L2_M)], start=1):
        inertia = model.inertias[idx]
        assert inertia.mass == pytest.approx(m)
        np.testing.assert_allclose(inertia.lever, [l / 2, 0.0, 0.0], atol=1e-15)
        assert inertia.inertia[1, 1] == pytest.approx(m * l**2 / 12, rel=5e-3)


def test_package_never_refers_to_shared_reference_models() -> None:
    # The reference descriptions are check data only; no shipped file may load them.
    offenders = []
    for pattern in ("*.py", "*.toml", "*.urdf", "*.cpp"):
        for path in (REPO / "feasibility").rglob(pattern):
            if "reference-models" in path.read_text(encoding="utf-8", errors="replace"):
                offenders.append(str(path.relative_to(REPO)))
    assert not offenders, offenders


# ---------------------------------------------------------------- R2 closed form


def _r2_closed_form(q: np.ndarray, qd: np.ndarray):
    """M, C, G of the Cao-Cao-Song R2 (r2-cao-model.md), textbook gravity term."""
    c2 = np.cos(q[1])
    h = M2_KG * L1_M * L2_M * np.sin(q[1])
    m11 = M1_KG * L1_M**2 + M2_KG * (L1_M**2 + L2_M**2 + 2 * L1_M * L2_M * c2) + I1_KGM2 + I2_KGM2
    m12 = M2_KG * (L2_M**2 + L1_M * L2_M * c2) + I2_KGM2
    m22 = M2_KG * L2_M**2 + I2_KGM2
    M = np.array([[m11, m12], [m12, m22]])
    C = np.array([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])
    g12 = M2_KG * L2_M * G_MS2 * np.cos(q[0] + q[1])
    G = np.array([(M1_KG * L1_M + M2_KG * L1_M) * G_MS2 * np.cos(q[0]) + g12, g12])
    return M, C, G


def _r2_model():
    model, data = _load("r2")
    model.gravity.linear[:] = [0.0, 0.0, -G_MS2]
    return model, data


def test_r2_matches_cao_closed_form_mass_and_gravity() -> None:
    model, data = _r2_model()
    for q, _ in _random_states(model, N_STATES, seed=2022):
        M_ref, _, G_ref = _r2_closed_form(q, np.zeros(2))
        np.testing.assert_allclose(_mass_matrix(model, data, q), M_ref, rtol=RTOL, atol=ATOL)
        G = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(G, G_ref, rtol=RTOL, atol=ATOL)


def test_r2_matches_cao_closed_form_coriolis_vector() -> None:
    model, data = _r2_model()
    for q, qd in _random_states(model, N_STATES, seed=2023):
        _, C_ref, _ = _r2_closed_form(q, qd)
        C = pin.computeCoriolisMatrix(model, data, q, qd)
        np.testing.assert_allclose(C @ qd, C_ref @ qd, rtol=RTOL, atol=ATOL)
        # independent route: RNEA with zero acceleration minus gravity
        tau = pin.rnea(model, data, q, qd, np.zeros(2)) - pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(tau, C_ref @ qd, rtol=RTOL, atol=ATOL)


def test_r2_matches_cao_closed_form_coriolis_matrix_entrywise() -> None:
    # The closed form uses the Christoffel-symbol factorisation; Pinocchio's C
    # (M' - 2C skew-symmetric) coincides with it entry by entry for this arm.
    model, data = _r2_model()
    for q, qd in _random_states(model, N_STATES, seed=2024):
        _, C_ref, _ = _r2_closed_form(q, qd)
        C = pin.computeCoriolisMatrix(model, data, q, qd)
        np.testing.assert_allclose(C, C_ref, rtol=RTOL, atol=ATOL)


def test_r2_gravity_lifts_against_positive_angle_at_horizontal_pose() -> None:
    # Closed form at q = 0: G = ((m1 + m2) l1 g + m2 l2 g, m2 l2 g) > 0.
    model, data = _r2_model()
    G = pin.computeGeneralizedGravity(model, data, np.zeros(2))
    expected = [(M1_KG + M2_KG) * L1_M * G_MS2 + M2_KG * L2_M * G_MS2, M2_KG * L2_M * G_MS2]
    np.testing.assert_allclose(G, expected, rtol=1e-12)


def test_r2_effort_limit_is_comparison_study_input_bound() -> None:
    # Source: paper, comparison study, u_bar = [25, 25] N m.
    model, _ = _load("r2")
    np.testing.assert_array_equal(model.effortLimit, [25.0, 25.0])


# ---------------------------------------------------------------- cross-checks


@pytest.mark.parametrize("name", sorted(REFERENCE_FILES))
def test_dynamics_match_reference_description(name: str) -> None:
    ref_model, ref_data = _load_reference(REFERENCE_FILES[name])
    model, data = _load(name)
    assert model.nq == ref_model.nq
    for q, v in _random_states(model, N_STATES, seed=1306):
        np.testing.assert_allclose(
            _mass_matrix(model, data, q), _mass_matrix(ref_model, ref_data, q), rtol=RTOL, atol=ATOL
        )
        np.testing.assert_allclose(
            pin.computeCoriolisMatrix(model, data, q, v),
            pin.computeCoriolisMatrix(ref_model, ref_data, q, v),
            rtol=RTOL,
            atol=ATOL,
        )
        np.testing.assert_allclose(
            pin.computeGeneralizedGravity(model, data, q),
            pin.computeGeneralizedGravity(ref_model, ref_data, q),
            rtol=RTOL,
            atol=ATOL,
        )


@pytest.mark.parametrize("name", sorted(REFERENCE_FILES))
def test_limits_and_joint_dynamics_match_reference_description(name: str) -> None:
    ref_model, _ = _load_reference(REFERENCE_FILES[name])
    model, _ = _load(name)
    for attr in (
        "lowerPositionLimit",
        "upperPositionLimit",
        "effortLimit",
        "velocityLimit",
        "damping",
        "friction",
    ):
        np.testing.assert_allclose(
            getattr(model, attr), getattr(ref_model, attr), rtol=1e-12, atol=0.0, err_msg=attr
        )


def test_r2_rods_and_cao_r2_differ() -> None:
    # The two R2 variants are deliberately different models (r2-cao-model.md):
    # the Cao model's COMs sit at the link ends, the rods' at mid-link.
    cao, cao_data = _load("r2")
    rods, rods_data = _load("r2_rods")
    q = np.zeros(2)
    assert not np.allclose(_mass_matrix(cao, cao_data, q), _mass_matrix(rods, rods_data, q))
