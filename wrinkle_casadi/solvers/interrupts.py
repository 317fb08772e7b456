"""Ctrl-C (and the command line's SIGTERM) inside CasADi's iterative solvers.

CasADi's rootfinders and Ipopt look for a pending signal between their iterations and
run Python's handler there, but they turn the ``KeyboardInterrupt`` it raises into a
failure of their own: a ``RuntimeError`` whose message ends in ``KeyboardInterrupt``
(rootfinders) or the status ``NonIpopt_Exception_Thrown`` (Ipopt).  Caught as a failed
solve, the interrupt would be lost: a path would halve its step and go on.  Every call
of such a solver runs inside :func:`interruptible`, which gives the interrupt back.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager
from typing import Iterator

SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def interruptible() -> Iterator[None]:
    """Run a CasADi solver call so that a signal handled inside it raises ``KeyboardInterrupt`` after it.

    Each Python-level handler of ``SIGINT`` and ``SIGTERM`` is wrapped for the block so
    that it notes its call before running; a noted signal raises ``KeyboardInterrupt``
    when the block ends, whether the solver returned or raised.  Ignored or default
    signals are left as they are, and outside the main thread (where handlers cannot be
    set) the block runs unwrapped.

    >>> import os, signal
    >>> previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # Python's own handler
    >>> try:
    ...     with interruptible():
    ...         try:  # a solver that swallows the interrupt
    ...             os.kill(os.getpid(), signal.SIGINT)
    ...         except KeyboardInterrupt:
    ...             pass
    ... except KeyboardInterrupt:
    ...     print("given back")
    given back
    >>> _ = signal.signal(signal.SIGINT, previous)
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    previous = {number: signal.getsignal(number) for number in SIGNALS}

    def wrap(handler):
        def noting(number, frame):
            noted.append(number)
            handler(number, frame)
        return noting

    for number, handler in previous.items():
        if callable(handler):
            signal.signal(number, wrap(handler))
    try:
        yield
    except BaseException:
        _restore(previous)
        if noted:
            raise KeyboardInterrupt from None
        raise
    _restore(previous)
    if noted:
        raise KeyboardInterrupt


def _restore(previous: dict) -> None:
    for number, handler in previous.items():
        if callable(handler):
            signal.signal(number, handler)
