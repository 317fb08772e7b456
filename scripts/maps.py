"""Maps over two parameters, drawn from sweep datasets: where the membrane wrinkles, where its pressure peaks.

1. ``fill``: the wrinkled extent (total length of the wrinkled intervals, in units of
   ``L``) over the pre-stretch ``delta`` and the fill level ``z_w`` (reference case
   ``L = 8, M = 0.5, rho = 0.2``; fluid-level paths).
2. ``gas``: the wrinkled extent over the thickness parameter ``M`` and the gas volume
   ``V/Vpre`` (volume-controlled gas paths, ``delta = 1.5``).
3. ``limit``: the limit (first maximum) pressure of gas inflation over ``delta`` and
   ``M`` (pressure paths of a fixed-end tube, ``L = 8``, to ``V/Vpre = 25``).

Each map is one path sweep (``wrinkle_casadi.run_sweep``) into its own folder under
``--sweeps``, a case per value of the swept parameters.  The extent maps name the loads
of their second axis as the sweep's named loads (``at_fluid_level``,
``at_volume_ratio``), so each path's state is interpolated onto that fixed grid of loads
by the sweep itself (docs/sweeps.md, section 3); the limit map reads the
``limit_pressure`` column.  The maps are drawn from the sweeps' datasets
(``wrinkle_casadi.sweep.load``, ``sweep.nc``), at the grid's own resolution:
``pcolormesh`` with Gouraud shading between four valid neighbouring grid points, and
the nearest grid point's value in a cell next to a point without a value.  'none' (no
wrinkles at that load, or no maximum along the path) is grey, a load the path does not
reach is white, a failed case is hatched.

A rerun in the same ``--sweeps`` folder computes only the cases not finished there.
``--quick`` uses a coarse grid.  Writes three PNGs and ``maps.md`` (the numbers that
docs/sweeps.md refers to) to ``--outdir``.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.sweep import load, parse_spec

NONE_COLOUR = "#a6a6a6"  # a neutral grey: in neither colormap below
FIGURES = {"fill": "map_extent_delta_level.png", "gas": "map_extent_M_volume.png",
           "limit": "map_limit_pressure.png"}


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        _fail(message)


def _fail(message: str) -> None:
    print(f"maps.py: error: {message}", file=sys.stderr)
    raise SystemExit(2)


def _values(start: float, stop: float, step: float) -> list[float]:
    """``start, start + step, ..., stop`` as floats with short decimal forms (they name the cases)."""
    count = int(round((stop - start) / step)) + 1
    return [round(start + k * step, 10) for k in range(count)]


def specs(nodes: int, quick: bool) -> dict[str, dict]:
    """The three sweeps (the tables of a sweep file), by map name.

    Parameters
    ----------
    nodes : int
        The mesh of every case.
    quick : bool
        A coarse grid.

    Returns
    -------
    dict
        ``fill``, ``gas`` and ``limit``: ``{"base", "grid", "run"}`` each.
    """
    # from delta = 1.05: the unstretched tube filled from its slack corner (delta = 1) has a
    # near-singular Jacobian at the first fluid and the path stalls there
    deltas = [1.05, 1.4, 1.7, 2.0] if quick else _values(1.05, 2.0, 0.05)
    levels = _values(0.0, 12.0, 0.5 if quick else 0.1)
    thicknesses = [0.5, 1.0, 1.5] if quick else _values(0.3, 1.7, 0.025)
    # from just above the pre-stretched state: its V/Vpre is 1 only to rounding, so a
    # named load of exactly 1 may not be reached
    volumes = _values(1.25, 4.0, 0.25) if quick else _values(1.025, 4.0, 0.025)
    limit_deltas = [1.0, 1.3, 1.7] if quick else _values(1.0, 1.7, 0.05)
    limit_ms = [0.5, 1.0, 1.5] if quick else _values(0.5, 1.5, 0.05)
    return {
        "fill": {"base": {"aspect": 8, "M": 0.5, "fluid_density": 0.2, "nodes": nodes},
                 "grid": {"delta": deltas},
                 "run": {"kind": "path", "control": "fluid-level", "max_volume_ratio": 16.0, "max_steps": 400,
                         "at_fluid_level": levels}},
        "gas": {"base": {"aspect": 8, "delta": 1.5, "nodes": nodes},
                "grid": {"M": thicknesses},
                "run": {"kind": "path", "control": "volume", "max_volume_ratio": 4.2, "max_steps": 400,
                        "at_volume_ratio": volumes}},
        "limit": {"base": {"aspect": 8, "end": "fixed", "nodes": nodes},
                  "grid": {"delta": limit_deltas, "M": limit_ms},
                  "run": {"kind": "path", "control": "pressure", "max_volume_ratio": 25.0, "max_steps": 400}},
    }


def _failed(data, rows: str, columns: str | None = None) -> np.ndarray:
    """Where the case failed (or did not run), over ``(rows, columns)`` of ``data``."""
    bad = np.array([t.startswith("failed") or t == "not run" for t in data["termination"].values.ravel()])
    bad = bad.reshape(data["termination"].shape)
    if columns is not None and columns not in data["termination"].dims:
        bad = np.repeat(bad[:, None], data.sizes[columns], axis=1)
    return bad


def extent_map(data, parameter: str, quantity: str) -> dict:
    """The wrinkled extent over ``(parameter, quantity)`` from a path sweep's dataset.

    Parameters
    ----------
    data : xarray.Dataset
        The sweep's dataset (:func:`wrinkle_casadi.sweep.load`), with named loads of ``quantity``.
    parameter : str
        The swept key (the map's rows).
    quantity : str
        The named load (the map's columns).

    Returns
    -------
    dict
        ``x`` (the loads), ``y`` (the parameter's values), ``z`` (the extent, rows ``y``),
        and the masks ``none`` (reached, no wrinkles), ``blank`` (not reached) and
        ``failed`` (the case failed).
    """
    z = data[f"band_extent@{quantity}"].transpose(parameter, quantity).values.astype(float)
    failed = _failed(data, parameter, quantity)
    return {"x": data[quantity].values, "y": data[parameter].values, "z": z, "none": (z == 0.0) & ~failed,
            "blank": np.isnan(z) & ~failed, "failed": failed}


def limit_map(data, rows: str, columns: str) -> dict:
    """The limit pressure over ``(rows, columns)`` from a pressure-path sweep's dataset.

    Returns
    -------
    dict
        ``x``, ``y``, ``z`` as :func:`extent_map`; ``none`` where the path has no maximum,
        ``blank`` nowhere, ``failed`` where the case failed.
    """
    z = data["limit_pressure"].transpose(rows, columns).values.astype(float)
    failed = _failed(data.transpose(rows, columns), rows)
    return {"x": data[columns].values, "y": data[rows].values, "z": z, "none": np.isnan(z) & ~failed,
            "blank": np.zeros_like(failed), "failed": failed}


def _edges(values: np.ndarray) -> np.ndarray:
    """The edges of the grid points' nearest cells: the midpoints, and the outer grid points."""
    return np.concatenate([values[:1], (values[1:] + values[:-1]) / 2, values[-1:]])


def draw(grid: dict, path: str, *, xlabel: str, ylabel: str, title: str, label: str, cmap: str,
         none_label: str, blank_label: str = "", vmin: float | None = None, vmax: float | None = None,
         contours: bool = False, nodes: bool = False, line: tuple | None = None):
    """One map as a PNG: values in ``cmap``, 'none' grey, not reached white, failed hatched.

    Gouraud shading between four neighbouring grid points that all have a value; the
    nearest grid point's value (or 'none') in a cell next to one without.  ``contours``
    draws labelled contour lines, ``nodes`` marks the grid points, ``line`` is ``(x, y,
    label)`` of a curve drawn over the map.  Returns the ``Figure``.
    """
    import matplotlib
    from matplotlib.colors import ListedColormap, Normalize
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch, Rectangle

    x, y, z = grid["x"], grid["y"], grid["z"]
    valued = np.isfinite(z) & ~grid["none"] & ~grid["failed"]
    values = np.ma.masked_where(~valued, z)
    finite = z[valued]
    norm = Normalize(vmin=finite.min() if vmin is None else vmin, vmax=finite.max() if vmax is None else vmax)
    with matplotlib.rc_context({"font.size": 10, "axes.titlesize": 10, "axes.labelsize": 10,
                                "legend.fontsize": 9, "xtick.labelsize": 9, "ytick.labelsize": 9}):
        fig = Figure(figsize=(6.0, 4.6), layout="constrained")
        ax = fig.subplots()
        ax.set_facecolor("white")
        ax.pcolormesh(x, y, values, shading="nearest", cmap=cmap, norm=norm, rasterized=True)
        if grid["none"].any():
            ax.pcolormesh(x, y, np.ma.masked_where(~grid["none"], np.ones_like(z)), shading="nearest",
                          cmap=ListedColormap([NONE_COLOUR]), vmin=0, vmax=2, rasterized=True)
        if grid["failed"].any():  # the failed points' nearest cells, hatched
            xe, ye = _edges(x), _edges(y)
            for i, j in zip(*np.nonzero(grid["failed"])):
                ax.add_patch(Rectangle((xe[j], ye[i]), xe[j + 1] - xe[j], ye[i + 1] - ye[i], facecolor="white",
                                       edgecolor="0.3", hatch="xx", linewidth=0, zorder=3))
        mesh = ax.pcolormesh(x, y, values, shading="gouraud", cmap=cmap, norm=norm, rasterized=True)
        if contours and finite.size > 3:
            lines = ax.contour(x, y, values, levels=8, colors="k", linewidths=0.6)
            ax.clabel(lines, fontsize=9, fmt="%.2f")
        if nodes:
            gx, gy = np.meshgrid(x, y)
            ax.plot(gx.ravel(), gy.ravel(), ".", color="k", markersize=1.5, alpha=0.5)
        handles = [Patch(facecolor=NONE_COLOUR, edgecolor="k", linewidth=0.5, label=none_label)]
        if grid["blank"].any() and blank_label:
            handles.append(Patch(facecolor="white", edgecolor="k", linewidth=0.5, label=blank_label))
        if grid["failed"].any():
            handles.append(Patch(facecolor="white", edgecolor="k", hatch="xx", linewidth=0.5, label="case failed"))
        if line is not None:
            lx, ly, llabel = line
            (curve,) = ax.plot(lx, ly, "--", color="k", linewidth=1.0, label=llabel)
            handles.append(curve)
        ax.set_xlim(x[0], x[-1])  # the grid's hull: nothing drawn beyond the outer grid points
        ax.set_ylim(y[0], y[-1])
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 3), frameon=False)
        fig.savefig(path, dpi=150)
    return fig


def _cell(value: float) -> str:
    return "none" if not np.isfinite(value) else f"{value:.4f}"


def numbers(maps: dict, datasets: dict, nodes: int) -> str:
    """The Markdown page of the maps' numbers (``maps.md``), all read from the datasets."""
    fill, gas, limit = datasets["fill"], datasets["gas"], datasets["limit"]
    out = ["# Numbers of the maps", "",
           f"Written by `scripts/maps.py` ({nodes} nodes) from the sweeps' datasets; docs/sweeps.md, section 8.", ""]
    out += ["## Wrinkled extent over pre-stretch and fill level", "",
            f"{fill.sizes['delta']} pre-stretches x {fill.sizes['fluid_level']} fill levels. The maximum fill level "
            "of each path (`limit_fluid_level`, the white edge of the map) and the wrinkled extent at the last "
            "fill level of the map before it:", "",
            "| delta | maximum fill level | extent at the last level before it |", "|---|---|---|"]
    extent = fill["band_extent@fluid_level"].transpose("delta", "fluid_level").values
    for i, delta in enumerate(fill["delta"].values):
        reached = np.flatnonzero(np.isfinite(extent[i]))
        last = extent[i, reached[-1]] if reached.size else np.nan
        out.append(f"| {delta:g} | {_cell(float(fill['limit_fluid_level'].values[i]))} | {_cell(last)} |")
    none = maps["fill"]["none"]
    out += ["", f"Grid points without wrinkles (grey): {int(none.sum())} of {none.size}.", ""]
    g = maps["gas"]
    mirror = g["z"][::-1]
    symmetric = np.allclose(g["y"] + g["y"][::-1], 2.0)
    out += ["## Wrinkled extent over thickness parameter and gas volume", "",
            f"{gas.sizes['M']} values of M x {gas.sizes['volume_ratio']} volumes. Grid points without wrinkles "
            f"(grey): {int(g['none'].sum())} of {g['none'].size}; the values of M without wrinkles at every volume "
            f"of the map (from V/Vpre = {g['x'][0]:g}): "
            + (", ".join(f"{m:g}" for m, row in zip(g["y"], g["none"]) if row.all()) or "none") + "."]
    if symmetric:
        both = np.isfinite(g["z"]) & np.isfinite(mirror)
        out.append(f"Largest difference of the extent between M and 2 - M: {np.abs(g['z'] - mirror)[both].max():.2g}.")
    out += ["", "## Limit pressure over pre-stretch and thickness parameter", "",
            "`p_max A_0 / (C_1 H_0)`; none: no maximum along the path up to V/Vpre = 25.", "",
            "| delta | " + " | ".join(f"M = {m:g}" for m in limit["M"].values) + " |",
            "|---|" + "---|" * limit.sizes["M"]]
    values = maps["limit"]["z"]
    for i, delta in enumerate(limit["delta"].values):
        out.append(f"| {delta:g} | " + " | ".join(_cell(v) for v in values[i]) + " |")
    out += ["", "`V/Vpre` at the maximum (`limit_volume_ratio`):", "",
            "| delta | " + " | ".join(f"M = {m:g}" for m in limit["M"].values) + " |",
            "|---|" + "---|" * limit.sizes["M"]]
    volumes = limit["limit_volume_ratio"].transpose("delta", "M").values
    for i, delta in enumerate(limit["delta"].values):
        out.append(f"| {delta:g} | " + " | ".join("none" if not np.isfinite(v) else f"{v:.2f}" for v in volumes[i])
                   + " |")
    lm = maps["limit"]["y"], maps["limit"]["x"]
    if np.allclose(lm[1] + lm[1][::-1], 2.0):
        both = np.isfinite(values) & np.isfinite(values[:, ::-1])
        same_none = bool((np.isnan(values) == np.isnan(values[:, ::-1])).all())
        out += ["", f"Largest difference between M and 2 - M: {np.abs(values - values[:, ::-1])[both].max():.2g}; "
                f"'none' at the same points for M and 2 - M: {'yes' if same_none else 'no'}."]
    return "\n".join(out) + "\n"


def main(argv=None) -> dict:
    """Run the three sweeps, draw the maps from their datasets, write ``maps.md``.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir``, ``--sweeps``, ``--nodes``, ``--workers``, ``--quick``; ``None`` reads ``sys.argv``.

    Returns
    -------
    dict
        ``maps`` (name -> the arrays drawn: ``x``, ``y``, ``z``, ``none``, ``blank``,
        ``failed``), ``sweeps`` (name -> its folder), ``figures`` (name -> PNG) and
        ``failed`` (name -> the ids of failed cases).
    """
    parser = _Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--outdir", default=os.path.join("docs", "figures"), help="the PNGs and maps.md")
    parser.add_argument("--sweeps", default=os.path.join("results", "maps"), help="the sweeps' folders")
    parser.add_argument("--nodes", type=int, default=41)
    parser.add_argument("--workers", type=int, default=None, help="local worker processes (default: the CPUs)")
    parser.add_argument("--quick", action="store_true", help="a coarse grid")
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        _fail(f"--workers must be an integer >= 1, got {args.workers}")
    try:
        tables = specs(args.nodes, args.quick)
        for table in tables.values():  # every case checked before anything runs
            parse_spec(table)
        os.makedirs(args.outdir, exist_ok=True)
        folders, failed = {}, {}
        for name, table in tables.items():
            folders[name] = os.path.join(args.sweeps, name)
            report = w.run_sweep(table, folders[name], workers=args.workers)
            failed[name] = sorted(report.failed)
            print(f"{name}: {len(report.computed)} computed, {len(report.skipped)} finished earlier, "
                  f"{len(report.failed)} failed ({folders[name]})")
    except w.InputError as exc:
        _fail(str(exc))
    datasets = {name: load(folder) for name, folder in folders.items()}
    maps = {"fill": extent_map(datasets["fill"], "delta", "fluid_level"),
            "gas": extent_map(datasets["gas"], "M", "volume_ratio"),
            "limit": limit_map(datasets["limit"], "delta", "M")}
    figures = {name: os.path.join(args.outdir, file) for name, file in FIGURES.items()}
    fill = datasets["fill"]
    draw(maps["fill"], figures["fill"], xlabel=r"fill level $z_w/A_0$", ylabel=r"pre-stretch $\delta$",
         title=rf"Fluid filling ($L = 8$, $M = 0.5$, $\rho = 0.2$, {args.nodes} nodes)",
         label=r"wrinkled length / $L$", cmap="viridis", vmin=0.0, vmax=1.0, none_label="no wrinkles",
         blank_label="fill level not reached", line=(fill["limit_fluid_level"].values, fill["delta"].values,
                                                     "maximum fill level"))
    draw(maps["gas"], figures["gas"], xlabel=r"gas volume $V/V_\mathrm{pre}$", ylabel=r"thickness parameter $M$",
         title=rf"Gas inflation under volume control ($L = 8$, $\delta = 1.5$, {args.nodes} nodes)",
         label=r"wrinkled length / $L$", cmap="viridis", vmin=0.0, vmax=1.0, none_label="no wrinkles",
         blank_label="volume not reached")
    draw(maps["limit"], figures["limit"], xlabel=r"thickness parameter $M$", ylabel=r"pre-stretch $\delta$",
         title=rf"Pressure maximum of gas inflation ($L = 8$, fixed ends, {args.nodes} nodes)",
         label=r"limit pressure $p_\mathrm{max} A_0 / (C_1 H_0)$", cmap="plasma",
         none_label=r"no maximum up to $V/V_\mathrm{pre} = 25$", contours=True, nodes=True)
    with open(os.path.join(args.outdir, "maps.md"), "w") as handle:
        handle.write(numbers(maps, datasets, args.nodes))
    if any(failed.values()):
        print(f"failed cases (hatched): {failed}")
    return {"maps": maps, "sweeps": folders, "figures": figures, "failed": failed}


if __name__ == "__main__":
    main()
