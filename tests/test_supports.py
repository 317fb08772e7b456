"""Supports of the top disk declared once: Case fields, case-file keys, flags, checks and the start state."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.case import SUPPORT_OPTIONS
from wrinkle_casadi.cli import build_parser, main
from wrinkle_casadi.config import CASE_KEYS, build_case, read_case_file
from wrinkle_casadi.membrane import top_force
from wrinkle_casadi.model import supports
from wrinkle_casadi.model.supports import SUPPORTS, Option, Support, register

# the fields of a case dictionary whose only support option is axial_force, as saved result files hold it
SAVED_CASE_KEYS = ("aspect", "thickness", "material", "energy", "switching", "smooth_width", "delta", "prestretch",
                 "end", "axial_force", "fluid_density", "nodes")


def test_every_option_is_a_case_field_a_case_file_key_and_a_flag(capsys):
    fields = {f.name for f in dataclasses.fields(w.Case)}
    assert set(SUPPORT_OPTIONS) == {o.key for s in SUPPORTS.values() for o in s.options} and "axial_force" in fields
    with pytest.raises(SystemExit):
        main(["solve", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "--end {" + ",".join(SUPPORTS) + "}" in help_text
    for key, (owner, option) in SUPPORT_OPTIONS.items():
        assert key in fields and key in CASE_KEYS
        flag = "--" + key.replace("_", "-")
        assert f"{flag} {key.upper()} with --end {owner}: {option.meaning}" in help_text
        args = build_parser().parse_args(["solve", "--end", owner, flag, "2"])
        assert getattr(args, key) == 2.0 and args.end == owner


def test_the_dead_force_keeps_its_spellings(tmp_path, capsys):
    case = w.Case(nodes=21, delta=1.2, end="axial-force", axial_force=3.0)
    assert case.axial_force == 3.0 and case.to_dict()["axial_force"] == 3.0
    for line in ("axial_force = 3.0", "axial-force = 3"):
        path = tmp_path / "case.toml"
        path.write_text(f'nodes = 21\ndelta = 1.2\nend = "axial-force"\n{line}\n')
        assert build_case(read_case_file(str(path)))[0] == case
    assert main(["solve", "--nodes", "21", "--delta", "1.2", "--end", "axial-force", "--axial-force", "3",
                 "--pressure", "0.2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert w.case_from_dict(out["case"]) == case
    assert out["axial_force"] == 3.0


def test_a_case_dictionary_without_the_other_options_and_a_saved_result_load(tmp_path):
    case = w.Case(nodes=21, delta=1.2, end="axial-force", axial_force=0.5)
    saved = {key: value for key, value in case.to_dict().items() if key in SAVED_CASE_KEYS}
    assert set(saved) == set(SAVED_CASE_KEYS)
    assert w.case_from_dict(json.loads(json.dumps(saved))) == case
    result = w.Membrane(w.Case(nodes=21, delta=1.2, end="axial-force")).solve(w.Load("pressure", 0.2))
    loaded = w.Result.load(result.save(str(tmp_path / "r.npz")))
    assert w.case_from_dict(loaded.case).end == "axial-force" and loaded.axial_force == result.axial_force


@pytest.mark.parametrize("argv, file_line", [
    (["--axial-force", "3", "--end", "fixed"], None),
    (["--axial-force", "3"], None),
    ([], "axial_force = 3"),
    (["--end", "fixed"], 'end = "axial-force"\naxial_force = 3'),  # the flag replaces the file's end
])
def test_an_option_of_another_support_is_one_line_exit_2(argv, file_line, tmp_path, capsys):
    if file_line is not None:
        path = tmp_path / "case.toml"
        path.write_text(file_line + "\n")
        argv = [*argv, "--case", str(path)]
    assert main(["solve", "--nodes", "11", "--pressure", "0.1", *argv]) == 2
    err = capsys.readouterr().err
    assert err == ("wrinkle-casadi: error: axial_force = 3 is an option of end axial-force, not of end fixed; "
                   "set end to axial-force or leave axial_force out\n")


@pytest.mark.parametrize("value, message", [
    ("nan", "axial_force must be finite, got nan"),
    ("abc", "argument --axial-force: invalid float value: 'abc'"),
])
def test_a_bad_option_value_is_one_line_exit_2(value, message, capsys):
    assert main(["solve", "--nodes", "11", "--pressure", "0.1", "--end", "axial-force", "--axial-force", value]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_case_file_option_must_be_a_number(tmp_path, capsys):
    path = tmp_path / "case.toml"
    path.write_text('end = "axial-force"\naxial_force = "strong"\npressure = 0.1\n')
    assert main(["solve", "--case", str(path)]) == 2
    assert capsys.readouterr().err == "wrinkle-casadi: error: axial_force must be a number, got 'strong'\n"


def test_register_checks_the_declaration(monkeypatch):
    monkeypatch.setattr(supports, "SUPPORTS", dict(SUPPORTS))

    def declare(support_name: str, *declared: Option) -> type:
        @dataclass(frozen=True)
        class Declared(Support):
            name: ClassVar[str] = support_name
            description: ClassVar[str] = "test"
            options: ClassVar[tuple[Option, ...]] = declared

            def energy(self, z, scalars):
                return 0

        return Declared

    with pytest.raises(TypeError, match="support name 'fixed' is taken"):
        register(declare("fixed"))
    with pytest.raises(TypeError, match="option 'axial_force' is taken by the axial-force support"):
        register(declare("other", Option("axial_force", "other_force", "a force")))
    with pytest.raises(TypeError, match="option 'force' is taken by the axial-force support"):
        register(declare("other", Option("other_force", "force", "a force")))
    with pytest.raises(TypeError, match="option 'twice' is taken by the other support"):
        register(declare("other", Option("twice", "twice", "a value"), Option("twice", "twice", "again")))
    with pytest.raises(TypeError, match="default 'volume' of 'stiff' must be one of prestretch_force, top_position"):
        register(declare("other", Option("stiff", "stiff", "a value", default="volume")))
    register(declare("other", Option("stiff", "stiff", "a value", minimum=0.0)))
    assert supports.SUPPORTS["other"].parameters == ("stiff",) == supports.SUPPORTS["other"].loads


@dataclass(frozen=True)
class HeldBelow(Support):
    """A test support: ``z_N`` free on a spring of stiffness 3 at rest at ``z = 9``, below ``delta L = 9.6``."""

    name: ClassVar[str] = "held-below"
    description: ClassVar[str] = "test"

    @property
    def parameters(self):
        return ("held_rest",)

    def defaults(self, case, prestretch_force, top_position):
        return {"held_rest": 9.0}

    def energy(self, z, scalars):
        return 1.5 * (z - scalars["held_rest"]) ** 2

    def applied_force(self, z, values):
        return -3.0 * (z - values["held_rest"])

    def start_values(self, values, prestretch_force, top_position):
        return {"held_rest": top_position + prestretch_force / 3.0}  # pushes the disk up by the pre-stretch force


def test_a_support_with_start_values_starts_from_its_zero_load_equilibrium(monkeypatch):
    """The start state is the support's, found by the membrane: no code names the support."""
    monkeypatch.setitem(SUPPORTS, "held-below", HeldBelow())
    case = w.Case(nodes=21, aspect=8.0, delta=1.2, end="held-below")
    membrane = w.Membrane(case)
    start = membrane.start("pressure")
    residual = membrane.problem.residual_function("pressure")(start, membrane.parameters())
    assert np.max(np.abs(np.asarray(residual))) < 1e-10
    top = membrane.prestretch.top_position
    assert 8.0 < top < 9.0  # pulled down by the membrane, held above its length 8 by the support
    # the membrane's axial force on the disk balances the support's, and Vpre is the start's volume
    assert top_force(membrane.problem, membrane.prestretch.nodes, membrane.parameters()) == pytest.approx(
        membrane.axial_force, rel=1e-9)
    assert membrane.axial_force == pytest.approx(-3.0 * (top - 9.0), rel=1e-12)
    result = membrane.solve(w.Load("volume-ratio", 1.0))
    assert result.pressure == pytest.approx(0.0, abs=1e-9) and result.top_position == pytest.approx(top, rel=1e-9)
