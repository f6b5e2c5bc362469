"""The self-checking cache: damaged entries are found and rebuilt, names never come from user input.

References: the expected file contents are the literal bytes the test's own
builders write; the dynamics are checked against Pinocchio's double-precision
algorithms on the same model (an independent implementation); the compiled
function against its closed form, 2 sin(x).
"""

from __future__ import annotations

import gzip
import logging
import math
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
from numpy.testing import assert_allclose

from controllers.simulator import compile_function
from feasibility import cache, dynamics, native
from feasibility.dynamics import Dynamics
from feasibility.errors import NativeBuildError
from feasibility.robot import BUILTIN_ROBOTS, Robot

ROOT = Path(__file__).resolve().parents[1]
R2_URDF = ROOT / "feasibility" / "robots" / "r2.urdf"


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def _flip_byte(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0x01
    path.write_bytes(bytes(data))


DAMAGE = {"truncate": _truncate, "flip-byte": _flip_byte}


# --- generic entries --------------------------------------------------------------


def test_content_key_separates_parts() -> None:
    # the parts are length-prefixed, so moving a boundary changes the key
    assert cache.content_key("ab", "c") != cache.content_key("a", "bc")
    assert cache.content_key("ab", "c") == cache.content_key("ab", "c")


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_damaged_file_is_rebuilt_with_warning(tmp_path: Path, caplog: pytest.LogCaptureFixture, damage: str) -> None:
    payload = b"artefact bytes " * 200
    calls = []

    def build(out: Path) -> None:
        calls.append(out)
        out.write_bytes(payload)

    target = tmp_path / "entry.bin"
    cache.build_file(target, build)
    cache.build_file(target, build)
    assert len(calls) == 1, "a whole entry is reused"
    assert calls[0].parent == target.parent and calls[0] != target, "built under a temporary name beside it"
    DAMAGE[damage](target)
    assert cache.check_file(target) is not None
    with caplog.at_level(logging.WARNING, logger="feasibility.cache"):
        cache.build_file(target, build)
    assert len(calls) == 2
    assert target.read_bytes() == payload
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and str(target) in warnings[0] and "\n" not in warnings[0]


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_damaged_directory_is_rebuilt_with_warning(
    tmp_path: Path, caplog: pytest.LogCaptureFixture, damage: str
) -> None:
    contents = {"a.txt": b"alpha " * 50, "b.txt": b"beta " * 70}
    calls = []

    def build(out: Path) -> None:
        calls.append(out)
        for name, data in contents.items():
            (out / name).write_bytes(data)

    target = tmp_path / "entry"
    cache.build_dir(target, contents, build)
    cache.build_dir(target, contents, build)
    assert len(calls) == 1
    DAMAGE[damage](target / "b.txt")
    with caplog.at_level(logging.WARNING, logger="feasibility.cache"):
        cache.build_dir(target, contents, build)
    assert len(calls) == 2
    assert {p.name: p.read_bytes() for p in target.iterdir() if p.name != cache.MANIFEST} == contents
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and str(target / "b.txt") in warnings[0]


def test_failed_build_leaves_no_entry(tmp_path: Path) -> None:
    def build(out: Path) -> None:
        out.write_bytes(b"half")
        raise RuntimeError("compiler crashed")

    target = tmp_path / "entry.bin"
    with pytest.raises(RuntimeError, match="compiler crashed"):
        cache.build_file(target, build)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["entry.bin.lock"]


# --- exported dynamics -------------------------------------------------------------


def _shipped_r2_texts() -> dict[str, bytes]:
    directory = dynamics.shipped_dir(Robot.from_name("r2"))
    texts = {f"{n}.casadi": gzip.decompress((directory / f"{n}.casadi.gz").read_bytes()) for n in dynamics._NAMES}
    texts["info.txt"] = (directory / "info.txt").read_bytes()
    return texts


@pytest.fixture
def fake_exporter(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> list[Path]:
    """Replace the native exporter by one that writes R2's functions; records each output directory."""
    texts = _shipped_r2_texts()
    calls: list[Path] = []

    def run_exporter(urdf_path: Path, out_dir: Path, gravity: tuple[float, float, float]) -> None:
        calls.append(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        for name, data in texts.items():
            (out_dir / name).write_bytes(data)

    monkeypatch.setattr(native, "run_exporter", run_exporter)
    monkeypatch.setattr(native, "exporter_key", lambda: "test-exporter")
    monkeypatch.setenv("FEASIBILITY_CACHE_DIR", str(tmp_path / "cache"))
    return calls


def _user_r2(tmp_path: Path, name: str = "my_r2") -> Robot:
    """R2 as a user's own file: same model, different bytes, so no shipped set matches it."""
    text = R2_URDF.read_text()
    start = text.index("<robot")
    end = text.index(">", start)
    text = text[:start] + f'<robot name="{name}"' + text[end:] + "\n<!-- a user's copy -->\n"
    path = tmp_path / "urdf" / "my_r2.urdf"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return Robot.from_urdf(path, gravity_m_s2=9.8)


def _assert_matches_pinocchio(dyn: Dynamics, seed: int = 4) -> None:
    # oracle: Pinocchio's numeric crba / computeGeneralizedGravity / aba on the same model
    model = dyn.robot.model
    data = model.createData()
    rng = np.random.default_rng(seed)
    for _ in range(5):
        q, v, u = rng.uniform(-2, 2, (3, dyn.n))
        M = pin.crba(model, data, q)
        assert_allclose(dyn.numeric("M", q), np.triu(M) + np.triu(M, 1).T, rtol=1e-9, atol=1e-12)
        assert_allclose(dyn.numeric("G", q), pin.computeGeneralizedGravity(model, data, q), rtol=1e-9, atol=1e-12)
        assert_allclose(dyn.numeric("aba", q, v, u), pin.aba(model, data, q, v, u), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("damage", sorted(DAMAGE))
@pytest.mark.parametrize("victim", ["M.casadi", "aba.casadi", "info.txt"])
def test_damaged_cached_function_is_exported_again(
    tmp_path: Path, fake_exporter: list[Path], caplog: pytest.LogCaptureFixture, damage: str, victim: str
) -> None:
    robot = _user_r2(tmp_path)
    first = Dynamics.load(robot)
    assert first.origin == "cache" and len(fake_exporter) == 1
    Dynamics.load(robot)
    assert len(fake_exporter) == 1, "a whole cache entry is reused"
    DAMAGE[damage](first.cache_path / victim)
    with caplog.at_level(logging.WARNING):
        again = Dynamics.load(robot)
    assert len(fake_exporter) == 2
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and str(first.cache_path / victim) in warnings[0]
    _assert_matches_pinocchio(again)


def test_crafted_robot_name_stays_inside_cache(tmp_path: Path, fake_exporter: list[Path]) -> None:
    robot = _user_r2(tmp_path, name="../../../x")
    assert robot.name == "../../../x"
    before = {p for p in tmp_path.rglob("*")}
    dyn = Dynamics.load(robot)
    root = (tmp_path / "cache").resolve()
    created = {p for p in tmp_path.rglob("*")} - before
    assert created and all(p.resolve().is_relative_to(root) for p in created)
    assert all(out.resolve().is_relative_to(root) for out in fake_exporter)
    assert dyn.cache_path.resolve().is_relative_to(root) and "x" not in dyn.cache_path.name.split("-")
    _assert_matches_pinocchio(dyn)


@pytest.mark.parametrize("name", sorted(BUILTIN_ROBOTS))
def test_builtin_robots_load_shipped_functions(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    # the shipped sets match the descriptions and the pinned versions: no export, no compiler
    def no_export(*args: object) -> None:
        raise AssertionError("the exporter ran for a built-in robot")

    monkeypatch.setattr(native, "run_exporter", no_export)
    dyn = Dynamics.load(Robot.from_name(name))
    assert dyn.origin == "shipped"
    _assert_matches_pinocchio(dyn)


def test_damaged_shipped_function_falls_back_to_export(
    tmp_path: Path, fake_exporter: list[Path], monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    copy = tmp_path / "shipped"
    shutil.copytree(dynamics.SHIPPED_ROOT, copy)
    monkeypatch.setenv("FEASIBILITY_SHIPPED_DIR", str(copy))
    robot = Robot.from_name("r2")
    _flip_byte(dynamics.shipped_dir(robot, copy) / "C.casadi.gz")
    with caplog.at_level(logging.WARNING):
        dyn = Dynamics.load(robot)
    assert dyn.origin == "cache" and len(fake_exporter) == 1
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and "C.casadi.gz" in warnings[0]


def test_shipped_functions_equal_fresh_export(tmp_path: Path) -> None:
    # regenerated by the exporter of this checkout and compared at seeded inputs
    if cache.check_file(native.exporter_path()) is not None:
        pytest.skip("the native exporter is not built here (python -m feasibility.native builds it)")
    rng = np.random.default_rng(7)
    for name in sorted(BUILTIN_ROBOTS):
        robot = Robot.from_name(name)
        out = tmp_path / name
        native.run_exporter(robot.urdf_path, out, (0.0, 0.0, -robot.gravity_m_s2))
        shipped = Dynamics.load(robot)
        assert shipped.origin == "shipped"
        n = robot.n
        for fname, arity in (("M", 1), ("C", 2), ("G", 1), ("aba", 3), ("rnea", 3)):
            fresh = ca.Function.deserialize((out / f"{fname}.casadi").read_text())
            for _ in range(5):
                args = [rng.uniform(-2, 2, n) for _ in range(arity)]
                assert_allclose(np.array(getattr(shipped, fname)(*args)), np.array(fresh(*args)), rtol=1e-13, atol=1e-13)
        assert (out / "info.txt").read_text() == (shipped.cache_path / "info.txt").read_text()


# --- compiled closed-loop libraries ---------------------------------------------------


_COMPILE_TWICE_SIN = """
import casadi as ca
from controllers.simulator import compile_function
x = ca.SX.sym("x")
print(repr(float(compile_function(ca.Function("twice_sin", [x], [2 * ca.sin(x)]), opt="-O0")(0.3))))
"""


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_damaged_compiled_function_is_rebuilt(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture, damage: str
) -> None:
    if shutil.which(os.environ.get("CC", "gcc")) is None:
        pytest.skip("no C compiler")
    monkeypatch.setenv("FEASIBILITY_CACHE_DIR", str(tmp_path))
    # the first build in another process: damaging a library this process has loaded would crash it
    first = subprocess.run(
        [sys.executable, "-c", _COMPILE_TWICE_SIN], env=dict(os.environ, PYTHONPATH=str(ROOT)),
        capture_output=True, text=True, timeout=300,
    )
    assert first.returncode == 0, first.stderr
    assert float(first.stdout) == pytest.approx(2 * math.sin(0.3), rel=1e-15)
    x = ca.SX.sym("x")
    fn = ca.Function("twice_sin", [x], [2 * ca.sin(x)])
    (so,) = (tmp_path / "closed_loop").glob("*.so")
    DAMAGE[damage](so)
    with caplog.at_level(logging.WARNING):
        again = compile_function(fn, opt="-O0")
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and str(so) in warnings[0]
    assert cache.check_file(so) is None
    assert float(again(0.3)) == pytest.approx(2 * math.sin(0.3), rel=1e-15)


_FAKE_QUICK_CXX = """#!/bin/sh
# stands in for a compiler: writes its output at once and counts its runs
case "$1" in --version) echo "fake-c++ 2.0"; exit 0;; -dumpmachine) echo "fake-linux"; exit 0;; esac
echo run >> "{runs}"
out=""
while [ $# -gt 0 ]; do [ "$1" = "-o" ] && out="$2"; shift; done
printf '#!/bin/sh\\necho built by the fake compiler\\n' > "$out"
chmod +x "$out"
"""


@pytest.mark.parametrize("damage", sorted(DAMAGE))
def test_damaged_exporter_binary_is_rebuilt(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture, damage: str
) -> None:
    runs = tmp_path / "runs"
    fake = tmp_path / "fake-c++"
    fake.write_text(_FAKE_QUICK_CXX.format(runs=runs))
    fake.chmod(0o755)
    monkeypatch.setenv("CXX", str(fake))
    monkeypatch.setenv("FEASIBILITY_CACHE_DIR", str(tmp_path / "cache"))
    exe = native.build_exporter()
    steps = len(native.GROUPS) + 1  # one compile per group, one link
    assert len(runs.read_text().split()) == steps
    assert exe.resolve().is_relative_to((tmp_path / "cache").resolve())
    native.build_exporter()
    assert len(runs.read_text().split()) == steps, "a whole binary is reused"
    DAMAGE[damage](exe)
    with caplog.at_level(logging.WARNING):
        again = native.build_exporter()
    assert again == exe and len(runs.read_text().split()) == 2 * steps
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert len(warnings) == 1 and str(exe) in warnings[0]
    assert subprocess.run([str(exe)], capture_output=True, text=True).stdout == "built by the fake compiler\n"
    leftovers = sorted(p.name for p in exe.parent.iterdir())
    assert leftovers == sorted([exe.name, exe.name + ".sha256", exe.name + ".lock"]), leftovers


def test_exporter_key_ignores_install_location(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # two environments with the same versions but different paths share one build
    key = native.exporter_key()
    moved = tmp_path / "elsewhere" / "cmeel.prefix"
    monkeypatch.setattr(native, "_cmeel_prefix", lambda: moved)
    monkeypatch.setattr(native, "_casadi_dir", lambda: tmp_path / "elsewhere" / "casadi")
    assert native.exporter_key() == key
    compiles, link = native._compile_commands(tmp_path, tmp_path / "exe")
    assert any(str(moved) in part for part in compiles[0]), "the build itself uses the environment's headers"
    grouped = sorted(u for group in native.GROUPS for u in group)
    assert grouped == sorted(native.UNITS), "every unit is compiled exactly once"
    assert not any("rpath" in part for part in link), "no install path is baked into the binary"


# --- the build runner ------------------------------------------------------------------


def test_run_build_compiles_a_tiny_program(tmp_path: Path) -> None:
    cxx = shutil.which("c++") or shutil.which("g++")
    if cxx is None:
        pytest.skip("no C++ compiler")
    (tmp_path / "a.cpp").write_text("int answer() { return 42; }\n")
    (tmp_path / "main.cpp").write_text(
        "#include <cstdio>\nint answer();\nint main() { std::printf(\"%d\\n\", answer()); }\n"
    )
    compiles = [[cxx, "-c", str(tmp_path / f"{u}.cpp"), "-o", str(tmp_path / f"{u}.o")] for u in ("a", "main")]
    link = [cxx, str(tmp_path / "a.o"), str(tmp_path / "main.o"), "-o", str(tmp_path / "prog")]
    native.run_build([compiles, [link]], label="a test program", jobs=2)
    assert subprocess.run([str(tmp_path / "prog")], capture_output=True, text=True).stdout == "42\n"


def test_run_build_reports_failure_and_progress(tmp_path: Path) -> None:
    cxx = shutil.which("c++") or shutil.which("g++")
    if cxx is None:
        pytest.skip("no C++ compiler")
    (tmp_path / "bad.cpp").write_text("int main() { return undeclared_name; }\n")
    with pytest.raises(NativeBuildError, match="undeclared_name"):
        native.run_build([[[cxx, "-c", str(tmp_path / "bad.cpp"), "-o", str(tmp_path / "bad.o")]]], label="bad")
    lines: list[str] = []
    native.run_build([[["sleep", "0.5"]]], label="a pause", progress_s=0.1, report=lines.append)
    assert len(lines) >= 2 and all("s elapsed" in line for line in lines)


def test_run_build_raises_a_signal_that_came_while_its_last_command_finished() -> None:
    # the command signals the build and exits at once: the build sees it done in the same pass that
    # the signal came in, with nothing left to run, and must still stop (BuildStopped), not return
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers are installed from the main thread only")
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        for _ in range(5):
            with pytest.raises(native.BuildStopped):
                native.run_build([[["sh", "-c", f"kill -INT {os.getpid()}"]]], label="a signal")
    finally:
        signal.signal(signal.SIGINT, previous)


_FAKE_CXX = """#!/bin/sh
# stands in for a slow compiler: records its pid, writes a partial output, waits
case "$1" in --version) echo "fake-c++ 1.0"; exit 0;; -dumpmachine) echo "fake-linux"; exit 0;; esac
echo $$ > "{pids}/$$"
out=""
while [ $# -gt 0 ]; do [ "$1" = "-o" ] && out="$2"; shift; done
[ -n "$out" ] && printf 'partial' > "$out"
exec sleep 120
"""


def _runs_fake_compiler(pid: int) -> bool:
    # by command line, not only by pid: pids are reused quickly on a busy machine
    try:
        return b"sleep\x00120" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return False


def _default_sigint() -> None:
    # a test runner started in the background inherits SIGINT ignored; a user's terminal does not
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_stops_the_compilers_and_leaves_no_partial_binary(tmp_path: Path, signum: int) -> None:
    pids = tmp_path / "pids"
    pids.mkdir()
    fake = tmp_path / "fake-c++"
    fake.write_text(_FAKE_CXX.format(pids=pids))
    fake.chmod(0o755)
    env = dict(os.environ, CXX=str(fake), FEASIBILITY_CACHE_DIR=str(tmp_path / "cache"), FEASIBILITY_BUILD_JOBS="2")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    child = subprocess.Popen(
        [sys.executable, "-m", "feasibility.native"], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, preexec_fn=_default_sigint,
    )
    deadline = time.monotonic() + 60
    while len(list(pids.iterdir())) < 2 and time.monotonic() < deadline and child.poll() is None:
        time.sleep(0.05)
    compilers = [int(p.name) for p in pids.iterdir()]
    assert len(compilers) == 2, "two compiles run in parallel"
    deadline = time.monotonic() + 30
    while not all(map(_runs_fake_compiler, compilers)) and time.monotonic() < deadline:
        time.sleep(0.05)  # between the pid file and the exec of sleep
    assert all(map(_runs_fake_compiler, compilers))
    child.send_signal(signum)
    _, err = child.communicate(timeout=30)
    assert child.returncode == 128 + signum
    assert err.strip().splitlines()[-1].startswith("error: the build was stopped by signal")
    for pid in compilers:
        assert not _runs_fake_compiler(pid), f"compiler process {pid} still runs"
    leftovers = sorted(p.name for p in (tmp_path / "cache" / "bin").iterdir())
    assert all(name.endswith(".lock") for name in leftovers), leftovers
