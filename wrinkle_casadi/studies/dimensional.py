"""The reference case in millimetres, kilopascals and millilitres: filling the membrane with water.

Question
--------
What does the reference membrane do, in laboratory units, while it is filled with water:
at each fill level, what is the pressure at the bottom, how much water is in it, where is
the wrinkled band (on the undeformed membrane and in the deformed shape) and how wide
does it bulge?

Setup
-----
The COMSOL application model taken from the paper (``docs/theory.md`` section 1): a Mooney-Rivlin
cylinder of radius ``A0 = 10 mm``, height ``L0 = 80 mm`` and mean thickness
``H0 = 0.1 mm``, thickness ``H0 (M + 2 (1 - M) Z/L0)`` with ``M = 0.5`` (thicker at the
top), stretched axially by ``delta = 1.5`` (to 120 mm; uniform-tension pre-stretch), its
ends glued to rigid disks, then filled with water (1000 kg/m^3, ``g = 9.81 m/s^2``) from
the bottom, open to the air at the surface.  The moduli are options (``--c1-mpa``, default
0.05; ``--c2-mpa``, default 0.005, so ``alpha = C2/C1 = 0.1``).  With the defaults the
scales are: pressure ``C1 H0/A0 = 0.5 kPa``, volume ``A0^3 = 1 ml``, fluid weight
``rho = rho_w g A0^2/(C1 H0) = 0.1962``.

Numerical choices
-----------------
* Mesh 81 nodes by default: the band edges of the reference case lie within a fraction
  of an element length (1 mm of the undeformed membrane at 81 nodes) of the 641-node
  ones (the ``mesh_convergence`` section of ``docs/studies.md`` gives the differences).
* The fill table: one Newton solve under level control per fill level, every 5 mm, up to
  the level maximum.  Filling is really volume-controlled (water is poured in), and the
  level has a maximum (a limit point of the level-controlled path): beyond it the level
  falls while water is added and the membrane bulges.  The level-controlled arclength
  path locates that maximum; a fluid-volume path (to ``V/Vpre = 12``) gives the states
  past it, saved as a second table.
* Results are converted by ``Result.dimensional``: lengths in mm, pressures in kPa,
  volumes in ml.  Band edges are given on the undeformed membrane (``Z`` in mm, 0 to
  80) and in the deformed shape (height ``z`` in mm, 0 to 120, interpolated linearly
  between nodes).
* Stability: every solved level and every point of the fluid-volume path is checked
  axisymmetrically and against the wave numbers ``n = 1..64`` (``docs/theory.md``
  section 13.5); the tables carry ``axisymmetric_stable``, ``critical_wave_number`` and
  ``stable`` (both).
* Check: the bottom pressure must be the hydrostatic ``rho_w g h`` of the fill level
  ``h``, whatever the membrane does.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common
from wrinkle_casadi.studies.common import follow

NAME = "dimensional"
QUESTION = ("The reference case in mm, kPa and ml: bottom pressure, water volume, wrinkled band and bulge at each "
            "fill level while the pre-stretched membrane is filled with water.")

RADIUS_MM, LENGTH_MM, THICKNESS_MM = 10.0, 80.0, 0.1
WATER_KG_M3, GRAVITY = 1000.0, 9.81
M, DELTA = 0.5, 1.5
STEP_MM = 5.0
PROFILE_LEVELS_MM = (20.0, 40.0, 60.0, 80.0)
VOLUME_BOUND = 12.0  # the fluid-volume path ends at V/Vpre = 12
TABLE_LEVELS_MM = (10.0, 20.0, 40.0, 60.0, 80.0, 90.0, 95.0)  # the rows of the page's table


def parse(argv) -> argparse.Namespace:
    """Parse ``--outdir``, ``--nodes`` and the two moduli ``--c1-mpa``, ``--c2-mpa``, and make the folder.

    Parameters
    ----------
    argv : sequence of str or None
        The arguments; ``None`` reads ``sys.argv``.

    Returns
    -------
    argparse.Namespace
        ``outdir``, ``nodes``, ``c1_mpa``, ``c2_mpa``.

    Raises
    ------
    SystemExit
        For bad arguments, ``--nodes`` below 5, ``C1 <= 0`` or ``C2 < 0``.
    """
    parser = argparse.ArgumentParser(prog=NAME, description=QUESTION)
    parser.add_argument("--outdir", default=os.path.join("results", NAME), help="folder for data and figures")
    parser.add_argument("--nodes", type=int, default=81, help="mesh nodes (default 81; fewer for a quick run)")
    parser.add_argument("--c1-mpa", type=float, default=0.05, help="Mooney-Rivlin C1 [MPa] (default 0.05)")
    parser.add_argument("--c2-mpa", type=float, default=0.005, help="Mooney-Rivlin C2 [MPa] (default 0.005)")
    args = parser.parse_args(list(argv) if argv is not None else None)
    if not 5 <= args.nodes <= w.MAX_NODES:
        parser.error(f"--nodes must be an integer from 5 to {w.MAX_NODES}, got {args.nodes}")
    if not np.isfinite(args.c1_mpa) or args.c1_mpa <= 0:
        parser.error(f"--c1-mpa must be positive, got {args.c1_mpa}")
    if not np.isfinite(args.c2_mpa) or args.c2_mpa < 0:
        parser.error(f"--c2-mpa must be >= 0, got {args.c2_mpa}")
    os.makedirs(args.outdir, exist_ok=True)
    return args


def sampled_maximum(branch, membrane: w.Membrane) -> list[dict]:
    """The level maximum of a fluid-volume path, from the vertex of a parabola.

    The parabola in the load passes through the highest sampled level and its two
    neighbours; used when the level path steps over its fold.

    Parameters
    ----------
    branch : Branch
        A ``fluid-volume`` path.
    membrane : Membrane
        Its membrane (for ``Vpre``).

    Returns
    -------
    list of dict
        One limit point (``kind``, ``fluid_level``, ``volume_ratio``, ``fluid_volume_ratio``,
        ``pressure``), or none if the highest level is an end of the path or the parabola
        opens upwards.
    """
    level, load = branch.arrays["fluid_level"], branch.arrays["load"]
    k = int(np.argmax(level))
    if not 0 < k < level.size - 1:
        return []
    a, b, c = np.polyfit(load[k - 1 : k + 2], level[k - 1 : k + 2], 2)
    if a >= 0:
        return []
    vertex = -b / (2 * a)
    ratio = np.interp(vertex, load, branch.arrays["volume_ratio"])
    return [{"kind": "maximum", "fluid_level": float(c - b * b / (4 * a)), "volume_ratio": float(ratio),
             "fluid_volume_ratio": float(vertex / membrane.prestretch_volume), "pressure": 0.0}]


def deformed_height(result_nodes: dict, position: float) -> float:
    """Deformed height ``z`` of the material point at the undeformed ``position``, in units of ``A0``.

    Parameters
    ----------
    result_nodes : dict
        ``Z`` and ``z`` of the nodes.
    position : float
        The undeformed position ``Z``.

    Returns
    -------
    float
        ``z`` by linear interpolation of ``z(Z)``.
    """
    return float(np.interp(position, result_nodes["Z"], result_nodes["z"]))


def row_of(result: w.Result, dims: w.Dimensions) -> dict:
    """One fill level of the table, in mm, kPa and ml.

    Parameters
    ----------
    result : Result
        The equilibrium at the level.
    dims : Dimensions
        The units.

    Returns
    -------
    dict
        Fill level, bottom and hydrostatic pressure, water and membrane volume, the band
        edges on the undeformed (``Z``) and deformed (``z``) membrane, the largest radius and
        its height, the top, the stability, and the profile in mm.
    """
    d = result.dimensional(dims)
    bands = d["wrinkled_mm"]
    length = result.case["aspect"]
    a0 = dims.radius_mm
    height = {"Z": result.nodes["Z"], "z": result.nodes["z"]}
    edges = [{"start_Z_mm": b["start"], "end_Z_mm": b["end"], "kind": b["kind"],
              "start_z_mm": deformed_height(height, b["start"] / a0) * a0,
              "end_z_mm": deformed_height(height, b["end"] / a0) * a0} for b in bands]
    level_mm = d["fluid_level_mm"]
    return {"fill_level_mm": level_mm, "bottom_pressure_kpa": d["bottom_pressure_kpa"],
            "hydrostatic_kpa": WATER_KG_M3 * dims.gravity_m_s2 * level_mm * 1e-3 * 1e-3,
            "fluid_volume_ml": d["fluid_volume_ml"], "membrane_volume_ml": d["volume_ml"],
            "band_start_Z_mm": edges[0]["start_Z_mm"] if edges else None,
            "band_end_Z_mm": edges[-1]["end_Z_mm"] if edges else None,
            "band_start_z_mm": edges[0]["start_z_mm"] if edges else None,
            "band_end_z_mm": edges[-1]["end_z_mm"] if edges else None,
            "bands": edges, "max_radius_mm": d["max_radius_mm"],
            "max_radius_height_mm": float(result.nodes["z"][np.argmax(result.nodes["r"])]) * a0,
            "top_mm": d["top_position_mm"], "axisymmetric_stable": result.stability.axisymmetric_stable,
            "critical_wave_number": result.stability.critical_wave_number, "stable": result.stability.stable,
            "profile": {"r_mm": result.nodes["r"] * a0, "z_mm": result.nodes["z"] * a0,
                        "Z_mm": result.nodes["Z"] * a0, "state": result.elements["state"],
                        "r_pre_mm": result.nodes["r_prestretch"] * a0, "z_pre_mm": result.nodes["z_prestretch"] * a0,
                        "Z_L": length}}


def main(argv=None) -> dict:
    """Fill the reference membrane with water, in units: solves every 5 mm and two paths.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir``, ``--nodes``, ``--c1-mpa``, ``--c2-mpa`` (:func:`parse`); ``None`` reads
        ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``dimensional.json``.
    """
    args = parse(argv)
    began = time.perf_counter()
    dims = w.Dimensions(radius_mm=RADIUS_MM, length_mm=LENGTH_MM, thickness_mm=THICKNESS_MM, c1_mpa=args.c1_mpa,
                        c2_mpa=args.c2_mpa, density_kg_m3=WATER_KG_M3, gravity_m_s2=GRAVITY)
    case = dims.case(thickness=w.LinearThickness(M), delta=DELTA, nodes=args.nodes)
    membrane = w.Membrane(case)
    a0 = RADIUS_MM
    top_mm = DELTA * LENGTH_MM
    # fill by volume (passes the level maximum), and the level-controlled path (locates it)
    volume_path = follow(membrane, "fluid-volume", max_volume_ratio=VOLUME_BOUND, modes=w.DEFAULT_MODES)
    level_path = follow(membrane, "fluid-level", to=case.delta * case.aspect, max_volume_ratio=VOLUME_BOUND)
    limits, source = [lp for lp in level_path.limit_points if lp["kind"] == "maximum"], "level path, located"
    if not limits:  # a long step can jump over the fold: take the vertex of a parabola through the volume path
        limits, source = sampled_maximum(volume_path, membrane), "fluid-volume path, parabola through 3 points"
    level_max_mm = limits[0]["fluid_level"] * a0 if limits else None
    reach_mm = level_max_mm if level_max_mm is not None else top_mm
    levels = np.arange(STEP_MM, reach_mm - 0.5, STEP_MM)
    rows, failures = [], []
    for level in levels:
        try:
            result = membrane.solve(w.Load("fluid-level", level / a0))
        except w.ConvergenceError as exc:
            failures.append({"fill_level_mm": float(level), "message": str(exc)})
            continue
        rows.append(row_of(result, dims))
    vp = volume_path.arrays
    vpre_ml = membrane.prestretch_volume * dims.volume_scale_ml
    length = case.aspect
    path_rows = []
    for k in range(len(volume_path)):
        bands = volume_path.wrinkled[k]
        height = {"Z": np.linspace(0.0, length, vp["r"][k].size), "z": vp["z"][k]}
        level = float(vp["fluid_level"][k]) * a0
        path_rows.append({
            "fluid_volume_ml": float(vp["load"][k]) * dims.volume_scale_ml, "fill_level_mm": level,
            "bottom_pressure_kpa": case.fluid_density * float(vp["fluid_level"][k]) * dims.pressure_scale_kpa,
            "membrane_volume_ml": float(vp["volume_ratio"][k]) * vpre_ml,
            "band_start_Z_mm": bands[0]["start"] * length * a0 if bands else None,
            "band_start_z_mm": deformed_height(height, bands[0]["start"] * length) * a0 if bands else None,
            "max_radius_mm": float(vp["max_radius"][k]) * a0,
            "negative_eigenvalues": int(vp["negative_eigenvalues"][k]),
            "critical_wave_number": int(vp["critical_wave_number"][k])})
    last = None  # the last state of the volume path, if it is past the level maximum
    if level_max_mm is not None and path_rows and path_rows[-1]["fill_level_mm"] < level_max_mm - 0.5:
        k = len(volume_path) - 1
        last = {"fluid_volume_ml": path_rows[k]["fluid_volume_ml"], "fill_level_mm": path_rows[k]["fill_level_mm"],
                "profile": {"r_mm": vp["r"][k] * a0, "z_mm": vp["z"][k] * a0,
                            "Z_mm": np.linspace(0.0, length, vp["r"][k].size) * a0},
                "bands": [{"start_Z_mm": b["start"] * length * a0, "end_Z_mm": b["end"] * length * a0,
                           "kind": b["kind"]} for b in volume_path.wrinkled[k]],
                "max_radius_mm": path_rows[k]["max_radius_mm"], "bottom_pressure_kpa": path_rows[k]["bottom_pressure_kpa"]}
    summary = build_summary(args, dims, case, membrane, rows, failures, limits, level_max_mm, path_rows, last,
                            level_path, volume_path)
    summary["level_maximum_source"] = source
    summary["volume_path_bound"] = VOLUME_BOUND
    summary["volume_path_end"] = {k: path_rows[-1][k] for k in ("fluid_volume_ml", "fill_level_mm", "max_radius_mm",
                                                                 "membrane_volume_ml")} if path_rows else None
    summary["past_maximum"] = last is not None
    summary["volume_path_unstable"] = [{"fluid_volume_ml": r["fluid_volume_ml"], "critical_wave_number":
                                        r["critical_wave_number"]} for r in path_rows if r["critical_wave_number"] > 0]
    summary["volume_path_axisymmetric_unstable"] = sum(r["negative_eigenvalues"] > 0 for r in path_rows)
    summary["seconds"] = time.perf_counter() - began

    # ---------------------------------------------------------------- save
    outdir = args.outdir
    header = ["fill_level_mm", "bottom_pressure_kpa", "hydrostatic_kpa", "fluid_volume_ml", "membrane_volume_ml",
              "band_start_Z_mm", "band_end_Z_mm", "band_start_z_mm", "band_end_z_mm", "max_radius_mm",
              "max_radius_height_mm", "bands", "axisymmetric_stable", "critical_wave_number", "stable"]
    common.write_csv(os.path.join(outdir, f"{NAME}_fill.csv"), header,
                     ([r[h] if h != "bands" else len(r["bands"]) for h in header] for r in rows))
    path_header = list(path_rows[0]) if path_rows else []
    common.write_csv(os.path.join(outdir, f"{NAME}_volume_path.csv"), path_header,
                     ([r[h] for h in path_header] for r in path_rows))
    arrays = {f"level_{r['fill_level_mm']:g}mm.{key}": value for r in rows for key, value in r["profile"].items()
              if isinstance(value, np.ndarray)}
    np.savez(os.path.join(outdir, NAME + ".npz"), **arrays)
    common.write_json(os.path.join(outdir, NAME + ".json"), summary)

    # ---------------------------------------------------------------- plot
    plot_profiles(rows, last, level_max_mm, dims, os.path.join(outdir, f"{NAME}_profiles.png"), args.nodes)
    plot_fill(rows, path_rows, level_max_mm, limits, dims, os.path.join(outdir, f"{NAME}_fill.png"), args.nodes)
    return summary


def build_summary(args, dims, case, membrane, rows, failures, limits, level_max_mm, path_rows, last, level_path,
                  volume_path) -> dict:
    """The study's numbers and claims from the solved levels and the two paths.

    Parameters
    ----------
    args : argparse.Namespace
        The arguments of :func:`parse`.
    dims : Dimensions
        The units.
    case : Case
        The dimensionless case.
    membrane : Membrane
        Its membrane.
    rows : list of dict
        The solved levels (:func:`row_of`).
    failures : list of dict
        The levels that did not converge.
    limits : list of dict
        The level maximum, if found.
    level_max_mm : float or None
        Its level in mm.
    path_rows : list of dict
        The points of the fluid-volume path, in units.
    last : dict or None
        The last state of the volume path when it is past the level maximum.
    level_path, volume_path : Branch
        The two paths.

    Returns
    -------
    dict
        What ``dimensional.json`` holds.
    """
    gap = max((abs(r["bottom_pressure_kpa"] - r["hydrostatic_kpa"]) for r in rows), default=None)

    def at(level: float) -> dict | None:
        return next((r for r in rows if abs(r["fill_level_mm"] - level) < 1e-9), None)

    claims = {
        "scales": (f"C1 = {args.c1_mpa:g} MPa, C2 = {args.c2_mpa:g} MPa: alpha = {dims.alpha:g}, pressure scale "
                   f"C1 H0/A0 = {dims.pressure_scale_kpa:.4g} kPa, volume scale {dims.volume_scale_ml:g} ml, water "
                   f"weight rho = {dims.fluid_density:.4g}; pre-stretched: radius {membrane.prestretch.bottom_radius * RADIUS_MM:.3f} mm, "
                   f"height {DELTA * LENGTH_MM:g} mm, volume {membrane.prestretch_volume * dims.volume_scale_ml:.2f} ml."),
        "hydrostatic": (f"The bottom pressure is the hydrostatic rho g h of the fill level at all {len(rows)} levels "
                        f"(largest gap {gap:.1e} kPa; 9.81e-3 kPa per mm)." if gap is not None else "no level solved"),
    }
    detached = [r for r in rows if r["band_start_Z_mm"] is not None and r["band_start_Z_mm"] > 0]
    if detached:
        offsets = np.array([r["band_start_z_mm"] - r["fill_level_mm"] for r in detached])
        upto = [r for r in detached if r["fill_level_mm"] <= 80.0 + 1e-9]
        near = np.array([r["band_start_z_mm"] - r["fill_level_mm"] for r in upto]) if upto else offsets
        claims["band_follows_surface"] = (
            f"Once the band has left the bottom disk (from {detached[0]['fill_level_mm']:g} mm on) its lower edge rides "
            f"on the water surface: {near.min():+.1f} to {near.max():+.1f} mm from it up to 80 mm, "
            f"{offsets[-1]:+.1f} mm at {detached[-1]['fill_level_mm']:g} mm; on the undeformed membrane it moves from "
            f"Z = {detached[0]['band_start_Z_mm']:.1f} to {detached[-1]['band_start_Z_mm']:.1f} mm of 80.")
    for level in PROFILE_LEVELS_MM:
        r = at(level)
        if r is None or r["band_start_Z_mm"] is None:
            continue
        claims[f"fill_{level:g}mm"] = (
            f"Filled to {level:g} mm: bottom pressure {r['bottom_pressure_kpa']:.4g} kPa, water {r['fluid_volume_ml']:.3g} ml, "
            f"hoop-wrinkled from Z = {r['band_start_Z_mm']:.1f} to {r['band_end_Z_mm']:.1f} mm on the undeformed membrane, "
            f"z = {r['band_start_z_mm']:.1f} to {r['band_end_z_mm']:.1f} mm in the deformed one (its lower edge "
            f"{r['band_start_z_mm'] - level:+.1f} mm from the surface), largest radius {r['max_radius_mm']:.2f} mm at "
            f"z = {r['max_radius_height_mm']:.1f} mm.")
    unstable = [r for r in rows if r["critical_wave_number"] is not None]
    path_unstable = [r for r in path_rows if r["critical_wave_number"] > 0]
    waves = [r["critical_wave_number"] for r in unstable] + [r["critical_wave_number"] for r in path_unstable]
    claims["stability"] = (
        f"Checked against n = 0..{w.DEFAULT_MODES}: {sum(not r['axisymmetric_stable'] for r in rows)} of {len(rows)} "
        f"level-controlled states are axisymmetrically unstable and {len(unstable)} unstable to a wave number "
        f"n >= 1; on the fluid-volume path {sum(r['negative_eigenvalues'] > 0 for r in path_rows)} of "
        f"{len(path_rows)} points are axisymmetrically unstable and {len(path_unstable)} unstable to some n >= 1"
        + (f" (critical n {min(waves)} to {max(waves)})." if waves else "."))
    if level_max_mm is not None:
        lp = limits[0]
        claims["level_maximum"] = (
            f"The fill level has a maximum of {level_max_mm:.1f} mm (bottom pressure "
            f"{dims.fluid_density * lp['fluid_level'] * dims.pressure_scale_kpa:.3f} kPa), reached at a membrane volume of "
            f"{lp['volume_ratio'] * membrane.prestretch_volume * dims.volume_scale_ml:.0f} ml "
            f"(V/Vpre = {lp['volume_ratio']:.2f}); pouring in more water lowers the level"
            + (f": at {last['fluid_volume_ml']:.0f} ml it is {last['fill_level_mm']:.1f} mm, the largest radius "
               f"{last['max_radius_mm']:.1f} mm." if last else "."))
    else:
        claims["level_maximum"] = f"No level maximum below the top disk ({DELTA * LENGTH_MM:g} mm) on this path."
    return {"name": NAME, "question": QUESTION, "nodes": args.nodes,
            "dimensions": dims.to_dict(), "c1_mpa": args.c1_mpa, "c2_mpa": args.c2_mpa,
            "scales": {"pressure_kpa": dims.pressure_scale_kpa, "volume_ml": dims.volume_scale_ml,
                       "fluid_density": dims.fluid_density, "alpha": dims.alpha},
            "case": case.to_dict(), "prestretch_radius_mm": membrane.prestretch.bottom_radius * RADIUS_MM,
            "prestretch_volume_ml": membrane.prestretch_volume * dims.volume_scale_ml,
            "level_maximum_mm": level_max_mm, "limit_points": limits,
            "fill": [{k: v for k, v in r.items() if k != "profile"} for r in rows], "failures": failures,
            "volume_path_points": len(path_rows), "volume_path_termination": volume_path.termination,
            "level_path_termination": level_path.termination, "claims": claims}


def draw(ax, offset: float, r: np.ndarray, z: np.ndarray, bands: list[dict], Z: np.ndarray, level: float,
         pre: tuple[np.ndarray, np.ndarray] | None) -> None:
    """Draw one membrane to scale, mirrored about its axis at ``x = offset``, water and bands shown.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    offset : float
        The axis position, mm.
    r, z, Z : numpy.ndarray
        Radius, height and undeformed position of the nodes, mm.
    bands : list of dict
        The wrinkled bands (``start_Z_mm``, ``end_Z_mm``, ``kind``).
    level : float
        The water level, mm.
    pre : (numpy.ndarray, numpy.ndarray) or None
        The pre-stretched ``(r, z)``, dashed; not drawn if ``None``.
    """
    if pre is not None:
        for sign in (1, -1):
            ax.plot(offset + sign * pre[0], pre[1], color="0.6", ls="--", lw=0.7)
    below = z <= level
    surface = min(level, z[-1])
    zz = np.concatenate([z[below], [surface]])
    rr = np.concatenate([r[below], [np.interp(surface, z, r)]])
    ax.fill_betweenx(zz, offset - rr, offset + rr, color="tab:cyan", alpha=0.35, lw=0)
    for sign in (1, -1):
        ax.plot(offset + sign * r, z, color="k", lw=1.2)
    for band in bands:
        pick = (Z >= band["start_Z_mm"] - 1e-9) & (Z <= band["end_Z_mm"] + 1e-9)
        zs = np.interp([band["start_Z_mm"], band["end_Z_mm"]], Z, z)
        rs = np.interp([band["start_Z_mm"], band["end_Z_mm"]], Z, r)
        zb = np.concatenate([[zs[0]], z[pick], [zs[1]]])
        rb = np.concatenate([[rs[0]], r[pick], [rs[1]]])
        colour = {"hoop": "tab:red", "meridional": "tab:blue", "slack": "tab:gray"}[band["kind"]]
        for sign in (1, -1):
            ax.plot(offset + sign * rb, zb, color=colour, lw=3.5, solid_capstyle="butt")
    ax.plot([offset - r[0], offset + r[0]], [z[0], z[0]], "k-", lw=3)
    ax.plot([offset - r[-1], offset + r[-1]], [z[-1], z[-1]], "k-", lw=3)


def plot_profiles(rows: list[dict], last: dict | None, level_max_mm: float | None, dims, path: str, nodes: int) -> str:
    """Draw the membranes at the profile levels side by side, to scale, and write the figure.

    Parameters
    ----------
    rows : list of dict
        The solved levels (:func:`row_of`).
    last : dict or None
        A state past the level maximum, drawn last.
    level_max_mm : float or None
        The level maximum, for the title.
    dims : Dimensions
        The units.
    path : str
        The PNG file.
    nodes : int
        Mesh nodes, for the title.

    Returns
    -------
    str
        ``path``.
    """
    picked = [r for r in rows if any(abs(r["fill_level_mm"] - lv) < 1e-9 for lv in PROFILE_LEVELS_MM)]
    if rows and rows[-1] not in picked:
        picked.append(rows[-1])
    shapes = [(r["profile"]["r_mm"], r["profile"]["z_mm"], r["profile"]["Z_mm"], r["bands"], r["fill_level_mm"],
               (r["profile"]["r_pre_mm"], r["profile"]["z_pre_mm"]),
               f"{r['fill_level_mm']:.0f} mm\n{r['bottom_pressure_kpa']:.3f} kPa\n{r['fluid_volume_ml']:.1f} ml")
              for r in picked]
    if last is not None:
        shapes.append((last["profile"]["r_mm"], last["profile"]["z_mm"], last["profile"]["Z_mm"], last["bands"],
                       last["fill_level_mm"], None,
                       f"past the maximum:\n{last['fill_level_mm']:.0f} mm\n{last['bottom_pressure_kpa']:.3f} kPa\n"
                       f"{last['fluid_volume_ml']:.0f} ml"))
    widths = [float(np.max(s[0])) for s in shapes]
    gap = 6.0
    offsets, x = [], 0.0
    for k, half in enumerate(widths):
        x += half if k == 0 else widths[k - 1] + gap + half
        offsets.append(x)
    left, right = -widths[0] - 4, offsets[-1] + widths[-1] + 4
    bottom = min(0.0, min(float(np.min(s[1])) for s in shapes)) - 28
    top = DELTA * LENGTH_MM + 6
    height_in = 6.4
    fig, ax = common.figure(figsize=(min(17, 1.3 + height_in * (right - left) / (top - bottom)), height_in))
    for offset, (r, z, Z, bands, level, pre, label) in zip(offsets, shapes):
        draw(ax, offset, r, z, bands, Z, level, pre)
        ax.text(offset, min(0.0, float(np.min(z))) - 3, label, ha="center", va="top", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlim(left, right)
    ax.set_ylim(bottom, top)
    ax.set_xticks([])
    for side in ("top", "right", "bottom"):
        ax.spines[side].set_visible(False)
    ax.set_ylabel("height z [mm]")
    ax.plot([left + 2, left + 12], [bottom + 3, bottom + 3], "k-", lw=2)
    ax.text(left + 7, bottom + 4, "10 mm", ha="center", va="bottom", fontsize=7)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Line2D([], [], color="k", lw=1.2, label="deformed meridian (mirrored about each axis)"),
               Line2D([], [], color="tab:red", lw=3.5, label="hoop-wrinkled band"),
               Line2D([], [], color="0.6", ls="--", lw=0.7, label="pre-stretched cylinder (120 mm)"),
               Patch(color="tab:cyan", alpha=0.35, label="water; labels: fill level, bottom pressure, water volume")]
    ax.legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=4, frameon=False)
    maximum = f"; level maximum {level_max_mm:.1f} mm" if level_max_mm is not None else ""
    ax.set_title(f"Water filling, to scale: R = {RADIUS_MM:g} mm, L = {LENGTH_MM:g} mm, H = {THICKNESS_MM:g} mm, "
                 f"M = {M:g}, stretched to {DELTA * LENGTH_MM:g} mm, C1 = {dims.c1_mpa:g} MPa, C2 = {dims.c2_mpa:g} MPa"
                 f"{maximum}; {nodes} nodes", fontsize=9)
    return common.save_figure(fig, path)


def plot_fill(rows: list[dict], path_rows: list[dict], level_max_mm: float | None, limits: list[dict], dims, path: str,
              nodes: int) -> str:
    """Draw the fill level against the water volume, and the band edge against the fill level, and write the figure.

    Parameters
    ----------
    rows : list of dict
        The solved levels (:func:`row_of`).
    path_rows : list of dict
        The points of the fluid-volume path, in units.
    level_max_mm : float or None
        The level maximum.
    limits : list of dict
        The located level maximum.
    dims : Dimensions
        The units.
    path : str
        The PNG file.
    nodes : int
        Mesh nodes, for the title.

    Returns
    -------
    str
        ``path``.
    """
    fig, (a, b) = common.figure(1, 2, figsize=(11, 4.6))
    h = np.array([r["fill_level_mm"] for r in rows])
    pv = np.array([r["fluid_volume_ml"] for r in path_rows])
    ph = np.array([r["fill_level_mm"] for r in path_rows])
    a.plot(pv, ph, "-", color="tab:blue", lw=1.5, label="fill by volume (path)")
    a.plot([r["fluid_volume_ml"] for r in rows], h, "o", color="tab:blue", ms=4, label="fill-level solves (table)")
    if level_max_mm is not None:
        a.axhline(level_max_mm, color="k", ls=":", lw=1, label=f"level maximum {level_max_mm:.1f} mm")
    a.set_xscale("log")
    a.set_xlabel("water volume [ml]")
    a.set_ylabel("fill level h [mm]")
    per_mm = WATER_KG_M3 * dims.gravity_m_s2 * 1e-6  # kPa per mm of water
    right = a.secondary_yaxis("right", functions=(lambda x: x * per_mm, lambda y: y / per_mm))
    right.set_ylabel(r"bottom pressure $\rho g h$ [kPa]")
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=8, loc="lower right")
    a.set_title("level and bottom pressure against the water poured in", fontsize=10)
    start_Z = [r["band_start_Z_mm"] for r in rows]
    start_z = [r["band_start_z_mm"] for r in rows]
    b.plot(h, h, "k-", lw=0.8, label="fluid surface, z = h")
    b.plot(h, start_z, "o-", color="tab:red", ms=4, label="band lower edge, deformed height z")
    b.plot(h, start_Z, "s--", color="tab:red", mfc="none", ms=4, label="band lower edge, undeformed Z")
    b.axhline(DELTA * LENGTH_MM, color="0.5", lw=0.8, ls="-.", label="top disk (band upper edge), z = 120 mm")
    b.axhline(LENGTH_MM, color="0.5", lw=0.8, ls=":", label="top in Z (80 mm)")
    b2 = b.twinx()
    b2.plot(h, [r["max_radius_mm"] for r in rows], "^-", color="tab:green", ms=4, label="largest radius")
    b2.set_ylabel("largest radius [mm]", color="tab:green")
    b.set_xlabel("fill level h [mm]")
    b.set_ylabel("position [mm]")
    b.set_ylim(0, DELTA * LENGTH_MM + 5)
    b.grid(alpha=0.3)
    lines = b.get_legend_handles_labels()
    lines2 = b2.get_legend_handles_labels()
    b.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=7, loc="upper left")
    b.set_title("where the band is, and the bulge", fontsize=10)
    fig.suptitle(f"Reference membrane filled with water (C1 = {dims.c1_mpa:g} MPa, C2 = {dims.c2_mpa:g} MPa), "
                 f"{nodes} nodes", fontsize=10)
    return common.save_figure(fig, path)


if __name__ == "__main__":
    main()


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``dimensional.json``).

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
    nodes, sc, fill = result["nodes"], result["scales"], result["fill"]
    top_mm = DELTA * LENGTH_MM
    rows = {r["fill_level_mm"]: r for r in fill}
    shown = [rows[x] for x in TABLE_LEVELS_MM if x in rows]
    last_level = max(rows) if rows else None
    if last_level is not None and last_level not in TABLE_LEVELS_MM:
        shown.append(rows[last_level])

    def band(r, key):
        if r[f"band_start_{key}_mm"] is None:
            return "none"
        return f"{r[f'band_start_{key}_mm']:.1f} - {r[f'band_end_{key}_mm']:.0f}"

    table = ["| fill level [mm] | bottom pressure [kPa] | water [ml] | band Z [mm] | band z [mm] | largest radius [mm] |",
             "|---|---|---|---|---|---|"]
    table += [f"| {r['fill_level_mm']:g} | {r['bottom_pressure_kpa']:.4f} | {r['fluid_volume_ml']:.2f} | "
              f"{band(r, 'Z')} | {band(r, 'z')} | {r['max_radius_mm']:.2f} |" for r in shown]
    gap = max((abs(r["bottom_pressure_kpa"] - r["hydrostatic_kpa"]) for r in fill), default=float("nan"))
    whole = [r for r in fill if r["band_start_Z_mm"] == 0.0]
    detached = [r for r in fill if r["band_start_Z_mm"] is not None and r["band_start_Z_mm"] > 0]
    upto = [r for r in detached if r["fill_level_mm"] <= 80.0 + 1e-9]
    near = [r["band_start_z_mm"] - r["fill_level_mm"] for r in upto]
    wide = [r for r in fill if r["fill_level_mm"] > 20.0]
    unstable_levels = [r for r in fill if not r["stable"]]
    lines = ["## The reference case in millimetres: filling with water", "",
             "*Question.* What does the reference membrane do in laboratory units while it is filled",
             "with water? At each fill level: the pressure at the bottom, the volume of water, where the",
             "wrinkled band is (on the undeformed membrane and in the deformed shape), and how wide the",
             "membrane bulges.", "",
             "*Setup.* `wrinkle_casadi/studies/dimensional.py` (`wrinkle-casadi study dimensional`;",
             "`python scripts/dimensional.py --c1-mpa 0.05 --c2-mpa 0.005` to set the moduli). It is",
             "the COMSOL application model taken from the paper: a Mooney-Rivlin cylinder of radius",
             f"{RADIUS_MM:g} mm, height {LENGTH_MM:g} mm and mean thickness {THICKNESS_MM:g} mm, with thickness",
             f"`{THICKNESS_MM:g} mm ({M:g} + Z/{LENGTH_MM:g} mm)` (`M = {M:g}`, thicker at the top). It is stretched "
             f"to {top_mm:g} mm",
             f"(`delta = {DELTA:g}`, uniform-tension pre-stretch), glued to rigid disks, and filled with water",
             f"({WATER_KG_M3:g} kg/m^3, `g = {GRAVITY:g} m/s^2`) that is open to the air at the surface. The values "
             "used",
             f"are `C1 = {result['c1_mpa']:g} MPa` and `C2 = {result['c2_mpa']:g} MPa` (`alpha = {sc['alpha']:g}`). "
             "They give a pressure scale",
             f"`C1 H0/A0 = {sc['pressure_kpa']:.4g} kPa`, a volume scale `A0^3 = {sc['volume_ml']:g} ml` and a water "
             "weight",
             f"`rho = rho_w g A0^2/(C1 H0) = {sc['fluid_density']:.4g}`. The case is built with",
             "`w.Dimensions(...).case(...)`, and results are converted with `Result.dimensional`. The",
             f"mesh has {nodes} nodes. Each fill level, every {STEP_MM:g} mm, is one Newton solve under level control.",
             "The level has a maximum (a limit point), which a level-controlled arclength path locates.",
             f"A fluid-volume path (to `V/Vpre = {result['volume_path_bound']:g}`) gives the states past it. The "
             "table is",
             "`dimensional_fill.csv`, and the path is in `dimensional_volume_path.csv`.", "",
             common.image(figures, "dimensional_profiles.png", "Deformed profiles to scale at several fill levels and "
                          "past the level maximum"), "",
             common.image(figures, "dimensional_fill.png", "Fill level, bottom pressure, band edges and bulge against "
                          "the fill"), "", *table, "",
             f"*Findings* ({nodes} nodes, `dimensional.json`):", "",
             f"- **Pre-stretched state.** The radius is {result['prestretch_radius_mm']:.3f} mm (the natural width of "
             "the thin bottom",
             f"  section), the height {top_mm:g} mm and the volume {result['prestretch_volume_ml']:.2f} ml.",
             f"- **Hydrostatics.** The bottom pressure is `rho g h` of the fill level at all {len(fill)} levels,",
             f"  to {gap:.1e} kPa ({WATER_KG_M3 * GRAVITY * 1e-6:.3g} kPa per mm of water)."]
    if detached:
        lines += [
            "- **The band rides on the water surface.** "
            + (f"Up to {whole[-1]['fill_level_mm']:g} mm the whole membrane stays wrinkled. " if whole else "")
            + f"From {detached[0]['fill_level_mm']:g} mm on, the band's lower edge leaves the bottom disk and stays "
              "close to the surface"
            + (f": from {min(near):+.1f} to {max(near):+.1f} mm of it up to 80 mm" if near else "")
            + f", and {detached[-1]['band_start_z_mm'] - detached[-1]['fill_level_mm']:+.1f} mm at "
              f"{detached[-1]['fill_level_mm']:g} mm. The part under water carries the hydrostatic pressure and becomes "
              "tense. The part above it carries no pressure and stays wrinkled up to the top disk "
              f"(Z = {LENGTH_MM:g} mm, z = {top_mm:g} mm). On the undeformed membrane, the lower edge moves from "
              f"Z = {detached[0]['band_start_Z_mm']:.1f} mm to {detached[-1]['band_start_Z_mm']:.1f} mm."]
    if fill:
        heights = [r["max_radius_height_mm"] for r in wide]
        lines.append(
            f"- **Bulge.** The membrane bulges near its thin bottom. The largest radius grows from "
            f"{fill[0]['max_radius_mm']:.2f} mm at {fill[0]['fill_level_mm']:g} mm of water to "
            f"{fill[-1]['max_radius_mm']:.2f} mm at {fill[-1]['fill_level_mm']:g} mm."
            + (f" Once the level is above 20 mm, the widest section sits at z = {min(heights):.0f}-{max(heights):.0f} mm."
               if heights else ""))
    lp = result["limit_points"][0] if result["limit_points"] else None
    end = result["volume_path_end"]
    if result["level_maximum_mm"] is not None and lp is not None:
        text = (f"- **Level maximum.** The fill level peaks at {result['level_maximum_mm']:.1f} mm (bottom pressure "
                f"{sc['fluid_density'] * lp['fluid_level'] * sc['pressure_kpa']:.3f} kPa) when the membrane holds "
                f"{lp['volume_ratio'] * result['prestretch_volume_ml']:.0f} ml (`V/Vpre = {lp['volume_ratio']:.2f}`).")
        if result["past_maximum"] and end is not None:
            text += (" Pouring in more water then lowers the level, because the bulge takes it in. At "
                     f"{end['fluid_volume_ml']:.0f} ml of water (where the path ends at its bound, `V/Vpre = "
                     f"{result['volume_path_bound']:g}`) the level is {end['fill_level_mm']:.1f} mm and the largest "
                     f"radius {end['max_radius_mm']:.1f} mm. A level-controlled fill (for example a connected "
                     "reservoir) would jump at the maximum.")
        lines.append(text)
    else:
        lines.append(f"- **No level maximum** below the top disk ({top_mm:g} mm) on this run.")
    path_unstable = result["volume_path_unstable"]
    waves = sorted({u["critical_wave_number"] for u in path_unstable})
    lines.append(
        f"- **Stability** (`stability`; every state checked axisymmetrically and against `n = 1..{w.DEFAULT_MODES}`). "
        + (f"All {len(fill)} level-controlled states are stable"
           + (": the band of this thick top lies almost wholly above the water and carries no pressure (the `modes` "
              "study finds the wet band of a thick bottom unstable to fine folds)." if detached else ".")
           if not unstable_levels else
           f"{len(unstable_levels)} of {len(fill)} level-controlled states are unstable.")
        + f" On the fluid-volume path {result['volume_path_points'] - result['volume_path_axisymmetric_unstable']} of "
          f"{result['volume_path_points']} points are axisymmetrically stable under volume control (water poured in)"
        + (f", and {len(path_unstable)} (" + ", ".join(f"{u['fluid_volume_ml']:.0f}" for u in path_unstable)
           + f" ml of water, `dimensional_volume_path.csv`) are unstable to `n` = {', '.join(str(n) for n in waves)}"
           + (", a sideways shift of the bulge." if waves == [1] else ".") if path_unstable else
           ", and none is unstable to a wave number `n >= 1`."))
    lines += ["",
              "Other moduli change the picture through `rho`, which is proportional to `1/C1`: run the study with",
              "`--c1-mpa` and `--c2-mpa` to see the fill of a stiffer or softer membrane.", "",
              common.run_line(result, NAME), ""]
    return "\n".join(lines)
