"""Two probe planes compared (rotorfault.features.plane_ratios)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorfault.features.plane_ratios import plane_ratio_features, plane_ratio_names
from rotorfault.simulate import CHANNELS, get_preset, make_record, simulate_records
from rotorfault.simulate.build import parameter_row
from rotorfault.simulate.linear import unbalance_response

FS = 5000.0


def _lines(t, f, phasors):
    """x, y made of order lines: ``phasors[k] = (cx, cy)`` at order k."""
    th = 2 * np.pi * f * t
    return np.array([sum((c[d] * np.exp(1j * k * th)).real for k, c in phasors.items())
                     for d in range(2)])


def test_ratios_of_known_lines_and_their_invariance_to_the_start_and_the_amplitude():
    rng = np.random.default_rng(0)
    t = np.arange(10_000) / FS
    f = 31.7
    ref = {1: (2.0 * np.exp(0.4j), 1.5 * np.exp(-1.1j)), 2: (0.3 * np.exp(2.0j), 0.2j),
           3: (0.05, 0.04 * np.exp(-0.3j))}
    gains = {1: (0.6 * np.exp(0.2j), 0.7 * np.exp(-0.5j)), 2: (1.8 * np.exp(-2.5j), 0.9),
             3: (0.4j, 2.2 * np.exp(1.0j))}
    oth = {k: (ref[k][0] * gains[k][0], ref[k][1] * gains[k][1]) for k in ref}
    a, b = _lines(t, f, ref) + 1e-3, _lines(t, f, oth) - 2e-3     # DC offsets do not matter
    feats = plane_ratio_features(a, b, FS, f).iloc[0]
    for k in (1, 2, 3):
        for d, axis in enumerate("xy"):
            g = gains[k][d]
            assert feats[f"plane_{axis}_{k}x_logmag"] == pytest.approx(math.log(abs(g)), abs=1e-6)
            assert feats[f"plane_{axis}_{k}x_cos"] == pytest.approx(g.real / abs(g), abs=1e-6)
            assert feats[f"plane_{axis}_{k}x_sin"] == pytest.approx(g.imag / abs(g), abs=1e-6)
    # a later start and a ten times larger, turned unbalance leave the ratios as they were
    turn = 10.0 * np.exp(1.3j)
    late = {k: (v[0] * turn ** k, v[1] * turn ** k) for k, v in ref.items()}
    late_o = {k: (v[0] * gains[k][0], v[1] * gains[k][1]) for k, v in late.items()}
    start = int(rng.integers(50, 500))
    moved = plane_ratio_features(_lines(t, f, late)[:, start:], _lines(t, f, late_o)[:, start:],
                                 FS, f).iloc[0]
    np.testing.assert_allclose(moved.to_numpy(), feats.to_numpy(), atol=1e-6)


def test_the_1x_ratio_of_a_simulated_rotor_is_its_linear_deflection_shape():
    """An unbalanced, fault-free lab rotor is linear: its journal / disk 1X ratio is that of
    the linearised model's unbalance response, at any speed."""
    wc = get_preset("lab").first_critical_speed
    recs = [make_record("lab", omega=r * wc, unbalance_e=20e-6) for r in (0.6, 1.3)]
    res = simulate_records(recs, fs=FS, duration_s=1.0)
    disk = res.signals[:, [CHANNELS.index("disk_x"), CHANNELS.index("disk_y")]]
    journal = res.signals[:, [CHANNELS.index("journal_x"), CHANNELS.index("journal_y")]]
    speeds = np.array([r["omega"] for r in recs]) / (2 * np.pi)
    feats = plane_ratio_features(disk, journal, FS, speeds, orders=[1])
    for i, rec in enumerate(recs):
        z = unbalance_response(parameter_row(rec))       # x1, y1 (journal), x2, y2 (disk)
        for d, axis in enumerate("xy"):
            expected = z[d] / z[2 + d]
            row = feats.iloc[i]
            got = math.exp(row[f"plane_{axis}_1x_logmag"]) * (
                row[f"plane_{axis}_1x_cos"] + 1j * row[f"plane_{axis}_1x_sin"])
            assert abs(got - expected) < 1e-6 * abs(expected), (i, axis, got, expected)


def test_an_absent_reference_line_and_a_short_record_give_nan():
    t = np.arange(4000) / FS
    f = 20.0
    ref = _lines(t, f, {1: (1.0, 1.0j)})                  # no 2X at the reference plane
    oth = _lines(t, f, {1: (0.5, 0.5j), 2: (0.1, 0.1j)})
    feats = plane_ratio_features(ref, oth, FS, f, orders=[1, 2]).iloc[0]
    assert np.isfinite(feats["plane_x_1x_logmag"])
    assert np.isnan(feats["plane_x_2x_logmag"]) and np.isnan(feats["plane_y_2x_cos"])
    short = plane_ratio_features(ref[:, :100], oth[:, :100], FS, f)   # 0.4 revolutions
    assert short.isna().all(axis=None)
    assert list(short.columns) == plane_ratio_names()


@pytest.mark.parametrize("kwargs, message", [
    ({"reference": np.zeros((3, 100))}, "reference must have shape"),
    ({"other": np.zeros((2, 99))}, "the same shape"),
    ({"speed_hz": 0.0}, "speed_hz must be positive"),
    ({"speed_hz": [20.0, 30.0]}, "one per record"),
    ({"orders": [1.3]}, "half orders"),
    ({"orders": []}, "half orders"),
    ({"orders": "2X"}, "orders must be"),
    ({"fs": -1.0}, "fs"),
])
def test_bad_arguments_are_clear_errors(kwargs, message):
    args = {"reference": np.ones((2, 100)), "other": np.ones((2, 100)), "fs": FS,
            "speed_hz": 20.0, **kwargs}
    with pytest.raises(ValueError, match=message):
        plane_ratio_features(**args)
    with pytest.raises(ValueError, match="finite"):
        plane_ratio_features(np.full((2, 100), np.nan), np.ones((2, 100)), FS, 20.0)


def test_two_plane_features_are_each_planes_columns_and_their_ratios():
    from rotorfault.features import extract_features
    from rotorfault.features.dataset import probe_pair
    from rotorfault.features.plane_ratios import SECOND_PLANE_PREFIX, two_plane_features

    rng = np.random.default_rng(1)
    t = np.arange(5000) / FS
    f = 24.0
    first = _lines(t, f, {1: (1e-5, 1e-5j), 2: (2e-7, 1e-7)})
    second = _lines(t, f, {1: (4e-6, 3e-6j), 2: (5e-7, -2e-7j)})
    sig = np.concatenate([first, second]) + 1e-8 * rng.normal(size=(4, t.size))
    feats = two_plane_features(sig, FS, f)
    one = extract_features(sig[:2], FS, speed=f)
    two = extract_features(sig[2:], FS, speed=f)
    assert list(feats.columns) == (list(one.columns)
                                   + [SECOND_PLANE_PREFIX + c for c in two.columns]
                                   + plane_ratio_names())
    np.testing.assert_array_equal(feats[list(one.columns)].to_numpy(), one.to_numpy())
    np.testing.assert_array_equal(feats[[SECOND_PLANE_PREFIX + c for c in two.columns]]
                                  .to_numpy(), two.to_numpy())
    assert math.exp(feats["plane_x_2x_logmag"].iloc[0]) == pytest.approx(2.5, rel=1e-2)
    with pytest.raises(ValueError, match="4, n_samples"):
        two_plane_features(sig[:3], FS, f)
    with pytest.raises(ValueError, match="speed is needed"):
        two_plane_features(sig, FS, None)
    with pytest.raises(ValueError, match="two different probe names"):
        probe_pair("disk+")


def test_steady_order_phasors_validate_their_arguments():
    from rotorfault.features.order_phasors import steady_order_phasors

    t = np.arange(2000) / FS
    sig = _lines(t, 25.0, {1: (1.0, 1.0j)})
    assert np.allclose(steady_order_phasors(sig, FS, np.int64(25), [1])[:, 0], [1.0, 1.0j])
    for bad in ([np.nan], [np.inf], [0.25], []):
        with pytest.raises(ValueError, match="half orders"):
            steady_order_phasors(sig, FS, 25.0, bad)
    for speed in (0.0, -3.0, float("nan"), True):
        with pytest.raises(ValueError, match="speed_hz"):
            steady_order_phasors(sig, FS, speed, [1])
    with pytest.raises(ValueError, match="finite"):
        steady_order_phasors(sig[0], FS, 25.0, [1])
    assert np.isnan(steady_order_phasors(sig[:, :300], FS, 25.0, [1])).all()   # 1.5 revs


def test_one_plane_rows_of_a_two_plane_table_are_each_planes_one_plane_table(tmp_path,
                                                                             tiny_table):
    """The one-plane model of a two-plane run trains on the two-plane table's planes as rows:
    they are exactly what a one-plane table of each probe holds."""
    import pandas as pd

    from rotorfault.features.dataset import dataset_features, one_plane_rows
    from rotorfault.simulate import generate_dataset
    from rotorfault.simulate.config import parse_config

    tiny_table["record"]["duration_s"] = 0.3            # enough revolutions for features
    ds = generate_dataset(tmp_path / "d", parse_config({**tiny_table, "n_records": 4}))
    pair = dataset_features(ds, probe="disk+journal")
    rows = one_plane_rows(pair, "disk+journal")
    expected = pd.concat([dataset_features(ds, probe="disk"),
                          dataset_features(ds, probe="journal")], ignore_index=True)
    assert list(rows.columns) == list(expected.columns)
    pd.testing.assert_frame_equal(rows, expected)
    machine_like = pair.assign(probe="ab")                      # a machine table: each plane
    named = one_plane_rows(machine_like, "a+b")                 # named in its probe column
    assert list(named["probe"]) == ["a"] * len(pair) + ["b"] * len(pair)
    with pytest.raises(ValueError, match="not two probe planes"):
        one_plane_rows(pair, "disk")
    with pytest.raises(ValueError, match="no plane2_"):
        one_plane_rows(expected, "disk+journal")
    with pytest.raises(ValueError, match="no record_id"):
        one_plane_rows(pair.drop(columns="record_id"), "disk+journal")
