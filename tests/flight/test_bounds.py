"""The per-draw bounds (entryguide.flight.bounds) against flown trajectories and their definitions."""
import math

import numpy as np
import pytest

from entryguide.config.model import Factors, Setup
from entryguide.core import layout as ly
from entryguide.core.loop import fly
from entryguide.flight.bounds import altitude_floor_km, downrange_bound_km, fly_bounds, join_bounds
from entryguide.flight.reference import DESIGNER
from entryguide.flight.simulate import NO_TABLE, campaign_setup, factor_matrix, fly_entry
from entryguide.flight.vectors import initial_state, parameter_vector

HS_KM = 9.3545
# the draw of the default 1000-run campaign with the largest shortfall (run 819): 47.5 km short lift up
WORST = Factors(0.9544805508988824, 1.1833358747528047, 0.7293744740677303, 1.2742786092728338)
CORNERS = [Factors(1.05, 0.8, 0.7, 1.3), Factors(0.95, 1.2, 1.3, 0.7), Factors(0.95, 1.2, 0.7, 1.3),
           Factors(1.05, 0.8, 1.3, 0.7), Factors(1.0, 1.0, 1.0, 1.3)]


def test_downrange_bound_is_the_signed_unreachable_part():
    target = 723.32
    up = np.array([800.0, 700.0, 1000.0, 723.32])
    down = np.array([600.0, 550.0, 730.0, 600.0])
    np.testing.assert_array_equal(downrange_bound_km(up, down, target), [0.0, 700.0 - target, 730.0 - target, 0.0])


def test_altitude_floor_is_the_exponential_atmosphere_shift(reference):
    f = factor_matrix([Factors(), Factors(1.05, 0.8, 0.7, 1.3), Factors(0.95, 1.2, 1.0, 1.1)])
    expected = reference.altitude_error_km + HS_KM * np.log([1.0, 0.8 * 1.3 / 1.05, 1.2 * 1.1 / 0.95])
    np.testing.assert_allclose(altitude_floor_km(Setup(), reference, f), expected, rtol=0, atol=1e-14)


def _final_drag(setup, law, factors, reference, bank_deg=None):
    flight = fly_entry(setup, law, factors, bank_deg=bank_deg, reference=reference, record_step_s=setup.numerics.step_s)
    assert flight.status == "ok"
    return flight.terminal, flight.trajectory["drag_ms2"].iloc[-1]  # the last row is the located V_f


@pytest.mark.parametrize("law", ["nussbaum", "hgogl"])
@pytest.mark.parametrize("factors", [Factors(1.05, 0.8, 0.7, 1.3), Factors(0.97, 1.15, 1.2, 0.8), WORST])
def test_floor_accounts_for_flown_altitudes_through_the_final_drag(law, factors, reference):
    """For any flight ending at V_f: altitude error = floor - hs ln(D_f / D*_f), with the flown final drag
    D_f and the reference's drag at V_f D*_f (both from the kernel's flights): equal drag, equal altitude
    shift.  A floor with another combination of the factors (e.g. k_m upside down: 0.9 km on these
    draws) fails by far more than the 1e-9 km allowed."""
    setup = campaign_setup(Setup(), 0.425)
    _, d_ref_final = _final_drag(setup, "open-loop", Factors(), reference)
    terminal, d_final = _final_drag(setup, law, factors, reference)
    floor = altitude_floor_km(setup, reference, factor_matrix([factors]))[0]
    assert terminal["altitude_error_km"] == pytest.approx(floor - HS_KM * math.log(d_final / d_ref_final), abs=1e-9)


@pytest.mark.parametrize("factors", CORNERS)
def test_floor_is_where_an_exact_drag_tracker_ends(factors, reference):
    """The exact drag tracker of entryguide.crosscheck (true drag rate, unlimited bank, independent code)
    ends at V_f within 1.5 % of the altitude shift of the floor (measured at most 1.24 %, 73 m of
    5.9 km: its arrival time differs from the reference's by up to 1.9 s)."""
    from entryguide.studies.yan2019.crosscheck import fly_drag_tracker

    setup = Setup()
    tracked = fly_drag_tracker(setup, factors, reference)
    floor = altitude_floor_km(setup, reference, factor_matrix([factors]))[0]
    shift = HS_KM * math.log(factors.density * factors.cd / factors.mass)
    assert tracked["status"] == "ok"
    assert abs(tracked["altitude_error_km"] - floor) < 0.015 * abs(shift) + 1e-3


def test_no_smooth_bank_history_flies_farther_than_lift_up_on_the_worst_draw(reference):
    """On the draw with the largest shortfall: constant banks, linear-in-speed bank profiles (from 180 deg
    down to lift up too) and both laws all end short of the full-lift-up flight.  (Full lift up is not the
    exact maximum: one late switch to lift down goes a few metres farther; the next test.)"""
    setup = campaign_setup(Setup(), 0.425)
    cols = fly_bounds(setup, reference, factor_matrix([WORST]))
    lift_up = cols["downrange_lift_up_km"][0]
    assert cols["lift_up_status"][0] == "ok"
    assert cols["downrange_bound_km"][0] == pytest.approx(lift_up - 723.32, abs=1e-12) and lift_up < 680.0
    reached = [fly_entry(setup, "open-loop", WORST, bank_deg=b).terminal["downrange_km"] for b in (5, 20, 45, 90)]
    linear = DESIGNER
    for hi, lo in ((0, 30), (20, 0), (60, 0), (90, 0), (180, 0), (40, 90)):
        profile = linear.parameters(v_high_ms=6750.0, v_low_ms=503.0, bank_at_v_high_deg=hi, bank_at_v_low_deg=lo)
        prm = parameter_vector(setup, DESIGNER, WORST, profile)
        out = np.zeros(ly.N_OUT)
        fly(initial_state(setup), prm, linear.kernels, np.zeros((2, ly.N_REF)), NO_TABLE, 0.2, 0,
            np.zeros((0, ly.N_RECORD)), out)
        reached.append(out[ly.O_Y0 + ly.Y_S] / 1e3)
    for law in ("nussbaum", "hgogl"):
        reached.append(fly_entry(setup, law, WORST, reference=reference).terminal["downrange_km"])
    assert max(reached) < lift_up


def test_bounds_flights_are_the_constant_bank_flights(reference):
    """fly_bounds flies fly_entry's bank 0 and 180 deg (the plant alone, step-controlled: within a millimetre of
    the closed loop's 0.2 s RK4), status kept (lift down may hit the ground)."""
    setup = campaign_setup(Setup(), 0.425)
    factors = [Factors(1.05, 0.8, 0.7, 1.3), WORST]
    cols = fly_bounds(setup, reference, factor_matrix(factors))
    for j, f in enumerate(factors):
        up = fly_entry(setup, "open-loop", f, bank_deg=0.0).terminal
        down = fly_entry(setup, "open-loop", f, bank_deg=180.0).terminal
        assert abs(cols["downrange_lift_up_km"][j] - up["downrange_km"]) < 1e-6  # km
        assert abs(cols["downrange_lift_down_km"][j] - down["downrange_km"]) < 1e-6
        assert cols["lift_up_status"][j] == up["status"] and cols["lift_down_status"][j] == down["status"]
    assert list(cols["lift_down_status"]) == ["ground_impact", "ok"]


def test_join_bounds_pairs_every_law_with_its_draw():
    import pyarrow as pa
    import pytest

    from entryguide.flight.bounds import BOUND_COLUMNS

    part = pa.table({"law": ["a", "a"], "run": [4, 5], "downrange_error_km": [-5.0, 3.0],
                     "altitude_error_km": [0.5, -1.0]})
    bounds = {"run": [4, 5], **{k: [np.nan, np.nan] for k in BOUND_COLUMNS}}
    bounds.update(altitude_floor_km=[0.4, -1.5], downrange_bound_km=[-6.0, 0.0], downrange_loop_reach_km=[-4.5, 2.0])
    joined = join_bounds(part, pa.table(bounds))
    assert joined.column_names == ["law", "run", "downrange_error_km", "altitude_error_km", *BOUND_COLUMNS,
                                   "downrange_excess_km", "altitude_residual_km", "downrange_beyond_loop_reach_km"]
    np.testing.assert_allclose(joined.column("downrange_excess_km").to_numpy(), [-1.0, 3.0])  # |e| - |bound|
    np.testing.assert_allclose(joined.column("downrange_beyond_loop_reach_km").to_numpy(), [0.5, 1.0])  # |e| - |loop|
    np.testing.assert_allclose(joined.column("altitude_residual_km").to_numpy(), [0.1, 0.5])  # e - floor
    with pytest.raises(ValueError, match="does not hold the runs"):
        join_bounds(part, pa.table({**bounds, "run": [5, 4]}))


def test_one_switch_to_lift_down_goes_at_most_the_stated_margin_beyond_lift_up(reference):
    """The bang-bang search of scripts/bound_bang_bang.py on the worst draw: bank 0 deg, then 180 deg below
    v_s, searched over v_s.  The best switch goes farther than full lift up (so lift up is not the exact
    maximum), by no more than BANG_BANG_GAIN_M, the margin the bounds' docstring states; a switch at
    high speed (3000 m/s) loses tens of km (the search finds a real optimum, not a numerical artefact)."""
    import importlib.util
    from pathlib import Path

    from entryguide.flight.bounds import BANG_BANG_GAIN_M, physical_setup

    path = Path(__file__).resolve().parents[2] / "scripts" / "bound_bang_bang.py"
    spec = importlib.util.spec_from_file_location("bound_bang_bang", path)
    bb = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bb)
    setup = physical_setup(campaign_setup(Setup(), 0.425))
    row = parameter_vector(setup, DESIGNER, WORST)
    lift_up = fly_bounds(setup, reference, factor_matrix([WORST]))["downrange_lift_up_km"][0]
    below_vf = bb.bang_bang_downrange_km(setup, row, np.array([400.0]), 1.0)[0]  # never switches: lift up
    assert below_vf == pytest.approx(lift_up, abs=1e-6)  # km: the bound is flown step-controlled, this by RK4
    v_s, best_km = bb.best_switch(setup, row, np.arange(523.0, 3000.0, 20.0), 1.0)
    gain_m = (best_km - lift_up) * 1e3
    assert 1.0 < gain_m <= BANG_BANG_GAIN_M and 540.0 < v_s < 600.0  # measured 8.5 m at 562 m/s
    assert bb.bang_bang_downrange_km(setup, row, np.array([3000.0]), 1.0)[0] < lift_up - 10.0


def test_in_the_paper_loop_the_physical_bound_and_the_loop_reach_are_the_same_flights(reference):
    """The paper's loop is the ideal one: flying the lift extremes in it and in physical_setup gives the
    same columns bit for bit, and fly_bounds' two bounds are identical."""
    from entryguide.flight.bounds import fly_lift_extremes, physical_setup

    setup = campaign_setup(Setup(), 0.425)
    f = factor_matrix([Factors(1.05, 0.8, 0.7, 1.3), WORST, Factors(0.95, 1.2, 1.3, 0.7)])
    a, b = fly_lift_extremes(setup, reference, f), fly_lift_extremes(physical_setup(setup), reference, f)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    cols = fly_bounds(setup, reference, f)
    np.testing.assert_array_equal(cols["downrange_bound_km"], cols["downrange_loop_reach_km"])
    np.testing.assert_array_equal(cols["downrange_lift_up_km"], cols["downrange_loop_lift_up_km"])


def test_in_the_flight_loop_the_physical_bound_ignores_the_loop(reference):
    """configs/flight.toml changes only the loop: its physical bound equals the paper loop's bit for bit,
    while its loop reach flies the 15 deg minimum bank (shorter lift up, within 2 % of an ideal-loop
    flight at constant 15 deg, which it is but for the actuator at reversals)."""
    from pathlib import Path

    from entryguide.config.parse import load_config

    flight = campaign_setup(load_config(Path(__file__).resolve().parents[2] / "configs" / "flight.toml").setup, 0.425)
    paper = campaign_setup(Setup(), 0.425)
    f = factor_matrix([WORST, Factors(1.05, 0.8, 0.7, 1.3)])
    a, b = fly_bounds(flight, reference, f), fly_bounds(paper, reference, f)
    for key in ("downrange_lift_up_km", "downrange_lift_down_km", "downrange_bound_km"):
        np.testing.assert_array_equal(a[key], b[key])
    assert np.all(a["downrange_loop_lift_up_km"] < a["downrange_lift_up_km"] - 1.0)
    at_15 = [fly_entry(paper, "open-loop", Factors(*row), bank_deg=15.0).terminal["downrange_km"] for row in f]
    np.testing.assert_allclose(a["downrange_loop_lift_up_km"], at_15, rtol=0.02)
