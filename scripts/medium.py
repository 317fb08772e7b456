"""Study ``medium``: Gas or fluid at equal volume: where does the wrinkled band sit and how does it change along the filling?

A thin wrapper: the question, the setup and the numerical choices are documented in
:mod:`wrinkle_casadi.studies.medium` (its module docstring), which does the work.
Run ``python scripts/medium.py --outdir results/medium`` (add ``--nodes 21`` for a quick run);
the same as ``wrinkle-casadi study medium --outdir results``.  It writes the data
(``.npz``/CSV), the numbers behind the claims (``medium.json``) and the figures (PNG).
"""

import wrinkle_casadi as w

main = w.load_study("medium").main

if __name__ == "__main__":
    main()
