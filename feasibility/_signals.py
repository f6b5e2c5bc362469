"""Ctrl-C and SIGTERM where they would be lost or noisy.

``python -m feasibility.report`` spends seconds importing its numerical
libraries before :func:`feasibility.cli.run_cli` takes over the signals; an
interrupt in that time would otherwise print an import traceback
(:func:`quiet_until_main`). casadi runs Python's signal handlers inside
IPOPT's iterations and turns what they raise into a failed solve, and the
program goes on as if nothing had happened (:func:`deferred_signals`).
casadi's Python layer also loses what a handler raises while it converts
arguments (its typemaps call Python helpers and drop their exceptions), so
the commands' handlers run outside it (:func:`outside_casadi`).
Imports nothing heavy, so that it can run first.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from types import FrameType
from typing import Any, Callable, Iterator

__all__ = ["quiet_until_main", "deferred_signals", "outside_casadi"]

#: Delay before a signal that came inside casadi's Python layer is sent again [s].
RETRY_S = 0.005


def _leave(signum: int, frame: object) -> None:
    print("interrupted" if signum == signal.SIGINT else "terminated", file=sys.stderr, flush=True)
    raise SystemExit(128 + signum)


def quiet_until_main() -> None:
    """Exit with one line (130 for SIGINT, 143 for SIGTERM) until :func:`feasibility.cli.run_cli` installs its handlers."""
    signal.signal(signal.SIGINT, _leave)
    signal.signal(signal.SIGTERM, _leave)


@contextlib.contextmanager
def deferred_signals(signums: tuple[int, ...] = (signal.SIGINT, signal.SIGTERM)) -> Iterator[Callable[[], None]]:
    """Hold ``signums`` over a block of solver calls that would swallow them, and deliver them after.

    Inside the block a signal is only recorded. The function yielded (call it
    after each solve) and the end of the block put the handlers back and, if
    a signal came, raise it again, so that the handler that was in place
    runs as it would have (``KeyboardInterrupt`` for Ctrl-C, exit 130 in a
    command). A solve under way when the signal comes finishes first. Outside
    the main thread, and for a signal that is ignored, nothing changes.

    Parameters
    ----------
    signums
        The signals held (default SIGINT and SIGTERM).

    Yields
    ------
    Callable[[], None]
        Delivers a signal that came, if one did; call it after each solve.
    """
    if threading.current_thread() is not threading.main_thread():
        yield lambda: None
        return
    previous = {s: signal.getsignal(s) for s in signums}
    held = [s for s in signums if previous[s] not in (signal.SIG_IGN, None)]
    came: list[int] = []

    def record(signum: int, frame: object) -> None:
        came.append(signum)

    def restore() -> None:
        for s in held:
            signal.signal(s, previous[s])
        held.clear()

    def deliver() -> None:
        if came:
            restore()
            signal.raise_signal(came[0])

    for s in held:
        signal.signal(s, record)
    try:
        yield deliver
        deliver()
    finally:
        restore()


def _inside_casadi(frame: FrameType | None) -> bool:
    """Whether ``frame`` or one of its callers is casadi's own Python code."""
    casadi = sys.modules.get("casadi")
    where = getattr(casadi, "__file__", None)
    if where is None:
        return False
    root = os.path.dirname(where) + os.sep
    while frame is not None:
        if frame.f_code.co_filename.startswith(root):
            return True
        frame = frame.f_back
    return False


def outside_casadi(handler: Callable[[int, Any], Any]) -> Callable[[int, Any], Any]:
    """A signal handler that runs ``handler`` only once casadi's Python layer has returned.

    casadi converts the arguments of its functions and operators with Python
    helpers called from C++, and drops what they raise: a ``KeyboardInterrupt``
    raised there is lost, and the program goes on (measured: 12 of 40
    interrupts during symbolic arithmetic with numpy operands). Where the
    signal finds casadi's code on the stack, the returned handler does
    nothing but send the signal again :data:`RETRY_S` later, until it finds
    the program outside casadi; there ``handler`` runs. A long casadi call
    (an IPOPT solve, an evaluation) thus ends before the signal acts on it.

    Parameters
    ----------
    handler
        The handler to run, as for :func:`signal.signal`.
    """

    def run(signum: int, frame: Any) -> Any:
        if _inside_casadi(frame):
            retry = threading.Timer(RETRY_S, os.kill, (os.getpid(), signum))
            retry.daemon = True
            retry.start()
            return None
        return handler(signum, frame)

    run.__wrapped__ = handler  # type: ignore[attr-defined]
    return run
