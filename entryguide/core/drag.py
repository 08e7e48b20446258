"""Drag dynamics used by the guidance laws: p, f and g0 of Eq. (13)-(14).

With C = dC_D0/dt / C_D0 = 0 (constant nominal drag coefficient), the nominal
drag obeys  dD/dt = p  and  d2D/dt2 = f + g0 cos(sigma).  All inputs SI.

Note on f: differentiating Eq. (12) gives the centrifugal term
``- v^2 cos^2(gamma) / (r hs)``; the paper prints it with a plus sign.  The
minus sign is the one that matches finite differences of D along a flown
trajectory (``tests/core/test_drag.py``), so it is the one used here.
"""
import math

from entryguide._jit import njit


@njit
def drag_rate_p(drag, speed, gamma, gravity_acc, scale_height):
    """p(D, t): the model drag rate (Eq. 13 with C = 0), m/s^3."""
    sg = math.sin(gamma)
    return (-speed * sg / scale_height - 2.0 * drag / speed - 2.0 * gravity_acc * sg / speed) * drag


@njit
def drag_accel_f(drag, speed, gamma, radius, gravity_acc, scale_height):
    """f(D, t): the control-free part of d2D/dt2 (Eq. 14 with C = dC/dt = 0), m/s^4."""
    sg = math.sin(gamma)
    cg = math.cos(gamma)
    v = speed
    d = drag
    g = gravity_acc
    hs = scale_height
    first = (-v * sg / hs - 4.0 * d / v - 2.0 * g * sg / v) * drag_rate_p(d, v, gamma, g, hs)
    second = d * (
        (d * sg + g) / hs
        + (4.0 * g * sg * sg - 2.0 * g * cg * cg) / radius
        - (2.0 * d * d + 4.0 * d * g * sg + 2.0 * g * g * sg * sg - 2.0 * g * g * cg * cg) / (v * v)
        - v * v * cg * cg / (radius * hs)
    )
    return first + second


@njit
def control_gain_g0(drag, lift, speed, gamma, gravity_acc, scale_height):
    """g0(D, t) = -(v/hs + 2g/v) L D cos(gamma) / v, the gain of cos(sigma) in d2D/dt2, m/s^4."""
    return -(speed / scale_height + 2.0 * gravity_acc / speed) * lift * drag * math.cos(gamma) / speed
