"""``rotorfault simulate --machine FILE``: steady records and run-ups of a described machine to
CSV, the flags on the machine's fault tables, and clear refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rotorfault.features import bode_table
from rotorfault.pipelines.cli import main
from rotorfault.simulate.fe_linear import critical_speeds
from rotorfault.simulate.fe_rotor import build_fe_rotor
from rotorfault.simulate.machine_file import load_machine

LAB_FILE = str(Path(__file__).resolve().parents[2] / "examples" / "lab_rig.toml")


def test_machine_run_up_csv_peaks_at_the_machines_critical(tmp_path, capsys):
    """A slow run-up of the lab rig's description through its first critical: the CSV's 1X
    Bode peak (read back from the file's speed column) lies within 2 % of the machine's
    linear critical speed."""
    crit_rpm = critical_speeds(build_fe_rotor(load_machine(LAB_FILE)), 600.0,
                               n_modes=2)[0].rpm
    lo, hi = round(0.8 * crit_rpm), round(1.2 * crit_rpm)
    out = tmp_path / "run.csv"
    rc = main(["simulate", "--machine", LAB_FILE, "--run-up", f"{lo}:{hi}", "--ramp-s", "6",
               "--unbalance-um", "5", "--fs", "2000", "--keyphasor", "--transient", "0.3",
               "--out", str(out)])
    assert rc == 0
    assert f"machine 'lab rig', probe disk, run-up {lo} -> {hi} rpm" in capsys.readouterr().out
    df = pd.read_csv(out)
    assert list(df.columns) == ["t", "x", "y", "speed_rpm", "keyphasor"]
    np.testing.assert_allclose(df["speed_rpm"], lo + (hi - lo) / 6.0 * df["t"], rtol=1e-9)
    table = bode_table(df["x"].to_numpy(), 2000.0, speed_hz=df["speed_rpm"].to_numpy() / 60,
                       orders=[1])
    peak_rpm = 60 * table.speed_hz[np.argmax(table.amplitude[:, 0])]
    assert abs(peak_rpm - crit_rpm) / crit_rpm < 0.02
    assert df["y"].mean() < -20e-6                     # the disk hangs below the bearing line


def test_machine_steady_record_with_faults_and_noise(tmp_path, capsys):
    clean, noisy = tmp_path / "c.csv", tmp_path / "n.csv"
    base = ["simulate", "--machine", LAB_FILE, "--speed-rpm", "3000", "--duration", "0.2",
            "--fs", "5000", "--crack-depth", "0.6", "--rub-clearance-um", "80"]
    assert main([*base, "--out", str(clean)]) == 0
    said = capsys.readouterr().out
    contact = float(said.split("contact fraction ")[1].split(",")[0])
    assert contact > 0.05                      # 80 um from the bearing line: the disk touches
    assert main([*base, "--snr", "10", "--seed", "3", "--out", str(noisy)]) == 0
    c, n = pd.read_csv(clean), pd.read_csv(noisy)
    assert list(c.columns) == ["t", "x", "y"] and len(c) == 1000
    ratio = np.var(c["x"] - c["x"].mean()) / np.var(n["x"] - c["x"])
    assert 5 < ratio < 20                              # 10 dB of white noise on the probe
    # a crack makes 2X: the faulty record carries more 2X than a healthy one
    healthy = tmp_path / "h.csv"
    assert main(["simulate", "--machine", LAB_FILE, "--speed-rpm", "3000", "--duration",
                 "0.2", "--fs", "5000", "--out", str(healthy)]) == 0
    h = pd.read_csv(healthy)

    def two_x(x):
        spec = np.abs(np.fft.rfft(x - x.mean()))
        return spec[2 * 10]                            # 0.2 s: bin k is 5 k Hz; 2X = 100 Hz

    assert two_x(c["x"].to_numpy()) > 10 * two_x(h["x"].to_numpy())


@pytest.mark.parametrize(("args", "message"), [
    (["--preset", "lab"], "exactly one of --preset NAME or --machine FILE"),
    (["--bearing", "linear"], "--bearing describes a preset's rotor"),
    (["--fluid-density", "900", "--fluid", "water"], "--fluid-density describes a preset"),
    (["--probe", "journal"], "--probe 'journal' is not a probe of 'lab rig'; valid: disk"),
    (["--crack-position-m", "0.1"], "--crack-position-m needs --crack-depth"),
    (["--crack-coupling", "diagonal"], "--crack-coupling needs --crack-depth"),
    (["--crack-depth", "1.5"], "--crack-depth=1.5 (a/R) must lie in (0, 1]"),
    (["--crack-depth", "0.5", "--crack-position-m", "9"], "crack_position=9.0 m must lie"),
    (["--rub-stiffness", "1e6"], "--rub-stiffness needs --rub-clearance-um"),
    (["--unbalance-um", "-3"], "--unbalance-um=-3.0 must be >= 0"),
    (["--fluid", "glycerol"], "--fluid 'glycerol' is not a medium of 'lab rig'"),
])
def test_bad_machine_input_exits_2_with_one_line(tmp_path, capsys, args, message):
    out = tmp_path / "x.csv"
    rc = main(["simulate", "--machine", LAB_FILE, "--speed-rpm", "3000", *args,
               "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert message in err and err.count("\n") == 1, err
    assert not out.exists()


def test_machine_without_a_fault_table_refuses_its_flag(tmp_path, capsys):
    bare = tmp_path / "bare.toml"
    text = Path(LAB_FILE).read_text()
    start = text.index("[faults.looseness]")
    end = text.index("[faults.fluid]")
    bare.write_text(text[:start] + text[end:])
    rc = main(["simulate", "--machine", str(bare), "--speed-rpm", "3000",
               "--looseness-gap-um", "20", "--out", str(tmp_path / "x.csv")])
    assert rc == 2
    assert "--looseness-gap-um needs a [faults.looseness] table" in capsys.readouterr().err


def test_preset_probe_and_crack_position_are_checked(tmp_path, capsys):
    rc = main(["simulate", "--preset", "lab", "--speed-rpm", "3000", "--probe", "z",
               "--out", str(tmp_path / "x.csv")])
    assert rc == 2
    assert "--probe 'z' is not a probe plane of a preset; valid: disk, journal, housing" in (
        capsys.readouterr().err)
    rc = main(["simulate", "--preset", "lab", "--speed-rpm", "3000", "--crack-depth", "0.3",
               "--crack-position-m", "0.2", "--out", str(tmp_path / "x.csv")])
    assert rc == 2 and "--crack-position-m applies to --machine" in capsys.readouterr().err
    rc = main(["simulate", "--preset", "lab", "--speed-rpm", "3000", "--crack-depth", "0.3",
               "--crack-coupling", "diagonal", "--out", str(tmp_path / "x.csv")])
    assert rc == 2 and "--crack-coupling applies to --machine" in capsys.readouterr().err


def test_crack_coupling_flag_makes_the_machines_2x_planar(tmp_path):
    """--crack-coupling diagonal drops the cracked stiffness' cross term: away from the 2X
    resonance the weight's 2X no longer whirls forward; the flag's choices are the law's."""
    from rotorfault.simulate.crack import CRACK_COUPLINGS

    whirl = {}
    for coupling in CRACK_COUPLINGS:
        out = tmp_path / f"{coupling}.csv"
        assert main(["simulate", "--machine", LAB_FILE, "--speed-rpm", "1200", "--duration",
                     "1", "--fs", "2000", "--crack-depth", "0.8", "--crack-coupling", coupling,
                     "--transient", "1", "--out", str(out)]) == 0
        df = pd.read_csv(out)
        t, z = df["t"].to_numpy(), (df["x"] + 1j * df["y"]).to_numpy()
        z = z - z.mean()
        w = 2 * np.pi * 2 * 1200 / 60                  # 2X; 1 s holds whole revolutions
        whirl[coupling] = (abs(np.mean(z * np.exp(-1j * w * t))),
                           abs(np.mean(z * np.exp(1j * w * t))))
    (fw_full, bw_full), (fw_diag, bw_diag) = whirl["full"], whirl["diagonal"]
    assert bw_full < 0.3 * fw_full
    assert 0.7 * fw_diag < bw_diag < 1.4 * fw_diag


def _nonsynchronous_share(x: np.ndarray, fs: float, speed_hz: float) -> float:
    """Share of a signal's variance left after a least-squares fit of the mean and the
    shaft orders 1X-10X: what is not periodic with the shaft (a start transient)."""
    t = np.arange(x.size) / fs
    cols = [np.ones_like(t)] + [f(2 * np.pi * k * speed_hz * t) for k in range(1, 11)
                                for f in (np.cos, np.sin)]
    basis = np.stack(cols, axis=1)
    resid = x - basis @ np.linalg.lstsq(basis, x, rcond=None)[0]
    return float(np.var(resid) / np.var(x - x.mean()))


def test_an_undamped_machine_is_simulated_with_assumed_damping(tmp_path, capsys,
                                                              undamped_two_disk_rig):
    """The built-in two-disk rig without its bearing damping (the book's rotor): the record
    gets the assumed modal damping, says so, and settles; the description as written would
    keep its cracked start ringing through the window."""
    from rotorfault.simulate.machine_file import builtin_machine
    from rotorfault.simulate.machine_records import simulate_machine_records
    from rotorfault.simulate.machine_sampling import ASSUMED_DAMPING_RATIO

    rig = undamped_two_disk_rig
    out = tmp_path / "r.csv"
    assert main(["simulate", "--machine", str(rig), "--speed-rpm", "1500", "--duration", "1",
                 "--fs", "5120", "--crack-depth", "0.6", "--unbalance-um", "20",
                 "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "'two-disk rig' is too lightly damped to simulate as described" in err
    assert f"modal damping ratio of {ASSUMED_DAMPING_RATIO:.1%}" in err
    x = pd.read_csv(out)["y"].to_numpy()
    settled = _nonsynchronous_share(x, 5120.0, 25.0)
    # the same cracked record of the description as written, from the same warm start
    from rotorfault.pipelines.machine_command import load_machine_spec
    from rotorfault.simulate.machine_reduction import MachineRecord

    undamped = load_machine_spec(str(rig))
    assert undamped != builtin_machine()
    rec = MachineRecord(omega=1500 * np.pi / 30, unbalance=tuple(d.mass * 20e-6 for d in
                                                                undamped.disks),
                        unbalance_phase=(0.0, 0.0), crack_depth=0.3, crack_position=0.75)
    res = simulate_machine_records(undamped, [rec], fs=5120.0, duration_s=1.0)
    ringing = _nonsynchronous_share(res.signals[0, 1], 5120.0, 25.0)
    assert settled < 1e-3 < ringing
