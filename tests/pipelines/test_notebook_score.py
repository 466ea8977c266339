"""The scoring notebook (notebooks/score_and_explain.ipynb) runs top to bottom on the tiny
run's model and exported files, scores a file, and draws the evidence and signal plots."""

from __future__ import annotations

import base64
from pathlib import Path

import pytest

from rotorfault.pipelines.cli import main

nbformat = pytest.importorskip("nbformat", reason="nbformat is needed to read the notebook")

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "score_and_explain.ipynb"


@pytest.fixture(scope="module")
def executed(tiny_run, tmp_path_factory, execute_notebook):
    root, _, _ = tiny_run
    csv = tmp_path_factory.mktemp("nbcsv") / "csv"
    assert main(["export-csv", str(root / "data" / "test"), "--out", str(csv)]) == 0
    return execute_notebook(NOTEBOOK, env={"ROTORFAULT_MODEL": str(root / "model"),
                                           "ROTORFAULT_CSV_DIR": str(csv)})


def _outputs(nb):
    return [out for cell in nb.cells if cell.cell_type == "code" for out in cell.outputs]


def test_committed_notebook_is_clean():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.outputs == [] and c.execution_count is None for c in code)
    assert nb.metadata["kernelspec"]["name"] == "python3"


def test_notebook_scores_a_file_and_shows_the_evidence(executed):
    outs = _outputs(executed)
    assert not [o for o in outs if o["output_type"] == "error"]
    text = "".join(o.get("text", "") for o in outs if o["output_type"] == "stream")
    assert "estimated speed" in text and "faults found:" in text
    assert "(typical" in text                       # evidence lines: value against typical
    pngs = [base64.b64decode(o["data"]["image/png"]) for o in outs
            if "image/png" in o.get("data", {})]
    assert len(pngs) == 2                           # evidence bars; spectrum and orbit
    assert all(p.startswith(b"\x89PNG") and len(p) > 10_000 for p in pngs)
    tables = [o["data"]["text/plain"] for o in outs if "text/plain" in o.get("data", {})]
    assert any("probability" in t and "threshold" in t for t in tables)
    assert any("speed_rpm" in t and "true" in t for t in tables)
