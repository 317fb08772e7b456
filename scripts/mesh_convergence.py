"""Mesh convergence of the reference case: observed orders with a wrinkled band.

Solves the reference case on the finest mesh (--nodes, default 641) and up to four
halvings, and fits the observed order of the pressure at fixed volume, the volumes at
fixed pressure and level, and the lower band edges.

The study itself, with the question, the setup and every numerical choice, is the module
``wrinkle_casadi.studies.mesh_convergence`` (its docstring); this script only runs it:

    python scripts/mesh_convergence.py --outdir results/mesh_convergence [--nodes N]

which is the same as ``wrinkle-casadi study mesh_convergence --outdir results``.  Data (CSV, .npz),
the numbers (``mesh_convergence.json``) and the figures (PNG) go to the output folder.
"""

import wrinkle_casadi as w

main = w.load_study("mesh_convergence").main

if __name__ == "__main__":
    main()
