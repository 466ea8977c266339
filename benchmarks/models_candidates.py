"""Feature-model candidates of ``bench_models.py`` (issue 11 part 4: choose by measurement,
keep what helps): the run's one-plane feature model (``rotorfault run``'s ``model/one_plane``
and its default until stop 30: both probe planes as rows, the machine-independent columns, its
classifier parameters) against variants of its inputs and of its training rows, each fitted
with several model seeds on the same training set and scored on the test set at 10 dB, so that
a difference counts only where it is larger than the seed-to-seed spread.

Variants: (a) the run's model (each training record at its drawn SNR and once noise-free,
``features.train_clean_copy``); (b) + cos/sin of the phase columns; (c) + plane comparison
(log y/x amplitude ratios at 0.5X, 1X, 2X, 3X); (d) every column, absolute amplitudes
included; (e) half the training records; (f) three noise draws per training record (noise
augmentation); (2x) twice the training records (a second training set of another seed);
(g) wavelet-denoised features, with a90 per fault at 0 and 10 dB raw against denoised;
(h) without the noise-free copy; (i) one validation split for the calibration and thresholds
(``n_folds = 1``, the run's until stop 29, against its cross-fitting over five folds); (j) the
label powerset (``label_powerset``); (k) both planes of each record at once and their phasor
ratios (``features.probe = "disk+journal"``, the run's model since stop 31), scored on the test
records' two-plane features; (kg) (k) on wavelet-denoised features.  (k) and (kg) with the
training seed are also the benchmark's main feature models (:data:`MAIN_VARIANTS`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
from models_data import (
    DENOISE,
    PAIR,
    RUN,
    TRAIN_SNR,
    cached_model,
    design,
    drawn_meta,
    features,
    good_meta,
)
from models_report import Report, Stages, exact
from models_visibility import a90_at, visible

from rotorfault.features.dataset import PROBE_CHANNELS, probe_pair
from rotorfault.features.plane_ratios import two_plane_names
from rotorfault.features.table import relative_feature_names
from rotorfault.models import FeatureClassifier
from rotorfault.models.context import row_balance_weights
from rotorfault.models.visibility import UNBALANCE_KIND_NOTE, VISIBLE_DPRIME, record_kinds
from rotorfault.simulate.dataset import Dataset
from rotorfault.simulate.labels import FAULT_LABELS
from rotorfault.simulate.training_twins import twin_groups
from rotorfault.simulate.visibility import VISIBILITY_FAULTS, has_visibility

#: Test SNR (dB) of the comparison; a90 of the denoising comparison also at 0 dB.
CANDIDATE_SNR = 10.0
A90_SNRS = (0.0, 10.0)
#: Seed-to-seed spread of the exact match on a 256-record test set; it scales as
#: 1 / sqrt(test records).
SEED_SPREAD_256 = 0.03
#: Orders of the plane-comparison features.
PLANE_ORDERS = ("0p5x", "1x", "2x", "3x")
#: Noise draws per training record of the augmentation variant.
NOISE_DRAWS = 3


@dataclass(frozen=True)
class Variant:
    """One candidate: its columns (``relative``, ``phase``, ``planes`` or ``all``), its
    training rows (``all``, ``half``, ``noise``, ``more`` or ``noclean``: without the
    noise-free copy every other variant has, as the run does) and whether its features are
    wavelet-denoised (training and test alike); ``params`` are classifier parameters set over
    the run's; ``probe``: two planes read at once (one row per record, e.g. ``disk+journal``),
    "" for the one-plane rows of :func:`run_planes`."""

    key: str
    what: str
    columns: str = "relative"
    rows: str = "all"
    denoised: bool = False
    params: tuple[tuple[str, object], ...] = ()
    probe: str = ""


VARIANTS = (
    Variant("a", "the run's one-plane model: relative columns, both planes as rows"),
    Variant("b", "+ cos/sin of the phase columns", columns="phase"),
    Variant("c", "+ plane comparison: log y/x at 0.5X, 1X, 2X, 3X", columns="planes"),
    Variant("d", "all columns (absolute amplitudes included)", columns="all"),
    Variant("e", "half the training records", rows="half"),
    Variant("f", f"{NOISE_DRAWS} noise draws per training record", rows="noise"),
    Variant("2x", "2x training records (second training seed)", rows="more"),
    Variant("g", f"wavelet-denoised features ({DENOISE})", denoised=True),
    Variant("h", "without the noise-free copy of each training record", rows="noclean"),
    Variant("i", "one validation split (n_folds = 1)", params=(("n_folds", 1),)),
    Variant("j", "+ the label powerset", params=(("label_powerset", True),)),
    Variant("k", f"both planes at once and their ratios ({PAIR}: the run's model)",
            probe=PAIR),
    Variant("kg", f"(k) on wavelet-denoised features ({DENOISE})", probe=PAIR, denoised=True),
)
#: The variants the benchmark's main feature models are (seeded with the training seed): the
#: run's model, raw and denoised; their fits are shared with the candidates.
MAIN_VARIANTS = {"feature": "k", "feature+denoise": "kg"}
#: Variants the comparison needs whatever ``--candidates`` names: the reference and the
#: denoised one (the denoising table compares them).
REQUIRED_VARIANTS = ("a", "g")


def run_planes() -> list[str]:
    """Probe planes the run's one-plane feature model trains on (one row per record and plane):
    both, for a run of both planes as rows or at once (its ``model/one_plane``)."""
    if RUN.probe == "both" or probe_pair(RUN.probe):
        return list(PROBE_CHANNELS)
    return [RUN.probe]


def phase_encoding(X: pd.DataFrame) -> pd.DataFrame:
    """cos and sin of every ``*_phase_*_deg`` column (NaN stays NaN)."""
    out = {}
    for col in [c for c in X.columns if "_phase_" in c and c.endswith("_deg")]:
        rad = np.deg2rad(X[col].to_numpy(dtype=float))
        stem = col.removesuffix("_deg")
        out[f"{stem}_cos"], out[f"{stem}_sin"] = np.cos(rad), np.sin(rad)
    return pd.DataFrame(out, index=X.index)


def plane_ratios(X: pd.DataFrame) -> pd.DataFrame:
    """log(y / x) of the order amplitudes at :data:`PLANE_ORDERS` (NaN where either is not
    positive): how the two directions of the probe plane compare."""
    out = {}
    for order in PLANE_ORDERS:
        x = X[f"x_amp_{order}_um"].to_numpy(dtype=float)
        y = X[f"y_amp_{order}_um"].to_numpy(dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            out[f"log_yx_amp_{order}"] = np.where((x > 0) & (y > 0), np.log(y / x), np.nan)
    return pd.DataFrame(out, index=X.index)


def candidate_inputs(X_all: pd.DataFrame, columns: str, *, pair: bool = False
                     ) -> pd.DataFrame:
    """Model inputs of a column set from the full design (every feature + ``fluid``); with
    ``pair`` a two-plane design, whose relative set is both planes' and their ratios."""
    if pair:
        if columns != "relative":
            raise ValueError(f"a two-plane candidate takes the relative columns, not {columns!r}")
        return X_all[two_plane_names(relative_feature_names()) + ["fluid"]]
    if columns == "all":
        return X_all
    base = X_all[relative_feature_names() + ["fluid"]]
    if columns == "relative":
        return base
    if columns == "phase":
        return pd.concat([base, phase_encoding(X_all)], axis=1)
    if columns == "planes":
        return pd.concat([base, plane_ratios(X_all)], axis=1)
    raise ValueError(f"columns={columns!r}; valid: relative, phase, planes, all")


def drawn_snrs(ds: Dataset, seed: int, draw: int) -> np.ndarray:
    """Training SNR per good record: draw 0 is the benchmark's (and the run's) draw."""
    rng = np.random.default_rng(seed if draw == 0 else (seed, draw))
    return rng.uniform(*TRAIN_SNR, ds.good.size)


class TrainingRows(NamedTuple):
    """A variant's training rows: model inputs, labels, validation groups (a record's copies
    and training twins share its group), context weights (None without ``balance_context``)
    and the record of each row."""

    X: pd.DataFrame
    Y: np.ndarray
    groups: np.ndarray
    weights: np.ndarray | None
    records: np.ndarray


def training_rows(work: Path, ds: Dataset, meta: pd.DataFrame, seed: int, *, draws: int = 1,
                  denoised: bool = False, id_offset: int = 0,
                  clean: bool = RUN.train_clean_copy, probe: str = ""):
    """Full design, labels, validation groups and records (record ids + ``id_offset``) of a
    training set: one row per good record (its training twins included), plane and noise
    draw, and with ``clean`` (the run's default) one more noise-free row per record and
    plane; ``probe``: two planes at once, one row per record (and draw) instead of one per
    plane.  A twin's group is its record's (:func:`twin_groups`), as in the run."""
    Xs, Ys, records = [], [], []
    for draw in range(draws + int(clean)):
        snrs = drawn_snrs(ds, seed, draw) if draw < draws else None
        tag = ("clean" if snrs is None else "drawn0-40" + (f"-draw{draw}" if draw else "")) + (
            f"-{DENOISE}" if denoised else "")
        for plane in [probe] if probe else run_planes():
            feats = features(work, ds, tag, snrs, DENOISE if denoised else None, probe=plane)
            X, Y = design(meta, feats)
            Xs.append(X)
            Ys.append(Y)
            records.append(feats["record_id"].to_numpy())
    ids = np.concatenate(records)
    return (pd.concat(Xs, ignore_index=True), np.concatenate(Ys),
            twin_groups(ds.metadata, ids) + id_offset, ids + id_offset)


def _mean_sd(values) -> str:
    v = np.asarray(values, dtype=float)
    if np.all(np.isnan(v)):
        return "never"
    if np.any(np.isnan(v)):
        return f"{np.nanmean(v):.2f} ({int(np.isnan(v).sum())} of {v.size} seeds never)"
    sd = v.std(ddof=1) if v.size > 1 else 0.0
    return f"{v.mean():.3f} ± {sd:.3f}"


def kind_table(rep: Report, variants, seeds, preds, te_meta: pd.DataFrame, Y_te: np.ndarray,
               vis: dict) -> None:
    """Exact match over the visible records of each kind (preset x unbalance grade) at each
    of :data:`A90_SNRS`, mean ± sd over the model seeds: where the visible shortfall sits."""
    kinds = record_kinds(te_meta["preset"].to_numpy(),
                         Y_te[:, FAULT_LABELS.index("unbalance")])["preset_unbalance"]
    rows = []
    for kind in sorted(set(kinds)):
        for snr in A90_SNRS:
            sel = (kinds == kind) & vis[snr]
            row = {"kind": kind, "SNR": f"{snr:g} dB", "visible records": int(sel.sum())}
            for v in variants:
                row[f"({v.key})"] = (_mean_sd([exact(Y_te[sel], preds[v.key, s, snr][sel])
                                               for s in seeds]) if sel.any() else "-")
            rows.append(row)
    rep.table(pd.DataFrame(rows), "exact match on the visible records, by kind of record",
              note="kind: the record's preset and whether its unbalance is fault grade. "
                   + UNBALANCE_KIND_NOTE)


def variant(key: str) -> Variant:
    """The variant of that key."""
    return next(v for v in VARIANTS if v.key == key)


#: Training rows of each variant, built once per benchmark run (the main models and the
#: candidates share them).
_ROWS: dict[tuple[str, str, int], TrainingRows] = {}


def variant_rows(work: Path, args, train: Dataset, tr_meta: pd.DataFrame, v: Variant,
                 extra: Dataset | None = None) -> TrainingRows:
    """A variant's training rows (built once per training set and variant; ``tr_meta``: the
    good records, training twins included)."""
    memo = (train.info["fingerprint"], v.key, args.train_seed)
    if memo in _ROWS:
        return _ROWS[memo]
    metas = [tr_meta]
    X, Y, g, r = training_rows(work, train, tr_meta, args.train_seed,
                               draws=NOISE_DRAWS if v.rows == "noise" else 1,
                               denoised=v.denoised,
                               clean=RUN.train_clean_copy and v.rows != "noclean",
                               probe=v.probe)
    drawn = drawn_meta(tr_meta)["record_id"].to_numpy()
    if v.rows == "half":
        m = np.isin(g, drawn[: len(drawn) // 2])   # whole balanced blocks, and their twins
        X, Y, g, r = X[m].reset_index(drop=True), Y[m], g[m], r[m]
    if v.rows == "more":
        offset = int(tr_meta["record_id"].max()) + 1
        extra_meta = good_meta(extra)
        X2, Y2, g2, r2 = training_rows(work, extra, extra_meta, args.extra_train_seed,
                                       id_offset=offset, probe=v.probe)
        metas.append(extra_meta.assign(record_id=extra_meta["record_id"] + offset))
        X, Y = pd.concat([X, X2], ignore_index=True), np.vstack([Y, Y2])
        g, r = np.concatenate([g, g2]), np.concatenate([r, r2])
    _ROWS[memo] = TrainingRows(candidate_inputs(X, v.columns, pair=bool(v.probe)), Y, g,
                               row_weights(pd.concat(metas, ignore_index=True), r), r)
    return _ROWS[memo]


def row_weights(meta: pd.DataFrame, groups: np.ndarray) -> np.ndarray | None:
    """The run's context-balance weights of training rows (records ``groups``), or None when
    the run's feature models do not balance the context (``balance_context``)."""
    return row_balance_weights(meta, groups, FAULT_LABELS) if RUN.balance_context else None


def variant_key(args, train: Dataset, v: Variant, extra: Dataset | None = None) -> str:
    """Cache key of a variant's fits (the training set, the run's parameters, the variant)."""
    params = json.dumps(RUN.feature_params, sort_keys=True)
    fparams = json.dumps(FeatureClassifier().get_params(), sort_keys=True, default=str)
    design = (f"{v.key}|{v.columns}|{v.rows}|{v.denoised}|{v.params}|{v.probe}|{DENOISE}|"
              f"{NOISE_DRAWS}|clean={RUN.train_clean_copy}"      # not the description
              + ("|balance_context" if RUN.balance_context else ""))
    key = (f"{train.info['fingerprint']}|{args.train_n}|{args.train_seed}|{TRAIN_SNR}|"
           f"{run_planes()}|{params}|{fparams}|{design}")
    if v.rows == "more":
        key += f"|{extra.info['fingerprint']}|{args.extra_train_seed}"
    return key


def fit_rows(X: pd.DataFrame, Y: np.ndarray, g: np.ndarray, W: np.ndarray | None, seed: int,
             v: Variant, records: np.ndarray):
    """The run's feature classifier (its parameters, and the variant's) on these rows
    (validation groups ``g``, weighted by ``W``: :func:`row_weights`; ``records``: the
    record of each row, for the card's counts)."""
    model = FeatureClassifier(allow_nan=True, random_state=seed, label_names=list(FAULT_LABELS),
                              **{**RUN.feature_params, **dict(v.params)})
    model.fit(X, Y, groups=g, sample_weight=W)
    ids = np.unique(records)
    return model, {"n_rows": len(X), "n_records": int(np.unique(g).size),
                   "n_twins": int(ids.size - np.unique(g).size)}


def variant_model(work: Path, args, train: Dataset, tr_meta: pd.DataFrame, v: Variant,
                  seed: int, extra: Dataset | None = None):
    """A variant fitted with one model seed (cached under ``--work``): ``(model, fit s,
    cached?, card)``; its training rows (:func:`variant_rows`) are built only if the fit is
    not cached."""
    def fit():
        rows = variant_rows(work, args, train, tr_meta, v, extra)
        return fit_rows(rows.X, rows.Y, rows.groups, rows.weights, seed, v, rows.records)
    return cached_model(work, f"candidate-{v.key}-seed{seed}-n{args.train_n}",
                        f"{variant_key(args, train, v, extra)}|{seed}", fit)


def candidates_section(rep: Report, st: Stages, work: Path, args, train: Dataset,
                       tr_meta: pd.DataFrame, te_meta: pd.DataFrame, test_raw: dict,
                       test_den: dict, extra: Dataset | None, test: Dataset
                       ) -> pd.DataFrame | None:
    """Fit every variant with ``args.candidate_seeds`` model seeds, print the comparison
    tables; returns the summary table (None when the test set has no visibilities)."""
    rep.heading("Feature-model candidates (issue 11 part 4)")
    if not has_visibility(te_meta):
        rep.text("the test set carries no fault visibilities: candidates skipped")
        return None
    seeds = [args.train_seed + k for k in range(args.candidate_seeds)]
    chosen = (args.candidates | set(REQUIRED_VARIANTS) if args.candidates
              else {v.key for v in VARIANTS})
    variants = [v for v in VARIANTS if (v.rows != "more" or extra is not None)
                and v.key in chosen]
    vis = {snr: visible(te_meta, snr) for snr in A90_SNRS}
    Y_te = te_meta[list(FAULT_LABELS)].to_numpy().astype(int)

    def fit_all():
        out = {}
        for v in variants:
            for seed in seeds:
                model, t_fit, _, card = variant_model(work, args, train, tr_meta, v, seed,
                                                      extra)
                out[v.key, seed] = (model, t_fit, card)
        return out

    fitted = st.run(f"feature-model candidates ({len(variants)} variants x {len(seeds)} "
                    "model seeds)", fit_all)

    test_pair: dict[tuple[str, bool, float], pd.DataFrame] = {}

    def test_table(v: Variant, snr: float) -> pd.DataFrame:
        """The test records' features as the variant reads them (its planes, its denoising;
        the one-plane variants read the first plane's columns of the two-plane tables)."""
        if not v.probe or v.probe == PAIR:
            return (test_den if v.denoised else test_raw)[snr]
        if (v.probe, v.denoised, snr) not in test_pair:   # another pair's features
            tag = ("clean" if snr is None else f"snr{snr:g}") + (
                f"-{DENOISE}" if v.denoised else "")
            test_pair[v.probe, v.denoised, snr] = features(
                work, test, tag, snr, DENOISE if v.denoised else None, probe=v.probe)
        return test_pair[v.probe, v.denoised, snr]

    def predict(v: Variant, seed: int, snr: float) -> np.ndarray:
        model = fitted[v.key, seed][0]
        X, _ = design(te_meta, test_table(v, snr))
        X = candidate_inputs(X, v.columns, pair=bool(v.probe))
        return model.predict(X[list(model.feature_names_in_)])

    preds = {(v.key, s, snr): predict(v, s, snr) for v in variants for s in seeds
             for snr in A90_SNRS}
    n_test = len(te_meta)
    spread = SEED_SPREAD_256 * np.sqrt(256 / n_test)
    vis10 = vis[CANDIDATE_SNR]
    scores = {}
    for v in variants:
        ex = [exact(Y_te, preds[v.key, s, CANDIDATE_SNR]) for s in seeds]
        exv = [exact(Y_te[vis10], preds[v.key, s, CANDIDATE_SNR][vis10]) for s in seeds]
        scores[v.key] = (np.array(ex), np.array(exv))
    base_ex, base_exv = scores["a"]

    def needed(a: np.ndarray, b: np.ndarray) -> float:
        """The change of a mean that counts: the seed-to-seed spread, or two standard errors
        of the difference of the two means over the seeds where those are larger."""
        if len(seeds) < 2:
            return spread
        return max(spread, 2.0 * np.sqrt((a.var(ddof=1) + b.var(ddof=1)) / len(seeds)))

    def verdict(v_key: str) -> str:
        words = []
        for what, j in (("exact", 0), ("visible", 1)):
            base, ours = scores["a"][j], scores[v_key][j]
            d = ours.mean() - base.mean()
            if d > needed(base, ours):
                words.append(f"{what} better")
            elif d < -needed(base, ours):
                words.append(f"{what} worse")
        return ", ".join(words) or "within seed noise"

    rows, label_rows = [], []
    for v in variants:
        ex, exv = scores[v.key]
        card = fitted[v.key, seeds[0]][2]
        d_ex, d_exv = ex.mean() - base_ex.mean(), exv.mean() - base_exv.mean()
        rows.append({"variant": v.key, "what": v.what,
                     "train records": card.get("n_records"), "train twins": card.get("n_twins"),
                     "train rows": card.get("n_rows"),
                     "fit s": float(np.mean([fitted[v.key, s][1] for s in seeds])),
                     "exact": _mean_sd(ex), f"exact visible (n={int(vis10.sum())})":
                         _mean_sd(exv),
                     "Δ exact": d_ex if v.key != "a" else np.nan,
                     "Δ visible": d_exv if v.key != "a" else np.nan,
                     "needed": "-" if v.key == "a" else
                         f"{needed(base_ex, ex):.3f} / {needed(base_exv, exv):.3f}",
                     "verdict": "reference" if v.key == "a" else verdict(v.key)})
        lrow = {"variant": v.key}
        for k, lab in enumerate(FAULT_LABELS):
            P = [preds[v.key, s, CANDIDATE_SNR][:, k] for s in seeds]
            lrow[f"acc {lab}"] = _mean_sd([np.mean(p == Y_te[:, k]) for p in P])
            lrow[f"FA {lab}"] = _mean_sd([np.mean(p[Y_te[:, k] == 0]) for p in P])
        label_rows.append(lrow)
    summary = pd.DataFrame(rows)
    rep.table(summary, f"exact match at {CANDIDATE_SNR:g} dB ({n_test} test records; mean ± sd "
              f"over {len(seeds)} model seeds)", note=(
                  f"exact visible: over the test records whose present crack, rub and "
                  f"looseness all reach d' >= {VISIBLE_DPRIME:g} at {CANDIDATE_SNR:g} dB (disk "
                  f"probes; records without them included). Δ: mean against (a). A variant "
                  f"counts only where it moves a mean by more than `needed` (exact / "
                  f"visible): the seed-to-seed spread, ±{spread:.3f} here ({SEED_SPREAD_256} "
                  f"on 256 test records, scaled by 1/sqrt(n)), or two standard errors of the "
                  f"difference of the means over the seeds where that is larger. Model seeds "
                  f"change the validation split and the boosting; "
                  f"the training noise draws stay those of the training seed. Every variant "
                  f"is scored on the disk-probe test features, (k) on the disk and journal "
                  f"planes' (the visible records stay those of the disk probes' d')."))
    rep.table(pd.DataFrame(label_rows), f"per-label accuracy and false-alarm rate at "
              f"{CANDIDATE_SNR:g} dB (mean ± sd over model seeds)")
    kind_table(rep, variants, seeds, preds, te_meta, Y_te, vis)
    rows = []
    den = next(v for v in variants if v.denoised)
    for fault in VISIBILITY_FAULTS:
        k = FAULT_LABELS.index(fault)
        for snr in A90_SNRS:
            row = {"fault": fault, "SNR": f"{snr:g} dB"}
            for v, name in ((VARIANTS[0], "raw"), (den, "denoised")):
                P = [preds[v.key, s, snr] for s in seeds]
                row[f"a90 {name}"] = _mean_sd([a90_at(Y_te, p, te_meta, snr, fault) for p in P])
                row[f"FA {name}"] = _mean_sd([np.mean(p[Y_te[:, k] == 0, k]) for p in P])
                row[f"exact visible {name}"] = _mean_sd(
                    [exact(Y_te[vis[snr]], p[vis[snr]]) for p in P])
            rows.append(row)
    rep.table(pd.DataFrame(rows), "wavelet denoising: a90 per fault, raw (a) against denoised "
              "(g)", note=(
                  "a90: d' (disk probes) where the recall over the fault's present test "
                  "records at that SNR reaches 0.9 ('never': not reached); FA: false-alarm "
                  "rate of the label; exact visible: exact match over the visible records at "
                  "that SNR. Both models have the same design and training records, "
                  "differing only in the denoising of training and test features."))
    return summary
