"""fnpeg-adaptive: the identification against written ratios, blindness to the dispersion slots, its flights."""
import ast
import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from entryguide.cli import app
from entryguide.config.model import Factors
from entryguide.config.parse import load_config
from entryguide.core import layout as ly
from entryguide.flight.simulate import fly_entry, law_parameters
from entryguide.flight.vectors import parameter_vector
from entryguide.laws import fnpeg_adaptive as fa_law
from entryguide.laws.fnpeg import kernels as fnpeg
from entryguide.laws.fnpeg_adaptive import kernels as fa

ROOT = Path(__file__).resolve().parents[2]
REALISTIC = ROOT / "configs" / "mars-realistic-fixed-vf.toml"
DISPERSED = Factors(1.03, 0.85, 0.8, 1.2)
LAW = "fnpeg-adaptive"
# what a law must never read: the plant's dispersions, the sensor and navigation errors, the noise seed, the
# density profile (its slots and its nodes at the tail of prm) and the true drag rate
DISPERSION_NAMES = ("P_MASS_FACTOR", "P_DENSITY_FACTOR", "P_CL_FACTOR", "P_CD_FACTOR", "P_HS_FACTOR", "P_ENTRY_DR",
                    "P_ENTRY_DV", "P_ENTRY_DGAMMA", "P_ENTRY_DHEADING", "P_ATM_N", "P_ATM_H0", "P_ATM_DH",
                    "P_ACC_SCALE_D", "P_ACC_BIAS_D", "P_ACC_NOISE_D", "P_ACC_SCALE_L", "P_ACC_BIAS_L",
                    "P_ACC_NOISE_L", "P_NAV_DR", "P_NAV_DV", "P_NAV_DGAMMA", "P_NOISE_SEED_HI", "P_NOISE_SEED_LO")
TAIL = 40  # nodes of a density profile appended to prm


def _prm(setup, **law_values):
    s = setup.with_law(LAW, **law_values) if law_values else setup
    prm = parameter_vector(s, LAW, Factors(), law_parameters(s, LAW))
    prm[fnpeg.P_FILTER_DRAG] = 0.0  # the synthetic descents below start where the drag is still small
    return prm


def _drag(setup, ratio, h, v):
    """The nominal vehicle's drag in a density ``ratio`` times the model's at altitude h (Eq. 6b, 7), m/s^2."""
    rho = ratio * setup.planet.density_ref_kgm3 * math.exp(-h / setup.planet.scale_height_m)
    return 0.5 * rho * v * v / setup.vehicle.ballistic_coefficient_kgm2


def _meas(setup, h, v, gam, drag, lift=0.0):
    meas = np.zeros(ly.N_MEAS)
    meas[ly.M_R], meas[ly.M_V], meas[ly.M_GAMMA] = setup.planet.radius_km * 1e3 + h, v, gam
    meas[ly.M_DRAG], meas[ly.M_LIFT] = drag, lift
    meas[ly.M_DRAG_RATE_TRUE] = math.nan  # never sensed
    return meas


def _descend(setup, prm, ratio_of_h, h_top, h_bottom, step, v=5000.0):
    """Identification cycles along a straight descent of ``step`` m per cycle through a density ratio_of_h(h)
    times the model's; returns the law's states and the last measurement."""
    gam = -math.asin(step / (v * prm[fnpeg.P_CYCLE]))  # descent() is then ``step``
    y = np.zeros(ly.N_STATE)
    meas = None
    for h in np.arange(h_top, h_bottom - 0.5 * step, -step):
        meas = _meas(setup, h, v, gam, _drag(setup, ratio_of_h(h), h, v))
        fa.identify(meas, prm, y)
    return y, meas


# ----------------------------------------------------------- identification --

@pytest.mark.parametrize("hs_factor", [1.05, 0.95])
def test_identification_recovers_an_exponential_atmosphere_of_another_scale_height(setup, hs_factor):
    """rho = 0.9 rho0 exp(-h / (f hs)): the ratio to the model is 0.9 exp(h/hs - h/(f hs)), known in closed form.

    With no shape assumed (s -> 0) and a loose prior on the trend, the predictor's ratio below the vehicle is
    that ratio, where FNPEG's constant k_D is off by several per cent."""
    hs = setup.planet.scale_height_m
    ratio = lambda h: 0.9 * math.exp(h / hs - h / (hs_factor * hs))  # noqa: E731
    prm = _prm(setup, shape_sigma_pct=1e-3, scale_height_sigma_pct=50.0)
    y, meas = _descend(setup, prm, ratio, 80e3, 25e3, 100.0)
    model = fa.ratio_model(meas, prm, y)
    h_now = meas[ly.M_R] - prm[ly.P_R0]
    assert h_now == pytest.approx(25e3)
    assert y[fnpeg.Y_KD] == pytest.approx(ratio(h_now), rel=1e-12)  # the ratio sensed now (filter_beta 0)
    for below in (0.0, 5e3, 15e3, 25e3):
        h = h_now - below
        assert fnpeg.density_ratio(h, model) == pytest.approx(ratio(h), rel=2e-4)  # measured 8e-5 at most
    b_true = 1.0 / (hs_factor * hs) - 1.0 / hs  # d ln k / d(-h), 1/m
    assert model[4] == pytest.approx(b_true, rel=2e-3)  # measured 6e-4 (the rectangle rule)
    constant = fnpeg.density_ratio(h_now - 15e3, fnpeg.constant_ratio(y[fnpeg.Y_KD]))
    assert abs(constant / ratio(h_now - 15e3) - 1.0) > 0.05  # what FNPEG predicts there


def test_a_constant_ratio_is_identified_as_constant(setup):
    """Under a constant ratio (Table 2) the fitted trend is that ratio with no slope: the model is FNPEG's."""
    prm = _prm(setup)
    y, meas = _descend(setup, prm, lambda h: 1.23, 80e3, 20e3, 137.0)
    model = fa.ratio_model(meas, prm, y)
    for below in (0.0, 3e3, 30e3):
        assert fnpeg.density_ratio(meas[ly.M_R] - prm[ly.P_R0] - below, model) == pytest.approx(1.23, rel=1e-12)


def test_the_far_field_of_a_gauss_markov_shape_is_nearer_its_mean_than_the_ratio_sensed_now(setup):
    """Ratios C (1 + delta(h)), delta first-order Gauss-Markov (5 %, 10 km, as the law assumes), over 60 km.

    The constant ratio sensed now (FNPEG's) is off the mean C by delta(h_now), 5 % rms; the law's trend at
    h_now, from the record, must be off by much less (Grenander's estimate alone: 5 % sqrt(2 / (2 + 6)) = 2.5 %).
    """
    prm = _prm(setup)
    rng = np.random.default_rng(20190425)
    step, sigma, corr, mean = 200.0, 0.05, 10e3, 1.1
    phi = math.exp(-step / corr)
    heights = np.arange(80e3, 20e3 - 0.5 * step, -step)
    far, now = [], []
    for _ in range(80):
        delta = np.empty(len(heights))
        delta[0] = sigma * rng.standard_normal()
        for i in range(1, len(heights)):
            delta[i] = phi * delta[i - 1] + sigma * math.sqrt(1.0 - phi * phi) * rng.standard_normal()
        table = dict(zip(heights, mean * (1.0 + delta)))
        y, meas = _descend(setup, prm, table.__getitem__, heights[0], heights[-1], step)
        model = fa.ratio_model(meas, prm, y)
        far.append(model[0] / mean - 1.0)
        now.append(model[1] / mean - 1.0)
    rms_far, rms_now = np.sqrt(np.mean(np.square(far))), np.sqrt(np.mean(np.square(now)))
    assert 0.035 < rms_now < 0.065  # the sensed ratio: the shape's 5 %
    assert rms_far < 0.6 * rms_now  # measured 0.026 against 0.052
    assert abs(np.mean(far)) < 3.0 * rms_far / math.sqrt(len(far))  # no bias


# -------------------------------------------------------------- truth-blind --

def _garbage(prm, kind, rng):
    bad = prm.copy()
    for name in DISPERSION_NAMES:
        bad[getattr(ly, name)] = math.nan if kind == "nan" else rng.uniform(0.5, 2.0)
    bad[ly.N_PARAM:] = math.nan if kind == "nan" else rng.uniform(0.5, 1.5, TAIL)
    if kind == "values":  # a density profile the plant would fly: the law must not
        bad[ly.P_ATM_N], bad[ly.P_ATM_H0], bad[ly.P_ATM_DH] = TAIL, 0.0, 3e3
    return bad


def _fly_cycles(setup, prm, n=12):
    """n guidance cycles of the law on a fixed sequence of measurements: (demands, states, diagnostics)."""
    y = np.zeros(ly.N_STATE)
    demands, states, diags = [], [], []
    for k in range(n):
        h, v = 60e3 - 900.0 * k, 5600.0 - 60.0 * k
        drag = _drag(setup, 1.1 * (1.0 + 0.05 * math.sin(h / 3e3)), h, v)
        meas = _meas(setup, h, v, math.radians(-9.0), drag, 0.23 * drag)
        meas[ly.M_S] = 250e3 + 5e3 * k
        aux = np.zeros(ly.N_AUX)
        demands.append(fa.cycle(float(k), y, meas, prm, np.zeros((1, 1)), aux))
        states.append(y.copy())
        diags.append(aux.copy())
    return np.array(demands), np.array(states), np.array(diags)


@pytest.mark.parametrize("kind", ["nan", "values"])
def test_the_law_reads_no_dispersion_slot(kind):
    """The same measurements with every dispersion slot of prm (and a density profile's tail) overwritten by NaN or
    by other values: identical demands, states and diagnostics, bit for bit."""
    setup = load_config(REALISTIC).setup
    prm = np.concatenate([parameter_vector(setup, LAW, Factors(), law_parameters(setup, LAW)), np.zeros(TAIL)])
    clean = _fly_cycles(setup, prm)
    dirty = _fly_cycles(setup, _garbage(prm, kind, np.random.default_rng(7)))
    for a, b in zip(clean, dirty):
        assert np.array_equal(a, b)
    demands, states, _ = clean
    assert np.all(np.isfinite(demands)) and np.ptp(demands) > 0.01  # the test flies something
    assert states[-1, fnpeg.Y_PREDICTIONS] >= 12 and states[-1, fa.Y_LENGTH] > 5e3


def test_the_law_names_no_dispersion_slot_and_no_plant_function():
    """Its module and fnpeg's (whose kernels it calls) name none of those slots, nor the plant's aerodynamics."""
    forbidden = set(DISPERSION_NAMES) | {"M_DRAG_RATE_TRUE", "aero_accelerations", "aero_loads", "profile_ratio",
                                         "has_profile", "N_PARAM"}
    for module in (fa, fnpeg):
        names = {n.attr for n in ast.walk(ast.parse(Path(module.__file__).read_text())) if isinstance(n, ast.Attribute)}
        names |= {n.id for n in ast.walk(ast.parse(Path(module.__file__).read_text())) if isinstance(n, ast.Name)}
        assert not names & forbidden, module.__name__
    assert not fa_law.LAW.idealised


# ------------------------------------------------------------------ flights --

def test_single_flies_ok():
    r = CliRunner().invoke(app, ["single", "--law", LAW, "--config", str(REALISTIC), "--json",
                                 "--density-factor", "1.1", "--cd-factor", "0.95"])
    assert r.exit_code == 0, r.output
    obj = json.loads(r.output)
    assert obj["status"] == "ok"
    assert abs(obj["downrange_error_km"]) < 0.02  # constant factors: the model is exact (measured 4 m)


def test_under_constant_factors_it_identifies_them_and_hits_like_fnpeg(setup, reference):
    """Table 2's constant factors: the fitted trend is rho C_D / m of the plant with no slope, and the miss is
    within the corrector's tolerance, as FNPEG's."""
    flight = fly_entry(setup, LAW, DISPERSED, reference=reference, record_step_s=1.0)
    assert flight.terminal["status"] == "ok" and abs(flight.terminal["downrange_error_km"]) < 0.01
    last = flight.trajectory.iloc[-1]
    prm = _prm(setup)
    a, b = fa.trend(last["record_length_m"], last["record_z_m"], last["record_xz_m2"], math.log(last["drag_ratio"]),
                    prm)
    f = DISPERSED
    assert math.exp(a) == pytest.approx(f.density * f.cd / f.mass, rel=1e-9)
    assert abs(b) * 10e3 < 1e-9  # no trend over 10 km
    assert last["record_length_m"] > 50e3
