r"""Medium: gas against fluid at equal volume, and where the wrinkled band sits.

Question
--------
Does it matter whether the pre-stretched tube is filled with gas or with a heavy fluid
(water) when the same volume has gone in?  Where does the wrinkled band sit in each case,
and how does its extent change along the filling?

Setup
-----
The reference case (the COMSOL model taken from the paper, ``docs/theory.md`` section 1): ``L = 8``,
linear thickness ``M = 0.5`` (``h = 0.5`` at the bottom, 1.5 at the top), Mooney-Rivlin
``alpha = 0.1``, pre-stretch ``delta = 1.5`` (relaxed), fixed ends, fluid weight
``rho g A0^2/(C1 H0) = 0.2``.  After the relaxed pre-stretch the whole membrane except
its thinnest (bottom) section is hoop-wrinkled: the thicker sections stretch less and
would be wider than the disks, of the pre-stretched radius ``Af``.

Two paths from the pre-stretched state, each controlled by the volume of the medium,
so both pass any limit point of their load: gas volume ``V/Vpre`` from 1 to 4, and fluid
volume ``Vf/Vpre`` from 0 to 4 (the space above the fluid surface is open to the ambient,
so the membrane encloses ``V >= Vf``).  "Equal volume" means equal volume of the medium,
``V_gas = Vf``, both in units of the pre-stretched volume ``Vpre = pi Af^2 delta L``.  At
``V/Vpre = Vf/Vpre`` in {1.5, 2, 3} both equilibria are solved directly (Newton load
stepping) and drawn to scale.

Numerical choices
-----------------
* 81 nodes (80 elements): the band starts at equal volume change little from 41 to 81
  nodes, far less than the gap between gas and fluid.  The path steps adapt and grow
  long where little changes, so direct solves on a grid of 40 volumes up to 2 fill in the
  band map where the band moves most.
* The fluid path starts at ``Vf = 1e-3 Vpre`` (zero fluid is a corner of the level
  equation); the gas path at ``V = Vpre``.
* The fluid surface is also reported in the material coordinate ``Z_w`` (the point of the
  membrane at height ``z_w``, by linear interpolation of ``z(Z)``) so that it can be
  compared with the band, whose ends are given in ``Z/L``.
"""

from __future__ import annotations

import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common
from wrinkle_casadi.studies.common import HOOP_COLOUR, draw_meridian, follow, hoop_band, legend_row, reference_case

NAME = "medium"
QUESTION = "Gas or fluid at equal volume: where does the wrinkled band sit and how does it change along the filling?"

VOLUMES = (1.5, 2.0, 3.0)
V_END = 4.0


def material_level(r_z: tuple[np.ndarray, np.ndarray], grid: np.ndarray, level: float) -> float:
    """Material coordinate ``Z`` of the point at height ``level`` (``z(Z)`` increasing).

    Parameters
    ----------
    r_z : (numpy.ndarray, numpy.ndarray)
        Radius and height of the nodes.
    grid : numpy.ndarray
        The undeformed node positions ``Z``.
    level : float
        The height.

    Returns
    -------
    float
        ``Z`` by linear interpolation; ``L`` at or above the top.
    """
    z = np.asarray(r_z[1])
    if level >= z[-1]:
        return float(grid[-1])
    return float(np.interp(level, z, grid))


def main(argv=None) -> dict:
    """Fill the reference case with gas and with fluid, both by volume, and compare the bands.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir`` and ``--nodes`` (:func:`~wrinkle_casadi.studies.common.parse`); ``None``
        reads ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``medium.json``.
    """
    args = common.parse(NAME, QUESTION, argv, nodes=81)
    began = time.perf_counter()
    membrane = w.Membrane(reference_case(args.nodes))
    vpre = membrane.prestretch_volume
    gas = follow(membrane, "volume", to=V_END * vpre, max_steps=400)
    fluid = follow(membrane, "fluid-volume", to=V_END * vpre, max_steps=400)
    at = {}
    for v in VOLUMES:
        at[v] = (membrane.solve(w.Load("volume-ratio", v)), membrane.solve(w.Load("fluid-volume-ratio", v)))
    grid = at[VOLUMES[0]][0].nodes["Z"]
    length = grid[-1]

    # ------------------------------------------------------------------ along the paths
    # the path steps grow quickly where little changes, so the band map is filled in with
    # direct solves on a volume grid up to 2, where the band moves most (a solve that
    # fails is skipped and counted; the path covers the rest)
    skipped = []

    def solved(kind: str, values: np.ndarray) -> list:
        out = []
        for v in values:
            try:
                out.append(membrane.solve(w.Load(kind, float(v))))
            except w.ConvergenceError:
                skipped.append((kind, float(v)))
        return out

    dense_gas = solved("volume-ratio", np.linspace(1.025, 2.0, 40))
    dense_fluid = solved("fluid-volume-ratio", np.linspace(0.05, 2.0, 40))
    seconds = time.perf_counter() - began

    def merged(xs, wrinkled, loads, results, x_of, load_of):
        """Path points and direct solves, sorted by the volume of the medium."""
        xs = list(xs) + [x_of(r) for r in results]
        wrinkled = list(wrinkled) + [r.wrinkled for r in results]
        loads = list(loads) + [load_of(r) for r in results]
        order = np.argsort(xs, kind="stable")
        return np.asarray(xs)[order], [wrinkled[k] for k in order], np.asarray(loads)[order]

    gas_x, gas_wrinkled, gas_p = merged(gas.volume_ratio, gas.wrinkled, gas.pressure, dense_gas,
                                        lambda r: r.volume_ratio, lambda r: r.pressure)
    fluid_x, fluid_wrinkled, fluid_zw = merged(fluid.arrays["load"] / vpre, fluid.wrinkled, fluid.fluid_level,
                                               dense_fluid, lambda r: r.fluid_volume_ratio, lambda r: r.fluid_level)
    fluid_shapes = [(fluid.r[k], fluid.z[k], fluid.fluid_level[k], fluid.arrays["load"][k] / vpre)
                    for k in range(len(fluid))]
    fluid_shapes += [(r.nodes["r"], r.nodes["z"], r.fluid_level, r.fluid_volume_ratio) for r in dense_fluid]
    fluid_shapes.sort(key=lambda item: item[3])
    gas_band = np.array([hoop_band(b) for b in gas_wrinkled])
    fluid_band = np.array([hoop_band(b) for b in fluid_wrinkled])
    surface = np.array([material_level((r, z), grid, zw) / length for r, z, zw, _ in fluid_shapes])
    rows = [("gas", x, p, np.nan, np.nan, s, e) for x, p, (s, e) in zip(gas_x, gas_p, gas_band)]
    rows += [("fluid", x, 0.0, zw, zs, s, e) for x, zw, zs, (s, e) in zip(fluid_x, fluid_zw, surface, fluid_band)]
    common.write_csv(os.path.join(args.outdir, NAME + "_bands.csv"),
                     ("medium", "medium_volume_ratio", "pressure", "fluid_level", "surface_Z_over_L", "band_start",
                      "band_end"), rows)
    arrays = {"gas.volume_ratio": gas_x, "gas.pressure": gas_p, "gas.band": gas_band,
              "gas.path.volume_ratio": gas.volume_ratio, "gas.path.r": gas.r, "gas.path.z": gas.z,
              "fluid.fluid_volume_ratio": fluid_x, "fluid.level": fluid_zw, "fluid.band": fluid_band,
              "fluid.surface_Z_over_L": surface, "fluid.path.fluid_volume_ratio": fluid.arrays["load"] / vpre,
              "fluid.path.volume_ratio": fluid.volume_ratio, "fluid.path.r": fluid.r, "fluid.path.z": fluid.z}
    for v, (g, f) in at.items():
        for tag, res in (("gas", g), ("fluid", f)):
            arrays[f"V{v:g}.{tag}.r"], arrays[f"V{v:g}.{tag}.z"] = res.nodes["r"], res.nodes["z"]
            arrays[f"V{v:g}.{tag}.state"] = res.elements["state"]
    np.savez(os.path.join(args.outdir, NAME + ".npz"), **arrays)

    # ------------------------------------------------------------------ numbers
    compare = []
    for v, (g, f) in at.items():
        gs, ge = hoop_band(g.wrinkled)
        fs, fe = hoop_band(f.wrinkled)
        zs = material_level((f.nodes["r"], f.nodes["z"]), grid, f.fluid_level) / length
        kg, kf = int(np.argmax(g.nodes["r"])), int(np.argmax(f.nodes["r"]))
        compare.append({"volume_ratio": v, "gas_band": [gs, ge], "fluid_band": [fs, fe],
                        "gas_pressure": g.pressure, "fluid_level": f.fluid_level, "fluid_surface_Z_over_L": zs,
                        "fluid_enclosed_volume_ratio": f.volume_ratio, "fluid_bottom_pressure": f.bottom_pressure,
                        "gas_max_radius": g.max_radius, "gas_max_radius_z": float(g.nodes["z"][kg]),
                        "fluid_max_radius": f.max_radius, "fluid_max_radius_z": float(f.nodes["z"][kf])})
    claims = {}
    c = {entry["volume_ratio"]: entry for entry in compare}
    two = c[2.0]
    claims["band_in_fluid_is_wider"] = (
        "At equal volume of the medium the fluid leaves a much longer band: hoop-wrinkled Z/L in "
        + "; ".join(f"[{e['gas_band'][0]:.3f}, {e['gas_band'][1]:.3f}] gas against [{e['fluid_band'][0]:.3f}, "
                    f"{e['fluid_band'][1]:.3f}] fluid at V/Vpre = Vf/Vpre = {e['volume_ratio']:g}" for e in compare)
        + ".")
    claims["band_above_the_surface"] = (
        "Under fluid the band is the dry part above the surface plus a short wet stretch below it: "
        + "; ".join(f"surface at Z/L = {e['fluid_surface_Z_over_L']:.3f} (z_w = {e['fluid_level']:.3f}), band from "
                    f"{e['fluid_band'][0]:.3f} at Vf/Vpre = {e['volume_ratio']:g}" for e in compare)
        + ".")
    claims["bottom_pressure"] = (
        f"At V/Vpre = 2 the gas needs p = {two['gas_pressure']:.3f}, the fluid a bottom head rho z_w = "
        f"{two['fluid_bottom_pressure']:.3f} with zero pressure above z_w = {two['fluid_level']:.3f}; the fluid-filled "
        f"membrane encloses V/Vpre = {two['fluid_enclosed_volume_ratio']:.3f} (air above the surface).")
    claims["bulge_position"] = (
        f"At V/Vpre = 3 the gas bulge is widest at z = {c[3.0]['gas_max_radius_z']:.2f} (r = "
        f"{c[3.0]['gas_max_radius']:.3f}), near the thin bottom; the fluid bulge at z = {c[3.0]['fluid_max_radius_z']:.2f} "
        f"(r = {c[3.0]['fluid_max_radius']:.3f}), under the surface.")
    whole = gas_band[:, 0] <= 1e-12
    v_whole = float(np.max(gas_x[whole]))
    p_whole = float(np.interp(v_whole, gas_x, gas_p))
    v_85 = float(gas_x[np.argmax(gas_band[:, 0] > 0.85)])
    claims["gas_unfolds_first"] = (
        f"Under gas the whole tube stays hoop-wrinkled up to V/Vpre = {v_whole:.3f}, filled at almost no pressure "
        f"(p = {p_whole:.4f} there: the wrinkled tube unfolds towards its natural width); then the band retreats to the "
        f"thick top, its start passing Z/L = 0.85 at V/Vpre = {v_85:.3f}, and it ends at "
        f"[{gas_band[-1, 0]:.3f}, {gas_band[-1, 1]:.3f}] at V/Vpre = {V_END:g}; under fluid its start climbs steadily "
        f"with the surface, to {fluid_band[-1, 0]:.3f} at Vf/Vpre = {V_END:g}.")
    summary = {"name": NAME, "question": QUESTION, "nodes": args.nodes, "seconds": seconds,
               "direct_solves": {"gas": len(dense_gas), "fluid": len(dense_fluid), "skipped": skipped},
               "max_bands": {"gas": max(len(b) for b in gas_wrinkled), "fluid": max(len(b) for b in fluid_wrinkled)},
               "prestretch_volume": vpre, "equal_volume": compare, "volume_end": V_END,
               "gas_unfolding": {"whole_up_to": v_whole, "pressure_there": p_whole, "start_passes_0.85": v_85,
                                 "band_at_end": gas_band[-1].tolist()},
               "fluid_band_at_end": fluid_band[-1].tolist(),
               "paths": {"gas": {"steps": len(gas) - 1, "termination": gas.termination,
                                 "limit_points": gas.limit_points, "events": gas.events},
                         "fluid": {"steps": len(fluid) - 1, "termination": fluid.termination,
                                   "limit_points": fluid.limit_points, "events": fluid.events}},
               "claims": claims}
    common.write_json(os.path.join(args.outdir, NAME + ".json"), summary)

    # ------------------------------------------------------------------ figures
    fig, panels = common.figure(2, 2 * len(VOLUMES), figsize=(12, 6.6), gridspec_kw={"height_ratios": [1, 0.05]})
    axes = panels[0]
    rmax = max(max(g.max_radius, f.max_radius) for g, f in at.values())
    for i, v in enumerate(VOLUMES):
        for j, (tag, res) in enumerate(zip(("gas", "fluid"), at[v])):
            ax = axes[2 * i + j]
            draw_meridian(ax, res)
            s, e = hoop_band(res.wrinkled)
            head = (f"gas, p = {res.pressure:.3f}" if tag == "gas" else f"fluid, $z_w$ = {res.fluid_level:.2f}")
            ax.set_title(f"{'$V$' if tag == 'gas' else '$V_f$'}$/V_{{pre}}$ = {v:g}\n{head}\n"
                         f"band $Z/L$ {s:.2f}-{e:.2f}", fontsize=8.5)
            ax.set_aspect("equal")
            ax.set_xlim(-1.08 * rmax, 1.08 * rmax)
            ax.set_xlabel("$r/A_0$")
    axes[0].set_ylabel("height $z/A_0$")
    for ax in axes[1:]:
        ax.sharey(axes[0])
        ax.tick_params(labelleft=False)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Line2D([], [], color="k", lw=1.4, label="deformed meridian"),
               Line2D([], [], color=HOOP_COLOUR, lw=4.5, label="hoop-wrinkled (wrinkles along the meridian)"),
               Line2D([], [], color="0.45", ls=":", label="pre-stretched"),
               Patch(color="tab:cyan", alpha=0.3, label="fluid")]
    legend_row(fig, panels[1], handles)
    fig.suptitle(r"Gas against fluid at equal volume of the medium ($L = 8$, $M = 0.5$, $\delta = 1.5$, "
                 r"$\rho g A_0^2/(C_1H_0) = 0.2$), drawn to scale", fontsize=10)
    common.save_figure(fig, os.path.join(args.outdir, NAME + "_profiles.png"))

    fig, (ax, bx) = common.figure(1, 2, figsize=(11, 4.5))
    # one band a point on both paths (hoop_band spans the hoop intervals), so fill_between
    ax.fill_between(fluid_x, fluid_band[:, 0], fluid_band[:, 1], where=~np.isnan(fluid_band[:, 0]), color="tab:blue",
                    alpha=0.25, lw=0, label="fluid: hoop-wrinkled band")
    ax.fill_between(gas_x, gas_band[:, 0], gas_band[:, 1], where=~np.isnan(gas_band[:, 0]), color=HOOP_COLOUR,
                    alpha=0.45, lw=0, label="gas: hoop-wrinkled band")
    ax.plot(fluid_x, surface, "--", color="tab:cyan", lw=1.5, label="fluid surface (material point $Z_w/L$)")
    for k, v in enumerate(VOLUMES):
        ax.axvline(v, color="0.5", lw=0.7, ls=":", label="volumes of the drawn profiles" if k == 0 else None)
    ax.set_xlim(0, V_END)
    ax.set_ylim(0, 1)
    ax.set_xlabel(r"volume of the medium $V/V_{pre}$ (gas), $V_f/V_{pre}$ (fluid)")
    ax.set_ylabel(r"undeformed position $Z/L$")
    ax.set_title("where the membrane is wrinkled along the filling", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    bx.plot(gas_x, gas_p, "-", color=HOOP_COLOUR, label="gas pressure $p$")
    bx.plot(fluid_x, 0.2 * fluid_zw, "-", color="tab:blue", label=r"fluid head at the bottom $\rho z_w$")
    for lp in gas.limit_points:
        bx.plot(lp["volume_ratio"], lp["pressure"], "k^", ms=8)
    bx.set_xlim(0, V_END)
    bx.set_xlabel(r"volume of the medium $V/V_{pre}$ (gas), $V_f/V_{pre}$ (fluid)")
    bx.set_ylabel(r"pressure at the bottom disk, $p\,A_0/(C_1 H_0)$")
    bx.set_title("the loads along the two paths", fontsize=10)
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8, loc="lower right")
    fig.suptitle(r"Reference case $L = 8$, $M = 0.5$, $\delta = 1.5$, fixed ends, "
                 f"{args.nodes} nodes: gas and fluid paths controlled by the volume", fontsize=10)
    common.save_figure(fig, os.path.join(args.outdir, NAME + "_bands.png"))
    return summary


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``medium.json``).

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
    span, nodes, end = common.span, result["nodes"], result["volume_end"]
    c = {e["volume_ratio"]: e for e in result["equal_volume"]}
    vols = sorted(c)
    longer = all(e["fluid_band"][0] < e["gas_band"][0] for e in c.values())
    at_top = all(abs(e["gas_band"][1] - 1) < 1e-9 and abs(e["fluid_band"][1] - 1) < 1e-9 for e in c.values())
    below = [e["fluid_surface_Z_over_L"] - e["fluid_band"][0] for e in c.values()]
    g, two, big = result["gas_unfolding"], c[2.0], c[vols[-1]]
    lines = ["## Medium: gas against fluid at equal volume", "",
             "**Question.** Does it matter whether the pre-stretched tube is filled with gas or with a",
             "heavy fluid when the same volume has gone in? Where does the wrinkled band sit, and how",
             "does its extent change along the filling?", "",
             "**Setup.** The reference case: `L = 8`, `M = 0.5`, `delta = 1.5`, `alpha = 0.1`, fixed",
             f"ends, `rho g A0^2/(C1 H0) = 0.2`, {nodes} nodes. A gas path with the volume prescribed",
             f"(`V/Vpre` 1 to {end:g}) and a fluid path with the fluid volume prescribed (`Vf/Vpre` 0 to {end:g}),",
             "both by arclength continuation from the pre-stretched state, filled in with direct (Newton)",
             f"solves ({result['direct_solves']['gas']} gas, {result['direct_solves']['fluid']} fluid) where the band "
             "moves fastest. \"Equal volume\" is equal",
             "volume of the medium, `V = Vf`, in units of `Vpre`; above the fluid surface the tube is",
             "open to the ambient, so the fluid-filled membrane encloses more than `Vf`. Profiles at",
             f"`V/Vpre = Vf/Vpre` in {{{', '.join(f'{v:g}' for v in vols)}}} are solved directly and drawn to scale.",
             common.run_line(result, NAME), "",
             common.image(figures, "medium_profiles.png", "Profiles at equal volume"), "",
             "*Deformed meridians to scale (mirrored about the axis) at three equal volumes: gas (odd",
             "panels) against fluid (even panels); red: hoop-wrinkled elements; cyan: fluid; dotted:",
             "the pre-stretched cylinder.*", "",
             common.image(figures, "medium_bands.png", "Bands along the filling"), "",
             "*Left: the hoop-wrinkled band (undeformed position `Z/L`) along both paths, and the",
             "material point at the fluid surface (dashed). Right: the pressure at the bottom disk, gas",
             "`p` and fluid head `rho z_w`.*", "",
             f"**Claims ({nodes} nodes).**", "",
             f"- *The fluid leaves {'a much longer' if longer else 'a different'} band.* Hoop-wrinkled `Z/L`: "
             + "; ".join(f"{span(c[v]['gas_band'])} gas against {span(c[v]['fluid_band'])} fluid at {v:g}" for v in vols)
             + "." + (" Both bands sit at the thick top." if at_top else ""),
             "- *Under fluid the band is the dry part plus a short wet stretch.* The surface is at `Z/L` = "
             + ", ".join(f"{c[v]['fluid_surface_Z_over_L']:.3f} (`z_w` = {c[v]['fluid_level']:.2f})" for v in vols)
             + " and the band starts at " + ", ".join(f"{c[v]['fluid_band'][0]:.3f}" for v in vols)
             + f", i.e. {min(below):.2f}-{max(below):.2f} `L` below the surface.",
             f"- *Gas first unfolds the wrinkles.* The whole tube stays hoop-wrinkled up to `V/Vpre = "
             f"{g['whole_up_to']:.3f}` at almost no pressure (`p = {g['pressure_there']:.4f}`); then the band retreats "
             f"to the top, its start passing `Z/L = 0.85` at `V/Vpre = {g['start_passes_0.85']:.2f}`, and ends at "
             f"{span(g['band_at_end'])} at {end:g}. Under fluid its start climbs with the surface, to "
             f"{result['fluid_band_at_end'][0]:.3f} at `Vf/Vpre = {end:g}`.",
             f"- *Loads.* At `V/Vpre = 2` gas needs `p = {two['gas_pressure']:.3f}`; the fluid a bottom head "
             f"`rho z_w = {two['fluid_bottom_pressure']:.3f}` with no pressure above `z_w = {two['fluid_level']:.2f}`, "
             f"and the membrane then encloses `V/Vpre = {two['fluid_enclosed_volume_ratio']:.3f}`.",
             f"- *Where it bulges.* At {vols[-1]:g}, the gas bulge is widest at `z = {big['gas_max_radius_z']:.2f}` "
             f"(`r = {big['gas_max_radius']:.3f}`), the fluid bulge at `z = {big['fluid_max_radius_z']:.2f}` "
             f"(`r = {big['fluid_max_radius']:.3f}`), below its surface at `z_w = {big['fluid_level']:.2f}`.", "",
             "**Physics.** The relaxed pre-stretch leaves every section but the thinnest hoop-wrinkled:",
             "thicker sections stretch less axially and would be wider than the disks. Gas loads the",
             "whole meridian at once, so the membrane inflates everywhere, first unfolding at nearly",
             "zero pressure and then tensing from the thin bottom up; only a short stretch under the",
             "thick top, held in by the disk, stays wrinkled. A fluid loads only what lies below its",
             "surface, with a head that grows downwards: the bottom bulges far more at the same volume,",
             "and everything above the surface (plus a short transition below it, where the head is",
             "too small to tense the thick membrane) stays wrinkled. So the medium decides the size of",
             "the band, and the fluid band's lower end follows the surface.", ""]
    return "\n".join(lines)
