"""Non-axisymmetric stability: K_n per wave number against independent references (docs/theory.md)."""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.discretisation.modes import (BLOCK, GAUSS, HALF_BAND, WINDOW, ModeAnalysis, inertia_function,
                                                lowest_pair)
from wrinkle_casadi.model.variations import Fields

CASE = dict(nodes=11, aspect=4, delta=1.2, thickness=w.LinearThickness(0.7), fluid_density=0.3)


def dense(band: np.ndarray) -> np.ndarray:
    """A symmetric matrix from upper band storage."""
    n = band.shape[1]
    out = np.zeros((n, n))
    for row in range(HALF_BAND + 1):
        offset = HALF_BAND - row
        idx = np.arange(offset, n)
        out[idx - offset, idx] = band[row, offset:]
        out[idx, idx - offset] = band[row, offset:]
    return out


def state_of(result: w.Result) -> np.ndarray:
    nodes = np.empty(2 * result.nodes["r"].size)
    nodes[0::2], nodes[1::2] = result.nodes["r"], result.nodes["z"]
    return nodes


def brute_force(problem, nodes: np.ndarray, parameters: np.ndarray, n: int, angles: int) -> np.ndarray:
    """K_n from the two-dimensional potential summed over ``angles`` equally spaced angles.

    Fields in the cylindrical basis at each angle, the principal stretches from the
    eigenvalues of the metric, the gas and fluid integrands of the divergence theorem,
    the element rules of the kernel; the Hessian in all nodal (a, b, c) at zero, then the
    interior block.  Independent of the cos/sin split and of the stretch expansion.
    """
    n_el = problem.elements
    q = ca.SX.sym("q", 3 * (n_el + 1))
    lay = problem.parameter_layout
    value = {name: float(parameters[lay[name].start]) for name in problem.scalar_names}
    membrane, gas, fluid = problem.terms
    law_names = membrane.parameters
    thickness = parameters[lay["thickness"]]
    total = 0
    for e in range(n_el):
        r0, z0, r1, z1 = nodes[2 * e : 2 * e + 4]
        dz = problem.element_lengths[e]
        for term, points in ((membrane, (0.5,)), (gas, GAUSS), (fluid, GAUSS)):
            for s in points:
                for k in range(angles):
                    t = 2 * math.pi * k / angles
                    cs, sn = math.cos(n * t), math.sin(n * t)
                    a0, b0, c0, a1, b1, c1 = (q[3 * e + i] for i in range(6))
                    a, b, c = (1 - s) * a0 + s * a1, (1 - s) * b0 + s * b1, (1 - s) * c0 + s * c1
                    az, bz, cz = (a1 - a0) / dz, (b1 - b0) / dz, (c1 - c0) / dz
                    r, z = (1 - s) * r0 + s * r1, (1 - s) * z0 + s * z1
                    x = (r + a * cs, b * sn, z + c * cs)
                    xz = ((r1 - r0) / dz + az * cs, bz * sn, (z1 - z0) / dz + cz * cs)
                    xt = (-(n * a + b) * sn, r + (a + n * b) * cs, -n * c * sn)
                    weight = dz / len(points) * 2 * math.pi / angles
                    if term is membrane:
                        c11 = xz[0] ** 2 + xz[1] ** 2 + xz[2] ** 2
                        c22 = xt[0] ** 2 + xt[1] ** 2 + xt[2] ** 2
                        c12 = xz[0] * xt[0] + xz[1] * xt[1] + xz[2] * xt[2]
                        root = ca.sqrt(((c11 - c22) / 2) ** 2 + c12**2)
                        l1, l2 = ca.sqrt((c11 + c22) / 2 + root), ca.sqrt((c11 + c22) / 2 - root)
                        if (r1 - r0) ** 2 + (z1 - z0) ** 2 < (r * dz) ** 2:
                            l1, l2 = l2, l1  # l1 is the meridional stretch of the state
                        density = membrane.density(l1, l2, {k2: value[k2] for k2 in law_names})
                        total = total + weight * float(thickness[e]) * density
                    else:
                        total = total + weight * term.integrand(Fields(x, xz, xt), value)
    hessian = ca.Function("h", [q], [ca.hessian(total, q)[0]])(np.zeros(q.numel()))
    return np.array(hessian)[3 : 3 * n_el, 3 : 3 * n_el]


@pytest.fixture(scope="module")
def gas_state():
    membrane = w.Membrane(w.Case(**CASE))
    load = w.Load("pressure", 0.35)
    result = membrane.solve(load)
    return membrane, state_of(result), membrane.load_parameters(load), result


@pytest.fixture(scope="module")
def fluid_state():
    membrane = w.Membrane(w.Case(**CASE))
    load = w.Load("fluid-level", 3.0)
    result = membrane.solve(load)
    return membrane, state_of(result), membrane.load_parameters(load), result


@pytest.mark.parametrize("which", ["gas_state", "fluid_state"])
@pytest.mark.parametrize("n", [1, 3])
def test_kn_equals_the_two_dimensional_potential_summed_over_angles(request, which, n):
    membrane, nodes, params, _ = request.getfixturevalue(which)
    analysis = ModeAnalysis(membrane.problem)
    a, b, c = (dense(m) for m in analysis.coefficients(nodes, params))
    ours = a + n * b + n * n * c
    reference = brute_force(membrane.problem, nodes, params, n, angles=4 * n + 4)
    scale = np.max(np.abs(reference))
    assert np.max(np.abs(ours - reference)) <= 1e-10 * scale
    # doubling the number of angles changes nothing: the angle rule is exact
    doubled = brute_force(membrane.problem, nodes, params, n, angles=8 * n + 8)
    assert np.max(np.abs(doubled - reference)) <= 1e-12 * scale


def test_ac_block_of_k0_is_the_axisymmetric_hessian_for_gas(gas_state):
    membrane, nodes, params, _ = gas_state
    problem = membrane.problem
    analysis = ModeAnalysis(problem)
    kernel = analysis.kernel(zero=True)
    n_el = problem.elements
    symbols = [ca.MX.sym("nodes", nodes.size), ca.MX.sym("parameters", params.size)]
    r, z = symbols[0][0::2].T, symbols[0][1::2].T
    scalars, _ = problem._scalars(symbols[1])
    dz, _ = problem._lengths()
    out = kernel.map(n_el)(r[:, :n_el], z[:, :n_el], r[:, 1:], z[:, 1:],
                           symbols[1][problem.parameter_layout["thickness"]].T, dz, scalars)
    values = np.array(ca.Function("k0", symbols, [ca.densify(ca.vertcat(*out))])(nodes, params))
    k0 = dense(analysis.band(values))
    ac = np.sort(np.concatenate([np.arange(0, k0.shape[0], 3), np.arange(2, k0.shape[0], 3)]))
    axisymmetric = np.array(ca.densify(problem.jacobian_function("pressure")(nodes[problem.free], params)[0]))
    assert np.max(np.abs(k0[np.ix_(ac, ac)] - axisymmetric)) <= 1e-10 * np.max(np.abs(axisymmetric))
    assert np.max(np.abs(k0[1::3, 1::3])) == 0.0  # b is a rigid rotation for n = 0


def test_kn_is_quadratic_in_n(gas_state):
    """Three coefficients give every wave number: K_7 against the two-dimensional potential."""
    membrane, nodes, params, _ = gas_state
    a, b, c = (dense(m) for m in ModeAnalysis(membrane.problem).coefficients(nodes, params))
    reference = brute_force(membrane.problem, nodes, params, 7, angles=32)
    assert np.max(np.abs(a + 7 * b + 49 * c - reference)) <= 1e-10 * np.max(np.abs(reference))


def test_a_tense_state_at_small_pressure_is_stable_for_every_n():
    membrane = w.Membrane(w.Case(nodes=41, delta=1.2))
    load = w.Load("pressure", 0.3)
    result = membrane.solve(load)
    assert result.wrinkled == []
    check = ModeAnalysis(membrane.problem).check(state_of(result), membrane.load_parameters(load), 32,
                                                 eigenvalues=True)
    assert check.stable and check.critical_wave_number is None
    values = [v for _, v in check.lowest_eigenvalues]
    assert min(values) > 0 and np.all(np.diff(values) > 0)  # stiffer with n


def test_pressure_and_volume_control_give_the_same_kn(gas_state):
    membrane, nodes, params, result = gas_state
    by_volume = membrane.solve(w.Load("volume-ratio", result.volume_ratio))
    same = membrane.load_parameters(w.Load("volume-ratio", result.volume_ratio))
    same = membrane._with(same, pressure=by_volume.pressure)
    analysis = ModeAnalysis(membrane.problem)
    for ours, theirs in zip(analysis.coefficients(nodes, params), analysis.coefficients(state_of(by_volume), same)):
        assert np.max(np.abs(ours - theirs)) <= 1e-8 * np.max(np.abs(ours))


def checked(case: w.Case, load: w.Load, n_max: int, **flags):
    membrane = w.Membrane(case)
    result = membrane.solve(load)
    params = membrane.load_parameters(load)
    if load.control.constrained:
        unknown = result.pressure if load.control.unknown == "pressure" else result.fluid_level
        params = membrane._with(params, **{load.control.unknown: unknown})
    return result, ModeAnalysis(membrane.problem).check(state_of(result), params, n_max, **flags)


REFERENCE = dict(nodes=81, thickness=w.LinearThickness(0.5), delta=1.5)


def test_a_hoop_wrinkled_band_carrying_gas_pressure_is_unstable_at_large_n_inside_the_band():
    """The local instability of relaxed states whose wrinkled part carries pressure."""
    result, check = checked(w.Case(**REFERENCE), w.Load("volume-ratio", 1.5), 64, mode=True)
    (band,) = result.wrinkled
    assert band["kind"] == "hoop" and 0.8 < band["start"] < 0.9
    critical = check.critical_wave_number
    assert critical is not None and critical > 8  # long waves stay stable
    assert check.unstable_wave_numbers == tuple(range(critical, 65))  # and every shorter one is unstable
    amplitude = np.abs(check.mode["a"]) + np.abs(check.mode["b"]) + np.abs(check.mode["c"])
    peak = result.nodes["Z"][np.argmax(amplitude)] / result.case["aspect"]
    assert check.mode["n"] == critical and band["start"] < peak <= band["end"]


def test_a_band_above_the_fluid_level_is_stable():
    result, check = checked(w.Case(**REFERENCE, fluid_density=0.2), w.Load("fluid-level", 4.0), 64)
    (band,) = result.wrinkled
    start = np.interp(band["start"] * result.case["aspect"], result.nodes["Z"], result.nodes["z"])
    assert start > result.fluid_level  # the band lies wholly above the surface
    assert check.stable


def test_compressive_hoop_stress_of_the_standard_energy_is_unstable_at_large_n():
    result, check = checked(w.Case(**REFERENCE, energy="standard"), w.Load("volume-ratio", 1.5), 32)
    assert np.min(result.elements["sigma2"]) < 0
    assert check.critical_wave_number is not None and check.unstable_wave_numbers[-1] == 32


def test_the_critical_wave_number_does_not_depend_on_the_mass_matrix():
    membrane = w.Membrane(w.Case(**REFERENCE))
    load = w.Load("volume-ratio", 1.5)
    result = membrane.solve(load)
    params = membrane._with(membrane.load_parameters(load), pressure=result.pressure)
    analysis = ModeAnalysis(membrane.problem)
    with_mass = analysis.check(state_of(result), params, 48)
    a, b, c = (dense(m) for m in analysis.coefficients(state_of(result), params))
    plain = [n for n in range(1, 49) if np.linalg.eigvalsh(a + n * b + n * n * c)[0] < 0]
    assert tuple(plain) == with_mass.unstable_wave_numbers and plain


def test_lowest_eigenvalue_converges_with_the_mesh():
    """At fixed n, on a tense state: the differences shrink like N^-2."""
    values = []
    for nodes in (21, 41, 81):
        _, check = checked(w.Case(nodes=nodes, delta=1.2), w.Load("pressure", 0.3), 4, eigenvalues=True)
        values.append(dict(check.lowest_eigenvalues)[4])
    first, second = abs(values[1] - values[0]), abs(values[2] - values[1])
    assert 3.0 < first / second < 5.0


def test_solve_json_reports_both_verdicts(capsys):
    from wrinkle_casadi.cli import main

    argv = ["solve", "--M", "0.5", "--delta", "1.5", "--volume-ratio", "1.5", "--nodes", "81", "--json"]
    assert main([*argv, "--modes", "40"]) == 0
    stability = json.loads(capsys.readouterr().out)["stability"]
    for key in ("negative_eigenvalues", "stable", "control", "of", "note"):  # the axisymmetric keys stay
        assert key in stability
    assert stability["axisymmetric_stable"] is True and stability["negative_eigenvalues"] == 0
    assert stability["modes_checked"] == 40 and stability["stable"] is False
    assert stability["critical_wave_number"] == stability["unstable_wave_numbers"][0] > 8
    assert [e["n"] for e in stability["lowest_eigenvalues"]] == list(range(1, 41))
    negative = [e["n"] for e in stability["lowest_eigenvalues"] if e["eigenvalue"] < 0]
    assert negative == stability["unstable_wave_numbers"]
    assert main([*argv[:-1], "--modes", "8"]) == 0  # text: both verdicts, with the modes they cover
    text = capsys.readouterr().out
    assert "axisymmetric (n = 0): stable" in text and "wave numbers n = 1..8: stable" in text


@pytest.mark.parametrize("value", ["0", "-2", "3.5", "many", "513"])
def test_bad_modes_are_one_line_errors(capsys, value):
    from wrinkle_casadi.cli import main

    assert main(["solve", "--pressure", "0.2", "--nodes", "21", "--modes", value]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--modes must be a positive integer" in err and repr(value) in err


def test_solve_checks_64_wave_numbers_unless_told_otherwise():
    membrane = w.Membrane(w.Case(**REFERENCE))
    result = membrane.solve(w.Load("volume-ratio", 1.5))  # the gas-carrying band
    assert result.stability.modes_checked == w.DEFAULT_MODES == 64
    assert result.stability.axisymmetric_stable and not result.stability.stable  # both verdicts make `stable`
    assert result.stability.critical_wave_number is not None
    only = membrane.solve(w.Load("volume-ratio", 1.5), modes=0)
    assert only.stability.modes_checked == 0 and only.stability.stable


def test_results_without_wave_numbers_say_so_and_old_records_load():
    result = w.Membrane(w.Case(nodes=21, delta=1.2)).solve(w.Load("pressure", 0.2), modes=0)
    assert result.stability.modes_checked == 0 and "axisymmetric stability only" in result.stability.note
    record = {k: result.stability[k] for k in ("negative_eigenvalues", "stable", "control", "of", "note")}
    restored = w.Stability.from_dict(record)
    assert restored.axisymmetric_stable is True and restored.critical_wave_number is None


@pytest.fixture(scope="module")
def checked_path():
    membrane = w.Membrane(w.Case(**REFERENCE))
    return membrane, w.follow(membrane, "volume", to=3 * membrane.prestretch_volume, modes=64)


def test_a_path_checks_every_point_and_locates_where_stability_changes(checked_path):
    membrane, branch = checked_path
    critical = branch.arrays["critical_wave_number"]
    assert branch.modes_checked == 64 and critical.shape == branch.arrays["load"].shape
    assert critical[0] == 0 and critical[-1] == 0 and np.any(critical > 0)  # loses, then regains
    kinds = [e["kind"] for e in branch.non_axisymmetric_events]
    assert kinds == ["loses", "regains"]
    for event in branch.non_axisymmetric_events:
        k0, k1 = event["between"]
        assert event["located"] and branch.loads[k0] <= event["load"] <= branch.loads[k1]
        assert bool(critical[k0]) != bool(critical[k1]) and 1 <= event["wave_number"] <= 64
    # bisection: just past the located load the state is on the event's side
    loses = branch.non_axisymmetric_events[0]
    result = membrane.solve(w.Load("volume-ratio", loses["volume_ratio"] * (1 + 1e-6)), modes=64)
    assert not result.stability.stable and result.stability.axisymmetric_stable


def test_path_json_and_files_carry_the_wave_numbers(checked_path, tmp_path):
    _, branch = checked_path
    summary = json.loads(json.dumps(branch.summary()))
    assert summary["modes_checked"] == 64 and len(summary["non_axisymmetric_events"]) == 2
    for key in ("load", "pressure", "volume_ratio", "fluid_level", "wave_number", "kind"):
        assert key in summary["non_axisymmetric_events"][0]
    points = summary["points"]
    assert points[0]["critical_wave_number"] is None and isinstance(points[5]["critical_wave_number"], int)
    branch.save(tmp_path / "b.npz")
    loaded = w.Branch.load(str(tmp_path / "b.npz"))
    assert loaded.non_axisymmetric_events == branch.non_axisymmetric_events
    np.testing.assert_array_equal(loaded.arrays["critical_wave_number"], branch.arrays["critical_wave_number"])


def test_a_state_without_a_finite_second_variation_is_not_called_stable():
    """Two coincident nodes (a zero meridional stretch): the named reason, no eigenvalue."""
    membrane = w.Membrane(w.Case(nodes=21, delta=1.2))
    result = membrane.solve(w.Load("pressure", 0.2))
    nodes = state_of(result)
    nodes[2 * 8 : 2 * 8 + 2] = nodes[2 * 7 : 2 * 7 + 2]  # node 8 on node 7
    check = membrane.modes.check(nodes, membrane.load_parameters(w.Load("pressure", 0.2)), 16, eigenvalues=True)
    assert not check.stable and check.critical_wave_number is None and check.lowest_eigenvalues == ()
    assert "not finite" in check.reason and "7" in check.reason
    assert membrane.modes.critical(nodes, membrane.load_parameters(w.Load("pressure", 0.2)), 16) == -1
    from wrinkle_casadi.results.result import stability_summary

    record = stability_summary(0, "pressure", check.to_dict())
    assert record.stable is False and record.axisymmetric_stable is True and check.reason in record.note


def test_mode_figures(tmp_path):
    from wrinkle_casadi.plotting import plot_mode_shape, plot_modes, plot_wave_eigenvalues

    membrane = w.Membrane(w.Case(**REFERENCE))
    result = membrane.solve(w.Load("volume-ratio", 1.5), modes=48)
    figure = plot_modes(result, str(tmp_path / "modes.png"))
    titles = [ax.get_title() for ax in figure.axes]
    assert titles[0] == "stability per wave number (n = 1..48)"
    assert titles[1].startswith(f"critical mode, n = {result.stability.critical_wave_number}")
    assert "on the deformed surface" in titles[2] and (tmp_path / "modes.png").stat().st_size > 0
    plain = membrane.solve(w.Load("volume-ratio", 1.5), modes=0)
    with pytest.raises(ValueError, match="solve with modes > 0"):
        plot_wave_eigenvalues(plain)
    with pytest.raises(ValueError, match="no critical mode"):
        plot_mode_shape(plain)


def test_a_checked_path_figure_has_the_critical_wave_number_panel(checked_path):
    from wrinkle_casadi.plotting import plot_critical_wave_number, plot_path

    _, branch = checked_path
    figure = plot_path(branch)
    assert [ax.get_title() for ax in figure.axes][2] == "non-axisymmetric stability (n = 1..64)"
    labels = figure.axes[0].get_legend_handles_labels()[1]
    assert "stable (n = 0..64)" in labels and "unstable for some n in 1..64" in labels
    plain = w.follow(w.Membrane(w.Case(nodes=21, aspect=4, delta=1.2)), "pressure", to=0.3)
    assert len(plot_path(plain).axes) == 2
    with pytest.raises(ValueError, match="modes > 0"):
        plot_critical_wave_number(plain)


def k0_fluid_difference(nodes_count: int) -> float:
    """Largest entry of (the (a, c) block of K_0) - (the axisymmetric Hessian), relative, under fluid."""
    membrane = w.Membrane(w.Case(**{**CASE, "nodes": nodes_count}))
    load = w.Load("fluid-level", 3.0)
    result = membrane.solve(load)
    nodes, params, problem = state_of(result), membrane.load_parameters(load), membrane.problem
    analysis = ModeAnalysis(problem)
    n_el = problem.elements
    symbols = [ca.MX.sym("nodes", nodes.size), ca.MX.sym("parameters", params.size)]
    r, z = symbols[0][0::2].T, symbols[0][1::2].T
    scalars, _ = problem._scalars(symbols[1])
    dz, _ = problem._lengths()
    out = analysis.kernel(zero=True).map(n_el)(r[:, :n_el], z[:, :n_el], r[:, 1:], z[:, 1:],
                                                symbols[1][problem.parameter_layout["thickness"]].T, dz, scalars)
    k0 = dense(analysis.band(np.array(ca.Function("k0", symbols, [ca.densify(ca.vertcat(*out))])(nodes, params))))
    ac = np.sort(np.concatenate([np.arange(0, k0.shape[0], 3), np.arange(2, k0.shape[0], 3)]))
    axisymmetric = np.array(ca.densify(problem.jacobian_function("fluid-level")(nodes[problem.free], params)[0]))
    return float(np.max(np.abs(k0[np.ix_(ac, ac)] - axisymmetric)) / np.max(np.abs(axisymmetric)))


def test_k0_under_fluid_converges_to_the_axisymmetric_hessian_at_second_order():
    """The fluid term's two Gauss points against the exact rule of the axisymmetric model."""
    coarse, middle, fine = (k0_fluid_difference(n) for n in (11, 21, 41))
    assert 0 < fine < middle < coarse
    assert 3.0 < coarse / middle < 5.0 and 3.0 < middle / fine < 5.0


def random_band(rng: np.random.Generator, size: int) -> np.ndarray:
    band = rng.standard_normal((HALF_BAND + 1, size))
    for offset in range(1, HALF_BAND + 1):
        band[HALF_BAND - offset, :offset] = 0.0  # padding
    return band


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_inertia_counts_the_negative_eigenvalues_of_k_n(seed):
    """The L D L^T step's pivot count is the Morse index of A + n B + n^2 C + tau I (Sylvester)."""
    rng = np.random.default_rng(seed)
    size = 23
    a, b, c = (random_band(rng, size) for _ in range(3))
    a[HALF_BAND] += 8.0 * (seed + 1)  # from positive definite (small n) to indefinite
    c[HALF_BAND] -= 0.05 * seed
    waves = np.arange(1.0, BLOCK + 1)
    shifts = np.full(BLOCK, 1e-3)
    start = np.concatenate([np.tile([1.0 if p == q else 0.0 for p, q in WINDOW], BLOCK), np.zeros(BLOCK), waves,
                            shifts])
    columns = np.zeros((3 * (HALF_BAND + 1), size + HALF_BAND))
    for k, m in enumerate((a, b, c)):
        columns[k * (HALF_BAND + 1) : (k + 1) * (HALF_BAND + 1), :size] = m
    columns[HALF_BAND, size:] = 1.0
    counts = np.asarray(inertia_function(size)(start, columns)).ravel()
    expected = [np.sum(np.linalg.eigvalsh(dense(a + n * b + n * n * c) + 1e-3 * np.eye(size)) < 0) for n in waves]
    assert counts.tolist() == expected
    assert len(set(expected)) > 1  # the draws cover definite and indefinite K_n


@pytest.mark.parametrize("case, load", [(w.Case(**REFERENCE), w.Load("volume-ratio", 1.5)),
                                        (w.Case(nodes=81, delta=1.2), w.Load("pressure", 0.3))])
def test_compiled_inertia_and_lapack_cholesky_give_the_same_verdicts(case, load):
    interpreted, compiled = w.Membrane(case), w.Membrane(case, compiled=True)
    result = interpreted.solve(load)
    params = interpreted.load_parameters(load)
    params = interpreted._with(params, pressure=result.pressure)
    ours = compiled.modes.check(state_of(result), params, 5 * BLOCK + 3)  # a short last block
    theirs = interpreted.modes.check(state_of(result), params, 5 * BLOCK + 3)
    assert compiled.modes._inertia is not None and interpreted.modes._inertia is None
    assert ours.unstable_wave_numbers == theirs.unstable_wave_numbers
    assert ours.stable == (result.wrinkled == [])  # the tense state is stable, the gas-carrying band is not


def test_lowest_pair_continued_from_a_neighbour_is_the_lowest_eigenpair():
    rng = np.random.default_rng(5)
    size = 40
    a, b = random_band(rng, size), random_band(rng, size)
    guess = None, None
    for t in np.linspace(0.0, 1.0, 6):  # a family, as K_n over n
        band = a + t * b
        value, vector = lowest_pair(band, *guess)
        exact = np.linalg.eigvalsh(dense(band))
        assert value == pytest.approx(exact[0], rel=1e-9, abs=1e-9)
        assert np.linalg.norm(dense(band) @ vector - value * vector) < 1e-7 * np.max(np.abs(band))
        guess = value, vector
    # a guess that is the pair of the second eigenvalue still gives the lowest
    matrix = dense(a)
    values, vectors = np.linalg.eigh(matrix)
    value, _ = lowest_pair(a, values[1], vectors[:, 1])
    assert value == pytest.approx(values[0], rel=1e-9, abs=1e-9)


def test_the_generated_columns_are_the_mass_scaled_bands(gas_state):
    """The factorisation's input, assembled in CasADi, against the NumPy band storage of K_A, K_B, K_C."""
    membrane, nodes, params, _ = gas_state
    analysis = ModeAnalysis(membrane.problem)
    size = analysis.size
    flat = np.asarray(analysis.columns_function(nodes, params)).reshape(-1, order="F")
    view = flat.reshape(size + HALF_BAND, 3, HALF_BAND + 1)
    for k, band in enumerate(analysis.coefficients(nodes, params)):
        expected = analysis.scaled(band)
        for offset in range(1, HALF_BAND + 1):
            expected[HALF_BAND - offset, :offset] = 0.0  # padding
        assert np.max(np.abs(view[:size, k, :].T - expected)) <= 1e-13 * np.max(np.abs(expected))
    assert np.all(view[size:, 0, HALF_BAND] == 1.0) and np.count_nonzero(view[size:]) == HALF_BAND


@pytest.mark.parametrize("compiled", [False, True])
def test_the_path_s_critical_wave_number_is_the_full_check_s(compiled):
    """``critical`` stops at the first unstable block; it gives the full check's smallest unstable n."""
    band, tense = w.Membrane(w.Case(**REFERENCE), compiled=compiled), w.Membrane(w.Case(nodes=81, delta=1.2),
                                                                                 compiled=compiled)
    found = []
    for membrane, load in ((band, w.Load("volume-ratio", 1.5)), (band, w.Load("volume-ratio", 1.2)),
                           (band, w.Load("pressure", 0.02)), (tense, w.Load("pressure", 0.3))):
        result = membrane.solve(load, modes=0)
        params = membrane._with(membrane.load_parameters(load), pressure=result.pressure)
        full = membrane.modes.check(state_of(result), params, 5 * BLOCK + 3)
        found.append(membrane.modes.critical(state_of(result), params, 5 * BLOCK + 3))
        assert found[-1] == (full.critical_wave_number or 0)
    assert found[-1] == 0 and len(set(found)) == 4  # a stable state, and three different critical n
