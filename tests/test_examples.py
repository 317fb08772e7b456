"""The gallery's examples (examples/plot_*.py) run at a small size and print what they claim.

Each example runs in a subprocess, in an empty folder, with ``MPLBACKEND=Agg`` and
``WRINKLE_CASADI_EXAMPLES_QUICK=1``, interpreted (``WRINKLE_CASADI_COMPILE=0``, so the
time does not depend on a warm kernel cache), two at a time; the checks read the numbers
each one prints.  Needs no Sphinx.
"""

from __future__ import annotations

import ast
import concurrent.futures
import math
import os
import pathlib
import re
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("plot_*.py"))


def _run(script: pathlib.Path, folder: pathlib.Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg", "WRINKLE_CASADI_EXAMPLES_QUICK": "1", "WRINKLE_CASADI_COMPILE": "0"}
    return subprocess.run([sys.executable, str(script)], cwd=folder, env=env, capture_output=True, text=True,
                          timeout=600)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Name -> (completed process, its working folder) of every example."""
    folders = {s.stem: tmp_path_factory.mktemp(s.stem) for s in SCRIPTS}
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        futures = {s.stem: pool.submit(_run, s, folders[s.stem]) for s in SCRIPTS}
    return {name: (future.result(), folders[name]) for name, future in futures.items()}


def output(runs, name: str) -> str:
    done, _ = runs[name]
    assert done.returncode == 0, f"{name} failed:\n{done.stderr[-3000:]}"
    return done.stdout


def number(text: str, pattern: str) -> float:
    found = re.search(pattern, text)
    assert found, f"{pattern!r} not in the output:\n{text}"
    return float(found.group(1))


def check_quick_start(text):
    assert "converged: True" in text
    ratio = number(text, r"volume ratio V/Vpre: ([\d.]+)")
    assert 1.9 < ratio < 2.1
    assert 0.55 < number(text, r"wrinkled \(hoop\): Z/L from ([\d.]+) to 1\.0000") < 0.65
    assert number(text, r"loaded back: V/Vpre = ([\d.]+)") == ratio


def check_gas_limit_point(text):
    limit = number(text, r"limit point \(maximum\): pressure ([\d.]+)")
    assert 1.40 < limit < 1.50
    assert 5.0 < number(text, r"limit point \(maximum\): pressure [\d.]+ at V/Vpre ([\d.]+)") < 6.2
    sampled = number(text, r"volume path: largest pressure ([\d.]+)")
    assert limit - 5e-3 < sampled <= limit + 1e-5  # the located maximum is at least every sampled point


def check_fluid_filling(text):
    assert "ended by: reached target" in text
    rows = re.findall(r"^\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+hoop ([\d.]+)-1\.000$", text, re.MULTILINE)
    assert len(rows) == 7
    assert float(rows[-1][0]) == 2.0
    starts = [float(row[3]) for row in rows]
    assert starts == sorted(starts) and starts[-1] > starts[0] + 0.3  # the band's lower end rises with the fluid
    assert 1.4 < number(text, r"level 6: V/Vpre ([\d.]+)") < 1.6


def check_newton_vs_ipopt(text):
    ratios = re.findall(r"(newton|ipopt): V/Vpre ([\d.]+)", text)
    assert [name for name, _ in ratios] == ["newton", "ipopt"]
    assert number(text, r"largest difference of the nodal radii: ([\d.e+-]+)") < 1e-8
    assert number(text, r"difference of V/Vpre: ([\d.e+-]+)") < 1e-8


def check_codegen_c(text):
    assert (re.search(r"check program's residual norm: (\S+)", text).group(1)
            == re.search(r"Python's residual norm:\s+(\S+)", text).group(1))
    assert number(text, r"largest relative difference, library against CasADi: ([\d.e+-]+)") < 1e-12
    entries = number(text, r"(\d+) residual entries")
    assert entries == 2 * 21 - 4  # r and z of the 19 inner nodes
    assert number(text, r"C against Python: ([\d.e+-]+)") < 1e-12


def check_sweep_map(text):
    assert "4 cases computed, 0 failed" in text and "'sweep.nc'" in text
    assert "{'delta': 2, 'M': 2, 'volume_ratio': 1}" in text
    rows = {delta: (float(a), float(b)) for delta, a, b in
            re.findall(r"^(1\.[25])\s+(\S+)\s+(\S+)$", text, re.MULTILINE)}
    assert rows["1.5"][0] < rows["1.2"][0]  # more pre-stretch: the band starts lower at V/Vpre = 2
    blank = {(float(delta), m) for delta, row in rows.items() for m, value in zip((0.5, 0.75), row) if math.isnan(value)}
    listed = re.search(r"no band at V/Vpre = 2: (\[.*\])", text).group(1)
    assert set(ast.literal_eval(listed)) == blank  # the blank cells of the map are the cases without a band


def check_fit(text):
    assert "converged: True" in text
    for name, true in (("alpha", 0.1), ("M", 0.7)):
        value = number(text, rf"{name}: ([\d.]+) \+-")
        error = number(text, rf"{name}: [\d.]+ \+- ([\d.]+)")
        assert abs(value - true) < max(3 * error, 1e-4) and abs(value - true) < 0.02
    assert "identifiable: True" in text


def check_modes(text):
    gas = re.search(r"gas, V/Vpre = 1\.2: stable (\w+), critical n (\d+)", text)
    assert gas and gas.group(1) == "False" and 8 <= int(gas.group(2)) <= 12
    assert re.search(r"fluid, level 8: stable True, critical n None, 0 unstable", text)


def check_paraview_export(text):
    points = number(text, r"points: (\d+) \(nodes x angles")
    assert points == 21 * 64
    cells = number(text, r"cells: (\d+)")
    assert cells == 20 * 64
    counts = re.search(r"cells by state: \{0: (\d+), 1: (\d+)\}", text)
    assert counts and int(counts.group(1)) + int(counts.group(2)) == cells and int(counts.group(2)) % 64 == 0
    surface = number(text, r"volume of the file's surface: ([\d.]+)")
    expected = number(text, r"the result's volume times the polygon factor: ([\d.]+)")
    assert abs(surface - expected) <= 2e-6 * expected


CHECKS = {name.removeprefix("check_"): check for name, check in globals().items() if name.startswith("check_")}


def test_every_example_has_a_check_and_a_titled_docstring():
    assert sorted(CHECKS) == sorted(s.stem.removeprefix("plot_") for s in SCRIPTS)
    for script in SCRIPTS:
        doc = ast.get_docstring(ast.parse(script.read_text()))
        assert doc, f"{script.name} has no docstring"
        title, underline = doc.splitlines()[:2]
        assert title.strip() and set(underline) == {"="} and len(underline) >= len(title), script.name


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda s: s.stem)
def test_example_runs_and_prints_what_it_claims(runs, script):
    CHECKS[script.stem.removeprefix("plot_")](output(runs, script.stem))
    _, folder = runs[script.stem]
    assert not any(folder.iterdir()), f"{script.name} left files in its working folder"
