"""The report CLI: JSON schema, formats, written outputs, bad input, and the paper audit only for the paper's robots."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from feasibility.report import build_report, render, write_outputs
from feasibility.robot import Robot
from feasibility.bounds import BoundSettings

FAST = BoundSettings(n_samples=512, n_starts=3)
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def r2_report():
    return build_report(Robot.from_name("r2"), bound_settings=FAST)


def test_json_has_the_documented_keys(r2_report) -> None:
    data = json.loads(render(r2_report, "json"))
    for key in ("bounds", "u_star", "nu_plus", "sigma_range", "T_star", "table2", "inconsistencies"):
        assert key in data
    assert set(data["bounds"]) == {"M_max", "M_min", "m_max", "m_min", "C_max", "G_max", "F_max"}
    # Table II header of the paper: u* = 35.4 N m, nu+ = 1.4810 rad/s (R2 block).
    assert data["u_star"] == pytest.approx(35.4, abs=0.05)
    assert data["nu_plus"] == pytest.approx(1.4810, abs=5e-5)
    assert [row["T_s"] for row in data["table2"]] == [1.7, 2.7, 3.2]  # paper's Table II times
    for row in data["table2"]:
        assert {"T_s", "radius_deg", "u_min_Nm", "d_bar_Nm", "paper", "verdict"} <= set(row)
        assert set(row["paper"]) >= {"radius_deg", "u_min_Nm", "d_bar_Nm"}
        for key in ("radius_deg", "u_min_Nm", "d_bar_Nm"):
            assert row[key] is None or math.isfinite(row[key])


@pytest.mark.parametrize("fmt", ["text", "markdown", "latex", "csv"])
def test_formats_render_table2(r2_report, fmt: str) -> None:
    out = render(r2_report, fmt)
    assert "nan" not in out.lower()
    assert "1.7" in out and "3.2" in out
    if fmt == "csv":
        header = out.splitlines()[0].split(",")
        assert header[:3] == ["T_s", "radius_deg", "paper_radius_deg"]
        assert len(out.strip().splitlines()) == 4


def test_write_outputs(r2_report, tmp_path: Path) -> None:
    written = {p.name for p in write_outputs(r2_report, tmp_path)}
    assert {"report.md", "report.json", "table2.csv", "table2.tex", "radius_vs_T.png", "authority_vs_T.png",
            "viable_region.png"} <= written
    assert (tmp_path / "radius_vs_T.png").stat().st_size > 1000


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "feasibility.report", "--quiet", "--samples", "256", "--starts", "2",
                           *args], capture_output=True, text=True)


@pytest.mark.parametrize(
    "args, needle",
    [
        (("--robot", "r2", "--T", "0"), "positive"),
        (("--robot", "r2", "--T", "-1.5"), "positive"),
        (("--robot", "r2", "--T", "abc"), "must be numbers"),
        (("--robot", "r2", "--format", "yaml"), "choose one of"),
        (("--robot", "r2", "--store", "runs.sqlite"), "--simulate"),
        (("--robot", "r2", "--simulate", "2", "--executor", "spark"), "--executor"),
        (("--robot", "r2", "--certified", "--processes", "0"), "--processes"),
        (("--robot", "r2", "--certified", "--budget-s", "0"), "--budget-s"),
    ],
)
def test_cli_bad_input(args: tuple[str, ...], needle: str) -> None:
    proc = _cli(*args)
    assert proc.returncode == 2, proc.stdout
    assert "Traceback" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and needle in errors[0]


def test_infeasible_times_and_boxes_still_give_a_report() -> None:
    # a valid robot and box: exit 0 even where no T, or not the T asked for, gives a nonempty set
    proc = _cli("--robot", "r2", "--T", "0.01")
    assert proc.returncode == 0, proc.stderr
    assert "Infeasible among the times asked for: 0.01 s" in proc.stdout
    proc = _cli("--robot", "r2", "--u-max", "1", "--u-min", "-1")
    assert proc.returncode == 0, proc.stderr
    assert "empty for every prescribed time" in proc.stdout and "- torque:" in proc.stdout


def test_user_urdf_levers_are_commands_that_work(tmp_path: Path) -> None:
    # r2_rods with its own limits (10 rad/s) leaves no sigma range at any T: the report says so, names the
    # shortfall and prints commands; the velocity lever's command gives a nonempty set and the default sweep.
    robot_file = ROOT / "feasibility" / "robots" / "r2_rods.urdf"
    proc = _cli("--urdf", str(robot_file), "--gravity", "9.8", "--format", "json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    diag = data["diagnosis"]
    assert not diag["feasible_for_some_T"] and "short by" in diag["failing"]
    assert data["theorem1"] == [] and data["sweep"]["T_s"] == []
    levers = {lv["name"]: lv for lv in diag["levers"]}
    assert levers["velocity"]["exact"] and not levers["position span"]["exact"]
    for name in ("torque", "velocity"):
        words = levers[name]["command"].split()
        assert words[:3] == ["python", "-m", "feasibility.report"]
        proc = _cli(*words[3:], "--gravity", "9.8", "--format", "json")
        assert proc.returncode == 0, proc.stderr
        fixed = json.loads(proc.stdout)
        assert fixed["diagnosis"]["feasible_for_some_T"], name
        Ts = [row["T_s"] for row in fixed["theorem1"]]
        assert len(Ts) == 4 and Ts == sorted(Ts)
        assert all(row["feasible"] for row in fixed["theorem1"])  # the sweep starts above T_min


def test_report_evaluates_box_quantities_once_per_problem(monkeypatch) -> None:
    # Before the problem object, one R2 report evaluated nu_plus 1196 times and the sigma range 258 times.
    from feasibility import problem as fp

    calls = {"nu_plus": 0, "sigma_range": 0}
    nu_plus, init = fp.nu_plus, fp.SigmaRange.__init__

    def counting_nu(box):
        calls["nu_plus"] += 1
        return nu_plus(box)

    def counting_init(self, *a, **k):
        calls["sigma_range"] += 1
        init(self, *a, **k)

    monkeypatch.setattr(fp, "nu_plus", counting_nu)
    monkeypatch.setattr(fp.SigmaRange, "__init__", counting_init)
    build_report(Robot.from_name("r2"), bound_settings=FAST)
    # once per problem built: the report's and the audit's two (derived and printed TBG constants)
    assert calls["nu_plus"] == 3
    # one sigma range per problem and prescribed time: 3 + 41 sweep times, and the audit's 3 times twice
    assert calls["sigma_range"] == 50


def test_out_is_checked_before_any_work(tmp_path: Path) -> None:
    f = tmp_path / "report.json"
    f.write_text("{}")
    proc = _cli("--robot", "r2", "--out", str(f))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("error: --out = ") and "is a file" in proc.stderr
    assert "loading dynamics" not in proc.stderr
    proc = _cli("--robot", "r2", "--out", "/proc/feasibility-report-test")
    assert proc.returncode == 2 and "cannot be written" in proc.stderr


def test_interrupted_out_leaves_the_earlier_output(tmp_path: Path, monkeypatch) -> None:
    from feasibility import report as rp
    from feasibility.cli import run_cli

    out = tmp_path / "out"
    assert run_cli(rp.main, ["--robot", "r2", "--quiet", "--samples", "256", "--starts", "2", "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert {"report.md", "report.json", "MANIFEST.json", "radius_vs_T.png"} <= set(before)
    real = rp.write_outputs

    def interrupted(report, out_dir, progress=None):
        (out_dir / "report.md").write_text("half")
        raise KeyboardInterrupt

    monkeypatch.setattr(rp, "write_outputs", interrupted)
    assert run_cli(rp.main, ["--robot", "r2", "--quiet", "--samples", "256", "--starts", "2", "--out", str(out)]) == 130
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # no temporary folder left
    assert real is not interrupted


def _keys(obj) -> list[str]:
    if isinstance(obj, dict):
        return [k for k in obj] + [k2 for v in obj.values() for k2 in _keys(v)]
    if isinstance(obj, list):
        return [k for v in obj for k in _keys(v)]
    return []


@pytest.fixture(scope="module")
def user_report():
    return build_report(Robot.from_urdf(ROOT / "docs" / "examples" / "my_arm.urdf"), bound_settings=FAST)


def test_user_robot_report_has_nothing_of_the_paper(user_report) -> None:
    # a robot that is not one of the paper's: no paper column, Table II audit, inconsistencies or paper gains
    assert user_report.audit is None
    for fmt in ("text", "markdown", "csv", "latex"):
        out = render(user_report, fmt)
        assert "paper" not in out.lower(), fmt
    text = render(user_report, "text")
    assert "from gains None" not in text and "no controller gains were given, so ε = 0" in text
    data = json.loads(render(user_report, "json"))
    assert not [k for k in _keys(data) if "paper" in k.lower()]
    data.pop("urdf")  # the description's path (the checkout's folder may have any name)
    assert "paper" not in json.dumps(data).lower()
    assert {"table2", "table2_header", "inconsistencies"}.isdisjoint(data)
    assert data["gains"]["name"] is None and data["gains"]["epsilon"] == 0.0 and data["theorem2"] is None


def test_paper_robot_report_carries_the_audit(r2_report) -> None:
    # R2 is one of the paper's robots: Table II beside the printed column, the header, the gains behind
    # epsilon (Sec. V-D: Kp = diag(2400, 1000), varpi = 2; Theorem 2 with p = 2:
    # epsilon = ((varpi/Kp_min)^2 + (varpi (1 + Kp_max/Kp_min))^2)^(1/2))
    a = r2_report.audit
    assert a is not None and a.has_table and a.gains_key == "r2-comparison"
    assert r2_report.lemma.epsilon == pytest.approx(math.hypot(2.0 / 1000, 2.0 * (1 + 2400 / 1000)), rel=1e-12)
    text = render(r2_report, "text")
    for title in ("Paper audit: Table II", "Paper audit: gains behind ε",
                  "Paper audit: inconsistencies of the paper found on the way"):
        assert title in text
    assert "Table II header: u* = 35.4 N m (reproduced)" in text
    data = json.loads(render(r2_report, "json"))
    assert {"table2", "table2_header", "inconsistencies"} <= set(data)
    assert data["gains"]["name"] == "r2-comparison" and data["gains"]["Kp"] == [2400, 1000]


def test_user_epsilon_replaces_the_paper_gains() -> None:
    rep = build_report(Robot.from_name("r2"), bound_settings=FAST, epsilon=0.5)
    assert rep.gains == {"name": "user", "epsilon": 0.5} and rep.ultimate is None
    assert rep.audit is not None and rep.audit.gains is None
    assert "Paper audit: gains behind ε" not in render(rep, "text")


def test_certified_mode_r2() -> None:
    # Every R2 search reaches its target gap (TARGET_GAPS) within 5 s, so Theorem 1 runs on the
    # certified ends, and the report shows how Table II moves from the sampled bounds to them.
    rep = build_report(Robot.from_name("r2"), bound_settings=FAST, certified=True, budget_s=5.0)
    cert = rep.certified
    assert cert is not None and cert["all_certified"] and cert["all_converged"]
    assert cert["target_gaps"]["C_max"] == 0.05
    for name, b in cert["bounds"].items():
        lo, hi = b["enclosure"]
        assert lo <= getattr(rep.bounds, name).value * (1 + 1e-12) and getattr(rep.bounds, name).value <= hi * (1 + 1e-12)
    for ordinary, certified in zip(rep.points, cert["theorem1"]):
        assert certified["feasible"]
        # larger M_max, C_max, G_max shrink the margin: u_min grows, d_bar shrinks
        assert certified["u_min_Nm"] >= ordinary.theorem1.u_min - 1e-9
        assert certified["d_bar_Nm"] <= ordinary.theorem1.d_bar + 1e-9
    for move, ordinary, certified in zip(cert["moves"], rep.points, cert["theorem1"]):
        assert move["T_s"] == ordinary.T_s
        assert move["radius_deg"]["sampled"] == ordinary.to_dict()["radius_deg"]
        assert move["radius_deg"]["certified"] == certified["radius_deg"]
        assert move["radius_deg"]["certified"] <= move["radius_deg"]["sampled"] + 1e-9
    text = render(rep, "text")
    assert "Certified mode" in text and "Table II from the sampled bounds → from the certified ends" in text


def test_simulated_section_counts_runs_of_each_set() -> None:
    # --simulate N: N boundary runs per set and T; the paper's ball only where Table II prints a radius
    rep = build_report(Robot.from_name("r2"), bound_settings=FAST, simulate=3)
    rows = rep.simulated["rows"]
    assert {(r["T_s"], r["set"]) for r in rows} == {(T, s) for T in (1.7, 2.7, 3.2) for s in ("formula", "sound", "paper")}
    assert all(r["samples"] == 3 and 0 <= r["passed"] <= 3 for r in rows)
    text = render(rep, "text")
    assert "Simulated from each set" in text
    # Table II's radius rows carry the counts of the printed set and the paper's ball, the sound table the sound set's
    got = {(r["T_s"], r["set"]): f"{r['passed']}/{r['samples']}" for r in rows}
    md = render(rep, "markdown")
    assert "simulated: passed/runs" in md
    for T in (1.7, 2.7, 3.2):
        assert f"formula {got[(T, 'formula')]}, paper {got[(T, 'paper')]}" in md
        assert f"| sound {got[(T, 'sound')]} |" in md
    # a user's robot without controller gains: said, not simulated
    rep = build_report(Robot.from_urdf(ROOT / "docs" / "examples" / "my_arm.urdf"), bound_settings=FAST, simulate=3)
    assert rep.simulated["rows"] == [] and "no controller gains" in rep.simulated["note"]
