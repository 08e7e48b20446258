"""flight/simulate.py's tables: terminal_table and trajectory_frame on hand-made kernel rows, the crossrange's
great circle, the record buffer's size, the parameters a law flies with.

Oracles: each column's unit conversion written again (km, km/s, deg, Earth g 9.80665 m/s^2, kPa, W/cm^2,
J/cm^2), the cross-track distance of spherical trigonometry (haversine and initial bearings, not the code's
cross products), sqrt(gamma R T) of the flown temperature for the Mach number, and hand-counted buffer sizes.
"""
import math
from dataclasses import replace

import numpy as np
import pytest

from entryguide.config.model import Actuator, Factors, Lateral, Setup
from entryguide.core import layout as ly
from entryguide.flight.target import track_normal
from entryguide.flight.simulate import (
    campaign_setup,
    factor_matrix,
    law_parameters,
    record_capacity,
    record_every,
    terminal_table,
    trajectory_frame,
)
from entryguide.laws.nussbaum import kernels as nussbaum

R0_KM = 3397.0


def _haversine(lon1, lat1, lon2, lat2):
    a = math.sin((lat2 - lat1) / 2) ** 2 + math.cos(lat1) * math.cos(lat2) * math.sin((lon2 - lon1) / 2) ** 2
    return 2.0 * math.asin(math.sqrt(a))


def _bearing(lon1, lat1, lon2, lat2):
    return math.atan2(math.sin(lon2 - lon1) * math.cos(lat2),
                      math.cos(lat1) * math.sin(lat2) - math.sin(lat1) * math.cos(lat2) * math.cos(lon2 - lon1))


def _cross_track_km(entry, target, point):
    """Signed distance of ``point`` from the great circle entry -> target, positive to its right (lon, lat deg)."""
    (lo0, la0), (lot, lat_t), (lo, la) = ([math.radians(c) for c in p] for p in (entry, target, point))
    d = _haversine(lo0, la0, lo, la)
    return R0_KM * math.asin(math.sin(d) * math.sin(_bearing(lo0, la0, lo, la) - _bearing(lo0, la0, lot, lat_t)))


def _out_row(h_km=9.5, lon_deg=12.1, lat_deg=0.3, v_ms=503.0, gamma_deg=-11.0, s_km=722.0, status=ly.STATUS_OK):
    out = np.zeros(ly.N_OUT)
    y = out[ly.O_Y0:ly.O_Y0 + ly.N_STATE]
    y[ly.Y_R], y[ly.Y_LON], y[ly.Y_LAT] = (R0_KM + h_km) * 1e3, math.radians(lon_deg), math.radians(lat_deg)
    y[ly.Y_V], y[ly.Y_GAMMA], y[ly.Y_S] = v_ms, math.radians(gamma_deg), s_km * 1e3
    out[ly.O_STATUS], out[ly.O_T_FINAL], out[ly.O_SAT_TIME] = status, 226.5, 12.25
    out[ly.O_MAX_ABS_DRAG_ERR], out[ly.O_T_ACTIVATION], out[ly.O_MAX_ABS_MONITOR] = 0.75, 33.1, 0.0123
    out[ly.O_REVERSALS], out[ly.O_MAX_ABS_BANK_RATE], out[ly.O_MAX_ABS_BANK_ACCEL] = 3.0, 0.2, 0.05
    out[ly.O_PEAK_DECEL], out[ly.O_T_PEAK_DECEL], out[ly.O_PEAK_DYN_PRESSURE] = 98.0665, 101.4, 12345.0
    out[ly.O_PEAK_HEAT_RATE], out[ly.O_HEAT_LOAD], out[ly.O_FINAL_DYN_PRESSURE] = 2.5e5, 4.0e7, 600.0
    out[ly.O_TEMPERATURE_FINAL], out[ly.O_DEPLOY_CAUSE] = 220.0, 0.0
    return out


def test_terminal_table_converts_every_column_to_its_unit():
    setup = Setup()
    t = terminal_table(setup, _out_row(), "nussbaum")
    one = {k: v[0] for k, v in t.items()}
    assert one["status"] == "ok" and one["t_final_s"] == 226.5
    assert one["h_final_km"] == pytest.approx(9.5, abs=1e-9) and one["v_final_kms"] == pytest.approx(0.503, rel=1e-15)
    assert one["gamma_final_deg"] == pytest.approx(-11.0, rel=1e-14)
    assert one["downrange_km"] == pytest.approx(722.0, rel=1e-15)
    assert one["downrange_error_km"] == pytest.approx(722.0 - 723.32, abs=1e-12)  # Table 1: 723.32 km
    assert one["altitude_error_km"] == pytest.approx(9.5 - 10.0, abs=1e-9)  # Table 1: 10 km
    assert (one["lon_deg"], one["lat_deg"]) == pytest.approx((12.1, 0.3), rel=1e-14)
    assert (one["saturation_time_s"], one["max_abs_drag_error_ms2"], one["t_activation_s"]) == (12.25, 0.75, 33.1)
    assert one["reversals"] == 3 and t["reversals"].dtype == np.int64
    assert one["max_abs_bank_rate_degs"] == pytest.approx(0.2 * 180 / math.pi, rel=1e-15)
    assert one["max_abs_bank_accel_degs2"] == pytest.approx(0.05 * 180 / math.pi, rel=1e-15)
    assert one["peak_decel_g"] == pytest.approx(10.0, rel=1e-15)  # 98.0665 m/s^2 in Earth g
    assert one["t_peak_decel_s"] == 101.4
    assert one["peak_dynamic_pressure_kpa"] == pytest.approx(12.345, rel=1e-15)
    assert one["peak_heat_rate_wcm2"] == pytest.approx(25.0, rel=1e-15)  # W/m^2 -> W/cm^2
    assert one["heat_load_jcm2"] == pytest.approx(4000.0, rel=1e-15)  # J/m^2 -> J/cm^2
    assert one["dynamic_pressure_final_pa"] == 600.0
    assert one["temperature_final_k"] == 220.0
    assert one["mach_final"] == pytest.approx(503.0 / math.sqrt(1.29 * 191.8 * 220.0), rel=1e-12)  # CO2: 1.29, 191.8
    assert bool(one["in_deploy_box"])  # Mach 2.16, 600 Pa, 9.5 km: inside MSL's box
    assert one["deploy_cause"] == "velocity"
    assert one["max_abs_nussbaum_x"] == 0.0123  # the law's monitor, named by the law
    assert "max_abs_nussbaum_x" not in terminal_table(setup, _out_row())  # no law, no monitor column


def test_statuses_are_named_and_a_failed_run_is_outside_the_deploy_box():
    rows = np.stack([_out_row(status=s) for s in range(len(ly.STATUS_NAMES))])
    t = terminal_table(Setup(), rows, "hgogl")
    assert list(t["status"]) == ["ok", "ground_impact", "skip_out", "time_limit", "non_finite", "buffer_full"]
    assert t["in_deploy_box"].tolist() == [True] + [False] * 5
    assert t["deploy_cause"].tolist() == ["velocity"] + ["none"] * 5
    assert all(len(v) == len(rows) for v in t.values())


@pytest.mark.parametrize("entry, target, point", [((0.0, 0.0), (12.2, 0.0), (12.1, 0.3)),
                                                  ((-20.0, 10.0), (-5.0, -3.0), (-6.0, -2.0)),
                                                  ((100.0, -30.0), (110.0, -25.0), (109.0, -26.5))])
def test_crossrange_is_the_cross_track_distance_from_the_entry_target_great_circle(entry, target, point):
    setup = Setup()
    setup = replace(setup, entry=replace(setup.entry, longitude_deg=entry[0], latitude_deg=entry[1]),
                    targets=replace(setup.targets, longitude_deg=target[0], latitude_deg=target[1]))
    t = terminal_table(setup, _out_row(lon_deg=point[0], lat_deg=point[1]))
    assert t["crossrange_km"][0] == pytest.approx(_cross_track_km(entry, target, point), rel=1e-10, abs=1e-9)


def test_with_the_target_on_the_entry_point_the_crossrange_is_from_the_initial_ground_track():
    """Entry 0 E 0 N heading east, target there too: the track is the equator and its right is south."""
    setup = Setup()
    setup = replace(setup, targets=replace(setup.targets, longitude_deg=0.0, latitude_deg=0.0))
    np.testing.assert_allclose(track_normal(setup), [0.0, 0.0, -1.0], atol=1e-15)
    north = terminal_table(setup, _out_row(lon_deg=1.0, lat_deg=0.2))["crossrange_km"][0]
    assert north == pytest.approx(-R0_KM * math.radians(0.2), rel=1e-12)
    heading_north = replace(setup, entry=replace(setup.entry, heading_deg=0.0))
    np.testing.assert_allclose(track_normal(heading_north), [0.0, 1.0, 0.0], atol=1e-15)  # right of north is east


def _rows(setup, law="nussbaum"):
    """Two hand-made recorded rows (kernel layout R_*): a bank beyond the clamp on the left, one inside on the right."""
    rows = np.zeros((2, ly.N_RECORD))
    st = lambda i: 1 + i  # noqa: E731
    aux = lambda i: ly.R_AUX0 + i  # noqa: E731
    rows[:, ly.R_T] = (40.0, 40.4)
    rows[:, st(ly.Y_R)] = ((R0_KM + 50.0) * 1e3, (R0_KM + 49.5) * 1e3)
    rows[:, st(ly.Y_V)] = (5500.0, 5490.0)
    rows[:, st(ly.Y_GAMMA)] = np.radians((-8.0, -7.9))
    rows[:, st(ly.Y_LON)] = np.radians((3.0, 3.01))
    rows[:, st(ly.Y_LAT)] = np.radians((0.1, 0.11))
    rows[:, st(ly.Y_HEADING)] = np.radians((89.0, 88.9))
    rows[:, st(ly.Y_S)] = (180e3, 182e3)
    rows[:, st(ly.Y_BANK)] = np.radians((-20.0, 30.0))
    rows[:, st(ly.Y_BANK_SIGN)] = (-1.0, 1.0)
    rows[:, aux(ly.A_COS_BANK)] = (math.cos(math.radians(15.0)), 0.5)
    rows[:, aux(ly.A_DEMAND)] = (1.3, 0.5)  # the first asks for more than full lift up
    rows[:, aux(ly.A_BANK_RATE)] = np.radians((2.0, -3.0))
    rows[:, aux(ly.A_DRAG)], rows[:, aux(ly.A_DRAG_REF)] = (20.0, 21.0), (19.0, 20.5)
    rows[:, aux(ly.A_LIFT)] = (3.6, 3.7)
    rows[:, aux(ly.A_DRAG_RATE)], rows[:, aux(ly.A_DRAG_RATE_HAT)] = (0.5, 0.6), (0.45, 0.65)
    rows[:, aux(ly.A_LAT_ANGLE)], rows[:, aux(ly.A_LAT_DEADBAND)] = (1e-3, -2e-3), (3e-3, 3e-3)
    rows[:, aux(ly.A_SATURATED)] = (1.0, 0.0)
    rows[:, ly.R_ACTIVE] = (0.0, 1.0)
    rows[:, st(nussbaum.Y_U)], rows[:, st(nussbaum.Y_NUSS_X)] = (0.9, 0.4), (0.01, 0.02)
    rows[:, aux(nussbaum.A_GSTAR)] = (0.7, 0.3)
    return rows


def test_trajectory_frame_columns_with_an_ideal_actuator_and_reversals():
    """bank_deg from the flown cos and the sign; bank_cmd_deg the demand clipped to |cos| <= cos(15 deg) (reversals
    on), with the sign; the law's states and diagnostics under their names."""
    setup = Setup(lateral=Lateral(True))
    frame = trajectory_frame(setup, _rows(setup), "nussbaum")
    assert frame["t_s"].tolist() == [40.0, 40.4]
    np.testing.assert_allclose(frame["h_km"], [50.0, 49.5], atol=1e-9)
    np.testing.assert_allclose(frame["v_kms"], [5.5, 5.49], rtol=1e-15)
    np.testing.assert_allclose(frame["gamma_deg"], [-8.0, -7.9], rtol=1e-14)
    np.testing.assert_allclose(frame[["lon_deg", "lat_deg", "heading_deg"]].to_numpy(),
                               [[3.0, 0.1, 89.0], [3.01, 0.11, 88.9]], rtol=1e-14)
    np.testing.assert_allclose(frame["downrange_km"], [180.0, 182.0], rtol=1e-15)
    np.testing.assert_allclose(frame["downrange_error_km"], [180.0 - 723.32, 182.0 - 723.32], rtol=1e-14)
    np.testing.assert_allclose(frame["bank_deg"], [-15.0, 60.0], rtol=1e-12)
    np.testing.assert_allclose(frame["bank_cmd_deg"], [-15.0, 60.0], rtol=1e-12)  # 1.3 clipped to cos(15 deg)
    assert frame["bank_rate_degs"].tolist() == [0.0, 0.0]  # ideal actuator
    assert frame["bank_sign"].tolist() == [-1, 1] and frame["bank_sign"].dtype == np.int8
    assert frame["demand"].tolist() == [1.3, 0.5]
    assert frame["saturated"].tolist() == [True, False] and frame["feedback_active"].tolist() == [False, True]
    assert frame["drag_ms2"].tolist() == [20.0, 21.0] and frame["drag_ref_ms2"].tolist() == [19.0, 20.5]
    assert frame["lift_ms2"].tolist() == [3.6, 3.7] and frame["drag_rate_hat_ms3"].tolist() == [0.45, 0.65]
    np.testing.assert_allclose(frame["lateral_angle_deg"], np.degrees([1e-3, -2e-3]), rtol=1e-15)
    assert frame["u_aux"].tolist() == [0.9, 0.4] and frame["nussbaum_x"].tolist() == [0.01, 0.02]
    assert frame["gstar"].tolist() == [0.7, 0.3]
    law_columns = list(nussbaum.STATES) + list(nussbaum.DIAGNOSTICS)
    assert list(frame.columns[-len(law_columns):]) == law_columns


def test_trajectory_frame_with_a_modelled_actuator_reads_the_actuator_state():
    """Second-order actuator: bank_deg is the actuator's own (signed) angle and bank_rate_degs its rate; without
    reversals the demand is clipped to [-1, 1] only."""
    setup = Setup(actuator=Actuator("second-order"))
    frame = trajectory_frame(setup, _rows(setup), "nussbaum")
    np.testing.assert_allclose(frame["bank_deg"], [-20.0, 30.0], rtol=1e-14)
    np.testing.assert_allclose(frame["bank_rate_degs"], [2.0, -3.0], rtol=1e-14)
    np.testing.assert_allclose(frame["bank_cmd_deg"], [-0.0, 60.0], atol=1e-12)  # 1.3 clipped to 1: lift up


def test_record_buffer_holds_a_flight_up_to_the_time_limit():
    setup = Setup()  # step 0.2 s, time limit 1500 s
    assert record_every(setup, 0.4) == 2 and record_every(setup, 1.0) == 5 and record_every(setup, 0.05) == 1
    # 7500 steps, a row every 5: 1500 rows, the first and final rows, margin, and one per recorded reversal
    assert record_capacity(setup, 5) == 1500 + 4 + ly.MAX_REVERSALS
    assert record_capacity(setup, 1) == 7500 + 4 + ly.MAX_REVERSALS


def test_law_parameters_fly_a_constant_bank_only_for_a_law_that_declares_one():
    params = law_parameters(Setup(), "open-loop", bank_deg=50.0)
    assert params.bank_deg == 50.0
    with pytest.raises(ValueError, match="law 'nussbaum' cannot fly a constant bank"):
        law_parameters(Setup(), "nussbaum", bank_deg=50.0)
    assert law_parameters(Setup(), "nussbaum") == Setup().laws.nussbaum


def test_factor_matrix_and_campaign_setup():
    m = factor_matrix([Factors(1.0, 0.9, 1.1, 0.8), Factors(1.05, 1.2, 0.7, 1.3)])
    assert m.tolist() == [[1.0, 0.9, 1.1, 0.8], [1.05, 1.2, 0.7, 1.3]]
    assert factor_matrix(np.arange(8.0)).shape == (2, 4)
    s = campaign_setup(Setup(), 0.425)
    assert s.observer.observer_gain_eps == 0.425 and s.observer.h1 == Setup().observer.h1
    assert Setup().observer.observer_gain_eps == 1.78  # the single case's (the paper's 1.78 s)
