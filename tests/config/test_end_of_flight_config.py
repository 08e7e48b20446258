"""[targets.deploy]'s trigger and windows, and [navigation]: checked on reading, one line naming the key (issue 35)."""
import pytest

from entryguide.config.model import Navigation
from entryguide.config.parse import ConfigError, config_from_dict, config_to_dict


def test_the_defaults_are_the_papers_end_with_navigation_off():
    c = config_from_dict({})
    box = c.setup.targets.deploy
    assert (box.trigger, box.window, box.range_to_go_km) == ("velocity", "speed", 0.0)
    assert (box.speed_min_ms, box.speed_max_ms) == (450.0, 550.0)
    assert c.setup.navigation == Navigation(enabled=False, position_error_km=2.8, velocity_error_ms=2.0,
                                            attitude_error_deg=0.0)  # MSL's 2.8 km / 2 m/s (Martin-Mur et al.)


def test_a_range_trigger_with_navigation_round_trips():
    c = config_from_dict({"targets": {"deploy": {"trigger": "range", "range_to_go_km": 3.5, "window": "mach",
                                                 "mach_window_min": 1.7, "mach_window_max": 2.1}},
                          "navigation": {"enabled": True, "position_error_km": 1.0, "attitude_error_deg": 0.1}})
    assert c.setup.targets.deploy.window_range() == (1.7, 2.1)
    assert c.setup.navigation.position_error_km == 1.0 and c.setup.navigation.velocity_error_ms == 2.0
    assert config_from_dict(config_to_dict(c)) == c


@pytest.mark.parametrize("deploy, message", [
    ({"trigger": "rnage"}, r"^targets\.deploy\.trigger: unknown value 'rnage' \(did you mean 'range'\?\)"),
    ({"speed_min_ms": 600.0}, r"^targets\.deploy\.speed_min_ms: must be below speed_max_ms = 550, got 600$"),
    ({"window": "mach", "mach_window_min": 2.5}, r"^targets\.deploy\.mach_window_min: must be below mach_window_max"),
    ({"dynamic_pressure_window_max_pa": 400.0},
     r"^targets\.deploy\.dynamic_pressure_window_min_pa: must be below dynamic_pressure_window_max_pa = 400"),
    ({"trigger": "range", "speed_max_ms": 7000.0, "speed_min_ms": 500.0},
     r"^targets\.deploy\.speed_max_ms: must be below the entry speed 6750 m/s, got 7000$"),
    ({"window": "altitude"}, r"^targets\.deploy\.window: unknown value 'altitude'"),
])
def test_a_bad_trigger_or_window_is_one_line_naming_its_key(deploy, message):
    with pytest.raises(ConfigError, match=message) as err:
        config_from_dict({"targets": {"deploy": deploy}})
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("navigation, message", [
    ({"position_error_km": -1.0}, r"^navigation\.position_error_km: must be in \[0, 100\] km, got -1\.0$"),
    ({"velocity_error_ms": -0.5}, r"^navigation\.velocity_error_ms: must be in \[0, 100\] m/s, got -0\.5$"),
    ({"attitude_error_deg": 9.0}, r"^navigation\.attitude_error_deg: must be in \[0, 5\] deg, got 9\.0$"),
    ({"enable": True}, r"^navigation\.enable: unknown key \(did you mean 'enabled'\?\)"),
    ({"enabled": "yes"}, r"^navigation\.enabled: must be"),
])
def test_a_bad_navigation_key_is_one_line_naming_it(navigation, message):
    with pytest.raises(ConfigError, match=message):
        config_from_dict({"navigation": navigation})


def test_navigation_on_refuses_the_constant_navigation_offsets():
    """Dead reckoning makes the navigation error; [sensors.altitude] et al. would add a second, inconsistent one."""
    with pytest.raises(ConfigError, match=r"^sensors\.altitude: .*navigation"):
        config_from_dict({"navigation": {"enabled": True},
                          "sensors": {"altitude": {"distribution": "normal", "sigma_m": 50.0}}})
