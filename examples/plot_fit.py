"""
Fitting the model to measurements
=================================

:func:`~wrinkle_casadi.fit` fits material constants, the thickness law ``M``, the
pre-stretch ``delta`` (and ``c1_mpa`` with dimensional data) to measured points, with
standard errors from the exact Jacobian at the optimum.  Here the "measurements" are
pressure-volume points of a gas-inflated tube computed by the model itself
(:func:`~wrinkle_casadi.synthetic_data`) with Gaussian noise, and the Mooney-Rivlin
``alpha`` and ``M`` are recovered from poor first values.
"""

import os

import numpy as np

import wrinkle_casadi as w

QUICK = os.environ.get("WRINKLE_CASADI_EXAMPLES_QUICK") == "1"  # a small size for tests and quick builds
NODES = 21 if QUICK else 41


def tube(alpha, m):
    return w.Case(nodes=NODES, aspect=8, delta=1.2, thickness=w.LinearThickness(m), material=w.MooneyRivlin(alpha))


TRUE = {"alpha": 0.1, "M": 0.7}
volumes = np.linspace(1.3, 8.0, 8 if QUICK else 14)
data = w.synthetic_data(tube(TRUE["alpha"], TRUE["M"]), None, volumes, noise=0.003, seed=2)
print(f"{data.points} points of kind {data.kind!r}, V/Vpre {volumes[0]} to {volumes[-1]}")

# %%
# The fit from ``alpha = 0.3``, ``M = 0.4``.  ``M`` and ``2 - M`` give the same gas curve
# (the tube is symmetric), so ``M`` is bounded to one side.

found = w.fit(tube(0.3, 0.4), data, ["alpha", "M"], bounds={"M": (0.2, 0.99)})
summary = found.summary()
print(f"converged: {found.converged} by the {found.method} route, {found.iterations} iterations")
for name, value in found.parameters.items():
    error = summary["standard_errors"][name]
    print(f"{name}: {value:.5f} +- {error:.5f} (true {TRUE[name]})")
print(f"rms misfit: {summary['rms']:.2e}, identifiable: {summary['identifiable']}")

# %%
# The data, the fitted curve, its wrinkled band and the residuals
# ---------------------------------------------------------------
# :func:`~wrinkle_casadi.plot_fit` draws them from the fit and the volume-controlled path
# at the fitted values (:meth:`~wrinkle_casadi.FitResult.curve`).

figure = w.plot_fit(found, found.curve())
