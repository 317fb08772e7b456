"""Shared fixtures: small cases solved once per session."""

from __future__ import annotations

import pytest

import wrinkle_casadi as w


@pytest.fixture(scope="session")
def fluid_membrane():
    """L = 8, M = 0.5, delta = 1.5, rho = 0.2 on 41 nodes (a hoop band above the fluid)."""
    return w.Membrane(w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2))


@pytest.fixture(scope="session")
def fluid_result(fluid_membrane):
    return fluid_membrane.solve(w.Load("fluid-level", 6.0))
