"""The parachute deploy: Mach in the flown atmosphere, dynamic pressure at deploy, the box, its config, the ellipse."""
import math

import numpy as np
import pytest

from entryguide.config.model import DeployBox, Setup
from entryguide.config.parse import ConfigError, config_from_dict, config_to_dict
from entryguide.flight.deploy import deploy_ellipse, in_box, speed_of_sound_ms
from entryguide.flight.simulate import fly_entry


def test_speed_of_sound_is_sqrt_gamma_r_t():
    assert speed_of_sound_ms(181.0, 191.8, 1.29) == pytest.approx(math.sqrt(1.29 * 191.8 * 181.0), rel=1e-15)
    assert math.isnan(speed_of_sound_ms(0.0, 191.8, 1.29))


def test_the_ellipse_of_a_known_gaussian_sample_has_its_axes_orientation_and_share():
    """N(m, C) with C of axes 3 and 1 km at 30 deg: the 99 % ellipse's semi-axes sqrt(chi2_2(0.99) lambda) =
    sqrt(9.2103) (3, 1) km, its major axis at 30 deg, area pi a b, and 99 % of the points inside."""
    rng = np.random.default_rng(11)
    angle = math.radians(30.0)
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    x = rng.standard_normal((200_000, 2)) * [3.0, 1.0] @ rot.T + [0.5, -0.2]
    e = deploy_ellipse(x[:, 0], x[:, 1], 0.99)
    k = -2.0 * math.log(0.01)
    assert k == pytest.approx(9.21034, abs=1e-5)
    assert e["ellipse_semi_major_km"] == pytest.approx(math.sqrt(k) * 3.0, rel=0.01)
    assert e["ellipse_semi_minor_km"] == pytest.approx(math.sqrt(k) * 1.0, rel=0.01)
    assert e["ellipse_orientation_deg"] == pytest.approx(30.0, abs=0.5)
    assert e["ellipse_area_km2"] == pytest.approx(math.pi * k * 3.0, rel=0.02)
    assert e["ellipse_share_inside"] == pytest.approx(0.99, abs=0.001)
    assert (e["ellipse_center_along_km"], e["ellipse_center_cross_km"]) == (pytest.approx(0.5, abs=0.02),
                                                                          pytest.approx(-0.2, abs=0.01))
    assert all(math.isnan(v) for v in deploy_ellipse([1.0, 2.0], [0.0, 1.0]).values())  # two points: no ellipse


def test_box_edges_are_inside_and_a_failed_run_is_outside():
    box = DeployBox(1.1, 2.2, 250.0, 850.0, 5.0)
    mach = np.array([1.1, 2.2, 1.5, 1.09, 1.5, 1.5, 1.5])
    q = np.array([250.0, 850.0, 500.0, 500.0, 851.0, 500.0, 500.0])
    h = np.array([5.0, 9.0, 9.0, 9.0, 9.0, 4.99, 9.0])
    ok = np.array([True, True, True, True, True, True, False])
    assert in_box(box, mach, q, h, ok).tolist() == [True, True, True, False, False, False, False]


def test_final_mach_and_dynamic_pressure_equal_the_state_written_again():
    """The paper's exponential atmosphere (Eq. 7) is isothermal in hydrostatic balance: T = g0 hs / R, 181 K
    (issue 35, fault 1); at V_f = 503 m/s that is Mach 2.38, outside MSL's box (Mach <= 2.2)."""
    setup = Setup()
    t = fly_entry(setup, "hgogl").terminal
    pl = setup.planet
    h_m = t["h_final_km"] * 1e3
    v = t["v_final_kms"] * 1e3
    kelvin = pl.mu_m3s2 / (pl.radius_km * 1e3) ** 2 * pl.scale_height_m / pl.gas_constant_jkgk
    assert kelvin == pytest.approx(181.0, abs=0.5)
    assert t["temperature_final_k"] == pytest.approx(kelvin, rel=1e-12)
    assert t["mach_final"] == pytest.approx(v / math.sqrt(1.29 * 191.8 * kelvin), rel=1e-12)
    assert t["mach_final"] == pytest.approx(2.38, abs=0.01)
    rho = pl.density_ref_kgm3 * math.exp(-h_m / pl.scale_height_m)  # Eq. (7), the nominal plant
    assert t["dynamic_pressure_final_pa"] == pytest.approx(0.5 * rho * v * v, rel=1e-12)
    assert not t["in_deploy_box"]  # Mach 2.38 > 2.2
    wide = fly_entry(Setup(targets=type(setup.targets)(deploy=DeployBox(mach_max=2.4))), "hgogl").terminal
    assert wide["in_deploy_box"]  # 686 Pa at 10 km: inside once Mach 2.4 is allowed


def test_deploy_box_config_nested_table_checks_and_round_trips():
    c = config_from_dict({"targets": {"deploy": {"mach_max": 1.9, "altitude_min_km": 6.0}}})
    assert (c.setup.targets.deploy.mach_max, c.setup.targets.deploy.altitude_min_km) == (1.9, 6.0)
    assert c.setup.targets.deploy.mach_min == 1.1 and c.setup.targets.speed_final_ms == 503.0
    assert config_from_dict(config_to_dict(c)) == c
    with pytest.raises(ConfigError, match=r"^targets\.deploy: the box must have mach_min < mach_max"):
        config_from_dict({"targets": {"deploy": {"mach_min": 2.5}}})
    with pytest.raises(ConfigError, match=r"^targets\.deploy\.mach: unknown key"):
        config_from_dict({"targets": {"deploy": {"mach": 2.0}}})
    with pytest.raises(ConfigError, match=r"^targets\.deploy: must be a table"):
        config_from_dict({"targets": {"deploy": 3}})
