"""The HTML run report: sections, embedded PNG figures, no external references, validation,
atomic replacement."""

from __future__ import annotations

import base64
import copy
import re

import numpy as np
import pytest

import rotorfault
from rotorfault.pipelines.report import SECTION_IDS, render_report

pytest.importorskip("matplotlib")

LABELS = ["unbalance", "crack", "rub", "looseness"]
COMBOS = ["none", "unbalance", "crack", "rub", "looseness", "crack+rub", "unbalance+looseness"]


def _group(n, em, hl):
    return {"n": n, "exact_match": em, "hamming_loss": hl}


def _model(seed, *, denoised=True, top_features=True):
    rng = np.random.default_rng(seed)
    d = 0.04 * seed
    per_label = {lab: {"precision": 0.81 + 0.01 * i - d, "recall": 0.72 + 0.02 * i - d,
                       "f1": 0.76 + 0.015 * i - d, "roc_auc": 0.93 - 0.01 * i - d,
                       "support": 40 + i} for i, lab in enumerate(LABELS)}
    by_snr = {"raw": {"0": 0.41 - d, "10": 0.62 - d, "20": 0.74 - d, "30": 0.79 - d,
                      "clean": 0.83 - d}}
    if denoised:
        by_snr["denoised"] = {"0": 0.52 - d, "10": 0.68 - d, "20": 0.76 - d, "30": 0.8 - d,
                              "clean": 0.83 - d}
    k = len(COMBOS)
    off = rng.integers(0, 3, (k, k)) * (1 - np.eye(k, dtype=int))
    counts = np.diag(rng.integers(15, 30, k)) + off
    model = {"exact_match": 0.8123 + 0.01 * seed, "hamming_loss": 0.0567,
             "per_label": per_label, "by_snr": by_snr,
             "by_medium": {"dry": _group(80, 0.84 - d, 0.04), "fluid": _group(80, 0.77 - d, 0.07)},
             "by_speed_band": {"below": _group(50, 0.88, 0.03), "near": _group(60, 0.66, 0.09),
                               "above": _group(50, 0.85, 0.04)},
             "by_preset": {"lab": _group(100, 0.83, 0.05), "seed001": _group(60, 0.79, 0.06)},
             "combinations": {"labels": COMBOS, "counts": counts.tolist()}}
    if top_features:
        model["top_features"] = {lab: [[f"x_amp_{h}x_um", 0.2 / (j + 1)]
                                       for j, h in enumerate(("1", "2", "3", "0p5"))]
                                 for lab in LABELS}
    return model


def _metrics():
    return {"name": "default", "labels": LABELS, "n_train": 480, "n_test": 160,
            "first_critical_rpm": {"min": 1100.0, "max": 9800.0},
            "models": {"feature": _model(0), "cnn": _model(1, top_features=False)},
            "timings_s": {"generate": 30.1, "features": 4.2, "train": 12.5}}


def _record(harmonics, medium="dry", speed_rpm=3000.0):
    orders = np.linspace(0.0, 6.0, 241)
    amp = np.full_like(orders, 0.3)
    for h, a in harmonics.items():
        amp += a * np.exp(-0.5 * ((orders - h) / 0.03) ** 2)
    t = np.linspace(0.0, 3 * 2 * np.pi, 300)
    x = sum(a * np.cos(h * t) for h, a in harmonics.items())
    y = sum(a * np.sin(h * t + 0.3) for h, a in harmonics.items())
    return {"orders": orders, "amplitude_um": amp, "x_um": x, "y_um": y,
            "speed_rpm": speed_rpm, "medium": medium}


def _examples():
    return {"healthy": _record({1.0: 5.0}), "unbalance": _record({1.0: 40.0}),
            "crack": _record({1.0: 10.0, 2.0: 8.0, 3.0: 3.0}, speed_rpm=1700.0),
            "rub": _record({0.5: 4.0, 1.0: 15.0, 2.0: 3.0}, medium="fluid"),
            "looseness": _record({0.5: 6.0, 1.0: 12.0, 2.0: 6.0, 3.0: 4.0, 4.0: 2.0})}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    path = render_report(_metrics(), _examples(), tmp_path_factory.mktemp("r") / "report.html")
    return path, path.read_text(encoding="utf-8")


def test_report_file_is_written_and_returned(report):
    path, text = report
    assert path.is_file()
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")


def test_every_section_heading_has_its_id(report):
    _, text = report
    for sid in SECTION_IDS:
        assert re.search(rf'<h2 id="{sid}">', text), sid
    assert '<footer id="footer">' in text


def test_images_are_embedded_pngs(report):
    _, text = report
    srcs = re.findall(r'<img[^>]*\ssrc="([^"]*)"', text)
    # SNR plot, 2 confusion heatmaps, medium bars, 5 examples
    assert len(srcs) == 1 + 2 + 1 + 5
    for src in srcs:
        assert src.startswith("data:image/png;base64,")
        png = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_external_references(report):
    _, text = report
    assert not re.search(r'(src|href)\s*=\s*["\']?\s*(https?:)?//', text, flags=re.I)
    assert "http://" not in text and "https://" not in text
    assert "<script" not in text.lower() and "<link" not in text.lower()
    assert "@import" not in text and "url(" not in text


def test_numbers_from_the_metrics_appear_to_three_decimals(report):
    _, text = report
    m = _metrics()
    assert "0.812" in text  # feature exact match 0.8123
    assert "0.822" in text  # cnn exact match 0.8223
    assert "0.057" in text  # Hamming loss 0.0567
    for key in ("n_train", "n_test"):
        assert str(m[key]) in text
    assert "0.930" in text  # roc_auc of unbalance
    assert "x_amp_1x_um" in text  # top features table
    assert f"rotorfault {rotorfault.__version__}" in text
    assert "30.1" in text and "46.8" in text  # a timing and the total


@pytest.mark.parametrize("path, key", [
    ((), "n_test"),
    (("models", "feature"), "by_snr"),
    (("models", "cnn"), "combinations"),
    (("models", "feature", "per_label"), "rub"),
    (("models", "feature", "by_snr"), "raw"),
    (("models", "cnn", "by_medium", "dry"), "exact_match"),
])
def test_missing_key_raises_value_error_naming_it(tmp_path, path, key):
    m = _metrics()
    node = m
    for p in path:
        node = node[p]
    del node[key]
    out = tmp_path / "report.html"
    with pytest.raises(ValueError, match=repr(key)):
        render_report(m, _examples(), out)
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_missing_example_array_raises_value_error(tmp_path):
    ex = _examples()
    del ex["crack"]["y_um"]
    with pytest.raises(ValueError, match=r"examples\['crack'\].*'y_um'"):
        render_report(_metrics(), ex, tmp_path / "report.html")


def test_bad_shapes_raise_value_error(tmp_path):
    ex = _examples()
    ex["rub"]["amplitude_um"] = ex["rub"]["amplitude_um"][:-1]
    with pytest.raises(ValueError, match="differ in shape"):
        render_report(_metrics(), ex, tmp_path / "r.html")
    m = _metrics()
    m["models"]["cnn"]["combinations"]["counts"] = [[1, 2], [3, 4]]
    with pytest.raises(ValueError, match="must have shape"):
        render_report(m, _examples(), tmp_path / "r.html")
    m = _metrics()
    m["models"]["cnn"]["by_snr"]["raw"]["(5.0, 15.0]"] = 0.5
    with pytest.raises(ValueError, match="SNR key"):
        render_report(m, _examples(), tmp_path / "r.html")


def test_existing_file_is_replaced_and_no_temp_file_left(tmp_path):
    out = tmp_path / "report.html"
    out.write_text("old report")
    assert render_report(_metrics(), {}, out, title="second run") == out
    text = out.read_text(encoding="utf-8")
    assert "old report" not in text and "<h1>second run</h1>" in text
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]


def test_failed_render_leaves_existing_file_untouched(tmp_path):
    out = tmp_path / "report.html"
    out.write_text("old report")
    m = _metrics()
    del m["labels"]
    with pytest.raises(ValueError, match="'labels'"):
        render_report(m, {}, out)
    assert out.read_text() == "old report"
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]


def test_model_without_denoised_or_top_features_renders(tmp_path):
    m = _metrics()
    for model in m["models"].values():
        del model["by_snr"]["denoised"]
        model.pop("top_features", None)
        model["per_label"]["crack"]["roc_auc"] = None  # no AUC (one class only)
    del m["timings_s"], m["first_critical_rpm"]
    out = render_report(m, _examples(), tmp_path / "sub" / "report.html")
    text = out.read_text(encoding="utf-8")
    for sid in SECTION_IDS:
        assert f'<h2 id="{sid}">' in text
    assert "No feature importances for: feature, cnn." in text
    assert "&ndash;" in text


def test_inputs_are_not_modified(tmp_path):
    m, ex = _metrics(), _examples()
    before = copy.deepcopy(m)
    render_report(m, ex, tmp_path / "report.html")
    assert m == before


def _visibility(shift=0.0):
    """A visibility block as models.visibility.visibility_report writes it (JSON: the open
    last bin's upper edge is null)."""
    edges = [0.0, 1.0, 3.0, 10.0, None]

    def curve(recalls):
        return [{"dprime_lo": lo, "dprime_hi": hi, "n": 20, "recall": r}
                for lo, hi, r in zip(edges[:-1], edges[1:], recalls)]

    labels = {lab: {"a90": a, "false_alarm_rate": 0.061 + shift, "ideal_alpha": 0.061,
                    "ideal_a90": 2.9, "n_present": 80,
                    "pod_curve": curve([0.07, 0.4, 0.93, 1.0] if a else [0.05, 0.1, 0.3, 0.6]),
                    "ideal_curve": curve([0.12, 0.6, 0.99, 1.0]),
                    "blind": {"n": 20, "recall": 0.07, "ideal_recall": 0.12}}
              for lab, a in (("crack", 7.71), ("rub", 4.2), ("looseness", None))}
    return {"labels": labels, "visible_dprime": 10.0,
            "exact_match_visible": {"0": {"exact_match": 0.587, "n": 30},
                                    "10": {"exact_match": 0.7, "n": 60},
                                    "clean": {"exact_match": 0.9, "n": 160}},
            "share_visible": {"0": 0.19, "10": 0.38, "clean": 1.0}}


def test_visibility_section_draws_the_pod_figure_and_its_tables(tmp_path):
    m = _metrics()
    m["models"]["feature"]["visibility"] = _visibility()
    m["models"]["cnn"]["visibility"] = _visibility(0.1)
    m["visibility"] = {"model": "feature", **_visibility()}
    text = render_report(m, _examples(), tmp_path / "r.html").read_text(encoding="utf-8")
    assert len(re.findall(r"<img ", text)) == 1 + 1 + 2 + 1 + 5      # plus the PoD figure
    assert 'alt="probability of detection against d&#x27;"' in text
    section = text.split('<h2 id="visibility">')[1].split("<h2 ")[0]
    assert "7.7" in section and "never" in section            # a90 per label, or never
    assert "0.587" in section and "0.190" in section          # visible-only exact match, share
    assert "0.161" in section                                 # the CNN's false-alarm rate
    assert "Visible records by kind" not in section           # no groups in these metrics


def test_visibility_section_shows_the_visible_records_by_kind(tmp_path):
    m = _metrics()
    vis = _visibility()
    vis["exact_match_visible_by"] = {
        "preset": {"lab": {"10": {"exact_match": 0.823, "n": 40}},
                   "seed001": {"10": {"exact_match": 0.556, "n": 20}}},
        "unbalance": {"fault grade": {"10": {"exact_match": 0.443, "n": 25},
                                      "clean": {"exact_match": 0.614, "n": 70}}}}
    m["models"]["feature"]["visibility"] = vis
    text = render_report(m, _examples(), tmp_path / "r.html").read_text(encoding="utf-8")
    section = text.split('<h2 id="visibility">')[1].split("<h2 ")[0]
    kinds = section.split("Visible records by kind")[1]
    for cell in ("seed001", "0.556", "fault grade", "0.443", "0.614", "(n 25)"):
        assert cell in kinds
    # a malformed group names its key
    vis["exact_match_visible_by"]["preset"]["lab"]["10"] = {"n": 40}
    with pytest.raises(ValueError, match="'exact_match'"):
        render_report(m, _examples(), tmp_path / "r2.html")
    vis["exact_match_visible_by"] = [1]
    with pytest.raises(ValueError, match="exact_match_visible_by.*must be a mapping"):
        render_report(m, _examples(), tmp_path / "r3.html")


def test_visibility_section_shows_the_faults_masked_by_the_rotors_own_lines(tmp_path):
    m = _metrics()
    vis = _visibility()
    vis["harmonic_share"] = {
        "labels": {"crack": {"n_visible": 30, "recall_by_share": [
            {"share_lo": 0.0, "share_hi": 0.3, "n": 10, "recall": 0.217},
            {"share_lo": 0.3, "share_hi": None, "n": 20, "recall": 0.934}]}},
        "exact_match_distinct": {"10": {"exact_match": 0.712, "n": 50}},
        "distinct_share": 0.3, "visible_dprime": 10.0}
    m["models"]["feature"]["visibility"] = vis
    text = render_report(m, _examples(), tmp_path / "r.html").read_text(encoding="utf-8")
    part = text.split("masked by the rotor's own lines")[1].split("<h3")[0]
    for cell in ("0-0.3", "&ge; 0.3", "0.217", "0.934", "0.712", "(n 50)"):
        assert cell in part
    del vis["harmonic_share"]["exact_match_distinct"]["10"]["n"]
    with pytest.raises(ValueError, match="exact_match_distinct.*'n'"):
        render_report(m, _examples(), tmp_path / "r2.html")


def test_report_without_visibility_says_why(report):
    _, text = report
    section = text.split('<h2 id="visibility">')[1].split("<h2 ")[0]
    assert "No fault visibilities" in section and "<img" not in section


@pytest.mark.parametrize("drop, key", [(("labels", "crack"), "pod_curve"),
                                       ((), "exact_match_visible"),
                                       (("exact_match_visible", "0"), "n")])
def test_bad_visibility_raises_value_error_naming_the_key(tmp_path, drop, key):
    m = _metrics()
    vis = _visibility()
    node = vis
    for p in drop:
        node = node[p]
    del node[key]
    m["models"]["feature"]["visibility"] = vis
    with pytest.raises(ValueError, match=repr(key)):
        render_report(m, _examples(), tmp_path / "r.html")


def _nuisance_metrics() -> dict:
    row = {"n": 8, "median_dprime_twin": 11.8, "median_dprime_nuisance": 3.3,
           "share_visible_twin": 0.75, "share_visible_nuisance": 0.5,
           "model_false_alarm_rate": 0.47, "model_recall": 0.62, "ideal_recall_twin": 1.0,
           "ideal_recall_nuisance": 0.88}
    return {"model": "feature", "snr_db": 10.0, "measure": "contract", "starts": 4,
            "other_faults": "searched", "visible_dprime": 3.0, "labels": {"crack": row}}


def test_nuisance_table_shows_both_ideals_and_bad_keys_are_named(tmp_path):
    m = _metrics()
    m["models"]["feature"]["visibility"] = _visibility()
    m["visibility"] = {"model": "feature", **_visibility()}
    m["visibility_nuisance"] = _nuisance_metrics()
    text = render_report(m, _examples(), tmp_path / "r.html").read_text(encoding="utf-8")
    section = text.split('<h2 id="visibility">')[1].split("<h2 ")[0]
    table = section.split("Against the nearest fault-free record")[1]
    assert "11.8" in table and "3.3" in table and "0.880" in table and "0.620" in table
    assert "4 search(es) per record" in table and "presence searched too" in table
    bad = _nuisance_metrics()
    del bad["labels"]["crack"]["ideal_recall_nuisance"]
    m["visibility_nuisance"] = bad
    with pytest.raises(ValueError, match="ideal_recall_nuisance"):
        render_report(m, _examples(), tmp_path / "r2.html")
