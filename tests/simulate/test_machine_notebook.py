"""The machine notebook (notebooks/your_machine.ipynb) runs top to bottom and shows what it
promises: the machine summary, a Campbell diagram with its critical speeds, four mode shapes,
and fault records whose signatures are physical (a crack's 2X above 1X at half the critical,
rub contact)."""

import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="nbformat is needed to read the notebook")

NOTEBOOK = Path(__file__).resolve().parents[2] / "notebooks" / "your_machine.ipynb"


@pytest.fixture(scope="module")
def executed(execute_notebook):
    return execute_notebook(NOTEBOOK)


def _text(nb) -> str:
    return "\n".join(out.get("text", "") for c in nb.cells if c.cell_type == "code"
                     for out in c.outputs)


def test_committed_notebook_is_clean():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    assert all(c.outputs == [] for c in nb.cells if c.cell_type == "code")


def test_notebook_shows_campbell_modes_and_fault_records(executed):
    text = _text(executed)
    assert "machine: lab rig" in text
    crit = re.search(r"critical speeds \(rpm\): \[([^\]]*)\]", text).group(1)
    first = float(crit.split(",")[0])
    assert 3100 < first < 3400                 # the FE lab rig's first critical (4-DOF: 3453)
    figures = [o for c in executed.cells if c.cell_type == "code" for o in c.outputs
               if "image/png" in o.get("data", {})]
    assert len(figures) == 3                   # Campbell diagram, mode shapes, run-up Bode
    pattern = r"^(\w[\w /.]*?)\s+ok\s+\S+\s+y 1X/2X/3X \(um\): (\S+ / \S+ / \S+)"
    rows = {m.group(1).strip(): [float(v) for v in m.group(2).split(" / ")]
            for m in re.finditer(pattern, text, re.M)}
    assert set(rows) == {"healthy", "crack a/D 0.3", "rub", "water"}
    crack = rows["crack a/D 0.3"]
    assert crack[1] > crack[0] and rows["healthy"][1] < 1e-3 * rows["healthy"][0]
    assert re.search(r"^rub .*contact 0\.[1-9]", text, re.M)


def test_notebook_run_up_peaks_at_the_critical_and_the_crack_at_half(executed):
    text = _text(executed)
    pattern = (r"^(healthy|cracked)\s+run-up 1X peak (\d+) rpm \(critical (\d+) rpm\), "
               r"2X peak (\d+) rpm \(half the critical (\d+) rpm\)")
    rows = {m.group(1): [float(v) for v in m.groups()[1:]]
            for m in re.finditer(pattern, text, re.M)}
    assert set(rows) == {"healthy", "cracked"}
    for peak_1x, crit, _, _ in rows.values():
        assert 0 <= (peak_1x - crit) / crit < 0.03          # the sweep lags: a little above
    _, _, peak_2x, half = rows["cracked"]
    assert abs(peak_2x - half) / half < 0.05
