"""Studies softening, routes, mesh_convergence and dimensional, run on coarse meshes.

Each study is run once (``--nodes 21``; ``mesh_convergence`` with ``--nodes 81``, the
smallest finest mesh that leaves three coarser meshes, 11, 21 and 41 nodes, and so two
local orders).  The tests check the files and facts of the physics or numerics that could
fail; no timing is asserted.  About 20 s on two cores.
"""

from __future__ import annotations

import json
import os
import runpy

import numpy as np
import pytest

from wrinkle_casadi.studies import dimensional, mesh_convergence, routes, softening

SCRIPTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scripts")


def run(module, folder, *extra):
    summary = module.main(["--outdir", str(folder), *extra])
    files = sorted(os.listdir(folder))
    for name in files:
        assert os.path.getsize(os.path.join(folder, name)) > 0, name
    with open(os.path.join(folder, module.NAME + ".json"), encoding="utf-8") as handle:
        saved = json.load(handle)
    assert saved["claims"] == summary["claims"] and summary["claims"]
    return summary, files, str(folder)


@pytest.fixture(scope="module")
def softening_run(tmp_path_factory):
    return run(softening, tmp_path_factory.mktemp("softening"), "--nodes", "21")


@pytest.fixture(scope="module")
def routes_run(tmp_path_factory):
    return run(routes, tmp_path_factory.mktemp("routes"), "--nodes", "21")


@pytest.fixture(scope="module")
def convergence_run(tmp_path_factory):
    return run(mesh_convergence, tmp_path_factory.mktemp("mesh"), "--nodes", "81")


@pytest.fixture(scope="module")
def dimensional_run(tmp_path_factory):
    return run(dimensional, tmp_path_factory.mktemp("dimensional"), "--nodes", "21")


# ------------------------------------------------------------------ softening
def test_softening_files(softening_run):
    _, files, _ = softening_run
    assert {"softening.json", "softening.npz", "softening_paths.png", "softening_relation.png",
            "softening_M05_gas.csv", "softening_uniform_fluid.csv"} <= set(files)


def test_softening_gas_stiffens_as_the_band_retreats(softening_run):
    summary, _, _ = softening_run
    gas, uniform = summary["paths"]["M0.5/gas"], summary["paths"]["uniform/gas"]
    # soft while wrinkled, stiffening while the band retreats: strongly anti-correlated up to the peak
    assert gas["spearman_before_peak"] < -0.9
    assert gas["stiffness_early"] < 0.1 * uniform["stiffness_early"]
    assert gas["x_stiffness_min_before_peak"] < gas["x_extent_fastest"] < gas["x_stiffness_max"]
    assert gas["extent_start"] == pytest.approx(1.0) and 0 < gas["extent_end"] < 0.1
    # the uniform membrane never wrinkles, yet reaches a pressure maximum (stiffness through zero)
    assert uniform["extent_start"] == uniform["extent_end"] == 0.0
    assert 5.0 < uniform["stiffness_zero_at"] < 8.0


def test_softening_fluid_and_derivatives(softening_run):
    summary, _, _ = softening_run
    fluid = summary["paths"]["M0.5/fluid"]
    assert fluid["spearman_all"] > 0.95  # stiffness and extent fall together
    assert fluid["stiffness_start"] == pytest.approx(0.2 * 1.5 * 8, rel=0.01)  # a rigid tube's rho delta L
    assert all(p["stable_everywhere"] and p["min_radius"] > 0.5 for p in summary["paths"].values())
    checks = [p["derivative_check"] for p in summary["paths"].values()]
    assert max(checks) < 0.05, checks


# ------------------------------------------------------------------ routes
def test_routes_newton_and_ipopt_agree(routes_run):
    summary, files, _ = routes_run
    assert {"routes_loads.csv", "routes_sweep.csv", "routes_sequence.csv", "routes_solvers.png",
            "routes_sequence.png"} <= set(files)
    assert len(summary["loads"]) == 8
    for row in summary["loads"]:
        assert row["max_node_difference"] < 1e-8, row["kind"]
        assert row["pressure_difference"] < 1e-8
        assert row["level_difference"] is None or row["level_difference"] < 1e-8
        assert row["min_radius"] > 0


def test_routes_sequence_reproduces_the_path(routes_run):
    summary, _, _ = routes_run
    sequence = summary["sequence"]
    assert sequence["termination"] == "reached target" and sequence["points"] > 10
    saved = np.genfromtxt(os.path.join(routes_run[2], "routes_sequence.csv"), delimiter=",", names=True)
    assert np.max(np.abs(saved["sequence_pressure"] - saved["path_pressure"])) < 1e-7
    assert np.all(np.diff(saved["path_pressure"]) > 0)


def test_routes_spurious_answers_are_flagged(routes_run):
    """Whatever the sweep finds, an answer called converged is physical and, for Ipopt, Newton's state."""
    summary, _, _ = routes_run
    for entries in summary["sweep"].values():
        for entry in entries:
            for solver in ("newton", "ipopt"):
                outcome = entry[solver]
                if outcome["outcome"] == "converged":
                    assert outcome["min_radius"] > 0
            if entry["ipopt"]["outcome"] == "converged" and "max_node_difference" in entry:
                assert entry["max_node_difference"] <= 1e-8


# ------------------------------------------------------------------ mesh convergence
def test_mesh_convergence_second_order_for_the_volumes(convergence_run):
    summary, files, _ = convergence_run
    assert {"mesh_convergence.csv", "mesh_convergence.npz", "mesh_convergence_errors.png"} <= set(files)
    assert summary["meshes"] == [11, 21, 41, 81]
    for name in ("volume_at_pressure", "fluid_volume_at_level", "prestretch_volume"):
        result = summary["orders"][name]
        assert 1.5 < result["fitted_order"] < 2.5, (name, result)
        assert all(1.5 < o < 2.5 for o in result["local_orders"]), (name, result)


def test_mesh_convergence_band_edges_within_an_element(convergence_run):
    summary, _, _ = convergence_run
    for name in ("band_start_at_volume", "band_start_at_pressure", "band_start_at_level"):
        result = summary["orders"][name]
        errors = result["errors"]
        assert errors[-1] < errors[0]  # 41 nodes closer to the 81-node edge than 11 nodes
        assert max(result["errors_in_elements"]) < 0.5, (name, result)


def test_mesh_halvings():
    assert mesh_convergence.meshes(641) == [41, 81, 161, 321, 641]
    assert mesh_convergence.meshes(21) == [11, 21]
    assert mesh_convergence.meshes(12) == [12]


# ------------------------------------------------------------------ dimensional
def test_dimensional_table(dimensional_run):
    summary, files, _ = dimensional_run
    assert {"dimensional_fill.csv", "dimensional_volume_path.csv", "dimensional_profiles.png",
            "dimensional_fill.png", "dimensional.npz"} <= set(files)
    assert summary["scales"]["pressure_kpa"] == pytest.approx(0.5)
    assert summary["scales"]["fluid_density"] == pytest.approx(0.1962)
    fill = summary["fill"]
    assert len(fill) >= 10
    for row in fill:
        level_m = row["fill_level_mm"] * 1e-3
        assert row["bottom_pressure_kpa"] == pytest.approx(1000 * 9.81 * level_m * 1e-3, abs=1e-12)
        for band in row["bands"]:
            assert 0 <= band["start_Z_mm"] < band["end_Z_mm"] <= 80 + 1e-9
            assert 0 <= band["start_z_mm"] < band["end_z_mm"] <= 120 + 1e-9
        assert row["fluid_volume_ml"] > 0 and row["max_radius_mm"] > 6.8
    # the band's lower edge climbs with the water and stays within 10 mm of the surface once it leaves the disk
    starts = [row["band_start_z_mm"] for row in fill]
    assert np.all(np.diff(starts) >= -1e-9)
    assert all(abs(row["band_start_z_mm"] - row["fill_level_mm"]) < 10 for row in fill if row["band_start_Z_mm"] > 0)
    assert 90 < summary["level_maximum_mm"] < 110
    # both verdicts, n = 0..64: the dry band of this thick top is stable at every level
    assert all(row["axisymmetric_stable"] and row["critical_wave_number"] is None and row["stable"] for row in fill)
    with open(os.path.join(dimensional_run[2], "dimensional_fill.csv"), encoding="utf-8") as handle:
        header = handle.readline().strip().split(",")
    assert header[-3:] == ["axisymmetric_stable", "critical_wave_number", "stable"]


def test_dimensional_moduli_options(tmp_path):
    with pytest.raises(SystemExit):
        dimensional.main(["--outdir", str(tmp_path), "--c1-mpa", "-1"])
    args = dimensional.parse(["--outdir", str(tmp_path), "--c1-mpa", "0.1", "--c2-mpa", "0"])
    assert (args.c1_mpa, args.c2_mpa, args.nodes) == (0.1, 0.0, 81)


# ------------------------------------------------------------------ scripts
@pytest.mark.parametrize("module", [softening, routes, mesh_convergence, dimensional])
def test_script_wraps_the_study(module):
    namespace = runpy.run_path(os.path.join(SCRIPTS, module.NAME + ".py"), run_name="imported")
    assert namespace["main"] is module.main
    assert module.QUESTION and "\n" not in module.QUESTION



def test_modes_study_instability_follows_the_pressurised_band(tmp_path):
    from wrinkle_casadi.studies import modes

    summary, files, _ = run(modes, tmp_path, "--nodes", "21")
    assert {"modes.csv", "modes.npz", "modes_critical.png", "modes.json"} <= set(files)
    cases = summary["cases"]
    gas = cases["M0.5.d1.5.relaxed.relaxed"]["gas"]
    assert gas["unstable_points"] > 0 and gas["loses_at"]  # a gas-carrying band is unstable to fine folds
    assert all(cases[f"M1.d{d:g}.{p}.relaxed"][m]["unstable_points"] == 0  # uniform tubes stay stable
               for d in modes.DELTAS for p in modes.PRESTRETCHES for m in ("gas", "fluid"))
    assert cases["M0.5.d1.5.relaxed.relaxed"]["fluid"]["unstable_points"] == 0  # a dry band is stable
    relaxed = [s for k, t in cases.items() if k.endswith(".relaxed") for s in t.values()]
    assert sum(s["unstable_not_pressurised"] for s in relaxed) == 0
    assert cases["M0.5.d1.5.relaxed.standard"]["gas"]["unstable_points"] > 0
