"""Python API for flying entries: builds the kernels' arrays, owns units and names.

``fly_entry`` flies one vehicle; ``fly_many`` flies a batch of factor sets in one
kernel call (what a campaign task does); ``terminal_table`` turns kernel result
vectors into named, unit-labelled columns for both.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from entryguide.config.model import Factors, Setup, cos_bank_max
from entryguide.core import layout as ly
from entryguide.core.loop_plain import loop_for
from entryguide.errors import ConfigError
from entryguide.flight import aside
from entryguide.flight.deploy import in_box, speed_of_sound_ms
from entryguide.flight.reference import Reference, build_reference
from entryguide.flight.target import distance_to_target_km, dot3, target_coordinates_km, unit_vector
from entryguide.flight.vectors import factor_columns, factors_of, initial_state, parameter_vector, run_parameters
from entryguide.plugin import registry as law_registry
from entryguide.plugin.registry import LawSpec, resolve

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd  # loaded where a table is made: a flight without a trajectory needs none

NO_TABLE = np.zeros((1, 1))  # the law table of a law that has none
STANDARD_GRAVITY = 9.80665  # m/s^2: decelerations in Earth g (CGPM 1901)


def law_parameters(setup: Setup, law: "str | LawSpec", bank_deg: float | None = None):
    """The parameters ``law`` flies with: the setup's; with ``bank_deg`` (deg), those that make a law declaring
    ``constant_bank`` fly that constant bank."""
    spec = resolve(law)
    if bank_deg is not None:
        if spec.law.constant_bank is None:
            raise ValueError(f"law {spec.name!r} cannot fly a constant bank")
        return spec.parameters(**spec.law.constant_bank(bank_deg))
    return spec.default_parameters(setup)


def check_bank(law: LawSpec, bank_deg) -> float | None:
    """``bank_deg`` (deg) as a float when the law flies a constant bank and it lies in [0, 180], None when not given;
    a ConfigError naming the option otherwise."""
    if bank_deg is None:
        return None
    flies_bank = law_registry.constant_bank_law().name
    if law.name != flies_bank:
        raise ConfigError("‹bank_deg›", f"only applies to ‹law› {flies_bank}")
    if isinstance(bank_deg, bool) or not isinstance(bank_deg, (int, float)) or not (
            math.isfinite(bank_deg) and 0.0 <= bank_deg <= 180.0):
        raise ConfigError("‹bank_deg›", f"must be in [0, 180] deg, got {bank_deg!r}")
    return float(bank_deg)


def law_table(setup: Setup, law: "LawSpec | str", reference: Reference | None) -> np.ndarray:
    """The law's own table (e.g. a velocity-indexed reference), or a (1, 1) placeholder.

    Built by the Python function the law's specification names in ``table_builder``
    ("package.module:function", called as ``function(setup)``; the reference it may use is
    ``build_reference(setup)``), cached per set-up.
    """
    law = resolve(law)
    if law.law.table_builder is None:
        return NO_TABLE
    return _law_table_cached(setup, law)


@lru_cache(maxsize=16)
def _law_table_cached(setup: Setup, law: LawSpec) -> np.ndarray:
    table = law_registry.call(law.law.table_builder, setup)
    return np.ascontiguousarray(table, dtype=float).reshape(np.shape(table)[0], -1)


def record_every(setup: Setup, record_step_s: float) -> int:
    """Steps between recorded rows for an output spacing (at least every step)."""
    return max(1, int(round(record_step_s / setup.numerics.step_s)))


def record_capacity(setup: Setup, every: int) -> int:
    """Rows a trajectory buffer needs to hold a flight up to the time limit (and a row at each recorded reversal)."""
    return int(setup.targets.time_limit_s / setup.numerics.step_s) // every + 4 + ly.MAX_REVERSALS


def terminal_table(setup: Setup, out: np.ndarray, law: "LawSpec | str | None" = None) -> dict[str, np.ndarray]:
    """Named terminal quantities (user units) from kernel result rows ``out`` (n, N_OUT): the true state where the
    flight ended (at the parachute trigger for a run that ends ok).

    Where it ended relative to the target (:mod:`entryguide.flight.target`): ``along_track_miss_km`` past the target
    along the entry-to-target great circle (negative: short), ``crossrange_km`` to its right, ``miss_distance_km``
    the great-circle distance; ``downrange_km`` is the flown track length s instead, ``downrange_error_km`` s minus
    the target's (``[targets] downrange_km``: the paper's score; bank reversals make the track some 70 m longer
    than the along-track distance).
    Loads over the flight (at the RK4 step ends): ``peak_decel_g`` (sqrt(D^2 + L^2) in Earth g,
    9.80665 m/s^2) and its time, ``peak_dynamic_pressure_kpa`` and ``peak_heat_rate_wcm2`` (Sutton-Graves
    stagnation-point convective heating, W/cm^2) with their times and altitudes, the heat load ``heat_load_jcm2``.
    At the end: ``mach_final`` (V over the speed of sound of the flown atmosphere's own temperature there,
    ``temperature_final_k``), ``dynamic_pressure_final_pa``, ``in_deploy_box`` (a run ending ok inside
    ``[targets.deploy]``) and ``deploy_cause`` (which term of the trigger fired).  With [navigation] on, the navigated minus the true state at the end: ``nav_*``.
    """
    out = np.atleast_2d(out)
    y = out[:, ly.O_Y0:ly.O_Y0 + ly.N_STATE]
    r0_km = setup.planet.radius_km
    h_km = y[:, ly.Y_R] / 1e3 - r0_km
    s_km = y[:, ly.Y_S] / 1e3
    lon, lat = y[:, ly.Y_LON], y[:, ly.Y_LAT]
    along_km, cross_km = target_coordinates_km(setup, lon, lat)
    status = out[:, ly.O_STATUS].astype(int)
    pl = setup.planet
    temperature = out[:, ly.O_TEMPERATURE_FINAL]
    mach = y[:, ly.Y_V] / speed_of_sound_ms(temperature, pl.gas_constant_jkgk, pl.specific_heat_ratio)
    q_final = out[:, ly.O_FINAL_DYN_PRESSURE]
    monitor = resolve(law).monitor if law is not None else None
    extra = {monitor: out[:, ly.O_MAX_ABS_MONITOR]} if monitor else {}
    if setup.navigation.enabled:
        extra.update(navigation_errors(setup, y))
    return {
        "status": np.array([ly.STATUS_NAMES[s] for s in status], dtype=object),
        "t_final_s": out[:, ly.O_T_FINAL],
        "h_final_km": h_km,
        "v_final_kms": y[:, ly.Y_V] / 1e3,
        "gamma_final_deg": np.degrees(y[:, ly.Y_GAMMA]),
        "downrange_km": s_km,
        "downrange_error_km": s_km - setup.targets.downrange_km,
        "altitude_error_km": h_km - setup.targets.altitude_final_km,
        "crossrange_km": cross_km,
        "along_track_miss_km": along_km,
        "miss_distance_km": distance_to_target_km(setup, lon, lat),
        "lon_deg": np.degrees(lon),
        "lat_deg": np.degrees(lat),
        "saturation_time_s": out[:, ly.O_SAT_TIME],
        "max_abs_drag_error_ms2": out[:, ly.O_MAX_ABS_DRAG_ERR],
        "t_activation_s": out[:, ly.O_T_ACTIVATION],
        "reversals": out[:, ly.O_REVERSALS].astype(np.int64),
        "max_abs_bank_rate_degs": np.degrees(out[:, ly.O_MAX_ABS_BANK_RATE]),
        "max_abs_bank_accel_degs2": np.degrees(out[:, ly.O_MAX_ABS_BANK_ACCEL]),
        "peak_decel_g": out[:, ly.O_PEAK_DECEL] / STANDARD_GRAVITY,
        "t_peak_decel_s": out[:, ly.O_T_PEAK_DECEL],
        "peak_dynamic_pressure_kpa": out[:, ly.O_PEAK_DYN_PRESSURE] / 1e3,
        "t_peak_dynamic_pressure_s": out[:, ly.O_T_PEAK_DYN_PRESSURE],
        "h_peak_dynamic_pressure_km": out[:, ly.O_H_PEAK_DYN_PRESSURE] / 1e3,
        "peak_heat_rate_wcm2": out[:, ly.O_PEAK_HEAT_RATE] / 1e4,
        "t_peak_heat_rate_s": out[:, ly.O_T_PEAK_HEAT_RATE],
        "h_peak_heat_rate_km": out[:, ly.O_H_PEAK_HEAT_RATE] / 1e3,
        "heat_load_jcm2": out[:, ly.O_HEAT_LOAD] / 1e4,
        "temperature_final_k": temperature,
        "mach_final": mach,
        "dynamic_pressure_final_pa": q_final,
        "in_deploy_box": in_box(setup.targets.deploy, mach, q_final, h_km, status == ly.STATUS_OK),
        "deploy_cause": deploy_causes(out[:, ly.O_DEPLOY_CAUSE], status),
        **extra,
    }


def deploy_causes(cause: np.ndarray, status: np.ndarray) -> np.ndarray:
    """What fired the parachute trigger of each run (a name of ``DEPLOY_CAUSES``); ``"none"`` for a run that did
    not end ok."""
    names = np.array(ly.DEPLOY_CAUSES + ("none",), dtype=object)
    known = np.clip(np.nan_to_num(cause, nan=0.0), 0, len(ly.DEPLOY_CAUSES) - 1).astype(np.int64)
    index = np.where(status == ly.STATUS_OK, known, len(ly.DEPLOY_CAUSES))
    return names[index]


def navigation_errors(setup: Setup, y: np.ndarray) -> dict[str, np.ndarray]:
    """The navigated minus the true state at the end (rows of final states ``y``): the position error's length
    (``nav_position_error_km``), its along-track, crossrange and altitude parts (km), and the speed error (m/s)."""
    nav = ly.Y_NAV0
    r0_km = setup.planet.radius_km
    true_along, true_cross = target_coordinates_km(setup, y[:, ly.Y_LON], y[:, ly.Y_LAT])
    nav_along, nav_cross = target_coordinates_km(setup, y[:, nav + ly.Y_LON], y[:, nav + ly.Y_LAT])
    p_true = unit_vector(y[:, ly.Y_LAT], y[:, ly.Y_LON]) * (y[:, ly.Y_R, None] / 1e3)
    p_nav = unit_vector(y[:, nav + ly.Y_LAT], y[:, nav + ly.Y_LON]) * (y[:, nav + ly.Y_R, None] / 1e3)
    d = p_nav - p_true
    return {"nav_position_error_km": np.sqrt(dot3(d, d)),
            "nav_along_track_error_km": nav_along - true_along,
            "nav_crossrange_error_km": nav_cross - true_cross,
            "nav_altitude_error_km": (y[:, nav + ly.Y_R] - y[:, ly.Y_R]) / 1e3,
            "nav_speed_error_ms": y[:, nav + ly.Y_V] - y[:, ly.Y_V],
            "nav_h_final_km": y[:, nav + ly.Y_R] / 1e3 - r0_km}


def trajectory_frame(setup: Setup, rows: np.ndarray, law: "LawSpec | str") -> pd.DataFrame:
    """Recorded kernel rows (m, N_RECORD) of ``law`` as a DataFrame with units in the column names.

    ``bank_deg`` is the flown bank (signed: + banks the lift to the right), ``bank_cmd_deg``
    the commanded one: the demand limited as the loop limits it (|cos| <= cos(min bank) with
    reversals, else 1) with the lateral sign; ``demand`` is the law's cos(sigma) before that
    limit.  The law's own states and diagnostics follow, named by its module.
    """
    import pandas as pd  # lazy: pandas (0.3 s), for a trajectory only: a single flight without --out does without

    st = lambda i: rows[:, 1 + i]  # noqa: E731
    aux = lambda i: rows[:, ly.R_AUX0 + i]  # noqa: E731
    cos_bank = np.clip(aux(ly.A_COS_BANK), -1.0, 1.0)
    sign = np.where(st(ly.Y_BANK_SIGN) < 0.0, -1.0, 1.0)
    limit = cos_bank_max(setup)  # the loop's clip of the demand (core/loop.py closed_loop_rhs)
    cos_cmd = np.clip(aux(ly.A_DEMAND), -limit, limit)
    spec = resolve(law)
    if setup.actuator.model == "ideal":
        bank = sign * np.degrees(np.arccos(cos_bank))
        rate = np.zeros(len(rows))
    else:
        bank = np.degrees(st(ly.Y_BANK))
        rate = np.degrees(aux(ly.A_BANK_RATE))
    law_columns = {name: st(ly.Y_LAW0 + i) for i, name in enumerate(spec.states)}
    law_columns.update({name: aux(ly.A_LAW0 + i) for i, name in enumerate(spec.diagnostics)})
    return pd.DataFrame(
        {
            "t_s": rows[:, ly.R_T],
            "h_km": st(ly.Y_R) / 1e3 - setup.planet.radius_km,
            "v_kms": st(ly.Y_V) / 1e3,
            "gamma_deg": np.degrees(st(ly.Y_GAMMA)),
            "lon_deg": np.degrees(st(ly.Y_LON)),
            "lat_deg": np.degrees(st(ly.Y_LAT)),
            "heading_deg": np.degrees(st(ly.Y_HEADING)),
            "downrange_km": st(ly.Y_S) / 1e3,
            "downrange_error_km": st(ly.Y_S) / 1e3 - setup.targets.downrange_km,
            "drag_ms2": aux(ly.A_DRAG),
            "drag_ref_ms2": aux(ly.A_DRAG_REF),
            "lift_ms2": aux(ly.A_LIFT),
            "drag_rate_ms3": aux(ly.A_DRAG_RATE),
            "drag_rate_hat_ms3": aux(ly.A_DRAG_RATE_HAT),
            "bank_deg": bank,
            "bank_cmd_deg": sign * np.degrees(np.arccos(cos_cmd)),
            "bank_rate_degs": rate,
            "bank_sign": sign.astype(np.int8),
            "lateral_angle_deg": np.degrees(aux(ly.A_LAT_ANGLE)),
            "lateral_deadband_deg": np.degrees(aux(ly.A_LAT_DEADBAND)),
            "demand": aux(ly.A_DEMAND),
            "saturated": aux(ly.A_SATURATED) > 0.5,
            "feedback_active": rows[:, ly.R_ACTIVE] > 0.5,
            **law_columns,
        }
    )


@dataclass(frozen=True)
class Flight:
    """One flown entry: terminal values (user units), the time history if recorded, and its set-up."""

    law: str
    factors: Factors
    terminal: dict
    trajectory: pd.DataFrame | None
    setup: Setup | None = None

    @property
    def status(self) -> str:
        return self.terminal["status"]


def fly_entry(setup: Setup, law: "str | LawSpec", factors: Factors = Factors(), bank_deg: float | None = None,
              reference: Reference | None = None, record_step_s: float | None = None, draws=None,
              model=None) -> Flight:
    """Fly one entry with ``law`` (a LawSpec, or a registered law's name, resolved here once) against dispersed
    ``factors``.

    ``bank_deg`` (deg) flies that constant bank with a law that declares ``constant_bank``
    (no reference is designed for it).  ``record_step_s`` (s) records a trajectory at that spacing.  ``draws``
    (a mapping or one-row table of a campaign's draw columns) and ``model`` (its
    DispersionModel) fly one run of a campaign exactly; they override ``factors``.
    """
    spec = resolve(law)
    _expect(spec)  # a cold start compiles the law beside the loop
    params = law_parameters(setup, spec, bank_deg)
    if bank_deg is not None:  # a constant bank needs no reference (nor a feasible one)
        ref = None
        ref_table, ref_dt = np.zeros((2, ly.N_REF)), 1.0
    else:
        ref = reference if reference is not None else build_reference(setup)
        ref_table, ref_dt = ref.table, ref.dt_s
    prm = parameter_vector(setup, spec, params=params, ref_dt=ref_dt)
    if draws is None:
        draws = factor_columns(factors)
    elif hasattr(draws, "iloc"):  # a one-row table
        draws = {name: draws[name].to_numpy() for name in draws.columns}
    else:  # a mapping of one run's values
        draws = {name: np.atleast_1d(value) for name, value in dict(draws).items()}
    prm = np.ascontiguousarray(run_parameters(prm, draws, model)[0])  # the one path of a run's values to the slots
    factors = factors_of(prm)
    every = record_every(setup, record_step_s) if record_step_s else 0
    traj = np.zeros((record_capacity(setup, every) if every else 0, ly.N_RECORD))
    out = np.zeros(ly.N_OUT)
    build, law_arg = loop_for(prm[None, :], spec.law, on_pick=lambda plain: _join(spec, plain))
    n = build.fly(initial_state(setup), prm, law_arg, ref_table, law_table(setup, spec, ref), setup.numerics.step_s,
                  every, traj, out)
    terminal = {k: (v[0].item() if hasattr(v[0], "item") else v[0])
                for k, v in terminal_table(setup, out, spec).items()}
    terminal["reversal_times_s"] = [float(x) for x in out[ly.O_REVERSAL_T0:ly.O_REVERSAL_T0 + ly.MAX_REVERSALS]
                                    if np.isfinite(x)]
    return Flight(spec.name, factors, terminal, trajectory_frame(setup, traj[:n], spec) if every else None, setup)


def factor_matrix(factors: np.ndarray | list[Factors]) -> np.ndarray:
    """(n, 4) array of mass, density, CL, CD factors."""
    if isinstance(factors, np.ndarray):
        return np.asarray(factors, dtype=float).reshape(-1, 4)
    return np.array([[f.mass, f.density, f.cl, f.cd] for f in factors], dtype=float).reshape(-1, 4)


def fly_many(setup: Setup, law: "str | LawSpec", draws, reference: Reference, record_step_s: float | None = None,
             model=None, bank_deg: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fly every run of ``draws`` in one kernel call with ``law`` (a LawSpec, or a registered law's name).

    ``draws``: a draws table (:func:`entryguide.flight.dispersions.sample_draws`; its value columns
    are applied) or an (n, 4) matrix of mass, density, C_L, C_D factors; ``model``: the
    campaign's :class:`~entryguide.flight.dispersions.DispersionModel` (atmosphere shape, sensor noise);
    ``bank_deg`` flies that constant bank (deg), as in :func:`fly_entry`.
    Returns (out (n, N_OUT), trajectories (n, m, N_RECORD), recorded row counts (n,)).
    """
    spec = resolve(law)
    prm = parameter_vector(setup, spec, Factors(), law_parameters(setup, spec, bank_deg), ref_dt=reference.dt_s)
    batch = run_parameters(prm, draws, model)
    n = batch.shape[0]
    every = record_every(setup, record_step_s) if record_step_s else 0
    traj = np.zeros((n, record_capacity(setup, every) if every else 0, ly.N_RECORD))
    n_rec = np.zeros(n, dtype=np.int64)
    out = np.zeros((n, ly.N_OUT))
    build, law_arg = loop_for(batch, spec.law, on_pick=lambda plain: _join(spec, plain))
    build.fly_batch(initial_state(setup), batch, law_arg, reference.table, law_table(setup, spec, reference),
                    setup.numerics.step_s, every, traj, n_rec, out)
    return out, traj, n_rec


def _registered(spec: LawSpec) -> bool:
    return law_registry.REGISTRY.get(spec.name) is spec


def _expect(spec: LawSpec) -> None:
    """A registered law's build compiles in the cold start's helper process (another law compiles here)."""
    if _registered(spec):
        aside.expect([spec.name])


def _join(spec: LawSpec, plain: bool) -> None:
    if _registered(spec):
        aside.join(spec.name, plain)


def campaign_setup(setup: Setup, observer_gain_eps: float) -> Setup:
    """The set-up flown in campaigns: the single-case set-up with the campaign observer epsilon."""
    return replace(setup, observer=replace(setup.observer, observer_gain_eps=observer_gain_eps))


def compile_kernels(setup: Setup | None = None, laws=None) -> None:
    """Compile (or load from the cache) the loop and the kernels of ``laws`` (default: the default laws).

    One flight of ``fly`` and one of ``fly_batch`` per law bring in the loop build that ``setup``
    flies it with (the law's plain build, or the full loop and the law's kernels) and the reference
    designer's (linear-bank); no other law compiles.
    """
    setup = setup or Setup()
    reference = build_reference(setup)
    for law in laws or law_registry.DEFAULT_LAWS:
        fly_entry(setup, law, reference=reference, record_step_s=setup.numerics.record_step_s)
        fly_many(setup, law, np.ones((1, 4)), reference)


def kernel_ms_per_run(setup: Setup, law: str, draws, reference: Reference, repeat: int = 3,
                      model=None) -> tuple[float, np.ndarray]:
    """Kernel cost of ``fly_many``: best-of-``repeat`` process time per run, ms, on one core.

    The first (unmeasured) call compiles or loads the cache. Returns (ms per run, out of the
    last call). For the benchmark scripts; never for assertions (timings are not tested).
    """
    fly_many(setup, law, draws[:2], reference, model=model)
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.process_time()
        out, _, _ = fly_many(setup, law, draws, reference, model=model)
        best = min(best, time.process_time() - t0)
    return best / len(out) * 1e3, out
