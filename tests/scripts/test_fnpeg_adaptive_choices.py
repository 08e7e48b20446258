"""scripts/fnpeg_adaptive_choices.py: its variants set the keys they say over mars-realistic-fixed-vf.toml, and its
generated sentences say better or worse as the numbers do (figures written here by hand)."""
import importlib.util
import sys
from pathlib import Path

import pytest

from entryguide.config.parse import load_config

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def choices():
    spec = importlib.util.spec_from_file_location("fnpeg_adaptive_choices", ROOT / "scripts" / "fnpeg_adaptive_choices.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_each_variant_sets_over_the_configuration_what_it_says(choices):
    plain = load_config(choices.CONFIG)
    for key, overlay, law, _ in choices.VARIANTS:
        config = load_config(choices.CONFIG, overlay=overlay)
        assert config.atmosphere.model == ("none" if "atmosphere" in overlay else "gauss-markov"), key
        assert config.dispersions["scale_height"].sigma_pct == (3.0 if "dispersions" in overlay else 0.67), key
        for name, value in overlay.get("fnpeg-adaptive", {}).items():
            assert getattr(config.setup.laws.fnpeg_adaptive, name) == value != getattr(
                plain.setup.laws.fnpeg_adaptive, name), key
        assert config.sensors == plain.sensors, key  # the rest of the file is kept
    assert choices.describe_overlay({"a": {"b": {"c": 1, "d": "x"}}, "e": {"f": 2.0}}) == \
        '`[a.b] c = 1, d = "x"`; `[e] f = 2.0`'


def _row(median, p99, mean=0.0, h=9.3, box=0.9):
    return dict(median=median, p90=2 * median, p99=p99, mean=mean, h_final=h, box=box)


def test_the_sentences_follow_the_numbers(choices):
    assert choices.verdict(_row(0.1, 1.0), _row(0.2, 2.0)) == "better"
    assert choices.verdict(_row(0.3, 3.0), _row(0.2, 2.0)) == "worse"
    assert choices.verdict(_row(0.1, 3.0), _row(0.2, 2.0)) == "better in median, worse at p99"
    s = {key: _row(0.3, 1.4) for key, *_ in choices.VARIANTS}
    s["no shape, fnpeg"], s["no shape"] = _row(0.013, 0.05), _row(0.022, 0.13)
    s["hs 3 %, fnpeg"], s["hs 3 %"], s["hs 3 %, prior 3 %"] = _row(0.055, 0.34), _row(0.17, 0.96), _row(0.019, 0.13)
    text = " ".join(choices.sentences(s))
    assert "0.022 / 0.044 / 0.130 km against FNPEG's 0.013 / 0.026 / 0.050 km: worse; it assumes a shape" in text
    assert "(`scale_height_sigma_pct` 0.67 %; worse than FNPEG's 0.055 / 0.110 / 0.340 km: the prior holds" in text
    assert "0.019 / 0.038 / 0.130 km with a prior of that 3 % (better than FNPEG)" in text
    s["no shape"], s["hs 3 %"] = _row(0.010, 0.04), _row(0.05, 0.30)  # where the law is better, it says so
    text = " ".join(choices.sentences(s))
    assert "it loses nothing there" in text and "the prior holds" not in text
