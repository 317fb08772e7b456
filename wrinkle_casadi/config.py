"""Case options from the command line and TOML case files, merged and validated.

The keys of a case file are the long options of ``wrinkle-casadi solve`` with ``_`` or
``-`` (``fluid_level = 8`` or ``fluid-level = 8``).  Command-line flags override the
file; both override the defaults of ``docs/theory.md`` section 1.  Unknown keys are rejected with a
suggestion.

The material is ``material = "<name>"`` with the keys of its declared parameters
(:class:`~wrinkle_casadi.model.material.Parameter`: ``alpha``, ``jm``, ``ogden_mu``, ...);
a list parameter takes a TOML array or a comma-separated string.  With dimensional input
the moduli among them are in MPa.

The support of the top disk is ``end = "<name>"`` with the keys of its declared options
(:class:`~wrinkle_casadi.model.supports.Option`: ``axial_force``, ...), numbers in the
dimensionless units; an option of another support is an error.
"""

from __future__ import annotations

import difflib
import tomllib
from typing import Any

from .case import SUPPORT_OPTIONS, Case, Dimensions, Load
from .errors import InputError, shown
from .model.controls import CONTROLS
from .model.material import ALIASES, MATERIALS, MooneyRivlin, Parameter, material_class, material_from_dict
from .model.thickness import LinearThickness, UniformThickness, read_thickness_csv

# option key -> (material name, declared parameter), for every registered material
MATERIAL_OPTIONS: dict[str, tuple[str, Parameter]] = {
    p.key: (name, p) for name, cls in MATERIALS.items() for p in cls.parameters}
CASE_KEYS = ("aspect", "material", *MATERIAL_OPTIONS, "delta", "M", "thickness_file", "nodes", "energy", "switch",
             "smooth_width", "prestretch", "end", *SUPPORT_OPTIONS, "fluid_density")
LOAD_KEYS = tuple(c.load_kind.replace("-", "_") for c in CONTROLS.values())
DIMENSION_KEYS = ("radius_mm", "length_mm", "thickness_mm", "c1_mpa", "c2_mpa", "density_kg_m3", "gravity_m_s2")
REQUIRED_DIMENSIONS = ("radius_mm", "length_mm", "thickness_mm", "c1_mpa")
RUN_KEYS = ("solver",)
KNOWN_KEYS = CASE_KEYS + DIMENSION_KEYS + LOAD_KEYS + RUN_KEYS
# keys that take a list (a TOML array or a comma-separated string)
LIST_KEYS = tuple(key for key, (_, p) in MATERIAL_OPTIONS.items() if p.sequence)
if len(set(KNOWN_KEYS)) != len(KNOWN_KEYS):
    raise TypeError(f"a material or support option takes the key of another option: "
                    f"{sorted([*MATERIAL_OPTIONS, *SUPPORT_OPTIONS])}")


def normalise_key(key: str) -> str:
    return key.replace("-", "_")


def normalise_table(table: dict[str, Any], where: str) -> dict[str, Any]:
    """``table`` with its keys normalised; a key given in both spellings is an :class:`InputError`."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = normalise_key(str(key))
        if name in out:
            raise InputError(f"key {name!r} given twice in {where} (as '-' and '_' spellings)")
        out[name] = value
    return out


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
            raw = handle.read()
        if raw.startswith(b"\xef\xbb\xbf"):  # a byte-order mark, as some editors write
            raw = raw[3:]
        return tomllib.loads(raw.decode("utf-8"))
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
    options = normalise_table(data, f"case file {path!r}")
    check_keys(options, f"case file {path!r}")
    for key, value in options.items():
        if isinstance(value, dict) or (isinstance(value, list) and key not in LIST_KEYS):
            raise InputError(f"key {key!r} in case file {path!r} must be a single value, got {value!r}")
    return options


def _number(options: dict[str, Any], key: str) -> Any:
    value = options[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{key} must be a number, got {shown(value)}")
    return value


def _material_value(key: str, value: Any, parameter: Parameter) -> Any:
    """A material option as a number, or as a list of numbers for a list parameter."""
    if not parameter.sequence:
        return _number({key: value}, key)
    if isinstance(value, str):
        entries = [entry.strip() for entry in value.split(",")]
        numbers = []
        for entry in entries:
            try:
                numbers.append(float(entry))
            except ValueError:
                raise InputError(f"{key} must be a comma-separated list of numbers, got {value!r} "
                                 f"(entry {entry!r})") from None
        return numbers
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [value]
    if isinstance(value, list) and value and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                 for v in value):
        return value
    raise InputError(f"{key} must be a list of numbers, got {value!r}")


def material_options(options: dict[str, Any]) -> dict[str, Any] | None:
    """The material of the options as a dictionary (``Material.to_dict`` form), or ``None``.

    ``None`` when neither ``material`` nor a parameter key is given.  Without ``material``
    the law is Mooney-Rivlin; a parameter key of another law is an :class:`InputError`.
    Moduli are as given (MPa with dimensional input).
    """
    name = options.get("material")
    given = [key for key in MATERIAL_OPTIONS if options.get(key) is not None]
    if name is None and not given:
        return None
    name = MooneyRivlin.name if name is None else name
    cls = material_class(name)
    own = {} if name in ALIASES else {p.key: p for p in cls.parameters}
    data: dict[str, Any] = {"name": name}
    for key in given:
        if key not in own:
            owner = MATERIAL_OPTIONS[key][0]
            raise InputError(f"{key} is a parameter of the {owner} material, not of {name}; "
                             f"set material to {owner} or leave {key} out")
        data[own[key].name] = _material_value(key, options[key], own[key])
    return data


def build_dimensions(options: dict[str, Any]) -> Dimensions | None:
    """:class:`Dimensions` from the ``*_mm``, ``*_mpa``, density and gravity options, if any.

    A material other than Mooney-Rivlin goes into ``Dimensions.material`` with its moduli
    in MPa; Mooney-Rivlin takes ``alpha = c2_mpa / c1_mpa``.
    """
    given: dict[str, Any] = {k: options[k] for k in DIMENSION_KEYS if options.get(k) is not None}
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
    material = material_options(options)
    if material is not None and material["name"] != MooneyRivlin.name:
        given["material"] = material
    return Dimensions(**given)


def build_case(options: dict[str, Any]) -> tuple[Case, list[str]]:
    """A :class:`Case` from merged options; also returns notes for the user.

    Dimensional options (``radius_mm``, ``length_mm``, ``thickness_mm``, ``c1_mpa``,
    ``c2_mpa``, ``density_kg_m3``, ``gravity_m_s2``) set ``aspect``, the material (``alpha``
    or the moduli in MPa) and ``fluid_density`` through :class:`Dimensions`.
    """
    notes: list[str] = []
    dimensions = build_dimensions(options)
    if dimensions is not None:
        options = {**options, "aspect": dimensions.aspect}
        material = dimensions.case_material()
        if dimensions.fluid_density is not None:
            options["fluid_density"] = dimensions.fluid_density
    else:
        data = material_options(options)
        material = None if data is None else material_from_dict(data)
    for key in ("aspect", "delta", "M", "smooth_width", *SUPPORT_OPTIONS, "fluid_density"):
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
    if material is not None:
        fields["material"] = material
    renames = {"switch": "switching"}
    for key in ("aspect", "delta", "nodes", "energy", "switch", "smooth_width", "prestretch", "end",
                *SUPPORT_OPTIONS, "fluid_density"):
        if options.get(key) is not None:
            fields[renames.get(key, key)] = options[key]
    case = Case(**fields)  # Case validates every field, nodes included
    if options.get("smooth_width") is not None and case.switching != "smooth":
        raise InputError(f"smooth_width = {case.smooth_width:g} sets the width of the smooth switch, but switch is "
                         f"{case.switching}: give switch smooth (--switch smooth) or leave smooth_width out")
    return case, notes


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
