"""Build and run the native Pinocchio-casadi exporter.

Pinocchio's casadi interface is C++ template code
(``pinocchio/autodiff/casadi.hpp``): the ``pin`` wheel ships its headers but
no Python bindings for it. The toolkit therefore carries one C++ program,
``native/pin_casadi_export.cpp``, that loads a URDF, casts the model to the
``casadi::SX`` scalar, runs ``crba``, ``computeCoriolisMatrix``,
``computeGeneralizedGravity``, ``aba`` and ``rnea`` symbolically, and writes
each result as a serialized :class:`casadi.Function`.

The program is compiled once per machine on first use (about three minutes
at ``-O0``) into the cache directory and reused afterwards; its cache key
covers the source, the compiler and the exact ``pin`` and ``casadi`` versions,
which are pinned in ``pyproject.toml`` because the serialized functions and
the templates must match. ``python -m feasibility.native`` builds it ahead of
time.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import logging
import os
import shutil
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Iterator

from .errors import NativeBuildError

__all__ = ["cache_dir", "exporter_path", "exporter_key", "build_exporter", "run_exporter", "locked"]

log = logging.getLogger(__name__)

SOURCE = Path(__file__).with_name("native") / "pin_casadi_export.cpp"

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
_LIBS = ("pinocchio_parsers", "pinocchio_default", "urdfdom_model", "casadi")


def cache_dir() -> Path:
    """Root of the toolkit's cache: ``$FEASIBILITY_CACHE_DIR`` or ``~/.cache/ptc-feasibility``."""
    root = os.environ.get("FEASIBILITY_CACHE_DIR")
    path = Path(root) if root else Path.home() / ".cache" / "ptc-feasibility"
    path.mkdir(parents=True, exist_ok=True)
    return path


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


def _versions() -> str:
    parts = []
    for dist in ("pin", "casadi", "cmeel-eigen", "cmeel-urdfdom-headers"):
        try:
            parts.append(f"{dist}=={metadata.version(dist)}")
        except metadata.PackageNotFoundError:
            parts.append(f"{dist}==missing")
    return ";".join(parts)


def _compile_command(output: Path) -> list[str]:
    prefix, ca_dir = _cmeel_prefix(), _casadi_dir()
    inc = prefix / "include"
    cmd = [_compiler(), "-O0", "-std=c++17", "-w"]
    cmd += [f"-D{d}" for d in _DEFINITIONS]
    for path in (inc, inc / "urdfdom_headers", inc / "urdfdom", inc / "eigen3", ca_dir / "include"):
        cmd.append(f"-I{path}")
    cmd += [str(SOURCE), "-o", str(output)]
    cmd += [f"-L{prefix / 'lib'}", f"-L{ca_dir}"]
    cmd += [f"-l{lib}" for lib in _LIBS]
    cmd += [f"-Wl,-rpath,{prefix / 'lib'}", f"-Wl,-rpath,{ca_dir}"]
    return cmd


def exporter_key() -> str:
    """Hash of everything the compiled exporter depends on."""
    h = hashlib.sha256()
    h.update(SOURCE.read_bytes())
    h.update(_versions().encode())
    # the source enters by content, not by path, so checkouts of the same source share the build;
    # the include and library folders stay in the key because the binary links against them (rpath)
    cmd = [part for part in _compile_command(Path("out")) if part != str(SOURCE)]
    h.update(" ".join(cmd).encode())
    return h.hexdigest()[:16]


def exporter_path() -> Path:
    """Where the compiled exporter for the installed versions lives (it may not exist yet)."""
    return cache_dir() / "bin" / f"pin_casadi_export-{exporter_key()}"


@contextlib.contextmanager
def locked(path: Path) -> Iterator[None]:
    """Hold an exclusive file lock (shared by processes) while in the block.

    Parameters
    ----------
    path
        The lock file (created if missing).
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def build_exporter(force: bool = False) -> Path:
    """Compile the exporter if it is not cached yet, and return its path.

    Parameters
    ----------
    force
        Rebuild even when a cached binary exists.

    Raises
    ------
    NativeBuildError
        If no compiler or header is found, or compilation fails (the compiler's
        last lines are in the message).
    """
    target = exporter_path()
    with locked(target.with_suffix(".lock")):
        if target.exists() and not force:
            return target
        cmd = _compile_command(target.with_suffix(".tmp"))
        msg = "building the Pinocchio-casadi exporter (one-off, about 3 minutes)"
        log.info(msg)
        print(f"[feasibility] {msg} ...", file=sys.stderr, flush=True)
        start = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            tail = "\n".join(proc.stderr.strip().splitlines()[-15:])
            raise NativeBuildError(f"compiling {SOURCE.name} failed:\n{tail}")
        target.with_suffix(".tmp").rename(target)
        elapsed = time.perf_counter() - start
        print(f"[feasibility] exporter built in {elapsed:.0f} s: {target}", file=sys.stderr, flush=True)
    return target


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
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise NativeBuildError(f"exporting {urdf_path} failed: {proc.stderr.strip()}")


def main() -> int:
    """Build the exporter ahead of time (``python -m feasibility.native``)."""
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        print(build_exporter())
    except NativeBuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
