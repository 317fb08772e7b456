"""Results: NumPy-only containers, wrinkled intervals, stability, and files.

Nothing here imports CasADi, so results load and plot on a machine without it.
"""
