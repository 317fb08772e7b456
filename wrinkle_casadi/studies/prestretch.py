r"""Pre-stretch: how the axial pre-stretch ``delta`` moves and removes the pressure maximum.

Question
--------
A tube with fixed ends is inflated by gas.  How does the axial pre-stretch ``delta``
change the equilibrium path ``p(V/Vpre)``, and where are its limit points?  Does a
thickness that varies along the tube (``M = 0.5``: half the mean thickness at the bottom,
1.5 times at the top) change the answer?

Setup
-----
The reference tube (``docs/theory.md`` section 1) (``L = 8``, Mooney-Rivlin ``alpha = 0.1``, fixed
ends, relaxed pre-stretch) with uniform thickness and with ``M = 0.5``, pre-stretched by
``delta`` in {1, 1.2, 1.5, 2, 2.5} (the paths drawn) and, to resolve the limit pressure
as a function of ``delta``, also by 1.1, 1.4, 1.6 and 1.7.

Each path is traced under *pressure* control by arclength continuation from the
pre-stretched state (``p = 0``, ``V/Vpre = 1``) until ``V/Vpre >= 25``.  Arclength
continuation passes the pressure maximum (where ``dp/dV = 0``) and the path then runs on
with ``p`` falling; the maximum and a later minimum are located as limit points of the
load (the package drives the load rate along the chord to zero with a bracketed root
search, ``docs/theory.md`` section 12.7).  Pressure control, rather than
volume control, is used because it locates the limit points directly and because its
stability count (negative eigenvalues of the Hessian: 0 before the maximum, 1 after) is
the one of a gas-inflated experiment with a pressure supply.  Every point is checked
against the wave numbers ``n = 1..64`` too (folds; ``docs/theory.md`` section 13.5).

Numerical choices
-----------------
* Bound ``V/Vpre = 25``: the maximum of the ``M = 0.5`` tube at ``delta = 1.5`` and the
  minimum of the uniform tube at ``delta = 1`` both lie at large volumes, and a much
  smaller bound would miss the first and cut the path near the second
  (``docs/studies.md`` gives where the maxima lie).  Not far beyond the bound the
  ``M = 0.5`` paths enter the propagating-bulge plateau and show small mesh-dependent
  wiggles (extra maxima and minima close together in ``p``, more of them on coarser
  meshes); below the bound there are none.
* 61 nodes by default (18 paths, each with its limit points and band events located;
  ``docs/studies.md`` gives the run's time): the limit pressures change little from 61 to
  81 nodes, while the coarser meshes of 41 and 21 nodes move them more.
* "No maximum" means none up to the bound ``V/Vpre = 25``; the claim says so.
"""

from __future__ import annotations

import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common
from wrinkle_casadi.studies.common import follow

NAME = "prestretch"
QUESTION = "How does the axial pre-stretch move (and remove) the pressure maximum of a gas-inflated tube?"

SHOWN = (1.0, 1.2, 1.5, 2.0, 2.5)
SCAN = (1.0, 1.1, 1.2, 1.4, 1.5, 1.6, 1.7, 2.0, 2.5)
THICKNESSES = (("uniform", 1.0), ("M = 0.5", 0.5))
BOUND = 25.0
FLAT = 0.05  # a pressure below which the start of a path counts as flat


def _case(m: float, delta: float, nodes: int) -> w.Case:
    thickness = w.UniformThickness() if m == 1.0 else w.LinearThickness(m)
    return w.Case(aspect=8.0, delta=delta, thickness=thickness, nodes=nodes)


def _key(m: float, delta: float) -> str:
    return f"M{m:g}_delta{delta:g}"


def main(argv=None) -> dict:
    """Trace pressure paths over the pre-stretch scan for a uniform and a tapered tube; locate their limit points.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir`` and ``--nodes`` (:func:`~wrinkle_casadi.studies.common.parse`); ``None``
        reads ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``prestretch.json``.
    """
    args = common.parse(NAME, QUESTION, argv, nodes=61)
    began = time.perf_counter()
    branches, rows = {}, []
    for label, m in THICKNESSES:
        for delta in SCAN:
            membrane = w.Membrane(_case(m, delta, args.nodes))
            branch = follow(membrane, "pressure", max_volume_ratio=BOUND, max_steps=400, modes=w.DEFAULT_MODES)
            branches[(m, delta)] = branch
            for lp in branch.limit_points:
                rows.append((m, delta, lp["kind"], lp["pressure"], lp["volume_ratio"]))
    seconds = time.perf_counter() - began

    # ------------------------------------------------------------------ numbers
    def first(m: float, delta: float, kind: str) -> dict | None:
        found = [lp for lp in branches[(m, delta)].limit_points if lp["kind"] == kind]
        return found[0] if found else None

    table = {}
    for label, m in THICKNESSES:
        entries = []
        for delta in SCAN:
            top, bottom = first(m, delta, "maximum"), first(m, delta, "minimum")
            entries.append({"delta": delta,
                            "p_max": None if top is None else top["pressure"],
                            "V_at_max": None if top is None else top["volume_ratio"],
                            "p_min": None if bottom is None else bottom["pressure"],
                            "V_at_min": None if bottom is None else bottom["volume_ratio"],
                            "termination": branches[(m, delta)].termination,
                            "V_end": float(branches[(m, delta)].volume_ratio[-1])})
        table[label] = entries

    def pmax(m: float, delta: float) -> float | None:
        top = first(m, delta, "maximum")
        return None if top is None else top["pressure"]

    def fmt(value: float | None) -> str:
        return "none" if value is None else f"{value:.4f}"

    def last_with_max(m: float) -> float | None:
        having = [d for d in SCAN if pmax(m, d) is not None]
        return max(having) if having else None

    def first_without_max(m: float) -> float | None:
        top = last_with_max(m)
        later = [d for d in SCAN if top is not None and d > top and pmax(m, d) is None]
        return min(later) if later else None

    claims = {}
    for label, m in THICKNESSES:
        shown = ", ".join(f"{fmt(pmax(m, d))} (delta {d:g})" for d in SHOWN)
        claims[f"limit_pressure_{'uniform' if m == 1 else 'M0.5'}"] = (
            f"{label}, fixed ends: the pressure maximum is {shown}; 'none' means no maximum up to V/Vpre = {BOUND:g}.")
    for label, m in THICKNESSES:
        hi, lo = last_with_max(m), first_without_max(m)
        top = first(m, hi, "maximum") if hi is not None else None
        if hi is not None and lo is not None:
            text = (f"{label}: the largest pre-stretch of the scan with a pressure maximum is delta = {hi:g} "
                    f"(p = {top['pressure']:.4f} at V/Vpre = {top['volume_ratio']:.2f}); from delta = {lo:g} on "
                    f"p rises monotonically up to V/Vpre = {BOUND:g}")
            bottom = first(m, hi, "minimum")
            if bottom is not None and bottom["volume_ratio"] < 0.8 * BOUND:
                text += (f"; at delta = {hi:g} the following minimum (p = {bottom['pressure']:.4f} at V/Vpre = "
                         f"{bottom['volume_ratio']:.2f}) is only {top['pressure'] - bottom['pressure']:.1e} below the "
                         f"maximum: the two merge (a cusp) between delta = {hi:g} and {lo:g}")
            else:
                text += (f"; the maximum has moved out of the range (it lay at V/Vpre = {top['volume_ratio']:.2f} for "
                         f"delta = {hi:g})")
            claims[f"maximum_gone_{'uniform' if m == 1 else 'M0.5'}"] = text + "."
    v1 = [first(m, 1.0, "maximum") for _, m in THICKNESSES]
    if None not in v1:
        claims["thin_bottom_lowers_limit"] = (
            f"At delta = 1 the M = 0.5 tube (thinnest, h = 0.5, at the bottom) reaches its maximum at "
            f"p = {v1[1]['pressure']:.4f}, {100 * (1 - v1[1]['pressure'] / v1[0]['pressure']):.0f}% below the uniform "
            f"tube's {v1[0]['pressure']:.4f}, and at a smaller volume (V/Vpre = {v1[1]['volume_ratio']:.2f} against "
            f"{v1[0]['volume_ratio']:.2f}).")
    moving = [(d, first(0.5, d, "maximum")) for d in SCAN if first(0.5, d, "maximum") is not None]
    if len(moving) >= 2:
        claims["maximum_moves_out"] = (
            "With pre-stretch the maximum moves to larger volumes: M = 0.5 at V/Vpre = "
            + ", ".join(f"{lp['volume_ratio']:.2f} (delta {d:g})" for d, lp in moving) + ".")

    for label, m in THICKNESSES:
        paths = "; ".join(f"delta {d:g} {common.fold_summary(branches[(m, d)])}" for d in SHOWN)
        claims[f"folds_{'uniform' if m == 1 else 'M0.5'}"] = f"{label}, checked against n = 1..{w.DEFAULT_MODES}: {paths}."

    folds = {label: [{"delta": d, **common.fold_numbers(branches[(m, d)])} for d in SHOWN] for label, m in THICKNESSES}
    flat = []  # where the M = 0.5 paths leave the flat start (p = FLAT)
    for d in SHOWN:
        branch = branches[(0.5, d)]
        p, v = np.asarray(branch.pressure), np.asarray(branch.volume_ratio)
        k = int(np.argmax(p >= FLAT))
        flat.append({"delta": d, "volume_ratio": float(np.interp(FLAT, p[: k + 1], v[: k + 1])) if k else 1.0})
    summary = {"name": NAME, "question": QUESTION, "nodes": args.nodes, "bound_volume_ratio": BOUND,
               "seconds": seconds, "paths": len(branches), "shown": SHOWN, "scan": SCAN, "limit_points": table,
               "folds": folds, "flat_pressure": FLAT, "flat_start": flat, "claims": claims}

    # ------------------------------------------------------------------ data
    arrays = {}
    for (m, delta), branch in branches.items():
        for name in ("pressure", "volume_ratio", "negative_eigenvalues", "max_radius"):
            arrays[f"{_key(m, delta)}.{name}"] = branch.arrays[name]
    np.savez(os.path.join(args.outdir, NAME + "_paths.npz"), **arrays)
    common.write_csv(os.path.join(args.outdir, NAME + "_limit_points.csv"),
                     ("M", "delta", "kind", "pressure", "volume_ratio"), rows)
    common.write_json(os.path.join(args.outdir, NAME + ".json"), summary)

    # ------------------------------------------------------------------ figures
    import matplotlib

    colours = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, len(SHOWN)))
    fig, axes = common.figure(1, 2, figsize=(11, 4.6), sharey=True)
    for ax, (label, m) in zip(axes, THICKNESSES):
        for colour, delta in zip(colours, SHOWN):
            branch = branches[(m, delta)]
            v, p, neg = branch.volume_ratio, branch.pressure, branch.negative_eigenvalues
            critical = branch.arrays["critical_wave_number"]
            # the located limit points join the path (V grows along these paths), ending the stable part;
            # a limit point is unstable to folds when both its neighbours are
            for lp in branch.limit_points:
                k = int(np.searchsorted(v, lp["volume_ratio"]))
                v, p = np.insert(v, k, lp["volume_ratio"]), np.insert(p, k, lp["pressure"])
                fold = int(min(critical[max(k - 1, 0)], critical[min(k, critical.size - 1)]))
                neg, critical = np.insert(neg, k, -1), np.insert(critical, k, fold)
            verdict = common.verdicts(neg, critical)
            # by the verdict of n = 0..64 under pressure control; dots: computed points
            common.draw_verdicts(ax, v, p, verdict, colour, fr"$\delta$ = {delta:g}", lw=1.6, marker=".", ms=3)
            for lp in branch.limit_points:
                marker = "^" if lp["kind"] == "maximum" else "v"
                ax.plot(lp["volume_ratio"], lp["pressure"], marker, color="k", mfc=colour, ms=8, zorder=5)
        ax.plot([], [], "k^", mfc="w", label="pressure maximum")
        ax.plot([], [], "kv", mfc="w", label="pressure minimum")
        common.label_verdicts(ax, w.DEFAULT_MODES)
        ax.set_xscale("log")
        ax.set_xlim(1, BOUND)
        ax.set_xticks([1, 2, 3, 5, 10, 20])
        ax.set_xticklabels(["1", "2", "3", "5", "10", "20"])
        ax.set_xlabel(r"volume ratio $V/V_{pre}$")
        ax.set_title(f"{label}" + (r" ($h = 0.5 \ldots 1.5$, thinnest at the bottom)" if m != 1 else r" ($h = 1$)"),
                     fontsize=10)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel(r"gas pressure $p\,A_0/(C_1 H_0)$")
    axes[0].legend(fontsize=8, loc="lower right")  # the uniform tube's paths leave that corner free
    fig.suptitle(r"Gas inflation with fixed ends, $L = 8$, $\alpha = 0.1$: equilibrium paths for five pre-stretches",
                 fontsize=10)
    common.save_figure(fig, os.path.join(args.outdir, NAME + "_paths.png"))

    fig, (ax, bx) = common.figure(1, 2, figsize=(11, 4.3))
    styles = {1.0: ("tab:blue", "o"), 0.5: ("tab:red", "s")}
    for label, m in THICKNESSES:
        colour, marker = styles[m]
        deltas = np.array(SCAN)
        tops = [first(m, d, "maximum") for d in SCAN]
        bottoms = [first(m, d, "minimum") for d in SCAN]
        pm = np.array([np.nan if t is None else t["pressure"] for t in tops])
        vm = np.array([np.nan if t is None else t["volume_ratio"] for t in tops])
        pn = np.array([np.nan if b is None else b["pressure"] for b in bottoms])
        vn = np.array([np.nan if b is None else b["volume_ratio"] for b in bottoms])
        ax.plot(deltas, pm, "-", marker=marker, color=colour, label=f"{label}: maximum")
        ax.plot(deltas, pn, "--", marker=marker, mfc="none", color=colour, label=f"{label}: minimum")
        bx.plot(deltas, vm, "-", marker=marker, color=colour, label=f"{label}: maximum")
        bx.plot(deltas, vn, "--", marker=marker, mfc="none", color=colour, label=f"{label}: minimum")
        none = deltas[np.isnan(pm)]
        if none.size:
            ax.plot(none, np.full(none.size, 1.10 if m == 0.5 else 1.04), "x", color=colour, ms=8, mew=1.8,
                    label=f"{label}: no maximum up to $V/V_{{pre}}$ = {BOUND:g}")
    for axis in (ax, bx):
        axis.set_xlim(0.95, 2.55)
        axis.set_xlabel(r"axial pre-stretch $\delta = L_f/L_0$")
        axis.grid(alpha=0.3)
    ax.set_ylim(1.0, 2.05)
    ax.set_ylabel(r"limit pressure $p\,A_0/(C_1 H_0)$")
    ax.set_title("pressure at the limit points", fontsize=10)
    ax.legend(fontsize=7.5, loc="upper right")
    bx.axhline(BOUND, color="0.5", lw=0.8)
    bx.text(0.98, BOUND, f"bound of the paths, $V/V_{{pre}}$ = {BOUND:g}", transform=bx.get_yaxis_transform(),
            ha="right", va="bottom", fontsize=8, color="0.4")
    bx.set_ylim(0, BOUND * 1.08)
    bx.set_ylabel(r"volume ratio at the limit point $V/V_{pre}$")
    bx.set_title("where the limit points lie", fontsize=10)
    bx.legend(fontsize=7.5, loc="center right")
    fig.suptitle(r"Limit points of gas inflation against pre-stretch (fixed ends, $L = 8$, $\alpha = 0.1$, "
                 f"{args.nodes} nodes)", fontsize=10)
    common.save_figure(fig, os.path.join(args.outdir, NAME + "_limit.png"))
    return summary


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``prestretch.json``).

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
    bound, nodes, modes = result["bound_volume_ratio"], result["nodes"], result["folds"]["uniform"][0]["modes"]
    table = {label: {e["delta"]: e for e in entries} for label, entries in result["limit_points"].items()}
    uni, thin = table["uniform"], table["M = 0.5"]
    shown, scan = list(result["shown"]), list(result["scan"])

    def pm(entries, d):
        return "none" if entries[d]["p_max"] is None else f"{entries[d]['p_max']:.4f}"

    def having(entries):
        return [d for d in scan if entries[d]["p_max"] is not None]

    def gone_after(entries):
        hi = max(having(entries), default=None)
        later = [d for d in scan if hi is not None and d > hi and entries[d]["p_max"] is None]
        return hi, (min(later) if later else None)

    def listing(entries):
        with_max = [f"{pm(entries, d)} (`delta` = {d:g})" for d in shown if entries[d]["p_max"] is not None]
        without = [f"{d:g}" for d in shown if entries[d]["p_max"] is None]
        text = ", ".join(with_max)
        if without:
            text += f", none for {common.joined(without)}"
        return text

    lines = ["## Pre-stretch: the pressure maximum moves out and disappears", ""]
    lines += [
        "**Question.** How does the axial pre-stretch `delta` change the gas-inflation path",
        "`p(V/Vpre)` of a tube with fixed ends, and where are its limit points? Does the",
        "non-uniform thickness `M = 0.5` change the answer?", "",
        "**Setup.** `L = 8`, `alpha = 0.1`, fixed ends, relaxed pre-stretch; uniform thickness and",
        "`M = 0.5` (`h = 0.5` at the bottom, 1.5 at the top). Pressure-controlled arclength paths",
        f"from the pre-stretched state up to `V/Vpre = {bound:g}`, for `delta` in "
        f"{{{', '.join(f'{d:g}' for d in shown)}}} (drawn) and also "
        f"{', '.join(f'{d:g}' for d in scan if d not in shown)} (for the limit curve): {result['paths']} paths on "
        f"{nodes} nodes.",
        "Pressure control finds the limit points directly (located by a bracketed root search on the",
        "load rate, `docs/theory.md` section 12.7) and its stability count is that of a",
        "pressure-supplied experiment. The module docstring gives the reasons for the bound and the mesh.",
        common.run_line(result, NAME), "",
        common.image(figures, "prestretch_paths.png", "Equilibrium paths for five pre-stretches"), "",
        "*Gas pressure against the volume ratio (log scale) for five pre-stretches, each point",
        f"checked axisymmetrically (`n = 0`) and against the wave numbers `n = 1..{modes}`; solid: stable, dashed:",
        f"axisymmetrically stable but unstable to folds with some `n = 1..{modes}`, dotted: axisymmetrically",
        "unstable under pressure control; triangles: the located pressure maxima and minima; dots: the",
        "computed path points.*", "",
        common.image(figures, "prestretch_limit.png", "Limit pressure against pre-stretch"), "",
        "*Left: pressure at the maximum (filled) and at the following minimum (open); crosses: no",
        f"maximum up to `V/Vpre = {bound:g}`. Right: where they lie.*", "",
        f"**Claims ({nodes} nodes).**", ""]
    falls = all(a > b for a, b in zip([uni[d]["p_max"] for d in having(uni)], [uni[d]["p_max"] for d in having(uni)][1:]))
    lines += [
        f"- *Limit pressure {'falls' if falls else 'changes'} with pre-stretch.* Uniform: `p_max` = {listing(uni)}.",
        f"  `M = 0.5`: {listing(thin)} (\"none\": no maximum up to `V/Vpre = {bound:g}`)."]
    hi, lo = gone_after(uni)
    if hi is not None and lo is not None:
        top = uni[hi]
        if top["p_min"] is not None:
            gap = top["p_max"] - top["p_min"]
            lines += [
                "- *The uniform tube's maximum ends in a cusp.* The largest pre-stretch of the scan with a",
                f"  maximum is `delta = {hi:g}` (`p = {top['p_max']:.4f}` at `V/Vpre = {top['V_at_max']:.2f}`); the "
                f"following minimum",
                f"  (`p = {top['p_min']:.4f}` at {top['V_at_min']:.2f}) is only `{gap:.1e}` below it, and from "
                f"`delta = {lo:g}` on `p` rises",
                f"  monotonically: maximum and minimum merge between `delta = {hi:g}` and {lo:g}."]
        else:
            lines += [f"- *The uniform tube's maximum leaves the range.* The largest pre-stretch of the scan with a "
                      f"maximum is `delta = {hi:g}` (`V/Vpre = {top['V_at_max']:.2f}`); from `delta = {lo:g}` on there "
                      f"is none up to {bound:g}."]
    thi, tlo = gone_after(thin)
    runs_away = False
    moving = [f"{thin[d]['V_at_max']:.2f} ({d:g})" for d in having(thin)]
    if thi is not None:
        last = thin[thi]
        runs_away = last["p_min"] is None and last["V_at_max"] > 0.5 * bound
        head = ("*The `M = 0.5` maximum runs away to large volumes* rather than merging in the range:"
                if runs_away else "*The `M = 0.5` maximum moves with pre-stretch:*")
        tail = f"; none up to {bound:g} from `delta = {tlo:g}` on." if tlo is not None else "."
        lines += [f"- {head}", f"  `V/Vpre` at the maximum = {', '.join(moving)}{tail}"]
    if uni[1.0]["p_max"] is not None and thin[1.0]["p_max"] is not None:
        drop = 100 * (1 - thin[1.0]["p_max"] / uni[1.0]["p_max"])
        lines += [
            f"- *The thin bottom gives way {'earlier' if drop > 0 else 'later'}.* At `delta = 1` the `M = 0.5` tube "
            f"reaches its",
            f"  maximum at `p = {thin[1.0]['p_max']:.4f}`, {abs(drop):.0f}% {'below' if drop > 0 else 'above'} the "
            f"uniform tube's {uni[1.0]['p_max']:.4f}, and at a",
            f"  {'smaller' if thin[1.0]['V_at_max'] < uni[1.0]['V_at_max'] else 'larger'} volume (`V/Vpre` = "
            f"{thin[1.0]['V_at_max']:.2f} against {uni[1.0]['V_at_max']:.2f})."]
    fu = {f["delta"]: f for f in result["folds"]["uniform"]}
    ft = {f["delta"]: f for f in result["folds"]["M = 0.5"]}
    wrinkled = [d for d in shown if d > 1.0]
    share = sum(ft[d]["unstable"] for d in shown) / max(1, sum(ft[d]["points"] for d in shown))
    uni_unstable = [d for d in shown if fu[d]["unstable"]]
    uni_text = ("The uniform tube is stable to folds at every point" if not uni_unstable else
                "The uniform tube is stable to folds except at " + common.joined(
                    [f"`delta = {d:g}`: {common.folds_text(fu[d])}" for d in uni_unstable]))
    lines += [
        f"- *The wrinkled `M = 0.5` paths are unstable to folds {'almost throughout' if share > 0.6 else 'in part'}.* "
        f"Checked against",
        f"  `n = 1..{modes}` (`folds_M0.5`): " + "; ".join(
            f"`delta = {d:g}`: {common.folds_text(ft[d])}" for d in sorted(wrinkled, reverse=True))
        + f"; and without pre-stretch (`delta = 1`), {common.folds_text(ft[1.0])}.",
        f"  {uni_text} (`folds_uniform`).", ""]
    flat = [f for f in result["flat_start"] if f["delta"] > 1.0]
    flat_v = ", ".join(f"{f['volume_ratio']:.2f}" for f in flat)
    flat_d = ", ".join(f"{f['delta']:g}" for f in flat)
    lines += [
        "**Physics.** Axial pre-stretch stiffens the hoop response at large inflation: the",
        "pressure maximum (the onset of the bulging instability under pressure control) is lower,",
        "shallower and comes later" + (f", and between `delta = {hi:g}` and {lo:g} (uniform, Mooney-Rivlin `alpha = 0.1`, "
                                       "fixed ends) the maximum and the later minimum annihilate, so the "
                                       "pressure-controlled inflation stays axisymmetrically stable."
                                       if hi is not None and lo is not None and uni[hi]["p_min"] is not None else "."),
        "With the thickness varying, the thin bottom section controls the instability: the limit pressure is set by",
        (f"`h = 0.5` there, about {drop:.0f}% lower, " if uni[1.0]["p_max"] and thin[1.0]["p_max"] else "`h = 0.5` there, ")
        + ("and with pre-stretch the maximum drifts to ever larger volumes instead of disappearing within the range."
           if thi is not None and runs_away else "and pre-stretch moves the maximum to larger volumes."),
        f"The pre-stretched `M = 0.5` paths also start flat (`p < {result['flat_pressure']:g}` up to `V/Vpre` = "
        f"{flat_v} for `delta` = {flat_d};",
        "at `delta = 1`, with no pre-stretch and no wrinkles, `p` rises at once): the hoop-wrinkled pre-stretched",
        "tube first unfolds towards its natural width, which costs almost no pressure (see the medium study).",
        "Stability against folds (docs/theory.md section 13.5) changes the verdict on the wrinkled",
        "paths: where the hoop-wrinkled band carries the gas pressure, the relaxed state is not a",
        "minimiser against folds of some finite wave number, so the solid (stable) parts of the",
        "`M = 0.5` paths are short; the `modes` study below follows this in detail.", ""]
    return "\n".join(lines)
