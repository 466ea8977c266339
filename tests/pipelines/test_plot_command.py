"""``rotorfault plot``: each rotordynamic plot of a synthetic run-up CSV, and bad files (exit 2).

The run-up is the analytic steady-state response of a single-DOF rotor swept through its
critical (not the simulator), written in the CSV format of ``rotorfault simulate --run-up``.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.pipelines.cli import main
from rotorfault.pipelines.plot_command import read_transient_csv

PNG = b"\x89PNG\r\n\x1a\n"
FS = 2000.0
#: Natural frequency of the synthetic rotor (Hz): 1800 rpm.
FN = 30.0


def _run_up(duration: float = 6.0, zeta: float = 0.05):
    t = np.arange(int(duration * FS)) / FS
    f0, f1 = 0.5 * FN, 1.5 * FN
    sp = f0 + (f1 - f0) * t / duration
    theta = 2 * np.pi * (f0 * t + 0.5 * (f1 - f0) / duration * t**2)
    r = sp / FN
    amp = 50e-6 * r**2 / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
    lag = np.arctan2(2 * zeta * r, 1 - r**2)
    x = amp * np.cos(theta - lag) + 2e-6 * np.cos(2 * theta)
    y = amp * np.sin(theta - lag)
    kp = (np.mod(theta, 2 * np.pi) < np.radians(10)).astype(float)
    return t, x, y, 60.0 * sp, kp


def _write(path, columns: dict[str, np.ndarray]):
    np.savetxt(path, np.column_stack(list(columns.values())), delimiter=",",
               header=",".join(columns), comments="", fmt="%.9g")
    return path


@pytest.fixture(scope="module")
def run_up_csv(tmp_path_factory):
    t, x, y, rpm, kp = _run_up()
    root = tmp_path_factory.mktemp("plot")
    return {"speed": _write(root / "runup.csv", {"t": t, "x": x, "y": y, "speed_rpm": rpm}),
            "keyphasor": _write(root / "kp.csv", {"t": t, "x": x, "y": y, "keyphasor": kp}),
            "neither": _write(root / "bare.csv", {"t": t, "x": x, "y": y})}


@pytest.mark.parametrize(("kind", "extra"), [
    ("waterfall", ["--max-order", "3"]),
    ("fullspectrum", []),
    ("bode", ["--orders", "1", "2"]),
    ("polar", []),
    ("orbit", ["--speeds-rpm", "1200", "1800", "2400"]),
])
def test_plot_writes_a_png(run_up_csv, tmp_path, capsys, kind, extra):
    out = tmp_path / f"{kind}.png"
    assert main(["plot", kind, str(run_up_csv["speed"]), "--out", str(out), *extra]) == 0
    assert out.read_bytes()[:8] == PNG and out.stat().st_size > 10_000
    assert [p.name for p in tmp_path.iterdir()] == [out.name]        # no temporary left
    said = capsys.readouterr().out
    assert f"wrote {out}" in said and "speed from speed_rpm" in said


def test_bode_finds_the_critical_and_a_keyphasor_file_works(run_up_csv, tmp_path, capsys):
    out = tmp_path / "bode.png"
    assert main(["plot", "bode", str(run_up_csv["keyphasor"]), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "speed from keyphasor" in said and out.read_bytes()[:8] == PNG
    # "1X peaks x: 1802 rpm (AF 9.9); y: ..."
    rpm = float(said.split("1X peaks x: ")[1].split(" rpm")[0])
    assert abs(rpm / (60 * FN) - 1) < 0.01
    af = float(said.split("(AF ")[1].split(")")[0])
    assert abs(af / 10.0 - 1) < 0.05


def test_orbit_speeds_default_to_the_record_range(run_up_csv, tmp_path, capsys):
    out = tmp_path / "orbits.svg"
    assert main(["plot", "orbit", str(run_up_csv["keyphasor"]), "--out", str(out)]) == 0
    assert out.read_text().lstrip().startswith("<?xml")
    assert capsys.readouterr().out.count(",") >= 3       # four panels


def test_a_file_without_speed_or_keyphasor_is_refused(run_up_csv, tmp_path, capsys):
    out = tmp_path / "bode.png"
    assert main(["plot", "bode", str(run_up_csv["neither"]), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no speed_rpm or keyphasor column" in err
    assert not out.exists()


@pytest.mark.parametrize(("args", "says"), [
    (["--out", "fig.jpg"], "must end in .png, .svg, .pdf"),
    (["--orders", "0.25"], "multiples of 1/revs_per_step"),
    (["--speeds-rpm", "9000"], "is not reached"),
    (["--max-order", "-1"], "--max-order=-1.0 must be a positive number"),
])
def test_bad_arguments_exit_2_with_one_line(run_up_csv, tmp_path, capsys, args, says):
    kind = "orbit" if "--speeds-rpm" in args else "bode"
    argv = ["plot", kind, str(run_up_csv["speed"]), *args]
    if "--out" not in args:
        argv += ["--out", str(tmp_path / "f.png")]
    else:
        argv[argv.index("--out") + 1] = str(tmp_path / args[1])
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and says in err
    assert list(tmp_path.iterdir()) == []


def test_read_transient_csv_checks_the_speed_column(tmp_path):
    t, x, y, rpm, _ = _run_up(duration=0.5)
    rpm = rpm.astype(object)
    rpm[10] = "fast"
    path = tmp_path / "bad.csv"
    with open(path, "w") as fh:
        fh.write("t,x,y,speed_rpm\n")
        for row in zip(t, x, y, rpm):
            fh.write(",".join(str(v) for v in row) + "\n")
    with pytest.raises(ValueError, match="row 12, column 'speed_rpm': 'fast'"):
        read_transient_csv(path)


def test_the_plot_api_draws_on_given_axes_and_checks_its_input():
    from matplotlib.figure import Figure

    from rotorfault.features import bode_table, critical_speeds, waterfall
    from rotorfault.pipelines import rotordynamic_plots as plots

    t, x, y, rpm, _ = _run_up(duration=3.0)
    table = bode_table(np.stack([x, y]), FS, speed_hz=rpm / 60, orders=[1, 2])
    crits = {"x": critical_speeds(table.speed_hz, table.amplitude[0, :, 0])}
    fig = Figure()
    axes = fig.subplots(2, 1)
    assert plots.plot_bode(table, orders=[1, 2], criticals=crits, axes=axes) is fig
    polar = Figure().add_subplot(projection="polar")
    assert plots.plot_polar(table, criticals=crits, ax=polar) is polar.figure
    with pytest.raises(ValueError, match="polar Axes"):
        plots.plot_polar(table, ax=Figure().add_subplot())
    with pytest.raises(ValueError, match="order 3 is not in the table"):
        plots.plot_bode(table, orders=[3])
    with pytest.raises(ValueError, match="channel 'z'"):
        plots.plot_bode(table, criticals={"z": crits["x"]})
    cascade = waterfall(x, FS, speed_hz=rpm / 60)
    with pytest.raises(ValueError, match="one-sided"):
        plots.plot_full_spectrum_cascade(cascade)
    with pytest.raises(ValueError, match="must be a BodeTable"):
        plots.plot_bode(cascade)
