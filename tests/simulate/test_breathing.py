"""Crack breathing rebuilt from a trajectory (physics.md 3.3 and the caveat of 3.5): a crack
breathes under the static sag and stays open or closed when a large whirl dominates."""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.simulate.breathing import crack_breathing_statistics, crack_opening
from rotorfault.simulate.config import parse_config
from rotorfault.simulate.dataset import generate_dataset, load_dataset
from rotorfault.simulate.records import make_record, simulate_records


class TestCrackOpening:
    def test_weight_reference_ignores_the_deflection(self):
        theta = np.linspace(0.0, 6.0, 50)
        d = np.random.default_rng(0).normal(size=(2, 50)) * 1e-5
        f = crack_opening(d, theta, reference="weight")
        np.testing.assert_allclose(f, 0.5 * (1.0 - np.sin(theta)), atol=1e-12)

    def test_response_reference_follows_the_deflection(self):
        theta = np.linspace(0.0, 6.0, 50)
        along = np.stack([np.cos(theta), np.sin(theta)]) * 1e-5
        np.testing.assert_allclose(crack_opening(along, theta), 1.0)
        np.testing.assert_allclose(crack_opening(-along, theta), 0.0, atol=1e-12)
        # a fixed downward sag under the rotating crack gives the weight-dominated breathing
        sag = np.tile([[0.0], [-1e-5]], (1, 50))
        np.testing.assert_allclose(crack_opening(sag, theta),
                                   crack_opening(sag, theta, reference="weight"), atol=1e-12)

    def test_switching_model_is_a_step(self):
        theta = np.array([0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi])   # crack up, left, down, right
        sag = np.tile([[0.0], [-1e-5]], (1, 4))
        f = crack_opening(sag, theta, model="switching")
        assert f[3] == pytest.approx(1.0, abs=0.02) and f[1] == pytest.approx(0.0, abs=0.02)
        assert f[0] == pytest.approx(0.5, abs=0.02)

    @pytest.mark.parametrize("kwargs, match", [
        ({"deflection": np.zeros((3, 4))}, "shape"),
        ({"crack_angle": np.zeros(5)}, "crack_angle"),
        ({"deflection": np.full((2, 4), np.nan)}, "finite"),
        ({"reference": "gravity"}, "reference"),
        ({"model": "hinge"}, "model"),
        ({"n_terms": 0}, "n_terms"),
        ({"exponent": -1.0}, "exponent"),
    ])
    def test_bad_arguments(self, kwargs, match):
        args = {"deflection": np.ones((2, 4)), "crack_angle": np.zeros(4), **kwargs}
        with pytest.raises(ValueError, match=match):
            crack_opening(**args)


def _opening(records, result, ids):
    t = np.arange(result.signals.shape[-1]) / result.fs
    out = []
    for k in ids:
        rec, q, facts = records[k], result.signals[k], result.facts[k]
        theta = rec["omega"] * (facts["t0_s"] + t) + rec["unbalance_phase"] + rec["crack_beta"]
        out.append(crack_opening(q[0:2] - q[2:4], theta))
    return np.array(out)


@pytest.fixture(scope="module")
def whirl_records():
    """Lab rotor at 3000 rpm (0.8 of its critical), crack a/R = 0.6 at four angles to the
    unbalance, with a 1 um and a 300 um eccentricity (orbit about 10 um and 2 mm against a
    69 um sag), plus the sound rotor with the large eccentricity."""
    betas = (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi)
    recs = [make_record("lab", speed_rpm=3000, crack=True, crack_depth=0.6, unbalance_e=e,
                        crack_beta=b, crack_reference="response")
            for e in (1e-6, 300e-6) for b in betas]
    recs.append(make_record("lab", speed_rpm=3000, unbalance_e=300e-6))
    res = simulate_records(recs, duration_s=0.2)
    assert all(f["status"] == "ok" for f in res.facts)
    return recs, res


class TestBreathingUnderWhirl:
    def test_sag_dominated_crack_breathes_fully(self, whirl_records):
        recs, res = whirl_records
        f = _opening(recs, res, range(4))
        # cosine breathing over whole revolutions: mean 1/2, std 1/(2 sqrt 2) = 0.354
        # (measured: means 0.496-0.518, std 0.352-0.353)
        np.testing.assert_allclose(f.mean(axis=1), 0.5, atol=0.03)
        assert np.all(f.std(axis=1) > 0.33)

    def test_large_whirl_holds_the_crack_open_or_closed(self, whirl_records):
        recs, res = whirl_records
        f = _opening(recs, res, range(4, 8))
        assert np.all(f.std(axis=1) < 0.1)     # measured 0.008-0.061; mean 0.992 / 0.008
        # below the critical the heavy spot leads the whirl by a small lag: the crack on the
        # unbalance side (beta = 0) stays open, the opposite one (beta = pi) stays closed
        assert f[0].mean() > 0.9 and f[2].mean() < 0.1

    def test_a_crack_held_closed_leaves_no_trace(self, whirl_records):
        recs, res = whirl_records
        sound = res.signals[8, :2]
        scale = np.ptp(sound)

        def deviation(k):
            return np.max(np.abs(res.signals[k, :2] - sound)) / scale

        # measured: 0.0007 closed (beta = pi: the sound rotor's orbit), 0.12 open (beta = 0)
        assert deviation(6) < 0.01
        assert deviation(4) > 10 * deviation(6)   # beta = 0, open: a softer shaft


def test_dataset_statistics(tmp_path, tiny_table):
    tiny_table.update(n_records=8, presets=["lab"])
    root = generate_dataset(tmp_path / "d", parse_config(tiny_table)).path
    ds = load_dataset(root)
    st = crack_breathing_statistics(ds)
    meta = ds.metadata.set_index("record_id").loc[st.index]
    cracked = meta["crack_depth"].to_numpy() > 0
    assert cracked.any() and (~cracked).any()
    assert np.all(st.loc[~cracked].to_numpy() == 0.0)
    assert np.all((st["crack_open_mean"] >= 0) & (st["crack_open_mean"] <= 1))
    assert np.all(st.loc[cracked, "crack_breathing"] > 0)
    assert st.equals(crack_breathing_statistics(ds, st.index.to_numpy()))
    with pytest.raises(ValueError, match="integer"):
        crack_breathing_statistics(ds, [0.5])
    for bad in (-1, len(ds)):
        with pytest.raises(ValueError, match="must lie in"):
            crack_breathing_statistics(ds, [bad])
