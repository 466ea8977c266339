"""Scoring many vibration files (``rotorfault score``): in this process, in local worker
processes or on a Dask cluster, with one model or with a run directory's two
(:func:`resolve_model_paths`: run-ups and coast-downs to its transient model; a two-plane
model reads a file of one probe plane with its one-plane model).  One file is
scored by :func:`~rotorfault.pipelines.score.score_file`; both names are re-exported by
:mod:`rotorfault.pipelines.score`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from pathlib import Path

from ..models.persistence import ModelFileError
from .score import (
    MAX_WINDOWS,
    READ_MODES,
    ScoreResult,
    ScoringModel,
    _check_options,
    load_scoring_model,
    score_file,
)


@functools.lru_cache(maxsize=4)
def _cached_model(path: str, sha256: str) -> ScoringModel:
    model = load_scoring_model(path)
    if model.sha256 != sha256:
        raise ModelFileError(f"{path} changed while scoring; run again")
    return model


def _score_path(path: str, model_path: str, options: dict, sha256: str = "") -> ScoreResult:
    """Worker entry point (process pool or Dask): the model is loaded once per process and
    model version (its checksum is part of the cache key)."""
    try:
        model = _cached_model(model_path, sha256)
    except (ModelFileError, OSError) as exc:
        return ScoreResult(file=path, labels=[], error=f"{path}: model: {exc}")
    return score_file(model, path, **options)


def resolve_model_paths(path: str | Path) -> tuple[str, str | None]:
    """The steady and the transient model of a model or run directory.

    A model directory (its ``card.json``) is itself, with no transient model.  A run directory
    of ``rotorfault run`` (``runs/<name>``: ``model/`` and, with a ``[transient]`` section,
    ``model_transient/``) gives both, so that :func:`score_files` reads each run-up or
    coast-down with the transient model and every other file with the steady one.

    Examples
    --------
    >>> resolve_model_paths("no/such/dir")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rotorfault.models.persistence.ModelFileError: no/such/dir is not a rotorfault model ...
    """
    p = Path(path)
    if not (p / "card.json").exists() and (p / "model" / "card.json").exists():
        transient = p / "model_transient"
        return str(p / "model"), (str(transient) if (transient / "card.json").exists()
                                  else None)
    if not (p / "card.json").exists():
        raise ModelFileError(f"{path} is not a rotorfault model (no card.json) nor a run "
                             "directory (no model/card.json)")
    return str(p), None


def _route(names: list[str], steady: str, transient: str | None, options: dict) -> list[str]:
    """The model path of each file: the transient model for a file whose speed changes over it
    (:func:`~.score_transient.file_speed_profile`) when there is one and no ``rpm`` is given,
    else the steady model (which also reports a file that cannot be read)."""
    if transient is None or options.get("rpm") is not None:
        return [steady] * len(names)
    from .score_transient import file_speed_profile

    out = []
    for name in names:
        try:
            profile = file_speed_profile(name, columns=options.get("columns"),
                                         fs=options.get("fs"))
        except (OSError, ValueError):
            profile = None
        out.append(transient if profile is not None and profile["transient"] else steady)
    return out


def score_files(model_path: str | Path, paths: Sequence[str | Path], *,
                workers: int = 1, scheduler: str | None = None,
                progress: Callable[[int, int], None] | None = None,
                **options) -> list[ScoreResult]:
    """Score many files, in this process, in local worker processes, or on a Dask cluster.

    Parameters
    ----------
    model_path : path
        Saved feature model, or a run directory (:func:`resolve_model_paths`: each run-up or
        coast-down is read by its transient model, the other files by its steady model).
    paths : sequence of path
        Vibration CSV files.
    workers : int
        Local worker processes (1: this process).
    scheduler : str, optional
        Address of a running Dask distributed scheduler (``tcp://host:8786``); the files
        are scored on its workers, which must see the same paths.
    progress : callable, optional
        ``progress(done, total)`` after each file.
    **options
        Passed to :func:`score_file` (``rpm``, ``fs``, ``units``, ``fluid``, ``columns``,
        ``max_windows``, ``evidence``, ``probe``, ``read``).

    Returns
    -------
    results : list of ScoreResult
        In the order of ``paths``.
    """
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers={workers!r} must be a positive integer")
    _check_options(options.get("rpm"), options.get("fs"), options.get("units", "m"),
                   options.get("fluid", 0), options.get("max_windows", MAX_WINDOWS))
    if options.get("read", "whole") not in READ_MODES:
        raise ValueError(f"read={options['read']!r} must be one of {', '.join(READ_MODES)}")
    steady, transient = resolve_model_paths(Path(model_path).resolve())
    loaded = {}
    for mpath in (steady, transient):
        if mpath is not None:                     # fail fast, once, on a bad model or probe
            loaded[mpath] = load_scoring_model(mpath)
            loaded[mpath].resolve_probe(options.get("probe"))
    names = [str(Path(p).resolve()) if scheduler is not None else str(p) for p in paths]
    total = len(names)
    routes = _route(names, steady, transient, options)

    def tick(done: int) -> None:
        if progress is not None:
            progress(done, total)

    shas = [loaded[r].sha256 for r in routes]
    if scheduler is not None:
        out = _score_on_dask(scheduler, routes, names, options, shas, tick)
    elif workers == 1 or total <= 1:            # in this process: the models loaded above
        out = []
        for k, (name, route) in enumerate(zip(names, routes)):
            out.append(score_file(loaded[route], name, **options))
            tick(k + 1)
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=min(workers, total)) as pool:
            futures = [pool.submit(_score_path, name, route, options, sha)
                       for name, route, sha in zip(names, routes, shas)]
            out = []
            for k, (name, fut) in enumerate(zip(names, futures)):
                out.append(_result_or_failure(fut, name))
                tick(k + 1)
    for res, route in zip(out, routes):       # (score_file names the model that read it: the
        res.model = res.model or route        # route's, or its one-plane model)
    return out


def _result_or_failure(fut, name: str) -> ScoreResult:
    """A future's result, or a failed result naming the file (a crashed worker never loses
    the batch)."""
    try:
        return fut.result()
    except Exception as exc:  # noqa: BLE001
        return ScoreResult(file=name, labels=[], error=f"{name}: worker failed: "
                           f"{type(exc).__name__}: {exc}")


def _score_on_dask(address: str, model_paths: list[str], names: list[str], options: dict,
                   shas: list[str], tick: Callable[[int], None]) -> list[ScoreResult]:
    from .dask_cluster import connect

    with connect(address) as client:
        futures = client.map(_score_path, names, model_paths, [options] * len(names), shas,
                             pure=False)
        index = {f.key: k for k, f in enumerate(futures)}
        out: list[ScoreResult | None] = [None] * len(names)
        from distributed import as_completed

        for done, fut in enumerate(as_completed(futures), start=1):
            k = index[fut.key]
            out[k] = _result_or_failure(fut, names[k])
            tick(done)
    return [r for r in out if r is not None]


__all__ = ["resolve_model_paths", "score_files"]
