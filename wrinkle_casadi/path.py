"""Equilibrium paths of a membrane by arclength continuation (MODEL section 9).

>>> import wrinkle_casadi as w
>>> from wrinkle_casadi.path import follow
>>> branch = follow(w.Membrane(w.Case(nodes=21, aspect=4, delta=1.2)), "pressure", to=0.5)
>>> branch.termination
'reached target'

The load of each control: ``pressure`` the gas pressure, ``volume`` the gas volume
``V*`` (reported also as ``V*/Vpre``), ``fluid-level`` the level, ``fluid-volume`` the
fluid volume.  Limit points (the load turns) are located by a secant iteration on the
load rate of the bordered tangent, to a load accuracy far below 1e-8.
"""

from __future__ import annotations

import time

import numpy as np

from .errors import InputError
from .membrane import Membrane
from .results.branch import Branch
from .results.wrinkles import wrinkled_intervals
from .solvers.continuation import (
    PathPoint,
    arclength_weights,
    build_corrector,
    solve_on_hyperplane,
    tangent_load_rate,
    trace,
    weighted_norm,
)
from .solvers.newton import newton_solve

LOAD_ENTRY = {"pressure": "pressure", "volume": "volume", "fluid-level": "level", "fluid-volume": "fluid_volume"}
CONTROLS = tuple(LOAD_ENTRY)


def _start(membrane: Membrane, control: str) -> tuple[np.ndarray, float]:
    """Converged unknowns and load where the path starts (the pre-stretched state)."""
    if control == "volume":
        return membrane.start(control), membrane.prestretch_volume
    if control == "fluid-volume":  # zero fluid is a corner of the level equation: start just above it
        fluid = 1e-3 * membrane.prestretch_volume
        guess = membrane._level_guess(fluid, membrane.start(control))
        y, _, _ = newton_solve(membrane.problem, control, guess, membrane.parameters(fluid_volume=fluid))
        return y, fluid
    return membrane.start(control), 0.0


def _load_scale(membrane: Membrane, control: str) -> float:
    """Scale of the load in the arclength metric: ``Vpre`` for volumes, 1 otherwise."""
    return membrane.prestretch_volume if control in ("volume", "fluid-volume") else 1.0


def _point_quantities(membrane: Membrane, control: str, u: np.ndarray, base: np.ndarray,
                      direction: np.ndarray) -> dict:
    problem = membrane.problem
    n = problem.size
    y, load = u[:-1], float(u[-1])
    params = base + load * direction
    effective = membrane.effective_parameters(control, y, params)
    out = problem.energy(y[:n], effective)
    volume = float(out[2])
    nodes = np.asarray(out[5]).ravel()
    l1, l2 = np.asarray(out[6]).ravel(), np.asarray(out[7]).ravel()
    fluid = membrane.case.fluid_density is not None
    return {
        "load": load, "pressure": problem.parameter(effective, "pressure"),
        "volume_ratio": volume / membrane.prestretch_volume,
        "fluid_level": problem.parameter(effective, "level") if fluid else np.nan,
        "top_position": float(nodes[-1]), "max_radius": float(np.max(nodes[0::2])),
        "r": nodes[0::2], "z": nodes[1::2],
        "wrinkled": wrinkled_intervals(l1, l2, problem.grid),
    }


def _locate_limit(membrane: Membrane, control: str, a: PathPoint, b: PathPoint, base, direction,
                  tolerance: float) -> tuple[np.ndarray, float] | None:
    """Limit point between ``a`` and ``b``: zero of ``d load/d sigma`` on the chord hyperplane."""
    corrector = build_corrector(membrane.problem, control)
    weights = arclength_weights(corrector.size, _load_scale(membrane, control))
    chord = b.u - a.u
    length = weighted_norm(chord, weights)
    t = chord / length

    def rate(sigma: float) -> tuple[float, np.ndarray] | None:
        data = corrector.data(base, direction, a.u, t, weights, sigma)
        u, _, _ = solve_on_hyperplane(corrector, a.u + sigma * t, data, tolerance)
        if u is None:
            return None
        return tangent_load_rate(corrector, u, data), u

    lo, hi = rate(1e-9 * length), rate(length)
    if lo is None or hi is None or np.sign(lo[0]) == np.sign(hi[0]):
        return None
    s_lo, s_hi = 1e-9 * length, length
    (f_lo, u_lo), (f_hi, u_hi) = lo, hi
    best = u_lo
    for _ in range(60):  # Illinois-modified regula falsi
        s = s_hi - f_hi * (s_hi - s_lo) / (f_hi - f_lo)
        got = rate(s)
        if got is None:
            s = 0.5 * (s_lo + s_hi)
            got = rate(s)
            if got is None:
                return None
        f, u = got
        best = u
        if np.sign(f) == np.sign(f_hi):
            s_hi, f_hi, u_hi = s, f, u
            f_lo *= 0.5
        else:
            s_lo, f_lo, u_lo = s, f, u
            f_hi *= 0.5
        if abs(s_hi - s_lo) < 1e-7 * length or f == 0:
            break
    return best, float(best[-1])


def follow(membrane: Membrane, control: str = "pressure", *, to: float | None = None,
           max_volume_ratio: float | None = None, max_radius: float | None = None, max_steps: int = 200,
           ds: float = 0.05, options: dict | None = None, progress=None) -> Branch:
    """Trace the equilibrium path of ``membrane`` under ``control`` from the pre-stretched state.

    The path ends at the first of: the control's load reaching ``to`` (``reached
    target``; the last point is exactly there), a bound (``bound``), ``max_steps``
    (``max steps``), a corrector that fails below the minimum step (``step too small``),
    Ctrl-C (``interrupted``).  All converged points are kept.
    """
    if control not in CONTROLS:
        raise InputError(f"control must be one of {', '.join(CONTROLS)}, got {control!r}")
    if control.startswith("fluid") and membrane.case.fluid_density is None:
        raise InputError(f"a {control} path needs a positive fluid_density, got none")
    began = time.perf_counter()
    problem = membrane.problem
    base = membrane.parameters()
    direction = np.zeros_like(base)
    direction[problem.parameter_layout[LOAD_ENTRY[control]]] = 1.0
    y0, load0 = _start(membrane, control)
    if to is not None and to <= load0:
        raise InputError(f"--to must be above the path's start {load0:g} for control {control}, got {to:g}")
    opts = options or {}
    tolerance = opts.get("tolerance", 1e-10)
    collected: list[dict] = [_point_quantities(membrane, control, np.append(y0, load0), base, direction)]
    reached: list[PathPoint] = []

    def monitor(point: PathPoint) -> str | None:
        if not np.all(np.isfinite(point.u)):
            return "non-finite state"
        q = _point_quantities(membrane, control, point.u, base, direction)
        if to is not None and point.load >= to:
            try:
                y, _, norm = newton_solve(problem, control, _interpolate_to(to), base + to * direction, options)
            except Exception:  # noqa: BLE001 - fall back to keeping the overshooting point
                collected.append(q)
                return "reached target"
            exact = PathPoint(np.append(y, to), point.s, point.iterations, point.ds, norm)
            reached.append(exact)
            collected.append(_point_quantities(membrane, control, exact.u, base, direction))
            return "reached target"
        collected.append(q)
        if progress:
            progress(len(collected) - 1, q)
        if max_volume_ratio is not None and q["volume_ratio"] >= max_volume_ratio:
            return "bound"
        if max_radius is not None and q["max_radius"] >= max_radius:
            return "bound"
        return None

    history: list[PathPoint] = []

    def _interpolate_to(target: float) -> np.ndarray:
        a, b = history[-2].u, history[-1].u
        w = (target - a[-1]) / (b[-1] - a[-1]) if b[-1] != a[-1] else 1.0
        return (a + w * (b - a))[:-1]

    def watching(point: PathPoint) -> str | None:
        history.append(point)
        return monitor(point)

    history.append(PathPoint(np.append(y0, load0), 0.0, 0, ds, 0.0))
    raw = trace(problem, control, y0, load0, base, direction, ds=ds, max_steps=max_steps, options=options,
                monitor=watching, load_scale=_load_scale(membrane, control))
    points = raw.points
    if reached:
        points = points[:-1] + reached
    path_seconds = time.perf_counter() - began

    negatives = [membrane.negative_eigenvalues(control, p.u[:-1], base + p.load * direction) for p in points]
    loads = np.array([p.load for p in points])
    limit_points = []
    for k in range(1, len(points) - 1):
        if (loads[k] - loads[k - 1]) * (loads[k + 1] - loads[k]) < 0:
            found = _locate_limit(membrane, control, points[k - 1], points[k + 1], base, direction, tolerance)
            if found is not None:
                u, load = found
                q = _point_quantities(membrane, control, u, base, direction)
                limit_points.append({"load": load, "pressure": q["pressure"], "volume_ratio": q["volume_ratio"],
                                     "fluid_level": None if np.isnan(q["fluid_level"]) else q["fluid_level"],
                                     "kind": "maximum" if loads[k] > loads[k - 1] else "minimum"})
    bifurcations = []
    for k in range(1, len(points)):
        if (negatives[k] - negatives[k - 1]) % 2 == 1 and not _turns_between(loads, k):
            bifurcations.append({"between": [k - 1, k], "load": float(0.5 * (loads[k - 1] + loads[k])),
                                 "pressure": float(0.5 * (collected[k - 1]["pressure"] + collected[k]["pressure"])),
                                 "volume_ratio": float(0.5 * (collected[k - 1]["volume_ratio"]
                                                              + collected[k]["volume_ratio"])),
                                 "located": False})
    events = _events(collected)
    arrays = {
        "load": loads, "arclength": np.array([p.s for p in points]),
        "iterations": np.array([p.iterations for p in points]), "step": np.array([p.ds for p in points]),
        "negative_eigenvalues": np.array(negatives), "unknowns": np.array([p.u[:-1] for p in points]),
    }
    for key in ("pressure", "volume_ratio", "fluid_level", "top_position", "max_radius", "r", "z"):
        arrays[key] = np.array([q[key] for q in collected])
    from .membrane import versions

    return Branch(case=membrane.case.to_dict(), control=control, termination=raw.termination, message=raw.message,
                  arrays=arrays, wrinkled=[q["wrinkled"] for q in collected], limit_points=limit_points,
                  bifurcation_points=bifurcations, events=events,
                  timing={"build_s": membrane.build_seconds, "path_s": path_seconds,
                          "total_s": time.perf_counter() - began, "steps": len(points) - 1,
                          "newton_iterations": int(sum(p.iterations for p in points))},
                  prestretch_volume=membrane.prestretch_volume, versions=versions())


def _turns_between(loads: np.ndarray, k: int) -> bool:
    before = loads[k - 1] - loads[k - 2] if k >= 2 else loads[k] - loads[k - 1]
    after = loads[k + 1] - loads[k] if k + 1 < loads.size else loads[k] - loads[k - 1]
    return before * (loads[k] - loads[k - 1]) < 0 or after * (loads[k] - loads[k - 1]) < 0


def _signature(intervals: list[dict]) -> tuple[str, ...]:
    return tuple(w["kind"] for w in intervals)


def _events(collected: list[dict]) -> list[dict]:
    """Changes of the wrinkled pattern between consecutive points (bracketed, not bisected)."""
    events = []
    for k in range(1, len(collected)):
        a, b = _signature(collected[k - 1]["wrinkled"]), _signature(collected[k]["wrinkled"])
        if a == b:
            continue
        if len(b) > len(a) and set(b) == set(a) and a:
            kind = "splits"
        elif len(b) > len(a):
            kind = "appears"
        elif len(b) < len(a):
            kind = "vanishes" if not (set(b) == set(a) and b) else "merges"
        else:
            kind = "changes kind"
        events.append({"event": kind, "between": [k - 1, k], "from": list(a), "to": list(b),
                       "load": [collected[k - 1]["load"], collected[k]["load"]]})
    return events
