"""Generated C code: manifest, size, compiled functions against in-memory ones, the C check program."""

from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.cli import main
from wrinkle_casadi.codegen import export
from wrinkle_casadi.model.controls import CONTROL_NAMES as CONTROLS
from wrinkle_casadi.discretisation.compiled import CompilerError, compiler

HAVE_CC = any(shutil.which(c) for c in ("gcc", "cc"))
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler")


@pytest.fixture(scope="module")
def membrane():
    return w.Membrane(w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2,
                             end="axial-force"))


@pytest.mark.parametrize("control", CONTROLS)
def test_manifest_schema(membrane, control, tmp_path):
    manifest = export(membrane, control, str(tmp_path))
    on_disk = json.loads((tmp_path / "manifest.json").read_text())
    assert on_disk == json.loads(json.dumps(manifest))
    assert {"format", "control", "case", "versions", "files", "build", "functions", "unknowns", "parameter_layout",
            "reference", "c_bytes"} <= set(manifest)
    names = [f["name"] for f in manifest["functions"]]
    tag = control.replace("-", "_")
    assert names == [f"residual_{tag}", f"band_{tag}", f"energy_{tag}"]
    extra = 1 if control in ("volume", "fluid-volume") else 0
    n = membrane.problem.size + extra
    assert len(manifest["unknowns"]) == n and manifest["unknowns"][0] == "r_1" and manifest["unknowns"][1] == "z_1"
    if extra:
        assert manifest["unknowns"][-1] == ("p" if control == "volume" else "zw")
    residual = manifest["functions"][0]
    assert residual["inputs"][0]["rows"] == n and residual["outputs"][0]["rows"] == n
    band = manifest["functions"][1]["outputs"][0]
    assert (band["rows"], band["columns"]) == (7, membrane.problem.size)
    layout = manifest["parameter_layout"]
    covered = sorted(i for a, b in layout.values() for i in range(a, b))
    assert covered == list(range(membrane.problem.parameter_size))
    reference = manifest["reference"]
    y, params = np.array(reference["y"]), np.array(reference["parameters"])
    ours = np.asarray(membrane.problem.residual_function(control)(y, params)).ravel()
    assert reference["residual_norm_inf"] == pytest.approx(np.max(np.abs(ours)), rel=1e-15)
    assert reference["residual_norm_inf"] > 1e-6  # the reference input is not an equilibrium
    for name in ("wrinkle.c", "wrinkle.h", "main.c", "reference.h"):
        assert (tmp_path / name).stat().st_size > 0


def test_generated_code_stays_small(tmp_path):
    manifest = export(w.Membrane(w.Case(nodes=1601, delta=1.2)), "volume", str(tmp_path))
    assert manifest["c_bytes"] < 100_000
    small = export(w.Membrane(w.Case(nodes=101, delta=1.2)), "volume", str(tmp_path / "small"))
    assert abs(manifest["c_bytes"] - small["c_bytes"]) < 2_000  # the size does not grow with the mesh


@needs_cc
@pytest.mark.parametrize("control", ["pressure", "fluid-volume"])
def test_compiled_functions_equal_in_memory_and_check_program_prints_the_norm(membrane, control, tmp_path):
    manifest = export(membrane, control, str(tmp_path), compile=True, samples=4, seed=3)
    assert manifest["compiled_check"]["max_relative_difference"] <= 1e-12
    assert manifest["check_program_output"] == pytest.approx(manifest["reference"]["residual_norm_inf"], rel=1e-12)
    # the build line of the manifest, run by hand
    subprocess.run(manifest["build"].split(), cwd=tmp_path, check=True, capture_output=True)
    printed = subprocess.run([str(tmp_path / "check")], capture_output=True, text=True, check=True).stdout
    assert float(printed) == pytest.approx(manifest["reference"]["residual_norm_inf"], rel=1e-12)


@needs_cc
def test_the_exported_library_is_built_for_any_processor(membrane, tmp_path, monkeypatch):
    """The user's libwrinkle.so takes the portable flags, never the host's vector extensions."""
    from wrinkle_casadi import codegen
    from wrinkle_casadi.discretisation import compiled as compiled_module

    calls = []
    monkeypatch.setattr(codegen, "build", lambda source, library, flags=None: calls.append(flags) or
                        compiled_module.build(source, library, flags))
    export(membrane, "pressure", str(tmp_path), compile=True, samples=1)
    assert calls == [compiled_module.PORTABLE_FLAGS] and not any(f.startswith("-m") for f in calls[0])


@needs_cc
def test_compiled_solving_equals_interpreted(tmp_path, monkeypatch):
    monkeypatch.setenv("WRINKLE_CASADI_CACHE", str(tmp_path / "cache"))
    from wrinkle_casadi.path import follow

    case = w.Case(nodes=41, aspect=12, delta=1.2, thickness=w.LinearThickness(0.75))
    plain, fast = w.Membrane(case), w.Membrane(case, compiled=True)
    a, b = plain.solve(w.Load("volume-ratio", 1.8)), fast.solve(w.Load("volume-ratio", 1.8))
    assert abs(a.pressure - b.pressure) < 1e-12 and np.max(np.abs(a.nodes["r"] - b.nodes["r"])) < 1e-12
    pa, pb = follow(plain, "pressure", max_volume_ratio=3.0), follow(fast, "pressure", max_volume_ratio=3.0)
    assert len(pa) == len(pb) and np.max(np.abs(pa.pressure - pb.pressure)) < 1e-10
    libraries = list((tmp_path / "cache").glob("*.so"))
    assert libraries and not list((tmp_path / "cache").glob("*.tmp"))
    again = w.Membrane(case, compiled=True)  # the cached library is reused, not rebuilt
    again.solve(w.Load("volume-ratio", 1.8))
    assert sorted((tmp_path / "cache").glob("*.so")) == sorted(libraries)


def test_no_compiler_is_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(CompilerError, match="no C compiler found"):
        compiler()
    membrane = w.Membrane(w.Case(nodes=11), compiled=True)
    with pytest.raises(CompilerError, match="install gcc"):
        membrane.solve(w.Load("pressure", 0.1))


def test_cli_codegen(tmp_path, capsys):
    assert main(["codegen", "--nodes", "21", "--delta", "1.2", "--control", "volume", "--out", str(tmp_path),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["functions"] == ["residual_volume", "band_volume", "energy_volume"] and out["c_bytes"] < 100_000
    assert main(["codegen", "--nodes", "21", "--control", "fluid-level", "--out", str(tmp_path)]) == 2
    assert "fluid_density" in capsys.readouterr().err
    assert main(["codegen", "--nodes", "21", "--pressure", "1", "--out", str(tmp_path)]) == 2
    assert "codegen takes --control" in capsys.readouterr().err
