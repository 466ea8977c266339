"""The feature-inspection notebook (notebooks/inspect_features.ipynb) runs top to bottom on
this environment's interpreter and shows what it promises: one figure per record and the
feature table with one column per record.

The notebook is executed once per module with nbclient, on this interpreter (the
``execute_notebook`` fixture of ``tests/conftest.py``).
"""

import base64
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="nbformat is needed to read the notebook")

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "inspect_features.ipynb"
RECORDS = ("healthy", "unbalance", "crack", "rub", "looseness", "dry", "water")
TABLE_ROWS = ("x_amp_1x_um", "y_amp_1x_um", "x_ratio_2x", "y_ratio_2x", "x_band_2x3x",
              "y_band_2x3x", "orbit_ellipticity", "orbit_vh_ratio", "orbit_updown_asym",
              "orbit_flattening", "orbit_inner_loops", "poincare_dispersion")
MARKER = "interpreter of the kernel: "


@pytest.fixture(scope="module")
def executed(execute_notebook):
    """The notebook after execution, plus one extra cell reporting the kernel's interpreter."""
    return execute_notebook(NOTEBOOK, extra_cells=[f"import sys\nprint({MARKER!r} + "
                                                   "sys.executable)"])


def _outputs(nb):
    return [(i, out) for i, cell in enumerate(nb.cells) if cell.cell_type == "code"
            for out in cell.outputs]


def _table_text(nb):
    """text/plain of the displayed feature table (the output that lists x_ratio_2x for
    every record)."""
    hits = [out["data"]["text/plain"] for _, out in _outputs(nb)
            if "text/plain" in out.get("data", {}) and "orbit_inner_loops" in
            out["data"]["text/plain"] and "crack (disk)" in out["data"]["text/plain"]]
    assert len(hits) == 1, f"expected one feature table output, found {len(hits)}"
    return hits[0]


def _row(table, name):
    rows = [line.split() for line in table.splitlines() if line.split()[:1] == [name]]
    assert len(rows) == 1, f"row {name} not found once in\n{table}"
    return [float(v) for v in rows[0][1:]]


def test_committed_notebook_has_no_outputs_and_a_python3_kernel():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    assert nb.nbformat == 4
    assert nb.metadata["kernelspec"]["name"] == "python3"
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.outputs == [] and c.execution_count is None for c in code)
    assert any(c.cell_type == "markdown" for c in nb.cells)
    assert 'matplotlib.use("Agg")' in "".join(c.source for c in code)


def test_notebook_runs_without_errors_on_this_interpreter(executed):
    errors = [(i, out.get("ename"), out.get("evalue")) for i, out in _outputs(executed)
              if out["output_type"] == "error"]
    assert not errors
    streams = "".join(out.get("text", "") for _, out in _outputs(executed)
                      if out["output_type"] == "stream" and out.get("name") == "stdout")
    assert f"{MARKER}{sys.executable}" in streams


def test_notebook_draws_one_png_figure_per_record(executed):
    by_cell = {}
    for i, out in _outputs(executed):
        png = out.get("data", {}).get("image/png")
        if png:
            by_cell.setdefault(i, []).append(base64.b64decode(png))
    assert sum(len(v) for v in by_cell.values()) == len(RECORDS)
    assert max(len(v) for v in by_cell.values()) == len(RECORDS)     # drawn by one loop
    for png in (p for v in by_cell.values() for p in v):
        assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 20_000


def test_notebook_feature_table_has_a_column_per_record_and_the_selected_rows(executed):
    table = _table_text(executed)
    header = table.splitlines()[0]
    for name in RECORDS:
        assert name in header
    assert "looseness (journal)" in header
    for row in TABLE_ROWS:
        assert len(_row(table, row)) == len(RECORDS)


def test_notebook_feature_table_shows_the_fault_signatures(executed):
    """The displayed values carry section 7's signatures (columns in RECORDS order)."""
    table = _table_text(executed)
    col = {name: k for k, name in enumerate(RECORDS)}
    x2, y2 = _row(table, "x_ratio_2x"), _row(table, "y_ratio_2x")
    assert x2[col["crack"]] > 5.0 and x2[col["healthy"]] < 1e-3
    assert y2[col["rub"]] > 0.08 and y2[col["looseness"]] > 0.25
    x1 = _row(table, "x_amp_1x_um")
    assert x1[col["unbalance"]] == pytest.approx(15.0 * x1[col["healthy"]], rel=0.02)
    assert x1[col["water"]] < 0.3 * x1[col["dry"]]
    assert _row(table, "orbit_updown_asym")[col["looseness"]] > 1.5
