"""Compiled by default on the command line: the compiler check, the fallback and the flags."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.cli import main
from wrinkle_casadi.discretisation import compiled as compiled_module

CASE = w.Case(nodes=21, aspect=4, delta=1.2)


@pytest.fixture
def fresh_warnings(monkeypatch):
    monkeypatch.setattr(compiled_module, "_warned", set())


def test_the_default_compiles_when_a_compiler_exists(monkeypatch):
    monkeypatch.delenv(compiled_module.COMPILE_VARIABLE, raising=False)
    assert compiled_module.default_compiled() == (True, None)
    assert w.Membrane(CASE, compiled=None).problem.compiled
    assert not w.Membrane(CASE).problem.compiled  # the Python default: interpreted


@pytest.mark.parametrize("value", ["0", "off", "No"])
def test_the_environment_variable_turns_compilation_off(monkeypatch, value):
    monkeypatch.setenv(compiled_module.COMPILE_VARIABLE, value)
    assert compiled_module.default_compiled() == (False, f"${compiled_module.COMPILE_VARIABLE}={value.lower()}")
    assert not w.Membrane(CASE, compiled=None).problem.compiled


def test_without_a_compiler_the_default_runs_interpreted_after_one_warning(monkeypatch, caplog, fresh_warnings):
    def missing() -> str:
        raise compiled_module.CompilerError("no C compiler found (tried $CC, gcc, cc)")

    monkeypatch.setattr(compiled_module, "compiler", missing)
    monkeypatch.delenv(compiled_module.COMPILE_VARIABLE, raising=False)
    with caplog.at_level(logging.WARNING):
        first = w.Membrane(CASE, compiled=None)
        w.Membrane(CASE, compiled=None)
    assert not first.problem.compiled
    lines = [r.getMessage() for r in caplog.records if "interpreted kernels" in r.getMessage()]
    assert lines == ["interpreted kernels (slower): no C compiler found (tried $CC, gcc, cc)"]
    with pytest.raises(compiled_module.CompilerError, match="no C compiler"):
        w.Membrane(CASE, compiled=True).solve(w.Load("pressure", 0.2), modes=0)


def test_a_failed_build_falls_back_to_the_interpreted_kernels(monkeypatch, caplog, tmp_path, fresh_warnings):
    def broken(source: str, library: str) -> None:
        raise compiled_module.CompilerError("gcc failed on wrinkle.c: ['error: out of memory']")

    monkeypatch.setattr(compiled_module, "build", broken)
    monkeypatch.setenv("WRINKLE_CASADI_CACHE", str(tmp_path))  # nothing cached: every library is built
    monkeypatch.delenv(compiled_module.COMPILE_VARIABLE, raising=False)
    load = w.Load("pressure", 0.3)
    reference = w.Membrane(CASE, compiled=False).solve(load)
    with caplog.at_level(logging.WARNING):
        result = w.Membrane(CASE, compiled=None).solve(load)
        branch = w.follow(w.Membrane(CASE, compiled=None), "pressure", to=0.3)
    assert np.max(np.abs(result.nodes["r"] - reference.nodes["r"])) < 1e-12
    assert result.stability.critical_wave_number == reference.stability.critical_wave_number
    assert branch.termination == "reached target"
    assert any("gcc failed" in r.getMessage() for r in caplog.records)
    with pytest.raises(compiled_module.CompilerError, match="gcc failed"):
        w.Membrane(CASE, compiled=True).solve(load, modes=0)


def test_the_command_line_compiles_by_default_and_no_compile_gives_the_same_answer(capsys):
    argv = ["path", "--aspect", "4", "--delta", "1.2", "--nodes", "21", "--to", "0.5", "--json"]
    assert main(argv) == 0
    default = json.loads(capsys.readouterr().out)
    assert main([*argv, "--no-compile"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert default["timing"]["compiled"] is True and plain["timing"]["compiled"] is False
    assert len(default["points"]) == len(plain["points"])
    for ours, theirs in zip(default["points"], plain["points"]):
        assert ours["volume_ratio"] == pytest.approx(theirs["volume_ratio"], rel=1e-10)
        assert ours["negative_eigenvalues"] == theirs["negative_eigenvalues"]


def test_compiled_and_no_compile_exclude_each_other(capsys):
    assert main(["solve", "--pressure", "0.2", "--compiled", "--no-compile"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--no-compile" in err[0] and "not allowed with" in err[0]


def test_the_vectorised_build_gives_the_results_of_a_plain_o2_build_to_the_bit(monkeypatch, tmp_path):
    """COMPILE_FLAGS (-O3, with AVX2 where the processor has it) against -O2: the same path, the
    same wave-number verdicts and the same mode coefficients, bit for bit."""
    case = w.Case(nodes=61, thickness=w.LinearThickness(0.5), delta=1.5)
    runs = []
    for flags in (compiled_module.COMPILE_FLAGS, ("-O2", "-shared", "-fPIC")):
        monkeypatch.setattr(compiled_module, "COMPILE_FLAGS", flags)
        monkeypatch.setenv("WRINKLE_CASADI_CACHE", str(tmp_path / "-".join(flags)))
        membrane = w.Membrane(case, compiled=True)
        branch = w.follow(membrane, "volume", to=3.0 * membrane.prestretch_volume, modes=16)
        result = membrane.solve(w.Load("volume-ratio", 1.5), modes=16)
        nodes = np.empty(2 * result.nodes["r"].size)
        nodes[0::2], nodes[1::2] = result.nodes["r"], result.nodes["z"]
        parameters = membrane.load_parameters(w.Load("volume-ratio", 1.5))
        parameters[membrane.problem.parameter_layout["pressure"]] = result.pressure
        runs.append((branch.arrays["load"], branch.arrays["pressure"], branch.arrays["critical_wave_number"],
                     np.asarray(membrane.modes.coefficients(nodes, parameters)),
                     (result.stability["unstable_wave_numbers"], result.stability["lowest_eigenvalues"])))
        assert len(list((tmp_path / "-".join(flags)).glob("*.so"))) >= 1  # each build in its own cache
    (load, pressure, critical, coefficients, unstable), plain = runs
    assert np.array_equal(load, plain[0]) and np.array_equal(pressure, plain[1])
    assert np.array_equal(critical, plain[2]) and critical.max() > 0  # some points unstable to some n
    assert np.array_equal(coefficients, plain[3]) and unstable == plain[4]
