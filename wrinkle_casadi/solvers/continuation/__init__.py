r"""Arclength continuation of ``R(y, P(load)) = 0`` with a cubic extrapolation predictor.

The path is ``u(s) = (y(s), load(s))``.  Each step

1. predicts ``u_pred`` by extrapolating the last four converged points with a polynomial
   in the arclength (linear, then quadratic, for the first steps; the first step follows
   the tangent from ``J_y dy = -R_load``);
2. corrects on the hyperplane ``t . W (u - u_last) = ds`` with ``t`` the unit (weighted)
   direction from ``u_last`` to ``u_pred``: a CasADi rootfinder on the bordered system

       [ R(y, P(load))                 ]        [ J_y      R_load ]
       [ t . W (u - u_last) - ds       ]  with  [ (W t)^T         ]  as its exact Jacobian,

   built once; a path step calls it one full Newton step at a time (at most 6), stops a
   diverging iteration, and halves a step back from where the residual is not finite
   (:func:`newton_steps`);
3. checks the residual itself, adapts ``ds`` to the corrector's effort (target 4
   iterations; factor between 0.5 and 2) and halves it on failure down to ``ds_min``;
   a NaN or infinity in the residual or Jacobian that the halving cannot avoid ends the
   path at once (``non-finite residual``), keeping every converged point.

The weights ``W`` are ``1/n`` on the ``n`` unknowns and ``1/load_scale^2`` on the load,
so the arclength does not grow with the mesh or with the units of the load.  ``P(load) = base + load * direction`` is affine; everything
in it is a parameter of the bordered system.

The modules: ``steps`` (metric, predictor, step length), ``corrector`` (the bordered
corrector and :class:`ResidualSystem`), ``driver`` (:func:`trace`) and ``locate`` (chord
searches for limit points and changes along a path, fixed-load solves).
"""

from __future__ import annotations

from ..options import ContinuationOptions
from .corrector import (
    CONTRACTION,
    NAN_HALVINGS,
    Corrector,
    ResidualSystem,
    build_corrector,
    first_tangent,
    pivot_switch,
    negative_count,
    newton_steps,
    solve_on_hyperplane,
    tangent_load_rate,
)
from .driver import (Continuation, FollowedPath, PathPoint, Trace, follow_path, next_step, progress_observer, trace,
                     watching)
from .locate import (SEARCH_MAX_ITER, ChordSearch, bracketed_root, locate_change, locate_crossing, locate_limit, solve_at,
                     turning_points)
from .steps import adapted_step, arclength_weights, extrapolate, weighted_norm

# max_iter 6: a corrector needing more is on a step too long, and halving the step is
# cheaper than more iterations (AUTO's default is 5).  No line search: from the
# predictor full Newton steps converge, and where they do not, backtracking only spends
# residual evaluations (up to eight an iteration at N = 1600) before the step is halved;
# CasADi's line search also cannot see NaN (its norm skips them), see newton_steps
CONTINUATION_DEFAULTS = ContinuationOptions()

__all__ = ["CONTINUATION_DEFAULTS", "CONTRACTION", "NAN_HALVINGS", "SEARCH_MAX_ITER", "ChordSearch", "Continuation",
           "Corrector", "FollowedPath", "follow_path", "progress_observer", "turning_points", "watching",
           "PathPoint", "ResidualSystem", "Trace", "adapted_step", "arclength_weights", "build_corrector",
           "extrapolate", "first_tangent", "locate_change", "locate_crossing", "locate_limit", "bracketed_root", "negative_count", "newton_steps",
           "next_step", "pivot_switch", "solve_at", "solve_on_hyperplane", "tangent_load_rate", "trace", "weighted_norm"]
