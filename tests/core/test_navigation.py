"""Navigation by dead reckoning and the range trigger in the loop (core/navigation.py, core/deploy.py; issue 35).

Oracles, none from the code under test:
* a vacuum circular orbit (rho0 = 1e-30 kg/m^3, gamma 0, V = sqrt(mu / r), no rotation) on the equator is a
  straight line in longitude, lon(t) = V t / r: the range trigger's crossing instant is closed form;
* with no knowledge error and perfect accelerometers the navigated state is the true one (the same equations
  fed the same forces) to round-off, and the flight is the flight without navigation;
* a pure accelerometer bias b on that orbit: the navigated speed drifts by -b t and the navigated downrange by
  -b t^2 / 2 (drag axis); on the lift axis at zero bank the navigated altitude by +b t^2 / 2 (to first order:
  gravity's feedback on the drift is g t^2 / (3 r) of it, 1.4e-4 at 20 s), and the cross-axis drifts of second
  order, b t^3 V / (3 r) and its like, written out in the test;
* an along-heading knowledge error dx on that orbit stays dx (the navigated orbit is the true one, shifted).
"""
import math
from dataclasses import replace

import numpy as np
import pytest

from entryguide.config.model import DeployBox, EntryState, Factors, Navigation, Planet, Setup, Targets
from entryguide.core import layout as ly
from entryguide.core import loop
from entryguide.flight.simulate import NO_TABLE, fly_entry, law_parameters, terminal_table
from entryguide.flight.vectors import initial_state, parameter_vector
from entryguide.plugin.registry import get as get_law

MU, R0_KM, H_KM = 4.2828e13, 3397.0, 125.0
R = (R0_KM + H_KM) * 1e3
V_CIRCULAR = math.sqrt(MU / R)
TARGET_LON = math.radians(12.2)


def _vacuum_orbit(deploy=None, time_limit_s=2000.0, navigation=Navigation()) -> Setup:
    """An equatorial circular orbit at the entry interface, eastward, in a vacuum: nothing but gravity."""
    setup = Setup()
    return replace(
        setup,
        planet=replace(setup.planet, density_ref_kgm3=1e-30, rotation_rad_s=0.0),
        entry=replace(setup.entry, altitude_km=H_KM, speed_kms=V_CIRCULAR / 1e3, flight_path_deg=0.0,
                      longitude_deg=0.0, latitude_deg=0.0, heading_deg=90.0),
        targets=replace(setup.targets, skip_out_altitude_km=200.0, time_limit_s=time_limit_s,
                        deploy=deploy if deploy is not None else setup.targets.deploy),
        navigation=navigation,
    )


def _fly_open_loop(setup: Setup, bank_deg=0.0, **slots):
    """The open-loop law at ``bank_deg`` through the full loop, with generic slots set by name (``P_ACC_BIAS_D=...``);
    returns (terminal table of the one run, final state y)."""
    spec = get_law("open-loop")
    prm = parameter_vector(setup, spec, Factors(), law_parameters(setup, spec, bank_deg))
    for name, value in slots.items():
        prm[getattr(ly, name)] = value
    out = np.zeros(ly.N_OUT)
    loop.fly(initial_state(setup), prm, spec.kernels, np.zeros((2, ly.N_REF)), NO_TABLE, setup.numerics.step_s, 0,
             np.zeros((0, ly.N_RECORD)), out)
    return {k: v[0] for k, v in terminal_table(setup, out, spec).items()}, out[ly.O_Y0:ly.O_Y0 + ly.N_STATE]


def test_the_range_trigger_fires_at_the_closed_form_instant_of_a_straight_line_flight():
    """lon(t) = V t / r; along = r0 (lon - 12.2 deg); -along reaches 50 km at t* = r (12.2 deg - 50 km / r0) / V,
    inside the speed window [100, 4000] m/s (V = 3488 m/s)."""
    range_to_go_m = 50e3
    deploy = DeployBox(trigger="range", range_to_go_km=range_to_go_m / 1e3, speed_min_ms=100.0, speed_max_ms=4000.0)
    t, y = _fly_open_loop(_vacuum_orbit(deploy))
    t_star = R * (TARGET_LON - range_to_go_m / (R0_KM * 1e3)) / V_CIRCULAR
    assert t["status"] == "ok" and t["deploy_cause"] == "range"
    assert t["t_final_s"] == pytest.approx(t_star, abs=1e-6)  # located inside the step, not at its end (0.1 s)
    assert t["along_track_miss_km"] == pytest.approx(-50.0, abs=1e-6)
    assert y[ly.Y_R] == pytest.approx(R, rel=1e-10) and y[ly.Y_V] == pytest.approx(V_CIRCULAR, rel=1e-10)


def test_above_the_window_top_the_range_trigger_does_not_fire():
    """The window's top below V: the vacuum orbit flies past the target (range reached) to the time limit."""
    past = DeployBox(trigger="range", range_to_go_km=50.0, speed_min_ms=100.0, speed_max_ms=3000.0)
    t, _ = _fly_open_loop(_vacuum_orbit(past, time_limit_s=400.0))
    assert t["status"] == "time_limit" and t["along_track_miss_km"] > 0.0


@pytest.mark.parametrize("range_to_go_km, cause, speed", [(-100.0, "window_low", 450.0), (500.0, "window_high", 550.0)])
def test_the_window_edges_end_an_entry_where_the_range_does_not(range_to_go_km, cause, speed):
    """The paper's entry at 50 deg: aiming 100 km past the target it is never reached, and the window's low edge
    deploys at 450 m/s; 500 km to go is passed above the window, and it deploys at the top, 550 m/s."""
    deploy = DeployBox(trigger="range", range_to_go_km=range_to_go_km, speed_min_ms=450.0, speed_max_ms=550.0)
    setup = Setup(targets=Targets(deploy=deploy))
    t, _ = _fly_open_loop(setup, bank_deg=50.0)
    assert t["status"] == "ok" and t["deploy_cause"] == cause
    assert t["v_final_kms"] * 1e3 == pytest.approx(speed, abs=1e-6)


def test_with_no_knowledge_error_and_perfect_sensors_the_navigated_state_is_the_true_one():
    """A dispersed vehicle on a rotating planet, off the equator, turning (bank 50 deg): the navigated block equals
    the true state to round-off, and the flight equals the one flown without navigation."""
    base = Setup()
    setup = replace(base, planet=replace(base.planet, rotation_rad_s=7.088e-5),
                    entry=replace(base.entry, latitude_deg=-20.0, longitude_deg=30.0, heading_deg=60.0))
    on = replace(setup, navigation=Navigation(enabled=True))
    t_on, y_on = _fly_open_loop(on, bank_deg=50.0)
    t_off, y_off = _fly_open_loop(setup, bank_deg=50.0)
    nav = y_on[ly.Y_NAV0:ly.Y_NAV0 + ly.N_PLANT]
    np.testing.assert_allclose(nav, y_on[:ly.N_PLANT], rtol=1e-12, atol=1e-12)
    assert t_on["status"] == t_off["status"] == "ok"
    assert t_on["t_final_s"] == pytest.approx(t_off["t_final_s"], abs=1e-9)
    np.testing.assert_allclose(y_on[:ly.N_PLANT], y_off[:ly.N_PLANT], rtol=1e-12)
    assert abs(t_on["nav_position_error_km"]) < 1e-9 and abs(t_on["nav_speed_error_ms"]) < 1e-9


def test_with_no_knowledge_error_a_closed_loop_law_flies_its_flight_without_navigation(reference):
    """hgogl reads r, V, gamma and s from the navigated block: with navigation exact, the same flight."""
    on = fly_entry(Setup(navigation=Navigation(enabled=True)), "hgogl", reference=reference).terminal
    off = fly_entry(Setup(), "hgogl", reference=reference).terminal
    for key in ("t_final_s", "downrange_km", "h_final_km", "crossrange_km"):
        assert on[key] == pytest.approx(off[key], abs=1e-8), key


@pytest.mark.parametrize("axis", ["drag", "lift"])
def test_a_pure_accelerometer_bias_drifts_as_half_b_t_squared(axis):
    """b = 0.01 m/s^2 for 20 s on the vacuum orbit: drag axis, speed -b t (0.2 m/s) and downrange -b t^2 / 2
    (2 m, times r0 / r: s is the ground track's length); lift axis at zero bank (up), altitude +b t^2 / 2; both to 1e-3 (gravity's feedback: 1.4e-4)."""
    b = 0.01
    setup = _vacuum_orbit(time_limit_s=20.0, navigation=Navigation(enabled=True))
    slot = "P_ACC_BIAS_D" if axis == "drag" else "P_ACC_BIAS_L"
    t, y = _fly_open_loop(setup, **{slot: b})
    nav = ly.Y_NAV0
    t_end = t["t_final_s"]  # the step end past the limit
    assert t["status"] == "time_limit" and 20.0 <= t_end <= 20.0 + setup.numerics.step_s + 1e-9
    drift = 0.5 * b * t_end**2
    if axis == "drag":
        assert y[nav + ly.Y_V] - y[ly.Y_V] == pytest.approx(-b * t_end, rel=1e-3)
        assert y[nav + ly.Y_S] - y[ly.Y_S] == pytest.approx(-drift * R0_KM * 1e3 / R, rel=1e-3)  # s: on the ground
        # and the slower navigated orbit falls: d2(dr)/dt2 = 2 V dV / r, dr = -V b t^3 / (3 r) (2.7 cm)
        assert y[nav + ly.Y_R] - y[ly.Y_R] == pytest.approx(-V_CIRCULAR * b * t_end**3 / (3 * R), rel=1e-3)
    else:
        assert y[nav + ly.Y_R] - y[ly.Y_R] == pytest.approx(drift, rel=1e-3)
        # and the climbing navigated orbit is slowed by gravity (dV = -g b t^2 / (2 V)) and flies higher (a shorter
        # ground track, -V dr / r): ds = -(r0 / r) (g / V + V / r) b t^3 / 6 = -V r0 b t^3 / (3 r^2) (2.6 cm)
        assert y[nav + ly.Y_S] - y[ly.Y_S] == pytest.approx(-V_CIRCULAR * R0_KM * 1e3 * b * t_end**3 / (3 * R**2),
                                                            rel=1e-3)
    assert np.all(np.abs(y[:ly.N_PLANT] - initial_state(setup)[:ly.N_PLANT])[[ly.Y_R, ly.Y_V, ly.Y_GAMMA]]
                  < [1e-6, 1e-9, 1e-12])  # the truth feels nothing: a vacuum orbit


def test_an_along_heading_knowledge_error_stays_on_the_orbit():
    """dx = 1 km ahead on the vacuum orbit: the navigated orbit is the true one turned by dx / r, so after 200 s the
    navigated position is still dx ahead (r0 dx / r in the target frame), the speed error 0."""
    dx = 1000.0
    setup = _vacuum_orbit(time_limit_s=200.0, navigation=Navigation(enabled=True))
    t, y = _fly_open_loop(setup, P_NAV_DX0=dx)
    assert t["nav_along_track_error_km"] == pytest.approx(R0_KM * 1e3 * dx / R / 1e3, rel=1e-9)
    assert abs(t["nav_speed_error_ms"]) < 1e-9 and abs(t["nav_crossrange_error_km"]) < 1e-9
    assert y[ly.Y_NAV0 + ly.Y_S] - y[ly.Y_S] == pytest.approx(dx, rel=1e-9)  # the believed downrange: dx more
