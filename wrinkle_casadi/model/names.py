"""Names of the model options (no CasADi needed to import them)."""

ENERGIES = ("relaxed", "standard")
SWITCHES = ("exact", "smooth")

# relative tolerance of a tie on the tense boundary (rounding level): ties count as tense
TIE = 1e-12
