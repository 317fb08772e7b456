"""scripts/fit_example.py at a small size: the page it writes for docs/fit.md is complete and its numbers agree."""

from __future__ import annotations

import importlib.util
import pathlib

SCRIPT = pathlib.Path(__file__).resolve().parents[1] / "scripts" / "fit_example.py"


def test_the_fit_page_is_written_with_converged_fits_and_matching_sensitivities(tmp_path):
    spec = importlib.util.spec_from_file_location("fit_example", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out, figure = tmp_path / "fit.md", tmp_path / "figures" / "fit.png"
    result = module.main(["--quick", "--out", str(out), "--figure", str(figure)])
    text = out.read_text()
    assert "## Formulation" in text and "### From poor first values" in text
    assert "](figures/fit.png)" in text and figure.stat().st_size > 10000
    sequential = result["fits"]["sequential"]
    assert sequential.converged
    assert all(r["converged"] for r in result["rows"] if r["method"] == "sequential" and len(r["start"]) == 2)
    for exact, fd in result["rates"].values():
        for name, value in fd.items():
            assert abs(exact.derivatives[name] - value) <= 1e-5 * abs(value)
