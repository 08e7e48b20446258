"""The per-draw bounds (entryguide.bounds) against flown trajectories and their definitions."""
import math

import numpy as np
import pytest

from entryguide.bounds import altitude_floor_km, downrange_bound_km, fly_bounds, join_bounds
from entryguide.core import layout as ly
from entryguide.core.loop import fly
from entryguide.laws import get as get_law
from entryguide.model import Factors, Setup, initial_state, parameter_vector
from entryguide.simulate import NO_TABLE, campaign_setup, factor_matrix, fly_entry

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


def test_no_bank_history_flies_farther_than_lift_up_on_the_worst_draw(reference):
    """On the draw with the largest shortfall: constant banks, linear-in-speed bank profiles (from 180 deg
    down to lift up too) and both laws all end short of the full-lift-up flight, which sets the bound."""
    setup = campaign_setup(Setup(), 0.425)
    cols = fly_bounds(setup, reference, factor_matrix([WORST]))
    lift_up = cols["downrange_lift_up_km"][0]
    assert cols["lift_up_status"][0] == "ok"
    assert cols["downrange_bound_km"][0] == pytest.approx(lift_up - 723.32, abs=1e-12) and lift_up < 680.0
    reached = [fly_entry(setup, "open-loop", WORST, bank_deg=b).terminal["downrange_km"] for b in (5, 20, 45, 90)]
    linear = get_law("linear-bank")
    for hi, lo in ((0, 30), (20, 0), (60, 0), (90, 0), (180, 0), (40, 90)):
        profile = linear.parameters(v_high_ms=6750.0, v_low_ms=503.0, bank_at_v_high_deg=hi, bank_at_v_low_deg=lo)
        prm = parameter_vector(setup, "linear-bank", WORST, profile)
        out = np.zeros(ly.N_OUT)
        fly(initial_state(setup), prm, linear.index, np.zeros((2, ly.N_REF)), NO_TABLE, 0.2, 0,
            np.zeros((0, ly.N_RECORD)), out)
        reached.append(out[ly.O_Y0 + ly.Y_S] / 1e3)
    for law in ("nussbaum", "hgogl"):
        reached.append(fly_entry(setup, law, WORST, reference=reference).terminal["downrange_km"])
    assert max(reached) < lift_up


def test_bounds_flights_are_the_constant_bank_flights(reference):
    """fly_bounds flies exactly fly_entry's bank 0 and 180 deg, status kept (lift down may hit the ground)."""
    setup = campaign_setup(Setup(), 0.425)
    factors = [Factors(1.05, 0.8, 0.7, 1.3), WORST]
    cols = fly_bounds(setup, reference, factor_matrix(factors))
    for j, f in enumerate(factors):
        up = fly_entry(setup, "open-loop", f, bank_deg=0.0).terminal
        down = fly_entry(setup, "open-loop", f, bank_deg=180.0).terminal
        assert cols["downrange_lift_up_km"][j] == up["downrange_km"] and cols["lift_up_status"][j] == up["status"]
        assert cols["downrange_lift_down_km"][j] == down["downrange_km"]
        assert cols["lift_down_status"][j] == down["status"]
    assert list(cols["lift_down_status"]) == ["ground_impact", "ok"]


def test_join_bounds_pairs_every_law_with_its_draw():
    import pyarrow as pa
    import pytest

    from entryguide.bounds import BOUND_COLUMNS

    part = pa.table({"law": ["a", "a"], "run": [4, 5], "downrange_error_km": [-5.0, 3.0],
                     "altitude_error_km": [0.5, -1.0]})
    bounds = {"law": ["_bounds"] * 2, "run": [4, 5], **{k: [np.nan, np.nan] for k in BOUND_COLUMNS}}
    bounds.update(altitude_floor_km=[0.4, -1.5], downrange_bound_km=[-6.0, 0.0])
    joined = join_bounds(part, pa.table(bounds))
    assert joined.column_names == ["law", "run", "downrange_error_km", "altitude_error_km", *BOUND_COLUMNS,
                                   "downrange_excess_km", "altitude_residual_km"]
    np.testing.assert_allclose(joined.column("downrange_excess_km").to_numpy(), [-1.0, 3.0])  # |e| - |bound|
    np.testing.assert_allclose(joined.column("altitude_residual_km").to_numpy(), [0.1, 0.5])  # e - floor
    with pytest.raises(ValueError, match="does not hold the runs"):
        join_bounds(part, pa.table({**bounds, "run": [5, 4]}))
