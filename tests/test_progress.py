"""Progress bars of the command line: shown on a terminal, hidden on a pipe, with --json and -q; cleared cleanly."""

from __future__ import annotations

import fcntl
import functools
import io
import json
import os
import re
import struct
import subprocess
import sys
import termios
import threading
import types
from unittest import mock

import pytest
from tqdm import tqdm

import wrinkle_casadi as w
import wrinkle_casadi.progress as progress
from wrinkle_casadi.cli import PROG, main
from wrinkle_casadi.model.controls import CONTROLS
from wrinkle_casadi.solvers.continuation import watching

PATH = ["path", "--nodes", "21", "--control", "pressure"]


class Terminal:
    """A pseudo-terminal of ``columns`` x 30 for standard error; ``text()`` is what was written to it."""

    def __init__(self, columns: int = 100):
        self.master, slave = os.openpty()
        if columns:
            fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 30, columns, 0, 0))
        self.stream = open(slave, "w", encoding="utf-8")
        self.chunks: list[bytes] = []
        self.reader = threading.Thread(target=self._read, daemon=True)  # a full terminal would block the writer
        self.reader.start()

    def _read(self) -> None:
        while True:
            try:
                data = os.read(self.master, 65536)
            except OSError:  # the writing side is closed
                return
            if not data:
                return
            self.chunks.append(data)

    def text(self) -> str:
        self.stream.close()
        self.reader.join(10)
        os.close(self.master)
        return b"".join(self.chunks).decode("utf-8")


def on_terminal(argv: list[str], columns: int = 100) -> tuple[int, str]:
    """``main(argv)`` with standard error a terminal, every update of a bar drawn (no 0.1 s between redraws).

    Returns the exit status and what was written to the terminal.
    """
    term = Terminal(columns)
    with mock.patch.object(sys, "stderr", term.stream), \
            mock.patch.object(progress, "tqdm", functools.partial(tqdm, mininterval=0)):
        try:
            status = main(argv)
        finally:
            text = term.text()
    return status, text


def frames(text: str, mark: str) -> list[str]:
    """The drawings of a bar (the pieces between carriage returns and newlines that contain ``mark``)."""
    return [piece for piece in re.split(r"[\r\n]", text) if mark in piece]


def percentages(drawn: list[str]) -> list[int]:
    return [int(re.search(r"(\d+)%\|", piece).group(1)) for piece in drawn]


def cleared_before(text: str, line: str) -> bool:
    """``line`` starts a clean line: after a carriage return that follows a blanked line or a newline."""
    before = text[: text.index(line)]
    return before.endswith("\n") or (before.endswith("\r") and before[:-1].rsplit("\r", 1)[-1].strip() == "")


# ---------------------------------------------------------------- when a bar is shown


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_shown_only_on_a_terminal_without_json_or_quiet():
    plain = types.SimpleNamespace()
    assert progress.shown(plain, FakeTerminal()) is True
    assert progress.shown(plain, io.StringIO()) is False
    assert progress.shown(types.SimpleNamespace(json=True), FakeTerminal()) is False
    assert progress.shown(types.SimpleNamespace(quiet=True), FakeTerminal()) is False
    closed = open(os.devnull, "w")
    closed.close()
    assert progress.shown(plain, closed) is False  # isatty() of a closed file raises


def test_a_hidden_bar_writes_nothing_and_a_shown_one_is_cleared():
    hidden, out = FakeTerminal(), FakeTerminal()
    for stream, show in ((hidden, False), (out, True)):
        with progress.bar(show, stream, total=4, desc="cases", mininterval=0) as bar:
            bar.update(3)
    assert hidden.getvalue() == ""
    text = out.getvalue()
    assert "cases:" in text and "3/4" in text
    assert text.endswith("\r") and text[:-1].rsplit("\r", 1)[-1].strip() == ""  # the line blanked at the end


def test_a_log_message_is_written_above_a_shown_bar(monkeypatch):
    import logging

    out = FakeTerminal()
    monkeypatch.setattr(sys, "stderr", out)
    handler = logging.StreamHandler(sys.stderr)  # a handler on standard error, as main's
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        with progress.bar(True, out, total=2, desc="work") as bar:
            bar.update(1)
            logging.getLogger("wrinkle_casadi.test").warning("a note")
            assert "work:" in out.getvalue().split("a note")[-1]  # the bar is drawn again below it
    finally:
        root.removeHandler(handler)
    assert "a note\n" in out.getvalue()


def test_the_fit_bar_starts_again_for_each_route():
    out = FakeTerminal()
    with progress.bar(True, out, total=20, bar_format=progress.FIT_FORMAT) as bar:
        show = progress.fit_progress(bar)
        show("sequential", 7, float("nan"))
        assert (bar.desc, bar.n, bar.postfix) == ("sequential, misfit evaluations", 7, "rms -")
        show("simultaneous", 0, 0.5)
        assert (bar.desc, bar.n) == ("simultaneous, Ipopt iterations", 0)
        show("simultaneous", 4, 0.01)
        show("simultaneous", 0, 0.3)  # the second attempt of the route
        assert (bar.n, bar.postfix) == (0, "rms 0.3")


# ---------------------------------------------------------------- the hooks of the API


def test_a_path_reports_its_start_then_each_point_and_watchers_see_every_path():
    membrane = w.Membrane(w.Case(nodes=21))
    reported, watched = [], []
    # the paths themselves are kept: the id of a path freed before the second starts could be reused
    with watching(lambda path, point, record: watched.append((path, len(path.records)))):
        branch = w.follow(membrane, "pressure", max_steps=3, progress=lambda k, record: reported.append((k, record)))
        w.follow(membrane, "pressure", max_steps=2)
    w.follow(membrane, "pressure", max_steps=2)  # no watcher outside the block
    assert [k for k, _ in reported] == [0, 1, 2, 3] and len(branch) == 4
    assert reported[0][1]["volume_ratio"] == pytest.approx(1.0) and reported[0][1]["pressure"] == pytest.approx(0.0)
    assert len(watched) == 5 and len({id(path) for path, _ in watched}) == 2
    assert [n for _, n in watched] == [2, 3, 4, 2, 3]


def test_the_api_shows_no_bar(capfd):
    w.follow(w.Membrane(w.Case(nodes=21)), "pressure", max_steps=3)
    assert capfd.readouterr().err == ""


# ---------------------------------------------------------------- the commands on a terminal


def test_the_path_bar_runs_to_the_target_and_is_cleared_before_the_summary():
    """A real process, its standard error a pseudo-terminal, standard output a pipe."""
    term = Terminal()
    env = dict(os.environ, TQDM_MININTERVAL="0")
    run = subprocess.run([sys.executable, "-m", "wrinkle_casadi.cli", *PATH, "--to", "1.0"], stdout=subprocess.PIPE,
                         stderr=term.stream, env=env, text=True, timeout=300)
    text = term.text()
    assert run.returncode == 0 and run.stdout.startswith("termination    reached target")
    drawn = frames(text, "path:")
    assert len(drawn) >= 3
    shown = percentages(drawn)
    assert shown == sorted(shown) and shown[0] == 0 and shown[-1] == 100  # the load from 0 to --to 1.0
    assert re.search(r"step \d+, p 1, V/Vpre [\d.]+\]", drawn[-1])
    assert text.endswith("\r") and text[:-1].rsplit("\r", 1)[-1].strip() == ""  # nothing left of the bar


def test_the_path_bar_counts_the_steps_to_max_steps(capsys):
    status, text = on_terminal([*PATH, "--max-steps", "4", "--max-volume-ratio", "50"])
    assert status == 0
    drawn = frames(text, "path:")
    assert percentages(drawn)[-1] == 100 and "step 4," in drawn[-1]
    assert [int(s) for s in re.findall(r"step (\d+),", " ".join(drawn))] == [0, 1, 2, 3, 4]
    assert "max steps" in capsys.readouterr().out


def test_an_interrupted_path_clears_its_bar_and_exits_130(monkeypatch, capsys):
    made = progress.path_progress

    def interrupting(*args, **kwargs):
        show = made(*args, **kwargs)

        def step(index, record):
            show(index, record)
            if index == 3:
                raise KeyboardInterrupt
        return step

    monkeypatch.setattr(progress, "path_progress", interrupting)
    status, text = on_terminal([*PATH, "--max-volume-ratio", "50"])
    assert status == 130
    message = f"{PROG}: interrupted: keeping the 4 converged points"
    assert message in text and frames(text, "path:") and cleared_before(text, message)
    assert "interrupted" in capsys.readouterr().out


def test_no_bar_with_json_or_quiet(capsys):
    status, text = on_terminal([*PATH, "--max-steps", "3", "--json"])
    assert status == 0 and json.loads(capsys.readouterr().out)["steps"] == 3
    assert text == ""
    for argv in ([*PATH, "--max-steps", "3", "-q"], ["-q", *PATH, "--max-steps", "3"]):
        status, text = on_terminal(argv)
        assert status == 0 and "\r" not in text and "%|" not in text and "path:" not in text


def test_no_bar_when_standard_error_is_a_pipe():
    run = subprocess.run([sys.executable, "-m", "wrinkle_casadi.cli", *PATH, "--max-steps", "3"], capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0 and "max steps" in run.stdout
    assert "\r" not in run.stderr and "%|" not in run.stderr and "path:" not in run.stderr


def test_a_terminal_of_unknown_size_still_shows_the_bar(capsys):
    status, text = on_terminal([*PATH, "--max-steps", "2"], columns=0)
    assert status == 0
    drawn = frames(text, "path:")
    assert drawn and all(len(piece) <= progress.WIDTH for piece in drawn)


SWEEP = """
[base]
nodes = 21
delta = 1.2
[[cases]]
id = "free-end"
end = "axial-force"
axial_force = 0.5            # not the pre-stretch force: this case fails
[[cases]]
M = 0.5
[[cases]]
M = 1.5
[run]
kind = "path"
control = "volume"
max_volume_ratio = 1.5
"""


def test_the_sweep_bar_counts_cases_and_failures(tmp_path, capsys):
    spec = tmp_path / "sweep.toml"
    spec.write_text(SWEEP)
    status, text = on_terminal(["sweep", str(spec), "--outdir", str(tmp_path / "out"), "--workers", "1"])
    assert status == 1
    drawn = frames(text, "sweep:")
    counts = [re.search(r"(\d+)/(\d+) cases", piece).groups() for piece in drawn if "/? cases" not in piece]
    assert counts[0] == ("0", "3") and counts[-1] == ("3", "3")  # after "0/?" until the sweep has read its cases
    assert "1 failed, failed: free-end" in " ".join(drawn) and "1 failed" in drawn[-1]
    assert "3: 2 computed, 0 finished earlier, 1 failed" in capsys.readouterr().out


def test_the_sweep_bar_is_hidden_with_quiet(tmp_path, capsys):
    spec = tmp_path / "sweep.toml"
    spec.write_text(SWEEP)
    status, text = on_terminal(["sweep", str(spec), "--outdir", str(tmp_path / "out"), "--workers", "1", "-q"])
    assert status == 1 and "sweep:" not in text and "%|" not in text


def fit_data(tmp_path) -> str:
    truth = w.Case(nodes=21, aspect=8, delta=1.2, thickness=w.LinearThickness(0.7))
    data = w.synthetic_data(truth, None, [1.3, 1.8, 2.4, 3.0, 3.6], noise=0.001)
    path = tmp_path / "data.csv"
    path.write_text("volume_ratio,pressure\n" + "".join(f"{v},{p}\n" for v, p in zip(data.load, data.measured)))
    return str(path)


def test_the_fit_bar_counts_misfit_evaluations_with_the_rms(tmp_path, capsys):
    data = fit_data(tmp_path)
    status, text = on_terminal(["fit", data, "--nodes", "21", "--delta", "1.2", "--M", "0.5", "--free", "M",
                                "--method", "sequential", "--max-iter", "40"])
    assert status == 0
    drawn = frames(text, "sequential, misfit evaluations:")
    counts = [int(re.search(r"(\d+)/40 ", piece).group(1)) for piece in drawn]
    assert counts == sorted(counts) and counts[0] == 1
    out = capsys.readouterr().out
    assert f"sequential, {counts[-1]} misfit evaluations" in out  # the bar's last count is the fit's
    rms = re.search(r"rms\s+(\S+)", out).group(1)
    shown = float(re.search(r"rms (\S+)]$", drawn[-1]).group(1))
    assert f"{shown:.3g}" == rms


def test_the_fit_bar_is_cleared_before_a_one_line_error(tmp_path, monkeypatch, capsys):
    import wrinkle_casadi.fitting as fitting

    def failing(*args, progress=None, **kwargs):
        progress("sequential", 1, 0.5)
        raise w.InputError("the data are bad")

    monkeypatch.setattr(fitting, "fit", failing)
    status, text = on_terminal(["fit", fit_data(tmp_path), "--nodes", "21", "--free", "M"])
    assert status == 2
    line = f"{PROG}: error: the data are bad"
    assert frames(text, "sequential") and line in text and cleared_before(text, line)


def test_the_fit_json_stays_json_without_a_bar(tmp_path, capsys):
    status, text = on_terminal(["fit", fit_data(tmp_path), "--nodes", "21", "--delta", "1.2", "--M", "0.5",
                                "--free", "M", "--json"])
    assert status == 0 and json.loads(capsys.readouterr().out)["parameters"].keys() == {"M"}
    assert text == ""


def test_the_study_bar_counts_studies_and_their_paths(tmp_path, monkeypatch, capsys):
    from wrinkle_casadi import studies

    def study(name: str, paths: int):
        def run(argv):
            membrane = w.Membrane(w.Case(nodes=21))
            for _ in range(paths):
                w.follow(membrane, "pressure", max_steps=2)
            return {"claims": {"paths": f"{paths} traced"}}
        return types.SimpleNamespace(NAME=name, QUESTION="?", main=run)

    fake = {"first": study("first", 2), "second": study("second", 1)}
    monkeypatch.setattr(studies, "NAMES", tuple(fake))
    monkeypatch.setattr(studies, "load", fake.__getitem__)
    status, text = on_terminal(["study", "all", "--outdir", str(tmp_path)])
    assert status == 0
    drawn = frames(text, " studies |")
    assert drawn[0].startswith("study: 0/2 studies") and drawn[1].startswith("first: 0/2 studies") and "second: 1/2 studies" in " ".join(drawn)
    assert "[" in drawn[-1] and drawn[-1].startswith("second: 2/2 studies")
    assert any(piece.endswith("path 2, 3 points]") for piece in drawn if piece.startswith("first:"))
    assert not any("path 2" in piece for piece in drawn if piece.startswith("second:"))
    out = capsys.readouterr().out
    assert out.splitlines() == [f"first: wrote {tmp_path / 'first'}", "  paths: 2 traced",
                                f"second: wrote {tmp_path / 'second'}", "  paths: 1 traced"]


@pytest.mark.parametrize("name", sorted(CONTROLS))
def test_the_path_postfix_names_each_control_s_value_once_beside_p_and_the_volume_ratio(name):
    control = CONTROLS[name]

    class Bar:
        n = 0.0

        def update(self, change):
            self.n += change

        def set_postfix_str(self, text, refresh=True):
            self.postfix = text

    shown = Bar()
    show = progress.path_progress(shown, label=control.label, ratio=4.0 if control.ratio else None, max_steps=10)
    show(0, {"load": 0.0, "pressure": 0.0, "volume_ratio": 1.0, "max_radius": 1.0})
    show(3, {"load": 0.25 if name == "pressure" else 6.0, "pressure": 0.25, "volume_ratio": 1.7, "max_radius": 1.2})
    names = [part.rsplit(" ", 1)[0] for part in shown.postfix.split(", ")]
    assert names == ["step", *dict.fromkeys([control.label, "p", "V/Vpre"])]
    values = dict(part.rsplit(" ", 1) for part in shown.postfix.split(", "))
    assert float(values[control.label]) == (0.25 if name == "pressure" else 1.5 if control.ratio else 6.0)
