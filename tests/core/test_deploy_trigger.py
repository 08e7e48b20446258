"""The parachute trigger (entryguide.core.deploy): the target frame and the trigger's event function."""
import math

import numpy as np
import pytest

from entryguide.config.model import DeployBox, Navigation, Setup, Targets
from entryguide.core import layout as ly
from entryguide.core.deploy import target_coordinates, trigger_value
from entryguide.flight.target import target_coordinates_km
from entryguide.flight.vectors import initial_state, parameter_vector

R0 = 3397e3


def _prm(**deploy):
    return parameter_vector(Setup(targets=Targets(deploy=DeployBox(**deploy))), "hgogl")


def test_on_the_equator_along_track_is_the_longitude_past_the_target_and_crossrange_the_latitude_south():
    # entry at 0 deg, target 12.2 deg E on the equator, heading east: along = r0 (lon - 12.2 deg), the right of an
    # eastward track is south: cross = -r0 lat (both on the sphere r0, written out)
    prm = _prm()
    for lon_deg, lat_deg in ((10.0, 0.0), (12.2, 0.0), (13.0, 0.0), (12.2, 0.05), (11.0, -0.1)):
        along, cross = target_coordinates(math.radians(lon_deg), math.radians(lat_deg), prm)
        p = np.array([math.cos(math.radians(lat_deg)) * math.cos(math.radians(lon_deg)),
                      math.cos(math.radians(lat_deg)) * math.sin(math.radians(lon_deg)), math.sin(math.radians(lat_deg))])
        t = np.array([math.cos(math.radians(12.2)), math.sin(math.radians(12.2)), 0.0])
        east = np.array([-math.sin(math.radians(12.2)), math.cos(math.radians(12.2)), 0.0])
        assert along == pytest.approx(R0 * math.atan2(p @ east, p @ t), abs=1e-6)
        assert cross == pytest.approx(-R0 * math.asin(p[2]), abs=1e-6)
        if lat_deg == 0.0:
            assert along == pytest.approx(R0 * math.radians(lon_deg - 12.2), abs=1e-6)
        py_along, py_cross = target_coordinates_km(Setup(), math.radians(lon_deg), math.radians(lat_deg))
        assert (py_along * 1e3, py_cross * 1e3) == (pytest.approx(along, abs=1e-9), pytest.approx(cross, abs=1e-9))


def _state(lon_deg, speed, altitude_m=10e3):
    y = initial_state(Setup())
    y[ly.Y_LON], y[ly.Y_LAT], y[ly.Y_V], y[ly.Y_R] = math.radians(lon_deg), 0.0, speed, R0 + altitude_m
    return y


def test_the_velocity_trigger_is_the_speed_above_v_final():
    prm = _prm()
    assert trigger_value(_state(5.0, 600.0), prm) == 600.0 - 503.0  # the paper's V_f


def test_the_range_trigger_fires_at_its_range_inside_the_window_or_at_the_window_low_edge():
    prm = _prm(trigger="range", range_to_go_km=2.0, speed_min_ms=450.0, speed_max_ms=550.0)
    at_range = 12.2 - math.degrees(2e3 / R0)  # 2 km short of the target
    assert trigger_value(_state(at_range - 0.01, 500.0), prm) > 0.0  # still more than 2 km to go
    assert trigger_value(_state(at_range, 500.0), prm) == pytest.approx(0.0, abs=1e-6)  # the range reached
    assert trigger_value(_state(at_range + 0.01, 560.0), prm) == pytest.approx(10.0)  # in range, but above the window
    assert trigger_value(_state(5.0, 450.0), prm) == 0.0  # the window's low edge, far short: deploy now
    assert trigger_value(_state(5.0, 449.0), prm) < 0.0


def test_the_mach_and_pressure_windows_use_the_vehicles_model_atmosphere():
    setup = Setup()
    g0 = 4.2828e13 / R0**2
    sound = math.sqrt(1.29 * 191.8 * g0 * 9354.5 / 191.8)  # the model's isothermal temperature
    prm = _prm(trigger="range", window="mach", mach_window_min=1.8, mach_window_max=2.2, range_to_go_km=-100.0)
    y = _state(5.0, 2.0 * sound)
    assert trigger_value(y, prm) == pytest.approx(2.0 - 1.8, rel=1e-12)  # the Mach window's low edge decides
    prm = _prm(trigger="range", window="dynamic_pressure", dynamic_pressure_window_min_pa=500.0, range_to_go_km=-100.0)
    q = 0.5 * setup.planet.density_ref_kgm3 * math.exp(-10e3 / 9354.5) * 500.0**2
    assert trigger_value(_state(5.0, 500.0), prm) == pytest.approx(q - 500.0, rel=1e-12)


def test_with_navigation_on_the_trigger_reads_the_navigated_state():
    prm = parameter_vector(Setup(navigation=Navigation(enabled=True)), "hgogl")
    y = _state(5.0, 600.0)
    y[ly.Y_NAV0 + ly.Y_V] = 510.0
    assert trigger_value(y, prm) == pytest.approx(510.0 - 503.0)
