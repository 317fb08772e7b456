r"""Supports of the top disk: node terms of the discrete potential.

The bottom disk is fixed (``r_0`` as pre-stretched, ``z_0 = 0``).  The top disk keeps its
pre-stretched radius ``r_N``; a support says whether its axial position ``z_N`` is an
unknown and adds an energy of ``z_N``:

==============  ==========  ====================================  ========================
support         ``z_N``     energy                                axial force on the disk
==============  ==========  ====================================  ========================
``fixed``       ``delta L``  none                                 the membrane's reaction
``axial-force`` unknown     ``-F z_N`` (dead force)               ``F``
==============  ==========  ====================================  ========================

A support is a frozen object with ``name``, ``parameters`` (its own entries of the
parameter vector), ``loads`` (those a path may move), ``top_free`` (whether ``z_N`` is an
unknown), ``energy(z, scalars)``, ``defaults(case, prestretch_force, top_position)`` (the values of
its parameters for a membrane), ``applied_force(z, values)`` and
``start_conflict(values, prestretch_force)``.  Register it in ``SUPPORTS`` under the
name ``Case.end`` takes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping


@dataclass(frozen=True)
class FixedEnd:
    """The top disk held at ``z_N = delta L``."""

    name: str = "fixed"
    parameters: tuple[str, ...] = ()
    loads: tuple[str, ...] = ()
    top_free: bool = False

    def energy(self, z: Any, scalars: Mapping[str, Any]) -> Any:
        return 0

    def defaults(self, case: Any, prestretch_force: float, top_position: float) -> dict[str, float]:
        return {}

    def applied_force(self, z: float, values: Mapping[str, float]) -> float | None:
        """The force the support applies to the disk along ``+z`` (``None``: the membrane's reaction)."""
        return None

    def start_conflict(self, values: Mapping[str, float], prestretch_force: float) -> str | None:
        """Why the pre-stretched state is not an equilibrium with ``values`` (``None`` if it is)."""
        return None


@dataclass(frozen=True)
class DeadForceEnd:
    """The top disk free to slide under a dead axial force ``F`` (energy ``-F z_N``).

    ``F`` defaults to the pre-stretch force, so the pre-stretched state is an equilibrium;
    ``F = 0`` is a closed tube pushed only by the pressure on its ends.
    """

    name: str = "axial-force"
    parameters: tuple[str, ...] = ("force",)
    loads: tuple[str, ...] = ("force",)
    top_free: bool = True

    def energy(self, z: Any, scalars: Mapping[str, Any]) -> Any:
        return -scalars["force"] * z

    def defaults(self, case: Any, prestretch_force: float, top_position: float) -> dict[str, float]:
        return {"force": prestretch_force if case.axial_force is None else case.axial_force}

    def applied_force(self, z: float, values: Mapping[str, float]) -> float | None:
        return values["force"]

    def start_conflict(self, values: Mapping[str, float], prestretch_force: float) -> str | None:
        # released from the pre-stretch force, the unloaded tube has no unique state
        if abs(values["force"] - prestretch_force) > 1e-12:
            return f"the dead force {values['force']:g} differs from the pre-stretch force {prestretch_force:g}"
        return None


SUPPORTS: dict[str, Any] = {s.name: s for s in (FixedEnd(), DeadForceEnd())}
