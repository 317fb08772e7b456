r"""Tension-field relaxation of the membrane energy (Pipkin 1986, Steigmann 1990).

The sign of the hoop Cauchy stress is the sign of ``l2^4 l1^2 - 1`` for every isotropic
incompressible material, so the state of the membrane is read off the stretches alone.
The first row that applies wins (ties on a boundary count as tense, to a relative
rounding tolerance ``TIE = 1e-12``):

========  ==========================================  ==============
state     condition                                   energy ``W_R``
========  ==========================================  ==============
tense     ``l2 >= l1^-1/2`` and ``l1 >= l2^-1/2``     ``W(l1, l2)``
hoop      ``l1 > 1`` and ``l2 < l1^-1/2``             ``Wbar(l1)``
merid.    ``l2 > 1`` and ``l1 < l2^-1/2``             ``Wbar(l2)``
slack     otherwise                                   ``0``
========  ==========================================  ==============

``hoop`` means the hoop direction is compressed (wrinkles run along the meridian);
``meridional`` means the meridian is compressed (wrinkles run around the hoop).

Switching between the rows is assembled symbolically, either

* ``exact``: nested ``if_else`` on the conditions (conditions written without roots,
  ``l2^2 l1 >= 1`` and ``l1^2 l2 >= 1``), or
* ``smooth``: ``W_S = H(s2) H(s1) W + (1 - H(s2) H(s1)) [H(l1 - 1) Wbar(l1)
  + (1 - H(l1 - 1)) H(l2 - 1) Wbar(l2)]`` with ``s2 = l2 - l1^-1/2``,
  ``s1 = l1 - l2^-1/2`` and ``H`` the quintic smooth step of half-width ``eps``
  (stretch units).  Outside the tense region ``l1 > 1`` implies hoop and ``l1 <= 1``
  with ``l2 > 1`` implies meridional, so this reproduces the table as ``eps -> 0``; the
  step is ``C^2`` and exactly 0 or 1 outside ``|s| < eps``, so the energy is exact away
  from the boundaries, its Hessian is continuous, and since ``W - Wbar = O(s^2)`` at a
  boundary the energy error is ``O(eps^2)``.

``if_else`` evaluates every branch and reverse-mode differentiation multiplies the unused
branch's derivative by zero, so ``0 * inf`` would leak NaN: every branch is evaluated at
stretches replaced by 1 wherever that branch is not in use.  A branch energy may be
``+inf`` where a material locks (Gent); the smooth blend never multiplies it by a weight.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from .material import Material, uniaxial_energy

from .names import ENERGIES, SWITCHES, TIE  # noqa: E402


TINY_STRETCH = 1e-8


def smooth_step(s: Any, width: Any) -> Any:
    """Quintic ``C^2`` step: 0 for ``s <= -width``, 1 for ``s >= width``.

    ``H(s) = t^3 (10 - 15 t + 6 t^2)`` with ``t = (s + width) / (2 width)`` clipped to
    ``[0, 1]``.

    Parameters
    ----------
    s : casadi.SX, casadi.DM or float
        The indicator.
    width : casadi.SX, casadi.DM or float
        The half-width, positive.

    Returns
    -------
    casadi.SX or casadi.DM
        The step.

    Examples
    --------
    >>> [float(smooth_step(s, 0.1)) for s in (-0.2, 0.0, 0.2)]
    [0.0, 0.5, 1.0]
    """
    t = ca.fmin(ca.fmax((s + width) / (2 * width), 0), 1)
    return t**3 * (10 - 15 * t + 6 * t**2)


def _guard(active: Any, stretch: Any) -> Any:
    """``stretch`` where ``active`` holds, 1 elsewhere (keeps unused branches finite)."""
    return ca.if_else(active, stretch, 1)


def _blend(weight: Any, first: Any, second: Any) -> Any:
    """``weight first + (1 - weight) second``: exactly ``first`` at weight 1, ``second`` at 0.

    A branch energy may be ``+inf`` (beyond the lock of a material such as Gent).  It is
    never multiplied by a weight, whose derivative would make a NaN of it: outside the
    band the branch in use is taken as it is (energy and derivatives), and inside the band
    an infinite branch in use makes the energy ``+inf``, with the derivatives of the
    finite branches.
    """
    finite_first = ca.if_else(first == ca.inf, 0, first)
    finite_second = ca.if_else(second == ca.inf, 0, second)
    infinite = ca.logic_or(ca.logic_and(weight > 0, first == ca.inf), ca.logic_and(weight < 1, second == ca.inf))
    mixed = weight * finite_first + (1 - weight) * finite_second + ca.if_else(infinite, ca.inf, 0)
    return ca.if_else(weight >= 1, first, ca.if_else(weight <= 0, second, mixed))


def relaxed_energy(
    material: Material,
    l1: Any,
    l2: Any,
    parameters: tuple[Any, ...],
    switching: str = "exact",
    width: Any = None,
) -> Any:
    """Relaxed energy ``W_R(l1, l2)`` as a CasADi expression.

    Parameters
    ----------
    material : Material
        The material law ``W``.
    l1, l2 : casadi.SX
        Meridional and hoop stretches.
    parameters : tuple
        The material parameters (symbols or numbers), as in ``material.parameter_names``.
    switching : {"exact", "smooth"}
        How the state boundaries are switched.
    width : casadi.SX or float, optional
        Half-width ``eps > 0`` of the smooth step (stretch units); only for ``smooth``.

    Returns
    -------
    casadi.SX
        ``W_R`` by the table of the module docstring.

    Raises
    ------
    ValueError
        For another ``switching``, or ``smooth`` without a ``width``.

    Examples
    --------
    A hoop-wrinkled state has the uniaxial energy of its meridional stretch:

    >>> import casadi as ca
    >>> from wrinkle_casadi.model.material import MooneyRivlin, uniaxial_energy
    >>> law = MooneyRivlin(0.1)
    >>> float(ca.evalf(relaxed_energy(law, ca.DM(2.0), ca.DM(0.5), (0.1,)))) == uniaxial_energy(law, 2.0, 0.1)
    True
    """
    energy = material.strain_energy

    def wbar(stretch: Any) -> Any:
        return uniaxial_energy(material, stretch, *parameters)

    if switching == "exact":
        # ties count as tense, up to rounding: the undeformed state l1 = l2 = 1 and the
        # uniform pre-stretch (on the tense/hoop boundary) must not fall into a
        # stiffness-free branch because lambda1 came out as 1 - 1e-16
        tense = ca.logic_and(l2 * l2 * l1 >= 1 - TIE, l1 * l1 * l2 >= 1 - TIE)
        hoop = ca.logic_and(l1 > 1, l2 * l2 * l1 < 1)
        meridional = ca.logic_and(l2 > 1, l1 * l1 * l2 < 1)
        w_tense = energy(_guard(tense, l1), _guard(tense, l2), *parameters)
        w_hoop = wbar(_guard(hoop, l1))
        w_meridional = wbar(_guard(meridional, l2))
        return ca.if_else(tense, w_tense, ca.if_else(hoop, w_hoop, ca.if_else(meridional, w_meridional, 0)))
    if switching == "smooth":
        if width is None:
            raise ValueError("smooth switching needs a width")
        # a (nearly) non-positive stretch is far from tense: indicators -1 keep the tense
        # branch unused, and l^-1/2 is never formed where its derivatives would overflow
        positive = ca.logic_and(l1 > TINY_STRETCH, l2 > TINY_STRETCH)
        l1p, l2p = _guard(positive, l1), _guard(positive, l2)
        s2 = ca.if_else(positive, l2p - l1p**-0.5, -1)
        s1 = ca.if_else(positive, l1p - l2p**-0.5, -1)
        weight_tense = smooth_step(s2, width) * smooth_step(s1, width)
        # outside the tense region, l1 > 1 implies hoop and l1 <= 1 with l2 > 1 implies
        # meridional, so one step in l1 - 1 (and one in l2 - 1) picks the wrinkled branch
        weight_hoop = smooth_step(l1 - 1, width)
        weight_meridional = smooth_step(l2 - 1, width)
        w_tense = energy(_guard(weight_tense > 0, l1), _guard(weight_tense > 0, l2), *parameters)
        w_hoop = wbar(_guard(weight_hoop > 0, l1))
        w_meridional = wbar(_guard(weight_meridional > 0, l2))
        wrinkled = _blend(weight_hoop, w_hoop, _blend(weight_meridional, w_meridional, 0))
        return _blend(weight_tense, w_tense, wrinkled)
    raise ValueError(f"switching must be one of {SWITCHES}, got {switching!r}")


def membrane_energy(
    material: Material,
    l1: Any,
    l2: Any,
    parameters: tuple[Any, ...],
    energy: str = "relaxed",
    switching: str = "exact",
    width: Any = None,
) -> Any:
    """The membrane's energy density: ``W_R`` for ``energy="relaxed"``, the plain ``W`` for ``energy="standard"``.

    Parameters
    ----------
    material : Material
        The material law ``W``.
    l1, l2 : casadi.SX
        Meridional and hoop stretches.
    parameters : tuple
        The material parameters (symbols or numbers).
    energy : {"relaxed", "standard"}
        Which energy.
    switching : {"exact", "smooth"}
        How the relaxed energy switches (:func:`relaxed_energy`).
    width : casadi.SX or float, optional
        Half-width of the smooth step.

    Returns
    -------
    casadi.SX
        The energy density.

    Raises
    ------
    ValueError
        For another ``energy``, or a bad ``switching`` of the relaxed energy.
    """
    if energy == "standard":
        return material.strain_energy(l1, l2, *parameters)
    if energy == "relaxed":
        return relaxed_energy(material, l1, l2, parameters, switching, width)
    raise ValueError(f"energy must be one of {ENERGIES}, got {energy!r}")
