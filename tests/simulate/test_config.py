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
