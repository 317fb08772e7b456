r"""Modes: where the relaxed states lose stability against non-axisymmetric wave numbers.

Question
--------
The relaxed energy averages over fine wrinkles, and a state whose wrinkled part carries
pressure can still be unstable against folds with ``n`` waves around the circumference
(Patil, Nordmark and Eriksson, J. Mech. Phys. Solids 2016).  Along gas and fluid filling,
for thick-top, uniform and thick-bottom tubes and several pre-stretches, where is each
state unstable, at which wave numbers, and does that follow where the band carries
pressure?  And for the standard energy?

Setup
-----
``L = 8``, ``alpha = 0.1``, fixed ends, ``rho = 0.2``; ``M`` in {0.5, 1, 1.5}, ``delta`` in
{1.2, 1.5, 2}, both pre-stretch modes (``relaxed`` and ``standard``); for each a gas path
with the volume prescribed (``V/Vpre`` from 1 to 3) and a fluid path with the fluid
volume prescribed (``Vf/Vpre`` from 0 to 3), every point checked against ``n = 1..64``
(``follow(..., modes=64)``); and the standard energy for ``M = 0.5``, ``delta = 1.5``.
A band *carries pressure* at a point when some hoop-wrinkled element lies below the
fluid surface (fluid) or when any does (gas: the pressure acts everywhere).

Numerical choices
-----------------
* 81 nodes, as in the other path studies; the critical wave numbers on
  ``docs/studies.md`` are those of the run's mesh.
* ``n = 64`` (``MODES``, the package's ``DEFAULT_MODES``): checking it is cheap (one banded
  factorisation per ``n``) and catches the local instability of a gas-carrying band in
  the reference geometry (``docs/theory.md`` section 13.5).
* A point is unstable when ``K_n`` is not positive definite for some ``n <= 64``; the
  changes between stable and unstable are located by bisection along the path.
"""

from __future__ import annotations

import itertools
import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common
from wrinkle_casadi.studies.common import follow

NAME = "modes"
QUESTION = ("Where do relaxed-energy states lose stability against non-axisymmetric wave numbers, and does that "
            "follow where the wrinkled band carries pressure?")

MS = (0.5, 1.0, 1.5)
DELTAS = (1.2, 1.5, 2.0)
PRESTRETCHES = ("relaxed", "standard")
MODES = 64
V_END = 3.0


def _case(m: float, delta: float, prestretch: str, nodes: int, energy: str = "relaxed") -> w.Case:
    thickness = w.UniformThickness() if m == 1.0 else w.LinearThickness(m)
    return w.Case(aspect=8.0, delta=delta, thickness=thickness, fluid_density=0.2, nodes=nodes,
                  prestretch=prestretch, energy=energy)


def _pressurised(branch: w.Branch, k: int, fluid: bool) -> bool:
    """Whether a hoop-wrinkled element of point ``k`` carries pressure."""
    bands = [b for b in branch.wrinkled[k] if b["kind"] == "hoop"]
    if not bands:
        return False
    if not fluid:
        return True
    z = branch.arrays["z"][k]
    s = np.linspace(0.0, 1.0, z.size)
    level = float(branch.arrays["fluid_level"][k])
    return any(np.interp(b["start"], s, z) < level for b in bands)


def _summary(branch: w.Branch, ratio: np.ndarray, fluid: bool) -> dict:
    critical = branch.arrays["critical_wave_number"]
    unstable = critical > 0
    pressurised = np.array([_pressurised(branch, k, fluid) for k in range(len(branch))])
    events = branch.non_axisymmetric_events
    vpre = branch.prestretch_volume

    def where(event: dict) -> float:
        return float(event["load"] / vpre)

    return {
        "points": int(len(branch)), "unstable_points": int(np.sum(unstable)),
        "unstable_and_pressurised": int(np.sum(unstable & pressurised)),
        "unstable_not_pressurised": int(np.sum(unstable & ~pressurised)),
        "stable_and_pressurised": int(np.sum(~unstable & pressurised)),
        "critical_min": int(np.min(critical[unstable])) if np.any(unstable) else None,
        "critical_max": int(np.max(critical[unstable])) if np.any(unstable) else None,
        "loses_at": [where(e) for e in events if e["kind"] == "loses"],
        "regains_at": [where(e) for e in events if e["kind"] == "regains"],
        "end_ratio": float(ratio[-1]), "termination": branch.termination,
    }


def main(argv=None) -> dict:
    """Trace gas and fluid volume paths with the wave-number check for each case and summarise.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir`` and ``--nodes`` (:func:`~wrinkle_casadi.studies.common.parse`); ``None``
        reads ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``modes.json``.
    """
    args = common.parse(NAME, QUESTION, argv, nodes=81)
    began = time.perf_counter()
    cases = [(m, delta, pre, "relaxed") for m, delta, pre in itertools.product(MS, DELTAS, PRESTRETCHES)]
    cases.append((0.5, 1.5, "relaxed", "standard"))
    table, rows, curves = {}, [], {}
    for m, delta, pre, energy in cases:
        membrane = w.Membrane(_case(m, delta, pre, args.nodes, energy))
        vpre = membrane.prestretch_volume
        key = f"M{m:g}.d{delta:g}.{pre}.{energy}"
        table[key] = {}
        for medium, control in (("gas", "volume"), ("fluid", "fluid-volume")):
            branch = follow(membrane, control, to=V_END * vpre, max_steps=400, modes=MODES)
            ratio = branch.arrays["load"] / vpre
            summary = _summary(branch, ratio, medium == "fluid")
            table[key][medium] = summary
            curves[f"{key}.{medium}"] = (ratio, branch.arrays["critical_wave_number"])
            rows.append((m, delta, pre, energy, medium, summary["points"], summary["unstable_points"],
                         summary["unstable_and_pressurised"], summary["unstable_not_pressurised"],
                         summary["stable_and_pressurised"], summary["critical_min"], summary["critical_max"],
                         ";".join(f"{v:.4g}" for v in summary["loses_at"]),
                         ";".join(f"{v:.4g}" for v in summary["regains_at"])))
    seconds = time.perf_counter() - began
    common.write_csv(os.path.join(args.outdir, "modes.csv"),
                     ("M", "delta", "prestretch", "energy", "medium", "points", "unstable_points",
                      "unstable_and_pressurised", "unstable_not_pressurised", "stable_and_pressurised",
                      "critical_min", "critical_max", "loses_at", "regains_at"), rows)
    np.savez(os.path.join(args.outdir, "modes.npz"),
             **{f"{k}.ratio": v[0] for k, v in curves.items()}, **{f"{k}.critical": v[1] for k, v in curves.items()})

    # ------------------------------------------------------------------ figure
    fig, axes = common.figure(2, 3, figsize=(14, 7.5), sharey=True)
    for column, m in enumerate(MS):
        for row, medium in enumerate(("gas", "fluid")):
            ax = axes[row][column]
            for delta, colour in zip(DELTAS, ("tab:blue", "tab:orange", "tab:green")):
                for pre, style in (("relaxed", "-o"), ("standard", "--s")):
                    ratio, critical = curves[f"M{m:g}.d{delta:g}.{pre}.relaxed.{medium}"]
                    shown = np.where(critical > 0, critical, np.nan)
                    ax.plot(ratio, shown, style, color=colour, ms=3, lw=1,
                            label=f"$\\delta$ = {delta:g}, {pre} pre-stretch")
            if not any(np.any(curves[f"M{m:g}.d{d:g}.{p}.relaxed.{medium}"][1] > 0) for d in DELTAS
                       for p in PRESTRETCHES):
                ax.text(0.5, 0.15, f"stable for n = 1..{MODES}\nat every point of every path", ha="center",
                        va="center", transform=ax.transAxes, fontsize=9, color="0.35")
            ax.set_xlim(0.0 if medium == "fluid" else 1.0, V_END)
            ax.set_title(f"{medium}, M = {m:g}", fontsize=10)
            ax.set_xlabel("fluid volume $V_f/V_{pre}$" if medium == "fluid" else "volume ratio $V/V_{pre}$")
            ax.set_ylim(0, MODES + 2)
            ax.grid(alpha=0.3)
            if column == 0:
                ax.set_ylabel("critical wave number $n$ (-)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    axes[0][1].legend(handles, labels, loc="upper center")  # the uniform tube has no band and so no points
    fig.suptitle(f"Stability against folds along volume-controlled paths, checked for n = 1..{MODES}: the smallest "
                 f"unstable n at each unstable point (no point: stable)\n$L = 8$, $\\alpha = 0.1$, fixed ends, "
                 f"$\\rho = 0.2$, {args.nodes} nodes")
    common.save_figure(fig, os.path.join(args.outdir, "modes_critical.png"))

    # ------------------------------------------------------------------ claims
    gas_ref, fluid_ref = table["M0.5.d1.5.relaxed.relaxed"]["gas"], table["M0.5.d1.5.relaxed.relaxed"]["fluid"]
    standard = table["M0.5.d1.5.relaxed.standard"]["gas"]
    uniform = [table[f"M1.d{d:g}.{p}.relaxed"][med] for d in DELTAS for p in PRESTRETCHES for med in ("gas", "fluid")]
    unpressurised = sum(s["unstable_not_pressurised"] for t in table.values() for s in t.values())
    unstable_total = sum(s["unstable_points"] for t in table.values() for s in t.values())
    claims = {
        "reference_gas": (f"gas, M = 0.5, delta = 1.5: {gas_ref['unstable_points']} of {gas_ref['points']} points "
                          f"unstable for some n <= {MODES}, critical n {gas_ref['critical_min']}..{gas_ref['critical_max']},"
                          f" lost at V/Vpre {gas_ref['loses_at']} and regained at {gas_ref['regains_at']}"),
        "reference_fluid": (f"fluid, M = 0.5, delta = 1.5: {fluid_ref['unstable_points']} of {fluid_ref['points']} "
                            f"points unstable"),
        "uniform": (f"uniform tubes (M = 1): {sum(s['unstable_points'] for s in uniform)} unstable points in "
                    f"{len(uniform)} paths"),
        "pressure": (f"unstable points whose band carries no pressure: {unpressurised} of {unstable_total}"),
        "standard": (f"standard energy, gas, M = 0.5, delta = 1.5: {standard['unstable_points']} of "
                     f"{standard['points']} points unstable, critical n {standard['critical_min']}.."
                     f"{standard['critical_max']}"),
    }
    out = {"name": NAME, "question": QUESTION, "nodes": args.nodes, "modes": MODES, "seconds": seconds,
           "thicknesses": MS, "deltas": DELTAS, "prestretches": PRESTRETCHES, "volume_end": V_END, "cases": table,
           "claims": claims}
    common.write_json(os.path.join(args.outdir, "modes.json"), out)
    return out


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``modes.json``).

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
    nodes, modes, end, table = result["nodes"], result["modes"], result["volume_end"], result["cases"]
    ms, deltas, pres = result["thicknesses"], result["deltas"], result["prestretches"]

    def case(m, d, pre="relaxed", energy="relaxed"):
        return table[f"M{m:g}.d{d:g}.{pre}.{energy}"]

    def count(s):
        return f"{s['unstable_points']} of {s['points']}"

    def waves(s):
        return f"critical `n` {s['critical_min']} to {s['critical_max']}" if s["unstable_points"] else "stable"

    def lost(s, x="V/Vpre"):
        if not s["loses_at"]:
            return "never lost"
        text = f"lost at `{x}` = {s['loses_at'][0]:.3f}"
        after = [v for v in s["regains_at"] if v > s["loses_at"][0]]
        return text + (f", regained at {after[-1]:.3f}" if after else f", not regained by `{x} = {end:g}`")

    relaxed_keys = [k for k in table if k.endswith(".relaxed.relaxed")]
    standard_pre = [k for k in table if ".standard.relaxed" in k]
    ref = case(0.5, 1.5)
    others = [d for d in deltas if d != 1.5]
    gas_ref = ref["gas"]
    mirror_keys = [(f"M0.5.d{d:g}.{p}.relaxed", f"M1.5.d{d:g}.{p}.relaxed") for d in deltas for p in pres]
    mirror = all(table[a]["gas"]["unstable_points"] == table[b]["gas"]["unstable_points"]
                 and table[a]["gas"]["critical_min"] == table[b]["gas"]["critical_min"]
                 and table[a]["gas"]["critical_max"] == table[b]["gas"]["critical_max"] for a, b in mirror_keys)
    uniform = [table[f"M1.d{d:g}.{p}.relaxed"][med] for d in deltas for p in pres for med in ("gas", "fluid")]
    uniform_unstable = sum(s["unstable_points"] for s in uniform)
    thick_top_fluid = [case(0.5, d, p)["fluid"]["unstable_points"] for d in deltas for p in pres]
    bottom = {d: case(1.5, d)["fluid"] for d in deltas}
    unstable_total = sum(table[k][med]["unstable_points"] for k in relaxed_keys for med in ("gas", "fluid"))
    unpressurised = sum(table[k][med]["unstable_not_pressurised"] for k in relaxed_keys for med in ("gas", "fluid"))
    stable_pressurised = sum(table[k][med]["stable_and_pressurised"] for k in relaxed_keys for med in ("gas", "fluid"))
    standard_pre_unstable = sum(table[k][med]["unstable_points"] for k in standard_pre for med in ("gas", "fluid"))
    pressurised_std = [table[k][med]["unstable_and_pressurised"] + table[k][med]["stable_and_pressurised"]
                       for k in standard_pre for med in ("gas", "fluid")]
    std = table["M0.5.d1.5.relaxed.standard"]
    lines = ["## Modes: relaxed states that carry pressure in a band are unstable to fine folds", "",
             "**Question.** The relaxed energy averages over fine wrinkles. A state whose wrinkled",
             "part carries pressure can still be unstable against folds with `n` waves around the",
             "circumference (Patil, Nordmark and Eriksson, J. Mech. Phys. Solids 2016). Along gas and",
             "fluid filling, for thick-top, uniform and thick-bottom tubes and several pre-stretches,",
             "where is each state unstable, at which wave numbers, and does that follow where the band",
             "carries pressure? And for the standard energy?", "",
             f"**Setup.** `L = 8`, `alpha = 0.1`, fixed ends, `rho = 0.2`; `M` in {{{', '.join(f'{m:g}' for m in ms)}}},",
             f"`delta` in {{{', '.join(f'{d:g}' for d in deltas)}}}, both pre-stretch modes; for each a gas path with "
             "the volume",
             f"prescribed (`V/Vpre` 1 to {end:g}) and a fluid path with the fluid volume prescribed",
             f"(`Vf/Vpre` 0 to {end:g}), every point checked against `n = 1..{modes}` (docs/theory.md",
             "section 13.5); and the standard energy for `M = 0.5`, `delta = 1.5`. A band *carries",
             "pressure* at a point when a hoop-wrinkled element lies below the fluid surface (fluid)",
             f"or exists at all (gas). {nodes} nodes.", common.run_line(result, NAME), "",
             common.image(figures, "modes_critical.png", "Critical wave number along each path"), "",
             "*The smallest unstable wave number at each point of each path (no point: stable for",
             f"`n = 1..{modes}`); top row gas, bottom row fluid; solid: relaxed pre-stretch, dashed: standard",
             "pre-stretch"
             + (", whose paths are stable throughout and show no point.*" if not standard_pre_unstable else ".*"), "",
             f"**Claims ({nodes} nodes).**", "",
             f"- *Gas with a band is {'unstable to fine folds' if gas_ref['unstable_points'] else 'stable'}.* Thick "
             f"top, `delta = 1.5`: {count(gas_ref)} points unstable, {waves(gas_ref)}; stability is {lost(gas_ref)}. "
             + "; ".join(f"`delta = {d:g}`: {count(case(0.5, d)['gas'])} ({lost(case(0.5, d)['gas'])})" for d in others)
             + ".",
             ("- *Gas sees only `|1 - M|`.* `M = 1.5` gives the same counts and wave numbers as `M = 0.5`"
              "\n  (mirror images, as in the thickness study)." if mirror else
              "- *`M = 1.5` and `M = 0.5` under gas* differ in their counts or wave numbers on this mesh."),
             (f"- *Uniform tubes do not wrinkle and stay stable* for every `n <= {modes}` on all {len(uniform)} paths."
              if not uniform_unstable else
              f"- *Uniform tubes:* {uniform_unstable} unstable points on {len(uniform)} paths."),
             f"- *Fluid: a dry band is {'stable' if not any(thick_top_fluid) else 'mostly stable'}, a wet one is not.* "
             "With a thick top (`M = 0.5`) the band",
             "  lies above the surface and "
             + ("every point is stable" if not any(thick_top_fluid) else f"{sum(thick_top_fluid)} points are unstable")
             + "; with a thick bottom (`M = 1.5`) the band is under the fluid: "
             + f"{count(bottom[1.5])} points unstable at `delta = 1.5` ({waves(bottom[1.5])}, "
             + (f"from `Vf/Vpre` = {bottom[1.5]['loses_at'][0]:.3f}" if bottom[1.5]["loses_at"] else "")
             + (f" to {bottom[1.5]['regains_at'][-1]:.3f}" if bottom[1.5]["regains_at"] else "") + "), "
             + ", ".join(f"{count(bottom[d])} at `delta = {d:g}`" for d in others) + ".",
             f"- *Instability {'follows' if not unpressurised else 'mostly follows'} the pressurised band.* For the "
             f"relaxed energy, {unpressurised} of the {unstable_total}",
             "  unstable points have a band that carries no pressure."
             + (f" Pressurised bands are not all unstable for `n <= {modes}` ({stable_pressurised} stable pressurised "
                "points): near the end of each gas path the pressurised band is short and stable up to the checked "
                "`n`." if stable_pressurised else ""),
             (f"- *The standard pre-stretch keeps the paths stable* (0 unstable points); their bands are short-lived, "
              f"{min(pressurised_std)} to {max(pressurised_std)} pressurised points a path." if not standard_pre_unstable
              else f"- *The standard pre-stretch:* {standard_pre_unstable} unstable points."),
             f"- *The standard energy is {'unstable wherever it compresses the hoop' if std['gas']['unstable_points'] else 'stable'}.* "
             f"Gas: {count(std['gas'])} points unstable, {waves(std['gas'])}; fluid: {count(std['fluid'])}, "
             f"{std['fluid']['unstable_not_pressurised']} of them without a pressurised band (compressive hoop stress "
             "needs no pressure).", "",
             "**Physics.** The membrane has no bending stiffness, so nothing resists folds finer than",
             "the mesh can show; the relaxed energy already averages them. A hoop-wrinkled band is",
             "slack in the hoop direction; pressure on it has no hoop tension to work against, and a",
             "fold with many waves lowers the energy. Without pressure (a dry band above a fluid) the",
             "wrinkled state is a minimiser, as tension field theory assumes. The standard energy's",
             "compressive hoop stress is the classical buckling load of a membrane without bending",
             "stiffness: unstable at every wave number above a few.", ""]
    return "\n".join(lines)
