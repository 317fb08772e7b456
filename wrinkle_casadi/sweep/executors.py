"""Where the cases run: in this process, in a local ``spawn`` process pool, or on Dask.

Each executor calls :func:`~wrinkle_casadi.sweep.worker.run_case` on every task and hands
each outcome to ``finish`` as it arrives.
"""

from __future__ import annotations

import contextlib
import os
import signal
import uuid
from typing import Any, Callable

from ..errors import InputError
from .worker import _one_line, _worker_init, run_case

THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _pool_context():
    import multiprocessing

    return multiprocessing.get_context("spawn")


def _run_serial(tasks: list[dict], finish: Callable[[dict], None]) -> None:
    """In this process.  A Ctrl-C that a solver turned into an error still stops the sweep."""
    import threading

    interrupted: list[bool] = []
    previous = None
    if threading.current_thread() is threading.main_thread():
        def handler(signum: int, frame: Any) -> None:
            interrupted.append(True)
            raise KeyboardInterrupt
        previous = signal.signal(signal.SIGINT, handler)
    try:
        for task in tasks:
            outcome = run_case(task)
            if interrupted:
                raise KeyboardInterrupt
            finish(outcome)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _single_threaded_children() -> Any:
    """Start workers with one BLAS/OpenMP thread each (unless the user set the variables).

    Each case is sequential; two workers whose NumPy each starts a BLAS thread per core
    oversubscribe the cores (measured: no speed-up at all on two cores, 1.7x with one
    thread each).  The variables are read when a worker loads NumPy, so they are set in
    this process's environment only while the workers are started.
    """
    added = [name for name in THREAD_VARIABLES if name not in os.environ]
    for name in added:
        os.environ[name] = "1"
    try:
        yield
    finally:
        for name in added:
            os.environ.pop(name, None)


def _run_pool(tasks: list[dict], workers: int, finish: Callable[[dict], None]) -> None:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    executor = ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context(), initializer=_worker_init)
    futures: dict = {}
    try:
        with _single_threaded_children():  # spawn starts the workers in submit
            futures = {executor.submit(run_case, task): task for task in tasks}
        for future in as_completed(futures):
            task = futures[future]
            try:
                outcome = future.result()
            except Exception as exc:  # noqa: BLE001 - a worker that died (BrokenProcessPool) or cannot send
                outcome = {"id": task["id"], "status": "failed", "reason": f"worker: {_one_line(exc)}",
                           "seconds": 0.0}
            finish(outcome)
    except BaseException:
        for future in futures:
            future.cancel()
        for process in list((getattr(executor, "_processes", None) or {}).values()):
            if process.is_alive():
                process.terminate()  # only this pool's own workers
        executor.shutdown(wait=True, cancel_futures=True)
        raise
    executor.shutdown(wait=True)


def _import_dask() -> Any:
    try:
        import dask.distributed
    except ImportError:
        raise InputError("--scheduler needs dask.distributed, which is not installed: "
                         "pip install 'wrinkle_casadi[dask]'") from None
    return dask.distributed


def check_address(scheduler: str, timeout: float = 5.0) -> None:
    """A TCP scheduler address that answers, before a Dask client is made.

    A client whose connection fails stays behind and holds the process 30 s at exit, so
    an address that is not ``host:port`` (with an optional ``tcp://``) or does not accept a
    connection within ``timeout`` is an :class:`~wrinkle_casadi.errors.InputError` first.
    Other protocols (``tls://``, ``inproc://``, ``ucx://``) are left to Dask.
    """
    import socket

    protocol, _, rest = scheduler.rpartition("://")
    if protocol not in ("", "tcp"):
        return
    host, _, port = rest.rpartition(":")
    if not host or not port.isdigit():
        raise InputError(f"--scheduler must be a Dask scheduler address like tcp://host:8786, got {scheduler!r}")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout):
            pass
    except OSError as exc:
        raise InputError(f"cannot connect to the Dask scheduler {scheduler!r}: {exc.strerror or exc}") from None


def _run_dask(tasks: list[dict], scheduler: Any, finish: Callable[[dict], None]) -> None:
    distributed = _import_dask()
    Client, as_completed = distributed.Client, distributed.as_completed
    own = isinstance(scheduler, str)
    if own:
        check_address(scheduler)
        try:
            client = Client(scheduler, timeout=15, set_as_default=False)
        except (OSError, TimeoutError, ValueError, TypeError) as exc:
            raise InputError(f"cannot connect to the Dask scheduler {scheduler!r}: {_one_line(exc)}") from None
    else:
        client = scheduler
    token = uuid.uuid4().hex[:8]
    futures = client.map(run_case, tasks, key=[f"wrinkle-sweep-{token}-{t['id']}" for t in tasks], pure=False)
    by_key = {f.key: t for f, t in zip(futures, tasks)}
    try:
        for future in as_completed(futures, loop=client.loop):
            try:
                outcome = future.result()
            except Exception as exc:  # noqa: BLE001 - a worker that died or a lost task
                outcome = {"id": by_key[future.key]["id"], "status": "failed",
                           "reason": f"dask: {_one_line(exc)}", "seconds": 0.0}
            finish(outcome)
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        if own:
            client.close()


def default_workers() -> int:
    """CPUs this process may use (its affinity on Linux, else the CPU count).

    Returns
    -------
    int
        At least 1.
    """
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1
