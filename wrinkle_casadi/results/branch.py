"""A traced equilibrium path: per-point summaries and full solutions, NumPy only.

Saved as one ``.npz`` (arrays) with a JSON ``metadata`` string; loading needs no CasADi.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ResultFileError
from .files import write_npz

FORMAT = "wrinkle_casadi.branch/1"
ARRAYS = ("load", "pressure", "volume_ratio", "fluid_level", "top_position", "max_radius",
          "negative_eigenvalues", "iterations", "step", "arclength", "residual_norm", "unknowns", "r", "z")


@dataclass
class Branch:
    """Points of a path (index ``k``) and what was found along it."""

    case: dict
    control: str
    termination: str
    message: str
    arrays: dict[str, np.ndarray]
    wrinkled: list[list[dict]]
    limit_points: list[dict] = field(default_factory=list)
    bifurcation_points: list[dict] = field(default_factory=list)
    events: list[dict] = field(default_factory=list)
    timing: dict = field(default_factory=dict)
    prestretch_volume: float = 1.0
    versions: dict = field(default_factory=dict)
    fixed_load: dict = field(default_factory=dict)  # the load held fixed when a case parameter is continued

    @property
    def loads(self) -> np.ndarray:
        """The load of every point (``branch.load`` is the file reader, as for results)."""
        return self.arrays["load"]

    def __len__(self) -> int:
        return int(self.arrays["load"].size)

    def __getattr__(self, name: str) -> Any:
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)

    def path_points(self) -> list:
        """The points as continuation ``PathPoint`` objects (for a restart)."""
        from ..solvers.continuation import PathPoint

        a = self.arrays
        return [PathPoint(np.append(a["unknowns"][k], a["load"][k]), float(a["arclength"][k]),
                          int(a["iterations"][k]), float(a["step"][k]), float(a["residual_norm"][k]))
                for k in range(len(self))]

    def summary(self) -> dict[str, Any]:
        a = self.arrays
        points = []
        for k in range(len(self)):
            points.append({
                "load": float(a["load"][k]), "pressure": float(a["pressure"][k]),
                "volume_ratio": float(a["volume_ratio"][k]),
                "fluid_level": None if np.isnan(a["fluid_level"][k]) else float(a["fluid_level"][k]),
                "wrinkled": self.wrinkled[k], "negative_eigenvalues": int(a["negative_eigenvalues"][k]),
            })
        return {"control": self.control, "termination": self.termination, "message": self.message,
                "steps": len(self) - 1, "limit_points": self.limit_points,
                "bifurcation_points": self.bifurcation_points, "events": self.events, "points": points,
                "timing": self.timing, "case": self.case, "prestretch_volume": self.prestretch_volume,
                "versions": self.versions, "fixed_load": self.fixed_load}

    def save(self, path: str, overwrite: bool = True) -> str:
        """Write ``path`` (``.npz`` with JSON metadata) atomically; returns the path written."""
        meta = {k: v for k, v in self.summary().items() if k != "points"}
        meta["wrinkled"] = self.wrinkled
        meta["format"] = FORMAT
        return write_npz(path, {"metadata": np.array(json.dumps(meta)), **self.arrays}, overwrite)

    @classmethod
    def load(cls, path: str) -> "Branch":
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["metadata"]))
                arrays = {k: data[k] for k in data.files if k != "metadata"}
        except FileNotFoundError:
            raise ResultFileError(f"branch file {path!r} does not exist") from None
        except (OSError, ValueError, KeyError, json.JSONDecodeError) as exc:
            raise ResultFileError(f"{path!r} is not a readable wrinkle_casadi branch ({type(exc).__name__})") from None
        if meta.get("format") != FORMAT:
            raise ResultFileError(f"{path!r} has format {meta.get('format')!r}, expected {FORMAT!r}")
        from .. import __version__

        saved = meta.get("versions", {}).get("wrinkle_casadi")
        if saved != __version__:
            warnings.warn(f"{path!r} was written by wrinkle_casadi {saved}, this is {__version__}", stacklevel=2)
        missing = [k for k in ("load", "unknowns", "r", "z") if k not in arrays]
        if missing:
            raise ResultFileError(f"{path!r} is not a complete wrinkle_casadi branch (missing {', '.join(missing)})")
        return cls(case=meta["case"], control=meta["control"], termination=meta["termination"],
                   message=meta.get("message", ""), arrays=arrays, wrinkled=meta["wrinkled"],
                   limit_points=meta["limit_points"], bifurcation_points=meta["bifurcation_points"],
                   events=meta["events"], timing=meta["timing"], prestretch_volume=meta["prestretch_volume"],
                   versions=meta.get("versions", {}), fixed_load=meta.get("fixed_load", {}))
