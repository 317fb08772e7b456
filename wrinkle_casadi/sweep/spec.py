"""The sweep file: its tables checked, the grid or the [[cases]] expanded, case ids.

Everything here is plain Python and the case validation of :mod:`wrinkle_casadi.config`:
reading and checking a sweep file needs no CasADi.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import math
import os
import re
from dataclasses import dataclass
from typing import Any, Sequence

from ..config import (KNOWN_KEYS, LOAD_KEYS, build_case, build_load, check_keys, normalise_key, normalise_table,
                      read_toml)
from ..errors import InputError, shown
from ..model.controls import CONTROL_NAMES as CONTROLS
from ..model.controls import CONTROLS as CONTROL_REGISTRY
from ..model.controls import control_of, default_control

SECTIONS = ("base", "grid", "cases", "run")
KINDS = ("path", "solve")
SOLVERS = ("newton", "ipopt")
# named loads of a path: run key -> the quantity along the branch
AT_KEYS = {"at_pressure": "pressure", "at_volume_ratio": "volume_ratio", "at_fluid_level": "fluid_level",
           "at_fluid_volume_ratio": "fluid_volume_ratio"}
PATH_RUN_KEYS = ("kind", "control", "to", "max_volume_ratio", "max_radius", "max_steps", "ds", "max_volume_step",
                 "compiled", *AT_KEYS)
SOLVE_RUN_KEYS = ("kind", "solver", "compiled")
RUN_KEYS = tuple(dict.fromkeys(PATH_RUN_KEYS + SOLVE_RUN_KEYS))
# run settings that change a path (the named loads only change the summary)
PATH_FINGERPRINT = ("control", "to", "max_volume_ratio", "max_radius", "max_steps", "ds", "max_volume_step")
PATH_DEFAULTS = {"control": None, "to": None, "max_volume_ratio": None, "max_radius": None, "max_steps": 200,
                 "ds": 0.05, "max_volume_step": None, "compiled": None}
SOLVE_DEFAULTS = {"solver": "newton", "compiled": None}  # None: compiled when a C compiler exists
ID_CHARACTERS = re.compile(r"[^A-Za-z0-9._=+-]")
MAX_ID_LENGTH = 120
MAX_CASES = 100_000


@dataclass(frozen=True)
class SweepCase:
    """One case of a sweep: its id, the swept values and the merged options.

    Attributes
    ----------
    id : str
        The case's id (:func:`case_id`), also its file name.
    parameters : dict
        The values of the sweep's parameter columns (``None``: not given).
    options : dict
        ``[base]`` < ``[grid]`` value or ``[[cases]]`` table, plus the run's solver.
    """

    id: str
    parameters: dict[str, Any]  # the values of the sweep's parameter columns (None: not given)
    options: dict[str, Any]  # [base] < [grid] value or [[cases]] table, plus the run's solver


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file.

    Attributes
    ----------
    source : str
        The file, or ``"<dict>"``.
    kind : {"path", "solve"}
        What each case computes.
    run : dict
        The ``[run]`` settings with their defaults.
    cases : tuple of SweepCase
        The cases, in order.
    parameter_names : tuple of str
        The swept keys (the columns after ``case``).
    at : tuple of (str, float)
        The named loads of a path (quantity, value).
    fluid : bool
        Whether some case has a fluid.
    notes : tuple of str
        The notes of building the cases (:func:`~wrinkle_casadi.config.build_case`), each
        prefixed by its case id.
    """

    source: str
    kind: str
    run: dict[str, Any]
    cases: tuple[SweepCase, ...]
    parameter_names: tuple[str, ...]
    at: tuple[tuple[str, float], ...] = ()  # (quantity, value) of the named loads of a path
    fluid: bool = False  # some case has a fluid
    notes: tuple[str, ...] = ()

    def fingerprint(self) -> dict[str, Any]:
        """The run settings that change what a case computes (stored in ``sweep.json``).

        Returns
        -------
        dict
            ``kind``, and for paths the settings of ``PATH_FINGERPRINT``.
        """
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


def _format_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _same(value: Any) -> tuple:
    """What two values share when they are the same case value: ``1`` and ``1.0`` are one number."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return ("number", float(value))
    return (type(value).__name__, value)


def case_id(parameters: dict[str, Any]) -> str:
    """A stable, filesystem-safe id from ``{key: value}``: ``delta=1.2_M=0.5``.

    Characters other than letters, digits and ``. _ = + -`` become ``-``; an id longer
    than 120 characters is cut and ends with a hash of the full one.

    Parameters
    ----------
    parameters : dict
        The case's swept values, in column order.

    Returns
    -------
    str
        The id (``case`` if it would be empty).

    Examples
    --------
    >>> case_id({"delta": 1.2, "M": 0.5, "energy": "standard"})
    'delta=1.2_M=0.5_energy=standard'
    """
    text = "_".join(f"{key}={_format_value(value)}" for key, value in parameters.items())
    safe = ID_CHARACTERS.sub("-", text) or "case"
    if len(safe) > MAX_ID_LENGTH:
        safe = safe[: MAX_ID_LENGTH - 13] + "~" + hashlib.sha1(text.encode()).hexdigest()[:12]
    return safe


def _check_options_table(table: dict[str, Any], where: str, scalars: bool) -> dict[str, Any]:
    options = normalise_table(table, where)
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
        raise InputError(f"{key} in {where} must be a number, got {shown(value)}")
    if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
        raise InputError(f"{key} in {where} must be a positive finite number, got {value!r}")
    run[key] = float(value)


def _check_run(table: Any, where: str) -> tuple[str, dict[str, Any], tuple[tuple[str, float], ...]]:
    if table is None:
        raise InputError(f"{where} has no [run] table: add [run] with kind = \"path\" or \"solve\"")
    if not isinstance(table, dict):
        raise InputError(f"[run] in {where} must be a table, got {table!r}")
    run = normalise_table(table, f"[run] of {where}")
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
    if out["compiled"] is not None and not isinstance(out["compiled"], bool):
        raise InputError(f"compiled in {rwhere} must be true or false, got {out['compiled']!r}")
    at: list[tuple[str, float]] = []
    if kind == "solve":
        if out["solver"] not in SOLVERS:
            raise InputError(f"solver in {rwhere} must be one of {', '.join(SOLVERS)}, got {out['solver']!r}")
        return kind, out, ()
    if out["control"] is not None and out["control"] not in CONTROLS:
        raise InputError(f"control in {rwhere} must be one of {', '.join(CONTROLS)}, got {out['control']!r}")
    for key in ("to", "max_volume_ratio", "max_radius", "ds", "max_volume_step"):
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
        measured = [c.name for c in CONTROL_REGISTRY.values() if c.quantity == "fluid_volume"]
        if quantity == "fluid_volume_ratio" and out["control"] not in measured:
            raise InputError(f"{key} in {rwhere} needs control = \"{measured[0]}\" (the fluid volume is known "
                             f"only along a {measured[0]} path)")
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
    """A :class:`Sweep` from the TOML tables of a sweep file.

    Every case is built with :func:`~wrinkle_casadi.config.build_case` (and its load with
    ``build_load``), so a bad value fails here, before anything is computed, with the
    case's id in the message.

    Parameters
    ----------
    data : dict
        The tables ``[base]``, ``[grid]`` or ``[[cases]]``, and ``[run]``.
    source : str
        The file, for messages.
    folder : str, optional
        Where a relative ``thickness_file`` is looked for (the sweep file's folder; the
        working folder if ``None``).

    Returns
    -------
    Sweep
        The sweep.

    Raises
    ------
    InputError
        With one line naming the table, key or case, for anything invalid.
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
            if len({_same(v) for v in values}) != len(values):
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
    same: dict[tuple, int] = {}  # the case's values, numbers compared as numbers -> its number
    notes: list[str] = []
    fluid = False
    for number, (own, explicit) in enumerate(entries, 1):
        ident = explicit or case_id(own)
        if ident in seen:
            raise InputError(f"{where}: cases {seen[ident]} and {number} have the same id {ident!r}")
        seen[ident] = number
        values = tuple(sorted((key, _same(value)) for key, value in own.items()))
        if values in same:
            raise InputError(f"{where}: case {number} ({ident!r}) is case {same[values]} again: the same values "
                             "under another id")
        same[values] = number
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
                control = control_of(_control(run, case.fluid_density))
                if control.fluid and case.fluid_density is None:
                    raise InputError(f"a {control.name} path needs a positive fluid_density, got none")
        except InputError as exc:
            raise InputError(f"{where}, case {ident}: {exc}") from None
        fluid = fluid or case.fluid_density is not None
        notes += [f"case {ident}: {note}" for note in case_notes]
        cases.append(SweepCase(ident, {k: given.get(k) for k in names}, options))
    return Sweep(source=source, kind=kind, run=run, cases=tuple(cases), parameter_names=names, at=at,
                 fluid=fluid, notes=tuple(notes))


def load_spec(path: str | os.PathLike) -> Sweep:
    """Read and validate a sweep file (TOML).

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    Sweep
        The sweep; relative thickness files are taken from the file's folder.

    Raises
    ------
    InputError
        With one line, if the file cannot be read or parsed or is not a valid sweep.
    """
    path = os.fspath(path)
    data = read_toml(path, "sweep file")
    return parse_spec(data, source=path, folder=os.path.dirname(os.path.abspath(path)))


def _control(sweep_run: dict[str, Any], fluid_density: float | None) -> str:
    return sweep_run["control"] or default_control(fluid_density is not None).name
