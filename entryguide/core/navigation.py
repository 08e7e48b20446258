"""Navigation by dead reckoning: what the vehicle believes its state is ([navigation] enabled).

The navigated state (slots ``Y_NAV0 + Y_*`` of :mod:`entryguide.core.layout`, laid out as the
plant's: r, longitude, latitude, V, gamma, heading, s) starts from the entry state the vehicle is
told, the true one plus the run's knowledge error (:func:`navigation_start`), and obeys the plant's
own equations of motion (:func:`entryguide.core.dynamics.plant_derivatives`, with the modelled
gravity mu / r^2 and rotation at the navigated position) driven by what the accelerometers measure
instead of the true aerodynamic acceleration (:func:`navigation_derivatives`): the sensed drag and
lift of :func:`entryguide.core.sensing.sense` (scale factor, bias, and the white noise of the
guidance cycle, held over it), along the flown bank, turned by the accelerometers' attitude
knowledge error, and resolved in the navigated velocity frame.  With no knowledge error and perfect
accelerometers the navigated state is the true one to round-off: the same equations, the same
forces.

Frames: the velocity frame (v^, lift at zero bank n^, right s^; right-handed) in the local east,
north, up frame: v^ = sin(gamma) U + cos(gamma) H, n^ = cos(gamma) U - sin(gamma) H, s^ = cos(chi) E -
sin(chi) N, with H = sin(chi) E + cos(chi) N the horizontal along the heading chi (from north,
clockwise).
"""
import math

from entryguide._jit import njit
from entryguide.core import layout as ly
from entryguide.core.atmosphere import gravity
from entryguide.core.dynamics import plant_derivatives
from entryguide.core.sensing import standard_normal


@njit
def navigation_start(y, prm):
    """Set the navigated block of ``y`` to the true state plus the entry knowledge error (after the entry dispersions).

    The error is drawn in the true local frame: radial ``P_NAV_DR0`` (m), horizontal along the heading
    ``P_NAV_DX0`` and to its right ``P_NAV_DY0`` (m, moved over the sphere to first order in error / r, about 1 m
    at 2.8 km), and the velocity's radial, along-heading and right components ``P_NAV_DVR/DVX/DVY`` (m/s).  The
    navigated downrange flown starts at the along-heading error: the vehicle believes it has flown that far.
    """
    nav = ly.Y_NAV0
    r, lat, lon = y[ly.Y_R], y[ly.Y_LAT], y[ly.Y_LON]
    v, gam, chi = y[ly.Y_V], y[ly.Y_GAMMA], y[ly.Y_HEADING]
    s_chi, c_chi = math.sin(chi), math.cos(chi)
    dx, dy = prm[ly.P_NAV_DX0], prm[ly.P_NAV_DY0]
    north = dx * c_chi - dy * s_chi  # the horizontal error, north and east, m
    east = dx * s_chi + dy * c_chi
    y[nav + ly.Y_R] = r + prm[ly.P_NAV_DR0]
    y[nav + ly.Y_LAT] = lat + north / r
    y[nav + ly.Y_LON] = lon + east / (r * math.cos(lat))
    v_up = v * math.sin(gam) + prm[ly.P_NAV_DVR]
    v_along = v * math.cos(gam) + prm[ly.P_NAV_DVX]
    v_right = prm[ly.P_NAV_DVY]
    v_horizontal = math.sqrt(v_along * v_along + v_right * v_right)
    y[nav + ly.Y_V] = math.sqrt(v_horizontal * v_horizontal + v_up * v_up)
    y[nav + ly.Y_GAMMA] = math.atan2(v_up, v_horizontal)
    y[nav + ly.Y_HEADING] = chi + math.atan2(v_right, v_along)
    y[nav + ly.Y_S] = y[ly.Y_S] + dx
    y[ly.Y_NAV_NOISE_D] = 0.0
    y[ly.Y_NAV_NOISE_L] = 0.0


@njit
def hold_cycle_noise(y, prm, cycle):
    """At guidance-cycle instant ``cycle``: the accelerometers' white noise of that cycle (the draws the guidance's
    measurement of that instant takes, :func:`entryguide.core.sensing.sense`), held over the cycle by the dead
    reckoning: each cycle integrates its own noise sample, a velocity random walk."""
    hi, lo = prm[ly.P_NOISE_SEED_HI], prm[ly.P_NOISE_SEED_LO]
    y[ly.Y_NAV_NOISE_D] = prm[ly.P_ACC_NOISE_D] * standard_normal(hi, lo, 2 * cycle)
    y[ly.Y_NAV_NOISE_L] = prm[ly.P_ACC_NOISE_L] * standard_normal(hi, lo, 2 * cycle + 1)


@njit(inline="always")
def measured_specific_force(y, drag_s, lift_s, cos_bank, sin_bank, sin_gam, cos_gam, prm):
    """What the accelerometers measure, in the true local frame: (east, north, up) components, m/s^2.

    (-D, L cos(sigma), L sin(sigma)) along the true velocity frame with the sensed D and L (``drag_s``,
    ``lift_s``: scale factor and bias applied) plus the held noise of the cycle, turned by the constant attitude
    knowledge error (roll about v^, yaw about n^, pitch about s^; small angles: f + theta x f).
    """
    f_v = -(drag_s + y[ly.Y_NAV_NOISE_D])
    lift = lift_s + y[ly.Y_NAV_NOISE_L]
    f_n = lift * cos_bank
    f_s = lift * sin_bank
    roll, yaw, pitch = prm[ly.P_NAV_ROLL], prm[ly.P_NAV_YAW], prm[ly.P_NAV_PITCH]
    if roll != 0.0 or yaw != 0.0 or pitch != 0.0:  # theta = (roll, yaw, pitch) on (v^, n^, s^), right-handed
        f_v, f_n, f_s = (f_v + yaw * f_s - pitch * f_n, f_n + pitch * f_v - roll * f_s,
                         f_s + roll * f_n - yaw * f_v)
    chi = y[ly.Y_HEADING]
    s_chi, c_chi = math.sin(chi), math.cos(chi)
    f_up = f_v * sin_gam + f_n * cos_gam
    f_h = f_v * cos_gam - f_n * sin_gam  # along the heading, horizontal
    return f_h * s_chi + f_s * c_chi, f_h * c_chi - f_s * s_chi, f_up


@njit(inline="always")
def navigation_derivatives(y, drag_s, lift_s, cos_bank, sin_bank, sin_gam, cos_gam, prm, dy):
    """d/dt of the navigated block: the plant's equations at the navigated state under the measured specific force.

    ``sin_gam``, ``cos_gam``: of the true flight-path angle; the measured force (east, north, up at the true
    position) is carried to the navigated position's local frame (the rotation between the two local frames:
    longitudes' difference and both latitudes) and resolved along its velocity frame.
    """
    nav = ly.Y_NAV0
    f_e, f_n, f_u = measured_specific_force(y, drag_s, lift_s, cos_bank, sin_bank, sin_gam, cos_gam, prm)
    lat_t, lat_n = y[ly.Y_LAT], y[nav + ly.Y_LAT]
    d_lon = y[nav + ly.Y_LON] - y[ly.Y_LON]
    s_dl, c_dl = math.sin(d_lon), math.cos(d_lon)
    s_t, c_t = math.sin(lat_t), math.cos(lat_t)
    s_n, c_n = math.sin(lat_n), math.cos(lat_n)
    # (E, N, U) at the navigated position of a vector given in (E, N, U) at the true one
    e2 = c_dl * f_e + s_t * s_dl * f_n - c_t * s_dl * f_u
    n2 = -s_n * s_dl * f_e + (s_n * s_t * c_dl + c_n * c_t) * f_n + (c_n * s_t - s_n * c_t * c_dl) * f_u
    u2 = c_n * s_dl * f_e + (s_n * c_t - c_n * s_t * c_dl) * f_n + (c_n * c_t * c_dl + s_n * s_t) * f_u
    chi = y[nav + ly.Y_HEADING]
    s_chi, c_chi = math.sin(chi), math.cos(chi)
    gam = y[nav + ly.Y_GAMMA]
    s_gam, c_gam = math.sin(gam), math.cos(gam)
    f_h = e2 * s_chi + n2 * c_chi
    f_right = e2 * c_chi - n2 * s_chi
    f_along = u2 * s_gam + f_h * c_gam
    f_lift = u2 * c_gam - f_h * s_gam
    g = gravity(y[nav + ly.Y_R], prm[ly.P_MU])
    # the force as a "drag" -f_along and a lift of 1 split as (f_lift, f_right) by the "bank"
    plant_derivatives(y, -f_along, 1.0, g, s_gam, c_gam, f_lift, f_right, prm, dy, ly.Y_NAV0)
