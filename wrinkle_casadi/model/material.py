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

To add a material, write a frozen dataclass with ``name``, ``parameter_names``,
``parameter_values()`` and a static ``strain_energy(l1, l2, *parameters)`` that works on
CasADi ``SX`` and on NumPy arrays alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

from ..errors import InputError, check_finite


class Material(Protocol):
    """Interface of a membrane material (see the module docstring)."""

    name: ClassVar[str]
    parameter_names: ClassVar[tuple[str, ...]]

    def parameter_values(self) -> tuple[float, ...]: ...

    @staticmethod
    def strain_energy(l1: Any, l2: Any, *parameters: Any) -> Any: ...

    def to_dict(self) -> dict[str, Any]: ...


@dataclass(frozen=True)
class MooneyRivlin:
    """Mooney-Rivlin material with ratio ``alpha = C2/C1 >= 0`` (neo-Hookean: ``0``).

    Examples
    --------
    >>> MooneyRivlin(0.1).strain_energy(1.0, 1.0, 0.1)
    0.0
    """

    alpha: float = 0.1

    name: ClassVar[str] = "mooney-rivlin"
    parameter_names: ClassVar[tuple[str, ...]] = ("alpha",)

    def __post_init__(self) -> None:
        alpha = check_finite("alpha", self.alpha)
        if alpha < 0:
            raise InputError(f"alpha must be >= 0 (C2/C1; 0 is neo-Hookean), got {self.alpha!r}")
        object.__setattr__(self, "alpha", alpha)

    def parameter_values(self) -> tuple[float, ...]:
        return (self.alpha,)

    @staticmethod
    def strain_energy(l1: Any, l2: Any, alpha: Any) -> Any:
        """``W(l1, l2)`` per unit undeformed volume, in units of ``C1``."""
        i1 = l1**2 + l2**2 + 1 / (l1**2 * l2**2)
        i2 = 1 / l1**2 + 1 / l2**2 + l1**2 * l2**2
        return (i1 - 3) + alpha * (i2 - 3)

    @staticmethod
    def stress_derivatives(l1: Any, l2: Any, alpha: Any) -> tuple[Any, Any]:
        """Closed-form ``(dW/dl1, dW/dl2)``, used to check the automatic derivatives."""
        w1 = 2 * (l1 - l1**-3 * l2**-2) * (1 + alpha * l2**2)
        w2 = 2 * (l2 - l2**-3 * l1**-2) * (1 + alpha * l1**2)
        return w1, w2

    @staticmethod
    def uniaxial_force(stretch: Any, alpha: Any) -> Any:
        """Closed-form ``Wbar'(l) = 2 (l - l^-2)(1 + alpha/l)``."""
        return 2 * (stretch - stretch**-2) * (1 + alpha / stretch)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "alpha": self.alpha}


def uniaxial_energy(material: Material, stretch: Any, *parameters: Any) -> Any:
    """``Wbar(l) = W(l, l^-1/2)``: the energy of a strip at its natural width.

    For Mooney-Rivlin, ``Wbar(l) = l^2 + 2/l - 3 + alpha (2 l + l^-2 - 3)``.
    """
    return material.strain_energy(stretch, stretch**-0.5, *parameters)


MATERIALS: dict[str, type] = {MooneyRivlin.name: MooneyRivlin, "neo-hookean": MooneyRivlin}


def material_from_dict(data: dict[str, Any]) -> Material:
    """Rebuild a material from :meth:`Material.to_dict` output."""
    name = data.get("name", MooneyRivlin.name)
    if name not in MATERIALS:
        raise InputError(f"material must be one of {sorted(MATERIALS)}, got {name!r}")
    if name == "neo-hookean":
        return MooneyRivlin(0.0)
    kwargs = {k: v for k, v in data.items() if k != "name"}
    return MATERIALS[name](**kwargs)
