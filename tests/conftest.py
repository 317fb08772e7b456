"""Shared fixtures: small cases solved once per session."""

from __future__ import annotations

import json
import os

import pytest

import wrinkle_casadi as w


@pytest.fixture(scope="session")
def fluid_membrane():
    """L = 8, M = 0.5, delta = 1.5, rho = 0.2 on 41 nodes (a hoop band above the fluid)."""
    return w.Membrane(w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2))


@pytest.fixture(scope="session")
def fluid_result(fluid_membrane):
    return fluid_membrane.solve(w.Load("fluid-level", 6.0))


# --- numbers that docs/verification.md quotes -------------------------------------------
#
# A test that measures a quoted number records it with ``measured(key, value)``; the
# page's template (docs/verification.md.in) names the key.  With
# ``WRINKLE_CASADI_MEASURED=FILE`` only the tests that take this fixture run, and the
# numbers they recorded are written to FILE (JSON: key -> list of the recorded values, in
# the order recorded).  scripts/verification_page.py runs that and writes the page.

MEASURED_ENV = "WRINKLE_CASADI_MEASURED"
_RECORDS: dict[str, list] = {}
_TARGET = pytest.StashKey[str]()


def _plain(value):
    """A JSON value of a number, a string, or a (nested) sequence or array of numbers."""
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        value = value.tolist() if hasattr(value, "tolist") else list(value)
        if isinstance(value, list):
            return [_plain(item) for item in value]
    if isinstance(value, bool):
        return value
    if isinstance(value, int):
        return int(value)
    return float(value)


@pytest.fixture
def measured():
    """``measured(key, value)`` records a number for docs/verification.md (see above)."""

    def record(key: str, value) -> None:
        _RECORDS.setdefault(key, []).append(_plain(value))

    return record


def pytest_configure(config):
    target = os.environ.get(MEASURED_ENV)
    if target:
        if getattr(config.option, "numprocesses", None):
            raise pytest.UsageError(f"{MEASURED_ENV} records in one process: run without -n")
        config.stash[_TARGET] = os.path.abspath(target)  # as given, from where pytest started


def pytest_collection_modifyitems(config, items):
    if os.environ.get(MEASURED_ENV):
        chosen = [item for item in items if "measured" in getattr(item, "fixturenames", ())]
        kept = set(map(id, chosen))
        config.hook.pytest_deselected(items=[item for item in items if id(item) not in kept])
        items[:] = chosen


def pytest_sessionfinish(session, exitstatus):
    target = session.config.stash.get(_TARGET, None)
    if target:
        with open(target, "w", encoding="utf-8") as handle:
            json.dump(_RECORDS, handle, indent=1, sort_keys=True)
