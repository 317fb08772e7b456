"""Shared plumbing of the study modules: arguments, output files, figure style."""

from __future__ import annotations

import argparse
import csv
import json
import os
from typing import Any, Iterable, Sequence

import numpy as np


def parse(name: str, question: str, argv: Sequence[str] | None, nodes: int) -> argparse.Namespace:
    """``--outdir`` (default ``results/<name>``) and ``--nodes`` (default ``nodes``)."""
    parser = argparse.ArgumentParser(prog=name, description=question)
    parser.add_argument("--outdir", default=os.path.join("results", name), help="folder for data and figures")
    parser.add_argument("--nodes", type=int, default=nodes, help=f"mesh nodes (default {nodes}; fewer for a quick run)")
    args = parser.parse_args(list(argv) if argv is not None else None)
    if args.nodes < 5:
        parser.error(f"--nodes must be an integer >= 5, got {args.nodes}")
    os.makedirs(args.outdir, exist_ok=True)
    return args


def write_csv(path: str, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """Write a CSV file (atomically) and return its path."""
    tmp = path + ".tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for row in rows:
            writer.writerow(row)
    os.replace(tmp, path)
    return path


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_json(path: str, data: dict) -> str:
    """Write the study's numbers (NumPy values converted) and return the path."""
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as handle:
        json.dump(_plain(data), handle, indent=1)
    os.replace(tmp, path)
    return path


def figure(*args: Any, **kwargs: Any):
    """``matplotlib.pyplot.subplots`` with the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(*args, **kwargs)


def save_figure(fig: Any, path: str) -> str:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def follow(*args: Any, **kwargs: Any):
    """:func:`wrinkle_casadi.path.follow` that lets Ctrl-C stop the study.

    ``follow`` keeps an interrupted path and returns it (so ``wrinkle-casadi path`` can
    save it); inside a study an interruption should end the study instead, with the
    studies already finished kept on disk.
    """
    from ..path import follow as follow_path

    branch = follow_path(*args, **kwargs)
    if branch.termination == "interrupted":
        raise KeyboardInterrupt
    return branch
