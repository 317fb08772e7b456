"""Progress reports of a sweep: the callback's signature and a one-line bar."""

from __future__ import annotations

import shutil
import sys
from typing import Any, Callable

Progress = Callable[[int, int, int, "str | None", str], None]


def progress_bar(stream: Any = None, width: int = 30) -> Progress:
    """A one-line progress bar on ``stream`` (default standard error), redrawn in place.

    Parameters
    ----------
    stream : file-like, optional
        Where to write.
    width : int
        Characters of the bar itself.

    Returns
    -------
    Progress
        ``show(done, total, failed, case, status)``, for :func:`~wrinkle_casadi.sweep.run.run_sweep`.

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> progress_bar(out, width=4)(1, 2, 0, "delta=1.2", "done")
    >>> out.getvalue().split()[:3]
    ['[##..]', '1/2', 'cases']
    """
    stream = sys.stderr if stream is None else stream

    def show(done: int, total: int, failed: int, case: str | None, status: str) -> None:
        fill = int(width * done / total) if total else width
        text = f"[{'#' * fill}{'.' * (width - fill)}] {done}/{total} cases"
        if failed:
            text += f", {failed} failed"
        if case is not None:
            text += f"  {status}: {case}"
        columns = shutil.get_terminal_size((100, 20)).columns
        stream.write("\r" + text[: columns - 1].ljust(columns - 1))
        stream.flush()
    return show
