"""Progress bars of the command line: a ``tqdm`` bar on standard error, or none.

:func:`shown` decides whether a command shows a bar: standard error is a terminal, and
neither ``--json`` nor ``-q`` is given.  :func:`bar` makes the bar (a disabled one, which
writes nothing, otherwise); while a bar is shown, the package's log messages are written
above it.  The bar is cleared when its block ends, by an error or Ctrl-C too, so that
the summary or the one-line error that follows stands alone.  The other functions turn a
bar into the progress callback of a path, a fit, a study and a sweep.

The Python API shows no bar: its functions report progress only to a ``progress=``
callback given to them.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from typing import Any, Callable, Iterator

from tqdm import tqdm
from tqdm.contrib.logging import logging_redirect_tqdm

PATH_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| [{elapsed}{postfix}]"  # the path's count is a fraction
FIT_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} [{elapsed}{postfix}]"
STUDY_FORMAT = "{desc}: {n_fmt}/{total_fmt} studies |{bar}| [{elapsed}{postfix}]"
WIDTH, ROWS = 80, 24  # the size of a terminal that does not tell its own
COUNTED = {"sequential": "misfit evaluations", "simultaneous": "Ipopt iterations"}  # a fit's count, by route


def shown(args: Any = None, stream: Any = None) -> bool:
    """Whether a command shows a progress bar on ``stream`` (default standard error).

    Parameters
    ----------
    args : argparse.Namespace, optional
        The command's arguments: ``json`` or ``quiet`` true hides the bar.
    stream : file-like, optional
        Where the bar would go; it must be a terminal (``isatty()``).

    Examples
    --------
    >>> import argparse, io
    >>> shown(argparse.Namespace(json=False), io.StringIO())
    False
    """
    if getattr(args, "json", False) or getattr(args, "quiet", False):
        return False
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except ValueError:  # a closed stream
        return False


@contextlib.contextmanager
def bar(show: bool, stream: Any = None, **options: Any) -> Iterator[tqdm]:
    """A ``tqdm`` bar on ``stream`` (default standard error) for the block, cleared at its end.

    Parameters
    ----------
    show : bool
        False: the bar is disabled (its methods do nothing and nothing is written).
    stream : file-like, optional
        Where to write.
    **options
        Options of ``tqdm`` (``total``, ``desc``, ``unit``, ``bar_format``, ...).

    Examples
    --------
    >>> import io
    >>> out = io.StringIO()
    >>> with bar(False, out, total=3) as b:
    ...     b.update(2)
    >>> out.getvalue()
    ''
    """
    stream = sys.stderr if stream is None else stream
    if show and 0 in _size(stream):  # a terminal of unknown size, on which tqdm would draw nothing
        options.setdefault("ncols", WIDTH)
        options.setdefault("nrows", ROWS)
    else:
        options.setdefault("dynamic_ncols", True)
    options.setdefault("miniters", 0)  # redrawn at most every mininterval (0.1 s), also by update(0)
    with tqdm(file=stream, disable=not show, leave=False, **options) as progress:
        if show:
            with logging_redirect_tqdm():
                yield progress
        else:
            yield progress


def _size(stream: Any) -> tuple[int, int]:
    """The columns and lines of the terminal ``stream`` (0 when unknown)."""
    try:
        return tuple(os.get_terminal_size(stream.fileno()))
    except (AttributeError, OSError, ValueError):
        return 0, 0


def _move(progress: tqdm, n: float) -> None:
    """Set the bar's count to ``n`` (up or down) and redraw it."""
    progress.update(n - progress.n)


def path_progress(progress: tqdm, *, label: str, ratio: float | None = None, to: float | None = None,
                  max_volume_ratio: float | None = None, max_radius: float | None = None,
                  max_steps: int = 200) -> Callable[[int, dict], None]:
    """The ``progress(index, record)`` callback of a path on a bar with ``total=1``.

    The bar's count is the largest fraction of the way, from the start, to any of the
    path's ends: the load to ``to``, ``V/Vpre`` to ``max_volume_ratio``, the largest
    radius to ``max_radius``, the steps to ``max_steps``; the fraction reached is kept
    when the load turns back.  The postfix shows the step, the control's value under its
    ``label``, and ``p`` and ``V/Vpre`` unless the label is one of them.

    Parameters
    ----------
    progress : tqdm
        The bar, made with ``total=1``.
    label : str
        What the control's value is called: a control's ``label`` (``zw``), or the name of
        the case parameter a parametric path moves.
    ratio : float, optional
        The pre-stretched volume when the control's value is shown as a ratio to it (the
        volume controls): the load is divided by it in the postfix.
    to, max_volume_ratio, max_radius : float, optional
        The path's ends (``to`` in the control's own units, as the records' ``load``).
    max_steps : int
        The most steps.

    Examples
    --------
    >>> class Bar:
    ...     n = 0.0
    ...     def update(self, change): self.n += change
    ...     def set_postfix_str(self, text, refresh=True): self.postfix = text
    >>> b = Bar()
    >>> show = path_progress(b, label="p", to=2.0, max_steps=100)
    >>> show(0, {"load": 0.0, "pressure": 0.0, "volume_ratio": 1.0, "max_radius": 1.0})
    >>> show(1, {"load": 0.5, "pressure": 0.5, "volume_ratio": 1.2, "max_radius": 1.1})
    >>> b.n, b.postfix
    (0.25, 'step 1, p 0.5, V/Vpre 1.2')
    >>> show = path_progress(b, label="zw", max_steps=100)
    >>> show(0, {"load": 0.0, "pressure": 0.0, "volume_ratio": 1.0, "max_radius": 1.0})
    >>> show(2, {"load": 3.25, "pressure": 0.4, "volume_ratio": 1.5, "max_radius": 1.2})
    >>> b.postfix
    'step 2, zw 3.25, p 0.4, V/Vpre 1.5'
    """
    start: dict = {}
    reached = [0.0]
    ends = [(key, end) for key, end in (("load", to), ("volume_ratio", max_volume_ratio),
                                        ("max_radius", max_radius)) if end is not None]

    def show(index: int, record: dict) -> None:
        if not start:
            start.update(record, index=index)
        step = index - start["index"]
        fractions = [step / max_steps]
        for key, end in ends:
            span = end - start[key]
            if span != 0 and math.isfinite(record[key]):
                fractions.append((record[key] - start[key]) / span)
        reached[0] = min(1.0, max(reached[0], *fractions))
        shown = {label: record["load"] / ratio if ratio else record["load"]}
        shown.setdefault("p", record["pressure"])
        shown.setdefault("V/Vpre", record["volume_ratio"])
        parts = [f"step {step}"] + [f"{name} {value:.5g}" for name, value in shown.items()]
        progress.set_postfix_str(", ".join(parts), refresh=False)
        _move(progress, reached[0])
    return show


def fit_progress(progress: tqdm) -> Callable[[str, int, float], None]:
    """The ``progress(route, count, rms)`` callback of :func:`~wrinkle_casadi.fitting.fit` on a bar.

    The bar's description is the route and what it counts (:data:`COUNTED`): the route's
    misfit evaluations (sequential) or the Ipopt iterations of its attempt
    (simultaneous), out of the bar's ``total`` (``max_iter``); the postfix is the RMS
    misfit there.  The bar starts again for the second route of ``auto`` and the second
    attempt of the simultaneous route.

    Examples
    --------
    >>> import io
    >>> with bar(True, io.StringIO(), total=10) as b:
    ...     show = fit_progress(b)
    ...     show("sequential", 3, 0.25)
    ...     b.desc, b.n, b.postfix
    ('sequential, misfit evaluations', 3, 'rms 0.25')
    """
    current = [None]

    def show(route: str, count: int, rms: float) -> None:
        if route != current[0] or count < progress.n:
            current[0] = route
            progress.reset()
            progress.set_description_str(f"{route}, {COUNTED.get(route, 'steps')}", refresh=False)
        progress.set_postfix_str(f"rms {rms:.4g}" if math.isfinite(rms) else "rms -", refresh=False)
        _move(progress, count)
    return show


def study_progress(progress: tqdm) -> tuple[Callable[[str], None], Callable]:
    """``(begin(name), watcher)`` of the studies on a bar whose count is the studies finished.

    ``begin(name)`` starts a study (its name becomes the bar's description); ``watcher``
    goes to :func:`~wrinkle_casadi.solvers.continuation.watching` and shows in the
    postfix how many paths the study has traced and the points of the current one.  The
    caller adds 1 to the bar when a study ends.

    Examples
    --------
    >>> import io
    >>> with bar(True, io.StringIO(), total=2) as b:
    ...     begin, watch = study_progress(b)
    ...     begin("medium")
    ...     class Path: records = [{}, {}, {}]
    ...     watch(Path, None, {})
    ...     b.desc, b.postfix
    ('medium', 'path 1, 3 points')
    """
    state: dict = {"path": None, "paths": 0}

    def begin(name: str) -> None:
        state.update(path=None, paths=0)
        progress.set_description_str(name, refresh=False)
        progress.set_postfix_str("")

    def watch(path: Any, point: Any, record: dict) -> None:
        if path is not state["path"]:
            state["path"] = path
            state["paths"] += 1
        progress.set_postfix_str(f"path {state['paths']}, {len(path.records)} points", refresh=False)
        progress.update(0)
    return begin, watch
