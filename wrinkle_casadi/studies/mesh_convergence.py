"""Mesh convergence of the reference case: observed orders of pressure, volume and band edges.

Question
--------
The discrete potential is a one-point quadrature on a piecewise-linear meridian, so the
scheme should converge at second order in the element length ``h = L/N``
(``docs/theory.md`` section 10).  A wrinkled band puts a kink into the solution: the relaxed energy is only
``C1``, and its second derivatives jump at a band edge, inside one element.  Which
quantities keep the second order with a band present, and how well are the edges placed?

Setup
-----
The reference case, ``L = 8``, ``M = 0.5``, ``delta = 1.5``, ``alpha = 0.1``, fixed ends,
every state with a hoop band from its lower edge up to the top disk:

* gas, volume control ``V/Vpre = 2``: the pressure ``p`` (the multiplier) and the
  band's lower edge;
* gas, pressure control ``p = 0.5``: the volume ``V`` (in ``A0^3``) and the band's lower
  edge;
* fluid of weight ``rho = 0.2``, level control ``zw = 8``: the fluid volume ``Vf`` and
  the band's lower edge;
* the pre-stretched volume ``Vpre`` (no solve: the uniform-tension construction).

The upper edge of every band is the top disk, ``Z/L = 1`` exactly on every mesh, so it
carries no error.

Numerical choices
-----------------
* Meshes: the finest (``--nodes``, default 641) is the reference; the compared meshes are
  its halvings, at most four and none below 11 nodes: 321, 161, 81, 41 by default, and
  41, 21, 11 with ``--nodes 81``.  With ``--nodes 21`` only the 11-node mesh remains and
  no order can be formed.  A finest mesh of 641 nodes keeps the study short
  (``docs/studies.md`` gives the run's time); each further halving of the element length
  multiplies the cost of the finest solves.
* Newton load stepping from the pre-stretched state on every mesh, residual ``<= 1e-10``;
  the discretisation errors, even at 321 nodes, lie far above it (``docs/studies.md``
  tables them).
* Observed order: the least-squares slope of ``log e`` against ``log h`` over the compared
  meshes, beside the local orders ``log2(e_k / e_{k+1})`` and the reference-free
  Richardson order ``log2(|q1 - q2| / |q2 - q3|)`` of the three finest meshes.  The
  reference's own error biases the finest local order upwards (if the order is 2, by
  ``log2(4/3) = 0.4`` at most).
* Band edges are also given in element lengths (``e N``), the natural unit for a
  position that the discrete model resolves element by element.
"""

from __future__ import annotations

import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common

NAME = "mesh_convergence"
QUESTION = ("At what observed order do the pressure at fixed volume, the volume at fixed pressure and the band "
            "edges converge with the mesh for the reference case?")

DELTA, RHO, ASPECT = 1.5, 0.2, 8.0
VOLUME_RATIO, PRESSURE, LEVEL = 2.0, 0.5, 8.0
MIN_NODES, MAX_MESHES = 11, 4

QUANTITIES = {
    "pressure_at_volume": (rf"pressure $p$ at $V/V_{{pre}}$ = {VOLUME_RATIO:g}", "relative"),
    "volume_at_pressure": (rf"volume $V/A_0^3$ at $p$ = {PRESSURE:g}", "relative"),
    "fluid_volume_at_level": (rf"fluid volume $V_f/A_0^3$ at $z_w$ = {LEVEL:g}", "relative"),
    "prestretch_volume": (r"pre-stretched volume $V_{pre}/A_0^3$", "relative"),
    "band_start_at_volume": (rf"band edge $Z/L$, gas $V/V_{{pre}}$ = {VOLUME_RATIO:g}", "absolute"),
    "band_start_at_pressure": (rf"band edge $Z/L$, gas $p$ = {PRESSURE:g}", "absolute"),
    "band_start_at_level": (rf"band edge $Z/L$, fluid $z_w$ = {LEVEL:g}", "absolute"),
}


def meshes(finest: int) -> list[int]:
    """The meshes of the study: the finest, then up to four halvings with at least ``MIN_NODES`` nodes.

    Parameters
    ----------
    finest : int
        Nodes of the finest mesh.

    Returns
    -------
    list of int
        The node counts, coarse first (a halving needs an even number of elements).

    Examples
    --------
    >>> meshes(81), meshes(40)
    ([11, 21, 41, 81], [40])
    """
    out = [finest]
    while len(out) <= MAX_MESHES and (out[-1] - 1) % 2 == 0 and (out[-1] - 1) // 2 + 1 >= MIN_NODES:
        out.append((out[-1] - 1) // 2 + 1)
    return sorted(out)


def lower_edge(result: w.Result) -> float:
    """Lower edge (``Z/L``) of the band that reaches the top disk.

    Parameters
    ----------
    result : Result
        The equilibrium.

    Returns
    -------
    float
        The start of the last interval that ends at ``Z/L = 1``; NaN if none does.
    """
    top = [b for b in result.wrinkled if b["end"] >= 1.0 - 1e-12]
    if not top:
        return float("nan")
    return float(top[-1]["start"])


def measure(nodes: int) -> dict:
    """Solve the three loads of the study on one mesh.

    Parameters
    ----------
    nodes : int
        Mesh nodes.

    Returns
    -------
    dict
        The mesh (nodes, elements, element length ``h``), the measured quantities of
        ``QUANTITIES``, the wrinkled intervals of each solve and the seconds.
    """
    began = time.perf_counter()
    case = w.Case(aspect=ASPECT, thickness=w.LinearThickness(0.5), delta=DELTA, nodes=nodes)
    gas = w.Membrane(case)
    by_volume = gas.solve(w.Load("volume-ratio", VOLUME_RATIO))
    by_pressure = gas.solve(w.Load("pressure", PRESSURE))
    fluid = w.Membrane(case.replace(fluid_density=RHO)).solve(w.Load("fluid-level", LEVEL))
    return {"nodes": nodes, "elements": nodes - 1, "h": ASPECT / (nodes - 1),
            "pressure_at_volume": by_volume.pressure, "volume_at_pressure": by_pressure.volume,
            "fluid_volume_at_level": fluid.fluid_volume, "prestretch_volume": gas.prestretch_volume,
            "band_start_at_volume": lower_edge(by_volume), "band_start_at_pressure": lower_edge(by_pressure),
            "band_start_at_level": lower_edge(fluid),
            "bands": {"volume": by_volume.wrinkled, "pressure": by_pressure.wrinkled, "level": fluid.wrinkled},
            "seconds": time.perf_counter() - began}


def orders(rows: list[dict], name: str) -> dict:
    """Errors of one quantity against the finest mesh, and the orders of convergence.

    Parameters
    ----------
    rows : list of dict
        The meshes' measurements (:func:`measure`), coarse first.
    name : str
        A key of ``QUANTITIES``.

    Returns
    -------
    dict
        Values, reference, absolute and relative errors, the local orders between
        successive meshes, the order fitted to all errors, the Richardson order of the three
        finest meshes (``None`` where undefined) and, for a band edge, the errors in element
        lengths.
    """
    values = np.array([r[name] for r in rows])
    h = np.array([r["h"] for r in rows])
    reference = values[-1]
    errors = np.abs(values[:-1] - reference)
    scale = abs(reference) if QUANTITIES[name][1] == "relative" else 1.0
    out = {"values": values.tolist(), "reference": float(reference), "errors": errors.tolist(),
           "relative_errors": (errors / scale).tolist(), "kind": QUANTITIES[name][1]}
    positive = errors > 0
    out["local_orders"] = [float(np.log2(errors[k] / errors[k + 1])) if errors[k] > 0 and errors[k + 1] > 0 else None
                           for k in range(errors.size - 1)]
    if positive.sum() >= 2:
        slope = np.polyfit(np.log(h[:-1][positive]), np.log(errors[positive]), 1)[0]
        out["fitted_order"] = float(slope)
    else:
        out["fitted_order"] = None
    if values.size >= 3:
        d1, d2 = abs(values[-3] - values[-2]), abs(values[-2] - values[-1])
        out["richardson_order"] = float(np.log2(d1 / d2)) if d1 > 0 and d2 > 0 else None
    else:
        out["richardson_order"] = None
    if name.startswith("band"):
        out["errors_in_elements"] = [float(e * (r["nodes"] - 1)) for e, r in zip(errors, rows[:-1])]
    return out


def fmt(value) -> str:
    """An order for the claims: two decimals, or ``n/a``.

    Parameters
    ----------
    value : float or None
        The order.

    Returns
    -------
    str
        The text.
    """
    return "n/a" if value is None else f"{value:.2f}"


def claims(rows: list[dict], results: dict) -> dict:
    """The study's claims, in words with their numbers.

    Parameters
    ----------
    rows : list of dict
        The meshes' measurements.
    results : dict
        The :func:`orders` of every quantity.

    Returns
    -------
    dict of str to str
        One sentence a quantity, and a ``summary``.
    """
    compared = ", ".join(str(r["nodes"]) for r in rows[:-1])
    finest = rows[-1]["nodes"]
    out = {}
    for name, (label, kind) in QUANTITIES.items():
        o = results[name]
        plain = label.replace("$", "").replace("\\", "").replace("{", "").replace("}", "")
        text = (f"{plain}: errors against {finest} nodes on {compared} nodes "
                + ", ".join(f"{e:.2e}" for e in (o["relative_errors"] if kind == "relative" else o["errors"]))
                + (" (relative)" if kind == "relative" else " (in Z/L)")
                + f"; fitted order {fmt(o['fitted_order'])}, local orders "
                + ", ".join(fmt(x) for x in o["local_orders"]) + f", Richardson {fmt(o['richardson_order'])}")
        if "errors_in_elements" in o:
            text += "; in element lengths " + ", ".join(f"{x:.3f}" for x in o["errors_in_elements"])
        out[name] = text + "."
    clean = [n for n in QUANTITIES if results[n]["fitted_order"] is not None and 1.7 <= results[n]["fitted_order"] <= 2.3]
    scattered = [n for n in QUANTITIES if n not in clean]
    worst = max(max(results[n].get("errors_in_elements", [0.0])) for n in QUANTITIES)
    out["summary"] = (f"Fitted orders within 1.7-2.3: {', '.join(clean) if clean else 'none'}; no clean order for "
                      f"{', '.join(scattered) if scattered else 'none'} (their local orders scatter as the band edge "
                      f"moves through the grid); every band edge is within {worst:.3f} element lengths of the "
                      f"{finest}-node edge.")
    return out


def main(argv=None) -> dict:
    """Solve the reference loads on successively halved meshes and measure the orders of convergence.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir`` and ``--nodes`` (the finest mesh;
        :func:`~wrinkle_casadi.studies.common.parse`); ``None`` reads ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``mesh_convergence.json``.
    """
    args = common.parse(NAME, QUESTION, argv, nodes=641)
    began = time.perf_counter()
    grid = meshes(args.nodes)
    rows = [measure(n) for n in grid]
    results = {name: orders(rows, name) for name in QUANTITIES}
    summary = {"name": NAME, "question": QUESTION, "nodes": args.nodes, "meshes": grid,
               "setup": {"aspect": ASPECT, "M": 0.5, "delta": DELTA, "alpha": 0.1, "fluid_density": RHO,
                         "volume_ratio": VOLUME_RATIO, "pressure": PRESSURE, "level": LEVEL,
                         "min_nodes": MIN_NODES},
               "rows": [{k: v for k, v in r.items()} for r in rows], "orders": results,
               "claims": claims(rows, results) if len(grid) >= 2 else {"summary": "one mesh only: no error"}}
    summary["seconds"] = time.perf_counter() - began

    outdir = args.outdir
    names = list(QUANTITIES)
    common.write_csv(os.path.join(outdir, f"{NAME}.csv"), ["nodes", "elements", "h", *names, "seconds"],
                     ([r["nodes"], r["elements"], r["h"], *(r[n] for n in names), r["seconds"]] for r in rows))
    np.savez(os.path.join(outdir, NAME + ".npz"), nodes=np.array(grid), h=np.array([r["h"] for r in rows]),
             **{n: np.array([r[n] for r in rows]) for n in names})
    common.write_json(os.path.join(outdir, NAME + ".json"), summary)
    if len(grid) >= 2:
        plot(rows, results, os.path.join(outdir, f"{NAME}_errors.png"))
    return summary


def plot(rows: list[dict], results: dict, path: str) -> str:
    """Draw the errors against the element length, with slope guides; write the figure.

    Parameters
    ----------
    rows : list of dict
        The meshes' measurements.
    results : dict
        The :func:`orders` of every quantity.
    path : str
        The PNG file.

    Returns
    -------
    str
        ``path``.
    """
    h = np.array([r["h"] for r in rows[:-1]])
    fig, (a, b) = common.figure(1, 2, figsize=(11, 4.8))
    markers = iter("osD^v<>")
    for name, (label, kind) in QUANTITIES.items():
        o = results[name]
        ax = a if kind == "relative" else b
        errors = np.array(o["relative_errors"] if kind == "relative" else o["errors"])
        keep = errors > 0
        order = o["fitted_order"]
        ax.loglog(h[keep], errors[keep], marker=next(markers), ms=5, lw=1.2,
                  label=f"{label} (fitted order {fmt(order)})")
    for ax in (a, b):
        lines = [line.get_ydata() for line in ax.get_lines()]
        top = max(float(np.max(y)) for y in lines) if lines else 1.0
        guide = top * 0.3 * (h / h[0]) ** 2
        ax.loglog(h, guide, "k--", lw=1, label="slope 2")
        if ax is b:
            ax.loglog(h, top * 1.5 * (h / h[0]), "k:", lw=1, label="slope 1")
            ax.loglog(h, 0.1 / (ASPECT / h), color="0.6", lw=0.8, ls="-.", label="0.1 element length")
        ax.set_xticks(h)
        ax.set_xticklabels([f"{x:.3g}\n(N = {r['nodes'] - 1})" for x, r in zip(h, rows)], fontsize=8)
        ax.minorticks_off()
        ax.set_xlabel(r"element length $h = L/N$ (units of $A_0$), N elements")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    a.set_ylabel(f"relative error against {rows[-1]['nodes']} nodes")
    b.set_ylabel(f"band edge error in $Z/L$ against {rows[-1]['nodes']} nodes")
    a.set_title("global quantities", fontsize=10)
    b.set_title("lower band edges (upper edge = top disk, exact)", fontsize=10)
    fig.suptitle(rf"Mesh convergence, reference case L = {ASPECT:g}, M = 0.5, $\delta$ = {DELTA:g}, "
                 rf"$\rho$ = {RHO:g}; meshes " + ", ".join(str(r["nodes"]) for r in rows[:-1])
                 + f" nodes against {rows[-1]['nodes']}", fontsize=10)
    return common.save_figure(fig, path)


PAGE_LABELS = {"prestretch_volume": "`Vpre`", "fluid_volume_at_level": "`Vf` at `zw = {level:g}`",
               "volume_at_pressure": "`V` at `p = {pressure:g}`", "pressure_at_volume": "`p` at `V/Vpre = {volume:g}`",
               "band_start_at_volume": "band edge, `V/Vpre = {volume:g}`",
               "band_start_at_pressure": "band edge, `p = {pressure:g}`", "band_start_at_level": "band edge, `zw = {level:g}`"}


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``mesh_convergence.json``).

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
    setup, grid, o = result["setup"], result["meshes"], result.get("orders", {})
    finest, compared = grid[-1], grid[:-1]
    values = dict(level=setup["level"], pressure=setup["pressure"], volume=setup["volume_ratio"])
    label = {k: v.format(**values) for k, v in PAGE_LABELS.items()}
    lines = ["## Mesh convergence with a wrinkled band", "",
             "*Question.* The discrete potential is a one-point quadrature on a piecewise-linear",
             "meridian, so the scheme should converge at second order in `h = L/N`. A wrinkled band",
             "puts a kink into the solution: the relaxed energy is only `C1`, and its Hessian jumps at",
             "the band edge, inside one element. For the reference case, which quantities keep the",
             "second order, and how well are the band edges placed?", "",
             "*Setup.* `wrinkle_casadi/studies/mesh_convergence.py`",
             f"(`wrinkle-casadi study mesh_convergence`). The reference case is `L = {setup['aspect']:g}`, "
             f"`M = {setup['M']:g}`,",
             f"`delta = {setup['delta']:g}`, `alpha = {setup['alpha']:g}`, fixed ends, and every state has a hoop "
             "band from a lower",
             "edge up to the top disk. The quantities:", "",
             f"- the pressure at `V/Vpre = {setup['volume_ratio']:g}` (volume control) and its band edge;",
             f"- the volume `V` at `p = {setup['pressure']:g}` and its band edge;",
             f"- the fluid volume `Vf` at level `zw = {setup['level']:g}` (`rho = {setup['fluid_density']:g}`) and its "
             "band edge;",
             "- the pre-stretched volume `Vpre`.", "",
             "The upper band edge is the top disk, exactly `Z/L = 1` on every mesh. All states are",
             f"Newton-solved. The reference is {finest} nodes, and the compared",
             f"meshes are its halvings: {common.joined([str(n) for n in compared]) or 'none'} nodes. With "
             "`--nodes N` the finest mesh is",
             f"`N`, with up to four halvings of at least {setup['min_nodes']} nodes each. The observed order is the",
             "least-squares slope of `log e` against `log h`, given beside the local orders and the",
             "reference-free Richardson order of the three finest meshes.", ""]
    if len(grid) < 2 or not o:
        lines += [f"*Findings.* This run has one mesh ({finest} nodes) and so no error to measure; run the study",
                  "with more nodes.", "", common.run_line(result, NAME), ""]
        return "\n".join(lines)

    def order(x):
        return "n/a" if x is None else f"{x:.2f}"

    def errs(name):
        q = o[name]
        return q["relative_errors"] if q["kind"] == "relative" else q["errors"]

    lines += [common.image(figures, "mesh_convergence_errors.png",
                           f"Errors against the {finest}-node solution, with slope guides"), "",
              "*Findings* (`mesh_convergence.json`; errors relative for the global quantities, in `Z/L`",
              f"for the edges; on {', '.join(str(n) for n in compared)} nodes):", "",
              "| quantity | errors | fitted order | local orders | Richardson |", "|---|---|---|---|---|"]
    order_of = ("prestretch_volume", "fluid_volume_at_level", "volume_at_pressure", "pressure_at_volume",
                "band_start_at_volume", "band_start_at_pressure", "band_start_at_level")
    for name in order_of:
        q = o[name]
        lines.append(f"| {label[name]} | {', '.join(f'{e:.1e}' for e in errs(name))} | {order(q['fitted_order'])} | "
                     f"{', '.join(order(x) for x in q['local_orders']) or 'n/a'} | {order(q['richardson_order'])} |")
    clean = [n for n in order_of if o[n]["fitted_order"] is not None and 1.7 <= o[n]["fitted_order"] <= 2.3
             and all(x is not None and 1.5 <= x <= 2.6 for x in o[n]["local_orders"])]
    rough = [n for n in order_of if n not in clean]
    edges = [n for n in order_of if "errors_in_elements" in o[n]]
    worst = max(max(o[n]["errors_in_elements"]) for n in edges) if edges else None
    lines += [""]
    if clean:
        lines.append("- **Clean second order** (fitted order within 1.7-2.3 and every local order within 1.5-2.6) for "
                     + common.joined([f"{label[n]} ({order(o[n]['fitted_order'])})" for n in clean]) + ".")
    if len(compared) < 3:
        clean, rough = [], []
        lines.append(f"- With {len(compared)} compared mesh{'es' * (len(compared) != 1)} there are no local orders; "
                     "run the study with more nodes for the orders.")
    if rough:
        falls = [n for n in rough if errs(n)[-1] < errs(n)[0]]
        lines.append("- **No clean order** for " + common.joined([label[n] for n in rough])
                     + ": their local orders scatter ("
                     + "; ".join(f"{label[n]}: {', '.join(order(x) for x in o[n]['local_orders'])}" for n in rough)
                     + "). " + (f"Their errors fall overall from {compared[0]} to {compared[-1]} nodes (by factors "
                                + ", ".join(f"{errs(n)[0] / errs(n)[-1]:.0f}" for n in falls)
                                + "), but not monotonically: they depend on where the band edge sits inside its "
                                  "element, and that position changes with `N`." if falls else ""))
    lines.append(f"- The finest local orders are biased by the {finest}-node reference's own error.")
    if worst is not None:
        lines.append(f"- **Band edges within a fraction of an element.** Every lower band edge is within {worst:.3f} "
                     f"element lengths of the {finest}-node edge"
                     + (": " + ", ".join(f"{x:.3f}" for x in o["band_start_at_volume"]["errors_in_elements"])
                        + f" element lengths at `V/Vpre = {setup['volume_ratio']:g}` on the {common.joined([str(n) for n in compared])}-node meshes"
                        if "errors_in_elements" in o["band_start_at_volume"] else "")
                     + ". That is what the discrete model can resolve, since the state is decided per element and "
                       "an edge is placed by interpolating the indicators between element midpoints.")
    lines += ["- `tests/test_studies_b.py` runs the study with `--nodes 81` and asserts that the volumes keep",
              "  their second order on those coarser meshes.", "",
              "*In short.* Quantities that integrate over the membrane "
              + ("converge at second order even with a band present. " if clean else "converge. ")
              + "Quantities that feel the band edge converge, but with an erratic constant."
              + (f" The edges themselves are placed to {worst:.2f} of an element or better." if worst is not None else ""),
              "", common.run_line(result, NAME), ""]
    return "\n".join(lines)


if __name__ == "__main__":
    main()
