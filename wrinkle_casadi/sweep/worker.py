"""One case in a worker: build its membrane, compute it, save its file, return its row.

The computing modules (and so CasADi) are imported inside :func:`_compute`, in the worker.
"""

from __future__ import annotations

import logging
import os
import signal
import time
from typing import Any

from ..config import build_case, build_load
from ..errors import WrinkleError
from ..model.controls import control_of
from ..results.branch import Branch
from ..results.result import Result
from .rows import result_columns
from .spec import _control

log = logging.getLogger(__name__)


def _one_line(exc: BaseException) -> str:
    """The message on one line; the exception's type is added unless it is one of ours."""
    text = " ".join(str(exc).split())
    if isinstance(exc, WrinkleError) and text:
        return text
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _compute(task: dict[str, Any]) -> Branch | Result:
    """The branch or result of one case (imports CasADi)."""
    from ..membrane import Membrane

    options, run = task["options"], task["run"]
    case, _ = build_case(options)
    membrane = Membrane(case, compiled=run["compiled"])
    if task["kind"] == "solve":
        return membrane.solve(build_load(options), options["solver"])
    from ..path import follow

    control = _control(run, case.fluid_density)
    to = run["to"]
    if to is not None and control_of(control).ratio:
        to = to * membrane.prestretch_volume
    branch = follow(membrane, control, to=to, max_volume_ratio=run["max_volume_ratio"],
                    max_radius=run["max_radius"], max_steps=run["max_steps"], ds=run["ds"],
                    max_volume_step=run["max_volume_step"])
    if branch.termination == "interrupted":  # Ctrl-C inside the path: the case is not finished
        raise KeyboardInterrupt
    return branch


def run_case(task: dict[str, Any]) -> dict[str, Any]:
    """Compute one case, save its file and return its summary row (runs in a worker).

    ``task`` is a plain dictionary, so it can be sent to a process or a Dask worker; the
    worker builds its own membrane.  Any error becomes a failed outcome; only Ctrl-C
    propagates.

    Parameters
    ----------
    task : dict
        ``id``, ``kind``, ``options``, ``run``, ``file`` and ``at`` of the case.

    Returns
    -------
    dict
        ``id``, ``pid`` and ``seconds``, with ``status="done"`` and the ``row``, or
        ``status="failed"`` and the ``reason`` on one line.

    Raises
    ------
    KeyboardInterrupt
        On Ctrl-C, or when the path was interrupted (the case is not finished).
    """
    began = time.perf_counter()
    out: dict[str, Any] = {"id": task["id"], "pid": os.getpid()}
    stop = _watch_heartbeat(task)
    try:
        obj = _compute(task)
        obj.save(task["file"], overwrite=True)
        out.update(status="done", row=result_columns(obj, task["kind"], [tuple(a) for a in task["at"]]))
    except ParentGone:
        out.update(status="failed", reason="the sweep that sent this case stopped (its heartbeat went stale)")
    except Exception as exc:  # noqa: BLE001 - a failed case is a row, never the end of the sweep
        log.debug("case %s failed", task["id"], exc_info=True)
        out.update(status="failed", reason=_one_line(exc))
    finally:
        if stop is not None:
            stop.set()
    out["seconds"] = time.perf_counter() - began
    return out


class ParentGone(BaseException):
    """Raised in a Dask task whose sweep stopped: its heartbeat file went stale."""


def _watch_heartbeat(task: dict[str, Any]):
    """For a task sent by a sweep on Dask: end the computation when the sweep's heartbeat stops.

    The sweep touches ``task["heartbeat"]`` (a file in its output folder, which the
    workers see) every few seconds.  A daemon thread checks the file's age; past
    ``task["stale_after"]`` seconds it raises :class:`ParentGone` in the computing
    thread (at its next Python instruction), so a worker does not compute for a sweep
    that was killed.  Returns the thread's stop event, or ``None`` without a heartbeat.
    """
    path = task.get("heartbeat")
    if not path:
        return None
    import ctypes
    import threading

    stop, target = threading.Event(), threading.get_ident()
    stale_after = float(task.get("stale_after", 30.0))

    def watch() -> None:
        while not stop.wait(min(1.0, stale_after / 4)):
            try:
                age = time.time() - os.path.getmtime(path)
            except OSError:
                age = float("inf")
            if age > stale_after and not stop.is_set():
                ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(target), ctypes.py_object(ParentGone))
                return

    threading.Thread(target=watch, name="heartbeat-watch", daemon=True).start()
    return stop


PARENT_POLL = 1.0  # seconds between a local worker's checks that its parent is alive


def _worker_init() -> None:
    """Local workers ignore Ctrl-C (the parent stops them and keeps what is saved) and end with their parent.

    On Linux the kernel sends the worker SIGTERM when the parent dies
    (``PR_SET_PDEATHSIG``); everywhere, a daemon thread ends the worker when its parent
    process changes (the parent was killed, even by SIGKILL).
    """
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    try:
        import ctypes

        ctypes.CDLL(None).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_POLL)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()
