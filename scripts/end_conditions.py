"""Study ``end_conditions``: How do a fixed top, a dead axial force and a closed free end change the inflation and its wrinkles?

A thin wrapper: the question, the setup and the numerical choices are documented in
:mod:`wrinkle_casadi.studies.end_conditions` (its module docstring), which does the work.
Run ``python scripts/end_conditions.py --outdir results/end_conditions`` (add ``--nodes 21`` for a quick run);
the same as ``wrinkle-casadi study end_conditions --outdir results``.  It writes the data
(``.npz``/CSV), the numbers behind the claims (``end_conditions.json``) and the figures (PNG).
"""

import wrinkle_casadi as w

main = w.load_study("end_conditions").main

if __name__ == "__main__":
    main()
