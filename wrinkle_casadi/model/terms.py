r"""The terms of the discrete potential, each a pure CasADi expression.

An *element term* is a function of one element's nodal values
``q_e = (r_i, z_i, r_{i+1}, z_{i+1})``, its undeformed length ``dZ``, its midpoint
thickness ``h`` and the scalar parameters ``s`` (a mapping from names to symbols)::

    lambda1_e = sqrt((r_{i+1} - r_i)^2 + (z_{i+1} - z_i)^2) / dZ,   lambda2_e = (r_i + r_{i+1}) / 2

    membrane   U_e  = 2 pi h W_R(lambda1_e, lambda2_e) dZ                    energy  U_e
    gas        V_e  = pi (z_{i+1} - z_i)(r_i^2 + r_i r_{i+1} + r_{i+1}^2) / 3  energy -p V_e
    fluid      Fl_e = pi lambda2_e^2 [Q(zw - z_i) - Q(zw - z_{i+1})]          energy -rho Fl_e
               Vf_e = d Fl_e / d zw,  Q(s) = max(s, 0)^2 / 2

Each term's ``evaluate`` gives its energy (a contribution to the potential ``Pi``) and
the named quantities it reports (summed over the elements: ``internal``, ``volume``,
``fluid_work``, ``fluid_volume``).  Node terms (the supports of the ends) are in
:mod:`wrinkle_casadi.model.supports`.  The assembler
(:mod:`wrinkle_casadi.discretisation.problem`) sums them and derives every residual,
Jacobian and energy from the sum; a term that knows a cheaper exact second derivative
provides ``derivatives(element, scalars, second) -> (energy, quantities, gradient,
hessian)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Protocol

import casadi as ca

from .material import Material
from .relaxation import membrane_energy
from .variations import Fields, cross, dot, integrand_second_variation, membrane_second_variation


@dataclass(frozen=True)
class Element:
    """One element's symbols: nodal values, undeformed length ``dz`` and thickness ``h``.

    Parameters
    ----------
    r0, z0, r1, z1 : casadi.SX
        Radius and height of its lower and upper node.
    h : casadi.SX
        Its midpoint thickness.
    dz : casadi.SX
        Its undeformed length ``dZ``.

    Examples
    --------
    >>> import casadi as ca
    >>> e = Element(ca.DM(1.0), ca.DM(0.0), ca.DM(1.0), ca.DM(1.5), ca.DM(1.0), ca.DM(1.0))
    >>> float(e.lambda1), float(e.lambda2)
    (1.5, 1.0)
    """

    r0: Any
    z0: Any
    r1: Any
    z1: Any
    h: Any
    dz: Any

    @property
    def q(self) -> Any:
        """The nodal values ``q_e = (r_i, z_i, r_{i+1}, z_{i+1})`` as one column."""
        return ca.vertcat(self.r0, self.z0, self.r1, self.z1)

    @property
    def lambda1(self) -> Any:
        """Meridional stretch."""
        return ca.sqrt((self.r1 - self.r0) ** 2 + (self.z1 - self.z0) ** 2) / self.dz

    @property
    def lambda2(self) -> Any:
        """Hoop stretch (the midpoint radius)."""
        return (self.r0 + self.r1) / 2


class ElementTerm(Protocol):
    """Interface of an element term.

    Attributes
    ----------
    name : str
        The term's name.
    parameters : tuple of str
        The scalar parameter entries it reads.
    loads : tuple of str
        Of those, the entries a path may move.
    quantities : tuple of str
        The names of the per-element values it reports.
    """

    name: str
    parameters: tuple[str, ...]  # scalar parameter entries it reads
    loads: tuple[str, ...]  # of those, the entries a path may move
    quantities: tuple[str, ...]  # names of the per-element values it reports

    def evaluate(self, element: Element, scalars: Mapping[str, Any]) -> tuple[Any, dict[str, Any]]:
        """The term on one element.

        Parameters
        ----------
        element : Element
            The element's symbols.
        scalars : mapping of str to casadi.SX
            The scalar parameters by name.

        Returns
        -------
        energy : casadi.SX
            Its contribution to the potential.
        quantities : dict of str to casadi.SX
            The values named by ``quantities``.
        """
        ...


@dataclass(frozen=True)
class MembraneTerm:
    """Strain energy ``U_e = 2 pi h W_R dZ`` of the relaxed (or standard) energy law.

    Parameters
    ----------
    material : Material
        The law ``W``.
    energy_kind : {"relaxed", "standard"}
        The relaxed energy ``W_R`` or the plain ``W``.
    switching : {"exact", "smooth"}
        How the relaxed energy switches between states.
    name : str
        The term's name.
    """

    material: Material
    energy_kind: str = "relaxed"
    switching: str = "exact"
    name: str = "membrane"

    @property
    def parameters(self) -> tuple[str, ...]:
        """``width`` (of the smooth switching) and the material's flat parameter names."""
        return ("width", *self.material.parameter_names)

    loads: tuple[str, ...] = ()
    quantities: tuple[str, ...] = ("internal",)

    def density(self, l1: Any, l2: Any, scalars: Mapping[str, Any]) -> Any:
        """The energy density ``W_R(l1, l2)`` (or ``W``).

        Parameters
        ----------
        l1, l2 : casadi.SX
            Meridional and hoop stretches.
        scalars : mapping of str to casadi.SX
            The scalar parameters by name (``width`` and the material's).

        Returns
        -------
        casadi.SX
            The density, per unit undeformed volume in units of ``C1``.
        """
        parameters = tuple(scalars[name] for name in self.material.parameter_names)
        return membrane_energy(self.material, l1, l2, parameters, self.energy_kind, self.switching, scalars["width"])

    def evaluate(self, element: Element, scalars: Mapping[str, Any]) -> tuple[Any, dict[str, Any]]:
        """The strain energy of one element and the quantity ``internal`` (the same value).

        Parameters
        ----------
        element : Element
            The element's symbols.
        scalars : mapping of str to casadi.SX
            The scalar parameters by name.

        Returns
        -------
        energy : casadi.SX
            ``U_e``.
        quantities : dict
            ``{"internal": U_e}``.
        """
        energy = 2 * math.pi * element.h * self.density(element.lambda1, element.lambda2, scalars) * element.dz
        return energy, {"internal": energy}

    def derivatives(self, element: Element, scalars: Mapping[str, Any], second: bool
                    ) -> tuple[Any, dict[str, Any], Any, Any]:
        """``(U_e, quantities, dU_e/dq_e, d2U_e/dq_e2)`` by the chain rule through the two stretches.

        The relaxed energy's branches are two-dimensional, so ``W`` is differentiated in
        ``(l1, l2)`` only: with ``a = dl1/dq``, ``b = dl2/dq`` (``l2`` is linear in ``q``),
        ``H = c (W11 a a' + W12 (a b' + b a') + W22 b b' + W1 d2l1/dq2)``, ``c = 2 pi h dZ``.

        Parameters
        ----------
        element : Element
            The element's symbols.
        scalars : mapping of str to casadi.SX
            The scalar parameters by name.
        second : bool
            Whether to form the second derivative.

        Returns
        -------
        energy : casadi.SX
            ``U_e``.
        quantities : dict
            ``{"internal": U_e}``.
        gradient : casadi.SX
            ``dU_e/dq_e`` (4 by 1).
        hessian : casadi.SX or None
            ``d2U_e/dq_e2`` (4 by 4), ``None`` unless ``second``.
        """
        law = self.law()
        q = element.q
        l1, l2 = element.lambda1, element.lambda2
        w, w1, w2, w11, w12, w22 = law(l1, l2, *(scalars[name] for name in self.parameters))
        scale = 2 * math.pi * element.h * element.dz
        a, b = ca.gradient(l1, q), ca.gradient(l2, q)
        gradient = scale * (w1 * a + w2 * b)
        energy = scale * w
        if not second:
            return energy, {"internal": energy}, gradient, None
        cross = w12 * (ca.mtimes(a, b.T) + ca.mtimes(b, a.T))
        hessian = scale * (w11 * ca.mtimes(a, a.T) + cross + w22 * ca.mtimes(b, b.T) + w1 * ca.hessian(l1, q)[0])
        return energy, {"internal": energy}, gradient, hessian

    def law(self) -> ca.Function:
        """``(l1, l2, *parameters) -> (W, W1, W2, W11, W12, W22)``: the energy law and its derivatives."""
        l1s, l2s = ca.SX.sym("l1"), ca.SX.sym("l2")
        inputs = [ca.SX.sym(name) for name in self.parameters]
        w = self.density(l1s, l2s, dict(zip(self.parameters, inputs)))
        hess, grad = ca.hessian(w, ca.vertcat(l1s, l2s))
        return ca.Function("stretch_derivatives", [l1s, l2s, *inputs],
                           [w, grad[0], grad[1], hess[0, 0], hess[0, 1], hess[1, 1]])

    variation_rule: str = "midpoint"  # the element rule of the axisymmetric energy

    def second_variation(self, base: Fields, delta: Fields, scalars: Mapping[str, Any]) -> Any:
        """``D^2 (h W)[delta]`` at one point (:func:`~wrinkle_casadi.model.variations.membrane_second_variation`)."""
        return membrane_second_variation(self.law(), tuple(scalars[name] for name in self.parameters), base, delta)


@dataclass(frozen=True)
class GasTerm:
    """Gas at pressure ``p``: energy ``-p V_e`` with the frustum volume ``V_e``.

    Parameters
    ----------
    name : str
        The term's name.
    parameters, loads : tuple of str
        ``("pressure",)``.
    quantities : tuple of str
        ``("volume",)``.
    """

    name: str = "gas"
    parameters: tuple[str, ...] = ("pressure",)
    loads: tuple[str, ...] = ("pressure",)
    quantities: tuple[str, ...] = ("volume",)

    @staticmethod
    def volume(element: Element) -> Any:
        """The frustum volume ``V_e = pi (z_{i+1} - z_i)(r_i^2 + r_i r_{i+1} + r_{i+1}^2) / 3``.

        Parameters
        ----------
        element : Element
            The element's symbols.

        Returns
        -------
        casadi.SX
            The volume the element encloses with the axis (signed by ``z_{i+1} - z_i``).
        """
        r0, r1 = element.r0, element.r1
        return math.pi * (element.z1 - element.z0) * (r0**2 + r0 * r1 + r1**2) / 3

    def evaluate(self, element: Element, scalars: Mapping[str, Any]) -> tuple[Any, dict[str, Any]]:
        """The gas term of one element and its volume.

        Parameters
        ----------
        element : Element
            The element's symbols.
        scalars : mapping of str to casadi.SX
            The scalar parameters by name (``pressure``).

        Returns
        -------
        energy : casadi.SX
            ``-p V_e``.
        quantities : dict
            ``{"volume": V_e}``.
        """
        volume = self.volume(element)
        return -scalars["pressure"] * volume, {"volume": volume}

    variation_rule: str = "gauss"  # the volume integrand is cubic in Z: two Gauss points are exact

    @staticmethod
    def integrand(fields: Fields, scalars: Mapping[str, Any]) -> Any:
        """``-p x . (x_T x x_Z) / 3``: the gas term per unit reference area (divergence theorem)."""
        return -scalars["pressure"] * dot(fields.x, cross(fields.x_t, fields.x_z)) / 3

    def second_variation(self, base: Fields, delta: Fields, scalars: Mapping[str, Any]) -> Any:
        return integrand_second_variation(self.integrand, base, delta, scalars)


@dataclass(frozen=True)
class FluidTerm:
    """Fluid of weight ``rho`` up to the level ``zw``: energy ``-rho Fl_e``.

    ``Fl_e`` integrates the head ``(zw - z)_+`` exactly along the element with the
    midpoint radius, so the residual stays continuous as the surface crosses a node.

    Parameters
    ----------
    name : str
        The term's name.
    parameters : tuple of str
        ``("density", "level")``.
    loads : tuple of str
        ``("level",)``.
    quantities : tuple of str
        ``("fluid_work", "fluid_volume")``.
    """

    name: str = "fluid"
    parameters: tuple[str, ...] = ("density", "level")
    loads: tuple[str, ...] = ("level",)
    quantities: tuple[str, ...] = ("fluid_work", "fluid_volume")

    @staticmethod
    def work_and_volume(element: Element, level: Any) -> tuple[Any, Any]:
        """The element's ``Fl_e`` and fluid volume ``Vf_e = dFl_e/dzw`` at the level ``level``.

        Parameters
        ----------
        element : Element
            The element's symbols.
        level : casadi.SX
            The fluid level ``zw``.

        Returns
        -------
        work : casadi.SX
            ``pi lambda2^2 [Q(zw - z_i) - Q(zw - z_{i+1})]``, ``Q(s) = max(s, 0)^2 / 2``.
        volume : casadi.SX
            ``pi lambda2^2 [(zw - z_i)_+ - (zw - z_{i+1})_+]``.
        """
        below0, below1 = ca.fmax(level - element.z0, 0), ca.fmax(level - element.z1, 0)
        area = math.pi * element.lambda2**2
        return area * (below0**2 - below1**2) / 2, area * (below0 - below1)

    def evaluate(self, element: Element, scalars: Mapping[str, Any]) -> tuple[Any, dict[str, Any]]:
        """The fluid term of one element and its quantities.

        Parameters
        ----------
        element : Element
            The element's symbols.
        scalars : mapping of str to casadi.SX
            The scalar parameters by name (``density``, ``level``).

        Returns
        -------
        energy : casadi.SX
            ``-rho Fl_e``.
        quantities : dict
            ``{"fluid_work": Fl_e, "fluid_volume": Vf_e}``.
        """
        work, volume = self.work_and_volume(element, scalars["level"])
        return -scalars["density"] * work, {"fluid_work": work, "fluid_volume": volume}

    variation_rule: str = "gauss"

    @staticmethod
    def integrand(fields: Fields, scalars: Mapping[str, Any]) -> Any:
        """``rho Q(zw - z) (x_T x x_Z)_z``: the fluid term per unit reference area, ``Q(s) = max(s, 0)^2 / 2``."""
        below = ca.fmax(scalars["level"] - fields.x[2], 0)
        return scalars["density"] * below**2 / 2 * cross(fields.x_t, fields.x_z)[2]

    def second_variation(self, base: Fields, delta: Fields, scalars: Mapping[str, Any]) -> Any:
        return integrand_second_variation(self.integrand, base, delta, scalars)
