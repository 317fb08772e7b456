r"""What a load prescribes: the registry of controls.

A control says which entry of the parameter vector a load sets (and a path moves), and
whether a load parameter becomes an unknown of the equilibrium equations together with a
constraint.  Its stationary function is ::

    L(y) = Pi(x; s)                                    no extra unknown
    L(y) = Pi(x; s[unknown] = xi) + w xi target        extra unknown xi

with ``Pi`` the discrete potential, ``s`` the scalar parameters and ``w`` the weight of
the constraint (``1`` for the gas volume, the fluid weight ``rho`` for the fluid volume),
so that ``dL/dxi = w (target - quantity)`` (``dPi/dp = -V``, ``dPi/dzw = -rho Vf``).

==================  ======================  ==================  ===============  ============
control             load kind               parameter           extra unknown    constraint
==================  ======================  ==================  ===============  ============
``pressure``        ``pressure``            ``pressure``        none             none
``volume``          ``volume-ratio``        ``volume``          ``p``            ``V = V*``
``fluid-level``     ``fluid-level``         ``level``           none             none
``fluid-volume``    ``fluid-volume-ratio``  ``fluid_volume``    ``zw``           ``Vf = Vf*``
==================  ======================  ==================  ===============  ============

Every other module reads these objects; none tests a control's name.

>>> CONTROLS["volume"].load_kind, control_of("volume-ratio").name
('volume-ratio', 'volume')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from ..errors import InputError


@dataclass(frozen=True)
class Control:
    """One way of loading the membrane (see the module docstring).

    Attributes
    ----------
    name : str
        The control's name (``path --control``, ``Branch.control``, C function names).
    load_kind : str
        The :class:`~wrinkle_casadi.case.Load` kind that selects it (``--volume-ratio``).
    parameter : str
        The parameter entry the load sets and a path moves.
    unknown : str or None
        The parameter entry that becomes the last unknown ``xi``, if any.
    unknown_symbol : str
        Short name of that unknown (``p``, ``zw``).
    quantity : str or None
        The constrained quantity (an output of the potential's terms).
    weight : str or None
        Parameter entry that scales the constraint in ``L`` (``density``), ``None`` for 1.
    held : tuple of (str, float)
        Parameter entries held at a value while this control is used.
    fluid : bool
        The control needs a fluid density.
    ratio : bool
        The load value is a ratio to the pre-stretched volume ``Vpre``.
    ipopt : {"unconstrained", "multiplier", "variable"}
        How Ipopt poses it: minimise ``Pi``; minimise ``Pi`` at ``xi = 0`` subject to the
        constraint (``xi`` is minus its multiplier); or minimise ``Pi - xi dPi/dxi`` over
        ``(x, xi)`` subject to the constraint.
    rest : float
        The load value of the pre-stretched state (1 for the gas volume ratio, else 0).
    path_start : float
        The load value (a ratio for ``ratio`` controls) where a path starts.
    path_start_solve : bool
        The path's start is not the pre-stretched state: one Newton solve finds it (zero
        fluid is a corner of the level equation, so a fluid-volume path starts just above).
    caps : tuple of float
        Ipopt starts for an unknown level: the first guess capped at these fractions of
        the top position, tried in turn.
    minimum : tuple or None
        ``(bound, inclusive, meaning)``: the smallest load value allowed, and what it is.
    failure_hint : str
        What to try when load stepping to a positive value finds no equilibrium.
    label : str
        The symbol of the load value as a path shows it (``p``, ``V/Vpre``): the ratio
        itself for ``ratio`` controls; the name if not given.
    """

    name: str
    load_kind: str
    parameter: str
    unknown: str | None = None
    unknown_symbol: str = ""
    quantity: str | None = None
    weight: str | None = None
    held: tuple[tuple[str, float], ...] = ()
    fluid: bool = False
    ratio: bool = False
    ipopt: str = "unconstrained"
    description: str = ""
    rest: float = 0.0
    path_start: float = 0.0
    path_start_solve: bool = False
    caps: tuple[float, ...] = (1.0,)
    minimum: tuple[float, bool, str] | None = None
    failure_hint: str = ""
    label: str = ""

    def __post_init__(self) -> None:
        if not self.label:
            object.__setattr__(self, "label", self.name)

    @property
    def constrained(self) -> bool:
        """Whether the control adds an unknown and a constraint (one negative eigenvalue
        of the bordered Jacobian belongs to the constraint)."""
        return self.unknown is not None

    @property
    def parameters(self) -> tuple[str, ...]:
        """The parameter entries the control itself adds: the target of its constraint."""
        return (self.parameter,) if self.constrained else ()

    @property
    def constraints(self) -> int:
        """The number of constraints the control adds: 1 with an extra unknown, else 0."""
        return 1 if self.constrained else 0

    def substitutions(self, unknown: Any) -> dict[str, Any]:
        """Scalar parameters replaced while this control is used (the unknown included).

        Parameters
        ----------
        unknown : casadi.SX or float
            What the parameter ``unknown`` becomes (the last unknown ``xi``).

        Returns
        -------
        dict of str to Any
            The held entries at their values, and ``{unknown: unknown}`` under a constraint.

        Examples
        --------
        >>> CONTROLS["volume"].substitutions("xi")
        {'density': 0.0, 'pressure': 'xi'}
        """
        out: dict[str, Any] = dict(self.held)
        if self.unknown is not None:
            out[self.unknown] = unknown
        return out

    def stationary_term(self, unknown: Any, scalars: Mapping[str, Any]) -> Any:
        """``w xi target``: the part of ``L`` outside the potential (0 without an unknown).

        Parameters
        ----------
        unknown : casadi.SX
            The extra unknown ``xi``.
        scalars : mapping of str to casadi.SX
            The scalar parameters by name (the target ``parameter`` and the ``weight``).

        Returns
        -------
        casadi.SX or int
            The term.
        """
        if self.unknown is None:
            return 0
        weight = scalars[self.weight] if self.weight else 1
        return weight * unknown * scalars[self.parameter]

    def check_value(self, value: float, given: Any = None) -> None:
        """Check a load value against the control's minimum.

        Parameters
        ----------
        value : float
            The load value.
        given : Any, optional
            What the user wrote, for the message (``value`` by default).

        Raises
        ------
        InputError
            If ``value`` is below the minimum (or at an excluded one).

        Examples
        --------
        >>> CONTROLS["volume"].check_value(0.0)
        Traceback (most recent call last):
        ...
        wrinkle_casadi.errors.InputError: volume-ratio must be positive (relative to the pre-stretched volume), got 0.0
        """
        if self.minimum is None:
            return
        bound, inclusive, meaning = self.minimum
        if value < bound or (value == bound and not inclusive):
            allowed = (f"must be >= {bound:g}" if inclusive
                       else "must be positive" if bound == 0 else f"must be above {bound:g}")
            raise InputError(f"{self.load_kind} {allowed} ({meaning}), got {value if given is None else given!r}")

    def first_unknown(self, target: float, bottom_radius: float, top_position: float, cap: float = 1.0) -> float:
        """A first value of the unknown for the parameter value ``target``.

        A level starts at the height of the fluid volume ``target`` in a cylinder of the
        bottom radius, at most ``cap`` times the top position; a pressure starts at 0.

        Parameters
        ----------
        target : float
            The parameter value (a volume, not a ratio).
        bottom_radius : float
            The radius of the bottom disk.
        top_position : float
            The height of the top disk.
        cap : float
            The largest level, as a fraction of ``top_position``.

        Returns
        -------
        float
            The first value.
        """
        if self.unknown == "level":
            return min(target / (math.pi * bottom_radius**2), cap * top_position)
        return 0.0

    def load_value(self, value: float, fraction: float, prestretch_volume: float) -> float:
        """The parameter entry at ``fraction`` of the way from the pre-stretched state to ``value``.

        The load goes linearly from its value ``rest`` at the pre-stretched state; a ratio
        is multiplied by ``Vpre``.

        Parameters
        ----------
        value : float
            The load value (a ratio for ``ratio`` controls).
        fraction : float
            How far along, 0 to 1.
        prestretch_volume : float
            ``Vpre``.

        Returns
        -------
        float
            The parameter entry.

        Examples
        --------
        >>> CONTROLS["volume"].load_value(3.0, 0.5, 10.0)
        20.0
        """
        value = self.rest + fraction * (value - self.rest)
        return value * prestretch_volume if self.ratio else value


CONTROLS: dict[str, Control] = {
    c.name: c for c in (
        Control("pressure", "pressure", "pressure", description="gas pressure p", label="p",
                failure_hint="if it lies above the limit pressure, volume control follows the path past it"),
        Control("volume", "volume-ratio", "volume", unknown="pressure", unknown_symbol="p", quantity="volume",
                held=(("density", 0.0),), ratio=True, ipopt="multiplier", rest=1.0, path_start=1.0,
                minimum=(0.0, False, "relative to the pre-stretched volume"),
                description="gas volume V/Vpre; the pressure is an unknown", label="V/Vpre"),
        Control("fluid-level", "fluid-level", "level", fluid=True, minimum=(0.0, True, "height above the bottom end"),
                description="fluid level zw", label="zw"),
        Control("fluid-volume", "fluid-volume-ratio", "fluid_volume", unknown="level", unknown_symbol="zw",
                quantity="fluid_volume", weight="density", fluid=True, ratio=True, ipopt="variable",
                path_start=1e-3, path_start_solve=True, caps=(1.0, 0.9, 0.5),
                minimum=(0.0, False, "relative to the pre-stretched volume"),
                description="fluid volume Vf/Vpre; the level is an unknown", label="Vf/Vpre"),
    )
}
CONTROL_NAMES = tuple(CONTROLS)
LOAD_KINDS = tuple(c.load_kind for c in CONTROLS.values())


def default_control(fluid: bool) -> Control:
    """The control of a path when none is named: the fluid level with a fluid, else the pressure.

    Parameters
    ----------
    fluid : bool
        Whether the case has a fluid.

    Returns
    -------
    Control
        The control.
    """
    return CONTROLS["fluid-level" if fluid else "pressure"]


def measures(control_name: str, quantity: str) -> bool:
    """Whether the path control ``control_name`` (a control or a case parameter) constrains ``quantity``.

    Parameters
    ----------
    control_name : str
        A control's name, or a case parameter of a parametric path.
    quantity : str
        A quantity of the terms (``volume``, ``fluid_volume``).

    Returns
    -------
    bool
        Whether that control's constraint is on ``quantity``.

    Examples
    --------
    >>> measures("volume", "volume"), measures("delta", "volume")
    (True, False)
    """
    return control_name in CONTROLS and CONTROLS[control_name].quantity == quantity


def control_of(name: "str | Control") -> Control:
    """The control named ``name``, or selected by the load kind ``name``.

    Parameters
    ----------
    name : str or Control
        A control's name (``volume``), a load kind (``volume-ratio``) or a control.

    Returns
    -------
    Control
        The control.

    Raises
    ------
    InputError
        If ``name`` is neither, naming the allowed names.

    Examples
    --------
    >>> control_of("fluid-volume-ratio").name
    'fluid-volume'
    """
    if isinstance(name, Control):
        return name
    if name in CONTROLS:
        return CONTROLS[name]
    for control in CONTROLS.values():
        if control.load_kind == name:
            return control
    raise InputError(f"control must be one of {', '.join(CONTROLS)}, got {name!r}")
