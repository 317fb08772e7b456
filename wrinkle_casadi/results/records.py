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
    """The axisymmetric stability of an equilibrium (``Result.stability``).

    Attributes
    ----------
    negative_eigenvalues : int
        Negative eigenvalues of the Hessian, or of its restriction to the tangent space of
        the volume constraint under a volume control.
    stable : bool
        Whether there is none.
    control : str
        The control of the solve.
    of : str
        Which matrix was counted (``"Hessian"`` or ``"tangent space of the volume constraint"``).
    note : str
        What the count does not cover (non-axisymmetric modes).
    """

    negative_eigenvalues: int
    stable: bool
    control: str
    of: str
    note: str
