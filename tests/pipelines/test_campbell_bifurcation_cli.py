"""``rotorfault campbell`` and ``rotorfault bifurcation``: the JSON contract, the figures,
agreement with ``rotorfault machine``, bad input (one line, exit 2) and a light start-up."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap

import pytest

from rotorfault.pipelines.campbell_command import parse_speed_range
from rotorfault.pipelines.cli import main

PNG = b"\x89PNG\r\n\x1a\n"
MOTIONS_RE = r"^(P\d+|QP|chaos|unknown|flagged)$"


def test_campbell_preset_json_and_figure(tmp_path, capsys):
    out, fig = tmp_path / "lab.json", tmp_path / "lab.png"
    assert main(["campbell", "--preset", "lab", "--speeds-rpm", "1500:7500:250",
                 "--json", str(out), "--out", str(fig)]) == 0
    text = capsys.readouterr().out
    assert "critical speeds (1X), rpm: 3451.9, 3641.4" in text and str(out.resolve()) in text
    d = json.loads(out.read_text())
    assert d["speed_rpm"] == pytest.approx(parse_speed_range("1500:7500:250"))
    assert len(d["natural_frequencies_hz"]) == len(d["speed_rpm"])
    assert all(isinstance(row, list) for row in d["natural_frequencies_hz"])
    crit = d["critical_speeds_rpm"]
    assert crit == sorted(crit) and abs(crit[0] / 3452.7 - 1) < 0.005
    assert d["migration"]["looseness"]["lowest_hz_change_percent"] < 0
    assert d["migration"]["rub"]["lowest_hz_change_percent"] > 0
    assert fig.read_bytes()[:8] == PNG
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lab.json", "lab.png"]  # no temp


def test_campbell_machine_criticals_equal_machine_command(capsys):
    assert main(["machine", "two_disk_rig", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert main(["campbell", "--machine", "two_disk_rig", "--speeds-rpm", "0:7200:300",
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["critical_speeds_rpm"] == summary["critical_speeds_rpm"]
    assert len(d["natural_frequencies_hz"][0]) == 8
    assert set(d["migration"]) == {"looseness", "rub"}            # its fault tables
    assert d["migration"]["rub"]["lowest_hz_change_percent"] > 0
    assert main(["campbell", "--machine", "two_disk_rig", "--speeds-rpm", "0:600:300",
                 "--json", "--no-migration"]) == 0
    assert "migration" not in json.loads(capsys.readouterr().out)


def test_bifurcation_json_and_figure(tmp_path, capsys):
    out, fig = tmp_path / "b.json", tmp_path / "b.png"
    assert main(["bifurcation", "--preset", "seed001", "--speeds-rpm", "4000:6000:2000",
                 "--json", str(out), "--out", str(fig), "--workers", "2",
                 "--revolutions", "40", "--settle-revolutions", "200"]) == 0
    assert "4000 rpm P1; 6000 rpm P2" in capsys.readouterr().out
    d = json.loads(out.read_text())
    assert d["speed_rpm"] == [4000.0, 6000.0] and d["motion"] == ["P1", "P2"]
    assert [len(v) for v in d["poincare_x_um"]] == [40, 40]
    assert len(d["poincare_y_um"]) == 2 and d["options"] == {}
    assert fig.read_bytes()[:8] == PNG


def test_bifurcation_fault_options_reach_the_record(capsys):
    assert main(["bifurcation", "--preset", "lab", "--speeds-rpm", "3000:3000:1",
                 "--rub-clearance-um", "37", "--rub-stiffness", "2e6", "--unbalance-um", "30",
                 "--revolutions", "34", "--settle-revolutions", "50", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["options"] == {"unbalance_e": pytest.approx(30e-6), "rub": True,
                            "rub_clearance": pytest.approx(37e-6), "rub_stiffness": 2e6}
    assert d["contact_fraction"][0] > 0
    assert all(re.match(MOTIONS_RE, m) for m in d["motion"])


@pytest.mark.parametrize(("argv", "says"), [
    (["campbell", "--preset", "lab", "--speeds-rpm", "1000:2000"], "FROM:TO:STEP"),
    (["campbell", "--preset", "lab", "--speeds-rpm", "a:b:c"], "FROM:TO:STEP"),
    (["campbell", "--preset", "lab", "--speeds-rpm", "1000:2000:0"], "STEP must be > 0"),
    (["campbell", "--preset", "lab", "--speeds-rpm", "1000:2000:-5"], "STEP must be > 0"),
    (["campbell", "--preset", "lab", "--speeds-rpm", "2000:1000:10"], "TO must be >= FROM"),
    (["campbell", "--preset", "lab", "--speeds-rpm", "0:1000:10"], "FROM > 0"),
    (["campbell", "--preset", "nope"], "unknown preset 'nope'"),
    (["campbell", "--machine", "no_such_machine.toml"], "no such machine file"),
    (["campbell", "--preset", "lab", "--out", "fig.jpg"], "must end in .png"),
    (["bifurcation", "--preset", "nope", "--speeds-rpm", "1000:2000:100"], "unknown preset"),
    (["bifurcation", "--preset", "lab", "--speeds-rpm", "1000:2000:0"], "STEP must be > 0"),
    (["bifurcation", "--preset", "lab", "--speeds-rpm", "1000:2000:100",
      "--rub-stiffness", "1e6"], "--rub-stiffness needs --rub-clearance-um"),
    (["bifurcation", "--preset", "lab", "--speeds-rpm", "1000:2000:100", "--workers", "0"],
     "--workers=0"),
    (["bifurcation", "--preset", "lab", "--speeds-rpm", "1000:1000:100", "--revolutions",
      "2"], "revolutions=2"),
])
def test_bad_input_is_one_line_and_exit_2(argv, says, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and says in err and err.startswith(f"rotorfault {argv[0]}:")


def test_bad_machine_file_is_exit_2(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("x = \n")
    assert main(["campbell", "--machine", str(bad)]) == 2
    assert "not valid TOML" in capsys.readouterr().err


def test_help_imports_no_heavy_package():
    code = textwrap.dedent("""
        import contextlib, io, json, sys
        from rotorfault.pipelines.cli import main
        rcs = []
        for argv in (["campbell", "--help"], ["bifurcation", "--help"]):
            with contextlib.redirect_stdout(io.StringIO()):
                try:
                    main(argv)
                except SystemExit as exc:
                    rcs.append(exc.code)
        heavy = [m for m in ("numpy", "scipy", "matplotlib", "numba") if m in sys.modules]
        print(json.dumps({"rcs": rcs, "heavy": heavy}))
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.splitlines()[-1]) == {"rcs": [0, 0], "heavy": []}


def test_campbell_plot_draws_into_given_axes_and_saves_png_only(tmp_path):
    """The API figure functions follow rotordynamic_plots: an optional Axes, a Figure back
    (its 1X line and a natural-frequency line per mode on the axes), save_figure writes PNG."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from rotorfault.pipelines.campbell_plots import plot_campbell, save_figure
    from rotorfault.simulate.campbell import preset_campbell

    diagram = preset_campbell("lab", np.linspace(100.0, 600.0, 12), migration=False)
    fig = Figure()
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    assert plot_campbell(diagram, ax=ax) is fig
    labels = [line.get_label() for line in ax.get_lines()]
    assert "1X" in labels and "natural frequencies" in labels
    out = save_figure(fig, tmp_path / "c.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="PNG"):
        save_figure(fig, tmp_path / "c.jpg")
    with pytest.raises(ValueError, match="Axes"):
        plot_campbell(diagram, ax="not an axes")
