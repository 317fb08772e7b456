"""A sweep run: the unfinished cases found, computed by an executor, the summary written."""

from __future__ import annotations

import contextlib
import logging
import os
import time
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from .dataset import DATASET, write_dataset
from .executors import _import_dask, _run_dask, _run_pool, _run_serial, default_workers
from .lock import _check_state, _Lock
from .progress import Progress
from .rows import summary_columns
from .spec import Sweep, load_spec, parse_spec
from .store import SUMMARY, _clean_temporaries, _prepare, case_file, finished_row, write_summary

log = logging.getLogger(__name__)


@dataclass
class SweepReport:
    """What a run did; ``rows`` are the summary rows in case order.

    Attributes
    ----------
    outdir : str
        The output folder.
    summary : str
        The path of ``summary.csv``.
    columns : list of str
        Its columns.
    rows : list of dict
        Its rows, in case order.
    computed, skipped : list of str
        Ids of the cases computed by this run, and of those finished by an earlier one.
    failed : dict of str to str
        Id and reason of each case that failed.
    seconds : dict of str to float
        Seconds of each computed case, in its worker.
    processes : dict of str to int
        Process id of the worker of each computed case.
    wall_seconds : float
        Seconds of the whole run.
    workers : int or str
        The local processes, or the Dask scheduler.
    """

    outdir: str
    summary: str
    columns: list[str]
    rows: list[dict[str, Any]]
    computed: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)  # finished by an earlier run
    failed: dict[str, str] = field(default_factory=dict)
    seconds: dict[str, float] = field(default_factory=dict)  # per computed case, in its worker
    processes: dict[str, int] = field(default_factory=dict)  # process id of the worker of each computed case
    wall_seconds: float = 0.0
    workers: int | str = 1

    @property
    def cases(self) -> int:
        """The number of cases of the sweep."""
        return len(self.rows)


HEARTBEAT = ".sweep.alive"  # touched by a sweep on Dask, so that its workers know it is alive
BEAT = 2.0  # seconds between touches
STALE_AFTER = 30.0  # seconds without a touch after which a Dask task stops


@contextlib.contextmanager
def _heartbeat(path: str):
    """Touch ``path`` every ``BEAT`` seconds while the block runs (a daemon thread); remove it after."""
    import threading

    stop = threading.Event()

    def beat() -> None:
        while True:
            try:
                with open(path, "a"):
                    os.utime(path, None)
            except OSError:
                pass
            if stop.wait(BEAT):
                return

    thread = threading.Thread(target=beat, name="sweep-heartbeat", daemon=True)
    thread.start()
    try:
        yield path
    finally:
        stop.set()
        thread.join(5)
        try:
            os.unlink(path)
        except OSError:
            pass


def run_sweep(spec: str | os.PathLike | Sweep | dict, outdir: str | os.PathLike, *, workers: int | None = None,
              scheduler: Any = None, progress: Progress | None = None) -> SweepReport:
    """Compute every unfinished case of ``spec`` and write ``outdir/summary.csv``.

    A case is finished when its file ``cases/<id>.npz`` exists, loads and holds the same
    case (and control, or load and solver); finished cases are read, not computed again.
    A case that fails is a ``failed: ...`` row.  Ctrl-C (``KeyboardInterrupt``): the
    workers are stopped, the finished cases stay saved, the summary is written with the
    other cases as ``not run``, and the ``KeyboardInterrupt`` is raised again.

    Parameters
    ----------
    spec : str, os.PathLike, Sweep or dict
        A sweep file, a :class:`~wrinkle_casadi.sweep.spec.Sweep` or a dictionary of its
        tables.
    outdir : str or os.PathLike
        The output folder (made if missing).
    workers : int, optional
        Local processes (default: the CPUs available; ``1`` runs in this process).
    scheduler : str or distributed.Client, optional
        A Dask scheduler address or client, instead of local processes.
    progress : Progress, optional
        ``progress(done, total, failed, case_id, status)``, called once at the start
        (``case_id`` ``None``) and after each case.

    Returns
    -------
    SweepReport
        What the run did.

    Raises
    ------
    InputError
        For a bad sweep, bad ``workers``, both ``workers`` and ``scheduler``, Dask missing,
        an output folder that cannot be written, another sweep running in it, or one with
        other ``[run]`` settings.
    KeyboardInterrupt
        After Ctrl-C, once the summary is written.
    """
    began = time.perf_counter()
    if isinstance(spec, Sweep):
        sweep = spec
    elif isinstance(spec, dict):
        sweep = parse_spec(spec)
    else:
        sweep = load_spec(spec)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise InputError(f"workers must be an integer >= 1, got {workers!r}")
    if workers is not None and scheduler is not None:
        raise InputError("give --workers (local processes) or --scheduler (Dask), not both")
    if scheduler is not None:
        _import_dask()  # before anything is written
    outdir = os.fspath(outdir)
    _prepare(outdir)
    files = os.path.abspath(outdir)  # workers (Dask) may run in another folder
    columns = summary_columns(sweep)
    summary = os.path.join(outdir, SUMMARY)
    with _Lock(outdir):
        _check_state(sweep, outdir)
        _clean_temporaries(outdir)
        report = SweepReport(outdir=outdir, summary=summary, columns=columns, rows=[])
        rows: dict[str, dict[str, Any]] = {}
        tasks = []
        for case in sweep.cases:
            path = case_file(files, case)
            row = finished_row(sweep, case, path)
            if row is not None:
                rows[case.id] = row
                report.skipped.append(case.id)
            else:
                tasks.append({"id": case.id, "kind": sweep.kind, "options": case.options, "run": sweep.run,
                              "file": path, "at": [list(a) for a in sweep.at]})
        total = len(sweep.cases)
        if progress:
            progress(len(rows), total, 0, None, "start")

        def finish(outcome: dict[str, Any]) -> None:
            ident = outcome["id"]
            if outcome["status"] == "done":
                rows[ident] = outcome["row"]
                report.computed.append(ident)
                report.seconds[ident] = outcome["seconds"]
                report.processes[ident] = outcome.get("pid", 0)
            else:
                rows[ident] = {"termination": f"failed: {outcome['reason']}"}
                report.failed[ident] = outcome["reason"]
            if progress:
                progress(len(rows), total, len(report.failed), ident, outcome["status"])

        count = default_workers() if workers is None else workers
        count = max(1, min(count, len(tasks)))
        report.workers = "dask" if scheduler is not None else count
        try:
            if not tasks:
                pass
            elif scheduler is not None:
                with _heartbeat(os.path.join(files, HEARTBEAT)) as beat:
                    for task in tasks:  # a case on Dask stops when this sweep's heartbeat does
                        task.update(heartbeat=beat, stale_after=STALE_AFTER)
                    _run_dask(tasks, scheduler, finish)
            elif count == 1:
                _run_serial(tasks, finish)
            else:
                _run_pool(tasks, count, finish)
        except KeyboardInterrupt:
            report.rows = _ordered_rows(sweep, rows)
            write_summary(summary, columns, report.rows)
            _write_dataset(outdir, sweep, columns, report.rows)
            _clean_temporaries(outdir)
            raise
        report.rows = _ordered_rows(sweep, rows)
        write_summary(summary, columns, report.rows)
        _write_dataset(outdir, sweep, columns, report.rows)
    report.wall_seconds = time.perf_counter() - began
    return report


def _write_dataset(outdir: str, sweep: Sweep, columns: list[str], rows: list[dict[str, Any]]) -> None:
    """``sweep.nc`` beside ``summary.csv`` (:mod:`~wrinkle_casadi.sweep.dataset`; skipped without xarray)."""
    written = write_dataset(os.path.join(outdir, DATASET), sweep.parameter_names, columns, rows,
                            {"source": str(sweep.source), "kind": sweep.kind}, [c.parameters for c in sweep.cases],
                            sweep.at)
    if written is None:
        log.info("xarray is not installed: %s not written (summary.csv holds the same table)", DATASET)


def _ordered_rows(sweep: Sweep, rows: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for case in sweep.cases:
        # the case's own values last: a solve's result column named as a swept load repeats it
        row = {**rows.get(case.id, {"termination": "not run"}), "case": case.id, **case.parameters}
        out.append(row)
    return out
