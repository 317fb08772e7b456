"""Continuation in a case parameter at a fixed load, checked against independent solves."""

from __future__ import annotations

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.parametric import follow_parameter


def independent(delta=1.2, m=0.5, alpha=0.1, load=w.Load("pressure", 0.5), nodes=41, **kw):
    case = w.Case(nodes=nodes, delta=delta, thickness=w.LinearThickness(m), material=w.MooneyRivlin(alpha), **kw)
    return w.Membrane(case).solve(load)


@pytest.mark.parametrize("parameter, to", [("delta", 1.8), ("M", 1.4), ("alpha", 0.4)])
def test_parameter_path_matches_independent_solves(parameter, to):
    membrane = w.Membrane(w.Case(nodes=41, delta=1.2, thickness=w.LinearThickness(0.5)))
    branch = follow_parameter(membrane, parameter, w.Load("pressure", 0.5), to=to)
    assert branch.termination == "reached target" and branch.arrays["load"][-1] == pytest.approx(to, abs=1e-12)
    for k in (len(branch) // 3, len(branch) - 1):
        value = float(branch.arrays["load"][k])
        kwargs = {"delta": 1.2, "m": 0.5, "alpha": 0.1}
        kwargs[{"delta": "delta", "M": "m", "alpha": "alpha"}[parameter]] = value
        result = independent(**kwargs)
        assert np.max(np.abs(result.nodes["r"] - branch.r[k])) < 1e-9
        assert result.volume_ratio == pytest.approx(branch.volume_ratio[k], abs=1e-9)


def test_fixed_volume_ratio_follows_the_prestretch_volume():
    membrane = w.Membrane(w.Case(nodes=31, delta=1.2, thickness=w.LinearThickness(0.75)))
    branch = follow_parameter(membrane, "delta", w.Load("volume-ratio", 1.4), to=1.6)
    assert np.allclose(branch.volume_ratio, 1.4, atol=1e-9)
    result = w.Membrane(w.Case(nodes=31, delta=1.6, thickness=w.LinearThickness(0.75))).solve(w.Load("volume-ratio", 1.4))
    assert result.pressure == pytest.approx(branch.pressure[-1], abs=1e-9)


def test_fold_in_the_prestretch_at_a_fixed_pressure(measured):
    """At p = 1.6 a long tube has equilibria only up to a pre-stretch where the branch folds back."""
    membrane = w.Membrane(w.Case(nodes=41, aspect=20, delta=1.0))
    branch = follow_parameter(membrane, "delta", w.Load("pressure", 1.6), to=3.0)
    [fold] = branch.limit_points
    assert fold["kind"] == "maximum" and 1.2 < fold["delta"] < 1.6
    measured("parametric.fold.delta", fold["delta"])
    beyond = w.Membrane(w.Case(nodes=41, aspect=20, delta=fold["delta"] + 0.02))
    with pytest.raises(w.ConvergenceError):
        beyond.solve(w.Load("pressure", 1.6))
    below = w.Membrane(w.Case(nodes=41, aspect=20, delta=fold["delta"] - 0.02)).solve(w.Load("pressure", 1.6))
    assert below.converged


@pytest.mark.parametrize("kwargs, message", [
    ({"prestretch": "standard"}, "prestretch 'relaxed'"),
])
def test_unsupported_cases(kwargs, message):
    membrane = w.Membrane(w.Case(nodes=21, delta=1.2, **kwargs))
    with pytest.raises(w.InputError, match=message):
        follow_parameter(membrane, "delta", w.Load("pressure", 0.2))


def test_bad_parameter_and_target():
    membrane = w.Membrane(w.Case(nodes=21, delta=1.2))
    with pytest.raises(w.InputError, match="case parameter must be one of delta, M, alpha"):
        follow_parameter(membrane, "aspect", w.Load("pressure", 0.2))
    with pytest.raises(w.InputError, match="must lie in"):
        follow_parameter(membrane, "M", w.Load("pressure", 0.2), to=2.5)
    for end in (0.0, 2.0):  # the open ends of the thickness law are no thickness
        with pytest.raises(w.InputError, match=r"--to for M must lie in \(0, 2\) so that the thickness stays "
                                               rf"positive, got {end:g}"):
            follow_parameter(membrane, "M", w.Load("pressure", 0.2), to=end)
    with pytest.raises(w.InputError, match=r"--to for delta must lie in \[1, inf\], got 0.5"):
        follow_parameter(membrane, "delta", w.Load("pressure", 0.2), to=0.5)
    with pytest.raises(w.InputError, match="must differ"):
        follow_parameter(membrane, "delta", w.Load("pressure", 0.2), to=1.2)


def test_cli_parameter_path(capsys, tmp_path):
    import json

    from wrinkle_casadi.cli import main

    png = tmp_path / "m.png"
    assert main(["path", "--nodes", "21", "--control", "M", "--pressure", "0.3", "--delta", "1.2", "--to", "0.6",
                 "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["termination"] == "reached target" and out["fixed_load"] == {"kind": "pressure", "value": 0.3}
    assert out["points"][-1]["load"] == pytest.approx(0.6) and png.stat().st_size > 10_000
    assert main(["path", "--nodes", "21", "--control", "delta"]) == 2
    assert "no load given" in capsys.readouterr().err


def test_target_at_the_end_of_the_range_is_reached():
    membrane = w.Membrane(w.Case(nodes=31, delta=1.2))
    branch = follow_parameter(membrane, "delta", w.Load("pressure", 0.5), to=1.0)
    assert branch.termination == "reached target" and branch.loads[-1] == pytest.approx(1.0, abs=1e-12)


def test_parameter_path_on_a_compiled_membrane(tmp_path, monkeypatch):
    import shutil

    if not shutil.which("gcc"):
        pytest.skip("no C compiler")
    monkeypatch.setenv("WRINKLE_CASADI_CACHE", str(tmp_path))
    plain = follow_parameter(w.Membrane(w.Case(nodes=21, delta=1.2)), "delta", w.Load("pressure", 0.5), to=1.4)
    fast = follow_parameter(w.Membrane(w.Case(nodes=21, delta=1.2), compiled=True), "delta",
                            w.Load("pressure", 0.5), to=1.4)
    assert np.max(np.abs(plain.volume_ratio - fast.volume_ratio)) < 1e-10
