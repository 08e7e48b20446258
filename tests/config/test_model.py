"""config/model.py: the kernels' SI parameter vector slot by slot, the initial state, the bank limit, the dispersed
quantities' units, and the Setup's law access.

Oracle: a set-up whose every field differs from its default and from every other field, and each slot's value
written again by hand in SI (km -> m, deg -> rad, the circular speed sqrt(mu / r0), y_min / r0), so that a wrong
conversion or two swapped slots fail; every generic slot not listed must be 0.
"""
import dataclasses
import math

import numpy as np
import pytest

from entryguide.config.model import (
    DISPERSED,
    Actuator,
    Config,
    EntryState,
    Factors,
    Guidance,
    Lateral,
    Observer,
    Planet,
    Safeguards,
    Setup,
    Targets,
    Vehicle,
    cos_bank_max,
)
from entryguide.core import layout as ly
from entryguide.flight.vectors import initial_state, parameter_vector  # what the kernels take of the model

DEG = math.pi / 180.0

SETUP = Setup(
    planet=Planet(radius_km=3390.0, mu_m3s2=4.3e13, density_ref_kgm3=0.02, scale_height_m=9100.0,
                  rotation_rad_s=7.1e-5, gas_constant_jkgk=190.0, specific_heat_ratio=1.3, heating_constant=1.8e-4),
    vehicle=Vehicle(ballistic_coefficient_kgm2=120.0, lift_to_drag=0.21, nose_radius_m=1.4),
    entry=EntryState(altitude_km=125.0, speed_kms=6.6, flight_path_deg=-13.0, longitude_deg=1.5, latitude_deg=-2.5,
                     heading_deg=80.0),
    targets=Targets(speed_final_ms=510.0, altitude_final_km=9.0, downrange_km=700.0, longitude_deg=12.0,
                    latitude_deg=0.7, skip_out_altitude_km=127.0, time_limit_s=1400.0),
    observer=Observer(h1=2.5, h2=1.5, observer_gain_eps=1.6),
    safeguards=Safeguards(activation_drag_ms2=1.25),
    guidance=Guidance(cycle_s=0.6),
    actuator=Actuator(model="second-order", kp_per_s2=0.61, kd_per_s=1.35, rate_max_degs=18.0, accel_max_degs2=4.5),
    lateral=Lateral(reversals=True, deadband_gain=550.0, deadband_min_km=2.0, enable_drag_ms2=1.75, min_bank_deg=20.0),
)
FACTORS = Factors(mass=1.03, density=0.91, cl=1.12, cd=0.87)

EXPECTED = {  # slot: SI value, written again from SETUP and FACTORS
    ly.P_R0: 3390e3, ly.P_MU: 4.3e13, ly.P_RHO0: 0.02, ly.P_HS: 9100.0, ly.P_OMEGA: 7.1e-5,
    ly.P_NOSE_RADIUS: 1.4, ly.P_HEATING_K: 1.8e-4, ly.P_BALLISTIC: 120.0, ly.P_LOD: 0.21,
    ly.P_MASS_FACTOR: 1.03, ly.P_DENSITY_FACTOR: 0.91, ly.P_CL_FACTOR: 1.12, ly.P_CD_FACTOR: 0.87, ly.P_HS_FACTOR: 1.0,
    ly.P_V_FINAL: 510.0, ly.P_H_INTERFACE: 127e3, ly.P_T_MAX: 1400.0,
    ly.P_H1: 2.5, ly.P_H2: 1.5, ly.P_EPS: 1.6, ly.P_ACTIVATION_DRAG: 1.25, ly.P_REF_DT: 0.25,
    ly.P_GUIDANCE_CYCLE: 0.6, ly.P_ACTUATOR: 1.0, ly.P_ACT_KP: 0.61, ly.P_ACT_KD: 1.35,
    ly.P_ACT_RATE_MAX: 18.0 * DEG, ly.P_ACT_ACCEL_MAX: 4.5 * DEG,
    ly.P_LATERAL: 1.0, ly.P_LAT_DB_GAIN: 550.0, ly.P_LAT_DB_MIN: 2.0 / 3390.0,
    ly.P_LAT_V_SAT: math.sqrt(4.3e13 / 3390e3),  # circular speed at r0, 3561.4 m/s
    ly.P_LAT_ENABLE_DRAG: 1.75, ly.P_COS_BANK_MAX: math.cos(20.0 * DEG),
    ly.P_TARGET_LON: 12.0 * DEG, ly.P_TARGET_LAT: 0.7 * DEG,
    ly.P_LAW_FEEDBACK: 1.0,  # hgogl is a feedback law; its own cycle and reference rates: none
    ly.P_GAS_CONSTANT: 190.0, ly.P_GAS_GAMMA: 1.3,
    ly.P_WINDOW_MIN: 450.0, ly.P_WINDOW_MAX: 550.0,  # [targets.deploy]: the velocity trigger's default window, m/s
}


def _unit(lon_deg, lat_deg):
    lon, lat = lon_deg * DEG, lat_deg * DEG
    return np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])


# the target frame of the range trigger: the target's unit vector, and the track's direction there (away from
# the entry point: -e0's part normal to e_t, normalised)
E_TARGET, E_ENTRY = _unit(12.0, 0.7), _unit(1.5, -2.5)
ALONG = E_TARGET * (E_ENTRY @ E_TARGET) - E_ENTRY
ALONG /= np.linalg.norm(ALONG)
EXPECTED.update({ly.P_TARGET_X: E_TARGET[0], ly.P_TARGET_Y: E_TARGET[1], ly.P_TARGET_Z: E_TARGET[2],
                 ly.P_ALONG_X: ALONG[0], ly.P_ALONG_Y: ALONG[1], ly.P_ALONG_Z: ALONG[2]})


def test_parameter_vector_writes_every_generic_slot_in_si():
    prm = parameter_vector(SETUP, "hgogl", FACTORS, ref_dt=0.25)
    assert prm.shape == (ly.N_PARAM,)
    names = {v: k for k, v in vars(ly).items() if k.startswith("P_") and type(v) is int}
    for slot in range(ly.P_LAW0):
        assert prm[slot] == pytest.approx(EXPECTED.get(slot, 0.0), rel=1e-13, abs=1e-15), names[slot]
    # the law's block: hgogl's k1, k2 derived from [nussbaum] (alpha2 / eps0^2, alpha1 / eps0: the paper's defaults)
    assert prm[ly.P_LAW0:ly.P_LAW0 + 2] == pytest.approx([3.0 / 6.5**2, 1.982 / 6.5], rel=1e-15)
    assert not prm[ly.P_LAW0 + 2:].any()


def test_the_papers_set_up_flies_none_of_the_loops_features():
    prm = parameter_vector(Setup(), "nussbaum")
    assert prm[ly.P_GUIDANCE_CYCLE] == prm[ly.P_ACTUATOR] == prm[ly.P_LATERAL] == prm[ly.P_OMEGA] == 0.0
    assert prm[ly.P_COS_BANK_MAX] == 1.0 and prm[ly.P_REF_DT] == 1.0  # the default ref_dt when none is given
    assert prm[ly.P_R0] == 3397e3 and prm[ly.P_V_FINAL] == 503.0 and prm[ly.P_H_INTERFACE] == 126.1e3  # Table 1
    assert prm[ly.P_LAT_V_SAT] == pytest.approx(math.sqrt(4.2828e13 / 3397e3), rel=1e-15)
    assert prm[ly.P_LAT_DB_MIN] == pytest.approx(1.0 / 3397.0, rel=1e-15)


def test_initial_state_is_the_entry_interface_in_si():
    y = initial_state(SETUP)
    assert y.shape == (ly.N_STATE,)
    expected = {ly.Y_R: (3390.0 + 125.0) * 1e3, ly.Y_LON: 1.5 * DEG, ly.Y_LAT: -2.5 * DEG, ly.Y_V: 6600.0,
                ly.Y_GAMMA: -13.0 * DEG, ly.Y_HEADING: 80.0 * DEG, ly.Y_BANK_SIGN: 1.0}
    for slot in range(ly.N_STATE):
        assert y[slot] == pytest.approx(expected.get(slot, 0.0), rel=1e-15, abs=0.0), slot


def test_cos_bank_max_is_the_minimum_bank_only_with_reversals():
    assert cos_bank_max(Setup()) == 1.0
    assert cos_bank_max(Setup(lateral=Lateral(reversals=False, min_bank_deg=30.0))) == 1.0
    assert cos_bank_max(Setup(lateral=Lateral(reversals=True))) == pytest.approx(math.cos(15.0 * DEG), rel=1e-15)


SI_OF_UNIT = {"km": 1e3, "m": 1.0, "ms": 1.0, "ms2": 1.0, "deg": DEG, "pct": 0.01}  # an offset's unit -> SI


@pytest.mark.parametrize("spec", DISPERSED, ids=[d.name for d in DISPERSED])
def test_each_dispersed_quantity_reaches_a_slot_in_its_si_unit(spec):
    """A factor's column is named *_factor (1 + deviation / 100); an offset's ends in its unit and converts to SI
    (a percentage of the sensors' scale errors into a fraction)."""
    assert isinstance(getattr(ly, spec.slot), int) and spec.section in ("dispersions", "sensors")
    if spec.kind == "factor":
        assert spec.column.endswith("_factor") and spec.unit == "pct" and spec.si == 1.0
    else:
        assert spec.kind == "offset" and spec.column.endswith("_" + spec.unit)
        assert spec.si == pytest.approx(SI_OF_UNIT[spec.unit], rel=1e-15)
    assert spec.table == f"{spec.section}.{spec.name}"


def test_dispersed_quantities_are_table_2_first_and_each_slot_once():
    assert [d.name for d in DISPERSED[:4]] == ["mass", "density", "cl", "cd"]
    assert len({d.slot for d in DISPERSED}) == len(DISPERSED) == len({d.column for d in DISPERSED})


def test_setup_reaches_a_laws_parameters_by_name_and_changes_one_law_only():
    s = Setup()
    assert s.nussbaum is s.laws.nussbaum and s.state_feedback is s.laws.state_feedback
    with pytest.raises(AttributeError):
        s.no_such_law
    t = s.with_law("nussbaum", k=2.0)
    assert t.laws.nussbaum.k == 2.0 and s.laws.nussbaum.k == 1.0  # a copy; the original unchanged
    assert t.laws.hgogl == s.laws.hgogl and t.planet == s.planet
    assert s.with_law("state-feedback", eps0=5.0).laws.state_feedback.eps0 == 5.0  # by the law's name


def test_equal_configs_hash_alike_and_ignore_where_they_came_from():
    a, b = Config(), dataclasses.replace(Config(), source="somewhere else")
    assert a == b and hash(a) == hash(b)
    c = dataclasses.replace(Config(), setup=SETUP)
    assert c != a and hash(c) != hash(a)
    assert {k: (d.low_pct, d.high_pct) for k, d in a.dispersions.items()} == {
        "mass": (-5.0, 5.0), "density": (-20.0, 20.0), "cl": (-30.0, 30.0), "cd": (-30.0, 30.0)}  # Table 2
    assert np.isclose(a.montecarlo.observer_gain_eps, 0.425) and a.montecarlo.runs == 1000  # Sec. 5
