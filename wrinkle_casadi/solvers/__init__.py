"""Solvers: Newton steps of a CasADi rootfinder, and Ipopt energy minimisation.

Each solver is a function of (problem, control, start, parameters, options); none knows
about the others and none prints (progress goes through ``logging``).
"""
