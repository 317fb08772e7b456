"""The generated verification page (``scripts/verification_page.py``, ``docs/verification.md``).

The page is its template with the numbers that the tests record through the ``measured``
fixture. Checked here: the rendering (formats, reductions, errors), that the committed page
is its template with values in the placeholders, that every placeholder is recorded by
some test and every recorded key is on the template, and one real recording run.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TEMPLATE = ROOT / "docs" / "verification.md.in"
PAGE = ROOT / "docs" / "verification.md"
RECORDS = ROOT / "docs" / "verification.records.json"


@pytest.fixture(scope="module")
def page_module():
    spec = importlib.util.spec_from_file_location("verification_page", ROOT / "scripts" / "verification_page.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_placeholders_take_formats_and_reductions(page_module):
    template = ("a {{x}} b {{x|max:.2e}} c {{x|min:.1f}} d {{y|count}} e {{y}} f {{z:.3g}} "
                "g {{s}} h {{x|maxabs:.0e}}")
    records = {"x": [[1.5e-10, -3.25e-5]], "y": [2, 3, 12345], "z": [0.000123456], "s": ["exactly 0"]}
    page = page_module.render(template, records)
    assert page.splitlines()[0] == page_module.HEADER
    body = page.split("\n\n", 1)[1]
    assert body == ("a 1.5e-10, -3.25e-5 b 1.50e-10 c -0.0 d 3 e 2, 3, 12345 f 0.000123 "
                    "g exactly 0 h 3e-5")


def test_a_missing_or_unused_key_and_a_bad_placeholder_are_named(page_module):
    with pytest.raises(page_module.PageError, match=r"no test recorded b\b"):
        page_module.render("{{a}} {{b}}", {"a": [1.0]})
    with pytest.raises(page_module.PageError, match="does not use the recorded c"):
        page_module.render("{{a}}", {"a": [1.0], "c": [2.0]})
    with pytest.raises(page_module.PageError, match="unknown reduction 'mean'"):
        page_module.render("{{a|mean}}", {"a": [1.0]})
    with pytest.raises(page_module.PageError, match="format '.2d' cannot write"):
        page_module.render("{{a:.2d}}", {"a": [1.5]})
    with pytest.raises(page_module.PageError, match="max needs numbers"):
        page_module.render("{{a|max}}", {"a": ["text"]})
    with pytest.raises(page_module.PageError, match=r"placeholder 'a': the recorded value nan is not finite"):
        page_module.render("{{a|max}}", {"a": [[1.0, float("nan")]]})
    with pytest.raises(page_module.PageError, match="does not read is left on page line 2"):
        page_module.render("{{a}}\n{{a|Max}}", {"a": [1.0]})
    with pytest.raises(page_module.PageError, match=r"placeholder 'a': the recorded value inf is not finite"):
        page_module.render("{{a|count}}", {"a": [1.0, float("inf")]})


def test_the_committed_page_is_its_template_rendered_with_its_records(page_module):
    template = TEMPLATE.read_text(encoding="utf-8")
    page = PAGE.read_text(encoding="utf-8")
    records = json.loads(RECORDS.read_text(encoding="utf-8"))
    assert page == page_module.render(template, records)
    page_module.check_rendered(template, page, records)
    # the checks can fail: a changed word outside the placeholders is found, with its line;
    # so is a changed number, and a missing header
    changed = page.replace("Known answers", "Known results", 1)
    with pytest.raises(page_module.PageError, match="template line"):
        page_module.check_rendered(template, changed, records)
    number = records["path.pressure.limit"][0]
    assert f"{number:.10f}" in page
    with pytest.raises(page_module.PageError, match="differs from its records"):
        page_module.check_rendered(template, page.replace(f"{number:.10f}", f"{number + 1e-9:.10f}"), records)
    with pytest.raises(page_module.PageError, match="header"):
        page_module.check_page(template, page.split("\n", 2)[2])


RECORD_CALL = re.compile(r"""measured\(\s*(f?)(["'])(.+?)\2""")


def recorded_key_patterns() -> list[tuple[str, re.Pattern]]:
    """(test file, pattern) of every ``measured("key", ...)`` call in the tests."""
    out = []
    for path in sorted((ROOT / "tests").glob("test_*.py")):
        if path.name == Path(__file__).name:
            continue
        for f_string, _, key in RECORD_CALL.findall(path.read_text(encoding="utf-8")):
            pattern = re.escape(key)
            if f_string:
                pattern = re.sub(r"\\\{.*?\\\}", ".+", pattern)
            out.append((path.name, re.compile(pattern)))
    return out


def test_every_placeholder_is_recorded_by_a_test_and_every_record_is_on_the_page(page_module):
    template = TEMPLATE.read_text(encoding="utf-8")
    keys = {match.group(1) for match in page_module.placeholders(template)}
    assert len(keys) >= 100
    patterns = recorded_key_patterns()
    own = {key for key in keys if key.startswith("run.")}
    assert own == {*page_module.run_records(), "run.suite", "run.measuring"}
    unrecorded = sorted(key for key in keys - own if not any(p.fullmatch(key) for _, p in patterns))
    assert not unrecorded, f"placeholders no test records: {unrecorded}"
    unused = sorted(f"{name}: {p.pattern}" for name, p in patterns if not any(p.fullmatch(key) for key in keys))
    assert not unused, f"recorded keys that the template does not use: {unused}"


def test_a_recording_run_writes_the_numbers_of_the_tests_that_measure(tmp_path):
    records = tmp_path / "records.json"
    test = "tests/test_relaxation.py::test_smooth_switch_converges_at_second_order"
    other = "tests/test_relaxation.py::test_smooth_step_shape"
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"{test}[0.0]", other],
        cwd=ROOT, env=dict(os.environ, WRINKLE_CASADI_MEASURED=str(records)),
        capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:]
    assert "1 passed, 1 deselected" in done.stdout  # only the test that measures runs
    numbers = json.loads(records.read_text(encoding="utf-8"))
    assert set(numbers) == {"smooth_rate.errors[0]", "smooth_rate.orders[0]"}
    (orders,) = numbers["smooth_rate.orders[0]"]
    assert len(orders) == 2 and all(1.8 <= order <= 2.3 for order in orders)


def test_the_script_renders_a_records_file_and_names_what_is_wrong(page_module, tmp_path, capsys):
    template = tmp_path / "t.md.in"
    template.write_text("value {{a:.3f}}\n", encoding="utf-8")
    records = tmp_path / "r.json"
    records.write_text(json.dumps({"a": [2.0]}), encoding="utf-8")
    page = tmp_path / "page.md"
    page_module.main(["--template", str(template), "--records", str(records), "--page", str(page)])
    assert page.read_text(encoding="utf-8").endswith("\n\nvalue 2.000\n")
    assert json.loads((tmp_path / "page.records.json").read_text(encoding="utf-8")) == {"a": [2.0]}
    page_module.main(["--template", str(template), "--page", str(page), "--quick"])
    page.write_text(page.read_text(encoding="utf-8").replace("2.000", "2.001"), encoding="utf-8")
    with pytest.raises(SystemExit) as stop:
        page_module.main(["--template", str(template), "--page", str(page), "--quick"])
    assert stop.value.code == 2
    assert "page line 3 differs from its records" in capsys.readouterr().err
    records.write_text(json.dumps({"b": [2.0]}), encoding="utf-8")
    with pytest.raises(SystemExit) as stop:
        page_module.main(["--template", str(template), "--records", str(records), "--page", str(page)])
    assert stop.value.code == 2
    message = capsys.readouterr().err.strip()
    assert message == "verification_page.py: no test recorded a (placeholders of the template)"
    assert page.read_text(encoding="utf-8").endswith("value 2.001\n")  # the earlier page is left whole


@pytest.mark.parametrize("text, words", [
    ('{"a": []}', "'a' must be a non-empty list of the values recorded, got []"),
    ('{"a": 2.0}', "'a' must be a non-empty list of the values recorded, got 2.0"),
    ('[["a", 2.0]]', "must hold a JSON object of keys to lists, got a list"),
    ('{"a": [2.0', "Expecting"),
])
def test_a_records_file_of_the_wrong_shape_is_one_line_exit_2(page_module, tmp_path, capsys, text, words):
    template = tmp_path / "t.md.in"
    template.write_text("value {{a}}\n", encoding="utf-8")
    records = tmp_path / "r.json"
    records.write_text(text, encoding="utf-8")
    with pytest.raises(SystemExit) as stop:
        page_module.main(["--template", str(template), "--records", str(records), "--page", str(tmp_path / "p.md")])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("verification_page.py: ") and words in err
    assert not (tmp_path / "p.md").exists()
