"""The documentation's example scripts and configuration files run as documented.

Each script of ``docs/examples/`` is run in a subprocess with the
non-interactive matplotlib backend (``MPLBACKEND=Agg``) and an output
directory; it must exit 0 and write its PNG figure(s). The configuration
example of the user guide (``docs/examples/my_arm.toml`` with
``my_arm.urdf``) must load through the command-line plumbing it documents.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "docs" / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _run(args: list[str], cwd: Path = ROOT, timeout: float = 300.0) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def run_example(tmp_path_factory: pytest.TempPathFactory):
    """Run an example once per test module; returns ``(process, output directory)``."""
    cache: dict[Path, tuple[subprocess.CompletedProcess[str], Path]] = {}

    def run(script: Path) -> tuple[subprocess.CompletedProcess[str], Path]:
        if script not in cache:
            out = tmp_path_factory.mktemp(script.stem)
            cache[script] = (_run([str(script), str(out)]), out)
        return cache[script]

    return run


def test_there_are_examples() -> None:
    """The glob finds the scripts (guards against an empty parametrisation)."""
    assert len(SCRIPTS) >= 2


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_example_runs_and_saves_figure(script: Path, run_example) -> None:  # noqa: ANN001
    """The script exits 0 and writes at least one valid PNG named after itself."""
    proc, tmp_path = run_example(script)
    assert proc.returncode == 0, proc.stderr[-3000:]
    figures = sorted(tmp_path.glob(f"{script.stem}*.png"))
    assert figures, f"{script.name} wrote no {script.stem}*.png into {tmp_path}"
    for fig in figures:
        assert fig.read_bytes()[:8] == PNG_MAGIC, f"{fig.name} is not a PNG"
        assert fig.stat().st_size > 5_000, f"{fig.name} is suspiciously small"


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.stem for s in SCRIPTS])
def test_example_is_shown_in_the_guide(script: Path) -> None:
    """Every example script is included in ``docs/guide/examples.rst`` with its figure."""
    page = (ROOT / "docs" / "guide" / "examples.rst").read_text()
    assert f"../examples/{script.name}" in page
    assert f"../_static/examples/{script.stem}.png" in page


def test_r2_bounds_example_agrees_with_its_dense_grid(run_example) -> None:  # noqa: ANN001
    """The search's estimates versus an independent dense grid of the box (oracle: grid evaluation).

    A supremum estimate is attained in the box, so it may exceed the grid's
    maximum only by what the grid misses between its points, and must not
    fall below it (that would mean the search missed the maximum); the other
    way round for the infimum.
    """
    proc, _ = run_example(EXAMPLES / "r2_bounds.py")
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = dict()
    for line in proc.stdout.splitlines():
        m = re.match(r"^(M_max|M_min|C_max|G_max)\s+(\S+)\s+(\S+)", line)
        if m:
            rows[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    assert set(rows) == {"M_max", "M_min", "C_max", "G_max"}, proc.stdout
    for name, (estimate, grid) in rows.items():
        if name == "M_min":
            assert estimate <= grid * (1 + 1e-4), (name, estimate, grid)
        else:
            assert estimate >= grid * (1 - 1e-4), (name, estimate, grid)
        assert estimate == pytest.approx(grid, rel=2e-2), (name, estimate, grid)


def test_config_example_loads_as_documented() -> None:
    """``docs/examples/my_arm.toml`` gives the box it spells out (reference: the TOML parsed here with tomllib)."""
    import json
    import tomllib

    import numpy as np

    config = tomllib.loads((EXAMPLES / "my_arm.toml").read_text())
    table = config["box"]
    n = 3  # joints of docs/examples/my_arm.urdf: yaw, shoulder, elbow
    expected = {
        "theta_min": -np.asarray(table["theta"], float),
        "theta_max": np.asarray(table["theta"], float),
        "nu_min": np.full(n, table["nu_min"]),
        "nu_max": np.full(n, table["nu_max"]),
        "u_min": np.asarray(table["u_min"], float),
        "u_max": np.asarray(table["u_max"], float),
    }
    proc = _run(["-m", "feasibility.bounds", "--config", str(EXAMPLES / "my_arm.toml"), "--json",
                 "--samples", "64", "--starts", "1"])
    assert proc.returncode == 0, proc.stderr[-3000:]
    data = json.loads(proc.stdout)
    assert data["robot"] == "my_arm"
    assert data["box"]["name"] == table["name"]
    for field, values in expected.items():
        np.testing.assert_allclose(data["box"][field], values, rtol=0, atol=0, err_msg=field)
    # F is the URDF's viscous damping diag(0.2, 0.3, 0.1): its spectral norm is 0.3 exactly.
    assert data["bounds"]["F_max"]["value"] == pytest.approx(0.3, rel=1e-12)


def _reproduction_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("reproduction_table", ROOT / "docs" / "reproduction_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _parse_rst_strictly(text: str) -> None:
    """Parse reStructuredText with docutils, raising on any warning."""
    import docutils.core
    import docutils.utils

    docutils.core.publish_doctree(text, settings_overrides={"halt_level": docutils.utils.Reporter.WARNING_LEVEL,
                                                            "report_level": 5})


def test_reproduction_table_without_reports_says_so(tmp_path: Path) -> None:
    """No reports: the fragment says they are not generated yet, and is valid reStructuredText."""
    text = _reproduction_module().render(tmp_path / "reports")
    assert "not generated yet" in text
    _parse_rst_strictly(text)


def test_reproduction_table_from_a_report(tmp_path: Path) -> None:
    """A report in the ``feasibility.report`` JSON layout becomes one row per printed Table II number."""
    import json

    report = {
        "robot": "r2",
        "box": {"name": "paper-comparison"},
        "bounds": {"M_max": {"guarantee": "attained value: a lower estimate of the supremum"}},
        "table2": [
            {"T_s": 1.7, "radius_deg": 120.0, "u_min_Nm": 19.2, "d_bar_Nm": 16.1,
             "paper": {"radius_deg": 30.0, "u_min_Nm": 13.3, "d_bar_Nm": 20.0},
             "verdict": {"radius_deg": "not reproduced (nearest 120)", "u_min_Nm": "reproduced",
                         "d_bar_Nm": "not reproduced"},
             "details": {"radius_deg": {"note": "the box caps it; |x| * y_ M_"}}},
            {"T_s": 9.0, "radius_deg": 1.0, "paper": None, "verdict": {}},
        ],
        "inconsistencies": ["eq. X mixes units", "eq. X mixes units"],
    }
    (tmp_path / "reports" / "r2").mkdir(parents=True)
    (tmp_path / "reports" / "r2" / "report.json").write_text(json.dumps(report))
    (tmp_path / "reports" / "broken.json").write_text("{not json")
    text = _reproduction_module().render(tmp_path / "reports")
    _parse_rst_strictly(text)
    assert text.count("Table II, r2, T = 1.7 s") == 3  # radius, u_min, d_bar; the T = 9 row has no paper column
    assert "T = 9" not in text
    assert "- not reproduced\n" in text and "- nearest 120" in text  # verdict split into status and note
    assert text.count("eq. X mixes units") == 1
    assert "broken.json" in text
