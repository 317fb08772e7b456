"""Equilibrium paths of a membrane by arclength continuation (``docs/theory.md`` section 12).

>>> import wrinkle_casadi as w
>>> from wrinkle_casadi.path import follow
>>> branch = follow(w.Membrane(w.Case(nodes=21, aspect=4, delta=1.2)), "pressure", to=0.5)
>>> branch.termination
'reached target'

The load of each control: ``pressure`` the gas pressure, ``volume`` the gas volume
``V*``, ``fluid-level`` the level, ``fluid-volume`` the fluid volume ``Vf*``.  Along the
path:

* limit points (the load turns) are located by a bracketed secant iteration on the load
  rate of the bordered tangent, on the hyperplane normal to the chord of the two
  neighbours (``docs/theory.md`` section 12.7);
* limit points alternate (maximum, minimum, ...): where two of the same kind follow each
  other, the turn between them is located on their chord (:func:`alternating`), and an
  extremum whose ``size`` (its rise or drop to the neighbouring ones) is below
  ``TINY_EXTREMUM * (1 + |load|)`` is flagged ``tiny``, read as a wiggle of the
  discretised path rather than a feature of the membrane;
* bifurcation points (the sign of ``det J_y``, the parity of its negative eigenvalues,
  changes while the load does not turn) are located on the same chord from the zero of a
  pivot of ``J_y`` (:func:`~wrinkle_casadi.solvers.continuation.pivot_switch`), and
  events of the wrinkled pattern (a band appears, vanishes, splits, merges or changes
  kind) from the zero of the switching element's state margin (:func:`state_switch`), to
  ``1e-8`` relative in the load, with bisection where those fail.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from .errors import ConvergenceError, InputError
from .discretisation.modes import check_modes
from .membrane import Membrane, require_membrane, versions
from .model.controls import Control, control_of
from .results.branch import Branch
from .results.wrinkles import TENSE, classify, state_margin, wrinkled_intervals
from .solvers.continuation import (
    ChordSearch,
    build_corrector,
    Continuation,
    FollowedPath,
    PathPoint,
    arclength_weights,
    follow_path,
    locate_change,
    locate_crossing,
    locate_limit,
    negative_count,
    next_step,
    pivot_switch,
    progress_observer,
    turning_points,
    weighted_norm,
)
from .solvers.ipopt import ipopt_solve
from .solvers.newton import newton_solve, solve_tolerance

log = logging.getLogger(__name__)
from .solvers.options import ContinuationOptions, IpoptOptions



TINY_EXTREMUM = 1e-4  # an extremum whose load changes by less than this times (1 + |load|) is flagged tiny (theory 12.7)
TURN_SAMPLES = 8  # chord points sampled between two turns of the same kind


def _turns_on_chord(search_between, first: tuple[dict, np.ndarray], second: tuple[dict, np.ndarray]
                    ) -> list[tuple[str, np.ndarray]]:
    """The turns of the load between two limit points, located on their chord.

    The chord is sampled at ``TURN_SAMPLES - 1`` inner points; each sampled turn is
    bracketed by its neighbouring samples (a located end, where the load rate vanishes,
    is replaced by the midpoint towards it) and located by :func:`locate_limit`.
    """
    (entry_a, u_a), (entry_b, u_b) = first, second
    search = search_between(u_a, u_b)
    sigmas = list(search.length * np.arange(0, TURN_SAMPLES + 1) / TURN_SAMPLES)
    samples = [u_a]
    for sigma in sigmas[1:-1]:
        u, _ = search.point(sigma)
        if u is None:
            return []
        samples.append(u)
    samples.append(u_b)
    loads = [u[-1] for u in samples]
    turns = []
    for j in range(1, len(samples) - 1):
        if (loads[j] - loads[j - 1]) * (loads[j + 1] - loads[j]) >= 0:
            continue
        left, right = samples[j - 1], samples[j + 1]
        if (j - 1 == 0 and entry_a["located"]) or (j + 1 == len(samples) - 1 and entry_b["located"]):
            end_sigma = sigmas[j - 1] if j - 1 == 0 else sigmas[j + 1]
            inner, _ = search.point(0.5 * (sigmas[j] + end_sigma))
            if inner is None:
                continue
            left, right = (inner, right) if j - 1 == 0 else (left, inner)
        u = locate_limit(search_between(left, right))
        if u is not None:
            turns.append(("maximum" if loads[j] > loads[j - 1] else "minimum", u))
    return turns


def alternating(limits: list[tuple[dict, np.ndarray]], search_between, quantities, locate: bool = True
                ) -> list[dict]:
    """Limit points in path order, alternating, each with its ``size`` and ``tiny`` flag.

    Parameters
    ----------
    limits : list of (dict, array)
        Each limit point's entry (``kind``, ``load``, ``between``, ...) and its state.
    search_between : callable
        ``(u_a, u_b) -> ChordSearch`` on the chord of two states.
    quantities : callable
        ``u -> entry fields`` of a located state.
    locate : bool
        Whether to search the chords (``False``: sizes and flags only, for a path that
        was interrupted).

    Returns
    -------
    list of dict
        The entries, with the turn between two of the same kind inserted
        (``"inserted": True``) when it is found (and an unlocated one of the two located
        when the chord shows it); ``size`` is the smaller of its load changes to the
        neighbouring extrema (``None`` without neighbours), ``tiny`` whether it is below
        ``TINY_EXTREMUM * (1 + |load|)``.
    """
    limits = sorted(limits, key=lambda item: (item[0]["between"][0], item[0]["between"][1]))
    k = 0
    while k + 1 < len(limits):
        first, second = limits[k], limits[k + 1]
        if first[0]["kind"] != second[0]["kind"] or not locate:
            k += 1
            continue
        kind = first[0]["kind"]
        between = [first[0]["between"][0], second[0]["between"][1]]
        turns = _turns_on_chord(search_between, first, second)
        if not first[0]["located"]:  # a sampled turn of the first's kind on the chord locates it
            same = [u for turn, u in turns if turn == kind]
            if same:
                limits[k] = ({**quantities(same[0]), "kind": kind, "between": first[0]["between"], "located": True},
                             same[0])
        inserted = [({**quantities(u), "kind": turn, "between": between, "located": True, "inserted": True}, u)
                    for turn, u in turns if turn != kind]
        limits[k + 1 : k + 1] = inserted[:1]
        k += 1
    entries = [entry for entry, _ in limits]
    for k, entry in enumerate(entries):
        changes = [abs(entry["load"] - entries[j]["load"]) for j in (k - 1, k + 1) if 0 <= j < len(entries)]
        entry["size"] = min(changes) if changes else None
        entry["tiny"] = bool(changes) and min(changes) < TINY_EXTREMUM * (1 + abs(entry["load"]))
        entry.setdefault("inserted", False)
    return entries


def load_direction(membrane: Membrane, control: str | Control) -> tuple[np.ndarray, np.ndarray]:
    """``(base, direction)`` with ``parameters(load) = base + load * direction``."""
    entry = membrane.problem.parameter_layout[control_of(control).parameter]
    base = membrane.parameters()
    direction = np.zeros_like(base)
    direction[entry] = 1.0
    base[entry] = 0.0
    return base, direction


def load_scale(membrane: Membrane, control: str | Control) -> float:
    """Scale of the load in the arclength metric: ``Vpre`` for volumes, 1 otherwise."""
    return membrane.prestretch_volume if control_of(control).ratio else 1.0


def path_start(membrane: Membrane, control: str | Control) -> tuple[np.ndarray, float]:
    """Converged unknowns and load where a path starts (the pre-stretched state, or just
    above zero fluid, a corner of the level equation, for the fluid volume)."""
    control = control_of(control)
    load = control.load_value(control.path_start, 1.0, membrane.prestretch_volume)
    y = membrane.first_guess(control, load, membrane.start(control))
    if control.path_start_solve:
        parameters = membrane.parameters(**{control.parameter: load})
        try:
            y, _, _ = newton_solve(membrane.problem, control, y, parameters)
        except ConvergenceError as exc:
            raise ConvergenceError(f"the path cannot start: {exc}{membrane.stress_free_hint(control, y, parameters)}"
                                   ) from exc
    return y, load


def point_quantities(membrane: Membrane, control: str, u: np.ndarray, base: np.ndarray,
                     direction: np.ndarray, modes: int = 0) -> dict:
    """Load, pressure, volume ratio, level, top, largest radius, nodes and bands at ``u``.

    With ``modes > 0`` also ``critical_wave_number``: the smallest unstable wave number in
    ``1 .. modes``, 0 when all are stable, -1 when ``K_n`` is not finite there.
    """
    problem = membrane.problem
    y, load = u[:-1], float(u[-1])
    effective = membrane.effective_parameters(control, y, base + load * direction)
    out = problem.energy_call(control)(y[: problem.size], effective)
    nodes, l1, l2 = out[5].copy(), out[6].copy(), out[7].copy()
    fluid = membrane.case.fluid_density is not None
    record = {
        "load": load, "pressure": problem.parameter(effective, "pressure"),
        "volume_ratio": float(out[2][0]) / membrane.prestretch_volume,
        "fluid_level": problem.parameter(effective, "level") if fluid else np.nan,
        "top_position": float(nodes[-1]), "max_radius": float(np.max(nodes[0::2])),
        "r": nodes[0::2], "z": nodes[1::2], "wrinkled": wrinkled_intervals(l1, l2, problem.grid),
    }
    if modes:
        record["critical_wave_number"] = membrane.modes.critical(nodes, effective, modes)
    return record


def element_stretches(membrane: Membrane, control: str, u: np.ndarray, base: np.ndarray,
                      direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The meridional and hoop stretches of the elements at ``u`` (:meth:`Membrane.stretches`)."""
    return membrane.stretches(control, u[:-1], base + float(u[-1]) * direction)


def state_switch(stretches):
    """The indicator of a change of the wrinkled pattern, for :func:`locate_change`.

    ``stretches(u) -> (l1, l2)``.  Given the states on both sides of a bracket, the
    elements that change state between them are ordered by where the margins that decide
    their states (:func:`~wrinkle_casadi.results.wrinkles.state_margin`), interpolated
    linearly, vanish, and switched in that order: the element whose switch changes the sequence of band kinds
    (the first of a band that appears, the last of one that vanishes) gives the test
    function, its margin as a function of ``u``, negative on the first side.  ``None``
    when that element's pair of states has no margin, or it does not change sign.
    """
    def kinds(state: np.ndarray) -> tuple[int, ...]:
        runs = state[np.r_[True, state[1:] != state[:-1]]]
        return tuple(int(k) for k in runs if k != TENSE)

    def indicator(u_a: np.ndarray, u_b: np.ndarray):
        (a1, a2), (b1, b2) = stretches(u_a), stretches(u_b)
        state_a, state_b = classify(a1, a2), classify(b1, b2)
        order = []
        for e in np.flatnonzero(state_a != state_b):
            pair = int(state_a[e]), int(state_b[e])
            g_a, g_b = state_margin(*pair, a1[e], a2[e]), state_margin(*pair, b1[e], b2[e])
            crossing = float(g_a / (g_a - g_b)) if g_a is not None and g_a != g_b else 0.5
            order.append((crossing, int(e), pair, g_a, g_b))
        state, first = state_a.copy(), kinds(state_a)
        for _, e, pair, g_a, g_b in sorted(order):
            state[e] = pair[1]
            if kinds(state) != first:
                break
        else:
            return None
        if g_a is None or not np.sign(g_a) * np.sign(g_b) < 0:
            return None
        orientation = -float(np.sign(g_a))

        def g(u: np.ndarray) -> float:
            l1, l2 = stretches(u)
            return orientation * float(state_margin(*pair, l1[e], l2[e]))
        return g
    return indicator


def bound_reached(point: dict, max_volume_ratio: float | None, max_radius: float | None) -> str | None:
    """``"bound"`` when a point reaches a bound on the volume ratio or the largest radius."""
    if max_volume_ratio is not None and point["volume_ratio"] >= max_volume_ratio:
        return "bound"
    if max_radius is not None and point["max_radius"] >= max_radius:
        return "bound"
    return None


def _signature(intervals: list[dict]) -> tuple[str, ...]:
    return tuple(w["kind"] for w in intervals)


def _overlaps(a: dict, b: dict) -> bool:
    return a["kind"] == b["kind"] and a["start"] < b["end"] and b["start"] < a["end"]


def _event_kind(before: list[dict], after: list[dict]) -> str:
    """How the wrinkled pattern changed: a band appears, vanishes, splits, merges or changes kind.

    ``splits``: one band before overlaps two after; ``merges``: one band after overlaps
    two before; otherwise a change of count is ``appears`` or ``vanishes``.
    """
    if len(after) > len(before):
        if any(sum(_overlaps(b, a) for a in after) >= 2 for b in before):
            return "splits"
        return "appears"
    if len(after) < len(before):
        if any(sum(_overlaps(b, a) for b in before) >= 2 for a in after):
            return "merges"
        return "vanishes"
    return "changes kind"


def _summary_of_point(q: dict) -> dict:
    return {"load": q["load"], "pressure": q["pressure"], "volume_ratio": q["volume_ratio"],
            "fluid_level": None if np.isnan(q["fluid_level"]) else q["fluid_level"]}


def follow(membrane: Membrane, control: str = "pressure", *, to: float | None = None,
           max_volume_ratio: float | None = None, max_radius: float | None = None, max_steps: int = 200,
           ds: float = 0.05, ds_max: float = 1.0, options: ContinuationOptions | dict | None = None, progress=None,
           restart: tuple[Branch, int] | None = None, max_volume_step: float | None = None,
           modes: int = 0, on_interrupt=None) -> Branch:
    """Trace the equilibrium path of ``membrane`` under ``control``.

    With ``modes > 0`` every point is checked against the wave numbers ``1 .. modes`` (its
    ``critical_wave_number``, 0 when stable, -1 where ``K_n`` is not finite: not called
    stable), and each change between stable and
    unstable is located by bisection along the path (``non_axisymmetric_events``).

    ``to`` is the target in the control's own load: the pressure ``p``, the level ``zw``, or
    for ``volume`` and ``fluid-volume`` the volume itself, ``V`` or ``Vf`` (a ratio times
    ``membrane.prestretch_volume``; the command line's ``--to`` is the ratio).

    Starts from the pre-stretched state, or with ``restart=(branch, k)`` from point ``k``
    of a stored branch of the same case and control (the predictor history and step
    length are restored, so the path continues as if it had not stopped).  ``ds`` is the
    first arclength step and ``ds_max`` caps it (a smaller cap resolves close pairs of
    limit points, e.g. near a cusp).  ``max_volume_step`` caps the change of ``V/Vpre``
    between points instead (the next step is scaled down after a step that changed it by
    more; steps still grow by at most 2): under pressure or level control the path is
    flat near its limit point, where a few arclength steps cover a wide range of
    volumes.  The path ends
    at the first of: the load reaching ``to`` (``reached target``; the last point is
    exactly there), a bound (``bound``), ``max_steps`` (``max steps``), a corrector that
    fails below the minimum step (``step too small``, or ``non-finite residual``), Ctrl-C
    (``interrupted``).  All converged points are kept.  An interrupted path calls
    ``on_interrupt(points)`` at once and reports its turns, bifurcations and events at
    their sampled points (``located: false``), without the chord searches.

    ``timing``: ``setup_s`` builds (or loads from the compiled cache) the functions of
    the steps; ``path_s`` the steps, each point's record included; ``total_s`` all of
    it with the stability counts and the located points.
    """
    require_membrane(membrane, "follow")
    control = control_of(control)
    options = ContinuationOptions.of(options)
    modes = check_modes(modes)
    if control.fluid and membrane.case.fluid_density is None:
        raise InputError(f"a {control.name} path needs a positive fluid_density, got none")
    if max_volume_step is not None and not (np.isfinite(max_volume_step) and max_volume_step > 0):
        raise InputError(f"max_volume_step must be a positive number (a change of V/Vpre), got {max_volume_step!r}")
    began = time.perf_counter()
    problem = membrane.problem
    # the functions of the steps, built once (or loaded from the compiled cache): setup_s
    build_corrector(problem, control, options)
    problem.energy_call(control)
    if modes:
        membrane.modes
    setup_seconds = time.perf_counter() - began
    stepping = time.perf_counter()
    base, direction = load_direction(membrane, control)
    weights = arclength_weights(problem.residual_function(control).size1_in(0), load_scale(membrane, control))
    if restart is not None:
        stored, k = restart
        if stored.case != membrane.case.to_dict() or stored.control != control.name:
            raise InputError("restart needs a branch of the same case and control")
        if not 0 <= k < len(stored):
            raise InputError(f"restart point must be in [0, {len(stored) - 1}], got {k}")
        history = stored.path_points()[max(0, k - 3) : k + 1]
        ds = next_step(history[-1]) if k > 0 else float(stored.step[0])
    else:
        y0, load0 = path_start(membrane, control)
        start_parameters = base + load0 * direction
        start_residual = float(np.max(np.abs(np.asarray(problem.residual_function(control)(y0, start_parameters)))))
        if start_residual > solve_tolerance(options, problem):
            conflict = problem.support.start_conflict(membrane.support_values, membrane.prestretch.force)
            if conflict:  # the support's own values do not hold the pre-stretched state
                raise ConvergenceError(
                    f"the path cannot start: with end {membrane.case.end!r} {conflict}, so the pre-stretched state "
                    f"(residual {start_residual:.2e}) is not an equilibrium: solve at a small load first and restart "
                    "from it")
            try:  # rounding on fine meshes: one Newton solve
                y0 = newton_solve(problem, control, y0, start_parameters, options.newton())[0]
            except ConvergenceError as exc:
                raise ConvergenceError(f"the path cannot start: the pre-stretched state has residual "
                                       f"{start_residual:.2e} and Newton could not repair it") from exc
        history = [PathPoint(np.append(y0, load0), 0.0, 0, ds, 0.0)]
    start_load = history[-1].load
    if restart is None:
        start_record = point_quantities(membrane, control, history[-1].u, base, direction)
        for name, limit, flag in (("volume_ratio", max_volume_ratio, "max_volume_ratio"),
                                  ("max_radius", max_radius, "max_radius")):
            if limit is not None and start_record[name] >= limit:
                raise InputError(f"{flag} must be above the path's start, {name} = {start_record[name]:.6g}, "
                                 f"got {limit:g}")
    if to is not None and to <= start_load:
        ratio = (f" (V/Vpre = {start_load / membrane.prestretch_volume:.6g}: to is a volume, not a ratio)"
                 if control.ratio else "")
        raise InputError(f"to must be above the path's start, {control.name} = {start_load:.6g}{ratio}, "
                         f"got {to:g}")
    tolerance = options.tolerance  # None: the default, raised above the rounding floor

    def fixed(guess: np.ndarray, load: float) -> tuple[np.ndarray, float] | None:
        try:
            y, _, norm = newton_solve(problem, control, guess, base + load * direction, options.newton())
        except ConvergenceError:
            return None
        return y, norm

    def bounds(path: FollowedPath, point: PathPoint, record: dict) -> str | None:
        """A bound crossed: the path ends at the state where the first bound is reached (located)."""
        reason = bound_reached(record, max_volume_ratio, max_radius)
        if reason is None:
            return None
        previous = path.points[-2]
        search = ChordSearch(problem, control, previous, point, base, direction, weights, tolerance)
        crossings = []
        for name, limit in (("volume_ratio", max_volume_ratio), ("max_radius", max_radius)):
            if limit is not None and record[name] >= limit and path.records[-2][name] < limit:
                def value(u: np.ndarray, name: str = name) -> float:
                    return point_quantities(membrane, control, u, base, direction)[name]

                u = locate_crossing(search, value, limit)
                if u is not None:
                    crossings.append((weighted_norm(u - previous.u, weights), u))
        if crossings:
            distance, u = min(crossings, key=lambda item: item[0])
            path.points[-1] = PathPoint(u, previous.s + distance, point.iterations, point.ds, point.residual_norm)
            path.records[-1] = point_quantities(membrane, control, u, base, direction, modes)
        return reason

    def step_cap(path: FollowedPath, point: PathPoint) -> float | None:
        """The next step's bound that keeps the change of V/Vpre near ``max_volume_step``."""
        change = abs(path.records[-1]["volume_ratio"] - path.records[-2]["volume_ratio"])
        return (point.s - path.points[-2].s) * max_volume_step / change if change > 0 else None

    continuation = Continuation(problem, control, base, direction, history,
                                record=lambda u: point_quantities(membrane, control, u, base, direction, modes),
                                solve_fixed=fixed, load_scale=load_scale(membrane, control))
    followed = follow_path(continuation, to=to, observers=(progress_observer(progress), bounds), ds=ds,
                           ds_max=ds_max, max_steps=max_steps, options=options,
                           step_cap=step_cap if max_volume_step is not None else None)
    points, collected = followed.points, followed.records
    path_seconds = time.perf_counter() - stepping
    # an interrupted path is kept as it is: its turns, bifurcations and events are reported
    # at their sampled points, without chord searches, so that it is saved at once
    locate = followed.termination != "interrupted"
    if not locate and on_interrupt is not None:
        on_interrupt(len(points))

    def report(locate: bool) -> tuple:
        """The stability counts and the located points (``locate=False``: at their sampled points)."""
        negatives = [membrane.negative_eigenvalues(control, p.u[:-1], base + p.load * direction) for p in points]
        loads = np.array([p.load for p in points])

        def search(k0: int, k1: int) -> ChordSearch:
            return ChordSearch(problem, control, points[k0], points[k1], base, direction, weights, tolerance)

        limits, turning = [], set()
        if locate:
            turns = turning_points(problem, control, points, base, direction, weights, tolerance)
        else:
            turns = [(k, None, "maximum" if loads[k] > loads[k - 1] else "minimum") for k in range(1, len(points) - 1)
                     if (loads[k] - loads[k - 1]) * (loads[k + 1] - loads[k]) < 0]
        for k, u, kind in turns:
            turning.update((k, k + 1))
            located = u is not None
            state = u if located else points[k].u
            q = point_quantities(membrane, control, state, base, direction)
            limits.append(({**_summary_of_point(q), "kind": kind, "between": [k - 1, k + 1], "located": located}, state))
        bifurcations = []
        for k in range(1, len(points)):
            if (negatives[k] - negatives[k - 1]) % 2 == 1 and k not in turning:
                # a step may jump over a fold without a sampled turn: the tangent's load rate
                # changes sign across a limit point, not across a bifurcation
                u = locate_limit(search(k - 1, k)) if locate else None
                if u is not None:
                    q = point_quantities(membrane, control, u, base, direction)
                    kind = "maximum" if u[-1] >= max(loads[k - 1], loads[k]) else "minimum"
                    limits.append(({**_summary_of_point(q), "kind": kind, "between": [k - 1, k], "located": True}, u))
                    continue
                found = (locate_change(search(k - 1, k), lambda u: negative_count(problem, control, u, base, direction) % 2,
                                       indicator=pivot_switch(problem, control, base, direction)) if locate else None)
                entry = {"between": [k - 1, k], "located": found is not None}
                u = found[1] if found else points[k].u
                entry.update(_summary_of_point(point_quantities(membrane, control, u, base, direction)))
                bifurcations.append(entry)

        def search_between(u_a: np.ndarray, u_b: np.ndarray) -> ChordSearch:
            return ChordSearch(problem, control, PathPoint(u_a, 0.0, 0, 0.0, 0.0), PathPoint(u_b, 0.0, 0, 0.0, 0.0),
                               base, direction, weights, tolerance)

        limit_points = alternating(limits, search_between,
                                   lambda u: _summary_of_point(point_quantities(membrane, control, u, base, direction)),
                                   locate=locate)
        events = []
        switch = state_switch(lambda u: element_stretches(membrane, control, u, base, direction))
        for k in range(1, len(points)):
            before, after = _signature(collected[k - 1]["wrinkled"]), _signature(collected[k]["wrinkled"])
            if before == after:
                continue

            def key(u: np.ndarray) -> tuple[str, ...]:
                return _signature(point_quantities(membrane, control, u, base, direction)["wrinkled"])

            found = locate_change(search(k - 1, k), key, indicator=switch) if locate else None
            entry = {"event": _event_kind(collected[k - 1]["wrinkled"], collected[k]["wrinkled"]), "between": [k - 1, k], "from": list(before), "to": list(after),
                     "located": found is not None}
            u = found[1] if found else points[k].u
            entry.update(_summary_of_point(point_quantities(membrane, control, u, base, direction)))
            events.append(entry)
        waves = []
        for k in range(1, len(points) if modes else 0):
            before, after = collected[k - 1]["critical_wave_number"], collected[k]["critical_wave_number"]
            if bool(before) == bool(after):
                continue

            def unstable(u: np.ndarray) -> bool:
                return bool(point_quantities(membrane, control, u, base, direction, modes)["critical_wave_number"])

            found = locate_change(search(k - 1, k), unstable) if locate else None
            at = point_quantities(membrane, control, found[1] if found else points[k].u, base, direction, modes)
            last = point_quantities(membrane, control, found[0], base, direction, modes) if found else collected[k - 1]
            kind = "loses" if after else "regains"
            waves.append({**_summary_of_point(at), "wave_number": int(at["critical_wave_number"] if after
                                                                      else last["critical_wave_number"]),
                          "kind": kind, "between": [k - 1, k], "located": found is not None})
        return negatives, loads, limit_points, bifurcations, events, waves

    termination, message = followed.termination, followed.message
    if termination == "step too small":
        last = points[-1].u
        message += membrane.stress_free_hint(control, last[:-1], base + float(last[-1]) * direction)
    try:
        negatives, loads, limit_points, bifurcations, events, waves = report(locate)
    except KeyboardInterrupt:  # during the searches: keep the points, report them as sampled
        termination, message = "interrupted", "interrupted by the user while the points were located"
        if on_interrupt is not None:
            on_interrupt(len(points))
        negatives, loads, limit_points, bifurcations, events, waves = report(False)
    arrays = {
        "load": loads, "arclength": np.array([p.s for p in points]),
        "iterations": np.array([p.iterations for p in points]), "step": np.array([p.ds for p in points]),
        "residual_norm": np.array([p.residual_norm for p in points]),
        "negative_eigenvalues": np.array(negatives), "unknowns": np.array([p.u[:-1] for p in points]),
    }
    if modes:
        arrays["critical_wave_number"] = np.array([q["critical_wave_number"] for q in collected], dtype=int)
    for name in ("pressure", "volume_ratio", "fluid_level", "top_position", "max_radius", "r", "z"):
        arrays[name] = np.array([q[name] for q in collected])
    log.info("%s path: %d points, %s%s", control.name, len(points), termination, f" ({message})" if message else "")
    return Branch(case=membrane.case.to_dict(), control=control.name, termination=termination, message=message,
                  arrays=arrays, wrinkled=[q["wrinkled"] for q in collected], limit_points=limit_points,
                  bifurcation_points=bifurcations, events=events, modes_checked=modes,
                  non_axisymmetric_events=waves,
                  timing={"compiled": bool(problem.compiled), "build_s": membrane.build_seconds,
                          "setup_s": setup_seconds, "path_s": path_seconds,
                          "total_s": time.perf_counter() - began, "steps": len(points) - len(history),
                          "newton_iterations": int(sum(p.iterations for p in points[len(history):]))},
                  prestretch_volume=membrane.prestretch_volume, versions=versions())


def ipopt_volume_sequence(membrane: Membrane, volume_ratios: np.ndarray, options: IpoptOptions | dict | None = None
                          ) -> np.ndarray:
    """The paper's other route: a sequence of Ipopt minimisations at prescribed volumes.

    Each minimisation of ``U - F z_N`` subject to ``V = V*`` starts from the previous
    answer (the first from the pre-stretched state); returns the pressures (minus the
    multipliers).  Raises :class:`ConvergenceError` if a minimisation fails.
    """
    y = membrane.start("volume")
    pressures = []
    for ratio in np.asarray(volume_ratios, dtype=float):
        params = membrane.parameters(volume=ratio * membrane.prestretch_volume)
        y, _ = ipopt_solve(membrane.problem, "volume", y, params, options)
        pressures.append(float(y[-1]))
    return np.array(pressures)
