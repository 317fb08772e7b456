"""Five of the paper's studies on a coarse mesh (21 nodes): files written, and physics that could fail.

prestretch, medium, thickness, end_conditions, relaxed_vs_standard (docs/studies.md).
Each study runs once per module (about 15 s in all).
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from wrinkle_casadi import studies

NODES = ["--nodes", "21"]


def run(name: str, folder) -> tuple[dict, str]:
    module = studies.load(name)
    outdir = str(folder)
    summary = module.main(["--outdir", outdir, *NODES])
    return summary, outdir


def check_files(outdir: str, name: str, extra: tuple[str, ...]) -> None:
    for file in (name + ".json", *extra):
        path = os.path.join(outdir, file)
        assert os.path.isfile(path) and os.path.getsize(path) > 0, file
    pngs = [f for f in os.listdir(outdir) if f.endswith(".png")]
    assert pngs and all(os.path.getsize(os.path.join(outdir, f)) > 20_000 for f in pngs)
    with open(os.path.join(outdir, name + ".json"), encoding="utf-8") as handle:
        saved = json.load(handle)
    assert saved["claims"] and all(isinstance(v, str) and v for v in saved["claims"].values())


@pytest.fixture(scope="module")
def prestretch(tmp_path_factory):
    return run("prestretch", tmp_path_factory.mktemp("prestretch"))


def test_prestretch_files_and_limit_pressure_falls_with_delta(prestretch):
    summary, outdir = prestretch
    check_files(outdir, "prestretch", ("prestretch_limit_points.csv", "prestretch_paths.npz",
                                       "prestretch_paths.png", "prestretch_limit.png"))
    for label in ("uniform", "M = 0.5"):
        entries = {e["delta"]: e for e in summary["limit_points"][label]}
        pmax = [entries[d]["p_max"] for d in (1.0, 1.2, 1.5)]
        assert None not in pmax and pmax[0] > pmax[1] > pmax[2]
        # ... and the maximum moves to larger volumes, then out of the range
        vmax = [entries[d]["V_at_max"] for d in (1.0, 1.2, 1.5)]
        assert vmax[0] < vmax[1] < vmax[2]
        assert entries[2.5]["p_max"] is None and entries[2.0]["p_max"] is None
    uniform = {e["delta"]: e for e in summary["limit_points"]["uniform"]}
    thin = {e["delta"]: e for e in summary["limit_points"]["M = 0.5"]}
    assert thin[1.0]["p_max"] < 0.85 * uniform[1.0]["p_max"]  # the thin bottom gives way 20% earlier
    # every point checked against n = 1..64: the gas-carrying bands of M = 0.5 are unstable to folds
    assert "delta 1.5 unstable to folds" in summary["claims"]["folds_M0.5"]
    assert "delta 2 stable to folds (n = 1..64)" in summary["claims"]["folds_uniform"]


def test_verdicts_draw_each_segment_with_the_worse_end():
    from matplotlib.figure import Figure

    from wrinkle_casadi.studies import common

    verdict = common.verdicts([0, 0, 0, 1, 0, 0], [0, 12, 12, 0, 0, 0])
    assert verdict.tolist() == [0, 1, 1, 2, 0, 0]
    ax = Figure().subplots()
    common.draw_verdicts(ax, np.arange(6.0), np.arange(6.0), verdict, "k", "path")
    drawn = [(line.get_linestyle(), line.get_xdata().tolist()) for line in ax.lines if len(line.get_xdata())]
    # segments (0,1) and (1,2) take the fold verdict, (2,3) and (3,4) the axisymmetric one
    assert drawn == [("--", [0.0, 1.0, 2.0]), (":", [2.0, 3.0, 4.0]), ("-", [4.0, 5.0])]
    assert [line.get_label() for line in ax.lines if not len(line.get_xdata())] == ["path"]


@pytest.fixture(scope="module")
def medium(tmp_path_factory):
    return run("medium", tmp_path_factory.mktemp("medium"))


def test_medium_fluid_leaves_the_longer_band(medium):
    summary, outdir = medium
    check_files(outdir, "medium", ("medium_bands.csv", "medium.npz", "medium_profiles.png", "medium_bands.png"))
    starts = []
    for entry in summary["equal_volume"]:
        gas, fluid = entry["gas_band"], entry["fluid_band"]
        assert gas[1] == pytest.approx(1.0) and fluid[1] == pytest.approx(1.0)  # both at the thick top
        assert fluid[0] < gas[0] - 0.15
        # the band reaches down to (about) the fluid surface and not far below it
        assert entry["fluid_surface_Z_over_L"] - 0.1 < fluid[0] < entry["fluid_surface_Z_over_L"] + 0.02
        assert entry["fluid_enclosed_volume_ratio"] > entry["volume_ratio"]  # air above the surface
        starts.append(fluid[0])
    assert np.all(np.diff(starts) > 0)


@pytest.fixture(scope="module")
def thickness(tmp_path_factory):
    return run("thickness", tmp_path_factory.mktemp("thickness"))


def test_thickness_uniform_tense_and_gas_mirror_symmetry(thickness):
    summary, outdir = thickness
    check_files(outdir, "thickness", ("thickness_bands.csv", "thickness.npz", "thickness_bands.png"))
    paths = summary["paths"]
    assert paths["M1"]["gas"]["max_bands"] == 0 and paths["M1"]["fluid"]["max_bands"] == 0
    top, bottom = paths["M0.5"]["gas"]["bands_at_end"], paths["M1.5"]["gas"]["bands_at_end"]
    assert len(top) == 1 and len(bottom) == 1
    assert top[0]["end"] == pytest.approx(1.0) and bottom[0]["start"] == pytest.approx(0.0)
    assert 1 - top[0]["start"] == pytest.approx(bottom[0]["end"], abs=1e-6)  # M and 2 - M mirror each other
    # fluid breaks the symmetry: a thick bottom keeps two bands for a while, a thick top never
    assert paths["M1.5"]["fluid"]["max_bands"] >= 2 and paths["M0.5"]["fluid"]["max_bands"] == 1


@pytest.fixture(scope="module")
def end_conditions(tmp_path_factory):
    return run("end_conditions", tmp_path_factory.mktemp("end_conditions"))


def test_end_conditions_closed_tube_has_the_only_maximum(end_conditions):
    summary, outdir = end_conditions
    check_files(outdir, "end_conditions", ("end_conditions_paths.csv", "end_conditions.npz",
                                           "end_conditions_paths.png", "end_conditions_bands.png"))
    ends = summary["ends"]
    assert not ends["fixed"]["limit_points"] and not ends["dead"]["limit_points"]
    [limit] = ends["closed"]["limit_points"]
    assert limit["kind"] == "maximum" and 1.4 < limit["pressure"] < 1.6
    assert ends["fixed"]["top_end"] == pytest.approx(12.0)
    assert ends["dead"]["top_end"] > 13.0  # the pressure on the disk pushes the top up
    seed = ends["closed"]["seed"]
    assert seed["stable"] and seed["top_position"] < 8.0 and seed["residual_norm"] < 1e-9  # released, shorter than L
    pf, pd, pc = (ends[k]["profile"]["pressure"] for k in ("fixed", "dead", "closed"))
    assert pd < pf < pc


@pytest.fixture(scope="module")
def relaxed_vs_standard(tmp_path_factory):
    return run("relaxed_vs_standard", tmp_path_factory.mktemp("relaxed_vs_standard"))


def test_standard_compression_lies_inside_the_relaxed_band(relaxed_vs_standard):
    summary, outdir = relaxed_vs_standard
    check_files(outdir, "relaxed_vs_standard", ("relaxed_vs_standard_levels.csv", "relaxed_vs_standard_level6.npz",
                                                "relaxed_vs_standard_profile.png", "relaxed_vs_standard_levels.png"))
    at = summary["at_level"]
    assert at["standard_sigma2_min"] < -0.1 and at["relaxed_sigma2_min"] >= -1e-9
    assert at["compression_inside_band"] > 0.99 and 0.5 < at["band_covered"] < 0.95
    assert summary["zero_load"]["jaccard"] > 0.99
    for entry in summary["levels"]:
        assert entry["compression_inside_band"] > 0.99
        assert entry["potential_relaxed"] < entry["potential_standard"]  # W_R <= W and each minimises its own
    assert at["volume_standard"] > at["volume_relaxed"]
