"""The pre-stretched state (docs/theory.md section 8).

Uniform thickness: both modes give the straight cylinder ``lambda1 = delta``,
``r = delta^-1/2``, zero hoop stress and ``p = 0``, an equilibrium of the case energy.

Non-uniform thickness (linear law, M = 0.5 thicker at the top, M = 1.5 thicker at the
bottom):

* ``relaxed`` mode: uniform axial force per unit undeformed circumference
  ``tau = h Wbar'(lambda1)``, radius ``min lambda1^-1/2``, ``sum lambda1 dZ = delta L``,
  every section but the thinnest hoop-wrinkled at ``p = 0``, default dead load
  ``2 pi tau``.
* ``standard`` mode: the end radii differ, the state is an equilibrium of the standard
  energy with both end radii free, and its hoop stress changes sign along ``Z``.
"""

from __future__ import annotations

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.discretisation.problem import Layout, Problem
from wrinkle_casadi.model.material import MooneyRivlin

ALPHA = 0.1
NODES = 41
DELTAS = (1.0, 1.2, 2.0)
MODES = ("relaxed", "standard")
HOOP = 1  # element state code of a hoop-wrinkled element


def prestretch_unknowns(membrane: w.Membrane) -> np.ndarray:
    """Unknowns of pressure control at the pre-stretched state (no solve)."""
    return membrane.prestretch.nodes[membrane.problem.free].copy()


def zero_load_result(membrane: w.Membrane) -> w.Result:
    """The pre-stretched state evaluated as it is, at p = 0 (residual, stresses, states)."""
    return membrane.result("pressure", prestretch_unknowns(membrane), membrane.parameters(pressure=0.0))


def natural_stretch(tau, h, alpha: float = ALPHA):
    """The stretch ``l >= 1`` with ``h Wbar'(l) = tau`` (vectorised bisection; ``Wbar'`` increases)."""
    h = np.asarray(h, dtype=float)
    lo, hi = np.ones_like(h), np.full_like(h, 10.0)
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        above = h * MooneyRivlin.uniaxial_force(mid, alpha) > tau
        hi, lo = np.where(above, mid, hi), np.where(above, lo, mid)
    out = 0.5 * (lo + hi)
    return float(out) if out.ndim == 0 else out


# ---------------------------------------------------------------------------- uniform
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("delta", DELTAS)
@pytest.mark.parametrize("energy", ["relaxed", "standard"])
def test_uniform_prestretch_is_the_straight_natural_cylinder(delta, mode, energy, measured):
    membrane = w.Membrane(w.Case(nodes=NODES, delta=delta, prestretch=mode, energy=energy))
    result = zero_load_result(membrane)
    r, z = result.nodes["r"], result.nodes["z"]
    grid = result.nodes["Z"]
    measured("prestretch.uniform.geometry", max(np.max(np.abs(result.elements["lambda1"] - delta)),
                                                np.max(np.abs(r - delta**-0.5)),
                                                np.max(np.abs(result.elements["lambda2"] - delta**-0.5)),
                                                np.max(np.abs(z - delta * grid))))
    measured("prestretch.uniform.sigma2", np.max(np.abs(result.elements["sigma2"])))
    measured("prestretch.uniform.residual", result.residual_norm)
    assert np.allclose(result.elements["lambda1"], delta, rtol=0, atol=1e-9)
    assert np.allclose(r, delta**-0.5, rtol=0, atol=1e-9)
    assert np.allclose(result.elements["lambda2"], delta**-0.5, rtol=0, atol=1e-9)
    assert np.allclose(z, delta * grid, rtol=0, atol=1e-8)
    # zero hoop stress and hoop membrane force; the axial stress is the uniaxial one
    assert np.max(np.abs(result.elements["sigma2"])) < 1e-8
    assert np.max(np.abs(result.elements["T2"])) < 1e-8
    assert np.allclose(result.elements["sigma1"], delta * MooneyRivlin.uniaxial_force(delta, ALPHA), atol=1e-8)
    assert result.pressure == 0.0
    assert result.residual_norm < 1e-9
    assert result.stability["negative_eigenvalues"] == 0
    assert result.volume_ratio == pytest.approx(1.0, abs=1e-12)
    assert result.volume == pytest.approx(np.pi * delta**-1.0 * delta * membrane.case.aspect, rel=1e-9)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("delta", DELTAS)
def test_uniform_prestretch_is_an_equilibrium_at_zero_pressure(delta, mode):
    membrane = w.Membrane(w.Case(nodes=NODES, delta=delta, prestretch=mode))
    for solver in ("newton", "ipopt"):
        result = membrane.solve(w.Load("pressure", 0.0), solver=solver)
        assert result.residual_norm < 1e-9
        assert result.pressure == 0.0
        assert np.max(np.abs(result.nodes["r"] - membrane.prestretch.nodes[0::2])) < 1e-8
        assert np.max(np.abs(result.nodes["z"] - membrane.prestretch.nodes[1::2])) < 1e-8
        assert result.wrinkled == [] or delta == 1.0  # tense (on the tense-hoop boundary)


@pytest.mark.parametrize("delta", [1.2, 2.0])
def test_uniform_axial_force_is_the_uniaxial_force(delta):
    """Default dead load 2 pi tau = 2 pi Wbar'(delta); the fixed end carries the same force."""
    expected = 2 * np.pi * MooneyRivlin.uniaxial_force(delta, ALPHA)
    fixed = w.Membrane(w.Case(nodes=NODES, delta=delta))
    sliding = w.Membrane(w.Case(nodes=NODES, delta=delta, end="axial-force"))
    assert fixed.prestretch.tension == pytest.approx(expected / (2 * np.pi), rel=1e-10)
    assert sliding.axial_force == pytest.approx(expected, rel=1e-10)
    assert zero_load_result(fixed).axial_force == pytest.approx(expected, rel=1e-9)
    # with the top disk free to slide under that load the state is still an equilibrium
    assert zero_load_result(sliding).residual_norm < 1e-9


# ---------------------------------------------------------------------------- relaxed, non-uniform
@pytest.mark.parametrize("delta", [1.2, 2.0])
@pytest.mark.parametrize("m_value", [0.5, 1.5])
def test_relaxed_prestretch_nonuniform(m_value, delta):
    case = w.Case(nodes=NODES, delta=delta, thickness=w.LinearThickness(m_value))
    membrane = w.Membrane(case)
    result = zero_load_result(membrane)
    l1 = result.elements["lambda1"]
    h = result.elements["thickness"]
    dz = np.diff(result.nodes["Z"])
    tau = membrane.prestretch.tension
    # uniform axial force per unit undeformed circumference
    force = h * MooneyRivlin.uniaxial_force(l1, ALPHA)
    assert np.max(np.abs(force - tau)) < 1e-9 * tau
    assert np.ptp(l1) > 0.1 * (delta - 1)  # the stretch does vary with the thickness
    # the thinner a section, the more it stretches
    assert np.all(np.diff(l1) * np.diff(h) < 0)
    # length constraint and straight cylinder of the natural radius of the most stretched section
    assert np.sum(l1 * dz) == pytest.approx(delta * case.aspect, rel=1e-12)
    # Af is the natural width of the thinnest section, the end Z = 0 (M < 1) or Z = L (M > 1),
    # a node: below every element's natural width
    end_thickness = m_value if m_value < 1 else 2 - m_value
    assert np.allclose(result.nodes["r"], natural_stretch(tau, end_thickness) ** -0.5, rtol=0, atol=1e-12)
    assert np.all(result.nodes["r"][0] < l1**-0.5)
    assert np.allclose(np.diff(result.nodes["r"]), 0.0, atol=1e-14)
    # zero pressure equilibrium of the relaxed model, zero hoop stress everywhere
    assert result.pressure == 0.0
    assert result.residual_norm < 1e-9
    assert np.max(np.abs(result.elements["sigma2"])) < 1e-8
    # every section is thicker than the thinnest end, so every element is hoop-wrinkled
    assert np.all(result.elements["state"] == HOOP)
    assert result.wrinkled == [{"start": 0.0, "end": 1.0, "kind": "hoop"}]
    # the membrane forces: T1 = tau / r (uniform per deformed length), T2 = 0
    assert np.allclose(result.elements["T1"], tau / result.nodes["r"][0], rtol=1e-9)


@pytest.mark.parametrize("m_value", [0.5, 1.5])
@pytest.mark.parametrize("solver", ["newton", "ipopt"])
def test_relaxed_prestretch_nonuniform_solves_to_itself_at_zero_pressure(m_value, solver):
    membrane = w.Membrane(w.Case(nodes=NODES, delta=1.2, thickness=w.LinearThickness(m_value)))
    result = membrane.solve(w.Load("pressure", 0.0), solver=solver)
    assert result.residual_norm < 1e-9
    assert np.max(np.abs(result.nodes["r"] - membrane.prestretch.nodes[0::2])) < 1e-8
    assert np.max(np.abs(result.nodes["z"] - membrane.prestretch.nodes[1::2])) < 1e-8
    assert result.wrinkled and result.wrinkled[0]["kind"] == "hoop"
    assert np.all(result.elements["state"] == HOOP)


@pytest.mark.parametrize("m_value", [0.5, 1.5])
def test_relaxed_prestretch_default_axial_force_is_two_pi_tau(m_value):
    case = w.Case(nodes=NODES, delta=1.2, thickness=w.LinearThickness(m_value))
    fixed = w.Membrane(case)
    sliding = w.Membrane(case.replace(end="axial-force"))
    tau = fixed.prestretch.tension
    h = fixed.problem.thickness
    # tau from the first element alone, independent of the package's solve
    l1 = zero_load_result(fixed).elements["lambda1"]
    assert tau == pytest.approx(h[0] * MooneyRivlin.uniaxial_force(l1[0], ALPHA), rel=1e-10)
    assert sliding.axial_force == pytest.approx(2 * np.pi * tau, rel=1e-12)
    assert fixed.prestretch.force == pytest.approx(2 * np.pi * tau, rel=1e-12)
    # the force the top disk actually carries (from the last element's stress)
    assert zero_load_result(fixed).axial_force == pytest.approx(2 * np.pi * tau, rel=1e-9)
    # sliding top under that dead load: still an equilibrium, and it stays put
    assert zero_load_result(sliding).residual_norm < 1e-9
    moved = sliding.solve(w.Load("pressure", 0.0))
    assert moved.top_position == pytest.approx(1.2 * case.aspect, abs=1e-9)


def test_relaxed_prestretch_tension_converges_to_the_continuum_value(measured):
    """tau solves Integral_0^L l1(tau / h(Z)) dZ = delta L; the discrete sum is a midpoint rule: O(dZ^2)."""
    delta = 1.5
    taus = np.array([w.Membrane(w.Case(nodes=n, delta=delta, thickness=w.LinearThickness(0.5))).prestretch.tension
                     for n in (21, 41, 81)])
    h = w.LinearThickness(0.5)((np.arange(20000) + 0.5) / 20000)  # fine midpoint rule for the continuum
    lo, hi = 0.1, 5.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if np.mean(natural_stretch(mid, h)) > delta else (mid, hi)
    exact = 0.5 * (lo + hi)
    errors = np.abs(taus - exact)
    orders = np.log2(errors[:-1] / errors[1:])
    measured("prestretch.relaxed.tau", taus)
    measured("prestretch.relaxed.tau_orders", orders)
    assert np.all((orders > 1.9) & (orders < 2.1)), f"tau {taus}, continuum {exact}, orders {orders}"


def test_relaxed_prestretch_radius_is_the_continuum_natural_width():
    """Af = min_Z lambda1(Z)^-1/2 is taken at the thinnest end, a node: exact for the given tau."""
    for n in (41, 81, 161):
        membrane = w.Membrane(w.Case(nodes=n, delta=1.2, thickness=w.LinearThickness(0.5)))
        tau = membrane.prestretch.tension
        exact = natural_stretch(tau, 0.5) ** -0.5  # h is smallest (= M) at Z = 0
        assert abs(membrane.prestretch.bottom_radius - exact) < 1e-12


# ---------------------------------------------------------------------------- standard, non-uniform
@pytest.mark.parametrize("m_value", [0.5, 1.5])
def test_standard_prestretch_nonuniform(m_value, measured):
    case = w.Case(nodes=NODES, delta=1.2, thickness=w.LinearThickness(m_value), prestretch="standard",
                  energy="standard")
    membrane = w.Membrane(case)
    nodes = membrane.prestretch.nodes
    r, z = nodes[0::2], nodes[1::2]
    bottom, top = membrane.prestretch.bottom_radius, membrane.prestretch.top_radius
    measured(f"prestretch.standard.bottom_radius[{m_value:g}]", bottom)
    measured(f"prestretch.standard.top_radius[{m_value:g}]", top)
    # the end radii differ: the thin end contracts more
    assert abs(bottom - top) > 0.05
    assert (bottom < top) == (m_value < 1)
    assert z[0] == 0.0 and z[-1] == pytest.approx(1.2 * case.aspect, abs=1e-12)
    assert np.all(np.diff(z) > 0)
    # equilibrium of the standard energy with both end radii free (the stage-1 problem)
    stage1 = Problem(case, Layout("prestretch", False), energy="standard")
    params = stage1.parameters(top_position=1.2 * case.aspect)
    residual = np.asarray(stage1.residual_function("pressure")(nodes[stage1.free], params)).ravel()
    assert np.max(np.abs(residual)) < 1e-9
    # and a stable one (positive definite Hessian of the standard energy)
    hessian = np.array(stage1.jacobian_function("pressure")(nodes[stage1.free], params)[0].full())
    assert np.min(np.linalg.eigvalsh(hessian)) > 0
    # equilibrium of the inflation problem (end radii now fixed) at p = 0, also after a solve
    at_rest = zero_load_result(membrane)
    assert at_rest.residual_norm < 1e-9
    solved = membrane.solve(w.Load("pressure", 0.0))
    assert np.max(np.abs(solved.nodes["r"] - r)) < 1e-8
    # the standard energy carries compressive hoop stress somewhere: sigma2 changes sign
    sigma2 = at_rest.elements["sigma2"]
    measured("prestretch.standard.sigma2", [sigma2.min(), sigma2.max()])
    assert sigma2.min() < -1e-3 and sigma2.max() > 1e-3
    assert np.any(np.diff(np.sign(sigma2)) != 0)
    # compression where the relaxed model would wrinkle (hoop criterion l2^2 l1 < 1)
    l1, l2 = at_rest.elements["lambda1"], at_rest.elements["lambda2"]
    assert np.array_equal(sigma2 < 0, l2**2 * l1 < 1)


@pytest.mark.parametrize("m_value", [0.5, 1.5])
def test_standard_prestretch_with_relaxed_energy_keeps_the_disks(m_value):
    """The relaxed inflation model starts from the standard disks, re-equilibrated: no hoop compression."""
    kwargs = dict(nodes=NODES, delta=1.2, thickness=w.LinearThickness(m_value), prestretch="standard")
    relaxed = w.Membrane(w.Case(**kwargs))
    standard = w.Membrane(w.Case(energy="standard", **kwargs))
    assert relaxed.prestretch.bottom_radius == pytest.approx(standard.prestretch.bottom_radius, abs=1e-12)
    assert relaxed.prestretch.top_radius == pytest.approx(standard.prestretch.top_radius, abs=1e-12)
    result = zero_load_result(relaxed)
    assert result.residual_norm < 1e-9
    assert result.elements["sigma2"].min() > -1e-10
    assert result.wrinkled and all(band["kind"] == "hoop" for band in result.wrinkled)


@pytest.mark.parametrize("m_value, delta, nodes", [(1.0, 2.0, 81), (1.0, 1.2, 321), (0.5, 1.2, 321)])
def test_standard_prestretch_is_mesh_robust(m_value, delta, nodes):
    thickness = w.UniformThickness() if m_value == 1.0 else w.LinearThickness(m_value)
    reference = w.Membrane(w.Case(nodes=41, delta=delta, thickness=thickness, prestretch="standard",
                                  energy="standard"))
    membrane = w.Membrane(w.Case(nodes=nodes, delta=delta, thickness=thickness, prestretch="standard",
                                 energy="standard"))
    z = membrane.prestretch.nodes[1::2]
    assert np.all(np.diff(z) > 0)
    assert membrane.prestretch.bottom_radius == pytest.approx(reference.prestretch.bottom_radius, abs=1e-3)
    assert membrane.prestretch.top_radius == pytest.approx(reference.prestretch.top_radius, abs=1e-3)
