"""The result of one equilibrium solve: NumPy arrays and plain numbers, no CasADi.

Saved as one ``.npz`` file holding the arrays and a JSON ``metadata`` string (case, load,
global quantities, stability, solver statistics, versions).  Loading uses NumPy alone and
never unpickles.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.controls import control_of
from ..errors import ResultFileError
from .files import check_shapes, checked_case, read_npz, write_npz, write_text
from .records import Stability, WrinkledInterval
from .stability import AXISYMMETRIC_NOTE

FORMAT = "wrinkle_casadi.result/1"
NODE_FIELDS = ("Z", "r", "z")
ELEMENT_FIELDS = ("Z", "lambda1", "lambda2", "thickness", "T1", "T2", "sigma1", "sigma2", "state")


@dataclass(frozen=True)
class Result:
    """One equilibrium (dimensionless; see :meth:`dimensional` for units).

    Lengths are in units of the radius ``A0``, pressures of ``C1 H0 / A0``, volumes of
    ``A0^3`` (``docs/theory.md`` section 2).

    Attributes
    ----------
    case : dict
        The case (``Case.to_dict()``).
    loading : dict
        The load (``Load.to_dict()``), or ``{"kind": control}`` without one.
    solver : str
        ``"newton"`` or ``"ipopt"``.
    converged : bool
        Whether the solver converged (a result is only made of a converged solve).
    nodes : dict of str to numpy.ndarray
        ``Z, r, z`` at the ``N + 1`` nodes, and the pre-stretched ``r_prestretch,
        z_prestretch``.
    elements : dict of str to numpy.ndarray
        At the ``N`` elements: ``Z`` (midpoint), ``lambda1, lambda2, thickness, T1, T2,
        sigma1, sigma2`` and ``state`` (0 tense, 1 hoop, 2 meridional, 3 slack).
    pressure, volume, prestretch_volume : float
        Gas pressure ``p``, enclosed volume ``V`` and that of the pre-stretched state ``Vpre``.
    fluid_level, fluid_volume : float or None
        Fluid level ``zw`` and fluid volume ``Vf``, ``None`` without a fluid.
    energy : float
        The strain energy ``U``.
    axial_force : float
        The axial force on the top disk.
    residual_norm : float
        Infinity norm of the equilibrium residual.
    wrinkled : list of WrinkledInterval
        The non-tense intervals, in ``Z/L``.
    stability : Stability
        The count of negative eigenvalues (axisymmetric stability only).
    solver_stats, timing, versions : dict
        The solver's statistics (and the total potential), seconds, and the versions of
        the package, CasADi and NumPy.

    Examples
    --------
    >>> import wrinkle_casadi as w
    >>> result = w.solve(w.Case(nodes=21, aspect=4, delta=1.2), w.Load("volume-ratio", 1.5))
    >>> round(result.volume_ratio, 12), result.stability.stable, result.wrinkled
    (1.5, True, [])
    """

    case: dict
    loading: dict
    solver: str
    converged: bool
    nodes: dict[str, np.ndarray]
    elements: dict[str, np.ndarray]
    pressure: float
    volume: float
    prestretch_volume: float
    fluid_level: float | None
    fluid_volume: float | None
    energy: float
    axial_force: float
    residual_norm: float
    wrinkled: list[WrinkledInterval]
    stability: Stability
    solver_stats: dict = field(default_factory=dict)
    timing: dict = field(default_factory=dict)
    versions: dict = field(default_factory=dict)
    residual_tolerance: float | None = None

    def __post_init__(self) -> None:
        # records from their dictionaries (a loaded file, a caller's dict)
        object.__setattr__(self, "wrinkled", [WrinkledInterval.from_dict(band) for band in self.wrinkled])
        object.__setattr__(self, "stability", Stability.from_dict(self.stability))

    # ----------------------------------------------------------- derived quantities
    @property
    def volume_ratio(self) -> float:
        """``V / Vpre``."""
        return self.volume / self.prestretch_volume

    @property
    def fluid_volume_ratio(self) -> float | None:
        """``Vf / Vpre``, ``None`` without a fluid."""
        return None if self.fluid_volume is None else self.fluid_volume / self.prestretch_volume

    @property
    def top_position(self) -> float:
        """Height ``z_N`` of the top disk."""
        return float(self.nodes["z"][-1])

    @property
    def end_radii(self) -> tuple[float, float]:
        """Radii of the bottom and top disks, ``(r_0, r_N)``."""
        return float(self.nodes["r"][0]), float(self.nodes["r"][-1])

    @property
    def max_radius(self) -> float:
        """The largest radius of the meridian."""
        return float(np.max(self.nodes["r"]))

    @property
    def bottom_pressure(self) -> float:
        """Gas pressure plus the hydrostatic head at the bottom disk."""
        head = 0.0
        if self.fluid_level is not None and self.case.get("fluid_density"):
            head = self.case["fluid_density"] * max(self.fluid_level, 0.0)
        return self.pressure + head

    # ----------------------------------------------------------- summaries
    def summary(self, profile: bool = False) -> dict[str, Any]:
        """JSON-ready dictionary (the ``--json`` output of ``wrinkle-casadi solve``).

        Parameters
        ----------
        profile : bool
            Whether to add the node and element fields (``nodes``, ``elements``) as lists.

        Returns
        -------
        dict
            The scalar quantities, the derived ones (ratios, end radii, top position,
            largest radius, bottom pressure), ``wrinkled`` and ``stability`` as plain
            dictionaries, the solver statistics, the case, timing and versions.
        """
        out: dict[str, Any] = {
            "converged": self.converged,
            "solver": self.solver,
            "load": self.loading,
            "pressure": self.pressure,
            "bottom_pressure": self.bottom_pressure,
            "volume": self.volume,
            "volume_ratio": self.volume_ratio,
            "prestretch_volume": self.prestretch_volume,
            "fluid_level": self.fluid_level,
            "fluid_volume": self.fluid_volume,
            "fluid_volume_ratio": self.fluid_volume_ratio,
            "energy": self.energy,
            "axial_force": self.axial_force,
            "residual_norm": self.residual_norm,
            "residual_tolerance": self.residual_tolerance,
            "end_radii": list(self.end_radii),
            "top_position": self.top_position,
            "max_radius": self.max_radius,
            "wrinkled": [band.to_dict() for band in self.wrinkled],
            "stability": self.stability.to_dict(),
            "solver_stats": self.solver_stats,
            "case": self.case,
            "timing": self.timing,
            "versions": self.versions,
        }
        if profile:
            out["nodes"] = {k: v.tolist() for k, v in self.nodes.items()}
            out["elements"] = {k: v.tolist() for k, v in self.elements.items()}
        return out

    def dimensional(self, dimensions: Any) -> dict[str, Any]:
        """The main quantities in units (kPa, ml, mm, N) of a :class:`~wrinkle_casadi.case.Dimensions`.

        Parameters
        ----------
        dimensions : Dimensions
            The radius, thickness and modulus that give the scales.

        Returns
        -------
        dict
            ``pressure_kpa``, ``bottom_pressure_kpa``, ``volume_ml``, ``fluid_volume_ml``,
            ``fluid_level_mm``, ``top_position_mm``, ``max_radius_mm``, ``end_radii_mm``,
            ``axial_force_n`` and ``wrinkled_mm`` (the intervals along the undeformed
            length, in mm).
        """
        a0 = dimensions.radius_mm
        length = self.case["aspect"]
        return {
            "pressure_kpa": self.pressure * dimensions.pressure_scale_kpa,
            "bottom_pressure_kpa": self.bottom_pressure * dimensions.pressure_scale_kpa,
            "volume_ml": self.volume * dimensions.volume_scale_ml,
            "fluid_volume_ml": None if self.fluid_volume is None else self.fluid_volume * dimensions.volume_scale_ml,
            "fluid_level_mm": None if self.fluid_level is None else self.fluid_level * a0,
            "top_position_mm": self.top_position * a0,
            "max_radius_mm": self.max_radius * a0,
            "end_radii_mm": [r * a0 for r in self.end_radii],
            "axial_force_n": self.axial_force * dimensions.force_scale_n,
            "wrinkled_mm": [{"start": w["start"] * length * a0, "end": w["end"] * length * a0, "kind": w["kind"]}
                            for w in self.wrinkled],
        }

    # ----------------------------------------------------------- tables
    def table(self) -> tuple[list[str], list[list[Any]]]:
        """The node and element fields as one table: ``(columns, rows)``, nodes first.

        Each row has ``kind`` (``node`` or ``element``), ``index`` and ``Z`` (the node, or
        the element's midpoint), then every node field and every element field, empty
        (``None``) where the row's kind has no such field.
        """
        node_names = [k for k in self.nodes if k != "Z"]
        element_names = [k for k in self.elements if k != "Z"]
        columns = ["kind", "index", "Z", *node_names, *element_names]
        rows: list[list[Any]] = []
        for kind, fields, names in (("node", self.nodes, node_names), ("element", self.elements, element_names)):
            for i in range(len(fields["Z"])):
                row: dict[str, Any] = {"kind": kind, "index": i, "Z": float(fields["Z"][i])}
                row.update({name: fields[name][i].item() for name in names})
                rows.append([row.get(c) for c in columns])
        return columns, rows

    def to_csv(self, path: str) -> str:
        """Write :meth:`table` as CSV (empty cells where a row has no such field), atomically."""
        import csv
        import io

        columns, rows = self.table()
        text = io.StringIO()
        writer = csv.writer(text)
        writer.writerow(columns)
        writer.writerows([["" if v is None else v for v in row] for row in rows])
        return write_text(path, text.getvalue())

    def to_dataframe(self, kind: str = "elements") -> Any:
        """The element (or node) fields as a pandas ``DataFrame`` (pandas is optional).

        Raises
        ------
        InputError
            For another ``kind``, or when pandas is not installed.
        """
        from ..errors import InputError

        if kind not in ("elements", "nodes"):
            raise InputError(f"kind must be elements or nodes, got {kind!r}")
        try:
            import pandas
        except ImportError:
            raise InputError("to_dataframe needs pandas (pip install pandas); to_csv needs nothing") from None
        return pandas.DataFrame({k: np.asarray(v) for k, v in (self.elements if kind == "elements" else self.nodes).items()})

    # ----------------------------------------------------------- files
    def to_vtk(self, path: str, angles: int = 64) -> str:
        """Write the revolved deformed surface for ParaView (``.vtu``; :mod:`~wrinkle_casadi.results.vtk`).

        Parameters
        ----------
        path : str
            A ``.vtu`` file in a folder that exists (written atomically).
        angles : int
            Points around the circumference (at least 3).

        Returns
        -------
        str
            The path written.

        Raises
        ------
        InputError
            For another suffix, a missing or unwritable folder, or fewer than 3 angles.
        """
        from .vtk import write_vtu

        return write_vtu(self, path, angles)

    def save(self, path: str, overwrite: bool = True) -> str:
        """Write the result to ``path`` (``.npz`` with a JSON ``metadata`` entry) atomically.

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
        metadata = {k: v for k, v in self.summary().items()
                    if k not in ("volume_ratio", "fluid_volume_ratio", "end_radii", "top_position",
                                 "max_radius", "bottom_pressure")}
        metadata["format"] = FORMAT
        arrays = {f"nodes.{k}": v for k, v in self.nodes.items()}
        arrays.update({f"elements.{k}": v for k, v in self.elements.items()})
        arrays["metadata"] = np.array(json.dumps(metadata))
        return write_npz(path, arrays, overwrite)

    @classmethod
    def load(cls, path: str) -> "Result":
        """Read a file written by :meth:`save` (NumPy only, never unpickles).

        Parameters
        ----------
        path : str
            The file.

        Returns
        -------
        Result
            The equilibrium.

        Raises
        ------
        ResultFileError
            If the file is missing, unreadable, of another format or incomplete.

        Warns
        -----
        UserWarning
            If another version of the package wrote it.
        """
        metadata, arrays = read_npz(path, "result", FORMAT)
        count = checked_case(metadata, path, "result")
        check_shapes(arrays, {**{k: (count,) for k in arrays if k.startswith("nodes.")},
                              **{k: (count - 1,) for k in arrays if k.startswith("elements.")}}, path, "result")
        nodes = {k.split(".", 1)[1]: v for k, v in arrays.items() if k.startswith("nodes.")}
        elements = {k.split(".", 1)[1]: v for k, v in arrays.items() if k.startswith("elements.")}
        try:
            kwargs = {k: metadata[k] for k in (
                "case", "solver", "converged", "pressure", "volume", "prestretch_volume", "fluid_level",
                "fluid_volume", "energy", "axial_force", "residual_norm", "wrinkled", "stability", "solver_stats",
                "timing", "versions")}
            return cls(nodes=nodes, elements=elements, loading=metadata["load"],
                       residual_tolerance=metadata.get("residual_tolerance"), **kwargs)
        except (KeyError, ValueError, TypeError) as exc:
            raise ResultFileError(f"{path!r} is not a complete wrinkle_casadi result ({exc})") from None


def stability_summary(negative: int, control: str, waves: dict | None = None) -> Stability:
    """The ``stability`` record of a result.

    Parameters
    ----------
    negative : int
        Negative eigenvalues counted (those of the constraint already taken off).
    control : str
        The control of the solve; under a constrained control the count is on the
        constraint's tangent space.
    waves : dict, optional
        The check of the wave numbers ``1 .. modes_checked`` (``modes_checked``,
        ``unstable_wave_numbers``, ``lowest_eigenvalues``); without it the verdict is
        axisymmetric only.

    Returns
    -------
    Stability
        The record.

    Examples
    --------
    >>> stability_summary(1, "volume").of, stability_summary(0, "pressure").stable
    ('tangent space of the volume constraint', True)
    """
    kind = "tangent space of the volume constraint" if control_of(control).constrained else "Hessian"
    if not waves or not waves.get("modes_checked"):
        return Stability(int(negative), negative == 0, control, kind, AXISYMMETRIC_NOTE)
    checked = int(waves["modes_checked"])
    unstable = [int(n) for n in waves["unstable_wave_numbers"]]
    note = (f"axisymmetric modes and wave numbers n = 1..{checked} checked; shorter waves (n > {checked}) "
            "were not")
    reason = waves.get("reason")
    if reason:
        note = f"axisymmetric modes checked; wave numbers n = 1..{checked} not: {reason}"
    return Stability(int(negative), negative == 0 and not unstable and not reason, control, kind, note,
                     axisymmetric_stable=negative == 0, modes_checked=checked,
                     critical_wave_number=unstable[0] if unstable else None, unstable_wave_numbers=unstable,
                     lowest_eigenvalues=[dict(e) for e in waves.get("lowest_eigenvalues", [])], modes_reason=reason)
