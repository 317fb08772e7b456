"""Parameter sweeps: parallel runs agree with serial ones, resume, Dask, failures, bad spec files."""

from __future__ import annotations

import json
import math
import re
import multiprocessing
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wrinkle_casadi as w
from wrinkle_casadi.cli import main
from wrinkle_casadi.results.branch import Branch
from wrinkle_casadi.sweep import (
    case_id,
    load_spec,
    locate,
    parse_spec,
    read_summary,
    run_sweep,
)

# 2 x 2 grid of short fluid-filling paths on 21 nodes (about 0.1 s a case)
FLUID = """
[base]
aspect = 8
nodes = 21
fluid_density = 0.2
[grid]
delta = [1.2, 1.5]
M = [0.5, 1.0]
[run]
kind = "path"
control = "fluid-level"
max_volume_ratio = 2.0
max_steps = 60
at_volume_ratio = [1.25, 1.5]
at_fluid_level = [4.0]
"""
# 2 x 2 grid of solves, one key of text
SOLVE_GRID = """
[base]
aspect = 6
nodes = 21
delta = 1.2
[grid]
pressure = [0.2, 0.4]
solver = ["newton", "ipopt"]
[run]
kind = "solve"
"""
IDS = ["delta=1.2_M=0.5", "delta=1.2_M=1.0", "delta=1.5_M=0.5", "delta=1.5_M=1.0"]


def write(folder, text, name="sweep.toml"):
    path = folder / name
    path.write_text(text)
    return str(path)


def assert_same_summary(a_path, b_path, rel=1e-12):
    a, b = read_summary(a_path), read_summary(b_path)
    assert len(a) == len(b) and [r["case"] for r in a] == [r["case"] for r in b]
    assert list(a[0]) == list(b[0])
    for ra, rb in zip(a, b):
        for key in ra:
            x, y = ra[key], rb[key]
            try:
                fx, fy = float(x), float(y)
            except ValueError:
                assert x == y, (ra["case"], key, x, y)
                continue
            assert abs(fx - fy) <= rel * max(1.0, abs(fx)), (ra["case"], key, x, y)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The fluid sweep run through the CLI with --workers 1 (in this process)."""
    folder = tmp_path_factory.mktemp("serial")
    spec = write(folder, FLUID)
    assert main(["sweep", spec, "--outdir", str(folder / "out"), "--workers", "1"]) == 0
    return spec, folder / "out"


def test_serial_sweep_writes_a_file_and_a_row_per_case(serial):
    spec, out = serial
    rows = read_summary(str(out / "summary.csv"))
    assert [r["case"] for r in rows] == IDS
    assert [(r["delta"], r["M"]) for r in rows] == [("1.2", "0.5"), ("1.2", "1.0"), ("1.5", "0.5"), ("1.5", "1.0")]
    for row in rows:
        branch = Branch.load(str(out / "cases" / f"{row['case']}.npz"))
        assert row["termination"] == branch.termination == "bound"
        assert float(row["end_volume_ratio"]) == branch.volume_ratio[-1] == pytest.approx(2.0, rel=1e-9)  # at the bound
        assert int(row["steps"]) == len(branch) - 1
        assert branch.case["delta"] == float(row["delta"]) and branch.case["thickness"]["M"] == float(row["M"])
    # the thinner top (M = 0.5) wrinkles in a hoop band at the top, the uniform tube does not
    thin, uniform = rows[0], rows[1]
    assert thin["bands@volume_ratio=1.5"].startswith("hoop:") and float(thin["band_end@volume_ratio=1.5"]) == 1.0
    assert uniform["bands@volume_ratio=1.5"] == "" and float(uniform["band_extent@volume_ratio=1.5"]) == 0.0


def test_named_loads_are_interpolated_between_the_bracketing_points(serial):
    _, out = serial
    row = read_summary(str(out / "summary.csv"))[0]
    branch = Branch.load(str(out / "cases" / f"{row['case']}.npz"))
    k, t = locate(branch.volume_ratio, 1.5)
    assert branch.volume_ratio[k] < 1.5 < branch.volume_ratio[k + 1]
    level = branch.fluid_level[k] + t * (branch.fluid_level[k + 1] - branch.fluid_level[k])
    assert float(row["fluid_level@volume_ratio=1.5"]) == pytest.approx(level, rel=1e-14)
    starts = [branch.wrinkled[j][0]["start"] for j in (k, k + 1)]
    assert min(starts) <= float(row["band_start@volume_ratio=1.5"]) <= max(starts)
    extent = float(row["band_end@volume_ratio=1.5"]) - float(row["band_start@volume_ratio=1.5"])
    assert float(row["band_extent@volume_ratio=1.5"]) == pytest.approx(extent, rel=1e-14)
    # the band shrinks towards the top as the membrane fills
    assert float(row["band_extent@volume_ratio=1.5"]) < float(row["band_extent@volume_ratio=1.25"])
    assert float(row["volume_ratio@fluid_level=4.0"]) < 1.5


def test_two_workers_give_the_serial_summary(serial, tmp_path):
    spec, out = serial
    report = run_sweep(spec, tmp_path / "par", workers=2)
    assert report.workers == 2 and sorted(report.computed) == IDS and not report.failed
    assert os.getpid() not in report.processes.values()  # computed by the workers (usually both of them)
    assert_same_summary(str(out / "summary.csv"), report.summary)
    assert multiprocessing.active_children() == []


@pytest.mark.parametrize("damage", ["empty", "truncated", "flipped"])
def test_a_damaged_case_file_is_recomputed(serial, tmp_path, damage):
    """Truncated or corrupted finished files (BadZipFile, EOFError, a bad CRC) are computed again."""
    spec, out = serial
    copy = tmp_path / "damaged"
    shutil.copytree(out, copy)
    target = copy / "cases" / f"{IDS[1]}.npz"
    data = target.read_bytes()
    if damage == "empty":
        data = b""
    elif damage == "truncated":
        data = data[: len(data) // 2]
    else:
        data = bytearray(data)
        data[len(data) // 3] ^= 0xFF
    target.write_bytes(bytes(data))
    report = run_sweep(spec, copy, workers=1)
    assert report.computed == [IDS[1]] and not report.failed
    assert_same_summary(str(out / "summary.csv"), report.summary, rel=0)


def test_resume_recomputes_only_the_missing_case(serial, tmp_path):
    spec, out = serial
    copy = tmp_path / "resume"
    shutil.copytree(out, copy)
    os.remove(copy / "cases" / f"{IDS[2]}.npz")
    (copy / "cases" / f"{IDS[3]}.npz").write_bytes(b"not a zip file")  # half-written or damaged: recomputed too
    before = {i: os.stat(copy / "cases" / f"{i}.npz").st_mtime_ns for i in IDS[:2]}
    report = run_sweep(spec, copy, workers=1)
    assert sorted(report.computed) == IDS[2:] and report.skipped == IDS[:2]
    assert set(report.processes.values()) == {os.getpid()}  # --workers 1: in this process
    assert {i: os.stat(copy / "cases" / f"{i}.npz").st_mtime_ns for i in IDS[:2]} == before
    assert_same_summary(str(out / "summary.csv"), report.summary, rel=0)
    again = run_sweep(spec, copy, workers=2)
    assert again.computed == [] and again.skipped == IDS
    assert_same_summary(str(out / "summary.csv"), again.summary, rel=0)


def test_changed_cases_are_recomputed_and_changed_run_settings_refused(serial, tmp_path):
    spec, out = serial
    copy = tmp_path / "changed"
    shutil.copytree(out, copy)
    # a new value in the grid: only the new cases are computed
    grown = write(tmp_path, FLUID.replace("M = [0.5, 1.0]", "M = [0.5, 1.0, 0.75]"))
    report = run_sweep(grown, copy, workers=1)
    assert sorted(report.computed) == ["delta=1.2_M=0.75", "delta=1.5_M=0.75"] and len(report.skipped) == 4
    # the same ids but another [base]: the stored files hold other cases
    stiffer = write(tmp_path, FLUID.replace("aspect = 8", "aspect = 8\nalpha = 0.2"))
    report = run_sweep(stiffer, copy, workers=1)
    assert sorted(report.computed) == IDS and report.skipped == []
    # other path settings would mix two kinds of result in one folder
    longer = write(tmp_path, FLUID.replace("max_steps = 60", "max_steps = 80"))
    with pytest.raises(w.InputError, match=r"other \[run\] settings \(max_steps 60 -> 80\)"):
        run_sweep(longer, copy, workers=1)
    # the named loads only change the summary: no recomputation
    named = write(tmp_path, FLUID.replace("aspect = 8", "aspect = 8\nalpha = 0.2").replace(
        "at_fluid_level = [4.0]", "at_fluid_level = [4.0, 5.0]"))
    report = run_sweep(named, copy, workers=1)
    assert report.computed == [] and "band_start@fluid_level=5.0" in report.columns
    # a setting missing from sweep.json is one it had at its default: the folder is taken as it is
    state = json.loads((copy / "sweep.json").read_text())
    assert state["run"].pop("max_volume_step") is None
    (copy / "sweep.json").write_text(json.dumps(state))
    assert run_sweep(named, copy, workers=1).computed == []
    closer = write(tmp_path, FLUID.replace("max_steps = 60", "max_steps = 60\nmax_volume_step = 0.05"))
    with pytest.raises(w.InputError, match=r"other \[run\] settings \(max_volume_step None -> 0.05\)"):
        run_sweep(closer, copy, workers=1)


def test_a_sweep_caps_the_volume_step_of_its_paths(tmp_path):
    spec = write(tmp_path, FLUID.replace("M = [0.5, 1.0]", "M = [0.5]").replace("delta = [1.2, 1.5]", "delta = [1.2]")
                 .replace("max_steps = 60", "max_steps = 200\nmax_volume_step = 0.02"))
    report = run_sweep(spec, tmp_path / "out", workers=1)
    branch = Branch.load(str(tmp_path / "out" / "cases" / f"{report.computed[0]}.npz"))
    membrane = w.Membrane(w.Case(aspect=8, nodes=21, fluid_density=0.2, delta=1.2, thickness=w.LinearThickness(0.5)))
    capped = w.follow(membrane, "fluid-level", max_volume_ratio=2.0, max_steps=200, max_volume_step=0.02)
    free = w.follow(membrane, "fluid-level", max_volume_ratio=2.0, max_steps=200)
    assert branch.termination == "bound" and len(branch) == len(capped)  # the sweep's kernels are compiled
    assert np.allclose(branch.arrays["volume_ratio"], capped.arrays["volume_ratio"], rtol=1e-9, atol=0)
    assert np.diff(capped.arrays["volume_ratio"]).max() < 0.5 * np.diff(free.arrays["volume_ratio"]).max()


def test_interrupted_serial_sweep_keeps_finished_cases_and_resumes(tmp_path):
    spec = write(tmp_path, FLUID)
    seen = []

    def progress(done, total, failed, case, status):
        if case is not None:
            seen.append(case)
            raise KeyboardInterrupt  # Ctrl-C right after the first case is saved

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path / "out", workers=1, progress=progress)
    assert os.listdir(tmp_path / "out" / "cases") == [f"{seen[0]}.npz"]
    rows = read_summary(str(tmp_path / "out" / "summary.csv"))
    assert [r["termination"] for r in rows] == ["bound", "not run", "not run", "not run"]
    assert not os.path.exists(tmp_path / "out" / ".sweep.lock")
    report = run_sweep(spec, tmp_path / "out", workers=1)
    assert report.skipped == [seen[0]] and len(report.computed) == 3


def test_interrupted_pool_stops_its_workers(tmp_path):
    spec = write(tmp_path, FLUID)
    calls = []

    def progress(done, total, failed, case, status):
        if case is not None:
            calls.append(case)
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, tmp_path / "out", workers=2, progress=progress)
    assert multiprocessing.active_children() == []
    names = os.listdir(tmp_path / "out" / "cases")
    assert f"{calls[0]}.npz" in names and all(n.endswith(".npz") for n in names)
    for name in names:  # whatever is there is complete
        Branch.load(str(tmp_path / "out" / "cases" / name))
    report = run_sweep(spec, tmp_path / "out", workers=1)
    assert sorted(report.computed + report.skipped) == IDS and calls[0] in report.skipped


def test_ctrl_c_on_the_command_line_exits_130(tmp_path):
    """A real SIGINT to the process group (as a terminal sends it) during a pool run."""
    spec = write(tmp_path, FLUID.replace("nodes = 21", "nodes = 41").replace("M = [0.5, 1.0]",
                                                                            "M = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]")
                 .replace("max_volume_ratio = 2.0", "max_volume_ratio = 3.0").replace("max_steps = 60", ""))
    out = tmp_path / "out"
    process = subprocess.Popen([sys.executable, "-m", "wrinkle_casadi.cli", "sweep", spec, "--outdir", str(out),
                                "--workers", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True,  # SIGINT at its default, even under a shell that ignores it
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and process.poll() is None:
        if (out / "cases").is_dir() and any(n.endswith(".npz") for n in os.listdir(out / "cases")):
            break
        time.sleep(0.05)
    if process.poll() is not None:
        pytest.skip("the sweep finished before it could be interrupted")
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=60)
    if process.returncode == 0:
        pytest.skip("the sweep finished before the signal arrived")
    assert process.returncode == 130
    assert err.strip().splitlines()[-1].startswith("wrinkle-casadi: interrupted; finished cases are saved")
    names = [n for n in os.listdir(out / "cases")]
    assert names and all(n.endswith(".npz") for n in names)
    for name in names:
        Branch.load(str(out / "cases" / name))
    rows = read_summary(str(out / "summary.csv"))
    assert "not run" in {r["termination"] for r in rows}


def test_dask_local_cluster_gives_the_serial_summary(serial, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    spec, out = serial
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        report = run_sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address)
        assert report.workers == "dask" and sorted(report.computed) == IDS and not report.failed
        assert os.getpid() not in report.processes.values()
        assert_same_summary(str(out / "summary.csv"), report.summary)
        assert main(["sweep", spec, "--outdir", str(tmp_path / "dask"), "--scheduler",
                     cluster.scheduler_address]) == 0  # everything finished: nothing sent


def test_without_dask_the_scheduler_is_a_one_line_error(serial, tmp_path, monkeypatch, capsys):
    spec, _ = serial
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    with pytest.raises(w.InputError, match=r"needs dask.distributed, which is not installed"):
        run_sweep(spec, tmp_path / "x", scheduler="tcp://127.0.0.1:1")
    assert not (tmp_path / "x").exists()
    assert main(["sweep", spec, "--outdir", str(tmp_path / "y"), "--scheduler", "tcp://127.0.0.1:1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'wrinkle_casadi[dask]'" in err


@pytest.mark.parametrize("address, words", [("notanaddress", "must be a Dask scheduler address like tcp://host:8786"),
                                            ("localhost:notaport", "must be a Dask scheduler address"),
                                            ("tcp://127.0.0.1:1", "cannot connect to the Dask scheduler")])
def test_a_bad_scheduler_address_is_one_line_at_once(serial, tmp_path, capsys, address, words):
    pytest.importorskip("dask.distributed")
    spec, _ = serial
    assert main(["sweep", spec, "--outdir", str(tmp_path / "z"), "--scheduler", address]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]
    from wrinkle_casadi.sweep.executors import check_address

    with pytest.raises(w.InputError, match=re.escape(words)):
        check_address(address)  # before any Dask client is made (a failed one holds the process 30 s at exit)


def test_a_failing_case_is_a_row_and_the_others_run(tmp_path, capsys):
    spec = write(tmp_path, """
[base]
nodes = 21
delta = 1.2
[[cases]]
id = "free-end"
end = "axial-force"
axial_force = 0.5            # not the pre-stretch force: no path starts at the pre-stretched state
[[cases]]
M = 0.5
[run]
kind = "path"
control = "volume"
max_volume_ratio = 1.5
""")
    assert main(["sweep", spec, "--outdir", str(tmp_path / "out"), "--workers", "2"]) == 1
    out = capsys.readouterr().out
    assert "2: 1 computed, 0 finished earlier, 1 failed" in out and "failed         free-end: " in out
    rows = read_summary(str(tmp_path / "out" / "summary.csv"))
    assert [r["case"] for r in rows] == ["free-end", "M=0.5"]
    assert rows[0]["termination"].startswith("failed: ") and "pre-stretch force" in rows[0]["termination"]
    assert rows[0]["end"] == "axial-force" and rows[1]["end"] == "" and rows[1]["M"] == "0.5"
    assert rows[1]["termination"] == "bound"
    assert os.listdir(tmp_path / "out" / "cases") == ["M=0.5.npz"]
    report = run_sweep(spec, tmp_path / "out", workers=1)  # failed cases are tried again
    assert report.computed == [] and list(report.failed) == ["free-end"] and report.skipped == ["M=0.5"]


def test_solve_sweep_matches_single_solves(tmp_path):
    spec = write(tmp_path, SOLVE_GRID)
    report = run_sweep(spec, tmp_path / "out", workers=1)
    rows = {r["case"]: r for r in read_summary(report.summary)}
    assert list(rows) == ["pressure=0.2_solver=newton", "pressure=0.2_solver=ipopt", "pressure=0.4_solver=newton",
                          "pressure=0.4_solver=ipopt"]
    for pressure in (0.2, 0.4):
        result = w.solve(w.Case(aspect=6, nodes=21, delta=1.2), w.Load("pressure", pressure))
        newton, ipopt = rows[f"pressure={pressure}_solver=newton"], rows[f"pressure={pressure}_solver=ipopt"]
        assert newton["termination"] == ipopt["termination"] == "converged"
        assert float(newton["volume_ratio"]) == pytest.approx(result.volume_ratio, rel=1e-12)
        assert float(ipopt["volume_ratio"]) == pytest.approx(result.volume_ratio, rel=1e-8)
        assert int(newton["negative_eigenvalues"]) == result.stability["negative_eigenvalues"]
        loaded = w.Result.load(str(tmp_path / "out" / "cases" / f"pressure={pressure}_solver=ipopt.npz"))
        assert loaded.solver == "ipopt" and loaded.pressure == pressure


def test_limit_point_columns(tmp_path):
    spec = write(tmp_path, """
[base]
aspect = 20
nodes = 21
delta = 1.2
[grid]
M = [0.5, 1.0]
[run]
kind = "path"
control = "pressure"
max_volume_ratio = 3.5
at_pressure = [0.5]
""")
    report = run_sweep(spec, tmp_path / "out", workers=1)
    for row in read_summary(report.summary):
        branch = Branch.load(str(tmp_path / "out" / "cases" / f"{row['case']}.npz"))
        [limit] = branch.limit_points
        assert limit["kind"] == "maximum" and int(row["limit_points"]) == 1
        assert float(row["limit_pressure"]) == limit["pressure"] and float(row["limit_volume_ratio"]) == \
            limit["volume_ratio"]
        assert "limit_fluid_level" not in row and "fluid_level@pressure=0.5" not in row
        assert 1.0 < float(row["volume_ratio@pressure=0.5"]) < float(row["limit_volume_ratio"])


def test_case_ids_are_stable_and_safe():
    assert case_id({"delta": 1.2, "M": 0.5}) == "delta=1.2_M=0.5"
    assert case_id({"nodes": 41, "energy": "standard", "compiled": True}) == "nodes=41_energy=standard_compiled=true"
    assert case_id({"thickness_file": "data/h 1.csv"}) == "thickness_file=data-h-1.csv"
    assert case_id({"delta": 1e-20}) == "delta=1e-20"
    long = case_id({f"key{i}": 1.0 + i for i in range(40)})
    assert len(long) == 120 and long == case_id({f"key{i}": 1.0 + i for i in range(40)})
    assert long != case_id({f"key{i}": 1.0 + i for i in range(41)})


def test_locate_takes_the_first_crossing():
    assert locate(np.array([0.0, 2.0, 1.0, 3.0]), 1.5) == (0, 0.75)
    assert locate(np.array([0.0, 1.0]), 1.0) == (1, 0.0)
    assert locate(np.array([np.nan, np.nan]), 1.0) is None


@pytest.mark.parametrize("control", list(w.CONTROLS))
def test_a_sweep_takes_every_control_a_path_takes(tmp_path, control):
    spec = write(tmp_path, '[base]\nfluid_density = 0.2\n[grid]\ndelta = [1.2]\n'
                 f'[run]\nkind = "path"\ncontrol = "{control}"\n')
    assert load_spec(spec).run["control"] == control


def test_an_unknown_sweep_control_lists_the_path_controls(tmp_path):
    spec = write(tmp_path, '[grid]\ndelta = [1.2]\n[run]\nkind = "path"\ncontrol = "height"\n')
    with pytest.raises(w.InputError, match=re.escape(f"must be one of {', '.join(w.CONTROLS)}, got 'height'")):
        load_spec(spec)


def test_thickness_file_is_relative_to_the_sweep_file(tmp_path, monkeypatch):
    (tmp_path / "h.csv").write_text("Z/L, h\n0, 1.0\n1.0, 3.0\n")
    spec = write(tmp_path, '[base]\nthickness_file = "h.csv"\n[grid]\ndelta = [1.2]\n[run]\nkind = "path"\n')
    monkeypatch.chdir("/")
    sweep = load_spec(spec)
    assert sweep.cases[0].options["thickness_file"] == str(tmp_path / "h.csv")
    assert sweep.notes == ("case delta=1.2: thickness table rescaled by 0.5 to mean 1",)


def test_one_sweep_at_a_time_in_a_folder(serial, tmp_path):
    spec, out = serial
    copy = tmp_path / "locked"
    shutil.copytree(out, copy)
    (copy / ".sweep.lock").write_text(str(os.getppid()))  # a live process
    with pytest.raises(w.InputError, match=r"another sweep \(process \d+\) is running"):
        run_sweep(spec, copy, workers=1)
    (copy / ".sweep.lock").write_text("999999999")  # a stale lock is taken over
    assert run_sweep(spec, copy, workers=1).skipped == IDS
    (copy / ".sweep.lock").write_text("")  # a lock just created, its id not written yet: a sweep starting up
    with pytest.raises(w.InputError, match="another sweep is starting"):
        run_sweep(spec, copy, workers=1)
    old = time.time() - 60
    os.utime(copy / ".sweep.lock", (old, old))  # an empty lock a minute old is stale
    assert run_sweep(spec, copy, workers=1).skipped == IDS


def _take_lock(folder: str, start, results) -> None:
    from wrinkle_casadi.sweep.lock import _Lock

    start.wait()
    try:
        with _Lock(folder):
            results.put("held")
            time.sleep(0.3)  # the other process tries while this one holds the lock
    except w.InputError:
        results.put("refused")


def test_two_sweeps_starting_together_take_the_lock_once(tmp_path):
    context = multiprocessing.get_context("fork")
    for trial in range(6):
        folder = tmp_path / f"trial{trial}"
        folder.mkdir()
        start, results = context.Barrier(2), context.Queue()
        workers = [context.Process(target=_take_lock, args=(str(folder), start, results)) for _ in range(2)]
        for process in workers:
            process.start()
        for process in workers:
            process.join(30)
        assert sorted(results.get(timeout=5) for _ in workers) == ["held", "refused"]
        assert not (folder / ".sweep.lock").exists() and not list(folder.iterdir())


def test_reading_a_sweep_file_needs_no_casadi(serial):
    spec, _ = serial
    code = ("import sys; from wrinkle_casadi.sweep import load_spec; load_spec(sys.argv[1]); "
            "assert 'casadi' not in sys.modules, 'casadi imported'")
    subprocess.run([sys.executable, "-c", code, spec], check=True)


OK_RUN = '[run]\nkind = "path"\n'
BAD = [
    ('[base]\naspekt = 8\n[grid]\ndelta = [1.2]\n' + OK_RUN, "unknown key 'aspekt' in [base] of",
     "did you mean 'aspect'?"),
    ('[bsae]\naspect = 8\n[grid]\ndelta = [1.2]\n' + OK_RUN, "unknown section 'bsae'", "did you mean 'base'?"),
    ('aspect = 8\n[grid]\ndelta = [1.2]\n' + OK_RUN, "unknown section 'aspect'", "(case keys go in [base])"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "path"\nmax_step = 10\n', "unknown key 'max_step' in [run]",
     "did you mean 'max_steps'?"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "path"\nsolver = "ipopt"\n', "'solver' in [run]", "for solve sweeps"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "path"\ndelta = 1.5\n', "'delta' in [run]", "put it in [base]"),
    ('[grid]\n' + OK_RUN, "[grid] of", "is empty"),
    ('[grid]\ndelta = []\n' + OK_RUN, "[grid] key 'delta'", "is an empty list"),
    ('[grid]\ndelta = 1.2\n' + OK_RUN, "must be a list of values, got 1.2", "put single values in [base]"),
    ('[grid]\ndelta = [1.2, 1.2]\n' + OK_RUN, "[grid] key 'delta'", "repeated values"),
    ('[grid]\ndelta = [1, 1.0]\n' + OK_RUN, "[grid] key 'delta'", "repeated values: [1, 1.0]"),
    ('[[cases]]\ndelta = 1\n[[cases]]\ndelta = 1.0\n' + OK_RUN, "case 2 ('delta=1.0') is case 1 again",
     "under another id"),
    ('[[cases]]\nid = "x"\nM = 0.5\n[[cases]]\nid = "y"\nM = 0.5\n' + OK_RUN, "case 2 ('y') is case 1 again",
     "the same values"),
    ('[grid]\ndelta = [[1.2]]\n' + OK_RUN, "[grid] key 'delta'", "must list single values"),
    ('[grid]\ndelta = ["x"]\n' + OK_RUN, "case delta=x:", "delta must be a number, got 'x'"),
    ('[grid]\ndelta = [0.5]\n' + OK_RUN, "case delta=0.5:", "delta (axial pre-stretch) must be >= 1, got 0.5"),
    ('[base]\nnodes = 2.5\n[grid]\ndelta = [1.2]\n' + OK_RUN, "case delta=1.2:", "nodes must be an integer from 5 to 100001"),
    ('[base]\ndelta = [1.2, 1.5]\n[grid]\nM = [0.5]\n' + OK_RUN, "must be a single value", "sweep it in [grid]"),
    ('[grid]\ndelta = [1.2]\n', "has no [run] table", 'kind = "path" or "solve"'),
    ('[grid]\ndelta = [1.2]\n[run]\ncontrol = "volume"\n', "needs kind", '"path" or "solve"'),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "paths"\n', "kind in [run]", "got 'paths'"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "path"\ncontrol = "level"\n', "control in [run]", "got 'level'"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "path"\nmax_steps = 0\n', "max_steps in [run]", "integer >= 1, got 0"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "path"\nmax_volume_ratio = "big"\n', "max_volume_ratio", "a number"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "path"\nat_volume_ratio = ["a"]\n', "at_volume_ratio", "finite numbers"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "path"\nat_fluid_volume_ratio = [0.5]\n', "at_fluid_volume_ratio",
     'needs control = "fluid-volume"'),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "path"\ncontrol = "fluid-level"\n', "case delta=1.2:",
     "a fluid-level path needs a positive fluid_density"),
    ('[grid]\ndelta = [1.2]\n[[cases]]\nM = 0.5\n' + OK_RUN, "give [grid] or [[cases]]", "not both"),
    ('[base]\ndelta = 1.2\n' + OK_RUN, "names no cases", "[[cases]]"),
    ('[[cases]]\nM = 0.5\n[[cases]]\nM = 0.5\n' + OK_RUN, "cases 1 and 2 have the same id", "'M=0.5'"),
    ('[[cases]]\nid = "a/b"\nM = 0.5\n' + OK_RUN, "id in [[cases]] number 1", "got 'a/b'"),
    ('[[cases]]\nMM = 0.5\n' + OK_RUN, "unknown key 'MM' in [[cases]] number 1", "did you mean 'M'?"),
    ('[grid]\npressure = [0.2]\n' + OK_RUN, "a path sweep takes [run] control", "not a load (pressure)"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "solve"\n', "case delta=1.2:", "no load given"),
    ('[grid]\ndelta = [1.2]\n[run]\nkind = "solve"\nmax_steps = 5\n', "'max_steps' in [run]", "for path sweeps"),
    ('[grid]\npressure = [0.2]\nsolver = ["newton", "simplex"]\n[run]\nkind = "solve"\n', "case pressure=0.2_solver="
     "simplex:", "solver must be one of newton, ipopt"),
    ('[grid]\ndelta = [1.2\n', "is not valid TOML", ""),
    ('[grid]\n' + "".join(f"k{i} = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n".replace(f"k{i}", key) for i, key in
                          enumerate(["aspect", "alpha", "delta", "M", "nodes", "smooth_width"])) + OK_RUN,
     "has 1000000 cases, more than 100000", "split the sweep"),
]


@pytest.mark.parametrize("text, message, hint", BAD, ids=[f"bad{i}" for i in range(len(BAD))])
def test_bad_spec_files_are_one_line_errors(text, message, hint, tmp_path, capsys):
    spec = write(tmp_path, text)
    with pytest.raises(w.InputError) as info:
        load_spec(spec)
    assert message in str(info.value) and hint in str(info.value)
    assert "\n" not in str(info.value)
    assert main(["sweep", spec, "--outdir", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("wrinkle-casadi: error: ") and message in err
    assert not (tmp_path / "out").exists()  # nothing is created before the spec is valid


KEYS = ["aspect", "delta", "M", "nodes", "fluid_density", "pressure", "solver", "energy", "end", "radius_mm",
        "kind", "control", "max_steps", "at_volume_ratio", "to", "id", "bogus", "fluid-level"]
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-3, 300), st.floats(allow_nan=True),
                   st.sampled_from(["path", "solve", "pressure", "fluid-level", "ipopt", "relaxed", "x", ""]))
TABLES = st.dictionaries(st.sampled_from(KEYS), st.one_of(VALUES, st.lists(VALUES, max_size=3)), max_size=4)
SPECS = st.dictionaries(st.sampled_from(["base", "grid", "cases", "run", "extra"]),
                        st.one_of(TABLES, st.lists(TABLES, max_size=2), VALUES), max_size=4)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=SPECS)
def test_any_table_is_a_sweep_or_an_input_error(data):
    data = {k: ({kk: vv for kk, vv in v.items() if vv is not None} if isinstance(v, dict) else v)
            for k, v in data.items() if v is not None}  # TOML has no null
    try:
        sweep = parse_spec(data)
    except w.InputError as exc:
        assert "\n" not in str(exc) and str(exc)
        return
    assert sweep.cases and len({c.id for c in sweep.cases}) == len(sweep.cases)


def test_bad_command_lines(serial, tmp_path, capsys):
    spec, _ = serial
    for argv, message in [
        (["sweep", str(tmp_path / "missing.toml"), "--outdir", str(tmp_path)], "does not exist"),
        (["sweep", spec], "the following arguments are required: --outdir"),
        (["sweep", spec, "--outdir", str(tmp_path), "--workers", "0"], "workers must be an integer >= 1"),
        (["sweep", spec, "--outdir", str(tmp_path), "--workers", "2", "--scheduler", "tcp://x:1"],
         "give --workers (local processes) or --scheduler (Dask), not both"),
        (["sweep", spec, "--outdir", "/proc/sweep"], "--outdir '/proc/sweep' cannot be created"),
    ]:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, (argv, err)


def test_api_takes_a_dictionary(tmp_path):
    with pytest.raises(w.InputError, match=r"sweep <dict>: give \[grid\] or \[\[cases\]\], not both"):
        parse_spec({"grid": {"delta": [1.2]}, "cases": [{"M": 0.5}], "run": {"kind": "path"}})
    with pytest.raises(w.InputError, match="workers must be an integer >= 1"):
        run_sweep({"grid": {"delta": [1.2]}, "run": {"kind": "path"}}, tmp_path, workers=0)
    report = run_sweep({"base": {"nodes": 21, "aspect": 4}, "grid": {"delta": [1.2]},
                        "run": {"kind": "path", "to": 0.5}}, tmp_path / "out")
    assert report.rows[0]["termination"] == "reached target" and report.rows[0]["end_pressure"] == 0.5
    assert not math.isnan(report.rows[0]["end_volume_ratio"])


def _children(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (Linux /proc)."""
    found = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as handle:
                    fields = handle.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.add(int(entry))
    return found


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


SLOW_SWEEP = """
[base]
nodes = 801
aspect = 20
delta = 1.2
[grid]
alpha = [0.1, 0.12, 0.14, 0.16]
[run]
kind = "path"
control = "volume"
to = 40.0
compiled = false
"""


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc")
@pytest.mark.parametrize("number", [signal.SIGKILL, signal.SIGTERM])
def test_workers_end_with_their_parent_and_sigterm_stops_like_ctrl_c(tmp_path, number):
    spec = write(tmp_path, SLOW_SWEEP)
    out = tmp_path / "out"
    parent = subprocess.Popen([sys.executable, "-c", "import sys; from wrinkle_casadi.cli import main; "
                               "sys.exit(main(sys.argv[1:]))", "sweep", spec, "--outdir", str(out), "--workers", "2"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    workers: set[int] = set()
    for _ in range(200):  # until both workers run
        workers = _children(parent.pid)
        if len(workers) >= 2:
            break
        time.sleep(0.1)
    assert len(workers) >= 2
    time.sleep(1.0)
    parent.send_signal(number)
    _, stderr = parent.communicate(timeout=60)
    for _ in range(100):  # the workers follow (a watchdog polls every second)
        if not any(_alive(pid) for pid in workers):
            break
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in workers)
    if number == signal.SIGTERM:
        assert parent.returncode == 130 and "interrupted; finished cases are saved" in stderr
        assert (out / "summary.csv").exists() and not (out / ".sweep.lock").exists()


def _sweep_in_a_child(spec: str, outdir: str, address: str) -> None:
    run_sweep(spec, outdir, scheduler=address)


def test_a_dask_task_stops_when_its_sweep_is_killed(tmp_path, monkeypatch):
    """The sweep touches a heartbeat file; a task whose heartbeat goes stale stops computing."""
    distributed = pytest.importorskip("dask.distributed")
    from wrinkle_casadi.sweep import run as run_module

    monkeypatch.setattr(run_module, "STALE_AFTER", 3.0)
    monkeypatch.setattr(run_module, "BEAT", 0.5)
    spec = write(tmp_path, SLOW_SWEEP.replace("alpha = [0.1, 0.12, 0.14, 0.16]", "alpha = [0.1]")
                 .replace("to = 40.0", "to = 400.0").replace("nodes = 801", "nodes = 2001"))
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster.scheduler_address) as watcher:
        child = multiprocessing.get_context("fork").Process(target=_sweep_in_a_child,
                                                            args=(spec, str(out), cluster.scheduler_address))
        child.start()

        def computing() -> int:  # the worker's busy threads (the scheduler forgets a dead client's tasks at once)
            return sum(watcher.run(lambda dask_worker: len(dask_worker.active_threads)).values())

        for _ in range(300):  # until the case is computing on the worker
            if computing():
                break
            time.sleep(0.1)
        assert computing()
        os.kill(child.pid, signal.SIGKILL)
        child.join(10)
        for _ in range(300):  # the stale heartbeat stops the task
            if not computing():
                break
            time.sleep(0.1)
        assert not computing()
        assert not list((out / "cases").glob("*.npz"))  # it stopped before finishing its case


def test_the_dataset_is_the_summary_over_the_grid(serial):
    from wrinkle_casadi.sweep import load

    _, out = serial
    data = load(out)
    rows = {r["case"]: r for r in read_summary(str(out / "summary.csv"))}
    assert data.sizes == {"delta": 2, "M": 2, "volume_ratio": 2, "fluid_level": 1}
    assert data["delta"].values.tolist() == [1.2, 1.5] and data["M"].values.tolist() == [0.5, 1.0]
    for i, delta in enumerate((1.2, 1.5)):
        for j, m in enumerate((0.5, 1.0)):
            row = rows[f"delta={delta}_M={m}"]
            assert data["case"].values[i, j] == row["case"] and data["termination"].values[i, j] == row["termination"]
            assert data["steps"].values[i, j] == float(row["steps"])
            for k, ratio in enumerate((1.25, 1.5)):  # the named loads: one dimension per quantity
                extent = data["band_extent@volume_ratio"].values[i, j, k]
                assert extent == float(row[f"band_extent@volume_ratio={ratio}"])
                start = row[f"band_start@volume_ratio={ratio}"]
                value = data["band_start@volume_ratio"].sel(delta=delta, M=m, volume_ratio=ratio).item()
                assert (np.isnan(value) and start == "") or value == float(start)
                assert data["bands@volume_ratio"].values[i, j, k] == row[f"bands@volume_ratio={ratio}"]
            level = data["volume_ratio@fluid_level"].sel(delta=delta, M=m, fluid_level=4.0).item()
            assert level == float(row["volume_ratio@fluid_level=4.0"])
    assert data["band_extent@volume_ratio"].dims == ("delta", "M", "volume_ratio")
    assert data["volume_ratio"].values.tolist() == [1.25, 1.5] and data["fluid_level"].values.tolist() == [4.0]
    assert not [name for name in data.data_vars if "=" in name]


def test_a_list_of_cases_is_a_dataset_along_case_and_text_grids_keep_their_values(tmp_path):
    from wrinkle_casadi.sweep import load

    spec = write(tmp_path, SOLVE_GRID)
    run_sweep(spec, tmp_path / "grid", workers=1)
    data = load(tmp_path / "grid")
    assert data.sizes == {"pressure": 2, "solver": 2} and list(data["solver"].values) == ["newton", "ipopt"]
    listed = write(tmp_path, """
[base]
aspect = 6
nodes = 21
[[cases]]
delta = 1.2
pressure = 0.2
[[cases]]
delta = 1.5
pressure = 0.3
[run]
kind = "solve"
""", name="cases.toml")
    run_sweep(listed, tmp_path / "cases", workers=1)
    along = load(tmp_path / "cases")
    assert along.sizes == {"case": 2} and along["delta"].values.tolist() == [1.2, 1.5]
    with pytest.raises(w.InputError, match="has no sweep.nc"):
        load(tmp_path)


def test_without_xarray_the_sweep_writes_its_summary_alone(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "xarray", None)
    spec = write(tmp_path, "[base]\nnodes = 21\n[grid]\npressure = [0.2]\n[run]\nkind = \"solve\"\n")
    report = run_sweep(spec, tmp_path / "out", workers=1)
    assert os.path.exists(report.summary) and not os.path.exists(tmp_path / "out" / "sweep.nc")
    from wrinkle_casadi.sweep import load

    with pytest.raises(w.InputError, match="needs xarray"):
        load(tmp_path / "out")


def test_a_sweep_over_a_load_keeps_its_grid_in_the_dataset(tmp_path):
    """The computed volume_ratio column of a solve does not replace the swept values."""
    from wrinkle_casadi.sweep import load

    spec = write(tmp_path, """
[base]
nodes = 21
[grid]
delta = [1.2, 1.5]
volume_ratio = [1.3, 1.7]
[run]
kind = "solve"
""")
    run_sweep(spec, tmp_path / "out", workers=1)
    data = load(tmp_path / "out")
    assert data.sizes == {"delta": 2, "volume_ratio": 2}
    assert data["volume_ratio"].values.tolist() == [1.3, 1.7]


def test_named_loads_are_a_dimension_of_the_dataset_also_along_case():
    from wrinkle_casadi.sweep import to_dataset

    columns = ["case", "delta", "termination", "band_extent@fluid_level=2.0", "band_extent@fluid_level=1.0"]
    rows = [{"case": "a", "delta": 1.2, "termination": "bound", "band_extent@fluid_level=2.0": 0.5,
             "band_extent@fluid_level=1.0": 0.0},
            {"case": "b", "delta": 1.5, "termination": "bound", "band_extent@fluid_level=2.0": None,
             "band_extent@fluid_level=1.0": 0.25}]
    at = [("fluid_level", 2.0), ("fluid_level", 1.0)]
    along = to_dataset(["delta"], columns, rows, {}, at=at)  # a grid over delta
    assert along["band_extent@fluid_level"].dims == ("delta", "fluid_level")
    assert along["fluid_level"].values.tolist() == [2.0, 1.0]  # the order of the file
    assert along["band_extent@fluid_level"].sel(delta=1.2).values.tolist() == [0.5, 0.0]
    assert np.isnan(along["band_extent@fluid_level"].sel(delta=1.5, fluid_level=2.0).item())
    listed = to_dataset(["delta"], columns, rows + [{**rows[0], "case": "c"}], {}, at=at)  # not a product
    assert listed["band_extent@fluid_level"].dims == ("case", "fluid_level")
    assert listed["band_extent@fluid_level"].values[2].tolist() == [0.5, 0.0]


def test_a_solve_sweep_over_a_load_has_one_column_of_it(tmp_path):
    spec = write(tmp_path, '[base]\nnodes = 21\ndelta = 1.2\n[grid]\npressure = [0.3, 0.5]\n[run]\nkind = "solve"\n')
    report = run_sweep(spec, tmp_path / "out", workers=1)
    header = (tmp_path / "out" / "summary.csv").read_text().splitlines()[0].split(",")
    assert header.count("pressure") == 1 and "volume_ratio" in header
    rows = read_summary(str(tmp_path / "out" / "summary.csv"))
    assert [float(r["pressure"]) for r in rows] == [0.3, 0.5] and len(report.computed) == 2
    assert float(rows[1]["volume_ratio"]) > float(rows[0]["volume_ratio"]) > 1
