r"""Second variations of the potential's terms for a perturbation with wave number ``n``.

About an axisymmetric state the surface is perturbed by
``x(Z, T) = (r + a cos nT) e_r + b sin nT e_t + (z + c cos nT) e_z``.  In the local basis
``(e_r, e_t, e_z)`` at angle ``T`` the fields of the state and their perturbations are ::

    x   = (r, 0, z),        x_Z = (r', 0, z'),       x_T = (0, r, 0)
    cos part:  dx = (a, 0, c),   dx_Z = (a', 0, c'),  dx_T = (0, a + n b, 0)
    sin part:  dx = (0, b, 0),   dx_Z = (0, b', 0),   dx_T = (-(n a + b), 0, -n c)

and each second-order term of an integrand is a product of two first-order factors,
each of cos or of sin type.  Over ``T`` in ``[0, 2 pi)`` the mixed products integrate to
zero and the others to ``pi`` (``n >= 1``), so ::

    delta^2 Integral f dT = pi (D^2 f[cos part] + D^2 f[sin part])        (n >= 1)
                          = 2 pi D^2 f[cos part]                           (n = 0)

exactly, and ``n`` enters the fields linearly: the second variation is a quadratic
polynomial in ``n``.  A term gives ``D^2 f[d]`` at one quadrature point through
``second_variation(base, delta, scalars)``; terms whose integrand is smooth give the
integrand and let CasADi differentiate it (:func:`integrand_second_variation`).

The membrane's integrand is ``h W(lambda1, lambda2)`` of the principal stretches of the
metric ``C = [[x_Z.x_Z, x_Z.x_T], [x_Z.x_T, x_T.x_T]]``.  Its eigenvalues are not smooth
where the stretches are equal, so its second variation is written out: with
``C = C0 + e C1 + e^2 C2``, ``C0 = diag(mu1, mu2)``,
``mu1(e) = mu1 + e C1_11 + e^2 (C2_11 + C1_12^2 / (mu1 - mu2))`` (and the twin), and
``Wh(mu1, mu2) = W(sqrt(mu1), sqrt(mu2))``, ::

    d^2 W / de^2 = 2 (Wh_1 C2_11 + Wh_2 C2_22) + 2 s C1_12^2
                   + Wh_11 C1_11^2 + 2 Wh_12 C1_11 C1_22 + Wh_22 C1_22^2,
    s = (Wh_1 - Wh_2) / (mu1 - mu2)   ->   Wh_11 - Wh_12  as mu1 -> mu2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import casadi as ca

Vector = tuple[Any, Any, Any]
EQUAL_STRETCHES = 1e-9  # relative difference of mu1, mu2 below which the limit of s is used


@dataclass(frozen=True)
class Fields:
    """A point of the surface in the local basis: position, ``x_Z``, ``x_T``, and the thickness."""

    x: Vector
    x_z: Vector
    x_t: Vector
    h: Any = 1.0

    def plus(self, other: "Fields", factor: Any) -> "Fields":
        """``self + factor * other`` (the thickness of ``self``)."""
        def add(u: Vector, v: Vector) -> Vector:
            return tuple(a + factor * b for a, b in zip(u, v))  # type: ignore[return-value]

        return Fields(add(self.x, other.x), add(self.x_z, other.x_z), add(self.x_t, other.x_t), self.h)


def dot(u: Vector, v: Vector) -> Any:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def cross(u: Vector, v: Vector) -> Vector:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def integrand_second_variation(integrand: Callable[[Fields, Mapping[str, Any]], Any], base: Fields, delta: Fields,
                               scalars: Mapping[str, Any]) -> Any:
    """``D^2 f[delta]``: the second derivative of ``f(base + e delta)`` at ``e = 0`` (CasADi AD)."""
    e = ca.SX.sym("e")
    value = integrand(base.plus(delta, e), scalars)
    second = ca.jacobian(ca.jacobian(value, e), e)
    return ca.substitute(second, e, ca.SX(0))


def membrane_second_variation(law: ca.Function, own: tuple, base: Fields, delta: Fields) -> Any:
    """``D^2 (h W)[delta]`` by the expansion of the principal stretches (module docstring).

    ``law(l1, l2, *own) -> (W, W1, W2, W11, W12, W22)`` is the energy law and its
    derivatives in the two stretches; ``base`` has ``x_Z . x_T = 0`` (axisymmetric).
    """
    mu1, mu2 = dot(base.x_z, base.x_z), dot(base.x_t, base.x_t)
    l1, l2 = ca.sqrt(mu1), ca.sqrt(mu2)
    _, w1, w2, w11, w12, w22 = law(l1, l2, *own)
    h1, h2 = w1 / (2 * l1), w2 / (2 * l2)
    h11, h22 = (w11 - w1 / l1) / (4 * mu1), (w22 - w2 / l2) / (4 * mu2)
    h12 = w12 / (4 * l1 * l2)
    c1_11, c1_22 = 2 * dot(base.x_z, delta.x_z), 2 * dot(base.x_t, delta.x_t)
    c1_12 = dot(base.x_z, delta.x_t) + dot(delta.x_z, base.x_t)
    c2_11, c2_22 = dot(delta.x_z, delta.x_z), dot(delta.x_t, delta.x_t)
    apart = ca.fabs(mu1 - mu2) > EQUAL_STRETCHES * (mu1 + mu2)
    gap = ca.if_else(apart, mu1 - mu2, 1)  # never a division by zero in the unused branch
    shear = ca.if_else(apart, (h1 - h2) / gap, h11 - h12)
    second = (2 * (h1 * c2_11 + h2 * c2_22) + 2 * shear * c1_12**2
              + h11 * c1_11**2 + 2 * h12 * c1_11 * c1_22 + h22 * c1_22**2)
    return base.h * second
