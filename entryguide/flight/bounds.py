"""What bounds the miss of one draw, whatever the law: the altitude floor and the downrange bound.

Both are properties of the dispersed vehicle alone, computed once per draw and shared by every
law of a campaign (``bounds/`` in the campaign folder, a step of its own, joined into ``runs.parquet``).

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

**Downrange bounds.**  The same dispersed vehicle flown open loop at constant bank 0 deg (full
lift up) and 180 deg (full lift down) from the entry interface, to V_f or the end of flight.  If
the target lies between the two, the bound is 0; if lift up falls short it is the shortfall
(negative), if lift down overshoots the overshoot (positive).  Two such bounds per draw:

* ``downrange_bound_km``, the **physical bound**: the two flights in the paper's ideal loop
  (continuous guidance, ideal actuator, no reversals, no minimum bank: bank exactly 0 and 180 deg;
  :func:`physical_setup`), with ``downrange_lift_up_km``, ``downrange_lift_down_km`` and their
  ``lift_up_status``, ``lift_down_status``.  What no bank history can remove.
* ``downrange_loop_reach_km``, the **loop's reach**: the same flights in the campaign's own loop
  (its guidance cycle, actuator, reversals and minimum-bank clamp: with ``configs/flight.toml``
  "full lift up" is the 15 deg the loop allows), with ``downrange_loop_lift_up_km``,
  ``downrange_loop_lift_down_km``, ``loop_lift_up_status``, ``loop_lift_down_status``.  Not a
  bound: the reversals these flights make, and the actuator's path, are theirs, and a law's own
  differ (fewer reversals lose less lift), so a law can reach farther (a negative
  ``downrange_beyond_loop_reach_km``).  It says what the loop's clamp, actuator and reversals cost
  at the lift extremes.  In the paper's loop the two are the same flights (and are flown once).

Full lift up is not exactly the range maximum: one switch from lift up to lift down at a speed
v_s (a bang-bang history, searched over v_s by ``python scripts/bound_bang_bang.py --runs 1000
--worst 1000``) goes farther on every one of the 54 draws of the default campaign (seed 20190425)
that are short at full lift up, by 7.4 to 11.6 m, always with v_s at 556-562 m/s: lift down in the
last seconds steepens the path, gravity along it slows the deceleration, and V_f comes later.
The physical bound is therefore the range maximum within ``BANG_BANG_GAIN_M`` (12 m), far below
the kilometre-scale misses it judges; ``tests/flight/test_bounds.py`` flies the search on the worst draw.

``downrange_excess_km = |downrange_error_km| - |downrange_bound_km|`` is the part of a law's miss
that a better bank history could have removed, ``downrange_beyond_loop_reach_km`` (against
``downrange_loop_reach_km``) the miss beyond what the lift extremes reach in this loop (not a bound); ``altitude_residual_km = altitude_error_km -
altitude_floor_km`` the part of the altitude error that better drag tracking could have removed.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pyarrow.compute as pc

from entryguide.config.model import Setup
from entryguide.core import layout as ly
from entryguide.core.atmosphere import profile_ratio
from entryguide.core.extremes import fly_constant_bank_batch
from entryguide.core.reference import reference_at
from entryguide.flight.dispersions import RunInputs
from entryguide.flight.reference import Reference
from entryguide.flight.simulate import fly_many, terminal_table
from entryguide.flight.vectors import initial_state, parameter_vector, run_parameters
from entryguide.io import columns_table
from entryguide.plugin.registry import constant_bank_law

LIFT_UP_DEG, LIFT_DOWN_DEG = 0.0, 180.0
BANG_BANG_GAIN_M = 12.0  #: m: full lift up is the range maximum within this (one late switch: at most 11.6 m)
#: the physical bound (the paper's ideal loop) and the loop's reach (the campaign's loop)
PHYSICAL_COLUMNS = ("downrange_lift_up_km", "lift_up_status", "downrange_lift_down_km", "lift_down_status",
                    "downrange_bound_km")
LOOP_COLUMNS = ("downrange_loop_lift_up_km", "loop_lift_up_status", "downrange_loop_lift_down_km",
                "loop_lift_down_status", "downrange_loop_reach_km")
BOUND_COLUMNS = ("altitude_floor_km", *PHYSICAL_COLUMNS, *LOOP_COLUMNS)
DERIVED_COLUMNS = ("downrange_excess_km", "altitude_residual_km", "downrange_beyond_loop_reach_km")
#: what a runs table needs for the bound statistics (campaigns flown before the loop's reach have these only)
BASIC_BOUND_COLUMNS = ("altitude_floor_km", *PHYSICAL_COLUMNS, "downrange_excess_km", "altitude_residual_km")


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
    hs_km = setup.planet.scale_height_m / 1e3
    if not isinstance(factors, (RunInputs, pd.DataFrame)):
        f = np.atleast_2d(factors)
        return reference.altitude_error_km + hs_km * np.log(f[:, 1] * f[:, 3] / f[:, 0])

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
    return reference_at(reference.t_final_s, reference.table, reference.dt_s)[ly.REF_DRAG]


def downrange_bound_km(lift_up_km: np.ndarray, lift_down_km: np.ndarray, target_km: float) -> np.ndarray:
    """Signed downrange error left for the best bank history: shortfall (< 0), overshoot (> 0) or 0, km."""
    up, down = np.asarray(lift_up_km, float), np.asarray(lift_down_km, float)
    return np.where(up < target_km, up - target_km, np.where(down > target_km, down - target_km, 0.0))


def physical_setup(setup: Setup) -> Setup:
    """The paper's ideal loop around ``setup``'s vehicle: continuous guidance, ideal actuator, no reversals
    (so no minimum bank).  The physical bound is flown in it."""
    return replace(setup, guidance=replace(setup.guidance, cycle_s=0.0),
                   actuator=replace(setup.actuator, model="ideal"),
                   lateral=replace(setup.lateral, reversals=False))


def fly_lift_extremes(setup: Setup, reference: Reference, factors) -> dict[str, np.ndarray]:
    """Every row of ``factors`` flown at constant bank 0 and 180 deg in ``setup``'s loop: downrange and status."""
    cols = {}
    for name, bank in (("lift_up", LIFT_UP_DEG), ("lift_down", LIFT_DOWN_DEG)):
        out, _, _ = fly_many(setup, constant_bank_law().name, factors, reference, bank_deg=bank)
        t = terminal_table(setup, out)
        cols[f"{name}_km"], cols[f"{name}_status"] = t["downrange_km"], t["status"]
    cols["bound_km"] = downrange_bound_km(cols["lift_up_km"], cols["lift_down_km"], setup.targets.downrange_km)
    return cols


def fly_physical_extremes(setup: Setup, factors) -> dict[str, np.ndarray]:
    """Every row of ``factors`` flown at constant bank 0 and 180 deg as the plant alone (no loop: the physical
    bound), by the step-controlled Dormand-Prince pair of :mod:`entryguide.core.extremes`: downrange and status."""
    batch = np.ascontiguousarray(run_parameters(parameter_vector(setup, constant_bank_law().name), factors))
    y0 = initial_state(setup)[:ly.N_PLANT].copy()
    cols = {}
    for name, bank in (("lift_up", LIFT_UP_DEG), ("lift_down", LIFT_DOWN_DEG)):
        out = np.zeros((batch.shape[0], 2 + ly.N_PLANT))
        fly_constant_bank_batch(y0, batch, math.cos(math.radians(bank)), out)
        cols[f"{name}_km"] = out[:, 2 + ly.Y_S] / 1e3
        cols[f"{name}_status"] = np.array([ly.STATUS_NAMES[int(s)] for s in out[:, 0]], dtype=object)
    cols["bound_km"] = downrange_bound_km(cols["lift_up_km"], cols["lift_down_km"], setup.targets.downrange_km)
    return cols


def fly_bounds(setup: Setup, reference: Reference, factors: np.ndarray) -> dict[str, np.ndarray]:
    """Fly every row of ``factors`` at bank 0 and 180 deg as the plant alone and in ``setup``'s loop; the bound
    columns.

    The physical bound's flights are the plant's alone (:func:`fly_physical_extremes`, step-controlled); when
    ``setup``'s loop is the ideal one (the paper's) they are also its loop's reach (flown once).  A flight-like
    loop's reach is flown through that loop (:func:`fly_lift_extremes`: its cycle, actuator, reversals, clamp).
    """
    ideal = physical_setup(setup)
    physical = fly_physical_extremes(ideal, factors)
    loop = physical if ideal == setup else fly_lift_extremes(setup, reference, factors)
    return {
        "altitude_floor_km": altitude_floor_km(setup, reference, factors),
        "downrange_lift_up_km": physical["lift_up_km"],
        "lift_up_status": physical["lift_up_status"],
        "downrange_lift_down_km": physical["lift_down_km"],
        "lift_down_status": physical["lift_down_status"],
        "downrange_bound_km": physical["bound_km"],
        "downrange_loop_lift_up_km": loop["lift_up_km"],
        "loop_lift_up_status": loop["lift_up_status"],
        "downrange_loop_lift_down_km": loop["lift_down_km"],
        "loop_lift_down_status": loop["lift_down_status"],
        "downrange_loop_reach_km": loop["bound_km"],
    }


def bounds_table(runs: np.ndarray, columns: dict[str, np.ndarray]):
    """A bounds part (arrow table): run and the bound columns."""
    return columns_table({"run": np.asarray(runs), **{key: columns[key] for key in BOUND_COLUMNS}})


def join_bounds(part, bounds):
    """A law's part (arrow table) with the bounds of its draws, the excess over the bound and the
    residual over the floor.  ``bounds``: the rows of the law's runs from a bounds part (the same runs, in order)."""
    if not np.array_equal(part.column("run").to_numpy(), bounds.column("run").to_numpy()):
        raise ValueError("the bounds part does not hold the runs of the law's part")
    for key in BOUND_COLUMNS:
        part = part.append_column(key, bounds.column(key))
    miss = pc.abs(part.column("downrange_error_km"))
    excess = pc.subtract(miss, pc.abs(part.column("downrange_bound_km")))
    loop_excess = pc.subtract(miss, pc.abs(part.column("downrange_loop_reach_km")))
    residual = pc.subtract(part.column("altitude_error_km"), part.column("altitude_floor_km"))
    return (part.append_column("downrange_excess_km", excess).append_column("altitude_residual_km", residual)
            .append_column("downrange_beyond_loop_reach_km", loop_excess))


def has_bounds(runs: pd.DataFrame) -> bool:
    """Whether a runs table carries the bounds (campaigns flown before they existed do not; those flown before
    the loop's reach carry the physical one only, which is enough)."""
    return all(c in runs.columns for c in BASIC_BOUND_COLUMNS)
