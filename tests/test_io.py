"""Result files: round trip, no CasADi needed to load, clear errors on bad files."""

from __future__ import annotations

import gc
import json
import re
import subprocess
import sys

import numpy as np
import pytest

import wrinkle_casadi as w


def test_round_trip(fluid_result, tmp_path):
    path = fluid_result.save(str(tmp_path / "fill"))
    assert path.endswith(".npz")
    back = w.Result.load(path)
    for key, value in fluid_result.nodes.items():
        np.testing.assert_array_equal(back.nodes[key], value)
    for key, value in fluid_result.elements.items():
        np.testing.assert_array_equal(back.elements[key], value)
    assert back.summary() == json.loads(json.dumps(fluid_result.summary()))
    assert back.volume_ratio == fluid_result.volume_ratio and back.wrinkled == fluid_result.wrinkled


def test_load_needs_no_casadi(fluid_result, tmp_path):
    path = fluid_result.save(str(tmp_path / "r.npz"))
    code = (
        "import sys; sys.modules['casadi'] = None\n"
        "import wrinkle_casadi as w\n"
        f"r = w.Result.load({path!r})\n"
        "from wrinkle_casadi.plotting import plot_profile\n"
        f"plot_profile(r, {str(tmp_path / 'r.png')!r})\n"
        "print(r.fluid_level)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert float(run.stdout) == fluid_result.fluid_level


def test_no_overwrite_unless_asked(fluid_result, tmp_path):
    path = fluid_result.save(str(tmp_path / "r.npz"))
    with pytest.raises(w.ResultFileError, match="exists"):
        fluid_result.save(path, overwrite=False)


def test_corrupt_and_missing_files(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip file at all")
    with pytest.raises(w.ResultFileError, match="not a readable"):
        w.Result.load(str(bad))
    with pytest.raises(w.ResultFileError, match="does not exist"):
        w.Result.load(str(tmp_path / "none.npz"))
    other = tmp_path / "other.npz"
    np.savez(other, metadata=np.array(json.dumps({"format": "something/else"})))
    with pytest.raises(w.ResultFileError, match="format"):
        w.Result.load(str(other))


def test_other_version_warns(fluid_result, tmp_path):
    path = fluid_result.save(str(tmp_path / "r.npz"))
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["metadata"]))
    meta["versions"]["wrinkle_casadi"] = "0.0.1"
    arrays["metadata"] = np.array(json.dumps(meta))
    np.savez(path, **arrays)
    with pytest.warns(UserWarning, match="0.0.1"):
        w.Result.load(path)


def test_metadata_records_versions(fluid_result):
    import casadi

    assert fluid_result.versions["casadi"] == casadi.__version__
    assert fluid_result.versions["numpy"] == np.__version__
    assert fluid_result.versions["wrinkle_casadi"] == w.__version__


def test_saved_files_follow_the_umask(fluid_result, tmp_path):
    import os
    import stat

    old = os.umask(0o022)
    try:
        path = fluid_result.save(str(tmp_path / "r.npz"))
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o644


def test_records_read_as_attributes_and_as_mappings(fluid_result, tmp_path):
    """Stability and wrinkled intervals are frozen records; files and JSON hold their dicts, in field order."""
    import dataclasses

    stability, band = fluid_result.stability, fluid_result.wrinkled[0]
    assert isinstance(stability, w.Stability) and isinstance(band, w.WrinkledInterval)
    assert stability.negative_eigenvalues == stability["negative_eigenvalues"] == 0 and stability.stable
    assert (band.kind, band.end) == (band["kind"], band["end"]) == ("hoop", 1.0)
    assert list(band) == ["start", "end", "kind"] and dict(band) == band.to_dict() == band
    with pytest.raises(dataclasses.FrozenInstanceError):
        band.kind = "slack"
    summary = fluid_result.summary()
    assert summary["wrinkled"] == [b.to_dict() for b in fluid_result.wrinkled]
    assert type(summary["stability"]) is dict and list(summary["stability"]) == list(stability)
    path = fluid_result.save(str(tmp_path / "r.npz"))
    with np.load(path) as data:
        meta = json.loads(str(data["metadata"]))
    assert meta["wrinkled"] == summary["wrinkled"] and meta["stability"] == summary["stability"]
    # a result built from plain dictionaries holds the same records
    again = dataclasses.replace(fluid_result, wrinkled=summary["wrinkled"], stability=summary["stability"])
    assert again.wrinkled == fluid_result.wrinkled and again.stability == stability


def test_a_file_with_a_foreign_record_is_refused(fluid_result, tmp_path):
    path = fluid_result.save(str(tmp_path / "r.npz"))
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["metadata"]))
    meta["wrinkled"] = [{"start": 0.1, "kind": "hoop"}]
    arrays["metadata"] = np.array(json.dumps(meta))
    np.savez(path, **arrays)
    with pytest.raises(w.ResultFileError, match="not a complete wrinkle_casadi result .*WrinkledInterval needs"):
        w.Result.load(path)


def damaged_copies(data: bytes):
    yield "empty", b""
    yield "1000 bytes", data[:1000]
    yield "half", data[: len(data) // 2]
    central = data.find(b"PK\x01\x02")  # the first central directory entry: its compression method
    yield "unknown compression method", data[: central + 10] + b"\x63\x00" + data[central + 12 :]
    for at in range(0, len(data), max(1, len(data) // 40)):
        flipped = bytearray(data)
        flipped[at] ^= 0xFF
        yield f"byte {at} flipped", bytes(flipped)


@pytest.mark.parametrize("kind", ["result", "branch"])
def test_a_damaged_file_is_a_result_file_error_and_is_closed(fluid_result, tmp_path, kind):
    import warnings

    good = tmp_path / "good.npz"
    if kind == "result":
        fluid_result.save(str(good))
        loader = w.Result.load
    else:
        w.follow(w.Membrane(w.Case(nodes=21, delta=1.2)), "pressure", to=0.3).save(str(good))
        loader = w.Branch.load
    bad = tmp_path / "bad.npz"
    raised = 0
    for _, content in damaged_copies(good.read_bytes()):
        bad.write_bytes(content)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                loader(str(bad))
            except w.ResultFileError:
                raised += 1
            gc.collect()  # an unclosed file of the loader would warn here
        assert not [c for c in caught if issubclass(c.category, ResourceWarning) and "bad.npz" in str(c.message)]
    assert raised >= 30  # every damage that reaches the zip structure, the CRCs or the metadata


def rewritten(fluid_result, tmp_path, change) -> str:
    good = tmp_path / "good.npz"
    fluid_result.save(str(good), overwrite=True)
    with np.load(good) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["metadata"]))
    arrays = change(arrays, meta)
    bad = str(tmp_path / "bad.npz")
    np.savez(bad, **arrays)
    return bad


@pytest.mark.parametrize("change, words", [
    (lambda a, m: {**a, "metadata": np.array(json.dumps([1, 2]))}, "metadata is list, not a table"),
    (lambda a, m: {**a, "metadata": np.array(json.dumps("x"))}, "metadata is str"),
    (lambda a, m: {**a, "metadata": np.array(json.dumps(None))}, "metadata is NoneType"),
    (lambda a, m: {**a, "metadata": np.array(json.dumps({k: v for k, v in m.items() if k != "versions"}))},
     "missing versions"),
    (lambda a, m: {**a, "metadata": np.array(json.dumps({k: v for k, v in m.items() if k != "case"}))},
     "missing case"),
    (lambda a, m: {**a, "metadata": np.array(json.dumps({k: v for k, v in m.items() if k != "load"}))}, "'load'"),
    (lambda a, m: {**a, "metadata": np.array(json.dumps({**m, "case": {**m["case"], "delta": 0.5}}))},
     "invalid case: delta (axial pre-stretch) must be >= 1, got 0.5"),
    (lambda a, m: {**a, "nodes.r": a["nodes.r"][:-3]}, "nodes.r has shape"),
    (lambda a, m: {**a, "elements.lambda1": a["elements.lambda1"][:-1]}, "elements.lambda1 has shape"),
])
def test_a_file_with_wrong_contents_is_refused(fluid_result, tmp_path, change, words):
    import warnings

    bad = rewritten(fluid_result, tmp_path, change)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "was written by")
        with pytest.raises(w.ResultFileError, match=re.escape(words)):
            w.Result.load(bad)
