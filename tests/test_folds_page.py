"""The generated fold-curve page (``scripts/folds_page.py``, ``docs/folds.md``).

One quick run (one coarse mesh) writes a page and its JSON; the page's cusp row and
limit pressures are checked against a fold curve traced here, and against the JSON. The
committed page is checked for its header and for the meshes it names.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re

import pytest

import wrinkle_casadi as w

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def generator():
    spec = importlib.util.spec_from_file_location("folds_page", os.path.join(ROOT, "scripts", "folds_page.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("folds-page")
    module = generator()
    path = module.main(["--quick", "--page", str(folder / "folds.md"), "--json", str(folder / "folds.json")])
    with open(path, encoding="utf-8") as handle:
        text = handle.read()
    with open(folder / "folds.json", encoding="utf-8") as handle:
        numbers = json.load(handle)
    return module, text, numbers


def cusp_row(text: str, nodes: int) -> list[float]:
    match = re.search(rf"^\| {nodes} \| ([0-9.]+) \| ([0-9.]+) \| ([0-9.]+) \| (\d+) \|", text, re.MULTILINE)
    assert match, f"no cusp row for {nodes} nodes"
    return [float(g) for g in match.groups()]


def test_the_quick_page_quotes_the_fold_curve(run):
    module, text, numbers = run
    assert text.startswith(module.HEADER)
    [nodes] = module.QUICK_NODES
    assert numbers["nodes_list"] == [nodes] and numbers["table_nodes"] == nodes
    membrane = module.tube(module.START, nodes)
    curve = w.follow_fold(membrane, "delta", bounds=(module.LOW, module.HIGH), samples=module.SAMPLES)
    cusp = curve.cusp
    delta, pressure, ratio, points = cusp_row(text, nodes)
    assert delta == round(cusp["delta"], 6) and pressure == round(cusp["pressure"], 6)
    assert ratio == round(cusp["volume_ratio"], 3) and points == len(curve)
    assert numbers["curves"][str(nodes)]["cusp"]["delta"] == pytest.approx(cusp["delta"], abs=1e-12)
    # the limit-pressure table: the maximum at delta = 1.4 of this curve
    [peak] = [s for s in curve.samples if s["delta"] == 1.4 and s["kind"] == "maximum"]
    assert f"| 1.4 | {peak['pressure']:.6f} ({peak['volume_ratio']:.2f}) |" in text
    assert f"'delta': {cusp['delta']:.5f}, 'pressure': {cusp['pressure']:.5f}" in text  # the code example


def test_the_page_follows_the_numbers(run):
    """A changed number changes the page: the check can fail."""
    module, text, numbers = run
    changed = json.loads(json.dumps(numbers))
    changed["curves"][str(module.QUICK_NODES[0])]["cusp"]["delta"] += 1e-3
    other = module.build(changed, quick=True)
    assert other != text
    assert cusp_row(other, module.QUICK_NODES[0])[0] != cusp_row(text, module.QUICK_NODES[0])[0]


def test_the_committed_page_is_generated():
    module = generator()
    with open(os.path.join(ROOT, "docs", "folds.md"), encoding="utf-8") as handle:
        text = handle.read()
    assert text.startswith(module.HEADER + "\n")
    for nodes in module.NODES:  # the full run's meshes, each with its row
        cusp_row(text, nodes)
