"""Checks with known answers (docs/verification.md) and the consistency of the solvers.

* Long tubes far from their ends take the homogeneous solution: ``p = W2/(l1 l2)`` and,
  for closed ends free to slide (``F = 0``), also ``2 W1 = p l2^2`` (Haughton & Ogden
  1979), whose ``p(l2)`` has a maximum for small ``alpha``.
* Newton on the residual and Ipopt on the energy find the same equilibrium; the volume
  controls give back the pressure and the level of the matching load controls.
* Second-order convergence in ``N``; smooth switching tends to exact switching.
* Stability beyond the pressure maximum: unstable under pressure control, stable under
  volume control (axisymmetric stability).

The numbers these tests measure are recorded with the ``measured`` fixture for
docs/verification.md.
"""

from __future__ import annotations

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.model.material import MooneyRivlin

ALPHA = 0.1


def stresses(l1, l2, alpha=ALPHA):
    return MooneyRivlin.stress_derivatives(l1, l2, alpha)


def mid_state(result: w.Result) -> tuple[float, float, float]:
    """(lambda1, lambda2, r) at Z = L/2: the node there and the mean of its two elements."""
    n = result.nodes["Z"].size - 1
    assert n % 2 == 0
    k = n // 2
    l1 = float(np.mean(result.elements["lambda1"][k - 1 : k + 1]))
    l2 = float(np.mean(result.elements["lambda2"][k - 1 : k + 1]))
    return l1, l2, float(result.nodes["r"][k])


def unknowns(membrane: w.Membrane, result: w.Result) -> np.ndarray:
    """Pressure-control unknowns (free nodal values) of a result."""
    full = np.empty(2 * result.nodes["Z"].size)
    full[0::2], full[1::2] = result.nodes["r"], result.nodes["z"]
    return full[membrane.problem.free]


def richardson_orders(values) -> np.ndarray:
    """Observed orders from successive differences on meshes refined by 2."""
    d = np.abs(np.diff(np.asarray(values, dtype=float)))
    return np.log2(d[:-1] / d[1:])


# ------------------------------------------------------------------ homogeneous closed tube (H&O 1979)
def closed_tube_state(l2, alpha=ALPHA):
    """Homogeneous closed tube free to extend, at hoop stretch ``l2 > 1``: ``(l1, p)``.

    Solves ``p = W2/(l1 l2)`` and ``2 W1 = p l2^2``, i.e. ``g(l1) = 2 l1 W1 - l2 W2 = 0``, by
    bisection on ``[l2^-1/2, 10 l2]`` (``g < 0`` at the left end, where ``W1 = 0``; ``g > 0``
    at the right end, where ``4 l1^2 (1 + alpha l2^2)`` dominates).
    """
    l2 = np.asarray(l2, dtype=float)

    def g(l1):
        w1, w2 = stresses(l1, l2, alpha)
        return 2 * l1 * w1 - l2 * w2

    lo, hi = l2**-0.5 * (1 + 1e-12), 10 * l2
    assert np.all(g(lo) < 0) and np.all(g(hi) > 0)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        negative = g(mid) < 0
        lo, hi = np.where(negative, mid, lo), np.where(negative, hi, mid)
    l1 = 0.5 * (lo + hi)
    _, w2 = stresses(l1, l2, alpha)
    return l1, w2 / (l1 * l2)


def closed_tube_maximum(alpha=ALPHA) -> tuple[float, float]:
    """(l2, p) at the pressure maximum of the homogeneous closed tube (golden section)."""
    a, b = 1.05, 3.0
    ratio = (np.sqrt(5) - 1) / 2
    for _ in range(100):
        c, d = b - ratio * (b - a), a + ratio * (b - a)
        if closed_tube_state(c, alpha)[1] > closed_tube_state(d, alpha)[1]:
            b = d
        else:
            a = c
    l2 = 0.5 * (a + b)
    return l2, float(closed_tube_state(l2, alpha)[1])


def test_homogeneous_closed_tube_curve_has_a_maximum_for_small_alpha(measured):
    l2 = np.linspace(1.01, 4.0, 300)
    l1, p = closed_tube_state(l2)
    w1, w2 = stresses(l1, l2)
    assert np.allclose(p, w2 / (l1 * l2), rtol=1e-12)
    assert np.allclose(2 * w1, p * l2**2, rtol=1e-9)
    peak = int(np.argmax(p))
    assert 0 < peak < l2.size - 1
    assert np.all(np.diff(p[: peak + 1]) > 0) and p[-1] < 0.9 * p[peak]
    l2_max, p_max = closed_tube_maximum()
    measured("tube.closed.maximum.p", p_max)
    measured("tube.closed.maximum.l2", l2_max)
    measured("tube.closed.maximum.l1", float(closed_tube_state(l2_max)[0]))
    assert 1.6 < l2_max < 1.9 and p_max == pytest.approx(p[peak], rel=1e-4)
    # neo-Hookean has the classical maximum too, at a lower pressure
    l2_neo, p_neo = closed_tube_maximum(0.0)
    measured("tube.closed.neo_hookean.p", p_neo)
    measured("tube.closed.neo_hookean.l2", l2_neo)
    assert p_neo < p_max


@pytest.fixture(scope="module")
def closed_tube():
    """Closed tube free to extend (sliding top, F = 0), delta = 1, L = 40, N = 160."""
    return w.Membrane(w.Case(aspect=40, delta=1.0, nodes=161, end="axial-force", axial_force=0.0))


@pytest.mark.parametrize("pressure", [0.6, 1.2, 1.5])
def test_long_closed_tube_takes_the_haughton_ogden_state(closed_tube, pressure, measured):
    """Mid-tube state: both homogeneous relations to 1e-6.

    The discrete equations hold exactly for a uniform cylinder (frustum volumes and the
    midpoint hoop stretch are exact there), so the only error is the end effect, which decays
    exponentially over the 20 radii to the middle, and the Newton tolerance 1e-10.
    """
    result = closed_tube.solve(w.Load("pressure", pressure))
    l1, l2, r = mid_state(result)
    w1, w2 = stresses(l1, l2)
    pressure_error = abs(w2 / (l1 * l2) / pressure - 1)
    length_error = abs(2 * w1 / (pressure * l2**2) - 1)
    measured(f"tube.closed.pressure_error[{pressure:g}]", pressure_error)
    measured(f"tube.closed.length_error[{pressure:g}]", length_error)
    measured("tube.closed.relation_error", [pressure_error, length_error])
    assert w2 / (l1 * l2) == pytest.approx(pressure, rel=1e-6)
    assert 2 * w1 == pytest.approx(pressure * l2**2, rel=1e-6)
    assert l2 == pytest.approx(r, abs=1e-8)
    # the state lies on the analytic curve p(l2)
    l1_curve, p_curve = closed_tube_state(l2)
    assert p_curve == pytest.approx(pressure, rel=1e-6)
    assert l1 == pytest.approx(float(l1_curve), rel=1e-6)
    # the tube got longer and is straight in the middle
    k = result.nodes["Z"].size // 2
    assert abs(result.nodes["r"][k + 1] - result.nodes["r"][k - 1]) < 1e-8
    assert result.top_position > 40.0 and result.axial_force == 0.0
    assert result.stability["negative_eigenvalues"] == 0


def test_long_closed_tube_limit_pressure_is_the_homogeneous_maximum(closed_tube, measured):
    """Volume control up to the maximum: the finite tube's peak pressure is the H&O maximum.

    The sampled peak (steps of 0.05) lies a little above the homogeneous maximum: the end
    disks of radius 1 stiffen the finite tube; the peak is sampled, not located.  Just
    past the samples Newton load stepping stalls: the smallest eigenvalue of the bordered
    Jacobian goes to 0 there (the volume-controlled path of a long tube snaps back as the
    bulge localises), so the samples stop at 3.25.
    """
    _, p_max = closed_tube_maximum()
    ratios = np.arange(2.8, 3.251, 0.05)
    pressures = np.array([closed_tube.solve(w.Load("volume-ratio", v)).pressure for v in ratios])
    peak = int(np.argmax(pressures))
    measured("tube.closed.peak.p", pressures[peak])
    measured("tube.closed.peak.ratio", ratios[peak])
    measured("tube.closed.peak.excess", pressures[peak] / p_max - 1)
    assert 0 < peak < ratios.size - 1  # a genuine interior maximum in V
    assert pressures[peak] == pytest.approx(p_max, rel=1e-3)


@pytest.mark.parametrize("pressure", [0.5, 1.0, 1.5])
def test_long_clamped_tube_homogeneous_middle(pressure, measured):
    """Clamped tube (L = 40, delta = 1.2): p = W2/(l1 l2) at the middle, l1 close to delta.

    Tolerance 1e-6 on p: the uniform cylinder solves the discrete equations exactly; end
    effects are exponentially small 20 radii in.  lambda1 differs from delta because the end
    regions, curved, use up (or give) some of the fixed length delta L; that is an O(1/L)
    effect, hence 5e-3.
    """
    membrane = w.Membrane(w.Case(aspect=40, delta=1.2, nodes=161))
    result = membrane.solve(w.Load("pressure", pressure))
    l1, l2, r = mid_state(result)
    _, w2 = stresses(l1, l2)
    measured(f"tube.clamped.pressure_error[{pressure:g}]", abs(w2 / (l1 * l2) / pressure - 1))
    measured(f"tube.clamped.l1_minus_delta[{pressure:g}]", l1 - 1.2)
    assert w2 / (l1 * l2) == pytest.approx(pressure, rel=1e-6)
    assert l2 == pytest.approx(r, abs=1e-8)
    assert l1 == pytest.approx(1.2, abs=5e-3)
    k = result.nodes["Z"].size // 2
    assert abs(result.nodes["r"][k + 1] - result.nodes["r"][k - 1]) < 1e-8
    assert result.stability["negative_eigenvalues"] == 0


# ------------------------------------------------------------------ Newton and Ipopt
def _cases():
    m05 = w.LinearThickness(0.5)
    fluid = dict(delta=1.5, thickness=m05, fluid_density=0.2)
    return {
        "gas-pressure-uniform": (w.Case(nodes=41, delta=1.2), w.Load("pressure", 0.5)),
        "gas-pressure-M0.5": (w.Case(nodes=41, delta=1.2, thickness=m05), w.Load("pressure", 0.5)),
        "gas-volume-M0.5": (w.Case(nodes=41, delta=1.2, thickness=m05), w.Load("volume-ratio", 1.8)),
        "gas-pressure-sliding": (w.Case(nodes=41, delta=1.2, thickness=m05, end="axial-force"),
                                 w.Load("pressure", 0.4)),
        "fluid-level-M0.5": (w.Case(nodes=41, **fluid), w.Load("fluid-level", 6.0)),
        "fluid-volume-M0.5": (w.Case(nodes=41, **fluid), w.Load("fluid-volume-ratio", 0.8)),
        # as much fluid as the pre-stretched tube holds: Ipopt's first level guess is the
        # top, where the fluid volume stops depending on the level, and the second start
        # (0.9 of the top) converges
        "fluid-volume-full-M0.5": (w.Case(nodes=81, **fluid), w.Load("fluid-volume-ratio", 1.0)),
    }


CASES = _cases()


@pytest.fixture(scope="module")
def newton_and_ipopt():
    out = {}
    for name, (case, load) in CASES.items():
        membrane = w.Membrane(case)
        out[name] = (membrane.solve(load), membrane.solve(load, solver="ipopt"))
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_newton_and_ipopt_find_the_same_equilibrium(newton_and_ipopt, name, measured):
    newton, ipopt = newton_and_ipopt[name]
    measured("newton_ipopt.nodes", max(np.max(np.abs(newton.nodes["r"] - ipopt.nodes["r"])),
                                       np.max(np.abs(newton.nodes["z"] - ipopt.nodes["z"]))))
    measured("newton_ipopt.pressure", abs(newton.pressure - ipopt.pressure))
    if newton.fluid_level is not None:
        measured("newton_ipopt.level", abs(newton.fluid_level - ipopt.fluid_level))
    assert newton.solver == "newton" and ipopt.solver == "ipopt"
    assert np.max(np.abs(newton.nodes["r"] - ipopt.nodes["r"])) < 1e-8
    assert np.max(np.abs(newton.nodes["z"] - ipopt.nodes["z"])) < 1e-8
    assert newton.pressure == pytest.approx(ipopt.pressure, abs=1e-8)
    if newton.fluid_level is not None:
        assert newton.fluid_level == pytest.approx(ipopt.fluid_level, abs=1e-8)
    assert newton.volume == pytest.approx(ipopt.volume, abs=1e-8)
    assert newton.residual_norm < 1e-9 and ipopt.residual_norm < 1e-8
    assert [b["kind"] for b in newton.wrinkled] == [b["kind"] for b in ipopt.wrinkled]
    # the load did deform the membrane
    assert np.max(np.abs(newton.nodes["r"] - newton.nodes["r"][0])) > 1e-2


def test_some_compared_case_is_wrinkled(newton_and_ipopt, measured):
    wrinkled = [name for name, (newton, _) in newton_and_ipopt.items() if newton.wrinkled]
    assert "fluid-level-M0.5" in wrinkled  # a hoop band up to the top
    band = newton_and_ipopt["fluid-level-M0.5"][0].wrinkled[0]
    measured("newton_ipopt.band_start", band["start"])
    assert band["kind"] == "hoop" and 0.3 < band["start"] < 0.6 and band["end"] == 1.0


# ------------------------------------------------------------------ volume controls
@pytest.mark.parametrize("solver", ["newton", "ipopt"])
@pytest.mark.parametrize("m_value", [1.0, 0.5])
def test_volume_control_multiplier_is_the_pressure(solver, m_value, measured):
    membrane = w.Membrane(w.Case(nodes=41, delta=1.2, thickness=w.LinearThickness(m_value)))
    for pressure in (0.3, 1.0):
        by_pressure = membrane.solve(w.Load("pressure", pressure), solver=solver)
        by_volume = membrane.solve(w.Load("volume-ratio", by_pressure.volume_ratio), solver=solver)
        measured("volume_control.gas.pressure", abs(by_volume.pressure - pressure))
        measured("volume_control.gas.nodes", np.max(np.abs(by_volume.nodes["r"] - by_pressure.nodes["r"])))
        assert by_volume.pressure == pytest.approx(pressure, abs=1e-9)
        assert by_volume.volume_ratio == pytest.approx(by_pressure.volume_ratio, abs=1e-12)
        assert np.max(np.abs(by_volume.nodes["r"] - by_pressure.nodes["r"])) < 1e-8
        assert by_volume.stability["control"] == "volume"


@pytest.mark.parametrize("solver", ["newton", "ipopt"])
def test_fluid_volume_control_gives_back_the_level(solver, measured):
    case = w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2)
    membrane = w.Membrane(case)
    for level in (3.0, 6.0, 9.0):  # top at z = 12; near the level maximum the level barely rises with the fluid volume
        by_level = membrane.solve(w.Load("fluid-level", level), solver=solver)
        by_volume = membrane.solve(w.Load("fluid-volume-ratio", by_level.fluid_volume_ratio), solver=solver)
        measured("volume_control.fluid", abs(by_volume.fluid_level - level))
        assert by_volume.fluid_level == pytest.approx(level, abs=1e-9)
        assert by_volume.fluid_volume == pytest.approx(by_level.fluid_volume, abs=1e-10)
        assert np.max(np.abs(by_volume.nodes["r"] - by_level.nodes["r"])) < 1e-8


# ------------------------------------------------------------------ second-order convergence
CONVERGENCE_NODES = (41, 81, 161, 321)


def _series(case_of, load, nodes=CONVERGENCE_NODES):
    volumes, radii, results = [], [], []
    for n in nodes:
        result = w.Membrane(case_of(n)).solve(load)
        volumes.append(result.volume)
        radii.append(mid_state(result)[2])  # node at Z = L/2 on every mesh
        results.append(result)
    return np.array(volumes), np.array(radii), results


CLEAN_CONVERGENCE = {
    "gas-uniform": (lambda n: w.Case(nodes=n, delta=1.2), w.Load("pressure", 0.5)),
    "gas-M1.5-standard-prestretch": (
        lambda n: w.Case(nodes=n, delta=1.2, thickness=w.LinearThickness(1.5), prestretch="standard"),
        w.Load("pressure", 0.3)),
    "fluid-uniform": (  # the surface crosses elements
        lambda n: w.Case(nodes=n, delta=1.2, fluid_density=0.2), w.Load("fluid-level", 5.0)),
}


@pytest.mark.parametrize("name", list(CLEAN_CONVERGENCE))
def test_second_order_convergence_in_n(name, measured):
    case_of, load = CLEAN_CONVERGENCE[name]
    volumes, radii, results = _series(case_of, load)
    assert all(not r.wrinkled for r in results)  # smooth solutions: no state boundary inside
    for label, values in (("volume", volumes), ("r(L/2)", radii)):
        orders = richardson_orders(values)
        quantity = "volume" if label == "volume" else "r"
        measured(f"convergence.orders.{quantity}[{name}]", orders)
        assert np.all((orders > 1.8) & (orders < 2.3)), f"{name} {label}: {values}, orders {orders}"


def test_convergence_with_a_wrinkled_band(measured):
    """Fluid, M = 1.5, delta = 1.5, standard pre-stretch, level 4: a hoop band in the middle.

    Errors of 41, 81, 161, 321 nodes against 641.  The local orders are not monotone: the
    energy's second derivatives jump inside the element that holds a band edge, and where
    that edge sits in its element changes with N.  The band edges show no clean order.  On
    641 nodes the first element is hoop-wrinkled as well (a short band at the bottom), hence
    the filter on the band length.
    Asserted: the mean order over the three refinements is at least 1.7 (over the first two at
    least 1.4) and every band edge is
    within one element length of the finest mesh's.
    """
    def case_of(n):
        return w.Case(nodes=n, delta=1.5, thickness=w.LinearThickness(1.5), prestretch="standard",
                      fluid_density=0.2)

    nodes = CONVERGENCE_NODES + (641,)
    volumes, radii, results = _series(case_of, w.Load("fluid-level", 4.0), nodes)
    bands = [[b for b in r.wrinkled if b["end"] - b["start"] > 0.1] for r in results]
    assert all(len(b) == 1 and b[0]["kind"] == "hoop" for b in bands)
    for label, values in (("volume", volumes), ("r(L/2)", radii)):
        errors = np.abs(values[:-1] - values[-1])
        mean_order = np.log2(errors[0] / errors[-2]) / 2  # 41 -> 161, both well above the finest's error
        overall = np.log2(errors[0] / errors[-1]) / 3
        quantity = "volume" if label == "volume" else "r"
        measured(f"convergence.band_fluid.order.{quantity}", overall)
        if quantity == "volume":
            measured("convergence.band_fluid.local_orders.volume", np.log2(errors[:-1] / errors[1:]))
        assert mean_order > 1.4 and overall > 1.7, f"{label}: errors {errors}"
    finest = bands[-1][0]
    measured("convergence.band_fluid.start", finest["start"])
    measured("convergence.band_fluid.end", finest["end"])
    for n, band in zip(nodes[:-1], bands[:-1]):
        element = 1.0 / (n - 1)
        measured("convergence.band_fluid.edge_offset", [abs(band[0]["start"] - finest["start"]) / element,
                                                        abs(band[0]["end"] - finest["end"]) / element])
        assert abs(band[0]["start"] - finest["start"]) < element
        assert abs(band[0]["end"] - finest["end"]) < element


def test_convergence_nonuniform_relaxed_prestretch_with_a_band(measured):
    """Gas, M = 0.5, delta = 1.2, p = 0.3, fixed ends: a hoop band near the top, up to it.

    Errors of 41, 81, 161, 321 nodes against 641.  The local orders scatter because the band
    edge moves through the grid, hence the mean order over 41 -> 161.
    """
    nodes = CONVERGENCE_NODES + (641,)
    volumes, radii, results = _series(lambda n: w.Case(nodes=n, delta=1.2, thickness=w.LinearThickness(0.5)),
                                      w.Load("pressure", 0.3), nodes)
    for label, values in (("volume", volumes), ("r(L/2)", radii)):
        errors = np.abs(values[:-1] - values[-1])
        mean_order = np.log2(errors[0] / errors[2]) / 2
        overall = np.log2(errors[0] / errors[3]) / 3
        quantity = "volume" if label == "volume" else "r"
        measured(f"convergence.band_gas.mean_order.{quantity}", mean_order)
        assert 1.8 < mean_order < 2.3 and overall > 1.8, f"{label}: errors {errors}"
    starts = np.array([r.wrinkled[0]["start"] for r in results])
    assert all(r.wrinkled[0]["kind"] == "hoop" and r.wrinkled[0]["end"] == 1.0 for r in results)
    errors = np.abs(starts[:-1] - starts[-1])
    measured("convergence.band_gas.start", starts[-1])
    measured("convergence.band_gas.mean_order.start", np.log2(errors[0] / errors[2]) / 2)
    assert np.all(errors < 1.0 / (np.array(nodes[:-1]) - 1))  # within one element
    assert errors[-1] < errors[0] / 8  # converging, at least first order on average


# ------------------------------------------------------------------ smooth switching
SMOOTH_WIDTHS = (0.02, 0.01, 0.005, 0.0025)
SMOOTH_CASES = {
    "fluid-M0.5-81": (dict(nodes=81, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2),
                      w.Load("fluid-level", 6.0)),
    "fluid-M0.5-161": (dict(nodes=161, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2),
                       w.Load("fluid-level", 6.0)),
    "gas-M0.5-81": (dict(nodes=81, delta=1.2, thickness=w.LinearThickness(0.5)), w.Load("pressure", 0.3)),
}


def _indicator_distance(result: w.Result) -> float:
    """Smallest distance of any element to a switching surface, in the smooth step's units."""
    l1, l2 = result.elements["lambda1"], result.elements["lambda2"]
    return float(np.min(np.abs(np.concatenate([l2 - l1**-0.5, l1 - l2**-0.5, l1 - 1, l2 - 1]))))


@pytest.mark.parametrize("name", list(SMOOTH_CASES))
def test_smooth_switching_tends_to_exact_switching(name, measured):
    """Differences smooth - exact at eps = 0.02, 0.01, 0.005, 0.0025 (all cases hoop-banded).

    On a fixed mesh the difference comes only from the few elements whose indicator
    lies within eps of a switching surface, so it is not a power of eps (it drops to exactly
    0 once no element is that close): no rate is asserted, only that the 0.0025 difference is
    below half the 0.02 one, and that the smooth solution is the exact one when eps is below
    every element's distance to a switching surface.
    """
    kwargs, load = SMOOTH_CASES[name]
    exact = w.Membrane(w.Case(**kwargs)).solve(load)
    assert exact.wrinkled
    dv, dr_max, dr_mid = [], [], []
    for width in SMOOTH_WIDTHS:
        smooth = w.Membrane(w.Case(switching="smooth", smooth_width=width, **kwargs)).solve(load)
        assert smooth.residual_norm < 1e-9
        dv.append(abs(smooth.volume - exact.volume))
        dr_max.append(np.max(np.abs(smooth.nodes["r"] - exact.nodes["r"])))
        dr_mid.append(abs(mid_state(smooth)[2] - mid_state(exact)[2]))
    dv, dr_max, dr_mid = map(np.array, (dv, dr_max, dr_mid))
    measured(f"smooth_exact.dv[{name}]", dv)
    assert dv[-1] < 0.5 * dv[0], f"volume differences {dv}"
    assert dr_max[-1] < 0.25 * dr_max[0], f"max radius differences {dr_max}"
    assert dr_mid[-1] < dr_mid[0], f"r(L/2) differences {dr_mid}"
    assert np.all(dv < 1e-4 * exact.volume) and np.all(dr_max < 1e-3)
    # below every element's distance to a switching surface the two energies coincide near
    # the exact solution, which is then the smooth one too
    width = 0.5 * _indicator_distance(exact)
    assert width > 1e-5
    smooth = w.Membrane(w.Case(switching="smooth", smooth_width=width, **kwargs)).solve(load)
    measured(f"smooth_exact.below_width[{name}]", width)
    measured("smooth_exact.below_dv", abs(smooth.volume - exact.volume))
    measured("smooth_exact.below_dr", np.max(np.abs(smooth.nodes["r"] - exact.nodes["r"])))
    assert np.max(np.abs(smooth.nodes["r"] - exact.nodes["r"])) < 1e-9
    assert smooth.volume == pytest.approx(exact.volume, abs=1e-9)


# ------------------------------------------------------------------ delta = 1
@pytest.mark.parametrize("end", ["fixed", "axial-force"])
def test_delta_one_starts_at_the_slack_corner(end):
    """delta = 1: the undeformed cylinder, l1 = l2 = 1, the corner of all four states."""
    membrane = w.Membrane(w.Case(nodes=41, delta=1.0, end=end,
                                 axial_force=0.0 if end == "axial-force" else None))
    nodes = membrane.prestretch.nodes
    assert np.allclose(nodes[0::2], 1.0) and np.allclose(nodes[1::2], membrane.problem.grid)
    assert membrane.prestretch.tension == 0.0 and membrane.axial_force == 0.0
    at_rest = membrane.result("pressure", membrane.start("pressure"), membrane.parameters(pressure=0.0))
    # the undeformed state is an equilibrium to rounding (element lengths L/N against the grid)
    assert at_rest.residual_norm < 1e-12 and np.all(at_rest.elements["state"] == 0)
    # ties count as tense: the corner keeps the stiffness of W (positive definite Hessian)
    assert at_rest.stability["negative_eigenvalues"] == 0
    for pressure in (0.1, 0.5):
        newton = membrane.solve(w.Load("pressure", pressure))
        ipopt = membrane.solve(w.Load("pressure", pressure), solver="ipopt")
        assert newton.residual_norm < 1e-9 and ipopt.residual_norm < 1e-8
        assert np.max(np.abs(newton.nodes["r"] - ipopt.nodes["r"])) < 1e-8
        assert np.max(np.abs(newton.nodes["z"] - ipopt.nodes["z"])) < 1e-8
        assert newton.volume_ratio > 1.0 and newton.max_radius > 1.0


# ------------------------------------------------------------------ stability past the limit point
@pytest.fixture(scope="module")
def clamped_volume_path():
    """Clamped tube L = 20, delta = 1.2, uniform, 81 nodes, solved at V/Vpre = 1.5 .. 4."""
    membrane = w.Membrane(w.Case(aspect=20, delta=1.2, nodes=81))
    ratios = np.round(np.arange(1.5, 4.001, 0.25), 6)
    results = [membrane.solve(w.Load("volume-ratio", v)) for v in ratios]
    return membrane, ratios, results


def test_pressure_maximum_of_the_clamped_tube(clamped_volume_path, measured):
    """p rises to a maximum and falls (81 nodes; 161 nodes agree to 1e-4); a parabola through
    the top three points places the maximum.  The homogeneous clamped tube has no maximum
    (W2/(l1 l2) at l1 = 1.2 rises to 1.907), so the limit point comes from the bulge forming
    in the middle."""
    _, ratios, results = clamped_volume_path
    p = np.array([r.pressure for r in results])
    peak = int(np.argmax(p))
    measured("stability.clamped.peak.p", p[peak])
    measured("stability.clamped.peak.ratio", ratios[peak])
    measured("stability.clamped.last.p", p[-1])
    assert 0 < peak < p.size - 1
    assert np.all(np.diff(p[: peak + 1]) > 0) and np.all(np.diff(p[peak:]) < 0)
    coeffs = np.polyfit(ratios[peak - 1 : peak + 2], p[peak - 1 : peak + 2], 2)
    p_max = np.polyval(coeffs, -coeffs[1] / (2 * coeffs[0]))
    measured("stability.clamped.parabola.p", p_max)
    measured("stability.clamped.parabola.ratio", -coeffs[1] / (2 * coeffs[0]))
    assert 1.70 < p_max < 1.76
    # below the homogeneous asymptote 2 (1 + alpha delta^2) / delta
    assert p_max < 2 * (1 + ALPHA * 1.2**2) / 1.2
    # the bulge: the largest radius is at the middle, growing fast past the peak
    radii = np.array([r.max_radius for r in results])
    assert all(r.max_radius == pytest.approx(mid_state(r)[2], abs=1e-12) for r in results)
    assert np.min(np.diff(radii[peak:])) > np.max(np.diff(radii[: peak - 1]))


def test_stability_past_the_limit_point(clamped_volume_path, measured):
    """Under volume control the whole path is (axisymmetrically) stable; under pressure
    control the states past the maximum (dp/dV < 0) have exactly one negative eigenvalue.

    This is Haynsworth's inertia relation for the bordered Hessian: n(H) = n(H on V' = 0) + 1
    exactly when dV/dp = V'^T H^-1 V' < 0, and along the equilibrium path dV/dp has the
    sign of dp/dV.
    """
    membrane, ratios, results = clamped_volume_path
    p = np.array([r.pressure for r in results])
    volume_counts = [r.stability["negative_eigenvalues"] for r in results]
    pressure_counts = [membrane.negative_eigenvalues("pressure", unknowns(membrane, r),
                                                     membrane.parameters(pressure=r.pressure))
                       for r in results]
    # pressure counts 0 up to a ratio and 1 from the next on (nan if they are not that pattern)
    switch = next((i for i, count in enumerate(pressure_counts) if count != 0), len(results))
    pattern = 0 < switch < len(results) and set(pressure_counts[switch:]) == {1}
    measured("stability.clamped.pressure_stable_to", ratios[switch - 1] if pattern else float("nan"))
    measured("stability.clamped.pressure_unstable_from", ratios[switch] if pattern else float("nan"))
    assert volume_counts == [0] * len(results)
    for i in range(1, len(results) - 1):
        rising = p[i - 1] < p[i] < p[i + 1]
        falling = p[i - 1] > p[i] > p[i + 1]
        if rising:
            assert pressure_counts[i] == 0, (ratios[i], pressure_counts)
        if falling:
            assert pressure_counts[i] == 1, (ratios[i], pressure_counts)
    assert pressure_counts[-1] == 1 and pressure_counts[0] == 0
    # a pressure-controlled solve at a pressure on the falling branch lands on the rising one
    falling_state = results[-1]
    direct = membrane.solve(w.Load("pressure", falling_state.pressure))
    assert direct.volume_ratio < ratios[int(np.argmax(p))]
    assert direct.stability["negative_eigenvalues"] == 0
