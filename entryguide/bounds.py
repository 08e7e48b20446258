"""What bounds the miss of one draw, whatever the law: the altitude floor and the downrange bound.

Both are properties of the dispersed vehicle alone, computed once per draw and shared by every
law of a campaign (``parts/_bounds/`` in the campaign folder, joined into ``runs.parquet``).

**Altitude floor** (``altitude_floor_km``).  A vehicle that tracks the reference drag exactly
reaches V_f with the reference's drag D*_f.  The sensed drag of the dispersed plant is
D = k rho0 exp(-h/hs) v^2 / (2 B) with k = k_rho k_CD / k_m (Eq. 6-7, the density, C_D and mass
factors), so equal D and v imply k exp(-h/hs) = exp(-h*/hs), i.e.

    h_f = h*_f + hs ln(k_rho k_CD / k_m):  altitude_floor_km = (h*_f - h_target) + hs ln(k_rho k_CD / k_m),

whatever bank history achieved the tracking.  It neglects that an exact tracker in time
(D(t) = D*(t) after the feedback switches on) arrives at V_f slightly earlier or later than the
reference (its speed differs by what the open-loop phase before activation left, and by the
change of g with altitude), where D* has moved on: measured with the exact tracker of
:func:`entryguide.crosscheck.fly_drag_tracker`, that is at most 1.3 % of the shift on the Table 2
corners (73 m of 5.9 km), far below the spread it is used to explain.  Exactly, for any flight
that ends at V_f with drag D_f: altitude error = floor - hs ln(D_f / D*_f).  It bounds drag
tracking laws (a law that does not track D* may end elsewhere).

**Downrange bound** (``downrange_bound_km``).  The same dispersed vehicle flown open loop at
constant bank 0 deg (full lift up) and 180 deg (full lift down) from the entry interface, to V_f
or the end of flight (``downrange_lift_up_km``, ``downrange_lift_down_km`` with their status).
If the target lies between the two, the bound is 0; if lift up falls short it is the shortfall
(negative), if lift down overshoots the overshoot (positive).  It assumes that full lift up and
full lift down are the range extremes at V_f, as they are for this low-L/D vehicle (the test
flies other bank histories on the draw with the largest shortfall and none goes farther).

``downrange_excess_km = |downrange_error_km| - |downrange_bound_km|`` is the part of a law's miss
that a better bank history could have removed; ``altitude_residual_km = altitude_error_km -
altitude_floor_km`` the part of the altitude error that better drag tracking could have removed.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from entryguide.laws import constant_bank_law
from entryguide.model import Setup
from entryguide.reference import Reference

BOUNDS_PART = "_bounds"  #: name of the per-draw bounds' parts folder (not a law)
LIFT_UP_DEG, LIFT_DOWN_DEG = 0.0, 180.0
BOUND_COLUMNS = ("altitude_floor_km", "downrange_lift_up_km", "lift_up_status", "downrange_lift_down_km",
                 "lift_down_status", "downrange_bound_km")
DERIVED_COLUMNS = ("downrange_excess_km", "altitude_residual_km")


def altitude_floor_km(setup: Setup, reference: Reference, factors) -> np.ndarray:
    """The altitude error of an exact drag tracker at V_f, km.

    ``factors``: (n, 4) factors (mass, density, CL, CD), or a campaign's run inputs with
    every dispersion.  Beyond Table 2's constant factors the same equality of the sensed
    drag with D*_f is solved: with a scale-height factor f_hs, a density-ratio profile q(h)
    and an accelerometer error (sensed D = (1 + s) D + b),
    k q(h) exp(-h / (f_hs hs)) = c exp(-h*_f / hs) with c = (D*_f - b) / ((1 + s) D*_f),
    which is h = f_hs (h*_f + hs ln(k / c)) without a profile and is refined by Newton's
    method (on the profile's C1 interpolant) with one.
    """
    from entryguide.dispersions import RunInputs, run_parameters

    hs_km = setup.planet.scale_height_m / 1e3
    if not isinstance(factors, (RunInputs, pd.DataFrame)):
        f = np.atleast_2d(factors)
        return reference.altitude_error_km + hs_km * np.log(f[:, 1] * f[:, 3] / f[:, 0])
    from entryguide.core import layout as ly
    from entryguide.core.atmosphere import profile_ratio
    from entryguide.model import parameter_vector

    batch = run_parameters(parameter_vector(setup, constant_bank_law().name), factors)
    k = batch[:, ly.P_DENSITY_FACTOR] * batch[:, ly.P_CD_FACTOR] / batch[:, ly.P_MASS_FACTOR]
    f_hs = batch[:, ly.P_HS_FACTOR]
    d_ref = _reference_final_drag(reference)
    c = (d_ref - batch[:, ly.P_ACC_BIAS_D]) / ((1.0 + batch[:, ly.P_ACC_SCALE_D]) * d_ref)
    h_ref_km = setup.targets.altitude_final_km + reference.altitude_error_km
    # h = f_hs (h*_f + hs ln(k/c)), written as an error so that Table 2's case is the closed form above
    floor = reference.altitude_error_km + f_hs * hs_km * np.log(k / c) + (f_hs - 1.0) * h_ref_km
    h_km = setup.targets.altitude_final_km + floor
    for j in np.flatnonzero(batch[:, ly.P_ATM_N] >= 2):  # Newton on g(h) = ln(k q(h) / c) - h/(f hs) + h*/hs
        prm = batch[j]
        h = h_km[j] * 1e3
        for _ in range(30):
            q, dq = profile_ratio(h, prm)
            g = math.log(k[j] * q / c[j]) - h / (f_hs[j] * hs_km * 1e3) + h_ref_km / hs_km
            step = g / (dq / q - 1.0 / (f_hs[j] * hs_km * 1e3))
            h -= step
            if abs(step) < 1e-6:
                break
        floor[j] = h / 1e3 - setup.targets.altitude_final_km
    return floor


def _reference_final_drag(reference: Reference) -> float:
    """D*_f: the reference's drag at V_f (its table at the nominal arrival time), m/s^2."""
    from entryguide.core import layout as ly
    from entryguide.core.reference import reference_at

    return reference_at(reference.t_final_s, reference.table, reference.dt_s)[ly.REF_DRAG]


def downrange_bound_km(lift_up_km: np.ndarray, lift_down_km: np.ndarray, target_km: float) -> np.ndarray:
    """Signed downrange error left for the best bank history: shortfall (< 0), overshoot (> 0) or 0, km."""
    up, down = np.asarray(lift_up_km, float), np.asarray(lift_down_km, float)
    return np.where(up < target_km, up - target_km, np.where(down > target_km, down - target_km, 0.0))


def fly_bounds(setup: Setup, reference: Reference, factors: np.ndarray) -> dict[str, np.ndarray]:
    """Fly every row of ``factors`` at bank 0 and 180 deg; the bound columns of those draws."""
    from entryguide.simulate import fly_many, terminal_table

    flown = {}
    for name, bank in (("lift_up", LIFT_UP_DEG), ("lift_down", LIFT_DOWN_DEG)):
        out, _, _ = fly_many(setup, constant_bank_law().name, factors, reference, bank_deg=bank)
        flown[name] = terminal_table(setup, out)
    up, down = flown["lift_up"], flown["lift_down"]
    return {
        "altitude_floor_km": altitude_floor_km(setup, reference, factors),
        "downrange_lift_up_km": up["downrange_km"],
        "lift_up_status": up["status"],
        "downrange_lift_down_km": down["downrange_km"],
        "lift_down_status": down["status"],
        "downrange_bound_km": downrange_bound_km(up["downrange_km"], down["downrange_km"], setup.targets.downrange_km),
    }


def bounds_frame(draws: pd.DataFrame, columns: dict[str, np.ndarray]) -> pd.DataFrame:
    """A bounds part: run, the pseudo-law ``BOUNDS_PART`` (for the part checks) and the bound columns."""
    df = pd.DataFrame({"law": BOUNDS_PART, "run": draws["run"].to_numpy()})
    for key in BOUND_COLUMNS:
        df[key] = columns[key]
    return df


def join_bounds(part, bounds):
    """A law's part (arrow table) with the bounds of its draws, the excess over the bound and the
    residual over the floor.  ``bounds``: the bounds part of the same chunk (the same runs, in order)."""
    import pyarrow.compute as pc

    if not np.array_equal(part.column("run").to_numpy(), bounds.column("run").to_numpy()):
        raise ValueError("the bounds part does not hold the runs of the law's part")
    for key in BOUND_COLUMNS:
        part = part.append_column(key, bounds.column(key))
    excess = pc.subtract(pc.abs(part.column("downrange_error_km")), pc.abs(part.column("downrange_bound_km")))
    residual = pc.subtract(part.column("altitude_error_km"), part.column("altitude_floor_km"))
    return part.append_column("downrange_excess_km", excess).append_column("altitude_residual_km", residual)


def has_bounds(runs: pd.DataFrame) -> bool:
    """Whether a runs table carries the bounds (campaigns flown before they existed do not)."""
    return all(c in runs.columns for c in BOUND_COLUMNS + DERIVED_COLUMNS)
