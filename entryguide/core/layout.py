"""Index layout of the flat float64 arrays shared by the kernels and the Python API.

The kernels take plain arrays; these module-level integer constants (frozen into
the compiled code by numba) name their slots.  The Python side builds the arrays
from dataclasses in :mod:`entryguide.config.model` and never hard-codes an index.

Every array has a generic part, owned by this module, and a block that belongs to
the guidance law being flown (``Y_LAW0``, ``P_LAW0``, ``A_LAW0``): each law module in
package (:mod:`entryguide.laws`, or a third party's) names its own slots inside its blocks, so a new law adds
no line here.
"""

# ---- state vector y (SI units) ------------------------------------------------
Y_R = 0  # radial distance r, m
Y_LON = 1  # longitude phi, rad
Y_LAT = 2  # latitude theta, rad
Y_V = 3  # planet-relative speed v, m/s
Y_GAMMA = 4  # flight-path angle gamma, rad
Y_HEADING = 5  # heading chi (from north, clockwise), rad
Y_S = 6  # downrange flown s, m
N_PLANT = 7
Y_BANK = 7  # flown bank angle sigma (signed; + banks the lift to the right), rad: actuator state
Y_BANK_RATE = 8  # d sigma / dt, rad/s: actuator state
Y_BANK_SIGN = 9  # sign the lateral logic gives the bank (+1 or -1); changes only at events
Y_DEMAND_HELD = 10  # sampled guidance (cycle > 0): the cos(sigma) demand held until the next cycle, -
Y_LAW0 = 11  # first state of the law's block; each law names its slots from here
N_LAW_STATE = 12
# the navigated state (dead reckoning, [navigation] enabled): N_PLANT slots laid out as the plant's, Y_NAV0 + Y_*
Y_NAV0 = Y_LAW0 + N_LAW_STATE
Y_NAV_NOISE_D = Y_NAV0 + N_PLANT  # the accelerometer's white noise of the current guidance cycle, held: drag, m/s^2
Y_NAV_NOISE_L = Y_NAV_NOISE_D + 1  # lift axis, m/s^2
N_STATE = Y_NAV_NOISE_L + 1

# ---- parameter vector p ------------------------------------------------------
P_R0 = 0  # reference radius, m
P_MU = 1  # gravitational parameter, m^3/s^2
P_RHO0 = 2  # density at r0, kg/m^3
P_HS = 3  # density scale height, m
P_BALLISTIC = 4  # nominal ballistic coefficient m/(C_D S), kg/m^2
P_LOD = 5  # nominal lift-to-drag ratio, -
P_MASS_FACTOR = 6  # multiplicative dispersions of the plant, -
P_DENSITY_FACTOR = 7
P_CL_FACTOR = 8
P_CD_FACTOR = 9
P_V_FINAL = 10  # termination speed, m/s
P_H_INTERFACE = 11  # skip-out altitude, m
P_T_MAX = 12  # time limit, s
P_H1 = 13  # observer coefficients (Eq. 22), -
P_H2 = 14
P_EPS = 15  # observer gain constant eps, s
P_ACTIVATION_DRAG = 16  # sensed drag that switches the feedback on, m/s^2
P_REF_RATES = 17  # 1: the sensing also gives the reference's slope and jerk (M_DRAG_REF_SLOPE, M_DRAG_JERK_REF)
P_REF_DT = 18  # spacing of the tabulated reference, s
P_LAW_FEEDBACK = 19  # 1: the law's feedback switches on at P_ACTIVATION_DRAG (reference bank before); 0: never
P_LAW_CYCLE = 20  # the law's own guidance cycle, s (0: none; the [guidance] cycle applies)
P_GUIDANCE_CYCLE = 21  # [guidance] cycle_s: 0 continuous law, > 0 sampled with zero-order hold, s
P_ACTUATOR = 22  # 1: second-order bank actuator with limits; 0: ideal (the flown bank is the command)
P_ACT_KP = 23  # actuator: sigma'' = kp (sigma_cmd - sigma) - kd sigma', 1/s^2
P_ACT_KD = 24  # 1/s
P_ACT_RATE_MAX = 25  # bank-rate limit, rad/s
P_ACT_ACCEL_MAX = 26  # bank-acceleration limit, rad/s^2
P_LATERAL = 27  # 1: bank reversals by the lateral corridor; 0: fixed positive sign (the paper)
P_LAT_DB_GAIN = 28  # corridor: deadband = (L/D) / gain * (v / v_sat)^2 + min (asim MSL'), -
P_LAT_DB_MIN = 29  # rad (min distance / r0)
P_LAT_V_SAT = 30  # normalising speed v_sat, m/s
P_TARGET_LON = 31  # target longitude, rad
P_TARGET_LAT = 32  # target latitude, rad
P_LAT_ENABLE_DRAG = 33  # reversals allowed once the sensed drag exceeds this, m/s^2
P_COS_BANK_MAX = 34  # |cos(sigma)| limit: 1 (bank 0-180 deg, the paper) or cos(min bank) with reversals, -
# dispersions beyond Table 2 (all 0, or 1 for factors, in the paper's set-up)
P_HS_FACTOR = 35  # plant scale height = hs * factor (the guidance keeps hs), -
P_ENTRY_DR = 36  # entry-state offsets added to the initial state: altitude, m
P_ENTRY_DV = 37  # speed, m/s
P_ENTRY_DGAMMA = 38  # flight-path angle, rad
P_ENTRY_DHEADING = 39  # heading, rad
P_ATM_N = 40  # nodes of the density-ratio profile at the tail of prm (0: none), -
P_ATM_H0 = 41  # altitude of its first node, m
P_ATM_DH = 42  # node spacing, m
P_ACC_SCALE_D = 43  # accelerometer: sensed D = (1 + scale) D + bias + noise, -
P_ACC_BIAS_D = 44  # m/s^2
P_ACC_NOISE_D = 45  # 1-sigma white noise per guidance cycle, m/s^2
P_ACC_SCALE_L = 46  # the same for the sensed L, -
P_ACC_BIAS_L = 47  # m/s^2
P_ACC_NOISE_L = 48  # m/s^2
P_NAV_DR = 49  # navigation errors of what the guidance uses: radius (altitude), m
P_NAV_DV = 50  # speed, m/s
P_NAV_DGAMMA = 51  # flight-path angle, rad
P_NOISE_SEED_HI = 52  # the run's noise seed, upper and lower 32 bits (exact in float64)
P_NOISE_SEED_LO = 53
P_OMEGA = 54  # the planet's rotation rate, rad/s (0: non-rotating, the paper)
P_NOSE_RADIUS = 55  # the vehicle's nose radius for the stagnation-point heating, m
P_HEATING_K = 56  # Sutton-Graves constant of the atmosphere, kg^0.5/m (q = k sqrt(rho / r_n) V^3)
# navigation ([navigation]): 1 to dead-reckon the navigated state from the entry knowledge and the accelerometers
P_NAV_ENABLED = 57
P_NAV_DR0 = 58  # entry-state knowledge error: radial (altitude), m
P_NAV_DX0 = 59  # along the entry heading, m
P_NAV_DY0 = 60  # to the right of it, m
P_NAV_DVR = 61  # velocity: radial, m/s
P_NAV_DVX = 62  # horizontal along the heading, m/s
P_NAV_DVY = 63  # horizontal to the right, m/s
P_NAV_ROLL = 64  # constant attitude knowledge error of the accelerometers' frame: about the velocity, rad
P_NAV_PITCH = 65  # about the right axis, rad
P_NAV_YAW = 66  # about the lift axis at zero bank, rad
# the parachute trigger ([targets.deploy])
P_TRIGGER = 67  # TRIGGER_VELOCITY: v reaches P_V_FINAL (the paper); TRIGGER_RANGE: the navigated range to go
P_TRIGGER_WINDOW = 68  # what bounds a range trigger: WINDOW_SPEED (m/s), WINDOW_MACH (-) or WINDOW_DYN_PRESSURE (Pa)
P_WINDOW_MIN = 69  # deploy here at the latest, in the window's unit
P_WINDOW_MAX = 70  # never deploy above this, in the window's unit
P_RANGE_TO_GO = 71  # the along-track range to go (to the target) at which the range trigger fires, m
P_TARGET_X = 72  # the target's unit vector, planet-fixed, -
P_TARGET_Y = 73
P_TARGET_Z = 74
P_ALONG_X = 75  # the along-track direction at the target (the entry-to-target great circle's), unit, -
P_ALONG_Y = 76
P_ALONG_Z = 77
P_GAS_CONSTANT = 78  # specific gas constant of the atmosphere, J/(kg K)
P_GAS_GAMMA = 79  # its ratio of specific heats, -
P_ATM_TEMPERATURE = 80  # 1: a profile's hydrostatic temperatures (K) follow its density nodes at the tail of prm
P_LAW0 = 81  # first parameter of the law's block; each law names its slots from here
N_LAW_PARAM = 24
N_PARAM = P_LAW0 + N_LAW_PARAM  # a density-ratio profile, when present, follows: prm[N_PARAM + i], then its
# temperatures (P_ATM_TEMPERATURE): prm[N_PARAM + P_ATM_N + i]
TRIGGER_VELOCITY = 0
TRIGGER_RANGE = 1
TRIGGERS = ("velocity", "range")  # [targets.deploy] trigger, by code
WINDOW_SPEED = 0
WINDOW_MACH = 1
WINDOW_DYN_PRESSURE = 2
WINDOWS = ("speed", "mach", "dynamic_pressure")  # [targets.deploy] window, by code

# ---- sensed and derived quantities the guidance sees (vector ``meas``) -------
M_R = 0  # navigated radius, m
M_V = 1  # navigated speed, m/s
M_GAMMA = 2  # navigated flight-path angle, rad
M_S = 3  # navigated downrange flown, m
M_DRAG = 4  # sensed drag acceleration D, m/s^2
M_LIFT = 5  # sensed lift acceleration L, m/s^2
M_G = 6  # gravity at the navigated radius, m/s^2
M_DRAG_REF = 7  # reference D*(t), m/s^2
M_DRAG_RATE_REF = 8  # dD*/dt, m/s^3
M_DRAG_ACCEL_REF = 9  # d2D*/dt2, m/s^4
M_COS_REF = 10  # cos of the reference bank at t, -
M_F = 11  # f(D, t) of Eq. (14) from sensed values, m/s^4
M_G0 = 12  # g0(D, t) of Eq. (14) from sensed values, m/s^4
M_X1 = 13  # drag error x1 = D - D*, m/s^2
M_COS_APPLIED = 14  # cos of the flown bank (what the vehicle knows it flies), -
M_ACTIVE = 15  # 1 once the feedback is on, else 0
M_DRAG_RATE_TRUE = 16  # the plant's true dD/dt: only idealised laws may read it, m/s^3
M_LAT = 17  # navigated latitude, rad
M_LON = 18  # navigated longitude, rad
M_HEADING = 19  # navigated heading, rad
M_T = 20  # time, s
M_DRAG_REF_SLOPE = 21  # d/dt of the interpolated D*(t) (not quite M_DRAG_RATE_REF between nodes), m/s^3
M_DRAG_JERK_REF = 22  # d/dt of the interpolated d2D*/dt2, m/s^5
N_MEAS = 23

# ---- reference table columns (uniform time grid, spacing P_REF_DT, t=0 first) -
REF_DRAG = 0  # D*, m/s^2
REF_DRAG_RATE = 1  # dD*/dt, m/s^3
REF_DRAG_ACCEL = 2  # d2D*/dt2, m/s^4
REF_COS_BANK = 3  # cos of the reference bank, -
N_REF = 4

# ---- termination status ------------------------------------------------------
STATUS_OK = 0  # the parachute trigger fired (v = V_final, or the range trigger in its window)
STATUS_GROUND = 1  # altitude reached 0
STATUS_SKIP_OUT = 2  # altitude back above the entry interface
STATUS_TIME_LIMIT = 3  # t exceeded the time limit
STATUS_NONFINITE = 4  # a state or derivative became NaN or infinite
STATUS_BUFFER_FULL = 5  # trajectory record buffer too small (caller error)
STATUS_NAMES = ("ok", "ground_impact", "skip_out", "time_limit", "non_finite", "buffer_full")

# ---- per-stage diagnostics (filled by the right-hand side) -------------------
A_DRAG = 0  # sensed drag D, m/s^2
A_LIFT = 1  # sensed lift L, m/s^2
A_DRAG_REF = 2  # D*, m/s^2
A_DRAG_RATE = 3  # true dD/dt of the plant, m/s^3
A_DRAG_RATE_HAT = 4  # the law's estimate of dD/dt (nan: the law has none), m/s^3
A_COS_BANK = 5  # cos of the flown bank, -
A_SATURATED = 6  # 1 if the demand was outside [-1, 1], -
A_DEMAND = 7  # the law's cos(sigma) demand before saturation, -
A_BANK_CMD = 8  # commanded bank (signed), rad
A_BANK = 9  # flown bank (signed), rad
A_BANK_RATE = 10  # flown bank rate, rad/s
A_MONITOR = 11  # a law quantity whose peak |value| the run reports (e.g. the Nussbaum X), -
A_LAT_ANGLE = 12  # lateral angle of the target from the trajectory plane (+: target to the left), rad
A_LAT_DEADBAND = 13  # lateral corridor half-width at this speed, rad
A_LAT_MARGIN = 14  # deadband - sign * lateral angle (< 0: reverse the bank); 1 when reversals are off, rad
A_LAW0 = 15  # the law's own diagnostics (named by the law module)
N_LAW_AUX = 6
A_SWITCH0 = A_LAW0 + N_LAW_AUX  # switching functions: a sign change marks a kink the step must be cut at
N_SWITCH = 8  # 0, 1: demand -+ 1 (saturation); 2, 3: the law's own kinks; 4-7: actuator limits (unused: 1.0)
N_AUX = A_SWITCH0 + N_SWITCH

# ---- recorded trajectory columns ---------------------------------------------
R_T = 0
R_ACTIVE = N_STATE + 1
R_AUX0 = N_STATE + 2  # then the N_AUX diagnostics
N_RECORD = R_AUX0 + N_AUX
# state columns are 1 + Y_*

# ---- per-run result vector ---------------------------------------------------
O_STATUS = 0
O_T_FINAL = 1
O_SAT_TIME = 2  # time with the command saturated, s
O_MAX_ABS_DRAG_ERR = 3  # max |D - D*| after activation, m/s^2
O_T_ACTIVATION = 4  # time the feedback switched on (nan: never), s
O_MAX_ABS_MONITOR = 5  # max |aux[A_MONITOR]| reached (e.g. the Nussbaum X)
O_REVERSALS = 6  # number of bank reversals
O_MAX_ABS_BANK_RATE = 7  # max |flown bank rate|, rad/s
O_MAX_ABS_BANK_ACCEL = 8  # max |flown bank acceleration|, rad/s^2
MAX_REVERSALS = 16
O_PEAK_DECEL = 9  # peak sensed deceleration |D + L| of the plant, m/s^2 (at the step ends)
O_T_PEAK_DECEL = 10  # its time, s
O_PEAK_DYN_PRESSURE = 11  # peak dynamic pressure rho V^2 / 2, Pa
O_PEAK_HEAT_RATE = 12  # peak stagnation-point convective heat rate (Sutton-Graves), W/m^2
O_HEAT_LOAD = 13  # its integral over the flight (trapezoid on the steps), J/m^2
O_FINAL_DYN_PRESSURE = 14  # dynamic pressure at the end of the flight (V_f for a run that ends ok), Pa
O_T_PEAK_DYN_PRESSURE = 15  # time of the peak dynamic pressure, s
O_H_PEAK_DYN_PRESSURE = 16  # its altitude, m
O_T_PEAK_HEAT_RATE = 17  # time of the peak heat rate, s
O_H_PEAK_HEAT_RATE = 18  # its altitude, m
O_TEMPERATURE_FINAL = 19  # the flown atmosphere's temperature at the end (its own: isothermal or hydrostatic), K
O_DEPLOY_CAUSE = 20  # what fired the trigger: an index of DEPLOY_CAUSES
DEPLOY_CAUSES = ("velocity", "range", "window_low", "window_high")  # V_f; the range inside the window; its edges
O_REVERSAL_T0 = 21  # times of the first MAX_REVERSALS reversals (nan: none), s
O_Y0 = O_REVERSAL_T0 + MAX_REVERSALS  # then the N_STATE final states
N_OUT = O_Y0 + N_STATE
