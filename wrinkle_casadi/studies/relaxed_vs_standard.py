r"""Relaxed against standard energy: compressive hoop stress where the tension field wrinkles.

Question
--------
The standard membrane energy ``W`` lets the membrane carry compressive hoop stress; the
relaxed (tension-field) energy ``W_R`` replaces that compression by wrinkles.  For the same
membrane under the same load, does the standard model's compressive region
(``sigma2 < 0``) coincide with the relaxed model's wrinkled band, and how much do the
energy and the shape differ?

Setup
-----
The reference case ``L = 8``, ``M = 0.5``, ``delta = 1.5``, ``alpha = 0.1``, fixed ends,
fluid ``rho = 0.2`` (the COMSOL water-filling model), computed twice: ``energy="relaxed"``
and ``energy="standard"``.  Both start from the same relaxed pre-stretch construction
(disks of the pre-stretched radius ``Af``, top at ``delta L = 12``); for the standard
energy that state is re-equilibrated at zero load with the same disks (``docs/theory.md``
section 8), and it is not straight: the hoop-compressed thick part bulges out.

The load is the **fluid level** ``z_w`` (the same absolute load for both models), at
``z_w = 6`` (half the height) for the detailed comparison and at ``z_w = 0, 0.5, ..., 9``
(``LEVELS``) for the trend.  A volume ratio would not be the same load: the standard
model's pre-stretched volume is larger than the relaxed one (``docs/studies.md`` gives
both).

Measures
--------
* ``R``: the relaxed model's wrinkled intervals (``Result.wrinkled``).
* ``S``: where the standard model's hoop stress ``sigma2`` is negative, from its element
  values with the zero crossing placed by linear interpolation between element midpoints
  (independent of the package's state classification).
* overlap: ``|R & S| / |R|`` (how much of the band the standard model sees as
  compressed), ``|R & S| / |S|`` (how much of the compression lies inside the band) and the
  Jaccard index ``|R & S| / |R | S|``.
* energy: the strain energy ``U`` and the total potential ``Pi = U - Pi_load``; since
  ``W_R <= W`` and each equilibrium minimises its own potential, ``Pi_R <= Pi_S``.
* shape: ``max |r_R - r_S|`` at equal ``Z`` and the enclosed and fluid volumes.

Numerical choices
-----------------
81 nodes (the band start at ``z_w = 6`` changes little from 41 nodes); each equilibrium
by Newton load stepping in the level from the pre-stretched state; levels stop at 9,
below the level maximum of the relaxed path, which load stepping in the level cannot
pass (``docs/theory.md`` section 11.1).
"""

from __future__ import annotations

import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common
from wrinkle_casadi.studies.common import draw_meridian, reference_case

NAME = "relaxed_vs_standard"
QUESTION = "Does the standard model's compressive hoop stress sit where the relaxed model wrinkles, and what differs?"

LEVEL = 6.0
LEVELS = tuple(np.round(np.arange(0.0, 9.01, 0.5), 10))
STANDARD_COLOUR = "tab:blue"
COMPRESSION_COLOUR = "tab:orange"


def negative_intervals(z_mid: np.ndarray, values: np.ndarray, length: float) -> list[tuple[float, float]]:
    """Intervals (in ``Z/L``) where the element values are negative; crossings interpolated.

    Parameters
    ----------
    z_mid : numpy.ndarray
        The element midpoints ``Z``.
    values : numpy.ndarray
        One value an element (``sigma2``).
    length : float
        ``L``.

    Returns
    -------
    list of (float, float)
        The intervals, bottom to top; an end lies where the values, interpolated linearly
        between midpoints, vanish (or at the membrane's end).

    Examples
    --------
    >>> found = negative_intervals(np.array([0.5, 1.5, 2.5, 3.5]), np.array([1.0, -1.0, -1.0, 1.0]), 4.0)
    >>> [(float(a), float(b)) for a, b in found]
    [(0.25, 0.75)]
    """
    s = np.asarray(z_mid) / length
    v = np.asarray(values)
    out, start = [], None
    for k in range(v.size):
        if v[k] < 0 and start is None:
            start = 0.0 if k == 0 else s[k - 1] + (s[k] - s[k - 1]) * v[k - 1] / (v[k - 1] - v[k])
        if v[k] >= 0 and start is not None:
            out.append((start, s[k - 1] + (s[k] - s[k - 1]) * v[k - 1] / (v[k - 1] - v[k])))
            start = None
    if start is not None:
        out.append((start, 1.0))
    return out


def _length(intervals) -> float:
    return float(sum(b - a for a, b in intervals))


def _intersection(a, b) -> float:
    return float(sum(max(0.0, min(a1, b1) - max(a0, b0)) for a0, a1 in a for b0, b1 in b))


def _max_in(result, inside, outside) -> float:
    """Largest element ``sigma2`` whose midpoint lies in ``inside`` but not in ``outside`` (NaN if none)."""
    s = result.elements["Z"] / result.case["aspect"]
    keep = np.zeros(s.size, bool)
    for a, b in inside:
        keep |= (s >= a) & (s <= b)
    for a, b in outside:
        keep &= ~((s >= a) & (s <= b))
    return float(np.max(result.elements["sigma2"][keep])) if keep.any() else float("nan")


def compare(relaxed, standard) -> dict:
    """Overlap of the relaxed band and the standard compression, energies and shape at one load.

    Parameters
    ----------
    relaxed, standard : Result
        The equilibria of one load with the relaxed and the standard energy.

    Returns
    -------
    dict
        The relaxed band and the standard model's compressed (``sigma2 < 0``) intervals, how
        much of each lies in the other (and their Jaccard index), the extreme hoop stresses,
        energies, potentials, the largest radius difference and where it is, volumes and
        largest radii.
    """
    length = relaxed.case["aspect"]
    band = [(x["start"], x["end"]) for x in relaxed.wrinkled]
    compressed = negative_intervals(standard.elements["Z"], standard.elements["sigma2"], length)
    both = _intersection(band, compressed)
    union = _length(band) + _length(compressed) - both
    return {
        "relaxed_band": band, "standard_compression": compressed,
        "standard_wrinkle_criterion": [(x["start"], x["end"]) for x in standard.wrinkled],
        "band_covered": both / _length(band) if band else float("nan"),
        "compression_inside_band": both / _length(compressed) if compressed else float("nan"),
        "jaccard": both / union if union > 0 else float("nan"),
        "relaxed_sigma2_min": float(np.min(relaxed.elements["sigma2"])),
        "standard_sigma2_max_in_band_outside_compression": _max_in(standard, band, compressed),
        "standard_sigma2_max": float(np.max(standard.elements["sigma2"])),
        "standard_sigma2_min": float(np.min(standard.elements["sigma2"])),
        "energy_relaxed": relaxed.energy, "energy_standard": standard.energy,
        "potential_relaxed": relaxed.solver_stats["potential"], "potential_standard": standard.solver_stats["potential"],
        "max_dr": float(np.max(np.abs(relaxed.nodes["r"] - standard.nodes["r"]))),
        "max_dr_Z_over_L": float(relaxed.nodes["Z"][np.argmax(np.abs(relaxed.nodes["r"] - standard.nodes["r"]))] / length),
        "volume_relaxed": relaxed.volume, "volume_standard": standard.volume,
        "fluid_volume_relaxed": relaxed.fluid_volume, "fluid_volume_standard": standard.fluid_volume,
        "max_radius_relaxed": relaxed.max_radius, "max_radius_standard": standard.max_radius,
    }


def main(argv=None) -> dict:
    """Solve the reference case with the relaxed and the standard energy along a fill and compare.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir`` and ``--nodes`` (:func:`~wrinkle_casadi.studies.common.parse`); ``None``
        reads ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``relaxed_vs_standard.json``.
    """
    args = common.parse(NAME, QUESTION, argv, nodes=81)
    began = time.perf_counter()
    models = {energy: w.Membrane(reference_case(args.nodes, energy=energy)) for energy in ("relaxed", "standard")}
    at = {energy: m.solve(w.Load("fluid-level", LEVEL)) for energy, m in models.items()}
    trend = []
    for level in LEVELS:
        pair = {energy: m.solve(w.Load("fluid-level", float(level))) for energy, m in models.items()}
        trend.append({"level": float(level), **compare(pair["relaxed"], pair["standard"])})
    seconds = time.perf_counter() - began
    main_cmp = compare(at["relaxed"], at["standard"])
    zero_load = {energy: m.solve(w.Load("pressure", 0.0)) for energy, m in models.items()}
    zero_cmp = compare(zero_load["relaxed"], zero_load["standard"])

    # ------------------------------------------------------------------ data
    arrays = {}
    for energy, res in at.items():
        for k in ("Z", "r", "z"):
            arrays[f"{energy}.nodes.{k}"] = res.nodes[k]
        for k in ("Z", "lambda1", "lambda2", "sigma1", "sigma2", "state"):
            arrays[f"{energy}.elements.{k}"] = res.elements[k]
    np.savez(os.path.join(args.outdir, NAME + f"_level{LEVEL:g}.npz"), **arrays)
    keys = ("level", "band_covered", "compression_inside_band", "jaccard", "energy_relaxed", "energy_standard",
            "potential_relaxed", "potential_standard", "max_dr", "volume_relaxed", "volume_standard",
            "fluid_volume_relaxed", "fluid_volume_standard")
    common.write_csv(os.path.join(args.outdir, NAME + "_levels.csv"),
                     keys + ("band_start", "compression_start"),
                     [tuple(t[k] for k in keys) + (min(a for a, _ in t["relaxed_band"]),
                                                   min(a for a, _ in t["standard_compression"]))
                      for t in trend])

    # ------------------------------------------------------------------ numbers
    c = main_cmp
    rb, sc = c["relaxed_band"], c["standard_compression"]

    def iv(intervals) -> str:
        return " + ".join(f"[{a:.3f}, {b:.3f}]" for a, b in intervals) or "none"

    gaps = [t["potential_standard"] - t["potential_relaxed"] for t in trend]
    lower = sum(g > 0 for g in gaps)
    claims = {
        "compression_inside_the_band": (
            f"At z_w = {LEVEL:g} the relaxed band is {iv(rb)} (Z/L) and the standard model's sigma2 < 0 on {iv(sc)}: "
            f"{100 * c['compression_inside_band']:.1f}% of the compression lies inside the band, which it covers to "
            f"{100 * c['band_covered']:.1f}% (Jaccard {c['jaccard']:.3f}); the standard sigma2 reaches "
            f"{c['standard_sigma2_min']:.3f}, the relaxed one stays >= {c['relaxed_sigma2_min']:.1e}."),
        "standard_is_nearly_unstressed_in_the_rest": (
            f"In the part of the band where the standard model is not compressed its hoop stress is nearly zero "
            f"(max {c['standard_sigma2_max_in_band_outside_compression']:.3f}, against a peak of "
            f"{c['standard_sigma2_max']:.3f} in the wet part): there the standard membrane bulges out to its natural width "
            f"r ~ lambda1^-1/2 instead of wrinkling; it is compressed only from Z/L = {sc[0][0]:.3f} up to the top disk, "
            f"which pulls the radius back to Af."),
        "agreement_at_zero_load": (
            f"At zero load the two coincide (band {iv(zero_cmp['relaxed_band'])}, compression "
            f"{iv(zero_cmp['standard_compression'])}, Jaccard {zero_cmp['jaccard']:.3f}); as the fluid rises the "
            f"compressed region lags the band: Jaccard {min(t['jaccard'] for t in trend):.3f}-"
            f"{max(t['jaccard'] for t in trend):.3f} over z_w = {LEVELS[0]:g}..{LEVELS[-1]:g}, compression always inside "
            f"the band (min share {100 * min(t['compression_inside_band'] for t in trend):.1f}%)."),
        "energy": (
            f"At z_w = {LEVEL:g}: total potential {c['potential_relaxed']:.4f} (relaxed) against "
            f"{c['potential_standard']:.4f} (standard), strain energy {c['energy_relaxed']:.4f} against "
            f"{c['energy_standard']:.4f}; Pi_R < Pi_S at {lower} of the {len(trend)} levels computed, "
            f"by {min(gaps):.3f} to {max(gaps):.3f}."),
        "shape": (
            f"At z_w = {LEVEL:g} the radii differ by up to {c['max_dr']:.3f} A0 (at Z/L = {c['max_dr_Z_over_L']:.3f}, in the "
            f"dry wrinkled part, where the standard membrane bulges out); enclosed volume {c['volume_standard']:.2f} "
            f"(standard) against {c['volume_relaxed']:.2f} (relaxed), "
            f"+{100 * (c['volume_standard'] / c['volume_relaxed'] - 1):.1f}%; fluid volume {c['fluid_volume_standard']:.2f} against {c['fluid_volume_relaxed']:.2f}."),
        "prestretched_volume": (
            f"Already at zero load the standard model's tube bulges (r_max = {zero_cmp['max_radius_standard']:.3f} against "
            f"Af = {zero_cmp['max_radius_relaxed']:.3f}) and encloses {zero_cmp['volume_standard']:.2f} against "
            f"{zero_cmp['volume_relaxed']:.2f}."),
    }
    summary = {"name": NAME, "question": QUESTION, "nodes": args.nodes, "seconds": seconds, "level": LEVEL,
               "at_level": main_cmp, "zero_load": zero_cmp, "levels": trend, "claims": claims}
    common.write_json(os.path.join(args.outdir, NAME + ".json"), summary)

    # ------------------------------------------------------------------ figures
    relaxed, standard = at["relaxed"], at["standard"]
    length = relaxed.case["aspect"]
    fig, axes = common.figure(1, 3, figsize=(12.5, 5.4), gridspec_kw={"width_ratios": [0.8, 1.4, 1.4]})
    ax, bx, cx = axes
    draw_meridian(ax, relaxed, side=-1)
    draw_meridian(ax, standard, side=1, colour=STANDARD_COLOUR, band_colour=COMPRESSION_COLOUR)
    ax.set_aspect("equal")
    ax.set_xlabel("$r/A_0$")
    ax.set_ylabel("height $z/A_0$")
    ax.set_title(f"relaxed (left) | standard (right)\nfluid level $z_w$ = {LEVEL:g}, to scale", fontsize=9)
    s = relaxed.elements["Z"] / length
    for lo, hi in rb:
        for axis in (bx, cx):
            axis.axvspan(lo, hi, color="tab:red", alpha=0.12, lw=0)
    for lo, hi in sc:
        bx.axvspan(lo, hi, ymax=0.04, color=COMPRESSION_COLOUR, alpha=0.8, lw=0)
    bx.axhline(0, color="k", lw=0.7)
    low = min(float(np.min(standard.elements["sigma2"])), 0.0)
    high = float(np.max(standard.elements["sigma2"]))
    bx.set_ylim(low - 0.12 * (high - low), high + 0.08 * (high - low))
    bx.plot(s, relaxed.elements["sigma2"], "-", color="k", lw=1.6, label=r"relaxed $\sigma_2$ (zero in the band)")
    bx.plot(s, standard.elements["sigma2"], "-", color=STANDARD_COLOUR, lw=1.6, label=r"standard $\sigma_2$")
    bx.set_xlim(0, 1)
    bx.set_xlabel("undeformed position $Z/L$")
    bx.set_ylabel(r"hoop Cauchy stress $\sigma_2/C_1$")
    bx.set_title("hoop stress", fontsize=10)
    bx.grid(alpha=0.3)
    from matplotlib.patches import Patch

    handles, labels = bx.get_legend_handles_labels()
    handles += [Patch(color="tab:red", alpha=0.25), Patch(color=COMPRESSION_COLOUR, alpha=0.8)]
    labels += ["relaxed: hoop-wrinkled band", r"standard: $\sigma_2 < 0$"]
    bx.legend(handles, labels, fontsize=8, loc="upper left")
    nodes_s = relaxed.nodes["Z"] / length
    cx.plot(nodes_s, relaxed.nodes["r"], "-", color="k", lw=1.6, label="relaxed $r$")
    cx.plot(nodes_s, standard.nodes["r"], "-", color=STANDARD_COLOUR, lw=1.6, label="standard $r$")
    cx.plot(s, relaxed.elements["lambda1"] ** -0.5, ":", color="k", lw=1.2,
            label=r"relaxed natural width $\lambda_1^{-1/2}$")
    cx.plot(s, standard.elements["lambda1"] ** -0.5, ":", color=STANDARD_COLOUR, lw=1.2,
            label=r"standard natural width $\lambda_1^{-1/2}$")
    level_Z = np.interp(LEVEL, relaxed.nodes["z"], nodes_s)
    cx.axvline(level_Z, color="tab:cyan", lw=1.2, ls="--", label=f"fluid surface (relaxed), $Z/L$ = {level_Z:.3f}")
    cx.set_xlim(0, 1)
    cx.set_xlabel("undeformed position $Z/L$")
    cx.set_ylabel(r"radius $r/A_0 = \lambda_2$")
    cx.set_title(f"radius: max $|r_R - r_S|$ = {c['max_dr']:.3f} $A_0$", fontsize=10)
    cx.grid(alpha=0.3)
    cx.legend(fontsize=7.5, loc="lower center")
    fig.suptitle(rf"Relaxed against standard energy, $L = 8$, $M = 0.5$, $\delta = 1.5$, $\rho = 0.2$, "
                 rf"$z_w$ = {LEVEL:g}, {args.nodes} nodes", fontsize=10)
    common.save_figure(fig, os.path.join(args.outdir, NAME + "_profile.png"))

    lv = np.array([t["level"] for t in trend])
    fig = common.blank_figure(figsize=(12, 7.4))
    grid = fig.add_gridspec(2, 6)
    ax, jx = fig.add_subplot(grid[0, :3]), fig.add_subplot(grid[0, 3:])
    px, rx, vx = (fig.add_subplot(grid[1, 2 * k : 2 * k + 2]) for k in range(3))
    ax.plot(lv, [min(a for a, _ in t["relaxed_band"]) for t in trend], "-o", ms=3, color="tab:red",
            label="relaxed: start of the wrinkled band")
    ax.plot(lv, [min(a for a, _ in t["standard_compression"]) for t in trend], "-s", ms=3, color=COMPRESSION_COLOUR,
            label=r"standard: start of $\sigma_2 < 0$")
    ax.set_ylabel(r"undeformed position $Z/L$")
    ax.set_ylim(0, 1.02)
    ax.set_title("where band and compression start (both end at $Z/L = 1$)")
    ax.legend(loc="upper left")
    jx.plot(lv, [t["jaccard"] for t in trend], "-o", ms=3, color="k")
    jx.set_ylabel(r"Jaccard index $|R \cap S|/|R \cup S|$ (-)")
    jx.set_ylim(0, 1.02)
    jx.set_title("overlap of band $R$ and compression $S$")
    px.plot(lv, [t["potential_standard"] - t["potential_relaxed"] for t in trend], "-o", ms=3, color="tab:purple")
    px.set_ylabel(r"$(\Pi_S - \Pi_R)/(C_1 H_0 A_0^2)$")
    px.set_title("total potential")
    rx.plot(lv, [t["max_dr"] for t in trend], "-s", ms=3, color="tab:green")
    rx.set_ylabel(r"$\max |r_S - r_R|/A_0$")
    rx.set_title("largest radius difference")
    vx.plot(lv, [t["volume_standard"] / t["volume_relaxed"] - 1 for t in trend], "-^", ms=3, color="tab:brown")
    vx.set_ylabel(r"$V_S/V_R - 1$ (-)")
    vx.set_title("enclosed volume")
    for axis in (ax, jx, px, rx, vx):
        axis.set_xlabel(r"fluid level $z_w/A_0$")
        axis.grid(alpha=0.3)
    for axis in (px, rx, vx):
        axis.set_ylim(bottom=0)
    fig.suptitle(rf"Relaxed ($R$) against standard ($S$) energy along the filling ($L = 8$, $M = 0.5$, "
                 rf"$\delta = 1.5$, $\rho = 0.2$, {args.nodes} nodes)")
    common.save_figure(fig, os.path.join(args.outdir, NAME + "_levels.png"))
    return summary


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``relaxed_vs_standard.json``).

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
    nodes, level, c, z, trend = result["nodes"], result["level"], result["at_level"], result["zero_load"], result["levels"]

    def iv(intervals) -> str:
        return " + ".join(common.span(x) for x in intervals) or "none"

    levels = [t["level"] for t in trend]
    gaps = [t["potential_standard"] - t["potential_relaxed"] for t in trend]
    lower = sum(g > 0 for g in gaps)
    inside = min(t["compression_inside_band"] for t in trend)
    jac = [t["jaccard"] for t in trend]
    vol = [t["volume_standard"] / t["volume_relaxed"] - 1 for t in trend]
    vpre = z["volume_standard"] / z["volume_relaxed"] - 1
    bulge = z["max_radius_standard"] / z["max_radius_relaxed"] - 1
    sc = c["standard_compression"]
    wet = "wet part" if c["standard_sigma2_max"] > c["standard_sigma2_max_in_band_outside_compression"] else "membrane"
    dry = c["max_dr_Z_over_L"] >= c["relaxed_band"][0][0] if c["relaxed_band"] else False
    vs = c["volume_standard"] / c["volume_relaxed"] - 1
    lines = ["## Relaxed against standard energy", "",
             "**Question.** For the same membrane under the same load, does the standard model's",
             "compressive hoop stress (`sigma2 < 0`) sit where the relaxed (tension-field) model",
             "wrinkles, and how much do the energy and the shape differ?", "",
             "**Setup.** The reference case (`L = 8`, `M = 0.5`, `delta = 1.5`, `alpha = 0.1`, fixed",
             f"ends, `rho = 0.2`), {nodes} nodes, with `energy=\"relaxed\"` and `energy=\"standard\"`. Both start",
             f"from the same relaxed pre-stretch construction (disks `Af = {z['max_radius_relaxed']:.3f}`), and for the",
             "standard energy that state is re-equilibrated at zero load with the same disks. The load",
             f"is the fluid level `z_w`, the same absolute load for both: `z_w = {level:g}` in detail and",
             f"`z_w = {levels[0]:g}, {levels[1]:g}, ..., {levels[-1]:g}` for the trend (a volume ratio would not be the "
             f"same load, since the standard model's `Vpre` is {100 * vpre:.0f}% larger). `R` is the relaxed band",
             "(`Result.wrinkled`); `S` is where the standard element `sigma2 < 0`, the zero crossing",
             "interpolated between element midpoints, independently of the package's state table.",
             "Overlap: `|R & S|/|S|`, `|R & S|/|R|` and the Jaccard index `|R & S|/|R | S|`.",
             common.run_line(result, NAME), "",
             common.image(figures, "relaxed_vs_standard_profile.png", f"Stress and shape at z_w = {level:g}"), "",
             "*Left: relaxed (left half, hoop-wrinkled part red) and standard (right half, compressed",
             "part orange) meridians, to scale. Middle: hoop Cauchy stress; shaded: the relaxed band;",
             "orange bar: the standard model's `sigma2 < 0`. Right: radii and natural widths",
             "`lambda1^-1/2`.*", "",
             common.image(figures, "relaxed_vs_standard_levels.png", "Trend with the fluid level"), "",
             "*Top: start of the relaxed band and of the standard compression, and their Jaccard",
             "overlap, against the level. Bottom: the difference in total potential, the largest",
             "radius difference and the relative difference in enclosed volume.*", "",
             f"**Claims ({nodes} nodes).**", "",
             f"- *The compression lies {'inside' if c['compression_inside_band'] > 0.999 else 'mostly inside'} the "
             f"band, but covers only part of it.* At `z_w = {level:g}` the",
             f"  relaxed band is {iv(c['relaxed_band'])} and the standard `sigma2 < 0` on {iv(sc)}: "
             f"{100 * c['compression_inside_band']:.0f}% of the",
             f"  compression lies in the band, which it covers to {100 * c['band_covered']:.1f}% (Jaccard "
             f"{c['jaccard']:.3f}). The standard",
             f"  `sigma2` reaches {c['standard_sigma2_min']:.3f} at its minimum (a mesh-dependent peak); the relaxed "
             f"one is `>= {c['relaxed_sigma2_min']:.2g}` everywhere.",
             "- *In the rest of the band the standard membrane is nearly unstressed in the hoop",
             f"  direction* (`sigma2 <= {c['standard_sigma2_max_in_band_outside_compression']:.3f}`, against a peak of "
             f"{c['standard_sigma2_max']:.3f} in the {wet}): it bulges out",
             "  to its natural width `r ~ lambda1^-1/2` instead of wrinkling, and is compressed only",
             f"  from `Z/L = {sc[0][0]:.3f}` up to the top disk, which pulls the radius back to `Af`." if sc else
             "  to its natural width `r ~ lambda1^-1/2` instead of wrinkling.",
             f"- *{'Exact agreement' if z['jaccard'] > 0.999 else 'Agreement'} at zero load, lagging with the fluid.* "
             f"At zero load the band is {iv(z['relaxed_band'])} and the compression {iv(z['standard_compression'])}",
             f"  (Jaccard {z['jaccard']:.3f}); over `z_w = {levels[0]:g}..{levels[-1]:g}` the Jaccard index falls to "
             f"{min(jac):.3f}, and the",
             f"  share of the compression inside the band is at least {100 * inside:.1f}%.",
             f"- *Energy.* At `z_w = {level:g}` the total potential is {c['potential_relaxed']:.4f} (relaxed) against",
             f"  {c['potential_standard']:.4f} (standard), the strain energy {c['energy_relaxed']:.4f} against "
             f"{c['energy_standard']:.4f}; `Pi_R < Pi_S` at {lower} of the {len(trend)} levels,",
             f"  by {min(gaps):.3f} to {max(gaps):.3f} (`W_R <= W`, and each equilibrium minimises its own potential).",
             f"- *Shape.* At `z_w = {level:g}` the radii differ by up to `{c['max_dr']:.3f} A0` (at `Z/L = "
             f"{c['max_dr_Z_over_L']:.3f}`{', in the dry band' if dry else ''});",
             f"  the standard tube encloses {c['volume_standard']:.2f} against {c['volume_relaxed']:.2f} "
             f"({100 * vs:+.1f}%), holding the fluid volume",
             f"  {c['fluid_volume_standard']:.2f} against {c['fluid_volume_relaxed']:.2f}. Already at zero load it "
             f"bulges (`r_max = {z['max_radius_standard']:.3f}` against `Af = {z['max_radius_relaxed']:.3f}`) and",
             f"  encloses {z['volume_standard']:.2f} against {z['volume_relaxed']:.2f}.", "",
             "**Physics.** The two models agree where the membrane is tense (the wet lower part: same",
             "radius, same hoop stress) and differ where the relaxed one wrinkles. The standard",
             "membrane cannot wrinkle, so a hoop-compressed part finds another way out: with no",
             "bending stiffness and no pressure on it, it moves radially outwards until the hoop",
             "stress vanishes, `r ~ lambda1^-1/2`, which is a nearly stress-free but strongly bulged",
             f"shape ({100 * bulge:+.0f}% radius at zero load, {100 * vpre:+.0f}% volume). Only where a disk imposes a "
             "smaller radius",
             "does compression remain, so the standard compression is a subset of the tension-field band,",
             "near the constraint, and the standard model overestimates the enclosed volume and the",
             "energy; the difference shrinks as the fluid tenses the membrane (`V_S/V_R - 1` from",
             f"{vol[0]:.2f} at `z_w = {levels[0]:g}` to {vol[-1]:.3f} at {levels[-1]:g}). Here the compressive region "
             "of the standard solution is",
             "thus a lower bound for where the membrane wrinkles, and its shape in the rest of the band",
             "is not physical.", ""]
    return "\n".join(lines)
