"""Feature models of ``bench_models.py`` trained on parts of the training set: held-out rotor
parameter ranges (train on one side of a factor's median, test on the other, against a
control trained on a random half) and the learning curve."""

from __future__ import annotations

import pandas as pd
from models_data import design
from models_report import Report, Stages, exact, snr_name

from rotorfault.models import holdout_split


def rotor_range_table(rep: Report, st: Stages, args, tr_meta: pd.DataFrame,
                      te_meta: pd.DataFrame, test_raw: dict, fit_subset) -> pd.DataFrame:
    """The "Held-out rotor parameter range" section; returns its table (the goals read
    it).  ``fit_subset(record_ids, name)``: the main feature model's design fitted on those
    training records (cached under ``name``), ``(model, fit s, cached?, card)``."""
    def rotor_splits():
        out = []
        params = [p.strip() for p in args.rotor_params.split(",") if p.strip()]
        half = tr_meta.sample(frac=0.5, random_state=args.train_seed)["record_id"].to_numpy()
        ctrl, t_ctrl, _, _ = fit_subset(half, "raw-half")
        for param in params:
            col = f"factor_{param}"
            lo_ids, hi_ids = holdout_split(tr_meta, "rotor", test_fraction=0.5,
                                           parameter=col)
            thr = float(tr_meta.loc[lo_ids, col].max())
            rng_ = (float(tr_meta[col].min()), float(tr_meta[col].max()))
            directions = (("low", "high"), ("high", "low")) if param == params[0] else (
                ("low", "high"),)
            for fit_side, test_side in directions:
                ids = lo_ids if fit_side == "low" else hi_ids
                clf, t_fit, _, _ = fit_subset(ids, f"raw-{param}-{fit_side}")
                v = te_meta[col].to_numpy()
                tmask = v > thr if test_side == "high" else v <= thr
                row = {"factor": param, "train on": f"{fit_side} half",
                       "split at": thr, "range": f"{rng_[0]:.3f}-{rng_[1]:.3f}",
                       "train n": len(ids), "test n": int(tmask.sum()), "fit s": t_fit}
                worst = 1.0
                for snr in (None, 40.0, 20.0, 10.0, 0.0):
                    X, Y = design(te_meta, test_raw[snr], clf.feature_names_in_)
                    e = exact(Y[tmask], clf.predict(X)[tmask])
                    ec = exact(Y[tmask], ctrl.predict(X[ctrl.feature_names_in_])[tmask])
                    row[f"{snr_name(snr)}"] = e
                    row[f"{snr_name(snr)} ctrl"] = ec
                    if snr is None or snr >= 10:
                        worst = min(worst, e)
                row["worst >=10 dB"] = worst
                out.append(row)
        return pd.DataFrame(out), t_ctrl

    rotor_table, t_ctrl = st.run("held-out rotor parameter ranges (feature model)",
                                 rotor_splits)
    rep.heading("Held-out rotor parameter range (feature model, raw features)")
    rep.table(rotor_table, note=(
        "train on the good training records whose factor lies on one side of the training "
        "median (holdout_split by='rotor', test_fraction=0.5), test on the test-seed records on "
        "the other side. Columns: exact match at each test SNR; `ctrl`: a control model trained "
        f"on a random half of the whole range (same size, fit {t_ctrl:.0f} s), scored on the "
        "same test records."))
    return rotor_table


def learning_curve_table(rep: Report, st: Stages, tr_meta: pd.DataFrame,
                         te_meta: pd.DataFrame, test_raw: dict, fit_subset, fm_raw,
                         t_raw: float) -> None:
    """The "Learning curve" section (the main raw feature model is its last point;
    ``fit_subset`` as :func:`rotor_range_table`'s)."""
    def learning_curve():
        out = []
        ids_all = tr_meta["record_id"].to_numpy()
        sizes = [n for n in (len(ids_all) // 8, len(ids_all) // 4, len(ids_all) // 2)
                 if n >= 64] + [len(ids_all)]
        for n in sizes:
            if n == len(ids_all):
                clf, t_fit = fm_raw, t_raw
            else:
                # the first n records: whole balanced blocks of the generator
                ids = ids_all[:n]
                clf, t_fit, _, _ = fit_subset(ids, f"raw-first{n}")
            row = {"train records": n, "fit s": t_fit}
            for snr in (None, 20.0, 10.0, 0.0):
                X, Y = design(te_meta, test_raw[snr], clf.feature_names_in_)
                row[snr_name(snr)] = exact(Y, clf.predict(X))
            out.append(row)
        return pd.DataFrame(out)

    curve = st.run("learning curve (feature model)", learning_curve)
    rep.heading("Learning curve (feature model, raw features)")
    rep.table(curve, note="exact match on the whole test set of a model trained on the first n "
                          "training records (whole balanced blocks); the last row is the main "
                          "model.")
