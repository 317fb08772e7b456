"""Atomic writing (``.npz`` and any file) and checked reading, shared by results, branches,
fold curves, ParaView and sweep files (NumPy only)."""

from __future__ import annotations

import contextlib
import os
import tempfile

import numpy as np

from ..errors import ResultFileError


def write_npz(path: str, arrays: dict, overwrite: bool = True) -> str:
    """Write ``arrays`` to ``path`` through a temporary file in the same folder.

    The file appears complete or not at all, with the permissions a plain ``open`` would
    give it (the umask applies).

    Parameters
    ----------
    path : str
        The file; ``.npz`` is appended if missing.
    arrays : dict of str to array_like
        The entries of the file.
    overwrite : bool
        Whether an existing file may be replaced.

    Returns
    -------
    str
        The path written.

    Raises
    ------
    ResultFileError
        If the file exists and ``overwrite`` is false, or if the folder cannot be written.
    """
    path = os.fspath(path)
    if not path.endswith(".npz"):
        path = path + ".npz"
    if os.path.exists(path) and not overwrite:
        raise ResultFileError(f"{path!r} exists; pass overwrite=True (CLI: --force) to replace it")
    with atomic_file(path) as tmp:
        with open(tmp, "wb") as handle:
            np.savez(handle, **arrays)
    return path


@contextlib.contextmanager
def atomic_file(path: str, prefix: str = ""):
    """A temporary file beside ``path`` to write; renamed to ``path`` when the block ends.

    The file appears complete or not at all, with the permissions a plain ``open`` would
    give it (the umask applies); an exception in the block removes it.

    Raises
    ------
    ResultFileError
        If the folder cannot be written.
    """
    folder = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=prefix, suffix=os.path.splitext(path)[1] + ".tmp")
    except OSError as exc:
        raise ResultFileError(f"cannot write to folder {folder!r}: {exc.strerror}") from None
    os.close(fd)
    try:
        yield tmp
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # as a plain open() would (mkstemp makes the file private)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def unwritable(folder: str) -> str | None:
    """Why a file cannot be created in the existing ``folder`` (``None`` when one can).

    A real probe (a temporary file made and removed), not a permission test: the
    superuser passes every permission test, and pseudo-file systems (``/proc``,
    ``/sys``) refuse new files whatever their modes say.
    """
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".probe-", suffix=".tmp")
    except OSError as exc:
        return f"creating a file there fails: {exc.strerror or type(exc).__name__}"
    os.close(fd)
    os.unlink(probe)
    return None


def write_text(path: str, text: str, prefix: str = "") -> str:
    """Write ``text`` (UTF-8) to ``path`` atomically (:func:`atomic_file`, its temporary file named ``prefix...``)."""
    with atomic_file(path, prefix) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
    return path


def read_npz(path: str, kind: str, file_format: str, required: tuple[str, ...] = ()) -> tuple[dict, dict]:
    """Read a file written with a JSON ``metadata`` entry (never unpickles).

    Parameters
    ----------
    path : str
        The file.
    kind : str
        What the file holds, for messages (``"result"``, ``"branch"``).
    file_format : str
        The ``format`` its metadata must name.
    required : tuple of str
        Arrays the file must hold.

    Returns
    -------
    metadata : dict
        The parsed metadata.
    arrays : dict of str to numpy.ndarray
        The other entries.

    Raises
    ------
    ResultFileError
        For a missing, unreadable, foreign (``format`` not ``file_format``) or incomplete
        file (an array of ``required`` missing).

    Warns
    -----
    UserWarning
        If another version of the package wrote it.
    """
    import json
    import warnings
    import zipfile
    import zlib

    try:  # the file is opened here, so that it is closed whatever NumPy or zipfile raise
        with open(path, "rb") as handle, np.load(handle, allow_pickle=False) as data:
            metadata = json.loads(str(data["metadata"]))
            arrays = {k: data[k] for k in data.files if k != "metadata"}  # reading checks each CRC
    except FileNotFoundError:
        raise ResultFileError(f"{kind} file {path!r} does not exist") from None
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error, json.JSONDecodeError,
            UnicodeDecodeError, NotImplementedError) as exc:  # NotImplementedError: an unknown compression method
        raise ResultFileError(f"{path!r} is not a readable wrinkle_casadi {kind}: damaged or another kind of file "
                              f"({type(exc).__name__})") from None
    if not isinstance(metadata, dict):
        raise ResultFileError(f"{path!r} is not a wrinkle_casadi {kind}: its metadata is {type(metadata).__name__}, "
                              "not a table")
    if metadata.get("format") != file_format:
        raise ResultFileError(f"{path!r} has format {metadata.get('format')!r}, expected {file_format!r}")
    missing = [k for k in required if k not in arrays]
    if not isinstance(metadata.get("versions"), dict):
        missing.append("versions")
    if missing:
        raise ResultFileError(f"{path!r} is not a complete wrinkle_casadi {kind} (missing {', '.join(missing)})")
    from .. import __version__

    saved = metadata["versions"].get("wrinkle_casadi")
    if saved != __version__:
        warnings.warn(f"{path!r} was written by wrinkle_casadi {saved}, this is {__version__}", stacklevel=3)
    return metadata, arrays


class ArrayAttributes:
    """Attribute access ``obj.name`` to every entry of ``obj.arrays`` (branches and fold curves)."""

    def __getattr__(self, name: str):
        arrays = self.__dict__.get("arrays", {})
        if name in arrays:
            return arrays[name]
        raise AttributeError(name)


def checked_case(metadata: dict, path: str, kind: str) -> int:
    """The number of nodes of the file's case, after rebuilding the case through :class:`~wrinkle_casadi.Case`.

    Raises
    ------
    ResultFileError
        If the case is missing or not a valid case.
    """
    from ..case import case_from_dict
    from ..errors import InputError

    data = metadata.get("case")
    if not isinstance(data, dict):
        raise ResultFileError(f"{path!r} is not a complete wrinkle_casadi {kind} (missing case)")
    try:
        return case_from_dict(data).nodes
    except (InputError, KeyError, TypeError, ValueError) as exc:
        raise ResultFileError(f"{path!r} holds an invalid case: {exc}") from None


def check_shapes(arrays: dict, expected: dict[str, tuple], path: str, kind: str) -> None:
    """Each array of ``expected`` (name -> shape, ``None`` for any length) has that shape.

    Raises
    ------
    ResultFileError
        Naming the first array of another shape.
    """
    for name, shape in expected.items():
        array = arrays.get(name)
        if array is None:
            continue
        if array.ndim != len(shape) or any(s is not None and a != s for a, s in zip(array.shape, shape)):
            raise ResultFileError(f"{path!r} is not a consistent wrinkle_casadi {kind}: {name} has shape "
                                  f"{array.shape}, expected {tuple('any' if s is None else s for s in shape)}")
