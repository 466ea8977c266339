"""Start-up cost, by what gets imported (no timings): the command line answers ``--help``,
``--version`` and bad arguments from the standard library; the stage packages load their
names on first use; a feature model loads without torch and still refuses untrusted types."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import rotorfault.features
import rotorfault.models
import rotorfault.simulate

#: Packages none of the quick answers of the command line may import.
HEAVY = ("numpy", "pandas", "scipy", "sklearn", "skops", "torch", "numba", "pywt")


def _fresh(code: str) -> dict:
    """Run ``code`` in a new interpreter; it prints one JSON object as its last line."""
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


@pytest.mark.parametrize(("argv", "code", "says"), [
    (["--version"], 0, "rotorfault 0.1.0"),
    (["--help"], 0, "score"),
    (["score", "--help"], 0, "--max-windows"),
    (["train", "--help"], None, None),          # lists the denoising rules: may import
    (["score"], 2, "required"),
    (["score", "model", "one.csv", "--workers", "two"], 2, "invalid int value"),
    (["frobnicate"], 2, "invalid choice"),
])
def test_quick_answers_import_no_heavy_package(argv, code, says):
    got = _fresh(f"""
        import contextlib, io, json, sys
        from rotorfault.pipelines.cli import main
        out = io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            try:
                rc = main({argv!r})
            except SystemExit as exc:
                rc = exc.code
        print(json.dumps({{"rc": rc, "text": out.getvalue(),
                          "heavy": [m for m in {HEAVY!r} if m in sys.modules]}}))
    """)
    if code is None:               # the control: choices that need a stage import it
        assert got["rc"] == 0 and "universal" in got["text"] and "pywt" in got["heavy"]
        return
    assert got["rc"] == code and says in got["text"]
    assert got["heavy"] == []


def test_stage_packages_import_nothing_until_a_name_is_used():
    got = _fresh(f"""
        import json, sys
        import rotorfault.models, rotorfault.simulate
        before = [m for m in {HEAVY!r} if m in sys.modules]
        from rotorfault.models import ModelFileError, read_card
        from rotorfault.simulate import get_preset, preset_names
        names = preset_names()
        light = [m for m in {HEAVY!r} if m in sys.modules]
        from rotorfault.simulate import make_record
        print(json.dumps({{"before": before, "light": light, "names": names,
                          "record": sorted(make_record("lab", omega=100.0))[:3],
                          "after": [m for m in {HEAVY!r} if m in sys.modules]}}))
    """)
    assert got["before"] == [] and got["light"] == []
    assert "lab" in got["names"] and got["record"]
    assert "numba" in got["after"] and "torch" not in got["after"]


@pytest.mark.parametrize("package", [rotorfault.simulate, rotorfault.features, rotorfault.models])
def test_every_public_name_still_resolves(package):
    assert len(set(package.__all__)) == len(package.__all__)
    assert set(package._EXPORTS) <= set(package.__all__)
    assert set(package.__all__) <= set(dir(package))
    for name in package.__all__:
        value = getattr(package, name)
        assert getattr(value, "__module__", package.__name__).startswith(package.__name__)
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        package.not_a_name  # noqa: B018
    exec(f"from {package.__name__} import *", namespace := {})
    assert set(package.__all__) <= set(namespace)


def test_a_submodule_import_does_not_shadow_the_function_of_its_name():
    got = _fresh("""
        import json
        import rotorfault.features.table  # imports the full_spectrum submodule
        from rotorfault.features import full_spectrum, order_whirl
        from rotorfault.simulate import model
        print(json.dumps([type(full_spectrum).__name__, type(order_whirl).__name__,
                          model.__name__]))
    """)
    assert got == ["function", "function", "rotorfault.simulate.model"]


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A fitted feature model saved twice: as it is, and carrying an untrusted type."""
    from rotorfault.models import FeatureClassifier, save

    rng = np.random.default_rng(0)
    X = rng.standard_normal((80, 4))
    Y = np.column_stack([X[:, 0] > 0, X[:, 1] > 0, X[:, 2] > 1, X[:, 3] < 0]).astype(int)
    clf = FeatureClassifier(max_iter=10, random_state=0).fit(X, Y)
    root = tmp_path_factory.mktemp("models")
    good = save(clf, root / "good")
    clf.smuggled_ = Fraction(1, 3)
    bad = save(clf, root / "bad")
    return good, bad, clf.predict_proba(X[:5]).tolist(), X[:5].tolist()


def test_a_feature_model_loads_without_torch_and_refuses_untrusted_types(saved):
    good, bad, proba, X = saved
    got = _fresh(f"""
        import json, sys
        import numpy as np
        from rotorfault.models.persistence import ModelFileError, load
        model = load({str(good)!r})
        try:
            load({str(bad)!r})
            refused = ""
        except ModelFileError as exc:
            refused = str(exc)
        print(json.dumps({{"torch": "torch" in sys.modules, "refused": refused,
                          "proba": model.predict_proba(np.asarray({X!r})).tolist()}}))
    """)
    assert got["torch"] is False
    assert "does not trust: fractions.Fraction" in got["refused"]
    np.testing.assert_array_equal(got["proba"], proba)


def test_skipping_the_array_api_shims_leaves_the_trusted_types_of_skops_unchanged():
    got = _fresh("""
        import importlib, importlib.util, json, sys
        from rotorfault.models.persistence import _skops_io
        _skops_io()
        import skops.io._trusted_types as tt
        def lists():
            return {k: sorted(map(str, getattr(tt, k))) for k in dir(tt) if k.endswith("NAMES")}
        without = lists()
        skipped = [m for m in ("torch", "dask") if m in sys.modules]
        for name in ("dask", "torch"):   # the shims import now, as without the finder
            if importlib.util.find_spec(name) is not None:
                importlib.import_module(name)
        importlib.reload(tt)
        print(json.dumps({"skipped": skipped, "same": lists() == without,
                          "n": len(without["SKLEARN_ESTIMATOR_TYPE_NAMES"]),
                          "finders": [type(f).__name__ for f in sys.meta_path]}))
    """)
    assert got["skipped"] == []
    assert got["same"] and got["n"] > 100
    assert "_SkipShims" not in got["finders"]


def test_a_model_file_that_is_not_skops_is_refused_as_damaged(saved, tmp_path):
    import shutil

    from rotorfault.models.persistence import ModelFileError, _sha256, load

    good, _, _, _ = saved
    path = Path(shutil.copytree(good, tmp_path / "damaged"))
    (path / "model.skops").write_bytes(b"PK\x03\x04 not a zip archive")
    card = json.loads((path / "card.json").read_text())
    card["sha256"] = _sha256(path / "model.skops")
    (path / "card.json").write_text(json.dumps(card))
    with pytest.raises(ModelFileError, match="model.skops cannot be read"):
        load(path)
