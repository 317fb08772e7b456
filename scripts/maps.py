"""Maps over two parameters: where the membrane wrinkles, and where its pressure maximum lies.

1. The wrinkled extent (total length of the wrinkled intervals, in units of L) over the
   pre-stretch ``delta`` and the fill level ``z_w`` (reference case, fluid-level paths).
2. The wrinkled extent over the thickness parameter ``M`` and the gas volume ``V/Vpre``
   (volume-controlled gas paths, ``delta = 1.5``).
3. The limit (maximum) pressure of the gas path over ``delta`` and ``M`` (pressure paths
   of a fixed-end tube, ``L = 8``); white where the path has no maximum up to
   ``V/Vpre = 25``.

Each map is a grid of one-parameter paths; between path points the extent is
interpolated linearly in the path's load.  ``--nodes`` sets the mesh (41 by default:
the band edges move by less than one element between 41 and 81 nodes, docs/studies.md),
``--quick`` uses a coarse grid.  Writes ``maps.npz`` and three PNGs to ``--outdir``.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

import wrinkle_casadi as w


def extent(bands: list[dict]) -> float:
    """Total length of the wrinkled intervals, in units of ``L``.

    Parameters
    ----------
    bands : list of WrinkledInterval
        The intervals of one state.

    Returns
    -------
    float
        The sum of their lengths.
    """
    return float(sum(b["end"] - b["start"] for b in bands))


def extent_map(cases, control, axis, value_of, bound):
    """One row of a map a case: the wrinkled extent along its path, interpolated onto ``axis``.

    Only the stable part of each path counts: up to the first point where its abscissa
    turns back.

    Parameters
    ----------
    cases : iterable of Case
        The rows of the map.
    control : str
        The control of the paths.
    axis : numpy.ndarray
        The abscissa of the map.
    value_of : callable
        ``value_of(branch)`` gives the abscissa of a path's points.
    bound : float
        The bound on ``V/Vpre`` of the paths.

    Returns
    -------
    numpy.ndarray
        ``(len(cases), len(axis))``; NaN beyond a path's end.
    """
    rows = []
    for case in cases:
        branch = w.follow(w.Membrane(case), control, max_volume_ratio=bound, max_steps=400, ds_max=0.3)
        x = value_of(branch)
        e = np.array([extent(b) for b in branch.wrinkled])
        # the stable part of the path: up to the first point where the load turns back
        turns = np.flatnonzero(np.diff(x) <= 0)
        stop = turns[0] + 1 if turns.size else x.size
        rows.append(np.interp(axis, x[:stop], e[:stop], right=np.nan))
    return np.array(rows)


def main(argv=None) -> dict:
    """Compute the three maps, write ``maps.npz`` and the figures.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir``, ``--nodes``, ``--quick``; ``None`` reads ``sys.argv``.

    Returns
    -------
    dict
        The limit pressures and the number of cases without a maximum.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--outdir", default=os.path.join("docs", "figures"))
    parser.add_argument("--nodes", type=int, default=41)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args(argv)
    os.makedirs(args.outdir, exist_ok=True)
    n = 4 if args.quick else 9
    # from delta = 1.05: the unstretched tube filled from its slack corner (delta = 1) has a
    # near-singular Jacobian at the first fluid and the path stalls there
    deltas = np.linspace(1.05, 2.0, n)
    thicknesses = np.linspace(0.3, 1.7, n)
    levels = np.linspace(0.0, 12.0, 121)
    volumes = np.linspace(1.0, 4.0, 121)

    fluid = [w.Case(nodes=args.nodes, delta=d, thickness=w.LinearThickness(0.5), fluid_density=0.2) for d in deltas]
    level_map = extent_map(fluid, "fluid-level", levels, lambda b: b.arrays["fluid_level"], 12.0)
    gas = [w.Case(nodes=args.nodes, delta=1.5, thickness=w.LinearThickness(m)) for m in thicknesses]
    volume_map = extent_map(gas, "volume", volumes, lambda b: b.arrays["volume_ratio"], 4.2)

    limit_deltas = np.linspace(1.0, 1.6, 4 if args.quick else 7)
    limit_ms = np.linspace(0.5, 1.5, 3 if args.quick else 5)
    limits = np.full((limit_deltas.size, limit_ms.size), np.nan)
    for i, d in enumerate(limit_deltas):
        for j, m in enumerate(limit_ms):
            branch = w.follow(w.Membrane(w.Case(nodes=args.nodes, delta=d, thickness=w.LinearThickness(m))),
                            "pressure", max_volume_ratio=25.0, max_steps=400)
            maxima = [lp["pressure"] for lp in branch.limit_points if lp["kind"] == "maximum"]
            if maxima:
                limits[i, j] = maxima[0]
    np.savez(os.path.join(args.outdir, "maps.npz"), deltas=deltas, levels=levels, level_map=level_map,
             thicknesses=thicknesses, volumes=volumes, volume_map=volume_map, limit_deltas=limit_deltas,
             limit_ms=limit_ms, limits=limits)

    from matplotlib.figure import Figure

    def draw(x, y, z, xlabel, ylabel, title, label, name, vmin=0.0):
        fig = Figure(figsize=(6.4, 4.6))
        ax = fig.subplots()
        mesh = ax.pcolormesh(x, y, z, shading="nearest", cmap="magma_r", vmin=vmin)
        fig.colorbar(mesh, ax=ax, label=label)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(args.outdir, name), dpi=120)

    draw(levels, deltas, level_map, r"fill level $z_w/A_0$", r"pre-stretch $\delta$",
         f"wrinkled extent, fluid filling (L = 8, M = 0.5, rho = 0.2, {args.nodes} nodes)",
         "wrinkled length / L", "map_extent_delta_level.png")
    draw(volumes, thicknesses, volume_map, r"gas volume $V/V_{pre}$", "thickness parameter $M$",
         rf"wrinkled extent, gas (L = 8, $\delta$ = 1.5, {args.nodes} nodes)", "wrinkled length / L",
         "map_extent_M_volume.png")
    draw(limit_ms, limit_deltas, limits, "thickness parameter $M$", r"pre-stretch $\delta$",
         f"pressure maximum of gas inflation (L = 8, fixed ends, {args.nodes} nodes)\n"
         "white: no maximum up to V/Vpre = 25", r"$p_{max} A_0 / (C_1 H_0)$", "map_limit_pressure.png",
         vmin=None)
    summary = {"limit_pressure": limits.tolist(), "no_maximum": int(np.isnan(limits).sum())}
    print(summary)
    return summary


if __name__ == "__main__":
    main()
