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


def _prm(**slots):
    import numpy as np

    from entryguide.core import layout as ly

    prm = np.zeros(ly.N_PARAM)
    prm[ly.P_R0], prm[ly.P_MU], prm[ly.P_HS], prm[ly.P_HS_FACTOR] = 3397e3, 4.2828e13, 9354.5, 1.0
    prm[ly.P_GAS_CONSTANT] = 191.8
    for name, value in slots.items():
        prm[getattr(ly, name)] = value
    return prm


def test_the_exponential_atmosphere_is_isothermal_at_g0_hs_over_r():
    # T = g0 hs / R with g0 = mu / r0^2 (hydrostatic: dp/dh = -rho g0 and p = rho R T give rho ~ exp(-g0 h / (R T)))
    from entryguide.core.atmosphere import isothermal_temperature, plant_temperature

    g0 = 4.2828e13 / 3397e3**2
    assert isothermal_temperature(9354.5, _prm()) == pytest.approx(g0 * 9354.5 / 191.8, rel=1e-15)
    assert g0 * 9354.5 / 191.8 == pytest.approx(181.01, abs=0.01)  # the paper's atmosphere: about 181 K
    assert plant_temperature(10e3, _prm(P_HS_FACTOR=1.02)) == pytest.approx(g0 * 9354.5 * 1.02 / 191.8, rel=1e-15)


def _profiled(q_nodes, h0=0.0, dh=1000.0):
    import numpy as np

    from entryguide.core import layout as ly

    prm = np.concatenate([_prm(), np.asarray(q_nodes, float), np.zeros(len(q_nodes))])
    prm[ly.P_ATM_N], prm[ly.P_ATM_H0], prm[ly.P_ATM_DH], prm[ly.P_ATM_TEMPERATURE] = len(q_nodes), h0, dh, 1.0
    return prm


def test_a_profiled_density_gets_the_hydrostatic_temperature_it_implies():
    """q = 1: the isothermal g0 H / R; q = exp(-h / L) (on 1 km nodes): rho ~ exp(-h (1/H + 1/L)), an exponential
    of scale 1 / (1/H + 1/L), isothermal at g0 / (R (1/H + 1/L)) (written out, not integrated)."""
    import numpy as np

    from entryguide.core import layout as ly
    from entryguide.core.atmosphere import plant_temperature, profile_temperatures

    g0, big_h = 4.2828e13 / 3397e3**2, 9354.5
    flat = _profiled(np.ones(141))
    profile_temperatures(flat, flat[ly.N_PARAM + 141:])
    np.testing.assert_allclose(flat[ly.N_PARAM + 141:], g0 * big_h / 191.8, rtol=1e-12)
    length = 40e3
    h = np.arange(141) * 1000.0
    steep = _profiled(np.exp(-h / length))
    profile_temperatures(steep, steep[ly.N_PARAM + 141:])
    expected = g0 / (191.8 * (1.0 / big_h + 1.0 / length))
    temperatures = steep[ly.N_PARAM + 141:]
    # the integral sees the Hermite of the nodes; above the top q holds (a different atmosphere there, whose weight
    # falls as exp(-(140 km - h) / 7.3 km): 1e-3 at 87 km, below 1e-4 from 80 km down)
    np.testing.assert_allclose(temperatures[:80], expected, rtol=1e-4)
    assert temperatures[-1] == pytest.approx(g0 * big_h / 191.8, rel=1e-12)  # at the top: q holds above it
    assert plant_temperature(50.5e3, steep) == pytest.approx(0.5 * (temperatures[50] + temperatures[51]), rel=1e-15)
