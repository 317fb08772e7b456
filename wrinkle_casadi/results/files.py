"""Atomic ``.npz`` writing shared by results and branches (NumPy only)."""

from __future__ import annotations

import os
import tempfile

import numpy as np

from ..errors import ResultFileError


def write_npz(path: str, arrays: dict, overwrite: bool = True) -> str:
    """Write ``arrays`` to ``path`` (``.npz`` added if missing) through a temporary file.

    Raises :class:`ResultFileError` if the file exists and ``overwrite`` is false, or if
    the folder cannot be written.  Returns the path written.
    """
    if not path.endswith(".npz"):
        path = path + ".npz"
    if os.path.exists(path) and not overwrite:
        raise ResultFileError(f"{path!r} exists; pass overwrite=True (CLI: --force) to replace it")
    folder = os.path.dirname(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".npz.tmp")
    except OSError as exc:
        raise ResultFileError(f"cannot write to folder {folder!r}: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, **arrays)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
