"""Dataset generation of the default run's training config: the first attempt of the next shard
drawn ahead in a thread while the current shard integrates, against drawing it in turn.

The scenario draw (pre-checks of the linear model: pure Python) and the batched kernel (compiled,
the GIL released) then overlap.  Both modes make the same dataset bit for bit (checked: a hash
of the good records' signals and of the metadata).  Prints the median wall time of
``--repeat`` interleaved runs of each mode (default 3), records/s and the ratio.

    python benchmarks/bench_generate.py                 # 384 records, 3 repeats
    python benchmarks/bench_generate.py --n 1024 --repeat 2
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import rotorfault.simulate.dataset as dataset_module
from rotorfault.pipelines.run_config import load_run_config


def generate_once(cfg, root: Path, ahead: bool) -> tuple[float, str]:
    """Wall time of one generation and a hash of what it wrote."""
    original = dataset_module._draws_ahead
    if not ahead:
        dataset_module._draws_ahead = lambda c: False
    try:
        t = time.perf_counter()
        ds = dataset_module.generate_dataset(root, cfg)
        elapsed = time.perf_counter() - t
    finally:
        dataset_module._draws_ahead = original
    digest = hashlib.sha256(np.ascontiguousarray(ds.signals(ds.good)).tobytes())
    digest.update(ds.metadata.to_csv().encode())
    return elapsed, digest.hexdigest()[:16]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=384, help="records (default 384)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each mode (default 3)")
    args = parser.parse_args(argv)
    if args.n < 1 or args.repeat < 1:
        parser.error("--n and --repeat must be >= 1")
    cfg = dataclasses.replace(load_run_config(None).generation, n_records=args.n,
                              name="bench-generate")
    times: dict[bool, list[float]] = {True: [], False: []}
    hashes = set()
    with tempfile.TemporaryDirectory() as tmp:
        generate_once(dataclasses.replace(cfg, n_records=cfg.shard_size), Path(tmp) / "warm",
                      True)                                   # compile / load the kernels
        for k in range(args.repeat):
            for ahead in (False, True):
                root = Path(tmp) / f"ds_{k}_{ahead}"          # a new directory: no resume
                elapsed, digest = generate_once(cfg, root, ahead)
                times[ahead].append(elapsed)
                hashes.add(digest)
    print(f"generate {args.n} records of the default run's training config "
          f"(median of {args.repeat})")
    for ahead, label in ((False, "draw in turn"), (True, "draw ahead (thread)")):
        med = statistics.median(times[ahead])
        print(f"{label:22s} {med:7.1f} s  {args.n / med:7.1f} records/s   "
              f"runs: {', '.join(f'{t:.1f}' for t in times[ahead])}")
    ratio = statistics.median(times[False]) / statistics.median(times[True])
    print(f"speed-up {ratio:.3f}x; datasets identical: {len(hashes) == 1}")
    return 0 if len(hashes) == 1 else 1


if __name__ == "__main__":
    raise SystemExit(main())
