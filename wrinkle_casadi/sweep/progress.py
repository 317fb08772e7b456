"""Progress reports of a sweep: the callback's signature, and that callback on a bar."""

from __future__ import annotations

from typing import Any, Callable

Progress = Callable[[int, int, int, "str | None", str], None]

BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} cases [{elapsed}{postfix}]"


def progress_bar(bar: Any) -> Progress:
    """The callback that shows a sweep on a ``tqdm`` bar (made with :data:`BAR_FORMAT`).

    The bar's count is the cases done (finished earlier ones included) out of all of
    them; its postfix the cases failed and the last case with its status.

    Parameters
    ----------
    bar : tqdm.tqdm
        The bar (:func:`wrinkle_casadi.progress.bar`).

    Returns
    -------
    Progress
        ``show(done, total, failed, case, status)``, for :func:`~wrinkle_casadi.sweep.run.run_sweep`.

    Examples
    --------
    >>> import io
    >>> from wrinkle_casadi.progress import bar
    >>> with bar(True, io.StringIO(), bar_format=BAR_FORMAT) as b:
    ...     show = progress_bar(b)
    ...     show(0, 2, 0, None, "start")
    ...     show(1, 2, 1, "delta=1.2", "failed")
    ...     b.n, b.total, b.postfix
    (1, 2, '1 failed, failed: delta=1.2')
    """
    def show(done: int, total: int, failed: int, case: str | None, status: str) -> None:
        if bar.total != total:
            bar.total = total
        parts = [f"{failed} failed"] if failed else []
        if case is not None:
            parts.append(f"{status}: {case}")
        bar.set_postfix_str(", ".join(parts), refresh=False)
        bar.update(done - bar.n)
        bar.refresh()  # the total and postfix also when the count is unchanged
    return show
