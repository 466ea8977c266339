"""The waveform CNN of ``bench_models.py``: the input layout every record allows, its inputs
and the fits on raw and on wavelet-denoised waveforms (cached in the work dir)."""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np
import pandas as pd
from models_data import DENOISE, TRAIN_SNR, cached_model
from models_report import Report, Stages

from rotorfault.features.wavelet import denoise_records
from rotorfault.models import WaveformCNN, training
from rotorfault.models.training import CNN_CHANNELS, train_cnn_model
from rotorfault.models.waveform_cnn import (
    CNN_INPUTS_VERSION,
    cnn_inputs,
    resample_to_revolutions,
)
from rotorfault.simulate.dataset import Dataset
from rotorfault.simulate.labels import FAULT_LABELS

#: Points per revolution ``train_cnn_model`` uses, and its default number of revolutions.
CNN_LIB_LAYOUT = (int(getattr(training, "CNN_SAMPLES_PER_REV", 64)), 16)


def cnn_layout(datasets: list[Dataset]) -> tuple[int, int]:
    """(samples_per_rev, n_revs) that every record of the datasets allows, found by asking
    ``resample_to_revolutions`` itself (it refuses records holding fewer than ``n_revs``
    revolutions and a grid too fine for the sample rate): the library's points per
    revolution, halved until the fastest record passes; at most 16 revolutions."""
    fs, n = datasets[0].fs, datasets[0].n_samples
    speeds = np.concatenate([ds.metadata.loc[ds.metadata["good"], "speed_hz"].to_numpy()
                             for ds in datasets])
    n_revs = min(CNN_LIB_LAYOUT[1], int(np.floor(speeds.min() * n / fs)))
    spr = CNN_LIB_LAYOUT[0]
    while spr > 4:
        try:
            resample_to_revolutions(np.zeros((2, 1, n)), fs, [speeds.min(), speeds.max()],
                                    samples_per_rev=spr, n_revs=n_revs)
            break
        except ValueError:
            spr //= 2
    return spr, n_revs


def cnn_via_library(layout: tuple[int, int]) -> bool:
    """Whether ``train_cnn_model`` can build inputs of this layout."""
    takes_revs = "n_revs" in inspect.signature(train_cnn_model).parameters
    return layout[0] == CNN_LIB_LAYOUT[0] and (takes_revs or layout[1] == CNN_LIB_LAYOUT[1])


def cnn_design(ds: Dataset, ids: np.ndarray, snr, layout, denoise=None, batch: int = 256
               ) -> np.ndarray:
    """CNN inputs as ``train_cnn_model`` builds them (disk and journal probes, optionally
    wavelet-denoised, medium and size channels), in batches, with the given
    (samples_per_rev, n_revs)."""
    meta = ds.metadata.iloc[ids]
    out = []
    for k in range(0, ids.size, batch):
        chunk = ids[k: k + batch]
        s = None if snr is None else (snr if np.ndim(snr) == 0 else snr[k: k + batch])
        sig = ds.signals(chunk, channels=CNN_CHANNELS, snr_db=s)
        mm = meta.iloc[k: k + batch]
        if denoise is not None:
            sig = denoise_records(sig, ds.fs, mm["speed_hz"].to_numpy(), denoise)
        out.append(cnn_inputs(sig, ds.fs, mm["speed_hz"].to_numpy(), mm["fluid"].to_numpy(),
                              samples_per_rev=layout[0], n_revs=layout[1]))
    return np.concatenate(out)


def train_cnns(rep: Report, st: Stages, work: Path, args, train: Dataset, test: Dataset,
               tr_meta: pd.DataFrame, te_meta: pd.DataFrame, train_snr: np.ndarray,
               fkey: str, epochs: int):
    """Fit (or load) the CNN on raw and on denoised waveforms.

    Returns (models name -> model, name -> denoise rule of its inputs, training-table rows,
    layout)."""
    cparams = {"epochs": epochs, "width": args.cnn_width, "patience": args.cnn_patience}
    layout = cnn_layout([train, test])
    speeds = pd.concat([tr_meta["speed_hz"], te_meta["speed_hz"]])
    slow = int((speeds * train.n_samples / train.fs < CNN_LIB_LAYOUT[1]).sum())
    why = (f"{slow} of {len(speeds)} records hold fewer than {CNN_LIB_LAYOUT[1]} "
           f"revolutions (slowest {speeds.min():.1f} Hz, fastest {speeds.max():.0f} Hz)")
    if cnn_via_library(layout):
        cnn_how = (f"train_cnn_model, {layout[0]} samples/rev x {layout[1]} revolutions"
                   + (f" ({why})" if layout[1] != CNN_LIB_LAYOUT[1] else ""))
    else:
        cnn_how = (
            f"train_cnn_model cannot build these records' inputs ({why}; at "
            f"{CNN_LIB_LAYOUT[0]} samples/rev resample_to_revolutions refuses the fastest "
            f"record, or train_cnn_model has no n_revs): WaveformCNN is fitted directly on "
            f"the same inputs (same channels, same per-record SNR draws) at {layout[0]} "
            f"samples/rev x {layout[1]} revolutions")
    rep.text(f"CNN inputs: {cnn_how}")

    def fit_cnn(denoise):
        if cnn_via_library(layout):
            revs = {} if layout[1] == CNN_LIB_LAYOUT[1] else {"n_revs": layout[1]}
            model, info = train_cnn_model(train, snr_range=TRAIN_SNR, denoise=denoise,
                                          seed=args.train_seed, **revs, **cparams)
        else:
            X = cnn_design(train, train.good, train_snr, layout, denoise)
            Y = tr_meta[list(FAULT_LABELS)].to_numpy().astype(int)
            model = WaveformCNN(random_state=args.train_seed, **cparams).fit(X, Y)
            info = {"n_records": len(X), "snr_range": list(TRAIN_SNR),
                    "data_fingerprint": train.info["fingerprint"], "denoise": denoise}
        info = {**info, "layout": list(layout), "epochs_run": len(model.history_),
                "best_val_loss": float(min(v for _, v in model.history_)),
                "last_train_loss": float(model.history_[-1][0])}
        return model, info

    models, cnn_denoise, train_times = {}, {}, []
    for name, denoise in (("cnn", None), ("cnn+denoise", DENOISE)):
        ckey = fkey + f"|cnn|{sorted(cparams.items())}|{layout}|inputs{CNN_INPUTS_VERSION}"
        tag = "cnn"
        if denoise is not None:
            ckey, tag = ckey + f"|{denoise}", f"cnn-{denoise}"
        cnn, t_cnn, c_cnn, card = st.run(f"train {name}", lambda ckey=ckey, tag=tag,
                                         denoise=denoise: cached_model(
            work, f"{tag}-n{args.train_n}", ckey, lambda: fit_cnn(denoise)))
        models[name] = cnn
        cnn_denoise[name] = denoise
        train_times.append((name, t_cnn, c_cnn, train.good.size,
                            f"width {args.cnn_width}, max {epochs} epochs, patience "
                            f"{args.cnn_patience}, {layout[0]} samples/rev x {layout[1]} "
                            f"revs: ran {card.get('epochs_run')} epochs, best val loss "
                            f"{card.get('best_val_loss', np.nan):.4f}"))
    return models, cnn_denoise, train_times, layout
