"""Energy minimisation (Ipopt) against residual solving (Newton) on the same equilibria.

Solves eight loads of the reference case by both routes (agreement, iterations, median
times), sweeps gas and fluid volumes for the reliability of each route from the
pre-stretched state, and compares an Ipopt volume sequence with the arclength path.

The study itself, with the question, the setup and every numerical choice, is the module
``wrinkle_casadi.studies.routes`` (its docstring); this script only runs it:

    python scripts/routes.py --outdir results/routes [--nodes N]

which is the same as ``wrinkle-casadi study routes --outdir results``.  Data (CSV, .npz),
the numbers (``routes.json``) and the figures (PNG) go to the output folder.
"""

import wrinkle_casadi as w

main = w.load_study("routes").main

if __name__ == "__main__":
    main()
