"""Figures of results (Matplotlib, Agg backend; NumPy results only, never CasADi).

The deformed meridian is drawn to scale in the ``(r, z)`` plane, mirrored about the axis,
with the wrinkled elements coloured by kind and the fluid surface shaded.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .model.controls import control_of  # noqa: E402
from .model.material import material_from_dict  # noqa: E402
from .results.result import Result  # noqa: E402
from .results.wrinkles import HOOP, MERIDIONAL, SLACK  # noqa: E402

PARAMETER_LABELS = {"delta": r"pre-stretch $\delta$", "M": "thickness parameter $M$",
                    "alpha": r"Mooney-Rivlin ratio $\alpha = C_2/C_1$"}


def parameter_label(case: dict, parameter: str) -> str:
    """Axis label of a case parameter: a fixed label, or the material's declared meaning."""
    if parameter in PARAMETER_LABELS:
        return PARAMETER_LABELS[parameter]
    meaning = material_from_dict(case["material"]).declaration(parameter).meaning
    return f"{parameter} ({meaning})"

KIND_STYLE = {HOOP: ("tab:red", "hoop-wrinkled (wrinkles along the meridian)"),
              MERIDIONAL: ("tab:blue", "meridian-wrinkled (wrinkles around the hoop)"),
              SLACK: ("tab:gray", "slack")}


def plot_profile(result: Result, path: str, title: str | None = None) -> str:
    """Deformed meridian (to scale) and stretches along ``Z/L``; writes ``path`` (PNG)."""
    nodes, el = result.nodes, result.elements
    r, z = nodes["r"], nodes["z"]
    length = result.case["aspect"]
    s = el["Z"] / length
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 5.6), gridspec_kw={"width_ratios": [1, 1.6]})
    if "r_prestretch" in nodes:
        for sign in (1, -1):
            ax.plot(sign * nodes["r_prestretch"], nodes["z_prestretch"], "k--", lw=0.8,
                    label="pre-stretched" if sign == 1 else None)
    if result.fluid_level is not None and result.fluid_level > 0:
        below = z <= result.fluid_level
        level = min(result.fluid_level, z[-1])
        zz = np.concatenate([z[below], [level]])
        rr = np.concatenate([r[below], [np.interp(level, z, r)]])
        ax.fill_betweenx(zz, -rr, rr, color="tab:cyan", alpha=0.25, lw=0, label=f"fluid, $z_w$ = {result.fluid_level:.3g}")
    for sign in (1, -1):
        ax.plot(sign * r, z, color="k", lw=1.6, label="deformed" if sign == 1 else None)
    state = el["state"]
    for code, (colour, label) in KIND_STYLE.items():
        picked = np.flatnonzero(state == code)
        for k, e in enumerate(picked):
            for sign in (1, -1):
                ax.plot(sign * r[e : e + 2], z[e : e + 2], color=colour, lw=4, solid_capstyle="butt",
                        label=label if (k == 0 and sign == 1) else None)
    ax.plot([-r[0], r[0]], [z[0], z[0]], "k-", lw=3)
    ax.plot([-r[-1], r[-1]], [z[-1], z[-1]], "k-", lw=3)
    ax.set_aspect("equal")
    ax.set_xlabel("radius $r/A_0$")
    ax.set_ylabel("height $z/A_0$")
    ax.set_title("meridian (to scale)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=7, frameon=False)

    bx.plot(s, el["lambda1"], label=r"meridional stretch $\lambda_1$")
    bx.plot(s, el["lambda2"], label=r"hoop stretch $\lambda_2 = r$")
    bx.plot(s, el["lambda1"] ** -0.5, "k:", label=r"natural width $\lambda_1^{-1/2}$")
    for w in result.wrinkled:
        colour = {"hoop": "tab:red", "meridional": "tab:blue", "slack": "tab:gray"}[w["kind"]]
        bx.axvspan(w["start"], w["end"], color=colour, alpha=0.15)
    bx.set_xlim(0, 1)
    bx.set_xlabel("undeformed position $Z/L$")
    bx.set_ylabel("stretch")
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3)
    bands = ", ".join(f"{w['kind']} [{w['start']:.3f}, {w['end']:.3f}]" for w in result.wrinkled) or "none"
    bx.set_title(f"wrinkled (Z/L): {bands}", fontsize=9)
    thickness = result.case["thickness"]
    shape = f"M = {thickness['M']:g}" if thickness.get("kind") == "linear" else f"thickness {thickness.get('kind')}"
    if result.fluid_level is not None:
        load = (f"fluid level $z_w$ = {result.fluid_level:.4g}, $V_f/V_{{pre}}$ = {result.fluid_volume_ratio:.4g}, "
                f"$\\rho$ = {result.case['fluid_density']:g}")
    else:
        load = f"p = {result.pressure:.4g}, $V/V_{{pre}}$ = {result.volume_ratio:.4g}"
    stable = "stable" if result.stability["stable"] else f"unstable ({result.stability['negative_eigenvalues']} neg. eig.)"
    head = title or (f"L = {length:g}, {shape}, $\\delta$ = {result.case['delta']:g}; {load}; "
                     f"axisymmetric: {stable}")
    fig.suptitle(head, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def plot_path(branch, path: str, title: str | None = None) -> str:
    """Equilibrium path (limit and bifurcation points marked) and the wrinkled extent along it."""
    fig = path_figure(branch, title)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def path_figure(branch, title: str | None = None):
    """The Matplotlib figure of :func:`plot_path` (left: the path; right: the wrinkled bands)."""
    a = branch.arrays
    parametric = bool(branch.fixed_load)  # a case parameter continued at a fixed load
    fluid = control_of(branch.fixed_load["kind"]).fluid if parametric else control_of(branch.control).fluid
    if parametric:  # the case parameter across, the volume ratio up
        volume, load_y = a["load"], a["volume_ratio"]
        xlabel, ylabel = parameter_label(branch.case, branch.control), r"volume ratio $V/V_{pre}$"

        def xy(point: dict) -> tuple[float, float]:
            return point["load"], point["volume_ratio"]
    else:
        volume = a["volume_ratio"]
        load_y = a["fluid_level"] if fluid else a["pressure"]
        xlabel = r"volume ratio $V/V_{pre}$"
        ylabel = r"fluid level $z_w/A_0$" if fluid else r"pressure $p A_0/(C_1 H_0)$"

        def xy(point: dict) -> tuple[float, float]:
            return point["volume_ratio"], point["fluid_level"] if fluid else point["pressure"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.8))
    stable = a["negative_eigenvalues"] == 0
    ax.plot(volume, load_y, "-", color="0.6", lw=1, zorder=1)
    if np.any(stable):  # a legend entry only for what the path has
        ax.plot(volume[stable], load_y[stable], "o", ms=3, color="tab:blue", label="axisymmetrically stable")
    if np.any(~stable):
        ax.plot(volume[~stable], load_y[~stable], "o", ms=3, mfc="none", color="tab:red", label="unstable")
    for k, limit in enumerate(branch.limit_points):
        ax.plot(*xy(limit), "k^", ms=9, label="limit point" if k == 0 else None)
    for k, bif in enumerate(branch.bifurcation_points):
        if None not in xy(bif):
            ax.plot(*xy(bif), "ks", ms=8, mfc="none", label="bifurcation point" if k == 0 else None)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    held = ""
    if parametric:
        held = f" at {branch.fixed_load['kind']} = {branch.fixed_load['value']:g}"
    ax.set_title(f"equilibrium path ({branch.control} control{held})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    colours = {"hoop": "tab:red", "meridional": "tab:blue", "slack": "tab:gray"}
    seen: set[str] = set()
    bands_along = branch.wrinkled
    for k, bands in enumerate(bands_along):
        for i, band in enumerate(bands):
            colour = colours[band["kind"]]
            label = None if band["kind"] in seen else f"{band['kind']}-wrinkled"
            seen.add(band["kind"])
            bx.plot([volume[k]] * 2, [band["start"], band["end"]], color=colour, lw=1, alpha=0.6, label=label)
            if k + 1 < len(bands_along) and i < len(bands_along[k + 1]) and bands_along[k + 1][i]["kind"] == band["kind"]:
                nxt = bands_along[k + 1][i]
                bx.fill([volume[k], volume[k + 1], volume[k + 1], volume[k]],
                        [band["start"], nxt["start"], nxt["end"], band["end"]], color=colour, alpha=0.35, lw=0)
    bx.set_ylim(0, 1)
    bx.set_xlabel(xlabel)
    bx.set_ylabel(r"wrinkled part, undeformed position $Z/L$")
    bx.set_title("wrinkled bands along the path", fontsize=10)
    bx.grid(alpha=0.3)
    if seen:
        bx.legend(fontsize=8)
    else:  # an empty panel would look like a failed plot, on an unrelated axis
        bx.set_xlim(ax.get_xlim())
        bx.text(0.5, 0.5, "no wrinkled element on this path", transform=bx.transAxes, ha="center", va="center",
                fontsize=9, color="0.4")
    case = branch.case
    thickness = case["thickness"]
    shape = f"M = {thickness['M']:g}" if thickness.get("kind") == "linear" else f"thickness {thickness.get('kind')}"
    if branch.control == "M":
        shape = "M varied"
    stretch = "$\\delta$ varied" if branch.control == "delta" else f"$\\delta$ = {case['delta']:g}"
    fig.suptitle(title or f"L = {case['aspect']:g}, {shape}, {stretch}, end {case['end']}; "
                 f"{len(branch) - 1} steps, {branch.termination}", fontsize=10)
    fig.tight_layout()
    return fig
