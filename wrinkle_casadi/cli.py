"""Command-line interface: ``wrinkle-casadi solve ...``.

Bad input prints one line ``wrinkle-casadi: error: ...`` and exits with status 2; a
solver that finds no equilibrium exits with status 1.  ``--debug`` shows tracebacks.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import math
import os
import signal
import sys
from typing import Any, Sequence

from . import __version__
from .case import NODES_ALLOWED, SUPPORT_OPTIONS
from .config import (
    CASE_KEYS,
    DIMENSION_KEYS,
    LOAD_KEYS,
    MATERIAL_OPTIONS,
    build_case,
    build_dimensions,
    build_load,
    check_keys,
    normalise_key,
    read_case_file,
)
from .errors import ConvergenceError, InputError, WrinkleError
from .model.controls import CONTROL_NAMES, control_of, default_control
from .model.names import DEFAULT_MODES, MAX_MODES, MAX_NODES
from .model.material import material_names
from .model.supports import SUPPORTS
from .results.files import unwritable

PROG = "wrinkle-casadi"
LOAD_CONTROLS = CONTROL_NAMES


MAX_ERROR = 500  # characters of an error line (a long value given by mistake is cut, not echoed whole)


def _cut(text: str) -> str:
    return text if len(text) <= MAX_ERROR else text[: MAX_ERROR - 3] + "..."


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2), whole flag names only (``--nod`` is not
    ``--nodes``) and every flag that takes a value at most once."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(message)

    def parse_known_args(self, args=None, namespace=None):  # type: ignore[override]
        if args is not None:
            self._refuse_repeats(list(args))
        return super().parse_known_args(args, namespace)

    def _refuse_repeats(self, args: list[str]) -> None:
        """A flag that takes a value given twice is an error: argparse would keep the last silently.

        Only this parser's own flags are checked; a subcommand's parser checks its own.
        """
        given: dict[str, str] = {}
        for token in args:
            if token == "--":
                break
            action = self._option_string_actions.get(token.split("=", 1)[0]) if token.startswith("--") else None
            if not isinstance(action, argparse._StoreAction):
                continue
            name = token.split("=", 1)[0]
            if action.dest in given:
                raise InputError(f"{name} is given twice; give it once")
            given[action.dest] = name


def _integer(name: str, minimum: int, maximum: int | None = None, allowed: str | None = None):
    """An argparse type: an integer (``"41.0"`` too) in ``minimum .. maximum``, else ``name must be <allowed>``."""
    if allowed is None:
        allowed = f"an integer >= {minimum}" if maximum is None else f"an integer from {minimum} to {maximum}"

    def parse(text: str) -> int:
        shown = text if len(text) <= 40 else text[:37] + "..."
        try:
            value = int(text)
        except ValueError:
            try:  # "41.0", as a case file's nodes = 41.0
                number = float(text)
            except ValueError:
                number = math.nan
            if not (math.isfinite(number) and number.is_integer()):
                raise argparse.ArgumentTypeError(f"{name} must be {allowed}, got {shown!r}") from None
            value = int(number)
        if value < minimum or (maximum is not None and value > maximum):
            raise argparse.ArgumentTypeError(f"{name} must be {allowed}, got {shown!r}")
        return value
    parse.__name__ = name
    return parse


def _add_case_options(parser: argparse.ArgumentParser, loads_title: str | None = "load (exactly one)") -> None:
    """The case's flags, the dimensional input and the loads (under ``loads_title``; ``None``: the
    command takes no load, and the load flags, accepted only to be refused by name, are not listed)."""
    g = parser.add_argument_group("case (defaults: docs/theory.md section 1)")
    g.add_argument("--case", metavar="FILE.toml", help="case file with the same keys as these options; flags override it")
    g.add_argument("--aspect", type=float, help="L = L0/A0, undeformed length over radius (default 8)")
    g.add_argument("--delta", type=float, help="axial pre-stretch >= 1 (default 1)")
    g.add_argument("--M", type=float, help="linear thickness h = M + 2(1-M) Z/L, 0 < M < 2 (default 1, uniform)")
    g.add_argument("--thickness-file", metavar="CSV", help="thickness table of 'Z/L, h' rows (rescaled to mean 1)")
    g.add_argument("--nodes", type=_NODES, help="number of mesh nodes, N+1 for N >= 4 elements (default 101)")
    g.add_argument("--energy", choices=("relaxed", "standard"), help="relaxed (tension field) or standard energy")
    g.add_argument("--switch", choices=("exact", "smooth"), help="state switching of the relaxed energy (default exact)")
    g.add_argument("--smooth-width", type=float, help="half-width of the smooth switch, stretch units (default 0.01)")
    g.add_argument("--prestretch", choices=("relaxed", "standard"), help="how the pre-stretched state is computed")
    _add_support_options(g)
    g.add_argument("--fluid-density", type=float, help="fluid weight rho g A0^2/(C1 H0) > 0, for fluid loads")
    _add_material_options(parser)
    d = parser.add_argument_group("dimensional input (sets aspect, alpha or the moduli of the material, and "
                                  "fluid-density; results also in kPa, mm, ml)")
    d.add_argument("--radius-mm", type=float, help="undeformed radius A0 [mm]")
    d.add_argument("--length-mm", type=float, help="undeformed length L0 [mm]")
    d.add_argument("--thickness-mm", type=float, help="mean undeformed thickness H0 [mm]")
    d.add_argument("--c1-mpa", type=float, help="C1 [MPa]: Mooney-Rivlin C1, the unit of the moduli of every material")
    d.add_argument("--c2-mpa", type=float, help="Mooney-Rivlin C2 [MPa] (default 0)")
    d.add_argument("--density-kg-m3", type=float, help="fluid density [kg/m^3]")
    d.add_argument("--gravity-m-s2", type=float, help="gravitational acceleration [m/s^2] (default 9.81)")
    loads = parser.add_argument_group(loads_title or "load")
    for flag, meaning in (("--pressure", "gas pressure P A0/(C1 H0)"),
                          ("--volume-ratio", "gas volume over the pre-stretched volume"),
                          ("--fluid-level", "fluid surface height above the bottom end, z/A0"),
                          ("--fluid-volume-ratio", "fluid volume over the pre-stretched volume")):
        loads.add_argument(flag, type=float, help=meaning if loads_title else argparse.SUPPRESS)


def _add_support_options(group: Any) -> None:
    """``--end`` and the flags of every registered support's declared options."""
    group.add_argument("--end", choices=tuple(SUPPORTS), help="support of the top disk: " + "; ".join(
        f"{name} ({support.description})" for name, support in SUPPORTS.items()) + " (default fixed)")
    for key, (owner, option) in SUPPORT_OPTIONS.items():
        allowed = f", {option.allowed}" if option.minimum > -math.inf else ""
        default = "required" if option.default is None else f"default: {option.default_meaning}"
        group.add_argument("--" + key.replace("_", "-"), type=float,
                           help=f"with --end {owner}: {option.meaning}{allowed} ({default})")


def _add_material_options(parser: argparse.ArgumentParser) -> None:
    """``--material`` and the flags of every registered material's declared parameters."""
    g = parser.add_argument_group("material (moduli in MPa with dimensional input, in units of C1 otherwise)")
    g.add_argument("--material", metavar="NAME",
                   help=f"material law: {', '.join(material_names())} (default mooney-rivlin, alpha 0.1)")
    for key, (owner, p) in MATERIAL_OPTIONS.items():
        flag = "--" + key.replace("_", "-")
        unit = ", a modulus (MPa with dimensional input)" if p.modulus else ""
        if p.sequence:
            g.add_argument(flag, metavar="V1,V2,...", help=f"{owner}: {p.meaning}, each {p.allowed}{unit}; "
                           f"a comma list (write {flag}=-1,... for a list that starts with a minus)")
        else:
            g.add_argument(flag, type=float, help=f"{owner}: {p.meaning}, {p.allowed}{unit}")


def _terminate(signum: int, frame: Any) -> None:
    """SIGTERM as a KeyboardInterrupt: the path in progress ends ``interrupted`` and is saved."""
    raise KeyboardInterrupt


@contextlib.contextmanager
def _interruptible():
    """SIGTERM stops the block as Ctrl-C does; the handlers of both are restored after it."""
    previous = {number: signal.getsignal(number) for number in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _add_compile_options(group) -> None:
    """``--compiled`` / ``--no-compile``; neither: compiled when a C compiler exists."""
    choice = group.add_mutually_exclusive_group()
    choice.add_argument("--compiled", dest="compiled", action="store_const", const=True, default=None,
                        help="compiled C kernels, or an error without a C compiler (default: compiled when a "
                             "compiler exists, cached on disk; interpreted with a warning otherwise)")
    choice.add_argument("--no-compile", dest="compiled", action="store_const", const=False,
                        help="interpreted kernels (no C compiler used)")


_NODES = _integer("nodes", 5, MAX_NODES, NODES_ALLOWED)


def _verbosity() -> argparse.ArgumentParser:
    """``-v``/``-q``, accepted before the command and after it (unset unless given)."""
    common = argparse.ArgumentParser(add_help=False)
    group = common.add_argument_group("messages")
    group.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                       help="more messages on standard error: -v the package's notes (INFO), -vv its steps (DEBUG)")
    group.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS,
                       help="only errors on standard error (no warnings, such as kernels running interpreted, and no "
                            "progress bar)")
    return common


def log_level(args: argparse.Namespace) -> int:
    """The level of the package's messages: WARNING, INFO (-v), DEBUG (-vv or --debug), ERROR (-q)."""
    verbose, quiet = getattr(args, "verbose", 0), getattr(args, "quiet", False)
    if verbose and quiet:
        raise InputError("give -v (more messages) or -q (fewer), not both")
    if getattr(args, "debug", False) or verbose >= 2:
        return logging.DEBUG
    return logging.INFO if verbose else logging.ERROR if quiet else logging.WARNING


JSON_HELP = "print one JSON object instead of the text summary"


def _add_outputs(group: Any, what: str, figure: str) -> None:
    """``--out`` (the .npz of ``what``), ``--force`` and ``--plot`` (``figure``) of a command."""
    group.add_argument("--out", metavar="FILE.npz", help=f"write the {what} (.npz with JSON metadata)")
    group.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    group.add_argument("--plot", metavar="FILE.png", help=f"write {figure}")


def build_parser() -> argparse.ArgumentParser:
    common = _verbosity()
    parser = _Parser(prog=PROG, description="Wrinkling of pre-stretched cylindrical membranes (tension field theory).",
                     parents=[common])
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    original = sub.add_parser

    def add_parser(name: str, **kwargs: Any) -> argparse.ArgumentParser:  # every command takes -v and -q too
        return original(name, parents=[common], **kwargs)

    sub.add_parser = add_parser  # type: ignore[method-assign]
    solve = sub.add_parser("solve", help="one equilibrium by Newton or Ipopt",
                           description="Compute one equilibrium of the membrane under one load.")
    _add_case_options(solve)
    run = solve.add_argument_group("run")
    run.add_argument("--solver", choices=("newton", "ipopt"), help="Newton load stepping (default) or Ipopt minimisation")
    _add_compile_options(run)
    _add_outputs(run, "result", "a figure of the deformed meridian and the stretches")
    run.add_argument("--json", action="store_true", help=JSON_HELP)
    run.add_argument("--profile", action="store_true", help="with --json: add the node and element fields")
    run.add_argument("--csv", metavar="FILE.csv", help="write the node and element fields as one CSV table")
    run.add_argument("--plot3d", metavar="FILE.png", help="write a 3D view of the deformed membrane coloured by state")
    run.add_argument("--vtk", metavar="FILE.vtu", help="write the revolved deformed surface for ParaView (stretches, "
                     "stresses, thickness, state, pressure, the critical mode)")
    run.add_argument("--plot-modes", metavar="FILE.png", help="write a figure of the lowest eigenvalue against the "
                     "wave number and the critical mode (a, b, c against Z/L, and in 3D)")
    run.add_argument("--modes", metavar="N_MAX", default=str(DEFAULT_MODES),
                     help=f"check stability against the wave numbers 1..N_MAX too (default {DEFAULT_MODES}; "
                          f"at most {MAX_MODES})")
    run.add_argument("--debug", action="store_true", help="show tracebacks")
    path = sub.add_parser("path", help="follow an equilibrium path by arclength continuation",
                          description="Trace the equilibrium path from the pre-stretched state.")
    _add_case_options(path, "fixed load of a path in a case parameter (--control delta, M, alpha, ...; exactly one)")
    run = path.add_argument_group("path")
    run.add_argument("--control", metavar="NAME", default=None,
                     help="continuation parameter: a load, one of " + ", ".join(LOAD_CONTROLS) + " (default "
                     "pressure, or fluid-level with --fluid-density), or a case parameter at the one load given: "
                     "delta, M or a parameter of the material (alpha for mooney-rivlin; entries mu_1, mu_2, ... "
                     "of a list mu)")
    run.add_argument("--to", type=float, help="end when the control reaches this value (pressure, V/Vpre, "
                     "fluid level, Vf/Vpre, or the case parameter)")
    run.add_argument("--max-volume-ratio", type=float, help="end when V/Vpre reaches this bound")
    run.add_argument("--max-radius", type=float, help="end when the largest radius reaches this bound")
    run.add_argument("--max-steps", type=_integer("max-steps", 1), default=200, help="most steps (default 200)")
    run.add_argument("--ds", type=float, default=0.05, help="first arclength step (default 0.05)")
    run.add_argument("--max-volume-step", type=float, help="largest change of V/Vpre between points "
                     "(resolves the flat part of a pressure or level path; a load path only; off by default)")
    run.add_argument("--modes", metavar="N_MAX", help=f"check every point against the wave numbers 1..N_MAX and "
                     f"locate where stability is lost or regained (a load path; off by default; at most {MAX_MODES})")
    _add_compile_options(run)
    _add_outputs(run, "branch", "the path and the wrinkled bands along it")
    run.add_argument("--vtk", metavar="DIR", help="write one .vtu a point and path.pvd into the existing folder DIR "
                     "(ParaView plays the path as an animation)")
    run.add_argument("--json", action="store_true", help=JSON_HELP)
    run.add_argument("--debug", action="store_true", help="show tracebacks")
    fitting = sub.add_parser("fit", help="fit material constants, M, delta (or C1) to measured data",
                             description="Fit free parameters of the case to a CSV of measured points "
                                         "(docs/fit.md): columns volume_ratio, pressure; volume_ml, "
                                         "pressure_kpa (dimensional); or fluid_volume_ratio, fluid_level; "
                                         "optionally weight.")
    fitting.add_argument("data", metavar="DATA.csv", help="the measured points")
    _add_case_options(fitting, None)
    run = fitting.add_argument_group("fit")
    run.add_argument("--free", metavar="P1,P2,...", required=True,
                     help="the free parameters: material constants (alpha, jm, mu_1, ...), M, delta, "
                          "fluid_density, c1_mpa (dimensional data)")
    run.add_argument("--initial", metavar="P=V,...", help="first values (default: the case's)")
    run.add_argument("--bounds", metavar="P=LO:HI,...", help="bounds, within each parameter's valid range")
    run.add_argument("--method", choices=("auto", "sequential", "simultaneous"), default="auto",
                     help="sequential: least squares in the parameters with every point solved; simultaneous: "
                          "one Ipopt problem in the parameters and all the states; auto (default): sequential, "
                          "then simultaneous if it does not converge")
    run.add_argument("--max-iter", type=_integer("max-iter", 1), default=200,
                     help="Ipopt iterations of each attempt of the simultaneous route (it tries two scalings), "
                          "or misfit evaluations of the sequential route (default 200)")
    _add_outputs(run, "fit", "the data, the fitted curve with its bands, and the residuals")
    run.add_argument("--json", action="store_true", help=JSON_HELP)
    run.add_argument("--debug", action="store_true", help="show tracebacks")
    codegen = sub.add_parser("codegen", help="export C code of the residual, its Jacobian and the energy",
                             description="Generate C code (CasADi) of one control's residual, banded Jacobian "
                             "and energy, with a manifest and a small check program.")
    _add_case_options(codegen, None)
    run = codegen.add_argument_group("export")
    run.add_argument("--control", choices=LOAD_CONTROLS, default="pressure",
                     help="which residual to export (default pressure)")
    run.add_argument("--out", metavar="DIR", required=True, help="output folder")
    run.add_argument("--compile", action="store_true", help="build a shared library and check it against "
                     "the in-memory functions, and build and run the check program")
    run.add_argument("--json", action="store_true", help="print the manifest summary as JSON")
    run.add_argument("--debug", action="store_true", help="show tracebacks")
    study = sub.add_parser("study", help="run one of the paper's studies (or all)",
                           description="Recompute a study of the paper (docs/studies.md): data, figures and numbers.")
    study.add_argument("name", help="study name or 'all' (see --list)", nargs="?")
    study.add_argument("--outdir", default="results/studies",
                       help="output folder, a subfolder per study (default %(default)s)")
    study.add_argument("--nodes", type=_NODES, help="mesh nodes (default: each study's own, given in its section of "
                       "docs/studies.md; fewer for a quick run)")
    study.add_argument("--list", action="store_true", help="list the studies and their questions (the named one only)")
    study.add_argument("--debug", action="store_true", help="show tracebacks")
    sweep = sub.add_parser("sweep", help="run a grid or list of cases (a path or a solve each) in parallel",
                           description="Run the cases of a sweep file (docs/sweeps.md) in local processes or on "
                           "a Dask cluster; each case is saved when it finishes, a rerun skips finished cases, and "
                           "DIR/summary.csv has one row per case.")
    sweep.add_argument("spec", metavar="SPEC.toml", help="sweep file: [base], [grid] or [[cases]], [run]")
    sweep.add_argument("--outdir", metavar="DIR", required=True, help="output folder (cases/<id>.npz, summary.csv)")
    sweep.add_argument("--workers", type=_integer("workers", 1),
                       help="local worker processes (default: the CPUs available; 1 runs in this process)")
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="Dask scheduler address, e.g. tcp://host:8786 (needs dask.distributed; the workers must "
                       "see DIR)")
    sweep.add_argument("--debug", action="store_true", help="show tracebacks")
    return parser


def merged_options(args: argparse.Namespace) -> dict[str, Any]:
    """Defaults < case file < flags."""
    options: dict[str, Any] = {}
    if args.case:
        options.update(read_case_file(args.case))
    for key in CASE_KEYS + DIMENSION_KEYS + LOAD_KEYS + ("solver",):
        value = getattr(args, key, None)
        if value is not None:
            options[key] = value
    check_keys({normalise_key(k): v for k, v in options.items()}, "options")
    if any(options.get(k) is not None for k in LOAD_KEYS) and args.case:
        given_flags = [k for k in LOAD_KEYS if getattr(args, k, None) is not None]
        if given_flags:  # a load flag replaces the file's load
            file_loads = [k for k in LOAD_KEYS if k not in given_flags]
            for k in file_loads:
                options.pop(k, None)
    return options


FIGURE_FORMATS = ("png", "pdf", "svg", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")


def _check_outputs(**paths: str | None) -> None:
    """Output files named by flags (``out=..., plot=...``): a name, the right kind, no two alike.

    Checked before any computation: an empty name, a folder, an ``--out`` that is not
    ``.npz``, a figure format Matplotlib does not write, or two flags naming one file.
    """
    seen: dict[str, str] = {}
    for name, path in paths.items():
        if path is None:
            continue
        flag = "--" + name.replace("_", "-")
        if not path.strip():
            raise InputError(f"{flag} needs a file name, got {path!r}")
        if os.path.isdir(path):
            raise InputError(f"{flag} {path!r} is a folder: give a file name")
        suffix = os.path.splitext(path)[1].lower().lstrip(".")
        if name == "out":
            if suffix not in ("", "npz"):
                raise InputError(f"--out writes a .npz file, got {path!r}")
            path = path if suffix else path + ".npz"
        elif suffix not in FIGURE_FORMATS:
            raise InputError(f"{flag} format must be one of {', '.join(FIGURE_FORMATS)} (the file's suffix), "
                             f"got {path!r}")
        target = os.path.abspath(path)
        if target in seen:
            raise InputError(f"{seen[target]} and {flag} name the same file {path!r}")
        seen[target] = flag


def _check_writable(path: str | None, force: bool, flag: str) -> None:
    if path is None:
        return
    folder = os.path.dirname(os.path.abspath(path)) or "."
    if not os.path.isdir(folder):
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError as exc:
            raise InputError(f"{flag} folder {folder!r} cannot be created: {exc.strerror}") from None
    reason = unwritable(folder)
    if reason is not None:
        raise InputError(f"{flag} folder {folder!r} is not writable ({reason})")
    if flag == "--out" and os.path.exists(path if path.endswith(".npz") else path + ".npz") and not force:
        raise InputError(f"--out file {path!r} exists; add --force to overwrite it")


def _text_summary(result: Any) -> str:
    lines = [
        f"converged      {result.converged} ({result.solver}, residual {result.residual_norm:.2e}"
        + (f" <= {result.residual_tolerance:.1e})" if result.residual_tolerance is not None else ")"),
        f"pressure       {result.pressure:.6g}",
        f"volume ratio   {result.volume_ratio:.6g}  (V = {result.volume:.6g}, Vpre = {result.prestretch_volume:.6g})",
    ]
    if result.fluid_level is not None:
        lines.append(f"fluid level    {result.fluid_level:.6g}  (Vf/Vpre = {result.fluid_volume_ratio:.6g})")
    lines += [
        f"top position   {result.top_position:.6g}   end radii {result.end_radii[0]:.6g}, {result.end_radii[1]:.6g}",
        f"max radius     {result.max_radius:.6g}",
        "wrinkled Z/L   " + (", ".join(f"{w['kind']} [{w['start']:.4f}, {w['end']:.4f}]" for w in result.wrinkled) or "none"),
    ]
    lines += _stability_lines(result.stability)
    return "\n".join(lines)


def _stability_lines(stability: Any) -> list[str]:
    """Both verdicts, each saying which modes it covers."""
    axisymmetric = "stable" if stability["axisymmetric_stable"] else "unstable"
    lines = [f"stability      axisymmetric (n = 0): {axisymmetric}, {stability['negative_eigenvalues']} negative "
             "eigenvalues"]
    checked = stability["modes_checked"]
    if not checked:
        lines.append("               non-axisymmetric modes: not checked")
    elif stability["modes_reason"]:
        lines.append(f"               wave numbers n = 1..{checked}: not checked: {stability['modes_reason']}")
    elif stability["critical_wave_number"] is None:
        lines.append(f"               wave numbers n = 1..{checked}: stable")
    else:
        unstable = stability["unstable_wave_numbers"]
        lines.append(f"               wave numbers n = 1..{checked}: unstable, critical n = "
                     f"{stability['critical_wave_number']} ({len(unstable)} unstable: {_ranges(unstable)})")
    return lines


def _ranges(values: list[int]) -> str:
    """``[3, 4, 5, 9]`` as ``"3-5, 9"``."""
    out, start = [], None
    for k, v in enumerate(values):
        if start is None:
            start = v
        if k + 1 == len(values) or values[k + 1] != v + 1:
            out.append(str(start) if start == v else f"{start}-{v}")
            start = None
    return ", ".join(out)


def parse_modes(value: str) -> int:
    """``--modes``: a positive integer up to ``MAX_MODES`` (one-line error otherwise)."""
    try:
        modes = int(value)
    except (TypeError, ValueError):
        modes = None
    if modes is None or str(modes) != str(value).strip() or not 1 <= modes <= MAX_MODES:
        raise InputError(f"--modes must be a positive integer (the largest wave number checked) up to {MAX_MODES}, "
                         f"got {value!r}")
    return modes


def _dimensional_summary(d: dict[str, Any]) -> str:
    lines = [f"pressure       {d['pressure_kpa']:.6g} kPa (bottom {d['bottom_pressure_kpa']:.6g} kPa)",
             f"volume         {d['volume_ml']:.6g} ml"]
    if d["fluid_level_mm"] is not None:
        lines.append(f"fluid          level {d['fluid_level_mm']:.6g} mm, volume {d['fluid_volume_ml']:.6g} ml")
    lines.append(f"top position   {d['top_position_mm']:.6g} mm   max radius {d['max_radius_mm']:.6g} mm")
    lines.append("wrinkled       " + (", ".join(f"{w['kind']} [{w['start']:.4g}, {w['end']:.4g}] mm (undeformed Z)"
                                                for w in d["wrinkled_mm"]) or "none"))
    return "\n".join(lines)


def cmd_solve(args: argparse.Namespace) -> int:
    options = merged_options(args)
    case, notes = build_case(options)
    dimensions = build_dimensions(options)
    load = build_load(options)
    load.check_against(case)
    solver = options.get("solver", "newton")
    if solver not in ("newton", "ipopt"):
        raise InputError(f"solver must be newton or ipopt, got {solver!r}")
    if args.profile and not args.json:
        raise InputError("--profile adds the node and element fields to the --json output: add --json")
    modes = parse_modes(args.modes)
    _check_outputs(out=args.out, plot=args.plot, plot_modes=args.plot_modes, plot3d=args.plot3d)
    _check_writable(args.out, args.force, "--out")
    _check_writable(args.plot, True, "--plot")
    _check_writable(args.plot_modes, True, "--plot-modes")
    _check_writable(args.plot3d, True, "--plot3d")
    if args.vtk:
        from .results.vtk import check_target

        check_target(args.vtk, ".vtu", "--vtk")
    if args.csv:
        from .results.vtk import check_target

        check_target(args.csv, ".csv", "--csv")
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    from .membrane import Membrane

    result = Membrane(case, compiled=args.compiled).solve(load, solver, modes=modes)
    if args.vtk:
        result.to_vtk(args.vtk)
    if args.csv:
        result.to_csv(args.csv)
    if args.out:
        result.save(args.out, overwrite=True)
    if args.plot:
        from .plotting import plot_profile

        plot_profile(result, args.plot)
    if args.plot_modes:
        from .plotting import plot_modes

        plot_modes(result, args.plot_modes)
    if args.plot3d:
        from .plotting import plot_surface3d

        plot_surface3d(result, args.plot3d)
    if args.json:
        summary = result.summary(profile=args.profile)
        if dimensions is not None:
            summary["dimensional"] = result.dimensional(dimensions)
            summary["dimensions"] = dimensions.to_dict()
        print(json.dumps(summary, indent=1))
    else:
        print(_text_summary(result))
        if dimensions is not None:
            print(_dimensional_summary(result.dimensional(dimensions)))
        for path in (args.out, args.plot, args.plot_modes, args.plot3d, args.vtk, args.csv):
            if path:
                print(f"wrote          {path}")
    return 0


def cmd_path(args: argparse.Namespace) -> int:
    options = merged_options(args)
    given = [k for k in LOAD_KEYS if options.get(k) is not None]
    parametric = args.control is not None and args.control not in LOAD_CONTROLS
    if given and not parametric:
        flags = {k for k in given if getattr(args, k, None) is not None}  # the rest came from --case
        where = "" if flags == set(given) else f" from the case file {args.case!r}"
        raise InputError(f"a load path takes --control and --to, not a load ({', '.join(given)}){where}; "
                         "a load is held fixed only with --control delta, M or a material parameter")
    if options.get("solver") is not None:
        raise InputError(f"solver = {options['solver']!r} is for solve: a path is traced by arclength continuation "
                         "(leave solver out of the case file)")
    case, notes = build_case(options)
    modes = 0 if args.modes is None else parse_modes(args.modes)
    if modes and parametric:
        raise InputError(f"--modes applies to a load path, not to --control {args.control}")
    if parametric:
        from .parametric import case_parameters

        allowed = LOAD_CONTROLS + case_parameters(case)
        if args.control not in allowed:
            raise InputError(f"--control must be one of {', '.join(allowed)} (the {case.material.name} material), "
                             f"got {args.control!r}")
    load = build_load(options) if parametric else None
    control = args.control or default_control(case.fluid_density is not None).name
    for name in ("ds", "max_volume_ratio", "max_radius", "to", "max_volume_step"):
        value = getattr(args, name)
        if value is not None and not math.isfinite(value):
            raise InputError(f"--{name.replace('_', '-')} must be finite, got {value!r}")
    if args.ds <= 0:
        raise InputError(f"--ds must be positive, got {args.ds!r}")
    if args.max_volume_step is not None and parametric:
        raise InputError(f"--max-volume-step applies to a load path, not to --control {args.control}")
    for name in ("max_volume_ratio", "max_radius", "max_volume_step"):
        value = getattr(args, name)
        if value is not None and value <= 0:
            raise InputError(f"--{name.replace('_', '-')} must be positive, got {value!r}")
    _check_outputs(out=args.out, plot=args.plot)
    _check_writable(args.out, args.force, "--out")
    _check_writable(args.plot, True, "--plot")
    if args.vtk:
        from .results.vtk import check_folder

        check_folder(args.vtk, "--vtk")
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    from .membrane import Membrane
    from .path import follow

    membrane = Membrane(case, compiled=args.compiled)
    to = args.to
    if to is not None and not parametric and control_of(control).ratio:
        start = control_of(control).path_start
        if to <= start:  # checked in the user's units, the ratio to the pre-stretched volume
            raise InputError(f"--to for control {control} is a ratio to the pre-stretched volume and must be "
                             f"above the path's start {start:g}, got {to:g}")
        to = to * membrane.prestretch_volume
    from .progress import PATH_FORMAT, bar, path_progress, shown

    ratio = membrane.prestretch_volume if not parametric and control_of(control).ratio else None
    with _interruptible(), bar(shown(args), total=1, desc="path", bar_format=PATH_FORMAT) as shown_bar:
        progress = path_progress(shown_bar, label=control if parametric else control_of(control).label,
                                 ratio=ratio, to=to,
                                 max_volume_ratio=args.max_volume_ratio, max_radius=args.max_radius,
                                 max_steps=args.max_steps)
        bounds = dict(max_volume_ratio=args.max_volume_ratio, max_radius=args.max_radius, max_steps=args.max_steps,
                      ds=args.ds, progress=progress)

        def saving(points: int) -> None:
            """Interrupted: say so at once, and let no second signal stop the saving."""
            shown_bar.close()
            target = f" to {args.out}" if args.out else ""
            print(f"{PROG}: interrupted: keeping the {points} converged points{target} (further Ctrl-C or SIGTERM "
                  "is ignored until they are written)", file=sys.stderr, flush=True)
            for number in (signal.SIGINT, signal.SIGTERM):
                signal.signal(number, signal.SIG_IGN)

        if parametric:
            from .parametric import follow_parameter

            branch = follow_parameter(membrane, control, load, to=to, **bounds)
            if branch.termination == "interrupted":
                saving(len(branch))
        else:
            branch = follow(membrane, control, to=to, max_volume_step=args.max_volume_step, modes=modes,
                            on_interrupt=saving, **bounds)
        shown_bar.close()
        if args.out:
            branch.save(args.out, overwrite=True)
    if args.plot:
        from .plotting import plot_path

        plot_path(branch, args.plot)
    collection = None
    if args.vtk:
        from .results.vtk import write_path

        collection = write_path(branch, args.vtk)
    dimensions = build_dimensions(options)
    if args.json:
        summary = branch.summary()
        if dimensions is not None:
            summary["dimensional"] = branch.dimensional(dimensions)
            summary["dimensions"] = dimensions.to_dict()
        print(json.dumps(summary, indent=1))
    else:
        print(_path_summary(branch))
        if dimensions is not None:
            d = branch.dimensional(dimensions)
            end = d["points"][-1]
            print(f"end (units)    {end['pressure_kpa']:.6g} kPa, {end['volume_ml']:.6g} ml, largest radius "
                  f"{end['max_radius_mm']:.6g} mm")
            for lp in d["limit_points"]:
                print(f"limit (units)  {lp['kind']}: {lp['pressure_kpa']:.6g} kPa at {lp['volume_ml']:.6g} ml")
        for path in (args.out, args.plot, collection):
            if path:
                print(f"wrote          {path}")
    return 130 if branch.termination == "interrupted" else 0  # the points so far are saved


def _names(text: str, flag: str) -> list[str]:
    names = [part.strip() for part in text.split(",")]
    if not all(names):
        raise InputError(f"{flag} takes comma-separated names, got {text!r}")
    return names


def _assignments(text: str | None, flag: str, bounds: bool = False) -> dict[str, Any]:
    """``name=value,...`` (``name=lo:hi,...`` for bounds) as a dictionary of floats."""
    out: dict[str, Any] = {}
    if text is None:
        return out
    form = "NAME=LO:HI" if bounds else "NAME=VALUE"
    for part in text.split(","):
        name, equals, value = part.partition("=")
        name = name.strip()
        if not equals or not name:
            raise InputError(f"{flag} takes {form}[,...], got {part.strip()!r}")
        try:
            if bounds:
                lower, colon, upper = value.partition(":")
                if not colon:
                    raise ValueError
                parsed: Any = (float(lower), float(upper))
            else:
                parsed = float(value)
        except ValueError:
            raise InputError(f"{flag} takes {form}[,...], got {part.strip()!r}") from None
        if name in out:
            raise InputError(f"{flag} gives {name} twice")
        out[name] = parsed
    return out


def cmd_fit(args: argparse.Namespace) -> int:
    options = merged_options(args)
    given = [k for k in LOAD_KEYS if options.get(k) is not None]
    if given:
        raise InputError(f"a fit takes its loads from the data file, not a load option ({', '.join(given)})")
    if options.get("solver") is not None:
        raise InputError(f"solver = {options['solver']!r} is for solve: a fit has --method (leave solver out of "
                         "the case file)")
    case, notes = build_case(options)
    dimensions = build_dimensions(options)
    free = _names(args.free, "--free")
    initial = _assignments(args.initial, "--initial")
    bounds = _assignments(args.bounds, "--bounds", bounds=True)
    _check_outputs(out=args.out, plot=args.plot)
    _check_writable(args.out, args.force, "--out")
    _check_writable(args.plot, True, "--plot")
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    from .fitting import fit
    from .progress import FIT_FORMAT, bar, fit_progress, shown

    with _interruptible(), bar(shown(args), total=args.max_iter, desc="fit", bar_format=FIT_FORMAT) as shown_bar:
        found = fit(case, args.data, free, initial=initial, bounds=bounds, dimensions=dimensions,
                    method=args.method, max_iter=args.max_iter, progress=fit_progress(shown_bar))
    summary = found.summary()
    if not found.converged:  # the best point, and no file that looks like a result
        best = ", ".join(f"{name}={value:.6g}" for name, value in found.parameters.items())
        if args.json:
            print(json.dumps(summary, indent=1))
        print(f"{PROG}: fit did not converge ({found.message}; {found.iterations} iterations in all); best point found: "
              f"{best}, rms {summary['rms']:.3g}; nothing written", file=sys.stderr)
        return 1
    if args.out:
        found.save(args.out, overwrite=True)
    if args.plot:
        from .plotting import plot_fit

        plot_fit(found, found.curve(), args.plot)
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(_fit_summary(found))
        for path in (args.out, args.plot):
            if path:
                print(f"wrote          {path}")
    return 0


def _fit_summary(found: Any) -> str:
    summary = found.summary()
    unit = {"gas": "", "gas-dimensional": " kPa", "fluid": ""}[found.data.kind]
    lines = [f"fit            converged ({found.method}, {found.iterations} "
             f"{'Ipopt iterations' if found.method == 'simultaneous' else 'misfit evaluations'}, "
             f"{summary['timing']['total_s']:.2f} s)"]
    errors = summary["standard_errors"] or {}
    for name, value in found.parameters.items():
        spread = f" +- {errors[name]:.3g}" if name in errors else ""
        lines.append(f"{name:<14} {value:.6g}{spread}")
    lines.append(f"{'rms':<14} {summary['rms']:.3g}{unit} ({summary['points']} points, {found.data.columns[1]})")
    names = list(found.parameters)
    if summary["correlation"] is not None and len(names) > 1:
        pairs = [f"{names[i]}-{names[j]} {summary['correlation'][i][j]:+.3f}"
                 for i in range(len(names)) for j in range(i + 1, len(names))]
        lines.append(f"{'correlation':<14} {', '.join(pairs)}")
    lines.append(f"{'verdict':<14} {found.uncertainty.verdict()}")
    return "\n".join(lines)


def cmd_codegen(args: argparse.Namespace) -> int:
    options = merged_options(args)
    given = [k for k in LOAD_KEYS if options.get(k) is not None]
    if given:
        raise InputError(f"codegen takes --control, not a load ({', '.join(given)})")
    case, notes = build_case(options)
    if not args.out.strip():
        raise InputError(f"--out needs a folder name, got {args.out!r}")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise InputError(f"--out {args.out!r} is a file: codegen writes a folder of C sources")
    _check_writable(os.path.join(args.out, "manifest.json"), True, "--out")
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    from .codegen import export
    from .membrane import Membrane

    manifest = export(Membrane(case), args.control, args.out, compile=args.compile)
    summary = {k: manifest[k] for k in ("control", "build", "c_bytes")}
    summary["functions"] = [f["name"] for f in manifest["functions"]]
    summary["reference_residual_norm_inf"] = manifest["reference"]["residual_norm_inf"]
    for key in ("compiled_check", "check_program_output"):
        if key in manifest:
            summary[key] = manifest[key]
    if args.json:
        print(json.dumps(summary, indent=1))
    else:
        print(f"wrote          {args.out}/wrinkle.c ({manifest['c_bytes']} bytes), wrinkle.h, manifest.json, main.c")
        print(f"functions      {', '.join(summary['functions'])}")
        print(f"check program  {manifest['build']}  (prints {summary['reference_residual_norm_inf']:.17g})")
        if "compiled_check" in manifest:
            print(f"compiled       max relative difference {manifest['compiled_check']['max_relative_difference']:.2e}; "
                  f"check program printed {manifest['check_program_output']:.17g}")
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from . import studies

    if args.name is None and not args.list:
        raise InputError(f"study needs a name: one of {', '.join(studies.NAMES)}, or all (--list gives their "
                         "questions)")
    if args.list:  # every study, or the one named
        for name in studies.NAMES if args.name in (None, "all") else (args.name,):
            print(f"{name:22s} {studies.load(name).QUESTION}")
        return 0
    names = studies.NAMES if args.name == "all" else (args.name,)
    modules = [studies.load(name) for name in names]
    _check_writable(os.path.join(args.outdir, "x"), True, "--outdir")
    from .progress import STUDY_FORMAT, bar, shown, study_progress
    from .solvers.continuation import watching

    with _interruptible(), bar(shown(args), total=len(modules), desc="study", bar_format=STUDY_FORMAT) as shown_bar:
        begin, watcher = study_progress(shown_bar)
        with watching(watcher):
            for module in modules:
                argv = ["--outdir", os.path.join(args.outdir, module.NAME)]
                if args.nodes is not None:
                    argv += ["--nodes", str(args.nodes)]
                begin(module.NAME)
                summary = module.main(argv)
                shown_bar.update(1)
                lines = [f"{module.NAME}: wrote {os.path.join(args.outdir, module.NAME)}"]
                lines += [f"  {key}: {value}" for key, value in summary.get("claims", {}).items()]
                shown_bar.write("\n".join(lines), file=sys.stdout)  # above the bar
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .progress import bar, shown
    from .sweep import load_spec, progress_bar, run_sweep
    from .sweep.progress import BAR_FORMAT

    sweep = load_spec(args.spec)
    for note in sweep.notes:
        print(f"note: {note}", file=sys.stderr)
    try:
        with _interruptible(), bar(shown(args), desc="sweep", bar_format=BAR_FORMAT) as shown_bar:
            report = run_sweep(sweep, args.outdir, workers=args.workers, scheduler=args.scheduler,
                               progress=progress_bar(shown_bar))
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; finished cases are saved in {args.outdir} (run again to resume)",
              file=sys.stderr)
        return 130
    where = "on Dask" if report.workers == "dask" else f"{report.workers} worker{'s' * (report.workers != 1)}"
    print(f"cases          {report.cases}: {len(report.computed)} computed, {len(report.skipped)} finished "
          f"earlier, {len(report.failed)} failed   ({where}, {report.wall_seconds:.3g} s)")
    for ident, reason in report.failed.items():
        print(f"failed         {ident}: {reason}")
    print(f"wrote          {report.summary}")
    return 1 if report.failed else 0


def _point_values(branch: Any, point: dict, digits: tuple[int, int, int, int]) -> str:
    """``"label = value, ..."`` of a path's point: its control's value in the control's own terms
    (a ratio for the volume controls, the case parameter of a parametric path), then ``p``,
    ``V/Vpre`` and, where there is one, ``zw``, each once.

    ``digits``: significant digits of the control's value, ``p``, ``V/Vpre`` and ``zw``.  A
    control that is ``p`` or ``V/Vpre`` takes their place and their digits.
    """
    if branch.fixed_load:
        label, value = branch.control, point["load"]
    else:
        control = control_of(branch.control)
        label = control.label
        value = point["load"] / branch.prestretch_volume if control.ratio else point["load"]
    parts = {} if label in ("p", "V/Vpre") else {label: (value, digits[0])}
    for name, quantity, places in (("p", point["pressure"], digits[1]), ("V/Vpre", point["volume_ratio"], digits[2]),
                                   ("zw", point.get("fluid_level"), digits[3])):
        if quantity is not None and math.isfinite(quantity):
            parts.setdefault(name, (quantity, places))
    return ", ".join(f"{name} = {number:.{places}g}" for name, (number, places) in parts.items())


def _path_summary(branch: Any) -> str:
    a = branch.arrays
    end = {name: a[name][-1] for name in ("load", "pressure", "volume_ratio", "fluid_level")}
    lines = [f"termination    {branch.termination}" + (f" ({branch.message})" if branch.message else ""),
             f"steps          {len(branch) - 1}   Newton iterations {branch.timing['newton_iterations']}"
             f"   {branch.timing['path_s']:.3g} s",
             "end            " + _point_values(branch, end, (6, 6, 6, 6))]
    for lp in branch.limit_points:
        tiny = (f"  (tiny: {lp['size']:.2g} from its neighbours, a wiggle of the discretised path)"
                if lp.get("tiny") else "")
        lines.append(f"limit point    {lp['kind']}: {_point_values(branch, lp, (10, 10, 6, 10))}{tiny}")
    for bp in branch.bifurcation_points:
        lines.append(f"bifurcation    near p = {bp['pressure']:.6g}, V/Vpre = {bp['volume_ratio']:.6g}")
    for ev in branch.events:
        where = "at" if ev.get("located") else "near"
        lines.append(f"event          band {ev['event']} ({', '.join(ev['from']) or 'none'} -> "
                     f"{', '.join(ev['to']) or 'none'}) {where} {_point_values(branch, ev, (8, 6, 6, 6))}")
    if branch.modes_checked:
        lines.append(f"wave numbers   n = 1..{branch.modes_checked} checked at every point")
        for ev in branch.non_axisymmetric_events:
            where = "at" if ev.get("located") else "near"
            top = ", the largest checked; larger n are not checked" if ev["wave_number"] == branch.modes_checked else ""
            values = _point_values(branch, {**ev, "fluid_level": None}, (8, 6, 6, 6))  # stability lines: no level
            lines.append(f"               {ev['kind']} stability (n = {ev['wave_number']}{top}) {where} {values}")
    else:
        lines.append("wave numbers   not checked (points are checked axisymmetrically only; --modes N_MAX)")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    logging.basicConfig(level=logging.DEBUG if debug else logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        logging.getLogger().setLevel(log_level(args))
        if args.command is None:
            parser.print_help()
            return 2
        commands = {"solve": cmd_solve, "path": cmd_path, "fit": cmd_fit, "codegen": cmd_codegen, "study": cmd_study,
                    "sweep": cmd_sweep}
        return commands[args.command](args)
    except ConvergenceError as exc:
        if debug:
            raise
        text = str(exc)
        print(f"{PROG}: {text}" if text.startswith("no equilibrium") else f"{PROG}: no equilibrium: {text}",
              file=sys.stderr)
        return 1
    except WrinkleError as exc:
        if debug:
            raise
        print(f"{PROG}: error: {_cut(' '.join(str(exc).split()))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of standard output left (`| head`): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # so the flush at exit fails no more
        return 141


if __name__ == "__main__":
    sys.exit(main())
