"""Parameter sweeps: a grid or a list of cases, one path or one solve each, in parallel.

A sweep file (TOML, see ``docs/sweeps.md``) names the cases and what to compute::

    [base]                      # keys of a case file: aspect, delta, M, nodes, ...
    aspect = 8
    nodes = 41
    fluid_density = 0.2
    [grid]                      # cartesian product of lists (or [[cases]] tables)
    delta = [1.2, 1.5]
    M = [0.5, 1.0]
    [run]
    kind = "path"               # or "solve" (a load key in [base]/[grid]/[[cases]])
    control = "fluid-level"
    max_volume_ratio = 3.0
    at_volume_ratio = [1.5, 2.0]

:func:`run_sweep` computes every case that is not finished yet, in local processes
(``spawn`` context: each worker builds its own :class:`~wrinkle_casadi.membrane.Membrane`
from the case's options, since CasADi objects cannot be pickled), in-process with
``workers=1``, or on a Dask cluster given a scheduler address.  Each case's file
(``cases/<id>.npz``: a ``Branch`` for paths, a ``Result`` for solves) is written
atomically by its worker as soon as it is done; a case is finished when its file exists,
loads and holds the same case (and control or load).  A summary table
(``summary.csv``, written atomically) has one row per case, and ``sweep.nc`` the same as
an xarray ``Dataset`` over the grid (:func:`load`; written when xarray is installed).

Reading the spec and the summary needs no CasADi: the computing modules are imported by
the worker, inside :func:`run_case`.

The modules: :mod:`~wrinkle_casadi.sweep.spec` (the sweep file, its cases and ids),
:mod:`~wrinkle_casadi.sweep.rows` (the summary columns of a finished case),
:mod:`~wrinkle_casadi.sweep.store` (case files, finished cases, ``summary.csv``),
:mod:`~wrinkle_casadi.sweep.dataset` (``sweep.nc``),
:mod:`~wrinkle_casadi.sweep.lock` (``.sweep.lock`` and ``sweep.json``),
:mod:`~wrinkle_casadi.sweep.worker` (one case, in a worker),
:mod:`~wrinkle_casadi.sweep.executors` (in-process, local process pool, Dask),
:mod:`~wrinkle_casadi.sweep.progress` (the progress callback and bar) and
:mod:`~wrinkle_casadi.sweep.run` (:func:`run_sweep`).  This package holds their public names.

>>> sweep = parse_spec({"base": {"nodes": 21}, "grid": {"delta": [1.2, 1.5]},
...                     "run": {"kind": "solve", "solver": "newton"}, "cases": []})
Traceback (most recent call last):
...
wrinkle_casadi.errors.InputError: sweep <dict>: give [grid] or [[cases]], not both
>>> sweep = parse_spec({"base": {"nodes": 21, "pressure": 0.3}, "grid": {"delta": [1.2, 1.5]},
...                     "run": {"kind": "solve"}})
>>> [case.id for case in sweep.cases]
['delta=1.2', 'delta=1.5']
"""

from __future__ import annotations

from .dataset import DATASET, load, to_dataset
from .executors import THREAD_VARIABLES, default_workers
from .lock import LOCK, STATE
from .progress import Progress, progress_bar
from .rows import at_load, locate, result_columns, summary_columns
from .run import SweepReport, run_sweep
from .spec import (
    AT_KEYS,
    CONTROLS,
    ID_CHARACTERS,
    KINDS,
    MAX_CASES,
    MAX_ID_LENGTH,
    PATH_DEFAULTS,
    PATH_FINGERPRINT,
    PATH_RUN_KEYS,
    RUN_KEYS,
    SECTIONS,
    SOLVE_DEFAULTS,
    SOLVE_RUN_KEYS,
    SOLVERS,
    Sweep,
    SweepCase,
    case_id,
    load_spec,
    parse_spec,
)
from .store import CASES, SUMMARY, case_file, finished_row, read_summary, write_summary
from .worker import run_case

__all__ = [
    "DATASET", "load", "to_dataset", "AT_KEYS", "CASES", "CONTROLS", "ID_CHARACTERS", "KINDS", "LOCK", "MAX_CASES", "MAX_ID_LENGTH", "PATH_DEFAULTS",
    "PATH_FINGERPRINT", "PATH_RUN_KEYS", "RUN_KEYS", "SECTIONS", "SOLVE_DEFAULTS", "SOLVE_RUN_KEYS", "SOLVERS",
    "STATE", "SUMMARY", "THREAD_VARIABLES", "Progress", "Sweep", "SweepCase", "SweepReport", "at_load", "case_file",
    "case_id", "default_workers", "finished_row", "load_spec", "locate", "parse_spec", "progress_bar",
    "read_summary", "result_columns", "run_case", "run_sweep", "summary_columns", "write_summary",
]
