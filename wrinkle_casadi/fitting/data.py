"""Measured data for a fit: which columns a file has, in which units, checked.

A data file is a CSV with one header line naming its columns (``#`` comments and blank
lines allowed, fields separated by ``,`` or ``;``).  Its columns, by name:

======================  =======================  =========================================
kind                    columns                  meaning
======================  =======================  =========================================
``gas``                 ``volume_ratio``,        ``V/Vpre`` and the dimensionless pressure
                        ``pressure``             ``P A0/(C1 H0)``
``gas-dimensional``     ``volume_ml``,           the gas volume in ml and the pressure in
                        ``pressure_kpa``         kPa (a dimensional case)
``fluid``               ``fluid_volume_ratio``,  ``Vf/Vpre`` and the level ``z/A0`` of the
                        ``fluid_level``          fluid surface
======================  =======================  =========================================

An optional ``weight`` column (positive) weights each squared misfit; it is 1 otherwise.

>>> data = FitData.from_columns({"volume_ratio": [1.5, 2.0], "pressure": [0.3, 0.35]})
>>> data.kind, data.points, data.measured.tolist()
('gas', 2, [0.3, 0.35])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

# kind -> (the load column, the measured column)
KINDS = {
    "gas": ("volume_ratio", "pressure"),
    "gas-dimensional": ("volume_ml", "pressure_kpa"),
    "fluid": ("fluid_volume_ratio", "fluid_level"),
}
# kind -> the control its points are taken under (the measured value is its unknown)
CONTROL_OF_KIND = {"gas": "volume", "gas-dimensional": "volume", "fluid": "fluid-volume"}
WEIGHT = "weight"
KNOWN_COLUMNS = tuple(sorted({c for pair in KINDS.values() for c in pair} | {WEIGHT}))


def _kind_of(columns: tuple[str, ...], where: str) -> str:
    unknown = [c for c in columns if c not in KNOWN_COLUMNS]
    if unknown:
        raise InputError(f"{where}: unknown column {unknown[0]!r}; known: {', '.join(KNOWN_COLUMNS)}")
    if len(set(columns)) != len(columns):
        twice = next(c for c in columns if columns.count(c) > 1)
        raise InputError(f"{where}: column {twice!r} appears twice")
    given = set(columns) - {WEIGHT}
    for kind, pair in KINDS.items():
        if given == set(pair):
            return kind
    pairs = "; ".join(f"{a} with {b}" for a, b in KINDS.values())
    raise InputError(f"{where}: columns {', '.join(columns)} are not a known pair; give {pairs} "
                     f"(and optionally {WEIGHT})")


@dataclass(frozen=True)
class FitData:
    """Measured points: the load (a volume) and the measured quantity of each, with weights.

    Attributes
    ----------
    kind : {"gas", "gas-dimensional", "fluid"}
        Which pair of columns (see the module docstring).
    load : numpy.ndarray
        ``V/Vpre``, the volume in ml, or ``Vf/Vpre``, increasing.
    measured : numpy.ndarray
        The pressure (dimensionless or kPa) or the fluid level.
    weight : numpy.ndarray
        The weight of each squared misfit.
    source : str
        Where the points come from (a file name, or ``columns``).
    """

    kind: str
    load: np.ndarray
    measured: np.ndarray
    weight: np.ndarray
    source: str = "columns"

    @classmethod
    def from_columns(cls, columns: dict, source: str = "columns") -> "FitData":
        """Points from a mapping of column name to values (checked as a file is).

        Raises
        ------
        InputError
            For an unknown or missing column, values that are not finite numbers, columns
            of different lengths, a non-positive weight or a load that repeats.
        """
        names = tuple(columns)
        kind = _kind_of(names, source)
        values = {}
        for name in names:
            try:
                array = np.asarray(columns[name], dtype=float).ravel()
            except (TypeError, ValueError):
                raise InputError(f"{source}: column {name!r} must hold numbers") from None
            bad = np.flatnonzero(~np.isfinite(array))
            if bad.size:
                raise InputError(f"{source}: column {name!r} must hold finite numbers, got {float(array[bad[0]])!r} "
                                 f"in data row {bad[0] + 1}")
            values[name] = array
        lengths = {name: a.size for name, a in values.items()}
        if len(set(lengths.values())) != 1:
            raise InputError(f"{source}: the columns have different lengths {lengths}")
        load_name, measured_name = KINDS[kind]
        load, measured = values[load_name], values[measured_name]
        if load.size == 0:
            raise InputError(f"{source}: no data points")
        weight = values.get(WEIGHT, np.ones(load.size))
        if np.any(weight <= 0):
            row = int(np.flatnonzero(weight <= 0)[0])
            raise InputError(f"{source}: weight must be positive, got {float(weight[row])!r} in data row {row + 1}")
        if np.any(load <= 0):
            row = int(np.flatnonzero(load <= 0)[0])
            raise InputError(f"{source}: {load_name} must be positive, got {float(load[row])!r} in data row {row + 1}")
        order = np.argsort(load, kind="stable")
        load, measured, weight = load[order], measured[order], weight[order]
        if np.any(np.diff(load) == 0):
            twice = float(load[np.flatnonzero(np.diff(load) == 0)[0]])
            raise InputError(f"{source}: {load_name} {twice!r} appears twice; give one point per volume")
        return cls(kind, load, measured, weight, source)

    @classmethod
    def read(cls, path: str) -> "FitData":
        """Read a CSV data file (see the module docstring).

        Raises
        ------
        InputError
            If the file cannot be read, has no header, a row has the wrong number of fields
            or a field is not a number, or :meth:`from_columns` refuses the columns.
        """
        try:
            with open(path, encoding="utf-8-sig") as handle:  # a byte-order mark is not part of the header
                lines = handle.read().splitlines()
        except OSError as exc:
            raise InputError(f"data file {path!r} cannot be read: {exc.strerror}") from None
        except UnicodeDecodeError as exc:
            raise InputError(f"data file {path!r} is not UTF-8 text (byte {exc.start})") from None
        header: list[str] | None = None
        rows: list[list[float]] = []
        for number, line in enumerate(lines, start=1):
            text = line.split("#", 1)[0].strip()
            if not text:
                continue
            parts = [p.strip().strip('"').strip("'").strip() for p in text.replace(";", ",").split(",")]
            if header is None:
                try:
                    [float(p) for p in parts]
                except ValueError:
                    header = [p.lower() for p in parts]
                    _kind_of(tuple(header), f"data file {path!r}")  # repeated or unknown names, before any row
                    continue
                raise InputError(f"data file {path!r} line {number}: the first line must name the columns "
                                 f"({', '.join(KNOWN_COLUMNS)}), got numbers {line.strip()!r}")
            if len(parts) != len(header):
                raise InputError(f"data file {path!r} line {number}: expected {len(header)} fields "
                                 f"({', '.join(header)}), got {len(parts)}: {line.strip()!r}")
            row = []
            for name, part in zip(header, parts):
                try:
                    value = float(part)
                except ValueError:
                    raise InputError(f"data file {path!r} line {number}: {name} is not a number: {part!r}") from None
                if not math.isfinite(value):
                    raise InputError(f"data file {path!r} line {number}: {name} must be a finite number, "
                                     f"got {part!r}")
                row.append(value)
            rows.append(row)
        if header is None:
            raise InputError(f"data file {path!r} is empty: it needs a header line and data rows")
        table = np.array(rows, dtype=float).reshape(len(rows), len(header))
        return cls.from_columns({name: table[:, k] for k, name in enumerate(header)}, source=f"data file {path!r}")

    @property
    def points(self) -> int:
        return int(self.load.size)

    @property
    def fluid(self) -> bool:
        return self.kind == "fluid"

    @property
    def dimensional(self) -> bool:
        return self.kind == "gas-dimensional"

    @property
    def control(self) -> str:
        """The control every point is taken under: its load column is the control's load, its
        measured column the control's unknown (the gas pressure, the fluid level)."""
        return CONTROL_OF_KIND[self.kind]

    @property
    def columns(self) -> tuple[str, str]:
        """The names of the load column and of the measured column."""
        return KINDS[self.kind]

    def write(self, path: str) -> None:
        """Write the points as a data file that :meth:`read` reads back."""
        load_name, measured_name = self.columns
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(f"{load_name},{measured_name},{WEIGHT}\n")
            for row in zip(self.load, self.measured, self.weight):
                handle.write(",".join(repr(float(v)) for v in row) + "\n")
