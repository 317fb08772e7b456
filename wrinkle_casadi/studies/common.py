"""Shared plumbing of the study modules: arguments, output files, figures and drawings.

The studies import the package's public names (``import wrinkle_casadi as w``) and this
module; nothing else of the package.  It holds what is particular to the studies and is
no part of the modelling interface: the command-line arguments, atomic CSV and JSON
writing, Matplotlib figures built without ``pyplot`` (so no backend is selected), the
reference case, and the drawings that several studies share.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

import wrinkle_casadi as w

HOOP_COLOUR = "tab:red"


def parse(name: str, question: str, argv: Sequence[str] | None, nodes: int) -> argparse.Namespace:
    """Parse a study's ``--outdir`` and ``--nodes`` and make the output folder.

    Parameters
    ----------
    name : str
        The study (the program name and the default folder ``results/<name>``).
    question : str
        The study's question (the description of ``--help``).
    argv : sequence of str or None
        The arguments; ``None`` reads ``sys.argv``.
    nodes : int
        The default number of mesh nodes.

    Returns
    -------
    argparse.Namespace
        ``outdir`` and ``nodes``.

    Raises
    ------
    SystemExit
        For bad arguments or ``--nodes`` below 5 (``argparse`` prints why).
    """
    parser = argparse.ArgumentParser(prog=name, description=question)
    parser.add_argument("--outdir", default=os.path.join("results", name), help="folder for data and figures")
    parser.add_argument("--nodes", type=int, default=nodes, help=f"mesh nodes (default {nodes}; fewer for a quick run)")
    args = parser.parse_args(list(argv) if argv is not None else None)
    if not 5 <= args.nodes <= w.MAX_NODES:
        parser.error(f"--nodes must be an integer from 5 to {w.MAX_NODES}, got {args.nodes}")
    os.makedirs(args.outdir, exist_ok=True)
    return args


def write_csv(path: str, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """Write a CSV file atomically (through a temporary file beside it).

    Parameters
    ----------
    path : str
        The file.
    header : sequence of str
        The column names.
    rows : iterable of sequences
        The rows.

    Returns
    -------
    str
        ``path``.
    """
    tmp = path + ".tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for row in rows:
            writer.writerow(row)
    os.replace(tmp, path)
    return path


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):  # dicts and the result records
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_json(path: str, data: dict) -> str:
    """Write the study's numbers as JSON, atomically.

    NumPy arrays and scalars become lists and numbers, records (mappings) dictionaries.

    Parameters
    ----------
    path : str
        The file.
    data : dict
        The numbers.

    Returns
    -------
    str
        ``path``.
    """
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as handle:
        json.dump(_plain(data), handle, indent=1)
    os.replace(tmp, path)
    return path


def figure(*args: Any, figsize: tuple[float, float] | None = None, **kwargs: Any):
    """A figure and its grid of axes, as ``matplotlib.pyplot.subplots`` makes them.

    The figure is a :class:`matplotlib.figure.Figure` that no ``pyplot`` state holds, so
    no backend is selected and nothing has to be closed.

    Parameters
    ----------
    *args, **kwargs
        Passed to :meth:`matplotlib.figure.Figure.subplots` (``nrows``, ``ncols``,
        ``sharex``, ``gridspec_kw``, ...).
    figsize : tuple of float, optional
        Width and height in inches.

    Returns
    -------
    (matplotlib.figure.Figure, axes)
        The figure and what :meth:`~matplotlib.figure.Figure.subplots` returns.

    Examples
    --------
    >>> fig, (ax, bx) = figure(1, 2, figsize=(6, 3))
    >>> len(fig.axes)
    2
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def blank_figure(figsize: tuple[float, float] | None = None):
    """A figure without axes (for a grid the study lays out itself), held by no ``pyplot`` state.

    Parameters
    ----------
    figsize : tuple of float, optional
        Width and height in inches.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    from matplotlib.figure import Figure

    return Figure(figsize=figsize)


MIN_FONT_SIZE = 9.0  # points: the smallest text of a saved study figure


def save_figure(fig: Any, path: str) -> str:
    """Lay out ``fig`` tightly and write it to ``path`` (PNG at 130 dpi).

    Every text of the figure smaller than :data:`MIN_FONT_SIZE` is raised to it first, so
    legends and annotations stay readable at the saved size.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str
        The file to write; its suffix gives the format.

    Returns
    -------
    str
        ``path``.
    """
    from matplotlib.text import Text

    for text in fig.findobj(Text):
        if text.get_fontsize() < MIN_FONT_SIZE:
            text.set_fontsize(MIN_FONT_SIZE)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    return path


def follow(*args: Any, **kwargs: Any) -> w.Branch:
    """:func:`wrinkle_casadi.follow` that lets Ctrl-C stop the study.

    ``follow`` keeps an interrupted path and returns it (so ``wrinkle-casadi path`` can
    save it); inside a study an interruption should end the study instead, with the
    studies already finished kept on disk.

    Parameters
    ----------
    *args, **kwargs
        Those of :func:`wrinkle_casadi.follow`.

    Returns
    -------
    Branch
        The path, which ended otherwise than by an interruption.

    Raises
    ------
    KeyboardInterrupt
        If the path was interrupted.
    """
    branch = w.follow(*args, **kwargs)
    if branch.termination == "interrupted":
        raise KeyboardInterrupt
    return branch


def reference_case(nodes: int, **changes) -> w.Case:
    """The reference case of the studies (``docs/theory.md`` section 1).

    ``L = 8``, linear thickness ``M = 0.5``, ``delta = 1.5``, fluid weight ``rho = 0.2``.

    Parameters
    ----------
    nodes : int
        Mesh nodes.
    **changes
        Other fields of the :class:`~wrinkle_casadi.Case` (``energy="standard"``).

    Returns
    -------
    Case
        The case.

    Examples
    --------
    >>> reference_case(21, delta=1.2).delta, reference_case(21).fluid_density
    (1.2, 0.2)
    """
    fields = dict(aspect=8.0, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2, nodes=nodes)
    fields.update(changes)
    return w.Case(**fields)


def hoop_band(wrinkled: list[dict]) -> tuple[float, float]:
    """The span of the hoop-wrinkled intervals.

    Parameters
    ----------
    wrinkled : list of WrinkledInterval
        The intervals of one state.

    Returns
    -------
    (float, float)
        ``(start, end)`` in ``Z/L`` from the first hoop interval's start to the last one's
        end; NaN, NaN if there is none.

    Examples
    --------
    >>> hoop_band([{"start": 0.2, "end": 0.3, "kind": "slack"}, {"start": 0.5, "end": 1.0, "kind": "hoop"}])
    (0.5, 1.0)
    """
    hoop = [b for b in wrinkled if b["kind"] == "hoop"]
    if not hoop:
        return float("nan"), float("nan")
    return min(b["start"] for b in hoop), max(b["end"] for b in hoop)


def draw_meridian(ax, result, *, colour: str = "k", band_colour: str = HOOP_COLOUR, prestretch: bool = True,
                  fluid: bool = True, label: str | None = None, side: int = 0, lw: float = 1.4) -> None:
    """Draw the deformed meridian of ``result`` to scale in the ``(r, z)`` plane, wrinkled elements coloured.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    result : Result
        The equilibrium.
    colour : str
        Colour of the meridian.
    band_colour : str
        Colour of the elements that are not tense.
    prestretch : bool
        Whether to draw the pre-stretched meridian (dotted).
    fluid : bool
        Whether to shade the fluid below its level.
    label : str, optional
        Legend label of the meridian.
    side : {0, 1, -1}
        0 draws both halves (mirrored about the axis), +1 or -1 one half only.
    lw : float
        Line width of the meridian.
    """
    r, z = result.nodes["r"], result.nodes["z"]
    signs = (1, -1) if side == 0 else (side,)
    if prestretch and "r_prestretch" in result.nodes:
        for sign in signs:
            ax.plot(sign * result.nodes["r_prestretch"], result.nodes["z_prestretch"], ":", color="0.45", lw=0.9)
    if fluid and result.fluid_level is not None and result.fluid_level > 0:
        level = min(result.fluid_level, z[-1])
        below = z <= level
        zz = np.concatenate([z[below], [level]])
        rr = np.concatenate([r[below], [np.interp(level, z, r)]])
        left, right = (-rr, rr) if side == 0 else ((0 * rr, rr) if side > 0 else (-rr, 0 * rr))
        ax.fill_betweenx(zz, left, right, color="tab:cyan", alpha=0.3, lw=0)
        ax.plot([left[-1], right[-1]], [level, level], color="tab:cyan", lw=1.2)
    for sign in signs:
        ax.plot(sign * r, z, color=colour, lw=lw, label=label if sign == signs[0] else None)
    state = result.elements["state"]
    for e in np.flatnonzero(state != 0):
        for sign in signs:
            ax.plot(sign * r[e : e + 2], z[e : e + 2], color=band_colour, lw=4.5, solid_capstyle="butt", zorder=4)
    for k in (0, -1):
        x0 = -r[k] if side <= 0 else 0.0
        x1 = r[k] if side >= 0 else 0.0
        ax.plot([x0, x1], [z[k], z[k]], "k-", lw=2.5)
    ax.axvline(0, color="0.7", lw=0.6, ls="-.")


KIND_COLOURS = {"hoop": "tab:red", "meridional": "tab:blue", "slack": "tab:gray"}


def _overlap(a: dict, b: dict) -> bool:
    return a["kind"] == b["kind"] and a["start"] <= b["end"] + 1e-9 and b["start"] <= a["end"] + 1e-9


def draw_bands(ax, x: np.ndarray, wrinkled: list[list[dict]], colour: str | None = None, label: str | None = None,
               alpha: float = 0.4, lines: bool = True) -> None:
    """Draw the wrinkled intervals along a path as filled regions of ``Z/L`` against ``x``.

    Consecutive points are joined where two intervals of the same kind overlap (so a band
    that splits draws two regions from one).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    x : numpy.ndarray
        The abscissa of each point.
    wrinkled : list of list of WrinkledInterval
        The intervals at each point.
    colour : str, optional
        One colour for every kind (and then ``label`` for the legend); by default a colour
        by kind.
    label : str, optional
        The legend label with ``colour``.
    alpha : float
        Opacity of the regions.
    lines : bool
        Whether to draw each point's intervals as a thin vertical line too.
    """
    seen = set()
    for k, bands in enumerate(wrinkled):
        for band in bands:
            c = colour or KIND_COLOURS[band["kind"]]
            tag = label if colour else f"{band['kind']}-wrinkled"
            if lines:
                ax.plot([x[k]] * 2, [band["start"], band["end"]], color=c, lw=0.4, alpha=min(1.0, 2 * alpha))
            if tag not in seen:
                ax.fill([], [], color=c, alpha=alpha, lw=0, label=tag)  # the legend entry
            seen.add(tag)
            if k + 1 < len(wrinkled):
                for nxt in wrinkled[k + 1]:
                    if _overlap(band, nxt):
                        ax.fill([x[k], x[k + 1], x[k + 1], x[k]], [band["start"], nxt["start"], nxt["end"], band["end"]],
                                color=c, alpha=alpha, lw=0)


def legend_row(fig, row, handles: list, ncol: int | None = None, fontsize: float = 8.5) -> None:
    """Replace a row of axes (made for it, e.g. with ``height_ratios``) by one legend spanning it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    row : sequence of matplotlib.axes.Axes
        The axes of the row, removed.
    handles : list
        The legend's handles.
    ncol : int, optional
        Columns of the legend; one a handle by default.
    fontsize : float
        Font size of the legend.
    """
    spec = row[0].get_gridspec()
    index = row[0].get_subplotspec().rowspan.start
    for ax in row:
        ax.remove()
    holder = fig.add_subplot(spec[index, :])
    holder.axis("off")
    holder.legend(handles=handles, loc="center", ncol=ncol or len(handles), fontsize=fontsize, frameon=False)


VERDICT_STYLES = ("-", "--", ":")  # stable; unstable to some n >= 1 only; axisymmetrically unstable


def verdicts(negative: np.ndarray, critical: np.ndarray) -> np.ndarray:
    """Each point's verdict: 0 stable, 1 unstable to a wave number ``n >= 1`` only, 2 axisymmetrically unstable.

    Parameters
    ----------
    negative : array of int
        The axisymmetric negative eigenvalue count of each point (``<= 0``: stable).
    critical : array of int
        The critical wave number of each point (0: stable for every checked ``n``; -1:
        ``K_n`` not finite, not called stable).
    """
    negative, critical = np.asarray(negative), np.asarray(critical)
    return np.where(negative > 0, 2, np.where(critical != 0, 1, 0))


def draw_verdicts(ax, x: np.ndarray, y: np.ndarray, verdict: np.ndarray, colour: Any, label: str | None = None,
                  **style: Any) -> None:
    """A path drawn by its stability, in :data:`VERDICT_STYLES`.

    Each segment between neighbouring points takes the worse verdict of its two ends, so
    the line is continuous and a stretch is never drawn more stable than a point on it.
    The legend entry ``label`` is a solid line of the colour, whatever the verdicts.
    """
    segments = np.maximum(verdict[:-1], verdict[1:])
    start = 0
    for k in range(1, segments.size + 1):
        if k == segments.size or segments[k] != segments[start]:
            ax.plot(x[start : k + 1], y[start : k + 1], VERDICT_STYLES[int(segments[start])], color=colour, **style)
            start = k
    if label is not None:
        ax.plot([], [], "-", color=colour, label=label, **style)


def label_verdicts(ax, modes: int, control: str = "pressure control") -> None:
    """Legend entries of :func:`draw_verdicts`, naming the checked modes."""
    labels = (f"stable (n = 0..{modes})", f"unstable to folds (some n = 1..{modes})",
              f"axisymmetrically unstable ({control})")
    for style, label in zip(VERDICT_STYLES, labels):
        ax.plot([], [], style, color="k", label=label)


def fold_numbers(branch: w.Branch) -> dict:
    """Where a path checked per wave number is unstable to folds, as numbers.

    Parameters
    ----------
    branch : Branch
        A path followed with ``modes > 0``.

    Returns
    -------
    dict
        ``points``, ``unstable`` (points with a critical wave number ``n >= 1``),
        ``modes`` (the largest ``n`` checked) and, if any point is unstable, ``v_first``,
        ``v_last`` (the volume ratios of the first and last unstable points), ``n_min`` and
        ``n_max`` (the range of the critical wave numbers).
    """
    critical = np.asarray(branch.arrays["critical_wave_number"])
    v = np.asarray(branch.volume_ratio)
    unstable = critical > 0
    out = {"points": int(critical.size), "unstable": int(unstable.sum()), "modes": int(branch.modes_checked)}
    if unstable.any():
        out.update(v_first=float(v[unstable].min()), v_last=float(v[unstable].max()),
                   n_min=int(critical[unstable].min()), n_max=int(critical[unstable].max()))
    return out


def fold_summary(branch: w.Branch) -> str:
    """Where a path checked per wave number is unstable to folds, in words.

    Parameters
    ----------
    branch : Branch
        A path followed with ``modes > 0``.

    Returns
    -------
    str
        ``"unstable to folds at k of K points (V/Vpre a to b, critical n c to d)"``, or
        ``"stable to folds (n = 1..N) at all K points"``.
    """
    critical = np.asarray(branch.arrays["critical_wave_number"])
    v = np.asarray(branch.volume_ratio)
    unstable = critical > 0
    unassembled = int(np.sum(critical < 0))
    extra = f"; K_n not finite at {unassembled} points" if unassembled else ""
    if not unstable.any():
        if unassembled:
            return f"stable to folds (n = 1..{branch.modes_checked}) at {int(np.sum(critical == 0))} points{extra}"
        return f"stable to folds (n = 1..{branch.modes_checked}) at all {critical.size} points"
    return (f"unstable to folds at {int(unstable.sum())} of {critical.size} points (V/Vpre {v[unstable].min():.2f} "
            f"to {v[unstable].max():.2f}, critical n {int(critical[unstable].min())} to "
            f"{int(critical[unstable].max())}){extra}")


# ---------------------------------------------------------------------- the studies page
# Each study's ``section(result, figures)`` returns its part of ``docs/studies.md``, built
# from the numbers of a run (``result`` is ``<name>.json`` as read back); these helpers
# format them alike.

def image(figures: str, file: str, alt: str) -> str:
    """A Markdown image of ``figures/file``."""
    return f"![{alt}]({figures}/{file})"


def joined(items: Sequence[str], last: str = "and") -> str:
    """``"a, b and c"``."""
    items = list(items)
    if len(items) <= 1:
        return "".join(items)
    return ", ".join(items[:-1]) + f" {last} " + items[-1]


def span(interval: Sequence[float] | None, digits: int = 3) -> str:
    """``"[0.858, 1]"`` for a ``(start, end)`` pair in ``Z/L`` (ends at 0 or 1 shown bare); ``"none"`` for NaN or None."""
    if interval is None or any(x is None or x != x for x in interval):
        return "none"

    def end(x: float) -> str:
        return f"{x:.0f}" if abs(x - round(x)) < 0.5 * 10.0 ** -digits and round(x) in (0, 1) else f"{x:.{digits}f}"

    return f"[{end(interval[0])}, {end(interval[1])}]"


def folds_text(folds: Mapping[str, Any], what: str = "points") -> str:
    """``"51 of 58 points (V/Vpre 1.19 to 25.0, critical n 9 to 62)"`` or ``"none of 20 points"`` from :func:`fold_numbers`."""
    if not folds["unstable"]:
        return f"none of {folds['points']} {what}"
    waves = f"{folds['n_min']}" if folds["n_min"] == folds["n_max"] else f"{folds['n_min']} to {folds['n_max']}"
    return (f"{folds['unstable']} of {folds['points']} {what} (`V/Vpre` {folds['v_first']:.2f} to {folds['v_last']:.2f}, "
            f"critical `n` {waves})")


def sci(value: float) -> str:
    """``1e-8`` for ``1e-08``: a tolerance as the docs write it."""
    mantissa, exponent = f"{value:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def run_line(result: Mapping[str, Any], name: str, extra: str = "") -> str:
    """The closing line of a section: how to run the study, and this run's time."""
    seconds = result.get("seconds")
    took = f" This run: {result['nodes']} nodes, {seconds:.0f} s" if seconds is not None else f" This run: {result['nodes']} nodes"
    return f"Run: `wrinkle-casadi study {name}`{extra}.{took}."
