"""The kernels' arrays: a set-up's parameter vector and initial state, and the runs' vectors with their values.

:func:`parameter_vector` turns a set-up and a law into the SI vector of :mod:`entryguide.core.layout`
(the law's block packed by its specification), every dispersed slot at its neutral value; the one
path of a dispersed value to its slot is :func:`run_parameters`, each quantity declared once in
:data:`entryguide.config.model.DISPERSED` (its config table, draws column, slot, unit and kind): a
campaign's draws (a table, or the record array a chunk carries), a single flight's
:class:`~entryguide.config.model.Factors`, or a mapping of columns go through it alike.
"""
from __future__ import annotations

import math

import numpy as np

from entryguide.config.model import DISPERSED, FACTOR_NAMES, NAVIGATION_DRAWS, Factors, Setup, cos_bank_max
from entryguide.config.profiles import read_profiles
from entryguide.core import layout as ly
from entryguide.core.atmosphere import profile_temperatures
from entryguide.flight.dispersions import (
    ATMOSPHERE_PROFILE,
    ATMOSPHERE_SEED,
    NOISE_SEED,
    DispersionModel,
    RunInputs,
    gauss_markov_profile,
)
from entryguide.flight.target import target_frame
from entryguide.plugin.registry import LawSpec, resolve


def parameter_vector(setup: Setup, law: "str | LawSpec", factors: Factors = Factors(), params=None,
                     ref_dt: float = 1.0) -> np.ndarray:
    """The kernels' SI parameter vector for ``law`` (a LawSpec, or a registered law's name) flown by ``setup``
    against plant ``factors`` (applied by :func:`run_parameters`, as a campaign's draws are).

    ``params``: the law's parameters (its dataclass); default: those of ``setup``.  Every dispersed slot of
    :data:`~entryguide.config.model.DISPERSED` starts at its neutral value (1 for a factor, 0 for an offset).
    """
    p = np.zeros(ly.N_PARAM)
    pl, ve, ta, sg, ob = setup.planet, setup.vehicle, setup.targets, setup.safeguards, setup.observer
    gu, ac, la = setup.guidance, setup.actuator, setup.lateral
    p[ly.P_R0] = pl.radius_km * 1e3
    p[ly.P_MU] = pl.mu_m3s2
    p[ly.P_RHO0] = pl.density_ref_kgm3
    p[ly.P_HS] = pl.scale_height_m
    p[ly.P_OMEGA] = pl.rotation_rad_s
    p[ly.P_NOSE_RADIUS] = ve.nose_radius_m
    p[ly.P_HEATING_K] = pl.heating_constant
    p[ly.P_BALLISTIC] = ve.ballistic_coefficient_kgm2
    p[ly.P_LOD] = ve.lift_to_drag
    for spec in DISPERSED:  # every dispersion off; a run's values come by run_parameters
        p[getattr(ly, spec.slot)] = 1.0 if spec.kind == "factor" else 0.0
    p[ly.P_V_FINAL] = ta.speed_final_ms
    p[ly.P_H_INTERFACE] = ta.skip_out_altitude_km * 1e3
    p[ly.P_T_MAX] = ta.time_limit_s
    p[ly.P_H1] = ob.h1
    p[ly.P_H2] = ob.h2
    p[ly.P_EPS] = ob.observer_gain_eps
    p[ly.P_ACTIVATION_DRAG] = sg.activation_drag_ms2
    p[ly.P_REF_DT] = ref_dt
    p[ly.P_GUIDANCE_CYCLE] = gu.cycle_s
    p[ly.P_ACTUATOR] = 1.0 if ac.model == "second-order" else 0.0
    p[ly.P_ACT_KP] = ac.kp_per_s2
    p[ly.P_ACT_KD] = ac.kd_per_s
    p[ly.P_ACT_RATE_MAX] = math.radians(ac.rate_max_degs)
    p[ly.P_ACT_ACCEL_MAX] = math.radians(ac.accel_max_degs2)
    p[ly.P_LATERAL] = 1.0 if la.reversals else 0.0
    p[ly.P_LAT_DB_GAIN] = la.deadband_gain
    p[ly.P_LAT_DB_MIN] = la.deadband_min_km / pl.radius_km
    p[ly.P_LAT_V_SAT] = math.sqrt(pl.mu_m3s2 / (pl.radius_km * 1e3))  # circular speed at r0
    p[ly.P_LAT_ENABLE_DRAG] = la.enable_drag_ms2
    p[ly.P_COS_BANK_MAX] = cos_bank_max(setup)
    p[ly.P_TARGET_LON] = math.radians(ta.longitude_deg)
    p[ly.P_TARGET_LAT] = math.radians(ta.latitude_deg)
    p[ly.P_GAS_CONSTANT] = pl.gas_constant_jkgk
    p[ly.P_GAS_GAMMA] = pl.specific_heat_ratio
    pack_deploy(setup, p)
    p[ly.P_NAV_ENABLED] = 1.0 if setup.navigation.enabled else 0.0
    resolve(law).pack(setup, p, params)
    if factors == Factors():
        return p
    return run_parameters(p, factor_columns(factors))[0]


def pack_deploy(setup: Setup, p: np.ndarray) -> None:
    """The parachute trigger's slots of ``p`` ([targets.deploy]) and the target frame it reads."""
    deploy = setup.targets.deploy
    p[ly.P_TRIGGER] = ly.TRIGGERS.index(deploy.trigger)
    p[ly.P_TRIGGER_WINDOW] = ly.WINDOWS.index(deploy.window)
    p[ly.P_WINDOW_MIN], p[ly.P_WINDOW_MAX] = deploy.window_range()
    p[ly.P_RANGE_TO_GO] = deploy.range_to_go_km * 1e3
    target, along, _ = target_frame(setup)
    p[ly.P_TARGET_X:ly.P_TARGET_Z + 1] = target
    p[ly.P_ALONG_X:ly.P_ALONG_Z + 1] = along


def initial_state(setup: Setup) -> np.ndarray:
    """The kernels' SI initial state; actuator and law states start at zero, the bank sign at +1."""
    e = setup.entry
    y = np.zeros(ly.N_STATE)
    y[ly.Y_R] = (setup.planet.radius_km + e.altitude_km) * 1e3
    y[ly.Y_LON] = math.radians(e.longitude_deg)
    y[ly.Y_LAT] = math.radians(e.latitude_deg)
    y[ly.Y_V] = e.speed_kms * 1e3
    y[ly.Y_GAMMA] = math.radians(e.flight_path_deg)
    y[ly.Y_HEADING] = math.radians(e.heading_deg)
    y[ly.Y_BANK_SIGN] = 1.0
    return y


def columns(draws) -> tuple[str, ...]:
    """The column names of a draws table, a record array or a mapping of columns."""
    names = getattr(getattr(draws, "dtype", None), "names", None)
    if names is not None:  # a record array
        return tuple(names)
    return tuple(draws.columns) if hasattr(draws, "columns") else tuple(draws)


def column(draws, name: str, dtype=float) -> np.ndarray:
    """One column of a draws table, a record array or a mapping of columns, as a numpy array."""
    return np.asarray(draws[name], dtype=dtype)


def atmosphere_table(model: DispersionModel, draws) -> np.ndarray | None:
    """(n, n_alt) density-ratio nodes of each run, with (h0, dh) in the first two columns; None without a model."""
    atm = model.atmosphere
    if atm.model == "gauss-markov":
        rows = [gauss_markov_profile(int(s), atm) for s in column(draws, ATMOSPHERE_SEED, np.uint64)]
    elif atm.model == "profiles":
        prof = model.profiles if model.profiles is not None else read_profiles(atm.file)
        rows = [(prof.h0_m, prof.dh_m, prof.ratios[:, int(k)]) for k in column(draws, ATMOSPHERE_PROFILE, np.int64)]
    else:
        return None
    return np.array([[h0, dh, *q] for h0, dh, q in rows])


def factor_columns(factors) -> dict[str, np.ndarray]:
    """The draws' columns of Table 2's four factors: from an (n, 4) matrix (mass, density, C_L, C_D) or a
    :class:`~entryguide.config.model.Factors` (one run)."""
    if hasattr(factors, "mass"):
        factors = [[factors.mass, factors.density, factors.cl, factors.cd]]
    f = np.asarray(factors, dtype=float).reshape(-1, 4)
    return {f"{name}_factor": f[:, j] for j, name in enumerate(FACTOR_NAMES)}


def factors_of(prm: np.ndarray) -> Factors:
    """Table 2's four factors a run's parameter vector flies (read from their declared slots)."""
    slots = {d.name: getattr(ly, d.slot) for d in DISPERSED}
    return Factors(*(float(prm[slots[name]]) for name in FACTOR_NAMES))


def run_parameters(prm: np.ndarray, draws, model: DispersionModel | None = None) -> np.ndarray:
    """Parameter vectors (n, N_PARAM [+ profile]) of the runs in ``draws`` from one law's base vector ``prm``: the one
    path of a dispersed value to its kernel slot (each declared once, in :data:`~entryguide.config.model.DISPERSED`).

    ``draws``: a draws table or its record array (its value columns are applied, the rest ignored), a mapping of
    columns, :class:`RunInputs`, or, as a shorthand, an (n, 4) matrix of mass, density, C_L, C_D factors.
    """
    if isinstance(draws, RunInputs):
        draws, model = draws.draws, draws.model if model is None else model
    model = model or DispersionModel()
    if isinstance(draws, (list, tuple)) or (isinstance(draws, np.ndarray) and draws.dtype.names is None):
        draws = factor_columns(draws)
    names = columns(draws)
    n = len(column(draws, names[0])) if names else 0
    atm = atmosphere_table(model, draws)
    nodes = atm.shape[1] - 2 if atm is not None else 0
    batch = np.zeros((n, ly.N_PARAM + 2 * nodes))  # a profile's density nodes, then its temperatures
    batch[:, :ly.N_PARAM] = prm[:ly.N_PARAM]
    for spec in DISPERSED:
        if spec.column in names:
            values = column(draws, spec.column)
            batch[:, getattr(ly, spec.slot)] = values if spec.kind == "factor" else values * spec.si
    for draw in NAVIGATION_DRAWS:
        if draw.column in names:
            batch[:, getattr(ly, draw.slot)] = column(draws, draw.column) * draw.si
    if atm is not None:
        batch[:, ly.P_ATM_N] = nodes
        batch[:, ly.P_ATM_H0] = atm[:, 0]
        batch[:, ly.P_ATM_DH] = atm[:, 1]
        batch[:, ly.N_PARAM:ly.N_PARAM + nodes] = atm[:, 2:]
        batch[:, ly.P_ATM_TEMPERATURE] = 1.0
        for row in batch:  # each run's hydrostatic temperatures, from its own density (its scale height too)
            profile_temperatures(row, row[ly.N_PARAM + nodes:])
    batch[:, ly.P_ACC_NOISE_D] = model.sensors.drag_noise_ms2
    batch[:, ly.P_ACC_NOISE_L] = model.sensors.lift_noise_ms2
    if NOISE_SEED in names:
        seeds = column(draws, NOISE_SEED, np.uint64)
        batch[:, ly.P_NOISE_SEED_HI] = (seeds >> np.uint64(32)).astype(float)
        batch[:, ly.P_NOISE_SEED_LO] = (seeds & np.uint64(0xFFFFFFFF)).astype(float)
    return batch
