"""Softening and wrinkling: the stiffness of the path beside the wrinkled extent.

Traces volume-controlled gas and fluid paths of the reference membrane (L = 8, M = 0.5,
delta = 1.5, rho = 0.2) and of a uniform one, differentiates the pressure (gas) or the
bottom pressure rho zw (fluid) along dense path points, and compares the stiffness with
the total length of the wrinkled intervals.

The study itself, with the question, the setup and every numerical choice, is the module
``wrinkle_casadi.studies.softening`` (its docstring); this script only runs it:

    python scripts/softening.py --outdir results/softening [--nodes N]

which is the same as ``wrinkle-casadi study softening --outdir results``.  Data (CSV, .npz),
the numbers (``softening.json``) and the figures (PNG) go to the output folder.
"""

import wrinkle_casadi as w

main = w.load_study("softening").main

if __name__ == "__main__":
    main()
