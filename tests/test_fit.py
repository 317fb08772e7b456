"""Fits to synthetic data: recovery within the standard errors, the two routes agree, identifiability, bad input."""

from __future__ import annotations

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.fitting import FitData, fit, synthetic

TRUTH = w.Case(nodes=31, aspect=8, delta=1.2, thickness=w.LinearThickness(0.7), material=w.MooneyRivlin(0.1))
START = w.Case(nodes=31, aspect=8, delta=1.2, thickness=w.LinearThickness(0.3), material=w.MooneyRivlin(0.5))
VOLUMES = np.linspace(1.3, 6.0, 12)  # through the pressure maximum: volume control


@pytest.fixture(scope="module")
def noisy():
    return synthetic(TRUTH, None, VOLUMES, noise=0.002, seed=1)


@pytest.fixture(scope="module")
def fits(noisy):
    return {method: fit(START, noisy, ["alpha", "M"], bounds={"M": (0.2, 0.99)}, method=method)
            for method in ("simultaneous", "sequential")}


def test_parameters_are_recovered_within_their_standard_errors(fits):
    found = fits["simultaneous"]
    assert found.converged
    errors = found.summary()["standard_errors"]
    for name, true in (("alpha", 0.1), ("M", 0.7)):
        assert 0 < errors[name] < 0.05 * true
        assert abs(found.parameters[name] - true) < 3 * errors[name]
    # the RMS misfit is the noise put in (12 points, 2 parameters)
    assert 0.5 * 0.002 < found.summary()["rms"] < 2 * 0.002
    correlation = np.array(found.summary()["correlation"])
    assert np.allclose(np.diag(correlation), 1.0) and np.allclose(correlation, correlation.T)
    assert abs(correlation[0, 1]) < 1


def test_simultaneous_and_sequential_routes_agree(fits):
    a, b = fits["simultaneous"], fits["sequential"]
    assert a.converged and b.converged
    for name in ("alpha", "M"):
        assert a.parameters[name] == pytest.approx(b.parameters[name], rel=1e-6)
        assert a.summary()["standard_errors"][name] == pytest.approx(b.summary()["standard_errors"][name], rel=1e-4)
    np.testing.assert_allclose(a.model, b.model, atol=1e-8)


def test_noise_free_data_are_reproduced_exactly():
    data = synthetic(TRUTH, None, VOLUMES[::3])
    found = fit(START, data, ["alpha", "M", "delta"], initial={"delta": 1.1}, bounds={"M": (0.2, 0.99)})
    assert found.converged
    assert found.parameters["alpha"] == pytest.approx(0.1, abs=1e-7)
    assert found.parameters["M"] == pytest.approx(0.7, abs=1e-7)
    assert found.parameters["delta"] == pytest.approx(1.2, abs=1e-7)
    assert found.summary()["rms"] < 1e-8  # the solves of the synthetic data are converged to about that


def test_the_sum_of_two_equal_ogden_terms_is_named_as_not_identifiable():
    """Ogden with alpha_1 = alpha_2: only mu_1 + mu_2 enters the energy."""
    truth = w.Case(nodes=21, aspect=4, delta=1.1, material=w.Ogden(mu=(1.0, 1.0), alpha=(2.0, 2.0)))
    data = synthetic(truth, None, [1.5, 2.0, 2.5, 3.0], noise=1e-3)
    found = fit(truth, data, ["mu_1", "mu_2"], initial={"mu_1": 1.5, "mu_2": 0.8})
    summary = found.summary()
    assert found.converged and summary["identifiable"] is False
    assert summary["standard_errors"] is None and summary["condition_number"] > 1e6
    combination = summary["unidentified_combination"]
    # relative changes d mu_k / |mu_k| in the ratio -|mu_2| : |mu_1| leave mu_1 + mu_2 unchanged
    ratio = combination["mu_2"] / combination["mu_1"]
    assert ratio == pytest.approx(-abs(found.parameters["mu_1"]) / abs(found.parameters["mu_2"]), rel=1e-3)
    assert found.parameters["mu_1"] + found.parameters["mu_2"] == pytest.approx(2.0, rel=1e-2)
    assert "not identifiable" in found.uncertainty.verdict()


def test_data_file_round_trip(tmp_path, noisy):
    path = tmp_path / "data.csv"
    noisy.write(str(path))
    again = FitData.read(str(path))
    assert again.kind == "gas"
    np.testing.assert_array_equal(again.load, noisy.load)
    np.testing.assert_array_equal(again.measured, noisy.measured)


@pytest.mark.parametrize("text, message", [
    ("volume_ratio,pressure\n1.5,0.3\n", None),
    ("volume_ratio\n1.5\n2.0\n", "not a known pair"),
    ("volume_ratio,pressure,temperature\n1.5,0.3,20\n", "unknown column 'temperature'"),
    ("volume_ratio,pressure\n1.5,abc\n", "line 2: pressure is not a number: 'abc'"),
    ("volume_ratio,pressure\n1.5,nan\n", "line 2: pressure must be a finite number, got 'nan'"),
    ("volume_ratio,pressure\n1.5\n", "line 2: expected 2 fields"),
    ("volume_ratio,pressure,weight\n1.5,0.3,0\n", "weight must be positive, got 0.0 in data row 1"),
    ("volume_ratio,pressure\n1.5,0.3\n1.5,0.4\n", "volume_ratio 1.5 appears twice"),
    ("1.5,0.3\n", "the first line must name the columns"),
    ("", "is empty"),
    ("volume_ratio,pressure,pressure\n1.5,0.3,0.4\n", "column 'pressure' appears twice"),
    ('"volume_ratio","pressure"\n1.5,0.3\n', None),  # quoted headers, as spreadsheets write them
])
def test_bad_data_files_are_refused_with_the_value(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    if message is None:
        assert FitData.read(str(path)).points == 1
        return
    with pytest.raises(w.InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        FitData.read(str(path))


@pytest.mark.parametrize("free, options, message", [
    (["jm"], {}, "free parameter 'jm' is not a parameter of this case"),
    (["alpha", "alpha"], {}, "'alpha' is given twice"),
    (["alpha", "M", "delta"], {}, "2 data points cannot determine 3 free parameters"),
    (["M"], {"bounds": {"M": (0.0, 1.8)}}, "lower bound of M must be > 0 and < 2, got 0.0"),
    (["M"], {"initial": {"M": 2.5}}, "initial value of M must be > 0 and < 2, got 2.5"),
    (["alpha"], {"initial": {"M": 0.5}}, "initial value of 'M', which is not free"),
    (["c1_mpa"], {}, "c1_mpa is free only with dimensional data"),
    (["alpha"], {"bounds": {"alpha": (0.01, float("inf"))}}, "upper bound of alpha must be a finite number, got inf"),
    ([], {}, "give at least one free parameter"),
])
def test_bad_parameters_are_refused_with_the_value(free, options, message):
    data = FitData.from_columns({"volume_ratio": [1.5, 2.0], "pressure": [0.3, 0.35]})
    with pytest.raises(w.InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        fit(TRUTH, data, free, **options)


def test_volumes_at_or_below_the_prestretched_volume_are_refused():
    data = FitData.from_columns({"volume_ratio": [0.9, 2.0], "pressure": [0.3, 0.35]})
    with pytest.raises(w.InputError, match="volume_ratio must be above 1 .*, got 0.9"):
        fit(TRUTH, data, ["alpha"])


def run(argv, capsys):
    from wrinkle_casadi.cli import main

    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


CLI_CASE = ["--nodes", "31", "--aspect", "8", "--delta", "1.2", "--M", "0.3"]


def test_fit_command_json_has_the_documented_keys(tmp_path, capsys, noisy):
    data = tmp_path / "data.csv"
    noisy.write(str(data))
    out_file, plot = tmp_path / "fit.npz", tmp_path / "fit.png"
    code, out, _ = run(["fit", str(data), *CLI_CASE, "--free", "alpha,M", "--initial", "alpha=0.5",
                        "--bounds", "M=0.2:0.99", "--json", "--out", str(out_file), "--plot", str(plot)], capsys)
    import json

    summary = json.loads(out)
    assert code == 0 and summary["converged"] is True
    assert {"converged", "parameters", "standard_errors", "correlation", "rms", "points", "iterations", "timing",
            "case"} <= set(summary)
    assert list(summary["parameters"]) == ["alpha", "M"] and summary["points"] == noisy.points
    assert summary["parameters"]["M"] == pytest.approx(0.7, abs=0.01)
    assert summary["case"]["thickness"] == {"kind": "linear", "M": summary["parameters"]["M"]}
    assert out_file.exists() and plot.stat().st_size > 10000


def test_a_fit_that_does_not_converge_says_so_and_writes_nothing(tmp_path, capsys, noisy):
    data = tmp_path / "data.csv"
    noisy.write(str(data))
    out_file = tmp_path / "fit.npz"
    code, out, err = run(["fit", str(data), *CLI_CASE, "--free", "alpha,M", "--bounds", "M=0.2:0.99",
                          "--max-iter", "2", "--out", str(out_file)], capsys)
    assert code == 1 and out == ""
    assert "fit did not converge" in err and "best point found: alpha=" in err and "nothing written" in err
    assert len(err.strip().splitlines()) == 1 and not out_file.exists()
    # the simultaneous route tries two scalings of at most --max-iter iterations each, and says so
    code, out, err = run(["fit", str(data), *CLI_CASE, "--free", "alpha,M", "--method", "simultaneous",
                          "--max-iter", "3"], capsys)
    assert code == 1
    assert ("(scaling gradient-based: Maximum_Iterations_Exceeded; scaling none: Maximum_Iterations_Exceeded; "
            "6 iterations in all)") in err


@pytest.mark.parametrize("extra, message", [
    (["--free", "alpha", "--initial", "alpha"], "--initial takes NAME=VALUE[,...], got 'alpha'"),
    (["--free", "M", "--bounds", "M=0.5"], "--bounds takes NAME=LO:HI[,...], got 'M=0.5'"),
    (["--free", "alpha,,M"], "--free takes comma-separated names"),
    (["--free", "Q"], "free parameter 'Q' is not a parameter of this case"),
    (["--free", "M", "--bounds", "M=0.1:2.5"], "upper bound of M must be > 0 and < 2, got 2.5"),
    (["--free", "alpha", "--pressure", "1"], "a fit takes its loads from the data file"),
])
def test_fit_command_bad_input_is_one_line_exit_2(tmp_path, capsys, noisy, extra, message):
    data = tmp_path / "data.csv"
    noisy.write(str(data))
    code, _, err = run(["fit", str(data), *CLI_CASE, *extra], capsys)
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1


def test_a_dimensional_fit_recovers_the_modulus_in_mpa():
    dims = w.Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.05, c2_mpa=0.005)
    truth = dims.case(nodes=21, thickness=w.LinearThickness(0.7), delta=1.2)
    vpre_ml = w.Membrane(truth).prestretch_volume * 10**3 / 1000.0  # A0^3 in ml
    data = w.synthetic_data(truth, dims, list(vpre_ml * np.linspace(1.3, 6.0, 8)), noise=0.002)
    assert data.kind == "gas-dimensional" and data.columns == ("volume_ml", "pressure_kpa")
    first = w.Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.08, c2_mpa=0.008)
    found = w.fit(first.case(nodes=21, thickness=w.LinearThickness(0.5), delta=1.2), data, ["c1_mpa", "M"],
                  dimensions=first, bounds={"M": (0.2, 0.99)})
    errors = found.summary()["standard_errors"]
    assert found.converged and abs(found.parameters["c1_mpa"] - 0.05) < 3 * errors["c1_mpa"]
    assert found.dimensions["c2_mpa"] / found.dimensions["c1_mpa"] == pytest.approx(0.1)  # C2/C1 kept
    with pytest.raises(w.InputError, match="needs the dimensional case"):
        w.fit(truth, data, ["M"])


def test_a_fluid_fit_recovers_the_fluid_weight_and_both_routes_agree():
    truth = w.Case(nodes=21, aspect=8, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2)
    data = w.synthetic_data(truth, None, [0.2, 0.4, 0.6, 0.8, 1.0, 1.2], noise=0.01)
    assert data.kind == "fluid"
    first = w.Case(nodes=21, aspect=8, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.3,
                   material=w.MooneyRivlin(0.3))
    found = {m: w.fit(first, data, ["alpha", "fluid_density"], method=m) for m in ("sequential", "simultaneous")}
    a, b = found["sequential"], found["simultaneous"]
    assert a.converged and b.converged
    errors = a.summary()["standard_errors"]
    assert abs(a.parameters["fluid_density"] - 0.2) < 3 * errors["fluid_density"]
    for name in ("alpha", "fluid_density"):
        assert a.parameters[name] == pytest.approx(b.parameters[name], rel=1e-4, abs=1e-6 * errors[name])


def test_a_gent_lock_is_recovered_from_noise_free_data():
    truth = w.Case(nodes=21, aspect=8, delta=1.2, material=w.Gent(20.0))
    data = w.synthetic_data(truth, None, list(np.linspace(1.3, 5.0, 6)))
    found = w.fit(w.Case(nodes=21, aspect=8, delta=1.2, material=w.Gent(40.0)), data, ["jm"])
    assert found.converged and found.parameters["jm"] == pytest.approx(20.0, rel=1e-6)


def test_review_regressions_of_the_fit_parameters_and_statistics():
    """Fitted moduli in MPa follow the fitted alpha; a parameter fitted at 0 keeps its column; fluid weight needs fluid data."""
    from wrinkle_casadi.fitting.parameters import with_values
    from wrinkle_casadi.fitting.statistics import uncertainty

    dims = w.Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.1, c2_mpa=0.05)
    case, fitted = with_values(dims.case(nodes=21), dims, {"alpha": 0.1, "c1_mpa": 0.2})
    assert case.material.alpha == 0.1 and fitted.c1_mpa == 0.2 and fitted.c2_mpa == pytest.approx(0.02)
    assert fitted.case_material().alpha == pytest.approx(0.1)
    jacobian = np.array([[1.0, 0.5], [0.3, 2.0], [0.7, 0.1]])
    at_zero = uncertainty(["alpha", "M"], np.array([5.9e-23, 0.7]), np.array([1e-3, -1e-3, 5e-4]), jacobian,
                          np.ones(3))
    assert at_zero.identifiable and at_zero.standard_errors is not None
    gas = FitData.from_columns({"volume_ratio": [1.5, 2.0, 3.0], "pressure": [0.3, 0.35, 0.36]})
    fluid_case = w.Case(nodes=21, fluid_density=0.2)
    with pytest.raises(w.InputError, match="fluid_density is free only with fluid data"):
        fit(fluid_case, gas, ["alpha", "fluid_density"])
    with pytest.raises(w.InputError, match="gas-dimensional data need the dimensions"):
        w.synthetic_data(TRUTH, None, [1.5, 2.0], kind="gas-dimensional")
    with pytest.raises(w.InputError, match="volume_ratio must be above 1"):
        w.synthetic_data(TRUTH, None, [0.9, 2.0])


def test_an_ogden_exponent_keeps_its_sign():
    from wrinkle_casadi.fitting.parameters import free_parameters

    case = w.Case(nodes=21, material=w.Ogden(mu=(1.0, 0.5), alpha=(2.0, -2.0)))
    data = FitData.from_columns({"volume_ratio": [1.5, 2.0], "pressure": [0.3, 0.35]})
    [positive, negative] = free_parameters(case, None, data, ["alpha_1", "alpha_2"])
    assert positive.lower > 0 and negative.upper < 0
    with pytest.raises(w.InputError, match="bounds of alpha_1 must not contain 0"):
        free_parameters(case, None, data, ["alpha_1"], bounds={"alpha_1": (-1.0, 3.0)})


@pytest.mark.parametrize("fields", [{"end": "axial-force"}, {"end": "spring", "spring_stiffness": 5.0},
                                    {"energy": "standard"}, {"prestretch": "standard"}])
def test_cases_whose_prestretch_is_not_the_cylinder_are_refused(fields):
    data = FitData.from_columns({"volume_ratio": [1.5, 2.0], "pressure": [0.3, 0.35]})
    with pytest.raises(w.InputError, match="fit needs the relaxed energy with the relaxed pre-stretch"):
        fit(w.Case(nodes=21, **fields), data, ["alpha"])
    assert data.control == "volume"
