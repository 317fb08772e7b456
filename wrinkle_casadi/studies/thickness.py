r"""Thickness: how the size and the sign of ``1 - M`` decide where the membrane wrinkles.

Question
--------
With the linear thickness ``h(Z) = M + 2 (1 - M) Z/L`` the tube is thicker at the top for
``M < 1`` and at the bottom for ``M > 1``.  Where does it wrinkle along the inflation, for
gas and for fluid, and how do the size and the sign of ``1 - M`` change the pattern?

Setup
-----
``L = 8``, ``alpha = 0.1``, ``delta = 1.5`` (relaxed pre-stretch), fixed ends, fluid weight
``rho = 0.2``, and ``M`` in {0.5, 0.75, 1, 1.25, 1.5}.  For each ``M`` two paths from the
pre-stretched state: gas with the volume prescribed (``V/Vpre`` from 1 to 4) and fluid with
the fluid volume prescribed (``Vf/Vpre`` from 0 to 4).  Volume control is used for both
because the load then increases monotonically along the path even where the pressure or
the fluid level has a maximum, so the band map has a single-valued horizontal axis; the
load of each path (its volume) is that axis.  The maps show, for each point of the path,
the wrinkled intervals in the undeformed coordinate ``Z/L`` (vertical), filled between
consecutive points where the intervals overlap.

Numerical choices
-----------------
* 81 nodes: the band ends are located inside the elements by interpolating
  ``lambda2 - lambda1^-1/2``, and on 41 nodes they lie close to the 81-node ends, except
  for bands about one element wide, which the coarser mesh can miss altogether (such as
  a short wet band at a thick bottom under fluid).
* ``V/Vpre = 4`` is past the stage where the bands change: the gas bands settle well
  before it, and the last fluid event, the upper band of a thick-bottom tube vanishing,
  comes early on the fluid path (``docs/studies.md`` gives where the two bands exist).
* The pre-stretched state itself is drawn as the first point of each map: for ``M != 1``
  the whole membrane except its thinnest end is hoop-wrinkled there (the relaxed
  pre-stretch, ``docs/theory.md`` section 8).
"""

from __future__ import annotations

import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common
from wrinkle_casadi.studies.common import draw_bands, follow, legend_row

NAME = "thickness"
QUESTION = "How do the size and the sign of 1 - M change where the membrane wrinkles under gas and fluid?"

MS = (0.5, 0.75, 1.0, 1.25, 1.5)
V_END = 4.0
def _case(m: float, nodes: int) -> w.Case:
    thickness = w.UniformThickness() if m == 1.0 else w.LinearThickness(m)
    return w.Case(aspect=8.0, delta=1.5, thickness=thickness, fluid_density=0.2, nodes=nodes)


def _extent(bands: list[dict]) -> float:
    return float(sum(b["end"] - b["start"] for b in bands))


def hoop_span(bands: list[dict]) -> list[float]:
    """``[start, end]`` from the first band's start to the last one's end (NaN, NaN if none)."""
    if not bands:
        return [float("nan"), float("nan")]
    return [bands[0]["start"], bands[-1]["end"]]


def _describe(bands: list[dict]) -> str:
    return " + ".join(f"[{b['start']:.3f}, {b['end']:.3f}]" for b in bands) or "none"


def main(argv=None) -> dict:
    """Trace gas and fluid volume paths for each thickness parameter ``M`` and map the wrinkled bands.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir`` and ``--nodes`` (:func:`~wrinkle_casadi.studies.common.parse`); ``None``
        reads ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``thickness.json``.
    """
    args = common.parse(NAME, QUESTION, argv, nodes=81)
    began = time.perf_counter()
    paths = {}
    for m in MS:
        membrane = w.Membrane(_case(m, args.nodes))
        vpre = membrane.prestretch_volume
        gas = follow(membrane, "volume", to=V_END * vpre, max_steps=400)
        fluid = follow(membrane, "fluid-volume", to=V_END * vpre, max_steps=400)
        paths[m] = {"gas": (gas.arrays["load"] / vpre, gas), "fluid": (fluid.arrays["load"] / vpre, fluid)}
    seconds = time.perf_counter() - began

    # ------------------------------------------------------------------ data
    rows, arrays, table = [], {}, {}
    for m in MS:
        table[f"M{m:g}"] = {}
        for medium in ("gas", "fluid"):
            x, branch = paths[m][medium]
            for k, bands in enumerate(branch.wrinkled):
                for band in bands or [{"start": np.nan, "end": np.nan, "kind": "none"}]:
                    rows.append((m, medium, k, x[k], band["kind"], band["start"], band["end"]))
            arrays[f"M{m:g}.{medium}.load_ratio"] = x
            arrays[f"M{m:g}.{medium}.extent"] = np.array([_extent(b) for b in branch.wrinkled])

            def at(v: float) -> list[dict]:
                return branch.wrinkled[int(np.argmin(np.abs(x - v)))]

            table[f"M{m:g}"][medium] = {
                "steps": len(branch) - 1, "termination": branch.termination,
                "bands_at_1": at(1.0), "bands_at_2": at(2.0), "bands_at_end": branch.wrinkled[-1],
                "events": [{"event": e["event"], "load_ratio": e["load"] / (branch.prestretch_volume),
                            "from": e["from"], "to": e["to"]} for e in branch.events],
                "max_bands": max(len(b) for b in branch.wrinkled),
            }
    common.write_csv(os.path.join(args.outdir, NAME + "_bands.csv"),
                     ("M", "medium", "point", "load_ratio", "kind", "start", "end"), rows)
    np.savez(os.path.join(args.outdir, NAME + ".npz"), **arrays)

    # ------------------------------------------------------------------ numbers
    def ends(m: float, medium: str) -> list[dict]:
        return paths[m][medium][1].wrinkled[-1]

    claims = {}
    claims["uniform_never_wrinkles"] = (
        f"M = 1: no wrinkled element anywhere on either path (max bands: gas {table['M1']['gas']['max_bands']}, "
        f"fluid {table['M1']['fluid']['max_bands']}); a uniform tube with fixed ends stays tense.")
    claims["sign_decides_the_end"] = (
        "The band sits at the thick end: at V/Vpre = 4 gas leaves " + ", ".join(
            f"{_describe(ends(m, 'gas'))} for M = {m:g}" for m in MS if m != 1.0) + " (Z/L).")
    claims["fluid_keeps_more"] = (
        "Fluid at Vf/Vpre = 4 leaves " + ", ".join(
            f"{_describe(ends(m, 'fluid'))} for M = {m:g}" for m in MS if m != 1.0)
        + ": for M < 1 the dry top stays wrinkled, for M > 1 only the thick wet bottom is.")
    two_band = [m for m in MS if table[f"M{m:g}"]["fluid"]["max_bands"] >= 2]
    if two_band:
        parts = []
        for m in two_band:
            x, branch = paths[m]["fluid"]
            double = [k for k, bands in enumerate(branch.wrinkled) if len(bands) >= 2]
            parts.append(f"M = {m:g} from Vf/Vpre = {x[double[0]]:.3f} to {x[double[-1]]:.3f} (the upper band "
                         f"{_describe(branch.wrinkled[double[0]][1:])} when it separates, gone after {x[double[-1]]:.3f})")
        claims["two_bands_under_fluid"] = (
            "Under fluid the tubes thick at the bottom carry two bands for a while, the thick wet bottom and the dry "
            "part above the surface: " + "; ".join(parts) + ".")
    mirror = []
    for m in (0.5, 0.75):
        low, high = ends(m, "gas"), ends(2 - m, "gas")
        p_low, p_high = paths[m]["gas"][1].pressure[-1], paths[2 - m]["gas"][1].pressure[-1]
        if low and high:
            mirror.append(f"M = {m:g}: [{low[0]['start']:.4f}, 1] against M = {2 - m:g}: [0, {high[0]['end']:.4f}], "
                          f"p = {p_low:.6f} against {p_high:.6f}")
    claims["gas_mirror_symmetry"] = (
        "Gas has no preferred direction, so M and 2 - M are mirror images (h(Z) -> h(L - Z)); at V/Vpre = 4: "
        + "; ".join(mirror) + ".  Fluid breaks the symmetry (compare the rows of the figure).")
    size = [(m, _extent(ends(m, "gas"))) for m in MS if m != 1.0]
    claims["size_sets_the_extent"] = (
        "Band length (Z/L) that gas leaves at V/Vpre = 4: "
        + ", ".join(f"{e:.3f} (M = {m:g})" for m, e in size)
        + "; under fluid at Vf/Vpre = 4: "
        + ", ".join(f"{_extent(ends(m, 'fluid')):.3f} (M = {m:g})" for m in MS if m != 1.0) + ".")
    at_end = {f"M{m:g}": {"gas_pressure": float(paths[m]["gas"][1].pressure[-1]),
                          "gas": hoop_span(ends(m, "gas")), "fluid": hoop_span(ends(m, "fluid")),
                          "gas_extent": _extent(ends(m, "gas")), "fluid_extent": _extent(ends(m, "fluid"))}
              for m in MS}
    two_bands = {}
    for m in two_band:
        x, branch = paths[m]["fluid"]
        double = [k for k, bands in enumerate(branch.wrinkled) if len(bands) >= 2]
        upper = branch.wrinkled[double[0]][1:]
        two_bands[f"M{m:g}"] = {"from": float(x[double[0]]), "to": float(x[double[-1]]),
                                "upper_at_separation": [upper[0]["start"], upper[-1]["end"]]}
    summary = {"name": NAME, "question": QUESTION, "nodes": args.nodes, "seconds": seconds, "thicknesses": MS,
               "volume_end": V_END, "paths": table, "at_end": at_end, "two_bands": two_bands, "claims": claims}
    common.write_json(os.path.join(args.outdir, NAME + ".json"), summary)

    # ------------------------------------------------------------------ figure
    fig, grid = common.figure(3, len(MS), figsize=(13, 6.6), gridspec_kw={"height_ratios": [1, 1, 0.07]})
    axes = grid[:2]
    for j, m in enumerate(MS):
        for i, medium in enumerate(("gas", "fluid")):
            ax = axes[i, j]
            x, branch = paths[m][medium]
            draw_bands(ax, x, branch.wrinkled)
            if not any(branch.wrinkled):
                ax.text(0.5, 0.5, "no wrinkles", transform=ax.transAxes, ha="center", va="center", color="0.4")
            ax.set_xlim(x[0], x[-1])
            ax.set_ylim(0, 1)
            ax.grid(alpha=0.3)
            thick = "uniform" if m == 1 else ("thick top" if m < 1 else "thick bottom")
            if i == 0:
                ax.set_title(f"M = {m:g} ({thick})", fontsize=10)
            ax.set_xlabel(r"gas volume $V/V_{pre}$" if medium == "gas" else r"fluid volume $V_f/V_{pre}$", fontsize=9)
        axes[0, j].set_xticks([1, 2, 3, 4])
        axes[1, j].set_xticks([0, 1, 2, 3, 4])
    axes[0, 0].set_ylabel("gas\n" + r"wrinkled at $Z/L$")
    axes[1, 0].set_ylabel("fluid\n" + r"wrinkled at $Z/L$")
    from matplotlib.patches import Patch

    for ax in axes.ravel()[1:]:
        ax.sharey(axes[0, 0])
    legend_row(fig, grid[2], [Patch(color="tab:red", alpha=0.5, label="hoop-wrinkled (wrinkles along the meridian)")])
    fig.suptitle(r"Wrinkled bands along volume-controlled paths, $h = M + 2(1-M)Z/L$ ($L = 8$, $\delta = 1.5$, "
                 rf"$\rho = 0.2$, fixed ends, {args.nodes} nodes); $Z/L = 0$ is the bottom", fontsize=10)
    common.save_figure(fig, os.path.join(args.outdir, NAME + "_bands.png"))
    return summary


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``thickness.json``).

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
    span, nodes, end, ms = common.span, result["nodes"], result["volume_end"], list(result["thicknesses"])
    e = {m: result["at_end"][f"M{m:g}"] for m in ms}
    uneven = [m for m in ms if m != 1.0]
    paths = result["paths"]
    flat = paths["M1"]["gas"]["max_bands"] == 0 and paths["M1"]["fluid"]["max_bands"] == 0
    present = [m for m in uneven if e[m]["gas"][0] == e[m]["gas"][0]]  # not NaN: a band is left
    thick_end = all((e[m]["gas"][1] == 1.0) if m < 1 else (e[m]["gas"][0] == 0.0) for m in present)
    pairs = [(m, 2 - m) for m in uneven if m < 1 and (2 - m) in ms]
    mirror = all(abs(e[a]["gas_pressure"] - e[b]["gas_pressure"]) < 1e-6 * e[a]["gas_pressure"]
                 and abs(e[a]["gas_extent"] - e[b]["gas_extent"]) < 1e-6 for a, b in pairs)
    lines = ["## Thickness: the sign of `1 - M` puts the band at the thick end", "",
             "**Question.** With `h(Z) = M + 2 (1 - M) Z/L` (thick top for `M < 1`, thick bottom for",
             "`M > 1`), where does the membrane wrinkle along gas and fluid filling, and how do the",
             "size and the sign of `1 - M` change the pattern?", "",
             "**Setup.** `L = 8`, `alpha = 0.1`, `delta = 1.5`, fixed ends, `rho = 0.2`, `M` in",
             f"{{{', '.join(f'{m:g}' for m in ms)}}}, {nodes} nodes. For each `M` a gas path with the volume prescribed",
             f"(`V/Vpre` 1 to {end:g}) and a fluid path with the fluid volume prescribed (`Vf/Vpre` 0 to {end:g}):",
             "volume control makes the load grow monotonically even where pressure or level has a",
             "maximum, so each band map has a single-valued horizontal axis. The band ends are placed",
             "inside elements (interpolation of `lambda2 - lambda1^-1/2`); the module docstring gives",
             "the reason for the mesh.",
             common.run_line(result, NAME), "",
             common.image(figures, "thickness_bands.png", "Band maps, one panel per M"), "",
             "*The wrinkled intervals (`Z/L`, 0 = bottom) along each path, filled between consecutive",
             "path points where they overlap; top row gas, bottom row fluid.*", "",
             f"**Claims ({nodes} nodes).**", ""]
    if flat:
        lines.append("- *Uniform tubes do not wrinkle.* `M = 1`: no wrinkled element on either path.")
    else:
        lines.append(f"- *The uniform tube wrinkles too:* up to {paths['M1']['gas']['max_bands']} bands (gas), "
                     f"{paths['M1']['fluid']['max_bands']} (fluid).")
    lines.append(f"- *The band sits {'at the thick end' if thick_end else 'not always at the thick end'}.* Gas at "
                 f"`V/Vpre = {end:g}`: " + ", ".join(f"{span(e[m]['gas'])} (`M` = {m:g})" for m in uneven) + ".")
    if pairs:
        head = ("*Gas sees only `|1 - M|`: `M` and `2 - M` are mirror images.*" if mirror else
                "*`M` and `2 - M` under gas:*")
        lines.append(f"- {head} At `V/Vpre = {end:g}`: " + "; ".join(
            f"`M = {a:g}` {span(e[a]['gas'], 4)} against `M = {b:g}` {span(e[b]['gas'], 4)}, `p` = "
            f"{e[a]['gas_pressure']:.6f} and {e[b]['gas_pressure']:.6f}" for a, b in pairs)
            + ". Band length: " + ", ".join(f"{e[a]['gas_extent']:.3f} for `|1 - M|` = {1 - a:g}" for a, _ in pairs)
            + ".")
    top = [m for m in uneven if m < 1]
    bottom = [m for m in uneven if m > 1]
    lines.append(f"- *Fluid breaks the symmetry.* At `Vf/Vpre = {end:g}` it leaves "
                 + ", ".join(f"{span(e[m]['fluid'])} ({m:g})" for m in uneven)
                 + ": with a thick top the dry top stays wrinkled (band lengths "
                 + common.joined([f"{e[m]['fluid_extent']:.3f}" for m in top])
                 + "), with a thick bottom only a short wet bottom stretch is ("
                 + ", ".join(f"{e[m]['fluid_extent']:.3f}" for m in bottom) + ").")
    two = result["two_bands"]
    if two:
        lines.append("- *Two bands under fluid for a thick bottom.* " + "; ".join(
            f"`M = {key[1:]}`: from `Vf/Vpre = {t['from']:.3f}` to {t['to']:.3f} (the upper band "
            f"{span(t['upper_at_separation'])} when it separates)" for key, t in two.items())
            + ". Then the upper band vanishes and only the thick bottom one is left.")
    lines += ["",
              "**Physics.** After the relaxed pre-stretch the thinnest end is tense and everything else",
              "is hoop-wrinkled (thicker sections are stretched less and would be wider than the disks).",
              "Inflation tenses the membrane from the thin end on; what stays wrinkled is the thick end,",
              "where the membrane is stiffest and the disk of radius `Af` holds the radius below the",
              "natural width. Without gravity nothing distinguishes up from down, so `M` and `2 - M` give",
              "mirror-image solutions" + (" (to the digits printed)." if mirror else "."),
              "With fluid, a thick top is the worst",
              "case (the stiff part is also the part the fluid reaches last, so a long dry band stays);",
              "a thick bottom is loaded first by the largest head, so only its thickest wet end stays",
              "wrinkled, while for a while a second band lives in the dry part just above the surface.",
              "It shrinks from both ends, the thin top next to its disk being tense, and vanishes as the",
              "fluid rises (`thickness_bands.csv` holds the bands at every path point).", ""]
    return "\n".join(lines)
