"""Study ``modes``: Where do relaxed-energy states lose stability against non-axisymmetric wave numbers?

A thin wrapper: the question, the setup and the numerical choices are documented in
:mod:`wrinkle_casadi.studies.modes` (its module docstring), which does the work.
Run ``python scripts/modes.py --outdir results/modes`` (add ``--nodes 21`` for a quick run);
the same as ``wrinkle-casadi study modes --outdir results``.  It writes the data
(``.npz``/CSV), the numbers behind the claims (``modes.json``) and the figures (PNG).
"""

import wrinkle_casadi as w

main = w.load_study("modes").main

if __name__ == "__main__":
    main()
