r"""Undeformed thickness profiles ``h(Z) = H(Z)/H0`` (positive, mean 1 over ``[0, L]``).

* :class:`UniformThickness`: ``h = 1``.
* :class:`LinearThickness`: the paper's law ``h(Z) = M + 2 (1 - M) Z/L``, ``0 < M < 2``;
  ``M < 1`` is thicker at the top, ``M > 1`` thicker at the bottom.
* :class:`TabulatedThickness`: rows ``(Z/L, h)`` interpolated linearly, rescaled to mean 1.
* :class:`CallableThickness`: any positive function of ``Z/L``.

A profile is evaluated at element midpoints by the discretisation; every class validates
its values when it is built (and the callable again when it is sampled).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar

import numpy as np

from ..errors import InputError, check_finite


def _require_positive(name: str, values: np.ndarray, where: np.ndarray) -> None:
    if not np.all(np.isfinite(values)):
        bad = int(np.flatnonzero(~np.isfinite(values))[0])
        raise InputError(f"{name} must be finite everywhere, got {float(values[bad])!r} at Z/L = {where[bad]:g}")
    if np.any(values <= 0):
        bad = int(np.argmin(values))
        raise InputError(
            f"{name} must be positive everywhere on [0, L], got {values[bad]:g} at Z/L = {where[bad]:g}"
        )


@dataclass(frozen=True)
class UniformThickness:
    """``h(Z) = 1``.

    Examples
    --------
    >>> UniformThickness()(np.array([0.0, 1.0])), UniformThickness().to_dict()
    (array([1., 1.]), {'kind': 'uniform'})
    """

    kind: ClassVar[str] = "uniform"

    def __call__(self, s: np.ndarray) -> np.ndarray:
        """Thickness at ``s = Z/L``.

        Parameters
        ----------
        s : array_like
            Positions ``Z/L``.

        Returns
        -------
        numpy.ndarray
            Ones, of the shape of ``s``.
        """
        return np.ones_like(np.asarray(s, dtype=float))

    def to_dict(self) -> dict[str, Any]:
        """The profile as a dictionary (see :func:`thickness_from_dict`).

        Returns
        -------
        dict
            ``{"kind": "uniform"}``.
        """
        return {"kind": self.kind}


@dataclass(frozen=True)
class LinearThickness:
    """The paper's linear law ``h = M + 2 (1 - M) Z/L`` with ``0 < M < 2``.

    Parameters
    ----------
    M : float
        The thickness at the bottom; the top has ``2 - M``.

    Raises
    ------
    InputError
        If ``M`` is not a finite number in ``(0, 2)``.

    Examples
    --------
    >>> LinearThickness(0.5)(np.array([0.0, 0.5, 1.0]))
    array([0.5, 1. , 1.5])
    """

    M: float = 1.0
    kind: ClassVar[str] = "linear"

    def __post_init__(self) -> None:
        m = check_finite("M", self.M)
        if not 0 < m < 2:
            raise InputError(f"M must lie in (0, 2) so that the thickness stays positive, got {self.M!r}")
        object.__setattr__(self, "M", m)

    def __call__(self, s: np.ndarray) -> np.ndarray:
        """Thickness at ``s = Z/L``.

        Parameters
        ----------
        s : array_like
            Positions ``Z/L``.

        Returns
        -------
        numpy.ndarray
            ``M + 2 (1 - M) s``.
        """
        return self.M + 2 * (1 - self.M) * np.asarray(s, dtype=float)

    def to_dict(self) -> dict[str, Any]:
        """The profile as a dictionary (see :func:`thickness_from_dict`).

        Returns
        -------
        dict
            ``{"kind": "linear", "M": M}``.
        """
        return {"kind": self.kind, "M": self.M}


@dataclass(frozen=True)
class TabulatedThickness:
    """Thickness tabulated at ``positions`` (``Z/L``, increasing, covering ``[0, 1]``).

    The table is interpolated linearly.  With ``normalise=True`` (default) it is
    rescaled to mean 1 over the membrane (the exact mean of the interpolant on
    ``Z/L in [0, 1]``, whatever rows lie outside it); ``scale`` records the factor
    applied (1 if the table already had mean 1).

    Parameters
    ----------
    positions : sequence of float
        ``Z/L`` of the rows, strictly increasing, from 0 to 1 (to ``1e-9``).
    values : sequence of float
        ``h`` of the rows, positive and finite.
    normalise : bool
        Whether to rescale the values to mean 1.

    Raises
    ------
    InputError
        For values that are not numbers, fewer than 2 rows, positions that are not finite,
        not increasing or do not cover ``[0, 1]``, or values that are not positive.

    Examples
    --------
    >>> profile = TabulatedThickness((0.0, 1.0), (1.0, 3.0))
    >>> profile.values, profile.scale, float(profile(0.5))
    ((0.5, 1.5), 0.5, 1.0)
    """

    positions: tuple[float, ...]
    values: tuple[float, ...]
    normalise: bool = True
    scale: float = field(default=1.0, init=False)
    kind: ClassVar[str] = "tabulated"

    def __post_init__(self) -> None:
        try:
            s = np.asarray(self.positions, dtype=float).ravel()
            h = np.asarray(self.values, dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputError("thickness table must hold numbers (rows of Z/L, h)") from None
        if s.size != h.size or s.size < 2:
            raise InputError(f"thickness table needs at least 2 rows of (Z/L, h), got {s.size} positions and {h.size} values")
        if not np.all(np.isfinite(s)):
            raise InputError(f"thickness table positions Z/L must be finite, got {s.tolist()}")
        if np.any(np.diff(s) <= 0):
            raise InputError("thickness table positions Z/L must be strictly increasing")
        tol = 1e-9
        if s[0] > tol or s[-1] < 1 - tol:
            raise InputError(
                f"thickness table must cover Z/L in [0, 1], got [{s[0]:g}, {s[-1]:g}]"
            )
        _require_positive("thickness", h, s)
        # the mean over the membrane, Z/L in [0, 1]: rows outside it only shape the interpolant at its ends
        inner = np.concatenate([[0.0], s[(s > 0.0) & (s < 1.0)], [1.0]])
        h_inner = np.interp(inner, s, h)
        mean = float(np.sum(np.diff(inner) * (h_inner[1:] + h_inner[:-1]) / 2))
        scale = 1.0 / mean if self.normalise else 1.0
        if abs(scale - 1) < 1e-12:
            scale = 1.0
        object.__setattr__(self, "positions", tuple(s.tolist()))
        object.__setattr__(self, "values", tuple((h * scale).tolist()))
        object.__setattr__(self, "scale", scale)

    def __call__(self, s: np.ndarray) -> np.ndarray:
        """Thickness at ``s = Z/L``, interpolated linearly in the (rescaled) table.

        Parameters
        ----------
        s : array_like
            Positions ``Z/L``.

        Returns
        -------
        numpy.ndarray
            The thickness.
        """
        return np.interp(np.asarray(s, dtype=float), self.positions, self.values)

    def to_dict(self) -> dict[str, Any]:
        """The profile as a dictionary (see :func:`thickness_from_dict`), with the rescaled values.

        Returns
        -------
        dict
            ``{"kind": "tabulated", "positions": [...], "values": [...]}``.
        """
        return {"kind": self.kind, "positions": list(self.positions), "values": list(self.values)}


@dataclass(frozen=True)
class CallableThickness:
    """Thickness given by ``function(s)`` of ``s = Z/L`` (vectorised over NumPy arrays).

    The function is sampled on 1001 points when the profile is built; it must be positive
    and finite there.  It is not rescaled.  ``description`` is what metadata records.

    Parameters
    ----------
    function : callable
        ``function(s) -> h`` for an array ``s`` (a scalar result is broadcast).
    description : str
        What ``to_dict`` records in place of the function.

    Raises
    ------
    InputError
        If ``function`` is not callable, or not positive and finite at the samples.

    Examples
    --------
    >>> CallableThickness(lambda s: 1.5 - s, "1.5 - Z/L")(np.array([0.0, 1.0]))
    array([1.5, 0.5])
    """

    function: Callable[[np.ndarray], np.ndarray]
    description: str = "callable"
    kind: ClassVar[str] = "callable"

    def __post_init__(self) -> None:
        if not callable(self.function):
            raise InputError(f"thickness function must be callable, got {self.function!r}")
        s = np.linspace(0.0, 1.0, 1001)
        self(s)

    def __call__(self, s: np.ndarray) -> np.ndarray:
        """Thickness at ``s = Z/L``, checked.

        Parameters
        ----------
        s : array_like
            Positions ``Z/L``.

        Returns
        -------
        numpy.ndarray
            ``function(s)``, of the shape of ``s``.

        Raises
        ------
        InputError
            If a value is not positive and finite.
        """
        s = np.asarray(s, dtype=float)
        h = np.broadcast_to(np.asarray(self.function(s), dtype=float), s.shape).copy()
        _require_positive("thickness", h, s)
        return h

    def to_dict(self) -> dict[str, Any]:
        """The profile as a dictionary (it cannot be rebuilt from it).

        Returns
        -------
        dict
            ``{"kind": "callable", "description": description}``.
        """
        return {"kind": self.kind, "description": self.description}


Thickness = UniformThickness | LinearThickness | TabulatedThickness | CallableThickness


def thickness_from_dict(data: dict[str, Any]) -> Thickness:
    """Rebuild a profile from ``to_dict`` output.

    Parameters
    ----------
    data : dict
        A uniform, linear or tabulated profile's dictionary.

    Returns
    -------
    UniformThickness, LinearThickness or TabulatedThickness
        The profile (a table is taken as given, not rescaled again).

    Raises
    ------
    InputError
        For another kind (a callable cannot be rebuilt from its description) or a bad value.

    Examples
    --------
    >>> thickness_from_dict({"kind": "linear", "M": 0.5})
    LinearThickness(M=0.5)
    """
    kind = data.get("kind")
    if kind == "uniform":
        return UniformThickness()
    if kind == "linear":
        return LinearThickness(data["M"])
    if kind == "tabulated":
        return TabulatedThickness(tuple(data["positions"]), tuple(data["values"]), normalise=False)
    raise InputError(f"thickness kind must be uniform, linear or tabulated to be rebuilt, got {kind!r}")


def read_thickness_csv(path: str) -> TabulatedThickness:
    """Read a CSV of ``Z/L, h`` rows (``#`` comments and one header line allowed).

    Fields may be separated by ``,`` or ``;``.

    Parameters
    ----------
    path : str
        The file.

    Returns
    -------
    TabulatedThickness
        The table, rescaled to mean 1.

    Raises
    ------
    InputError
        If the file cannot be read, a line is not two numbers (the first may be a header),
        there are fewer than 2 rows, or the table is not a valid profile.
    """
    rows: list[tuple[float, float]] = []
    try:
        with open(path, encoding="utf-8-sig") as handle:  # a byte-order mark is not part of the first row
            lines = handle.read().splitlines()
    except OSError as exc:
        raise InputError(f"thickness file {path!r} cannot be read: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"thickness file {path!r} is not UTF-8 text (byte {exc.start})") from None
    for number, line in enumerate(lines, start=1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        parts = [p.strip() for p in text.replace(";", ",").split(",")]
        if len(parts) != 2:
            raise InputError(f"thickness file {path!r} line {number}: expected 'Z/L, h', got {line!r}")
        try:
            rows.append((float(parts[0]), float(parts[1])))
        except ValueError:
            if not rows and number == 1:
                continue  # header
            raise InputError(f"thickness file {path!r} line {number}: not two numbers: {line!r}") from None
    if len(rows) < 2:
        raise InputError(f"thickness file {path!r} needs at least 2 rows of 'Z/L, h', got {len(rows)}")
    s, h = zip(*rows)
    return TabulatedThickness(tuple(s), tuple(h))
