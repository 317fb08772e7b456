"""A traced equilibrium path: per-point summaries and full solutions, NumPy only.

Saved as one ``.npz`` (arrays) with a JSON ``metadata`` string; loading needs no CasADi.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ResultFileError
from .files import ArrayAttributes, read_npz, write_npz
from .records import WrinkledInterval

FORMAT = "wrinkle_casadi.branch/1"
ARRAYS = ("load", "pressure", "volume_ratio", "fluid_level", "top_position", "max_radius",
          "negative_eigenvalues", "iterations", "step", "arclength", "residual_norm", "unknowns", "r", "z")


@dataclass
class Branch(ArrayAttributes):
    """Points of a path (index ``k``) and what was found along it."""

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
        """The points as continuation ``PathPoint`` objects (for a restart)."""
        from ..solvers.continuation import PathPoint

        a = self.arrays
        return [PathPoint(np.append(a["unknowns"][k], a["load"][k]), float(a["arclength"][k]),
                          int(a["iterations"][k]), float(a["step"][k]), float(a["residual_norm"][k]))
                for k in range(len(self))]

    def summary(self) -> dict[str, Any]:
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
        return {"control": self.control, "termination": self.termination, "message": self.message,
                "steps": len(self) - 1, "limit_points": self.limit_points,
                "bifurcation_points": self.bifurcation_points, "events": self.events, "points": points,
                "timing": self.timing, "case": self.case, "prestretch_volume": self.prestretch_volume,
                "versions": self.versions, "fixed_load": self.fixed_load}

    def save(self, path: str, overwrite: bool = True) -> str:
        """Write ``path`` (``.npz`` with JSON metadata) atomically; returns the path written."""
        meta = {k: v for k, v in self.summary().items() if k != "points"}
        meta["wrinkled"] = self._wrinkled_dicts()
        meta["format"] = FORMAT
        return write_npz(path, {"metadata": np.array(json.dumps(meta)), **self.arrays}, overwrite)

    @classmethod
    def load(cls, path: str) -> "Branch":
        """Read a file written by :meth:`save` (NumPy only)."""
        meta, arrays = read_npz(path, "branch", FORMAT, required=("load", "unknowns", "r", "z"))
        try:
            return cls(case=meta["case"], control=meta["control"], termination=meta["termination"],
                       message=meta.get("message", ""), arrays=arrays, wrinkled=meta["wrinkled"],
                       limit_points=meta["limit_points"], bifurcation_points=meta["bifurcation_points"],
                       events=meta["events"], timing=meta["timing"], prestretch_volume=meta["prestretch_volume"],
                       versions=meta.get("versions", {}), fixed_load=meta.get("fixed_load", {}))
        except (KeyError, ValueError, TypeError) as exc:
            raise ResultFileError(f"{path!r} is not a complete wrinkle_casadi branch ({exc})") from None
