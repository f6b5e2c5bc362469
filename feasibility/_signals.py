"""Ctrl-C and SIGTERM where they would be lost or noisy.

``python -m feasibility.report`` spends seconds importing its numerical
libraries before :func:`feasibility.cli.run_cli` takes over the signals; an
interrupt in that time would otherwise print an import traceback
(:func:`quiet_until_main`). casadi runs Python's signal handlers inside
IPOPT's iterations and turns what they raise into a failed solve, and the
program goes on as if nothing had happened (:func:`deferred_signals`).
Imports nothing heavy, so that it can run first.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from typing import Callable, Iterator

__all__ = ["quiet_until_main", "deferred_signals"]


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
