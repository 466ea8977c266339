"""Config validation: bad values fail before any work, naming the key and the range."""

from __future__ import annotations

import pytest

from rotorfault.simulate.config import ConfigError, load_config, parse_config


def test_builtin_default_config_is_valid():
    cfg = load_config()
    assert cfg.n_records % 32 == 0 and set(cfg.presets) == {"lab", "seed001"}


@pytest.mark.parametrize(
    ("patch", "message"),
    [
        ({"overrides": {"m2": -1.0}}, r"overrides\.m2=-1 is outside the allowed range \(0, inf\)"),
        ({"overrides": {"rub_stiffness": 0.0}}, r"overrides\.rub_stiffness=0"),
        ({"overrides": {"unbalance_e": 1e-5}}, r"'unbalance_e' is drawn by the sampler"),
        ({"overrides": {"crack_reference": "sideways"}}, r"crack_reference='sideways' is not"),
        ({"randomise": {"omega": [0.9, 1.1]}}, r"'omega' cannot be randomised here \(the sampler"),
        ({"randomise": {"poisson": [1.5, 2.0]}}, r"randomise gives an invalid lab rotor: "
                                                 r"poisson=.* is outside"),
        ({"crack": {"reference": "sag"}}, r"crack\.reference='sag' is not one of weight, response"),
        ({"presets": ["nope"]}, r"unknown preset 'nope'; valid: .*lab"),
        ({"crack": {"depth": [0.2, 1.5]}}, r"crack\.depth\[1\]=1\.5 is outside .*\(0, 1\]"),
        ({"record": {"fs_hz": 1000.0}}, r"fs_hz=1000 is too low: the 10X line"),
        ({"seed": -3}, r"seed=-3 is outside"),
        ({"n_records": 2.5}, r"n_records must be an integer"),
        ({"speed": {"ratio": [2.0, 1.0]}}, r"speed\.ratio: low 2 exceeds high 1"),
        ({"speed": {"ratio": [1, 2], "rpm": [1, 2]}}, r"exactly one of ratio, rpm, rad_s"),
        ({"colour": "red"}, r"unknown config key 'colour'"),
        ({"unbalance": {"healthy_grade_mm_s": [1, 20]}}, r"healthy_grade_mm_s must lie below"),
        ({"fluid": {"liquids": ["honey"]}}, r"unknown liquid 'honey'"),
        ({"randomise": {"mass": [0.9, 1.1]}}, r"'mass' cannot be randomised here; valid: "),
        ({"speed": {"ratio": [0.6, 1.2], "bands": ["fast"]}},
         r"speed\.bands: unknown speed band 'fast'; valid: below, near, above"),
        ({"speed": {"ratio": [0.6, 1.2], "bands": ["above"]}},
         r"speed\.bands: band 'above' \(speed ratio 1\.2 to inf\) lies outside speed\.ratio"),
        ({"speed": {"ratio": [0.6, 1.2], "bands": ["near", "near"]}},
         r"speed\.bands must be a non-empty list of distinct band names"),
        ({"speed": {"lab": {"rpm": [1000, 3000], "bands": []}}},
         r"speed\.lab\.bands must be a non-empty list"),
    ],
)
def test_bad_config_values_raise_one_clear_line(tiny_table, patch, message):
    tiny_table.update(patch)
    with pytest.raises(ConfigError, match=message) as info:
        parse_config(tiny_table)
    assert "\n" not in str(info.value)


def test_missing_or_malformed_config_file(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("seed = = 3")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(bad)


def test_fingerprint_changes_with_the_config(tiny_table):
    a = parse_config(tiny_table).fingerprint()
    tiny_table["seed"] = 8
    assert parse_config(tiny_table).fingerprint() != a


def test_fingerprint_and_draws_do_not_depend_on_key_order(tiny_table):
    from rotorfault.simulate.sampling import sample_scenario

    tiny_table["randomise"] = {"k0": [0.8, 1.25], "m2": [0.9, 1.1]}
    a = parse_config(tiny_table)
    tiny_table["randomise"] = {"m2": [0.9, 1.1], "k0": [0.8, 1.25]}
    b = parse_config(tiny_table)
    assert a.fingerprint() == b.fingerprint()
    assert sample_scenario(a, 3).record == sample_scenario(b, 3).record


def test_choice_overrides_reach_the_records(tiny_table):
    from rotorfault.simulate.sampling import sample_scenario

    tiny_table["overrides"]["bearing_type"] = "oil_film"
    cfg = parse_config(tiny_table)
    assert sample_scenario(cfg, 0).record["bearing_type"] == "oil_film"


def test_speed_bands_default_to_those_the_range_reaches():
    from rotorfault.simulate.config import SPEED_BANDS, speed_band

    cfg = load_config()
    assert cfg.speed_rule("lab").bands == ("below", "near", "above")
    # 300-1500 rad/s against seed001's first critical (278 rad/s): near (from 300) and above
    assert cfg.speed_rule("seed001").bands == ("near", "above")
    assert parse_config({"speed": {"ratio": [0.9, 1.3]}}).speed_rule("lab").bands == (
        "near", "above")
    assert [speed_band(r) for r in (0.0, 0.79, 0.8, 1.2)] == ["below", "below", "near", "above"]
    assert [name for _, _, name in SPEED_BANDS] == ["below", "near", "above"]


def test_listed_bands_are_kept_in_speed_order_and_in_the_fingerprint(tiny_table):
    tiny_table["speed"] = {"ratio": [0.6, 1.2], "bands": ["near", "below"]}
    a = parse_config(tiny_table)
    assert a.speed_rule("lab").bands == ("below", "near")
    tiny_table["speed"]["bands"] = ["near"]
    b = parse_config(tiny_table)
    assert b.speed_rule("lab").bands == ("near",) and a.fingerprint() != b.fingerprint()


def test_a_shared_absolute_range_gets_bands_per_preset():
    # 300-400 rad/s: near for lab (first critical 361 rad/s), near and above for seed001
    cfg = parse_config({"speed": {"rad_s": [300.0, 400.0]}})
    assert cfg.speed_rule("lab").bands == ("near",)
    assert cfg.speed_rule("seed001").bands == ("near", "above")
