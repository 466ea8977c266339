"""Benchmark of the model stage: train and evaluate the feature classifier (on raw and on
wavelet-denoised features) and the waveform CNN (on raw and on wavelet-denoised waveforms) on
generated data; print every table.

The feature models are the run's (``rotorfault run``'s ``model``): both probe planes of each
record at once and their phasor ratios (``features.probe = "disk+journal"``), the relative
columns, the built-in default config's classifier parameters, each training record once at its
drawn SNR and once noise-free; their d' sums over both planes.  They are candidates (k) and
(kg) of the candidates section fitted with the training seed (one fit, shared).

Data: two datasets of the built-in default run's scenarios (its ``[generate]`` and ``[test]``
tables: both presets, dry and immersed, every fault combination, rotor and support factors
randomised as the run draws them, 12.8 kHz; the training set with its training twins, as the
run's), one to train on and one with another seed to test on. Training records carry
measurement noise at an SNR drawn per record from 0-40 dB; the test set is scored at 0, 5, 10,
20, 30, 40 dB and clean. On top of that: a held-out rotor parameter range (train on one half of
a randomised factor's range, test on the other half, against a control trained on as many
records from the whole range), accuracy by fault severity (recall per severity bin, including
how much each crack really breathed and how hard the stator pushed), by preset, medium and
speed band, a context-only classifier per label (speed, preset and medium alone must not
predict a fault), the separability of each fault inside sub-groups (the crack next to each
combination of the other faults), the exact match with one label left out, a learning curve and
the calibration of the probabilities, so that a fault that is physically hard to see in some
records shows as evidence rather than being hidden by narrower generated ranges. The test set
carries each fault's one-fault-removed twin, so every model is also scored against the ideal
observer's d' (PoD, a90, exact match on visible records), and a section compares feature-model
candidates (input columns, training records, noise augmentation, denoising) over several model
seeds.

    python benchmarks/bench_models.py                       # full run (5120 / 1280 records)
    python benchmarks/bench_models.py --quick --skip-cnn    # smoke run
    python benchmarks/bench_models.py --work /tmp/bench_models --out /tmp/bench_models/r.md

Datasets, feature tables and models are cached under ``--work``; generation resumes, so an
interrupted run continues where it stopped and a re-run only re-scores.  On a shared machine
set ``OMP_NUM_THREADS=1``: the many small gradient-boosting fits (the context classifiers, the
held-out ranges, the candidates) then do not oversubscribe the cores (on this loaded 2-core
machine one candidate fit took about 3 minutes with the default threads, 10 s with one).

Layout: this script parses the arguments and runs the sections in order; the sections live
beside it: ``models_report`` (printing, Markdown, stage timings), ``models_data`` (datasets,
feature tables, model cache, data tables), ``models_context`` (context-only AUC),
``models_cnn`` (CNN inputs and fits), ``models_scores`` (scores by SNR, goals),
``models_visibility`` (PoD / a90 / exact match on visible records), ``models_subsets``
(held-out rotor ranges, learning curve), ``models_breakdown`` (severity, separability, groups,
confusions) and ``models_candidates`` (feature-model candidates).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))     # the sections beside this file
from models_breakdown import (  # noqa: E402
    conditions,
    confusion_tables,
    group_tables,
    label_cost_table,
    separability_table,
    severity_table,
)
from models_candidates import (  # noqa: E402
    MAIN_VARIANTS,
    PAIR,
    candidates_section,
    drawn_snrs,
    fit_rows,
    row_weights,
    variant,
    variant_key,
    variant_model,
    variant_rows,
)
from models_cnn import cnn_design, train_cnns  # noqa: E402
from models_context import context_table  # noqa: E402
from models_data import (  # noqa: E402
    DENOISE,
    RUN,
    SNRS,
    cached_model,
    data_tables,
    design,
    drawn_meta,
    features,
    flagged_table,
    good_meta,
    make_dataset,
)
from models_report import Report, Stages  # noqa: E402
from models_scores import goals_table, snr_tables  # noqa: E402
from models_subsets import learning_curve_table, rotor_range_table  # noqa: E402
from models_visibility import residual_energy_columns, visibility_tables  # noqa: E402

from rotorfault.simulate.breathing import crack_breathing_statistics  # noqa: E402
from rotorfault.simulate.labels import FAULT_LABELS  # noqa: E402


def parse_args(argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))
    parser.add_argument("--train-n", type=int, default=5120)
    parser.add_argument("--test-n", type=int, default=1280)
    parser.add_argument("--train-seed", type=int, default=0)
    parser.add_argument("--test-seed", type=int, default=1)
    parser.add_argument("--work", default=str(Path(tempfile.gettempdir()) / "bench_models"),
                        help="datasets, feature tables and models are cached here "
                             "(default: %(default)s)")
    parser.add_argument("--quick", action="store_true", help="small sizes (320 / 160)")
    parser.add_argument("--skip-cnn", action="store_true")
    # WaveformCNN defaults are width 16 and 80 epochs.  On this 2-core machine (5120 records,
    # 64 samples/rev x 14 revs) width 8 took 5.2 min for 60 epochs (best validation loss
    # 0.375, still falling) and 7.9 min for 150 (0.356; exact match at 10 dB 0.317 -> 0.355)
    parser.add_argument("--cnn-epochs", type=int, default=None,
                        help="default 150 (WaveformCNN: 80; quick: 6)")
    parser.add_argument("--cnn-width", type=int, default=8,
                        help="first-layer channels (default 8; WaveformCNN: 16)")
    parser.add_argument("--cnn-patience", type=int, default=15)
    parser.add_argument("--rotor-params", default="k0,m2,c2",
                        help="randomised factors for held-out range splits (comma separated;"
                             " the goal is scored on the first)")
    parser.add_argument("--skip-candidates", action="store_true",
                        help="leave out the feature-model candidates")
    parser.add_argument("--candidate-seeds", type=int, default=5,
                        help="model seeds per candidate (default %(default)s)")
    parser.add_argument("--candidates", default=None,
                        help="comma-separated candidate keys to fit (default: all; (a) and "
                             "(g) always)")
    parser.add_argument("--extra-train-n", type=int, default=None,
                        help="records of the second training set of the '2x records' "
                             "candidate (default: --train-n; 0: leave that candidate out)")
    parser.add_argument("--extra-train-seed", type=int, default=2)
    parser.add_argument("--out", help="also write the tables as Markdown to this file")
    args = parser.parse_args(argv)
    if args.quick:
        args.train_n, args.test_n = min(args.train_n, 320), min(args.test_n, 160)
    if args.extra_train_n is None:
        args.extra_train_n = args.train_n
    if args.train_seed == args.test_seed:
        parser.error("--train-seed and --test-seed must differ (held-out seed)")
    if args.extra_train_seed in (args.train_seed, args.test_seed):
        parser.error("--extra-train-seed must differ from --train-seed and --test-seed")
    if args.candidate_seeds < 1:
        parser.error("--candidate-seeds must be >= 1")
    if args.candidates is not None:
        from models_candidates import VARIANTS
        args.candidates = frozenset(args.candidates.split(","))    # parsed once, here
        unknown = args.candidates - {v.key for v in VARIANTS}
        if unknown:
            parser.error(f"--candidates: unknown key(s) {', '.join(sorted(unknown))}; valid: "
                         + ", ".join(v.key for v in VARIANTS))
        if "2x" not in args.candidates:
            args.extra_train_n = 0          # its second training set is not needed
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    epochs = args.cnn_epochs or (6 if args.quick else 150)
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    rep = Report()
    st = Stages()
    t_all = time.perf_counter()
    rep.text(f"rotorfault model benchmark: train {args.train_n} records (seed {args.train_seed}),"
             f" test {args.test_n} records (seed {args.test_seed}), work dir {work}")

    # -- data --
    twins = RUN.train_twins                       # the run's training set: its twins too
    train = st.run("generate train set" + (" (with training twins)" if twins else ""),
                   lambda: make_dataset(work, "train", args.train_n, args.train_seed,
                                        twins=twins))
    test = st.run("generate test set (with fault twins)", lambda: make_dataset(
        work, "test", args.test_n, args.test_seed, visibility=True))
    # tr_all: every good training record, twins included (the models' rows); tr_meta: the
    # drawn ones (the tables, the context, the subsets: a subset takes its records' twins)
    tr_all, te_meta = good_meta(train), good_meta(test)
    tr_meta = drawn_meta(tr_all)
    # how much each test crack actually opened and breathed (severity table), rebuilt from the
    # stored positions
    te_meta = te_meta.join(crack_breathing_statistics(test, test.good))
    # each test record's own content outside its mean and 1X: the harmonic share's base
    te_meta = te_meta.join(residual_energy_columns(test, te_meta["record_id"].to_numpy()))
    data_tables(rep, train, test, tr_meta)
    context = context_table(rep, tr_all, te_meta, args.train_seed)
    flagged_table(rep, train, test)

    # -- features and the feature models: the run's model (both planes at once and their
    # ratios, its classifier parameters, each training record at its drawn SNR and once
    # noise-free), raw and denoised; candidate (k) and (kg) with the training seed --
    train_snr = drawn_snrs(train, args.train_seed, 0)
    main = {name: variant(key) for name, key in MAIN_VARIANTS.items()}

    def train_rows(name: str):
        return variant_rows(work, args, train, tr_all, main[name])   # built once

    st.run("features: train, raw, SNR drawn 0-40 dB, and clean", lambda: train_rows("feature"))
    st.run(f"features: train, denoised ({DENOISE}), SNR drawn 0-40 dB, and clean",
           lambda: train_rows("feature+denoise"))
    test_raw, test_den = {}, {}

    def test_features():
        for snr in SNRS:
            tag = "clean" if snr is None else f"snr{snr:g}"
            test_raw[snr] = features(work, test, tag, snr, probe=PAIR)
            test_den[snr] = features(work, test, f"{tag}-{DENOISE}", snr, DENOISE, probe=PAIR)

    st.run(f"features: test, raw + denoised, {len(SNRS)} conditions", test_features)

    # -- models --
    fkey = variant_key(args, train, main["feature"])
    fm_raw, t_raw, c_raw, _ = st.run(
        "train feature model (raw)", lambda: variant_model(
            work, args, train, tr_all, main["feature"], args.train_seed))
    fm_den, t_den, c_den, _ = st.run(
        "train feature model (denoised)", lambda: variant_model(
            work, args, train, tr_all, main["feature+denoise"], args.train_seed))

    def fit_subset(ids, name: str):
        """The main raw model's design fitted on some drawn training records and their twins
        (cached)."""
        def fit():
            rows = train_rows("feature")
            keep = np.isin(rows.groups, ids)    # (the context weights of these rows alone)
            return fit_rows(rows.X[keep].reset_index(drop=True), rows.Y[keep],
                            rows.groups[keep], row_weights(tr_all, rows.records[keep]),
                            args.train_seed, main["feature"], rows.records[keep])
        return cached_model(work, f"main-{main['feature'].key}-{name}-n{args.train_n}",
                            f"{fkey}|{name}", fit)

    models = {"feature": fm_raw, "feature+denoise": fm_den}
    cnn_denoise: dict[str, str | None] = {}       # CNN models and the denoising of their inputs
    n_rec = len(tr_meta)
    note = (f"and {len(tr_all) - n_rec} training twins" if len(tr_all) > n_rec else "")
    train_times = [("feature model (raw)", t_raw, c_raw, n_rec, note),
                   ("feature model (denoised)", t_den, c_den, n_rec, note)]
    layout = None
    if not args.skip_cnn:
        cnns, cnn_denoise, cnn_times, layout = train_cnns(
            rep, st, work, args, train, test, tr_all, te_meta, train_snr, fkey, epochs)
        models.update(cnns)
        train_times += cnn_times

    # -- evaluation at each SNR --
    results: dict[tuple[str, object], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def evaluate():
        for snr in SNRS:
            for name, table in (("feature", test_raw), ("feature+denoise", test_den)):
                clf = models[name]
                X, Y = design(te_meta, table[snr], clf.feature_names_in_)
                results[name, snr] = (Y, clf.predict(X), clf.predict_proba(X))
            for name, denoise in cnn_denoise.items():
                Xc = cnn_design(test, test.good, snr, layout, denoise)
                Y = te_meta[list(FAULT_LABELS)].to_numpy().astype(int)
                results[name, snr] = (Y, models[name].predict(Xc), models[name].predict_proba(Xc))

    st.run("evaluate test set (all models, all SNRs)", evaluate)
    names = list(models)

    rep.heading("Training")
    rep.table(pd.DataFrame([{"model": m, "records": n, "train s": t,
                             "cached": "yes (time of the original fit)" if c else "no",
                             "note": note} for m, t, c, n, note in train_times]))
    snr_tables(rep, results, names, models, len(te_meta), args.test_seed)
    visibility_tables(rep, results, names, te_meta, SNRS)
    rotor_table = rotor_range_table(rep, st, args, tr_meta, te_meta, test_raw, fit_subset)
    learning_curve_table(rep, st, tr_meta, te_meta, test_raw, fit_subset, fm_raw, t_raw)
    if not args.skip_candidates:
        extra = None
        if args.extra_train_n > 0:
            extra = st.run("generate second train set ('2x records' candidate)",
                           lambda: make_dataset(work, "train", args.extra_train_n,
                                                args.extra_train_seed, twins=twins))
        candidates_section(rep, st, work, args, train, tr_all, te_meta, test_raw, test_den,
                           extra, test)
    goals_table(rep, results, names, rotor_table, context)
    conds = conditions(models)
    severity_table(rep, results, conds, te_meta)
    separability_table(rep, results, te_meta, test_raw, fm_raw)
    label_cost_table(rep, results, conds)
    group_tables(rep, results, conds, te_meta)
    confusion_tables(rep, results)

    rep.heading("Stage timings")
    stages = st.frame()
    stages.loc[len(stages)] = ["total", time.perf_counter() - t_all, ""]
    rep.table(stages)
    if args.out:
        rep.write(Path(args.out))
        print(f"\nMarkdown written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
