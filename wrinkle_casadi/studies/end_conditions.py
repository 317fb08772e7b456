r"""End conditions: a fixed top, a dead axial force, and a closed tube free to slide.

Question
--------
How do the end conditions of the top disk change the gas inflation of the pre-stretched
tube: its equilibrium path (and its limit point), the wrinkled bands, and the top
position?

Setup
-----
The reference tube ``L = 8``, ``M = 0.5``, ``delta = 1.5`` (relaxed pre-stretch, disks of
the pre-stretched radius ``Af``), ``alpha = 0.1``, inflated by **gas**, with the top disk

* ``fixed``: ``z_N = delta L = 12``;
* ``dead force``: free to slide under the dead pre-stretch force ``F = 2 pi tau``
  (``end="axial-force"``, the default force; ``docs/studies.md`` gives its value), so the
  pre-stretched state is still an equilibrium at ``p = 0``;
* ``closed, F = 0``: free to slide with no axial force, pushed only by the pressure on the
  disk (``end="axial-force", axial_force=0``).

Why gas: the end condition acts on the top disk, which gas loads with ``p pi r_N^2``; a
fluid loads it only once the surface reaches the top, and on the reference fluid path the
level turns at a level maximum below the top disk (``z_N = 12``; the ``dimensional``
study, with a nearly equal fluid weight, locates it), so with fluid the three end conditions would differ only through the
membrane's own axial force.

The closed tube with ``F = 0`` cannot start from the pre-stretched state: with the
pre-stretch force removed that state is not an equilibrium (its residual at ``p = 0`` is
far from zero; continuation from it fails at the first step).  The released tube
recoils, with hoop-wrinkled bands at both disks, and at ``p = 0`` the relaxed model is
degenerate there (slack parts have no stiffness).  So this path starts from an
equilibrium at a small pressure ``p0 = 0.02`` found by Ipopt energy minimisation (its
stability and residual are checked; ``docs/studies.md`` gives them, with the top position
of the released tube), and is continued from there (``follow(..., restart=...)`` with a
one-point seed branch).

Numerical choices
-----------------
* Pressure control up to ``V/Vpre = 6``: the bound lies beyond the pressure maximum of
  the closed tube, so the path locates it and its loss of stability; ``docs/studies.md``
  gives the maxima found on the three paths.
* Profiles at equal volume ``V/Vpre = 2.5`` (volume-controlled solves; for ``F = 0`` a
  volume-controlled path from the seed that ends exactly there).
* 81 nodes: the closed tube's limit pressure changes little from 41 to 81 nodes;
  ``docs/studies.md`` quotes the value of the run.
"""

from __future__ import annotations

import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common
from wrinkle_casadi.studies.common import draw_bands, draw_meridian, follow, hoop_band, legend_row

NAME = "end_conditions"
QUESTION = "How do a fixed top, a dead axial force and a closed free end change the inflation and its wrinkles?"

BOUND = 6.0
V_PROFILE = 2.5
P_SEED = 0.02
ENDS = (("fixed", "fixed top", dict(end="fixed"), "tab:blue"),
        ("dead", "dead pre-stretch force", dict(end="axial-force"), "tab:green"),
        ("closed", "closed, $F = 0$", dict(end="axial-force", axial_force=0.0), "tab:red"))


def _case(nodes: int, **end) -> w.Case:
    return w.Case(aspect=8.0, delta=1.5, thickness=w.LinearThickness(0.5), nodes=nodes, **end)


def seed_branch(membrane, control: str, y: np.ndarray, load: float) -> w.Branch:
    """A one-point branch at a converged state, to start :func:`~wrinkle_casadi.follow` there (``restart``).

    Parameters
    ----------
    membrane : Membrane
        The membrane of the state.
    control : str
        The control of the path to start.
    y : numpy.ndarray
        The converged unknowns.
    load : float
        The load value of the state.

    Returns
    -------
    Branch
        The branch of that one point (termination ``seed``).
    """
    return w.Branch(case=membrane.case.to_dict(), control=control, termination="seed", message="",
                  arrays={"load": np.array([load]), "arclength": np.array([0.0]), "iterations": np.array([0]),
                          "step": np.array([0.02]), "residual_norm": np.array([0.0]),
                          "unknowns": np.array([np.asarray(y, dtype=float)])},
                  wrinkled=[[]], prestretch_volume=membrane.prestretch_volume)


def main(argv=None) -> dict:
    """Trace pressure paths with a fixed top, a dead axial force and a closed free end, and compare.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir`` and ``--nodes`` (:func:`~wrinkle_casadi.studies.common.parse`); ``None``
        reads ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``end_conditions.json``.
    """
    args = common.parse(NAME, QUESTION, argv, nodes=81)
    began = time.perf_counter()
    runs = {}
    for key, label, end, colour in ENDS:
        membrane = w.Membrane(_case(args.nodes, **end))
        vpre = membrane.prestretch_volume
        info = {"label": label, "axial_force": membrane.axial_force}
        if key == "closed":
            control, y, target, stats = membrane.equilibrium(w.Load("pressure", P_SEED), solver="ipopt")
            seed = membrane.result(control, y, target, "ipopt", stats, modes=w.DEFAULT_MODES)
            info["seed"] = {"pressure": P_SEED, "volume_ratio": seed.volume_ratio, "top_position": seed.top_position,
                            "residual_norm": seed.residual_norm, "stable": seed.stability.stable,
                            "axisymmetric_stable": seed.stability.axisymmetric_stable,
                            "critical_wave_number": seed.stability.critical_wave_number,
                            "wrinkled": seed.wrinkled}
            branch = follow(membrane, "pressure", restart=(seed_branch(membrane, "pressure", y, P_SEED), 0),
                            max_volume_ratio=BOUND, max_steps=400, modes=w.DEFAULT_MODES)
            volume_path = follow(membrane, "volume", to=V_PROFILE * vpre, max_steps=400,
                                 restart=(seed_branch(membrane, "volume", np.append(y, P_SEED), seed.volume), 0))
            profile = membrane.result("volume", volume_path.arrays["unknowns"][-1],
                                      membrane.parameters(volume=V_PROFILE * vpre), modes=w.DEFAULT_MODES)
        else:
            branch = follow(membrane, "pressure", max_volume_ratio=BOUND, max_steps=400, modes=w.DEFAULT_MODES)
            profile = membrane.solve(w.Load("volume-ratio", V_PROFILE))
        info.update(branch=branch, profile=profile)
        runs[key] = info
    seconds = time.perf_counter() - began

    # ------------------------------------------------------------------ data
    rows, arrays, table = [], {}, {}
    for key, info in runs.items():
        b = info["branch"]
        for k in range(len(b)):
            s, e = hoop_band(b.wrinkled[k])
            rows.append((key, b.pressure[k], b.volume_ratio[k], b.top_position[k], b.max_radius[k],
                         int(b.negative_eigenvalues[k]), len(b.wrinkled[k]),
                         "; ".join(f"{x['kind']} [{x['start']:.4f}, {x['end']:.4f}]" for x in b.wrinkled[k])))
        for name in ("pressure", "volume_ratio", "top_position", "max_radius", "negative_eigenvalues"):
            arrays[f"{key}.{name}"] = b.arrays[name]
        arrays[f"{key}.profile.r"], arrays[f"{key}.profile.z"] = info["profile"].nodes["r"], info["profile"].nodes["z"]
        p = info["profile"]
        table[key] = {"label": info["label"], "axial_force": info["axial_force"], "termination": b.termination,
                      "steps": len(b) - 1, "limit_points": b.limit_points,
                      "top_start": float(b.top_position[0]), "top_end": float(b.top_position[-1]),
                      "V_end": float(b.volume_ratio[-1]), "p_end": float(b.pressure[-1]),
                      "profile": {"volume_ratio": p.volume_ratio, "pressure": p.pressure, "top": p.top_position,
                                  "max_radius": p.max_radius, "wrinkled": p.wrinkled,
                                  "stable": p.stability["stable"]}}
        if "seed" in info:
            table[key]["seed"] = info["seed"]
    common.write_csv(os.path.join(args.outdir, NAME + "_paths.csv"),
                     ("end", "pressure", "volume_ratio", "top_position", "max_radius", "negative_eigenvalues",
                      "bands", "wrinkled"), rows)
    np.savez(os.path.join(args.outdir, NAME + ".npz"), **arrays)

    # ------------------------------------------------------------------ numbers
    fixed, dead, closed = table["fixed"], table["dead"], table["closed"]
    claims = {}
    lp = closed["limit_points"][0] if closed["limit_points"] else None
    claims["only_the_closed_tube_has_a_maximum"] = (
        f"Up to V/Vpre = {BOUND:g} only the closed tube (F = 0) has a pressure maximum"
        + (f": p = {lp['pressure']:.4f} at V/Vpre = {lp['volume_ratio']:.3f}, unstable beyond under pressure control"
           if lp else ": none found")
        + f"; fixed: {len(fixed['limit_points'])} limit points (p = {fixed['p_end']:.3f} at V/Vpre = {fixed['V_end']:.2f}), "
          f"dead force: {len(dead['limit_points'])} (p = {dead['p_end']:.3f} at {dead['V_end']:.2f}).")
    pf, pd, pc = (table[k]["profile"] for k in ("fixed", "dead", "closed"))
    claims["pressure_at_equal_volume"] = (
        f"At V/Vpre = {V_PROFILE:g} the pressure is {pf['pressure']:.3f} (fixed), {pd['pressure']:.3f} (dead force, top at "
        f"{pd['top']:.2f}) and {pc['pressure']:.3f} (closed, top at {pc['top']:.2f}): a top that gives way needs a little "
        f"less pressure, while the closed tube, released from its pre-stretch and so much shorter, must bulge more "
        f"(r_max = {pc['max_radius']:.3f} against {pf['max_radius']:.3f}) and needs "
        f"{100 * (pc['pressure'] / pf['pressure'] - 1):.0f}% more.")
    claims["top_position"] = (
        f"Top position z_N/A0: fixed {fixed['top_start']:.2f}; dead force {dead['top_start']:.2f} -> {dead['top_end']:.2f} "
        f"at V/Vpre = {dead['V_end']:.2f}; closed tube released to {closed['seed']['top_position']:.3f} (below L = 8) at "
        f"p = {P_SEED:g}, rising to {closed['top_end']:.2f} at V/Vpre = {closed['V_end']:.2f}.")

    def describe(bands: list[dict]) -> str:
        return " + ".join(f"[{x['start']:.3f}, {x['end']:.3f}]" for x in bands) or "none"

    closed_bands = runs["closed"]["branch"].wrinkled
    bottom = [k for k, bands in enumerate(closed_bands) if any(x["start"] == 0.0 for x in bands)]
    last_bottom = float(runs["closed"]["branch"].volume_ratio[bottom[-1]]) if bottom else float("nan")
    claims["bands"] = (
        f"Bands (Z/L) at V/Vpre = {V_PROFILE:g}: fixed {describe(pf['wrinkled'])}, dead force {describe(pd['wrinkled'])}, "
        f"closed {describe(pc['wrinkled'])}.  The pre-stretched tubes keep one band at the thick top; the released "
        f"closed tube starts with bands at both disks (seed: {describe(closed['seed']['wrinkled'])}), the disks of radius "
        f"Af = {runs['fixed']['branch'].r[0][0]:.3f} being narrower than the unstretched tube, and its bottom band "
        f"lasts up to V/Vpre = {last_bottom:.2f}.")
    claims["folds"] = f"Checked against n = 1..{w.DEFAULT_MODES}: " + "; ".join(
        f"{label.replace('$', '')}: {common.fold_summary(runs[key]['branch'])}" for key, label, _, _ in ENDS) + "."
    summary = {"name": NAME, "question": QUESTION, "nodes": args.nodes, "seconds": seconds, "ends": table,
               "bound_volume_ratio": BOUND, "profile_volume_ratio": V_PROFILE, "seed_pressure": P_SEED,
               "disk_radius": float(runs["fixed"]["branch"].r[0][0]), "closed_bottom_band_until": last_bottom,
               "folds": {key: common.fold_numbers(runs[key]["branch"]) for key, _, _, _ in ENDS},
               "claims": claims}
    common.write_json(os.path.join(args.outdir, NAME + ".json"), summary)

    # ------------------------------------------------------------------ figures
    fig, (ax, bx) = common.figure(1, 2, figsize=(11, 4.5))
    for key, label, _, colour in ENDS:
        b = runs[key]["branch"]
        v, p, top = b.volume_ratio, b.pressure, b.top_position
        verdict = common.verdicts(b.negative_eigenvalues, b.arrays["critical_wave_number"])
        common.draw_verdicts(ax, v, p, verdict, colour, label, lw=1.8)
        bx.plot(v, top, "-", color=colour, lw=1.8, label=label)
        for limit in b.limit_points:
            ax.plot(limit["volume_ratio"], limit["pressure"], "k^", mfc=colour, ms=9, zorder=5)
    c0 = runs["closed"]["branch"]
    ax.plot(c0.volume_ratio[0], c0.pressure[0], "o", color="tab:red", mfc="w", ms=6,
            label=f"closed: start at p = {P_SEED:g} (Ipopt)")
    ax.plot([], [], "k^", mfc="w", label="pressure maximum")
    common.label_verdicts(ax, w.DEFAULT_MODES)
    ax.set_xlabel(r"volume ratio $V/V_{pre}$")
    ax.set_ylabel(r"gas pressure $p\,A_0/(C_1 H_0)$")
    ax.set_title("equilibrium paths", fontsize=10)
    ax.set_xlim(1, BOUND)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    bx.axhline(8.0, color="0.5", lw=0.8, ls="--")
    bx.text(BOUND, 8.05, "undeformed length $L$", ha="right", va="bottom", fontsize=8, color="0.4")
    bx.set_xlabel(r"volume ratio $V/V_{pre}$")
    bx.set_ylabel(r"top position $z_N/A_0$")
    bx.set_title("where the top disk goes", fontsize=10)
    bx.set_xlim(1, BOUND)
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8)
    fig.suptitle(rf"Gas inflation of the reference tube ($L = 8$, $M = 0.5$, $\delta = 1.5$) with three end conditions, "
                 rf"{args.nodes} nodes", fontsize=10)
    common.save_figure(fig, os.path.join(args.outdir, NAME + "_paths.png"))

    fig, grid = common.figure(2, 6, figsize=(12.5, 5.8), gridspec_kw={"height_ratios": [1, 0.06],
                                                                        "width_ratios": [1.5, 1.5, 1.5, 0.8, 0.8, 0.8]})
    band_axes, profile_axes = grid[0, :3], grid[0, 3:]
    for ax, (key, label, _, colour) in zip(band_axes, ENDS):
        b = runs[key]["branch"]
        draw_bands(ax, b.volume_ratio, b.wrinkled)
        for limit in b.limit_points:
            ax.axvline(limit["volume_ratio"], color="k", lw=0.8, ls="--")
        ax.axvline(V_PROFILE, color="0.5", lw=0.6, ls=":")
        ax.set_xlim(1, BOUND)
        ax.set_ylim(0, 1)
        ax.set_title(label, fontsize=10, color=colour)
        ax.set_xlabel(r"volume ratio $V/V_{pre}$")
        ax.grid(alpha=0.3)
    band_axes[0].set_ylabel(r"wrinkled at $Z/L$ (0 = bottom)")
    rmax = max(runs[k]["profile"].max_radius for k in runs)
    zmax = max(runs[k]["profile"].top_position for k in runs)
    for ax, (key, label, _, colour) in zip(profile_axes, ENDS):
        res = runs[key]["profile"]
        draw_meridian(ax, res, colour=colour)
        ax.set_aspect("equal")
        ax.set_xlim(-1.1 * rmax, 1.1 * rmax)
        ax.set_ylim(-0.3, zmax + 0.3)
        ax.set_title(f"{label}\np = {res.pressure:.3f}", fontsize=8.5, color=colour)
        ax.set_xlabel("$r/A_0$")
    profile_axes[0].set_ylabel(f"$z/A_0$ at $V/V_{{pre}}$ = {V_PROFILE:g}")
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    legend_row(fig, grid[1], [Patch(color="tab:red", alpha=0.5, label="hoop-wrinkled band along the path"),
                              Line2D([], [], color="k", ls="--", lw=0.8, label="pressure maximum"),
                              Line2D([], [], color="tab:red", lw=4.5, label="hoop-wrinkled part of the meridian"),
                              Line2D([], [], color="0.45", ls=":", label="pre-stretched")])
    fig.suptitle(rf"Wrinkled bands along the pressure paths and the meridians (to scale) at $V/V_{{pre}}$ = {V_PROFILE:g}",
                 fontsize=10)
    common.save_figure(fig, os.path.join(args.outdir, NAME + "_bands.png"))
    return summary


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``end_conditions.json``).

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
    nodes, bound, vp, p0 = result["nodes"], result["bound_volume_ratio"], result["profile_volume_ratio"], \
        result["seed_pressure"]
    ends = result["ends"]
    fixed, dead, closed = ends["fixed"], ends["dead"], ends["closed"]
    pf, pd, pc = fixed["profile"], dead["profile"], closed["profile"]
    seed, folds, modes = closed["seed"], result["folds"], result["folds"]["fixed"]["modes"]

    def bands(items):
        return " + ".join(common.span((b["start"], b["end"])) for b in items) or "none"

    def maximum(entry):
        tops = [lp for lp in entry["limit_points"] if lp["kind"] == "maximum"]
        return tops[0] if tops else None

    maxima = {k: maximum(e) for k, e in ends.items()}
    only_closed = maxima["closed"] is not None and maxima["fixed"] is None and maxima["dead"] is None

    def none_or(key):
        e = ends[key]
        if maxima[key] is None:
            return f"none (`p = {e['p_end']:.3f}` at {e['V_end']:.2f}, where the path ends at its bound)"
        return f"`p = {maxima[key]['pressure']:.4f}` at `V/Vpre = {maxima[key]['volume_ratio']:.3f}`"

    lengthen = 100 * (dead["top_end"] / fixed["top_start"] - 1)
    less = [100 * (1 - pd["pressure"] / pf["pressure"]), 100 * (1 - dead["p_end"] / fixed["p_end"])]
    more = 100 * (pc["pressure"] / pf["pressure"] - 1)
    seed_stable = "stable" if seed["stable"] else "not stable"
    lines = ["## End conditions: fixed top, dead axial force, closed free end", "",
             "**Question.** How do the end conditions of the top disk change the gas inflation of the",
             "pre-stretched tube: the path and its limit point, the bands, the top position?", "",
             f"**Setup.** The reference tube (`L = 8`, `M = 0.5`, `delta = 1.5`, `Af = {result['disk_radius']:.3f}`,",
             f"`alpha = 0.1`), {nodes} nodes, inflated by **gas**, with the top disk fixed at "
             f"`z_N = {fixed['top_start']:.0f}`,",
             f"free under the dead pre-stretch force `F = 2 pi tau = {dead['axial_force']:.2f}` (`end=\"axial-force\"`), or",
             "free with `F = 0` (a closed tube pushed only by the pressure on its disk). Gas because",
             "the end condition acts through the load on the top disk, `p pi r_N^2`; a fluid loads the",
             "disk only once its surface reaches the top, which the reference fluid path does not reach",
             "before its level maximum (the dimensional study), so with fluid the three conditions would",
             f"differ only through the membrane's own axial force. Pressure-controlled paths to `V/Vpre = {bound:g}`;",
             f"profiles at `V/Vpre = {vp:g}`.", "",
             "The closed tube cannot start from the pre-stretched state: with the pre-stretch force",
             "removed that state is not an equilibrium and `follow` fails at its first step. Released,",
             "the tube recoils, and at `p = 0` the relaxed model is degenerate there (slack parts have no",
             f"stiffness). So its path starts from an Ipopt minimum at `p = {p0:g}` ({seed_stable} for "
             f"`n = 0..{modes}`, residual `{seed['residual_norm']:.1e}`),",
             "continued with `follow(..., restart=...)` from a one-point seed branch; its equal-volume",
             "profile comes from a volume-controlled path from the same seed.",
             common.run_line(result, NAME), "",
             common.image(figures, "end_conditions_paths.png", "Paths and top position"), "",
             f"*Left: pressure against volume ratio, each point checked axisymmetrically and against `n = 1..{modes}` "
             "(solid:",
             f"stable; dashed: unstable to folds with some `n = 1..{modes}`; dotted: axisymmetrically unstable",
             "under pressure control; triangle: the located maximum). Right: the top disk's position.*", "",
             common.image(figures, "end_conditions_bands.png", "Bands and profiles"), "",
             "*Left three: the wrinkled bands along each path (dashed: the pressure maximum). Right",
             f"three: the meridians at `V/Vpre = {vp:g}`, to scale, wrinkled parts in red.*", "",
             f"**Claims ({nodes} nodes).**", "",
             (f"- *Only the closed tube has a pressure maximum* up to `V/Vpre = {bound:g}`: " if only_closed else
              f"- *Pressure maxima* up to `V/Vpre = {bound:g}`: closed: ")
             + none_or("closed") + (", unstable beyond under pressure control" if maxima["closed"] else "")
             + f". Fixed top: {none_or('fixed')}; dead force: {none_or('dead')}.",
             f"- *Equal volume, different pressures.* At `V/Vpre = {vp:g}`: `p` = {pf['pressure']:.3f} (fixed), "
             f"{pd['pressure']:.3f} (dead force, top at {pd['top']:.2f}), {pc['pressure']:.3f} (closed, top at "
             f"{pc['top']:.2f}). The closed tube, released from its pre-stretch and much shorter, bulges "
             f"{'more' if pc['max_radius'] > pf['max_radius'] else 'less'} (`r_max` = {pc['max_radius']:.3f} against "
             f"{pf['max_radius']:.3f}) and needs {abs(more):.0f}% {'more' if more > 0 else 'less'} pressure.",
             f"- *Top position.* Fixed: {fixed['top_start']:.2f}. Dead force: {dead['top_start']:.2f} rising to "
             f"{dead['top_end']:.2f} at `V/Vpre = {dead['V_end']:.2f}` (the disk pressure adds to `F`). Closed: "
             f"released to {seed['top_position']:.3f} at `p = {p0:g}`, "
             f"{'below' if seed['top_position'] < 8 else 'above'} the undeformed length `L = 8`, and rising to "
             f"{closed['top_end']:.2f} at `V/Vpre = {closed['V_end']:.2f}`.",
             f"- *Bands.* At `V/Vpre = {vp:g}`: fixed {bands(pf['wrinkled'])}, dead force {bands(pd['wrinkled'])}, "
             f"closed {bands(pc['wrinkled'])}. The released closed tube starts with bands {bands(seed['wrinkled'])}, "
             f"because the disks, of radius `Af = {result['disk_radius']:.3f}`, are narrower than the unstretched "
             f"tube, and its bottom band lasts up to `V/Vpre = {result['closed_bottom_band_until']:.2f}`.",
             f"- *Folds.* Checked against `n = 1..{modes}` (`folds`): fixed top {common.folds_text(folds['fixed'])}, "
             f"dead force {common.folds_text(folds['dead'])}, closed {common.folds_text(folds['closed'])}.", "",
             "**Physics.** The pre-stretch is what keeps the fixed and dead-force tubes from a limit",
             "point in this range (prestretch study: for `delta = 1.5` the `M = 0.5` maximum lies far",
             f"beyond it). Letting the top slide under the pre-stretch force changes little: the tube lengthens by up to "
             f"{lengthen:.0f}% and needs {min(less):.0f}-{max(less):.0f}% less pressure ({pd['pressure']:.3f} against "
             f"{pf['pressure']:.3f} at `V/Vpre = {vp:g}`, {dead['p_end']:.3f} against {fixed['p_end']:.3f} at "
             f"{fixed['V_end']:.2f}). Removing the axial force removes the",
             "pre-stretch itself: the tube recoils, and what is left is a closed tube with end disks",
             "narrower than itself, whose inflation has the Haughton-Ogden pressure maximum of a",
             "closed tube (docs/verification.md)"
             + (f", here at `p = {maxima['closed']['pressure']:.3f}`." if maxima["closed"] else "."),
             "The narrow disks also wrinkle the thin bottom until the pressure pulls it taut. Against folds, "
             + common.joined([label for key, label in (("fixed", "the fixed"), ("dead", "the dead-force"),
                                                         ("closed", "the closed")) if folds[key]["unstable"]])
             + " paths are unstable where the top band carries the pressure (the claims above)."
             if any(f["unstable"] for f in folds.values()) else
             "The narrow disks also wrinkle the thin bottom until the pressure pulls it taut.", ""]
    return "\n".join(lines)
