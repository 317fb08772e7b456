r"""Hyperelastic material laws of an incompressible membrane.

A material gives the strain energy per unit undeformed volume as a function of the two
in-plane principal stretches, in units of :math:`C_1`.  The thickness stretch follows from
incompressibility, :math:`\lambda_3 = 1/(\lambda_1\lambda_2)`.

Mooney-Rivlin (``alpha = C2/C1``; neo-Hookean is ``alpha = 0``)::

    W  = (I1 - 3) + alpha (I2 - 3)
    I1 = l1^2 + l2^2 + 1/(l1^2 l2^2)
    I2 = 1/l1^2 + 1/l2^2 + l1^2 l2^2
    W1 = dW/dl1 = 2 (l1 - l1^-3 l2^-2)(1 + alpha l2^2)
    W2 = dW/dl2 = 2 (l2 - l2^-3 l1^-2)(1 + alpha l1^2)

For every isotropic incompressible material the uniaxial (natural) width of a strip
stretched by ``l`` is ``l^-1/2``, so the wrinkling criterion of
:mod:`wrinkle_casadi.model.relaxation` holds for any material behind this interface, and
the uniaxial energy is ``Wbar(l) = W(l, l^-1/2)``.

A material is a frozen dataclass derived from :class:`Material` and registered with
:func:`register`.  It declares its parameters once, as :class:`Parameter` entries of the
class variable ``parameters`` (name, meaning, allowed values, whether it is a modulus,
whether it is a list), and writes a static ``strain_energy(l1, l2, *values)`` that works on
CasADi ``SX`` and on NumPy arrays alike, with ``values`` the flat
:meth:`Material.parameter_values`.  Validation, ``to_dict``/:func:`material_from_dict`,
the case-file keys, the command-line flags, the dimensional input and the continuation in
a material parameter all read the declaration.

This module never imports CasADi: a law that needs a function such as ``log`` takes it from
the module of its arguments (:func:`symbolic_module`).
"""

from __future__ import annotations

import dataclasses
import math
import re
import sys
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..errors import InputError, check_finite

# names of the problem's parameter vector and of the case parameters of a continuation:
# no material parameter takes one of them (flat names ``name_k`` of a list never do)
RESERVED_NAMES = ("pressure", "density", "level", "force", "volume", "fluid_volume", "width", "bottom_radius",
                  "top_radius", "top_position", "thickness", "spring_stiffness", "spring_rest", "delta", "M")


@dataclass(frozen=True)
class Parameter:
    """Declaration of one parameter of a material law.

    Parameters
    ----------
    name : str
        Field of the material class and key of its dictionary.
    meaning : str
        One line for messages, help texts and plot labels.
    minimum : float
        Smallest allowed value (``-inf``: none).
    strict : bool
        The minimum itself is not allowed (``> minimum`` instead of ``>= minimum``).
    nonzero : bool
        Zero is not allowed.
    modulus : bool
        A modulus in units of ``C1``: with dimensional input it is given in MPa and
        divided by ``c1_mpa``.
    sequence : bool
        A list of values, one per term; its flat names are ``name_1, name_2, ...``.
    option : str or None
        Key in case files and long option of the command line (``_`` becomes ``-``);
        default ``name``.
    """

    name: str
    meaning: str
    minimum: float = -math.inf
    strict: bool = False
    nonzero: bool = False
    modulus: bool = False
    sequence: bool = False
    option: str | None = None

    @property
    def key(self) -> str:
        """The case-file key (and command-line option) of the parameter."""
        return self.option or self.name

    @property
    def allowed(self) -> str:
        """The allowed values in words: ``>= 0``, ``> 0``, ``nonzero``, ``finite``."""
        words = []
        if self.minimum > -math.inf:
            words.append(f"{'>' if self.strict else '>='} {self.minimum:g}")
        if self.nonzero and not (self.minimum >= 0 and self.strict):
            words.append("nonzero")
        return " and ".join(words) or "finite"

    def check(self, label: str, value: Any) -> float:
        """One value as a float, checked against the declaration.

        Parameters
        ----------
        label : str
            The name of the value in messages (a flat name such as ``mu_2``).
        value : Any
            The value.

        Returns
        -------
        float
            The value.

        Raises
        ------
        InputError
            If it is not a finite number, or not allowed (:attr:`allowed`).

        Examples
        --------
        >>> Parameter("jm", "Gent lock", minimum=0.0, strict=True).check("jm", 0)
        Traceback (most recent call last):
        ...
        wrinkle_casadi.errors.InputError: jm must be > 0 (Gent lock), got 0
        """
        number = check_finite(label, value)
        below = number <= self.minimum if self.strict else number < self.minimum
        if below or (self.nonzero and number == 0):
            raise InputError(f"{label} must be {self.allowed} ({self.meaning}), got {value!r}")
        return number


class Material:
    """Base class of a material law (see the module docstring).

    A subclass is a frozen dataclass whose fields are exactly the declared
    ``parameters`` (in order), with a class variable ``name``, a static
    ``strain_energy(l1, l2, *values)`` and ``shear_modulus()``.  It may add joint checks
    of its values in :meth:`check` and a limit of the pre-stretch in
    :meth:`check_prestretch`.  Constructing one checks every value against its
    declaration, converts it to a float (a list to a tuple of floats) and runs
    :meth:`check`.

    Raises
    ------
    InputError
        On construction, for a value its declaration does not allow, or a failed joint
        check.
    """

    name: ClassVar[str]
    parameters: ClassVar[tuple[Parameter, ...]] = ()

    def __post_init__(self) -> None:
        for p in self.parameters:
            value = getattr(self, p.name)
            if p.sequence:
                if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__") or len(value) == 0:
                    raise InputError(f"{p.name} must be a list of one or more numbers ({p.meaning}), got {value!r}")
                value = tuple(p.check(f"{p.name}_{k + 1}", v) for k, v in enumerate(value))
            else:
                value = p.check(p.name, value)
            object.__setattr__(self, p.name, value)
        self.check()

    def check(self) -> None:
        """Joint checks of the values; none by default.

        Raises
        ------
        InputError
            If the values do not go together (in a subclass).
        """

    def check_prestretch(self, delta: float) -> None:
        """Check that an axial pre-stretch ``delta`` is within the material's reach.

        The section stretches of a uniform-tension pre-stretch average ``delta``, so a
        material that locks in uniaxial tension limits ``delta`` to below its lock
        stretch; nothing to check for a material without a lock.

        Parameters
        ----------
        delta : float
            The axial pre-stretch.

        Raises
        ------
        InputError
            If ``delta`` is out of reach (in a subclass).
        """

    @staticmethod
    def strain_energy(l1: Any, l2: Any, *values: Any) -> Any:
        """``W(l1, l2)`` per unit undeformed volume, in units of ``C1``.

        Parameters
        ----------
        l1, l2 : float, numpy.ndarray or casadi.SX
            Meridional and hoop stretches.
        *values : float or casadi.SX
            The flat parameter values (:meth:`parameter_values`).

        Returns
        -------
        float, numpy.ndarray or casadi.SX
            The energy, of the type of the stretches.

        Raises
        ------
        NotImplementedError
            In the base class.
        """
        raise NotImplementedError

    def shear_modulus(self) -> float:
        """Small-strain shear modulus in units of ``C1`` (``Wbar''(1)/3``).

        Returns
        -------
        float
            The modulus.

        Raises
        ------
        NotImplementedError
            In the base class.
        """
        raise NotImplementedError

    def _flat(self) -> list[tuple[str, Parameter, float]]:
        """``(flat name, declaration, value)`` of every value, lists unrolled."""
        out: list[tuple[str, Parameter, float]] = []
        for p in self.parameters:
            value = getattr(self, p.name)
            if p.sequence:
                out += [(f"{p.name}_{k + 1}", p, v) for k, v in enumerate(value)]
            else:
                out.append((p.name, p, value))
        return out

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Flat names of the values (``mu_1, mu_2`` for a list ``mu``), as in :meth:`parameter_values`."""
        return tuple(name for name, _, _ in self._flat())

    def parameter_values(self) -> tuple[float, ...]:
        """The values as one flat tuple (lists unrolled), as ``strain_energy`` takes them.

        Returns
        -------
        tuple of float
            In the order of :attr:`parameter_names`.

        Examples
        --------
        >>> Ogden(mu=(1.0, 0.5), alpha=(2.0, -2.0)).parameter_values()
        (1.0, 0.5, 2.0, -2.0)
        """
        return tuple(value for _, _, value in self._flat())

    def declaration(self, name: str) -> Parameter:
        """The declared parameter of a flat name (``mu_2`` is an entry of the list ``mu``).

        Parameters
        ----------
        name : str
            A flat name of :attr:`parameter_names`.

        Returns
        -------
        Parameter
            Its declaration.

        Raises
        ------
        InputError
            If ``name`` is not a parameter of the law.
        """
        for flat, p, _ in self._flat():
            if flat == name:
                return p
        raise InputError(f"{name!r} is not a parameter of the {self.name} material; its parameters: "
                         f"{', '.join(self.parameter_names)}")

    def with_values(self, values: Any) -> "Material":
        """The same law with other flat values (validated; list lengths kept).

        Parameters
        ----------
        values : iterable of float
            One value a flat name, in the order of :attr:`parameter_names`.

        Returns
        -------
        Material
            A law of the same class.

        Raises
        ------
        InputError
            For another number of values, or a value the declaration does not allow.
        """
        values = list(values)
        if len(values) != len(self.parameter_names):
            raise InputError(f"{self.name} takes {len(self.parameter_names)} values, got {len(values)}")
        fields: dict[str, Any] = {}
        for p in self.parameters:
            count = len(getattr(self, p.name)) if p.sequence else 1
            taken, values = values[:count], values[count:]
            fields[p.name] = tuple(taken) if p.sequence else taken[0]
        return type(self)(**fields)

    def with_value(self, name: str, value: float) -> "Material":
        """The same law with the flat value ``name`` replaced (validated).

        Parameters
        ----------
        name : str
            A flat name of :attr:`parameter_names`.
        value : float
            Its value.

        Returns
        -------
        Material
            A law of the same class.

        Raises
        ------
        InputError
            If ``name`` is not a parameter or ``value`` is not allowed.

        Examples
        --------
        >>> MooneyRivlin(0.1).with_value("alpha", 0.3)
        MooneyRivlin(alpha=0.3)
        """
        self.declaration(name)
        names = self.parameter_names
        values = list(self.parameter_values())
        values[names.index(name)] = value
        return self.with_values(values)

    def to_dict(self) -> dict[str, Any]:
        """The law as a dictionary (see :func:`material_from_dict`).

        Returns
        -------
        dict
            ``{"name": ..., <parameter>: value or list}``.

        Examples
        --------
        >>> Ogden(mu=(2.0,), alpha=(2.0,)).to_dict()
        {'name': 'ogden', 'mu': [2.0], 'alpha': [2.0]}
        """
        out: dict[str, Any] = {"name": self.name}
        for p in self.parameters:
            value = getattr(self, p.name)
            out[p.name] = list(value) if p.sequence else value
        return out


MATERIALS: dict[str, type[Material]] = {}
# names that stand for a registered law with fixed values
ALIASES: dict[str, dict[str, Any]] = {"neo-hookean": {"name": "mooney-rivlin", "alpha": 0.0}}


def register(cls: type[Material]) -> type[Material]:
    """Class decorator: check a material's declaration and add it to :data:`MATERIALS`.

    Parameters
    ----------
    cls : type
        A frozen dataclass derived from :class:`Material`.

    Returns
    -------
    type
        ``cls``.

    Raises
    ------
    TypeError
        If the dataclass fields are not the declared parameters, if a name is reserved
        (:data:`RESERVED_NAMES`) or a flat name of a list, or if the law's name or an option
        key is taken by another registered material.
    """
    fields = [f.name for f in dataclasses.fields(cls)]
    declared = [p.name for p in cls.parameters]
    if fields != declared:
        raise TypeError(f"{cls.__name__}: the fields {fields} must be the declared parameters {declared}")
    for p in cls.parameters:
        flat_name = any(re.fullmatch(rf"{re.escape(q.name)}_\d+", p.name) for q in cls.parameters if q.sequence)
        if p.name in RESERVED_NAMES or flat_name:
            raise TypeError(f"{cls.__name__}: parameter name {p.name!r} is reserved or a flat name of a list")
    name = cls.name
    if name in ALIASES or (name in MATERIALS and MATERIALS[name].__qualname__ != cls.__qualname__):
        raise TypeError(f"material name {name!r} is taken")
    keys = {p.key for p in cls.parameters}
    for other in MATERIALS.values():
        shared = keys & {p.key for p in other.parameters} if other.name != name else set()
        if shared:
            raise TypeError(f"{cls.__name__}: option {sorted(shared)[0]!r} is taken by the {other.name} material; "
                            "give the parameter another option")
    MATERIALS[name] = cls
    return cls


def symbolic_module(*values: Any) -> Any:
    """The ``casadi`` module if one of ``values`` is a CasADi expression, else ``numpy``.

    A law that needs ``log1p`` or a branch (``if_else`` / ``where``) takes it from here, so
    that it evaluates on ``SX`` and on arrays without this module importing CasADi.

    Parameters
    ----------
    *values : Any
        The arguments of the law.

    Returns
    -------
    module
        ``casadi`` or ``numpy``.

    Examples
    --------
    >>> symbolic_module(1.0, np.ones(2)).__name__
    'numpy'
    """
    for value in values:
        if type(value).__module__.split(".")[0] == "casadi":
            return sys.modules["casadi"]
    return np


def where(module: Any, condition: Any, yes: Any, no: Any) -> Any:
    """``if_else`` of CasADi or ``where`` of NumPy (a scalar for scalar input).

    Parameters
    ----------
    module : module
        What :func:`symbolic_module` gave.
    condition, yes, no : Any
        The condition and the two branches.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        ``yes`` where ``condition`` holds, else ``no``.

    Examples
    --------
    >>> where(np, 2.0 > 1.0, 3.0, 4.0)
    3.0
    """
    if module is np:
        out = np.where(condition, yes, no)
        return float(out) if out.ndim == 0 else out
    return module.if_else(condition, yes, no)


@register
@dataclass(frozen=True)
class MooneyRivlin(Material):
    """Mooney-Rivlin material with ratio ``alpha = C2/C1 >= 0`` (neo-Hookean: ``0``).

    Parameters
    ----------
    alpha : float
        ``C2/C1``, at least 0.

    Raises
    ------
    InputError
        For a negative or non-finite ``alpha``.

    Examples
    --------
    >>> MooneyRivlin(0.1).strain_energy(1.0, 1.0, 0.1)
    0.0
    """

    alpha: float = 0.1

    name: ClassVar[str] = "mooney-rivlin"
    parameters: ClassVar[tuple[Parameter, ...]] = (
        Parameter("alpha", "Mooney-Rivlin ratio C2/C1; 0 is neo-Hookean", minimum=0.0),)

    @staticmethod
    def strain_energy(l1: Any, l2: Any, alpha: Any) -> Any:
        """``W = (I1 - 3) + alpha (I2 - 3)`` per unit undeformed volume, in units of ``C1``.

        Parameters
        ----------
        l1, l2 : float, numpy.ndarray or casadi.SX
            Meridional and hoop stretches.
        alpha : float or casadi.SX
            ``C2/C1``.

        Returns
        -------
        float, numpy.ndarray or casadi.SX
            The energy.
        """
        i1 = l1**2 + l2**2 + 1 / (l1**2 * l2**2)
        i2 = 1 / l1**2 + 1 / l2**2 + l1**2 * l2**2
        return (i1 - 3) + alpha * (i2 - 3)

    @staticmethod
    def stress_derivatives(l1: Any, l2: Any, alpha: Any) -> tuple[Any, Any]:
        """Closed-form ``(dW/dl1, dW/dl2)``, used to check the automatic derivatives.

        Parameters
        ----------
        l1, l2 : float, numpy.ndarray or casadi.SX
            Meridional and hoop stretches.
        alpha : float or casadi.SX
            ``C2/C1``.

        Returns
        -------
        (w1, w2)
            ``2 (l1 - l1^-3 l2^-2)(1 + alpha l2^2)`` and ``2 (l2 - l2^-3 l1^-2)(1 + alpha l1^2)``.

        Examples
        --------
        >>> MooneyRivlin.stress_derivatives(1.0, 1.0, 0.1)
        (0.0, 0.0)
        """
        w1 = 2 * (l1 - l1**-3 * l2**-2) * (1 + alpha * l2**2)
        w2 = 2 * (l2 - l2**-3 * l1**-2) * (1 + alpha * l1**2)
        return w1, w2

    @staticmethod
    def uniaxial_force(stretch: Any, alpha: Any) -> Any:
        """Closed-form ``Wbar'(l) = 2 (l - l^-2)(1 + alpha/l)``.

        Parameters
        ----------
        stretch : float, numpy.ndarray or casadi.SX
            The stretch ``l`` of a strip at its natural width.
        alpha : float or casadi.SX
            ``C2/C1``.

        Returns
        -------
        float, numpy.ndarray or casadi.SX
            The force per unit undeformed area, in units of ``C1``.
        """
        return 2 * (stretch - stretch**-2) * (1 + alpha / stretch)

    def shear_modulus(self) -> float:
        """``2 (1 + alpha)`` in units of ``C1``.

        Returns
        -------
        float
            The modulus.
        """
        return 2.0 * (1.0 + self.alpha)


@register
@dataclass(frozen=True)
class Gent(Material):
    r"""Gent material, ``W = -jm ln(1 - (I1 - 3)/jm)`` in units of ``C1`` (shear modulus ``2 C1``).

    ``jm > 0`` is the largest ``I1 - 3`` (the lock); ``jm -> inf`` is neo-Hookean,
    ``W -> I1 - 3``, and the logarithm is taken as ``log1p`` so that a large ``jm`` keeps
    full precision.

    At and beyond the lock, ``I1 - 3 >= jm``, the energy is ``+inf``.  The logarithm's
    argument is replaced there by a value where it is finite, because ``if_else``
    evaluates both branches, and the derivatives there are those of
    ``lock_stiffness (I1 - 3)``: finite (no NaN reaches a Jacobian through ``0 * inf``),
    and so large that no state beyond the lock balances a load (the residual there stays
    far above any tolerance, so Newton fails and the step is cut), while Ipopt rejects the
    infinite energy.  :meth:`check_prestretch` refuses a pre-stretch at or beyond the lock.

    Parameters
    ----------
    jm : float
        The lock, the largest ``I1 - 3``, positive.

    Raises
    ------
    InputError
        For a ``jm`` that is not a positive finite number.

    Examples
    --------
    >>> Gent(20.0).strain_energy(1.0, 1.0, 20.0)
    0.0
    >>> Gent.strain_energy(3.0, 1.0, 5.0)
    inf
    """

    jm: float

    name: ClassVar[str] = "gent"
    parameters: ClassVar[tuple[Parameter, ...]] = (
        Parameter("jm", "Gent lock, the largest I1 - 3", minimum=0.0, strict=True),)
    # slope of the energy beyond the lock in units of C1: the slope of -jm ln(1 - x/jm),
    # 1/(1 - x/jm), at a relative distance 1e-12 from the lock
    lock_stiffness: ClassVar[float] = 1e12

    @staticmethod
    def strain_energy(l1: Any, l2: Any, jm: Any) -> Any:
        """``W(l1, l2)`` per unit undeformed volume, in units of ``C1``; ``+inf`` from the lock on.

        Parameters
        ----------
        l1, l2 : float, numpy.ndarray or casadi.SX
            Meridional and hoop stretches.
        jm : float or casadi.SX
            The lock, the largest ``I1 - 3``.

        Returns
        -------
        float, numpy.ndarray or casadi.SX
            The energy.
        """
        module = symbolic_module(l1, l2, jm)
        excess = l1**2 + l2**2 + 1 / (l1**2 * l2**2) - 3
        locked = excess >= jm
        ratio = where(module, locked, 0, excess / jm)
        return where(module, locked, math.inf + Gent.lock_stiffness * excess, -jm * module.log1p(-ratio))

    def shear_modulus(self) -> float:
        """``2`` in units of ``C1``, whatever ``jm``.

        Returns
        -------
        float
            The modulus.
        """
        return 2.0

    def lock_stretch(self) -> float:
        """The uniaxial stretch at the lock: ``l^2 + 2/l - 3 = jm``, ``l > 1`` (bisection).

        Returns
        -------
        float
            The stretch, to the last bit (the upper end of the bisection).

        Examples
        --------
        >>> stretch = Gent(0.5).lock_stretch()
        >>> round(stretch, 7), round(stretch**2 + 2 / stretch - 3, 12)
        (1.4592613, 0.5)
        """
        low, high = 1.0, math.sqrt(self.jm + 3.0) + 1.0
        for _ in range(200):
            middle = 0.5 * (low + high)
            if middle in (low, high):
                break
            if middle**2 + 2 / middle - 3 >= self.jm:
                high = middle
            else:
                low = middle
        return high

    def check_prestretch(self, delta: float) -> None:
        """Refuse ``delta`` at or beyond the uniaxial lock (no uniform-tension pre-stretch reaches it).

        Parameters
        ----------
        delta : float
            The axial pre-stretch.

        Raises
        ------
        InputError
            If ``delta^2 + 2/delta - 3 >= jm``.
        """
        if delta**2 + 2 / delta - 3 >= self.jm:
            raise InputError(f"delta (axial pre-stretch) must be below the lock stretch {self.lock_stretch():.6g} "
                             f"of the gent material with jm = {self.jm:g} (uniaxial I1 - 3 < jm), got {delta!r}")


@register
@dataclass(frozen=True)
class Ogden(Material):
    r"""Ogden material with ``K >= 1`` terms, in units of ``C1``::

        W = sum_k (mu_k / alpha_k) (l1^alpha_k + l2^alpha_k + (l1 l2)^-alpha_k - 3)

    ``mu`` and ``alpha`` are lists of equal length, every ``alpha_k`` nonzero; the
    small-strain shear modulus ``sum_k mu_k alpha_k / 2`` must be positive, while a single
    ``mu_k`` may be negative.  One term ``mu = 2, alpha = 2`` is neo-Hookean.  The
    relaxation assumes the Baker-Ericksen inequalities, which hold when every
    ``mu_k alpha_k > 0`` (as in Ogden's fit of Treloar's data); other sets are accepted as
    given.  ``strain_energy`` takes the flat values ``mu_1, ..., mu_K, alpha_1, ..., alpha_K``.

    Parameters
    ----------
    mu : sequence of float
        The moduli ``mu_k``, in units of ``C1``.
    alpha : sequence of float
        The exponents ``alpha_k``, nonzero, as many as the moduli.

    Raises
    ------
    InputError
        For lists of different lengths, an empty list, a zero exponent, a value that is
        not finite, or a shear modulus that is not positive.

    Examples
    --------
    >>> Ogden(mu=(2.0,), alpha=(2.0,)).strain_energy(1.5, 1.0, 2.0, 2.0) == MooneyRivlin.strain_energy(1.5, 1.0, 0.0)
    True
    """

    mu: tuple[float, ...]
    alpha: tuple[float, ...]

    name: ClassVar[str] = "ogden"
    parameters: ClassVar[tuple[Parameter, ...]] = (
        Parameter("mu", "Ogden moduli mu_k", modulus=True, sequence=True, option="ogden_mu"),
        Parameter("alpha", "Ogden exponents alpha_k", nonzero=True, sequence=True, option="ogden_alpha"),
    )

    def check(self) -> None:
        """Equal numbers of moduli and exponents, and a positive shear modulus.

        Raises
        ------
        InputError
            If the lists differ in length or ``sum_k mu_k alpha_k / 2 <= 0``.
        """
        given = f"(mu = {list(self.mu)}, alpha = {list(self.alpha)})"
        if len(self.mu) != len(self.alpha):
            raise InputError(f"Ogden mu and alpha must have the same number of terms, got {len(self.mu)} and "
                             f"{len(self.alpha)} {given}")
        modulus = self.shear_modulus()
        if not modulus > 0:
            raise InputError(f"the Ogden shear modulus sum(mu_k alpha_k)/2 must be positive, got {modulus:g} {given}")

    @staticmethod
    def strain_energy(l1: Any, l2: Any, *values: Any) -> Any:
        """``W(l1, l2)`` per unit undeformed volume, in units of ``C1``.

        Parameters
        ----------
        l1, l2 : float, numpy.ndarray or casadi.SX
            Meridional and hoop stretches.
        *values : float or casadi.SX
            ``mu_1, ..., mu_K, alpha_1, ..., alpha_K``.

        Returns
        -------
        float, numpy.ndarray or casadi.SX
            The energy.
        """
        terms = len(values) // 2
        energy: Any = 0
        for mu, alpha in zip(values[:terms], values[terms:]):
            energy = energy + mu / alpha * (l1**alpha + l2**alpha + (l1 * l2) ** -alpha - 3)
        return energy

    def shear_modulus(self) -> float:
        """``sum_k mu_k alpha_k / 2`` in units of ``C1``.

        Returns
        -------
        float
            The modulus.
        """
        return sum(mu * alpha for mu, alpha in zip(self.mu, self.alpha)) / 2


def uniaxial_energy(material: Material, stretch: Any, *parameters: Any) -> Any:
    """``Wbar(l) = W(l, l^-1/2)``: the energy of a strip at its natural width.

    For Mooney-Rivlin, ``Wbar(l) = l^2 + 2/l - 3 + alpha (2 l + l^-2 - 3)``.

    Parameters
    ----------
    material : Material
        The law.
    stretch : float, numpy.ndarray or casadi.SX
        The stretch ``l``.
    *parameters : float or casadi.SX
        The flat parameter values.

    Returns
    -------
    float, numpy.ndarray or casadi.SX
        The energy.

    Examples
    --------
    >>> uniaxial_energy(MooneyRivlin(0.0), 4.0, 0.0)
    13.5
    """
    return material.strain_energy(stretch, stretch**-0.5, *parameters)


def material_names() -> tuple[str, ...]:
    """Names accepted by :func:`material_from_dict`: the registered laws and the aliases.

    Returns
    -------
    tuple of str
        Sorted.

    Examples
    --------
    >>> material_names()
    ('gent', 'mooney-rivlin', 'neo-hookean', 'ogden')
    """
    return tuple(sorted([*MATERIALS, *ALIASES]))


def material_class(name: Any) -> type[Material]:
    """The registered law of ``name`` (an alias gives its law).

    Parameters
    ----------
    name : str
        A name of :func:`material_names`.

    Returns
    -------
    type
        The :class:`Material` subclass.

    Raises
    ------
    InputError
        If ``name`` is not one of them.
    """
    if isinstance(name, str) and name in ALIASES:
        name = ALIASES[name]["name"]
    if not isinstance(name, str) or name not in MATERIALS:
        raise InputError(f"material must be one of {', '.join(material_names())}, got {name!r}")
    return MATERIALS[name]


def material_from_dict(data: dict[str, Any], c1: float = 1.0) -> Material:
    """Rebuild a material from :meth:`Material.to_dict` output.

    Parameters
    ----------
    data : dict
        ``{"name": ..., <parameter>: value or list}``; the name defaults to
        ``mooney-rivlin``, an alias (``neo-hookean``) takes no parameters.
    c1 : float
        ``C1`` in the unit of the moduli in ``data`` (``c1_mpa`` for moduli in MPa): the
        moduli (parameters declared with ``modulus=True``) are divided by it.

    Returns
    -------
    Material
        The law.

    Raises
    ------
    InputError
        If ``data`` is not a dictionary, names no registered law, has a key the law does
        not declare, misses a parameter without a default, or holds a value the
        declaration does not allow.

    Examples
    --------
    >>> material_from_dict({"name": "mooney-rivlin", "alpha": 0.2})
    MooneyRivlin(alpha=0.2)
    """
    if not isinstance(data, dict):
        raise InputError(f"a material must be given as a dictionary with a name, got {data!r}")
    name = data.get("name", MooneyRivlin.name)
    cls = material_class(name)
    declared = {p.name: p for p in cls.parameters}
    if name in ALIASES:
        extra = [k for k in data if k != "name"]
        if extra:
            raise InputError(f"material {name} takes no parameters, got {', '.join(extra)}")
        data = ALIASES[name]
    unknown = [k for k in data if k != "name" and k not in declared]
    if unknown:
        raise InputError(f"material {name} has no parameter {unknown[0]!r}; its parameters: {', '.join(declared)}")
    fields: dict[str, Any] = {}
    for p in cls.parameters:
        if p.name not in data:
            continue
        value = data[p.name]
        if p.modulus and c1 != 1.0:
            if p.sequence and isinstance(value, (list, tuple)):
                value = [check_finite(f"{p.name}_{k + 1}", v) / c1 for k, v in enumerate(value)]
            elif not p.sequence:
                value = check_finite(p.name, value) / c1
        fields[p.name] = value
    required = {f.name for f in dataclasses.fields(cls)
                if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING}
    missing = [p for p in cls.parameters if p.name in required and p.name not in fields]
    if missing:
        needs = ", ".join(p.name + (f" (option {p.key})" if p.key != p.name else "") for p in missing)
        raise InputError(f"material {name} needs {needs}")
    return cls(**fields)
