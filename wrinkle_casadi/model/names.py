"""Names of the model options (no CasADi needed to import them)."""

ENERGIES = ("relaxed", "standard")
SWITCHES = ("exact", "smooth")
