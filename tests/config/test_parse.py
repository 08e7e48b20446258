"""Configuration: defaults equal configs/paper.toml; every bad value is named with its range and line."""
from pathlib import Path

import pytest

from entryguide.config.model import Config, Safeguards
from entryguide.config.parse import ConfigError, config_from_dict, config_to_dict, load_config

ROOT = Path(__file__).resolve().parents[2]


def test_paper_toml_equals_built_in_defaults():
    assert load_config(ROOT / "configs" / "paper.toml") == Config()
    assert load_config(ROOT / "configs" / "table2.toml") == Config()
    assert load_config(None) == Config()


def test_resolved_config_round_trips():
    c = Config()
    assert config_from_dict(config_to_dict(c)) == c
    literal = config_from_dict({"safeguards": {"preset": "paper-literal"}})
    assert literal.setup.safeguards == Safeguards.paper_literal() == Safeguards(activation_drag_ms2=0.0)
    inf = float("inf")  # the paper as printed, written out here: every safeguard off, G by the chain rule
    n = literal.setup.laws.nussbaum
    assert (n.damping_gain_cap_per_s, n.x_max, n.gstar_filter_tau_s, n.gstar_max, n.observer_input, n.gstar_rate) == (
        inf, inf, 0.5, inf, "smooth", "analytic")
    assert (n.alpha1, n.k) == (1.982, 1.0)  # its gains untouched
    assert literal.setup.laws.state_feedback == Config().setup.laws.state_feedback  # its limit derives from nussbaum's
    assert config_from_dict(config_to_dict(literal)) == literal
    # a key given beside the preset is set over it
    over = config_from_dict({"safeguards": {"preset": "paper-literal"}, "nussbaum": {"x_max": 0.5}})
    assert over.setup.laws.nussbaum.x_max == 0.5 and over.setup.laws.nussbaum.gstar_max == inf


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
        # eps^2 underflows to 0 (found by tests/test_hardening.py): the modes are those of eps = 1 over eps
        ("[observer]\nobserver_gain_eps = 2.6160870538858283e-263\n", ["observer.observer_gain_eps",
                                                                        "observer mode 3.82e+262 1/s is too fast"]),
        ("[safeguards]\npreset = \"literal\"\n", ["safeguards.preset", "paper-literal"]),
        ("[nussbaum]\nx_max = 1.0\n", ["bad.toml:2", "nussbaum.x_max", "(0, 1) or inf",
                                        "reverses the control direction"]),
        # a key the law took over from [safeguards] names where it went
        ("[safeguards]\nnussbaum_x_max = 0.5\n", ["bad.toml:2", "safeguards.nussbaum_x_max", "is now [nussbaum] x_max"]),
        ("[nussbaum]\ngstar_filter_tau_s = 0.01\n", ["nussbaum.gstar_filter_tau_s", ">= numerics.step_s / 2.5"]),
        ("[nussbaum]\ndamping_gain_cap_per_s = 20.0\n", ["nussbaum.damping_gain_cap_per_s", "too stiff"]),
        ("[entry]\nflight_path_deg = 5.0\n", ["entry.flight_path_deg"]),
        ("[vehicle]\nlift_to_drag = \"high\"\n", ["vehicle.lift_to_drag", "number"]),
        ("[vehicle\n", ["not valid TOML"]),
        ("[vehicle]\nlift_to_drag = nan\n", ["vehicle.lift_to_drag", "nan"]),
        ("[planet.foo]\nx = 1\n", ["bad.toml:1:", "planet.foo", "unknown key"]),  # a dotted header
        ("[montecarlo]\nruns = 5\n\nseed.x = 1\n", ["bad.toml:4:", "montecarlo.seed"]),  # a dotted key
        ("# top-level dotted key\nplanet.radius_km = -1.0\n", ["bad.toml:2:", "planet.radius_km"]),
        ("[ dispersions . 'cl' ]\nlow_pct = 40.0\nhigh_pct = 30.0\n", ["bad.toml:1:", "dispersions.cl"]),
        ("[vehicle]\n\"lift_to_drag\" = -1.0\n", ["bad.toml:2:", "vehicle.lift_to_drag"]),
        # a cycle shorter than the step made every cycle instant a step of its own: 1e-10 s flew for ever
        # (found by tests/test_hardening.py)
        ("[guidance]\ncycle_s = 1e-10\n", ["bad.toml:2:", "guidance.cycle_s", "0 (a continuous law) or at least "
                                          "numerics.step_s = 0.2 s, got 1e-10"]),
        ("[numerics]\nstep_s = 0.5\n[guidance]\ncycle_s = 0.4\n", ["guidance.cycle_s", "step_s = 0.5 s, got 0.4"]),
        ("[fnpeg]\ncycle_s = 0.1\n", ["bad.toml:2:", "fnpeg.cycle_s", "at least numerics.step_s = 0.2 s, got 0.1"]),
        ("[fnpeg-adaptive]\npredictor_step_s = 1e-6\n", ["bad.toml:2:", "fnpeg-adaptive.predictor_step_s",
                                                        "[0.01, 60] s", "got 1e-06"]),
    ],
)
def test_bad_configs_name_field_range_and_line(tmp_path, text, fragments):
    message = _error(tmp_path, text)
    for fragment in fragments:
        assert fragment in message, message


def test_missing_file_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path / "nope.toml")


# ------------------------------------------------ whatever --config names -----

def test_binary_and_non_utf8_files_are_config_errors(tmp_path):
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes("[montecarlo]\n# caf\xe9 au lait\nruns = 10\n".encode("latin-1"))
    with pytest.raises(ConfigError, match=r"latin1.toml:2: not UTF-8 text \(byte 0xe9\)"):
        load_config(latin1)
    binary = tmp_path / "ls"
    binary.write_bytes(Path("/bin/ls").read_bytes() if Path("/bin/ls").exists() else b"\x7fELF\x02\x01\x01\x00" * 99)
    with pytest.raises(ConfigError, match="not UTF-8 text|binary file"):
        load_config(binary)
    nul = tmp_path / "nul.toml"
    nul.write_bytes(b"[montecarlo]\x00\n")
    with pytest.raises(ConfigError, match="binary file"):
        load_config(nul)


@pytest.mark.parametrize("depth", [1000, 100_000])
@pytest.mark.parametrize("opening,closing", [("[", "]"), ("{a = ", "}")])
def test_deeply_nested_toml_is_a_config_error(tmp_path, depth, opening, closing):
    p = tmp_path / "deep.toml"
    p.write_text("[planet]\nradius_km = " + opening * depth + ("1" if opening != "[" else "") + closing * depth + "\n")
    with pytest.raises(ConfigError) as exc:
        load_config(p)
    assert len(str(exc.value)) < 200 and "deep.toml" in str(exc.value)


def test_a_huge_value_is_echoed_as_a_short_excerpt(tmp_path):
    p = tmp_path / "big.toml"
    p.write_text('[vehicle]\nlift_to_drag = "' + "x" * 900_000 + '"\n')  # just under the size limit
    message = _error(tmp_path, p.read_text())
    assert "vehicle.lift_to_drag" in message and "(900000 characters)" in message and len(message) < 300
    p.write_text("[montecarlo]\nlaws = [" + ", ".join(['"nussbaum"'] * 50_000) + "]\n")
    with pytest.raises(ConfigError) as exc:
        load_config(p)
    assert "montecarlo.laws" in str(exc.value) and len(str(exc.value)) < 300


def test_a_file_too_large_for_a_config_is_refused_unread(tmp_path):
    big = tmp_path / "huge.toml"
    with open(big, "wb") as fh:
        fh.truncate(50 * 2**30)  # 50 GiB, sparse: reading it would take minutes and the memory
    with pytest.raises(ConfigError, match="huge.toml is larger than 1024 KiB"):
        load_config(big)
    fifty_mb = tmp_path / "value.toml"
    fifty_mb.write_text('[vehicle]\nlift_to_drag = "' + "x" * 50_000_000 + '"\n')
    with pytest.raises(ConfigError, match="larger than 1024 KiB"):
        load_config(fifty_mb)


def test_a_fifo_a_device_or_a_folder_answers_at_once(tmp_path):
    import os
    import subprocess
    import sys

    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)  # nobody writes to it: opening it for reading would block forever
    for target, kind in ((fifo, "a FIFO"), (Path("/dev/zero"), "a device"), (tmp_path, "a folder")):
        r = subprocess.run([sys.executable, "-m", "entryguide", "single", "--config", str(target)],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 2, r.stderr
        assert r.stderr == f"error: --config: {target} is {kind}; a configuration is a TOML text file\n"


def test_merged_tables_sets_an_overlays_keys_over_a_configuration_table_by_table():
    from entryguide.config.parse import merged_tables

    base = {"atmosphere": {"perturbation": {"model": "gauss-markov", "sigma_pct": 5.0}}, "sensors": {"x": 1}}
    extra = {"atmosphere": {"perturbation": {"model": "none"}}, "fnpeg": {"cycle_s": 2.0}, "sensors": 3}
    assert merged_tables(base, extra) == {"atmosphere": {"perturbation": {"model": "none", "sigma_pct": 5.0}},
                                          "sensors": 3, "fnpeg": {"cycle_s": 2.0}}
    assert base["atmosphere"]["perturbation"]["model"] == "gauss-markov"  # the base is not changed


def test_an_overlay_sets_keys_over_a_config_file_and_keeps_the_rest():
    root = Path(__file__).resolve().parents[2]
    path = root / "configs" / "mars-realistic-fixed-vf.toml"
    plain = load_config(path)
    over = load_config(path, overlay={"atmosphere": {"perturbation": {"model": "none"}}, "fnpeg": {"cycle_s": 2.0}})
    assert plain.atmosphere.model == "gauss-markov" and over.atmosphere.model == "none"
    assert over.setup.laws.fnpeg.cycle_s == 2.0 and plain.setup.laws.fnpeg.cycle_s == 1.0
    assert over.sensors == plain.sensors and over.dispersions == plain.dispersions
    assert load_config(None, overlay={"fnpeg": {"cycle_s": 3.0}}).setup.laws.fnpeg.cycle_s == 3.0
    with pytest.raises(ConfigError, match=r"fnpeg.cycle_z: unknown key"):
        load_config(path, overlay={"fnpeg": {"cycle_z": 2.0}})


def test_a_guidance_cycle_of_one_step_is_accepted():
    config = config_from_dict({"guidance": {"cycle_s": 0.2}, "fnpeg": {"cycle_s": 0.2}})
    assert config.setup.guidance.cycle_s == 0.2 == config.setup.numerics.step_s == config.setup.laws.fnpeg.cycle_s
