"""Mooney-Rivlin material law (docs/theory.md section 4): energy, closed-form derivatives, errors."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from wrinkle_casadi.errors import InputError
from wrinkle_casadi.model.material import MooneyRivlin, uniaxial_energy

STRETCH = st.floats(0.3, 4.0, allow_nan=False, allow_infinity=False)
ALPHA = st.floats(0.0, 1.0, allow_nan=False, allow_infinity=False)

_l1, _l2, _alpha = ca.SX.sym("l1"), ca.SX.sym("l2"), ca.SX.sym("alpha")
_W = MooneyRivlin.strain_energy(_l1, _l2, _alpha)
# automatic derivatives of the energy
AD_GRADIENT = ca.Function("grad_W", [_l1, _l2, _alpha], [ca.gradient(_W, _l1), ca.gradient(_W, _l2)])
_WBAR = uniaxial_energy(MooneyRivlin(0.1), _l1, _alpha)
UNIAXIAL = ca.Function("Wbar", [_l1, _alpha], [_WBAR, ca.gradient(_WBAR, _l1)])


def test_undeformed_energy_vanishes():
    for alpha in (0.0, 0.1, 1.0, 3.7):
        assert MooneyRivlin.strain_energy(1.0, 1.0, alpha) == 0.0
        assert MooneyRivlin(alpha).strain_energy(1.0, 1.0, *MooneyRivlin(alpha).parameter_values()) == 0.0
    # and the undeformed state is stress free
    w1, w2 = MooneyRivlin.stress_derivatives(1.0, 1.0, 0.3)
    assert w1 == 0.0 and w2 == 0.0


def test_energy_matches_invariants_by_hand():
    l1, l2, alpha = 1.5, 0.8, 0.25
    i1 = l1**2 + l2**2 + 1 / (l1 * l2) ** 2
    i2 = l1**-2 + l2**-2 + (l1 * l2) ** 2
    expected = (i1 - 3) + alpha * (i2 - 3)
    assert MooneyRivlin.strain_energy(l1, l2, alpha) == pytest.approx(expected, rel=1e-15)
    # numpy arrays work as well as scalars
    arr = MooneyRivlin.strain_energy(np.array([l1, 1.0]), np.array([l2, 1.0]), alpha)
    np.testing.assert_allclose(arr, [expected, 0.0], rtol=1e-15, atol=0)


@settings(max_examples=60, deadline=None)
@given(l1=STRETCH, l2=STRETCH, alpha=ALPHA)
def test_automatic_derivatives_equal_closed_form(l1, l2, alpha):
    ad1, ad2 = (float(v) for v in AD_GRADIENT(l1, l2, alpha))
    cf1, cf2 = MooneyRivlin.stress_derivatives(l1, l2, alpha)
    scale = 1.0 + abs(cf1) + abs(cf2)
    assert abs(ad1 - cf1) <= 1e-12 * scale
    assert abs(ad2 - cf2) <= 1e-12 * scale


@settings(max_examples=60, deadline=None)
@given(stretch=STRETCH, alpha=ALPHA)
def test_uniaxial_energy_closed_form_and_force(stretch, alpha):
    wbar, dwbar = (float(v) for v in UNIAXIAL(stretch, alpha))
    closed = stretch**2 + 2 / stretch - 3 + alpha * (2 * stretch + stretch**-2 - 3)
    assert abs(wbar - closed) <= 1e-12 * (1 + abs(closed))
    # numeric evaluation of uniaxial_energy agrees as well
    direct = uniaxial_energy(MooneyRivlin(alpha), stretch, alpha)
    assert abs(direct - closed) <= 1e-12 * (1 + abs(closed))
    force = MooneyRivlin.uniaxial_force(stretch, alpha)
    assert abs(dwbar - force) <= 1e-12 * (1 + abs(force))
    # Wbar' is also W1 at the natural width
    w1, _ = MooneyRivlin.stress_derivatives(stretch, stretch**-0.5, alpha)
    assert abs(w1 - force) <= 1e-12 * (1 + abs(force))


@settings(max_examples=60, deadline=None)
@given(l1=STRETCH, alpha=ALPHA)
def test_hoop_derivative_vanishes_at_natural_width(l1, alpha):
    l2 = l1**-0.5
    _, w2 = MooneyRivlin.stress_derivatives(l1, l2, alpha)
    # W2 = 2 (l2 - l2^-3 l1^-2)(1 + alpha l1^2): both terms are ~l1^-1/2, cancelling to rounding
    assert abs(w2) <= 1e-13 * (1 + alpha * l1**2) * 2 * (l2 + l2**-3 * l1**-2)
    _, ad2 = (float(v) for v in AD_GRADIENT(l1, l2, alpha))
    assert abs(ad2) <= 1e-12


@settings(max_examples=100, deadline=None)
@given(l1=STRETCH, l2=STRETCH, alpha=ALPHA)
def test_hoop_derivative_sign_is_sign_of_criterion(l1, l2, alpha):
    criterion = l2**4 * l1**2 - 1
    assume(abs(criterion) > 1e-9)
    _, w2 = MooneyRivlin.stress_derivatives(l1, l2, alpha)
    assert np.sign(w2) == np.sign(criterion)
    # and so is the sign of the hoop Cauchy stress sigma2 = l2 W2
    assert np.sign(l2 * w2) == np.sign(criterion)


@pytest.mark.parametrize("alpha", [-0.1, -1e-12, -math.inf])
def test_negative_alpha_raises_naming_value(alpha):
    with pytest.raises(InputError) as info:
        MooneyRivlin(alpha)
    assert repr(alpha) in str(info.value)
    assert "alpha" in str(info.value)


def test_nan_alpha_raises_naming_value():
    with pytest.raises(InputError) as info:
        MooneyRivlin(float("nan"))
    message = str(info.value)
    assert "alpha" in message and "nan" in message


def test_valid_alpha_is_stored_as_float():
    material = MooneyRivlin(0)
    assert material.alpha == 0.0 and isinstance(material.alpha, float)
    assert material.parameter_values() == (0.0,)
    assert MooneyRivlin(np.float64(0.5)).to_dict() == {"name": "mooney-rivlin", "alpha": 0.5}
