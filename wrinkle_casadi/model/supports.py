r"""Supports of the top disk: node terms of the discrete potential.

The bottom disk is fixed (``r_0`` as pre-stretched, ``z_0 = 0``).  The top disk keeps its
pre-stretched radius ``r_N``; a support says whether its axial position ``z_N`` is an
unknown and adds an energy of ``z_N``:

=================  ===========  ====================================  ========================
support            ``z_N``      energy                                axial force on the disk
=================  ===========  ====================================  ========================
``fixed``          ``delta L``  none                                  the membrane's reaction
``axial-force``    unknown      ``-F z_N`` (dead force)               ``F``
``spring``         unknown      ``K/2 (z_N - z_rest)^2`` (spring)     ``-K (z_N - z_rest)``
=================  ===========  ====================================  ========================

A support is a frozen :class:`Support` with ``name``, ``description``, ``options`` (its
declared :class:`Option` entries: case fields, case-file keys, command-line flags and
entries of the parameter vector), ``loads`` (the entries a path may move), ``top_free``
(whether ``z_N`` is an unknown), ``energy(z, scalars)``, ``applied_force(z, values)``,
``start_values(values, prestretch_force, top_position)`` (values that hold the
pre-stretched state, when the membrane is to start from the zero-load equilibrium with
the support's own values instead) and ``start_conflict(values, prestretch_force)``.
:func:`register` adds it to ``SUPPORTS`` under the name ``Case.end`` takes; validation,
``Case.to_dict``, case-file keys and flags and the support's values for a membrane
(``defaults``) follow from the declaration.

This module never imports CasADi: ``energy`` is written with arithmetic only, so it takes
CasADi symbols and floats alike.

>>> SUPPORTS["axial-force"].parameters, option_owners()["axial_force"][0]
(('force',), 'axial-force')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

from ..errors import InputError
from .material import Parameter

# what an option's value is when it is not given: a quantity of the pre-stretched state
STATE_DEFAULTS = {
    "prestretch_force": "the pre-stretch force, the membrane's axial force on the disk in the pre-stretched state",
    "top_position": "the pre-stretched top position delta L",
}


@dataclass(frozen=True)
class Option:
    """Declaration of one option of a support.

    Parameters
    ----------
    key : str
        Field of :class:`~wrinkle_casadi.case.Case`, case-file key and long option of the
        command line (``_`` becomes ``-``).
    entry : str
        The entry of the parameter vector it sets.
    meaning : str
        One line for messages and help texts, with the unit.
    default : str or None
        The value when the option is not given: a key of :data:`STATE_DEFAULTS`; ``None``
        makes the option required by its support.
    minimum : float
        Smallest allowed value (``-inf``: none).
    """

    key: str
    entry: str
    meaning: str
    default: str | None = None
    minimum: float = -math.inf

    @property
    def parameter(self) -> Parameter:
        """The option as a declared parameter, for its allowed values and their check."""
        return Parameter(self.key, self.meaning, minimum=self.minimum)

    @property
    def allowed(self) -> str:
        """The allowed values in words: ``>= 0`` or ``finite``."""
        return self.parameter.allowed

    @property
    def default_meaning(self) -> str:
        """The default in words (``required`` for a required option)."""
        return "required" if self.default is None else STATE_DEFAULTS[self.default]

    def check(self, value: Any) -> float:
        """The value as a float; raise :class:`InputError` naming the key if it is not allowed."""
        return self.parameter.check(self.key, value)


class Support:
    """Base class of a support of the top disk (see the module docstring).

    A subclass is a frozen dataclass without fields: class variables ``name``,
    ``description``, ``options`` and ``top_free`` declare it, and it writes ``energy``
    and, where they differ from these, ``applied_force``, ``start_values`` and
    ``start_conflict``.
    """

    name: ClassVar[str]
    description: ClassVar[str]
    options: ClassVar[tuple[Option, ...]] = ()
    top_free: ClassVar[bool] = True

    @property
    def parameters(self) -> tuple[str, ...]:
        """The support's own entries of the parameter vector."""
        return tuple(option.entry for option in self.options)

    @property
    def loads(self) -> tuple[str, ...]:
        """The entries a path may move: all of the support's own."""
        return self.parameters

    def energy(self, z: Any, scalars: Mapping[str, Any]) -> Any:
        """The node term: the support's energy at ``z_N = z`` (``scalars`` by entry name)."""
        raise NotImplementedError

    def defaults(self, case: Any, prestretch_force: float, top_position: float) -> dict[str, float]:
        """The support's values for a membrane: the case's options, else their defaults.

        Parameters
        ----------
        case : Case
            The membrane's case; an option's field holds its value or ``None``.
        prestretch_force, top_position : float
            The axial force on the top disk and its position in the pre-stretched state.

        Returns
        -------
        dict
            Entry of the parameter vector -> value.
        """
        state = {"prestretch_force": prestretch_force, "top_position": top_position}
        values = {}
        for option in self.options:
            given = getattr(case, option.key)
            values[option.entry] = state[option.default] if given is None else given
        return values

    def applied_force(self, z: float, values: Mapping[str, float]) -> float | None:
        """The force the support applies to the disk along ``+z`` (``None``: the membrane's reaction)."""
        return None

    def start_values(self, values: Mapping[str, float], prestretch_force: float,
                     top_position: float) -> dict[str, float] | None:
        """Values of some of the support's entries with which the pre-stretched state is an equilibrium.

        Returning them asks the membrane to start from the zero-load equilibrium with
        ``values`` instead of the pre-stretched state: it steps those entries from these
        values to ``values`` by Newton load stepping from the pre-stretched state (one
        Newton solve when the whole step converges).  ``None`` (the default): the
        membrane starts from the pre-stretched state itself.

        Parameters
        ----------
        values : mapping
            The support's values for the membrane (:meth:`defaults`), by entry.
        prestretch_force, top_position : float
            The membrane's axial force on the top disk and its position in the
            pre-stretched state.
        """
        return None

    def start_conflict(self, values: Mapping[str, float], prestretch_force: float) -> str | None:
        """Why the membrane's start is not an equilibrium with ``values`` (``None`` if it is)."""
        return None

    def case_conflict(self, given: Mapping[str, float], aspect: float, delta: float) -> str | None:
        """Why the options ``given`` (key -> value, only those set) admit no unloaded state to
        start from, for a tube of undeformed length ``aspect`` pre-stretched by ``delta``
        (``None`` if they do)."""
        return None


SUPPORTS: dict[str, Any] = {}


def register(cls: type[Support]) -> type[Support]:
    """Class decorator: check a support's declaration and add one instance to :data:`SUPPORTS`.

    Raises ``TypeError`` if the name is taken, if an option's key or entry repeats one of
    the support's or another support's, or if a default is not a key of
    :data:`STATE_DEFAULTS`.
    """
    if cls.name in SUPPORTS and type(SUPPORTS[cls.name]).__qualname__ != cls.__qualname__:
        raise TypeError(f"support name {cls.name!r} is taken")
    taken = {value: other.name for other in SUPPORTS.values() if other.name != cls.name
             for option in other.options for value in (option.key, option.entry)}
    seen: set[str] = set()
    for option in cls.options:
        for value in {option.key, option.entry}:
            if value in taken or value in seen:
                raise TypeError(f"{cls.__name__}: option {value!r} is taken by the "
                                f"{taken.get(value, cls.name)} support; give the option another name")
            seen.add(value)
        if option.default is not None and option.default not in STATE_DEFAULTS:
            raise TypeError(f"{cls.__name__}: default {option.default!r} of {option.key!r} must be one of "
                            f"{', '.join(STATE_DEFAULTS)} or None")
    SUPPORTS[cls.name] = cls()
    return cls


def option_owners() -> dict[str, tuple[str, Option]]:
    """Every registered support's options: key -> (support name, declaration)."""
    return {option.key: (support.name, option) for support in SUPPORTS.values() for option in support.options}


def support_of(end: Any) -> Any:
    """The registered support named ``end``; :class:`InputError` naming the allowed names otherwise."""
    if not isinstance(end, str) or end not in SUPPORTS:
        raise InputError(f"end must be one of {', '.join(SUPPORTS)}, got {end!r}")
    return SUPPORTS[end]


@register
@dataclass(frozen=True)
class FixedEnd(Support):
    """The top disk held at ``z_N = delta L``."""

    name: ClassVar[str] = "fixed"
    description: ClassVar[str] = "held at z = delta L"
    top_free: ClassVar[bool] = False

    def energy(self, z: Any, scalars: Mapping[str, Any]) -> Any:
        return 0


@register
@dataclass(frozen=True)
class DeadForceEnd(Support):
    """The top disk free to slide under a dead axial force ``F`` (energy ``-F z_N``).

    ``F`` defaults to the pre-stretch force, so the pre-stretched state is an equilibrium;
    ``F = 0`` is a closed tube pushed only by the pressure on its ends.
    """

    name: ClassVar[str] = "axial-force"
    description: ClassVar[str] = "free to slide under a dead axial force"
    options: ClassVar[tuple[Option, ...]] = (
        Option("axial_force", "force", "dead axial force F on the top disk in units of C1 H0 A0 (0: a closed tube "
               "pushed only by the pressure)", default="prestretch_force"),)

    def energy(self, z: Any, scalars: Mapping[str, Any]) -> Any:
        return -scalars["force"] * z

    def applied_force(self, z: float, values: Mapping[str, float]) -> float | None:
        return values["force"]

    def start_conflict(self, values: Mapping[str, float], prestretch_force: float) -> str | None:
        # released from the pre-stretch force, the unloaded tube has no unique state
        if abs(values["force"] - prestretch_force) > 1e-12:
            return f"the dead force {values['force']:g} differs from the pre-stretch force {prestretch_force:g}"
        return None


@register
@dataclass(frozen=True)
class SpringEnd(Support):
    """The top disk free to slide on a linear axial spring (energy ``K/2 (z_N - z_rest)^2``).

    The spring's force on the disk is ``-K (z_N - z_rest)``.  ``z_rest`` defaults to the
    pre-stretched top position ``delta L``, where the spring carries nothing while the
    membrane pulls the disk down by the pre-stretch force ``F_pre``; so the membrane
    starts from the zero-load equilibrium with the spring, stepped to from the rest
    position ``z_rest + F_pre / K`` that holds the pre-stretched state
    (:meth:`start_values`).  ``K -> inf`` holds the disk at ``z_rest`` (the ``fixed``
    top for the default rest position); ``K = 0`` is the dead force ``F = 0`` of
    ``axial-force``, which holds no pre-stretch.
    """

    name: ClassVar[str] = "spring"
    description: ClassVar[str] = "free to slide on a linear axial spring"
    options: ClassVar[tuple[Option, ...]] = (
        Option("spring_stiffness", "spring_stiffness", "stiffness K of the axial spring in units of C1 H0",
               minimum=0.0),
        Option("spring_rest", "spring_rest", "rest position z_rest of the spring, z/A0", default="top_position"),
    )

    def energy(self, z: Any, scalars: Mapping[str, Any]) -> Any:
        return scalars["spring_stiffness"] / 2 * (z - scalars["spring_rest"]) ** 2

    def applied_force(self, z: float, values: Mapping[str, float]) -> float | None:
        return values["spring_stiffness"] * (values["spring_rest"] - z)

    def start_values(self, values: Mapping[str, float], prestretch_force: float,
                     top_position: float) -> dict[str, float] | None:
        """The rest position at which the spring pushes the pre-stretched disk up by ``F_pre``
        (``None`` for ``K = 0``: no rest position does)."""
        stiffness = values["spring_stiffness"]
        if stiffness == 0:
            return None
        return {"spring_rest": top_position + prestretch_force / stiffness}

    def case_conflict(self, given: Mapping[str, float], aspect: float, delta: float) -> str | None:
        # below L the spring holds the disk where the membrane is axially compressed: the
        # unloaded membrane is slack (below 0, inverted), and every solve and path starts there.
        # At L the unloaded membrane is the stress-free tube at the slack corner: the start of
        # delta = 1 (the default rest position there), out of reach of the load stepping from a
        # pre-stretched state, whose Jacobian turns singular on the way
        rest = given.get("spring_rest")
        if rest is None:
            return None
        if rest < aspect:
            return (f"spring_rest = {rest:g} is below the undeformed length L = {aspect:g}, where the "
                    f"unloaded membrane is slack; give spring_rest >= {aspect:g}")
        if rest == aspect and delta > 1:
            return (f"spring_rest = {rest:g} is the undeformed length L, where the membrane pre-stretched by "
                    f"delta = {delta:g} would unload to the slack corner; give spring_rest > {aspect:g}, "
                    "or delta = 1")
        return None

    def start_conflict(self, values: Mapping[str, float], prestretch_force: float) -> str | None:
        # K = 0 is the closed tube released from the pre-stretch force: no unique unloaded state
        if values["spring_stiffness"] == 0 and abs(prestretch_force) > 1e-12:
            return f"a spring of stiffness 0 carries none of the pre-stretch force {prestretch_force:g}"
        return None
