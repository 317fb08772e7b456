"""The case: a frozen, validated description of one membrane problem.

A :class:`Case` holds everything that defines the membrane and its discretisation;
a :class:`Load` says what is prescribed (gas pressure, gas volume, fluid level or fluid
volume) and its value.  :class:`Dimensions` converts millimetres, megapascals and kg/m^3
into the dimensionless case and back.  Invalid input raises :class:`InputError` at
construction with the value received and what is allowed.

Examples
--------
>>> from wrinkle_casadi import LinearThickness
>>> case = Case(aspect=8, thickness=LinearThickness(0.5), delta=1.2)
>>> case.elements
100
>>> Load("pressure", 0.5).kind
'pressure'
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .errors import InputError, check_finite, shown
from .model.controls import LOAD_KINDS, Control, control_of
from .model.material import Material, MooneyRivlin, material_from_dict
from .model.names import ENERGIES, MAX_NODES, SWITCHES
from .model.supports import option_owners, support_of
from .model.thickness import Thickness, UniformThickness, thickness_from_dict

NODES_ALLOWED = f"an integer from 5 to {MAX_NODES} (4 to {MAX_NODES - 1} elements)"
MAX_SMOOTH_WIDTH = 0.1  # the smooth switch's half-width, in stretch units (the tests use 0.0025 to 0.02)


PRESTRETCH_MODES = ("relaxed", "standard")
# the options of every registered support (key -> support name, declaration): one Case field each
SUPPORT_OPTIONS = option_owners()


def _choice(name: str, value: Any, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise InputError(f"{name} must be one of {', '.join(allowed)}, got {value!r}")
    return value


def _with_support_options(cls: type) -> type:
    """Add one keyword-only field per support option (:data:`SUPPORT_OPTIONS`), default ``None``."""
    for key in SUPPORT_OPTIONS:
        if key in cls.__annotations__:
            raise TypeError(f"support option {key!r} is the name of a Case field; give the option another key")
        cls.__annotations__[key] = "float | None"
        setattr(cls, key, field(default=None, kw_only=True))
    return cls


@dataclass(frozen=True)
@_with_support_options
class Case:
    """One membrane problem (dimensionless, see ``docs/theory.md``).

    Parameters
    ----------
    aspect : float
        ``L = L0/A0``, undeformed length over undeformed radius (> 0).
    thickness : Thickness
        Profile ``h(Z)`` (positive, mean 1).
    material : Material
        Material law; default Mooney-Rivlin with ``alpha = 0.1``.
    energy : {"relaxed", "standard"}
        Relaxed (tension field) or standard energy.
    switching : {"exact", "smooth"}
        State switching of the relaxed energy.
    smooth_width : float
        Half-width of the smooth step in stretch units (> 0; used by ``smooth``).
    delta : float
        Axial pre-stretch ``Lf/L0 >= 1``.
    prestretch : {"relaxed", "standard"}
        How the pre-stretched state is computed (``docs/theory.md`` section 8).
    end : str
        The support of the top disk, a name in
        :data:`~wrinkle_casadi.model.supports.SUPPORTS`: ``fixed`` (held at
        ``z = delta L``), ``axial-force`` (free to slide under a dead axial force), ...
    fluid_density : float or None
        Dimensionless fluid weight ``rho g A0^2 / (C1 H0)`` (> 0), needed by fluid loads.
    nodes : int
        Number of mesh nodes, ``N + 1`` for ``N >= 4`` elements on a uniform grid.
    axial_force, ... : float or None
        Keyword only: the options of the supports (:data:`SUPPORT_OPTIONS`), one field
        each, ``None`` when not given (the support's default).  Only the options of
        ``end`` may be given, and a required one must be: ``axial_force`` is the dead
        force of ``axial-force`` (default: the pre-stretch force; ``0`` is a closed tube
        whose ends are pushed only by the pressure).
    """

    aspect: float = 8.0
    thickness: Thickness = field(default_factory=UniformThickness)
    material: Material = field(default_factory=MooneyRivlin)
    energy: str = "relaxed"
    switching: str = "exact"
    smooth_width: float = 0.01
    delta: float = 1.0
    prestretch: str = "relaxed"
    end: str = "fixed"
    fluid_density: float | None = None
    nodes: int = 101

    def __post_init__(self) -> None:
        aspect = check_finite("aspect", self.aspect)
        if aspect <= 0:
            raise InputError(f"aspect L must be positive, got {self.aspect!r}")
        delta = check_finite("delta", self.delta)
        if delta < 1:
            raise InputError(f"delta (axial pre-stretch) must be >= 1, got {self.delta!r}")
        width = check_finite("smooth_width", self.smooth_width)
        if not 0 < width <= MAX_SMOOTH_WIDTH:
            raise InputError(f"smooth_width must be positive and at most {MAX_SMOOTH_WIDTH:g} (a half-width in "
                             f"stretch units; wider steps change the answer), got {self.smooth_width!r}")
        _choice("energy", self.energy, ENERGIES)
        _choice("switching", self.switching, SWITCHES)
        _choice("prestretch", self.prestretch, PRESTRETCH_MODES)
        support = support_of(self.end)
        if isinstance(self.nodes, bool) or not isinstance(self.nodes, int):
            if isinstance(self.nodes, float) and self.nodes.is_integer():
                object.__setattr__(self, "nodes", int(self.nodes))
            else:
                raise InputError(f"nodes must be {NODES_ALLOWED}, got {shown(self.nodes)}")
        if not 5 <= self.nodes <= MAX_NODES:
            raise InputError(f"nodes must be {NODES_ALLOWED}, got {shown(self.nodes)}")
        self._check_support_options(support, aspect, delta)
        if self.fluid_density is not None:
            rho = check_finite("fluid_density", self.fluid_density)
            if rho <= 0:
                raise InputError(f"fluid_density must be positive, got {self.fluid_density!r}")
            object.__setattr__(self, "fluid_density", rho)
        for name in ("thickness", "material"):
            if not hasattr(getattr(self, name), "to_dict"):
                raise InputError(f"{name} must be a {name} object, got {getattr(self, name)!r}")
        check_prestretch = getattr(self.material, "check_prestretch", None)
        if check_prestretch is not None:  # a locking material limits the pre-stretch
            check_prestretch(delta)
        object.__setattr__(self, "aspect", aspect)
        object.__setattr__(self, "delta", delta)
        object.__setattr__(self, "smooth_width", width)

    def _check_support_options(self, support: Any, aspect: float, delta: float) -> None:
        """Each given support option is allowed and belongs to ``end``; the required ones are given;
        together they admit a tense unloaded state (:meth:`~wrinkle_casadi.model.supports.Support.case_conflict`)."""
        for key, (owner, option) in SUPPORT_OPTIONS.items():
            if getattr(self, key) is None:
                continue
            value = option.check(getattr(self, key))
            if owner != self.end:
                raise InputError(f"{key} = {value:g} is an option of end {owner}, not of end {self.end}; "
                                 f"set end to {owner} or leave {key} out")
            object.__setattr__(self, key, value)
        for option in support.options:
            if option.default is None and getattr(self, option.key) is None:
                raise InputError(f"end {self.end} needs {option.key} ({option.meaning})")
        given = {option.key: getattr(self, option.key) for option in support.options
                 if getattr(self, option.key) is not None}
        conflict = support.case_conflict(given, aspect, delta)
        if conflict is not None:
            raise InputError(conflict)

    @property
    def elements(self) -> int:
        """Number of elements ``N``."""
        return self.nodes - 1

    def replace(self, **changes: Any) -> "Case":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (see :func:`case_from_dict`)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["thickness"] = self.thickness.to_dict()
        out["material"] = self.material.to_dict()
        return out


def case_from_dict(data: dict[str, Any]) -> Case:
    """Rebuild a :class:`Case` from :meth:`Case.to_dict` output."""
    data = dict(data)
    data["thickness"] = thickness_from_dict(data["thickness"])
    data["material"] = material_from_dict(data["material"])
    return Case(**data)


@dataclass(frozen=True)
class Load:
    """What is prescribed, and its value.

    ``kind`` is ``pressure`` (gas pressure ``p``), ``volume-ratio`` (gas volume ``V/Vpre``),
    ``fluid-level`` (surface height ``zw`` above the bottom end) or ``fluid-volume-ratio``
    (fluid volume ``Vf/Vpre``); ``Vpre`` is the volume of the pre-stretched state.
    """

    kind: str
    value: float

    def __post_init__(self) -> None:
        _choice("load kind", self.kind, LOAD_KINDS)
        value = check_finite(self.kind, self.value)
        self.control.check_value(value, self.value)
        object.__setattr__(self, "value", value)

    @property
    def control(self) -> Control:
        """The control this load selects (:mod:`wrinkle_casadi.model.controls`)."""
        return control_of(self.kind)

    @property
    def is_fluid(self) -> bool:
        return self.control.fluid

    def check_against(self, case: Case) -> None:
        """Raise :class:`InputError` if the case cannot carry this load."""
        if self.is_fluid and case.fluid_density is None:
            raise InputError(f"a {self.kind} load needs a positive fluid_density, got none")

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "value": self.value}


@dataclass(frozen=True)
class Dimensions:
    """Dimensional data of a membrane; converts to the dimensionless :class:`Case`.

    Lengths in millimetres, moduli in megapascals, density in kg/m^3, ``g`` in m/s^2.
    Scales: lengths ``A0``, pressures ``C1 H0 / A0``, forces ``C1 H0 A0``, energies
    ``C1 H0 A0^2``, fluid weight ``rho g A0^2 / (C1 H0)``.

    The material is Mooney-Rivlin with ``alpha = c2_mpa / c1_mpa`` unless ``material`` is
    given: a dictionary as :meth:`Material.to_dict` gives it, with its moduli (the
    parameters declared ``modulus=True``) in MPa.  ``c1_mpa`` is then the unit of the
    moduli of the dimensionless case, and ``c2_mpa`` must be 0.

    Examples
    --------
    >>> d = Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.1, c2_mpa=0.01)
    >>> d.aspect, round(d.alpha, 12), round(d.pressure_scale_kpa, 6)
    (8.0, 0.1, 1.0)
    >>> Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.5,
    ...            material={"name": "mooney-rivlin", "alpha": 0.2}).case_material()
    MooneyRivlin(alpha=0.2)
    """

    radius_mm: float
    length_mm: float
    thickness_mm: float
    c1_mpa: float
    c2_mpa: float = 0.0
    density_kg_m3: float | None = None
    gravity_m_s2: float = 9.81
    material: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        for name in ("radius_mm", "length_mm", "thickness_mm", "c1_mpa", "gravity_m_s2"):
            value = check_finite(name, getattr(self, name))
            if value <= 0:
                raise InputError(f"{name} must be positive, got {getattr(self, name)!r}")
        if check_finite("c2_mpa", self.c2_mpa) < 0:
            raise InputError(f"c2_mpa must be >= 0, got {self.c2_mpa!r}")
        if self.density_kg_m3 is not None and check_finite("density_kg_m3", self.density_kg_m3) <= 0:
            raise InputError(f"density_kg_m3 must be positive, got {self.density_kg_m3!r}")
        if self.material is not None:
            material = material_from_dict(self.material)  # checked in the units given
            if self.c2_mpa != 0:
                raise InputError(f"c2_mpa sets the Mooney-Rivlin ratio of the default material; with the "
                                 f"{material.name} material given, c2_mpa must be 0, got {self.c2_mpa!r}")

    @property
    def aspect(self) -> float:
        return self.length_mm / self.radius_mm

    @property
    def alpha(self) -> float:
        return self.c2_mpa / self.c1_mpa

    @property
    def pressure_scale_kpa(self) -> float:
        """``C1 H0 / A0`` in kPa."""
        return self.c1_mpa * 1e3 * self.thickness_mm / self.radius_mm

    @property
    def force_scale_n(self) -> float:
        """``C1 H0 A0`` in newtons."""
        return self.c1_mpa * 1e6 * self.thickness_mm * 1e-3 * self.radius_mm * 1e-3

    @property
    def volume_scale_ml(self) -> float:
        """``A0^3`` in millilitres."""
        return (self.radius_mm * 1e-1) ** 3

    @property
    def fluid_density(self) -> float | None:
        """Dimensionless fluid weight ``rho g A0^2 / (C1 H0)``."""
        if self.density_kg_m3 is None:
            return None
        weight = self.density_kg_m3 * self.gravity_m_s2 * (self.radius_mm * 1e-3) ** 2
        return weight / (self.c1_mpa * 1e6 * self.thickness_mm * 1e-3)

    def case_material(self) -> Material:
        """The material in units of ``C1``: moduli given in MPa are divided by ``c1_mpa``."""
        if self.material is None:
            return MooneyRivlin(self.alpha)
        return material_from_dict(self.material, c1=self.c1_mpa)

    def case(self, **fields: Any) -> Case:
        """The dimensionless case; other :class:`Case` fields are passed through."""
        material = fields.pop("material", None) or self.case_material()
        return Case(aspect=self.aspect, material=material, fluid_density=self.fluid_density, **fields)

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        if out["material"] is None:
            del out["material"]
        return out
