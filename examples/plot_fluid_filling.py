"""
Filling with a fluid
====================

A tube filled with a heavy fluid bulges at the bottom, where the hydrostatic pressure is
largest.  With the fluid volume prescribed (``fluid-volume`` control, the level an
unknown) :func:`~wrinkle_casadi.follow` traces the filling from an empty tube, here
until the fluid's volume is three times the pre-stretched volume ``Vpre`` (``to`` is a
volume; twice at the quick size).  The table printed below follows the wrinkled band (hoop compression) as the
fluid rises.
"""

import os

import matplotlib.pyplot as plt
import numpy as np

import wrinkle_casadi as w

QUICK = os.environ.get("WRINKLE_CASADI_EXAMPLES_QUICK") == "1"  # a small size for tests and quick builds
NODES = 21 if QUICK else 81

case = w.Case(aspect=8, thickness=w.LinearThickness(0.5), delta=1.5, fluid_density=0.2, nodes=NODES)
membrane = w.Membrane(case, compiled=None)
branch = w.follow(membrane, "fluid-volume", to=(2.0 if QUICK else 3.0) * membrane.prestretch_volume)

print(f"{len(branch)} points, ended by: {branch.termination}")
print(f"last point: fluid level {branch.fluid_level[-1]:.4f}, V/Vpre {branch.volume_ratio[-1]:.4f}")
for event in branch.events:
    print(f"band event '{event['event']}' at fluid level {event['fluid_level']:.4f}")
print("fluid volume / Vpre   level   V/Vpre   wrinkled (Z/L)")
for k in np.linspace(0, len(branch) - 1, 7).round().astype(int):
    bands = ", ".join(f"{b.kind} {b.start:.3f}-{b.end:.3f}" for b in branch.wrinkled[k]) or "none"
    print(f"{branch.arrays['load'][k] / branch.prestretch_volume:17.3f} {branch.fluid_level[k]:7.3f} "
          f"{branch.volume_ratio[k]:8.4f}   {bands}")

# %%
# The level against the fluid volume, and the band along the path
# ----------------------------------------------------------------

fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.5))
w.plot_load_path(branch, ax=left)
w.plot_band_map(branch, ax=right)
fig.tight_layout()

# %%
# The state at one level: a single solve with the level prescribed, its meridian drawn
# with the fluid surface.

result = membrane.solve(w.Load("fluid-level", 6.0), modes=0)
print(f"level 6: V/Vpre {result.volume_ratio:.4f}, fluid volume ratio {result.fluid_volume_ratio:.4f}")
fig, ax = plt.subplots(figsize=(5, 5))
w.plot_meridian(result, ax=ax)

plt.show()  # run as a script: the figures in windows (on a non-interactive backend, nothing)
