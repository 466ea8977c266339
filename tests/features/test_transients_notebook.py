"""The run-up notebook (notebooks/transients.ipynb) is what its generator writes, runs top to
bottom, and shows the physics it promises (issue 12): the crack hidden in a steady snapshot
above the critical but resonating at half the critical in a run-up, the Bode critical and its
API 684 amplification factor against the linear model, rub and looseness moving the resonance
the way the Campbell migration says, and seed 001's period doubling.

The notebook is executed once per module with nbclient, on this interpreter (the
``execute_notebook`` fixture of ``tests/conftest.py``).
"""

import importlib.util
import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat", reason="nbformat is needed to read the notebook")

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"
NOTEBOOK = NOTEBOOKS / "transients.ipynb"
GENERATOR = NOTEBOOKS / "make_transients_notebook.py"
NUMBER = r"([-+]?\d+(?:\.\d+)?)"


@pytest.fixture(scope="module")
def executed(execute_notebook):
    return execute_notebook(NOTEBOOK)


@pytest.fixture(scope="module")
def text(executed) -> str:
    return "\n".join(out.get("text", "") for c in executed.cells if c.cell_type == "code"
                     for out in c.outputs if out.get("output_type") == "stream")


def _numbers(text: str, pattern: str) -> list[float]:
    """The numbers of the one printed line that matches ``pattern`` (NUMBER groups)."""
    hits = re.findall(pattern, text, re.M)
    assert len(hits) == 1, f"{pattern!r} matched {len(hits)} times in\n{text}"
    hit = hits[0]
    return [float(v) for v in (hit if isinstance(hit, tuple) else (hit,))]


def test_committed_notebook_is_clean_and_is_the_generator_output():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.outputs == [] and c.execution_count is None for c in code)
    assert 'matplotlib.use("Agg")' in code[0].source
    spec = importlib.util.spec_from_file_location("make_transients_notebook", GENERATOR)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    built = module.build()
    assert [(c.cell_type, c.id, c.source) for c in built.cells] == \
        [(c.cell_type, c.id, c.source) for c in nb.cells], \
        "notebooks/transients.ipynb is stale: run .venv/bin/python " \
        "notebooks/make_transients_notebook.py"
    # every code cell but the imports is introduced by a markdown cell saying what to look for
    assert sum("Look for:" in c.source for c in nb.cells if c.cell_type == "markdown") >= 6


def test_notebook_runs_and_draws_its_figures(executed, text):
    errors = [o for c in executed.cells if c.cell_type == "code" for o in c.outputs
              if o["output_type"] == "error"]
    assert not errors
    figures = [o for c in executed.cells if c.cell_type == "code" for o in c.outputs
               if "image/png" in o.get("data", {})]
    # Bode + polar, crack Bode + orbits, rub waterfall + full spectrum, looseness waterfall,
    # Campbell, bifurcation
    assert len(figures) == 9
    for name in ("healthy", "crack", "rub", "looseness", "water"):
        assert re.search(rf"^{name}\s+ok\s", text, re.M), f"run-up {name} not ok"
    (seconds,) = _numbers(text, rf"^notebook time: {NUMBER} s")
    assert seconds < 120.0                     # about 12 s here; the budget is a minute


def test_steady_snapshot_hides_the_crack_that_half_the_critical_shows(text):
    above = _numbers(text, rf"^steady crack at 1\.50 x critical: 2X/1X x {NUMBER}, y {NUMBER}")
    half = _numbers(text, rf"^steady crack at 0\.50 x critical: 2X/1X x {NUMBER}, y {NUMBER}")
    assert max(above) < 0.01                   # invisible under 10 dB of noise
    assert half[0] > 1.0 and half[1] > 0.3     # issue 12: 1.45 (x) and 0.65 (y)


def test_bode_critical_and_amplification_factor_match_the_linear_model(text):
    for ch in "xy":
        shift, af, af_lin, af_err = _numbers(
            text, rf"^Bode critical {ch}: \S+ rpm \({NUMBER} % from linear\), AF {NUMBER} "
                  rf"\(linear {NUMBER}, {NUMBER} %\)")
        assert 0.0 < shift < 2.0               # within 2 %, delayed in the sweep direction
        assert abs(af_err) < 10.0 and abs(af / af_lin - 1.0) < 0.10
        assert af > 2.5                        # API 684: a critical speed, not critically damped
    rpm, af = _numbers(text, rf"^keyphasor-tracked critical x: {NUMBER} rpm, AF {NUMBER}")
    (speed_rpm,) = _numbers(text, rf"^Bode critical x: {NUMBER} rpm")
    assert abs(rpm / speed_rpm - 1.0) < 0.005 and 20.0 < af < 25.0


def test_cracked_run_up_2x_peaks_at_half_the_critical(text):
    ratio, error = _numbers(text, rf"^crack 2X peak x: \S+ rpm, {NUMBER} x half the linear "
                                  rf"critical \({NUMBER} %\)")
    assert abs(ratio - 1.0) < 0.03 and abs(error) < 3.0
    (two_over_one,) = _numbers(text, rf"^crack 2X/1X x at the 2X peak: {NUMBER}")
    assert two_over_one > 1.0
    (times,) = _numbers(text, rf"^healthy 2X x near half the critical: \S+ um \({NUMBER} times")
    assert times > 100.0


def test_rub_and_looseness_move_the_resonance_as_the_campbell_migration_says(text):
    (onset,) = _numbers(text, rf"^rub sub-synchronous onset: \S+ rpm \({NUMBER} x critical\)")
    assert 0.8 < onset < 1.2                   # contact starts near the critical
    (rub_shift,) = _numbers(text, rf"^rub 1X peak x: \S+ rpm, shift {NUMBER} %")
    (loose_shift,) = _numbers(text, rf"^looseness critical y: \S+ rpm, shift {NUMBER} %")
    (water_shift,) = _numbers(text, rf"^water critical x: \S+ rpm, shift {NUMBER} %")
    assert rub_shift > 5.0 and -5.0 < loose_shift < 0.0 and -3.0 < water_shift < 0.0
    (loose_mig,) = _numbers(text, rf"^migration looseness: lowest natural frequency {NUMBER} %")
    (rub_mig,) = _numbers(text, rf"^migration rub: lowest natural frequency {NUMBER} %")
    # the run-up is lifted or in contact for part of the time: between healthy and the bound
    assert loose_mig < loose_shift < 0.0 < rub_shift < rub_mig
    for order in ("2", "3"):
        (harmonic,) = _numbers(text, rf"^looseness journal y largest {order}X/1X: {NUMBER}")
        assert harmonic > 0.1
    healthy = _numbers(text, rf"^healthy largest backward/forward whirl: {NUMBER}")[0]
    rub = _numbers(text, rf"^rub largest backward/forward whirl: {NUMBER}")[0]
    assert rub > healthy
    crit = _numbers(text, rf"^Campbell critical speeds \(1X\): \[{NUMBER}, {NUMBER}\] rpm")
    crit2 = _numbers(text, rf"^Campbell 2X crossings: \[{NUMBER}, {NUMBER}\] rpm")
    for one, two in zip(crit, crit2):
        assert abs(two / one - 0.5) < 0.01


def test_seed001_bifurcation_doubles_then_whips(text):
    motions = dict(re.findall(r"^\s*(\d+) rad/s \(\s*\d+ rpm\): (\S+)", text, re.M))
    assert motions["400"] == motions["500"] == "P1"
    (p2,) = _numbers(text, rf"^first P2: {NUMBER} rad/s")
    assert 580.0 < p2 <= 700.0                 # the seed: 700 with rub; this model 600
    assert motions["1600"] == "QP"
    (whip,) = _numbers(text, rf"^\s*1600 rad/s \(\s*\d+ rpm\): QP\s+largest sub-synchronous "
                             rf"line {NUMBER}X")
    assert 0.3 < whip < 0.4
