"""Study ``prestretch``: How does the axial pre-stretch move (and remove) the pressure maximum of a gas-inflated tube?

A thin wrapper: the question, the setup and the numerical choices are documented in
:mod:`wrinkle_casadi.studies.prestretch` (its module docstring), which does the work.
Run ``python scripts/prestretch.py --outdir results/prestretch`` (add ``--nodes 21`` for a quick run);
the same as ``wrinkle-casadi study prestretch --outdir results``.  It writes the data
(``.npz``/CSV), the numbers behind the claims (``prestretch.json``) and the figures (PNG).
"""

import wrinkle_casadi as w

main = w.load_study("prestretch").main

if __name__ == "__main__":
    main()
