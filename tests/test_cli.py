"""The command line driven as a user would: real runs, JSON output, case files, bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.cli import main

JSON_KEYS = {"converged", "pressure", "volume", "volume_ratio", "prestretch_volume", "fluid_level",
             "fluid_volume_ratio", "energy", "residual_norm", "end_radii", "top_position", "max_radius",
             "wrinkled", "stability", "case", "timing"}


def run_json(capsys, *argv):
    assert main(["solve", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_solve_json_has_the_documented_keys(capsys):
    out = run_json(capsys, "--M", "0.5", "--delta", "1.5", "--fluid-density", "0.2", "--fluid-level", "6",
                   "--nodes", "41")
    assert JSON_KEYS <= set(out)
    assert out["converged"] is True
    assert out["residual_norm"] < 1e-9
    assert out["fluid_level"] == 6.0
    assert out["case"]["thickness"] == {"kind": "linear", "M": 0.5}
    assert out["wrinkled"] and out["wrinkled"][0]["kind"] == "hoop" and out["wrinkled"][0]["end"] == 1.0
    assert set(out["stability"]) >= {"negative_eigenvalues", "stable", "control"}
    assert "nodes" not in out


def test_cli_agrees_with_the_api(capsys):
    out = run_json(capsys, "--delta", "1.2", "--pressure", "0.4", "--nodes", "31", "--alpha", "0.2", "--aspect", "6")
    result = w.solve(w.Case(aspect=6, delta=1.2, nodes=31, material=w.MooneyRivlin(0.2)), w.Load("pressure", 0.4))
    assert out["volume"] == pytest.approx(result.volume, rel=1e-12)
    assert out["case"]["material"]["alpha"] == 0.2


def test_profile_adds_fields(capsys):
    out = run_json(capsys, "--delta", "1.2", "--pressure", "0.2", "--nodes", "21", "--profile")
    assert len(out["nodes"]["r"]) == 21 and len(out["elements"]["lambda1"]) == 20


def test_ipopt_from_the_cli(capsys):
    a = run_json(capsys, "--delta", "1.2", "--volume-ratio", "1.3", "--nodes", "21")
    b = run_json(capsys, "--delta", "1.2", "--volume-ratio", "1.3", "--nodes", "21", "--solver", "ipopt")
    assert abs(a["pressure"] - b["pressure"]) < 1e-9


def test_case_file_and_flags_override(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text('aspect = 6\ndelta = 1.2\nM = 0.75\nnodes = 21\nfluid-density = 0.3\nfluid_level = 4.0\n')
    out = run_json(capsys, "--case", str(case))
    assert out["case"]["aspect"] == 6 and out["fluid_level"] == 4.0
    out = run_json(capsys, "--case", str(case), "--M", "1.25", "--fluid-volume-ratio", "0.5")
    assert out["case"]["thickness"]["M"] == 1.25
    assert out["fluid_volume_ratio"] == pytest.approx(0.5, rel=1e-9)


def test_thickness_file_rescaled_with_a_note(tmp_path, capsys):
    table = tmp_path / "h.csv"
    table.write_text("Z/L, h\n0, 1.0\n0.5, 2.0\n1.0, 3.0\n")
    assert main(["solve", "--thickness-file", str(table), "--delta", "1.2", "--pressure", "0.2", "--nodes", "21",
                 "--json"]) == 0
    captured = capsys.readouterr()
    assert "thickness table rescaled by 0.5 to mean 1" in captured.err
    assert json.loads(captured.out)["case"]["thickness"]["values"] == [0.5, 1.0, 1.5]


def test_out_and_plot_files(tmp_path, capsys):
    npz, png = tmp_path / "r.npz", tmp_path / "r.png"
    assert main(["solve", "--delta", "1.2", "--pressure", "0.2", "--nodes", "21", "--out", str(npz),
                 "--plot", str(png)]) == 0
    assert "converged" in capsys.readouterr().out
    result = w.Result.load(str(npz))
    assert result.pressure == 0.2 and png.stat().st_size > 10_000
    assert main(["solve", "--delta", "1.2", "--pressure", "0.2", "--nodes", "21", "--out", str(npz)]) == 2
    assert "exists" in capsys.readouterr().err
    assert main(["solve", "--delta", "1.2", "--pressure", "0.3", "--nodes", "21", "--out", str(npz), "--force"]) == 0
    assert w.Result.load(str(npz)).pressure == 0.3


BAD = [
    (["--M", "2.5", "--pressure", "1"], "M must lie in (0, 2)"),
    (["--M", "0", "--pressure", "1"], "got 0.0"),
    (["--delta", "0.9", "--pressure", "1"], "delta (axial pre-stretch) must be >= 1, got 0.9"),
    (["--alpha", "-1", "--pressure", "1"], "alpha must be >= 0"),
    (["--nodes", "4", "--pressure", "1"], "nodes must be an integer from 5 to 100001"),
    (["--nodes", "2.5", "--pressure", "1"], "nodes must be an integer from 5 to 100001"),
    (["--nodes", "41.5", "--pressure", "1"], "nodes must be an integer from 5 to 100001"),
    (["--aspect", "-1", "--pressure", "1"], "aspect L must be positive"),
    (["--aspect", "nan", "--pressure", "1"], "aspect must be finite"),
    (["--pressure", "inf"], "pressure must be finite"),
    ([], "no load given"),
    (["--pressure", "1", "--volume-ratio", "2"], "two loads given"),
    (["--fluid-level", "2"], "needs a positive fluid_density"),
    (["--fluid-level", "2", "--fluid-density", "-1"], "fluid_density must be positive"),
    (["--fluid-level", "-2", "--fluid-density", "1"], "fluid-level must be >= 0"),
    (["--volume-ratio", "0"], "volume-ratio must be positive"),
    (["--smooth-width", "-1", "--pressure", "1"], "smooth_width must be positive"),
    (["--smooth-width", "0.05", "--pressure", "1"], "smooth_width = 0.05 sets the width of the smooth switch, but "
                                                    "switch is exact: give switch smooth (--switch smooth) or leave "
                                                    "smooth_width out"),
    (["--energy", "soft", "--pressure", "1"], "invalid choice: 'soft'"),
    (["--case", "missing.toml"], "does not exist"),
    (["--M", "0.5", "--thickness-file", "x.csv", "--pressure", "1"], "not both"),
    (["--pressure", "0.3", "--pressure", "0.4"], "--pressure is given twice; give it once"),
    (["--nodes=41", "--pressure", "0.3", "--nodes", "61"], "--nodes is given twice; give it once"),
    (["--nodes", "41", "--nod", "61", "--pressure", "0.3"], "unrecognized arguments: --nod 61"),  # no prefixes
]


@pytest.mark.parametrize("argv, message", BAD)
def test_bad_input_one_line_exit_2(argv, message, capsys):
    assert main(["solve", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_bad_case_files(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("aspekt = 8\npressure = 1\n")
    assert main(["solve", "--case", str(bad)]) == 2
    assert "unknown key 'aspekt' in case file" in (err := capsys.readouterr().err)
    assert "did you mean 'aspect'" in err
    bad.write_text("aspect = [\n")
    assert main(["solve", "--case", str(bad)]) == 2
    assert "not valid TOML" in capsys.readouterr().err
    bad.write_text('aspect = "long"\npressure = 1\n')
    assert main(["solve", "--case", str(bad)]) == 2
    assert "aspect must be a number, got 'long'" in capsys.readouterr().err
    bad.write_text('nodes = "21"\npressure = 1\n')  # quoted: TOML text, which looks like the number
    assert main(["solve", "--case", str(bad)]) == 2
    assert ("nodes must be an integer from 5 to 100001 (4 to 100000 elements), got '21' (text, not a number: "
            "write it without quotes)") in capsys.readouterr().err
    bad.write_text('aspect = "8"\npressure = 1\n')
    assert main(["solve", "--case", str(bad)]) == 2
    assert "aspect must be a number, got '8' (text, not a number: write it without quotes)" in capsys.readouterr().err


def test_no_equilibrium_above_the_limit_pressure(capsys):
    assert main(["solve", "--delta", "1.2", "--pressure", "5", "--nodes", "21"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("wrinkle-casadi: no equilibrium at pressure = 5 (if it lies above the limit pressure, "
                          "volume control follows the path past it): load stepping stalled at ")
    assert err.count("no equilibrium") == 1 and err.count("\n") == 1


def test_a_load_that_fails_from_the_start_gets_no_limit_pressure_hint(capsys):
    # a dead force pushing the top down by 100: no tense state even at the first load step
    assert main(["solve", "--nodes", "21", "--end", "axial-force", "--axial-force", "-100", "--pressure", "0.3"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("wrinkle-casadi: no equilibrium at pressure = 0.3: load stepping stalled at 0 of the way")
    assert "limit pressure" not in err and err.count("\n") == 1


def test_console_script_runs_as_installed(tmp_path):
    """The real executable: exit status 2 and a one-line message, and a good run."""
    exe = os.path.join(os.path.dirname(sys.executable), "wrinkle-casadi")
    command = [exe] if os.path.exists(exe) else [sys.executable, "-m", "wrinkle_casadi.cli"]
    bad = subprocess.run([*command, "solve", "--delta", "0.5", "--pressure", "1"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.strip().count("\n") == 0 and "delta" in bad.stderr
    good = subprocess.run([*command, "solve", "--delta", "1.2", "--pressure", "0.2", "--nodes", "21", "--json"],
                          capture_output=True, text=True, cwd=tmp_path)
    assert good.returncode == 0, good.stderr
    assert np.isclose(json.loads(good.stdout)["pressure"], 0.2)
    debug = subprocess.run([*command, "solve", "--delta", "0.5", "--pressure", "1", "--debug"],
                           capture_output=True, text=True)
    assert debug.returncode != 0 and "Traceback" in debug.stderr


def test_dimensional_input_and_output(capsys):
    out = run_json(capsys, "--radius-mm", "10", "--length-mm", "80", "--thickness-mm", "0.1", "--c1-mpa", "0.05",
                   "--c2-mpa", "0.005", "--density-kg-m3", "1000", "--M", "0.5", "--delta", "1.5",
                   "--fluid-level", "6", "--nodes", "41")
    assert out["case"]["aspect"] == 8.0 and out["case"]["material"]["alpha"] == pytest.approx(0.1)
    assert out["case"]["fluid_density"] == pytest.approx(1000 * 9.81 * 0.01**2 / (5e4 * 1e-4))
    dim = out["dimensional"]
    assert dim["fluid_level_mm"] == pytest.approx(60.0)
    assert dim["bottom_pressure_kpa"] == pytest.approx(1000 * 9.81 * 0.06 / 1e3)  # rho g h, water 60 mm deep
    assert dim["volume_ml"] == pytest.approx(out["volume"] * 1.0)  # A0^3 = 1 ml


@pytest.mark.parametrize("argv, message", [
    (["--radius-mm", "10", "--pressure", "1"], "missing: length_mm, thickness_mm, c1_mpa"),
    (["--radius-mm", "10", "--length-mm", "80", "--thickness-mm", "0.1", "--c1-mpa", "0.05", "--alpha", "0.2",
      "--pressure", "1"], "either alpha or the dimensional"),
    (["--radius-mm", "-10", "--length-mm", "80", "--thickness-mm", "0.1", "--c1-mpa", "0.05", "--pressure", "1"],
     "radius_mm must be positive"),
])
def test_bad_dimensional_input(argv, message, capsys):
    assert main(["solve", *argv]) == 2
    assert message in capsys.readouterr().err


def test_study_command(tmp_path, capsys):
    assert main(["study", "--list"]) == 0
    listing = capsys.readouterr().out
    assert "prestretch" in listing and "dimensional" in listing
    assert main(["study", "--list", "prestretch"]) == 0
    assert [line.split()[0] for line in capsys.readouterr().out.splitlines()] == ["prestretch"]
    assert main(["study", "--list", "nonsense"]) == 2 and "study must be one of" in capsys.readouterr().err
    assert main(["study", "dimensional", "--nodes", "21", "--outdir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "dimensional: wrote" in out
    produced = {p.suffix for p in (tmp_path / "dimensional").iterdir()}
    assert {".json", ".png"} <= produced
    assert main(["study", "nonsense", "--outdir", str(tmp_path)]) == 2
    assert "study must be one of" in capsys.readouterr().err
    assert one_line_error(capsys, ["study"]).startswith("wrinkle-casadi: error: study needs a name: one of "
                                                        "prestretch, ")


def test_thickness_file_that_crosses_zero_or_misses_an_end(tmp_path, capsys):
    bad = tmp_path / "h.csv"
    bad.write_text("0, 1.0\n0.5, -0.2\n1.0, 1.0\n")
    assert main(["solve", "--thickness-file", str(bad), "--pressure", "0.1", "--nodes", "11"]) == 2
    assert "thickness must be positive everywhere on [0, L], got -0.2 at Z/L = 0.5" in capsys.readouterr().err
    bad.write_text("0, 1.0\n0.8, 1.0\n")
    assert main(["solve", "--thickness-file", str(bad), "--pressure", "0.1", "--nodes", "11"]) == 2
    assert "must cover Z/L in [0, 1], got [0, 0.8]" in capsys.readouterr().err
    assert main(["solve", "--thickness-file", str(tmp_path / "none.csv"), "--pressure", "0.1"]) == 2
    assert "cannot be read" in capsys.readouterr().err


def test_interrupted_study_stops(monkeypatch, tmp_path):
    from wrinkle_casadi.studies import common

    def interrupted(*args, **kwargs):
        class Stopped:
            termination = "interrupted"

        return Stopped()

    monkeypatch.setattr("wrinkle_casadi.path.follow", interrupted)
    with pytest.raises(KeyboardInterrupt):
        common.follow(None, "pressure")
    assert main(["study", "medium", "--nodes", "11", "--outdir", str(tmp_path)]) == 130


@pytest.mark.parametrize("command", [["solve", "--pressure", "0.2"], ["path"], ["codegen", "--out", "cdir"],
                                     ["study", "modes", "--outdir", "sdir"]])
def test_a_huge_mesh_is_one_line_before_any_work(capsys, command):
    assert main([*command, "--nodes", "1000000000000000000"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "from 5 to 100001" in err[0] and "1000000000000000000" in err[0]


def test_a_huge_mesh_in_a_case_file_is_one_line(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text("nodes = 99999999999999999999999\npressure = 0.2\n")
    assert main(["solve", "--case", str(case)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "from 5 to 100001" in err[0]
    with pytest.raises(w.InputError, match="from 5 to 100001"):
        w.Case(nodes=10**30)


@pytest.mark.parametrize("command", ["solve", "path"])
@pytest.mark.parametrize("flags, words", [
    (["--out", "{dir}"], "is a folder: give a file name"),
    (["--out", ""], "--out needs a file name"),
    (["--out", "result.txt"], "--out writes a .npz file"),
    (["--plot", "x.xyz"], "--plot format must be one of png"),
    (["--plot", "{dir}"], "is a folder"),
])
def test_output_files_are_checked_before_any_computation(tmp_path, capsys, command, flags, words):
    load = ["--pressure", "0.2"] if command == "solve" else ["--to", "0.2"]
    argv = [command, "--nodes", "21", *load, *(f.replace("{dir}", str(tmp_path)) for f in flags)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and words in err[0] and captured.out == ""  # nothing was computed or printed


REFUSING = "/proc"  # a folder that exists and refuses new files, whatever the user (the superuser too)


@pytest.mark.skipif(not os.path.isdir(REFUSING), reason="needs Linux's /proc")
@pytest.mark.parametrize("command, flag, name", [
    ("solve", "--plot", "x.png"), ("solve", "--plot3d", "x.png"), ("solve", "--plot-modes", "x.svg"),
    ("solve", "--out", "x.npz"), ("solve", "--vtk", "x.vtu"), ("solve", "--csv", "x.csv"),
    ("path", "--plot", "x.png"), ("path", "--out", "x.npz"), ("path", "--vtk", ""),
])
def test_a_folder_that_refuses_files_is_one_line_before_any_output(tmp_path, capsys, command, flag, name):
    load = ["--pressure", "0.2"] if command == "solve" else ["--to", "0.2"]
    written = tmp_path / "first.npz"  # named before the refused file: it must not be written either
    target = os.path.join(REFUSING, name) if name else REFUSING
    flags = [flag, target] if flag == "--out" else ["--out", str(written), flag, target]
    message = one_line_error(capsys, [command, "--nodes", "21", *load, *flags])
    assert flag in message and REFUSING in message and "is not writable (creating a file there fails: " in message
    assert not written.exists()


def test_a_figure_whose_writing_fails_leaves_no_file(tmp_path, monkeypatch):
    from matplotlib.figure import Figure

    from wrinkle_casadi import plotting

    fig = Figure()
    fig.subplots().plot([0, 1], [0, 1])
    path = tmp_path / "f.png"
    plotting.save(fig, str(path))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    def broken(*args, **kwargs):
        raise RuntimeError("the disk is full")

    monkeypatch.setattr(fig, "savefig", broken)
    with pytest.raises(RuntimeError, match="the disk is full"):
        plotting.save(fig, str(tmp_path / "g.png"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png"]


def test_two_figures_cannot_share_a_file(tmp_path, capsys):
    figure = str(tmp_path / "f.png")
    assert main(["solve", "--nodes", "21", "--pressure", "0.2", "--plot", figure, "--plot-modes", figure]) == 2
    assert "--plot and --plot-modes name the same file" in capsys.readouterr().err


def test_a_key_in_both_spellings_in_a_case_file_is_one_line(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text("fluid-density = 0.2\nfluid_density = 0.3\nfluid-level = 4\nnodes = 21\n")
    assert main(["solve", "--case", str(case)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "key 'fluid_density' given twice" in err[0]


@pytest.mark.parametrize("flags", [["--alpha", "1e15"], ["--alpha", "1e300"], ["--delta", "1e10"]])
def test_magnitudes_beyond_double_precision_are_refused_not_converged(capsys, flags):
    assert main(["solve", "--nodes", "41", "--pressure", "0.5", "--json", *flags]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert captured.out == "" and len(err) == 1 and "cannot be resolved in double precision" in err[0]


def test_the_accepted_residual_is_reported_and_met(capsys, tmp_path):
    out = run_json(capsys, "--nodes", "41", "--pressure", "0.5", "--modes", "1")
    assert out["converged"] and out["residual_tolerance"] == 1e-10 and out["residual_norm"] <= 1e-10
    result = w.solve(w.Case(nodes=41), w.Load("pressure", 0.5), modes=0, options={"tolerance": 1e-8})
    assert result.residual_tolerance == 1e-8 and result.residual_norm <= 1e-8
    result.save(str(tmp_path / "r.npz"))
    assert w.Result.load(str(tmp_path / "r.npz")).residual_tolerance == 1e-8


def one_line_error(capsys, argv) -> str:
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip().splitlines()
    assert len(err) == 1 and captured.out == ""
    return err[0]


def test_byte_order_marks_are_read_as_text(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_bytes(b"\xef\xbb\xbfnodes = 21\npressure = 0.2\n")
    assert main(["solve", "--case", str(case), "--json", "--modes", "1"]) == 0
    assert json.loads(capsys.readouterr().out)["case"]["nodes"] == 21
    table = tmp_path / "h.csv"
    table.write_bytes(b"\xef\xbb\xbf0, 1.0\n0.5, 2.0\n1.0, 3.0\n")  # no header: the first row is data
    assert main(["solve", "--thickness-file", str(table), "--nodes", "21", "--pressure", "0.2", "--json",
                 "--modes", "1"]) == 0
    assert json.loads(capsys.readouterr().out)["case"]["thickness"]["values"] == [0.5, 1.0, 1.5]


def test_odd_input_that_was_ignored_is_one_line(tmp_path, capsys):
    table = tmp_path / "h.csv"
    table.write_bytes(b"0, 1.0\n0.5, \xff2.0\n1.0, 3.0\n")
    assert "is not UTF-8 text" in one_line_error(capsys, ["solve", "--thickness-file", str(table), "--pressure", "0.2"])
    assert "add --json" in one_line_error(capsys, ["solve", "--nodes", "21", "--pressure", "0.2", "--profile"])
    case = tmp_path / "case.toml"
    case.write_text('solver = "ipopt"\nnodes = 21\n')
    assert "is for solve" in one_line_error(capsys, ["path", "--case", str(case), "--to", "0.2"])
    assert "at most 0.1" in one_line_error(capsys, ["solve", "--pressure", "0.2", "--switch", "smooth",
                                                    "--smooth-width", "10"])
    with pytest.raises(w.InputError, match="at most 0.1"):
        w.Case(switching="smooth", smooth_width=1e6)
    line = one_line_error(capsys, ["solve", "--pressure", "0.2", "--M", "x" * 100000])
    assert len(line) <= 600 and line.endswith("...")  # a huge value is cut, not echoed whole


def test_an_integral_nodes_value_reads_alike_in_a_file_and_on_the_command_line(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text("nodes = 21.0\npressure = 0.2\n")
    assert main(["solve", "--case", str(case), "--json", "--modes", "1"]) == 0
    from_file = json.loads(capsys.readouterr().out)
    assert main(["solve", "--nodes", "21.0", "--pressure", "0.2", "--json", "--modes", "1"]) == 0
    from_flag = json.loads(capsys.readouterr().out)
    assert from_file["case"]["nodes"] == from_flag["case"]["nodes"] == 21


def test_codegen_needs_a_folder_name(tmp_path, capsys):
    assert "--out needs a folder name" in one_line_error(capsys, ["codegen", "--nodes", "21", "--out", ""])
    afile = tmp_path / "x.c"
    afile.write_text("")
    assert "is a file" in one_line_error(capsys, ["codegen", "--nodes", "21", "--out", str(afile)])


def test_verbosity_flags_set_the_level_of_the_package_messages(capsys):
    import logging

    from wrinkle_casadi.cli import main

    argv = ["solve", "--nodes", "21", "--pressure", "0.3", "--modes", "1"]
    try:
        for flags, level in (([], logging.WARNING), (["-v"], logging.INFO), (["-vv"], logging.DEBUG),
                             (["-q"], logging.ERROR)):
            assert main([*flags, *argv]) == 0 and logging.getLogger().level == level
            assert main([*argv, *flags]) == 0 and logging.getLogger().level == level  # after the command too
        capsys.readouterr()
        assert main(["-v", *argv, "-q"]) == 2
        assert "give -v (more messages) or -q (fewer), not both" in capsys.readouterr().err
    finally:
        logging.getLogger().setLevel(logging.WARNING)


def test_quiet_hides_the_one_warning_of_interpreted_kernels(tmp_path):
    import os
    import subprocess
    import sys

    env = {**os.environ, "CC": "false", "WRINKLE_CASADI_CACHE": str(tmp_path)}  # a compiler that always fails
    run = [sys.executable, "-m", "wrinkle_casadi.cli", "solve", "--nodes", "21", "--pressure", "0.3"]
    loud = subprocess.run(run, capture_output=True, text=True, env=env)
    quiet = subprocess.run([*run, "-q"], capture_output=True, text=True, env=env)
    assert loud.returncode == quiet.returncode == 0
    assert loud.stderr.count("interpreted kernels (slower)") == 1 and quiet.stderr == ""


def test_verbose_runs_say_what_they_build_solve_and_step(tmp_path):
    import subprocess
    import sys

    env = {**os.environ, "WRINKLE_CASADI_CACHE": str(tmp_path)}  # an empty cache: the kernels are compiled
    base = [sys.executable, "-m", "wrinkle_casadi.cli"]
    solve = ["solve", "--nodes", "21", "--pressure", "0.3", "--modes", "1"]
    info = subprocess.run([*base, "-v", *solve], capture_output=True, text=True, env=env)
    assert info.returncode == 0
    assert "membrane of 21 nodes (compiled kernels, end fixed)" in info.stderr
    assert "compiled residual_pressure" in info.stderr and "newton solve of pressure = 0.3: residual" in info.stderr
    assert "point 1: load" not in info.stderr  # steps are DEBUG
    steps = subprocess.run([*base, "-vv", "path", "--nodes", "21", "--to", "0.3"], capture_output=True, text=True,
                           env=env)
    assert steps.returncode == 0
    assert "point 1: load" in steps.stderr and "loaded residual_pressure" in steps.stderr  # from the cache
    assert "pressure path: " in steps.stderr and "reached target" in steps.stderr
    plain = subprocess.run([*base, *solve], capture_output=True, text=True, env=env)
    assert plain.returncode == 0 and plain.stderr == ""


def test_settings_of_the_compiler_that_do_not_apply_are_warned_about_once(tmp_path):
    import subprocess
    import sys

    env = {**os.environ, "WRINKLE_CASADI_CACHE": str(tmp_path), "CC": "no-such-compiler",
           "WRINKLE_CASADI_COMPILE": "maybe"}
    run = subprocess.run([sys.executable, "-m", "wrinkle_casadi.cli", "solve", "--nodes", "21", "--pressure", "0.3",
                          "--modes", "1"], capture_output=True, text=True, env=env)
    assert run.returncode == 0
    assert run.stderr.count("$CC=no-such-compiler is not a command on PATH: trying gcc, then cc") == 1
    assert run.stderr.count("$WRINKLE_CASADI_COMPILE=maybe is neither off (0/no/false/off) nor on "
                            "(1/yes/true/on): taken as on") == 1


def test_path_summaries_name_the_control_once_and_the_end_in_its_own_terms(capsys):
    def summary(*argv):
        assert main(["path", "--nodes", "21", *argv]) == 0
        lines = [line for line in capsys.readouterr().out.splitlines() if line[:15].strip()]
        out = {line[:15].strip(): line[15:] for line in lines}
        out["limit points"] = [line[15:] for line in lines if line.startswith("limit point")]
        return out

    gas = summary("--to", "2.5")
    assert gas["end"] == "p = 2.5, V/Vpre = " + gas["end"].split("V/Vpre = ")[1]
    assert [text.split(" = ")[0] for text in gas["limit points"]] == ["maximum: p", "minimum: p"]
    assert all("pressure =" not in text for text in gas["limit points"])
    level = summary("--M", "0.5", "--delta", "1.5", "--fluid-density", "0.2", "--to", "6")
    assert level["end"].startswith("zw = 6, p = 0, V/Vpre = ") and level["end"].count("zw") == 1
    filled = summary("--M", "0.5", "--delta", "1.5", "--fluid-density", "0.2", "--control", "fluid-volume",
                     "--to", "1.5")
    assert filled["end"].startswith("Vf/Vpre = 1.5, p = 0, V/Vpre = ") and ", zw = " in filled["end"]
    assert summary("--control", "M", "--pressure", "0.5", "--to", "1.5")["end"].startswith("M = 1.5, p = 0.5, ")


def test_a_stability_change_at_the_largest_checked_wave_number_says_so():
    from types import SimpleNamespace

    from wrinkle_casadi.cli import _path_summary

    event = {"kind": "loses", "wave_number": 32, "located": True, "load": 0.5, "pressure": 0.5, "volume_ratio": 1.2}
    class TwoPoints(SimpleNamespace):  # what the summary reads of a branch
        def __len__(self):
            return 2

    branch = TwoPoints(
        arrays={"load": [0.0, 0.6], "pressure": [0.0, 0.6], "volume_ratio": [1.0, 1.3], "fluid_level": [None, None]},
        termination="reached target", message="", timing={"newton_iterations": 9, "path_s": 0.1}, limit_points=[],
        bifurcation_points=[], events=[], modes_checked=32, non_axisymmetric_events=[event], fixed_load=False,
        control="pressure", prestretch_volume=25.0)
    text = _path_summary(branch)
    assert "loses stability (n = 32, the largest checked; larger n are not checked) at p = 0.5, V/Vpre = 1.2" in text
    event["wave_number"] = 31
    assert "loses stability (n = 31) at p = 0.5, V/Vpre = 1.2" in _path_summary(branch)


def test_a_reader_that_leaves_early_gets_no_traceback():
    """``wrinkle-casadi solve --json | head -c 100``: the command stops quietly when the pipe closes."""
    command = [sys.executable, "-c", "import sys; from wrinkle_casadi.cli import main; sys.exit(main(sys.argv[1:]))",
               "solve", "--nodes", "1001", "--pressure", "0.3", "--json", "--profile"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert len(process.stdout.read(100)) == 100
    process.stdout.close()  # long before the profile's 250 kB, more than a pipe holds, are written
    stderr = process.communicate(timeout=120)[1].decode()
    assert process.returncode == 141 and stderr == ""


def test_a_load_in_the_case_file_of_a_path_is_named_as_coming_from_it(tmp_path, capsys):
    case = tmp_path / "case.toml"
    case.write_text("pressure = 0.3\nnodes = 21\n")
    assert one_line_error(capsys, ["path", "--case", str(case), "--to", "1"]) == (
        f"wrinkle-casadi: error: a load path takes --control and --to, not a load (pressure) from the case file "
        f"{str(case)!r}; a load is held fixed only with --control delta, M or a material parameter")
    assert "from the case file" not in one_line_error(capsys, ["path", "--pressure", "0.3", "--to", "1"])
