"""ParaView output: the files read back, the revolved volume converges to V at second order, fields match."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.results.vtk import enclosed_volume, revolved


def read(path):
    """Points, connectivity and the data arrays of a .vtu file, parsed back."""
    tree = ET.parse(path)
    arrays = {}
    for node in tree.iter("DataArray"):
        kind = int if node.get("type") == "Int32" else float
        values = np.array([kind(v) for v in node.text.split()])
        components = int(node.get("NumberOfComponents"))
        arrays[node.get("Name")] = values.reshape(-1, components) if components > 1 else values
    return tree.find(".//Piece").attrib, arrays


@pytest.fixture(scope="module")
def filled():
    return w.Membrane(w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2)).solve(
        w.Load("fluid-level", 8.0), modes=0)


def test_the_surface_file_reads_back_with_the_result_fields(filled, tmp_path):
    path = filled.to_vtk(str(tmp_path / "fill.vtu"), angles=12)
    piece, arrays = read(path)
    nodes, elements = filled.nodes["r"].size, filled.elements["lambda1"].size
    assert int(piece["NumberOfPoints"]) == 12 * nodes and int(piece["NumberOfCells"]) == 12 * elements
    points = arrays["Points"]
    np.testing.assert_allclose(points[:nodes, 0], filled.nodes["r"], rtol=0, atol=1e-15)  # angle 0: (r, 0, z)
    np.testing.assert_allclose(points[:nodes, 2], filled.nodes["z"], rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.hypot(points[:, 0], points[:, 1]), np.tile(filled.nodes["r"], 12), rtol=1e-14)
    for name in ("lambda1", "lambda2", "T1", "T2", "sigma1", "sigma2", "thickness", "state"):
        np.testing.assert_array_equal(arrays[name][:elements], filled.elements[name])
    assert set(arrays["types"]) == {9} and arrays["offsets"][-1] == 4 * 12 * elements
    # the hydrostatic pressure: zero above the level, rho (zw - z) below
    head = 0.2 * np.maximum(8.0 - filled.nodes["z"], 0.0)
    np.testing.assert_allclose(arrays["pressure"][:nodes], head, rtol=1e-12, atol=1e-14)


def test_the_enclosed_volume_of_the_revolved_mesh_converges_to_v_at_second_order(filled):
    errors = []
    for angles in (16, 32, 64, 128):
        points, quads = revolved(filled.nodes["r"], filled.nodes["z"], angles)
        errors.append(abs(enclosed_volume(points, quads) - filled.volume) / filled.volume)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.05) and errors[-1] < 5e-4


def test_the_critical_mode_is_a_vector_field_of_wave_number_n(tmp_path):
    result = w.Membrane(w.Case(nodes=81, delta=1.5, thickness=w.LinearThickness(0.5))).solve(
        w.Load("volume-ratio", 1.5), modes=40)
    n = result.stability["critical_wave_number"]
    assert n
    _, arrays = read(result.to_vtk(str(tmp_path / "mode.vtu"), angles=4 * n))
    mode = arrays["mode"]
    nodes = result.nodes["r"].size
    # at angle 0 the mode is (a, 0, c); a quarter wave on (angle pi / (2 n)) its radial part vanishes
    np.testing.assert_allclose(mode[:nodes, 0], result.nodes["mode_a"], atol=1e-12)
    np.testing.assert_allclose(mode[:nodes, 2], result.nodes["mode_c"], atol=1e-12)
    quarter = mode[nodes:2 * nodes]
    theta = np.pi / (2 * n)
    radial = quarter[:, 0] * np.cos(theta) + quarter[:, 1] * np.sin(theta)
    np.testing.assert_allclose(radial, 0.0, atol=1e-12)


def test_a_path_is_written_as_frames_and_a_collection(tmp_path, capsys):
    from wrinkle_casadi.cli import main

    assert main(["path", "--nodes", "21", "--aspect", "4", "--delta", "1.2", "--to", "0.5", "--vtk",
                 str(tmp_path)]) == 0
    collection = ET.parse(tmp_path / "path.pvd")
    frames = [d.get("file") for d in collection.iter("DataSet")]
    times = [float(d.get("timestep")) for d in collection.iter("DataSet")]
    assert frames and times == list(range(len(frames)))  # the point index: it increases past a limit point
    loads = []
    for name in frames:
        piece, arrays = read(tmp_path / name)
        assert int(piece["NumberOfPoints"]) == 64 * 21 and set(arrays["state"]) <= {0, 1, 2, 3}
        assert np.ptp(arrays["load"]) == 0
        loads.append(arrays["load"][0])
    assert loads[0] == 0.0 and loads[-1] == pytest.approx(0.5)
    assert "path.pvd" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["solve", "--nodes", "21", "--pressure", "0.3", "--vtk", "{tmp}/missing/a.vtu"], "does not exist"),
    (["solve", "--nodes", "21", "--pressure", "0.3", "--vtk", "{tmp}/a.vtk"], "--vtk writes a .vtu file"),
    (["path", "--nodes", "21", "--to", "0.3", "--vtk", "{tmp}/missing"], "does not exist"),
])
def test_vtk_to_a_missing_folder_or_another_format_is_refused(tmp_path, capsys, argv, message):
    from wrinkle_casadi.cli import main

    assert main([a.replace("{tmp}", str(tmp_path)) for a in argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_the_csv_table_round_trips_the_node_and_element_fields(filled, tmp_path, monkeypatch):
    import csv
    import sys

    path = filled.to_csv(str(tmp_path / "fill.csv"))
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    nodes = [r for r in rows if r["kind"] == "node"]
    elements = [r for r in rows if r["kind"] == "element"]
    assert len(nodes) == filled.nodes["r"].size and len(elements) == filled.elements["lambda1"].size
    np.testing.assert_array_equal([float(r["r"]) for r in nodes], filled.nodes["r"])
    np.testing.assert_array_equal([float(r["sigma2"]) for r in elements], filled.elements["sigma2"])
    np.testing.assert_array_equal([int(r["state"]) for r in elements], filled.elements["state"])
    assert nodes[0]["lambda1"] == "" and elements[0]["r"] == ""
    monkeypatch.setitem(sys.modules, "pandas", None)  # pandas is optional: a one-line error without it
    with pytest.raises(w.InputError, match="to_dataframe needs pandas"):
        filled.to_dataframe()


def test_the_dataframe_holds_the_element_fields(filled):
    pytest.importorskip("pandas")
    frame = filled.to_dataframe()
    np.testing.assert_array_equal(frame["lambda2"].to_numpy(), filled.elements["lambda2"])
    with pytest.raises(w.InputError, match="kind must be elements or nodes"):
        filled.to_dataframe("faces")


def test_the_3d_view_colours_each_strip_by_its_state(filled, tmp_path, capsys):
    from matplotlib.colors import to_rgba

    from wrinkle_casadi.cli import main
    from wrinkle_casadi.plotting import KIND_COLOURS, plot_surface

    ax = plot_surface(filled, angles=9)
    [surface] = ax.collections
    colours = surface.get_facecolors()[:, :3]
    hoop = np.array(to_rgba(KIND_COLOURS["hoop"])[:3])
    assert (filled.elements["state"] == 1).any()
    # some faces are of the hoop band's colour (shaded), and the legend names the states present
    assert [t.get_text().split(" ")[0] for t in ax.get_legend().get_texts()] == ["tense", "hoop-wrinkled"]
    assert np.any(np.all(np.abs(colours - hoop * colours.max(axis=1, keepdims=True) / hoop.max()) < 0.2, axis=1))
    r, z = filled.nodes["r"], filled.nodes["z"]  # the view has no axes: its title gives the scale
    assert ax.get_title().splitlines()[1] == (f"height {z.max() - z.min():.3g}, largest radius {r.max():.3g} "
                                              "(units of A0)")
    from wrinkle_casadi.plotting import load_heading

    assert load_heading(filled) == (f"zw = {filled.loading['value']:.4g}, p = {filled.pressure:.4g}, "
                                    f"V/Vpre = {filled.volume_ratio:.4g}")
    # a result made from a state alone names its control but no value: the heading gives p and V/Vpre
    membrane = w.Membrane(w.Case(nodes=21))
    control, y, parameters, stats = membrane.equilibrium(w.Load("pressure", 0.3), solver="ipopt")
    bare = membrane.result(control, y, parameters, "ipopt", stats)
    assert "value" not in bare.loading
    assert load_heading(bare) == f"p = {bare.pressure:.4g}, V/Vpre = {bare.volume_ratio:.4g}"
    figure = tmp_path / "surface.png"
    assert main(["solve", "--nodes", "21", "--pressure", "0.3", "--plot3d", str(figure)]) == 0
    assert figure.stat().st_size > 10000
    assert main(["solve", "--nodes", "21", "--pressure", "0.3", "--plot3d", str(tmp_path / "s.xyz")]) == 2
    assert "--plot3d format must be one of" in capsys.readouterr().err


def test_written_tables_and_surfaces_have_the_permissions_of_an_ordinary_file(filled, tmp_path):
    import os

    umask = os.umask(0o022)
    try:
        for path in (filled.to_csv(str(tmp_path / "a.csv")), filled.to_vtk(str(tmp_path / "a.vtu"), angles=4)):
            assert os.stat(path).st_mode & 0o777 == 0o644  # as open() gives under this umask, not private
        assert not [p for p in os.listdir(tmp_path) if p.endswith(".tmp")]
    finally:
        os.umask(umask)
