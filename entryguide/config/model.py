"""Frozen dataclasses of the set-up, laws, dispersions and campaign, with units.

Field metadata carries the allowed range and unit used by :mod:`entryguide.config.parse`
to validate input.  User-facing units (km, deg, km/s, %) live here;
:func:`parameter_vector` and :func:`initial_state` convert to the SI arrays the
kernels take.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, make_dataclass, replace

from entryguide.fields import spec
from entryguide.plugin.registry import DEFAULT_LAWS, LawParameters, resolve

INF = math.inf


DISTRIBUTIONS = ("uniform", "normal", "truncnormal")
SAMPLING_PLANS = ("random", "lhs", "sobol", "saltelli")
FACTOR_NAMES = ("mass", "density", "cl", "cd")


@dataclass(frozen=True)
class Planet:
    """Spherical planet with an exponential atmosphere (Eq. 7-8), non-rotating by default (the paper); defaults: Mars."""

    radius_km: float = spec(3397.0, 1.0, 1e6, "km", lo_open=True, doc="reference radius r0")
    mu_m3s2: float = spec(4.2828e13, 0.0, INF, "m^3/s^2", lo_open=True, doc="gravitational parameter")
    density_ref_kgm3: float = spec(0.0158, 0.0, 1e3, "kg/m^3", lo_open=True, doc="density rho0 at r0")
    scale_height_m: float = spec(9354.5, 100.0, 1e6, "m", doc="density scale height hs")
    rotation_rad_s: float = spec(0.0, 0.0, 1e-2, "rad/s", doc="rotation rate Omega (0: non-rotating, the paper; "
                                 "Mars 7.0882e-5, sidereal day 88,642.7 s, NASA Mars Fact Sheet)")
    gas_constant_jkgk: float = spec(191.8, 1.0, 1e5, "J/(kg K)", doc="specific gas constant of the atmosphere (Mars: "
                                    "8314.46 / 43.34 g/mol, NASA Mars Fact Sheet), for the speed of sound")
    specific_heat_ratio: float = spec(1.29, 1.0, 2.0, "-", lo_open=True,
                                      doc="ratio of specific heats for the speed of sound (1.29: CO2 near room "
                                          "temperature, a common choice in Mars EDL studies; about 1.33 at 220 K)")
    heating_constant: float = spec(1.9027e-4, 0.0, 1.0, "kg^0.5/m", lo_open=True,
                                   doc="Sutton-Graves constant k of q = k sqrt(rho / r_n) V^3: 1.9027e-4 for Mars' CO2 "
                                       "atmosphere (Earth 1.7415e-4; Sutton & Graves, NASA TR R-376, 1971)")


@dataclass(frozen=True)
class Vehicle:
    """Entry vehicle, nominal aerodynamics."""

    ballistic_coefficient_kgm2: float = spec(115.0, 0.0, 1e5, "kg/m^2", lo_open=True, doc="m / (C_D S)")
    lift_to_drag: float = spec(0.18, 0.0, 5.0, "-", lo_open=True, doc="L/D")
    nose_radius_m: float = spec(1.125, 0.0, 100.0, "m", lo_open=True,
                                doc="nose radius r_n of the stagnation-point heating (MSL's 4.5 m 70-deg sphere-cone: "
                                    "1.125 m, Edquist et al., AIAA 2009-4075)")


@dataclass(frozen=True)
class EntryState:
    """Initial state at the entry interface (paper Table 1)."""

    altitude_km: float = spec(126.1, 0.0, 1000.0, "km", lo_open=True, doc="h0")
    speed_kms: float = spec(6.75, 0.0, 20.0, "km/s", lo_open=True, doc="planet-relative V0")
    flight_path_deg: float = spec(-14.4, -89.0, 0.0, "deg", hi_open=True, doc="gamma0 (descending)")
    longitude_deg: float = spec(0.0, -360.0, 360.0, "deg")
    latitude_deg: float = spec(0.0, -80.0, 80.0, "deg")
    heading_deg: float = spec(90.0, -360.0, 360.0, "deg", doc="from north, clockwise (90: due east)")


TRIGGERS = ("velocity", "range")
TRIGGER_WINDOWS = ("speed", "mach", "dynamic_pressure")


@dataclass(frozen=True)
class DeployBox:
    """The parachute deploy ([targets.deploy]): what fires it, and the box of Mach, dynamic pressure and altitude a
    run must deploy in.

    The trigger: ``velocity`` (the paper: the flight ends at V_f) or ``range`` (Mars 2020: the navigated along-track
    range to go reaches ``range_to_go_km``, inside a window of speed, Mach or dynamic pressure; at the window's low
    edge whatever the range).  The window's defaults, 450-550 m/s about the paper's V_f = 503 m/s, Mach 1.8-2.2 and
    500-850 Pa, are this project's choice, not a mission's.
    Box defaults: MSL's supersonic-parachute deploy constraints, Mach 1.1 to 2.2 and 250 to 850 Pa (Way et al.,
    "Mars Science Laboratory: Entry, Descent, and Landing System Performance", IEEE Aerospace Conference 2007),
    Mach judged with the flown atmosphere's own temperature; the minimum altitude, 5 km, is this project's choice
    (time for the descent that follows), not MSL's.
    """

    mach_min: float = spec(1.1, 0.0, 100.0, "-", doc="lowest Mach at deploy")
    mach_max: float = spec(2.2, 0.0, 100.0, "-", lo_open=True, doc="highest Mach at deploy")
    dynamic_pressure_min_pa: float = spec(250.0, 0.0, 1e6, "Pa", doc="lowest dynamic pressure at deploy")
    dynamic_pressure_max_pa: float = spec(850.0, 0.0, 1e6, "Pa", lo_open=True, doc="highest dynamic pressure at deploy")
    altitude_min_km: float = spec(5.0, -10.0, 1000.0, "km", doc="lowest altitude at deploy")
    trigger: str = spec("velocity", choices=TRIGGERS, doc="velocity: deploy at V_f (the paper); range: at the navigated "
                        "along-track range to go, inside the window")
    range_to_go_km: float = spec(0.0, -1000.0, 1000.0, "km", doc="range trigger: the along-track range to the target "
                                 "at which it fires (0: over the target; > 0: short of it, for the parachute phase's "
                                 "own flight)")
    window: str = spec("speed", choices=TRIGGER_WINDOWS, doc="range trigger: what bounds it, speed, mach or "
                       "dynamic_pressure (the vehicle's estimates from its model atmosphere)")
    speed_min_ms: float = spec(450.0, 1.0, 20000.0, "m/s", doc="range trigger, speed window: deploy here at the latest")
    speed_max_ms: float = spec(550.0, 1.0, 20000.0, "m/s", doc="range trigger, speed window: never above this speed")
    mach_window_min: float = spec(1.8, 0.01, 100.0, "-", doc="range trigger, Mach window: deploy here at the latest")
    mach_window_max: float = spec(2.2, 0.01, 100.0, "-", doc="range trigger, Mach window: never above this Mach")
    dynamic_pressure_window_min_pa: float = spec(500.0, 0.0, 1e6, "Pa", doc="range trigger, dynamic-pressure window: "
                                                 "deploy here at the latest (q falling)")
    dynamic_pressure_window_max_pa: float = spec(850.0, 0.0, 1e6, "Pa", lo_open=True, doc="range trigger, "
                                                 "dynamic-pressure window: never above this")
    compare_triggers: bool = spec(False, doc="compare-laws also flies every law with the other trigger on the same "
                                  "draws, and the report sets them side by side")

    def window_range(self) -> tuple[float, float]:
        """The range trigger's window (low, high) in its own unit: m/s, -, or Pa."""
        return {"speed": (self.speed_min_ms, self.speed_max_ms), "mach": (self.mach_window_min, self.mach_window_max),
                "dynamic_pressure": (self.dynamic_pressure_window_min_pa,
                                     self.dynamic_pressure_window_max_pa)}[self.window]


@dataclass(frozen=True)
class Targets:
    """Terminal conditions (paper Table 1), the other terminations and the parachute deploy box."""

    speed_final_ms: float = spec(503.0, 1.0, 20000.0, "m/s", doc="termination speed V_f")
    altitude_final_km: float = spec(10.0, -10.0, 1000.0, "km", doc="target altitude h_f")
    downrange_km: float = spec(723.32, 0.0, 1e5, "km", lo_open=True, doc="target downrange")
    longitude_deg: float = spec(12.2, -360.0, 360.0, "deg", doc="target longitude (lateral logic, crossrange)")
    latitude_deg: float = spec(0.0, -80.0, 80.0, "deg", doc="target latitude (lateral logic, crossrange)")
    skip_out_altitude_km: float = spec(126.1, 0.0, 2000.0, "km", lo_open=True, doc="skip-out above this altitude")
    time_limit_s: float = spec(1500.0, 1.0, 1e5, "s", doc="time limit")
    deploy: DeployBox = field(default_factory=DeployBox)


@dataclass(frozen=True)
class Navigation:
    """What the vehicle knows of its state ([navigation]).

    Off (the paper): the laws, the lateral logic and the trigger read the true state (with [sensors]' constant
    navigation offsets, if any).  On: they read a state dead-reckoned from the entry state the vehicle is told
    (the true one plus a knowledge error drawn per run, paired across laws) with the accelerometers of [sensors]
    (scale factor, bias, the cycle's noise), an optional attitude knowledge error, and the modelled gravity; the
    scores stay on the true state.  Default scales: MSL's pre-launch entry-state knowledge requirement, 2.8 km in
    position and 2 m/s in velocity (Martin-Mur et al., "Mars Science Laboratory Navigation Results", 2012), read
    here as the 3-sigma of each component (radial, along the heading, to its right): an interpretation, the
    requirement does not say per component.
    """

    enabled: bool = spec(False, doc="dead-reckon the navigated state (false: the guidance reads the true state)")
    position_error_km: float = spec(2.8, 0.0, 100.0, "km", doc="3-sigma of each component of the entry position "
                                    "knowledge error (radial, along the heading, right of it)")
    velocity_error_ms: float = spec(2.0, 0.0, 100.0, "m/s", doc="3-sigma of each component of the entry velocity "
                                    "knowledge error")
    attitude_error_deg: float = spec(0.0, 0.0, 5.0, "deg", doc="3-sigma about each axis of a constant attitude "
                                     "knowledge error of the accelerometers (0: none)")


@dataclass(frozen=True)
class Factors:
    """Multiplicative dispersions of the plant (1.0 nominal); the guidance never sees them."""

    # 0.01 = the -99 % floor of a dispersion; a factor near 0 divides the drag by ~0 (non_finite at t = 0)
    mass: float = spec(1.0, 0.01, 100.0, "-")
    density: float = spec(1.0, 0.01, 100.0, "-")
    cl: float = spec(1.0, 0.01, 100.0, "-")
    cd: float = spec(1.0, 0.01, 100.0, "-")


@dataclass(frozen=True)
class Observer:
    """High-gain observer (Eq. 22), shared by both feedback laws."""

    h1: float = spec(2.0, 0.0, 1e6, "-", lo_open=True, doc="F0 coefficient")
    h2: float = spec(1.0, 0.0, 1e6, "-", lo_open=True, doc="F0 coefficient")
    observer_gain_eps: float = spec(1.78, 0.0, 1e4, "s", lo_open=True,
                                    doc="epsilon (paper: 1.78 single case, 0.425 Monte Carlo)")


@dataclass(frozen=True)
class Safeguards:
    """The feedback's switch-on, shared by every feedback law; a law's own safeguards are parameters of its section.

    ``[safeguards] preset = "paper-literal"`` sets ``activation_drag_ms2`` to 0 and every law's
    parameters to the values its specification gives that preset (``Law.safeguard_preset``).
    """

    activation_drag_ms2: float = spec(1.0, 0.0, 1e4, "m/s^2",
                                      doc="feedback on once sensed drag >= this; reference bank flown before")

    @staticmethod
    def paper_literal() -> "Safeguards":
        """The feedback on from the entry interface, as the paper flies it."""
        return Safeguards(0.0)


@dataclass(frozen=True)
class Guidance:
    """When the law runs: continuously (the paper) or at a guidance cycle with the command held."""

    cycle_s: float = spec(0.0, 0.0, 60.0, "s", doc="0: continuous law; > 0: sampled at this cycle, zero-order hold "
                          "(at least numerics.step_s)")


ACTUATOR_MODELS = ("ideal", "second-order")


@dataclass(frozen=True)
class Actuator:
    """Bank actuator: ideal (the paper), or second order with rate and acceleration limits (EDL-Py, MSL-class)."""

    model: str = spec("ideal", choices=ACTUATOR_MODELS, doc="ideal, or second-order (the default once [actuator] is given)")
    kp_per_s2: float = spec(0.56, 0.0, 1e3, "1/s^2", lo_open=True, doc="sigma'' = kp (sigma_cmd - sigma) - kd sigma'")
    kd_per_s: float = spec(1.3, 0.0, 1e3, "1/s", doc="damping of the bank response")
    rate_max_degs: float = spec(20.0, 0.0, 1e3, "deg/s", lo_open=True, doc="bank-rate limit")
    accel_max_degs2: float = spec(5.0, 0.0, 1e4, "deg/s^2", lo_open=True, doc="bank-acceleration limit")


@dataclass(frozen=True)
class Lateral:
    """Bank reversals keeping the target inside a corridor that narrows with speed (asim MSL', Apollo)."""

    reversals: bool = spec(False, doc="reverse the bank sign at the corridor (true once [lateral] is given)")
    deadband_gain: float = spec(600.0, 0.0, 1e6, "-", lo_open=True,
                                doc="K in deadband = (L/D)/K (v/v_sat)^2 + y_min/r0")
    deadband_min_km: float = spec(1.0, 0.0, 1e3, "km", doc="y_min: corridor half-width at low speed")
    enable_drag_ms2: float = spec(1.0, 0.0, 1e4, "m/s^2", doc="reversals allowed once the sensed drag exceeds this")
    min_bank_deg: float = spec(15.0, 0.0, 89.0, "deg",
                               doc="with reversals, |bank| is kept in [min, 180 - min] so that some lift stays lateral")


@dataclass(frozen=True)
class Numerics:
    """Fixed-step integration settings."""

    step_s: float = spec(0.2, 0.0, 5.0, "s", lo_open=True, doc="RK4 step")
    record_step_s: float = spec(0.4, 0.0, 100.0, "s", lo_open=True, doc="trajectory output spacing of `single`")


@dataclass(frozen=True)
class Dispersion:
    """One dispersed factor: factor = 1 + deviation/100, deviation in percent."""

    distribution: str = spec("uniform", choices=DISTRIBUTIONS)
    low_pct: float = spec(0.0, -99.0, 1e4, "%", doc="lower bound (uniform, truncnormal)")
    high_pct: float = spec(0.0, -99.0, 1e4, "%", doc="upper bound (uniform, truncnormal)")
    mean_pct: float = spec(0.0, -99.0, 1e4, "%", doc="mean (normal, truncnormal)")
    sigma_pct: float = spec(0.0, 0.0, 1e4, "%", doc="standard deviation (normal, truncnormal)")


def _dispersion_class(unit: str, symbol: str, lo: float, hi: float, what: str) -> type:
    """A dispersion whose keys carry ``unit`` (low_<unit>, ..., sigma_<unit>): an additive offset in ``symbol``."""
    fields = [
        ("distribution", str, spec("uniform", choices=DISTRIBUTIONS)),
        (f"low_{unit}", float, spec(0.0, lo, hi, symbol, doc="lower bound (uniform, truncnormal)")),
        (f"high_{unit}", float, spec(0.0, lo, hi, symbol, doc="upper bound (uniform, truncnormal)")),
        (f"mean_{unit}", float, spec(0.0, lo, hi, symbol, doc="mean (normal, truncnormal)")),
        (f"sigma_{unit}", float, spec(0.0, 0.0, hi, symbol, doc="standard deviation (normal, truncnormal)")),
    ]
    cls = make_dataclass(f"Dispersion{unit.capitalize()}", fields, frozen=True)
    cls.__doc__ = f"One dispersed {what}, additive, in {symbol}."
    cls.__module__ = __name__
    globals()[cls.__name__] = cls
    return cls


DISPERSION_CLASSES = {
    "pct": Dispersion,
    "km": _dispersion_class("km", "km", -100.0, 100.0, "altitude"),
    "ms": _dispersion_class("ms", "m/s", -5000.0, 5000.0, "speed"),
    "deg": _dispersion_class("deg", "deg", -45.0, 45.0, "angle"),
    "ms2": _dispersion_class("ms2", "m/s^2", -10.0, 10.0, "acceleration"),
    "m": _dispersion_class("m", "m", -1e5, 1e5, "altitude"),
}


@dataclass(frozen=True)
class Dispersed:
    """What one dispersed quantity is: its config table, unit, runs.parquet column and kernel slot.

    ``kind`` "factor": the column is 1 + deviation/100 (deviation in %), the slot gets the
    factor; "offset": the column is the drawn value in ``unit``, the slot gets value * ``si``.
    """

    name: str
    section: str
    unit: str
    column: str
    slot: str
    kind: str
    si: float = 1.0
    doc: str = ""

    @property
    def table(self) -> str:
        return f"{self.section}.{self.name}"


DEG = math.pi / 180.0
#: every quantity a campaign can disperse, in the order of its draw dimensions (Table 2 first)
DISPERSED = (
    Dispersed("mass", "dispersions", "pct", "mass_factor", "P_MASS_FACTOR", "factor", doc="vehicle mass (Table 2)"),
    Dispersed("density", "dispersions", "pct", "density_factor", "P_DENSITY_FACTOR", "factor",
              doc="atmospheric density (Table 2)"),
    Dispersed("cl", "dispersions", "pct", "cl_factor", "P_CL_FACTOR", "factor", doc="lift coefficient (Table 2)"),
    Dispersed("cd", "dispersions", "pct", "cd_factor", "P_CD_FACTOR", "factor", doc="drag coefficient (Table 2)"),
    Dispersed("scale_height", "dispersions", "pct", "scale_height_factor", "P_HS_FACTOR", "factor",
              doc="density scale height of the plant"),
    Dispersed("entry_altitude", "dispersions", "km", "entry_altitude_offset_km", "P_ENTRY_DR", "offset", 1e3,
              "entry-interface altitude"),
    Dispersed("entry_speed", "dispersions", "ms", "entry_speed_offset_ms", "P_ENTRY_DV", "offset", 1.0,
              "entry speed"),
    Dispersed("entry_flight_path", "dispersions", "deg", "entry_flight_path_offset_deg", "P_ENTRY_DGAMMA", "offset",
              DEG, "entry flight-path angle"),
    Dispersed("entry_heading", "dispersions", "deg", "entry_heading_offset_deg", "P_ENTRY_DHEADING", "offset", DEG,
              "entry heading (azimuth)"),
    Dispersed("drag_scale", "sensors", "pct", "accel_drag_scale_error_pct", "P_ACC_SCALE_D", "offset", 0.01,
              "accelerometer scale error on the sensed drag"),
    Dispersed("drag_bias", "sensors", "ms2", "accel_drag_bias_ms2", "P_ACC_BIAS_D", "offset", 1.0,
              "accelerometer bias on the sensed drag"),
    Dispersed("lift_scale", "sensors", "pct", "accel_lift_scale_error_pct", "P_ACC_SCALE_L", "offset", 0.01,
              "accelerometer scale error on the sensed lift"),
    Dispersed("lift_bias", "sensors", "ms2", "accel_lift_bias_ms2", "P_ACC_BIAS_L", "offset", 1.0,
              "accelerometer bias on the sensed lift"),
    Dispersed("altitude", "sensors", "m", "nav_altitude_error_m", "P_NAV_DR", "offset", 1.0,
              "navigation error of the altitude the guidance uses"),
    Dispersed("speed", "sensors", "ms", "nav_speed_error_ms", "P_NAV_DV", "offset", 1.0,
              "navigation error of the speed the guidance uses"),
    Dispersed("flight_path", "sensors", "deg", "nav_flight_path_error_deg", "P_NAV_DGAMMA", "offset", DEG,
              "navigation error of the flight-path angle the guidance uses"),
)
DISPERSED_BY_TABLE = {d.table: d for d in DISPERSED}


@dataclass(frozen=True)
class NavigationDraw:
    """One component of the navigation's knowledge error, drawn per run (normal, sigma = its [navigation] scale / 3)."""

    name: str
    column: str  #: its runs.parquet column, in the scale's unit
    slot: str  #: its kernel slot
    scale: str  #: the [navigation] field whose value is its 3-sigma
    si: float  #: the factor from the column's unit to the slot's SI unit


#: the knowledge errors of a campaign with [navigation] enabled, in the order of their draw dimensions (after every
#: other dimension: no other draw changes when navigation is switched on)
NAVIGATION_DRAWS = (
    NavigationDraw("nav_position_radial", "nav_entry_radial_error_km", "P_NAV_DR0", "position_error_km", 1e3),
    NavigationDraw("nav_position_along", "nav_entry_along_error_km", "P_NAV_DX0", "position_error_km", 1e3),
    NavigationDraw("nav_position_right", "nav_entry_right_error_km", "P_NAV_DY0", "position_error_km", 1e3),
    NavigationDraw("nav_velocity_radial", "nav_entry_radial_speed_error_ms", "P_NAV_DVR", "velocity_error_ms", 1.0),
    NavigationDraw("nav_velocity_along", "nav_entry_along_speed_error_ms", "P_NAV_DVX", "velocity_error_ms", 1.0),
    NavigationDraw("nav_velocity_right", "nav_entry_right_speed_error_ms", "P_NAV_DVY", "velocity_error_ms", 1.0),
    NavigationDraw("nav_attitude_roll", "nav_attitude_roll_error_deg", "P_NAV_ROLL", "attitude_error_deg", DEG),
    NavigationDraw("nav_attitude_yaw", "nav_attitude_yaw_error_deg", "P_NAV_YAW", "attitude_error_deg", DEG),
    NavigationDraw("nav_attitude_pitch", "nav_attitude_pitch_error_deg", "P_NAV_PITCH", "attitude_error_deg", DEG),
)


def navigation_draws(navigation: "Navigation") -> tuple:
    """The knowledge-error components a set-up draws: none with navigation off, else those whose scale is > 0."""
    if not navigation.enabled:
        return ()
    return tuple(d for d in NAVIGATION_DRAWS if getattr(navigation, d.scale) > 0.0)
ATMOSPHERE_MODELS = ("none", "gauss-markov", "profiles")


@dataclass(frozen=True)
class AtmospherePerturbation:
    """Shape of the density with altitude, drawn per run on top of the constant density factor.

    gauss-markov: q(h) = 1 + delta(h), delta a first-order Gauss-Markov process in altitude
    (stationary 1-sigma ``sigma_pct``, correlation length ``correlation_km``) sampled every
    ``grid_km``; profiles: q(h) is one column of ``file`` (an ``altitude_km`` column and one
    column of density ratios per profile, CSV or parquet), drawn per run.
    """

    model: str = spec("none", choices=ATMOSPHERE_MODELS, doc="none, gauss-markov or profiles")
    sigma_pct: float = spec(10.0, 0.0, 50.0, "%", doc="gauss-markov: stationary 1-sigma of the perturbation")
    correlation_km: float = spec(10.0, 0.0, 1e3, "km", lo_open=True, doc="gauss-markov: correlation length")
    grid_km: float = spec(1.0, 0.0, 50.0, "km", lo_open=True, doc="gauss-markov: node spacing of the tabulated process")
    top_km: float = spec(140.0, 1.0, 1000.0, "km", doc="gauss-markov: highest node (from 0 km)")
    file: str = spec("", doc="profiles: CSV or parquet file (relative to the config file)")
    file_sha256: str = spec("", doc="profiles: SHA-256 of the file's bytes, recorded when the config is read "
                            "(a value given must match the file: a campaign never flies an edited file unnoticed)")


@dataclass(frozen=True)
class Sensors:
    """White noise on the sensed drag and lift, per guidance cycle (needs [guidance] cycle_s > 0).

    The per-run scale, bias and navigation errors are dispersions: [sensors.drag_scale],
    [sensors.drag_bias], [sensors.lift_scale], [sensors.lift_bias], [sensors.altitude],
    [sensors.speed], [sensors.flight_path].
    """

    drag_noise_ms2: float = spec(0.0, 0.0, 10.0, "m/s^2", doc="1-sigma white noise on the sensed drag")
    lift_noise_ms2: float = spec(0.0, 0.0, 10.0, "m/s^2", doc="1-sigma white noise on the sensed lift")

    @property
    def noisy(self) -> bool:
        """Whether the sensed drag or lift carries white noise."""
        return self.drag_noise_ms2 > 0.0 or self.lift_noise_ms2 > 0.0


def _table2():
    return {
        "mass": Dispersion("uniform", -5.0, 5.0),
        "density": Dispersion("uniform", -20.0, 20.0),
        "cl": Dispersion("uniform", -30.0, 30.0),
        "cd": Dispersion("uniform", -30.0, 30.0),
    }


@dataclass(frozen=True)
class MonteCarlo:
    """Campaign settings (paper Sec. 5: 1000 runs, observer epsilon 0.425)."""

    runs: int = spec(1000, 1, 10_000_000, "runs")
    seed: int = spec(20190425, 0, 2**63 - 1, "-", doc="root seed")
    sampling: str = spec("random", choices=SAMPLING_PLANS,
                         doc="random, lhs (Latin hypercube), sobol, or saltelli (a design for Sobol indices)")
    laws: tuple = spec(DEFAULT_LAWS, choices="laws", doc="laws to fly (names from the law registry; default: the laws "
                       "whose specification says default_campaign, the paper's two)")
    observer_gain_eps: float = spec(0.425, 0.0, 1e4, "s", lo_open=True, doc="observer epsilon in campaigns")
    chunk_size: int = spec(50, 1, 100_000, "runs", doc="runs per worker task")
    trajectory_step_s: float = spec(1.0, 0.0, 100.0, "s", lo_open=True, doc="spacing of saved trajectories")
    bounds: bool = spec(True, doc="fly each draw's lift-up and lift-down bounds (two open-loop flights per draw, "
                                  "shared by the laws): the per-run floor of the miss; false skips them")


@dataclass(frozen=True)
class Setup:
    """Everything one entry needs, except the reference profile (derived from it).

    ``laws`` holds every configurable law's parameters (one attribute per law, its config
    section; ``setup.<law>`` is the same object as ``setup.laws.<law>``).
    """

    planet: Planet = field(default_factory=Planet)
    vehicle: Vehicle = field(default_factory=Vehicle)
    entry: EntryState = field(default_factory=EntryState)
    targets: Targets = field(default_factory=Targets)
    observer: Observer = field(default_factory=Observer)
    safeguards: Safeguards = field(default_factory=Safeguards)
    numerics: Numerics = field(default_factory=Numerics)
    guidance: Guidance = field(default_factory=Guidance)
    actuator: Actuator = field(default_factory=Actuator)
    lateral: Lateral = field(default_factory=Lateral)
    navigation: Navigation = field(default_factory=Navigation)
    laws: LawParameters = field(default_factory=LawParameters)

    def __getattr__(self, name):  # setup.nussbaum -> setup.laws.nussbaum
        laws = self.__dict__.get("laws")
        if laws is None or name.startswith("__") or not hasattr(laws, name):
            raise AttributeError(name)
        return getattr(laws, name)

    def with_law(self, law: str, **changes) -> "Setup":
        """A copy with some of law ``law``'s parameters changed (config units)."""
        attr = resolve(law).attribute
        return replace(self, laws=replace(self.laws, **{attr: replace(getattr(self.laws, attr), **changes)}))


@dataclass(frozen=True)
class Config:
    """A whole configuration: the set-up, the dispersions and the campaign settings."""

    setup: Setup = field(default_factory=Setup)
    dispersions: dict = field(default_factory=_table2)
    montecarlo: MonteCarlo = field(default_factory=MonteCarlo)
    atmosphere: AtmospherePerturbation = field(default_factory=AtmospherePerturbation)
    sensors: Sensors = field(default_factory=Sensors)
    source: str = field(default="built-in defaults (= configs/paper.toml)", compare=False)

    def __hash__(self):
        return hash((self.setup, tuple(sorted(self.dispersions.items())), self.montecarlo, self.atmosphere,
                     self.sensors))


def bounds_flown(config: Config) -> bool:
    """Whether a campaign flies the per-draw bounds: asked for ([montecarlo] bounds) and defined for its trigger.

    The bounds are what the lift extremes reach at V_f (the velocity trigger).  Under the range trigger the flight
    ends at the target range wherever its window allows, so the miss no bank history avoids shows instead as
    deploys at the window's edge (``deploy_cause``); no bounds are flown.
    """
    return config.montecarlo.bounds and config.setup.targets.deploy.trigger == "velocity"


def cos_bank_max(setup: Setup) -> float:
    """The loop's limit on |cos(sigma)|: cos(min bank) with reversals (|bank| in [min, 180 - min] deg), else 1."""
    la = setup.lateral
    return math.cos(math.radians(la.min_bank_deg)) if la.reversals else 1.0


