"""Command-line plumbing shared by ``feasibility.bounds``, ``feasibility.report`` and ``feasibility.verify``.

Every command selects a robot (``--robot NAME`` or ``--urdf PATH``), a box
(``--box NAME``, ``--box-file FILE.toml``, per-field overrides) and optionally
reads a ``--config FILE.toml`` with ``[robot]``, ``[box]`` and command tables.
Errors of the toolkit become one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
import threading
import tomllib
import warnings
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from . import _json
from ._signals import outside_casadi
from .box import ConstraintBox, Shown, box_fields, read_box_table, toml_text
from .errors import BoxError, FeasibilityError, InputError
from .paper.boxes import box_for
from .robot import BUILTIN_ROBOTS, Robot

__all__ = ["add_robot_arguments", "load_config", "robot_and_box", "run_cli", "progress_printer"]


def add_robot_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the robot, box and config options to a parser.

    Parameters
    ----------
    parser
        The command's argument parser.
    """
    g = parser.add_argument_group("robot and constraint box")
    g.add_argument("--robot", help=f"built-in robot: {', '.join(BUILTIN_ROBOTS)}")
    g.add_argument("--urdf", type=Path, help="path of a fixed-base URDF (instead of --robot)")
    g.add_argument("--gravity", type=float, help="gravity magnitude [m/s^2] for --urdf (default 9.81)")
    g.add_argument("--box", help="named box (the paper's boxes, or 'urdf' for the description's limits)")
    g.add_argument("--box-file", type=Path, help="TOML file with a [box] table (fields theta_min ... u_max)")
    for prefix, unit in (("theta", "rad"), ("nu", "rad/s"), ("u", "N m")):
        for end in ("min", "max"):
            g.add_argument(
                f"--{prefix}-{end}", type=_floats, metavar="X[,X...]",
                help=f"override {prefix}_{end} [{unit}] (one value for all joints, or one per joint)",
            )
    g.add_argument(
        "--lock-joints", nargs="+", metavar="NAME[=VALUE]",
        help="hold these joints fixed (at VALUE [rad] or [m]; default 0, or the nearest limit), e.g. a gripper",
    )
    g.add_argument("--config", type=Path, help="TOML file with [robot], [box] and command tables")
    parser.add_argument("-v", "--verbose", action="store_true", help="log details")


def _floats(text: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected comma-separated finite numbers, got {text!r}")
    return values


#: Tables of a config file and the keys each may hold (``None``: checked by the box reader).
CONFIG_TABLES: dict[str, frozenset[str] | None] = {
    "robot": frozenset({"name", "urdf", "gravity", "lock_joints"}),
    "box": None,
    "report": frozenset({"T"}),
}


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _toml(value: Any) -> Shown:
    return Shown(toml_text(value))


def load_config(path: Path | None) -> dict[str, Any]:
    """Parse and check a TOML config file.

    Only the tables of :data:`CONFIG_TABLES` and their keys are accepted;
    numbers must be TOML numbers (not strings or booleans).

    Parameters
    ----------
    path
        The file, or ``None`` (gives an empty dict).

    Raises
    ------
    InputError
        If the file is missing, not TOML, empty, or has an unknown table or
        key or a value of the wrong kind; the message names the file and the
        field as written there.
    """
    if path is None:
        return {}
    try:
        config = tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError("--config", str(path), "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError("--config", str(path), f"cannot be read: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError("--config", str(path), f"not valid TOML: {exc}") from None
    if not config:
        raise InputError("--config", str(path), "is empty; give a [robot] table (name or urdf) and optionally [box]")
    for table, value in config.items():
        if table not in CONFIG_TABLES:
            raise InputError(f"{path}: {table}", _toml(value),
                             f"unknown table; use {', '.join(f'[{t}]' for t in CONFIG_TABLES)}")
        if not isinstance(value, dict):
            raise InputError(f"{path}: {table}", _toml(value), f"give a [{table}] table")
        keys = CONFIG_TABLES[table]
        for key in value:
            if keys is not None and key not in keys:
                raise InputError(f"{path} [{table}] {key}", _toml(value[key]),
                                 f"unknown field; use one of {', '.join(sorted(keys))}")
    robot = config.get("robot", {})
    for key in ("name", "urdf"):
        if key in robot and (not isinstance(robot[key], str) or not robot[key]):
            raise InputError(f"{path} [robot] {key}", _toml(robot[key]), "give a non-empty string in quotes")
    if "gravity" in robot and not (_is_number(robot["gravity"]) and robot["gravity"] >= 0):
        raise InputError(f"{path} [robot] gravity", _toml(robot["gravity"]),
                         "give a finite non-negative number [m/s^2] (no quotes)")
    if "lock_joints" in robot:
        locks = robot["lock_joints"]
        ok = (isinstance(locks, list) and all(isinstance(x, str) for x in locks)) or (
            isinstance(locks, dict) and all(_is_number(v) for v in locks.values()))
        if not ok:
            raise InputError(f"{path} [robot] lock_joints", _toml(locks),
                             'give a list of joint names ["a", "b"] or a table of values {a = 0.0}')
    box = config.get("box", {})
    if "preset" in box and not isinstance(box["preset"], str):
        raise InputError(f"{path} [box] preset", _toml(box["preset"]), "give a box name in quotes")
    report = config.get("report", {})
    if "T" in report:
        T = report["T"]
        if not (_is_number(T) or (isinstance(T, list) and T and all(_is_number(x) for x in T))):
            raise InputError(f"{path} [report] T", _toml(T), "give a number or a list of numbers [s] (no quotes)")
    return config


def _lock_arguments(items: Sequence[str]) -> dict[str, float | None]:
    """``--lock-joints`` words (``NAME`` or ``NAME=VALUE``) as name -> value (``None``: the default)."""
    locks: dict[str, float | None] = {}
    for item in items:
        name, sep, text = item.partition("=")
        value = None
        if sep:
            try:
                value = float(text)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise InputError("--lock-joints", item, "give NAME or NAME=VALUE with VALUE a finite number [rad] or [m]")
        locks[name] = value
    return locks


def robot_and_box(args: argparse.Namespace, config: dict[str, Any]) -> tuple[Robot, ConstraintBox]:
    """The robot and box the command line and config select (command line wins).

    The box is built in layers: the named box (``--box`` or ``[box] preset``;
    by default the robot's default box), then the config's ``[box]`` fields,
    then ``--box-file``, then the per-field options. Limits the description
    lacks (an ``effort`` or ``velocity`` of zero) may be given by any later
    layer.

    Parameters
    ----------
    args
        Parsed arguments (from a parser set up by :func:`add_robot_arguments`).
    config
        Parsed config file (:func:`load_config`).
    """
    rcfg = config.get("robot", {})
    name = args.robot or rcfg.get("name")
    urdf = args.urdf
    if urdf is None and "urdf" in rcfg:
        # a relative path in a config file is relative to that file's folder
        urdf = Path(rcfg["urdf"])
        if not urdf.is_absolute() and args.config is not None:
            urdf = Path(args.config).resolve().parent / urdf
    if name and urdf:
        raise InputError("--robot/--urdf", (name, str(urdf)), "give one of them, not both")
    cli_locks = getattr(args, "lock_joints", None)
    locks = _lock_arguments(cli_locks) if cli_locks else rcfg.get("lock_joints")
    if urdf is not None:
        gravity = args.gravity if args.gravity is not None else float(rcfg.get("gravity", 9.81))
        robot = Robot.from_urdf(urdf, gravity_m_s2=gravity, lock_joints=locks)
    elif name:
        robot = Robot.from_name(name, lock_joints=locks)
    else:
        raise InputError("--robot", Shown(repr(args.robot) if args.robot is not None else "not given"),
                         f"give --robot NAME ({', '.join(BUILTIN_ROBOTS)}) or --urdf PATH")
    n, joint_names = robot.n, robot.joint_names
    box_name = args.box or config.get("box", {}).get("preset")
    layers: list[tuple[dict[str, Any], str | None, str | None]] = []  # (fields, where, flag)
    table = {k: v for k, v in config.get("box", {}).items() if k != "preset"}
    if table:
        layers.append((table, f"{args.config} [box]", None))
    if args.box_file is not None:
        data, where = read_box_table(args.box_file)
        layers.append((data, where, None))
    overrides = {}
    for prefix in ("theta", "nu", "u"):
        for end in ("min", "max"):
            value = getattr(args, f"{prefix}_{end}", None)
            if value is not None:
                overrides[f"{prefix}_{end}"] = value
    if overrides:
        layers.append((overrides, None, "overrides"))
    try:
        # the paper's box names and the paper's default box of a built-in robot; else the description's limits
        base: ConstraintBox | dict[str, Any] = box_for(robot, box_name)
    except BoxError:
        # a description without some limit: later layers may give them
        if box_name not in (None, "urdf") or not layers:
            raise
        base = robot.description_limits()
    if isinstance(base, ConstraintBox) and not layers:
        return robot, base
    fields: ConstraintBox | dict[str, Any] = base
    for data, where, flag in layers[:-1]:
        fields = _as_flags(box_fields, flag, data, data, n, fields, where=where)
    label = base.name if isinstance(base, ConstraintBox) else "urdf"
    source = base.source if isinstance(base, ConstraintBox) else f"limits of {(robot.source_path or robot.urdf_path).name}"
    for data, _, flag in layers:
        label = data.get("name", f"{label}+overrides" if flag else "custom")
        source = data.get("source", source if flag else "")
    data, where, flag = layers[-1]
    box = _as_flags(ConstraintBox.from_mapping, flag, data, data, n, base=fields, where=where, name=label,
                    source=source, joint_names=joint_names)
    if box_name is None:
        robot.check_box(box)
    return robot, box


def _as_flags(build: Callable[..., Any], flag: str | None, given: Mapping[str, Any], *args: Any, **kwargs: Any) -> Any:
    """``build(*args, **kwargs)``; for command-line overrides, name the option (``--u-max``) in errors about it."""
    try:
        return build(*args, **kwargs)
    except BoxError as exc:
        if flag is None or exc.name.split("/")[0] not in given:
            raise
        raise BoxError("/".join("--" + part.replace("_", "-") for part in exc.name.split("/")),
                       exc.value, exc.hint, exc.joint) from None


def progress_printer(enabled: bool = True) -> Callable[[str], None]:
    """A progress callback printing ``[feasibility] message`` lines to stderr.

    Parameters
    ----------
    enabled
        Whether to print at all.
    """

    def say(message: str) -> None:
        if enabled:
            print(f"[feasibility] {message}", file=sys.stderr, flush=True)

    return say


def run_cli(main: Callable[[Sequence[str] | None], int], argv: Sequence[str] | None = None) -> int:
    """Run a command's ``main``, turning toolkit errors into one-line messages and exit status 2.

    Parameters
    ----------
    main
        The command's entry point, taking the argument list.
    argv
        Arguments (``None``: ``sys.argv[1:]``).
    """
    warnings.simplefilter("default")
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s: %(message)s")

    def showwarning(message, category, filename, lineno, file=None, line=None):  # noqa: ANN001
        print(f"warning: {message}", file=sys.stderr)

    warnings.showwarning = showwarning
    previous = None
    if threading.current_thread() is threading.main_thread():
        # SIGTERM unwinds like Ctrl-C, so that partial outputs are removed on the way out
        # outside_casadi: what a handler raises inside casadi's Python layer is lost there
        previous = signal.signal(signal.SIGTERM, outside_casadi(_on_sigterm))
        signal.signal(signal.SIGINT, outside_casadi(signal.default_int_handler))
    try:
        return main(argv)
    except FeasibilityError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except _Terminated:
        print("terminated", file=sys.stderr)
        return 143
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class _Terminated(BaseException):
    """Raised in the main thread by SIGTERM (see :func:`run_cli`)."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise _Terminated()


def dump_json(obj: Any) -> str:
    """JSON text of an object (numpy scalars and arrays converted; NaN refused).

    Parameters
    ----------
    obj
        The object.
    """
    return _json.dumps(obj, indent=2, nonfinite="error")
