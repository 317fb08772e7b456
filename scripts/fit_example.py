"""Write docs/fit.md: the fit formulation and a worked example, every number computed here.

The example: pressure-volume data of a gas-inflated tube (``L = 8``, ``delta = 1.2``,
Mooney-Rivlin ``alpha = 0.1``, linear thickness ``M = 0.7``) computed by the model itself
and perturbed by Gaussian noise; ``alpha`` and ``M`` are fitted by both routes, from a
grid of poor first values, and the sensitivities of the pressure maximum are compared with
central differences.

Usage: ``python scripts/fit_example.py [--quick] [--out docs/fit.md] [--figure docs/figures/fit_example.png]``.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import wrinkle_casadi as w

TRUE = {"alpha": 0.1, "M": 0.7}
NOISE = 0.003
BOUNDS = {"M": (0.2, 0.99)}  # M and 2 - M give the same gas curve (the tube is symmetric)
START = (0.3, 0.4)  # (alpha, M) of the worked example
STARTS = [(0.01, 0.3), (0.5, 0.3), (0.01, 0.95), (0.5, 0.95), (0.1, 0.4)]  # (alpha, M) of the robustness table
THREE = (0.5, 0.3, 1.1)  # (alpha, M, delta): a start of the three-parameter fit


def case(nodes: int, alpha: float, m: float) -> w.Case:
    return w.Case(nodes=nodes, aspect=8, delta=1.2, thickness=w.LinearThickness(m), material=w.MooneyRivlin(alpha))


def fit_from(nodes: int, data, start: tuple[float, float], method: str):
    return w.fit(case(nodes, *start), data, ["alpha", "M"], bounds=BOUNDS, method=method)


def run(nodes: int, points: int) -> dict:
    """Data, the two routes from every start, and the sensitivities of the fitted membrane."""
    data = w.synthetic_data(case(nodes, TRUE["alpha"], TRUE["M"]), None, np.linspace(1.3, 8.0, points), noise=NOISE,
                     seed=2)
    fits = {method: fit_from(nodes, data, START, method) for method in ("simultaneous", "sequential")}
    rows = []
    for alpha, m in STARTS:
        for method in ("simultaneous", "sequential"):
            began = time.perf_counter()
            found = fit_from(nodes, data, (alpha, m), method)
            rows.append({"start": (alpha, m), "method": method, "converged": found.converged,
                         "parameters": found.parameters, "iterations": found.iterations,
                         "seconds": time.perf_counter() - began, "route": found.route})
    for method in ("simultaneous", "sequential"):
        began = time.perf_counter()
        found = w.fit(w.Case(nodes=nodes, aspect=8, delta=THREE[2], thickness=w.LinearThickness(THREE[1]),
                             material=w.MooneyRivlin(THREE[0])), data, ["alpha", "M", "delta"], bounds=BOUNDS,
                      method=method)
        rows.append({"start": THREE, "method": method, "converged": found.converged, "parameters": found.parameters,
                     "iterations": found.iterations, "seconds": time.perf_counter() - began, "route": found.route})
    best = fits["sequential"]
    fitted = case(nodes, best.parameters["alpha"], best.parameters["M"])
    rates = {}
    for output in ("limit_pressure", "limit_volume_ratio"):
        exact = w.sensitivities(fitted, None, output, ["alpha", "M", "delta"])
        fd = {}
        for name, h in (("alpha", 1e-5), ("M", 1e-5), ("delta", 1e-5)):
            values = []
            for sign in (1, -1):
                moved = dict(best.parameters, delta=1.2)
                moved[name] += sign * h
                values.append(w.sensitivities(case(nodes, moved["alpha"], moved["M"]) if name != "delta" else
                                            w.Case(nodes=nodes, aspect=8, delta=moved["delta"],
                                                   thickness=w.LinearThickness(moved["M"]),
                                                   material=w.MooneyRivlin(moved["alpha"])),
                                            None, output, ["alpha"]).value)
            fd[name] = (values[0] - values[1]) / (2 * h)
        rates[output] = (exact, fd)
    return {"nodes": nodes, "data": data, "rows": rows, "fits": fits, "rates": rates}


def page(result: dict, figure: str, out: str) -> str:
    fits, data = result["fits"], result["data"]
    sim, seq = fits["simultaneous"], fits["sequential"]
    s, q = sim.summary(), seq.summary()
    lines = [
        "# Fitting the model to measurements",
        "",
        "Written by `scripts/fit_example.py` (every number below is computed by it; run it again after a change).",
        "",
        "`wrinkle-casadi fit DATA.csv --free alpha,M` (or `wrinkle_casadi.fit`) finds the material constants,",
        "the thickness law `M`, the pre-stretch `delta` (and `c1_mpa` for dimensional data) that reproduce measured",
        "points: `volume_ratio, pressure`; `volume_ml, pressure_kpa` with a dimensional case; or",
        "`fluid_volume_ratio, fluid_level`; with an optional `weight` column. Every point is taken under volume",
        "control, so points past a pressure maximum are fine.",
        "",
        "## Formulation",
        "",
        "The free parameters `theta` enter the equilibrium equations `R(y, P) = 0` of the case's discretisation",
        "through its parameter vector `P`: the material constants, the element thicknesses `h_e = M + 2 (1 - M) Z_e/L`,",
        "the top `z_N = delta L`, and the radius `Af` of the disks, which the pre-stretch fixes. The pre-stretch",
        "(the uniform-tension cylinder, `docs/theory.md` section 8) is written as `N + 2` equations",
        "`G(q, theta) = 0` in `q = (l_1..l_N, tau, l*)`: `h_e Wbar'(l_e) = tau`, `sum l_e dZ_e = delta L`,",
        "`h* Wbar'(l*) = tau` at the thinnest section; then `Af = l*^-1/2` and `Vpre = pi Af^2 delta L`, so a",
        "measured `V/Vpre` is the volume `V_i = (V/Vpre)_i Vpre(theta, q)`.",
        "",
        "*Simultaneous route* (`--method simultaneous`): one Ipopt problem whose unknowns are `theta`, `q` and the unknowns `y_i` of",
        "every data point (nodal positions and the pressure, or the level), whose constraints are `G = 0` and",
        "`R(y_i, P_i(theta, q)) = 0`, and whose objective is `1/2 sum w_i (p_i - p_i^data)^2 / s^2` (`s` the largest",
        "measured value); the exact Hessian of the Lagrangian comes from one data point's equations expanded to SX",
        "and mapped over the points. It starts from a volume-controlled path at the first values (Newton at each",
        "measured volume), a feasible point, so Ipopt's first barrier parameter is `1e-3`. Ipopt tries its",
        "gradient-based problem scaling, then none, from the same first point. The equations are judged in NumPy",
        "afterwards (largest residual below `1e-8` of the largest unknown).",
        "",
        "*Sequential route* (`--method sequential`): for given `theta` every point is solved by Newton from the",
        "states of the last `theta` (moving the parameters there in steps where that fails, and along a new path at",
        "`theta` where that fails too);",
        "SciPy's bounded trust-region least squares minimises the weighted misfits over `theta` alone, with the",
        "exact Jacobian `d p_i/d theta` of the implicit function theorem: `dq/dtheta = -G_q^-1 G_theta`,",
        "`dy_i/dtheta = -J_y^-1 R_P (P_theta + P_q dq/dtheta)` (one sparse solve a point).",
        "",
        "*Uncertainty*: with that Jacobian `J` of the weighted misfits at the optimum, `s^2 = r.r/(m - k)` and the",
        "covariance `s^2 (J^T J)^-1`: standard errors, correlation, RMS. The parameters are identifiable when",
        f"`J diag(max(|theta|, 1e-3))` has a condition number at most `{w.FitResult.IDENTIFIABLE_CONDITION:g}`; otherwise the fit",
        "names the combination of relative changes the data do not determine (its smallest right singular vector)",
        "and reports no standard errors (`tests/test_fit.py`: two Ogden terms of equal exponent, whose moduli enter",
        "only as their sum).",
        "",
        "*Sensitivities* (`wrinkle_casadi.sensitivities`): the same implicit-function derivatives",
        "of the pressure at a volume, the volume at a pressure, the level at a fluid volume, a band's start and end",
        "(the interpolated zero of the switching indicator, through the two elements' stretches), and the first",
        "pressure maximum and its volume, from the extended system `R = 0`, `J_y phi + R_V = 0`, `phi_p = 0` in",
        "`(y, V, phi)` (one solve with its Jacobian).",
        "",
        "Choices where the issue was silent: the data volumes are held as ratios to the pre-stretched volume at each",
        "`theta` (as the case's loads are); `c1_mpa` scales the pressure only, the dimensionless constants keep their",
        "values (`C2/C1` is kept when `C1` is fitted); `M` and `2 - M` give the same gas curve on the symmetric clamped",
        "tube, so a fit of `M` should be bounded on one side of 1; only the relaxed energy with the relaxed",
        "pre-stretch and a fixed end is fitted (the pre-stretched state is then the cylinder written above).",
        "",
        f"## Worked example ({result['nodes']} nodes)",
        "",
        f"Synthetic data: the tube `L = 8`, `delta = 1.2`, `alpha = {TRUE['alpha']}`, `M = {TRUE['M']}` inflated by gas,",
        f"the pressure at {data.points} volumes from `V/Vpre = 1.3` to 8 (through the pressure maximum and the bulge",
        f"plateau), plus Gaussian noise of standard deviation `{NOISE}`. Fitted `alpha` and `M` (`M` bounded to",
        f"`{BOUNDS['M'][0]}:{BOUNDS['M'][1]}`), from `alpha = {START[0]}`, `M = {START[1]}`:",
        "",
        "| route | alpha | M | rms | iterations | time s |",
        "|---|---|---|---|---|---|",
    ]
    for name, found, summary in (("sequential", seq, q), ("simultaneous", sim, s)):
        e = summary["standard_errors"] or {}
        spread = {k: f" +- {e[k]:.5f}" if k in e else " (no standard error)" for k in TRUE}
        state = "" if found.converged else f" (did not converge: {found.message})"
        lines.append(f"| {name}{state} | {found.parameters['alpha']:.5f}{spread['alpha']} | "
                     f"{found.parameters['M']:.4f}{spread['M']} | {summary['rms']:.4f} | {found.iterations} | "
                     f"{summary['timing']['total_s']:.2f} |")
    if sim.converged and seq.converged:
        difference = max(abs(sim.parameters[k] - seq.parameters[k]) for k in sim.parameters)
        lines += ["", f"Both routes reach the same optimum (largest difference of the parameters {difference:.1e}); "
                  "the true values are within "
                  f"{max(abs(seq.parameters[k] - TRUE[k]) / q['standard_errors'][k] for k in TRUE):.2f} standard "
                  f"errors; the correlation of `alpha` and `M` is {q['correlation'][0][1]:+.3f}; condition number "
                  f"{q['condition_number']:.3g}."]
    lines += [
        "",
        "Iterations are misfit evaluations, each solving every point (sequential), and Ipopt iterations over both",
        "scalings tried (simultaneous).",
        "",
        f"![data, fitted curve with its bands, residuals]({os.path.relpath(figure, os.path.dirname(os.path.abspath(out)))})",
        "",
        "### From poor first values",
        "",
        "Two free parameters from five first values, then three (`alpha, M, delta`) from one:",
        "",
        "| first values | route | converged | alpha | M | delta | iterations | time s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in result["rows"]:
        p = row["parameters"]
        delta = f"{p['delta']:.4f}" if "delta" in p else "(1.2)"
        lines.append(f"| {', '.join(f'{v:g}' for v in row['start'])} | {row['method']} | {row['converged']} | "
                     f"{p['alpha']:.5f} | {p['M']:.4f} | {delta} | {row['iterations']} | {row['seconds']:.2f} |")
    seconds = {m: np.median([r["seconds"] for r in result["rows"] if r["method"] == m and len(r["start"]) == 2])
               for m in ("simultaneous", "sequential")}
    two = [r for r in result["rows"] if len(r["start"]) == 2]
    three = {r["method"]: r["converged"] for r in result["rows"] if len(r["start"]) == 3}
    count = {m: sum(r["converged"] for r in two if r["method"] == m) for m in ("simultaneous", "sequential")}
    retried = sum(1 for r in two if r["method"] == "simultaneous" and len(r["route"]["attempts"]) > 1)
    lines += [
        "",
        f"With two parameters: converged from {count['sequential']} of {len(STARTS)} first values (sequential) and "
        f"{count['simultaneous']} of {len(STARTS)} (simultaneous); median time {seconds['sequential']:.2f} s and "
        f"{seconds['simultaneous']:.2f} s; {retried} simultaneous runs went on to the second scaling. The simultaneous",
        "route builds the expanded Hessian before its first iteration, and from poor first",
        "values Ipopt's steps in the parameters can leave the linearised equilibria far behind (the constraint",
        "violation grows and the line search stalls); the sequential route keeps every state an equilibrium, but",
        "its trials can lead it to parameters where the volume-controlled path does not reach the largest measured",
        "volume, where it stops, while the states of the simultaneous route are free.",
        f"With three parameters from {', '.join(f'{v:g}' for v in THREE)}: sequential "
        f"{'converged' if three['sequential'] else 'did not converge'}, simultaneous "
        f"{'converged' if three['simultaneous'] else 'did not converge'}. The default, `--method auto`, runs the",
        "sequential route and, where it does not converge, the simultaneous one from the same first values; the",
        "answer says which route it is (`method`, and `route.tried`).",
        "",
        "### Sensitivities of the pressure maximum at the fitted values",
        "",
        "| output | value | d/d alpha | d/d M | d/d delta | largest relative difference to central differences |",
        "|---|---|---|---|---|---|",
    ]
    for output, (exact, fd) in result["rates"].items():
        worst = max(abs(exact.derivatives[k] - fd[k]) / abs(fd[k]) for k in fd)
        d = exact.derivatives
        lines.append(f"| {output} | {exact.value:.6f} | {d['alpha']:.5g} | {d['M']:.5g} | {d['delta']:.5g} | "
                     f"{worst:.1e} |")
    lines += ["", "Central differences with steps `1e-5`, each side a new case traced to its maximum.", ""]
    return "\n".join(lines)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="21 nodes, 8 points")
    parser.add_argument("--out", default=os.path.join("docs", "fit.md"))
    parser.add_argument("--figure", default=os.path.join("docs", "figures", "fit_example.png"))
    args = parser.parse_args(argv)
    result = run(21 if args.quick else 61, 8 if args.quick else 14)
    best = result["fits"]["sequential"]
    os.makedirs(os.path.dirname(args.figure) or ".", exist_ok=True)
    w.plot_fit(best, best.curve(), args.figure)
    text = page(result, args.figure, args.out)
    with open(args.out + ".tmp", "w", encoding="utf-8") as handle:
        handle.write(text)
    os.replace(args.out + ".tmp", args.out)
    print(text)
    return result


if __name__ == "__main__":
    main()
