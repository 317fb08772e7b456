"""A Ctrl-C that lands inside CasADi's rootfinder or Ipopt reaches the caller as a KeyboardInterrupt.

CasADi runs Python's signal handler between its iterations and turns the interrupt into a
failure of its own (a RuntimeError, or Ipopt's NonIpopt_Exception_Thrown), which a solver
loop would take for a failed solve.
"""

from __future__ import annotations

import os
import signal
import threading
import time

import casadi as ca
import numpy as np
import pytest

from wrinkle_casadi.solvers.interrupts import interruptible

SIZE = 3000


@pytest.fixture(autouse=True)
def python_sigint():
    """SIGINT raising KeyboardInterrupt, as Python sets it up unless it starts with SIGINT ignored
    (a shell's background job)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def rootfinder() -> ca.Function:
    x, p = ca.SX.sym("x", SIZE), ca.SX.sym("p")
    return ca.rootfinder("rf", "newton", ca.Function("r", [x, p], [ca.sin(x) * x + x**3 - p]), {"max_iter": 50})


def ipopt() -> ca.Function:
    x = ca.SX.sym("x", 2000)
    objective = ca.sum1((x - 1) ** 4) + ca.sum1(ca.sin(x) * ca.cos(3 * x))
    return ca.nlpsol("s", "ipopt", {"x": x, "f": objective},
                     {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-30, "max_iter": 10000}})


def calls_until_interrupted(call) -> tuple[int, bool]:
    """Call ``call`` inside :func:`interruptible` again and again while a SIGINT arrives after 0.3 s.

    Returns the number of calls that failed (a RuntimeError or an unsuccessful status) and
    whether a KeyboardInterrupt ended the loop within 30 s.
    """
    failures = 0
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    deadline = time.monotonic() + 30.0
    try:
        while time.monotonic() < deadline:
            try:
                with interruptible():
                    ok = call()
            except RuntimeError:
                ok = False
            failures += not ok
    except KeyboardInterrupt:
        return failures, True
    finally:
        timer.cancel()
    return failures, False


def test_an_interrupt_inside_the_rootfinder_is_given_back():
    solver, start = rootfinder(), ca.DM.ones(SIZE) * 0.5
    failures, interrupted = calls_until_interrupted(lambda: solver(start, 1.0) is not None)
    assert interrupted and failures == 0


def test_an_interrupt_inside_ipopt_is_given_back():
    solver = ipopt()

    def call() -> bool:
        solver(x0=0)
        return bool(solver.stats()["success"])

    failures, interrupted = calls_until_interrupted(call)
    assert interrupted and failures == 0


def test_without_a_signal_the_block_changes_nothing():
    handlers = {number: signal.getsignal(number) for number in (signal.SIGINT, signal.SIGTERM)}
    with interruptible():
        value = float(np.asarray(rootfinder()(ca.DM.ones(SIZE) * 0.5, 1.0))[0, 0])
    assert value**3 + np.sin(value) * value == pytest.approx(1.0)
    assert {number: signal.getsignal(number) for number in handlers} == handlers  # restored
    with pytest.raises(ZeroDivisionError), interruptible():  # other errors pass through
        1 / 0
    assert signal.getsignal(signal.SIGINT) is handlers[signal.SIGINT]

