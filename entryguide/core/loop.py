"""The closed loop: plant, guidance law, lateral logic and bank actuator in one fixed-step RK4.

``fly`` integrates one entry and returns a status code (never raises);
``fly_batch`` flies many parameter vectors in one call (one task of a campaign).
The law is the argument ``law``: its kernels as first-class functions
(:class:`entryguide.core.contract.Kernels`), called through their addresses; nothing here
names a law, and the loop compiles once for all of them (a plain build,
:mod:`entryguide.core.loop_plain`, has its law's calls preset instead and ignores ``law``).

Two ways to run the law:

* continuous (``[guidance] cycle_s = 0``, the paper): the law's command and state
  derivatives are evaluated at every RK4 stage, its states advance in the same RK4
  as the plant;
* sampled (cycle > 0, or a law with its own cycle): at every cycle instant the law
  runs once on the measurements of that instant, its demand is held until the next
  instant (zero-order hold), and its states are advanced over the cycle with those
  measurements held.  Cycle instants are step boundaries.

Non-smooth points are located inside the step and the step is cut there, so that
every RK4 step integrates a smooth right-hand side and the terminal state keeps
fourth order: the terminal speed, ground impact, the feedback activation, the
switching functions (the demand reaching or leaving +-1, the law's own kinks, the
actuator's rate and acceleration limits), a bank reversal, and the time events (end
of the reference table, guidance-cycle instants).  Events are placed by regula falsi on
partial RK4 steps; with a tabulated density profile (whose nodes are not located) the
switching functions are placed on the step's cubic Hermite dense output instead.

Four of these are features a run may not fly: the sampled guidance, the bank actuator,
the lateral logic and the density profile.  This module compiles the loop with all of
them (each decided per run from ``prm``), once for every law; :mod:`entryguide.core.loop_plain`
compiles this same source once per law, with the switch :data:`FEATURES` off (numba drops the
features' code) and the law's kernels inlined, for the runs that fly none
(:func:`features_flown`; the paper's set-up is one).
"""
import math

import numpy as np

from entryguide._jit import njit
from entryguide.core import layout as ly
from entryguide.core.actuator import bank_derivatives, clip, switching_functions
from entryguide.core.atmosphere import gravity, has_profile, plant_temperature
from entryguide.core.contract import law_activate, law_command, law_cycle, law_derivatives, law_project
from entryguide.core.deploy import trigger_cause, trigger_value
from entryguide.core.drag import drag_rate_p_trig
from entryguide.core.dynamics import aero_accelerations, aero_loads, plant_derivatives, rotation_terms
from entryguide.core.hermite import hermite
from entryguide.core.lateral import initial_sign, reversal_margin
from entryguide.core.navigation import hold_cycle_noise, navigation_derivatives, navigation_start
from entryguide.core.sensing import sense

EVENT_NONE = -1
EVENT_SPEED = 0  # the parachute trigger fires (terminal): v reaches V_final, or the range trigger in its window
EVENT_GROUND = 1  # r reaches r0 (terminal)
EVENT_ACTIVATION = 2  # sensed drag reaches the activation threshold
EVENT_LATERAL = 3  # the lateral angle leaves the corridor: bank reversal (continuous law)
EVENT_SWITCH0 = 4  # switching function j is event EVENT_SWITCH0 + j
EVENT_TIME = EVENT_SWITCH0 + ly.N_SWITCH  # a time event: end of the reference table or a guidance-cycle instant
MAX_SWITCH_EVENTS = 400  # beyond this many located switches (chattering) steps are no longer cut
ACTUATOR_SWITCH_FIRST = 4  # switches 0-3 (saturation, the law's kinks) act while the feedback is on;
# switches 4-7 (actuator limits) whenever the actuator is modelled
TIME_TOL = 1e-9  # s: a time event closer than this to the step end is taken at the step end
# compile-time switch: the code of the four features is compiled (True, here) or dropped (False:
# entryguide.core.loop_plain, which executes this source with it preset); numba prunes a branch on it
FEATURES = globals().get("FEATURES", True)
# a build for one law (core/loop_plain.plain_loop) presets its law's calls, its kernels inlined; here the
# law is the argument ``law``, called through its kernels' addresses
if "LAW_CALLS" in globals():
    law_activate, law_command, law_cycle, law_derivatives, law_project = LAW_CALLS  # noqa: F821


@njit(internal=True)
def guidance_cycle_s(prm):
    """The cycle the law runs at: its own if it has one, else [guidance] cycle_s (0: continuous), s."""
    return prm[ly.P_LAW_CYCLE] if prm[ly.P_LAW_CYCLE] > 0.0 else prm[ly.P_GUIDANCE_CYCLE]


def features_flown(prm_batch) -> bool:
    """Whether any run (row of ``prm_batch``) flies the sampled guidance, the actuator, the lateral logic, a profile or
    the navigation.

    Plain Python on the kernels' own Python source (``py_func``): it picks the loop to load, before any is.
    """
    cycle_s = getattr(guidance_cycle_s, "py_func", guidance_cycle_s)
    profiled = getattr(has_profile, "py_func", has_profile)
    return any(cycle_s(prm) > 0.0 or prm[ly.P_ACTUATOR] != 0.0 or prm[ly.P_LATERAL] != 0.0 or profiled(prm)
               or prm[ly.P_NAV_ENABLED] != 0.0 for prm in prm_batch)


@njit(inline="always")
def plant_truth(y, prm):
    """The plant's D and L (m/s^2), gravity (m/s^2), true dD/dt (m/s^3), sin and cos of gamma at state y.

    Gravity and the sine and cosine of the flight-path angle are computed here once for
    the whole right-hand side (sensing and the plant's derivatives take them).
    """
    r = y[ly.Y_R]
    v = y[ly.Y_V]
    gam = y[ly.Y_GAMMA]
    sin_gam = math.sin(gam)
    cos_gam = math.cos(gam)
    drag, lift, dlnq_dh = aero_accelerations(r, v, prm)
    g = gravity(r, prm[ly.P_MU])
    # the plant's true dD/dt: Eq. (13) with its own scale height, plus the profile's slope
    drag_rate_true = drag_rate_p_trig(drag, v, sin_gam, g, prm[ly.P_HS] * prm[ly.P_HS_FACTOR])
    if dlnq_dh != 0.0:
        drag_rate_true += drag * dlnq_dh * v * sin_gam
    if prm[ly.P_OMEGA] != 0.0:  # dD/dt = D (d ln rho/dt + 2 dV/dt / V): the rotation's part of dV/dt
        dv_rot, _, _ = rotation_terms(r, y[ly.Y_LAT], v, sin_gam, cos_gam, y[ly.Y_HEADING], prm[ly.P_OMEGA])
        drag_rate_true += 2.0 * drag * dv_rot / v
    return drag, lift, g, drag_rate_true, sin_gam, cos_gam


@njit(internal=True)
def measure(t, y, prm, ref, noise_index, meas):
    """What the guidance measures at (t, y), with the accelerometer noise of cycle ``noise_index`` (-1: none)."""
    drag, lift, g, drag_rate_true, sin_gam, cos_gam = plant_truth(y, prm)
    sense(t, y, drag, lift, g, drag_rate_true, sin_gam, cos_gam, prm, ref, noise_index, meas)


@njit(inline="always")
def closed_loop_rhs_body(t, y, prm, law, active, ref, tab, meas, held, dy, aux):
    """dy/dt of plant, actuator and law states at (t, y); diagnostics into ``aux``.

    The guidance sees only ``meas`` (navigation, the sensed D and L of the dispersed
    plant, the reference); it never sees the dispersion factors.  With a sampled law
    the demand is the one held since the last cycle and ``held`` carries the law's
    diagnostics of that cycle.
    """
    drag, lift, g, drag_rate_true, sin_gam, cos_gam = plant_truth(y, prm)
    # typed constants (np.int64) in calls: a bare literal makes numba compile a literal-specialised copy
    sense(t, y, drag, lift, g, drag_rate_true, sin_gam, cos_gam, prm, ref, np.int64(-1), meas)
    meas[ly.M_ACTIVE] = active
    for i in range(ly.N_PLANT, ly.N_STATE):
        dy[i] = 0.0
    sampled = FEATURES and guidance_cycle_s(prm) > 0.0
    if sampled:
        demand = y[ly.Y_DEMAND_HELD]
        for i in range(ly.A_LAW0, ly.A_SWITCH0):
            aux[i] = held[i]  # the law's diagnostics of the last cycle instant
        aux[ly.A_MONITOR] = held[ly.A_MONITOR]
        aux[ly.A_DRAG_RATE_HAT] = held[ly.A_DRAG_RATE_HAT]
        aux[ly.A_LAT_ANGLE] = held[ly.A_LAT_ANGLE]  # the lateral logic's view at the last cycle
        aux[ly.A_LAT_DEADBAND] = held[ly.A_LAT_DEADBAND]
        for i in range(ACTUATOR_SWITCH_FIRST):
            aux[ly.A_SWITCH0 + i] = 1.0  # a held demand has no kinks between cycles
    else:
        aux[ly.A_SWITCH0 + 2] = 1.0
        aux[ly.A_SWITCH0 + 3] = 1.0
        aux[ly.A_MONITOR] = 0.0
        aux[ly.A_DRAG_RATE_HAT] = math.nan
        demand = law_command(law, t, y, meas, prm, tab, aux)
        if active == 0 and prm[ly.P_LAW_FEEDBACK] != 0.0:
            demand = meas[ly.M_COS_REF]  # the reference bank is flown until the feedback is on
        aux[ly.A_SWITCH0] = demand - prm[ly.P_COS_BANK_MAX]
        aux[ly.A_SWITCH0 + 1] = demand + prm[ly.P_COS_BANK_MAX]
    cos_cmd = clip(demand, prm[ly.P_COS_BANK_MAX])  # |sigma| in [0, 180] deg (or [min, 180 - min])
    sign = y[ly.Y_BANK_SIGN]
    if FEATURES and prm[ly.P_ACTUATOR] != 0.0:
        bank_cmd = sign * math.acos(cos_cmd)
        bank = y[ly.Y_BANK]
        rate, accel = bank_derivatives(bank_cmd, bank, y[ly.Y_BANK_RATE], prm)
        dy[ly.Y_BANK] = rate
        dy[ly.Y_BANK_RATE] = accel
        cos_bank = math.cos(bank)
        sin_bank = math.sin(bank)
        switching_functions(bank_cmd, bank, y[ly.Y_BANK_RATE], prm, aux, ly.A_SWITCH0 + 4)
        aux[ly.A_BANK_CMD] = bank_cmd
        aux[ly.A_BANK] = bank
        aux[ly.A_BANK_RATE] = rate
    else:
        cos_bank = cos_cmd
        sin_bank = sign * math.sqrt(max(0.0, 1.0 - cos_bank * cos_bank))
        for i in range(ACTUATOR_SWITCH_FIRST, ly.N_SWITCH):
            aux[ly.A_SWITCH0 + i] = 1.0
        aux[ly.A_BANK_RATE] = 0.0
    meas[ly.M_COS_APPLIED] = cos_bank
    if not sampled:
        law_derivatives(law, t, y, meas, prm, tab, dy, aux)
    plant_derivatives(y, drag, lift, g, sin_gam, cos_gam, cos_bank, sin_bank, prm, dy)
    if FEATURES and prm[ly.P_NAV_ENABLED] != 0.0:  # dead reckoning on what the accelerometers sense
        navigation_derivatives(y, meas[ly.M_DRAG], meas[ly.M_LIFT], cos_bank, sin_bank, sin_gam, cos_gam, prm, dy)
    if FEATURES and prm[ly.P_LATERAL] != 0.0 and not sampled:
        aux[ly.A_LAT_MARGIN] = reversal_margin(meas, sign, prm, aux)
    else:
        aux[ly.A_LAT_MARGIN] = 1.0
    aux[ly.A_DRAG] = meas[ly.M_DRAG]  # sensed
    aux[ly.A_LIFT] = meas[ly.M_LIFT]
    aux[ly.A_DRAG_REF] = meas[ly.M_DRAG_REF]
    aux[ly.A_DRAG_RATE] = drag_rate_true
    aux[ly.A_COS_BANK] = cos_bank
    aux[ly.A_SATURATED] = 1.0 if cos_cmd != demand else 0.0
    aux[ly.A_DEMAND] = demand


@njit
def closed_loop_rhs(t, y, prm, law, active, ref, tab, meas, held, dy, aux):
    """:func:`closed_loop_rhs_body` as a function of its own: the right-hand side wherever it is not an RK4 stage."""
    closed_loop_rhs_body(t, y, prm, law, active, ref, tab, meas, held, dy, aux)


@njit(internal=True)
def rk4_step(t, y, dt, prm, law, active, ref, tab, meas, held, k1, y_new, k2, k3, k4, y_tmp, aux_tmp):
    """One classical RK4 step of the closed loop from (t, y), given k1 = f(t, y).

    The three stages share one inlined right-hand side: a call would pass its dozen arrays, field by
    field, three times a step (about a sixth of a paper run's time; ``docs/benchmarks.md``).
    """
    n = y.shape[0]
    for stage in range(3):
        k_in = k1 if stage == 0 else (k2 if stage == 1 else k3)
        k_out = k2 if stage == 0 else (k3 if stage == 1 else k4)
        c = dt if stage == 2 else 0.5 * dt
        for i in range(n):
            y_tmp[i] = y[i] + c * k_in[i]
        closed_loop_rhs_body(t + c, y_tmp, prm, law, active, ref, tab, meas, held, k_out, aux_tmp)
    for i in range(n):
        y_new[i] = y[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(internal=True)
def _all_finite(y):
    finite = True
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]):
            finite = False
    return finite


@njit(internal=True)
def event_value(event, y, aux, prm):
    """Signed distance to an event surface at a point with diagnostics ``aux``."""
    # one exit: numba cannot prune the reference counting of array arguments across several returns
    if event == EVENT_SPEED:
        value = trigger_value(y, prm)
    elif event == EVENT_GROUND:
        value = y[ly.Y_R] - prm[ly.P_R0]
    elif event == EVENT_ACTIVATION:
        value = prm[ly.P_ACTIVATION_DRAG] - aux[ly.A_DRAG]
    elif event == EVENT_LATERAL:
        value = aux[ly.A_LAT_MARGIN]
    else:
        value = aux[ly.A_SWITCH0 + event - EVENT_SWITCH0]
    return value


@njit
def dense_state(y, k_start, y_end, k_end, dt, tau, y_out):
    """The step's cubic Hermite dense output at tau in [0, dt] (from both ends' states and slopes) into y_out."""
    s = tau / dt
    for i in range(y.shape[0]):
        if y_end[i] == y[i] and k_start[i] == 0.0 and k_end[i] == 0.0:
            y_out[i] = y[i]  # a state that does not move stays exact (a sign, a counter)
        else:
            y_out[i] = hermite(y[i], y_end[i], k_start[i], k_end[i], s, dt)


@njit(internal=True)
def locate_event(event, t, y, k1, dt, f0, f1, y_end, k_end, dense, prm, law, active, ref, tab, meas, held, y_out, k2,
                 k3, k4, y_tmp, aux_tmp, k_tmp):
    """Length of the partial RK4 step from (t, y) to the event surface (s).

    f0, f1: event values at the step start and at the full-step end (opposite
    signs).  Illinois regula falsi on the step length.  Each trial point is a
    partial RK4 step from (t, y), or with ``dense`` the step's cubic Hermite dense
    output through (y, k1) and (y_end, k_end) (one right-hand side per trial instead
    of four; fourth-order states, ample to place a kink of the law).  On return
    ``y_out`` holds the state at the event.
    """
    a, b = 0.0, dt
    fa, fb = f0, f1
    tau = dt
    side = 0
    scale = abs(f0) + abs(f1)
    for _ in range(40):
        tau = (a * fb - b * fa) / (fb - fa)
        if not (a < tau < b):
            tau = 0.5 * (a + b)
        if FEATURES and dense:
            dense_state(y, k1, y_end, k_end, dt, tau, y_out)
        else:
            rk4_step(t, y, tau, prm, law, active, ref, tab, meas, held, k1, y_out, k2, k3, k4, y_tmp, aux_tmp)
        closed_loop_rhs(t + tau, y_out, prm, law, active, ref, tab, meas, held, k_tmp, aux_tmp)
        fm = event_value(event, y_out, aux_tmp, prm)
        if abs(fm) <= 1e-13 * scale or (b - a) <= 1e-12 * dt:
            break
        if (fm > 0.0) == (fa > 0.0):
            a, fa = tau, fm
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = tau, fm
            if side == 1:
                fa *= 0.5
            side = 1
    return tau


@njit(internal=True)
def activate_feedback(t, y, prm, law, ref, tab, meas, held, dy, aux):
    """Switch the law's feedback on at (t, y): the law resets its states; dy and aux at the new state."""
    closed_loop_rhs(t, y, prm, law, np.int64(1), ref, tab, meas, held, dy, aux)
    law_activate(law, t, y, meas, prm, tab, aux)
    closed_loop_rhs(t, y, prm, law, np.int64(1), ref, tab, meas, held, dy, aux)


@njit(internal=True)
def law_stage(law, t, y, meas, prm, tab, dy, aux):
    """The law's state derivatives at (t, y) with the measurements ``meas`` held (into dy's law block)."""
    for i in range(ly.Y_LAW0, ly.Y_LAW0 + ly.N_LAW_STATE):
        dy[i] = 0.0
    law_command(law, t, y, meas, prm, tab, aux)
    law_derivatives(law, t, y, meas, prm, tab, dy, aux)


@njit(internal=True)
def sampled_update(t, y, prm, law, active, ref, tab, meas, held, cycle, step, ka, kb, kc, kd, y_tmp, aux_tmp):
    """The law's work at a guidance-cycle instant: the demand to hold, and its states advanced over the cycle.

    ``meas`` holds the measurements of this instant.  A discrete law does its own
    update (``cycle``); for an ODE law the demand is ``command``'s, and its states are
    integrated over the cycle by RK4 (substeps no longer than ``step``) with the
    measurements held.  The law's diagnostics of this instant go into ``held``.
    """
    meas[ly.M_ACTIVE] = active
    held[ly.A_SWITCH0 + 2] = 1.0
    held[ly.A_SWITCH0 + 3] = 1.0
    held[ly.A_MONITOR] = 0.0
    held[ly.A_DRAG_RATE_HAT] = math.nan
    demand = law_cycle(law, t, y, meas, prm, tab, held)
    if math.isnan(demand):  # an ODE law: hold command()'s demand, integrate its states with the inputs held
        demand = law_command(law, t, y, meas, prm, tab, held)
        if active == 0 and prm[ly.P_LAW_FEEDBACK] != 0.0:
            demand = meas[ly.M_COS_REF]
        if prm[ly.P_ACTUATOR] != 0.0:
            meas[ly.M_COS_APPLIED] = math.cos(y[ly.Y_BANK])  # the bank flown at this instant
        else:
            meas[ly.M_COS_APPLIED] = clip(demand, prm[ly.P_COS_BANK_MAX])  # the bank about to be held
        n_sub = max(1, int(math.ceil(cycle / step - 1e-9)))
        h = cycle / n_sub
        first = ly.Y_LAW0
        last = ly.Y_LAW0 + ly.N_LAW_STATE
        for i in range(ly.N_STATE):
            y_tmp[i] = y[i]
        for _ in range(n_sub):
            law_stage(law, t, y, meas, prm, tab, ka, aux_tmp)
            for i in range(first, last):
                y_tmp[i] = y[i] + 0.5 * h * ka[i]
            law_stage(law, t, y_tmp, meas, prm, tab, kb, aux_tmp)
            for i in range(first, last):
                y_tmp[i] = y[i] + 0.5 * h * kb[i]
            law_stage(law, t, y_tmp, meas, prm, tab, kc, aux_tmp)
            for i in range(first, last):
                y_tmp[i] = y[i] + h * kc[i]
            law_stage(law, t, y_tmp, meas, prm, tab, kd, aux_tmp)
            for i in range(first, last):
                y[i] = y[i] + h / 6.0 * (ka[i] + 2.0 * kb[i] + 2.0 * kc[i] + kd[i])
            law_project(law, y, prm)
    return demand


@njit(internal=True)
def _record(traj, row, t, y, active, aux):
    traj[row, ly.R_T] = t
    for i in range(ly.N_STATE):
        traj[row, 1 + i] = y[i]
    traj[row, ly.R_ACTIVE] = active
    for i in range(ly.N_AUX):
        traj[row, ly.R_AUX0 + i] = aux[i]


@njit(internal=True)
def _sides(aux, sides):
    for j in range(ly.N_SWITCH):
        sides[j] = 1 if aux[ly.A_SWITCH0 + j] > 0.0 else -1


@njit(allocates=True)
def fly(y0, prm, law, ref, tab, dt, record_every, traj, out):
    """Fly one entry from ``y0`` until v = V_final or another termination.

    Parameters
    ----------
    y0 : (N_STATE,) initial state, SI
    prm : (N_PARAM,) parameters, SI (generic block and the law's block)
    law : the law's kernels (entryguide.core.contract.kernels)
    ref : (n, N_REF) reference table on the grid P_REF_DT
    tab : the law's own table (2-D; (1, 1) when it has none)
    dt : RK4 step, s
    record_every : record every this many full steps (0: record nothing); plus a row at each of the first
        MAX_REVERSALS bank reversals
    traj : (m, N_RECORD) record buffer (may have 0 rows when record_every == 0)
    out : (N_OUT,) results, written in place (status code, never an exception)

    Returns
    -------
    number of recorded rows
    """
    n = ly.N_STATE
    y = y0.copy()
    y_new = np.empty(n)
    k1 = np.empty(n)
    k1_new = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    k_tmp = np.empty(n)
    y_tmp = np.empty(n)
    y_tmp2 = np.empty(n)
    aux = np.zeros(ly.N_AUX)
    aux_new = np.zeros(ly.N_AUX)
    aux_tmp = np.zeros(ly.N_AUX)
    held = np.zeros(ly.N_AUX)
    meas = np.zeros(ly.N_MEAS)
    sides = np.zeros(ly.N_SWITCH, dtype=np.int64)
    feedback = prm[ly.P_LAW_FEEDBACK] != 0.0
    cycle = guidance_cycle_s(prm)
    sampled = FEATURES and cycle > 0.0
    lateral = FEATURES and prm[ly.P_LATERAL] != 0.0
    actuator = FEATURES and prm[ly.P_ACTUATOR] != 0.0
    # with a tabulated density profile the plant is only C1 at its nodes, which no step cut handles, and its
    # integration error is metres at the default step (docs/numerics.md): the law's kinks and the actuator's
    # limits are then placed on the step's dense output (a quarter of the cost), terminal events, the
    # activation and reversals still by partial RK4 steps
    profiled = FEATURES and has_profile(prm)
    active = np.int64(0)  # not the literal 0: one compiled right-hand side, not two
    t = 0.0
    sat_time = 0.0
    max_err = 0.0
    max_monitor = 0.0
    max_rate = 0.0
    max_accel = 0.0
    t_act = np.nan
    status = ly.STATUS_TIME_LIMIT
    n_rec = 0
    n_switch = 0
    n_rev = 0
    for i in range(ly.MAX_REVERSALS):
        out[ly.O_REVERSAL_T0 + i] = np.nan
    h_interface = prm[ly.P_H_INTERFACE]
    t_max = prm[ly.P_T_MAX]
    max_steps = 4 * (int(t_max / dt) + 2)  # located events add partial steps
    if sampled:
        max_steps += 2 * (int(t_max / cycle) + 2)  # cycle instants cut steps too
    t_ref_end = (ref.shape[0] - 1) * prm[ly.P_REF_DT]
    n_cycles = 0
    t_cycle = 0.0
    y[ly.Y_BANK_SIGN] = 1.0
    y[ly.Y_R] += prm[ly.P_ENTRY_DR]  # entry-state dispersions
    y[ly.Y_V] += prm[ly.P_ENTRY_DV]
    y[ly.Y_GAMMA] += prm[ly.P_ENTRY_DGAMMA]
    y[ly.Y_HEADING] += prm[ly.P_ENTRY_DHEADING]
    # a run that starts above the skip-out altitude (a dispersed entry altitude) skips out above its own start
    h_interface = max(h_interface, y[ly.Y_R] - prm[ly.P_R0])
    navigated = FEATURES and prm[ly.P_NAV_ENABLED] != 0.0
    if navigated:
        navigation_start(y, prm)  # what the vehicle is told of its entry state
    # ---- initial state of the guidance: bank sign, held demand, activation, actuator
    closed_loop_rhs(t, y, prm, law, active, ref, tab, meas, held, k1, aux)
    if lateral:
        y[ly.Y_BANK_SIGN] = initial_sign(meas, prm)
    if feedback and not sampled and event_value(np.int64(EVENT_ACTIVATION), y, aux, prm) <= 0.0:
        active = 1
        t_act = 0.0
        activate_feedback(t, y, prm, law, ref, tab, meas, held, k1, aux)
    if sampled:
        measure(t, y, prm, ref, np.int64(0), meas)  # the first cycle instant
        if navigated:
            hold_cycle_noise(y, prm, np.int64(0))
        if feedback and meas[ly.M_DRAG] >= prm[ly.P_ACTIVATION_DRAG]:
            active = 1
            t_act = 0.0
            meas[ly.M_ACTIVE] = 1.0
            law_activate(law, t, y, meas, prm, tab, held)
        y[ly.Y_DEMAND_HELD] = sampled_update(t, y, prm, law, active, ref, tab, meas, held, cycle, dt, k2, k3, k4,
                                             k_tmp, y_tmp, aux_tmp)
        n_cycles = 1
        t_cycle = cycle
    if actuator:
        closed_loop_rhs(t, y, prm, law, active, ref, tab, meas, held, k1, aux)
        y[ly.Y_BANK] = y[ly.Y_BANK_SIGN] * math.acos(clip(aux[ly.A_DEMAND], prm[ly.P_COS_BANK_MAX]))  # on its command
        y[ly.Y_BANK_RATE] = 0.0
    closed_loop_rhs(t, y, prm, law, active, ref, tab, meas, held, k1, aux)
    _sides(aux, sides)
    peak_decel, peak_q, peak_heat = aero_loads(y[ly.Y_R], y[ly.Y_V], prm)
    dyn_pressure = peak_q
    t_peak_decel = t
    t_peak_q = t_peak_heat = t
    h_peak_q = h_peak_heat = y[ly.Y_R] - prm[ly.P_R0]
    heat_rate = peak_heat
    heat_load = 0.0
    full_steps = 0
    last_recorded = -1
    for _ in range(max_steps):
        # rows every record_every full steps (cut steps at events add none), plus the final state
        if record_every > 0 and full_steps % record_every == 0 and full_steps != last_recorded:
            if n_rec >= traj.shape[0] - 1:
                status = ly.STATUS_BUFFER_FULL
                break
            _record(traj, n_rec, t, y, active, aux)
            n_rec += 1
            last_recorded = full_steps
        rk4_step(t, y, dt, prm, law, active, ref, tab, meas, held, k1, y_new, k2, k3, k4, y_tmp, aux_tmp)
        if not _all_finite(y_new):
            status = ly.STATUS_NONFINITE
            break
        closed_loop_rhs(t + dt, y_new, prm, law, active, ref, tab, meas, held, k1_new, aux_new)
        # every event inside the step is located; the earliest one cuts the step
        event = EVENT_NONE
        h = dt
        if feedback and not sampled and t < t_ref_end < t + dt:
            event, h = EVENT_TIME, t_ref_end - t
        if sampled and t_cycle < t + dt - TIME_TOL and t_cycle - t < h:
            event, h = EVENT_TIME, t_cycle - t
        for ev in range(EVENT_TIME):
            if ev == EVENT_SPEED and trigger_value(y_new, prm) > 0.0:
                continue
            if ev == EVENT_GROUND and y_new[ly.Y_R] > prm[ly.P_R0]:
                continue
            if ev == EVENT_ACTIVATION and not (feedback and not sampled and active == 0
                                               and aux_new[ly.A_DRAG] >= prm[ly.P_ACTIVATION_DRAG]):
                continue
            if ev == EVENT_LATERAL and not (lateral and not sampled and aux_new[ly.A_LAT_MARGIN] < 0.0
                                            and n_switch < MAX_SWITCH_EVENTS):
                continue
            if ev >= EVENT_SWITCH0:
                j = ev - EVENT_SWITCH0
                if n_switch >= MAX_SWITCH_EVENTS:
                    continue
                if j < ACTUATOR_SWITCH_FIRST and (active == 0 or sampled):
                    continue
                if j >= ACTUATOR_SWITCH_FIRST and not actuator:
                    continue
                if (1 if aux_new[ly.A_SWITCH0 + j] > 0.0 else -1) == sides[j]:
                    continue
            v0 = event_value(ev, y, aux, prm)
            v1 = event_value(ev, y_new, aux_new, prm)
            if v0 == 0.0 or (v0 > 0.0) == (v1 > 0.0):
                continue  # no clean crossing (e.g. started on the surface)
            tau = locate_event(ev, t, y, k1, dt, v0, v1, y_new, k1_new, ev >= EVENT_SWITCH0 and profiled, prm, law,
                               active, ref, tab, meas, held, y_tmp2, k2, k3, k4, y_tmp, aux_tmp, k_tmp)
            if event == EVENT_NONE or tau < h:
                event, h = ev, tau
        if event != EVENT_NONE:
            rk4_step(t, y, h, prm, law, active, ref, tab, meas, held, k1, y_new, k2, k3, k4, y_tmp, aux_tmp)
            closed_loop_rhs(t + h, y_new, prm, law, active, ref, tab, meas, held, k1_new, aux_new)
        else:
            full_steps += 1
        if active != 0:
            err = abs(aux[ly.A_DRAG] - aux[ly.A_DRAG_REF])
            if err > max_err:
                max_err = err
        sat_time += aux[ly.A_SATURATED] * h
        for i in range(n):
            y[i] = y_new[i]
            k1[i] = k1_new[i]
        for i in range(ly.N_AUX):
            aux[i] = aux_new[i]
        t += h
        decel, dyn_pressure, heat_next = aero_loads(y[ly.Y_R], y[ly.Y_V], prm)
        heat_load += 0.5 * h * (heat_rate + heat_next)
        heat_rate = heat_next
        if decel > peak_decel:
            peak_decel = decel
            t_peak_decel = t
        if dyn_pressure > peak_q:
            peak_q, t_peak_q, h_peak_q = dyn_pressure, t, y[ly.Y_R] - prm[ly.P_R0]
        if heat_next > peak_heat:
            peak_heat, t_peak_heat, h_peak_heat = heat_next, t, y[ly.Y_R] - prm[ly.P_R0]
        if not sampled and law_project(law, y, prm):
            closed_loop_rhs(t, y, prm, law, active, ref, tab, meas, held, k1, aux)
        if abs(aux[ly.A_MONITOR]) > max_monitor:
            max_monitor = abs(aux[ly.A_MONITOR])
        if actuator:
            if abs(k1[ly.Y_BANK]) > max_rate:
                max_rate = abs(k1[ly.Y_BANK])
            if abs(k1[ly.Y_BANK_RATE]) > max_accel:
                max_accel = abs(k1[ly.Y_BANK_RATE])
        if event == EVENT_SPEED:
            status = ly.STATUS_OK
            break
        if event == EVENT_GROUND:
            status = ly.STATUS_GROUND
            break
        reversal = False
        if event == EVENT_ACTIVATION:
            active = 1
            t_act = t
            activate_feedback(t, y, prm, law, ref, tab, meas, held, k1, aux)
            _sides(aux, sides)
        elif event == EVENT_LATERAL:
            n_switch += 1
            reversal = True
        elif event >= EVENT_SWITCH0 and event < EVENT_TIME:
            n_switch += 1
            sides[event - EVENT_SWITCH0] = -sides[event - EVENT_SWITCH0]
        else:
            _sides(aux, sides)
        if sampled and t >= t_cycle - TIME_TOL:
            # a guidance-cycle instant: what is measured, activation, lateral logic, the law, then the hold
            measure(t, y, prm, ref, n_cycles, meas)
            if navigated:
                hold_cycle_noise(y, prm, n_cycles)
            if feedback and active == 0 and meas[ly.M_DRAG] >= prm[ly.P_ACTIVATION_DRAG]:
                active = 1
                t_act = t
                meas[ly.M_ACTIVE] = 1.0
                law_activate(law, t, y, meas, prm, tab, held)
            if lateral and reversal_margin(meas, y[ly.Y_BANK_SIGN], prm, held) < 0.0:
                reversal = True
            y[ly.Y_DEMAND_HELD] = sampled_update(t, y, prm, law, active, ref, tab, meas, held, cycle, dt, k2, k3,
                                                 k4, k_tmp, y_tmp, aux_tmp)
            n_cycles += 1
            t_cycle = n_cycles * cycle
            if not reversal:
                closed_loop_rhs(t, y, prm, law, active, ref, tab, meas, held, k1, aux)
                _sides(aux, sides)
        if reversal:
            y[ly.Y_BANK_SIGN] = -y[ly.Y_BANK_SIGN]
            closed_loop_rhs(t, y, prm, law, active, ref, tab, meas, held, k1, aux)
            _sides(aux, sides)
            if n_rev < ly.MAX_REVERSALS:
                out[ly.O_REVERSAL_T0 + n_rev] = t
                if record_every > 0 and n_rec < traj.shape[0] - 1:  # a row at the reversal, with the new sign
                    _record(traj, n_rec, t, y, active, aux)
                    n_rec += 1
                    if full_steps % record_every == 0:
                        last_recorded = full_steps  # it is also the row due at this instant
            n_rev += 1
        if y[ly.Y_R] - prm[ly.P_R0] > h_interface:
            status = ly.STATUS_SKIP_OUT
            break
        if t > t_max:
            status = ly.STATUS_TIME_LIMIT
            break
    if record_every > 0 and status != ly.STATUS_BUFFER_FULL and n_rec < traj.shape[0]:
        _record(traj, n_rec, t, y, active, aux)
        n_rec += 1
    out[ly.O_STATUS] = status
    out[ly.O_T_FINAL] = t
    out[ly.O_SAT_TIME] = sat_time
    out[ly.O_MAX_ABS_DRAG_ERR] = max_err
    out[ly.O_T_ACTIVATION] = t_act
    out[ly.O_MAX_ABS_MONITOR] = max_monitor
    out[ly.O_REVERSALS] = n_rev
    out[ly.O_MAX_ABS_BANK_RATE] = max_rate if actuator else np.nan
    out[ly.O_MAX_ABS_BANK_ACCEL] = max_accel if actuator else np.nan
    out[ly.O_PEAK_DECEL] = peak_decel
    out[ly.O_T_PEAK_DECEL] = t_peak_decel
    out[ly.O_PEAK_DYN_PRESSURE] = peak_q
    out[ly.O_PEAK_HEAT_RATE] = peak_heat
    out[ly.O_HEAT_LOAD] = heat_load
    out[ly.O_FINAL_DYN_PRESSURE] = dyn_pressure
    out[ly.O_T_PEAK_DYN_PRESSURE] = t_peak_q
    out[ly.O_H_PEAK_DYN_PRESSURE] = h_peak_q
    out[ly.O_T_PEAK_HEAT_RATE] = t_peak_heat
    out[ly.O_H_PEAK_HEAT_RATE] = h_peak_heat
    out[ly.O_TEMPERATURE_FINAL] = plant_temperature(y[ly.Y_R] - prm[ly.P_R0], prm)
    out[ly.O_DEPLOY_CAUSE] = trigger_cause(y, prm)
    for i in range(n):
        out[ly.O_Y0 + i] = y[i]
    return n_rec


@njit(allocates=True)  # as fly, which it calls: compiled first through this, fly would be typed without NRT
def fly_batch(y0, prm_batch, law, ref, tab, dt, record_every, traj_batch, n_rec_out, out_batch):
    """Fly every row of ``prm_batch``; results into ``out_batch`` (n, N_OUT).

    With record_every > 0, trajectories go to ``traj_batch`` (n, m, N_RECORD) and
    their lengths to ``n_rec_out``; otherwise ``traj_batch`` may be (n, 0, N_RECORD).
    """
    for j in range(prm_batch.shape[0]):
        n_rec_out[j] = fly(y0, prm_batch[j], law, ref, tab, dt, record_every, traj_batch[j], out_batch[j])
