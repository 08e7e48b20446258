"""`single` says what it flew: its reversals, and what the configuration disperses that it does not fly
(issue 24, item 7)."""
import json
from pathlib import Path

from typer.testing import CliRunner

from entryguide.cli import app

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _single(*args):
    r = CliRunner().invoke(app, ["single", *args])
    assert r.exit_code == 0, r.output
    return r.output


def test_single_shows_the_reversals_it_flew():
    out = _single("--config", str(CONFIGS / "flight.toml"))
    line = next(l for l in out.splitlines() if l.startswith("bank reversals"))
    obj = json.loads(_single("--config", str(CONFIGS / "flight.toml"), "--json"))
    assert obj["reversals"] >= 1 and len(obj["reversal_times_s"]) == obj["reversals"]
    assert line.split()[2].rstrip(",") == str(obj["reversals"])
    assert f"{obj['reversal_times_s'][0]:.1f}" in line
    assert "bank reversals       none" in _single()  # the paper's loop: a fixed bank sign
    assert json.loads(_single("--json"))["reversal_times_s"] == []


def test_single_says_what_the_configuration_disperses_that_it_does_not_fly():
    out = _single("--config", str(CONFIGS / "gauss-markov.toml"))
    line = next(l for l in out.splitlines() if l.startswith("not flown"))
    assert "gauss-markov atmosphere perturbation" in line and "entryguide single --from DIR --run N" in line
    obj = json.loads(_single("--config", str(CONFIGS / "gauss-markov.toml"), "--json"))
    assert obj["not_flown"] == ["gauss-markov atmosphere perturbation"]
    obj = json.loads(_single("--config", str(CONFIGS / "mars-realistic-fixed-vf.toml"), "--json"))
    assert {"entry-state dispersions", "sensor errors", "accelerometer noise"} <= set(obj["not_flown"])
    # the paper's set-up: Table 2's factors are single's own options, nothing is left out
    assert "not flown" not in _single()
    assert json.loads(_single("--json"))["not_flown"] == []
