"""Case options from the command line and TOML case files, merged and validated.

The keys of a case file are the long options of ``wrinkle-casadi solve`` with ``_`` or
``-`` (``fluid_level = 8`` or ``fluid-level = 8``).  Command-line flags override the
file; both override the defaults of MODEL section 1.  Unknown keys are rejected with a
suggestion.
"""

from __future__ import annotations

import difflib
import tomllib
from typing import Any

from .case import Case, Dimensions, Load
from .errors import InputError
from .model.material import MooneyRivlin
from .model.thickness import LinearThickness, UniformThickness, read_thickness_csv

CASE_KEYS = ("aspect", "alpha", "delta", "M", "thickness_file", "nodes", "energy", "switch", "smooth_width",
             "prestretch", "end", "axial_force", "fluid_density")
LOAD_KEYS = ("pressure", "volume_ratio", "fluid_level", "fluid_volume_ratio")
DIMENSION_KEYS = ("radius_mm", "length_mm", "thickness_mm", "c1_mpa", "c2_mpa", "density_kg_m3", "gravity_m_s2")
REQUIRED_DIMENSIONS = ("radius_mm", "length_mm", "thickness_mm", "c1_mpa")
RUN_KEYS = ("solver",)
KNOWN_KEYS = CASE_KEYS + DIMENSION_KEYS + LOAD_KEYS + RUN_KEYS


def normalise_key(key: str) -> str:
    return key.replace("-", "_")


def check_keys(options: dict[str, Any], where: str) -> None:
    for key in options:
        if key not in KNOWN_KEYS:
            close = difflib.get_close_matches(key, KNOWN_KEYS, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else f"; allowed: {', '.join(KNOWN_KEYS)}"
            raise InputError(f"unknown key {key!r} in {where}{hint}")


def read_toml(path: str, what: str) -> dict[str, Any]:
    """The table of a TOML file; any failure is one :class:`InputError` naming ``what`` and ``path``."""
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise InputError(f"{what} {path!r} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"{what} {path!r} is a folder") from None
    except OSError as exc:
        raise InputError(f"{what} {path!r} cannot be read: {exc.strerror}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{what} {path!r} is not valid TOML: {str(exc).splitlines()[0]}") from None


def read_case_file(path: str) -> dict[str, Any]:
    """Options from a TOML case file (keys normalised, unknown keys rejected)."""
    data = read_toml(path, "case file")
    options = {normalise_key(k): v for k, v in data.items()}
    check_keys(options, f"case file {path!r}")
    for key, value in options.items():
        if isinstance(value, (dict, list)):
            raise InputError(f"key {key!r} in case file {path!r} must be a single value, got {value!r}")
    return options


def _number(options: dict[str, Any], key: str) -> Any:
    value = options[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{key} must be a number, got {value!r}")
    return value


def build_dimensions(options: dict[str, Any]) -> Dimensions | None:
    """:class:`Dimensions` from the ``*_mm``, ``*_mpa``, density and gravity options, if any."""
    given = {k: options[k] for k in DIMENSION_KEYS if options.get(k) is not None}
    if not given:
        return None
    missing = [k for k in REQUIRED_DIMENSIONS if k not in given]
    if missing:
        raise InputError(f"dimensional input needs {', '.join(REQUIRED_DIMENSIONS)}; missing: {', '.join(missing)}")
    for key in given:
        _number(given, key)
    for own, derived in (("aspect", "length_mm / radius_mm"), ("alpha", "c2_mpa / c1_mpa"),
                         ("fluid_density", "density_kg_m3")):
        if options.get(own) is not None and (own != "fluid_density" or "density_kg_m3" in given):
            raise InputError(f"give either {own} or the dimensional {derived}, not both")
    return Dimensions(**given)


def build_case(options: dict[str, Any]) -> tuple[Case, list[str]]:
    """A :class:`Case` from merged options; also returns notes for the user.

    Dimensional options (``radius_mm``, ``length_mm``, ``thickness_mm``, ``c1_mpa``,
    ``c2_mpa``, ``density_kg_m3``, ``gravity_m_s2``) set ``aspect``, ``alpha`` and
    ``fluid_density`` through :class:`Dimensions`.
    """
    notes: list[str] = []
    dimensions = build_dimensions(options)
    if dimensions is not None:
        options = {**options, "aspect": dimensions.aspect, "alpha": dimensions.alpha}
        if dimensions.fluid_density is not None:
            options["fluid_density"] = dimensions.fluid_density
    for key in ("aspect", "alpha", "delta", "M", "smooth_width", "axial_force", "fluid_density"):
        if options.get(key) is not None:
            _number(options, key)
    if options.get("M") is not None and options.get("thickness_file") is not None:
        raise InputError("give either M (linear thickness) or thickness_file, not both")
    if options.get("thickness_file") is not None:
        thickness = read_thickness_csv(str(options["thickness_file"]))
        if thickness.scale != 1.0:
            notes.append(f"thickness table rescaled by {thickness.scale:.6g} to mean 1")
    elif options.get("M") is not None:
        thickness = LinearThickness(options["M"])
    else:
        thickness = UniformThickness()
    fields: dict[str, Any] = {"thickness": thickness}
    if options.get("alpha") is not None:
        fields["material"] = MooneyRivlin(options["alpha"])
    renames = {"switch": "switching"}
    for key in ("aspect", "delta", "nodes", "energy", "switch", "smooth_width", "prestretch", "end",
                "axial_force", "fluid_density"):
        if options.get(key) is not None:
            fields[renames.get(key, key)] = options[key]
    return Case(**fields), notes  # Case validates every field, nodes included


def build_load(options: dict[str, Any]) -> Load:
    """The one load among ``pressure, volume_ratio, fluid_level, fluid_volume_ratio``."""
    given = [k for k in LOAD_KEYS if options.get(k) is not None]
    flags = ", ".join("--" + k.replace("_", "-") for k in LOAD_KEYS)
    if not given:
        raise InputError(f"no load given: give exactly one of {flags}")
    if len(given) > 1:
        raise InputError(f"two loads given ({', '.join(given)}): give exactly one of {flags}")
    key = given[0]
    return Load(key.replace("_", "-"), _number(options, key))
