"""Softening and wrinkling: is the membrane soft where it is wrinkled?

Question
--------
The paper asks how wrinkling relates to stretch-induced softening and stiffening
along the equilibrium path, that is, to where the path's slope falls or rises.  Along
each path we put the stiffness beside the wrinkled extent (the total length, in ``Z/L``,
of the wrinkled intervals) and measure how they move together.

Setup
-----
Two membranes, both ``L = 8``, Mooney-Rivlin ``alpha = 0.1``, pre-stretch ``delta = 1.5``
(relaxed, uniform-tension pre-stretch), fixed ends:

* the reference case, linear thickness ``M = 0.5`` (thicker at the top).  After the
  pre-stretch it is hoop-wrinkled over its whole length: every section except the thin
  bottom end is narrower than its natural width;
* a uniform membrane (``M = 1``), which sits exactly on the tense/wrinkled boundary after
  the pre-stretch.

Each is loaded two ways, both volume-controlled (so the paths pass any pressure or level
maximum):

* gas, ``V/Vpre`` from 1 to 8; stiffness ``k = dp/d(V/Vpre)``;
* fluid of weight ``rho = 0.2``, ``Vf/Vpre`` up to 8 for ``M = 0.5`` and up to 2.3 for the
  uniform membrane (whose surface reaches the top disk, at ``z = delta L = 12``, soon
  after); stiffness ``k = d(rho zw)/d(Vf/Vpre)``, the rate of the bottom
  pressure.  A rigid tube of the pre-stretched radius gives ``k = rho delta L = 2.4``,
  so ``k/2.4`` is the stiffness relative to a rigid container.

Numerical choices
-----------------
* Default mesh 81 nodes.  At this mesh the reference case's band edges lie within a
  fraction of an element of their values on finer meshes (the ``mesh_convergence``
  section of ``docs/studies.md`` gives the differences), far less than the changes of the
  extent studied here.
* Derivatives: finite differences along dense path points.  The paths are traced by
  arclength continuation with the corrector's target effort lowered from 4 Newton
  iterations (the default) to 3 (``STEP_TARGET``), which packs the points where the path
  bends (``docs/studies.md`` gives the number of points of the ``M = 0.5`` gas path).
  With the default target the points lie far apart where the band retreats, and the
  stiffness differentiated on them departs there from the one on the dense points; the
  tighter target removes most of that gap.  The stiffness is ``numpy.gradient`` on the
  non-uniform points (second order).  It is checked against central differences of
  independent volume-controlled solves (half-width 0.002 in the volume ratio) at three
  volumes per path; the largest relative gap is reported as ``derivative_check``.
  Dense independent solves were the other option, but each one steps the load from the
  pre-stretched state again, so a dense set of them costs many times the one
  continuation that passes through all the points.
* The discrete stiffness has small steps where an element changes state (the
  relaxed energy's Hessian jumps there); they shrink with the mesh and are not smoothed.
* Relation measures: Spearman rank correlation of ``k`` and the extent, separately
  before and after the stiffness maximum (the two regimes of the gas path); the volume
  where the extent falls fastest against the volume where the stiffness rises fastest;
  the stiffness at which the band would vanish.

Stability: every path point is checked axisymmetrically and against the wave numbers
``n = 1..64`` (``docs/theory.md`` section 13.5).
"""

from __future__ import annotations

import os
import time

import numpy as np

import wrinkle_casadi as w
from wrinkle_casadi.studies import common
from wrinkle_casadi.studies.common import follow

NAME = "softening"
QUESTION = ("Is the membrane soft where it is wrinkled? Stiffness dp/dV (gas) and d(rho zw)/dVf (fluid) "
            "beside the wrinkled extent along volume-controlled paths.")

DELTA, RHO, ASPECT = 1.5, 0.2, 8.0
CASES = {"M0.5": ("M = 0.5 (reference)", lambda: w.LinearThickness(0.5)),
         "uniform": ("uniform (M = 1)", lambda: w.UniformThickness())}
TARGETS = {("M0.5", "gas"): 8.0, ("uniform", "gas"): 8.0, ("M0.5", "fluid"): 8.0, ("uniform", "fluid"): 2.3}
CHECK_POINTS = {"gas": (1.1, 1.6, 3.0), "fluid": (0.5, 1.2, 2.0)}
STEP_TARGET = 3  # corrector iterations the step control aims at (default 4)
HALF_WIDTH = 2e-3


def extent(bands: list[dict]) -> float:
    """Total length of the wrinkled intervals, in ``Z/L``.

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


def ranks(values: np.ndarray) -> np.ndarray:
    """Ranks with ties averaged (for the Spearman correlation).

    Parameters
    ----------
    values : numpy.ndarray
        The series.

    Returns
    -------
    numpy.ndarray
        The rank of each value from 0, tied values sharing their mean rank.

    Examples
    --------
    >>> ranks(np.array([3.0, 1.0, 3.0])).tolist()
    [1.5, 0.0, 1.5]
    """
    order = np.argsort(values, kind="mergesort")
    ranked = np.empty(values.size)
    ranked[order] = np.arange(values.size, dtype=float)
    _, inverse = np.unique(values, return_inverse=True)
    sums = np.bincount(inverse, weights=ranked)
    counts = np.bincount(inverse)
    return sums[inverse] / counts[inverse]


def spearman(a: np.ndarray, b: np.ndarray) -> float | None:
    """Spearman rank correlation of two series.

    Parameters
    ----------
    a, b : numpy.ndarray
        The series, of one length.

    Returns
    -------
    float or None
        The correlation, or ``None`` if a series is constant or shorter than 3.
    """
    if a.size < 3 or np.ptp(a) == 0 or np.ptp(b) == 0:
        return None
    return float(np.corrcoef(ranks(a), ranks(b))[0, 1])


def trace(key: str, medium: str, nodes: int) -> dict:
    """Dense volume-controlled path of one case and medium, with its stiffness and wrinkled extent.

    The stiffness (the derivative of the pressure, or of the bottom head ``rho zw``, in the
    volume ratio) is differentiated along the path and checked by central differences of
    direct solves at ``CHECK_POINTS``.

    Parameters
    ----------
    key : {"M0.5", "uniform"}
        The case of ``CASES``.
    medium : {"gas", "fluid"}
        The medium.
    nodes : int
        Mesh nodes.

    Returns
    -------
    dict
        The path's volume ratios ``x``, loads ``y``, ``stiffness``, ``extent`` and its rate,
        band ends, negative eigenvalues, the checks, limit points and events, and how it
        ended.
    """
    label, thickness = CASES[key]
    fluid = medium == "fluid"
    case = w.Case(aspect=ASPECT, thickness=thickness(), delta=DELTA, nodes=nodes,
                  fluid_density=RHO if fluid else None)
    began = time.perf_counter()
    membrane = w.Membrane(case)
    # the control that prescribes the medium's volume (the registry says which one it is)
    control = next(c.name for c in w.CONTROLS.values() if c.ratio and c.fluid == fluid)
    vpre = membrane.prestretch_volume
    branch = follow(membrane, control, to=TARGETS[key, medium] * vpre, max_steps=800,
                    options={"target_iterations": STEP_TARGET}, modes=w.DEFAULT_MODES)
    a = branch.arrays  # (branch.load is the file loader, so the arrays are read from the dict)
    x = a["load"] / vpre
    y = RHO * a["fluid_level"] if fluid else a["pressure"].copy()
    ext = np.array([extent(b) for b in branch.wrinkled])
    start = np.array([b[0]["start"] if b else np.nan for b in branch.wrinkled])
    end = np.array([b[-1]["end"] if b else np.nan for b in branch.wrinkled])
    keep = np.concatenate([[True], np.diff(x) > 1e-9])  # strictly increasing abscissa for the differences
    x, y, ext, start, end = x[keep], y[keep], ext[keep], start[keep], end[keep]
    negatives = a["negative_eigenvalues"][keep]
    stiffness = np.gradient(y, x)
    rate = np.gradient(ext, x)
    path_seconds = time.perf_counter() - began
    # independent check of the differentiated stiffness
    kind = "fluid-volume-ratio" if fluid else "volume-ratio"
    checks = []
    for xc in CHECK_POINTS[medium]:
        if not x[0] + HALF_WIDTH < xc < x[-1] - HALF_WIDTH:
            continue
        lo, hi = (membrane.solve(w.Load(kind, xc + s * HALF_WIDTH), modes=0) for s in (-1, 1))
        value = (lo.bottom_pressure, hi.bottom_pressure)
        central = (value[1] - value[0]) / (2 * HALF_WIDTH)
        checks.append({"x": xc, "central": central, "path": float(np.interp(xc, x, stiffness))})
    return {"key": key, "label": label, "medium": medium, "x": x, "y": y, "stiffness": stiffness, "extent": ext,
            "extent_rate": rate, "band_start": start, "band_end": end, "negative_eigenvalues": negatives,
            "folds": common.fold_summary(branch), "fold_counts": common.fold_numbers(branch),
            "prestretch_volume": vpre, "termination": branch.termination, "points": int(x.size),
            "checks": checks, "seconds": path_seconds, "min_radius": float(np.min(a["r"])), "limit_points": branch.limit_points, "events": branch.events}


def analyse(p: dict) -> dict:
    """The numbers behind the claims for one path of :func:`trace`.

    Parameters
    ----------
    p : dict
        The path.

    Returns
    -------
    dict
        Stiffness at the ends, at its maximum and early on; where the extent falls fastest
        and the stiffness rises fastest; rank correlations of stiffness and extent before and
        after the peak; where the band leaves the bottom and vanishes; where the stiffness
        changes sign.
    """
    x, k, e, rate = p["x"], p["stiffness"], p["extent"], p["extent_rate"]
    peak = int(np.argmax(k))
    out = {"points": p["points"], "x_end": float(x[-1]), "stiffness_start": float(k[0]),
           "stiffness_end": float(k[-1]), "stiffness_max": float(k[peak]), "x_stiffness_max": float(x[peak]),
           "extent_start": float(e[0]), "extent_end": float(e[-1]),
           "stable_everywhere": bool(np.all(p["negative_eigenvalues"] == 0)), "folds": p["folds"], "fold_counts": p["fold_counts"],
           "min_radius": p["min_radius"],
           "derivative_check": max((abs(c["path"] - c["central"]) / max(abs(c["central"]), 1e-12)
                                    for c in p["checks"]), default=None),
           "seconds": p["seconds"]}
    out["x_early"] = 1.05 if p["medium"] == "gas" else 0.05
    out["stiffness_early"] = float(np.interp(out["x_early"], x, k))
    if np.ptp(e) > 0:
        fastest = int(np.argmin(rate))
        out.update(x_extent_fastest=float(x[fastest]), extent_rate_fastest=float(rate[fastest]),
                   stiffness_at_extent_fastest=float(k[fastest]), extent_at_extent_fastest=float(e[fastest]))
        # where the stiffness rises fastest (before its maximum); none if it only falls
        if peak > 1:
            slope = np.gradient(k[: peak + 1], x[: peak + 1])
            j = int(np.argmax(slope))
            out.update(x_stiffening_fastest=float(x[j]), extent_at_stiffening_fastest=float(e[j]))
        out["spearman_before_peak"] = spearman(k[: peak + 1], e[: peak + 1])
        out["spearman_after_peak"] = spearman(k[peak:], e[peak:])
        out["spearman_all"] = spearman(k, e)
        before = slice(0, peak + 1)
        j = int(np.argmin(k[before]))
        out.update(x_stiffness_min_before_peak=float(x[j]), stiffness_min_before_peak=float(k[j]))
        detached = np.flatnonzero(p["band_start"] > 0)
        out["x_band_leaves_bottom"] = float(x[detached[0]]) if detached.size else None
        wrinkled = e > 0.5
        if np.any(wrinkled):
            out["stiffness_max_while_half_wrinkled"] = float(np.max(k[wrinkled]))
        gone = np.flatnonzero((e == 0) & (np.arange(e.size) > 0))
        out["band_vanishes_at"] = None if not gone.size else {"x": float(x[gone[0]]), "stiffness": float(k[gone[0]])}
    if np.any(k < 0):
        j = int(np.flatnonzero(k < 0)[0])
        xz = float(np.interp(0.0, [k[j], k[j - 1]], [x[j], x[j - 1]]))
        out["stiffness_zero_at"] = xz
        out["load_max"] = float(np.max(p["y"]))
    return out


def claims(paths: dict, numbers: dict) -> dict:
    """The study's claims, in words with their numbers.

    Parameters
    ----------
    paths : dict
        The paths of :func:`trace`, keyed ``"<case>/<medium>"``.
    numbers : dict
        Their :func:`analyse`, with the same keys.

    Returns
    -------
    dict of str to str
        One sentence a claim.
    """
    g, gu = numbers["M0.5/gas"], numbers["uniform/gas"]
    f = numbers["M0.5/fluid"]
    gas, uniform_gas = paths["M0.5/gas"], paths["uniform/gas"]
    fluid, uniform_fluid = paths["M0.5/fluid"], paths["uniform/fluid"]
    peak_extent = float(np.interp(g["x_stiffness_max"], gas["x"], gas["extent"]))
    uniform_at_peak = float(np.interp(g["x_stiffness_max"], uniform_gas["x"], uniform_gas["stiffness"]))
    rigid = RHO * DELTA * ASPECT
    out = {
        "gas_soft_while_wrinkled": (
            f"Gas, M = 0.5: while more than half the length is hoop-wrinkled the stiffness dp/d(V/Vpre) stays at or "
            f"below {g['stiffness_max_while_half_wrinkled']:.3g}; it is {g['stiffness_early']:.3g} at V/Vpre = 1.05 "
            f"(extent 1.0) against {gu['stiffness_early']:.3g} for the uniform membrane, which never wrinkles. "
            f"The pressure is only {float(np.interp(1.2, gas['x'], gas['y'])):.3g} at V/Vpre = 1.2 (uniform: "
            f"{float(np.interp(1.2, uniform_gas['x'], uniform_gas['y'])):.3g})."),
        "gas_band_retreat_is_stiffening": (
            f"Gas, M = 0.5: the stiffness is lowest ({g['stiffness_min_before_peak']:.3g}) at V/Vpre = "
            f"{g['x_stiffness_min_before_peak']:.3f}, and the band's lower edge leaves the bottom disk at "
            f"{g['x_band_leaves_bottom']:.3f}; the band retreats fastest at V/Vpre = {g['x_extent_fastest']:.3f} "
            f"(d extent/d(V/Vpre) = {g['extent_rate_fastest']:.3g}, extent {g['extent_at_extent_fastest']:.2f}), the "
            f"stiffness rises fastest at {g['x_stiffening_fastest']:.3f} (extent {g['extent_at_stiffening_fastest']:.2f}) "
            f"and peaks at {g['stiffness_max']:.3g} at {g['x_stiffness_max']:.3f} (extent {peak_extent:.3f}; uniform "
            f"membrane there: {uniform_at_peak:.3g}). Spearman correlation of stiffness and extent up to the peak: "
            f"{g['spearman_before_peak']:.3f}."),
        "gas_late_softening_not_wrinkling": (
            f"Gas: after the peak the M = 0.5 membrane softens ({g['stiffness_max']:.3g} -> {g['stiffness_end']:.3g} "
            f"at V/Vpre = {g['x_end']:g}) while the extent only creeps from {peak_extent:.3f} to {g['extent_end']:.3f} "
            f"(a boundary layer under the top disk; Spearman {g['spearman_after_peak']:.3f}, both fall); the uniform "
            f"membrane softens the same way with no wrinkle at all, from {gu['stiffness_start']:.3g} to "
            + (f"a pressure maximum p = {gu['load_max']:.4g} at V/Vpre = {gu['stiffness_zero_at']:.3f}."
               if "stiffness_zero_at" in gu else f"{gu['stiffness_end']:.3g} at V/Vpre = {gu['x_end']:g}.")),
        "fluid_band_shrinks_as_stiffness_falls": (
            f"Fluid, M = 0.5: the bottom-pressure stiffness d(rho zw)/d(Vf/Vpre) starts at {f['stiffness_start']:.3g} "
            f"(a rigid tube's: rho delta L = {rigid:g}) and falls monotonically to {f['stiffness_end']:.3g} at "
            f"Vf/Vpre = {f['x_end']:g} while the band above the surface shrinks from {f['extent_start']:.2f} to "
            f"{f['extent_end']:.3f} of L (Spearman {f['spearman_all']:.4f}: both fall together, fastest retreat at "
            f"Vf/Vpre = {f['x_extent_fastest']:.3f}); the band never vanishes."),
        "fluid_wrinkled_membrane_is_softer": (
            f"Fluid: at Vf/Vpre = 0.5 and 1.2 the M = 0.5 membrane (extent "
            f"{float(np.interp(0.5, fluid['x'], fluid['extent'])):.2f}, "
            f"{float(np.interp(1.2, fluid['x'], fluid['extent'])):.2f}) has stiffness "
            f"{float(np.interp(0.5, fluid['x'], fluid['stiffness'])) / rigid:.3f} and "
            f"{float(np.interp(1.2, fluid['x'], fluid['stiffness'])) / rigid:.3f} of a rigid tube's, the uniform one "
            f"(no band) {float(np.interp(0.5, uniform_fluid['x'], uniform_fluid['stiffness'])) / rigid:.3f} and "
            f"{float(np.interp(1.2, uniform_fluid['x'], uniform_fluid['stiffness'])) / rigid:.3f}."),
        "band_never_vanishes": (
            "No path loses its band: the smallest extents are "
            + ", ".join(f"{k} {numbers[k]['extent_end']:.3f}" for k in ("M0.5/gas", "M0.5/fluid"))
            + " of L; the uniform membrane has extent 0 on both paths. All points are axisymmetrically stable "
            f"under volume control: {all(v['stable_everywhere'] for v in numbers.values())}."),
        "folds": f"Checked against n = 1..{w.DEFAULT_MODES}: "
                 + "; ".join(f"{k} {v['folds']}" for k, v in numbers.items()) + ".",
        "derivative_check": (
            "Differentiated path stiffness against central differences of independent solves (half-width "
            f"{HALF_WIDTH:g}) at 12 points: largest relative gap "
            f"{max(v['derivative_check'] for v in numbers.values() if v['derivative_check'] is not None):.2g}."),
    }
    return out


def page_numbers(paths: dict, numbers: dict) -> dict:
    """The path values that the claims read off by interpolation, for ``docs/studies.md``.

    Parameters
    ----------
    paths : dict
        The paths of :func:`trace`, keyed ``"<case>/<medium>"``.
    numbers : dict
        Their :func:`analyse`, with the same keys.

    Returns
    -------
    dict
        Pressures at ``V/Vpre = 1.2``, the extent and the uniform stiffness at the gas
        stiffness peak, and the fluid stiffness relative to a rigid tube with the extent at
        ``Vf/Vpre`` 0.5 and 1.2.
    """
    gas, uniform_gas = paths["M0.5/gas"], paths["uniform/gas"]
    fluid, uniform_fluid = paths["M0.5/fluid"], paths["uniform/fluid"]
    peak = numbers["M0.5/gas"]["x_stiffness_max"]
    rigid = RHO * DELTA * ASPECT

    def at(path, field, x):
        return float(np.interp(x, path["x"], path[field]))

    return {"pressure_at_1.2": at(gas, "y", 1.2), "uniform_pressure_at_1.2": at(uniform_gas, "y", 1.2),
            "extent_at_peak": at(gas, "extent", peak), "uniform_stiffness_at_peak": at(uniform_gas, "stiffness", peak),
            "fluid_volumes": [0.5, 1.2],
            "fluid_extent": [at(fluid, "extent", x) for x in (0.5, 1.2)],
            "fluid_relative_stiffness": [at(fluid, "stiffness", x) / rigid for x in (0.5, 1.2)],
            "uniform_fluid_relative_stiffness": [at(uniform_fluid, "stiffness", x) / rigid for x in (0.5, 1.2)],
            "derivative_check_points": sum(len(p["checks"]) for p in paths.values()),
            "derivative_half_width": HALF_WIDTH}


def main(argv=None) -> dict:
    """Trace the four volume paths and relate the stiffness to the wrinkled extent.

    Parameters
    ----------
    argv : sequence of str, optional
        ``--outdir`` and ``--nodes`` (:func:`~wrinkle_casadi.studies.common.parse`); ``None``
        reads ``sys.argv``.

    Returns
    -------
    dict
        The numbers behind the claims, also written to ``softening.json``.
    """
    args = common.parse(NAME, QUESTION, argv, nodes=81)
    began = time.perf_counter()
    paths = {f"{key}/{medium}": trace(key, medium, args.nodes) for medium in ("gas", "fluid") for key in CASES}
    numbers = {name: analyse(p) for name, p in paths.items()}
    summary = {"name": NAME, "question": QUESTION, "nodes": args.nodes,
               "setup": {"aspect": ASPECT, "delta": DELTA, "alpha": 0.1, "fluid_density": RHO,
                         "targets": {f"{k}/{m}": v for (k, m), v in TARGETS.items()},
                         "step_target_iterations": STEP_TARGET, "derivative": "numpy.gradient on path points",
                         "rigid_tube_fluid_stiffness": RHO * DELTA * ASPECT},
               "paths": numbers, "checks": {name: p["checks"] for name, p in paths.items()},
               "page": page_numbers(paths, numbers),
               "claims": claims(paths, numbers)}
    summary["seconds"] = time.perf_counter() - began

    # ---------------------------------------------------------------- save
    outdir = args.outdir
    arrays = {}
    for name, p in paths.items():
        tag = name.replace("/", "_").replace(".", "")
        for field in ("x", "y", "stiffness", "extent", "extent_rate", "band_start", "band_end", "negative_eigenvalues"):
            arrays[f"{tag}.{field}"] = p[field]
        header = ["volume_ratio" if p["medium"] == "gas" else "fluid_volume_ratio",
                  "pressure" if p["medium"] == "gas" else "bottom_pressure",
                  "stiffness", "wrinkled_extent", "extent_rate", "band_start", "band_end", "negative_eigenvalues"]
        common.write_csv(os.path.join(outdir, f"{NAME}_{tag}.csv"), header,
                         zip(*(p[f] for f in ("x", "y", "stiffness", "extent", "extent_rate", "band_start", "band_end",
                                              "negative_eigenvalues"))))
    np.savez(os.path.join(outdir, NAME + ".npz"), **arrays)
    common.write_json(os.path.join(outdir, NAME + ".json"), summary)

    # ---------------------------------------------------------------- plot
    plot_paths(paths, numbers, os.path.join(outdir, f"{NAME}_paths.png"), args.nodes)
    plot_relation(paths, os.path.join(outdir, f"{NAME}_relation.png"), args.nodes)
    return summary


STYLE = {"M0.5": dict(color="tab:red", ls="-"), "uniform": dict(color="tab:blue", ls="--")}


def plot_paths(paths: dict, numbers: dict, path: str, nodes: int) -> str:
    """Draw load, stiffness and wrinkled extent along the four paths (gas left, fluid right); write the figure.

    Parameters
    ----------
    paths : dict
        The paths of :func:`trace`.
    numbers : dict
        Their :func:`analyse` (the marked points).
    path : str
        The PNG file.
    nodes : int
        Mesh nodes, for the title.

    Returns
    -------
    str
        ``path``.
    """
    fig, axes = common.figure(3, 2, figsize=(9.6, 7.9), sharex="col")
    labels = {"gas": (r"gas volume ratio $V/V_{pre}$", r"pressure $p\,A_0/(C_1H_0)$",
                      r"stiffness $dp/d(V/V_{pre})$"),
              "fluid": (r"fluid volume ratio $V_f/V_{pre}$", r"bottom pressure $\rho z_w$",
                        r"stiffness $d(\rho z_w)/d(V_f/V_{pre})$")}
    for col, medium in enumerate(("gas", "fluid")):
        xlabel, ylabel, klabel = labels[medium]
        a, b, c = axes[0, col], axes[1, col], axes[2, col]
        for key in CASES:
            p = paths[f"{key}/{medium}"]
            style = STYLE[key]
            a.plot(p["x"], p["y"], lw=1.6, label=p["label"], **style)
            b.plot(p["x"], p["stiffness"], lw=1.4, label=p["label"], **style)
            c.plot(p["x"], p["extent"], lw=1.6, label=p["label"], **style)
        n = numbers[f"M0.5/{medium}"]
        for ax in (a, b, c):
            if "x_extent_fastest" in n:
                ax.axvline(n["x_extent_fastest"], color="0.4", ls=":", lw=1)
            ax.grid(alpha=0.3)
        if "x_extent_fastest" in n:
            c.annotate("band retreats fastest (M = 0.5)", (n["x_extent_fastest"], 0.55), xytext=(6, 0),
                       textcoords="offset points", fontsize=8, color="0.3")
        if medium == "fluid":
            b.axhline(RHO * DELTA * ASPECT, color="k", lw=0.8, ls="-.", label=r"rigid tube, $\rho\,\delta L$")
        if medium == "gas" and "stiffness_zero_at" in numbers["uniform/gas"]:
            u = numbers["uniform/gas"]
            a.plot(u["stiffness_zero_at"], u["load_max"], "k^", ms=7, label="pressure maximum (uniform)")
        b.axhline(0, color="k", lw=0.6)
        a.set_ylabel(ylabel)
        b.set_ylabel(klabel)
        c.set_ylabel(r"wrinkled extent (length in $Z/L$)")
        c.set_ylim(-0.02, 1.05)
        c.set_xlabel(xlabel)
        if medium == "gas":
            c.set_xscale("log")
            c.set_xticks([1, 1.5, 2, 3, 4, 6, 8])
            c.set_xticklabels(["1", "1.5", "2", "3", "4", "6", "8"])
            c.minorticks_off()
        a.legend(fontsize=8)
        b.legend(fontsize=8)
        a.set_title(f"{medium}, volume control", fontsize=10)
    fig.suptitle(rf"Stiffness beside the wrinkled extent: L = {ASPECT:g}, $\delta$ = {DELTA:g}, $\alpha$ = 0.1, "
                 rf"$\rho$ = {RHO:g} (fluid), {nodes} nodes", fontsize=10)
    return common.save_figure(fig, path)


def plot_relation(paths: dict, path: str, nodes: int) -> str:
    """Draw the stiffness against the wrinkled extent, coloured by the volume ratio; write the figure.

    Parameters
    ----------
    paths : dict
        The paths of :func:`trace`.
    path : str
        The PNG file.
    nodes : int
        Mesh nodes, for the title.

    Returns
    -------
    str
        ``path``.
    """
    from matplotlib.colors import LogNorm

    fig, axes = common.figure(1, 2, figsize=(11, 4.3))
    for ax, medium in zip(axes, ("gas", "fluid")):
        p = paths[f"M0.5/{medium}"]
        order = np.argsort(p["x"])
        x = p["x"][order]
        norm = LogNorm(vmin=max(float(x[0]), 0.01), vmax=float(x[-1]))
        points = ax.scatter(p["extent"][order], p["stiffness"][order], c=np.maximum(x, norm.vmin), s=9, cmap="viridis",
                            norm=norm)
        ax.annotate("start (pre-stretched)", (p["extent"][order][0], p["stiffness"][order][0]),
                    xytext=(-10, 18) if medium == "gas" else (-40, -8),
                    textcoords="offset points", ha="right", fontsize=8, arrowprops=dict(arrowstyle="->", lw=0.6))
        ax.annotate(f"end ({'V' if medium == 'gas' else 'V_f'}/Vpre = {x[-1]:g})",
                    (p["extent"][order][-1], p["stiffness"][order][-1]), xytext=(25, 25), textcoords="offset points",
                    fontsize=8, arrowprops=dict(arrowstyle="->", lw=0.6))
        ax.plot(p["extent"][order], p["stiffness"][order], color="0.7", lw=0.6, zorder=0)
        bar = fig.colorbar(points, ax=ax)
        bar.set_label(r"$V/V_{pre}$ (log scale)" if medium == "gas" else r"$V_f/V_{pre}$ (log scale)")
        candidates = (1, 1.5, 2, 3, 5, 8) if medium == "gas" else (0.01, 0.1, 1, 8)
        ticks = [t for t in candidates if norm.vmin <= t <= norm.vmax]
        bar.set_ticks(ticks)
        bar.set_ticklabels([f"{t:g}" for t in ticks])
        bar.ax.minorticks_off()
        ax.set_xlabel(r"wrinkled extent (length in $Z/L$)")
        ax.set_ylabel(r"$dp/d(V/V_{pre})$" if medium == "gas" else r"$d(\rho z_w)/d(V_f/V_{pre})$")
        ax.set_title(f"{medium}, M = 0.5, volume control", fontsize=10)
        ax.grid(alpha=0.3)
    fig.suptitle(f"Stiffness against wrinkled extent, the path parametrised by the volume (colour); {nodes} nodes",
                 fontsize=10)
    return common.save_figure(fig, path)


if __name__ == "__main__":
    main()


def section(result: dict, figures: str = "figures") -> str:
    """This study's part of ``docs/studies.md``, every number from ``result`` (``softening.json``).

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
    nodes, setup, page, paths = result["nodes"], result["setup"], result["page"], result["paths"]
    g, gu, f, fu = (paths[k] for k in ("M0.5/gas", "uniform/gas", "M0.5/fluid", "uniform/fluid"))
    rigid = setup["rigid_tube_fluid_stiffness"]
    targets = setup["targets"]
    gap = max(v["derivative_check"] for v in paths.values() if v["derivative_check"] is not None)
    ratio = gu["stiffness_early"] / g["stiffness_early"]
    peak_above = page["uniform_stiffness_at_peak"] < g["stiffness_max"]
    folds = {k: v["fold_counts"] for k, v in paths.items()}
    stable_paths = [k for k in paths if not folds[k]["unstable"]]
    modes = folds["M0.5/gas"]["modes"]
    monotone_fluid = f["spearman_all"] > 0.99
    uniform_max = (f"a pressure maximum `p = {gu['load_max']:.3f}` at `V/Vpre = {gu['stiffness_zero_at']:.2f}`"
                   if "stiffness_zero_at" in gu else f"{gu['stiffness_end']:.3g} at `V/Vpre = {gu['x_end']:g}`")
    names = {"M0.5/gas": "the `M = 0.5` gas path", "M0.5/fluid": "the `M = 0.5` fluid path",
             "uniform/gas": "the uniform gas path", "uniform/fluid": "the uniform fluid path"}
    lines = ["## Softening and wrinkling", "",
             "*Question.* Is the membrane soft where it is wrinkled? The paper relates wrinkling",
             "to stretch-induced softening and stiffening, where the slope of the equilibrium path falls",
             "or rises. Along each path the stiffness is set beside the wrinkled extent, the total",
             "length (in `Z/L`) of the wrinkled intervals.", "",
             "*Setup.* `wrinkle_casadi/studies/softening.py` (`wrinkle-casadi study softening`, or",
             f"`python scripts/softening.py`). Two membranes, `L = {setup['aspect']:g}`, `alpha = {setup['alpha']:g}`, "
             f"`delta = {setup['delta']:g}`,",
             f"fixed ends, {nodes} nodes: the reference case `M = 0.5`, which is hoop-wrinkled over its whole",
             "length after the pre-stretch, and a uniform membrane (`M = 1`), which sits on the",
             "tense/wrinkled boundary. Both are loaded under volume control:", "",
             f"- gas, `V/Vpre` from 1 to {targets['M0.5/gas']:g}, stiffness `k = dp/d(V/Vpre)`;",
             f"- fluid (`rho = {setup['fluid_density']:g}`), `Vf/Vpre` up to {targets['M0.5/fluid']:g} (`M = 0.5`) or "
             f"{targets['uniform/fluid']:g} (uniform, whose surface",
             "  reaches the top disk soon after). The stiffness is `k = d(rho zw)/d(Vf/Vpre)`, the rate of",
             f"  the bottom pressure. A rigid tube of the pre-stretched radius gives `rho delta L = {rigid:g}`.", "",
             "*Derivatives.* The derivatives are finite differences along dense path points. The",
             f"arclength step control aims at {setup['step_target_iterations']} corrector iterations instead of the "
             f"default, which gives {g['points']} points on the `M = 0.5` gas path.",
             "The stiffness is taken with `numpy.gradient` on the non-uniform points (second order). It is",
             f"checked against central differences of independent solves (half-width {page['derivative_half_width']:g}) "
             f"at {page['derivative_check_points']} points, and",
             f"the largest relative gap is {gap:.2g}. The module docstring says why dense independent solves are not "
             "used instead.", "",
             common.image(figures, "softening_paths.png", "Pressure, stiffness and wrinkled extent along the gas and "
                          "fluid paths"), "",
             common.image(figures, "softening_relation.png", "Stiffness against wrinkled extent along the M = 0.5 paths"),
             "", f"*Findings* ({nodes} nodes; all numbers from `softening.json`):", "",
             "- **Soft while wrinkled (gas).** While more than half the length of the `M = 0.5`",
             f"  membrane is hoop-wrinkled, `dp/d(V/Vpre)` stays at or below {g['stiffness_max_while_half_wrinkled']:.3g}. "
             f"It is {g['stiffness_early']:.3g} at",
             f"  `V/Vpre = {g['x_early']:g}`. The uniform membrane, which never wrinkles, has {gu['stiffness_early']:.3g} "
             f"there, {ratio:.0f} times more.",
             f"  The pressure at `V/Vpre = 1.2` is only {page['pressure_at_1.2']:.3g}, against "
             f"{page['uniform_pressure_at_1.2']:.3g} for the uniform membrane.",
             "  Its wrinkled sections can widen up to their natural width with no hoop stress.",
             "- **The band's retreat is the stiffening (gas).** The stiffness is lowest "
             f"({g['stiffness_min_before_peak']:.3g}) at",
             f"  `V/Vpre = {g['x_stiffness_min_before_peak']:.3f}`. The band's lower edge leaves the bottom disk at "
             f"{g['x_band_leaves_bottom']:.3f} and the band",
             f"  retreats fastest at {g['x_extent_fastest']:.3f} (`d extent/d(V/Vpre) = {g['extent_rate_fastest']:.3g}`, "
             f"extent {g['extent_at_extent_fastest']:.2f}). The stiffness",
             f"  rises fastest at {g['x_stiffening_fastest']:.3f} (extent {g['extent_at_stiffening_fastest']:.2f}) and "
             f"peaks at {g['stiffness_max']:.3g} at `V/Vpre = {g['x_stiffness_max']:.3f}`, where the",
             f"  extent is {page['extent_at_peak']:.3f}. That peak is {'above' if peak_above else 'below'} the uniform "
             f"membrane's value at the same volume,",
             f"  {page['uniform_stiffness_at_peak']:.3g}. Up to the peak, stiffness and extent have a Spearman "
             f"correlation of {g['spearman_before_peak']:.3f}.",
             "- **The late softening is not wrinkling (gas).** After the peak the `M = 0.5` membrane",
             f"  softens from {g['stiffness_max']:.3g} to {g['stiffness_end']:.2g} at `V/Vpre = {g['x_end']:g}`. Over the "
             f"same range the extent only creeps",
             f"  from {page['extent_at_peak']:.3f} to {g['extent_end']:.3f}, a boundary layer under the top disk"
             + (" that never vanishes." if g["band_vanishes_at"] is None else "."),
             f"  The uniform membrane softens in the same way with no wrinkle at all, from {gu['stiffness_start']:.3g} "
             f"down to {uniform_max}.",
             "  So the growing softness at large volumes belongs to the material and the geometry, not to the wrinkles.",
             f"- **Fluid: stiffness and band fall together.** For `M = 0.5` the bottom-pressure stiffness starts at "
             f"{f['stiffness_start']:.3g},",
             f"  the rigid tube's {rigid:g} (the surface is at the disk), and falls "
             f"{'monotonically ' if monotone_fluid else ''}to {f['stiffness_end']:.2g} at `Vf/Vpre = {f['x_end']:g}`.",
             f"  Over the same range the band above the surface shrinks from {f['extent_start']:.2f} to "
             f"{f['extent_end']:.3f} of `L`, fastest at",
             f"  `Vf/Vpre = {f['x_extent_fastest']:.2f}`" + (", and it never vanishes." if f["band_vanishes_at"] is None
                                                           else ".")
             + f" The Spearman correlation is {f['spearman_all']:+.4f}.",
             "- **The wrinkled membrane is the softer container.** At `Vf/Vpre` = "
             + " and ".join(f"{x:g}" for x in page["fluid_volumes"]) + ", the",
             "  `M = 0.5` membrane (extent " + " and ".join(f"{x:.2f}" for x in page["fluid_extent"]) + ") has "
             + " and ".join(f"{x:.3f}" for x in page["fluid_relative_stiffness"])
             + " of the rigid tube's stiffness. The uniform membrane, with no band, has "
             + " and ".join(f"{x:.3f}" for x in page["uniform_fluid_relative_stiffness"]) + ".",
             f"- The smallest extents of the `M = 0.5` paths are {g['extent_end']:.3f} (gas) and "
             f"{f['extent_end']:.3f} (fluid), and the",
             f"  uniform membrane has extent {max(gu['extent_start'], gu['extent_end'], fu['extent_end']):g} on both "
             "paths. "
             + ("Every point is axisymmetrically stable under volume control."
                if all(v["stable_everywhere"] for v in paths.values()) else
                "Not every point is axisymmetrically stable under volume control."),
             f"- **Folds** (`folds`, every point checked against `n = 1..{modes}`). The `M = 0.5` gas path is",
             f"  unstable to folds at {common.folds_text(folds['M0.5/gas'])}: its band carries the gas "
             "pressure."
             + (f" Stable at every point: {common.joined([names[k] for k in stable_paths])}." if stable_paths else ""),
             "",
             "*In short.* Wrinkling and softness go together at the start of inflation. The wrinkled",
             "membrane takes in gas at almost no pressure, and the retreat of the band is a stiffening,",
             f"with rank correlation {g['spearman_before_peak']:.3f} up to the peak. After the peak, softening continues "
             "without",
             "wrinkles: it is the same geometric and material softening that brings the uniform tube to",
             "its pressure maximum. The soft, wrinkled gas states are, however, not minimisers against",
             "folds of finite wave number"
             + ("; the wrinkled fluid states, whose band is dry, are." if not folds["M0.5/fluid"]["unstable"] else "."),
             "", common.run_line(result, NAME), ""]
    return "\n".join(lines)
