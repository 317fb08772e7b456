"""Study ``relaxed_vs_standard``: Does the standard model's compressive hoop stress sit where the relaxed model wrinkles, and what differs?

A thin wrapper: the question, the setup and the numerical choices are documented in
:mod:`wrinkle_casadi.studies.relaxed_vs_standard` (its module docstring), which does the work.
Run ``python scripts/relaxed_vs_standard.py --outdir results/relaxed_vs_standard`` (add ``--nodes 21`` for a quick run);
the same as ``wrinkle-casadi study relaxed_vs_standard --outdir results``.  It writes the data
(``.npz``/CSV), the numbers behind the claims (``relaxed_vs_standard.json``) and the figures (PNG).
"""

import wrinkle_casadi as w

main = w.load_study("relaxed_vs_standard").main

if __name__ == "__main__":
    main()
