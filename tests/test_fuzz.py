"""Fuzzing case files, thickness tables, result files and the command line: clean errors or valid results."""

from __future__ import annotations

import string

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wrinkle_casadi as w
from wrinkle_casadi.cli import main
from wrinkle_casadi.config import KNOWN_KEYS

VALID = 'aspect = 4\ndelta = 1.2\nM = 0.75\nnodes = 11\nfluid_density = 0.3\nfluid_level = 2.0\n'
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                           HealthCheck.function_scoped_fixture])


def run(argv, capsys) -> tuple[int, str]:
    status = main(argv)
    captured = capsys.readouterr()
    return status, captured.err


def assert_clean(status: int, err: str) -> None:
    assert status in (0, 1, 2)
    assert "Traceback" not in err
    if status != 0:
        lines = [line for line in err.splitlines() if not line.startswith("note:")]
        assert len(lines) == 1 and lines[0].startswith("wrinkle-casadi: ")


@SETTINGS
@given(data=st.data())
def test_mutated_case_files(tmp_path, capsys, data):
    text = list(VALID)
    for _ in range(data.draw(st.integers(1, 6))):
        position = data.draw(st.integers(0, len(text)))
        action = data.draw(st.sampled_from(["insert", "delete", "replace"]))
        char = data.draw(st.sampled_from(list(string.printable + "é∞")))
        if action == "insert":
            text.insert(position, char)
        elif text and position < len(text):
            if action == "delete":
                del text[position]
            else:
                text[position] = char
    path = tmp_path / "case.toml"
    path.write_bytes("".join(text).encode("utf-8", "surrogatepass"))
    assert_clean(*run(["solve", "--case", str(path)], capsys))


values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10**6), st.booleans(),
                   st.text(max_size=5), st.lists(st.integers(), max_size=2))


@SETTINGS
@given(entries=st.dictionaries(st.sampled_from(KNOWN_KEYS + ("aspekt", "nodez", "x")), values, max_size=6))
def test_random_case_files(tmp_path, capsys, entries):
    def toml(value):
        if isinstance(value, bool):
            return "true" if value else "false"
        if isinstance(value, float):
            return {float("inf"): "inf", float("-inf"): "-inf"}.get(value, "nan" if value != value else repr(value))
        if isinstance(value, str):
            return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
        return repr(value)

    entries = {k: v for k, v in entries.items() if k != "nodes" or (isinstance(v, int) and v < 60)}
    entries.setdefault("nodes", 11)
    path = tmp_path / "case.toml"
    path.write_text("".join(f"{k} = {toml(v)}\n" for k, v in entries.items()))
    assert_clean(*run(["solve", "--case", str(path)], capsys))


flags = st.sampled_from(["--aspect", "--alpha", "--delta", "--M", "--nodes", "--smooth-width", "--axial-force",
                         "--fluid-density", "--pressure", "--volume-ratio", "--fluid-level", "--fluid-volume-ratio",
                         "--energy", "--switch", "--end", "--prestretch", "--solver", "--bogus", "--out", "--plot",
                         "--max-volume-ratio", "--modes"])
tokens = st.one_of(st.sampled_from(["0", "-1", "1e400", "nan", "inf", "1.2", "0.5", "abc", "", "21", "exact",
                                    "relaxed", "axial-force", "ipopt", "1000000000000000000", "1e15", "x.xyz",
                                    "r.txt", ".", "21.0", "x" * 2000]), st.floats(-5, 5).map(repr))


@SETTINGS
@given(pairs=st.lists(st.tuples(flags, tokens), max_size=5), command=st.sampled_from(["solve", "path", "codegen"]))
def test_random_command_lines(tmp_path, capsys, monkeypatch, pairs, command):
    monkeypatch.chdir(tmp_path)  # an --out or --plot drawn here is written there
    argv = [command, "--nodes", "11"]
    for flag, token in pairs:
        argv += [flag, token]
    if command == "codegen":
        argv += ["--out", str(tmp_path / "cg")]
    if command == "path":
        argv += ["--max-steps", "3"]
    assert_clean(*run(argv, capsys))


@SETTINGS
@given(rows=st.lists(st.text(alphabet="0123456789.,;-e# \tZLh\ufeff\xff", max_size=20), max_size=8),
       bom=st.booleans(), latin=st.booleans())
def test_random_thickness_tables(tmp_path, capsys, rows, bom, latin):
    """Any table text, with or without a byte-order mark or a byte that is not UTF-8: a case or one line."""
    text = "\n".join(rows)
    data = text.encode("latin-1", errors="replace") if latin else text.encode("utf-8")
    path = tmp_path / "h.csv"
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + data)
    assert_clean(*run(["solve", "--thickness-file", str(path), "--nodes", "11", "--pressure", "0.1", "--modes", "1"],
                      capsys))


@pytest.fixture(scope="module")
def saved_result(tmp_path_factory):
    path = tmp_path_factory.mktemp("saved") / "r.npz"
    w.solve(w.Case(nodes=11), w.Load("pressure", 0.1), modes=0).save(str(path))
    return path.read_bytes()


@SETTINGS
@given(cut=st.integers(0, 20000), flips=st.lists(st.tuples(st.integers(0, 20000), st.integers(1, 255)), max_size=4))
def test_random_damage_to_a_result_file(tmp_path, saved_result, cut, flips):
    """A truncated or corrupted result file loads or is a ResultFileError, never another exception."""
    import warnings

    data = bytearray(saved_result[: max(cut, 0)] if cut < len(saved_result) else saved_result)
    for at, mask in flips:
        if data:
            data[at % len(data)] ^= mask
    path = tmp_path / "bad.npz"
    path.write_bytes(bytes(data))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            w.Result.load(str(path))
        except w.ResultFileError:
            pass
