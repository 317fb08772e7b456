"""Figures of results and paths (Matplotlib; NumPy results only, never CasADi).

The deformed meridian is drawn to scale in the ``(r, z)`` plane, mirrored about the axis,
with the wrinkled elements coloured by kind and the fluid surface shaded.

Every function draws on axes the caller gives (``ax``, or ``axes`` for the two-panel
figures) or, without them, on a :class:`matplotlib.figure.Figure` of its own that no
``pyplot`` state holds: this module never selects a Matplotlib backend and never
imports ``pyplot``, so it can be used beside any interactive backend, and a figure it
makes needs no closing.  The two-panel functions write the figure to ``path`` when one
is given (the command line's ``--plot``).

======================  ===============================================================
function                draws
======================  ===============================================================
:func:`plot_meridian`   the deformed meridian of a result (one axes)
:func:`plot_stretches`  the stretches along ``Z/L`` and the wrinkled intervals (one axes)
:func:`plot_profile`    both of them, side by side, with a heading (two axes)
:func:`plot_load_path`  the load against the volume (or a case parameter) along a path
:func:`plot_band_map`   the wrinkled intervals along a path
:func:`plot_path`       both of them, side by side, with a heading (two axes)
======================  ===============================================================
"""

from __future__ import annotations

import os
from typing import Any, Sequence

import numpy as np

from .model.controls import control_of
from .model.material import material_from_dict
from .results.branch import Branch
from .results.result import Result
from .results.wrinkles import STATE_NAMES, TENSE

PARAMETER_LABELS = {"delta": r"pre-stretch $\delta$", "M": "thickness parameter $M$",
                    "alpha": r"Mooney-Rivlin ratio $\alpha = C_2/C_1$"}
KIND_COLOURS = {"hoop": "tab:red", "meridional": "tab:blue", "slack": "tab:gray"}
KIND_LABELS = {"hoop": "hoop-wrinkled (wrinkles along the meridian)",
               "meridional": "meridian-wrinkled (wrinkles around the hoop)", "slack": "slack"}
DPI = 130


def parameter_label(case: dict, parameter: str) -> str:
    """Axis label of a case parameter: a fixed label, or the material's declared meaning.

    Parameters
    ----------
    case : dict
        The case as a dictionary (``Case.to_dict()``, ``Branch.case``).
    parameter : str
        ``delta``, ``M`` or a flat parameter of the case's material.

    Returns
    -------
    str
        The label.

    Raises
    ------
    InputError
        If ``parameter`` is none of these.

    Examples
    --------
    >>> import wrinkle_casadi as w
    >>> parameter_label(w.Case(material=w.Gent(20.0)).to_dict(), "jm")
    'jm (Gent lock, the largest I1 - 3)'
    """
    if parameter in PARAMETER_LABELS:
        return PARAMETER_LABELS[parameter]
    meaning = material_from_dict(case["material"]).declaration(parameter).meaning
    return f"{parameter} ({meaning})"


def _axes(ax: Any, **figure: Any) -> Any:
    """``ax``, or the single axes of a figure of its own."""
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    return Figure(**figure).subplots()


def _axes3d(ax: Any, figsize: tuple[float, float]) -> Any:
    """``ax``, or the three-dimensional axes of a figure of its own."""
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    return Figure(figsize=figsize).add_subplot(projection="3d")


def _pair(axes: Sequence[Any] | None, figsize: tuple[float, float], **grid: Any) -> tuple[Any, Any, bool]:
    """``(left, right, own)``: the two axes given, or those of a figure of its own (``own``)."""
    if axes is not None:
        left, right = axes
        return left, right, False
    from matplotlib.figure import Figure

    left, right = Figure(figsize=figsize).subplots(1, 2, **grid)
    return left, right, True


def _finish(fig: Any, own: bool, heading: str, path: str | None) -> Any:
    """Heading and layout on a figure of its own, then the file, if asked for."""
    if own:
        fig.suptitle(heading, fontsize=10)
        fig.tight_layout()
    if path is not None:
        save(fig, path)
    return fig


def save(fig: Any, path: str) -> str:
    """Write ``fig`` to ``path`` (the suffix gives the format; PNG at ``DPI``), complete or not at all.

    Through a temporary file beside ``path`` (:func:`~wrinkle_casadi.results.files.atomic_file`),
    so a failed write leaves no half-written figure.
    """
    from .results.files import atomic_file

    with atomic_file(path) as tmp:
        fig.savefig(tmp, dpi=DPI, format=os.path.splitext(path)[1].lstrip(".").lower() or "png")
    return path


def _shape(case: dict) -> str:
    thickness = case["thickness"]
    return f"M = {thickness['M']:g}" if thickness.get("kind") == "linear" else f"thickness {thickness.get('kind')}"


def plot_meridian(result: Result, ax: Any = None) -> Any:
    """Draw the deformed meridian of ``result`` to scale, mirrored about the axis.

    Wrinkled elements are coloured by kind, the pre-stretched meridian is dashed and the
    fluid below its level is shaded.

    Parameters
    ----------
    result : Result
        The equilibrium.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a figure of its own if not given.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Examples
    --------
    >>> import wrinkle_casadi as w
    >>> from matplotlib.figure import Figure
    >>> result = w.solve(w.Case(nodes=21, aspect=4, delta=1.2), w.Load("pressure", 0.5))
    >>> ax = Figure().subplots()
    >>> plot_meridian(result, ax) is ax
    True
    """
    ax = _axes(ax, figsize=(4, 5.6))
    nodes = result.nodes
    r, z = nodes["r"], nodes["z"]
    if "r_prestretch" in nodes:
        for sign in (1, -1):
            ax.plot(sign * nodes["r_prestretch"], nodes["z_prestretch"], "k--", lw=0.8,
                    label="pre-stretched" if sign == 1 else None)
    if result.fluid_level is not None and result.fluid_level > 0:
        below = z <= result.fluid_level
        level = min(result.fluid_level, z[-1])
        zz = np.concatenate([z[below], [level]])
        rr = np.concatenate([r[below], [np.interp(level, z, r)]])
        ax.fill_betweenx(zz, -rr, rr, color="tab:cyan", alpha=0.25, lw=0,
                         label=f"fluid, $z_w$ = {result.fluid_level:.3g}")
    for sign in (1, -1):
        ax.plot(sign * r, z, color="k", lw=1.6, label="deformed" if sign == 1 else None)
    state = result.elements["state"]
    for code, kind in enumerate(STATE_NAMES):
        if code == TENSE:
            continue
        for k, e in enumerate(np.flatnonzero(state == code)):
            for sign in (1, -1):
                ax.plot(sign * r[e : e + 2], z[e : e + 2], color=KIND_COLOURS[kind], lw=4, solid_capstyle="butt",
                        label=KIND_LABELS[kind] if (k == 0 and sign == 1) else None)
    ax.plot([-r[0], r[0]], [z[0], z[0]], "k-", lw=3)
    ax.plot([-r[-1], r[-1]], [z[-1], z[-1]], "k-", lw=3)
    ax.set_aspect("equal")
    widest = float(max(np.max(r), np.max(nodes.get("r_prestretch", r))))
    if 2 * widest < 0.25 * float(np.ptp(z)):  # a slender panel: two ticks near its edges, where labels fit
        from matplotlib.ticker import MaxNLocator

        t = max(v for v in MaxNLocator(nbins=5).tick_values(0.0, widest) if v <= widest) or widest
        ax.set_xticks([-t, t])
    ax.set_xlabel("radius $r/A_0$")
    ax.set_ylabel("height $z/A_0$")
    ax.set_title("meridian (to scale)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=7, frameon=False)
    return ax


def plot_stretches(result: Result, ax: Any = None) -> Any:
    """Draw the two stretches and the natural width along ``Z/L``, the wrinkled intervals shaded.

    Parameters
    ----------
    result : Result
        The equilibrium.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a figure of its own if not given.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on; its title lists the wrinkled intervals.
    """
    ax = _axes(ax, figsize=(6, 4.5))
    el = result.elements
    s = el["Z"] / result.case["aspect"]
    ax.plot(s, el["lambda1"], label=r"meridional stretch $\lambda_1$")
    ax.plot(s, el["lambda2"], label=r"hoop stretch $\lambda_2 = r$")
    ax.plot(s, el["lambda1"] ** -0.5, "k:", label=r"natural width $\lambda_1^{-1/2}$")
    for band in result.wrinkled:
        ax.axvspan(band["start"], band["end"], color=KIND_COLOURS[band["kind"]], alpha=0.15)
    ax.set_xlim(0, 1)
    ax.set_xlabel("undeformed position $Z/L$")
    ax.set_ylabel("stretch")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    bands = ", ".join(f"{b['kind']} [{b['start']:.3f}, {b['end']:.3f}]" for b in result.wrinkled) or "none"
    ax.set_title(f"wrinkled (Z/L): {bands}", fontsize=9)
    return ax


def plot_profile(result: Result, path: str | None = None, title: str | None = None, *,
                 axes: Sequence[Any] | None = None) -> Any:
    """Draw the deformed meridian (:func:`plot_meridian`) and the stretches (:func:`plot_stretches`).

    Parameters
    ----------
    result : Result
        The equilibrium.
    path : str, optional
        A file to write the figure to (its suffix gives the format, PNG at 130 dpi).
    title : str, optional
        The figure's heading; by default the case, the load and the stability with the
        modes it covers.
    axes : pair of matplotlib.axes.Axes, optional
        Where to draw the meridian and the stretches. Without them the figure is its own
        and gets the heading; a caller's figure keeps its own heading and layout.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.

    Examples
    --------
    >>> import wrinkle_casadi as w
    >>> result = w.solve(w.Case(nodes=21, aspect=4, delta=1.2), w.Load("pressure", 0.5))
    >>> [ax.get_title() for ax in plot_profile(result).axes]
    ['meridian (to scale)', 'wrinkled (Z/L): none']
    """
    left, right, own = _pair(axes, (10, 5.6), gridspec_kw={"width_ratios": [1, 1.6]})
    plot_meridian(result, left)
    plot_stretches(result, right)
    case = result.case
    if result.fluid_level is not None:
        load = (f"fluid level $z_w$ = {result.fluid_level:.4g}, $V_f/V_{{pre}}$ = {result.fluid_volume_ratio:.4g}, "
                f"$\\rho$ = {case['fluid_density']:g}")
    else:
        load = f"p = {result.pressure:.4g}, $V/V_{{pre}}$ = {result.volume_ratio:.4g}"
    heading = title or (f"L = {case['aspect']:g}, {_shape(case)}, $\\delta$ = {case['delta']:g}; {load}; "
                        f"{stability_label(result.stability)}")
    return _finish(left.figure, own, heading, path)


def stability_label(stability) -> str:
    """The verdicts of a stability record, each naming the modes it covers.

    >>> from wrinkle_casadi.results.result import stability_summary
    >>> stability_label(stability_summary(0, "pressure"))
    'axisymmetric: stable; n >= 1 not checked'
    """
    axisymmetric = ("stable" if stability["axisymmetric_stable"]
                    else f"unstable ({stability['negative_eigenvalues']} neg. eig.)")
    checked = stability["modes_checked"]
    if not checked or stability["modes_reason"]:
        waves = "n >= 1 not checked"
    elif stability["critical_wave_number"] is None:
        waves = f"n = 1..{checked}: stable"
    else:
        waves = f"n = 1..{checked}: unstable from n = {stability['critical_wave_number']}"
    return f"axisymmetric: {axisymmetric}; {waves}"


def _path_axes(branch: Branch) -> tuple[np.ndarray, np.ndarray, str, str, Any]:
    """``(x, y, xlabel, ylabel, xy)`` of a path's plot, ``xy(point)`` placing a located point."""
    a = branch.arrays
    if branch.fixed_load:  # a case parameter continued at a fixed load: the parameter across
        return (a["load"], a["volume_ratio"], parameter_label(branch.case, branch.control),
                r"volume ratio $V/V_{pre}$", lambda point: (point["load"], point["volume_ratio"]))
    if control_of(branch.control).fluid:
        return (a["volume_ratio"], a["fluid_level"], r"volume ratio $V/V_{pre}$", r"fluid level $z_w/A_0$",
                lambda point: (point["volume_ratio"], point["fluid_level"]))
    return (a["volume_ratio"], a["pressure"], r"volume ratio $V/V_{pre}$", r"pressure $p A_0/(C_1 H_0)$",
            lambda point: (point["volume_ratio"], point["pressure"]))


def plot_load_path(branch: Branch, ax: Any = None) -> Any:
    """Draw a path: the load against ``V/Vpre`` (or ``V/Vpre`` against a continued case parameter).

    Points are marked stable or unstable with the modes the verdict covers (``n = 0``
    alone, or ``n = 0..N`` when the path checked the wave numbers ``1..N``), limit points
    by triangles, bifurcation points by squares, and the points where the path loses or
    regains stability against some ``n >= 1`` by diamonds; the legend names only what the
    path has.

    Parameters
    ----------
    branch : Branch
        The path (:func:`~wrinkle_casadi.path.follow` or
        :func:`~wrinkle_casadi.parametric.follow_parameter`).
    ax : matplotlib.axes.Axes, optional
        Where to draw; a figure of its own if not given.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.
    """
    ax = _axes(ax, figsize=(5.5, 4.8))
    x, y, xlabel, ylabel, xy = _path_axes(branch)
    axisymmetric = branch.arrays["negative_eigenvalues"] == 0
    checked = branch.modes_checked
    waves = branch.arrays["critical_wave_number"] == 0 if checked else np.ones_like(axisymmetric)
    stable = axisymmetric & waves
    ax.plot(x, y, "-", color="0.6", lw=1, zorder=1)
    if np.any(stable):
        ax.plot(x[stable], y[stable], "o", ms=3, color="tab:blue",
                label=f"stable (n = 0..{checked})" if checked else "axisymmetrically stable")
    if np.any(~axisymmetric):
        ax.plot(x[~axisymmetric], y[~axisymmetric], "o", ms=3, mfc="none", color="tab:red",
                label="unstable (n = 0)" if checked else "unstable")
    only_waves = axisymmetric & ~waves
    if np.any(only_waves):
        ax.plot(x[only_waves], y[only_waves], "o", ms=3, mfc="none", color="tab:orange",
                label=f"unstable for some n in 1..{checked}")
    for k, event in enumerate(branch.non_axisymmetric_events):
        ax.plot(*xy(event), "D", ms=7, mfc="none", color="tab:orange",
                label="loses / regains stability (n >= 1)" if k == 0 else None)
    for k, limit in enumerate(branch.limit_points):
        ax.plot(*xy(limit), "k^", ms=9, label="limit point" if k == 0 else None)
    for k, bifurcation in enumerate(branch.bifurcation_points):
        if None not in xy(bifurcation):
            ax.plot(*xy(bifurcation), "ks", ms=8, mfc="none", label="bifurcation point" if k == 0 else None)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    held = f" at {branch.fixed_load['kind']} = {branch.fixed_load['value']:g}" if branch.fixed_load else ""
    ax.set_title(f"equilibrium path ({branch.control} control{held})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def plot_band_map(branch: Branch, ax: Any = None) -> Any:
    """Draw the wrinkled intervals (``Z/L``) at each point of a path, against the path's abscissa.

    The same band at consecutive points (same position in the list, same kind) is filled
    between them. A path without a wrinkled element says so in the middle of the axes.

    Parameters
    ----------
    branch : Branch
        The path.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a figure of its own if not given.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.
    """
    ax = _axes(ax, figsize=(5.5, 4.8))
    x, _, xlabel, _, _ = _path_axes(branch)
    seen: set[str] = set()
    along = branch.wrinkled
    for k, bands in enumerate(along):
        for i, band in enumerate(bands):
            colour = KIND_COLOURS[band["kind"]]
            label = None if band["kind"] in seen else f"{band['kind']}-wrinkled"
            seen.add(band["kind"])
            ax.plot([x[k]] * 2, [band["start"], band["end"]], color=colour, lw=1, alpha=0.6, label=label)
            if k + 1 < len(along) and i < len(along[k + 1]) and along[k + 1][i]["kind"] == band["kind"]:
                following = along[k + 1][i]
                ax.fill([x[k], x[k + 1], x[k + 1], x[k]], [band["start"], following["start"], following["end"],
                        band["end"]], color=colour, alpha=0.35, lw=0)
    ax.set_ylim(0, 1.1)  # the strip above Z/L = 1 holds the legend, clear of every band
    ax.set_yticks(np.linspace(0.0, 1.0, 6))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"wrinkled part, undeformed position $Z/L$")
    ax.set_title("wrinkled bands along the path", fontsize=10)
    ax.grid(alpha=0.3)
    ax.axhline(1.0, color="0.5", lw=0.8)
    if seen:
        ax.legend(fontsize=8, loc="upper center", ncol=len(seen), frameon=False, borderaxespad=0.1,
                  handlelength=1.5)
    else:  # an empty panel would look like a failed plot
        ax.text(0.5, 0.5, "no wrinkled element on this path", transform=ax.transAxes, ha="center", va="center",
                fontsize=9, color="0.4")
    return ax


def plot_path(branch: Branch, path: str | None = None, title: str | None = None, *,
              axes: Sequence[Any] | None = None) -> Any:
    """Draw a path (:func:`plot_load_path`) and the wrinkled bands along it (:func:`plot_band_map`).

    Parameters
    ----------
    branch : Branch
        The path.
    path : str, optional
        A file to write the figure to (its suffix gives the format, PNG at 130 dpi).
    title : str, optional
        The figure's heading; by default the case, the number of steps and how the path
        ended.
    axes : pair of matplotlib.axes.Axes, optional
        Where to draw the path and the bands. Without them the figure is its own and gets
        the heading; a caller's figure keeps its own heading and layout.

    Returns
    -------
    matplotlib.figure.Figure
        The figure drawn on.

    Examples
    --------
    >>> import wrinkle_casadi as w
    >>> branch = w.follow(w.Membrane(w.Case(nodes=21, aspect=4, delta=1.2)), "pressure", to=0.5)
    >>> figure = plot_path(branch)
    >>> [t.get_text() for t in figure.axes[1].texts]
    ['no wrinkled element on this path']
    """
    if axes is None and branch.modes_checked:  # a third panel: the critical wave number
        from matplotlib.figure import Figure

        left, right, third = Figure(figsize=(16, 4.8)).subplots(1, 3)
        own = True
        plot_critical_wave_number(branch, third)
    else:
        left, right, own = _pair(axes, (11, 4.8))
    plot_load_path(branch, left)
    plot_band_map(branch, right)
    if not any(branch.wrinkled):  # the empty band panel on the path's own abscissa
        right.set_xlim(left.get_xlim())
    case = branch.case
    shape = "M varied" if branch.control == "M" else _shape(case)
    stretch = "$\\delta$ varied" if branch.control == "delta" else f"$\\delta$ = {case['delta']:g}"
    heading = title or (f"L = {case['aspect']:g}, {shape}, {stretch}, end {case['end']}; "
                        f"{len(branch) - 1} steps, {branch.termination}")
    return _finish(left.figure, own, heading, path)


def plot_critical_wave_number(branch: Branch, ax: Any = None) -> Any:
    """Draw each point's critical wave number against the path's abscissa.

    Points stable for every checked ``n`` are drawn at 0 (open circles); the points where
    the path loses or regains stability are vertical lines.

    Parameters
    ----------
    branch : Branch
        A path traced with ``modes > 0``.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a figure of its own if not given.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Raises
    ------
    ValueError
        If the path was checked axisymmetrically only.
    """
    if not branch.modes_checked:
        raise ValueError("the path holds no wave-number check: follow it with modes > 0")
    ax = _axes(ax, figsize=(5.5, 4.8))
    x, _, xlabel, _, xy = _path_axes(branch)
    critical = branch.arrays["critical_wave_number"]
    unstable, stable = critical > 0, critical == 0
    ax.plot(x[unstable], critical[unstable], "o", ms=3.5, color="tab:orange", label="critical n (unstable)")
    ax.plot(x[stable], np.zeros(int(np.sum(stable))), "o", ms=3.5, mfc="none", color="tab:blue",
            label=f"stable for n = 1..{branch.modes_checked} (drawn at 0)")
    if np.any(critical < 0):
        ax.plot(x[critical < 0], np.zeros(int(np.sum(critical < 0))), "x", ms=4, color="tab:red",
                label="K_n not finite (not checked)")
    for k, event in enumerate(branch.non_axisymmetric_events):
        ax.axvline(xy(event)[0], color="tab:orange", lw=0.8, ls="--",
                   label="loses / regains stability" if k == 0 else None)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("critical wave number $n$")
    ax.set_ylim(-2, branch.modes_checked + 2)
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # wave numbers are whole
    ax.set_title(f"non-axisymmetric stability (n = 1..{branch.modes_checked})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def path_figure(branch: Branch, title: str | None = None, *, axes: Sequence[Any] | None = None) -> Any:
    """The figure of :func:`plot_path`, written to no file.

    Parameters
    ----------
    branch : Branch
        The path.
    title : str, optional
        The figure's heading.
    axes : pair of matplotlib.axes.Axes, optional
        Where to draw (see :func:`plot_path`).

    Returns
    -------
    matplotlib.figure.Figure
        Left: the path; right: the wrinkled bands.
    """
    return plot_path(branch, None, title, axes=axes)


def plot_wave_eigenvalues(result: Result, ax: Any = None) -> Any:
    """Draw the lowest eigenvalue of ``(K_n, M)`` against the wave number ``n``.

    Unstable wave numbers (a negative eigenvalue) are filled red; the critical one is
    labelled. Needs a result checked with ``modes > 0``.

    Parameters
    ----------
    result : Result
        The equilibrium, solved with ``modes > 0``.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a figure of its own if not given.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Raises
    ------
    ValueError
        If the result was checked axisymmetrically only.
    """
    stability = result.stability
    if not stability["lowest_eigenvalues"]:
        raise ValueError("the result holds no wave-number check: solve with modes > 0")
    ax = _axes(ax, figsize=(5.5, 4.2))
    n = np.array([e["n"] for e in stability["lowest_eigenvalues"]])
    value = np.array([e["eigenvalue"] for e in stability["lowest_eigenvalues"]])
    unstable = value < 0
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.plot(n, value, "-", color="0.6", lw=1)
    ax.plot(n[~unstable], value[~unstable], "o", ms=3.5, color="tab:blue", label="stable")
    if np.any(unstable):
        ax.plot(n[unstable], value[unstable], "o", ms=3.5, color="tab:red", label="unstable")
    critical = stability["critical_wave_number"]
    if critical is not None:
        # towards the middle of the axis, so that the label stays inside the axes, and into the
        # quadrant the curve leaves empty: it comes from the stable side of the zero line
        before = value[n == critical - 1]
        falling = bool(before.size == 0 or before[0] > 0)
        right = critical < 0.5 * (n.min() + n.max())
        up = right == falling
        ax.annotate(f"critical n = {critical}", (critical, value[n == critical][0]), textcoords="offset points",
                    xytext=(14 if right else -14, 20 if up else -24), ha="left" if right else "right",
                    va="bottom" if up else "top", fontsize=8, arrowprops={"arrowstyle": "-", "color": "0.3",
                                                                          "lw": 0.8})
    ax.set_xlabel("circumferential wave number $n$")
    ax.set_ylabel(r"lowest eigenvalue of $(K_n, M)$")
    ax.set_title(f"stability per wave number (n = 1..{stability['modes_checked']})", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def plot_mode_shape(result: Result, ax: Any = None) -> Any:
    """Draw the critical mode's amplitudes ``a, b, c`` against ``Z/L``, with the wrinkled bands.

    Parameters
    ----------
    result : Result
        The equilibrium, solved with ``modes > 0`` and unstable for some ``n``.
    ax : matplotlib.axes.Axes, optional
        Where to draw; a figure of its own if not given.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on.

    Raises
    ------
    ValueError
        If the result holds no critical mode.
    """
    if "mode_a" not in result.nodes:
        raise ValueError("the result holds no critical mode (solve with modes > 0; every checked n may be stable)")
    ax = _axes(ax, figsize=(5.5, 4.2))
    s = result.nodes["Z"] / result.case["aspect"]
    for band in result.wrinkled:
        ax.axvspan(band["start"], band["end"], color=KIND_COLOURS.get(band["kind"], "0.8"), alpha=0.15, lw=0)
    for name, colour in (("a", "tab:blue"), ("b", "tab:green"), ("c", "tab:purple")):
        ax.plot(s, result.nodes[f"mode_{name}"], color=colour, lw=1.2,
                label={"a": "a (radial, cos nT)", "b": "b (hoop, sin nT)", "c": "c (axial, cos nT)"}[name])
    ax.set_xlabel("undeformed position $Z/L$")
    ax.set_ylabel("mode amplitude (largest = 1)")
    ax.set_title(f"critical mode, n = {result.stability['critical_wave_number']} (shaded: wrinkled)", fontsize=10)
    ax.set_xlim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return ax


def plot_mode_surface(result: Result, ax: Any = None, amplitude: float = 0.15, angles: int = 97) -> Any:
    """Draw the deformed surface in 3D with the critical mode added (exaggerated).

    The mode is scaled so that its largest displacement is ``amplitude`` times the
    largest radius; the surface is coloured by the mode's radial displacement.

    Parameters
    ----------
    result : Result
        The equilibrium, solved with ``modes > 0`` and unstable for some ``n``.
    ax : mpl_toolkits.mplot3d.Axes3D, optional
        Three-dimensional axes to draw on; a figure of its own if not given.
    amplitude : float
        The exaggeration of the mode.
    angles : int
        Points around the circumference.

    Returns
    -------
    mpl_toolkits.mplot3d.Axes3D
        The axes drawn on.

    Raises
    ------
    ValueError
        If the result holds no critical mode.
    """
    if "mode_a" not in result.nodes:
        raise ValueError("the result holds no critical mode (solve with modes > 0; every checked n may be stable)")
    ax = _axes3d(ax, (5.5, 6.0))
    n = result.stability["critical_wave_number"]
    r, z = result.nodes["r"], result.nodes["z"]
    a, b, c = (result.nodes[f"mode_{k}"] for k in "abc")
    scale = amplitude * float(np.max(r)) / max(float(np.max(np.abs(np.concatenate([a, b, c])))), 1e-300)
    t = np.linspace(0.0, 2 * np.pi, angles)
    cos, sin = np.cos(n * t)[None, :], np.sin(n * t)[None, :]
    radial = r[:, None] + scale * a[:, None] * cos
    hoop = scale * b[:, None] * sin
    x = radial * np.cos(t)[None, :] - hoop * np.sin(t)[None, :]
    y = radial * np.sin(t)[None, :] + hoop * np.cos(t)[None, :]
    height = z[:, None] + scale * c[:, None] * cos
    shade = a[:, None] * cos
    from matplotlib import cm

    span = max(float(np.max(np.abs(shade))), 1e-300)
    ax.plot_surface(x, y, height, facecolors=cm.coolwarm(0.5 + 0.5 * shade / span), rstride=1, cstride=1,
                    linewidth=0, antialiased=False, shade=False)
    ax.set_box_aspect((np.ptp(x), np.ptp(y), np.ptp(height)))
    ax.set_title(f"critical mode n = {n} on the deformed surface (exaggerated)", fontsize=10)
    ax.set_axis_off()
    return ax


def plot_modes(result: Result, path: str | None = None, title: str | None = None) -> Any:
    """The wave-number figure of a result: eigenvalues against ``n``, and the critical mode.

    Parameters
    ----------
    result : Result
        The equilibrium, solved with ``modes > 0``.
    path : str, optional
        A file to write the figure to.
    title : str, optional
        The heading; by default the case and the stability verdicts.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    has_mode = "mode_a" in result.nodes
    fig = Figure(figsize=(15 if has_mode else 5.5, 4.8))
    grid = fig.add_gridspec(1, 3 if has_mode else 1)
    plot_wave_eigenvalues(result, fig.add_subplot(grid[0, 0]))
    if has_mode:
        plot_mode_shape(result, fig.add_subplot(grid[0, 1]))
        plot_mode_surface(result, fig.add_subplot(grid[0, 2], projection="3d"))
    case = result.case
    heading = title or (f"L = {case['aspect']:g}, {_shape(case)}, $\\delta$ = {case['delta']:g}; "
                        f"{stability_label(result.stability)}")
    return _finish(fig, True, heading, path)


def plot_fit(found: Any, branch: Branch, path: str | None = None, title: str | None = None) -> Any:
    """Draw a fit: the data and the fitted curve, the bands along the curve, and the residuals.

    Parameters
    ----------
    found : FitResult
        The fit (:func:`wrinkle_casadi.fit`).
    branch : Branch
        The volume-controlled path at the fitted values (:meth:`FitResult.curve`).
    path : str, optional
        A file to write the figure to.
    title : str, optional
        The figure's heading; by default the fitted values.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(15, 4.6))
    curve_ax, band_ax, residual_ax = fig.subplots(1, 3)
    data = found.data
    a = branch.arrays
    if data.dimensional:
        d = found.dimensions
        to_ml = found.prestretch_volume * d["radius_mm"] ** 3 / 1000.0
        to_kpa = d["c1_mpa"] * 1e3 * d["thickness_mm"] / d["radius_mm"]
        x, y = a["volume_ratio"] * to_ml, a["pressure"] * to_kpa
        xlabel, ylabel = "volume [ml]", "pressure [kPa]"
    elif data.fluid:
        x, y = a["fluid_volume_ratio"] if "fluid_volume_ratio" in a else a["volume_ratio"], a["fluid_level"]
        xlabel, ylabel = r"fluid volume ratio $V_f/V_{pre}$", r"fluid level $z_w/A_0$"
    else:
        x, y = a["volume_ratio"], a["pressure"]
        xlabel, ylabel = r"volume ratio $V/V_{pre}$", r"pressure $p A_0/(C_1 H_0)$"
    curve_ax.plot(x, y, "-", color="tab:blue", lw=1.5, label="fitted model")
    curve_ax.plot(data.load, data.measured, "o", ms=4, mfc="none", color="k", label="data")
    curve_ax.set_xlabel(xlabel)
    curve_ax.set_ylabel(ylabel)
    curve_ax.set_title("data and fitted curve", fontsize=10)
    curve_ax.grid(alpha=0.3)
    curve_ax.legend(fontsize=8)
    plot_band_map(branch, band_ax)
    if data.dimensional:  # the bands against the data's abscissa
        for line in band_ax.lines:
            line.set_xdata(np.asarray(line.get_xdata(), dtype=float) * to_ml)
        for patch in band_ax.patches:
            vertices = patch.get_xy()
            vertices[:, 0] *= to_ml
            patch.set_xy(vertices)
        band_ax.set_xlabel(xlabel)
        band_ax.relim()
        band_ax.autoscale_view()
    band_ax.set_xlim(curve_ax.get_xlim())
    band_ax.set_title("wrinkled bands along the fitted curve", fontsize=10)
    residual_ax.axhline(0.0, color="0.5", lw=1)
    residual_ax.plot(data.load, found.residuals, "o", ms=4, color="tab:red")
    residual_ax.set_xlabel(xlabel)
    residual_ax.set_ylabel(f"model - data ({ylabel})")
    residual_ax.set_title(f"residuals (rms {found.summary()['rms']:.3g})", fontsize=10)
    residual_ax.grid(alpha=0.3)
    u = found.uncertainty
    errors = u.standard_errors if u is not None and u.standard_errors is not None else None
    values = ", ".join(f"{name} = {value:.4g}" + (f" $\\pm$ {errors[k]:.2g}" if errors is not None else "")
                       for k, (name, value) in enumerate(found.parameters.items()))
    heading = title or f"fit ({found.method}): {values}; {data.points} points"
    fig.suptitle(heading, fontsize=10)
    fig.tight_layout()
    if path is not None:
        save(fig, path)
    return fig


TENSE_COLOUR = "#d9d9d9"
STATE_KINDS = ("tense", "hoop", "meridional", "slack")  # by the state code of Result.elements["state"]


def plot_surface(result: Result, ax: Any = None, angles: int = 73) -> Any:
    """Draw the deformed membrane in 3D, each element's strip coloured by its state.

    Tense elements are light grey; wrinkled and slack ones take the band colours of
    :func:`plot_band_map`.  The view keeps the true proportions.

    Parameters
    ----------
    result : Result
        The equilibrium.
    ax : mpl_toolkits.mplot3d.Axes3D, optional
        Three-dimensional axes to draw on; a figure of its own if not given.
    angles : int
        Points around the circumference.

    Returns
    -------
    mpl_toolkits.mplot3d.Axes3D
        The axes drawn on.
    """
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Patch

    ax = _axes3d(ax, (5.5, 6.5))
    r, z = result.nodes["r"], result.nodes["z"]
    t = np.linspace(0.0, 2 * np.pi, angles)
    x, y = r[:, None] * np.cos(t)[None, :], r[:, None] * np.sin(t)[None, :]
    height = np.repeat(z[:, None], angles, axis=1)
    state = np.asarray(result.elements["state"], dtype=int)
    palette = [to_rgba(TENSE_COLOUR)] + [to_rgba(KIND_COLOURS[k]) for k in STATE_KINDS[1:]]
    faces = np.array([palette[s] for s in np.append(state, state[-1])])  # face k below node k + 1
    ax.plot_surface(x, y, height, facecolors=np.repeat(faces[:, None, :], angles, axis=1), rstride=1, cstride=1,
                    linewidth=0, antialiased=False, shade=True)
    ax.set_box_aspect((np.ptp(x), np.ptp(y), np.ptp(height)))
    present = sorted(set(state.tolist()))
    ax.legend(handles=[Patch(color=palette[s], label="tense" if s == 0 else KIND_LABELS[STATE_KINDS[s]])
                       for s in present], fontsize=8, loc="upper center", bbox_to_anchor=(0.5, 0.02), frameon=False)
    ax.set_title(f"deformed membrane, coloured by state\nheight {np.ptp(z):.3g}, largest radius {np.max(r):.3g} "
                 "(units of A0)", fontsize=9)
    ax.set_axis_off()
    return ax


def plot_surface3d(result: Result, path: str | None = None, title: str | None = None) -> Any:
    """:func:`plot_surface` on a figure of its own, with the load as heading, written to ``path``."""
    ax = plot_surface(result)
    return _finish(ax.figure, True, title or load_heading(result), path)


def load_heading(result: Result) -> str:
    """The load of ``result`` under its control's label, then ``p`` and ``V/Vpre`` where that is not one of them.

    >>> import wrinkle_casadi as w
    >>> load_heading(w.solve(w.Case(nodes=21), w.Load("pressure", 0.3), modes=0))
    'p = 0.3, V/Vpre = 1.073'
    """
    load = result.loading or {}
    parts = {"p": f"{result.pressure:.4g}", "V/Vpre": f"{result.volume_ratio:.4g}"}
    if "kind" in load and "value" in load:  # a result made from a state alone names no value
        label = control_of(load["kind"]).label
        parts = {label: f"{load['value']:.4g}", **{k: v for k, v in parts.items() if k != label}}
    return ", ".join(f"{k} = {v}" for k, v in parts.items())
