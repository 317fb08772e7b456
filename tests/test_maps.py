"""scripts/maps.py on its coarse grid: the maps are the sweeps' datasets; 'none' is exactly the cases without."""

from __future__ import annotations

import importlib.util
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.sweep import load, read_summary

SCRIPT = pathlib.Path(__file__).resolve().parents[1] / "scripts" / "maps.py"


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """``maps.py --quick`` at 21 nodes in this process (16 short paths)."""
    spec = importlib.util.spec_from_file_location("maps", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path_factory.mktemp("maps")
    result = module.main(["--quick", "--nodes", "21", "--workers", "1", "--outdir", str(out),
                          "--sweeps", str(out / "sweeps")])
    return out, result


def _summary(result, name):
    return {row["case"]: row for row in read_summary(str(pathlib.Path(result["sweeps"][name]) / "summary.csv"))}


def test_the_quick_maps_write_their_figures_numbers_and_datasets(quick):
    out, result = quick
    assert result["failed"] == {"fill": [], "gas": [], "limit": []}
    for name, figure in result["figures"].items():
        assert pathlib.Path(figure).parent == out and pathlib.Path(figure).stat().st_size > 20000
        assert (pathlib.Path(result["sweeps"][name]) / "sweep.nc").is_file()
    text = (out / "maps.md").read_text()
    assert "## Limit pressure over pre-stretch and thickness parameter" in text and "| 1.3 |" in text


def test_the_map_arrays_are_the_datasets_and_the_summary_rows(quick):
    _, result = quick
    maps = result["maps"]
    fill = load(result["sweeps"]["fill"])["band_extent@fluid_level"].transpose("delta", "fluid_level")
    np.testing.assert_array_equal(maps["fill"]["z"], fill.values)
    assert maps["fill"]["x"].tolist() == fill["fluid_level"].values.tolist() and maps["fill"]["y"].tolist() == [
        1.05, 1.4, 1.7, 2.0]
    row = _summary(result, "fill")["delta=1.4"]
    j = maps["fill"]["x"].tolist().index(5.0)
    assert maps["fill"]["z"][1, j] == float(row["band_extent@fluid_level=5.0"]) > 0
    limit = _summary(result, "limit")
    for i, delta in enumerate(maps["limit"]["y"]):
        for j, m in enumerate(maps["limit"]["x"]):
            value = limit[f"delta={delta}_M={m}"]["limit_pressure"]
            assert (value == "" and np.isnan(maps["limit"]["z"][i, j])) or maps["limit"]["z"][i, j] == float(value)


def test_none_is_exactly_the_cases_without_wrinkles_or_without_a_maximum(quick):
    _, result = quick
    maps = result["maps"]
    for name, parameter, quantity in (("fill", "delta", "fluid_level"), ("gas", "M", "volume_ratio")):
        rows = _summary(result, name)
        grid = maps[name]
        for i, p in enumerate(grid["y"]):
            row = rows[f"{parameter}={p}"]
            for j, load_value in enumerate(grid["x"]):
                bands = row[f"bands@{quantity}={load_value}"]
                reached = row[f"band_extent@{quantity}={load_value}"] != ""
                assert grid["none"][i, j] == (reached and bands == ""), (name, p, load_value)
                assert grid["blank"][i, j] == (not reached), (name, p, load_value)
        assert grid["none"].any() and not grid["none"].all()
    gas = maps["gas"]
    assert gas["none"][gas["y"].tolist().index(1.0)].all()  # the uniform tube: no wrinkles once inflated
    rows = _summary(result, "limit")
    expected = [[rows[f"delta={d}_M={m}"]["limit_pressure"] == "" for m in maps["limit"]["x"]]
                for d in maps["limit"]["y"]]
    assert maps["limit"]["none"].tolist() == expected
    assert maps["limit"]["none"][-1].all() and not maps["limit"]["none"][0].any()


def test_a_map_value_is_the_state_of_a_direct_solve(quick):
    _, result = quick
    gas = result["maps"]["gas"]
    i, j = gas["y"].tolist().index(0.5), gas["x"].tolist().index(1.5)
    solved = w.Membrane(w.Case(nodes=21, delta=1.5, thickness=w.LinearThickness(0.5))).solve(
        w.Load("volume-ratio", 1.5))
    extent = sum(b["end"] - b["start"] for b in solved.wrinkled)
    assert extent > 0.1 and abs(gas["z"][i, j] - extent) < 0.005


@pytest.mark.parametrize("arguments", [["--nodes", "2"], ["--workers", "0"], ["--nodes", "x"]])
def test_bad_input_is_one_line_and_exit_status_2(tmp_path, arguments):
    done = subprocess.run([sys.executable, str(SCRIPT), *arguments, "--outdir", str(tmp_path),
                           "--sweeps", str(tmp_path / "sweeps")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert len(done.stderr.strip().splitlines()) == 1 and done.stderr.startswith("maps.py: error: ")
    assert not (tmp_path / "sweeps").exists()


def test_failed_cases_are_hatched_and_none_is_grey(tmp_path):
    spec = importlib.util.spec_from_file_location("maps_draw", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    x, y = np.linspace(0.0, 1.0, 6), np.linspace(1.0, 2.0, 5)
    z = np.add.outer(y, x)
    none, failed = np.zeros(z.shape, bool), np.zeros(z.shape, bool)
    none[1, 2], failed[3, :] = True, True
    z[none], z[failed] = 0.0, np.nan
    grid = {"x": x, "y": y, "z": z, "none": none, "blank": np.zeros(z.shape, bool), "failed": failed}
    fig = module.draw(grid, str(tmp_path / "m.png"), xlabel="x", ylabel="y", title="t", label="z", cmap="viridis",
                      none_label="no wrinkles")
    ax = fig.axes[0]
    assert len([p for p in ax.patches if p.get_hatch() == "xx"]) == failed.sum()
    grey = [c for c in ax.collections if list(getattr(c.get_cmap(), "colors", [])) == [module.NONE_COLOUR]]
    assert len(grey) == 1 and np.ma.count(grey[0].get_array()) == none.sum()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["no wrinkles", "case failed"]
