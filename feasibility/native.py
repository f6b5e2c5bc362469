"""Build and run the native Pinocchio-casadi exporter.

Pinocchio's casadi interface is C++ template code
(``pinocchio/autodiff/casadi.hpp``): the ``pin`` wheel ships its headers but
no Python bindings for it. The toolkit therefore carries one C++ program,
``native/export_*.cpp``, that loads a URDF, casts the model to the
``casadi::SX`` scalar, runs ``crba``, ``computeCoriolisMatrix``,
``computeGeneralizedGravity``, ``aba`` and ``rnea`` symbolically, and writes
each result as a serialized :class:`casadi.Function`.

The functions of the built-in robots ship with the package
(``robots/exported/``, see :mod:`feasibility.dynamics`), so the program is
compiled only for a robot of the user's own, once per machine, into the cache
(:mod:`feasibility.cache`). Each algorithm is a translation unit of its own;
they are compiled at ``-O0`` (the exporter runs for milliseconds, optimising
it does not pay) in two groups of about equal cost, in parallel where cores
and memory allow (``GROUPS``), and linked. The cache key covers the
sources, the compiler's identity and flags and the exact ``pin``, ``casadi``,
Eigen and urdfdom versions, which are pinned in ``pyproject.toml`` because the
serialized functions and the templates must match. It does not depend on where
those packages are installed: the binary is linked without a run path and
finds the libraries of the running environment at run time, so every virtual
environment with the same versions shares one build. ``python -m
feasibility.native`` builds it ahead of time.
"""

from __future__ import annotations

import argparse
import functools
import logging
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from importlib import metadata
from pathlib import Path
from typing import Any, Callable, Sequence

from . import cache
from .errors import NativeBuildError

__all__ = [
    "cache_dir",
    "exporter_path",
    "exporter_key",
    "exporter_source_digest",
    "toolchain_id",
    "build_exporter",
    "run_exporter",
    "run_build",
    "BuildStopped",
    "locked",
]

log = logging.getLogger(__name__)

SOURCE_DIR = Path(__file__).with_name("native")
#: Translation units of the exporter, the one with ``main`` first.
UNITS = ("export_main", "export_crba", "export_coriolis", "export_gravity", "export_aba", "export_rnea")
#: The units compiled together, one compiler process per group. Each unit
#: repeats the costly instantiation of the model and its data on ``casadi::SX``,
#: so six processes cost more CPU time than one; two groups of about equal cost
#: (measured: ``aba`` alone about as long as the other four together) halve the
#: wall time on two cores. ``export_main`` comes last in its group: it includes
#: ``export_ad.hpp`` without the SX part.
GROUPS = (("export_aba", "export_main"), ("export_crba", "export_coriolis", "export_rnea", "export_gravity"))
_HEADERS = ("export_ad.hpp",)

#: Seconds between two progress lines of a running build.
PROGRESS_INTERVAL_S = 15.0

# Compile definitions of the pinocchio::pinocchio_headers and
# pinocchio::pinocchio_parsers_urdf targets in pin 4.1.0's
# lib/cmake/pinocchio/pinocchioTargets.cmake, plus the casadi switch.
_DEFINITIONS = (
    "BOOST_MPL_LIMIT_LIST_SIZE=30",
    "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
    "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
    "BOOST_FUSION_INVOKE_MAX_ARITY=12",
    "PINOCCHIO_WITH_URDFDOM",
    "PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3",
    "PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0",
    "PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0",
    "PINOCCHIO_WITH_CASADI",
)
_FLAGS = ("-O0", "-g0", "-std=c++17", "-w")
_LIBS = ("pinocchio_parsers", "pinocchio_default", "urdfdom_model", "casadi")
_VERSIONED = ("pin", "casadi", "cmeel-eigen", "cmeel-urdfdom-headers", "cmeel-urdfdom", "cmeel-boost")

locked = cache.locked


def cache_dir() -> Path:
    """Root of the toolkit's cache: ``$FEASIBILITY_CACHE_DIR`` or ``~/.cache/ptc-feasibility``."""
    return cache.cache_root()


def _cmeel_prefix() -> Path:
    for entry in sys.path:
        candidate = Path(entry) / "cmeel.prefix"
        if (candidate / "include" / "pinocchio").is_dir():
            return candidate
    raise NativeBuildError(
        "Pinocchio headers (cmeel.prefix/include/pinocchio) not found on sys.path; "
        "install the package's dependencies: pip install 'pin==4.1.0'"
    )


def _casadi_dir() -> Path:
    import casadi

    return Path(casadi.__file__).parent


def _compiler() -> str:
    for name in (os.environ.get("CXX"), "c++", "g++", "clang++"):
        if name and shutil.which(name):
            return name
    raise NativeBuildError("no C++ compiler found (set CXX or install g++)")


@functools.lru_cache(maxsize=8)
def toolchain_id(compiler: str) -> str:
    """Identity of a compiler: its ``--version`` banner and target triple.

    Parameters
    ----------
    compiler
        Command name or path of the compiler.
    """
    parts = []
    for flag in ("--version", "-dumpmachine"):
        try:
            proc = subprocess.run([compiler, flag], capture_output=True, text=True, timeout=30)
            parts.append(proc.stdout.strip().splitlines()[0] if proc.stdout.strip() else "")
        except (OSError, subprocess.SubprocessError):
            parts.append("unknown")
    return " | ".join(parts)


def _versions() -> str:
    parts = []
    for dist in _VERSIONED:
        try:
            parts.append(f"{dist}=={metadata.version(dist)}")
        except metadata.PackageNotFoundError:
            parts.append(f"{dist}==missing")
    return ";".join(parts)


def _source_files() -> list[Path]:
    return [SOURCE_DIR / f"{unit}.cpp" for unit in UNITS] + [SOURCE_DIR / h for h in _HEADERS]


def exporter_source_digest() -> str:
    """Hash of the exporter's C++ sources (names and contents)."""
    parts: list[bytes | str] = []
    for path in _source_files():
        parts += [path.name, path.read_bytes()]
    return cache.content_key(*parts)


def _include_flags() -> list[str]:
    inc = _cmeel_prefix() / "include"
    return [
        f"-I{p}" for p in (inc, inc / "urdfdom_headers", inc / "urdfdom", inc / "eigen3", _casadi_dir() / "include")
    ]


def _library_dirs() -> list[Path]:
    return [_cmeel_prefix() / "lib", _casadi_dir()]


def _compile_commands(obj_dir: Path, output: Path) -> tuple[list[list[str]], list[str]]:
    """Per-group compile commands (writing each group's source into ``obj_dir``) and the link command."""
    cxx = _compiler()
    base = [cxx, *_FLAGS, *(f"-D{d}" for d in _DEFINITIONS), f"-I{SOURCE_DIR}", *_include_flags()]
    compiles, objects = [], []
    for k, group in enumerate(GROUPS):
        source = obj_dir / f"group{k}.cpp"
        source.write_text("".join(f'#include "{unit}.cpp"\n' for unit in group))
        objects.append(str(obj_dir / f"group{k}.o"))
        compiles.append(base + ["-c", str(source), "-o", objects[-1]])
    link = [cxx, *objects, "-o", str(output)]
    link += [f"-L{d}" for d in _library_dirs()] + [f"-l{lib}" for lib in _LIBS]
    return compiles, link


def exporter_key() -> str:
    """Hash of everything the compiled exporter depends on, and of nothing that depends on the install location.

    It covers the sources, the compiler's identity, the flags, definitions and
    libraries, and the versions of the packages whose headers and libraries go
    into the build.
    """
    return cache.content_key(
        exporter_source_digest(),
        toolchain_id(_compiler()),
        " ".join(_FLAGS + _DEFINITIONS + _LIBS),
        repr(GROUPS),
        _versions(),
        length=16,
    )


def exporter_path() -> Path:
    """Where the compiled exporter for the installed versions lives (it may not exist yet)."""
    return cache_dir() / "bin" / f"pin_casadi_export-{exporter_key()}"


#: Memory one compiler process of the exporter may need (measured peak: 3.7 GB, for the group of four).
UNIT_MEMORY_GB = 4.0


def _available_memory_gb() -> float | None:
    try:
        with open("/proc/meminfo") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) / 1e6
    except (OSError, ValueError, IndexError):
        pass
    return None


def _build_jobs() -> int:
    """Parallel compiles: ``$FEASIBILITY_BUILD_JOBS``, else as many as cores and available memory allow."""
    env = os.environ.get("FEASIBILITY_BUILD_JOBS")
    if env:
        try:
            jobs = int(env)
        except ValueError:
            jobs = 0
        if jobs < 1:
            raise NativeBuildError(
                f"FEASIBILITY_BUILD_JOBS = {env!r}: not a positive integer; give the number of parallel compiles, e.g. 2"
            )
        return jobs
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    jobs = min(cores, len(GROUPS))
    memory = _available_memory_gb()
    if memory is not None:
        jobs = min(jobs, int(memory // UNIT_MEMORY_GB))
    return max(1, jobs)


class BuildStopped(KeyboardInterrupt):
    """A build was stopped by a signal (SIGTERM or SIGINT).

    It derives from :class:`KeyboardInterrupt`, so that it unwinds like Ctrl-C:
    every ``finally`` block runs (temporary files are removed, locks released)
    and ordinary ``except Exception`` handlers do not swallow it.

    Parameters
    ----------
    signum
        The signal's number.
    """

    def __init__(self, signum: int):
        super().__init__(f"build stopped by signal {signum}")
        self.signum = signum


def _stop_group(proc: subprocess.Popen) -> None:
    """Terminate the process group of ``proc`` (the compiler driver and its ``cc1plus``)."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
    except ProcessLookupError:
        return
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        with_kill = getattr(signal, "SIGKILL", signal.SIGTERM)
        try:
            os.killpg(proc.pid, with_kill)
        except ProcessLookupError:
            pass
        proc.wait()


def run_build(
    stages: Sequence[Sequence[Sequence[str]]],
    *,
    label: str,
    jobs: int = 1,
    progress_s: float = PROGRESS_INTERVAL_S,
    report: Callable[[str], None] | None = None,
) -> float:
    """Run build commands stage by stage, the commands of a stage in parallel, each in its own process group.

    Every ``progress_s`` seconds a line with the elapsed time goes to
    ``report`` (stderr by default). If a command fails, or the build is
    interrupted (SIGTERM or SIGINT, as :class:`BuildStopped`, when called from
    the main thread; ``KeyboardInterrupt`` otherwise), every running command's
    process group is terminated before the exception propagates.

    Parameters
    ----------
    stages
        Lists of commands; stage ``k + 1`` starts when every command of stage ``k`` succeeded.
    label
        What is being built, for the messages.
    jobs
        Commands of one stage that run at the same time.
    progress_s
        Seconds between two progress lines.
    report
        Receives each progress line; defaults to printing to stderr.

    Returns
    -------
    float
        Elapsed wall time [s].

    Raises
    ------
    NativeBuildError
        If a command cannot be started or exits non-zero (its last lines are in the message).
    BuildStopped
        If SIGTERM or SIGINT arrived during the build.
    """
    emit = report or (lambda line: print(line, file=sys.stderr, flush=True))
    start = time.monotonic()
    running: list[tuple[subprocess.Popen, Path, list[str]]] = []
    in_main = threading.current_thread() is threading.main_thread()
    previous: dict[int, Any] = {}
    received: list[int] = []

    def on_signal(signum: int, frame: object) -> None:
        # only noted here: raising at once could interrupt Popen after the fork, before the
        # new compiler is in ``running``, and leave it behind
        received.append(signum)

    if in_main:
        for signum in (signal.SIGTERM, signal.SIGINT):
            if signal.getsignal(signum) is not signal.SIG_IGN:
                previous[signum] = signal.signal(signum, on_signal)
    total = sum(len(stage) for stage in stages)
    done = 0
    next_report = start + progress_s
    try:
        with tempfile.TemporaryDirectory(prefix="ptc-build-log-") as log_dir:
            for stage in stages:
                pending = [list(cmd) for cmd in stage]
                while pending or running:
                    if received:
                        raise BuildStopped(received[0])
                    while pending and len(running) < max(1, jobs):
                        cmd = pending.pop(0)
                        err_path = Path(log_dir, f"{done + len(running)}.err")
                        with open(err_path, "wb") as err:
                            try:
                                proc = subprocess.Popen(
                                    cmd, stdout=subprocess.DEVNULL, stderr=err, start_new_session=True
                                )
                            except OSError as exc:
                                raise NativeBuildError(f"building {label}: cannot run {cmd[0]!r}: {exc}") from exc
                        running.append((proc, err_path, cmd))
                    time.sleep(0.05)
                    for item in list(running):
                        proc, err_path, cmd = item
                        if proc.poll() is None:
                            continue
                        running.remove(item)
                        if proc.returncode != 0:
                            tail = "\n".join(err_path.read_text(errors="replace").strip().splitlines()[-15:])
                            raise NativeBuildError(
                                f"building {label}: {Path(cmd[0]).name} exited with {proc.returncode}:\n{tail}"
                            )
                        done += 1
                    now = time.monotonic()
                    if now >= next_report:
                        emit(f"[feasibility] building {label}: {now - start:.0f} s elapsed, {done}/{total} steps done")
                        next_report = now + progress_s
            if received:  # came while the last command finished
                raise BuildStopped(received[0])
    except BaseException as exc:
        for proc, _, _ in running:
            _stop_group(proc)
        if isinstance(exc, KeyboardInterrupt):
            signum = getattr(exc, "signum", int(signal.SIGINT))
            emit(f"[feasibility] building {label}: stopped by signal {signum}; compiler processes ended")
        raise
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    return time.monotonic() - start


def build_exporter(force: bool = False) -> Path:
    """Compile the exporter if it is not cached (or its cached copy is damaged), and return its path.

    Parameters
    ----------
    force
        Rebuild even when a whole cached binary exists.

    Raises
    ------
    NativeBuildError
        If no compiler or header is found, or compilation fails (the compiler's
        last lines are in the message).
    """
    target = exporter_path()

    def build(tmp: Path) -> None:
        jobs = _build_jobs()
        msg = f"building the Pinocchio-casadi exporter ({len(GROUPS)} compiler processes, {jobs} at a time; once per machine)"
        print(f"[feasibility] {msg} ...", file=sys.stderr, flush=True)
        obj_dir = cache.temporary_dir(target, "obj")
        try:
            compiles, link = _compile_commands(obj_dir, tmp)
            elapsed = run_build([compiles, [link]], label="the exporter", jobs=jobs)
        finally:
            shutil.rmtree(obj_dir, ignore_errors=True)
        print(f"[feasibility] exporter built in {elapsed:.0f} s: {target}", file=sys.stderr, flush=True)

    return cache.build_file(target, build, force=force)


def _runtime_env() -> dict[str, str]:
    env = dict(os.environ)
    dirs = [str(d) for d in _library_dirs()]
    if env.get("LD_LIBRARY_PATH"):
        dirs.append(env["LD_LIBRARY_PATH"])
    env["LD_LIBRARY_PATH"] = os.pathsep.join(dirs)
    return env


def run_exporter(urdf_path: Path, out_dir: Path, gravity: tuple[float, float, float]) -> None:
    """Export the dynamics of ``urdf_path`` as serialized casadi Functions into ``out_dir``.

    Parameters
    ----------
    urdf_path
        Robot description.
    out_dir
        Directory that receives ``M.casadi``, ``C.casadi``, ``G.casadi``,
        ``aba.casadi``, ``rnea.casadi`` and ``info.txt``.
    gravity
        Gravity vector in the base frame [m/s^2].
    """
    exe = build_exporter()
    out_dir.mkdir(parents=True, exist_ok=True)
    cmd = [str(exe), str(urdf_path), str(out_dir), *(repr(float(g)) for g in gravity)]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=_runtime_env())
    if proc.returncode != 0:
        raise NativeBuildError(f"exporting {urdf_path} failed: {proc.stderr.strip()}")


def main(argv: Sequence[str] | None = None) -> int:
    """Build the exporter ahead of time (``python -m feasibility.native``).

    Parameters
    ----------
    argv
        Command-line arguments (``sys.argv[1:]`` when ``None``).
    """
    parser = argparse.ArgumentParser(prog="python -m feasibility.native", description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="rebuild even if a cached build exists")
    parser.add_argument(
        "--write-shipped",
        metavar="DIR",
        help="export the built-in robots' functions into DIR (the package's robots/exported when regenerating them)",
    )
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        print(build_exporter(force=args.force))
        if args.write_shipped:
            from .dynamics import write_shipped

            for path in write_shipped(Path(args.write_shipped)):
                print(path)
    except NativeBuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"error: the build was stopped by signal {signum}; nothing was cached, run again to build", file=sys.stderr)
        return 128 + int(signum)
    return 0


if __name__ == "__main__":
    sys.exit(main())
