"""The miss in the target's frame (along_track_miss_km, crossrange_km, miss_distance_km; issues 22 and 35).

Oracles: the haversine formula and the cross-track formula of spherical trigonometry written
again here (the code uses vector cross products and atan2), and hand cases on the equator.
"""
import math
from dataclasses import replace

import numpy as np
import pytest

from entryguide.config.model import Setup
from entryguide.flight.simulate import fly_entry
from entryguide.flight.target import distance_to_target_km, target_coordinates_km


def _haversine_rad(lon1, lat1, lon2, lat2):
    a = math.sin((lat2 - lat1) / 2) ** 2 + math.cos(lat1) * math.cos(lat2) * math.sin((lon2 - lon1) / 2) ** 2
    return 2.0 * math.asin(math.sqrt(a))


def _initial_bearing(lon1, lat1, lon2, lat2):
    y = math.sin(lon2 - lon1) * math.cos(lat2)
    x = math.cos(lat1) * math.sin(lat2) - math.sin(lat1) * math.cos(lat2) * math.cos(lon2 - lon1)
    return math.atan2(y, x)


def _cross_track_rad(lon0, lat0, lon_t, lat_t, lon, lat):
    """Signed angular distance of (lon, lat) from the great circle 0 -> t, positive to the right."""
    d = _haversine_rad(lon0, lat0, lon, lat)
    return math.asin(math.sin(d) * math.sin(_initial_bearing(lon0, lat0, lon, lat)
                                           - _initial_bearing(lon0, lat0, lon_t, lat_t)))


def test_on_the_equator_heading_east_the_along_track_miss_is_r0_dlon():
    setup = Setup()  # entry 0 E 0 N heading east, target 12.2 E 0 N (Table 1)
    r0 = setup.planet.radius_km
    lon = np.radians([12.124, 12.2, 12.3, 0.5])
    along, cross = target_coordinates_km(setup, lon, np.zeros(4))
    np.testing.assert_allclose(along, r0 * np.radians([12.124 - 12.2, 0.0, 12.3 - 12.2, 0.5 - 12.2]),
                               rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(cross, 0.0, atol=1e-9)
    np.testing.assert_allclose(distance_to_target_km(setup, lon, np.zeros(4)), np.abs(along), rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("entry, target", [((0.0, 0.0), (12.2, 0.0)), ((-20.0, 10.0), (-5.0, -3.0)),
                                           ((100.0, -30.0), (110.0, -25.0))])
def test_coordinates_match_haversine_and_cross_track(entry, target):
    setup = Setup()
    setup = replace(setup, entry=replace(setup.entry, longitude_deg=entry[0], latitude_deg=entry[1]),
                    targets=replace(setup.targets, longitude_deg=target[0], latitude_deg=target[1]))
    r0 = setup.planet.radius_km
    rng = np.random.default_rng(7)
    lon_t, lat_t, lon0, lat0 = (math.radians(x) for x in (*target, *entry))
    lon = lon_t + rng.uniform(-0.05, 0.05, 50)
    lat = lat_t + rng.uniform(-0.05, 0.05, 50)
    got_along, got_cross = target_coordinates_km(setup, lon, lat)
    got_dist = distance_to_target_km(setup, lon, lat)
    for j in range(50):
        assert got_dist[j] == pytest.approx(r0 * _haversine_rad(lon[j], lat[j], lon_t, lat_t), rel=1e-9)
        # the foot on the track by the spherical Pythagoras (cos d = cos xt cos at), minus the target's
        xt = _cross_track_rad(lon0, lat0, lon_t, lat_t, lon[j], lat[j])
        along = math.acos(math.cos(_haversine_rad(lon0, lat0, lon[j], lat[j])) / math.cos(xt))
        assert got_along[j] == pytest.approx(r0 * (along - _haversine_rad(lon0, lat0, lon_t, lat_t)),
                                             rel=1e-7, abs=1e-6)
        assert got_cross[j] == pytest.approx(r0 * xt, rel=1e-9, abs=1e-9)


def test_a_flight_reports_where_it_ended_relative_to_the_target():
    """The nominal flight of the default loop (hgogl): the columns come from its final lon, lat, and the
    along-track miss is not the downrange error (the track flown is not the great circle to the target)."""
    setup = Setup()
    t = fly_entry(setup, "hgogl").terminal
    r0 = setup.planet.radius_km
    lon, lat = math.radians(t["lon_deg"]), math.radians(t["lat_deg"])
    assert t["miss_distance_km"] == pytest.approx(r0 * _haversine_rad(lon, lat, math.radians(12.2), 0.0), rel=1e-9)
    assert t["along_track_miss_km"] < 0.0  # the nominal ends short of 12.2 deg E (issue 22: 12.124 deg)
    assert t["miss_distance_km"] ** 2 == pytest.approx(t["along_track_miss_km"] ** 2 + t["crossrange_km"] ** 2,
                                                       rel=1e-3)  # flat near the target
    assert abs(t["along_track_miss_km"]) > abs(t["downrange_error_km"]) + 1.0
