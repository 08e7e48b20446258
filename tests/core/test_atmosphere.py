import math

import pytest

from entryguide.core.atmosphere import density, gravity


def test_density_at_reference_radius_and_one_scale_height():
    assert density(0.0, 0.0158, 9354.5, 1.0) == pytest.approx(0.0158, rel=1e-15)
    assert density(9354.5, 0.0158, 9354.5, 1.0) == pytest.approx(0.0158 / math.e, rel=1e-14)


def test_density_factor_is_multiplicative():
    assert density(50e3, 0.0158, 9354.5, 1.2) == pytest.approx(1.2 * density(50e3, 0.0158, 9354.5, 1.0), rel=1e-15)


def test_gravity_at_mars_surface():
    # mu / r0^2 for Mars: 3.711 m/s^2 (published surface gravity 3.71 m/s^2)
    assert gravity(3397e3, 4.2828e13) == pytest.approx(3.7114, abs=1e-4)
