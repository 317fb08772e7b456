"""
Non-axisymmetric modes
======================

The relaxed energy averages over fine wrinkles, so an axisymmetric equilibrium can still
be unstable against folds with ``n`` waves around the circumference.  With ``modes=N``,
:meth:`~wrinkle_casadi.Membrane.solve` assembles the stiffness ``K_n`` of each wave number
``n = 1..N`` and reports the lowest eigenvalue of each: a negative one is an unstable
wave number, the smallest such ``n`` the critical one.  A gas-inflated tube whose
wrinkled band carries the pressure is compared with a fluid-filled tube whose band lies
above the fluid surface.
"""

import os

import matplotlib.pyplot as plt

import wrinkle_casadi as w

QUICK = os.environ.get("WRINKLE_CASADI_EXAMPLES_QUICK") == "1"  # a small size for tests and quick builds
NODES = 41 if QUICK else 81  # the critical n of the gas state is the same on both
MODES = 32 if QUICK else 64

gas = w.Membrane(w.Case(aspect=8, thickness=w.LinearThickness(0.5), delta=1.5, nodes=NODES), compiled=None)
fluid = w.Membrane(w.Case(aspect=8, thickness=w.LinearThickness(0.5), delta=1.5, fluid_density=0.2, nodes=NODES),
                   compiled=None)
results = {"gas, V/Vpre = 1.2": gas.solve(w.Load("volume-ratio", 1.2), modes=MODES),
           "fluid, level 8": fluid.solve(w.Load("fluid-level", 8.0), modes=MODES)}

for name, result in results.items():
    s = result.stability
    lowest = min(s.lowest_eigenvalues, key=lambda e: e["eigenvalue"])
    print(f"{name}: stable {s.stable}, critical n {s.critical_wave_number}, "
          f"{len(s.unstable_wave_numbers)} unstable wave numbers of {s.modes_checked}, "
          f"lowest eigenvalue {lowest['eigenvalue']:.4f} at n = {lowest['n']}")
    print(f"    bands: {[(b.kind, round(b.start, 3), round(b.end, 3)) for b in result.wrinkled]}")

# %%
# The lowest eigenvalue against the wave number
# ---------------------------------------------
# :func:`~wrinkle_casadi.plot_wave_eigenvalues` fills the unstable wave numbers red.

fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
for ax, (name, result) in zip(axes, results.items()):
    w.plot_wave_eigenvalues(result, ax=ax)
    ax.set_title(name, fontsize=10)
fig.tight_layout()

# %%
# The critical mode of the gas-inflated tube: its amplitudes along the meridian, with the
# wrinkled band shaded.

fig, ax = plt.subplots(figsize=(6, 4))
w.plot_mode_shape(results["gas, V/Vpre = 1.2"], ax=ax)
fig.tight_layout()

plt.show()  # run as a script: the figures in windows (on a non-interactive backend, nothing)
