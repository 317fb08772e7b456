"""The project files agree with pyproject.toml: the licence, the version, the citation."""

from __future__ import annotations

import pathlib
import re
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def test_the_license_file_is_the_declared_license():
    assert PROJECT["license"]["text"] == "BSD-3-Clause"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License") and "Neither the name of the copyright holder" in text


def test_the_citation_file_has_the_package_version_and_the_paper():
    text = (ROOT / "CITATION.cff").read_text()
    assert re.search(r"^version: (\S+)$", text, re.M).group(1) == PROJECT["version"]
    assert re.search(r"^license: (\S+)$", text, re.M).group(1) == PROJECT["license"]["text"]
    assert 'title: "Wrinkling of cylindrical membranes with non-uniform thickness"' in text


def test_the_changelog_names_the_current_version():
    assert f"## {PROJECT['version']}" in (ROOT / "CHANGELOG.md").read_text()


def test_the_readme_makes_the_data_file_its_fit_command_reads(tmp_path):
    import subprocess
    import sys

    import numpy as np

    import wrinkle_casadi as w

    code = re.search(r'^python -c "(import wrinkle_casadi as w; w\.synthetic_data\(.*\))"$',
                     (ROOT / "README.md").read_text(), re.M).group(1)
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path, check=True)
    data = w.FitData.read(str(tmp_path / "data.csv"))
    assert data.kind == "gas" and data.points == 6 and np.all(np.diff(data.load) > 0)
    assert np.all(data.measured > 0)  # pressures of an inflating tube
