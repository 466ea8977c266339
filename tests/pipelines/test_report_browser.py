"""The HTML run report opens in a real browser (headless Chromium) and shows its figures."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rotorfault.pipelines.report import render_report

pytest.importorskip("matplotlib")

sys.path.insert(0, str(Path(__file__).parent))
from test_report import _examples, _metrics  # noqa: E402

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                  "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--hide-scrollbars",
                  "--window-size=1200,2000")


def _chromium() -> str:
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    if Path("/usr/bin/chromium").is_file():
        return "/usr/bin/chromium"
    pytest.skip("Chromium not installed: apt-get install chromium")


def _screenshot(report: Path, tmp: Path) -> np.ndarray:
    from matplotlib.image import imread

    shot = tmp / "shot.png"
    cmd = [_chromium(), *CHROMIUM_FLAGS, f"--user-data-dir={tmp / 'profile'}",
           f"--screenshot={shot}", report.resolve().as_uri()]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("headless Chromium took over 60 s to take the screenshot")
    assert shot.is_file(), f"no screenshot (exit {proc.returncode}):\n{proc.stderr[-2000:]}"
    img = imread(shot)  # float in [0, 1], shape (height, width, 3 or 4)
    return np.round(img[..., :3] * 255).astype(np.uint8)


def test_report_renders_in_headless_chromium(tmp_path):
    report = render_report(_metrics(), _examples(), tmp_path / "report.html")
    rgb = _screenshot(report, tmp_path)
    assert rgb.shape[:2] == (2000, 1200)
    flat = rgb.reshape(-1, 3)
    colours, counts = np.unique(flat, axis=0, return_counts=True)
    background = colours[np.argmax(counts)]
    differs = np.any(flat != background, axis=1).mean()
    assert differs > 0.05, f"only {differs:.1%} of the page differs from the background"
    assert len(colours) > 2000, f"only {len(colours)} distinct colours: figures not drawn?"
    # The header band is the dark accent colour, so the CSS applied.
    assert np.all(np.abs(rgb[20, 600].astype(int) - (15, 61, 102)) <= 3)
    # Figures loaded: plot lines in saturated colours (tab blue, red) appear in the first
    # screen, which holds the summary, the per-label table and the SNR plot.
    r, g, b = (flat[:, i].astype(int) for i in range(3))
    blue = (b - r > 120) & (b - g > 40)  # tab blue, not the darker header accent
    red = (r - g > 100) & (r - b > 100)
    assert blue.sum() > 500 and red.sum() > 500, (blue.sum(), red.sum())
