"""Signals that casadi's Python layer would swallow (feasibility._signals.outside_casadi)."""

from __future__ import annotations

import signal
import threading
import time

import casadi as ca
import numpy as np
import pytest

from feasibility._signals import outside_casadi


class _Stop(BaseException):
    pass


def _raise_stop(signum: int, frame: object) -> None:
    raise _Stop()


@pytest.mark.parametrize("signame", ["SIGINT", "SIGTERM"])
def test_a_signal_during_casadi_arithmetic_with_numpy_operands_is_never_lost(signame: str) -> None:
    # casadi converts each numpy operand with Python helpers called from C++ and drops what they raise:
    # with the handler as it is, 12 of 40 such interrupts were lost (the loop ran on). Sent at 30 staggered
    # times into that arithmetic, every signal must reach the wrapped handler. It waits for a moment outside
    # casadi's frames, rare in this loop (at most 0.74 s measured, on a loaded machine); 3 s is the bound
    # checked, and each trial runs until its signal has come (or 6 s), so that none reaches the next.
    if threading.current_thread() is not threading.main_thread():
        pytest.skip("signal handlers are installed from the main thread only")
    signum = getattr(signal, signame)
    previous = signal.signal(signum, outside_casadi(_raise_stop))
    a = np.linspace(0.0, 1.0, 7)
    lost, delays = 0, []
    try:
        for trial in range(30):
            sent: list[float] = []
            timer = threading.Timer(0.02 + 0.005 * trial, lambda: (sent.append(time.perf_counter()),
                                                                   signal.pthread_kill(threading.main_thread().ident, signum)))
            start = time.perf_counter()
            try:
                timer.start()
                y = ca.SX.sym("x", 7)
                while time.perf_counter() - start < 6.0:
                    y = ca.sin(y) * 0.5 - a + 2.0 * a
                lost += 1
            except _Stop:
                delays.append(time.perf_counter() - sent[0])
            finally:
                timer.cancel()
    finally:
        signal.signal(signum, previous)
    assert lost == 0
    assert max(delays) < 3.0, max(delays)


def test_outside_casadi_runs_the_handler_at_once_where_casadi_is_not_on_the_stack() -> None:
    seen: list[int] = []
    wrapped = outside_casadi(lambda signum, frame: seen.append(signum))
    wrapped(signal.SIGINT, None)
    import sys

    wrapped(signal.SIGTERM, sys._getframe())
    assert seen == [signal.SIGINT, signal.SIGTERM]
