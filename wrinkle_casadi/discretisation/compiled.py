"""Compile CasADi functions to a shared library, cached on disk, and load them back.

The cache key is the SHA-256 of the serialised functions and the compiler command, so
a library is rebuilt only when the functions change.  Libraries are written to a
temporary name and renamed into place, so concurrent processes never load a partial
file.  The cache folder is ``$WRINKLE_CASADI_CACHE`` or ``~/.cache/wrinkle_casadi``.

Problems built with ``compiled=None`` (the command line's default) are compiled
(:func:`default_compiled`) when a C compiler exists and ``$WRINKLE_CASADI_COMPILE`` is not
``0``; without a compiler, or when a build fails, they run interpreted and one warning
line says why (:func:`try_compiled`).
"""

from __future__ import annotations

import hashlib
import logging
import os
import platform
import shutil
import subprocess
import tempfile
import time

import casadi as ca

from ..errors import WrinkleError



def _has_avx2() -> bool:
    """Whether this is an x86-64 processor whose kernel reports AVX2 (Linux's ``/proc/cpuinfo``)."""
    if platform.machine().lower() not in ("x86_64", "amd64"):
        return False
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as handle:
            return any(line.startswith("flags") and " avx2" in line for line in handle)
    except OSError:
        return False


# -O3 vectorises the wave-number check's eight lanes (four at a time with AVX2) without
# reassociating or contracting anything (no -ffast-math, no -mfma), so the results are
# those of -O2 to the bit. The flags are part of the cache key: a library built with AVX2
# is loaded only where the same flags are chosen, on a processor that has it.
COMPILE_FLAGS = ("-O3", *(("-mavx2",) if _has_avx2() else ()), "-shared", "-fPIC")
PORTABLE_FLAGS = ("-O2", "-shared", "-fPIC")  # a library handed to the user (codegen), for any x86-64
COMPILE_VARIABLE = "WRINKLE_CASADI_COMPILE"  # "0", "no", "false" or "off": interpreted by default
OFF = ("0", "no", "false", "off")
ON = ("1", "yes", "true", "on")

log = logging.getLogger(__name__)
_warned: set[str] = set()
_noted: set[tuple[str, str]] = set()  # settings already warned about, once a process each


class CompilerError(WrinkleError, RuntimeError):
    """No C compiler, or the compiler failed."""


def compiler() -> str:
    """The C compiler on ``PATH`` (``$CC``, ``gcc`` or ``cc``).

    Returns
    -------
    str
        Its command.

    Raises
    ------
    CompilerError
        If there is none.
    """
    given = os.environ.get("CC")
    if given and not shutil.which(given) and ("CC", given) not in _noted:
        _noted.add(("CC", given))
        log.warning("$CC=%s is not a command on PATH: trying gcc, then cc", given)
    for candidate in (given, "gcc", "cc"):
        if candidate and shutil.which(candidate):
            return candidate
    raise CompilerError("no C compiler found (tried $CC, gcc, cc): install gcc, or set $CC to a C compiler")


def cache_folder() -> str:
    """The folder of the compiled libraries, made if missing.

    Returns
    -------
    str
        ``$WRINKLE_CASADI_CACHE``, or ``~/.cache/wrinkle_casadi``.
    """
    folder = os.environ.get("WRINKLE_CASADI_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "wrinkle_casadi")
    os.makedirs(folder, exist_ok=True)
    return folder


def generate(functions: list[ca.Function], folder: str, name: str = "wrinkle") -> str:
    """Write ``name.c`` and ``name.h`` for ``functions`` into ``folder``.

    Parameters
    ----------
    functions : list of casadi.Function
        The Functions (each exported under its own name).
    folder : str
        The folder.
    name : str
        The file stem.

    Returns
    -------
    str
        The path of the C source.
    """
    generator = ca.CodeGenerator(f"{name}.c", {"with_header": True, "verbose": False})
    for function in functions:
        generator.add(function)
    generator.generate(os.path.join(folder, ""))
    return os.path.join(folder, f"{name}.c")


def build(source: str, library: str, flags: tuple[str, ...] | None = None) -> None:
    """Compile ``source`` to the shared library ``library`` (atomically).

    Parameters
    ----------
    source : str
        The C file.
    library : str
        The library to write (a temporary file beside it, then renamed).
    flags : tuple of str, optional
        The compiler's flags; :data:`COMPILE_FLAGS` by default.

    Raises
    ------
    CompilerError
        If there is no compiler or it fails.
    """
    cc = compiler()
    folder = os.path.dirname(os.path.abspath(library))
    fd, tmp = tempfile.mkstemp(dir=folder, suffix=".so.tmp")
    os.close(fd)
    try:
        run = subprocess.run([cc, *(COMPILE_FLAGS if flags is None else flags), source, "-o", tmp, "-lm"],
                             capture_output=True, text=True)
        if run.returncode != 0:
            raise CompilerError(f"{cc} failed on {os.path.basename(source)}: {run.stderr.strip().splitlines()[-1:]}")
        os.replace(tmp, library)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def compiled(functions: list[ca.Function]) -> dict[str, ca.Function]:
    """The functions compiled (cached) and loaded with ``casadi.external``, by name.

    Parameters
    ----------
    functions : list of casadi.Function
        The Functions; the cache key is a hash of their serialisation and the compiler
        command.

    Returns
    -------
    dict of str to casadi.Function
        The loaded external Functions.

    Raises
    ------
    CompilerError
        If a library has to be built and there is no compiler or it fails.
    """
    digest = hashlib.sha256()
    for function in functions:
        digest.update(function.serialize().encode())
    digest.update(" ".join((compiler(), *COMPILE_FLAGS)).encode())
    key = digest.hexdigest()[:24]
    folder = cache_folder()
    library = os.path.join(folder, f"wrinkle_{key}.so")
    if not os.path.exists(library):
        began = time.perf_counter()
        with tempfile.TemporaryDirectory(dir=folder) as work:
            source = generate(functions, work, f"wrinkle_{key}")
            build(source, library)
        log.info("compiled %s into %s in %.1f s", ", ".join(f.name() for f in functions), library,
                 time.perf_counter() - began)
    else:
        log.debug("loaded %s from %s", ", ".join(f.name() for f in functions), library)
    return {f.name(): ca.external(f.name(), library) for f in functions}


def default_compiled() -> tuple[bool, str | None]:
    """Whether a problem built without ``compiled=`` compiles its kernels, and if not, why.

    Returns
    -------
    (bool, str or None)
        ``(True, None)`` when a C compiler exists and ``$WRINKLE_CASADI_COMPILE`` is not
        ``0``/``no``/``false``/``off``; otherwise ``(False, reason)``.
    """
    value = os.environ.get(COMPILE_VARIABLE, "").strip().lower()
    if value in OFF:
        return False, f"${COMPILE_VARIABLE}={value}"
    if value not in ("", *ON) and (COMPILE_VARIABLE, value) not in _noted:
        _noted.add((COMPILE_VARIABLE, value))
        log.warning("$%s=%s is neither off (%s) nor on (%s): taken as on", COMPILE_VARIABLE, value,
                    "/".join(OFF), "/".join(ON))
    try:
        compiler()
    except CompilerError as exc:
        return False, str(exc)
    return True, None


def warn_interpreted(why: str) -> None:
    """Say once per process, on one line, why kernels run interpreted (the first reason; each kernel's
    build may fail on a file of its own)."""
    if not _warned:
        _warned.add(why)
        log.warning("interpreted kernels (slower): %s", why)


def try_compiled(functions: list[ca.Function]) -> dict[str, ca.Function] | None:
    """:func:`compiled`, or ``None`` with a one-line warning when the build fails.

    Parameters
    ----------
    functions : list of casadi.Function
        The Functions.

    Returns
    -------
    dict or None
        The loaded Functions by name; ``None``: use the Functions as they are.
    """
    try:
        return compiled(functions)
    except (CompilerError, OSError, RuntimeError) as exc:
        warn_interpreted(" ".join(str(exc).split())[:200])
        return None
