"""Write ``notebooks/transients.ipynb`` (committed without outputs) from the cells below.

    .venv/bin/python notebooks/make_transients_notebook.py

Edit the cells here, not in the notebook: ``tests/features/test_transients_notebook.py`` checks
that the committed notebook is exactly what this script writes.  Cell ids are fixed
(``transients-NN``) so the output is the same bits every run.
"""

from __future__ import annotations

import sys
from pathlib import Path

NOTEBOOK = Path(__file__).resolve().with_name("transients.ipynb")

CELLS: list[tuple[str, str]] = []


def md(text: str) -> None:
    CELLS.append(("markdown", text.strip("\n")))


def code(text: str) -> None:
    CELLS.append(("code", text.strip("\n")))


md(r"""
# Run-ups: what a start-up shows that a steady snapshot hides

Vibration analysts diagnose from start-ups and shutdowns as much as from steady running.  This
notebook runs the `lab` preset (30 µm unbalance, linear supports) up through its first critical
speed once per fault class, tracks the orders against the shaft angle (computed order tracking)
and reads the plots an analyst reads:

1. a **steady snapshot** of a cracked rotor above the critical, where the crack is invisible;
2. **run-ups** of the healthy (unbalanced), cracked, rubbing, loose and water-immersed rotor;
3. the **Bode and polar plots** through the critical: critical speed and API 684 amplification
   factor against the linear model;
4. the crack's **2X resonance at half the critical**, which every run-up passes;
5. **rub and looseness** in the waterfall and the full-spectrum cascade;
6. the **Campbell diagram** with seed 002's natural-frequency migration (looseness lowers, rub
   raises);
7. a short **bifurcation diagram** of seed 001 (P1, period doubling, oil whip).

Each section says what to look for and prints the number its text refers to.  Everything is in
SI units inside (rad/s, m) and in rpm and µm at the edge.  The whole notebook runs in well under
a minute (short ramps at 2.5 kHz, a few speeds in the sweep).

`rotorfault simulate --run-up`, `rotorfault plot`, `rotorfault campbell` and
`rotorfault bifurcation` do the same from the command line.

This notebook is written by `notebooks/make_transients_notebook.py` (edit the cells there) and
is run by `tests/features/test_transients_notebook.py`, which checks the numbers it prints.
""")

code(r"""
import io
import time

import matplotlib

matplotlib.use("Agg")
import numpy as np
from IPython.display import Image, display

from rotorfault.features import order_amplitudes
from rotorfault.features.cascades import full_spectrum_cascade, orbits_at_speeds, waterfall
from rotorfault.features.order_tracking import bode_table, order_spectra
from rotorfault.features.resonance import (
    critical_speeds,
    half_critical_2x_peak,
    resonance_shift,
    subsynchronous_onset,
    subsynchronous_ratio,
)
from rotorfault.pipelines.campbell_plots import plot_bifurcation, plot_campbell
from rotorfault.pipelines.rotordynamic_plots import (
    plot_bode,
    plot_full_spectrum_cascade,
    plot_orbits,
    plot_polar,
    plot_waterfall,
)
from rotorfault.simulate.bifurcation import bifurcation_sweep, onset_speeds
from rotorfault.simulate.build import parameter_row
from rotorfault.simulate.campbell import preset_campbell
from rotorfault.simulate.linear import first_critical_speed, state_matrix
from rotorfault.simulate.records import CHANNELS, make_record, simulate_records
from rotorfault.simulate.run_up import simulate_run_up
from rotorfault.simulate.speed_profile import linear_ramp

START = time.perf_counter()
RPM = 60.0 / (2.0 * np.pi)                 # rad/s -> rpm
FS = 2500.0                                # sample rate of the run-ups (Hz)
DISK = [CHANNELS.index("disk_x"), CHANNELS.index("disk_y")]
JOURNAL = [CHANNELS.index("journal_x"), CHANNELS.index("journal_y")]

# The healthy linear model: first critical speed, and the damping of the two lowest modes
# (horizontal and vertical) at that speed. For a lightly damped mode the half-power
# amplification factor is 1 / (2 zeta).
WC = first_critical_speed(parameter_row(make_record("lab", omega=300.0)))
lam = np.linalg.eigvals(state_matrix(parameter_row(make_record("lab", omega=WC))))
lam = lam[lam.imag > 1e-6]
lam = lam[np.argsort(lam.imag)][:2]
ZETA = -lam.real / np.abs(lam)
LIN_CRIT = np.abs(lam) / np.sqrt(1.0 - 2.0 * ZETA**2)   # peak of the unbalance response
LIN_AF = 1.0 / (2.0 * ZETA)
print(f"linear first critical: {WC:.2f} rad/s = {WC * RPM:.1f} rpm")
for ch, crit, zeta, af in zip("xy", LIN_CRIT, ZETA, LIN_AF):
    print(f"linear {ch} mode: response peak {crit * RPM:.1f} rpm, damping ratio {zeta:.4f}, "
          f"amplification factor {af:.1f}")


def show(fig):
    # Render a matplotlib Figure with Agg and display it as a PNG.
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=72)
    display(Image(data=buf.getvalue(), format="png"))

""")

md(r"""
## 1. The crack a steady snapshot hides

The preset crack (a/R = 0.5, breathing) adds a 2X stiffness variation.  Running steadily at 1.5
times the critical under the preset's large unbalance (30 µm), the 1X response is tens of µm and
the crack's 2X is well under a thousandth of it: under 10 dB of measurement noise there is
nothing to see.  At *half* the critical the 2X drives the first mode at resonance and is larger
than 1X in x.  A steady machine never runs there, but every run-up passes it.

Look for: the 2X/1X ratio at 1.5 times the critical (well below 0.01) against the one at half the
critical (above 1 in x).
""")

code(r"""
def steady_2x_over_1x(omega, fs=5000.0):
    # 2X/1X of the disk probes of a steady cracked record at omega (rad/s).
    rec = make_record("lab", omega=omega, crack=True)
    res = simulate_records([rec], fs=fs, duration_s=1.0)
    amp, _ = order_amplitudes(res.signals[0][DISK], fs, omega / (2 * np.pi), [1, 2])
    return amp[:, 1] / amp[:, 0]


STEADY = {ratio: steady_2x_over_1x(ratio * WC) for ratio in (1.5, 0.5)}
for ratio, r in STEADY.items():
    print(f"steady crack at {ratio:.2f} x critical: 2X/1X x {r[0]:.5f}, y {r[1]:.5f}")
""")

md(r"""
## 2. Run-ups of each fault class

One linear ramp from 0.35 to 1.35 times the critical at 10 rad/s² (36 s of shaft time, a slow
ramp: the resonance peak is delayed by well under 1 %), the same 30 µm unbalance for every
record.  The faults use the preset's severities (`rotorfault simulate` flags in brackets):

- `healthy`: unbalance only;
- `crack`: a/R = 0.5 (`--crack-depth 0.5`);
- `rub`: a stator 250 µm from the disk (`--rub-clearance-um 250`), friction 0.1; the unbalance
  orbit reaches it only near the critical;
- `looseness`: a 30 µm pedestal gap (`--looseness-gap-um 30`);
- `water`: the disk in water (`--fluid water`): added mass and damping.

Look for: every run-up `ok`; contact only for `rub`, lift-off only for `looseness`.
""")

code(r"""
RATE = 10.0                                # rad/s^2
W_FROM, W_TO = 0.35 * WC, 1.35 * WC
PROFILE = linear_ramp(W_FROM, W_TO, (W_TO - W_FROM) / RATE)
CASES = {
    "healthy": {},
    "crack": {"crack": True, "crack_depth": 0.5},
    "rub": {"rub": True, "rub_clearance": 250e-6},
    "looseness": {"looseness": True, "loose_gap": 30e-6},
    "water": {"fluid": "water"},
}
runs, bode = {}, {}
tic = time.perf_counter()
for name, faults in CASES.items():
    record = make_record("lab", omega=W_FROM, unbalance_e=30e-6, **faults)
    run = simulate_run_up(record, PROFILE, fs=FS)
    runs[name] = run
    bode[name] = bode_table(run.signals[DISK], run.fs, speed_hz=run.omega / (2 * np.pi),
                            orders=(0.5, 1.0, 2.0, 3.0))
    f = run.facts
    print(f"{name:10s} {f['status']}  contact {f['contact_fraction']:.3f}  "
          f"lift-off {f['liftoff_fraction']:.3f}  largest displacement "
          f"{1e6 * f['max_displacement_m']:.0f} um")
print(f"run-up {PROFILE.omega_start * RPM:.0f} -> {PROFILE.omega_end * RPM:.0f} rpm in "
      f"{PROFILE.duration_s:.1f} s at {FS:g} Hz; {len(runs)} run-ups in "
      f"{time.perf_counter() - tic:.1f} s")
""")

md(r"""
## 3. Bode and polar plots through the critical

The 1X amplitude peaks and the phase lag turns by about 180° through each critical; the lab
rotor's supports are softer horizontally, so x and y have their own critical (the horizontal and
vertical modes).  `critical_speeds` reads each peak and its half-power speeds N1, N2 and gives
the API 684 amplification factor AF = Nc / (N2 - N1).  In the polar plot the 1X vector turns
through the critical on a circle-like loop, the classic sign of a resonance (not of a change in
the unbalance).

Look for: the Bode critical within 2 % of the linear model's (the slow ramp delays it a little,
in the direction of the sweep) and the amplification factor within 10 % of the linear damping's
1 / (2 zeta).  The same critical comes from a keyphasor channel instead of the speed channel.
""")

code(r"""
b = bode["healthy"]
one = b.column(1.0)
CRIT = {ch: critical_speeds(b.speed_hz, b.amplitude[k, :, one]) for k, ch in enumerate("xy")}
for k, ch in enumerate("xy"):
    c = CRIT[ch][0]
    shift = resonance_shift(c.speed_hz, LIN_CRIT[k] / (2 * np.pi))
    af_err = c.amplification_factor / LIN_AF[k] - 1.0
    print(f"Bode critical {ch}: {c.speed_rpm:.1f} rpm ({100 * shift:+.2f} % from linear), "
          f"AF {c.amplification_factor:.1f} (linear {LIN_AF[k]:.1f}, {100 * af_err:+.1f} %)")
run = runs["healthy"]
# A two-level keyphasor's edges are known to half a sample (0.07 rad at 58 Hz and 2.5 kHz):
# blocks of 8 revolutions average that jitter out of the 1X amplitude.
kb = bode_table(run.signals[DISK], run.fs, keyphasor=run.keyphasor(), orders=(1.0,),
                revs_per_step=8)
kc = critical_speeds(kb.speed_hz, kb.amplitude[0, :, 0])[0]
print(f"keyphasor-tracked critical x: {kc.speed_rpm:.1f} rpm, AF {kc.amplification_factor:.1f}")
show(plot_bode(b, orders=(1.0,), criticals=CRIT, title="Bode plot, healthy run-up (1X)"))
show(plot_polar(b, orders=(1.0,), criticals=CRIT, title="Polar plot, healthy run-up (1X)"))
""")

md(r"""
## 4. The crack's 2X resonance at half the critical

With the crack, the 2X Bode line has its own resonance where twice the running speed meets the
first natural frequency, at half the critical; the healthy rotor's 2X stays at the numerical
floor.  The orbit there has the inner loop of a strong 2X; at the critical the 1X dominates
again.

Look for: the cracked run-up's 2X peak within 3 % of half the linear critical, with 2X/1X about
as large as in the steady record at half the critical (section 1), and the healthy 2X there about
a thousand times smaller.
""")

code(r"""
bc, bh = bode["crack"], bode["healthy"]
two = bc.column(2.0)
HALF_HZ = WC / (2 * np.pi) / 2
s2, a2 = half_critical_2x_peak(bc.speed_hz, bc.amplitude[0, :, two], 2 * HALF_HZ)
i2 = int(np.argmin(np.abs(bc.speed_hz - s2)))
print(f"crack 2X peak x: {60 * s2:.1f} rpm, {s2 / HALF_HZ:.4f} x half the linear critical "
      f"({100 * (s2 / HALF_HZ - 1):+.2f} %), 2X {1e6 * a2:.1f} um")
print(f"crack 2X/1X x at the 2X peak: {bc.amplitude[0, i2, two] / bc.amplitude[0, i2, one]:.2f}")
h2 = half_critical_2x_peak(bh.speed_hz, bh.amplitude[0, :, two], 2 * HALF_HZ)[1]
print(f"healthy 2X x near half the critical: {1e6 * h2:.3f} um ({a2 / h2:.0f} times smaller)")
show(plot_bode(bc, orders=(1.0, 2.0), criticals={"x": critical_speeds(
    bc.speed_hz, bc.amplitude[0, :, one])}, title="Bode plot, cracked run-up (1X and 2X)"))
run = runs["crack"]
orbits = orbits_at_speeds(run.channel("disk_x"), run.channel("disk_y"), run.fs,
                          [s2, WC / (2 * np.pi), 1.3 * WC / (2 * np.pi)],
                          speed_hz=run.omega / (2 * np.pi), max_order=4)
show(plot_orbits(orbits, title="Cracked rotor: orbits at half the critical, the critical, 1.3x"))
""")

md(r"""
## 5. Rub and looseness in the waterfall and the full spectrum

**Rub.** Once the orbit reaches the stator near the critical, contact stiffens the rotor and the
resonance is dragged up the speed range (the 1X peak moves far above the linear critical: the
rubbing rotor "locks" to the stator), with harmonics and sub-synchronous lines in the waterfall.
The full-spectrum cascade separates forward (right) from backward (left) whirl.  Even the healthy
rotor whirls backward between its x and y criticals (its supports are anisotropic); the rubbing
rotor's backward lines are larger still, from the contact friction and the clipped orbit.

**Looseness.** The lifting pedestal (vertical) softens the support on part of each revolution:
the vertical critical moves down and is damped less sharply, and the journal's vertical probe
carries strong 2X and 3X (truncated, clipped motion).

Look for: the rub's sub-synchronous onset near the critical, its 1X peak shifted up by about a
fifth and its backward whirl above the healthy rotor's; the loose rotor's vertical critical a
little below the healthy one, and its journal 2X and 3X at tens of percent of 1X.  Immersion in
water lowers the critical by about 1 % (added mass).
""")

code(r"""
run = runs["rub"]
speed = run.omega / (2 * np.pi)
spectra = order_spectra(run.signals[DISK], run.fs, speed_hz=speed, revs_per_step=4)
sub = subsynchronous_ratio(spectra).max(axis=0)          # the larger of x and y
onset = subsynchronous_onset(spectra.speed_hz, sub)
print(f"rub sub-synchronous onset: {60 * onset:.0f} rpm ({onset / (WC / (2 * np.pi)):.3f} x "
      f"critical), largest sub-synchronous/1X {sub.max():.2f}")
br = bode["rub"]
peak = br.speed_hz[np.argmax(br.amplitude[0, :, one])]
RUB_SHIFT = resonance_shift(peak, WC / (2 * np.pi))
print(f"rub 1X peak x: {60 * peak:.0f} rpm, shift {100 * RUB_SHIFT:+.1f} % from the linear "
      "critical")
for order in (0.5, 2.0, 3.0):
    ratio = br.amplitude[:, :, br.column(order)] / br.amplitude[:, :, one]
    print(f"rub largest {order:g}X/1X: x {ratio[0].max():.2f}, y {ratio[1].max():.2f}")
show(plot_waterfall(waterfall(run.signals[DISK], run.fs, speed_hz=speed, nperseg=2048),
                    channel=1, title="Waterfall, rub run-up (disk y)"))
full = full_spectrum_cascade(run.channel("disk_x"), run.channel("disk_y"), run.fs,
                             speed_hz=speed, nperseg=2048)


def backward_over_forward(run):
    # Largest ratio over the blocks of the strongest backward to the strongest forward line.
    c = full_spectrum_cascade(run.channel("disk_x"), run.channel("disk_y"), run.fs,
                              speed_hz=run.omega / (2 * np.pi), nperseg=2048)
    back = c.amplitude[:, c.freqs_hz < 0].max(axis=1)
    return float((back / c.amplitude[:, c.freqs_hz > 0].max(axis=1)).max())


for name in ("healthy", "rub"):
    print(f"{name} largest backward/forward whirl: {backward_over_forward(runs[name]):.2f}")
show(plot_full_spectrum_cascade(full, title="Full-spectrum cascade, rub run-up (disk)"))
""")

code(r"""
run = runs["looseness"]
speed = run.omega / (2 * np.pi)
bl = bode["looseness"]
cy_loose = critical_speeds(bl.speed_hz, bl.amplitude[1, :, one])[0]
cy_healthy = CRIT["y"][0]
LOOSE_SHIFT = resonance_shift(cy_loose.speed_hz, cy_healthy.speed_hz)
print(f"looseness critical y: {cy_loose.speed_rpm:.1f} rpm, shift {100 * LOOSE_SHIFT:+.2f} % "
      f"from the healthy run-up, AF {cy_loose.amplification_factor:.1f} "
      f"(healthy {cy_healthy.amplification_factor:.1f})")
bj = bode_table(run.signals[JOURNAL], run.fs, speed_hz=speed, orders=(1.0, 2.0, 3.0))
for order in (2.0, 3.0):
    ratio = bj.amplitude[1, :, bj.column(order)] / bj.amplitude[1, :, 0]
    print(f"looseness journal y largest {order:g}X/1X: {ratio.max():.2f}")
bw = bode["water"]
cw = critical_speeds(bw.speed_hz, bw.amplitude[0, :, one])[0]
print(f"water critical x: {cw.speed_rpm:.1f} rpm, shift "
      f"{100 * resonance_shift(cw.speed_hz, CRIT['x'][0].speed_hz):+.2f} % from the dry run-up "
      f"(added mass)")
show(plot_waterfall(waterfall(run.signals[JOURNAL], run.fs, speed_hz=speed, nperseg=2048),
                    channel=1, title="Waterfall, looseness run-up (journal y)"))
""")

md(r"""
## 6. Campbell diagram and the natural-frequency migration (seed 002)

The Campbell diagram plots the damped natural frequencies of the linearised rotor against
speed with the 1X and 2X lines: the critical speeds are the crossings with 1X (filled), the
crack's 2X resonances the crossings with 2X (open circles, at half the criticals).  Seed 002
reads the faults from the migration of the natural frequencies: with the pedestal fully lifted
(looseness) they fall, with the disk in full stator contact (rub) they rise.  These are the
bounds: a run-up spends only part of each revolution lifted or in contact, so its shift lies
between the healthy curve and the migrated one (section 5).

Look for: the 1X crossings at the linear criticals, the 2X crossings at half of them, a negative
change for looseness and a positive one for rub, each larger in size than the run-up's shift.
""")

code(r"""
# The default grid (0.3-2.2 times the critical, 111 speeds) is fine enough to resolve both
# 2X crossings, 95 rpm apart; a coarse grid can put both in one interval and miss one.
campbell = preset_campbell("lab")
cd = campbell.to_dict()
print(f"Campbell critical speeds (1X): {cd['critical_speeds_rpm']} rpm")
print(f"Campbell 2X crossings: {cd['critical_speeds_2x_rpm']} rpm")
MIGRATION = {name: case["lowest_hz_change_percent"] for name, case in cd["migration"].items()}
for name, change in MIGRATION.items():
    print(f"migration {name}: lowest natural frequency {change:+.1f} %")
show(plot_campbell(campbell))
""")

md(r"""
## 7. Bifurcation diagram of seed 001

Seed 001's rotor runs on oil-film bearings.  At each speed the steady motion is sampled once
per revolution (a Poincaré section): one point is period-1 motion (P1), two points a period
doubling (P2), a closed curve quasi-periodic motion (QP, oil whirl turned whip at about a third
of the running speed).  The seed reports the doubling near 700 rad/s with its rub; this
model without rub gets it from about 600 rad/s (physics.md 9).  A short sweep of a dozen speeds
shows the sequence; `rotorfault bifurcation` draws the full diagram.

Look for: P1 at low speed, the first P2 between 580 and 700 rad/s (its line at 0.5X), a further
doubling (P4) above it, and QP oil whip at the top with its line at 0.3-0.4X.
""")

code(r"""
SPEEDS = [400.0, 500.0, 580.0, 620.0, 660.0, 700.0, 800.0, 1000.0, 1300.0, 1600.0]  # rad/s
sweep = bifurcation_sweep("seed001", SPEEDS, revolutions=48)
for w, motion, facts in zip(sweep.speeds, sweep.motion, sweep.facts):
    print(f"{w:6.0f} rad/s ({w * RPM:5.0f} rpm): {motion:5s} largest sub-synchronous line "
          f"{facts.get('subsync_order', float('nan')):.3f}X")
ONSET = onset_speeds(sweep)
print(f"first P2: {ONSET['P2']} rad/s, first QP: {ONSET['QP']} rad/s")
show(plot_bifurcation(sweep))
print(f"notebook time: {time.perf_counter() - START:.1f} s")
""")


def build():
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.metadata = {"kernelspec": {"display_name": "Python 3", "language": "python",
                                  "name": "python3"},
                   "language_info": {"name": "python"}}
    for i, (kind, text) in enumerate(CELLS):
        make = nbformat.v4.new_markdown_cell if kind == "markdown" else nbformat.v4.new_code_cell
        nb.cells.append(make(text, id=f"transients-{i:02d}"))
    nbformat.validate(nb)
    return nb


def main(argv: list[str]) -> int:
    import nbformat

    out = Path(argv[1]) if len(argv) > 1 else NOTEBOOK
    nbformat.write(build(), out)
    print(f"wrote {out} ({len(CELLS)} cells)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
