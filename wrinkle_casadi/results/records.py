"""Small frozen records of a result, read as attributes or as mappings (NumPy-free).

A record is a frozen dataclass that is also a read-only :class:`~collections.abc.Mapping`
of its fields, in field order: ``band.kind`` and ``band["kind"]`` are the same value,
``dict(band)`` and ``band.to_dict()`` are the dictionary written to JSON and files (with
the keys in the same order), and a record equals the dictionary of its fields.

>>> band = WrinkledInterval(0.45, 1.0, "hoop")
>>> band.kind, band["end"], band.to_dict()
('hoop', 1.0, {'start': 0.45, 'end': 1.0, 'kind': 'hoop'})
>>> band == {"start": 0.45, "end": 1.0, "kind": "hoop"}
True
>>> WrinkledInterval.from_dict({"start": 0.0, "kind": "slack"})
Traceback (most recent call last):
...
ValueError: WrinkledInterval needs the keys start, end, kind, got start, kind
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

R = TypeVar("R", bound="Record")


@functools.cache
def _names(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


class Record(Mapping):
    """Base of the records: the mapping of a frozen dataclass's fields.

    A field may not take the name of a method (``get``, ``keys``, ``items``, ``values``,
    ``to_dict``, ``from_dict``): the dataclass would take the method for its default.
    """

    def __getitem__(self, key: str) -> Any:
        if key in _names(type(self)):
            return getattr(self, key)
        raise KeyError(key)

    def __iter__(self) -> Iterator[str]:
        return iter(_names(type(self)))

    def __len__(self) -> int:
        return len(_names(type(self)))

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dictionary, in field order (what JSON and files hold).

        Returns
        -------
        dict
            ``{field: value}``.
        """
        return {name: getattr(self, name) for name in _names(type(self))}

    @classmethod
    def from_dict(cls: type[R], value: Mapping[str, Any]) -> R:
        """The record of ``value``: itself if it is one, else built from a mapping of its fields.

        Parameters
        ----------
        value : Record or mapping
            A record of this class, or a mapping with exactly its field names as keys.

        Returns
        -------
        Record
            The record.

        Raises
        ------
        ValueError
            If the keys of ``value`` are not the field names.
        """
        if isinstance(value, cls):
            return value
        names = _names(cls)
        if set(value) != set(names):
            raise ValueError(f"{cls.__name__} needs the keys {', '.join(names)}, got {', '.join(map(str, value))}")
        return cls(**value)


@dataclass(frozen=True, eq=False)
class WrinkledInterval(Record):
    """One non-tense interval of the membrane, in the undeformed coordinate ``Z/L``.

    Attributes
    ----------
    start, end : float
        Its ends, ``0 <= start < end <= 1``.
    kind : {"hoop", "meridional", "slack"}
        Hoop-wrinkled (wrinkles along the meridian), meridian-wrinkled (around the hoop)
        or slack (both stretches below 1).
    """

    start: float
    end: float
    kind: str


@dataclass(frozen=True, eq=False)
class Stability(Record):
    """The stability of an equilibrium (``Result.stability``): axisymmetric and per wave number.

    Attributes
    ----------
    negative_eigenvalues : int
        Negative eigenvalues of the axisymmetric Hessian, or of its restriction to the
        tangent space of the volume constraint under a volume control.
    stable : bool
        Stable against every mode checked: axisymmetrically and, when ``modes_checked``
        is positive, against every wave number ``1 .. modes_checked``.
    control : str
        The control of the solve.
    of : str
        Which matrix was counted (``"Hessian"`` or ``"tangent space of the volume constraint"``).
    note : str
        Which modes the verdict covers.
    axisymmetric_stable : bool
        No negative eigenvalue (the ``n = 0`` verdict).
    modes_checked : int
        The largest wave number checked (0: none, the verdict is axisymmetric only).
    critical_wave_number : int or None
        The smallest unstable wave number, ``None`` when every checked one is stable.
    unstable_wave_numbers : list of int
        Every unstable wave number in ``1 .. modes_checked``.
    lowest_eigenvalues : list of dict
        ``{"n", "eigenvalue"}``: the lowest eigenvalue of ``(K_n, M)`` for each checked ``n``.
    modes_reason : str or None
        Why the wave numbers could not be checked (then ``stable`` is false).
    """

    negative_eigenvalues: int
    stable: bool
    control: str
    of: str
    note: str
    axisymmetric_stable: bool = True
    modes_checked: int = 0
    critical_wave_number: int | None = None
    unstable_wave_numbers: list = dataclasses.field(default_factory=list)
    lowest_eigenvalues: list = dataclasses.field(default_factory=list)
    modes_reason: str | None = None

    @classmethod
    def from_dict(cls, value: Mapping[str, Any]) -> "Stability":
        """The record of ``value``; a record without the wave-number fields is axisymmetric only."""
        if isinstance(value, cls):
            return value
        defaults = {"axisymmetric_stable": value.get("stable"), "modes_checked": 0, "critical_wave_number": None,
                    "unstable_wave_numbers": [], "lowest_eigenvalues": [], "modes_reason": None}
        return super().from_dict({**defaults, **dict(value)})
