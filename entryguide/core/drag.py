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
    return drag_rate_p_trig(drag, speed, math.sin(gamma), gravity_acc, scale_height)


@njit
def drag_rate_p_trig(drag, speed, sin_gamma, gravity_acc, scale_height):
    """:func:`drag_rate_p` from sin(gamma) (the closed loop computes the trigonometry once), m/s^3."""
    sg = sin_gamma
    return (-speed * sg / scale_height - 2.0 * drag / speed - 2.0 * gravity_acc * sg / speed) * drag


@njit
def drag_accel_f(drag, speed, gamma, radius, gravity_acc, scale_height):
    """f(D, t): the control-free part of d2D/dt2 (Eq. 14 with C = dC/dt = 0), m/s^4."""
    return drag_accel_f_trig(drag, speed, math.sin(gamma), math.cos(gamma), radius, gravity_acc, scale_height)


@njit
def drag_accel_f_trig(drag, speed, sin_gamma, cos_gamma, radius, gravity_acc, scale_height):
    """:func:`drag_accel_f` from sin(gamma) and cos(gamma), m/s^4."""
    sg = sin_gamma
    cg = cos_gamma
    v = speed
    d = drag
    g = gravity_acc
    hs = scale_height
    first = (-v * sg / hs - 4.0 * d / v - 2.0 * g * sg / v) * drag_rate_p_trig(d, v, sg, g, hs)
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
    return control_gain_g0_trig(drag, lift, speed, math.cos(gamma), gravity_acc, scale_height)


@njit
def control_gain_g0_trig(drag, lift, speed, cos_gamma, gravity_acc, scale_height):
    """:func:`control_gain_g0` from cos(gamma), m/s^4."""
    return -(speed / scale_height + 2.0 * gravity_acc / speed) * lift * drag * cos_gamma / speed


@njit
def drag_accel_f_rate(drag, speed, gamma, radius, gravity_acc, scale_height, d_drag, d_speed, d_gamma, d_radius,
                      d_gravity):
    """Derivative of f (Eq. 14) along the direction (d_drag, d_speed, d_gamma, d_radius, d_gravity).

    With the time derivatives of D, v, gamma, r and g as the direction it is df/dt (m/s^5); with
    (1, 0, 0, 0, 0) it is the partial df/dD at fixed v, gamma, r (1/s^2).  Chain rule on the
    factored form f = A p + D B used by :func:`drag_accel_f` (forward mode, term by term).
    """
    v, d, g, r, hs = speed, drag, gravity_acc, radius, scale_height
    sg = math.sin(gamma)
    cg = math.cos(gamma)
    dsg = cg * d_gamma
    dcg = -sg * d_gamma
    # p = P D (Eq. 13) and its derivative
    big_p = -v * sg / hs - 2.0 * d / v - 2.0 * g * sg / v
    d_big_p = (-(d_speed * sg + v * dsg) / hs - 2.0 * (d_drag / v - d * d_speed / (v * v))
               - 2.0 * ((d_gravity * sg + g * dsg) / v - g * sg * d_speed / (v * v)))
    p = big_p * d
    dp = d_big_p * d + big_p * d_drag
    # A, the first factor of f
    a = -v * sg / hs - 4.0 * d / v - 2.0 * g * sg / v
    da = (-(d_speed * sg + v * dsg) / hs - 4.0 * (d_drag / v - d * d_speed / (v * v))
          - 2.0 * ((d_gravity * sg + g * dsg) / v - g * sg * d_speed / (v * v)))
    # B, the bracket of the second term, in four parts
    b1 = (d * sg + g) / hs
    db1 = (d_drag * sg + d * dsg + d_gravity) / hs
    w = 4.0 * sg * sg - 2.0 * cg * cg
    dw = 8.0 * sg * dsg - 4.0 * cg * dcg
    b2 = g * w / r
    db2 = (d_gravity * w + g * dw) / r - b2 * d_radius / r
    q = 2.0 * d * d + 4.0 * d * g * sg + 2.0 * g * g * sg * sg - 2.0 * g * g * cg * cg
    dq = (4.0 * d * d_drag + 4.0 * (d_drag * g * sg + d * d_gravity * sg + d * g * dsg)
          + 4.0 * g * d_gravity * (sg * sg - cg * cg) + 4.0 * g * g * (sg * dsg - cg * dcg))
    b3 = -q / (v * v)
    db3 = -dq / (v * v) + 2.0 * q * d_speed / (v * v * v)
    b4 = -v * v * cg * cg / (r * hs)
    db4 = -(2.0 * v * d_speed * cg * cg + 2.0 * v * v * cg * dcg) / (r * hs) - b4 * d_radius / r
    b = b1 + b2 + b3 + b4
    db = db1 + db2 + db3 + db4
    return da * p + a * dp + d_drag * b + d * db


@njit
def control_gain_g0_rate(drag, lift, speed, gamma, gravity_acc, scale_height, d_drag, d_lift, d_speed, d_gamma,
                         d_gravity):
    """Derivative of g0 (Eq. 14) along (d_drag, d_lift, d_speed, d_gamma, d_gravity), chain rule.

    With the time derivatives as the direction it is dg0/dt (m/s^5); with L proportional to D
    (L/D fixed) the partial dg0/dD is this with (1, L/D, 0, 0, 0), i.e. 2 g0 / D.
    """
    v = speed
    cg = math.cos(gamma)
    k = v / scale_height + 2.0 * gravity_acc / v
    dk = d_speed / scale_height + 2.0 * d_gravity / v - 2.0 * gravity_acc * d_speed / (v * v)
    ld = lift * drag
    dld = d_lift * drag + lift * d_drag
    return -(dk * ld * cg + k * dld * cg - k * ld * math.sin(gamma) * d_gamma) / v + k * ld * cg * d_speed / (v * v)
