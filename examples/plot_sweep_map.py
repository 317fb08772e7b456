"""
A sweep and its map
===================

:func:`~wrinkle_casadi.run_sweep` runs one path (or one solve) per case of a grid, in
local processes or on a Dask cluster, writes each case's file as soon as it is done and a
summary with one row per case; with xarray installed the summary is also ``sweep.nc``, an
``xarray.Dataset`` with one dimension per swept key.  Here a small grid of thickness laws
``M`` and pre-stretches ``delta`` is filled with a fluid, and the map shows where the
wrinkled band starts when the fluid has doubled the volume (``V/Vpre = 2``).
"""

import os
import tempfile

import matplotlib.pyplot as plt

import wrinkle_casadi as w
from wrinkle_casadi.sweep import load

QUICK = os.environ.get("WRINKLE_CASADI_EXAMPLES_QUICK") == "1"  # a small size for tests and quick builds
NODES = 21 if QUICK else 41

spec = {
    "base": {"aspect": 8, "nodes": NODES, "fluid_density": 0.2},
    "grid": {"delta": [1.2, 1.5] if QUICK else [1.2, 1.35, 1.5, 1.65, 1.8],
             "M": [0.5, 0.75] if QUICK else [0.5, 0.625, 0.75, 0.875, 1.0]},
    "run": {"kind": "path", "control": "fluid-level", "max_volume_ratio": 2.5, "at_volume_ratio": [2.0]},
}
folder = tempfile.TemporaryDirectory()
report = w.run_sweep(spec, folder.name, workers=1)
print(f"{len(report.computed)} cases computed, {len(report.failed)} failed, {report.wall_seconds:.1f} s")
print("files:", sorted(os.listdir(folder.name)))

# %%
# The dataset
# -----------
# :func:`wrinkle_casadi.sweep.load` reads ``sweep.nc``: the summary's columns are its
# variables over the grid's dimensions; a quantity at the named loads of the paths
# (``at_volume_ratio``) has one more dimension, ``volume_ratio``, the named values.

dataset = load(folder.name)
print(dict(dataset.sizes))
start = dataset["band_start@volume_ratio"].sel(volume_ratio=2.0)
print(start.round(4).to_pandas())
flat = dataset["band_extent@volume_ratio"].sel(volume_ratio=2.0).stack(case_=("delta", "M"))
print("no band at V/Vpre = 2:", [(float(d), float(m)) for (d, m), e in zip(flat["case_"].values, flat.values) if e == 0])

# %%
# The map: where the band starts at ``V/Vpre = 2``; a blank cell is a case without a band
# there (a wrinkled length ``band_extent`` of 0, listed above).

fig, ax = plt.subplots(figsize=(6, 4.5))
mesh = ax.pcolormesh(dataset["M"], dataset["delta"], start, shading="nearest", cmap="viridis")
fig.colorbar(mesh, ax=ax, label="band start Z/L at V/Vpre = 2")
ax.set_xlabel("M (thickness law)")
ax.set_ylabel("delta (axial pre-stretch)")
ax.set_title("fluid filling: start of the wrinkled band", fontsize=10)
fig.tight_layout()

plt.show()  # run as a script: the figures in windows (on a non-interactive backend, nothing)
