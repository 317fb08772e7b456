"""The reference case in mm, kPa and ml, filled with water.

A 10 mm radius, 80 mm long, 0.1 mm thick Mooney-Rivlin membrane (M = 0.5), stretched to
120 mm and filled with water: bottom pressure, water volume, band edges and bulge at each
fill level (--c1-mpa, --c2-mpa set the moduli; defaults 0.05 and 0.005 MPa).

The study itself, with the question, the setup and every numerical choice, is the module
``wrinkle_casadi.studies.dimensional`` (its docstring); this script only runs it:

    python scripts/dimensional.py --outdir results/dimensional [--nodes N]

which is the same as ``wrinkle-casadi study dimensional --outdir results``.  Data (CSV, .npz),
the numbers (``dimensional.json``) and the figures (PNG) go to the output folder.
"""

import wrinkle_casadi as w

main = w.load_study("dimensional").main

if __name__ == "__main__":
    main()
