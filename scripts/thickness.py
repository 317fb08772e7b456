"""Study ``thickness``: How do the size and the sign of 1 - M change where the membrane wrinkles under gas and fluid?

A thin wrapper: the question, the setup and the numerical choices are documented in
:mod:`wrinkle_casadi.studies.thickness` (its module docstring), which does the work.
Run ``python scripts/thickness.py --outdir results/thickness`` (add ``--nodes 21`` for a quick run);
the same as ``wrinkle-casadi study thickness --outdir results``.  It writes the data
(``.npz``/CSV), the numbers behind the claims (``thickness.json``) and the figures (PNG).
"""

import wrinkle_casadi as w

main = w.load_study("thickness").main

if __name__ == "__main__":
    main()
