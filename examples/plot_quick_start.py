"""
Quick start: a tube filled with a fluid
=======================================

The reference case of the README: the paper's geometry (``L = 8``) and linear thickness
law (``M = 0.5``, thicker at the top), pre-stretched axially by ``delta = 1.5`` and filled
with a fluid of dimensionless weight ``0.2`` to level 8.  A :class:`~wrinkle_casadi.Case`
describes the membrane, a :class:`~wrinkle_casadi.Membrane` builds its symbolic problem
and pre-stretched state once, and :meth:`~wrinkle_casadi.Membrane.solve` finds the
equilibrium under a :class:`~wrinkle_casadi.Load`.
"""

import os

import matplotlib.pyplot as plt

import wrinkle_casadi as w

QUICK = os.environ.get("WRINKLE_CASADI_EXAMPLES_QUICK") == "1"  # a small size for tests and quick builds
NODES = 21 if QUICK else 101

# %%
# Build the membrane and solve
# ----------------------------
# ``compiled=None`` compiles the kernels with the system's C compiler when there is one
# (cached, so later runs load them at once), as the command line does.

case = w.Case(aspect=8, thickness=w.LinearThickness(0.5), delta=1.5, fluid_density=0.2, nodes=NODES)
membrane = w.Membrane(case, compiled=None)
result = membrane.solve(w.Load("fluid-level", 8.0))

print(f"converged: {result.converged}")
print(f"volume ratio V/Vpre: {result.volume_ratio:.4f}")
print(f"fluid level: {result.fluid_level:.4f}")
for band in result.wrinkled:
    print(f"wrinkled ({band.kind}): Z/L from {band.start:.4f} to {band.end:.4f}")
print(f"stable: {result.stability.stable} ({result.stability.note})")

# %%
# The deformed meridian and the principal stretches
# -------------------------------------------------
# :func:`~wrinkle_casadi.plot_meridian` and :func:`~wrinkle_casadi.plot_stretches` draw on
# the axes they are given; the wrinkled band is shaded.

fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.5))
w.plot_meridian(result, ax=left)
w.plot_stretches(result, ax=right)
fig.tight_layout()

# %%
# Results are plain NumPy: they are saved as ``.npz`` and loaded without CasADi.

import tempfile  # noqa: E402

folder = tempfile.TemporaryDirectory()
path = os.path.join(folder.name, "fill.npz")
result.save(path)
again = w.Result.load(path)
print(f"loaded back: V/Vpre = {again.volume_ratio:.4f}, {len(again.wrinkled)} wrinkled interval(s)")

plt.show()  # run as a script: the figures in windows (on a non-interactive backend, nothing)
