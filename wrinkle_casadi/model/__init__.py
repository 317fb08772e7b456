"""The continuum model: material laws, tension-field relaxation and thickness profiles.

These modules are pure: CasADi or NumPy expressions in, expressions out.  They never import
the discretisation, the solvers or the results.
"""
