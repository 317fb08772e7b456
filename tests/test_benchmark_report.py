"""The benchmark report: its targets table judges the numbers, and hand-written notes survive a rewrite."""

from __future__ import annotations

import importlib.util
import pathlib

import pytest

SCRIPT = pathlib.Path(__file__).resolve().parents[1] / "scripts" / "benchmark.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("benchmark_script", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def row(n: int, step_ms: float, path_s: float) -> dict:
    return {"N": n, "build_s": 0.01, "interpreted_step_ms": 8 * step_ms, "compiled_step_ms": step_ms,
            "compiled_iterations_per_step": 3.5, "interpreted_eval_ms": 1.0, "compiled_eval_ms": 0.1,
            "solve_ms": 0.1, "c_bytes": 88000, "compile_s": 0.7, "follow_compiled_s": path_s,
            "follow_with_build_s": path_s + 0.05, "limit_points": 1}


def tables(step400: float, step1600: float, path400: float) -> dict:
    return {"gas": [row(400, step400, path400), row(1600, step1600, 4 * path400)],
            "fluid": [row(400, step400, path400), row(1600, step1600, 4 * path400)]}


def base(fd_s: float, ours_s: float) -> list[dict]:
    return [{"N": 400, "points": 20, "timings": {
        "SciPy root (hybr), NumPy residual, finite-difference Jacobian": fd_s, "ours, arclength, compiled": ours_s}}]


def test_targets_table_marks_each_target(bench):
    good = "\n".join(bench.targets_table(tables(1.5, 6.0, 0.2), base(10.0, 0.2)))
    assert good.count("| met |") == 4 and "not met" not in good
    assert "| 4.00 (gas), 4.00 (fluid) |" in good and "| 50x |" in good
    bad = "\n".join(bench.targets_table(tables(2.5, 12.5, 0.6), base(1.0, 0.2)))
    assert bad.count("| not met |") == 4
    assert "2.50 ms (gas tube)" in bad and "| 5.00 (gas), 5.00 (fluid) |" in bad


def test_rewrite_keeps_the_notes_below_the_marker(bench, tmp_path):
    report = tmp_path / "performance.md"
    report.write_text("# old tables\n\n| stale |\n\n" + bench.NOTES_MARKER + "\n\n## Notes\n\nkept words\n")
    bench.write_report(str(report), tables(1.5, 6.0, 0.2), base(10.0, 0.2), repeats=3)
    text = report.read_text()
    assert "stale" not in text and "kept words" in text
    assert text.index("Where the targets stand") < text.index(bench.NOTES_MARKER) < text.index("kept words")
    bench.write_report(str(report), tables(1.5, 6.0, 0.2), base(10.0, 0.2), repeats=3)
    assert report.read_text().count("kept words") == 1  # a second rewrite does not duplicate them


def test_a_new_report_gets_an_empty_notes_section(bench, tmp_path):
    report = tmp_path / "new.md"
    bench.write_report(str(report), tables(1.5, 6.0, 0.2), base(10.0, 0.2), repeats=1)
    assert report.read_text().rstrip().endswith(bench.NOTES_MARKER)


def test_alternating_ratio_wins_over_the_tables(bench):
    """The tables say 5.00 (not met); the median of alternating runs says 4.20 (met)."""
    text = "\n".join(bench.targets_table(tables(1.5, 7.5, 0.2), base(10.0, 0.2), {"gas": 4.2, "fluid": 4.3}))
    assert "| 4.20 (gas), 4.30 (fluid) | met |" in text and "5.00" not in text


def test_a_run_without_the_target_sizes_says_so(bench):
    small = {"gas": [row(50, 0.3, 0.05)], "fluid": [row(50, 0.3, 0.05)]}
    text = "\n".join(bench.targets_table(small, []))
    assert "did not include them" in text and "| met |" not in text and "not met" not in text


def test_the_mode_check_target_is_judged(bench):
    fast = "\n".join(bench.targets_table(tables(1.5, 6.0, 0.2), base(10.0, 0.2), modes=[{"N": 400, "compiled_check_ms": 4.0}]))
    slow = "\n".join(bench.targets_table(tables(1.5, 6.0, 0.2), base(10.0, 0.2), modes=[{"N": 400, "compiled_check_ms": 6.5}]))
    assert "for all n <= 64 <= 5 ms (compiled) | 4.00 ms | met |" in fast
    assert "for all n <= 64 <= 5 ms (compiled) | 6.50 ms | not met |" in slow


def commands(step_ms: float, modes_step_ms: float, warm_s: float, plain_ms: float) -> dict:
    path = {"cold_s": 2.5, "warm_s": warm_s, "step_ms": step_ms, "steps": 26, "iterations_per_step": 4.2}
    return {"README main job (solve, N = 101, n = 1..64)": {"cold_s": 4.0, "warm_s": warm_s},
            "path, tube N = 400": path, "path, tube N = 400, --modes 64": {**path, "step_ms": modes_step_ms},
            "plain_step_ms": plain_ms, "plain_iterations_per_step": 2.1}


def test_targets_table_judges_the_commands(bench):
    good = "\n".join(bench.targets_table(tables(1.5, 6.0, 0.2), base(10.0, 0.2), commands=commands(1.5, 3.5, 0.9, 20.0)))
    assert good.count("| met |") == 8 and "not met" not in good
    assert "| 1.50 ms, 3.50 ms |" in good and "| 13.3x |" in good
    bad = "\n".join(bench.targets_table(tables(1.5, 6.0, 0.2), base(10.0, 0.2), commands=commands(2.5, 3.5, 1.6, 20.0)))
    assert bad.count("| not met |") == 4  # the step, both processes and the speed-up


def test_the_sweep_sentence_gives_reasons_only_below_the_worker_count(bench):
    below = bench.sweep_sentence(1.234)
    assert below.startswith("The sweep on 2 workers against 1 (warm): a speed-up of 1.23.") and "interpreter" in below
    assert bench.sweep_sentence(2.0) == "The sweep on 2 workers against 1 (warm): a speed-up of 2.00."
