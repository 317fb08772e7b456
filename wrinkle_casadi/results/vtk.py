r"""ParaView files: the revolved deformed surface of a result (``.vtu``) and of a path (``.pvd``).

The meridian ``(r_k, z_k)``, ``k = 0..N``, is revolved at ``angles`` equally spaced angles
``theta_j = 2 pi j / angles``: points ``(r cos theta, r sin theta, z)``, node ``k`` at
angle ``j`` being point ``j (N + 1) + k``, and one quadrilateral per element and angle
(VTK type 9), oriented with the outward normal.  The files are VTK XML
(``UnstructuredGrid``, ASCII), written to a temporary file and renamed.

Point data: ``radius``, ``height``, ``Z`` (the undeformed position), ``pressure`` (the
gas pressure plus the hydrostatic head ``rho max(zw - z, 0)`` of a fluid), and, when
the result holds a critical non-axisymmetric mode ``n``, ``mode``: the displacement
``a cos(n theta) e_r + b sin(n theta) e_theta + c cos(n theta) e_z`` (largest amplitude
1, as the result holds it).  Cell data, from each element: ``lambda1``, ``lambda2``,
``T1``, ``T2``, ``sigma1``, ``sigma2``, ``thickness`` and ``state`` (0 tense, 1
hoop-wrinkled, 2 meridian-wrinkled, 3 slack).

>>> import numpy as np
>>> points, quads = revolved(np.array([1.0, 1.0]), np.array([0.0, 2.0]), 4)
>>> points.shape, quads.tolist()[0]
((8, 3), [0, 2, 3, 1])
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..errors import InputError
from .files import unwritable, write_text

CELL_FIELDS = ("lambda1", "lambda2", "T1", "T2", "sigma1", "sigma2", "thickness", "state")
ANGLES = 64  # points around the circumference by default
VTK_QUAD = 9


def revolved(r: np.ndarray, z: np.ndarray, angles: int) -> tuple[np.ndarray, np.ndarray]:
    """Points ``(angles (N + 1), 3)`` and quadrilaterals ``(angles N, 4)`` of the revolved meridian."""
    nodes = r.size
    theta = 2 * np.pi * np.arange(angles) / angles
    x = r[None, :] * np.cos(theta)[:, None]
    y = r[None, :] * np.sin(theta)[:, None]
    points = np.column_stack([x.ravel(), y.ravel(), np.tile(z, angles)])
    j, k = np.meshgrid(np.arange(angles), np.arange(nodes - 1), indexing="ij")
    nxt = (j + 1) % angles
    # (k, j) -> (k, j+1) -> (k+1, j+1) -> (k+1, j): outward for a meridian going up
    quads = np.stack([j * nodes + k, nxt * nodes + k, nxt * nodes + k + 1, j * nodes + k + 1], axis=-1)
    return points, quads.reshape(-1, 4)


def enclosed_volume(points: np.ndarray, quads: np.ndarray) -> float:
    """The volume the revolved surface and its two end disks enclose (divergence theorem).

    With ``F = (x, y, 0)/2``, ``div F = 1`` and ``F`` has no flux through the disks; each
    quadrilateral is split into two triangles, on which ``F`` is linear.
    """
    total = 0.0
    for a, b, c in ((0, 1, 2), (0, 2, 3)):
        p, q, s = points[quads[:, a]], points[quads[:, b]], points[quads[:, c]]
        normal = 0.5 * np.cross(q - p, s - p)  # area times the unit normal
        centroid = (p + q + s) / 3
        total += float(np.sum(0.5 * (centroid[:, 0] * normal[:, 0] + centroid[:, 1] * normal[:, 1])))
    return total


def _array(name: str, values: np.ndarray, components: int = 1) -> str:
    kind = "Int32" if np.issubdtype(values.dtype, np.integer) else "Float64"
    text = " ".join(str(int(v)) if kind == "Int32" else repr(float(v)) for v in np.ravel(values))
    return (f'<DataArray type="{kind}" Name="{name}" NumberOfComponents="{components}" format="ascii">'
            f"{text}</DataArray>")


def check_target(path: str, suffix: str, flag: str) -> None:
    """A file name with ``suffix`` in a folder that exists and can be written (one-line errors)."""
    if not path.endswith(suffix):
        raise InputError(f"{flag} writes a {suffix} file, got {path!r}")
    check_folder(os.path.dirname(os.path.abspath(path)), flag)


def check_folder(folder: str, flag: str) -> None:
    """An existing folder that takes new files, or a one-line error naming ``flag``."""
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise InputError(f"{flag}: {folder!r} is a file: give a folder")
    if not os.path.isdir(folder):
        raise InputError(f"{flag}: folder {folder!r} does not exist (give an existing folder)")
    reason = unwritable(folder)
    if reason is not None:
        raise InputError(f"{flag}: folder {folder!r} is not writable ({reason})")


def surface_fields(result: Any, angles: int) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    """Points, quadrilaterals, point data and cell data of a result's revolved surface."""
    nodes, elements = result.nodes, result.elements
    r, z = np.asarray(nodes["r"], dtype=float), np.asarray(nodes["z"], dtype=float)
    points, quads = revolved(r, z, angles)
    pressure = np.full(r.size, float(result.pressure or 0.0))
    density = result.case.get("fluid_density") or 0.0
    if result.fluid_level is not None and density:
        pressure += density * np.maximum(float(result.fluid_level) - z, 0.0)
    point_data = {"radius": np.tile(r, angles), "height": np.tile(z, angles), "Z": np.tile(nodes["Z"], angles),
                  "pressure": np.tile(pressure, angles)}
    if "mode_a" in nodes:
        n = int(result.stability["critical_wave_number"])
        theta = np.repeat(2 * np.pi * np.arange(angles) / angles, r.size)
        a, b, c = (np.tile(np.asarray(nodes[f"mode_{k}"], dtype=float), angles) for k in "abc")
        radial, hoop = a * np.cos(n * theta), b * np.sin(n * theta)
        point_data["mode"] = np.column_stack([radial * np.cos(theta) - hoop * np.sin(theta),
                                              radial * np.sin(theta) + hoop * np.cos(theta),
                                              c * np.cos(n * theta)])
    cell_data = {name: np.tile(np.asarray(elements[name]), angles) for name in CELL_FIELDS if name in elements}
    return points, quads, point_data, cell_data


def vtu_text(points: np.ndarray, quads: np.ndarray, point_data: dict, cell_data: dict) -> str:
    """The VTK XML ``UnstructuredGrid`` document of a surface."""
    def data(fields: dict) -> str:
        return "".join(_array(name, values, values.shape[1] if values.ndim == 2 else 1)
                       for name, values in fields.items())

    offsets = 4 * np.arange(1, quads.shape[0] + 1)
    return ('<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">'
            f'<UnstructuredGrid><Piece NumberOfPoints="{points.shape[0]}" NumberOfCells="{quads.shape[0]}">'
            f"<PointData>{data(point_data)}</PointData><CellData>{data(cell_data)}</CellData>"
            f"<Points>{_array('Points', points, 3)}</Points>"
            f"<Cells>{_array('connectivity', quads.astype(np.int64))}{_array('offsets', offsets)}"
            f"{_array('types', np.full(quads.shape[0], VTK_QUAD, dtype=np.int64))}</Cells>"
            "</Piece></UnstructuredGrid></VTKFile>\n")


def write_vtu(result: Any, path: str, angles: int = ANGLES) -> str:
    """Write a result's revolved deformed surface to ``path`` (``.vtu``) and return it."""
    check_target(path, ".vtu", "--vtk")
    if not (isinstance(angles, int) and angles >= 3):
        raise InputError(f"angles must be an integer of at least 3, got {angles!r}")
    write_text(path, vtu_text(*surface_fields(result, angles)))
    return path


def write_pvd(frames: list[tuple[float, str]], path: str) -> str:
    """A ParaView collection of ``(time, .vtu file)`` frames (file names relative to ``path``)."""
    folder = os.path.dirname(os.path.abspath(path))
    items = "".join(f'<DataSet timestep="{t!r}" group="" part="0" file="{os.path.relpath(f, folder)}"/>'
                    for t, f in frames)
    write_text(path, '<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0">'
                        f"<Collection>{items}</Collection></VTKFile>\n")
    return path


def branch_frame(branch: Any, k: int, angles: int) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    """Points, quadrilaterals and fields of point ``k`` of a path: the geometry, the stretches and states.

    A path keeps the meridian of each point, not its stresses: the cell data are the
    stretches ``lambda1 = |dx/dZ|``, ``lambda2 = r_mid`` of each element and their state.
    """
    from .wrinkles import classify

    r, z = np.asarray(branch.arrays["r"][k], dtype=float), np.asarray(branch.arrays["z"][k], dtype=float)
    grid = np.linspace(0.0, float(branch.case["aspect"]), r.size)
    points, quads = revolved(r, z, angles)
    l1 = np.hypot(np.diff(r), np.diff(z)) / np.diff(grid)
    l2 = 0.5 * (r[1:] + r[:-1])
    pressure = np.full(r.size, float(branch.arrays["pressure"][k]))
    level = branch.arrays["fluid_level"][k]
    density = branch.case.get("fluid_density") or 0.0
    if density and level is not None and np.isfinite(level):
        pressure += density * np.maximum(float(level) - z, 0.0)
    point_data = {"radius": np.tile(r, angles), "height": np.tile(z, angles), "Z": np.tile(grid, angles),
                  "pressure": np.tile(pressure, angles)}
    cell_data = {"lambda1": np.tile(l1, angles), "lambda2": np.tile(l2, angles),
                 "state": np.tile(classify(l1, l2).astype(np.int64), angles)}
    return points, quads, point_data, cell_data


def write_path(branch: Any, folder: str, angles: int = ANGLES) -> str:
    """Write one ``.vtu`` a point of a path into ``folder`` and ``path.pvd``, its collection.

    The collection's time is the point's index along the path (the load turns back at a
    limit point, and ParaView orders frames by time); each frame holds its load as the
    point field ``load``.
    """
    check_folder(folder, "--vtk")
    frames = []
    for k in range(len(branch.arrays["load"])):
        name = os.path.join(folder, f"point_{k:04d}.vtu")
        points, quads, point_data, cell_data = branch_frame(branch, k, angles)
        point_data["load"] = np.full(points.shape[0], float(branch.arrays["load"][k]))
        write_text(name, vtu_text(points, quads, point_data, cell_data))
        frames.append((float(k), name))
    return write_pvd(frames, os.path.join(folder, "path.pvd"))
