"""``rotorfault run --machine`` end to end on a tiny config, and scoring with the machine
model: its card records the machine, and it refuses a probe it does not know."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rotorfault.pipelines.cli import main
from rotorfault.pipelines.csv_io import write_record_csv
from rotorfault.simulate.dataset import load_dataset

LAB = Path(__file__).resolve().parents[2] / "examples" / "lab_rig.toml"
TINY = """
[generate]
n_records = 48
shard_size = 24
max_attempts = 2
[generate.record]
duration_s = 0.3
fs_hz = 5120.0
transient_s = 0.2
[test]
n_records = 16
[features]
train_snr_db = [20.0, 40.0]
train_snr_draws = 2
[train.feature]
max_iter = 30
[evaluate]
snr_db = [20, "clean"]
[transient]                # run-ups of the same scenarios: 1 s ramps at 2 kHz
n_records = 24
test_n_records = 12
ramp_s = 1.0
fs_hz = 2000.0
"""


@pytest.fixture(scope="module")
def machine_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("machine_run")
    cfg = root / "tiny.toml"
    cfg.write_text(TINY)
    out = root / "run"
    assert main(["run", "--machine", str(LAB), "--config", str(cfg), "--out", str(out)]) == 0
    return out


def test_machine_run_writes_a_model_of_that_machine(machine_run):
    card = json.loads((machine_run / "model" / "card.json").read_text())
    trained = card["trained_on"]
    assert trained["machine"] == "lab rig" and trained["probes"] == ["disk"]
    assert trained["default_probe"] == "disk" and len(trained["machine_hash"]) == 16
    assert trained["n_rows"] == 3 * trained["n_records"]       # two SNR draws and a clean copy
    assert card["label_names"] == ["unbalance", "crack", "rub", "looseness"]
    assert "probe_disk" in card["feature_columns"] and "fluid" in card["feature_columns"]
    metrics = json.loads((machine_run / "metrics.json").read_text())
    assert metrics["machine"]["name"] == "lab rig"
    assert metrics["labels"] == ["unbalance", "crack", "rub", "looseness"]
    assert metrics["n_train"] >= 40 and (machine_run / "report.html").exists()
    test = load_dataset(machine_run / "data" / "test")
    assert test.machine == "lab rig" and test.channels == ("disk_x", "disk_y")
    # the test set carries each present fault's twin: d' per label, PoD contract keys
    vis = metrics["visibility"]
    assert set(vis["labels"]) <= {"crack", "rub", "looseness"} and vis["labels"]
    for res in vis["labels"].values():
        assert {"a90", "false_alarm_rate", "pod_curve"} <= set(res)
    meta = test.metadata[test.metadata["good"]]
    cracked = meta[meta["crack"] == 1]
    assert cracked["effect_energy_crack_disk_x"].notna().all()
    assert meta.loc[meta["crack"] == 0, "effect_energy_crack"].isna().all()


def test_score_with_the_machine_model_and_its_probes(machine_run, tmp_path, capsys):
    test = load_dataset(machine_run / "data" / "test")
    rid = int(test.good[0])
    sig = test.signals(rid)[0]
    csv = tmp_path / "one.csv"
    write_record_csv(csv, test.time, sig[0], sig[1], keyphasor=test.keyphasor(rid))
    out = tmp_path / "res.json"
    assert main(["score", str(machine_run / "model"), str(csv), "--out", str(out)]) == 0
    result = json.loads(out.read_text())["results"][0]
    assert result["ok"] and result["probe"] == "disk"
    assert set(result["proba"]) == {"unbalance", "crack", "rub", "looseness"}
    capsys.readouterr()
    assert main(["score", str(machine_run / "model"), str(csv), "--probe", "bearing"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "not a probe of machine 'lab rig'" in err


def test_machine_run_trains_a_transient_model_of_that_machine(machine_run, tmp_path, capsys):
    card = json.loads((machine_run / "model_transient" / "card.json").read_text())
    assert card["kind"] == "transient"
    trained = card["trained_on"]
    assert trained["machine"] == "lab rig" and trained["probes"] == ["disk"]
    assert trained["probe"] == "disk" and trained["fs_hz"] == 2000.0
    section = json.loads((machine_run / "metrics.json").read_text())["transient"]
    assert section["presets"] == ["lab rig"] and section["n_train"] >= 15
    assert set(section["transient_model"]["per_label"]) == {"unbalance", "crack", "rub",
                                                            "looseness"}
    train = load_dataset(machine_run / "data" / "transient_train")
    assert train.transient and train.machine == "lab rig" and train.n_samples == 2000
    report = (machine_run / "report.html").read_text()
    assert "times the machine's (nominal) first critical" in report    # the section's facts
    assert "machine &#x27;lab rig&#x27;" in report                      # (name HTML-escaped)
    # a run-up CSV of the machine made by simulate --machine is read as a transient
    csv = tmp_path / "runup.csv"
    lo, hi = (round(train.metadata[c].iloc[0] * 60 / (2 * 3.141592653589793))
              for c in ("profile_omega_start", "profile_omega_end"))
    assert main(["simulate", "--machine", str(LAB), "--run-up", f"{lo}:{hi}", "--ramp-s", "1",
                 "--fs", "2500", "--crack-depth", "0.8", "--out", str(csv)]) == 0
    out = tmp_path / "res.json"
    assert main(["score", str(machine_run / "model_transient"), str(csv), "--out",
                 str(out)]) == 0
    result = json.loads(out.read_text())["results"][0]
    assert result["ok"] and result["mode"] == "transient" and result["probe"] == "disk"
    capsys.readouterr()
    assert main(["score", str(machine_run / "model_transient"), str(csv), "--probe",
                 "bearing"]) == 2
    assert "not a probe of machine 'lab rig'" in capsys.readouterr().err


def test_a_run_directory_scores_each_file_with_the_model_it_needs(machine_run, tmp_path):
    from rotorfault.pipelines.score import resolve_model_paths, score_files

    steady_path, transient_path = resolve_model_paths(machine_run)
    assert Path(steady_path).name == "model" and Path(transient_path).name == "model_transient"
    test = load_dataset(machine_run / "data" / "test")
    rid = int(test.good[0])
    sig = test.signals(rid)[0]
    steady_csv = tmp_path / "steady.csv"
    write_record_csv(steady_csv, test.time, sig[0], sig[1], keyphasor=test.keyphasor(rid))
    ramps = load_dataset(machine_run / "data" / "transient_train")
    assert main(["export-csv", str(ramps.path), "--out", str(tmp_path / "ramps"),
                 "--keyphasor"]) == 0
    ramp_csv = next(p for p in sorted((tmp_path / "ramps").glob("*.csv"))
                    if p.name != "labels.csv")
    both = score_files(machine_run, [steady_csv, ramp_csv])
    assert [r.mode for r in both] == ["steady", "transient"]
    assert [Path(r.model).name for r in both] == ["model", "model_transient"]
    alone = score_files(machine_run / "model_transient", [ramp_csv])[0]
    assert alone.proba == both[1].proba                # the same model, the same reading
    # a given speed says the file is steady: the steady model reads both
    given = score_files(machine_run, [steady_csv], rpm=float(test.metadata["speed_rpm"][0]))
    assert Path(given[0].model).name == "model"
    with pytest.raises(ValueError, match="nor a run directory"):
        resolve_model_paths(tmp_path)


def test_an_unstable_machine_is_refused_before_any_work(tmp_path, capsys):
    bearings = "".join(f"""
[[bearing]]
name = "{n}"
position = {p}
type = "oil_film"
radius = 0.025
length = 0.012
clearance = 0.11e-3
viscosity = 0.02
""" for n, p in (("a", 0.0), ("b", 0.5)))
    rig = tmp_path / "whirling.toml"
    rig.write_text(f"""name = "oil whip rig"
[material]
youngs_modulus = 2.1e11
density = 7850
[[shaft]]
length = 0.5
outer_diameter = 0.05
[[disk]]
name = "d"
position = 0.25
mass = 30.0
polar_inertia = 0.15
diametral_inertia = 0.08
{bearings}
[[probe]]
name = "d"
position = 0.25
[operation]
speed_rpm = [6000, 14000]       # the film goes unstable near 10,000 rpm
max_service_rpm = 14000
""")
    out = tmp_path / "run"
    assert main(["run", "--machine", str(rig), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "'oil whip rig' is unstable from" in err and "mode" in err and not out.exists()


def test_an_undamped_machine_is_simulated_with_assumed_damping(tmp_path, capsys,
                                                              undamped_two_disk_rig):
    rig = undamped_two_disk_rig
    cfg = tmp_path / "fast.toml"
    cfg.write_text("""
[generate]
n_records = 6
shard_size = 6
[generate.record]
duration_s = 0.3
fs_hz = 5120.0
[generate.uncertainty]
assumed_damping = [0.05, 0.1]     # heavier than the default 1-3 %: settles fast
""")
    out = tmp_path / "data"
    assert main(["generate", "--machine", str(rig), "--config", str(cfg), "--out",
                 str(out)]) == 0
    err = capsys.readouterr().err
    assert "'two-disk rig' is too lightly damped to simulate as described: mode" in err
    assert "0.00% of critical damping" in err and "5.0%-10.0%" in err
    meta = load_dataset(out).metadata
    assert meta["good"].all()
    assert meta["modal_damping"].between(0.05, 0.1).all() and meta["modal_damping"].nunique() == 6
    # the same rotor with its own damping (the built-in copy) uses it and assumes none
    from rotorfault.simulate.machine_file import builtin_machine
    from rotorfault.simulate.machine_sampling import MachineGenerationConfig, run_damping_note

    assert run_damping_note(MachineGenerationConfig(machine=builtin_machine())) is None
    cfg.write_text(cfg.read_text().replace("[0.05, 0.1]", "[0.05, 0.6]"))
    assert main(["generate", "--machine", str(rig), "--config", str(cfg), "--out",
                 str(tmp_path / "bad")]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "generate.uncertainty.assumed_damping[1]=0.6 must be a number > 0 and <= 0.5" in err
    assert not (tmp_path / "bad").exists()


def test_a_damped_machine_run_assumes_no_damping(machine_run):
    meta = load_dataset(machine_run / "data" / "test").metadata
    assert (meta["modal_damping"] == 0.0).all()


def test_a_machine_run_config_may_read_two_of_its_probes_at_once(tmp_path):
    """features.probe joins two of the description's probes with '+'; a probe it lacks, or
    the same probe twice, is one clear error naming the key."""
    from rotorfault.pipelines.run import (
        _machine_card,
        _model_columns,
        _other_probe,
        resolve_run_config,
    )
    from rotorfault.simulate.config import ConfigError

    rig = tmp_path / "two_probes.toml"
    rig.write_text(LAB.read_text().replace(
        '[[probe]]\nname = "disk"\nposition = 0.16\n',
        '[[probe]]\nname = "disk"\nposition = 0.16\n\n[[probe]]\nname = "left"\nposition = 0.05\n'))
    cfg_file = tmp_path / "pair.toml"
    cfg_file.write_text(TINY.split("[transient]")[0].replace(
        "[features]\n", '[features]\nprobe = "disk+left"\n'))
    cfg = resolve_run_config(cfg_file, machine=rig)
    assert cfg.probe == "disk+left" and _other_probe(cfg) is None
    assert _model_columns(cfg) is None                     # a machine: every column
    assert _machine_card(cfg)["default_probe"] == "disk"    # a file holds one probe plane
    for bad in ("disk+right", "disk+disk"):
        cfg_file.write_text(cfg_file.read_text().replace(cfg.probe, bad))
        with pytest.raises(ConfigError, match="features.probe"):
            resolve_run_config(cfg_file, machine=rig)
        cfg_file.write_text(cfg_file.read_text().replace(bad, "disk+left"))


def test_a_two_probe_machine_run_scores_each_file_with_the_planes_it_holds(tmp_path,
                                                                          monkeypatch):
    """A machine run of two of its probes at once ("disk+left") also trains its one-plane
    model of those two probes: a file of both planes is read by the two-plane model, a file
    of one by the one-plane model as the probe given (the probe context columns say which),
    and a probe outside the pair is refused in one line."""
    import numpy as np

    from rotorfault.pipelines.score import load_scoring_model, score_file, score_files

    rig = tmp_path / "three_probes.toml"
    rig.write_text(LAB.read_text().replace(
        '[[probe]]\nname = "disk"\nposition = 0.16\n',
        '[[probe]]\nname = "disk"\nposition = 0.16\n\n[[probe]]\nname = "left"\n'
        'position = 0.05\n\n[[probe]]\nname = "right"\nposition = 0.27\n'))
    cfg = tmp_path / "pair.toml"
    cfg.write_text(TINY.split("[transient]")[0].replace(
        "[features]\n", '[features]\nprobe = "disk+left"\ndenoise = "none"\n').replace(
        "[train.feature]", '[train]\nmodels = ["feature"]\n\n[train.feature]'))
    out = tmp_path / "run"
    assert main(["run", "--machine", str(rig), "--config", str(cfg), "--out", str(out)]) == 0
    sm = load_scoring_model(out / "model")
    one = sm.one_plane
    assert sm.planes == 2 and one is not None and one.planes == 1
    assert one.probes == sm.probes == ("disk", "left") and one.default_probe == "disk"
    assert {"probe_disk", "probe_left", "probe_right"} <= set(one.model.feature_names_in_)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["models"]["feature_one_plane"]["other_probe"]["probe"] == "left"
    from rotorfault.models.training import evaluate_model

    again = evaluate_model(out / "model" / "one_plane", out / "data" / "test", snrs=[20.0],
                           rows=True)
    assert again["exact_match"] == pytest.approx(   # read on its first probe, as the run did
        metrics["models"]["feature_one_plane"]["by_snr"]["raw"]["20"])
    rows = again["rows"]                             # the scored rows behind that figure
    labels = ["unbalance", "crack", "rub", "looseness"]
    exact = np.all([rows[f"true_{k}"] == rows[f"call_{k}"] for k in labels], axis=0)
    assert len(rows) == again["n"] and set(rows["snr_db"]) == {20.0}
    assert exact.mean() == pytest.approx(again["exact_match"])
    test = load_dataset(out / "data" / "test")
    rid = int(test.good[0])
    sig = test.signals(rid, channels=["disk_x", "disk_y", "left_x", "left_y"])[0]
    speed = float(test.metadata.set_index("record_id").loc[rid, "speed_rpm"])
    both = tmp_path / "both.csv"
    write_record_csv(both, test.time, sig[0], sig[1], second_plane=(sig[2], sig[3]))
    left = tmp_path / "left.csv"
    write_record_csv(left, test.time, sig[2], sig[3])
    res = score_file(sm, both, rpm=speed)
    assert res.ok and res.planes == 2 and res.model == str(out / "model")
    with pytest.raises(ValueError, match="not a probe of machine"):
        score_file(sm, both, rpm=speed, probe="right")      # it reads disk and left only
    seen = []                                               # what the one-plane model reads
    read = one.model.predict_proba
    monkeypatch.setattr(one.model, "predict_proba", lambda X: (seen.append(X), read(X))[1])
    as_left = score_file(sm, left, rpm=speed, probe="left")
    assert as_left.ok and as_left.planes == 1 and as_left.probe == "left"
    assert as_left.model == str(out / "model" / "one_plane")
    context = seen[0][["probe_disk", "probe_left", "probe_right"]].to_numpy()  # (then evidence)
    np.testing.assert_array_equal(context, [[0.0, 1.0, 0.0]] * len(context))
    seen.clear()
    as_disk = score_file(sm, left, rpm=speed)               # the default probe: disk
    assert as_disk.probe == "disk" and seen[0]["probe_disk"].eq(1.0).all()
    with pytest.raises(ValueError, match="not a probe of machine"):
        score_files(out, [left], rpm=speed, probe="right")   # the pair's model does not know it


def test_a_machine_run_config_takes_training_twins(tmp_path):
    from rotorfault.pipelines.run import resolve_run_config

    plain = tmp_path / "plain.toml"
    plain.write_text(TINY.split("[transient]")[0])
    twins = tmp_path / "twins.toml"
    twins.write_text(plain.read_text().replace(
        "[train.feature]", "[train]\ntwins = true\n\n[train.feature]"))
    assert resolve_run_config(twins, machine=LAB).train_twins
    assert not resolve_run_config(plain, machine=LAB).train_twins
    assert resolve_run_config(None, machine=LAB).train_twins    # the built-in machine config
