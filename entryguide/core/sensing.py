"""What the guidance sees: navigation, sensed accelerations and the reference at t.

The plant flies the truth; the laws read only the vector ``meas`` filled here
(slots ``M_*`` of :mod:`entryguide.core.layout`).  Navigation is the dead-reckoned state
(:mod:`entryguide.core.navigation`, [navigation] enabled), or else the true one with the run's
constant errors added to the radius, speed and flight-path angle; the accelerometers
measure the dispersed plant's D and L with a scale error and a bias, and, at a
guidance-cycle instant k (``noise_index`` k >= 0), white noise drawn from the run's
seed and k alone (so a run's noise does not depend on anything else).  The laws
never see the dispersion factors; only idealised laws read ``M_DRAG_RATE_TRUE``.
"""
import math

import numpy as np

from entryguide._jit import njit
from entryguide.core import layout as ly
from entryguide.core.atmosphere import gravity
from entryguide.core.drag import control_gain_g0_trig, drag_accel_f_trig
from entryguide.core.reference import reference_at, reference_rates

GOLDEN = np.uint64(0x9E3779B97F4A7C15)
MIX1 = np.uint64(0xBF58476D1CE4E5B9)
MIX2 = np.uint64(0x94D049BB133111EB)
TWO_POW_M53 = 1.0 / 9007199254740992.0


@njit(wraps_around=True)
def splitmix64(x):
    """The SplitMix64 output function of a 64-bit integer (Steele, Lea & Flood 2014)."""
    z = x + GOLDEN
    z = (z ^ (z >> np.uint64(30))) * MIX1
    z = (z ^ (z >> np.uint64(27))) * MIX2
    return z ^ (z >> np.uint64(31))


@njit
def standard_normal(seed_hi, seed_lo, counter):
    """A standard normal draw that depends only on the run's seed and ``counter`` (Box-Muller), -."""
    seed = (np.uint64(seed_hi) << np.uint64(32)) | np.uint64(seed_lo)
    key = seed ^ splitmix64(np.uint64(counter))
    z1 = splitmix64(key)
    z2 = splitmix64(z1)
    u1 = 1.0 - float(z1 >> np.uint64(11)) * TWO_POW_M53  # in (0, 1]
    u2 = float(z2 >> np.uint64(11)) * TWO_POW_M53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(inline="always")
def sense(t, y, drag, lift, g_true, drag_rate_true, sin_gam, cos_gam, prm, ref, noise_index, meas):
    """Fill ``meas`` at (t, y) from the plant's truth there (:func:`entryguide.core.loop.plant_truth`).

    drag, lift, g_true: D, L and gravity, m/s^2; drag_rate_true: dD/dt, m/s^3; sin_gam,
    cos_gam: of y's flight-path angle.  ``noise_index``: the guidance-cycle instant whose
    accelerometer noise applies (-1: none).
    """
    nav = 0  # the block of y the vehicle's knowledge is read from: the true state, or the navigated one
    if prm[ly.P_NAV_ENABLED] != 0.0:
        nav = ly.Y_NAV0
        r = y[nav + ly.Y_R]
        v = y[nav + ly.Y_V]
        gam = y[nav + ly.Y_GAMMA]
        g = gravity(r, prm[ly.P_MU])
        sin_nav, cos_nav = math.sin(gam), math.cos(gam)
    else:
        nav_dr = prm[ly.P_NAV_DR]
        nav_dgamma = prm[ly.P_NAV_DGAMMA]
        r = y[ly.Y_R] + nav_dr
        v = y[ly.Y_V] + prm[ly.P_NAV_DV]
        gam = y[ly.Y_GAMMA] + nav_dgamma
        g = g_true  # exact navigation in r and gamma: the plant's gravity and trigonometry
        sin_nav, cos_nav = sin_gam, cos_gam
        if nav_dr != 0.0:
            g = gravity(r, prm[ly.P_MU])
        if nav_dgamma != 0.0:
            sin_nav, cos_nav = math.sin(gam), math.cos(gam)
    hs = prm[ly.P_HS]  # the guidance's model scale height, not the plant's
    drag_s = (1.0 + prm[ly.P_ACC_SCALE_D]) * drag + prm[ly.P_ACC_BIAS_D]
    lift_s = (1.0 + prm[ly.P_ACC_SCALE_L]) * lift + prm[ly.P_ACC_BIAS_L]
    if noise_index >= 0:
        hi = prm[ly.P_NOISE_SEED_HI]
        lo = prm[ly.P_NOISE_SEED_LO]
        drag_s += prm[ly.P_ACC_NOISE_D] * standard_normal(hi, lo, 2 * noise_index)
        lift_s += prm[ly.P_ACC_NOISE_L] * standard_normal(hi, lo, 2 * noise_index + 1)
    drag_ref, drag_rate_ref, drag_accel_ref, cos_ref = reference_at(t, ref, prm[ly.P_REF_DT])
    meas[ly.M_T] = t
    meas[ly.M_R] = r
    meas[ly.M_V] = v
    meas[ly.M_GAMMA] = gam
    meas[ly.M_S] = y[nav + ly.Y_S]
    meas[ly.M_LAT] = y[nav + ly.Y_LAT]
    meas[ly.M_LON] = y[nav + ly.Y_LON]
    meas[ly.M_HEADING] = y[nav + ly.Y_HEADING]
    meas[ly.M_DRAG] = drag_s
    meas[ly.M_LIFT] = lift_s
    meas[ly.M_G] = g
    meas[ly.M_DRAG_REF] = drag_ref
    meas[ly.M_DRAG_RATE_REF] = drag_rate_ref
    meas[ly.M_DRAG_ACCEL_REF] = drag_accel_ref
    meas[ly.M_COS_REF] = cos_ref
    meas[ly.M_X1] = drag_s - drag_ref
    meas[ly.M_F] = drag_accel_f_trig(drag_s, v, sin_nav, cos_nav, r, g, hs)  # Eq. (14)
    meas[ly.M_G0] = control_gain_g0_trig(drag_s, lift_s, v, cos_nav, g, hs)  # Eq. (14)
    meas[ly.M_DRAG_RATE_TRUE] = drag_rate_true
    slope, jerk = math.nan, math.nan  # computed only for a law that reads them (Law.reference_rates)
    if prm[ly.P_REF_RATES] != 0.0:
        slope, jerk = reference_rates(t, ref, prm[ly.P_REF_DT])
    meas[ly.M_DRAG_REF_SLOPE] = slope
    meas[ly.M_DRAG_JERK_REF] = jerk
