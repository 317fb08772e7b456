"""Summary rows: the columns of a finished case, read from its ``Branch`` or ``Result``.

NumPy only, so a row can be made from a loaded file as well as in a worker.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from ..model.controls import measures
from ..results.branch import Branch
from ..results.result import Result
from .spec import Sweep, _format_value


def _bands(intervals: list[dict]) -> dict[str, Any]:
    text = " ".join(f"{w['kind']}:{float(w['start'])!r}-{float(w['end'])!r}" for w in intervals)
    if not intervals:
        return {"bands": "", "band_start": None, "band_end": None, "band_extent": 0.0}
    return {"bands": text, "band_start": float(min(w["start"] for w in intervals)),
            "band_end": float(max(w["end"] for w in intervals)),
            "band_extent": float(sum(w["end"] - w["start"] for w in intervals))}


def _quantity(branch: Branch, name: str) -> np.ndarray:
    if name == "fluid_volume_ratio":
        if not measures(branch.control, "fluid_volume"):
            return np.full(len(branch), np.nan)
        return branch.arrays["load"] / branch.prestretch_volume
    return np.asarray(branch.arrays[name], dtype=float)


def locate(values: np.ndarray, target: float) -> tuple[int, float] | None:
    """First ``(k, w)`` along the path with ``values[k] + w (values[k+1] - values[k]) = target``.

    Parameters
    ----------
    values : numpy.ndarray
        A quantity along the path.
    target : float
        The value looked for.

    Returns
    -------
    (int, float) or None
        The point ``k`` and the fraction ``0 <= w < 1`` to the next; ``None`` if the path
        never reaches ``target``.

    Examples
    --------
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

    Parameters
    ----------
    branch : Branch
        The path.
    quantity : {"pressure", "volume_ratio", "fluid_level", "fluid_volume_ratio"}
        The quantity that names the load.
    target : float
        Its value.

    Returns
    -------
    dict or None
        ``pressure``, ``volume_ratio``, ``fluid_level``, ``fluid_volume_ratio`` (``None``
        where undefined) and the band columns ``bands``, ``band_start``, ``band_end``,
        ``band_extent``; ``None`` if the path never reaches ``target``.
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
    """The summary columns of a finished case (NumPy only: works on a loaded file).

    Parameters
    ----------
    obj : Branch or Result
        The case's path or solve.
    kind : {"path", "solve"}
        The sweep's kind.
    at : sequence of (str, float)
        The named loads of a path (``at_volume_ratio = [1.5, 2]``).

    Returns
    -------
    dict
        The columns of :func:`summary_columns` but ``case`` and the parameters.
    """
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
    """The columns of ``summary.csv`` for ``sweep``, in order.

    Parameters
    ----------
    sweep : Sweep
        The sweep.

    Returns
    -------
    list of str
        ``case``, the swept parameters, ``termination``, then the columns of its kind (and
        of its named loads, ``<column>@<quantity>=<value>``).
    """
    columns = ["case", *sweep.parameter_names, "termination"]
    fluid = ["fluid_level"] if sweep.fluid else []
    if sweep.kind == "solve":  # a swept load is a column already
        columns += [c for c in ("pressure", "volume_ratio", *fluid, "negative_eigenvalues", "band_start", "band_end",
                                "band_extent", "bands") if c not in sweep.parameter_names]
        return columns
    columns += ["steps", "end_pressure", "end_volume_ratio", *(["end_fluid_level"] if sweep.fluid else []),
                "limit_points", "bifurcations", "limit_pressure", *(["limit_fluid_level"] if sweep.fluid else []),
                "limit_volume_ratio"]
    for quantity, value in sweep.at:
        name = _at_name(quantity, value)
        columns += [f"{c}@{name}" for c in _at_columns(quantity) if sweep.fluid or c != "fluid_level"]
    return columns
