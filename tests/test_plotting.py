"""Figures: drawn on the caller's axes or on figures of their own, with the Matplotlib backend left alone."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from matplotlib.figure import Figure

import wrinkle_casadi as w
from wrinkle_casadi import plotting


@pytest.fixture(scope="module")
def saved(tmp_path_factory, fluid_result):
    """A result with a wrinkled band and a short path, saved (the subprocess reads them)."""
    folder = tmp_path_factory.mktemp("plots")
    branch = w.follow(w.Membrane(w.Case(nodes=21, aspect=4, delta=1.2)), "pressure", to=0.5)
    return fluid_result.save(str(folder / "result.npz")), branch.save(str(folder / "branch.npz")), folder


def test_importing_and_drawing_leave_the_backend_alone(saved):
    """With a non-Agg backend chosen, importing and drawing neither switch it nor start pyplot."""
    result, branch, folder = saved
    code = (
        "import sys; sys.modules['casadi'] = None\n"
        "import matplotlib\n"
        "before = matplotlib.get_backend()\n"
        "import wrinkle_casadi as w\n"
        "import wrinkle_casadi.plotting as plotting\n"
        "assert matplotlib.get_backend() == before, (before, matplotlib.get_backend())\n"
        f"w.plot_profile(w.Result.load({result!r}), {str(folder / 'profile.png')!r})\n"
        f"w.plot_path(w.Branch.load({branch!r}), {str(folder / 'path.png')!r})\n"
        "assert matplotlib.get_backend() == before, (before, matplotlib.get_backend())\n"
        "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported'\n"
        "print(before)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "MPLBACKEND": "svg"})
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "svg"
    for name in ("profile.png", "path.png"):
        assert (folder / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_figures_drawn_on_the_callers_axes(saved, fluid_result):
    branch = w.Branch.load(saved[1])
    fig = Figure()
    grid = fig.subplots(2, 2)
    fig.suptitle("the caller's")
    assert plotting.plot_profile(fluid_result, axes=grid[0]) is fig
    assert plotting.plot_path(branch, axes=grid[1]) is fig
    assert fig.get_suptitle() == "the caller's"  # a caller's figure keeps its heading
    assert grid[0, 0].get_title() == "meridian (to scale)"
    assert grid[0, 1].get_title().startswith("wrinkled (Z/L): hoop [")
    assert grid[1, 0].get_title() == "equilibrium path (pressure control)"
    assert grid[1, 1].get_title() == "wrinkled bands along the path"
    for draw, obj in ((plotting.plot_meridian, fluid_result), (plotting.plot_stretches, fluid_result),
                      (plotting.plot_load_path, branch), (plotting.plot_band_map, branch)):
        ax = Figure().subplots()
        assert draw(obj, ax) is ax
        alone = draw(obj)  # an axes of a figure of its own
        assert alone.figure is not ax.figure and alone.figure.axes == [alone]


def test_own_figures_have_a_heading_and_write_files(saved, fluid_result):
    folder = saved[2]
    fig = plotting.plot_profile(fluid_result, str(folder / "own.svg"), title="a heading")
    assert fig.get_suptitle() == "a heading" and len(fig.axes) == 2
    assert (folder / "own.svg").read_text().lstrip().startswith("<?xml")
    heading = plotting.path_figure(w.Branch.load(saved[1])).get_suptitle()
    assert heading.startswith("L = 4, thickness uniform") and heading.endswith("reached target")


def test_a_slender_meridian_gets_two_ticks_whose_labels_fit():
    """An 8-long tube of radius below 1 drawn to scale: the x axis keeps two ticks, at +-t inside the
    meridian's width, so that their labels do not run into each other."""
    result = w.solve(w.Case(nodes=41, thickness=w.LinearThickness(0.5), delta=1.5), w.Load("volume-ratio", 1.5))
    ax = plotting.plot_meridian(result)
    left, right = ax.get_xticks()
    widest = max(result.nodes["r"].max(), result.nodes["r_prestretch"].max())
    assert left == -right and 0.5 * widest <= right <= widest
    wide = plotting.plot_meridian(w.solve(w.Case(nodes=41, aspect=2), w.Load("volume-ratio", 2.0)))
    assert len(wide.get_xticks()) > 2  # a stout tube keeps Matplotlib's ticks


def test_the_critical_wave_number_label_stays_inside_its_axes():
    """A critical n near the left end (10 of 64) is labelled to its right, inside the axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    case = w.Case(aspect=8, thickness=w.LinearThickness(0.5), delta=1.5, nodes=41)
    result = w.solve(case, w.Load("volume-ratio", 1.2), modes=64)
    assert result.stability["critical_wave_number"] < 20
    ax = plotting.plot_wave_eigenvalues(result)
    FigureCanvasAgg(ax.figure).draw()
    label = next(c for c in ax.get_children() if type(c).__name__ == "Annotation")
    inside, box = label.get_window_extent(), ax.get_window_extent()
    assert box.x0 <= inside.x0 and inside.x1 <= box.x1 and box.y0 <= inside.y0 and inside.y1 <= box.y1
