"""A traced equilibrium path: per-point summaries and full solutions, NumPy only.

Saved as one ``.npz`` (arrays) with a JSON ``metadata`` string; loading needs no CasADi.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ResultFileError
from .files import ArrayAttributes, check_shapes, checked_case, read_npz, write_npz
from .records import WrinkledInterval

FORMAT = "wrinkle_casadi.branch/1"
ARRAYS = ("load", "pressure", "volume_ratio", "fluid_level", "top_position", "max_radius",
          "negative_eigenvalues", "iterations", "step", "arclength", "residual_norm", "unknowns", "r", "z")


@dataclass
class Branch(ArrayAttributes):
    """Points of a path (index ``k``) and what was found along it.

    Every entry of ``arrays`` is also an attribute (``branch.pressure``,
    ``branch.volume_ratio``); ``len(branch)`` is the number of points.

    Attributes
    ----------
    case : dict
        The case (``Case.to_dict()``).
    control : str
        The control of a load path, or the case parameter of a parametric path.
    termination : str
        How the path ended (``reached target``, ``bound``, ``max steps``, ``step too small``,
        ``non-finite residual``, ``interrupted``).
    message : str
        The continuation's message about the end.
    arrays : dict of str to numpy.ndarray
        Per point: ``load``, ``pressure``, ``volume_ratio``, ``fluid_level`` (NaN without a
        fluid), ``top_position``, ``max_radius``, ``negative_eigenvalues``, ``iterations``,
        ``step``, ``arclength``, ``residual_norm``, and the full ``unknowns``, ``r``, ``z``
        (one row a point).
    wrinkled : list of list of WrinkledInterval
        The wrinkled intervals at each point.
    limit_points, bifurcation_points, events : list of dict
        The located points where the load turns, where the parity of the negative
        eigenvalues changes without a turn, and where the wrinkled pattern changes
        (``docs/theory.md`` section 12).
    timing : dict
        Seconds of the build and the path, steps and Newton iterations.
    prestretch_volume : float
        ``Vpre``, the enclosed volume of the pre-stretched state.
    versions : dict
        Versions of the package, CasADi and NumPy that computed it.
    fixed_load : dict
        The load held fixed when a case parameter is continued (empty for a load path).
    modes_checked : int
        The largest wave number checked at every point (0: the points are checked
        axisymmetrically only); then ``arrays["critical_wave_number"]`` holds each
        point's smallest unstable wave number, 0 when it is stable, -1 where ``K_n`` is
        not finite (not assembled, so not called stable).
    non_axisymmetric_events : list of dict
        Where the path loses (``kind = "loses"``) or regains stability against some
        ``n >= 1``: load, pressure, volume ratio, fluid level and ``wave_number``.

    Examples
    --------
    >>> import wrinkle_casadi as w
    >>> branch = w.follow(w.Membrane(w.Case(nodes=21, aspect=4, delta=1.2)), "pressure", to=0.5)
    >>> branch.termination, float(branch.pressure[-1]), branch.wrinkled[-1]
    ('reached target', 0.5, [])
    """

    case: dict
    control: str
    termination: str
    message: str
    arrays: dict[str, np.ndarray]
    wrinkled: list[list[WrinkledInterval]]
    limit_points: list[dict] = field(default_factory=list)
    bifurcation_points: list[dict] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    timing: dict = field(default_factory=dict)
    prestretch_volume: float = 1.0
    versions: dict = field(default_factory=dict)
    fixed_load: dict = field(default_factory=dict)  # the load held fixed when a case parameter is continued
    modes_checked: int = 0  # the largest wave number checked at every point (0: axisymmetric only)
    non_axisymmetric_events: list[dict] = field(default_factory=list)

    def __post_init__(self) -> None:
        # records from their dictionaries (a loaded file, a caller's dict)
        self.wrinkled = [[WrinkledInterval.from_dict(band) for band in bands] for bands in self.wrinkled]

    def _wrinkled_dicts(self) -> list[list[dict]]:
        return [[band.to_dict() for band in bands] for bands in self.wrinkled]

    @property
    def loads(self) -> np.ndarray:
        """The load of every point (``branch.load`` is the file reader, as for results)."""
        return self.arrays["load"]

    def __len__(self) -> int:
        return int(self.arrays["load"].size)

    def path_points(self) -> list:
        """The points as continuation ``PathPoint`` objects (for a restart).

        Returns
        -------
        list of wrinkle_casadi.solvers.continuation.PathPoint
            One a point: the unknowns with the load appended, arclength, iterations, step
            and residual norm.
        """
        from ..solvers.continuation import PathPoint

        a = self.arrays
        return [PathPoint(np.append(a["unknowns"][k], a["load"][k]), float(a["arclength"][k]),
                          int(a["iterations"][k]), float(a["step"][k]), float(a["residual_norm"][k]))
                for k in range(len(self))]

    def summary(self) -> dict[str, Any]:
        """JSON-ready dictionary of the path (the ``--json`` output of ``wrinkle-casadi path``).

        Returns
        -------
        dict
            ``control``, ``termination``, ``message``, ``steps``, ``limit_points``,
            ``bifurcation_points``, ``events``, ``points`` (per point: load, pressure,
            volume ratio, fluid level, wrinkled intervals, negative eigenvalues),
            ``timing``, ``case``, ``prestretch_volume``, ``versions``, ``fixed_load``.
        """
        a = self.arrays
        wrinkled = self._wrinkled_dicts()
        points = []
        for k in range(len(self)):
            points.append({
                "load": float(a["load"][k]), "pressure": float(a["pressure"][k]),
                "volume_ratio": float(a["volume_ratio"][k]),
                "fluid_level": None if np.isnan(a["fluid_level"][k]) else float(a["fluid_level"][k]),
                "wrinkled": wrinkled[k], "negative_eigenvalues": int(a["negative_eigenvalues"][k]),
            })
            if self.modes_checked:
                points[-1]["critical_wave_number"] = int(a["critical_wave_number"][k]) or None
        return {"control": self.control, "termination": self.termination, "message": self.message,
                "steps": len(self) - 1, "limit_points": self.limit_points,
                "bifurcation_points": self.bifurcation_points, "events": self.events, "points": points,
                "timing": self.timing, "case": self.case, "prestretch_volume": self.prestretch_volume,
                "versions": self.versions, "fixed_load": self.fixed_load, "modes_checked": self.modes_checked,
                "non_axisymmetric_events": self.non_axisymmetric_events}

    def dimensional(self, dimensions: Any) -> dict[str, Any]:
        """The path in units (kPa, ml, mm) of a :class:`~wrinkle_casadi.case.Dimensions`.

        Returns
        -------
        dict
            ``points``: per point ``pressure_kpa``, ``volume_ml``, ``fluid_level_mm``,
            ``top_position_mm``, ``max_radius_mm``; ``limit_points``: per limit point
            ``pressure_kpa``, ``volume_ml`` and ``fluid_level_mm``.
        """
        a, a0 = self.arrays, dimensions.radius_mm
        kpa, ml = dimensions.pressure_scale_kpa, dimensions.volume_scale_ml
        vpre = self.prestretch_volume

        def level(value: Any) -> float | None:
            return None if value is None or not np.isfinite(value) else float(value) * a0

        points = [{"pressure_kpa": float(a["pressure"][k]) * kpa, "volume_ml": float(a["volume_ratio"][k]) * vpre * ml,
                   "fluid_level_mm": level(a["fluid_level"][k]), "top_position_mm": float(a["top_position"][k]) * a0,
                   "max_radius_mm": float(a["max_radius"][k]) * a0} for k in range(len(self))]
        limits = [{"kind": lp["kind"], "pressure_kpa": lp["pressure"] * kpa, "volume_ml": lp["volume_ratio"] * vpre * ml,
                   "fluid_level_mm": level(lp["fluid_level"])} for lp in self.limit_points]
        return {"points": points, "limit_points": limits}

    def save(self, path: str, overwrite: bool = True) -> str:
        """Write the path to ``path`` (``.npz`` with a JSON ``metadata`` entry) atomically.

        Parameters
        ----------
        path : str
            The file; ``.npz`` is appended if missing.
        overwrite : bool
            Whether an existing file may be replaced.

        Returns
        -------
        str
            The path written.

        Raises
        ------
        ResultFileError
            If the file exists and ``overwrite`` is false, or the folder cannot be written.
        """
        meta = {k: v for k, v in self.summary().items() if k != "points"}
        meta["wrinkled"] = self._wrinkled_dicts()
        meta["format"] = FORMAT
        return write_npz(path, {"metadata": np.array(json.dumps(meta)), **self.arrays}, overwrite)

    @classmethod
    def load(cls, path: str) -> "Branch":
        """Read a file written by :meth:`save` (NumPy only, never unpickles).

        Parameters
        ----------
        path : str
            The file.

        Returns
        -------
        Branch
            The path.

        Raises
        ------
        ResultFileError
            If the file is missing, unreadable, of another format or incomplete.

        Warns
        -----
        UserWarning
            If another version of the package wrote it.
        """
        meta, arrays = read_npz(path, "branch", FORMAT, required=("load", "unknowns", "r", "z"))
        count = checked_case(meta, path, "branch")
        points = arrays["load"].shape[0] if arrays["load"].ndim == 1 else -1
        check_shapes(arrays, {"load": (None,), "unknowns": (points, None), "r": (points, count), "z": (points, count),
                              **{k: (points,) for k in ("pressure", "volume_ratio", "negative_eigenvalues")}},
                     path, "branch")
        try:
            return cls(case=meta["case"], control=meta["control"], termination=meta["termination"],
                       message=meta.get("message", ""), arrays=arrays, wrinkled=meta["wrinkled"],
                       limit_points=meta["limit_points"], bifurcation_points=meta["bifurcation_points"],
                       events=meta["events"], timing=meta["timing"], prestretch_volume=meta["prestretch_volume"],
                       versions=meta.get("versions", {}), fixed_load=meta.get("fixed_load", {}),
                       modes_checked=meta.get("modes_checked", 0),
                       non_axisymmetric_events=meta.get("non_axisymmetric_events", []))
        except (KeyError, ValueError, TypeError) as exc:
            raise ResultFileError(f"{path!r} is not a complete wrinkle_casadi branch ({exc})") from None
