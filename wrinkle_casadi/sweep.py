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
(``summary.csv``, written atomically) has one row per case.

Reading the spec and the summary needs no CasADi: the computing modules are imported by
the worker, inside :func:`run_case`.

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

import contextlib
import csv
import difflib
import hashlib
import io
import itertools
import json
import logging
import math
import os
import re
import shutil
import signal
import sys
import tempfile
import time
import uuid
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from .config import KNOWN_KEYS, LOAD_KEYS, build_case, build_load, check_keys, normalise_key, read_toml
from .errors import InputError, ResultFileError, WrinkleError
from .results.branch import Branch
from .results.result import Result

log = logging.getLogger(__name__)

SECTIONS = ("base", "grid", "cases", "run")
KINDS = ("path", "solve")
CONTROLS = ("pressure", "volume", "fluid-level", "fluid-volume")  # path.CONTROLS (path needs CasADi)
SOLVERS = ("newton", "ipopt")
# named loads of a path: run key -> the quantity along the branch
AT_KEYS = {"at_pressure": "pressure", "at_volume_ratio": "volume_ratio", "at_fluid_level": "fluid_level",
           "at_fluid_volume_ratio": "fluid_volume_ratio"}
PATH_RUN_KEYS = ("kind", "control", "to", "max_volume_ratio", "max_radius", "max_steps", "ds", "compiled", *AT_KEYS)
SOLVE_RUN_KEYS = ("kind", "solver", "compiled")
RUN_KEYS = tuple(dict.fromkeys(PATH_RUN_KEYS + SOLVE_RUN_KEYS))
# run settings that change a path (the named loads only change the summary)
PATH_FINGERPRINT = ("control", "to", "max_volume_ratio", "max_radius", "max_steps", "ds")
PATH_DEFAULTS = {"control": None, "to": None, "max_volume_ratio": None, "max_radius": None, "max_steps": 200,
                 "ds": 0.05, "compiled": False}
SOLVE_DEFAULTS = {"solver": "newton", "compiled": False}
ID_CHARACTERS = re.compile(r"[^A-Za-z0-9._=+-]")
MAX_ID_LENGTH = 120
MAX_CASES = 100_000
SUMMARY = "summary.csv"
STATE = "sweep.json"
LOCK = ".sweep.lock"
CASES = "cases"
THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


# ---------------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class SweepCase:
    """One case of a sweep: its id, the swept values and the merged options."""

    id: str
    parameters: dict[str, Any]  # the values of the sweep's parameter columns (None: not given)
    options: dict[str, Any]  # [base] < [grid] value or [[cases]] table, plus the run's solver


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file."""

    source: str
    kind: str
    run: dict[str, Any]
    cases: tuple[SweepCase, ...]
    parameter_names: tuple[str, ...]
    at: tuple[tuple[str, float], ...] = ()  # (quantity, value) of the named loads of a path
    fluid: bool = False  # some case has a fluid
    notes: tuple[str, ...] = ()

    def fingerprint(self) -> dict[str, Any]:
        """The run settings that change what a case computes (stored in ``sweep.json``)."""
        out: dict[str, Any] = {"kind": self.kind}
        if self.kind == "path":
            out.update({k: self.run[k] for k in PATH_FINGERPRINT})
        return out


def _where(source: str) -> str:
    return f"sweep file {source!r}" if source != "<dict>" else "sweep <dict>"


def _hint(key: str, allowed: Sequence[str]) -> str:
    close = difflib.get_close_matches(key, allowed, n=1)
    return f"; did you mean {close[0]!r}?" if close else f"; allowed: {', '.join(allowed)}"


def _scalar(value: Any) -> bool:
    return isinstance(value, (bool, int, float, str))


def _normalised(table: dict[str, Any], where: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = normalise_key(str(key))
        if name in out:
            raise InputError(f"key {name!r} given twice in {where} (as '-' and '_' spellings)")
        out[name] = value
    return out


def _format_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def case_id(parameters: dict[str, Any]) -> str:
    """A stable, filesystem-safe id from ``{key: value}``: ``delta=1.2_M=0.5``.

    Characters other than letters, digits and ``. _ = + -`` become ``-``; an id longer
    than 120 characters is cut and ends with a hash of the full one.

    >>> case_id({"delta": 1.2, "M": 0.5, "energy": "standard"})
    'delta=1.2_M=0.5_energy=standard'
    """
    text = "_".join(f"{key}={_format_value(value)}" for key, value in parameters.items())
    safe = ID_CHARACTERS.sub("-", text) or "case"
    if len(safe) > MAX_ID_LENGTH:
        safe = safe[: MAX_ID_LENGTH - 13] + "~" + hashlib.sha1(text.encode()).hexdigest()[:12]
    return safe


def _check_options_table(table: dict[str, Any], where: str, scalars: bool) -> dict[str, Any]:
    options = _normalised(table, where)
    check_keys(options, where)
    if scalars:
        for key, value in options.items():
            if not _scalar(value):
                raise InputError(f"key {key!r} in {where} must be a single value, got {value!r}"
                                 + ("; sweep it in [grid]" if isinstance(value, list) else ""))
    return options


def _positive_number(run: dict[str, Any], key: str, where: str, allow_zero: bool = False) -> None:
    value = run.get(key)
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{key} in {where} must be a number, got {value!r}")
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise InputError(f"{key} in {where} must be a positive finite number, got {value!r}")
    run[key] = float(value)


def _check_run(table: Any, where: str) -> tuple[str, dict[str, Any], tuple[tuple[str, float], ...]]:
    if table is None:
        raise InputError(f"{where} has no [run] table: add [run] with kind = \"path\" or \"solve\"")
    if not isinstance(table, dict):
        raise InputError(f"[run] in {where} must be a table, got {table!r}")
    run = _normalised(table, f"[run] of {where}")
    kind = run.get("kind")
    if kind is None:
        raise InputError(f"[run] of {where} needs kind = \"path\" or \"solve\"")
    if kind not in KINDS:
        raise InputError(f"kind in [run] of {where} must be one of {', '.join(KINDS)}, got {kind!r}")
    allowed = PATH_RUN_KEYS if kind == "path" else SOLVE_RUN_KEYS
    for key in run:
        if key not in allowed:
            if key in RUN_KEYS:
                raise InputError(f"key {key!r} in [run] of {where} is for {'solve' if kind == 'path' else 'path'} "
                                 f"sweeps, not {kind} sweeps")
            if key in KNOWN_KEYS:
                raise InputError(f"key {key!r} in [run] of {where} is a case key: put it in [base] or [grid]")
            raise InputError(f"unknown key {key!r} in [run] of {where}{_hint(key, allowed)}")
    out = dict(PATH_DEFAULTS if kind == "path" else SOLVE_DEFAULTS)
    out.update({k: v for k, v in run.items() if k not in AT_KEYS})
    rwhere = f"[run] of {where}"
    if not isinstance(out["compiled"], bool):
        raise InputError(f"compiled in {rwhere} must be true or false, got {out['compiled']!r}")
    at: list[tuple[str, float]] = []
    if kind == "solve":
        if out["solver"] not in SOLVERS:
            raise InputError(f"solver in {rwhere} must be one of {', '.join(SOLVERS)}, got {out['solver']!r}")
        return kind, out, ()
    if out["control"] is not None and out["control"] not in CONTROLS:
        raise InputError(f"control in {rwhere} must be one of {', '.join(CONTROLS)}, got {out['control']!r}")
    for key in ("to", "max_volume_ratio", "max_radius", "ds"):
        _positive_number(out, key, rwhere)
    steps = out["max_steps"]
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise InputError(f"max_steps in {rwhere} must be an integer >= 1, got {steps!r}")
    for key, quantity in AT_KEYS.items():
        if key not in run:
            continue
        values = run[key] if isinstance(run[key], list) else [run[key]]
        if not values:
            raise InputError(f"{key} in {rwhere} is an empty list")
        for value in values:
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"{key} in {rwhere} must be a list of finite numbers, got {run[key]!r}")
        if quantity == "fluid_volume_ratio" and out["control"] != "fluid-volume":
            raise InputError(f"{key} in {rwhere} needs control = \"fluid-volume\" (the fluid volume is known "
                             "only along a fluid-volume path)")
        if len(set(values)) != len(values):
            raise InputError(f"{key} in {rwhere} has repeated values: {run[key]!r}")
        at += [(quantity, float(v)) for v in values]
    return kind, out, tuple(at)


def _resolve_file(options: dict[str, Any], folder: str | None) -> dict[str, Any]:
    """A relative ``thickness_file`` made absolute, so that workers elsewhere find it too."""
    value = options.get("thickness_file")
    if isinstance(value, str) and value and not os.path.isabs(value):
        options = {**options, "thickness_file": os.path.abspath(os.path.join(folder or os.getcwd(), value))}
    return options


def parse_spec(data: dict[str, Any], source: str = "<dict>", folder: str | None = None) -> Sweep:
    """A :class:`Sweep` from the TOML tables of a sweep file; raises :class:`InputError`.

    ``folder`` is where a relative ``thickness_file`` is looked for (the sweep file's
    folder; the working folder if ``None``).  Every case is built with
    :func:`~wrinkle_casadi.config.build_case` (and its load with ``build_load``), so a bad
    value fails here, before anything is computed, with the case's id in the message.
    """
    where = _where(source)
    if not isinstance(data, dict):
        raise InputError(f"{where} must be a table of tables, got {type(data).__name__}")
    for key, value in data.items():
        if key not in SECTIONS:
            extra = " (case keys go in [base])" if normalise_key(str(key)) in KNOWN_KEYS else ""
            raise InputError(f"unknown section {key!r} in {where}{_hint(str(key), SECTIONS)}{extra}")
    kind, run, at = _check_run(data.get("run"), where)
    base_table = data.get("base", {})
    if not isinstance(base_table, dict):
        raise InputError(f"[base] in {where} must be a table, got {base_table!r}")
    base = _check_options_table(base_table, f"[base] of {where}", scalars=True)
    if "grid" in data and "cases" in data:
        raise InputError(f"{where}: give [grid] or [[cases]], not both")
    entries: list[tuple[dict[str, Any], str | None]] = []  # (own values, explicit id)
    if "grid" in data:
        grid_table = data["grid"]
        if not isinstance(grid_table, dict):
            raise InputError(f"[grid] in {where} must be a table of lists, got {grid_table!r}")
        grid = _check_options_table(grid_table, f"[grid] of {where}", scalars=False)
        if not grid:
            raise InputError(f"[grid] of {where} is empty: give lists of values, e.g. delta = [1.2, 1.5]")
        for key, values in grid.items():
            if not isinstance(values, list):
                raise InputError(f"[grid] key {key!r} in {where} must be a list of values, got {values!r} "
                                 "(put single values in [base])")
            if not values:
                raise InputError(f"[grid] key {key!r} in {where} is an empty list")
            if not all(_scalar(v) for v in values):
                raise InputError(f"[grid] key {key!r} in {where} must list single values, got {values!r}")
            if len({(type(v), v) for v in values}) != len(values):
                raise InputError(f"[grid] key {key!r} in {where} has repeated values: {values!r}")
        names = tuple(grid)
        count = math.prod(len(v) for v in grid.values())
        if count > MAX_CASES:
            raise InputError(f"[grid] of {where} has {count} cases, more than {MAX_CASES}: split the sweep")
        entries = [(dict(zip(names, combo)), None) for combo in itertools.product(*grid.values())]
    elif "cases" in data:
        tables = data["cases"]
        if not isinstance(tables, list) or not all(isinstance(t, dict) for t in tables):
            raise InputError(f"cases in {where} must be [[cases]] tables, got {tables!r}")
        if not tables:
            raise InputError(f"[[cases]] in {where} is empty")
        for number, table in enumerate(tables, 1):
            table = dict(table)
            explicit = table.pop("id", None)
            cwhere = f"[[cases]] number {number} of {where}"
            if explicit is not None and (not isinstance(explicit, str) or not explicit
                                         or ID_CHARACTERS.search(explicit) or len(explicit) > MAX_ID_LENGTH):
                raise InputError(f"id in {cwhere} must be a name of letters, digits and . _ = + - "
                                 f"(at most {MAX_ID_LENGTH}), got {explicit!r}")
            own = _check_options_table(table, cwhere, scalars=True)
            if not own and explicit is None:
                raise InputError(f"{cwhere} is empty: give case keys (or an id)")
            entries.append((own, explicit))
        names = tuple(dict.fromkeys(k for own, _ in entries for k in own))
    else:
        raise InputError(f"{where} names no cases: add a [grid] table of lists or [[cases]] tables")
    if kind == "path":
        for own, _ in entries:
            loads = [k for k in LOAD_KEYS if k in own or k in base]
            if loads:
                raise InputError(f"{where}: a path sweep takes [run] control, not a load ({', '.join(loads)})")
            if "solver" in own or "solver" in base:
                raise InputError(f"{where}: solver is a key of solve sweeps (paths use arclength continuation)")
    cases: list[SweepCase] = []
    seen: dict[str, int] = {}
    notes: list[str] = []
    fluid = False
    for number, (own, explicit) in enumerate(entries, 1):
        ident = explicit or case_id(own)
        if ident in seen:
            raise InputError(f"{where}: cases {seen[ident]} and {number} have the same id {ident!r}")
        seen[ident] = number
        given = {**base, **own}
        options = _resolve_file(given, folder)
        if kind == "solve":
            options.setdefault("solver", run["solver"])
        try:
            case, case_notes = build_case(options)
            if kind == "solve":
                load = build_load(options)
                load.check_against(case)
                if options["solver"] not in SOLVERS:
                    raise InputError(f"solver must be one of {', '.join(SOLVERS)}, got {options['solver']!r}")
            else:
                control = run["control"] or ("fluid-level" if case.fluid_density is not None else "pressure")
                if control.startswith("fluid") and case.fluid_density is None:
                    raise InputError(f"a {control} path needs a positive fluid_density, got none")
        except InputError as exc:
            raise InputError(f"{where}, case {ident}: {exc}") from None
        fluid = fluid or case.fluid_density is not None
        notes += [f"case {ident}: {note}" for note in case_notes]
        cases.append(SweepCase(ident, {k: given.get(k) for k in names}, options))
    return Sweep(source=source, kind=kind, run=run, cases=tuple(cases), parameter_names=names, at=at,
                 fluid=fluid, notes=tuple(notes))


def load_spec(path: str | os.PathLike) -> Sweep:
    """Read and validate a sweep file (TOML); raises :class:`InputError` with one line."""
    path = os.fspath(path)
    data = read_toml(path, "sweep file")
    return parse_spec(data, source=path, folder=os.path.dirname(os.path.abspath(path)))


# ---------------------------------------------------------------------------- one case
def _control(sweep_run: dict[str, Any], fluid_density: float | None) -> str:
    return sweep_run["control"] or ("fluid-level" if fluid_density is not None else "pressure")


def _one_line(exc: BaseException) -> str:
    """The message on one line; the exception's type is added unless it is one of ours."""
    text = " ".join(str(exc).split())
    if isinstance(exc, WrinkleError) and text:
        return text
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _compute(task: dict[str, Any]) -> Branch | Result:
    """The branch or result of one case (imports CasADi)."""
    from .membrane import Membrane

    options, run = task["options"], task["run"]
    case, _ = build_case(options)
    membrane = Membrane(case, compiled=run["compiled"])
    if task["kind"] == "solve":
        return membrane.solve(build_load(options), options["solver"])
    from .path import follow

    control = _control(run, case.fluid_density)
    to = run["to"]
    if to is not None and control in ("volume", "fluid-volume"):
        to = to * membrane.prestretch_volume
    branch = follow(membrane, control, to=to, max_volume_ratio=run["max_volume_ratio"],
                    max_radius=run["max_radius"], max_steps=run["max_steps"], ds=run["ds"])
    if branch.termination == "interrupted":  # Ctrl-C inside the path: the case is not finished
        raise KeyboardInterrupt
    return branch


def run_case(task: dict[str, Any]) -> dict[str, Any]:
    """Compute one case, save its file and return its summary row (runs in a worker).

    ``task`` is a plain dictionary (id, kind, options, run, file, at), so it can be sent
    to a process or a Dask worker; the worker builds its own membrane.  Any error becomes
    ``{"status": "failed", "reason": ...}``; only Ctrl-C propagates.
    """
    began = time.perf_counter()
    out: dict[str, Any] = {"id": task["id"], "pid": os.getpid()}
    try:
        obj = _compute(task)
        obj.save(task["file"], overwrite=True)
        out.update(status="done", row=result_columns(obj, task["kind"], [tuple(a) for a in task["at"]]))
    except Exception as exc:  # noqa: BLE001 - a failed case is a row, never the end of the sweep
        log.debug("case %s failed", task["id"], exc_info=True)
        out.update(status="failed", reason=_one_line(exc))
    out["seconds"] = time.perf_counter() - began
    return out


def _worker_init() -> None:
    """Local workers ignore Ctrl-C: the parent stops them and keeps what is saved."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# ---------------------------------------------------------------------------- summary rows
def _bands(intervals: list[dict]) -> dict[str, Any]:
    text = " ".join(f"{w['kind']}:{float(w['start'])!r}-{float(w['end'])!r}" for w in intervals)
    if not intervals:
        return {"bands": "", "band_start": None, "band_end": None, "band_extent": 0.0}
    return {"bands": text, "band_start": float(min(w["start"] for w in intervals)),
            "band_end": float(max(w["end"] for w in intervals)),
            "band_extent": float(sum(w["end"] - w["start"] for w in intervals))}


def _quantity(branch: Branch, name: str) -> np.ndarray:
    if name == "fluid_volume_ratio":
        if branch.control != "fluid-volume":
            return np.full(len(branch), np.nan)
        return branch.arrays["load"] / branch.prestretch_volume
    return np.asarray(branch.arrays[name], dtype=float)


def locate(values: np.ndarray, target: float) -> tuple[int, float] | None:
    """First ``(k, w)`` along the path with ``values[k] + w (values[k+1] - values[k]) = target``.

    ``0 <= w < 1``; ``None`` if the path never reaches ``target``.

    >>> locate(np.array([0.0, 1.0, 3.0, 2.0]), 2.0)
    (1, 0.5)
    >>> locate(np.array([1.0, 1.2]), 2.0) is None
    True
    """
    for k in range(len(values)):
        if values[k] == target:
            return k, 0.0
        if k + 1 < len(values) and (values[k] - target) * (values[k + 1] - target) < 0:
            return k, float((target - values[k]) / (values[k + 1] - values[k]))
    return None


def at_load(branch: Branch, quantity: str, target: float) -> dict[str, Any] | None:
    """Pressure, volume ratio, fluid level and bands where ``quantity`` first equals ``target``.

    Linear interpolation between the two path points that bracket it; the band ends are
    interpolated too when both points have the same pattern (the same kinds in the same
    order), otherwise the bands of the nearer point are taken.
    """
    found = locate(_quantity(branch, quantity), target)
    if found is None:
        return None
    k, w = found
    j = min(k + 1, len(branch) - 1)
    out: dict[str, Any] = {}
    for name in ("pressure", "volume_ratio", "fluid_level", "fluid_volume_ratio"):
        values = _quantity(branch, name)
        value = float(values[k] + w * (values[j] - values[k])) if w else float(values[k])
        out[name] = None if math.isnan(value) else value
    before, after = branch.wrinkled[k], branch.wrinkled[j]
    if w == 0:
        intervals = before
    elif [b["kind"] for b in before] == [a["kind"] for a in after]:
        intervals = [{"kind": b["kind"], "start": b["start"] + w * (a["start"] - b["start"]),
                      "end": b["end"] + w * (a["end"] - b["end"])} for b, a in zip(before, after)]
    else:
        intervals = before if w <= 0.5 else after
    out.update(_bands(intervals))
    return out


def _at_name(quantity: str, value: float) -> str:
    return f"{quantity}={_format_value(value)}"


def result_columns(obj: Branch | Result, kind: str, at: Sequence[tuple[str, float]] = ()) -> dict[str, Any]:
    """The summary columns of a finished case (NumPy only: works on a loaded file)."""
    if kind == "solve":
        return {"termination": "converged" if obj.converged else "failed: not converged",
                "pressure": float(obj.pressure), "volume_ratio": float(obj.volume_ratio),
                "fluid_level": None if obj.fluid_level is None else float(obj.fluid_level),
                "negative_eigenvalues": int(obj.stability["negative_eigenvalues"]), **_bands(obj.wrinkled)}
    a = obj.arrays
    end_level = float(a["fluid_level"][-1])
    row: dict[str, Any] = {
        "termination": obj.termination, "steps": len(obj) - 1,
        "end_pressure": float(a["pressure"][-1]), "end_volume_ratio": float(a["volume_ratio"][-1]),
        "end_fluid_level": None if math.isnan(end_level) else end_level,
        "limit_points": len(obj.limit_points), "bifurcations": len(obj.bifurcation_points),
    }
    maxima = sorted((lp for lp in obj.limit_points if lp["kind"] == "maximum"), key=lambda lp: lp["between"][0])
    first = maxima[0] if maxima else {}
    for name in ("pressure", "fluid_level", "volume_ratio"):
        value = first.get(name)
        row[f"limit_{name}"] = None if value is None else float(value)
    for quantity, value in at:
        found = at_load(obj, quantity, value)
        name = _at_name(quantity, value)
        for column in _at_columns(quantity):
            row[f"{column}@{name}"] = None if found is None else found[column]
    return row


def _at_columns(quantity: str) -> tuple[str, ...]:
    others = tuple(q for q in ("pressure", "volume_ratio", "fluid_level") if q != quantity)
    return others + ("band_start", "band_end", "band_extent", "bands")


def summary_columns(sweep: Sweep) -> list[str]:
    """The columns of ``summary.csv`` for ``sweep``, in order."""
    columns = ["case", *sweep.parameter_names, "termination"]
    fluid = ["fluid_level"] if sweep.fluid else []
    if sweep.kind == "solve":
        columns += ["pressure", "volume_ratio", *fluid, "negative_eigenvalues",
                    "band_start", "band_end", "band_extent", "bands"]
        return columns
    columns += ["steps", "end_pressure", "end_volume_ratio", *(["end_fluid_level"] if sweep.fluid else []),
                "limit_points", "bifurcations", "limit_pressure", *(["limit_fluid_level"] if sweep.fluid else []),
                "limit_volume_ratio"]
    for quantity, value in sweep.at:
        name = _at_name(quantity, value)
        columns += [f"{c}@{name}" for c in _at_columns(quantity) if sweep.fluid or c != "fluid_level"]
    return columns


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return "" if math.isnan(value) else repr(float(value))
    if isinstance(value, np.integer):
        return str(int(value))
    return str(value)


def write_summary(path: str, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> str:
    """Write the CSV table atomically (temporary file, then rename); returns ``path``."""
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    _write_atomic(path, text.getvalue())
    return path


def read_summary(path: str) -> list[dict[str, str]]:
    """The rows of a ``summary.csv`` as dictionaries of strings."""
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def _write_atomic(path: str, text: str) -> None:
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".tmp", prefix=".summary-")
    try:
        with os.fdopen(fd, "w", newline="") as handle:
            handle.write(text)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # a table to share: the permissions of an ordinary file
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


# ---------------------------------------------------------------------------- the outdir
def case_file(outdir: str, case: SweepCase) -> str:
    return os.path.join(outdir, CASES, f"{case.id}.npz")


def _expected(sweep: Sweep, case: SweepCase) -> tuple[dict, str | dict, str]:
    built, _ = build_case(case.options)
    expected_case = json.loads(json.dumps(built.to_dict()))
    if sweep.kind == "solve":
        return expected_case, build_load(case.options).to_dict(), case.options["solver"]
    return expected_case, _control(sweep.run, built.fluid_density), ""


def finished_row(sweep: Sweep, case: SweepCase, path: str) -> dict[str, Any] | None:
    """The summary row of ``case`` from its file, or ``None`` if it has to be computed.

    Finished means: the file exists and loads, holds the same case, and the same control
    (paths, not interrupted) or the same load and solver (solves).
    """
    if not os.path.exists(path):
        return None
    try:
        obj: Branch | Result = Branch.load(path) if sweep.kind == "path" else Result.load(path)
    except ResultFileError as exc:
        log.info("case %s is recomputed: %s", case.id, exc)
        return None
    expected_case, expected, solver = _expected(sweep, case)
    if obj.case != expected_case:
        log.info("case %s is recomputed: its file holds another case", case.id)
        return None
    if sweep.kind == "path":
        if obj.control != expected or obj.termination == "interrupted" or obj.fixed_load:
            return None
    elif obj.loading != expected or obj.solver != solver:
        return None
    return result_columns(obj, sweep.kind, sweep.at)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class _Lock:
    """``outdir/.sweep.lock``: one sweep at a time in an output folder (stale locks are taken over)."""

    def __init__(self, outdir: str):
        self.path = os.path.join(outdir, LOCK)
        self.held = False

    def __enter__(self) -> "_Lock":
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    with open(self.path) as handle:
                        pid = int(handle.read().strip() or 0)
                except (OSError, ValueError):
                    pid = 0
                if pid and pid != os.getpid() and _pid_alive(pid):
                    raise InputError(f"another sweep (process {pid}) is running in --outdir "
                                     f"{os.path.dirname(self.path)!r}; wait for it or use another folder") from None
                try:
                    os.unlink(self.path)  # stale
                except FileNotFoundError:
                    pass
                continue
            with os.fdopen(fd, "w") as handle:
                handle.write(str(os.getpid()))
            self.held = True
            return self
        raise InputError(f"cannot take the lock {self.path!r}")

    def __exit__(self, *exc: Any) -> None:
        if self.held:
            try:
                os.unlink(self.path)
            except FileNotFoundError:
                pass


def _prepare(outdir: str) -> None:
    folder = os.path.join(outdir, CASES)
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--outdir {outdir!r} cannot be created: {exc.strerror}") from None
    if not os.access(folder, os.W_OK) or not os.access(outdir, os.W_OK):
        raise InputError(f"--outdir {outdir!r} is not writable")


def _clean_temporaries(outdir: str) -> None:
    """Remove half-written ``.npz.tmp`` files of workers that were stopped (under the lock)."""
    folder = os.path.join(outdir, CASES)
    for name in os.listdir(folder):
        if name.endswith(".npz.tmp"):
            try:
                os.unlink(os.path.join(folder, name))
            except OSError:
                pass


def _check_state(sweep: Sweep, outdir: str) -> None:
    path = os.path.join(outdir, STATE)
    state = {"format": "wrinkle_casadi.sweep/1", "run": sweep.fingerprint()}
    if os.path.exists(path):
        try:
            with open(path) as handle:
                stored = json.load(handle)
        except (OSError, json.JSONDecodeError):
            stored = None
        if stored is not None and stored.get("run") != state["run"]:
            old, new = stored.get("run", {}), state["run"]
            changed = ", ".join(f"{k} {old.get(k)!r} -> {new.get(k)!r}" for k in sorted(set(old) | set(new))
                                if old.get(k) != new.get(k))
            raise InputError(f"--outdir {outdir!r} holds a sweep with other [run] settings ({changed}); "
                             "use another --outdir")
    _write_atomic(path, json.dumps(state, indent=1) + "\n")


# ---------------------------------------------------------------------------- running
@dataclass
class SweepReport:
    """What a run did; ``rows`` are the summary rows in case order."""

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
        return len(self.rows)


Progress = Callable[[int, int, int, "str | None", str], None]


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


def _run_dask(tasks: list[dict], scheduler: Any, finish: Callable[[dict], None]) -> None:
    distributed = _import_dask()
    Client, as_completed = distributed.Client, distributed.as_completed
    own = isinstance(scheduler, str)
    if own:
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
    """CPUs this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def run_sweep(spec: str | os.PathLike | Sweep | dict, outdir: str | os.PathLike, *, workers: int | None = None,
              scheduler: Any = None, progress: Progress | None = None) -> SweepReport:
    """Compute every unfinished case of ``spec`` and write ``outdir/summary.csv``.

    ``spec`` is a sweep file, a :class:`Sweep` or a dictionary of its tables.
    ``workers`` local processes (default: the CPUs available; ``1`` runs in this
    process); or ``scheduler``, a Dask scheduler address (or a ``distributed.Client``).
    ``progress(done, total, failed, case_id, status)`` is called once at the start
    (``case_id`` ``None``) and after each case.  A case that fails is a ``failed: ...``
    row.  Ctrl-C (``KeyboardInterrupt``): the workers are stopped, the finished cases
    stay saved, the summary is written with the other cases as ``not run``, and the
    ``KeyboardInterrupt`` is raised again.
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
                _run_dask(tasks, scheduler, finish)
            elif count == 1:
                _run_serial(tasks, finish)
            else:
                _run_pool(tasks, count, finish)
        except KeyboardInterrupt:
            report.rows = _ordered_rows(sweep, rows)
            write_summary(summary, columns, report.rows)
            _clean_temporaries(outdir)
            raise
        report.rows = _ordered_rows(sweep, rows)
        write_summary(summary, columns, report.rows)
    report.wall_seconds = time.perf_counter() - began
    return report


def _ordered_rows(sweep: Sweep, rows: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    out = []
    for case in sweep.cases:
        row = {"case": case.id, **case.parameters}
        row.update(rows.get(case.id, {"termination": "not run"}))
        out.append(row)
    return out


def progress_bar(stream: Any = None, width: int = 30) -> Progress:
    """A one-line progress bar on ``stream`` (default standard error)."""
    stream = sys.stderr if stream is None else stream

    def show(done: int, total: int, failed: int, case: str | None, status: str) -> None:
        fill = int(width * done / total) if total else width
        text = f"[{'#' * fill}{'.' * (width - fill)}] {done}/{total} cases"
        if failed:
            text += f", {failed} failed"
        if case is not None:
            text += f"  {status}: {case}"
        columns = shutil.get_terminal_size((100, 20)).columns
        stream.write("\r" + text[: columns - 1].ljust(columns - 1))
        stream.flush()
    return show
