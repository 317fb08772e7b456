"""
A ParaView export
=================

:meth:`~wrinkle_casadi.Result.to_vtk` revolves the deformed meridian into a surface and
writes it as a VTK XML ``UnstructuredGrid`` (``.vtu``) with point data (radius, height,
undeformed position, pressure) and cell data (stretches, tensions, stresses, thickness
and state: 0 tense, 1 hoop-wrinkled, 2 meridian-wrinkled, 3 slack).  ParaView opens it
directly.  Here the file is read back with the standard library alone and checked: its
number of points, and the volume it encloses against the result's.
"""

import os
import tempfile
import xml.etree.ElementTree as ElementTree

import matplotlib.pyplot as plt
import numpy as np

import wrinkle_casadi as w

QUICK = os.environ.get("WRINKLE_CASADI_EXAMPLES_QUICK") == "1"  # a small size for tests and quick builds
NODES = 21 if QUICK else 101
ANGLES = 64

case = w.Case(aspect=8, thickness=w.LinearThickness(0.5), delta=1.5, fluid_density=0.2, nodes=NODES)
result = w.Membrane(case, compiled=None).solve(w.Load("fluid-level", 8.0), modes=0)
folder = tempfile.TemporaryDirectory()
path = result.to_vtk(os.path.join(folder.name, "fill.vtu"), angles=ANGLES)
print(f"wrote {os.path.basename(path)}: {os.path.getsize(path)} bytes")

# %%
# Read it back
# ------------

piece = ElementTree.parse(path).getroot().find("UnstructuredGrid/Piece")
arrays = {a.get("Name"): np.array(a.text.split(), dtype=float) for a in piece.iter("DataArray") if a.get("Name")}
points = arrays["Points"].reshape(-1, 3)
quads = arrays["connectivity"].astype(int).reshape(-1, 4)
print(f"points: {piece.get('NumberOfPoints')} (nodes x angles = {NODES} x {ANGLES} = {NODES * ANGLES})")
print(f"cells: {piece.get('NumberOfCells')}; point data {sorted(a.get('Name') for a in piece.find('PointData'))}")
states, counts = np.unique(arrays["state"].astype(int), return_counts=True)
print("cells by state:", dict(zip(states.tolist(), counts.tolist())))

# %%
# The enclosed volume by the divergence theorem, ``V = (1/3) sum (x . n) dA`` over the
# surface's triangles and the top disk (the bottom disk lies in ``z = 0``).  The
# polygons around the circumference cut the circle's area by the factor
# ``sin(2 pi / angles) angles / (2 pi)``.

a, b, c, d = (points[quads[:, k]] for k in range(4))
signed = sum(np.einsum("ij,ij->i", p, np.cross(q, r)).sum() for p, q, r in ((a, b, c), (a, c, d))) / 6.0
top = points[NODES - 1::NODES]
top_area = 0.5 * abs(np.sum(top[:, 0] * np.roll(top[:, 1], -1) - np.roll(top[:, 0], -1) * top[:, 1]))
volume = abs(signed) + top[0, 2] * top_area / 3.0
polygon = np.sin(2 * np.pi / ANGLES) * ANGLES / (2 * np.pi)
print(f"volume of the file's surface: {volume:.6f}; the result's volume times the polygon factor: "
      f"{result.volume * polygon:.6f}; the result's volume: {result.volume:.6f}")

# %%
# The read-back points coloured by the pressure on the membrane (gas pressure plus the
# fluid's head), beside :func:`~wrinkle_casadi.plot_surface` of the result.

fig = plt.figure(figsize=(10, 5.5))
left = fig.add_subplot(1, 2, 1, projection="3d")
cloud = left.scatter(points[:, 0], points[:, 1], points[:, 2], c=arrays["pressure"], s=2, cmap="viridis")
left.set_box_aspect((np.ptp(points[:, 0]), np.ptp(points[:, 1]), np.ptp(points[:, 2])))
left.set_axis_off()
fig.colorbar(cloud, ax=left, shrink=0.6, label="pressure")
w.plot_surface(result, ax=fig.add_subplot(1, 2, 2, projection="3d"))

plt.show()  # run as a script: the figures in windows (on a non-interactive backend, nothing)
