"""Typed, validated options of the solvers.

Each solver takes its options as a frozen dataclass, or as a mapping of the same names
(``{"tolerance": 1e-8}``), whose values override the defaults; an unknown name or an
invalid value is an :class:`~wrinkle_casadi.errors.InputError` naming the allowed ones.
``tolerance=None`` means the solver's default tolerance, raised above the rounding floor
of the residual (:func:`wrinkle_casadi.solvers.newton.accepted_residual`); a tolerance
the user gives is kept exactly.

>>> NewtonOptions.of({"max_iter": 10}).max_iter
10
>>> NewtonOptions.of({"max_iters": 10})
Traceback (most recent call last):
...
wrinkle_casadi.errors.InputError: unknown Newton option 'max_iters'; allowed: tolerance, max_iter, linear_solver, line_search
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping

from ..errors import InputError


def _positive_integer(owner: str, name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(f"{owner} option {name} must be a positive integer, got {value!r}")


def _tolerance(owner: str, value: Any) -> None:
    if value is None:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise InputError(f"{owner} option tolerance must be a positive number or None (the default), got {value!r}")


class _Options:
    """``of``: the options from ``None``, an instance, or a mapping of field names."""

    label: ClassVar[str] = ""
    default_tolerance: ClassVar[float] = 1e-10

    @classmethod
    def of(cls, value: Any = None) -> Any:
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, _Options):
            raise InputError(f"{cls.label} options expected, got {type(value).__name__}")
        if not isinstance(value, Mapping):
            raise InputError(f"{cls.label} options must be a mapping or {cls.__name__}, got {value!r}")
        return cls._from_mapping(dict(value))

    @classmethod
    def _from_mapping(cls, values: dict[str, Any]) -> Any:
        names = [f.name for f in dataclasses.fields(cls)]
        for key in values:
            if key not in names:
                raise InputError(f"unknown {cls.label} option {key!r}; allowed: {', '.join(names)}")
        return cls(**values)

    def replace(self, **changes: Any) -> Any:
        """A copy with some options changed (validated again)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class NewtonOptions(_Options):
    """Newton solves of the equilibrium equations (CasADi ``rootfinder``).

    Parameters
    ----------
    tolerance : float or None
        Infinity norm of the residual a solve must reach (default ``1e-10``, raised above
        the rounding floor).
    max_iter : int
        Newton iterations of one solve.
    linear_solver : str
        CasADi linear solver plugin of the Newton steps.
    line_search : bool
        Backtrack a step that does not lower the residual (CasADi's line search).
    """

    tolerance: float | None = None
    max_iter: int = 30
    linear_solver: str = "csparse"
    line_search: bool = True
    label: ClassVar[str] = "Newton"

    def __post_init__(self) -> None:
        _tolerance(self.label, self.tolerance)
        _positive_integer(self.label, "max_iter", self.max_iter)
        if not isinstance(self.line_search, bool):
            raise InputError(f"Newton option line_search must be true or false, got {self.line_search!r}")
        if not isinstance(self.linear_solver, str) or not self.linear_solver:
            raise InputError(f"Newton option linear_solver must be a CasADi linear solver name, got "
                             f"{self.linear_solver!r}")


@dataclass(frozen=True)
class ContinuationOptions(_Options):
    """The corrector and step control of arclength continuation.

    Parameters
    ----------
    tolerance : float or None
        Residual norm of an accepted point (default ``1e-10``, raised above the rounding
        floor).
    max_iter : int
        Corrector iterations of one step; a step needing more is halved.
    linear_solver : str
        CasADi linear solver plugin of the bordered system.
    target_iterations : int
        Corrector iterations the step length is adapted to.
    line_search : bool
        Backtrack Newton steps (the chord searches of limit and bifurcation points);
        a path step takes full steps.
    banded : bool
        With compiled kernels, a path step solves the bordered system by the generated
        banded elimination (``solvers.continuation.banded``), and by ``linear_solver``
        only where that does not converge.
    """

    tolerance: float | None = None
    max_iter: int = 6
    linear_solver: str = "csparse"
    target_iterations: int = 4
    line_search: bool = False
    banded: bool = True
    label: ClassVar[str] = "continuation"

    def __post_init__(self) -> None:
        _tolerance(self.label, self.tolerance)
        _positive_integer(self.label, "max_iter", self.max_iter)
        _positive_integer(self.label, "target_iterations", self.target_iterations)
        for flag in ("line_search", "banded"):
            if not isinstance(getattr(self, flag), bool):
                raise InputError(f"continuation option {flag} must be true or false, got {getattr(self, flag)!r}")
        if not isinstance(self.linear_solver, str) or not self.linear_solver:
            raise InputError(f"continuation option linear_solver must be a CasADi linear solver name, got "
                             f"{self.linear_solver!r}")

    def newton(self) -> NewtonOptions:
        """The Newton options of a fixed-load solve on the same path (target points, start repair)."""
        return NewtonOptions(tolerance=self.tolerance, linear_solver=self.linear_solver)


IPOPT_PASSTHROUGH_DEFAULTS = (("max_iter", 300), ("tol", 1e-13))


@dataclass(frozen=True)
class IpoptOptions(_Options):
    """Energy minimisation with Ipopt.

    Parameters
    ----------
    tolerance : float or None
        Equilibrium residual the answer must have (default ``1e-9``, raised above the
        rounding floor).
    ipopt : tuple of (str, value)
        Options handed to Ipopt itself, sorted by name (defaults ``tol = 1e-13``,
        ``max_iter = 300``). In a mapping they are given as ``"ipopt.<name>"`` keys
        (``{"ipopt.max_iter": 50}``), which override the defaults one by one.
    """

    tolerance: float | None = None
    ipopt: tuple[tuple[str, Any], ...] = field(default=IPOPT_PASSTHROUGH_DEFAULTS)
    label: ClassVar[str] = "Ipopt"
    default_tolerance: ClassVar[float] = 1e-9

    def __post_init__(self) -> None:
        _tolerance(self.label, self.tolerance)
        items = dict(self.ipopt)
        if not all(isinstance(k, str) and k for k in items):
            raise InputError(f"Ipopt options must have names, got {self.ipopt!r}")
        object.__setattr__(self, "ipopt", tuple(sorted(items.items())))

    @classmethod
    def _from_mapping(cls, values: dict[str, Any]) -> "IpoptOptions":
        passthrough = dict(IPOPT_PASSTHROUGH_DEFAULTS)
        own: dict[str, Any] = {}
        for key, value in values.items():
            if key.startswith("ipopt.") and len(key) > len("ipopt."):
                passthrough[key[len("ipopt."):]] = value
            elif key == "tolerance":
                own[key] = value
            else:
                raise InputError(f"unknown Ipopt option {key!r}; allowed: tolerance, ipopt.<name of an Ipopt option>")
        return cls(ipopt=tuple(passthrough.items()), **own)

    def casadi(self) -> dict[str, Any]:
        """The options as CasADi's ``nlpsol`` takes them (``"ipopt.<name>"`` keys)."""
        return {f"ipopt.{k}": v for k, v in self.ipopt}
