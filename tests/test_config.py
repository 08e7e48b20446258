"""Configuration: defaults equal configs/paper.toml; every bad value is named with its range and line."""
from pathlib import Path

import pytest

from entryguide.config import ConfigError, config_to_dict, config_from_dict, load_config
from entryguide.model import Config, Safeguards

ROOT = Path(__file__).resolve().parents[1]


def test_paper_toml_equals_built_in_defaults():
    assert load_config(ROOT / "configs" / "paper.toml") == Config()
    assert load_config(ROOT / "configs" / "table2.toml") == Config()
    assert load_config(None) == Config()


def test_resolved_config_round_trips():
    c = Config()
    assert config_from_dict(config_to_dict(c)) == c
    literal = config_from_dict({"safeguards": {"preset": "paper-literal"}})
    assert literal.setup.safeguards == Safeguards.paper_literal()
    assert config_from_dict(config_to_dict(literal)) == literal


def _error(tmp_path, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ConfigError) as exc:
        load_config(p)
    return str(exc.value)


@pytest.mark.parametrize(
    "text,fragments",
    [
        ("[planet]\nradius_kn = 3397.0\n", ["bad.toml:2", "planet.radius_kn", "did you mean 'radius_km'"]),
        ("[plannet]\n", ["plannet", "did you mean 'planet'"]),
        ("[montecarlo]\nruns = -1\n", ["montecarlo.runs", "[1, 1e+07]", "got -1"]),
        ("[montecarlo]\nruns = 10.5\n", ["montecarlo.runs", "integer"]),
        ("[numerics]\nstep_s = 0.0\n", ["numerics.step_s", "(0, 5] s"]),
        ("[montecarlo]\nlaws = [\"nussbam\"]\n", ["montecarlo.laws", "did you mean 'nussbaum'"]),
        ("[nussbaum]\nalpha3 = 50.0\n", ["A0 is not Hurwitz"]),
        ("[observer]\nh2 = -1.0\n", ["observer.h2", "(0, 1e+06]"]),
        ("[dispersions.mass]\nlow_pct = 5.0\nhigh_pct = -5.0\n", ["dispersions.mass", "low_pct < high_pct"]),
        ("[dispersions.mass]\ndistribution = \"gauss\"\n", ["dispersions.mass.distribution", "'gauss'"]),
        ("[dispersions.mass]\ndistribution = \"normal\"\nsigma_pct = 0.0\n", ["sigma_pct", "> 0"]),
        ("[dispersions.mass]\nlow_pct = -150.0\nhigh_pct = 5.0\n", ["dispersions.mass.low_pct", "[-99, 10000] %"]),
        ("[dispersions.mas]\n", ["dispersions.mas", "did you mean 'mass'"]),
        ("[observer]\nobserver_gain_eps = 0.01\n", ["observer.observer_gain_eps", "too fast"]),
        ("[safeguards]\npreset = \"literal\"\n", ["safeguards.preset", "paper-literal"]),
        ("[entry]\nflight_path_deg = 5.0\n", ["entry.flight_path_deg"]),
        ("[vehicle]\nlift_to_drag = \"high\"\n", ["vehicle.lift_to_drag", "number"]),
        ("[vehicle\n", ["not valid TOML"]),
        ("[vehicle]\nlift_to_drag = nan\n", ["vehicle.lift_to_drag", "nan"]),
    ],
)
def test_bad_configs_name_field_range_and_line(tmp_path, text, fragments):
    message = _error(tmp_path, text)
    for fragment in fragments:
        assert fragment in message, message


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "nope.toml")
