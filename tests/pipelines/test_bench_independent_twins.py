"""d' of another code's records against their twins (benchmarks/bench_independent_records.py
--twins): the same definition as the evaluation's (issue 11), checked on a known difference."""

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import bench_independent_records as bench  # noqa: E402

FS, RPM = 2048.0, 1800.0


def _write(directory: Path, stem: str, xy: np.ndarray, **truth) -> None:
    t = np.arange(xy.shape[1]) / FS
    np.savetxt(directory / f"{stem}.csv", np.column_stack([t, xy.T]), delimiter=",",
               header="t,x,y", comments="")
    (directory / f"{stem}.json").write_text(json.dumps(truth))


@pytest.fixture
def pair(tmp_path):
    """A cracked record whose twin lacks a 2X line of 3 um on x, and 1X / DC differences that
    the definition removes; a crack-free record with no twin."""
    recs, twins = tmp_path / "recs", tmp_path / "twins"
    recs.mkdir(), twins.mkdir()
    t = np.arange(2048) / FS
    w = 2 * np.pi * RPM / 60
    twin = np.stack([50e-6 * np.cos(w * t), 40e-6 * np.sin(w * t) - 20e-6])
    rec = twin.copy()
    rec[0] += 3e-6 * np.cos(2 * w * t + 0.3) + 5e-6 * np.cos(w * t + 1.0) + 2e-6
    base = dict(unbalance=1, crack=1, rub=0, looseness=0, rpm=RPM, group="crack")
    _write(recs, "rec_0000", rec, **base)
    _write(twins, "rec_0000", twin, **dict(base, crack=0, twin_without="crack"))
    _write(recs, "rec_0001", twin, **dict(base, crack=0, group="unbalance"))
    return recs, twins, rec


def test_dprime_is_the_2x_difference_over_the_noise(pair):
    recs, twins, rec = pair
    records = bench.load_records(recs)
    effects = bench.twin_effects(records, {"crack": twins}, n_channels=2)
    assert list(effects["crack"]) == ["rec_0000"]          # no twin for the crack-free one
    df = pd.DataFrame({"record": ["rec_0000", "rec_0000", "rec_0001"],
                       "snr": ["10 dB", "clean", "10 dB"]})
    d = bench.twin_dprime(df, effects)["crack"]
    energy_x = 2048 * (3e-6) ** 2 / 2                      # the 2X line alone
    sigma2_x = rec[0].var() / 10.0                          # 10 dB on x; y has no effect
    np.testing.assert_allclose(d[0], np.sqrt(energy_x / sigma2_x), rtol=1e-6)
    assert d[1] == np.inf and np.isnan(d[2])


def test_a_twin_of_another_fault_and_a_bad_spec_are_refused(pair, tmp_path):
    recs, twins, _ = pair
    meta = json.loads((twins / "rec_0000.json").read_text())
    records = bench.load_records(recs)
    for bad, says in ((dict(meta, twin_without="rub"), "not a twin without crack"),
                      ({k: v for k, v in meta.items() if k != "twin_without"},
                       "not a twin without crack"),
                      (dict(meta, rpm=RPM + 60), "not the twin of rec_0000.csv: rpm differ")):
        (twins / "rec_0000.json").write_text(json.dumps(bad))
        with pytest.raises(SystemExit, match=says):
            bench.twin_effects(records, {"crack": twins}, n_channels=2)
    for spec in (["crack"], ["unbalance=" + str(twins)], ["crack=" + str(tmp_path / "no")],
                 ["crack=" + str(twins), "crack=" + str(twins)]):
        with pytest.raises(SystemExit, match="--twins"):
            bench.parse_twins(spec)
