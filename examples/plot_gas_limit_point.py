"""
Gas inflation through a limit point
===================================

Inflated by gas, a pre-stretched tube first needs more pressure for more volume, then
less: the pressure passes a maximum (a limit point), beyond which a pressure-controlled
tube would snap to a larger volume.  :func:`~wrinkle_casadi.follow` traces the path by
arclength continuation, so it turns around the limit point, locates it, and records where
the wrinkled band appears, moves and vanishes.
"""

import os

import matplotlib.pyplot as plt

import wrinkle_casadi as w

QUICK = os.environ.get("WRINKLE_CASADI_EXAMPLES_QUICK") == "1"  # a small size for tests and quick builds
NODES = 21 if QUICK else 81

case = w.Case(aspect=8, thickness=w.LinearThickness(0.5), delta=1.2, nodes=NODES)
membrane = w.Membrane(case, compiled=None)
branch = w.follow(membrane, "pressure", max_volume_ratio=7.0)

print(f"{len(branch)} points, ended by: {branch.termination}")
for limit in branch.limit_points:
    print(f"limit point ({limit['kind']}): pressure {limit['pressure']:.5f} at V/Vpre {limit['volume_ratio']:.4f}")
for event in branch.events:
    print(f"band event '{event['event']}' at pressure {event['pressure']:.4f}, V/Vpre {event['volume_ratio']:.4f}")

# %%
# The pressure against the volume, and the band along the path
# ------------------------------------------------------------
# :func:`~wrinkle_casadi.plot_load_path` marks the located limit point;
# :func:`~wrinkle_casadi.plot_band_map` shows the wrinkled part of the meridian at each
# point.

fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.5))
w.plot_load_path(branch, ax=left)
w.plot_band_map(branch, ax=right)
fig.tight_layout()

# %%
# Under volume control the same curve has no limit point: the pressure is an unknown and
# the volume grows monotonically, so a volume path passes the maximum without turning.
# Its ``to`` is the enclosed volume, ``V/Vpre`` times the pre-stretched volume.

volume_path = w.follow(membrane, "volume", to=6.0 * membrane.prestretch_volume)  # a volume, not V/Vpre
peak = int(volume_path.pressure.argmax())
print(f"volume path: largest pressure {volume_path.pressure[peak]:.5f} at V/Vpre "
      f"{volume_path.volume_ratio[peak]:.4f} (a sampled point, not located)")

plt.show()  # run as a script: the figures in windows (on a non-interactive backend, nothing)
