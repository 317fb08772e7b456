"""Every registered material law through the same checks: stress-free reference, shear
modulus, derivatives, the relaxation table (W_R <= W, C1 continuity, no hoop stress when
wrinkled), round trips, case files and the command line."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import wrinkle_casadi as w
from wrinkle_casadi.cli import main
from wrinkle_casadi.model.material import MATERIALS, Gent, MooneyRivlin, Ogden, material_from_dict, uniaxial_energy
from wrinkle_casadi.model.relaxation import relaxed_energy
from wrinkle_casadi.results.wrinkles import HOOP, MERIDIONAL, SLACK, TENSE, classify

# stretches in [0.5, 2.5] keep I1 - 3 below 14, under the lock of Gent(20); Ogden's fit of
# Treloar's data (MPa) in units of C1 = 0.21125 MPa, which makes its shear modulus 2 C1
TRELOAR = {"name": "ogden", "mu": [0.63, 0.0012, -0.01], "alpha": [1.3, 5.0, -2.0]}
LAWS = {"mooney-rivlin": MooneyRivlin(0.1), "gent": Gent(20.0), "ogden": material_from_dict(TRELOAR, c1=0.21125)}
STRETCH = st.floats(0.5, 2.5, allow_nan=False, allow_infinity=False)
OFFSET = 1e-7


class Law:
    """A material's W, W_R (exact and smooth) and Wbar as CasADi functions of (l1, l2) at its values."""

    def __init__(self, material):
        self.material = material
        x = ca.SX.sym("x", 2)
        values = material.parameter_values()

        def function(name, expr):
            hessian, gradient = ca.hessian(expr, x)
            return ca.Function(name, [x], [expr, gradient, hessian])

        self.plain = function("plain", material.strain_energy(x[0], x[1], *values))
        self.exact = function("exact", relaxed_energy(material, x[0], x[1], values, "exact"))
        self.smooth = function("smooth", relaxed_energy(material, x[0], x[1], values, "smooth", 1e-2))
        s = ca.SX.sym("s")
        wbar = uniaxial_energy(material, s, *values)
        first = ca.gradient(wbar, s)
        self.wbar = ca.Function("wbar", [s], [wbar, first, ca.gradient(first, s)])

    @staticmethod
    def at(function, l1, l2):
        value, gradient, hessian = function([l1, l2])
        return float(value), np.array(gradient).ravel(), np.array(hessian)


@pytest.fixture(scope="module", params=sorted(LAWS))
def law(request) -> Law:
    return Law(LAWS[request.param])


def test_every_registered_law_is_checked():
    assert set(LAWS) == set(MATERIALS)
    assert isinstance(LAWS["ogden"], Ogden) and LAWS["ogden"].shear_modulus() == pytest.approx(2.0, rel=1e-14)


def test_reference_is_stress_free_and_the_shear_modulus_is_declared(law):
    value, gradient, hessian = law.at(law.plain, 1.0, 1.0)
    assert value == 0.0 and np.max(np.abs(gradient)) <= 1e-14
    assert np.all(np.linalg.eigvalsh(hessian) > 0)
    # uniaxial tension: Wbar''(1) = 3 mu (Young's modulus of an incompressible solid)
    wbar, slope, curvature = (float(v) for v in law.wbar(1.0))
    assert wbar == 0.0 and abs(slope) <= 1e-14
    assert curvature == pytest.approx(3 * law.material.shear_modulus(), rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(l1=STRETCH, l2=STRETCH)
def test_derivatives_match_finite_differences(law, l1, l2):
    _, gradient, hessian = law.at(law.plain, l1, l2)
    h = 1e-6
    for k, step in enumerate(np.eye(2) * h):
        up, down = law.at(law.plain, *(np.array([l1, l2]) + step)), law.at(law.plain, *(np.array([l1, l2]) - step))
        assert (up[0] - down[0]) / (2 * h) == pytest.approx(gradient[k], rel=1e-6, abs=1e-6)
        np.testing.assert_allclose((up[1] - down[1]) / (2 * h), hessian[:, k], rtol=1e-5, atol=1e-5)


@settings(max_examples=40, deadline=None)
@given(l1=STRETCH, l2=STRETCH)
def test_hoop_stress_has_the_sign_of_the_criterion(law, l1, l2):
    """Baker-Ericksen: sigma2 > 0 exactly where l2^2 l1 > 1, and W2 = 0 at the natural width."""
    criterion = l2**4 * l1**2 - 1
    assume(abs(criterion) > 1e-6)
    _, gradient, _ = law.at(law.plain, l1, l2)
    assert np.sign(gradient[1]) == np.sign(criterion)
    _, gradient, _ = law.at(law.plain, l1, l1**-0.5)
    assert abs(gradient[1]) <= 1e-12 * (1 + abs(gradient[0]))


@settings(max_examples=60, deadline=None)
@given(l1=STRETCH, l2=STRETCH)
def test_relaxed_energy_never_exceeds_the_energy(law, l1, l2):
    plain = law.at(law.plain, l1, l2)[0]
    tol = 1e-12 * (1 + abs(plain))
    for function in (law.exact, law.smooth):
        relaxed = law.at(function, l1, l2)[0]
        assert -tol <= relaxed <= plain + tol


@settings(max_examples=40, deadline=None)
@given(l1=st.floats(1.001, 2.5), fraction=st.floats(0.0, 1.0))
def test_hoop_wrinkled_energy_is_uniaxial_without_hoop_stress(law, l1, fraction):
    l2 = 0.5 + fraction * (l1**-0.5 - 0.5)
    assume(classify(l1, l2) == HOOP)
    value, gradient, _ = law.at(law.exact, l1, l2)
    wbar, slope, _ = (float(v) for v in law.wbar(l1))
    assert value == pytest.approx(wbar, rel=1e-14, abs=1e-14)
    assert gradient[1] == 0.0 and gradient[0] == pytest.approx(slope, rel=1e-12, abs=1e-14)


def _check_c1_across(law, lo, hi, states):
    assert (classify(*lo), classify(*hi)) == states
    v_lo, g_lo, h_lo = law.at(law.exact, *lo)
    v_hi, g_hi, h_hi = law.at(law.exact, *hi)
    slope = max(np.max(np.abs(g_lo)), np.max(np.abs(g_hi)))
    curvature = max(np.max(np.abs(h_lo)), np.max(np.abs(h_hi)))
    assert abs(v_hi - v_lo) <= 3 * OFFSET * (1 + slope) + 1e-13 * (1 + abs(v_lo))
    assert np.max(np.abs(g_hi - g_lo)) <= 3 * OFFSET * (1 + curvature) + 1e-12 * (1 + slope)
    assert np.max(np.abs(h_hi - h_lo)) >= 1.0  # the points straddle the boundary: W_R'' jumps


@settings(max_examples=30, deadline=None)
@given(s=st.floats(1.01, 2.5))
def test_relaxed_energy_is_c1_across_every_boundary(law, s):
    edge, t = s**-0.5, s**-0.5 * 0.9
    _check_c1_across(law, (s, edge - OFFSET), (s, edge + OFFSET), (HOOP, TENSE))
    _check_c1_across(law, (edge - OFFSET, s), (edge + OFFSET, s), (MERIDIONAL, TENSE))
    _check_c1_across(law, (1 - OFFSET, t), (1 + OFFSET, t), (SLACK, HOOP))
    _check_c1_across(law, (t, 1 - OFFSET), (t, 1 + OFFSET), (SLACK, MERIDIONAL))


# ---------------------------------------------------------------------- round trips, files, command line
def test_round_trip_through_dict_case_and_saved_result(law, tmp_path):
    material = law.material
    assert material_from_dict(json.loads(json.dumps(material.to_dict()))) == material
    case = w.Case(nodes=21, delta=1.2, material=material)
    assert w.case_from_dict(json.loads(json.dumps(case.to_dict()))) == case
    result = w.Membrane(case).solve(w.Load("pressure", 0.4))
    path = result.save(str(tmp_path / "r.npz"))
    assert w.case_from_dict(w.Result.load(path).case) == case


def _material_flags(material) -> list[str]:
    flags = ["--material", material.name]
    for p in material.parameters:
        value = getattr(material, p.name)
        flags += [f"--{p.key.replace('_', '-')}={','.join(repr(v) for v in value) if p.sequence else repr(value)}"]
    return flags


def _toml_lines(material) -> str:
    lines = [f'material = "{material.name}"']
    for p in material.parameters:
        value = getattr(material, p.name)
        lines.append(f"{p.key} = {list(value) if p.sequence else value!r}")
    return "\n".join(lines) + "\n"


def test_command_line_and_case_file_give_the_api_result(law, tmp_path, capsys):
    material = law.material
    expected = w.solve(w.Case(nodes=21, delta=1.2, material=material), w.Load("pressure", 0.4))
    assert main(["solve", "--nodes", "21", "--delta", "1.2", "--pressure", "0.4", *_material_flags(material),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert material_from_dict(out["case"]["material"]) == material
    assert out["volume"] == pytest.approx(expected.volume, rel=1e-12)
    case_file = tmp_path / "case.toml"
    case_file.write_text("nodes = 21\ndelta = 1.2\npressure = 0.4\n" + _toml_lines(material))
    assert main(["solve", "--case", str(case_file), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert material_from_dict(out["case"]["material"]) == material
    assert out["volume"] == pytest.approx(expected.volume, rel=1e-12)


BAD = [
    (["--material", "rubber"], "material must be one of gent, mooney-rivlin, neo-hookean"),
    (["--material", "gent", "--jm", "0"], "jm must be > 0 (Gent lock, the largest I1 - 3), got 0.0"),
    (["--material", "gent", "--jm", "-3"], "jm must be > 0"),
    (["--material", "gent"], "material gent needs jm"),
    (["--jm", "20"], "jm is a parameter of the gent material, not of mooney-rivlin"),
    (["--material", "mooney-rivlin", "--jm", "20"], "jm is a parameter of the gent material, not of mooney-rivlin"),
    (["--material", "neo-hookean", "--alpha", "0.2"], "alpha is a parameter of the mooney-rivlin material, not of "
                                                      "neo-hookean"),
    (["--material", "gent", "--jm", "2", "--delta", "3"], "delta (axial pre-stretch) must be below the lock stretch"),
    (["--material", "gent", "--jm", "20", "--c2-mpa", "0.1", "--radius-mm", "10", "--length-mm", "80",
      "--thickness-mm", "0.1", "--c1-mpa", "0.2"], "c2_mpa must be 0, got 0.1"),
    (["--material", "ogden", "--ogden-mu", "0.63,0.0012", "--ogden-alpha", "1.3,5.0,-2.0"],
     "Ogden mu and alpha must have the same number of terms, got 2 and 3"),
    (["--material", "ogden", "--ogden-mu", "0.63,abc", "--ogden-alpha", "1.3,5.0"],
     "ogden_mu must be a comma-separated list of numbers, got '0.63,abc' (entry 'abc')"),
    (["--material", "ogden", "--ogden-mu", "0.63,,1", "--ogden-alpha", "1.3,5.0,2"],
     "ogden_mu must be a comma-separated list of numbers, got '0.63,,1' (entry '')"),
    (["--material", "ogden", "--ogden-mu", "-2", "--ogden-alpha", "2"],
     "the Ogden shear modulus sum(mu_k alpha_k)/2 must be positive, got -2"),
    (["--material", "ogden", "--ogden-mu=2,-2", "--ogden-alpha", "2,2"],
     "the Ogden shear modulus sum(mu_k alpha_k)/2 must be positive, got 0"),
    (["--material", "ogden", "--ogden-mu", "2,1", "--ogden-alpha", "2,0"],
     "alpha_2 must be nonzero (Ogden exponents alpha_k), got 0.0"),
    (["--material", "ogden", "--ogden-mu", "2,1", "--ogden-alpha", "2,nan"], "alpha_2 must be finite"),
    (["--material", "ogden", "--ogden-mu", "2"], "material ogden needs alpha (option ogden_alpha)"),
    (["--material", "gent", "--jm", "20", "--ogden-mu", "2"], "ogden_mu is a parameter of the ogden material, "
                                                              "not of gent"),
    (["--ogden-alpha", "2"], "ogden_alpha is a parameter of the ogden material, not of mooney-rivlin"),
]


@pytest.mark.parametrize("argv, message", BAD)
def test_bad_material_input_one_line_exit_2(argv, message, capsys):
    assert main(["solve", "--nodes", "11", "--pressure", "0.1", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("text, message", [
    ('material = "gent"\njm = "stiff"\n', "jm must be a number, got 'stiff'"),
    ('material = "gent"\njm = [20.0]\n', "key 'jm' in case file"),
    ('material = "gent"\njm = [20.0]\n', "must be a single value, got [20.0]"),
    ('material = "ogden"\nogden-mu = [2, "x"]\nogden_alpha = [2]\n',
     "ogden_mu must be a list of numbers, got [2, 'x']"),
])
def test_bad_material_keys_in_a_case_file(text, message, tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text(text + "pressure = 0.1\n")
    assert main(["solve", "--case", str(case)]) == 2
    assert message in capsys.readouterr().err


def test_a_list_key_takes_an_array_or_a_comma_string(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text('material = "ogden"\nogden-mu = "2.0, 0.5"\nogden_alpha = [2, -1]\nnodes = 21\npressure = 0.1\n')
    assert main(["solve", "--case", str(case), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["case"]["material"] == {"name": "ogden", "mu": [2.0, 0.5],
                                                                       "alpha": [2.0, -1.0]}


# ---------------------------------------------------------------------- declarations and dictionaries
def test_a_declaration_is_checked_when_registered():
    from dataclasses import dataclass
    from typing import ClassVar

    from wrinkle_casadi.model.material import Material, Parameter, register

    def law(name: str, *parameters: Parameter, fields: tuple[str, ...] = ()):
        annotations = {field: float for field in fields or [p.name for p in parameters]}
        annotations.update(name=ClassVar[str], parameters=ClassVar[tuple])
        namespace = {"__annotations__": annotations, "name": name, "parameters": parameters}
        return dataclass(frozen=True)(type("Law", (Material,), namespace))

    with pytest.raises(TypeError, match="must be the declared parameters"):
        register(law("law", Parameter("k", "a stiffness"), fields=("c",)))
    with pytest.raises(TypeError, match="'pressure' is reserved"):
        register(law("law", Parameter("pressure", "a pressure")))
    with pytest.raises(TypeError, match="'k_2' is reserved or a flat name of a list"):
        register(law("law", Parameter("k", "stiffnesses", sequence=True), Parameter("k_2", "a stiffness")))
    with pytest.raises(TypeError, match="option 'jm' is taken by the gent material"):
        register(law("law", Parameter("jm", "another lock")))
    with pytest.raises(TypeError, match="material name 'gent' is taken"):
        register(law("gent", Parameter("k", "a stiffness")))
    assert sorted(MATERIALS) == ["gent", "mooney-rivlin", "ogden"]


def test_dictionaries_name_what_is_wrong():
    with pytest.raises(w.InputError, match="material gent has no parameter 'alpha'; its parameters: jm"):
        material_from_dict({"name": "gent", "alpha": 0.1})
    with pytest.raises(w.InputError, match="material neo-hookean takes no parameters, got alpha"):
        material_from_dict({"name": "neo-hookean", "alpha": 0.1})
    with pytest.raises(w.InputError, match="material must be one of gent, mooney-rivlin, neo-hookean, ogden, got 7"):
        material_from_dict({"name": 7})
    assert material_from_dict({"name": "neo-hookean"}) == MooneyRivlin(0.0)
    assert material_from_dict({}) == MooneyRivlin()
    # moduli are divided by C1 in the given unit; other parameters are kept
    assert material_from_dict({"name": "ogden", "mu": [1.0], "alpha": [2.0]}, c1=0.5) == Ogden((2.0,), (2.0,))
    assert material_from_dict({"name": "gent", "jm": 30.0}, c1=0.5) == Gent(30.0)


def test_a_sweep_over_a_material_parameter(tmp_path, capsys):
    spec = tmp_path / "sweep.toml"
    spec.write_text('[base]\nnodes = 21\ndelta = 1.2\nmaterial = "ogden"\nogden_alpha = "2, -2"\npressure = 0.5\n'
                    '[grid]\nogden_mu = ["2, 0.1", "2, 0.2"]\n[run]\nkind = "solve"\n')
    assert main(["sweep", str(spec), "--outdir", str(tmp_path / "out"), "--workers", "1"]) == 0
    assert "2 computed" in capsys.readouterr().out
    results = [w.Result.load(str(p)) for p in sorted((tmp_path / "out" / "cases").glob("*.npz"))]
    assert [r.case["material"]["mu"] for r in results] == [[2.0, 0.1], [2.0, 0.2]]
    expected = w.solve(w.Case(nodes=21, delta=1.2, material=Ogden((2.0, 0.2), (2.0, -2.0))), w.Load("pressure", 0.5))
    assert results[1].volume == pytest.approx(expected.volume, rel=1e-12)
