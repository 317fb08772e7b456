"""The top disk on a linear axial spring (end = spring): its limits, balance, solvers, paths, code and input."""

from __future__ import annotations

import json
import math
import shutil

import casadi as ca
import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.cli import main
from wrinkle_casadi.config import build_case, read_case_file
from wrinkle_casadi.membrane import top_force
from wrinkle_casadi.path import follow
from wrinkle_casadi.results.wrinkles import HOOP
from wrinkle_casadi.solvers.newton import newton_solve

# a wrinkling case: L = 8, delta = 1.5 (top at delta L = 12), thickness M = 0.5
CASE = dict(nodes=41, aspect=8.0, delta=1.5, thickness=w.LinearThickness(0.5))
TOP = 12.0
LOAD = w.Load("volume-ratio", 1.5)


def nodal_difference(a: w.Result, b: w.Result) -> float:
    return max(float(np.max(np.abs(a.nodes["r"] - b.nodes["r"]))), float(np.max(np.abs(a.nodes["z"] - b.nodes["z"]))))


def interleaved(result: w.Result) -> np.ndarray:
    """The nodes ``[r_0, z_0, ..., r_N, z_N]`` of a result."""
    return np.column_stack([result.nodes["r"], result.nodes["z"]]).ravel()


def disk_volume_rate(result: w.Result) -> float:
    """``dV/dz_N`` of the last frustum: the pressure's push on the disk per unit pressure."""
    r0, r1 = result.nodes["r"][-2], result.nodes["r"][-1]
    return math.pi * (r0**2 + r0 * r1 + r1**2) / 3


def spring(stiffness: float, **fields) -> w.Membrane:
    return w.Membrane(w.Case(**{**CASE, **fields}, end="spring", spring_stiffness=stiffness))


@pytest.fixture(scope="module")
def fixed_top() -> tuple[w.Membrane, w.Result]:
    membrane = w.Membrane(w.Case(**CASE))
    return membrane, membrane.solve(LOAD)


def test_a_stiff_spring_reproduces_the_fixed_top(fixed_top, measured):
    """K -> inf: the top sinks by F/K, F the disk's force at the fixed top; every difference is first order in F/K.

    ``F = dU/dz_N - p dV/dz_N`` is the force a fixed top exerts on its disk (its reaction
    less the pressure's push).  Given ``z_N``, the spring's equilibrium equations are the
    fixed top's at that height, so the top node moves by ``F_K/K`` and every other node by
    less (tolerance ``F/K``).  The pressure at ``V/Vpre = 1.5`` moves with the top and
    with ``Vpre`` (the spring's start is ``F_pre/K`` shorter):
    ``dp = -(dp/dz_N) F_K/K + (dp/dV) 1.5 dVpre``, with both rates of the fixed top from
    finite differences of fixed-top solves; tolerance 1 % of that first-order
    prediction (the rest is second order).  The differences fall tenfold from
    ``K = 1e3`` to ``1e4``.  Stiffer springs meet the
    rounding floor of the residual, about ``K z_N eps`` (``3e-7`` at ``K = 1e8``), above
    the default tolerance ``1e-10``.
    """
    membrane, fixed = fixed_top
    force = fixed.axial_force - fixed.pressure * disk_volume_rate(fixed)
    start = np.append(interleaved(fixed)[membrane.problem.free], fixed.pressure)
    volume = LOAD.value * membrane.prestretch_volume

    def fixed_pressure(top: float, target: float) -> float:
        y, _, _ = newton_solve(membrane.problem, "volume", start, membrane.parameters(top_position=top, volume=target))
        return float(y[-1])

    h = 1e-4
    top_rate = (fixed.pressure - fixed_pressure(TOP - h, volume)) / h
    volume_rate = (fixed_pressure(TOP, volume + h) - fixed.pressure) / h
    differences = {}
    for stiffness in (1e3, 1e4):
        membrane_k = spring(stiffness)
        result = membrane_k.solve(LOAD)
        sink = TOP - result.top_position
        measured("spring.stiff.sink_percent", 100 * (sink - force / stiffness) / (force / stiffness))
        assert result.axial_force == pytest.approx(stiffness * sink, rel=1e-12)
        assert sink == pytest.approx(force / stiffness, rel=0.02)
        nodes = nodal_difference(result, fixed)
        measured("spring.stiff.nodes", nodes)
        assert nodes <= force / stiffness and nodes == pytest.approx(sink, rel=1e-9)  # the top moves most
        shorter = membrane_k.prestretch_volume - membrane.prestretch_volume
        predicted = -top_rate * sink + volume_rate * LOAD.value * shorter
        measured("spring.stiff.pressure_percent", 100 * abs((result.pressure - fixed.pressure - predicted) / predicted))
        assert result.pressure - fixed.pressure == pytest.approx(predicted, rel=0.01)
        differences[stiffness] = (nodes, abs(result.pressure - fixed.pressure))
    measured("spring.stiff.ratios", [coarse / fine for coarse, fine in zip(differences[1e3], differences[1e4])])
    for coarse, fine in zip(differences[1e3], differences[1e4]):
        assert coarse / fine == pytest.approx(10.0, rel=0.03)


def test_a_soft_spring_reproduces_the_closed_tube_at_the_load(measured):
    """K -> 0 at a load: the spring is the closed tube (dead force F = 0) plus the force K (z_rest - z_N).

    At ``delta = 1`` the closed tube starts from the undeformed state (for ``delta > 1``
    its unloaded state is not unique and Newton load stepping stalls), and both reach
    ``V/Vpre = 1.5``.  The spring's force there, ``K (z_rest - z_N)``, moves the state by
    that force times the tube's axial compliance ``d(state)/dF`` (a finite difference of
    two dead-force solves): tolerance 1.1 times the prediction, plus the solver's 1e-9.
    ``K = 0`` is the closed tube itself.
    """
    case = dict(CASE, delta=1.0)
    closed = w.Membrane(w.Case(**case, end="axial-force", axial_force=0.0)).solve(LOAD)
    eps = 1e-4
    pushed = w.Membrane(w.Case(**case, end="axial-force", axial_force=eps)).solve(LOAD)
    node_compliance = nodal_difference(pushed, closed) / eps
    pressure_compliance = abs(pushed.pressure - closed.pressure) / eps
    free = spring(0.0, delta=1.0).solve(LOAD)
    measured("spring.soft.closed_tube", max(nodal_difference(free, closed), abs(free.pressure - closed.pressure)))
    assert nodal_difference(free, closed) <= 1e-12 and free.pressure == pytest.approx(closed.pressure, abs=1e-12)
    stiffness = 1e-4
    soft = spring(stiffness, delta=1.0).solve(LOAD)
    force = stiffness * (8.0 - soft.top_position)
    assert soft.axial_force == pytest.approx(force, rel=1e-12) and abs(force) > 1e-5
    measured("spring.soft.nodes", nodal_difference(soft, closed))
    measured("spring.soft.nodes_predicted", abs(force) * node_compliance)
    measured("spring.soft.pressure", abs(soft.pressure - closed.pressure))
    measured("spring.soft.pressure_predicted", abs(force) * pressure_compliance)
    assert nodal_difference(soft, closed) <= 1.1 * abs(force) * node_compliance + 1e-9
    assert abs(soft.pressure - closed.pressure) <= 1.1 * abs(force) * pressure_compliance + 1e-9
    assert nodal_difference(soft, closed) > 0.5 * abs(force) * node_compliance  # the spring is felt


@pytest.mark.parametrize("rest", [None, 11.0])
def test_an_intermediate_spring_balances_the_membrane_on_the_disk(rest, measured):
    """K = 5: dU/dz_N (the membrane's axial force on the disk) = p dV/dz_N + K (z_rest - z_N)."""
    membrane = spring(5.0) if rest is None else spring(5.0, spring_rest=rest)
    z_rest = TOP if rest is None else rest
    assert membrane.support_values == {"spring_stiffness": 5.0, "spring_rest": z_rest}
    start = membrane.prestretch
    # the start: the zero-load equilibrium with the spring, between the tube's length and the rest position
    assert 8.0 < start.top_position < z_rest
    measured("spring.intermediate.start", abs(start.force / (5.0 * (z_rest - start.top_position)) - 1))
    assert start.force == pytest.approx(5.0 * (z_rest - start.top_position), rel=1e-9)
    assert membrane.axial_force == pytest.approx(start.force, rel=1e-9)
    # a shorter straight cylinder of the pre-stretch's radius, every element hoop-wrinkled, uniform tension
    unloaded = membrane.solve(w.Load("pressure", 0.0))
    assert np.max(np.abs(start.nodes[0::2] - start.bottom_radius)) <= 1e-12
    assert np.all(unloaded.elements["state"] == HOOP)
    tension = unloaded.elements["T1"] * unloaded.elements["lambda2"]
    assert np.ptp(tension) <= 1e-10 * tension[0]
    assert 2 * math.pi * tension[0] == pytest.approx(start.force, rel=1e-9)
    for load in (w.Load("pressure", 0.3), LOAD):
        result = membrane.solve(load)
        spring_force = 5.0 * (z_rest - result.top_position)
        assert result.axial_force == pytest.approx(spring_force, rel=1e-12)
        params = membrane.parameters(pressure=result.pressure)
        membrane_force = top_force(membrane.problem, interleaved(result), params)
        balance = result.pressure * disk_volume_rate(result) + spring_force
        measured("spring.intermediate.balance", abs(membrane_force / balance - 1))
        assert membrane_force == pytest.approx(result.pressure * disk_volume_rate(result) + spring_force, rel=1e-9)


def test_newton_and_ipopt_agree_with_the_spring(measured):
    membrane = spring(5.0)
    for load in (w.Load("pressure", 0.3), LOAD):
        newton, ipopt = membrane.solve(load), membrane.solve(load, solver="ipopt")
        measured("spring.solvers.nodes", nodal_difference(newton, ipopt))
        measured("spring.solvers.pressure", abs(newton.pressure - ipopt.pressure))
        assert ipopt.solver == "ipopt" and nodal_difference(newton, ipopt) < 1e-8
        assert newton.pressure == pytest.approx(ipopt.pressure, abs=1e-8)
        assert newton.axial_force == pytest.approx(ipopt.axial_force, abs=1e-7)


def test_a_path_with_the_spring_starts_at_its_equilibrium_and_meets_a_solve(measured):
    membrane = spring(5.0, nodes=21)
    branch = follow(membrane, "volume", to=1.6 * membrane.prestretch_volume)
    assert branch.termination == "reached target" and branch.top_position[0] == membrane.prestretch.top_position
    end = membrane.solve(w.Load("volume-ratio", 1.6))
    measured("spring.path.pressure", abs(branch.pressure[-1] - end.pressure))
    measured("spring.path.top", abs(branch.top_position[-1] - end.top_position))
    assert branch.pressure[-1] == pytest.approx(end.pressure, abs=1e-8)
    assert branch.top_position[-1] == pytest.approx(end.top_position, abs=1e-8)


def test_a_path_from_the_command_line(capsys):
    assert main(["path", "--end", "spring", "--spring-stiffness", "5", "--control", "volume", "--to", "2",
                 "--nodes", "21", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["termination"] == "reached target" and out["case"]["spring_stiffness"] == 5.0


def test_a_path_cannot_start_on_a_spring_of_stiffness_0_under_a_pre_stretch():
    membrane = spring(0.0, nodes=21)
    assert membrane.prestretch.top_position == TOP  # no rest position holds the pre-stretched state
    with pytest.raises(w.ConvergenceError, match="with end 'spring' a spring of stiffness 0 carries none of the "
                                                 "pre-stretch force"):
        follow(membrane, "pressure")


def test_the_spring_entries_are_loads_with_exact_derivatives():
    membrane = spring(5.0, nodes=21)
    problem = membrane.problem
    assert {"spring_stiffness", "spring_rest"} <= set(problem.load_entries)
    y, params = membrane.start("pressure"), membrane.parameters(pressure=0.2)
    y = y + 0.01 * np.random.default_rng(0).standard_normal(y.size)
    residual = problem.residual_function("pressure")
    ys, ps, ds = ca.MX.sym("y", y.size), ca.MX.sym("p", params.size), ca.MX.sym("d", params.size)
    forward = ca.Function("forward", [ys, ps, ds], [ca.jtimes(residual(ys, ps), ps, ds)])
    z_top, stiffness, rest = y[-1], 5.0, TOP
    for name, expected in (("spring_stiffness", z_top - rest), ("spring_rest", -stiffness)):
        direction = np.zeros(params.size)
        direction[problem.parameter_layout[name]] = 1.0
        ours = np.asarray(problem.load_derivative_function("pressure")(y, params, direction)).ravel()
        np.testing.assert_allclose(ours, np.asarray(forward(y, params, direction)).ravel(), rtol=0, atol=1e-12)
        assert ours[-1] == pytest.approx(expected, rel=1e-12) and np.all(ours[:-1] == 0)


@pytest.mark.skipif(not (shutil.which("gcc") or shutil.which("cc")), reason="no C compiler")
def test_code_generation_with_the_spring_compiles(tmp_path, capsys):
    out = tmp_path / "cg"
    assert main(["codegen", "--end", "spring", "--spring-stiffness", "5", "--control", "pressure", "--nodes", "21",
                 "--out", str(out), "--compile", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["compiled_check"]["max_relative_difference"] <= 1e-12
    assert summary["check_program_output"] == pytest.approx(summary["reference_residual_norm_inf"], rel=1e-12)
    manifest = json.loads((out / "manifest.json").read_text())
    assert {"spring_stiffness", "spring_rest"} <= set(manifest["parameter_layout"])
    assert manifest["unknowns"][-1] == "z_20" and manifest["case"]["end"] == "spring"


def test_round_trips_of_a_spring_case(tmp_path):
    case = w.Case(**CASE, end="spring", spring_stiffness=5.0, spring_rest=11.5)
    assert w.case_from_dict(json.loads(json.dumps(case.to_dict()))) == case
    path = tmp_path / "case.toml"
    path.write_text('nodes = 41\naspect = 8\ndelta = 1.5\nM = 0.5\nend = "spring"\nspring_stiffness = 5\n'
                    'spring-rest = 11.5\n')
    assert build_case(read_case_file(str(path)))[0] == case
    result = w.Membrane(case).solve(w.Load("pressure", 0.2))
    loaded = w.Result.load(result.save(str(tmp_path / "r.npz")))
    assert w.case_from_dict(loaded.case) == case and loaded.axial_force == result.axial_force


BAD = [
    (["--end", "spring", "--spring-stiffness", "-1"],
     "spring_stiffness must be >= 0 (stiffness K of the axial spring in units of C1 H0), got -1.0"),
    (["--end", "spring", "--spring-stiffness", "abc"], "argument --spring-stiffness: invalid float value: 'abc'"),
    (["--end", "spring", "--spring-stiffness", "nan"], "spring_stiffness must be finite, got nan"),
    (["--end", "spring", "--spring-stiffness", "1", "--spring-rest", "inf"], "spring_rest must be finite, got inf"),
    (["--end", "spring"], "end spring needs spring_stiffness (stiffness K of the axial spring in units of C1 H0)"),
    (["--spring-stiffness", "5"], "spring_stiffness = 5 is an option of end spring, not of end fixed; set end to "
                                  "spring or leave spring_stiffness out"),
    (["--end", "axial-force", "--spring-rest", "5"], "spring_rest = 5 is an option of end spring, not of end "
                                                     "axial-force"),
    (["--end", "spring", "--spring-stiffness", "5", "--axial-force", "3"],
     "axial_force = 3 is an option of end axial-force, not of end spring"),
    (["--axial-force", "3", "--end", "fixed"], "axial_force = 3 is an option of end axial-force, not of end fixed"),
    (["--end", "sprung"], "argument --end: invalid choice: 'sprung'"),
    (["--end", "spring", "--spring-stiffness", "5", "--spring-rest", "-50"],
     "spring_rest = -50 is below the undeformed length L = 8, where the unloaded membrane is slack; "
     "give spring_rest >= 8"),
    (["--end", "spring", "--spring-stiffness", "5", "--spring-rest", "8", "--aspect", "8", "--delta", "1.5"],
     "spring_rest = 8 is the undeformed length L, where the membrane pre-stretched by delta = 1.5 would unload "
     "to the slack corner; give spring_rest > 8, or delta = 1"),
    (["--end", "spring", "--spring-stiffness", "5", "--spring-rest", "7.5", "--aspect", "12"],
     "give spring_rest >= 12"),
]


def test_a_rest_position_at_the_undeformed_length_without_pre_stretch_is_the_default_one():
    """At delta = 1 the default rest position is L: giving it explicitly is the same membrane,
    started from the stress-free tube, and it solves as the default does."""
    case = dict(CASE, delta=1.0, end="spring", spring_stiffness=5.0)
    given, default = w.Membrane(w.Case(**case, spring_rest=8.0)), w.Membrane(w.Case(**case))
    assert given.support_values == default.support_values == {"spring_stiffness": 5.0, "spring_rest": 8.0}
    assert given.prestretch.top_position == pytest.approx(8.0, abs=1e-12)
    one, two = (m.solve(w.Load("pressure", 0.2)) for m in (given, default))
    assert one.converged and 8.0 < one.top_position
    assert one.top_position == pytest.approx(two.top_position, abs=1e-12)


@pytest.mark.parametrize("rest", [8.001, 9.0])
def test_a_rest_position_just_above_the_undeformed_length_has_a_tense_unloaded_state(rest):
    membrane = w.Membrane(w.Case(**CASE, end="spring", spring_stiffness=5.0, spring_rest=rest))
    result = membrane.solve(w.Load("pressure", 0.0))
    # the disk settles between L and the rest position, where the spring pushes up what the membrane pulls down
    assert result.converged and 8.0 < result.top_position < rest


@pytest.mark.parametrize("argv, message", BAD)
def test_bad_spring_input_is_one_line_exit_2(argv, message, capsys):
    assert main(["solve", "--nodes", "11", "--pressure", "0.1", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and err.startswith("wrinkle-casadi: error: ")


@pytest.mark.parametrize("line, message", [
    ('spring_stiffness = "stiff"', "spring_stiffness must be a number, got 'stiff'"),
    ("spring_stiffness = -2", "spring_stiffness must be >= 0"),
    ("spring_stiffness = true", "spring_stiffness must be a number, got True"),
])
def test_bad_spring_case_files_are_one_line_exit_2(line, message, tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text(f'end = "spring"\n{line}\npressure = 0.1\nnodes = 11\n')
    assert main(["solve", "--case", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_negative_stiffness_in_python_is_an_input_error():
    with pytest.raises(w.InputError) as info:
        w.Case(end="spring", spring_stiffness=-0.5)
    assert str(info.value) == ("spring_stiffness must be >= 0 (stiffness K of the axial spring in units of C1 H0), "
                               "got -0.5")
