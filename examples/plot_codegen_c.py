"""
Generated C code, called from a C program
=========================================

:func:`~wrinkle_casadi.export_code` writes the residual, its band Jacobian and the energy
of a case as plain C (CasADi's code generator, with its standard calling interface), a
manifest of the inputs and outputs, and a small check program.  Here the C is compiled
with ``gcc`` and called from a C program of our own that reads the unknowns and the
parameter vector from a text file and prints the residual; its output is compared with
the same function evaluated in Python.
"""

import json
import os
import shutil
import subprocess
import tempfile

import matplotlib.pyplot as plt
import numpy as np

import wrinkle_casadi as w

QUICK = os.environ.get("WRINKLE_CASADI_EXAMPLES_QUICK") == "1"  # a small size for tests and quick builds
NODES = 21 if QUICK else 81

case = w.Case(aspect=8, thickness=w.LinearThickness(0.5), delta=1.5, nodes=NODES)
membrane = w.Membrane(case)
folder = tempfile.TemporaryDirectory()
out = folder.name

# %%
# Export and the package's own check
# ----------------------------------
# With ``compile=True`` the export builds a shared library, compares every function
# through ``casadi.external`` with the in-memory one, and builds and runs ``main.c``,
# which prints the infinity norm of the residual at a reference input.

manifest = w.export_code(membrane, "pressure", out, compile=True)
print("files:", sorted(name for name in os.listdir(out) if not name.startswith("lib")))
print("functions:", [f["name"] for f in manifest["functions"]])
print(f"C source: {manifest['c_bytes']} bytes for {NODES} nodes")
print(f"largest relative difference, library against CasADi: {manifest['compiled_check']['max_relative_difference']:.1e}")
print(f"check program's residual norm: {manifest['check_program_output']!r}")
print(f"Python's residual norm:        {manifest['reference']['residual_norm_inf']!r}")

# %%
# A C program of our own
# ----------------------
# ``residual_pressure(arg, res, iw, w, mem)`` takes pointers to its inputs ``y`` (the
# unknowns) and ``parameters``, and writes the residual; ``residual_pressure_work`` gives
# the sizes of the work arrays.  The program reads both inputs from ``input.txt``.

n_y = manifest["functions"][0]["inputs"][0]["rows"]
n_p = manifest["functions"][0]["inputs"][1]["rows"]
program = f"""
#include <stdio.h>
#include <stdlib.h>
#include "wrinkle.h"

int main(void) {{
  casadi_real y[{n_y}], p[{n_p}], residual[{n_y}];
  FILE* in = fopen("input.txt", "r");
  for (int i = 0; i < {n_y}; ++i) if (fscanf(in, "%lf", &y[i]) != 1) return 2;
  for (int i = 0; i < {n_p}; ++i) if (fscanf(in, "%lf", &p[i]) != 1) return 2;
  fclose(in);
  casadi_int n_arg, n_res, n_iw, n_w;
  residual_pressure_work(&n_arg, &n_res, &n_iw, &n_w);
  const casadi_real** arg = malloc(n_arg * sizeof(casadi_real*));
  casadi_real** res = malloc(n_res * sizeof(casadi_real*));
  casadi_int* iw = malloc((n_iw > 0 ? n_iw : 1) * sizeof(casadi_int));
  casadi_real* w = malloc((n_w > 0 ? n_w : 1) * sizeof(casadi_real));
  arg[0] = y; arg[1] = p; res[0] = residual;
  if (residual_pressure(arg, res, iw, w, 0)) return 1;
  for (int i = 0; i < {n_y}; ++i) printf("%.17g\\n", residual[i]);
  return 0;
}}
"""
with open(os.path.join(out, "evaluate.c"), "w") as handle:
    handle.write(program)
compiler = os.environ.get("CC") or shutil.which("gcc") or "cc"
subprocess.run([compiler, "-O2", "-o", "evaluate", "evaluate.c", "wrinkle.c", "-lm"], cwd=out, check=True)

# %%
# The input: the reference state of the manifest with a perturbation of the unknowns, at
# a pressure of 0.3.

reference = manifest["reference"]
y = np.array(reference["y"]) + 0.01 * np.sin(np.arange(n_y))
parameters = membrane.parameters(pressure=0.3)
np.savetxt(os.path.join(out, "input.txt"), np.concatenate([y, parameters]), fmt="%.17g")
printed = subprocess.run([os.path.join(out, "evaluate")], cwd=out, capture_output=True, text=True, check=True).stdout
from_c = np.array(printed.split(), dtype=float)

from_python = np.asarray(membrane.problem.residual_function("pressure")(y, parameters)).ravel()
difference = float(np.max(np.abs(from_c - from_python)) / np.max(np.abs(from_python)))
print(f"{from_c.size} residual entries; largest relative difference, C against Python: {difference:.1e}")
with open(os.path.join(out, "manifest.json")) as handle:
    print("the manifest's first unknowns:", json.load(handle)["unknowns"][:4])

# %%
# The residual from C and from Python, entry by entry.

fig, ax = plt.subplots(figsize=(7, 4))
ax.plot(from_python, "o", ms=6, mfc="none", label="Python (CasADi Function)")
ax.plot(from_c, ".", ms=4, label="C program")
ax.set_xlabel("entry of the residual (unknown)")
ax.set_ylabel("residual")
ax.legend()
fig.tight_layout()

plt.show()  # run as a script: the figures in windows (on a non-interactive backend, nothing)
