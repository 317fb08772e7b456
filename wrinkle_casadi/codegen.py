"""Export the residual, its Jacobian and the energy of a case as C code (CasADi code generator).

``export(membrane, control, folder)`` writes

* ``wrinkle.c`` / ``wrinkle.h``: the functions ``residual_<control>``, ``band_<control>``
  (the Jacobian in LAPACK band storage, plus its border for the volume controls) and
  ``energy_<control>``, with CasADi's standard C interface (``*_work``, ``*_sparsity_in``
  and so on);
* ``manifest.json``: every function with its inputs and outputs (sizes and meaning), the
  ordering of the unknowns, the layout of the parameter vector, a reference input with
  the outputs computed in Python, and the build line of the check program;
* ``reference.h`` and ``main.c``: a small C program that evaluates the residual at the
  reference input and prints its infinity norm (``gcc -O2 -o check main.c wrinkle.c -lm``).

With ``compile=True`` a shared library is built and every function is checked through
``casadi.external`` against the in-memory function on random inputs near the reference.
The generated C does not grow with the mesh: the element and node kernels appear once,
inside loops.
"""

from __future__ import annotations

import json
import os
import subprocess

import casadi as ca
import numpy as np

from .discretisation.compiled import PORTABLE_FLAGS, build, compiler, generate
from .errors import InputError
from .membrane import Membrane, versions
from .model.controls import Control, control_of

BUILD_LINE = "gcc -O2 -o check main.c wrinkle.c -lm"

MEANING = {
    "y": "unknowns: nodal r, z of the free nodes, node by node (see 'unknowns'), then the pressure "
         "(volume control) or the fluid level (fluid-volume control)",
    "parameters": "parameter vector (see 'parameter_layout')",
    "direction": "direction in the parameter vector",
    "residual": "gradient of the stationary function L with respect to y",
    "band": "Jacobian of the residual in band storage: band[3 + d, j] = J[j + d, j], d = -3..3 (row-major 7 x n "
            "in CasADi's column-major layout: entry (i, j) at index i + 7 j)",
    "border": "last column of the Jacobian above its diagonal (volume controls; empty otherwise)",
    "corner": "last diagonal entry of the Jacobian (volume controls; empty otherwise)",
    "potential": "total potential Pi = U - p V - rho Fl + E(z_N), with E the top support's energy (-F z_N for a "
                 "dead force, 0 for a fixed top)",
    "internal": "strain energy U",
    "volume": "volume between the end disks (frustum sum)",
    "fluid_volume": "fluid volume below the level",
}


def _unknown_names(membrane: Membrane, control: Control) -> list[str]:
    names = []
    for dof in membrane.problem.free:
        node, component = divmod(int(dof), 2)
        names.append(f"{'rz'[component]}_{node}")
    if control.constrained:
        names.append(control.unknown_symbol)
    return names


def reference_input(membrane: Membrane, control: str | Control) -> tuple[np.ndarray, np.ndarray]:
    """The reference input of the manifest: the pre-stretched state with a moderate load.

    The load (pressure 0.1, level half the top height, volume ``1.1 Vpre``, fluid volume
    ``0.5 Vpre``) makes the residual nonzero, so the check program has something to print.

    Parameters
    ----------
    membrane : Membrane
        The membrane.
    control : str or Control
        The control.

    Returns
    -------
    y : numpy.ndarray
        The unknowns (with the pressure or level of a constrained control).
    parameters : numpy.ndarray
        The parameter vector.
    """
    control = control_of(control)
    vpre, top = membrane.prestretch_volume, membrane.prestretch.top_position
    moderate = {"pressure": 0.1, "level": 0.5 * top, "volume": 1.1 * vpre, "fluid_volume": 0.5 * vpre}
    y = membrane.start(control)
    params = membrane.parameters(**{control.parameter: moderate[control.parameter]})
    if control.constrained:
        y[-1] = moderate[control.unknown]
    return y, params


def _describe(function: ca.Function) -> dict:
    def io(names, sparsity):
        return [{"name": n, "rows": sparsity(i).size1(), "columns": sparsity(i).size2(), "nonzeros": sparsity(i).nnz(),
                 "meaning": MEANING.get(n, "")} for i, n in enumerate(names)]

    return {"name": function.name(), "inputs": io(function.name_in(), function.sparsity_in),
            "outputs": io(function.name_out(), function.sparsity_out)}


def _c_array(name: str, values: np.ndarray) -> str:
    body = ",\n  ".join(", ".join(f"{v:.17g}" for v in values[k : k + 4]) for k in range(0, values.size, 4))
    return f"static const casadi_real {name}[{values.size}] = {{\n  {body}\n}};\n"


MAIN_C = r"""/* Evaluate {function} at the reference input of manifest.json and print the
   infinity norm of the residual.  Build: {build} */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "wrinkle.h"
#include "reference.h"

int main(void) {{
  casadi_int n_arg, n_res, n_iw, n_w;
  if ({function}_work(&n_arg, &n_res, &n_iw, &n_w)) return 1;
  const casadi_real** arg = malloc(n_arg * sizeof(casadi_real*));
  casadi_real** res = malloc(n_res * sizeof(casadi_real*));
  casadi_int* iw = malloc((n_iw > 0 ? n_iw : 1) * sizeof(casadi_int));
  casadi_real* w = malloc((n_w > 0 ? n_w : 1) * sizeof(casadi_real));
  casadi_real residual[{n}];
  arg[0] = reference_y;
  arg[1] = reference_parameters;
  res[0] = residual;
  if ({function}(arg, res, iw, w, 0)) return 1;
  casadi_real norm = 0;
  for (int i = 0; i < {n}; ++i) norm = fmax(norm, fabs(residual[i]));
  printf("%.17g\n", norm);
  free(arg); free(res); free(iw); free(w);
  return 0;
}}
"""


def export(membrane: Membrane, control: str | Control, folder: str, *, compile: bool = False, samples: int = 5,
           seed: int = 0) -> dict:
    """Write the C code, manifest and check program of ``control`` into ``folder``.

    Parameters
    ----------
    membrane : Membrane
        The membrane whose residual, band Jacobian and energy are generated.
    control : str or Control
        The control (``pressure``, ``volume``, ``fluid-level``, ``fluid-volume``).
    folder : str
        The output folder, made if missing.
    compile : bool
        Also build ``libwrinkle.so``, compare every function through ``casadi.external``
        with the in-memory one on ``samples`` random inputs (the largest relative
        difference is in ``manifest["compiled_check"]``) and build and run the check program
        (its output in ``manifest["check_program_output"]``).
    samples : int
        Random inputs of the comparison.
    seed : int
        Seed of the random inputs.

    Returns
    -------
    dict
        The manifest, also written to ``manifest.json``.

    Raises
    ------
    InputError
        For an unknown control, or a fluid control of a case without a fluid.
    CompilerError
        With ``compile=True``, if there is no C compiler or it fails.
    subprocess.CalledProcessError
        With ``compile=True``, if the check program does not build or run.

    Examples
    --------
    >>> import tempfile
    >>> import wrinkle_casadi as w
    >>> membrane = w.Membrane(w.Case(nodes=21, aspect=4, delta=1.2))
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     manifest = export(membrane, "pressure", folder)
    ...     sorted(os.listdir(folder))
    ['main.c', 'manifest.json', 'reference.h', 'wrinkle.c', 'wrinkle.h']
    >>> [f["name"] for f in manifest["functions"]]
    ['residual_pressure', 'band_pressure', 'energy_pressure']
    """
    control = control_of(control)
    if control.fluid and membrane.case.fluid_density is None:
        raise InputError(f"a {control.name} export needs a positive fluid_density, got none")
    os.makedirs(folder, exist_ok=True)
    problem = membrane.problem
    functions = [problem.residual_function(control), problem.band_function(control),
                 problem.export_energy_function(control)]
    source = generate(functions, folder, "wrinkle")
    y, params = reference_input(membrane, control)
    residual = np.asarray(functions[0](y, params)).ravel()
    energy = [float(v) for v in functions[2].call([y, params])]
    with open(os.path.join(folder, "reference.h"), "w", encoding="utf-8") as handle:
        handle.write("/* Reference input of manifest.json. */\n#include \"wrinkle.h\"\n")
        handle.write(_c_array("reference_y", y) + _c_array("reference_parameters", params))
    with open(os.path.join(folder, "main.c"), "w", encoding="utf-8") as handle:
        handle.write(MAIN_C.format(function=functions[0].name(), build=BUILD_LINE, n=y.size))
    manifest = {
        "format": "wrinkle_casadi.codegen/1",
        "control": control.name,
        "case": membrane.case.to_dict(),
        "versions": versions(),
        "files": {"source": "wrinkle.c", "header": "wrinkle.h", "check_program": "main.c", "reference": "reference.h"},
        "build": BUILD_LINE,
        "c_bytes": os.path.getsize(source),
        "functions": [_describe(f) for f in functions],
        "unknowns": _unknown_names(membrane, control),
        "parameter_layout": {name: [sl.start, sl.stop] for name, sl in problem.parameter_layout.items()},
        "reference": {"y": y.tolist(), "parameters": params.tolist(), "residual": residual.tolist(),
                      "residual_norm_inf": float(np.max(np.abs(residual))),
                      "energy": dict(zip(functions[2].name_out(), energy))},
    }
    if compile:
        manifest["compiled_check"] = check_compiled(functions, folder, y, params, samples, seed)
        manifest["check_program_output"] = run_check_program(folder)
    with open(os.path.join(folder, "manifest.json"), "w", encoding="utf-8") as handle:
        json.dump(manifest, handle, indent=1)
    return manifest


def check_compiled(functions: list[ca.Function], folder: str, y: np.ndarray, params: np.ndarray,
                   samples: int = 5, seed: int = 0) -> dict:
    """Build ``libwrinkle.so`` in ``folder`` and compare each function with its in-memory original.

    Parameters
    ----------
    functions : list of casadi.Function
        The generated functions.
    folder : str
        The folder holding ``wrinkle.c``.
    y, params : numpy.ndarray
        The reference input; the samples perturb ``y`` by ``1e-2`` standard normal.
    samples : int
        Random inputs a function.
    seed : int
        Seed of the random inputs.

    Returns
    -------
    dict
        ``library``, ``samples`` and ``max_relative_difference`` (over every output, relative
        to its largest magnitude).

    Raises
    ------
    CompilerError
        If there is no C compiler or it fails.
    """
    library = os.path.join(folder, "libwrinkle.so")
    build(os.path.join(folder, "wrinkle.c"), library, PORTABLE_FLAGS)  # the user's file: no AVX2
    rng = np.random.default_rng(seed)
    worst = 0.0
    for function in functions:
        external = ca.external(function.name(), library)
        for _ in range(samples):
            y_s = y + 1e-2 * rng.standard_normal(y.size)
            for a, b in zip(function.call([y_s, params]), external.call([y_s, params])):
                a, b = np.asarray(a), np.asarray(b)
                scale = max(float(np.max(np.abs(a))) if a.size else 0.0, 1e-300)
                if a.size:
                    worst = max(worst, float(np.max(np.abs(a - b))) / scale)
    return {"library": "libwrinkle.so", "samples": samples, "max_relative_difference": worst}


def run_check_program(folder: str) -> float:
    """Build and run ``main.c`` in ``folder``.

    Parameters
    ----------
    folder : str
        The folder of :func:`export`.

    Returns
    -------
    float
        The infinity norm of the residual that the program prints.

    Raises
    ------
    CompilerError
        If there is no C compiler.
    subprocess.CalledProcessError
        If the program does not build or run.
    """
    cc = compiler()
    exe = os.path.join(os.path.abspath(folder), "check")
    subprocess.run([cc, "-O2", "-o", exe, "main.c", "wrinkle.c", "-lm"], cwd=folder, check=True,
                   capture_output=True)
    out = subprocess.run([exe], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())

