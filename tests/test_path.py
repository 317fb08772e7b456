"""Arclength continuation: limit points, stability along the path, controls that agree."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.path import follow


@pytest.fixture(scope="module")
def tube():
    return w.Membrane(w.Case(nodes=61, aspect=20, delta=1.2))


@pytest.fixture(scope="module")
def pressure_path(tube):
    return follow(tube, "pressure", max_volume_ratio=4.0)


def pressure_at_volume(tube, ratio):
    return tube.solve(w.Load("volume-ratio", ratio)).pressure


def test_pressure_path_passes_its_limit_point(pressure_path, measured):
    assert pressure_path.termination == "bound"
    assert pressure_path.volume_ratio[-1] == pytest.approx(4.0, rel=1e-9)  # ends at the bound, located
    [limit] = pressure_path.limit_points
    assert limit["kind"] == "maximum"
    assert limit["pressure"] >= pressure_path.pressure.max() - 1e-12
    measured("path.pressure.steps", len(pressure_path) - 1)
    measured("path.pressure.limit", limit["pressure"])
    measured("path.pressure.limit_volume", limit["volume_ratio"])
    measured("path.pressure.largest_sampled", pressure_path.pressure.max())


def test_limit_point_located_to_1e8(tube, pressure_path, measured):
    """Golden-section maximisation of p(V) under volume control, independent of the path."""
    limit = pressure_path.limit_points[0]
    a, b = limit["volume_ratio"] - 0.3, limit["volume_ratio"] + 0.3
    g = (np.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    pc, pd = pressure_at_volume(tube, c), pressure_at_volume(tube, d)
    while b - a > 1e-5:
        if pc > pd:
            b, d, pd = d, c, pc
            c = b - g * (b - a)
            pc = pressure_at_volume(tube, c)
        else:
            a, c, pc = c, d, pd
            d = a + g * (b - a)
            pd = pressure_at_volume(tube, d)
    assert abs(max(pc, pd) - limit["pressure"]) < 1e-8
    assert abs(0.5 * (a + b) - limit["volume_ratio"]) < 1e-3
    measured("path.limit_golden.pressure", abs(max(pc, pd) - limit["pressure"]))
    measured("path.limit_golden.volume_ratio", abs(0.5 * (a + b) - limit["volume_ratio"]))


def test_pressure_control_unstable_after_the_limit(pressure_path, measured):
    limit_volume = pressure_path.limit_points[0]["volume_ratio"]
    before = pressure_path.negative_eigenvalues[pressure_path.volume_ratio < limit_volume - 1e-3]
    after = pressure_path.negative_eigenvalues[pressure_path.volume_ratio > limit_volume + 1e-3]
    assert np.all(before == 0) and after.size and np.all(after == 1)
    measured("path.pressure.negative_count_0", np.flatnonzero(pressure_path.negative_eigenvalues == 0))
    measured("path.pressure.negative_count_1", np.flatnonzero(pressure_path.negative_eigenvalues == 1))


def test_volume_control_follows_the_same_curve_and_stays_stable(tube, pressure_path, measured):
    branch = follow(tube, "volume", to=4.0 * tube.prestretch_volume)
    assert branch.termination == "reached target"
    assert branch.volume_ratio[-1] == pytest.approx(4.0, abs=1e-9)
    measured("path.volume.target", abs(branch.volume_ratio[-1] - 4.0))
    assert not branch.limit_points and np.all(branch.negative_eigenvalues == 0)
    # same pressure at the same volume, checked by independent solves
    limit_volume = pressure_path.limit_points[0]["volume_ratio"]
    for v, p in list(zip(branch.volume_ratio, branch.pressure))[1::4]:
        independent = pressure_at_volume(tube, v)
        assert p == pytest.approx(independent, abs=1e-9)
        measured("path.volume.pressure", abs(p - independent))
        if v < limit_volume - 0.1:  # the stable part of the pressure-controlled branch
            assert tube.solve(w.Load("pressure", p)).volume_ratio == pytest.approx(v, abs=1e-8)


def test_fluid_level_path_passes_a_level_limit_point(measured):
    membrane = w.Membrane(w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2))
    branch = follow(membrane, "fluid-level", max_volume_ratio=12.0)
    assert branch.termination == "bound"
    [limit] = branch.limit_points
    assert limit["kind"] == "maximum"
    by_volume = follow(membrane, "fluid-volume", max_volume_ratio=12.0)
    sampled = np.nanmax(by_volume.fluid_level)
    assert sampled - 1e-9 <= limit["fluid_level"] < sampled + 1e-2  # the located maximum tops every sample
    measured("path.fluid_level.limit", limit["fluid_level"])
    measured("path.fluid_level.limit_volume", limit["volume_ratio"])
    measured("path.fluid_level.largest_sampled", sampled)
    with pytest.raises(w.ConvergenceError):
        membrane.solve(w.Load("fluid-level", limit["fluid_level"] + 0.05))
    assert membrane.solve(w.Load("fluid-level", limit["fluid_level"] - 0.05)).converged


def test_band_moves_up_while_filling():
    membrane = w.Membrane(w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2))
    branch = follow(membrane, "fluid-level", to=8.0)
    starts = [band[0]["start"] for band in branch.wrinkled[1:]]
    assert branch.termination == "reached target" and branch.fluid_level[-1] == pytest.approx(8.0)
    assert np.all(np.diff(starts) >= -1e-12) and starts[-1] > starts[0] + 0.3


def test_branch_round_trip(pressure_path, tmp_path):
    path = pressure_path.save(str(tmp_path / "branch.npz"))
    back = type(pressure_path).load(path)
    assert back.summary() == pressure_path.summary()
    np.testing.assert_array_equal(back.r, pressure_path.r)
    assert back.limit_points == pressure_path.limit_points and back.termination == "bound"


def test_to_on_the_wrong_side_is_rejected(tube):
    start = tube.prestretch_volume
    with pytest.raises(w.InputError, match=rf"^to must be above the path's start, volume = {start:.6g} \(V/Vpre = 1: "
                                           r"to is a volume, not a ratio\), got 2$"):
        follow(tube, "volume", to=2.0)  # a ratio given where the volume is meant
    with pytest.raises(w.InputError, match=r"^to must be above the path's start, pressure = 0, got -1$"):
        follow(tube, "pressure", to=-1.0)
    with pytest.raises(w.InputError, match="control must be one of"):
        follow(tube, "temperature")


# ---------------------------------------------------------------------- command line
def test_cli_path_json_and_files(tmp_path, capsys):
    import json

    from wrinkle_casadi.cli import main
    from wrinkle_casadi.results.branch import Branch

    out, png = tmp_path / "b.npz", tmp_path / "b.png"
    assert main(["path", "--aspect", "20", "--delta", "1.2", "--nodes", "41", "--max-volume-ratio", "4",
                 "--out", str(out), "--plot", str(png), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert {"termination", "steps", "limit_points", "bifurcation_points", "events", "points", "timing"} <= set(summary)
    assert summary["termination"] == "bound" and len(summary["limit_points"]) == 1
    assert {"build_s", "path_s", "steps", "newton_iterations"} <= set(summary["timing"])
    point = summary["points"][-1]
    assert {"pressure", "volume_ratio", "fluid_level", "wrinkled", "negative_eigenvalues"} <= set(point)
    assert point["negative_eigenvalues"] == 1  # past the pressure maximum under pressure control
    assert Branch.load(str(out)).summary()["limit_points"] == summary["limit_points"]
    assert png.stat().st_size > 10_000


def test_cli_path_to_in_volume_ratio(capsys):
    import json

    from wrinkle_casadi.cli import main

    assert main(["path", "--delta", "1.2", "--nodes", "21", "--control", "volume", "--to", "2", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["termination"] == "reached target"
    assert summary["points"][-1]["volume_ratio"] == pytest.approx(2.0, abs=1e-9)


@pytest.mark.parametrize("argv, message", [
    (["--pressure", "1"], "path takes --control and --to"),
    (["--ds", "0"], "--ds must be positive"),
    (["--max-steps", "0"], "max-steps must be an integer >= 1"),
    (["--control", "volume", "--to", "0.5"], "ratio to the pre-stretched volume and must be above the path's "
                                               "start 1, got 0.5"),
    (["--control", "fluid-level"], "needs a positive fluid_density"),
    (["--max-radius", "-1"], "--max-radius must be positive"),
    (["--to", "nan"], "--to must be finite"),
    (["--max-volume-step", "0"], "--max-volume-step must be positive, got 0.0"),
    (["--max-volume-step", "inf"], "--max-volume-step must be finite"),
    (["--max-volume-step", "0.5", "--control", "delta", "--pressure", "0.5"],
     "--max-volume-step applies to a load path, not to --control delta"),
])
def test_cli_path_bad_input(argv, message, capsys):
    from wrinkle_casadi.cli import main

    assert main(["path", "--nodes", "11", *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_closed_tube_path_follows_the_homogeneous_solution(measured):
    """Closed ends free to slide (F = 0, delta = 1): mid-tube states on the path satisfy both
    p = W2/(l1 l2) and 2 W1 = p l2^2 (Haughton and Ogden 1979) on the way to the limit point."""
    from wrinkle_casadi.model.material import MooneyRivlin

    membrane = w.Membrane(w.Case(nodes=81, aspect=30, delta=1.0, end="axial-force", axial_force=0.0))
    branch = follow(membrane, "pressure", max_volume_ratio=4.0)
    assert branch.limit_points, "the closed tube has a pressure maximum"
    limit_volume = branch.limit_points[0]["volume_ratio"]
    checked = 0
    for k in range(1, len(branch)):
        # the end effects decay ever more slowly towards the limit (the mode turns long-wave):
        # near it the mid-tube state is not yet homogeneous to 1e-6
        if branch.volume_ratio[k] >= 0.75 * limit_volume:
            break
        r, z = branch.r[k], branch.z[k]
        mid = len(r) // 2
        l1 = np.hypot(r[mid + 1] - r[mid], z[mid + 1] - z[mid]) / (30 / 80)
        l2 = 0.5 * (r[mid] + r[mid + 1])
        w1, w2 = MooneyRivlin.stress_derivatives(l1, l2, 0.1)
        p = branch.pressure[k]
        assert p == pytest.approx(w2 / (l1 * l2), rel=1e-6)
        assert 2 * w1 == pytest.approx(p * l2**2, rel=1e-6)
        measured("path.closed_tube.deviation", [abs(p - w2 / (l1 * l2)) / abs(w2 / (l1 * l2)),
                                                abs(2 * w1 - p * l2**2) / abs(p * l2**2)])
        checked += 1
    assert checked >= 5
    measured("path.closed_tube.checked", checked)
    # the limit of the finite tube lies just above the homogeneous maximum (alpha = 0.1, section 3.2 of the page)
    assert 1.7565 < branch.limit_points[0]["pressure"] < 1.760
    measured("path.closed_tube.limit", branch.limit_points[0]["pressure"])
    measured("path.closed_tube.limit_volume", limit_volume)


def test_interrupting_a_path_keeps_and_saves_the_points(tube, tmp_path):
    def interrupt(step, point):
        if step == 4:
            raise KeyboardInterrupt

    branch = follow(tube, "pressure", max_volume_ratio=4.0, progress=interrupt)
    assert branch.termination == "interrupted" and len(branch) == 5
    back = type(branch).load(branch.save(str(tmp_path / "partial.npz")))
    assert back.termination == "interrupted" and len(back) == 5


def test_cli_text_summary_lists_band_events(capsys):
    from wrinkle_casadi.cli import main

    assert main(["path", "--M", "1.5", "--delta", "1.5", "--fluid-density", "0.2", "--nodes", "41",
                 "--max-volume-ratio", "3"]) == 0
    out = capsys.readouterr().out
    assert "band splits (hoop -> hoop, hoop) at zw = " in out


def test_cli_band_events_give_the_volume_ratio_of_a_volume_path(capsys):
    """A volume path's events are told in V/Vpre, as its other lines, not in the volume itself."""
    from wrinkle_casadi.cli import main

    assert main(["path", "--M", "0.5", "--delta", "1.2", "--nodes", "41", "--control", "volume", "--to", "3",
                 "--json"]) == 0
    events = json.loads(capsys.readouterr().out)["events"]
    assert events and all(1.0 < ev["volume_ratio"] < 3.0 for ev in events)
    assert main(["path", "--M", "0.5", "--delta", "1.2", "--nodes", "41", "--control", "volume", "--to", "3"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("event")]
    assert len(lines) == len(events)
    for line, ev in zip(lines, events):
        assert line.endswith(f"at p = {ev['pressure']:.6g}, V/Vpre = {ev['volume_ratio']:.6g}"), line


def test_cli_band_events_of_a_fluid_volume_path_give_the_level(capsys):
    from wrinkle_casadi.cli import main

    argv = ["path", "--M", "1.5", "--delta", "1.5", "--fluid-density", "0.2", "--nodes", "41",
            "--control", "fluid-volume", "--to", "2"]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    events, vpre = out["events"], out["prestretch_volume"]
    assert [ev["event"] for ev in events] == ["splits", "vanishes"]
    assert main(argv) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("event")]
    for line, ev in zip(lines, events, strict=True):
        assert line.endswith(f"at Vf/Vpre = {ev['load'] / vpre:.8g}, p = {ev['pressure']:.6g}, "
                             f"V/Vpre = {ev['volume_ratio']:.6g}, zw = {ev['fluid_level']:.6g}"), line


def test_a_path_that_cannot_start_says_why():
    """Released from the pre-stretch force (closed free end, delta > 1), the unloaded tube
    has no unique state: the path refuses to start and says what to do."""
    membrane = w.Membrane(w.Case(nodes=21, delta=1.5, end="axial-force", axial_force=0.0))
    with pytest.raises(w.ConvergenceError, match="cannot start: with end 'axial-force' the dead force 0 differs"):
        follow(membrane, "pressure")



@pytest.mark.skipif(not any(__import__("shutil").which(c) for c in ("gcc", "cc")), reason="no C compiler")
def test_fine_mesh_limit_is_located_and_converges(measured):
    """At N = 1600 the chord searches need more corrector iterations than a path step.

    With the path's six they failed on the reference fluid case and the limit point fell
    back to the highest sampled point (level 9.68442 at V/Vpre = 7.74 instead of 9.68741
    at 8.29).
    """
    limits = {}
    for n in (400, 1600):
        case = w.Case(nodes=n + 1, aspect=8, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2)
        branch = follow(w.Membrane(case, compiled=True), "fluid-level", max_volume_ratio=10.0)
        [limit] = branch.limit_points
        assert limit["located"] and limit["kind"] == "maximum"
        limits[n] = limit
    assert abs(limits[1600]["fluid_level"] - limits[400]["fluid_level"]) < 5e-4  # second order
    assert abs(limits[1600]["volume_ratio"] - limits[400]["volume_ratio"]) < 5e-3
    measured("path.fine_mesh.fluid_level", abs(limits[1600]["fluid_level"] - limits[400]["fluid_level"]))
    measured("path.fine_mesh.volume_ratio", abs(limits[1600]["volume_ratio"] - limits[400]["volume_ratio"]))


def test_path_figure_legend_names_only_what_the_path_has(pressure_path):
    from wrinkle_casadi.plotting import path_figure

    def labels(branch) -> list[str]:
        figure = path_figure(branch)
        found = figure.axes[0].get_legend_handles_labels()[1]
        import matplotlib.pyplot as plt

        plt.close(figure)
        return found

    both = labels(pressure_path)  # past the pressure maximum: stable, then unstable
    assert {"axisymmetrically stable", "unstable", "limit point"} <= set(both)
    stable_only = follow(w.Membrane(w.Case(nodes=21, aspect=4, delta=1.2)), "pressure", to=0.5)
    assert np.all(stable_only.negative_eigenvalues == 0)
    assert labels(stable_only) == ["axisymmetrically stable"]
    figure = path_figure(stable_only)  # no band anywhere: said, on the path's own axis
    left, right = figure.axes[:2]
    assert [t.get_text() for t in right.texts] == ["no wrinkled element on this path"]
    assert right.get_xlim() == left.get_xlim()
    __import__("matplotlib.pyplot").pyplot.close(figure)


def test_max_volume_step_resolves_the_flat_part_of_a_level_path():
    """Near its level maximum the path is flat: arclength steps cover a wide range of V."""
    membrane = w.Membrane(w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2))
    coarse = follow(membrane, "fluid-level", max_volume_ratio=10.0)
    fine = follow(membrane, "fluid-level", max_volume_ratio=10.0, max_volume_step=0.25)
    assert np.max(np.diff(coarse.volume_ratio)) > 2.0  # the gap the option closes
    assert np.max(np.abs(np.diff(fine.volume_ratio))) <= 2 * 0.25 + 1e-9  # steps grow by at most 2
    [a], [b] = coarse.limit_points, fine.limit_points
    assert a["located"] and b["located"] and abs(a["fluid_level"] - b["fluid_level"]) < 1e-9
    with pytest.raises(w.InputError, match="max_volume_step must be a positive number"):
        follow(membrane, "fluid-level", max_volume_step=-1.0)


def test_limit_points_alternate_and_tiny_extrema_are_flagged():
    """M = 0.5, delta = 1, 161 nodes: the plateau's wiggle has two minima sampled, the maximum between is located."""
    membrane = w.Membrane(w.Case(thickness=w.LinearThickness(0.5), delta=1.0, nodes=161))
    branch = follow(membrane, "pressure", max_volume_ratio=25, max_steps=2000)
    kinds = [lp["kind"] for lp in branch.limit_points]
    assert kinds == ["maximum", "minimum", "maximum", "minimum"]
    assert [lp["inserted"] for lp in branch.limit_points] == [False, False, True, False]
    assert all(lp["located"] for lp in branch.limit_points)
    first, low, high, last = branch.limit_points
    assert not first["tiny"] and first["size"] > 0.2  # the bulging maximum
    assert low["tiny"] and high["tiny"] and last["tiny"]
    assert high["load"] > max(low["load"], last["load"])
    assert high["size"] == pytest.approx(min(high["load"] - low["load"], high["load"] - last["load"]))
    assert low["volume_ratio"] < high["volume_ratio"] < last["volume_ratio"]
    # the path's own points inside the bracket of the inserted maximum are below it
    loads = branch.arrays["load"]
    k0, k1 = high["between"]
    assert k1 - k0 >= 2 and np.all(loads[k0 + 1 : k1] < high["load"])


def terminal_sigint() -> None:
    """A child's SIGINT at its default, as at a terminal: a shell starts background jobs with
    SIGINT ignored, children inherit that, and Python then keeps it ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


LONG_PATH = ["path", "--no-compile", "--nodes", "1201", "--aspect", "20", "--delta", "1.2", "--control", "volume",
             "--to", "1000", "--max-steps", "100000"]


@pytest.mark.parametrize("signals", [[signal.SIGTERM], [signal.SIGINT, signal.SIGINT]])
def test_a_signalled_path_says_so_at_once_and_saves_every_point(tmp_path, signals):
    """SIGTERM stops a path like Ctrl-C; a second signal while it saves loses nothing."""
    out = tmp_path / "partial.npz"
    process = subprocess.Popen([sys.executable, "-c", "import sys; from wrinkle_casadi.cli import main; "
                                "sys.exit(main(sys.argv[1:]))", *LONG_PATH, "--out", str(out)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=terminal_sigint)
    time.sleep(6.0)  # past the build, inside the steps
    for number in signals:
        process.send_signal(number)
        time.sleep(0.05)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "interrupted: keeping the" in stderr and "converged points" in stderr
    branch = w.Branch.load(str(out))
    assert branch.termination == "interrupted" and len(branch) >= 2
    assert "termination    interrupted" in stdout


def test_an_interrupt_while_the_points_are_located_keeps_them_all(monkeypatch):
    """Ctrl-C during the chord searches after the steps: every point kept, turns and events as sampled."""
    import wrinkle_casadi.path as path_module

    membrane = w.Membrane(w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(1.5), fluid_density=0.2))
    whole = follow(membrane, "fluid-level", max_volume_ratio=3.0)
    assert whole.events and all(e["located"] for e in whole.events)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(path_module, "locate_change", interrupted)
    told = []
    branch = follow(membrane, "fluid-level", max_volume_ratio=3.0, on_interrupt=told.append)
    assert branch.termination == "interrupted" and told == [len(whole)] and len(branch) == len(whole)
    assert [e["event"] for e in branch.events] == [e["event"] for e in whole.events]
    assert not any(e["located"] for e in branch.events)
    np.testing.assert_array_equal(branch.arrays["load"], whole.arrays["load"])


def test_a_bound_ends_the_path_at_the_bound():
    membrane = w.Membrane(w.Case(nodes=41))
    by_volume = follow(membrane, "pressure", max_volume_ratio=2.0)
    assert by_volume.termination == "bound" and by_volume.volume_ratio[-1] == pytest.approx(2.0, rel=1e-9)
    assert by_volume.volume_ratio[-2] < 2.0
    by_radius = follow(membrane, "pressure", max_radius=1.5)
    assert by_radius.termination == "bound" and by_radius.max_radius[-1] == pytest.approx(1.5, rel=1e-9)
    assert by_radius.max_radius[-2] < 1.5
    with pytest.raises(w.InputError, match="max_volume_ratio must be above the path's start"):
        follow(membrane, "pressure", max_volume_ratio=0.5)


def test_a_dimensional_path_reports_its_points_in_kpa_and_ml(capsys):
    from wrinkle_casadi.cli import main

    dims = ["--radius-mm", "10", "--length-mm", "80", "--thickness-mm", "0.1", "--c1-mpa", "0.05", "--c2-mpa", "0.005"]
    argv = ["path", *dims, "--delta", "1.2", "--nodes", "21", "--control", "pressure", "--max-volume-ratio", "5"]
    assert main([*argv, "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    scale = w.Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.05, c2_mpa=0.005)
    points, units = summary["points"], summary["dimensional"]["points"]
    assert len(units) == len(points) and summary["dimensions"]["c1_mpa"] == 0.05
    for point, unit in zip(points, units):
        assert unit["pressure_kpa"] == pytest.approx(point["pressure"] * scale.pressure_scale_kpa, rel=1e-12)
        assert unit["volume_ml"] == pytest.approx(point["volume_ratio"] * summary["prestretch_volume"]
                                                  * scale.volume_scale_ml, rel=1e-12)
    [limit] = summary["dimensional"]["limit_points"]
    assert limit["pressure_kpa"] == pytest.approx(summary["limit_points"][0]["pressure"] * 0.5, rel=1e-12)
    assert main(argv) == 0
    assert "kPa" in capsys.readouterr().out


def test_a_path_that_runs_into_the_axis_says_so():
    # unbounded inflation of a short mesh: the bulge grows until the meridian reaches r = 0
    membrane = w.Membrane(w.Case(nodes=21))
    branch = w.follow(membrane, "pressure", max_steps=400)
    assert branch.termination == "step too small"
    assert "the meridian reaches the axis (r <= 0)" in branch.message
    radii = branch.arrays["r"][-1]
    assert np.all(radii > 0) and radii.min() < 1e-3 * radii.max()  # the last accepted point is nearly there


@pytest.mark.parametrize("name", ["follow", "follow_parameter", "follow_fold"])
def test_the_path_functions_take_a_membrane_and_say_so(name):
    case = w.Case(nodes=21)
    arguments = {"follow_parameter": ("delta", w.Load("pressure", 0.2))}.get(name, ())
    with pytest.raises(w.InputError, match=rf"^{name} takes a Membrane \(w.Membrane\(case\)\), got Case$"):
        getattr(w, name)(case, *arguments)
    with pytest.raises(w.InputError, match=rf"^{name} takes a Membrane, got str$"):
        getattr(w, name)("case", *arguments)


def test_a_fluid_load_stalled_next_to_the_stress_free_state_points_to_the_smooth_switch():
    """Without pre-stretch the dry elements of a low fluid level sit on the exact switch with almost
    no stress: path, path start and solve say so and name the smooth switch, which gets through."""
    case = dict(nodes=41, fluid_density=0.2)
    exact, smooth = w.Membrane(w.Case(**case)), w.Membrane(w.Case(**case, switching="smooth"))
    stalled = follow(exact, "fluid-level", to=8.0)
    assert stalled.termination == "step too small" and stalled.arrays["fluid_level"][-1] < 0.1
    assert "next to the stress-free state" in stalled.message and "--switch smooth" in stalled.message
    reached = follow(smooth, "fluid-level", to=8.0)
    assert reached.termination == "reached target" and "stress-free" not in reached.message
    with pytest.raises(w.ConvergenceError, match=r"the path cannot start: .* every stretch is at the stress-free "
                                                 r"state, .*--switch smooth"):
        follow(exact, "fluid-volume", to=0.5 * exact.prestretch_volume)
    fine = dict(case, nodes=101)  # at 41 nodes this level still converges
    with pytest.raises(w.ConvergenceError, match=r"^no equilibrium at fluid-level = 0.05: .*next to the stress-free"):
        w.Membrane(w.Case(**fine)).solve(w.Load("fluid-level", 0.05))
    assert w.Membrane(w.Case(**fine, switching="smooth")).solve(w.Load("fluid-level", 0.05)).converged
    # with pre-stretch the same loads are far from the stress-free state: no such hint
    assert follow(w.Membrane(w.Case(**case, delta=1.2)), "fluid-level", to=8.0).termination == "reached target"
