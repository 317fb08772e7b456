"""Benchmarks of wrinkle_casadi, written to docs/performance.md.

What is measured (medians of ``--repeats`` runs, on this machine, in one run so that the
ratios are fair):

1. For N in ``--sizes`` and two cases, the clamped tube (L = 20, delta = 1.2, uniform,
   alpha = 0.1, gas from the pre-stretched state past the pressure maximum to V/Vpre = 4)
   and the reference fluid case (L = 8, M = 0.5, delta = 1.5, rho = 0.2, fluid level past
   its limit point to V/Vpre = 4): the symbolic build, the time per arclength step and the
   corrector iterations per step (the continuation loop alone, interpreted and compiled),
   one residual-and-Jacobian evaluation, one sparse linear solve, the size of the
   generated C and its compile time.
2. The same gas path (the volume values of our path) by: SciPy ``optimize.root`` (hybr)
   on a hand-written NumPy residual with a finite-difference Jacobian; a Newton loop with
   SciPy's ``spsolve`` and the exact sparse Jacobian; Ipopt volume control (a sequence of
   minimisations); ours interpreted and compiled.  Ratios against ours compiled.

3. The commands a user types, each run as its own process, with an empty compiled-kernel
   cache (cold) and then with the cache it left (warm): the README's main job, the
   ``path`` command of the tube at N = 400 (with and without ``--modes 64``; its
   ``timing.path_s`` per step too) and a 12-case sweep on 2 workers; beside them, the
   step time of a plain CasADi arclength script of the same tube (no stability, no
   location), run in this process.

Run: ``python scripts/benchmark.py`` (about 10 minutes), ``--quick`` for a smoke run.
SciPy is needed for the baselines only.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import casadi as ca
import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.discretisation.buffered import BufferedCall
from wrinkle_casadi.discretisation.compiled import COMPILE_FLAGS, build, generate
from wrinkle_casadi.numpy_model import gas_residual, gas_volume
from wrinkle_casadi.path import (_signature, element_stretches, follow, load_direction, load_scale, path_start,
                                 point_quantities, state_switch)
from wrinkle_casadi.solvers.continuation import (ChordSearch, PathPoint, arclength_weights, extrapolate, locate_change,
                                                 locate_limit, negative_count, pivot_switch, trace)


def median_time(fn, repeats: int) -> float:
    """Median wall time of ``repeats`` calls of ``fn``.

    Parameters
    ----------
    fn : callable
        Called without arguments.
    repeats : int
        How many calls.

    Returns
    -------
    float
        Seconds.
    """
    times = []
    for _ in range(repeats):
        began = time.perf_counter()
        fn()
        times.append(time.perf_counter() - began)
    return statistics.median(times)


def tube(nodes: int) -> w.Case:
    """The clamped tube of the benchmark: ``L = 20``, ``delta = 1.2``, uniform.

    Parameters
    ----------
    nodes : int
        Elements ``N`` (the case has ``N + 1`` nodes).

    Returns
    -------
    Case
        The case.
    """
    return w.Case(nodes=nodes + 1, aspect=20, delta=1.2)


def fluid(nodes: int) -> w.Case:
    """The reference fluid case of the benchmark: ``L = 8``, ``M = 0.5``, ``delta = 1.5``, ``rho = 0.2``.

    Parameters
    ----------
    nodes : int
        Elements ``N`` (the case has ``N + 1`` nodes).

    Returns
    -------
    Case
        The case.
    """
    return w.Case(nodes=nodes + 1, aspect=8, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2)


# how far each case's path goes in V/Vpre: both pass their limit point (the gas tube's
# pressure maximum is at V/Vpre = 3.36, the fluid case's level maximum at 8.29)
MAX_RATIO = {"pressure": 4.0, "fluid-level": 10.0}


def continuation_only(membrane: w.Membrane, control: str, max_ratio: float = 4.0):
    """The continuation loop with a bound on V/Vpre and nothing else (no post-processing).

    Parameters
    ----------
    membrane : Membrane
        The membrane.
    control : str
        The control of the path.
    max_ratio : float
        The bound on ``V/Vpre``.

    Returns
    -------
    wrinkle_casadi.solvers.continuation.Trace
        What the loop returns: the points and how it ended.
    """
    problem = membrane.problem
    base, direction = load_direction(membrane, control)
    y0, load0 = path_start(membrane, control)
    volume = problem.energy_call(control)

    def monitor(point):
        v = float(volume(point.u[: problem.size], membrane.effective_parameters(
            control, point.u[:-1], base + point.load * direction))[2][0])
        return "bound" if v >= max_ratio * membrane.prestretch_volume else None

    return trace(problem, control, y0, load0, base, direction, ds=0.05, max_steps=400, monitor=monitor,
                 load_scale=load_scale(membrane, control))


def interleaved_ratio(make, control: str, small: int, large: int, repeats: int) -> float:
    """Median over alternating repeats of (step time at ``large``) / (step time at ``small``).

    Alternating the two sizes exposes both to the same load of a shared machine; the
    per-size medians of the tables come from runs minutes apart.

    Parameters
    ----------
    make : callable
        ``make(N)`` gives the case of ``N`` elements.
    control : str
        The control of the path.
    small, large : int
        The two numbers of elements.
    repeats : int
        How many alternations.

    Returns
    -------
    float
        The median ratio.
    """
    membranes = {n: w.Membrane(make(n), compiled=True) for n in (small, large)}
    bound = MAX_RATIO[control]
    steps = {n: len(continuation_only(m, control, bound).points) - 1 for n, m in membranes.items()}
    ratios = []
    for _ in range(repeats):
        per_step = {}
        for n, m in membranes.items():
            began = time.perf_counter()
            continuation_only(m, control, bound)
            per_step[n] = (time.perf_counter() - began) / steps[n]
        ratios.append(per_step[large] / per_step[small])
    return statistics.median(ratios)


def per_size(make, control: str, n: int, repeats: int) -> dict:
    """Every measurement of one case at one size.

    Parameters
    ----------
    make : callable
        ``make(N)`` gives the case of ``N`` elements.
    control : str
        The control of the path.
    n : int
        Elements.
    repeats : int
        Repeats of each timing.

    Returns
    -------
    dict
        Build times (interpreted, compiled), steps, corrector iterations a step and time a
        step of the loop alone, one Jacobian evaluation, one sparse solve, the size of the C
        source and its compile time, the whole path (with and without the build) and its
        limit points.
    """
    row: dict = {"N": n}
    row["build_s"] = median_time(lambda: w.Membrane(make(n)), repeats)
    membrane = w.Membrane(make(n))
    compiled = w.Membrane(make(n), compiled=True)  # first build compiles, later ones load the cache
    row["build_compiled_s"] = median_time(lambda: w.Membrane(make(n), compiled=True).problem.jacobian_function(control),
                                          repeats)
    bound = MAX_RATIO[control]
    for label, m in (("interpreted", membrane), ("compiled", compiled)):
        raw = continuation_only(m, control, bound)
        steps = len(raw.points) - 1
        row[f"{label}_steps"] = steps
        row[f"{label}_iterations_per_step"] = sum(p.iterations for p in raw.points[1:]) / steps
        row[f"{label}_step_ms"] = 1e3 * median_time(lambda m=m: continuation_only(m, control, bound), repeats) / steps
        row[f"{label}_termination"] = raw.termination
    # one evaluation and one linear solve as the corrector does them: on NumPy buffers, no conversions
    y = membrane.start(control)
    params = membrane.parameters(pressure=0.5, level=4.0)
    for label, m in (("interpreted", membrane), ("compiled", compiled)):
        call = BufferedCall(m.problem.jacobian_function(control))
        row[f"{label}_eval_ms"] = 1e3 * median_time(lambda call=call: [call(y, params) for _ in range(20)],
                                                    repeats) / 20
    j = membrane.problem.jacobian_function(control)(y, params)[0]
    matrix, rhs = ca.MX.sym("J", j.sparsity()), ca.MX.sym("b", j.size1())
    solve = BufferedCall(ca.Function("solve", [matrix, rhs], [ca.solve(matrix, rhs, "csparse")]))
    values, ones = np.array(j.nonzeros()), np.ones(j.size1())
    row["solve_ms"] = 1e3 * median_time(lambda: [solve(values, ones) for _ in range(20)], repeats) / 20
    with tempfile.TemporaryDirectory() as folder:
        problem = membrane.problem
        source = generate([problem.residual_function(control), problem.band_function(control),
                           problem.export_energy_function(control)], folder)
        row["c_bytes"] = os.path.getsize(source)
        row["compile_s"] = median_time(lambda: build(source, os.path.join(folder, "lib.so")), repeats)
    row["follow_compiled_s"] = median_time(lambda: w.follow(compiled, control, max_volume_ratio=bound), repeats)
    row["follow_with_build_s"] = median_time(
        lambda: w.follow(w.Membrane(make(n), compiled=True), control, max_volume_ratio=bound), repeats)
    branch = w.follow(compiled, control, max_volume_ratio=bound)
    row["limit_points"] = len(branch.limit_points)
    return row


MODES = 64  # the wave numbers of the non-axisymmetric check (the command line's default)


def mode_timings(n: int, repeats: int) -> dict:
    """The non-axisymmetric check of one state, ``n = 1 .. MODES``, interpreted and compiled.

    The state is the gas-carrying band of the reference geometry (``M = 0.5``,
    ``delta = 1.5``, ``V/Vpre = 1.5``, unstable from ``n`` in the thirties).

    Parameters
    ----------
    n : int
        Elements.
    repeats : int
        Repeats of each timing.

    Returns
    -------
    dict
        ``N``, the check's time (``K_A, K_B, K_C`` and a Cholesky factorisation per ``n``)
        interpreted and compiled, the compiled time of ``K_A, K_B, K_C`` alone, the time
        with the lowest eigenvalue of every ``n`` and the critical mode, and the
        critical wave number.
    """
    load = w.Load("volume-ratio", 1.5)
    out: dict = {"N": n}
    for label, compiled in (("interpreted", False), ("compiled", True)):
        membrane = w.Membrane(w.Case(nodes=n + 1, thickness=w.LinearThickness(0.5), delta=1.5), compiled=compiled)
        result = membrane.solve(load)
        nodes = np.empty(2 * (n + 1))
        nodes[0::2], nodes[1::2] = result.nodes["r"], result.nodes["z"]
        params = membrane.load_parameters(load)
        params[membrane.problem.parameter_layout["pressure"]] = result.pressure
        analysis = membrane.modes
        check = analysis.check(nodes, params, MODES)
        out[f"{label}_check_ms"] = 1e3 * median_time(lambda: analysis.check(nodes, params, MODES), 3 * repeats)
        if compiled:
            out["coefficients_ms"] = 1e3 * median_time(lambda: analysis.coefficients(nodes, params), 3 * repeats)
            out["eigenvalues_ms"] = 1e3 * median_time(
                lambda: analysis.check(nodes, params, MODES, eigenvalues=True, mode=True), 1)
            out["critical"] = check.critical_wave_number
    return out


def baselines(n: int, repeats: int, fd: bool) -> dict:
    """The gas path of the clamped tube at the volume values of our path, by five routes.

    Parameters
    ----------
    n : int
        Elements.
    repeats : int
        Repeats of each timing.
    fd : bool
        Whether to time SciPy's finite-difference route too (slow on large meshes).

    Returns
    -------
    dict
        ``N``, the number of points, the largest pressure differences of the SciPy routes
        from our path, and ``timings`` by route.
    """
    import scipy.optimize
    import scipy.sparse
    import scipy.sparse.linalg

    membrane = w.Membrane(tube(n))
    compiled = w.Membrane(tube(n), compiled=True)
    branch = w.follow(compiled, "volume", to=4.0 * membrane.prestretch_volume)
    ratios = branch.volume_ratio[1:]
    problem = membrane.problem
    geometry = dict(grid=problem.grid, bottom_radius=membrane.prestretch.bottom_radius,
                    top_radius=membrane.prestretch.top_radius, top_position=membrane.prestretch.top_position)
    vpre = membrane.prestretch_volume

    def numpy_volume_residual(u: np.ndarray, target: float) -> np.ndarray:
        x, p = u[:-1], u[-1]
        r = gas_residual(x, p, thickness=problem.thickness, alpha=0.1, **geometry)
        return np.append(r, gas_volume(x, **geometry) - target)

    start = membrane.start("volume")

    def scipy_fd():
        u = start.copy()
        pressures = []
        for ratio in ratios:
            sol = scipy.optimize.root(numpy_volume_residual, u, args=(ratio * vpre,), method="hybr",
                                      options={"xtol": 1e-12})
            u = sol.x
            pressures.append(u[-1])
        return np.array(pressures)

    jac = problem.jacobian_function("volume")

    def scipy_exact():
        u = start.copy()
        pressures = []
        for ratio in ratios:
            params = membrane.parameters(volume=ratio * vpre)
            for _ in range(30):
                j, r = jac(u, params)
                r = np.asarray(r).ravel()
                if np.max(np.abs(r)) < 1e-10:
                    break
                rows, cols = j.sparsity().get_triplet()
                matrix = scipy.sparse.csc_matrix((np.array(j.nonzeros()), (rows, cols)), shape=(u.size, u.size))
                u = u - scipy.sparse.linalg.spsolve(matrix, r)
            pressures.append(u[-1])
        return np.array(pressures)

    out = {"N": n, "points": int(ratios.size)}
    timings = {}
    if fd:
        timings["SciPy root (hybr), NumPy residual, finite-difference Jacobian"] = median_time(scipy_fd, 1)
        out["fd_max_pressure_difference"] = float(np.max(np.abs(scipy_fd() - branch.pressure[1:])))
    timings["SciPy Newton + spsolve, exact sparse Jacobian"] = median_time(scipy_exact, repeats)
    out["exact_max_pressure_difference"] = float(np.max(np.abs(scipy_exact() - branch.pressure[1:])))
    timings["Ipopt volume control, sequence of minimisations"] = median_time(
        lambda: w.ipopt_volume_sequence(membrane, ratios), repeats)
    timings["ours, arclength, interpreted"] = median_time(
        lambda: w.follow(membrane, "volume", to=4.0 * vpre), repeats)
    timings["ours, arclength, compiled"] = median_time(lambda: w.follow(compiled, "volume", to=4.0 * vpre), repeats)
    out["timings"] = timings
    return out


README_JOB = ["solve", "--M", "0.5", "--delta", "1.5", "--fluid-density", "0.2", "--fluid-level", "8"]
PATH_COMMAND = ["path", "--json", "--aspect", "20", "--delta", "1.2", "--nodes", "400", "--control", "pressure",
                "--to", "3.0", "--max-radius", "4"]
SWEEP_ONE = "sweep, 12 fluid paths (N = 101), 1 worker"
SWEEP_TWO = "sweep, 12 fluid paths (N = 101), 2 workers"
SWEEP_SPEC = """[base]
aspect = 8
nodes = 101
fluid_density = 0.2

[grid]
delta = [1.2, 1.5, 1.8, 2.1]
M = [0.5, 1.0, 1.5]

[run]
kind = "path"
control = "fluid-level"
max_volume_ratio = 3.0
"""


def command(argv: list[str]) -> list[str]:
    """The ``wrinkle-casadi`` command line of ``argv``, in this interpreter's environment."""
    program = shutil.which("wrinkle-casadi")
    return [program, *argv] if program else [sys.executable, "-c", "import sys; from wrinkle_casadi.cli import main; "
                                             "sys.exit(main(sys.argv[1:]))", *argv]


def run_process(argv: list[str], cache: str) -> tuple[float, str]:
    """Wall time of one ``wrinkle-casadi`` process with the compiled cache ``cache``, and its output."""
    env = dict(os.environ, WRINKLE_CASADI_CACHE=cache)
    began = time.perf_counter()
    done = subprocess.run(command(argv), env=env, capture_output=True, text=True)
    seconds = time.perf_counter() - began
    if done.returncode != 0:
        raise RuntimeError(f"wrinkle-casadi {' '.join(argv)} failed: {done.stderr.strip()[-300:]}")
    return seconds, done.stdout


def command_timings(repeats: int) -> dict:
    """The commands a user types, as processes: cold (empty cache) and warm, medians of ``repeats``.

    Parameters
    ----------
    repeats : int
        Runs of each (cold: each with a fresh cache folder).

    Returns
    -------
    dict
        For each command, ``cold_s`` and ``warm_s``; for the path commands also the
        median ``step_ms`` (``timing.path_s / steps``), ``steps`` and
        ``iterations_per_step``; the plain CasADi script's ``plain_step_ms`` and
        ``plain_iterations_per_step``.
    """
    out: dict = {}
    with tempfile.TemporaryDirectory() as work:
        spec = os.path.join(work, "sweep.toml")
        with open(spec, "w", encoding="utf-8") as handle:
            handle.write(SWEEP_SPEC)
        jobs = {
            "README main job (solve, N = 101, n = 1..64)": README_JOB + [
                "--out", os.path.join(work, "reference.npz"), "--plot", os.path.join(work, "reference.png"), "--force"],
            "path, tube N = 400": PATH_COMMAND,
            "path, tube N = 400, --modes 64": PATH_COMMAND + ["--modes", "64"],
            SWEEP_ONE: ["sweep", spec, "--outdir", "{out}", "--workers", "1"],
            SWEEP_TWO: ["sweep", spec, "--outdir", "{out}", "--workers", "2"],
        }
        for name, template in jobs.items():
            cold, warm, steps = [], [], []
            for k in range(repeats):
                cache = os.path.join(work, f"cache_{len(out)}_{k}")
                folders = iter(os.path.join(work, f"out_{len(out)}_{k}_{run}") for run in ("cold", "warm"))

                def argv_of() -> list[str]:
                    folder = next(folders)  # a sweep skips the cases of an existing folder: a new one a run
                    return [folder if a == "{out}" else a for a in template]

                cold.append(run_process(argv_of(), cache)[0])
                argv = argv_of()
                seconds, stdout = run_process(argv, cache)
                warm.append(seconds)
                if argv[0] == "path":
                    timing = json.loads(stdout)["timing"]
                    steps.append((1e3 * timing["path_s"] / timing["steps"], timing["steps"],
                                  timing["newton_iterations"] / timing["steps"]))
            out[name] = {"cold_s": statistics.median(cold), "warm_s": statistics.median(warm)}
            if steps:
                out[name]["step_ms"] = statistics.median(s[0] for s in steps)
                out[name]["steps"], out[name]["iterations_per_step"] = steps[0][1], steps[0][2]
    tube = w.Membrane(w.Case(aspect=20, delta=1.2, nodes=401))
    ours = w.follow(tube, "pressure", to=3.0, max_radius=4)  # the path command's steps
    plain = [plain_casadi_path(tube, "pressure", np.diff(ours.arrays["arclength"])) for _ in range(repeats)]
    out["plain_step_ms"] = statistics.median(p["ms_per_step"] for p in plain)
    out["plain_iterations_per_step"] = plain[0]["iterations_per_step"]
    return out


def sweep_sentence(speed_up: float, workers: int = 2) -> str:
    """The report's sentence on the sweep's speed-up on ``workers`` against one, with the reasons when below ``workers``."""
    text = f"The sweep on {workers} workers against 1 (warm): a speed-up of {speed_up:.2f}."
    if speed_up < workers:
        text += (" Each worker process starts its own interpreter and imports CasADi, which cheap cases do not "
                 "pay back, and the cases differ in cost, so one worker finishes the last long case alone "
                 "(docs/sweeps.md, section 7).")
    return text


def plain_casadi_path(membrane: w.Membrane, control: str, steps: np.ndarray) -> dict:
    """A plain CasADi arclength script: what a user writes on top of CasADi alone.

    The problem's residual expanded into one SX graph (``Function.expand``), the bordered
    system and its sparse Jacobian by ``casadi.jacobian``, CasADi's ``newton``
    rootfinder as the corrector and a sparse ``casadi.solve`` for the tangent, called
    with NumPy arrays each step; no stability, no location.  It takes the given arclength
    ``steps`` in the package's metric (the steps of our path), so both do the same work.

    Parameters
    ----------
    membrane : Membrane
        The membrane (interpreted).
    control : str
        The load control.
    steps : array
        The arclength steps.

    Returns
    -------
    dict
        ``steps``, ``ms_per_step``, ``iterations_per_step`` and the final ``load``.
    """
    problem = membrane.problem
    residual = problem.residual_function(control).expand()
    n = residual.size1_in(0)
    entry = problem.parameter_layout[w.control_of(control).parameter]
    base = membrane.parameters()
    base[entry] = 0.0
    direction = np.zeros_like(base)
    direction[entry] = 1.0
    weights = np.concatenate([np.full(n, 1.0 / n), [1.0]])
    u = ca.SX.sym("u", n + 1)
    data = ca.SX.sym("data", 2 * (n + 1) + 1)  # anchor, weighted tangent, ds
    r = residual(u[:n], ca.DM(base) + u[n] * ca.DM(direction))
    arc = ca.dot(data[n + 1 : 2 * (n + 1)], u - data[: n + 1]) - data[-1]
    solver = ca.rootfinder("corrector", "newton", ca.Function("g", [u, data], [ca.vertcat(r, arc)]),
                           {"abstol": 1e-10, "max_iter": 20})
    jacobian = ca.Function("jacobian", [u], [ca.jacobian(r, u)])
    last = ca.DM.zeros(n + 1)
    last[-1] = 1.0
    uk = np.append(membrane.start(control), 0.0)
    tangent = np.zeros(n + 1)
    tangent[-1] = 1.0
    iterations = 0
    began = time.perf_counter()
    for ds in steps:
        bordered = ca.vertcat(jacobian(uk), ca.DM(weights * tangent).T)
        t = np.asarray(ca.solve(bordered, last, "csparse")).ravel()  # the tangent: a sparse bordered solve
        tangent = t / np.sqrt(np.dot(weights * t, t))
        uk = np.asarray(solver(uk + ds * tangent, np.concatenate([uk, weights * tangent, [ds]]))).ravel()
        iterations += int(solver.stats().get("iter_count", 0))
    seconds = time.perf_counter() - began
    return {"steps": len(steps), "ms_per_step": 1e3 * seconds / len(steps), "iterations_per_step": iterations / len(steps),
            "load": float(uk[-1])}

def location_costs(nodes: int = 400) -> dict:
    """Solves each located point of the path command's tube takes, against bisection.

    The path is followed as ``PATH_COMMAND`` follows it; each limit point, bifurcation and
    event is then located again on the chord of its neighbours with the solves counted:
    limit points by :func:`locate_limit`; bifurcations and events by :func:`locate_change`
    with their test functions and with plain bisection (``indicator=None``).  For events
    also the error of the cheapest estimate without solves, the same bisection on the cubic
    through the path's points.
    """
    membrane = w.Membrane(w.Case(nodes=nodes, aspect=20, delta=1.2), compiled=True)
    branch = follow(membrane, "pressure", to=3.0, max_radius=4)
    problem, (base, direction) = membrane.problem, load_direction(membrane, "pressure")
    loads, arclength = branch.arrays["load"], branch.arrays["arclength"]
    states = [np.append(y, load) for y, load in zip(branch.arrays["unknowns"], loads)]
    weights = arclength_weights(states[0].size - 1, load_scale(membrane, "pressure"))

    def counted(k0: int, k1: int) -> tuple[ChordSearch, list]:
        search = ChordSearch(problem, "pressure", PathPoint(states[k0], 0, 0, 0, 0), PathPoint(states[k1], 0, 0, 0, 0),
                             base, direction, weights)
        solves, point = [], search.point
        search.point = lambda sigma: (solves.append(sigma), point(sigma))[1]
        return search, solves

    def cubic_change(k: int, key) -> float:
        """The load where ``key`` changes on the cubic through the points around step ``k``."""
        window = [j for j in (k - 2, k - 1, k, k + 1) if 0 <= j < len(states)]
        curve = lambda s: extrapolate([arclength[j] for j in window], [states[j] for j in window], s)  # noqa: E731
        lo, hi, before = arclength[k - 1], arclength[k], key(states[k - 1])
        while hi - lo > 1e-10 * (arclength[k] - arclength[k - 1]):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if key(curve(mid)) == before else (lo, mid)
        return float(curve(hi)[-1])

    rows = []
    for lp in branch.limit_points:
        if lp["inserted"]:
            continue
        search, solves = counted(*lp["between"])
        locate_limit(search)
        rows.append({"what": f"limit point ({lp['kind']})", "load": lp["load"], "solves": len(solves)})
    parity = lambda u: negative_count(problem, "pressure", u, base, direction) % 2  # noqa: E731
    signature = lambda u: _signature(point_quantities(membrane, "pressure", u, base, direction)["wrinkled"])  # noqa: E731
    stretches = lambda u: element_stretches(membrane, "pressure", u, base, direction)  # noqa: E731
    for what, entries, key, indicator in (
            ("bifurcation", branch.bifurcation_points, parity, pivot_switch(problem, "pressure", base, direction)),
            ("band event", branch.events, signature, state_switch(stretches))):
        for entry in entries:
            k0, k1 = entry["between"]
            row = {"what": what if what == "bifurcation" else f"band {entry['event']}"}
            for name, test in (("solves", indicator), ("bisection_solves", None)):
                search, solves = counted(k0, k1)
                found = locate_change(search, key, indicator=test)
                row[name] = len(solves)
                row["load" if test is not None else "bisection_load"] = float(found[1][-1])
            if what == "band event":
                row["cubic_error"] = abs(cubic_change(k1, key) - row["load"])
            rows.append(row)
    return {"N": nodes, "rows": rows}


def machine() -> str:
    """One line about this machine: CPU, cores, Python, CasADi and NumPy versions.

    Returns
    -------
    str
        The line.
    """
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.splitlines()[:1]
    return (f"{cpu}, {os.cpu_count()} cores; Python {platform.python_version()}, CasADi {ca.__version__}, "
            f"NumPy {np.__version__}; {gcc[0] if gcc else 'no gcc'}, kernels built with {' '.join(COMPILE_FLAGS)}")


NOTES_MARKER = "<!-- Below this line: notes kept by scripts/benchmark.py when it rewrites the tables. -->"

TARGETS = {"step_ms": 2.0, "path_s": 0.5, "ratio": 4.5, "speedup": 30.0, "modes_ms": 5.0, "command_step_ms": 2.0,
           "command_modes_step_ms": 4.0, "warm_s": 1.5, "cold_s": 5.0, "plain_speedup": 10.0}


def targets_table(rows: dict, base: list[dict], ratios: dict | None = None, modes: list[dict] | None = None,
                  commands: dict | None = None) -> list[str]:
    """Where the performance targets stand, from this run's numbers.

    The size ratio is the median of alternating runs (``ratios``, by case) where given,
    otherwise the ratio of the tables' medians.

    Parameters
    ----------
    rows : dict
        The :func:`per_size` rows of each case.
    base : list of dict
        The :func:`baselines`.
    ratios : dict, optional
        The :func:`interleaved_ratio` of each case.
    modes : list of dict, optional
        The :func:`mode_timings`.
    commands : dict, optional
        The :func:`command_timings`.

    Returns
    -------
    list of str
        Markdown lines: a table of the targets, or a note that this run left out their sizes.
    """
    gas, fluid = (({r["N"]: r for r in table}) for table in rows.values())
    lines = ["## Where the targets stand (this run)", "", "| target | measured | status |", "|---|---|---|"]

    def status(ok: bool) -> str:
        return "met" if ok else "not met"

    if 400 in gas and 400 in fluid:
        steps = [gas[400]["compiled_step_ms"], fluid[400]["compiled_step_ms"]]
        lines.append(f"| N = 400: one arclength step <= {TARGETS['step_ms']:g} ms (compiled) | {steps[0]:.2f} ms (gas "
                     f"tube), {steps[1]:.2f} ms (fluid case) | {status(max(steps) <= TARGETS['step_ms'])} |")
        paths = [gas[400]["follow_with_build_s"], fluid[400]["follow_with_build_s"]]
        lines.append(f"| N = 400: whole path <= {TARGETS['path_s']:g} s including the symbolic build | "
                     f"{paths[0]:.3f} s (gas), {paths[1]:.3f} s (fluid) | {status(max(paths) <= TARGETS['path_s'])} |")
    if ratios and len(ratios) == 2:
        size = list(ratios.values())
        lines.append(f"| per-step cost N = 1600 over N = 400 <= {TARGETS['ratio']:g} (median of alternating runs) | "
                     f"{size[0]:.2f} (gas), {size[1]:.2f} (fluid) | {status(max(size) <= TARGETS['ratio'])} |")
    elif all(k in gas and k in fluid for k in (400, 1600)):
        size = [t[1600]["compiled_step_ms"] / t[400]["compiled_step_ms"] for t in (gas, fluid)]
        lines.append(f"| per-step cost N = 1600 over N = 400 <= {TARGETS['ratio']:g} | {size[0]:.2f} (gas), "
                     f"{size[1]:.2f} (fluid) | {status(max(size) <= TARGETS['ratio'])} |")
    for b in base:
        fd = b["timings"].get("SciPy root (hybr), NumPy residual, finite-difference Jacobian")
        if fd is not None and b["N"] == 400:
            speedup = fd / b["timings"]["ours, arclength, compiled"]
            lines.append(f"| at least {TARGETS['speedup']:g}x faster than the SciPy finite-difference path "
                         f"(N = 400) | {speedup:.0f}x | {status(speedup >= TARGETS['speedup'])} |")
    for m in modes or []:
        if m["N"] == 400:
            lines.append(f"| N = 400: K_n and its inertia for all n <= {MODES} <= {TARGETS['modes_ms']:g} ms "
                         f"(compiled) | {m['compiled_check_ms']:.2f} ms | "
                         f"{status(m['compiled_check_ms'] <= TARGETS['modes_ms'])} |")
    if commands:
        path, modal = commands.get("path, tube N = 400"), commands.get("path, tube N = 400, --modes 64")
        job = commands.get("README main job (solve, N = 101, n = 1..64)")
        if path and modal:
            lines.append(f"| `path` command, N = 400: path_s / steps <= {TARGETS['command_step_ms']:g} ms, <= "
                         f"{TARGETS['command_modes_step_ms']:g} ms with `--modes 64` | {path['step_ms']:.2f} ms, "
                         f"{modal['step_ms']:.2f} ms | {status(path['step_ms'] <= TARGETS['command_step_ms'] and modal['step_ms'] <= TARGETS['command_modes_step_ms'])} |")
            lines.append(f"| `path` command, N = 400: process <= {TARGETS['warm_s']:g} s warm, <= "
                         f"{TARGETS['cold_s']:g} s cold | {path['warm_s']:.2f} s, {path['cold_s']:.2f} s | "
                         f"{status(path['warm_s'] <= TARGETS['warm_s'] and path['cold_s'] <= TARGETS['cold_s'])} |")
            speedup = commands["plain_step_ms"] / path["step_ms"]
            lines.append(f"| at least {TARGETS['plain_speedup']:g}x faster a step than a plain CasADi arclength "
                         f"script (N = 400) | {speedup:.1f}x | {status(speedup >= TARGETS['plain_speedup'])} |")
        if job:
            lines.append(f"| README main job: process <= {TARGETS['warm_s']:g} s warm | {job['warm_s']:.2f} s | "
                         f"{status(job['warm_s'] <= TARGETS['warm_s'])} |")
    if len(lines) == 4:  # the targets are set at N = 400 and 1600, which this run left out
        return lines[:2] + ["The targets are set at N = 400 and 1600; this run did not include them.", ""]
    return lines + [""]


def kept_notes(path: str) -> list[str]:
    """The hand-written notes below the marker of an existing report (kept on rewrite).

    Parameters
    ----------
    path : str
        The report.

    Returns
    -------
    list of str
        The marker and the notes (only the marker if the file or its notes are missing).
    """
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except OSError:
        return [NOTES_MARKER, ""]
    if NOTES_MARKER not in text:
        return [NOTES_MARKER, ""]
    return [NOTES_MARKER + text.split(NOTES_MARKER, 1)[1].rstrip("\n"), ""]


def write_report(path: str, rows: dict, base: list[dict], repeats: int, ratios: dict | None = None,
                 modes: list[dict] | None = None, commands: dict | None = None, locations: dict | None = None
                 ) -> None:
    """Write the Markdown report of the run to ``path`` (atomically), keeping its notes.

    Parameters
    ----------
    path : str
        The report.
    rows : dict
        The :func:`per_size` rows of each case.
    base : list of dict
        The :func:`baselines`.
    repeats : int
        Repeats of each timing.
    ratios : dict, optional
        The :func:`interleaved_ratio` of each case.
    modes : list of dict, optional
        The :func:`mode_timings`.
    commands : dict, optional
        The :func:`command_timings`.
    locations : dict, optional
        The :func:`location_costs`.
    """
    lines = ["# Performance", "",
             f"Written by `scripts/benchmark.py` on {time.strftime('%Y-%m-%d')}. Machine: {machine()}.",
             f"Times are medians of {repeats} repeats in one run (the machine is shared: compare ratios).", ""]
    for name, table in rows.items():
        lines += [f"## {name}", "",
                  "| N | build s | step ms (interp.) | step ms (compiled) | iters/step | eval ms (interp.) | "
                  "eval ms (compiled) | solve ms | C bytes | gcc s | path s (compiled, built) | "
                  "path s incl. build | limit points |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in table:
            lines.append(
                f"| {r['N']} | {r['build_s']:.3f} | {r['interpreted_step_ms']:.2f} | {r['compiled_step_ms']:.2f} | "
                f"{r['compiled_iterations_per_step']:.2f} | {r['interpreted_eval_ms']:.3f} | "
                f"{r['compiled_eval_ms']:.3f} | {r['solve_ms']:.3f} | {r['c_bytes']} | {r['compile_s']:.2f} | "
                f"{r['follow_compiled_s']:.3f} | {r['follow_with_build_s']:.3f} | {r['limit_points']} |")
        lines.append("")
        by_n = {r["N"]: r for r in table}
        if 400 in by_n and 1600 in by_n:
            ratio = by_n[1600]["compiled_step_ms"] / by_n[400]["compiled_step_ms"]
            text = f"Per-step cost N = 1600 over N = 400 (compiled): {ratio:.2f} from the table"
            if ratios and name in ratios:
                text += f", {ratios[name]:.2f} as the median of alternating runs of the two sizes"
            lines += [text + ".", ""]
    for b in base:
        lines += [f"## The same gas path by five routes (clamped tube, N = {b['N']}, {b['points']} points)", "",
                  "| route | time s | ratio to ours compiled |", "|---|---|---|"]
        ours = b["timings"]["ours, arclength, compiled"]
        for route, t in b["timings"].items():
            lines.append(f"| {route} | {t:.3f} | {t / ours:.1f} |")
        lines.append("")
        if "fd_max_pressure_difference" in b:
            lines.append(f"Largest pressure difference to our path: finite-difference SciPy "
                         f"{b['fd_max_pressure_difference']:.1e}, exact-Jacobian SciPy "
                         f"{b['exact_max_pressure_difference']:.1e}.")
            lines.append("")
    if modes:
        lines += [f"## Non-axisymmetric check, n = 1..{MODES} (gas-carrying band, M = 0.5, delta = 1.5, "
                  "V/Vpre = 1.5)", "",
                  "| N | check ms (interp.) | check ms (compiled) | K_A, K_B, K_C ms (compiled) | "
                  "with eigenvalues and mode ms (compiled) | critical n |", "|---|---|---|---|---|---|"]
        for m in modes:
            lines.append(f"| {m['N']} | {m['interpreted_check_ms']:.2f} | {m['compiled_check_ms']:.2f} | "
                         f"{m['coefficients_ms']:.3f} | {m['eigenvalues_ms']:.1f} | {m['critical']} |")
        lines += ["", "The check is the assembly of `K_A, K_B, K_C` and the positive-definiteness test of "
                  "`M^-1/2 K_n M^-1/2 + tau I` for each wave number: interpreted, a LAPACK `dpbtrf` "
                  "per `n`; compiled, the generated banded `L D L^T` that factorises eight wave numbers "
                  "in one pass over the columns.", ""]
    if commands:
        lines += ["## The commands a user types, as processes (compiled by default)", "",
                  "| command | cold s (empty cache) | warm s | path_s / steps ms | steps | Newton iterations / step |",
                  "|---|---|---|---|---|---|"]
        for name, c in commands.items():
            if not isinstance(c, dict):
                continue
            step = f"{c['step_ms']:.2f} | {c['steps']} | {c['iterations_per_step']:.2f}" if "step_ms" in c else "| |"
            lines.append(f"| `{name}` | {c['cold_s']:.2f} | {c['warm_s']:.2f} | {step} |")
        lines += ["", "Cold: a fresh `$WRINKLE_CASADI_CACHE`, so the process generates and compiles its kernels; "
                  "warm: the same command again. The path command is `wrinkle-casadi " + " ".join(PATH_COMMAND)
                  + "`; its `timing.path_s` covers the steps (each point's record included), not the setup "
                  "(`timing.setup_s`) or the stability counts and located points after the steps. "
                  f"A plain CasADi arclength script of the same tube with the same arclength steps "
                  f"(`plain_casadi_path`: the residual expanded to SX, CasADi's `newton` rootfinder, a sparse "
                  f"tangent solve) takes "
                  f"{commands['plain_step_ms']:.2f} ms a step ({commands['plain_iterations_per_step']:.2f} Newton "
                  "iterations a step)."]
        if isinstance(commands.get(SWEEP_ONE), dict) and isinstance(commands.get(SWEEP_TWO), dict):
            lines += ["", sweep_sentence(commands[SWEEP_ONE]["warm_s"] / commands[SWEEP_TWO]["warm_s"])]
        lines.append("")
    if locations:
        lines += [f"## Located points of the path command (N = {locations['N']}): corrector solves on the chord", "",
                  "| point | load | solves | solves by bisection | load by bisection | cubic estimate's load error |",
                  "|---|---|---|---|---|---|"]
        for r in locations["rows"]:
            bisection = (f"{r['bisection_solves']} | {r['bisection_load']:.10f}" if "bisection_solves" in r else "| ")
            cubic = f"{r['cubic_error']:.1e}" if "cubic_error" in r else ""
            lines.append(f"| {r['what']} | {r['load']:.10f} | {r['solves']} | {bisection} | {cubic} |")
        lines += ["", "Limit points: the bracketed secant on the tangent's load rate; bifurcations: the pivot "
                  "test function; band events: the switching element's state margin (`docs/theory.md` sections "
                  "12.7 to 12.9). Both are bracketed to `1e-8 (1 + |load|)` in the load, as bisection is. The "
                  "cubic estimate bisects the event on the cubic through the path's neighbouring points, "
                  "without solves.", ""]
    lines += ["Step time is the continuation loop alone (predictor, bordered corrector, step control, a volume "
              "bound); `path s` is the full `follow` with per-point stability, wrinkle bands, limit points and "
              "events. `eval ms` is one residual-and-Jacobian evaluation and `solve ms` one sparse LU solve of "
              "the Jacobian, both called as the corrector calls them (NumPy buffers, no conversions).", ""]
    lines += targets_table(rows, base, ratios, modes, commands)
    lines += kept_notes(path)
    with open(path + ".tmp", "w", encoding="utf-8") as handle:
        handle.write("\n".join(lines))
    os.replace(path + ".tmp", path)


def main(argv=None) -> dict:
    """Run the benchmarks and write the report.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--sizes``, ``--baseline-sizes``, ``--repeats``, ``--out``, ``--quick``; ``None``
        reads ``sys.argv``.

    Returns
    -------
    dict
        The rows of each case and the baselines.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 400, 1600, 6400])
    parser.add_argument("--baseline-sizes", type=int, nargs="+", default=[100, 400])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", default=os.path.join("docs", "performance.md"))
    parser.add_argument("--quick", action="store_true", help="sizes 50 and 100, one repeat")
    args = parser.parse_args(argv)
    if args.quick:
        args.sizes, args.baseline_sizes, args.repeats = [50, 100], [50], 1
    cases = {"Clamped tube, gas (pressure control, past the maximum to V/Vpre = 4)": (tube, "pressure"),
             "Reference fluid case (fluid-level control, past the limit to V/Vpre = 10)": (fluid, "fluid-level")}
    rows = {name: [per_size(make, control, n, args.repeats) for n in args.sizes]
            for name, (make, control) in cases.items()}
    # the target's ratio (N = 1600 over N = 400), only when both sizes are benchmarked
    ratios = {name: interleaved_ratio(make, control, 400, 1600, max(5, 3 * args.repeats))
              for name, (make, control) in cases.items()} if {400, 1600} <= set(args.sizes) else {}
    base = [baselines(n, args.repeats, fd=n <= 400) for n in args.baseline_sizes]
    modes = [mode_timings(n, args.repeats) for n in args.baseline_sizes]
    commands = None if args.quick else command_timings(args.repeats)
    locations = location_costs(100 if args.quick else 400)
    write_report(args.out, rows, base, args.repeats, ratios, modes, commands, locations)
    print(open(args.out, encoding="utf-8").read())
    return {"rows": rows, "baselines": base}


if __name__ == "__main__":
    main()
