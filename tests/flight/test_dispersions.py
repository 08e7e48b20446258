"""Dispersions beyond Table 2: sampling, the Gauss-Markov atmosphere, profile files, and that every
dispersed value reaches the kernels (a dispersion silently not applied is the classic Monte Carlo bug)."""
import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from entryguide.config.design import saltelli_base
from entryguide.config.model import DISPERSED, AtmospherePerturbation, Config, Numerics, Sensors, Setup
from entryguide.config.parse import ConfigError, config_from_dict, load_config
from entryguide.config.profiles import read_profiles
from entryguide.core import layout as ly
from entryguide.flight.dispersions import DispersionModel, gauss_markov_profile, sample_draws
from entryguide.flight.simulate import fly_entry, law_parameters
from entryguide.flight.vectors import parameter_vector, run_parameters


def test_table2_draws_do_not_change_when_dispersions_are_added():
    base = sample_draws(config_from_dict({"montecarlo": {"runs": 50}}))
    more = sample_draws(config_from_dict({"montecarlo": {"runs": 50},
                                          "dispersions": {"entry_speed": {"low_ms": -3.0, "high_ms": 3.0}},
                                          "sensors": {"altitude": {"distribution": "normal", "sigma_m": 100.0}}}))
    pd.testing.assert_frame_equal(base, more[base.columns])
    assert more["entry_speed_offset_ms"].between(-3, 3).all()


@pytest.mark.parametrize("table,unit,column", [
    ("dispersions.entry_flight_path", "deg", "entry_flight_path_offset_deg"),
    ("dispersions.entry_altitude", "km", "entry_altitude_offset_km"),
    ("sensors.drag_bias", "ms2", "accel_drag_bias_ms2"),
])
def test_additive_dispersions_follow_their_distribution(table, unit, column):
    section, name = table.split(".")
    cfg = config_from_dict({"montecarlo": {"runs": 4000},
                            section: {name: {"distribution": "truncnormal", f"sigma_{unit}": 0.2,
                                             f"low_{unit}": -0.3, f"high_{unit}": 0.5}}})
    x = sample_draws(cfg)[column].to_numpy()
    assert x.min() >= -0.3 and x.max() <= 0.5
    ref = stats.truncnorm(-1.5, 2.5, loc=0.0, scale=0.2)
    assert stats.kstest(x, ref.cdf).pvalue > 1e-3


def test_gauss_markov_process_has_its_sigma_and_correlation_length():
    atm = AtmospherePerturbation("gauss-markov", sigma_pct=8.0, correlation_km=12.0, grid_km=2.0, top_km=140.0)
    delta = np.array([gauss_markov_profile(seed, atm)[2] - 1.0 for seed in range(3000)])  # (runs, nodes)
    assert delta.std(axis=0).mean() == pytest.approx(0.08, rel=0.03)  # stationary sigma at every altitude
    assert abs(delta.mean()) < 0.003
    for lag in (1, 3, 6):  # autocorrelation exp(-lag dh / L)
        r = np.mean([np.corrcoef(delta[:, i], delta[:, i + lag])[0, 1] for i in range(0, 60, 5)])
        assert r == pytest.approx(math.exp(-lag * 2.0 / 12.0), abs=0.03)
    h0, dh, q = gauss_markov_profile(7, atm)
    assert (h0, dh, len(q)) == (0.0, 2000.0, 71)
    assert np.array_equal(q, gauss_markov_profile(7, atm)[2])  # the seed fixes the process


def _profiles_file(tmp_path, alt, cols, name="p.csv"):
    p = tmp_path / name
    pd.DataFrame({"altitude_km": alt, **cols}).to_csv(p, index=False)
    return p


def test_profile_files_are_validated(tmp_path):
    alt = np.arange(0.0, 151.0, 5.0)
    good = _profiles_file(tmp_path, alt, {"a": np.ones_like(alt), "b": 1.1 * np.ones_like(alt)})
    prof = read_profiles(str(good))
    assert prof.ratios.shape == (31, 2) and prof.dh_m == 5000.0
    cases = [
        (_profiles_file(tmp_path, alt[::-1], {"a": np.ones_like(alt)}, "dec.csv"), "strictly increasing"),
        (_profiles_file(tmp_path, alt, {"a": -np.ones_like(alt)}, "neg.csv"), "> 0"),
        (_profiles_file(tmp_path, alt, {}, "none.csv"), "no profile column"),
        (tmp_path / "missing.csv", "no such file"),
    ]
    for path, fragment in cases:
        with pytest.raises(ConfigError, match=fragment):
            read_profiles(str(path))
    short = _profiles_file(tmp_path, np.arange(20.0, 100.0, 5.0), {"a": np.ones(16)}, "short.csv")
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[atmosphere.perturbation]\nmodel = "profiles"\nfile = "{short.name}"\n')
    with pytest.raises(ConfigError, match="the flight needs"):
        load_config(cfg)  # relative to the config file, and it does not cover 5-126.1 km
    fine = _profiles_file(tmp_path, np.array([0.0, 1e-9, 150.0]), {"a": np.ones(3)}, "fine.csv")
    with pytest.raises(ConfigError, match="too fine"):  # not 1.5e11 nodes of memory
        read_profiles(str(fine))
    top = _profiles_file(tmp_path, np.round(np.arange(0.0, 126.15, 0.1), 1), {"a": np.ones(1262)}, "top.csv")
    cfg.write_text(f'[atmosphere.perturbation]\nmodel = "profiles"\nfile = "{top.name}"\n')
    assert load_config(cfg).atmosphere.file == str(top)  # ends exactly at the entry interface, 126.1 km
    cfg.write_text(f'[atmosphere.perturbation]\nmodel = "profiles"\nfile = "{good.name}"\n'
                   '[dispersions.entry_altitude]\ndistribution = "uniform"\nlow_km = -1.0\nhigh_km = 30.0\n')
    with pytest.raises(ConfigError, match="needs 5-156.1 km"):  # 150 km does not reach 126.1 + 30 km
        load_config(cfg)


def test_a_campaign_never_flies_an_edited_profiles_file(tmp_path):
    """The file's SHA-256 is recorded with the config (so in the plan's fingerprint); a stored config whose
    file has changed since is refused, as a resume or a re-flight reads it."""
    import hashlib

    from entryguide.config.parse import config_to_dict

    alt = np.arange(0.0, 151.0, 5.0)
    path = _profiles_file(tmp_path, alt, {"a": np.ones_like(alt)})
    cfg = config_from_dict({"atmosphere": {"perturbation": {"model": "profiles", "file": str(path)}}})
    assert cfg.atmosphere.file_sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    stored = config_to_dict(cfg)
    assert config_from_dict(stored).atmosphere == cfg.atmosphere
    _profiles_file(tmp_path, alt, {"a": 1.01 * np.ones_like(alt)})  # the same name, other ratios
    from entryguide.config.profiles import file_sha256

    file_sha256.cache_clear()
    with pytest.raises(ConfigError, match="has changed since it was recorded"):
        config_from_dict(stored)


def test_a_drawn_profile_reaches_the_flight_without_its_file(tmp_path, reference):
    """Profile k of the file fills the run's density-ratio nodes; the model carries the profiles (a Dask
    worker never reads the file); a constant ratio of 1.2 flies as a density factor of 1.2."""
    alt = np.arange(0.0, 151.0, 5.0)
    path = _profiles_file(tmp_path, alt, {"one": np.ones_like(alt), "high": 1.2 * np.ones_like(alt)}, "two.csv")
    cfg = config_from_dict({"atmosphere": {"perturbation": {"model": "profiles", "file": str(path)}}})
    model = DispersionModel.of(cfg)
    path.unlink()
    read_profiles.cache_clear()
    # a profiled run places the law's kinks on the dense output (the loop's rule), the constant-factor run by
    # partial RK4 steps; at a 0.05 s step they differ by 4e-6 km in crossrange (the most sensitive: the sqrt in
    # sin(sigma) at a saturated bank), below 1e-6 km in downrange and altitude
    setup = Setup(numerics=Numerics(step_s=0.05))
    prm = parameter_vector(setup, "hgogl", params=law_parameters(setup, "hgogl"), ref_dt=reference.dt_s)
    rows = pd.concat([_one("atmosphere_profile", 0), _one("atmosphere_profile", 1)], ignore_index=True)
    batch = run_parameters(prm, rows, model)
    assert batch.shape == (2, ly.N_PARAM + 2 * 31) and (batch[:, ly.P_ATM_N] == 31).all()
    nodes = slice(ly.N_PARAM, ly.N_PARAM + 31)
    assert (batch[0, nodes] == 1.0).all() and (batch[1, nodes] == 1.2).all()
    # then each node's hydrostatic temperature: a constant ratio keeps the isothermal g0 hs / R
    pl = setup.planet
    isothermal = pl.mu_m3s2 / (pl.radius_km * 1e3) ** 2 * pl.scale_height_m / pl.gas_constant_jkgk
    np.testing.assert_allclose(batch[:, ly.N_PARAM + 31:], isothermal, rtol=1e-12)
    high = fly_entry(setup, "hgogl", reference=reference, draws=rows.iloc[[1]], model=model).terminal
    low = fly_entry(setup, "hgogl", reference=reference, draws=rows.iloc[[0]], model=model).terminal
    dense = fly_entry(setup, "hgogl", reference=reference, draws=_one("density_factor", 1.2)).terminal
    nominal = fly_entry(setup, "hgogl", reference=reference).terminal
    assert low["downrange_km"] == pytest.approx(nominal["downrange_km"], abs=1e-9)
    assert abs(high["h_final_km"] - nominal["h_final_km"]) > 0.5  # hs ln 1.2 = 1.7 km
    for key, tol in (("downrange_km", 1e-6), ("h_final_km", 1e-6), ("crossrange_km", 1e-5)):
        assert high[key] == pytest.approx(dense[key], abs=tol), key


def test_noise_needs_a_sampled_law_and_saltelli_needs_its_design_size():
    with pytest.raises(ConfigError, match="cycle_s > 0"):
        config_from_dict({"sensors": {"drag_noise_ms2": 0.01}})
    config_from_dict({"sensors": {"drag_noise_ms2": 0.01}, "guidance": {"cycle_s": 1.0}})
    with pytest.raises(ConfigError, match=r"N x 6 with N a power of 2 \(the nearest: 768 or 1536\), got 1000"):
        config_from_dict({"montecarlo": {"sampling": "saltelli", "runs": 1000}})  # 128 x 6, 256 x 6
    with pytest.raises(ConfigError, match=r"\(the nearest: 12\), got 5"):  # N = 2 is the smallest design
        config_from_dict({"montecarlo": {"sampling": "saltelli", "runs": 5}})
    with pytest.raises(ConfigError, match=r"\(the nearest: 6291456\), got 9000000"):  # 2^21 x 6; 2^22 x 6 > 1e7 runs
        config_from_dict({"montecarlo": {"sampling": "saltelli", "runs": 9_000_000}})
    assert saltelli_base(768, 4) == 128 and saltelli_base(770, 4) is None
    cfg = config_from_dict({"montecarlo": {"sampling": "saltelli", "runs": 192}})
    assert len(sample_draws(cfg)) == 192


def _one(column, value):
    return pd.DataFrame([{"mass_factor": 1.0, "density_factor": 1.0, "cl_factor": 1.0, "cd_factor": 1.0,
                          column: value}])


@pytest.mark.parametrize("spec", DISPERSED, ids=lambda s: s.table)
def test_every_dispersion_reaches_its_slot_and_changes_the_flight(spec, reference):
    """Each dispersed value lands in its kernel slot (in SI) and moves the terminal state: of the reference
    bank flown open loop for a plant dispersion, of a closed-loop law for a sensor error (only feedback sees it)."""
    setup = Setup()
    law = "hgogl" if spec.section == "sensors" else "open-loop"
    value = {"factor": 1.05, "offset": {"km": 1.0, "ms": 20.0, "deg": 0.3, "ms2": 0.2, "m": 300.0,
                                        "pct": 2.0}[spec.unit]}[spec.kind]
    prm = parameter_vector(setup, law, params=law_parameters(setup, law), ref_dt=reference.dt_s)
    row = _one(spec.column, value)
    batch = run_parameters(prm, row)
    to_si = {"km": 1e3, "ms": 1.0, "deg": math.pi / 180.0, "ms2": 1.0, "m": 1.0, "pct": 0.01}  # written again here
    expected = value if spec.kind == "factor" else value * to_si[spec.unit]
    assert batch[0, getattr(ly, spec.slot)] == pytest.approx(expected, rel=1e-15)
    changed = np.flatnonzero(batch[0, :ly.N_PARAM] != prm[:ly.N_PARAM])
    assert set(changed) <= {getattr(ly, spec.slot)}  # and nothing else
    nominal = fly_entry(setup, law, reference=reference).terminal
    flown = fly_entry(setup, law, reference=reference, draws=row).terminal
    assert flown["status"] == "ok"
    moved = [abs(flown[k] - nominal[k]) for k in ("downrange_km", "h_final_km", "crossrange_km")]
    assert max(moved) > 1e-4, (spec.table, moved)  # km


@pytest.mark.parametrize("model", [
    DispersionModel(AtmospherePerturbation("gauss-markov", sigma_pct=5.0)),
    DispersionModel(sensors=Sensors(drag_noise_ms2=0.05)),
])
def test_the_atmosphere_and_the_noise_reach_the_flight(model, reference):
    setup = dataclasses.replace(Setup(), guidance=dataclasses.replace(Setup().guidance, cycle_s=1.0))
    row = _one("atmosphere_seed" if model.atmosphere.model != "none" else "noise_seed", np.uint64(12345))
    prm = parameter_vector(setup, "hgogl", params=law_parameters(setup, "hgogl"), ref_dt=reference.dt_s)
    batch = run_parameters(prm, row, model)
    if model.atmosphere.model != "none":
        assert batch[0, ly.P_ATM_N] == 141 and batch.shape[1] == ly.N_PARAM + 2 * 141  # densities, temperatures
    else:
        assert batch[0, ly.P_ACC_NOISE_D] == 0.05 and batch[0, ly.P_NOISE_SEED_LO] == 12345.0
    a = fly_entry(setup, "hgogl", reference=reference, draws=row, model=model).terminal
    b = fly_entry(setup, "hgogl", reference=reference).terminal
    again = fly_entry(setup, "hgogl", reference=reference, draws=row, model=model).terminal
    assert a["downrange_km"] != b["downrange_km"] and a["downrange_km"] == again["downrange_km"]


def test_mars_realistic_config_loads_with_every_dispersion_recorded():
    from pathlib import Path

    cfg = load_config(Path(__file__).resolve().parents[2] / "configs" / "mars-realistic-fixed-vf.toml")
    draws = sample_draws(dataclasses.replace(cfg, montecarlo=dataclasses.replace(cfg.montecarlo, runs=5)))
    for name in cfg.dispersions:
        assert next(d.column for d in DISPERSED if d.name == name) in draws.columns
    assert {"atmosphere_seed", "noise_seed"} <= set(draws.columns)
    assert cfg.setup.guidance.cycle_s == 1.0 and cfg.setup.lateral.reversals


def test_paper_config_has_no_extra_draws():
    assert list(sample_draws(Config()).columns) == ["run", "seed", "mass_factor", "density_factor", "cl_factor",
                                                    "cd_factor"]
