"""Two routes to the same equilibria: energy minimisation (Ipopt) against residual solving (Newton).

Question
--------
The discrete equilibria are the stationary points of one potential.  Newton load
stepping solves its gradient (the residual); Ipopt minimises the potential itself, with
the volume as a constraint where the volume is prescribed.  Do both routes find the same
states, at what cost, and how reliable is each?  And does the paper's other route along a
gas path, a sequence of minimisations at prescribed volumes, reproduce the arclength path?

Setup
-----
The reference case: ``L = 8``, ``M = 0.5``, ``delta = 1.5``, ``alpha = 0.1``, fixed ends,
default mesh 81 nodes; for the fluid loads ``rho = 0.2``.  Eight loads, two of each kind,
all on the stable part of their paths: gas pressure 0.2 and 0.6, gas volume ratio 1.3 and
2.0, fluid level 4 and 8, fluid volume ratio 0.5 and 1.0.

Numerical choices
-----------------
* Each solver starts from the pre-stretched state, as ``Membrane.solve`` does: Newton
  steps the load (first step 0.25 of the load, growth 1.5, halving on failure), Ipopt
  minimises in one go (``tol = 1e-13``, exact Hessian).  Both answers must pass the same
  equilibrium-residual check (``1e-10`` for Newton, ``1e-9`` for Ipopt).
* Agreement: the largest nodal difference ``max(|dr|, |dz|)`` and the difference of the
  pressure (multiplier) or level.
* Cost: total Newton iterations over all load steps against Ipopt iterations, and the
  solver's own wall time (``solver_stats["seconds"]``), median of 5 repeats after a first
  call that also builds the solver (its time is kept apart).  Times are of the machine
  that runs the study and go in the data and docs only, never in tests.
* Reliability: both routes on a sweep of 14 gas volume ratios (1.5 to 8) and 16 fluid
  volume ratios (0.5 to 8), started from the pre-stretched state.  An answer is
  ``spurious`` if it passes the residual check but has a radius ``r <= 0`` (the meridian
  crosses the axis) or, for Ipopt, is not Newton's state (nodal difference above 1e-8).
  Nothing in the discrete problem keeps ``r > 0``: with ``lambda2 = r <= 1`` and
  ``lambda1 <= 1`` an element is "slack" with zero energy, so a meridian folded through
  the axis can meet the volume constraint at zero strain energy and zero pressure, a
  global minimum Ipopt may find.
* The gas path: arclength continuation in the volume to ``V/Vpre = 4`` (default step
  control), then ``ipopt_volume_sequence`` at the same volume ratios, each minimisation
  started from the previous answer.  Compared: the pressures point by point, and the
  times.
"""

from __future__ import annotations

import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common
from wrinkle_casadi.studies.common import follow

NAME = "routes"
QUESTION = ("Do Ipopt energy minimisation and Newton residual solving find the same equilibria, at what cost "
            "and how reliably; does an Ipopt volume sequence reproduce the arclength path?")

DELTA, RHO = 1.5, 0.2
LOADS = (("gas", "pressure", 0.2), ("gas", "pressure", 0.6), ("gas", "volume-ratio", 1.3), ("gas", "volume-ratio", 2.0),
         ("fluid", "fluid-level", 4.0), ("fluid", "fluid-level", 8.0), ("fluid", "fluid-volume-ratio", 0.5),
         ("fluid", "fluid-volume-ratio", 1.0))
REPEATS = 5
SWEEP = {"volume-ratio": ("gas", np.linspace(1.5, 8.0, 14)), "fluid-volume-ratio": ("fluid", np.linspace(0.5, 8.0, 16))}
PATH_TO = 4.0
SOLVERS = ("newton", "ipopt")


def membranes(nodes: int) -> dict:
    """The two membranes of the study: the reference case with gas only, and with the fluid.

    Parameters
    ----------
    nodes : int
        Mesh nodes.

    Returns
    -------
    dict
        ``{"gas": Membrane, "fluid": Membrane}``.
    """
    case = w.Case(aspect=8.0, thickness=w.LinearThickness(0.5), delta=DELTA, nodes=nodes)
    return {"gas": w.Membrane(case), "fluid": w.Membrane(case.replace(fluid_density=RHO))}


def timed(membrane: w.Membrane, load: w.Load, solver: str) -> tuple[w.Result, dict]:
    """Solve ``load`` once, then ``REPEATS`` more times, and time the repeats.

    Parameters
    ----------
    membrane : Membrane
        The membrane.
    load : Load
        The load.
    solver : {"newton", "ipopt"}
        The route.

    Returns
    -------
    result : Result
        The last solve.
    stats : dict
        Iterations, load steps, Ipopt's status, the first and the median solver seconds, the
        median total seconds of a solve and the residual norm.
    """
    first = membrane.solve(load, solver)
    seconds, totals = [], []
    result = first
    for _ in range(REPEATS):
        result = membrane.solve(load, solver)
        seconds.append(result.solver_stats["seconds"])
        totals.append(result.timing["solve_s"])
    return result, {"iterations": int(result.solver_stats["iterations"]),
                    "steps": result.solver_stats.get("steps"),
                    "failed_steps": result.solver_stats.get("failed_steps"),
                    "return_status": result.solver_stats.get("return_status"),
                    "first_seconds": first.solver_stats["seconds"], "median_seconds": float(np.median(seconds)),
                    "median_solve_s": float(np.median(totals)), "residual_norm": result.residual_norm}


def compare(models: dict) -> list[dict]:
    """Solve every load of ``LOADS`` by both routes and compare the answers and their cost.

    Parameters
    ----------
    models : dict
        The membranes of :func:`membranes`.

    Returns
    -------
    list of dict
        One row a load: the largest nodal, pressure and level differences, the state
        (pressure, level, volume ratio, bands, stability, smallest radius) and the statistics
        of each route.
    """
    rows = []
    for medium, kind, value in LOADS:
        load = w.Load(kind, value)
        results, stats = {}, {}
        for solver in SOLVERS:
            results[solver], stats[solver] = timed(models[medium], load, solver)
        n, i = results["newton"], results["ipopt"]
        nodes = max(float(np.max(np.abs(n.nodes["r"] - i.nodes["r"]))), float(np.max(np.abs(n.nodes["z"] - i.nodes["z"]))))
        rows.append({"medium": medium, "kind": kind, "value": value, "max_node_difference": nodes,
                     "pressure_difference": abs(n.pressure - i.pressure),
                     "level_difference": None if n.fluid_level is None else abs(n.fluid_level - i.fluid_level),
                     "pressure": n.pressure, "fluid_level": n.fluid_level, "volume_ratio": n.volume_ratio,
                     "band": n.wrinkled, "stable": n.stability["stable"],
                     "min_radius": min(float(np.min(n.nodes["r"])), float(np.min(i.nodes["r"]))), "newton": stats["newton"],
                     "ipopt": stats["ipopt"]})
    return rows


def sweep(models: dict) -> dict:
    """Outcome of both routes, from the pre-stretched state, over a range of volumes.

    An answer that passes the residual check is still called ``spurious`` when a radius
    is not positive (the meridian crosses the axis: no physical state) or, for Ipopt, when
    it is not the state Newton found (nodal difference above 1e-8).

    Parameters
    ----------
    models : dict
        The membranes of :func:`membranes`.

    Returns
    -------
    dict
        For each load kind of ``SWEEP``, one entry a value: per route ``outcome``
        (``converged``, ``spurious`` or ``failed``), iterations, seconds, smallest radius,
        strain energy, pressure; and the nodal difference between the routes.
    """
    out = {}
    for kind, (medium, values) in SWEEP.items():
        entries = []
        for value in values:
            entry = {"value": float(value)}
            reference = None
            for solver in SOLVERS:
                began = time.perf_counter()
                try:
                    result = models[medium].solve(w.Load(kind, float(value)), solver)
                except w.ConvergenceError as exc:
                    entry[solver] = {"outcome": "failed", "message": str(exc), "seconds": time.perf_counter() - began}
                    continue
                smallest = float(np.min(result.nodes["r"]))
                entry[solver] = {"outcome": "converged" if smallest > 0 else "spurious",
                                 "iterations": int(result.solver_stats["iterations"]),
                                 "seconds": time.perf_counter() - began, "min_radius": smallest,
                                 "energy": result.energy, "pressure": result.pressure,
                                 "return_status": result.solver_stats.get("return_status")}
                if solver == "newton":
                    reference = result
                elif reference is not None:
                    difference = float(np.max(np.abs(reference.nodes["r"] - result.nodes["r"])))
                    entry["max_node_difference"] = difference
                    if difference > 1e-8:
                        entry[solver]["outcome"] = "spurious"
            entries.append(entry)
        out[kind] = entries
    return out


def sequence(membrane: w.Membrane) -> dict:
    """The arclength volume path to ``PATH_TO`` and an Ipopt volume sequence at its points.

    Parameters
    ----------
    membrane : Membrane
        The gas membrane.

    Returns
    -------
    dict
        The volume ratios, the pressures of both, their difference, the times and the Newton
        iterations of the path, and how the path ended.
    """
    began = time.perf_counter()
    branch = follow(membrane, "volume", to=PATH_TO * membrane.prestretch_volume)
    path_total = time.perf_counter() - began
    a = branch.arrays
    ratios = a["volume_ratio"][1:]
    began = time.perf_counter()
    pressures = w.ipopt_volume_sequence(membrane, ratios)
    sequence_seconds = time.perf_counter() - began
    return {"volume_ratio": ratios, "path_pressure": a["pressure"][1:], "sequence_pressure": pressures,
            "difference": np.abs(pressures - a["pressure"][1:]), "points": int(ratios.size),
            "path_s": branch.timing["path_s"], "path_total_s": path_total,
            "newton_iterations": branch.timing["newton_iterations"], "sequence_s": sequence_seconds,
            "termination": branch.termination}


def claims(rows: list[dict], swept: dict, seq: dict) -> dict:
    """The study's claims, in words with their numbers.

    Parameters
    ----------
    rows : list of dict
        The comparison of :func:`compare`.
    swept : dict
        The outcomes of :func:`sweep`.
    seq : dict
        The sequence of :func:`sequence`.

    Returns
    -------
    dict of str to str
        One sentence a claim.
    """
    worst = max(rows, key=lambda r: r["max_node_difference"])
    ratios = [r["newton"]["median_seconds"] / r["ipopt"]["median_seconds"] for r in rows]
    newton_it = [r["newton"]["iterations"] for r in rows]
    ipopt_it = [r["ipopt"]["iterations"] for r in rows]

    def outcomes(kind: str, solver: str, outcome: str) -> list[dict]:
        return [e for e in swept[kind] if e[solver]["outcome"] == outcome]

    def listed(entries: list[dict]) -> str:
        return ", ".join(f"{e['value']:g}" for e in entries)

    out = {
        "same_equilibria": (
            f"On all {len(rows)} loads Newton and Ipopt agree: largest nodal difference "
            f"{worst['max_node_difference']:.1e} ({worst['kind']} {worst['value']:g}); pressure multipliers within "
            f"{max(r['pressure_difference'] for r in rows):.1e}, levels within "
            f"{max(r['level_difference'] or 0.0 for r in rows):.1e}."),
        "iterations": (
            f"Newton load stepping needs {min(newton_it)}-{max(newton_it)} iterations in total (over "
            f"{min(r['newton']['steps'] for r in rows)}-{max(r['newton']['steps'] for r in rows)} load steps), Ipopt "
            f"{min(ipopt_it)}-{max(ipopt_it)}; the most Newton work is gas pressure "
            f"{max((r for r in rows if r['kind'] == 'pressure'), key=lambda r: r['newton']['iterations'])['value']:g} "
            f"({max(r['newton']['iterations'] for r in rows if r['kind'] == 'pressure')} iterations), where the "
            f"fully wrinkled start is soft."),
        "times": (
            f"Median solver time (5 repeats, this machine): Newton/Ipopt ratio {min(ratios):.2f}-{max(ratios):.2f}; "
            f"Newton {min(r['newton']['median_seconds'] for r in rows) * 1e3:.0f}-"
            f"{max(r['newton']['median_seconds'] for r in rows) * 1e3:.0f} ms, Ipopt "
            f"{min(r['ipopt']['median_seconds'] for r in rows) * 1e3:.0f}-"
            f"{max(r['ipopt']['median_seconds'] for r in rows) * 1e3:.0f} ms."),
    }
    for kind, label in (("volume-ratio", "gas volume"), ("fluid-volume-ratio", "fluid volume")):
        values = SWEEP[kind][1]
        parts = []
        for solver in SOLVERS:
            failed, spurious = outcomes(kind, solver, "failed"), outcomes(kind, solver, "spurious")
            text = f"{solver}: failures {len(failed)}"
            if failed:
                text += f" (at {listed(failed)})"
            text += f", spurious answers {len(spurious)}"
            if spurious:
                text += (f" (at {listed(spurious)}; smallest radius "
                         f"{min(e[solver]['min_radius'] for e in spurious):.3g}, strain energy "
                         f"{max(e[solver]['energy'] for e in spurious):.3g})")
            parts.append(text)
        out[f"reliability_{kind}"] = (f"From the pre-stretched state over {len(values)} {label} ratios "
                                      f"{values[0]:g}-{values[-1]:g}: " + "; ".join(parts) + ".")
    out["sequence_matches_path"] = (
        f"The Ipopt volume sequence at the {seq['points']} volume ratios of the arclength path (to V/Vpre = "
        f"{PATH_TO:g}) gives the path's pressures to {np.max(seq['difference']):.1e}; the path took "
        f"{seq['path_s']:.2f} s ({seq['newton_iterations']} Newton iterations), the sequence {seq['sequence_s']:.2f} s.")
    return out


def main(argv=None) -> dict:
    """Compare the two routes on eight loads, over volume sweeps, and along a volume path.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir`` and ``--nodes`` (:func:`~wrinkle_casadi.studies.common.parse`); ``None``
        reads ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``routes.json``.
    """
    args = common.parse(NAME, QUESTION, argv, nodes=81)
    began = time.perf_counter()
    models = membranes(args.nodes)
    rows = compare(models)
    swept = sweep(models)
    seq = sequence(models["gas"])
    summary = {"name": NAME, "question": QUESTION, "nodes": args.nodes,
               "setup": {"aspect": 8.0, "M": 0.5, "delta": DELTA, "alpha": 0.1, "fluid_density": RHO,
                         "repeats": REPEATS, "path_to": PATH_TO, "spurious_difference": 1e-8,
                         "residual_check": {"newton": 1e-10, "ipopt": 1e-9}},
               "loads": rows, "sweep": swept,
               "sequence": {**{k: v for k, v in seq.items() if not isinstance(v, np.ndarray)},
                            "max_difference": float(np.max(seq["difference"]))},
               "claims": claims(rows, swept, seq)}
    summary["seconds"] = time.perf_counter() - began

    outdir = args.outdir
    header = ["medium", "load", "value", "max_node_difference", "pressure_difference", "level_difference",
              "newton_iterations", "newton_steps", "ipopt_iterations", "newton_median_ms", "ipopt_median_ms",
              "newton_first_ms", "ipopt_first_ms", "ipopt_status"]
    common.write_csv(os.path.join(outdir, f"{NAME}_loads.csv"), header, (
        [r["medium"], r["kind"], r["value"], r["max_node_difference"], r["pressure_difference"], r["level_difference"],
         r["newton"]["iterations"], r["newton"]["steps"], r["ipopt"]["iterations"],
         1e3 * r["newton"]["median_seconds"], 1e3 * r["ipopt"]["median_seconds"],
         1e3 * r["newton"]["first_seconds"], 1e3 * r["ipopt"]["first_seconds"], r["ipopt"]["return_status"]]
        for r in rows))
    common.write_csv(os.path.join(outdir, f"{NAME}_sweep.csv"),
                     ["load", "value", "newton_outcome", "newton_iterations", "newton_min_radius", "ipopt_outcome",
                      "ipopt_iterations", "ipopt_min_radius", "ipopt_energy", "max_node_difference", "message"],
                     ([kind, e["value"], e["newton"]["outcome"], e["newton"].get("iterations"),
                       e["newton"].get("min_radius"), e["ipopt"]["outcome"], e["ipopt"].get("iterations"),
                       e["ipopt"].get("min_radius"), e["ipopt"].get("energy"), e.get("max_node_difference"),
                       e["ipopt"].get("message", "") or e["newton"].get("message", "")]
                      for kind, entries in swept.items() for e in entries))
    common.write_csv(os.path.join(outdir, f"{NAME}_sequence.csv"),
                     ["volume_ratio", "path_pressure", "sequence_pressure", "difference"],
                     zip(seq["volume_ratio"], seq["path_pressure"], seq["sequence_pressure"], seq["difference"]))
    np.savez(os.path.join(outdir, NAME + ".npz"), **{k: v for k, v in seq.items() if isinstance(v, np.ndarray)})
    common.write_json(os.path.join(outdir, NAME + ".json"), summary)

    plot_solvers(rows, swept, os.path.join(outdir, f"{NAME}_solvers.png"), args.nodes)
    plot_sequence(seq, os.path.join(outdir, f"{NAME}_sequence.png"), args.nodes)
    return summary


COLOURS = {"newton": "tab:blue", "ipopt": "tab:orange"}
SHORT = {"pressure": "p", "volume-ratio": "V/Vpre", "fluid-level": "zw", "fluid-volume-ratio": "Vf/Vpre"}


def plot_solvers(rows: list[dict], swept: dict, path: str, nodes: int) -> str:
    """Draw the iterations, the times, the differences and the reliability of both routes; write the figure.

    Parameters
    ----------
    rows : list of dict
        The comparison of :func:`compare`.
    swept : dict
        The outcomes of :func:`sweep`.
    path : str
        The PNG file.
    nodes : int
        Mesh nodes, for the title.

    Returns
    -------
    str
        ``path``.
    """
    fig, axes = common.figure(2, 2, figsize=(11, 7.5))
    labels = [f"{SHORT[r['kind']]} = {r['value']:g}" for r in rows]
    x = np.arange(len(rows))
    width = 0.38
    a, b, c, d = axes.ravel()
    for k, solver in enumerate(SOLVERS):
        shift = (k - 0.5) * width
        a.bar(x + shift, [r[solver]["iterations"] for r in rows], width, color=COLOURS[solver],
              label=f"{solver} ({'total over load steps' if solver == 'newton' else 'one minimisation'})")
        b.bar(x + shift, [1e3 * r[solver]["median_seconds"] for r in rows], width, color=COLOURS[solver], label=solver)
    a.set_ylabel("iterations")
    b.set_ylabel("solver time [ms] (median of 5)")
    b.set_yscale("log")
    for ax in (a, b):
        ax.set_xticks(x)
        ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=8)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, axis="y")
    a.set_title("iterations from the pre-stretched state", fontsize=10)
    b.set_title("wall time (this machine)", fontsize=10)
    c.bar(x, [max(r["max_node_difference"], 1e-17) for r in rows], 0.6, color="0.4")
    c.axhline(1e-8, color="tab:red", ls="--", lw=1, label="1e-8")
    c.set_yscale("log")
    c.set_xticks(x)
    c.set_xticklabels(labels, rotation=30, ha="right", fontsize=8)
    c.set_ylabel(r"max nodal difference $\max(|\Delta r|, |\Delta z|)/A_0$")
    c.set_title("Newton against Ipopt: same equilibrium", fontsize=10)
    c.legend(fontsize=8)
    c.grid(alpha=0.3, axis="y")
    styles = {"converged": dict(color="tab:green", mfc="tab:green", marker="o"),
              "failed": dict(color="tab:red", mfc="none", marker="o", mew=1.5),
              "spurious": dict(color="k", mfc="none", marker="X", mew=1.2)}
    names = {"converged": "same state as Newton", "failed": "no answer (ConvergenceError)",
             "spurious": "spurious answer (radius < 0)"}
    for kind, entries in swept.items():
        values = np.array([e["value"] for e in entries])
        for row, solver in enumerate(SOLVERS):
            level = row + (0.18 if w.control_of(kind).fluid else -0.18)
            for outcome, style in styles.items():
                pick = np.array([e[solver]["outcome"] == outcome for e in entries])
                if pick.any():
                    d.plot(values[pick], np.full(pick.sum(), level), ls="none", ms=7, label=names[outcome], **style)
    d.text(8.3, -0.18, "gas", fontsize=7, va="center")
    d.text(8.3, 0.18, "fluid", fontsize=7, va="center")
    d.text(8.3, 0.82, "gas", fontsize=7, va="center")
    d.text(8.3, 1.18, "fluid", fontsize=7, va="center")
    d.set_yticks([0, 1])
    d.set_yticklabels(["Newton", "Ipopt"])
    d.set_ylim(-0.6, 2.0)
    d.set_xlim(right=9.0)
    d.set_xlabel(r"prescribed $V/V_{pre}$ (gas) or $V_f/V_{pre}$ (fluid)")
    d.set_title("reliability: each volume solved from the pre-stretched state", fontsize=10)
    handles, names = d.get_legend_handles_labels()
    unique = dict(zip(names, handles))
    d.legend(unique.values(), unique.keys(), fontsize=7, ncol=2, loc="upper center")
    d.grid(alpha=0.3, axis="x")
    fig.suptitle(rf"Reference case L = 8, M = 0.5, $\delta$ = {DELTA:g}, $\rho$ = {RHO:g} (fluid loads), {nodes} nodes",
                 fontsize=10)
    return common.save_figure(fig, path)


def plot_sequence(seq: dict, path: str, nodes: int) -> str:
    """Draw the pressures of the path and of the Ipopt sequence, and their difference; write the figure.

    Parameters
    ----------
    seq : dict
        The sequence of :func:`sequence`.
    path : str
        The PNG file.
    nodes : int
        Mesh nodes, for the title.

    Returns
    -------
    str
        ``path``.
    """
    fig, (a, b) = common.figure(1, 2, figsize=(11, 4.3))
    a.plot(seq["volume_ratio"], seq["path_pressure"], "-", color="tab:blue", lw=1.5,
           label=f"Newton arclength path ({seq['points']} points)")
    a.plot(seq["volume_ratio"], seq["sequence_pressure"], "o", color="tab:orange", mfc="none", ms=6,
           label="Ipopt minimisations at the same volumes")
    a.set_xlabel(r"volume ratio $V/V_{pre}$")
    a.set_ylabel(r"pressure $p\,A_0/(C_1H_0)$")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    a.set_title("gas, volume control", fontsize=10)
    b.semilogy(seq["volume_ratio"], np.maximum(seq["difference"], 1e-17), "o-", color="0.3", ms=4)
    b.set_xlabel(r"volume ratio $V/V_{pre}$")
    b.set_ylabel(r"$|p_{Ipopt} - p_{path}|\,A_0/(C_1 H_0)$ (zeros drawn at $10^{-17}$)")
    b.set_title(f"difference; path {seq['path_s']:.2f} s, sequence {seq['sequence_s']:.2f} s", fontsize=10)
    b.grid(alpha=0.3, which="both")
    fig.suptitle(rf"Ipopt volume sequence against the arclength path: L = 8, M = 0.5, $\delta$ = {DELTA:g}, "
                 f"{nodes} nodes", fontsize=10)
    return common.save_figure(fig, path)


if __name__ == "__main__":
    main()


LOAD_NAMES = {"pressure": "p", "volume-ratio": "V/Vpre", "fluid-level": "zw", "fluid-volume-ratio": "Vf/Vpre"}
CONTROL_NAMES = {"pressure": "pressure", "volume-ratio": "volume", "fluid-level": "level",
                 "fluid-volume-ratio": "fluid-volume"}


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``routes.json``).

    Parameters
    ----------
    result : dict
        The run's numbers, as :func:`main` returns them or as read back from the JSON.
    figures : str
        The figure folder, relative to the page.

    Returns
    -------
    str
        Markdown.
    """
    nodes, setup, rows, swept, seq = result["nodes"], result["setup"], result["loads"], result["sweep"], result["sequence"]
    worst = max(rows, key=lambda r: r["max_node_difference"])
    ratio = {id(r): r["newton"]["median_seconds"] / r["ipopt"]["median_seconds"] for r in rows}
    newton_it = [r["newton"]["iterations"] for r in rows]
    ipopt_it = [r["ipopt"]["iterations"] for r in rows]
    pressure_rows = [r for r in rows if r["kind"] == "pressure"]
    ipopt_faster = sorted({CONTROL_NAMES[r["kind"]] for r in rows if ratio[id(r)] > 1})
    newton_faster = sorted({CONTROL_NAMES[r["kind"]] for r in rows if ratio[id(r)] <= 1})

    def load(r):
        return f"{LOAD_NAMES[r['kind']]} = {r['value']:g}"

    def outcome(kind, solver, what):
        return [e["value"] for e in swept[kind] if e[solver]["outcome"] == what]

    def reliability(kind, label):
        values = [e["value"] for e in swept[kind]]
        text = f"Over {len(values)} {label} ratios from {values[0]:g} to {values[-1]:g}"
        parts = []
        for solver, name in (("newton", "Newton"), ("ipopt", "Ipopt")):
            failed, spurious = outcome(kind, solver, "failed"), outcome(kind, solver, "spurious")
            if not failed and not spurious:
                parts.append(f"{name} never fails and returns no spurious answer")
                continue
            bits = []
            if failed:
                bits.append(f"fails {len(failed)} time{'s' * (len(failed) != 1)} (at {', '.join(f'{v:g}' for v in failed)})")
            if spurious:
                bits.append(f"returns {len(spurious)} spurious answer{'s' * (len(spurious) != 1)} "
                            f"(at {', '.join(f'{v:g}' for v in spurious)})")
            parts.append(f"{name} " + " and ".join(bits))
        return text + ", " + "; ".join(parts) + "."

    table = ["| load | max nodal difference | Newton iterations (steps) | Ipopt iterations | Newton ms | Ipopt ms |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        table.append(f"| {load(r)} | {r['max_node_difference']:.1e} | {r['newton']['iterations']} "
                     f"({r['newton']['steps']}) | {r['ipopt']['iterations']} | "
                     f"{r['newton']['median_seconds'] * 1e3:.0f} | {r['ipopt']['median_seconds'] * 1e3:.0f} |")
    gas_fail = outcome("volume-ratio", "ipopt", "failed") + outcome("volume-ratio", "newton", "failed")
    fluid_ipopt_fail = outcome("fluid-volume-ratio", "ipopt", "failed")
    most = max(pressure_rows, key=lambda r: r["newton"]["iterations"]) if pressure_rows else None
    lines = ["## Two routes: energy minimisation against residual solving", "",
             "*Question.* Newton load stepping solves the gradient of the discrete potential, and",
             "Ipopt minimises the potential itself, with the volume as a constraint where a volume is",
             "prescribed. Do the two routes find the same equilibria, at what cost, and how reliably?",
             "And does the paper's other route along a gas path, a sequence of minimisations at",
             "prescribed volumes, reproduce the arclength path?", "",
             "*Setup.* `wrinkle_casadi/studies/routes.py` (`wrinkle-casadi study routes`). The",
             f"reference case is `L = {setup['aspect']:g}`, `M = {setup['M']:g}`, `delta = {setup['delta']:g}`, "
             f"`alpha = {setup['alpha']:g}`, fixed ends, {nodes} nodes,",
             f"with `rho = {setup['fluid_density']:g}` for the fluid loads. It takes {len(rows)} loads on the "
             "axisymmetrically stable part of their",
             "paths: " + common.joined([f"`{load(r)}`" for r in rows]) + ". Both solvers start from the",
             "pre-stretched state, as `Membrane.solve` does. Each load gets one first call (which also builds the",
             f"solver), then {setup['repeats']} repeats. The table gives the median of `solver_stats[\"seconds\"]`. "
             "Reliability is tested",
             f"on a sweep of {len(swept['volume-ratio'])} gas and {len(swept['fluid-volume-ratio'])} fluid volume "
             "ratios, each also solved from the pre-stretched",
             "state. An answer that passes the residual check is still called *spurious* if a radius is",
             f"`<= 0`, or if Ipopt's state is not Newton's (nodal difference above {common.sci(setup['spurious_difference'])}). "
             "The path test",
             f"runs an arclength path in the volume to `V/Vpre = {setup['path_to']:g}`, then `ipopt_volume_sequence` "
             f"at its",
             f"volume ratios ({seq['points']} on this run).", "",
             common.image(figures, "routes_solvers.png", "Iterations, times, agreement and reliability of the two routes"),
             "", common.image(figures, "routes_sequence.png", "Ipopt volume sequence against the Newton arclength path"),
             "", *table, "",
             f"The times are medians of {setup['repeats']} repeats on the machine that generated this page; they vary",
             "from run to run.", "",
             f"*Findings* ({nodes} nodes, `routes.json`):", "",
             f"- **The same equilibria.** On all {len(rows)} loads Newton and Ipopt agree. The largest nodal",
             f"  difference is {worst['max_node_difference']:.1e} ({load(worst)}; Ipopt's answers are checked at a "
             f"residual of",
             f"  {common.sci(setup['residual_check']['ipopt'])}), the pressure multipliers agree to "
             f"{max(r['pressure_difference'] for r in rows):.1e} and the levels to "
             f"{max(r['level_difference'] or 0.0 for r in rows):.1e}.",
             f"- **Cost.** Newton load stepping takes {min(newton_it)}-{max(newton_it)} iterations in total, over "
             f"{min(r['newton']['steps'] for r in rows)}-{max(r['newton']['steps'] for r in rows)} load steps.",
             f"  Ipopt takes {min(ipopt_it)}-{max(ipopt_it)}, with the bound `r >= 0` on every radius."
             + (f" The most Newton work under gas pressure is at `{load(most)}` ({most['newton']['iterations']} "
                "iterations): the fully wrinkled start is nearly without stiffness (see the softening study), so the "
                "first pressure step jumps far in volume." if most else ""),
             f"  Newton/Ipopt time ratios range from {min(ratio.values()):.2f} to {max(ratio.values()):.2f}."
             + (f" Ipopt is faster on some loads under {common.joined(ipopt_faster, 'or')} control" if ipopt_faster else "")
             + (f"; Newton on some under {common.joined(newton_faster, 'or')} control." if newton_faster else "."),
             "- **Reliability of gas volume.** " + reliability("volume-ratio", "gas volume")
             + (" Neither route fails anywhere in the sweep." if not gas_fail else ""),
             "  The bound `r >= 0` matters here: without it a meridian folded through the axis, with",
             "  `lambda2 = r <= 1` and `lambda1 <= 1`, is \"slack\" with zero energy and so a global minimum of the",
             "  unbounded problem that passes the residual check; every solver rejects `r <= 0`.",
             "- **Reliability of fluid volume.** " + reliability("fluid-volume-ratio", "fluid volume")
             + (" Ipopt's failures are an infeasible problem or an answer whose residual is far above the check, "
                "although it tries up to three starting levels (docs/theory.md section 11.2); which start converges "
                "varies erratically with the guess at large fluid volumes." if fluid_ipopt_fail else ""),
             f"- **The volume sequence reproduces the path.** At the {seq['points']} volume ratios of the arclength",
             f"  path, the Ipopt volume sequence gives the path's pressures to {seq['max_difference']:.1e}. Each",
             f"  minimisation starts from the previous answer. On this run the path took {seq['path_s']:.2f} s "
             f"({seq['newton_iterations']}",
             f"  Newton iterations) and the sequence {seq['sequence_s']:.2f} s.", "",
             "*In short.* Both routes find the same axisymmetrically stable equilibria to rounding. One Ipopt",
             "minimisation is cheap in iterations, but from the pre-stretched state it is the "
             + ("less reliable route at large fluid volumes" if fluid_ipopt_fail else "route that needs the bound")
             + ", and it needs the bound `r >= 0` (or a check that the radii are positive) to avoid an unphysical",
             "zero-energy fold. Started from the previous state, as in the volume sequence, it matches the arclength",
             "path.", "", common.run_line(result, NAME), ""]
    return "\n".join(lines)
