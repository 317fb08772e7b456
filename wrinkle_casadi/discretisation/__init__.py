"""Discretisation of the membrane and assembly of the symbolic problem (CasADi)."""
