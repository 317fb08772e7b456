"""The user-facing model object: a case built once, solved many times.

>>> from wrinkle_casadi import Case, Load, Membrane
>>> membrane = Membrane(Case(nodes=41, delta=1.2))
>>> result = membrane.solve(Load("pressure", 0.3))
>>> result.converged
True

:func:`solve` is the one-call shortcut.  The pipeline is one-way: the case builds a
:class:`~wrinkle_casadi.discretisation.problem.Problem` (CasADi functions, once), the
pre-stretched state is computed, a solver finds the equilibrium, and a NumPy-only
:class:`~wrinkle_casadi.results.result.Result` is assembled.
"""

from __future__ import annotations

import functools
import logging
import platform
import time
from typing import Any

import casadi as ca
import numpy as np

from . import __version__
from .case import Case, Load
from .discretisation.prestretch import PrestretchedState, relaxed_prestretch
from .discretisation.modes import ModeAnalysis, check_modes
from .discretisation.problem import Layout, Problem
from .errors import ConvergenceError, InputError
from .model.controls import Control, control_of
from .model.names import DEFAULT_MODES
from .results.result import Result, stability_summary
from .results.wrinkles import classify, wrinkled_intervals
from .solvers.inertia import negative_eigenvalues as count_inertia
from .solvers.ipopt import ipopt_solve
from .solvers.newton import solve_tolerance, step_to
from .solvers.options import IpoptOptions, NewtonOptions

log = logging.getLogger(__name__)

SOLVERS = ("newton", "ipopt")


def versions() -> dict[str, str]:
    return {"wrinkle_casadi": __version__, "casadi": ca.__version__, "numpy": np.__version__,
            "python": platform.python_version()}


def top_force(problem: Problem, nodes: np.ndarray, parameters: np.ndarray) -> float:
    """Axial force on the top disk, ``dU/dz_N`` (from the last element's stress)."""
    r, z = nodes[0::2], nodes[1::2]
    dr, dz = r[-1] - r[-2], z[-1] - z[-2]
    dZ = problem.element_lengths[-1]
    l1 = np.hypot(dr, dz) / dZ
    l2 = 0.5 * (r[-1] + r[-2])
    l1s = np.full((1, problem.elements), 1.0)
    l2s = np.full((1, problem.elements), 1.0)
    l1s[0, -1], l2s[0, -1] = l1, l2
    dw_dl1 = float(np.asarray(problem.stress_function(l1s, l2s, parameters)[1])[0, -1])
    return float(2 * np.pi * problem.thickness[-1] * dw_dl1 * dz / (l1 * dZ))


def prestretched_state(case: Case, problem: Problem) -> PrestretchedState:
    """Stage 1 of the pre-stretch (``docs/theory.md`` section 8), then the zero-load equilibrium of the case's energy.

    The construction (uniform tension for ``relaxed``, the standard energy with free end
    radii for ``standard``) fixes the disks; if the case's own energy differs from the
    one the construction is an equilibrium of, the state is re-equilibrated at zero load
    with those disks.
    """
    if case.prestretch == "relaxed":
        state = relaxed_prestretch(problem)
        constructed_with = "relaxed"
    else:
        state = standard_prestretch(case, problem)
        constructed_with = "standard"
    if case.energy == constructed_with:
        return state
    nodes = state.nodes.copy()
    params = problem.parameters(bottom_radius=nodes[0], top_radius=nodes[-2])
    fixed = Problem(case, Layout("inflation", False))
    try:
        x, _ = step_to(fixed, "pressure", nodes[fixed.free], lambda t: params, first_step=1.0)
    except ConvergenceError as exc:
        raise ConvergenceError(f"zero-load equilibrium after the {case.prestretch} pre-stretch failed: {exc}") from exc
    nodes[fixed.free] = x
    return PrestretchedState(nodes, top_force(problem, nodes, params), state.tension, case.prestretch)


def supported_state(problem: Problem, state: PrestretchedState, values: dict[str, float],
                    holding: dict[str, float]) -> PrestretchedState:
    """The zero-load equilibrium of ``problem`` with the support's ``values``, from ``state``.

    ``holding`` are values of some of the support's entries with which ``state`` is an
    equilibrium (``support.start_values``); Newton load stepping moves those entries from
    them to ``values`` at zero load with the disks of ``state``, trying the whole step
    first.  ``tension`` is ``None``: the state is not the uniform-tension construction.
    """
    def at(t: float) -> np.ndarray:
        moved = {name: value + (1 - t) * (holding.get(name, value) - value) for name, value in values.items()}
        return problem.parameters(bottom_radius=state.bottom_radius, top_radius=state.top_radius,
                                  top_position=state.top_position, **moved)

    nodes = state.nodes.copy()
    try:
        nodes[problem.free], _ = step_to(problem, "pressure", nodes[problem.free], at, first_step=1.0)
    except ConvergenceError as exc:
        raise ConvergenceError(f"zero-load equilibrium with end {problem.case.end!r} failed: {exc}") from exc
    return PrestretchedState(nodes, top_force(problem, nodes, at(1.0)), None, state.mode)


def standard_prestretch(case: Case, problem: Problem) -> PrestretchedState:
    """Standard energy, free end radii, ``z_N = delta L``: Newton steps in ``delta``."""
    pre = Problem(case, Layout("prestretch", False), energy="standard")
    undeformed = np.empty(2 * problem.grid.size)
    undeformed[0::2], undeformed[1::2] = 1.0, problem.grid
    length = case.aspect

    def at(t: float) -> np.ndarray:
        return pre.parameters(top_position=length * (1 + t * (case.delta - 1)))

    def stretched(t: float, x: np.ndarray) -> np.ndarray:
        """First guess: the undeformed tube stretched uniformly to the step's length."""
        stretch = 1 + t * (case.delta - 1)
        guess = undeformed.copy()
        guess[0::2] = stretch**-0.5
        guess[1::2] *= stretch
        return guess[pre.free]

    try:
        x, _ = step_to(pre, "pressure", undeformed[pre.free], at, first_guess=stretched)
    except ConvergenceError as exc:
        raise ConvergenceError(f"standard pre-stretch to delta = {case.delta:g} failed: {exc}") from exc
    nodes = np.asarray(pre.energy(x, at(1.0))[5]).ravel()
    params = problem.parameters(bottom_radius=nodes[0], top_radius=nodes[-2])
    return PrestretchedState(nodes, top_force(problem, nodes, params), None, "standard")


NEAR_STRESS_FREE = 1e-3  # a state whose stretches all lie this close to 1 is next to the stress-free one


class Membrane:
    """A case with its symbolic problem and pre-stretched state, ready to solve.

    Parameters
    ----------
    case : Case
        The membrane.
    compiled : bool or None
        Solve with compiled C kernels (cached on disk).  ``False`` (the default):
        interpreted, built at once; ``None`` (the command line's default): compiled when
        a C compiler exists and ``$WRINKLE_CASADI_COMPILE`` is not ``0``, otherwise
        interpreted after a one-line warning; ``True``: compiled, an error without a
        compiler.

    Attributes
    ----------
    prestretch : PrestretchedState
        The state every solve and path starts from, at zero load: the pre-stretched
        state, or, for a support that gives ``start_values``, the zero-load equilibrium
        with the support's values (Newton load stepping from the pre-stretched state).
        Its volume is ``Vpre``.
    support_values : dict
        The support's entries of the parameter vector (its options, or their defaults
        from the pre-stretched state).
    """

    def __init__(self, case: Case, compiled: bool | None = False):
        if not isinstance(case, Case):
            raise InputError(f"Membrane needs a Case, got {type(case).__name__}")
        began = time.perf_counter()
        self.case = case
        self.problem = Problem(case, compiled=compiled)
        support = self.problem.support
        constructed = prestretched_state(case, self.problem)
        self.support_values = support.defaults(case, constructed.force, constructed.top_position)
        holding = support.start_values(self.support_values, constructed.force, constructed.top_position)
        self.prestretch = (constructed if holding is None
                           else supported_state(self.problem, constructed, self.support_values, holding))
        self.base_parameters = self.problem.parameters(
            bottom_radius=self.prestretch.bottom_radius, top_radius=self.prestretch.top_radius,
            top_position=self.prestretch.top_position, **self.support_values)
        self.build_seconds = time.perf_counter() - began
        log.info("membrane of %d nodes (%s kernels, end %s) built in %.2f s", case.nodes,
                 "compiled" if self.problem.compiled else "interpreted", case.end, self.build_seconds)

    @property
    def prestretch_volume(self) -> float:
        return self.prestretch.volume

    @functools.cached_property
    def modes(self) -> ModeAnalysis:
        """The non-axisymmetric stability analysis of this membrane's states (built on first use)."""
        return ModeAnalysis(self.problem)

    def parameters(self, **values: Any) -> np.ndarray:
        """The base parameter vector of this membrane with some entries replaced."""
        return self._with(self.base_parameters, **values)

    def load_parameters(self, load: Load, fraction: float = 1.0) -> np.ndarray:
        """Parameters with ``fraction`` of the way from the pre-stretched state to ``load``."""
        control = control_of(load.kind)
        return self.parameters(**{control.parameter: control.load_value(load.value, fraction, self.prestretch_volume)})

    def start(self, control: str | Control) -> np.ndarray:
        """Unknowns of ``control`` at the pre-stretched state (an extra unknown at 0)."""
        x = self.prestretch.nodes[self.problem.free]
        return np.concatenate([x, np.zeros(control_of(control).constraints)])

    def first_guess(self, control: str | Control, target: float, y: np.ndarray, cap: float = 1.0) -> np.ndarray:
        """``y`` with the control's unknown set to its first value for the parameter value ``target``."""
        control = control_of(control)
        guess = np.array(y, dtype=float)
        if control.constrained:
            guess[-1] = control.first_unknown(target, self.prestretch.bottom_radius, self.prestretch.top_position, cap)
        return guess

    # ------------------------------------------------------------------ solving
    def solve(self, load: Load, solver: str = "newton", options: Any = None, modes: int = DEFAULT_MODES) -> Result:
        """Equilibrium under ``load`` by ``solver`` (``newton`` or ``ipopt``).

        ``options`` are the solver's: :class:`~wrinkle_casadi.solvers.options.NewtonOptions`
        or :class:`~wrinkle_casadi.solvers.options.IpoptOptions`, or a mapping of their
        names (an unknown name is an :class:`InputError`).  ``modes`` is the largest
        circumferential wave number checked for stability (``DEFAULT_MODES = 64``, as on
        the command line; 0: axisymmetric only).  ``result.stability.stable`` is true only
        when both the axisymmetric and the checked wave numbers are stable.

        ``newton`` steps the load from the pre-stretched state, cutting steps on failure;
        ``ipopt`` minimises the energy from the pre-stretched state.  Raises
        :class:`ConvergenceError` if no equilibrium with a small residual is found.
        """
        began = time.perf_counter()
        control, y, target, solver_stats = self.equilibrium(load, solver, options)
        solve_seconds = time.perf_counter() - began
        opts = (NewtonOptions if solver == "newton" else IpoptOptions).of(options)
        result = self.result(control, y, target, solver, solver_stats, load, modes=modes,
                             tolerance=solve_tolerance(opts, self.problem))
        result.timing.update(compiled=bool(self.problem.compiled), build_s=self.build_seconds, solve_s=solve_seconds)
        log.info("%s solve of %s = %g: residual %.1e in %.3f s", solver, load.kind, load.value, result.residual_norm,
                 solve_seconds)
        return result

    def equilibrium(self, load: Load, solver: str = "newton", options: Any = None
                    ) -> tuple[str, np.ndarray, np.ndarray, dict]:
        """``(control, unknowns, parameters, solver statistics)`` of the equilibrium under ``load``."""
        if not isinstance(load, Load):
            raise InputError(f"load must be a Load, got {type(load).__name__}")
        load.check_against(self.case)
        if solver not in SOLVERS:
            raise InputError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
        control = control_of(load.kind)
        start = self.start(control)
        target = self.load_parameters(load)

        def guess_at(t: float, y: np.ndarray, cap: float = 1.0) -> np.ndarray:
            parameter = control.load_value(load.value, t, self.prestretch_volume)
            return self.first_guess(control, parameter, y, cap)

        if solver == "newton":
            try:
                y, stats = step_to(self.problem, control, start, lambda t: self.load_parameters(load, t),
                                   options=options, first_guess=guess_at if control.constrained else None)
            except ConvergenceError as exc:
                # the hint is for a load that was partly reached: no step at all is a failure of the start
                reached = getattr(exc, "stalled_at", 0.0) > 0
                hint = f" ({control.failure_hint})" if control.failure_hint and load.value > 0 and reached else ""
                state = getattr(exc, "state", None)  # the last state reached
                near = "" if state is None else self.stress_free_hint(
                    control, state, self.load_parameters(load, exc.stalled_at))
                raise ConvergenceError(f"no equilibrium at {load.kind} = {load.value:g}{hint}: {exc}{near}") from exc
            return control.name, y, target, stats.to_dict()
        # an unknown level: the first guess, then lower ones.  A guess at the top is where
        # the fluid volume stops depending on the level (its gradient in the level vanishes
        # and Ipopt's restoration reported an infeasible problem at Vf/Vpre = 1); beyond
        # Vf/Vpre ~ 1.5 which start converges varies erratically with the guess.  Distinct
        # starts only (a low guess is below every cap)
        starts = [guess_at(1.0, start, cap) for cap in control.caps]
        starts = [g for k, g in enumerate(starts) if all(g[-1] != h[-1] for h in starts[:k])]
        error = None
        for attempt, first in enumerate(starts, 1):
            try:
                y, solver_stats = ipopt_solve(self.problem, control, first, target, options)
            except ConvergenceError as exc:
                error = exc
                continue
            solver_stats["starts"] = attempt
            return control.name, y, target, solver_stats
        tried = f" (from {len(starts)} starting levels)" if len(starts) > 1 else ""
        raise ConvergenceError(f"no minimum at {load.kind} = {load.value:g}{tried}: {error}") from error

    @property
    def axial_force(self) -> float:
        """The support's force on the top disk in the pre-stretched state (0 for a fixed top)."""
        force = self.applied_force(self.prestretch.top_position)
        return 0.0 if force is None else force

    def applied_force(self, top_position: float) -> float | None:
        """The support's force on the top disk at ``top_position`` (``None``: a reaction)."""
        return self.problem.support.applied_force(top_position, self.support_values)

    # ------------------------------------------------------------------ results
    def stretches(self, control: str | Control, y: np.ndarray, parameters: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The meridional and hoop stretches of the elements at the unknowns ``y`` under ``parameters``."""
        effective = self.effective_parameters(control, y, parameters)
        out = self.problem.energy_call(control)(np.asarray(y)[: self.problem.size], effective)
        return out[6].copy(), out[7].copy()

    def stress_free_hint(self, control: str | Control, y: np.ndarray, parameters: np.ndarray) -> str:
        """What a failed solve or a stalled path adds to its message at a state ``y`` next to the stress-free one.

        There (a tube without pre-stretch under a load that tenses only part of it, such as
        a low fluid level) the elements sit on the exact switch of the relaxed energy, whose
        second derivative jumps there, with almost no stress to stiffen them: Newton stalls
        above the tolerance, and the smooth switch follows such a start.  ``""`` with the
        smooth switch, or where some stretch differs from 1 by ``NEAR_STRESS_FREE`` or more.
        """
        if self.case.switching != "exact":
            return ""
        l1, l2 = self.stretches(control, y, parameters)
        strain = float(max(np.max(np.abs(l1 - 1)), np.max(np.abs(l2 - 1))))
        if not strain < NEAR_STRESS_FREE:
            return ""
        where = "at the stress-free state" if strain == 0 else f"within {strain:.1g} of 1, next to the stress-free state"
        return (f"; every stretch is {where}, where the elements sit on the exact switch of the relaxed energy: "
                "the smooth switch (--switch smooth) follows such a start")

    def effective_parameters(self, control: str | Control, y: np.ndarray, parameters: np.ndarray) -> np.ndarray:
        """Parameters with the control's unknown (the pressure or level of a volume control) filled in."""
        control = control_of(control)
        if control.constrained:
            return self._with(parameters, **{control.unknown: y[-1]})
        return parameters

    def _with(self, parameters: np.ndarray, **values: Any) -> np.ndarray:
        """A copy of ``parameters`` with named entries replaced."""
        out = np.array(parameters, dtype=float)
        for name, value in values.items():
            out[self.problem.parameter_layout[name]] = value
        return out

    def negative_eigenvalues(self, control: str | Control, y: np.ndarray, parameters: np.ndarray) -> int:
        """Negative eigenvalues of the Hessian (on the constraint's tangent space for volume control)."""
        control = control_of(control)
        count = count_inertia(self.problem.jacobian_function(control)(y, parameters)[0])
        return count - control.constraints

    def result(self, control: str, y: np.ndarray, parameters: np.ndarray, solver: str = "newton",
               solver_stats: dict | None = None, load: Load | None = None, modes: int = 0,
               tolerance: float | None = None) -> Result:
        """Assemble the NumPy :class:`Result` of the unknowns ``y``.

        ``tolerance`` is the residual the solve had to reach (``residual_tolerance``);
        ``converged`` says whether the residual, computed here, is within it.

        With ``modes > 0`` the stability is checked against the wave numbers
        ``1 .. modes`` too, and the critical mode (if any) is added to the node fields as
        ``mode_a``, ``mode_b``, ``mode_c``.
        """
        modes = check_modes(modes)
        began = time.perf_counter()
        problem = self.problem
        control = control_of(control)
        n = problem.size
        effective = self.effective_parameters(control, y, parameters)
        out = problem.energy(y[:n], effective)
        potential, internal, volume, _, fluid_volume, nodes_v, l1, l2 = (np.asarray(o).ravel() for o in out)
        r, z = nodes_v[0::2], nodes_v[1::2]
        w, w1, w2 = (np.asarray(o).ravel() for o in problem.stress_function(l1[None, :], l2[None, :], effective))
        h = problem.parameter(effective, "thickness")
        elements = {
            "Z": problem.midpoints.copy(), "lambda1": l1, "lambda2": l2, "thickness": h.copy(),
            "T1": h * w1 / l2, "T2": h * w2 / l1, "sigma1": l1 * w1, "sigma2": l2 * w2,
            "state": classify(l1, l2),
        }
        fluid = self.case.fluid_density is not None
        level = problem.parameter(effective, "level")
        if not control.fluid and not fluid:
            level_out, fluid_volume_out = None, None
        else:
            level_out, fluid_volume_out = level, float(fluid_volume[0])
        residual = problem.residual_function(control)(y, parameters)
        residual_norm = float(np.max(np.abs(np.asarray(residual)))) if n else 0.0
        negative = self.negative_eigenvalues(control, y, parameters)
        force = self.applied_force(nodes_v[-1])
        force = top_force(problem, nodes_v, effective) if force is None else force
        waves = self.modes.check(nodes_v, effective, modes, eigenvalues=True, mode=True) if modes else None
        result = Result(
            case=self.case.to_dict(), loading=(load.to_dict() if load else {"kind": control.name}), solver=solver,
            converged=tolerance is None or residual_norm <= tolerance, residual_tolerance=tolerance, elements=elements,
            nodes={"Z": problem.grid.copy(), "r": r, "z": z, "r_prestretch": self.prestretch.nodes[0::2].copy(),
                   "z_prestretch": self.prestretch.nodes[1::2].copy(),
                   **({f"mode_{k}": waves.mode[k] for k in "abc"} if waves and waves.mode else {})},
            pressure=problem.parameter(effective, "pressure"), volume=float(volume[0]),
            prestretch_volume=self.prestretch_volume, fluid_level=level_out, fluid_volume=fluid_volume_out,
            energy=float(internal[0]), axial_force=force, residual_norm=residual_norm,
            wrinkled=wrinkled_intervals(l1, l2, problem.grid),
            stability=stability_summary(negative, control.name, waves.to_dict() if waves else None),
            solver_stats=dict(solver_stats or {}), timing={}, versions=versions(),
        )
        result.solver_stats["potential"] = float(potential[0])
        result.timing["result_s"] = time.perf_counter() - began
        return result


def require_membrane(value: Any, what: str) -> None:
    """Raise :class:`InputError` unless ``value`` is a :class:`Membrane` (``what`` names the function)."""
    if not isinstance(value, Membrane):
        hint = " (w.Membrane(case))" if isinstance(value, Case) else ""
        raise InputError(f"{what} takes a Membrane{hint}, got {type(value).__name__}")


def solve(case: Case, load: Load, solver: str = "newton", options: Any = None, modes: int = DEFAULT_MODES) -> Result:
    """Build ``case`` and solve it under ``load``: ``Membrane(case).solve(load, solver, options, modes)``."""
    return Membrane(case).solve(load, solver, options, modes)
