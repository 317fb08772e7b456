"""The output folder: case files, finished cases, ``summary.csv`` written atomically."""

from __future__ import annotations

import csv
import io
import json
import logging
import math
import os
from typing import Any, Sequence

import numpy as np

from ..config import build_case, build_load
from ..errors import InputError, ResultFileError
from ..results.branch import Branch
from ..results.files import unwritable, write_text
from ..results.result import Result
from .rows import result_columns
from .spec import Sweep, SweepCase, _control

log = logging.getLogger(__name__)

SUMMARY = "summary.csv"
CASES = "cases"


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
    """Write the CSV table atomically (temporary file, then rename).

    ``None`` and NaN are empty cells, floats their ``repr``, booleans ``true``/``false``.

    Parameters
    ----------
    path : str
        The file.
    columns : sequence of str
        The header.
    rows : sequence of dict
        The rows; a missing column is an empty cell.

    Returns
    -------
    str
        ``path``.
    """
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    _write_atomic(path, text.getvalue())
    return path


def read_summary(path: str) -> list[dict[str, str]]:
    """The rows of a ``summary.csv`` as dictionaries of strings.

    Parameters
    ----------
    path : str
        The file.

    Returns
    -------
    list of dict of str to str
        One a row, keyed by the header.
    """
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def _write_atomic(path: str, text: str) -> None:
    """A table to share, written atomically with the permissions of an ordinary file."""
    write_text(path, text, prefix=".summary-")


def case_file(outdir: str, case: SweepCase) -> str:
    """The file of a case: ``<outdir>/cases/<id>.npz``.

    Parameters
    ----------
    outdir : str
        The output folder.
    case : SweepCase
        The case.

    Returns
    -------
    str
        The path.
    """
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

    Parameters
    ----------
    sweep : Sweep
        The sweep.
    case : SweepCase
        The case.
    path : str
        Its file.

    Returns
    -------
    dict or None
        The row's columns of :func:`~wrinkle_casadi.sweep.rows.result_columns`.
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


def _prepare(outdir: str) -> None:
    folder = os.path.join(outdir, CASES)
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--outdir {outdir!r} cannot be created: {exc.strerror}") from None
    reason = unwritable(folder) or unwritable(outdir)
    if reason is not None:
        raise InputError(f"--outdir {outdir!r} is not writable ({reason})")


def _clean_temporaries(outdir: str) -> None:
    """Remove half-written ``.npz.tmp`` files of workers that were stopped (under the lock)."""
    folder = os.path.join(outdir, CASES)
    for name in os.listdir(folder):
        if name.endswith(".npz.tmp"):
            try:
                os.unlink(os.path.join(folder, name))
            except OSError:
                pass
