"""The summary of a sweep as an xarray ``Dataset`` over its grid, written as NetCDF (``sweep.nc``).

When the cases are the full product of the swept keys' values (a ``[grid]`` sweep, or
``[[cases]]`` that happen to form one), the dataset has one dimension per key, its
coordinates the key's values in the order of the file; otherwise one dimension ``case``
(the case ids), with the swept keys as variables along it.  The values of the swept keys
are those of the sweep file (a summary column of the same name, such as the computed
``volume_ratio`` of a sweep over it, is not a variable).  Every column of ``summary.csv`` after the
swept keys is a variable: numbers as floats (NaN where the summary is empty), booleans
as 0/1 floats with NaN for missing, text (the termination, band kinds) as strings.  The
columns of a path's named loads, ``<column>@<quantity>=<value>``, are one variable
``<column>@<quantity>`` per column with one more dimension, ``<quantity>``, whose
coordinate is the named values in the order of the file (``band_extent@fluid_level``
over ``delta, M, fluid_level``).  A path sweep sweeps no load, so that dimension is
never a swept key.  The
file is NetCDF 3 written by SciPy (a dependency already), so no NetCDF library is
needed; xarray itself is optional: without it the sweep writes ``summary.csv`` alone.

>>> import numpy as np
>>> rows = [{"case": "a", "delta": 1.2, "p": 0.5}, {"case": "b", "delta": 1.5, "p": None}]
>>> grid_of(["delta"], rows)
{'delta': [1.2, 1.5]}
>>> named_loads(["case", "p@volume_ratio=1.5", "p@volume_ratio=2.0", "q@volume_ratio=1.5"],
...             [("volume_ratio", 1.5), ("volume_ratio", 2.0)])
{('p', 'volume_ratio'): ['p@volume_ratio=1.5', 'p@volume_ratio=2.0'], ('q', 'volume_ratio'): ['q@volume_ratio=1.5', None]}
"""

from __future__ import annotations

import importlib.util
import math
import os
from typing import Any, Sequence

import numpy as np

from ..errors import InputError
from ..results.files import atomic_file
from .spec import _format_value

DATASET = "sweep.nc"


def grid_of(names: Sequence[str], rows: Sequence[dict[str, Any]]) -> dict[str, list] | None:
    """The grid of the swept keys (ordered distinct values) when the rows are its full product, else ``None``."""
    values: dict[str, list] = {}
    for name in names:
        seen: list = []
        for row in rows:
            if row.get(name) not in seen:
                seen.append(row.get(name))
        values[name] = seen
    if not names or any(None in v for v in values.values()):
        return None
    if math.prod(len(v) for v in values.values()) != len(rows):
        return None
    combos = {tuple(row[n] for n in names) for row in rows}
    return values if len(combos) == len(rows) else None


def named_loads(columns: Sequence[str], at: Sequence[tuple[str, float]]) -> dict[tuple[str, str], list[str | None]]:
    """The summary columns of the named loads ``at``, by ``(column, quantity)``, one per named value (``None``: absent)."""
    values: dict[str, list[float]] = {}
    for quantity, value in at:
        values.setdefault(quantity, []).append(value)
    present = set(columns)
    out: dict[tuple[str, str], list[str | None]] = {}
    for column in columns:
        if "@" not in column:
            continue
        base, _, named = column.partition("@")
        quantity = named.partition("=")[0]
        if quantity in values and (base, quantity) not in out:
            names = [f"{base}@{quantity}={_format_value(v)}" for v in values[quantity]]
            out[base, quantity] = [n if n in present else None for n in names]
    return out


def _column(values: list[Any]) -> np.ndarray:
    """A summary column as floats (``None`` -> NaN, booleans -> 0/1) or, if any entry is text, as strings."""
    if any(isinstance(v, str) for v in values):
        return np.array(["" if v is None else str(v) for v in values], dtype=object)
    return np.array([np.nan if v is None else float(v) for v in values], dtype=float)


def to_dataset(names: Sequence[str], columns: Sequence[str], rows: Sequence[dict[str, Any]], attrs: dict,
               parameters: Sequence[dict[str, Any]] | None = None, at: Sequence[tuple[str, float]] = ()) -> Any:
    """The rows of a sweep as an ``xarray.Dataset`` (see the module docstring).

    ``parameters`` are the swept values of each row's case (by default the rows' own):
    they decide the grid, whatever a result column of the same name holds.  ``at`` are
    the named loads of a path sweep, ``(quantity, value)``: their columns become
    variables along a dimension per quantity.
    """
    import xarray as xr

    if parameters is not None:
        rows = [{**row, **{n: p.get(n) for n in names}} for row, p in zip(rows, parameters)]
    loads = named_loads(columns, at)
    grouped = {c for group in loads.values() for c in group if c is not None}
    variables = [c for c in columns if c not in ("case", *names) and c not in grouped]
    grid = grid_of(names, rows)
    if grid is None:
        dims: tuple[str, ...] = ("case",)
        shape: tuple[int, ...] = (len(rows),)
        order = list(rows)
        variables = [*names, *variables]
        coords: dict[str, Any] = {"case": [row["case"] for row in rows]}
    else:
        dims = tuple(names)
        shape = tuple(len(grid[n]) for n in names)
        index = {tuple(row[n] for n in names): row for row in rows}
        order = [index[tuple(grid[n][i] for n, i in zip(names, position))] for position in np.ndindex(*shape)]
        variables = ["case", *variables]
        coords = {n: np.asarray(grid[n], dtype=object if any(isinstance(v, str) for v in grid[n]) else float)
                  for n in names}
    data = {c: (dims, _column([row.get(c) for row in order]).reshape(shape)) for c in variables}
    for quantity in dict.fromkeys(q for q, _ in at):
        coords[quantity] = np.array([v for q, v in at if q == quantity], dtype=float)
    for (base, quantity), group in loads.items():
        values = [row.get(c) if c is not None else None for row in order for c in group]
        data[f"{base}@{quantity}"] = ((*dims, quantity), _column(values).reshape(*shape, len(group)))
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_dataset(path: str, names: Sequence[str], columns: Sequence[str], rows: Sequence[dict[str, Any]],
                  attrs: dict, parameters: Sequence[dict[str, Any]] | None = None,
                  at: Sequence[tuple[str, float]] = ()) -> str | None:
    """Write ``sweep.nc`` atomically; ``None`` (nothing written) when xarray is not installed."""
    if importlib.util.find_spec("xarray") is None:
        return None
    dataset = to_dataset(names, columns, rows, attrs, parameters, at)
    with atomic_file(path, prefix=".sweep-") as tmp:
        dataset.to_netcdf(tmp, engine="scipy")
    return path


def load(outdir: str | os.PathLike) -> Any:
    """The ``xarray.Dataset`` of a finished sweep folder (its ``sweep.nc``), read into memory.

    Raises
    ------
    InputError
        If the folder has no ``sweep.nc`` or xarray is not installed.
    """
    path = os.path.join(os.fspath(outdir), DATASET)
    try:
        import xarray as xr
    except ImportError:
        raise InputError("reading a sweep's dataset needs xarray (pip install xarray)") from None
    if not os.path.isfile(path):
        raise InputError(f"{os.fspath(outdir)!r} has no {DATASET}: run the sweep there (with xarray installed)")
    with xr.open_dataset(path, engine="scipy") as dataset:
        return dataset.load()
