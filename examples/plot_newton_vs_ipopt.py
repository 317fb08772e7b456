"""
Newton against Ipopt
====================

An equilibrium is a stationary point of the total potential.  ``solver="newton"`` steps
the load with Newton iterations of a CasADi rootfinder on the residual (the gradient);
``solver="ipopt"`` minimises the potential with Ipopt.  Both use the exact sparse Hessian
that CasADi derives from the symbolic energy.  On a stable equilibrium, a minimum, they
agree to the solvers' tolerances.
"""

import os
import time

import matplotlib.pyplot as plt
import numpy as np

import wrinkle_casadi as w

QUICK = os.environ.get("WRINKLE_CASADI_EXAMPLES_QUICK") == "1"  # a small size for tests and quick builds
NODES = 21 if QUICK else 101

case = w.Case(aspect=8, thickness=w.LinearThickness(0.5), delta=1.5, fluid_density=0.2, nodes=NODES)
membrane = w.Membrane(case, compiled=None)
load = w.Load("fluid-level", 8.0)

results = {}
for solver in ("newton", "ipopt"):
    began = time.perf_counter()
    results[solver] = membrane.solve(load, solver=solver, modes=0)
    seconds = time.perf_counter() - began
    r = results[solver]
    print(f"{solver:>6}: V/Vpre {r.volume_ratio:.10f}, strain energy {r.energy:.10f}, "
          f"residual {r.residual_norm:.2e}, {seconds:.2f} s")

newton, ipopt = results["newton"], results["ipopt"]
radius_difference = float(np.max(np.abs(newton.nodes["r"] - ipopt.nodes["r"])))
print(f"largest difference of the nodal radii: {radius_difference:.2e}")
print(f"difference of V/Vpre: {abs(newton.volume_ratio - ipopt.volume_ratio):.2e}")

# %%
# The two meridians, and the difference of the radii node by node
# ---------------------------------------------------------------

fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4.5))
for name, style in (("newton", "-"), ("ipopt", "--")):
    left.plot(results[name].nodes["r"], results[name].nodes["z"], style, label=name)
left.set_xlabel("r / A0")
left.set_ylabel("z / A0")
left.set_aspect("equal")
left.legend()
right.semilogy(np.abs(newton.nodes["r"] - ipopt.nodes["r"]) + 1e-18, ".")
right.set_xlabel("node")
right.set_ylabel("|r_newton - r_ipopt|")
fig.tight_layout()

plt.show()  # run as a script: the figures in windows (on a non-interactive backend, nothing)
