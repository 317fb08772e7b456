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
