"""Names of the model options (no CasADi needed to import them)."""

ENERGIES = ("relaxed", "standard")
SWITCHES = ("exact", "smooth")

# wave numbers of the non-axisymmetric stability check: the command line's default n_max
# (the local instability of a gas-carrying band of the reference case sets in at n ~ 34)
# and the largest n_max accepted
DEFAULT_MODES = 64
MAX_MODES = 512
MAX_NODES = 100_001  # mesh nodes at most (100000 elements): above it the arrays alone outgrow a workstation

# relative tolerance of a tie on the tense boundary (rounding level): ties count as tense
TIE = 1e-12
