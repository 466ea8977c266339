"""Start-up time of the command line: ``rotorfault --version``, ``--help`` and ``score`` of one
file, each in a new process, against the floor of Python itself.

Prints the median of ``--repeat`` wall times (default 3) of a cold and a warm call:

- cold: an empty Numba cache (a fresh ``NUMBA_CACHE_DIR`` for every call), so ``score``
  compiles the feature kernels it runs;
- warm: the cache that an earlier call filled, as every call after the first one finds it.

The kernels compiled in each call are counted from ``NUMBA_DEBUG_CACHE`` ("data saved"): a warm
call should compile none. The file system's page cache is not dropped, so "cold" is the first
call after an install or an upgrade, not after a reboot.

The model it scores is made first, not timed, in a temporary directory: a small dataset
(``rotorfault generate``), a feature model (``rotorfault train``) and one recording
(``rotorfault simulate``). ``--ref`` times the same commands for another commit of the package
(extracted with ``git archive`` and put first on ``PYTHONPATH``) in the same run.

    python benchmarks/bench_cli.py
    python benchmarks/bench_cli.py --ref HEAD~1 --repeat 5
"""

from __future__ import annotations

import argparse
import io
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

#: A generation config that finishes in seconds (one preset, short records).
TINY_CONFIG = """\
name = "bench-cli"
seed = 0
n_records = 32
shard_size = 32
presets = ["lab"]
max_attempts = 2

[record]
duration_s = 0.5
fs_hz = 5000.0

[speed]
ratio = [0.5, 1.3]

[overrides]
transient_s = 0.4
"""

ROOT = Path(__file__).resolve().parent.parent


def rotorfault_script() -> Path:
    """The ``rotorfault`` console script next to this interpreter."""
    script = Path(sys.executable).with_name("rotorfault")
    if not script.exists():
        sys.exit(f"no rotorfault console script next to {sys.executable}; pip install -e .")
    return script


def run(cmd: list[str], env: dict[str, str] | None = None,
        check: bool = True) -> tuple[float, subprocess.CompletedProcess]:
    """Wall time of ``cmd`` in a new process, and its result."""
    t = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t
    if check and done.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    return wall, done


def make_inputs(work: Path, script: Path) -> tuple[Path, Path]:
    """A trained feature model and one CSV recording with a keyphasor, under ``work``."""
    (work / "config.toml").write_text(TINY_CONFIG)
    steps = [
        ["generate", "--config", str(work / "config.toml"), "--out", str(work / "data")],
        ["train", "--data", str(work / "data"), "--out", str(work / "model"),
         "--snr-range", "clean"],
        ["simulate", "--preset", "lab", "--speed-rpm", "2500", "--crack-depth", "0.5",
         "--unbalance-um", "20", "--duration", "0.5", "--fs", "5000", "--keyphasor",
         "--out", str(work / "one.csv")],
    ]
    for step in steps:
        wall, _ = run([str(script), *step])
        print(f"  set-up: rotorfault {step[0]} ({wall:.1f} s)", file=sys.stderr)
    return work / "model", work / "one.csv"


def extract_ref(ref: str, into: Path) -> Path:
    """The package at git ``ref``, extracted under ``into``; returns the directory to put on
    ``PYTHONPATH``."""
    blob = subprocess.run(["git", "-C", str(ROOT), "archive", ref, "rotorfault"],
                          capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(blob)) as tar:
        tar.extractall(into, filter="data")
    return into


def time_case(cmd: list[str], base_env: dict[str, str], cache_root: Path, repeat: int,
              check_out: str | None) -> dict[str, tuple[float, int]]:
    """``{"cold": (median s, kernels compiled), "warm": ...}`` for ``cmd``."""
    result = {}
    warm_dir = None
    for mode in ("cold", "warm"):
        walls, compiled = [], []
        for k in range(repeat):
            if mode == "cold" or warm_dir is None:
                cache = Path(tempfile.mkdtemp(prefix=f"numba-{mode}-{k}-", dir=cache_root))
            else:
                cache = warm_dir
            env = {**base_env, "NUMBA_CACHE_DIR": str(cache), "NUMBA_DEBUG_CACHE": "1"}
            wall, done = run(cmd, env=env)
            if check_out is not None and check_out not in done.stdout:
                sys.exit(f"{' '.join(cmd)}: {check_out!r} not in its output:\n{done.stdout}")
            walls.append(wall)
            compiled.append((done.stdout + done.stderr).count("data saved to"))
            warm_dir = cache
        result[mode] = (statistics.median(walls), max(compiled))
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="calls per figure (median; default 3)")
    ap.add_argument("--ref", help="also time this git commit of the package (e.g. HEAD~1)")
    ap.add_argument("--keep", help="make the model here and keep it (default: a temp dir)")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be >= 1")
    script = rotorfault_script()
    py = sys.executable
    with tempfile.TemporaryDirectory(prefix="bench-cli-") as tmp:
        tmp_path = Path(tmp)
        work = Path(args.keep) if args.keep else tmp_path / "inputs"
        work.mkdir(parents=True, exist_ok=True)
        model, one = (work / "model", work / "one.csv") if (work / "model").exists() \
            and (work / "one.csv").exists() else make_inputs(work, script)
        env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
        env.pop("PYTHONPATH", None)
        rf = [str(script)]
        score_cmd = ["score", str(model), str(one)]
        cases: list[tuple[str, list[str], dict[str, str], str | None]] = [
            ("python -c pass", [py, "-c", "pass"], env, None),
            ("python -c 'import numpy'", [py, "-c", "import numpy"], env, None),
            ("floor of score: its imports", [py, "-c", "import pandas, scipy.signal, numba, "
                                             "pywt, sklearn.ensemble"], env, None),
            ("rotorfault --version", [*rf, "--version"], env, "rotorfault"),
            ("rotorfault --help", [*rf, "--help"], env, "usage"),
            ("rotorfault score MODEL one.csv", [*rf, *score_cmd], env, "scored 1 of 1"),
        ]
        if args.ref:
            ref_env = {**env, "PYTHONPATH": str(extract_ref(args.ref, tmp_path / "ref"))}
            cases += [(f"[{args.ref}] rotorfault --version", [*rf, "--version"], ref_env,
                       "rotorfault"),
                      (f"[{args.ref}] rotorfault --help", [*rf, "--help"], ref_env, "usage"),
                      (f"[{args.ref}] rotorfault score MODEL one.csv", [*rf, *score_cmd],
                       ref_env, "scored 1 of 1")]
        caches = tmp_path / "numba"
        caches.mkdir()
        print(f"rotorfault start-up: median of {args.repeat} new processes, wall seconds "
              f"({sys.platform}, {os.cpu_count()} CPUs, Python {sys.version.split()[0]})")
        print("cold: empty Numba cache; warm: the cache an earlier call filled\n")
        print(f"{'command':42s} {'cold':>7s} {'warm':>7s}   kernels compiled cold / warm")
        for name, cmd, case_env, expect in cases:
            got = time_case(cmd, case_env, caches, args.repeat, expect)
            (cold, n_cold), (warm, n_warm) = got["cold"], got["warm"]
            kernels = f"{n_cold} / {n_warm}" if "rotorfault score" in name else ""
            print(f"{name:42s} {cold:7.2f} {warm:7.2f}   {kernels}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
