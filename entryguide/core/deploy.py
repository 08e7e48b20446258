"""The parachute trigger: where the flight ends, and the target's frame the range trigger reads.

Target frame: the great circle from the entry point to the target, on the sphere r0.  At a position of
unit vector p, ``along`` = r0 atan2(p . t^, p . e_t) is the distance along that circle past the target
(negative before it) and ``cross`` = r0 asin(p . (t^ x e_t)) the distance to its right, with e_t the
target's unit vector and t^ the circle's direction at the target (``P_TARGET_*``, ``P_ALONG_*``).

The trigger (``P_TRIGGER``) is an event surface of the loop, placed inside the step as every event is:

* velocity (the paper): the speed reaches V_f;
* range (Mars 2020, Dutta & Way 2017): the along-track range to go, -along, reaches ``P_RANGE_TO_GO``
  inside a window of speed, Mach or dynamic pressure: never above the window's top, and at its low edge
  whatever the range (if the low edge comes first the vehicle deploys there).

Both read the state the vehicle knows: the navigated one with [navigation] on, else the true one.  The
window's Mach and dynamic pressure are the vehicle's estimates: its model atmosphere (rho0, hs and their
isothermal temperature) at the navigated altitude.
"""
import math

from entryguide._jit import njit
from entryguide.core import layout as ly
from entryguide.core.atmosphere import density, isothermal_temperature


@njit
def target_coordinates(lon, lat, prm):
    """(along, cross) of the position (lon, lat) in the target frame, m: past the target and to the right."""
    c_lat = math.cos(lat)
    px, py, pz = c_lat * math.cos(lon), c_lat * math.sin(lon), math.sin(lat)
    ex, ey, ez = prm[ly.P_TARGET_X], prm[ly.P_TARGET_Y], prm[ly.P_TARGET_Z]
    ax, ay, az = prm[ly.P_ALONG_X], prm[ly.P_ALONG_Y], prm[ly.P_ALONG_Z]
    rx, ry, rz = ay * ez - az * ey, az * ex - ax * ez, ax * ey - ay * ex  # t^ x e_t: the right
    r0 = prm[ly.P_R0]
    along = r0 * math.atan2(px * ax + py * ay + pz * az, px * ex + py * ey + pz * ez)
    cross = r0 * math.asin(min(1.0, max(-1.0, px * rx + py * ry + pz * rz)))
    return along, cross


@njit
def window_value(y, base, prm):
    """The range trigger's window quantity at the known state (block ``base``): speed (m/s), or the vehicle's
    estimate of its Mach (-) or dynamic pressure (Pa) from its model atmosphere."""
    v = y[base + ly.Y_V]
    window = prm[ly.P_TRIGGER_WINDOW]
    if window == ly.WINDOW_SPEED:
        value = v
    elif window == ly.WINDOW_MACH:
        temperature = isothermal_temperature(prm[ly.P_HS], prm)
        value = v / math.sqrt(prm[ly.P_GAS_GAMMA] * prm[ly.P_GAS_CONSTANT] * temperature)
    else:
        rho = density(y[base + ly.Y_R] - prm[ly.P_R0], prm[ly.P_RHO0], prm[ly.P_HS], 1.0)
        value = 0.5 * rho * v * v
    return value


@njit
def trigger_terms(y, prm):
    """The range trigger's three terms at ``y``: (range to go - its range (m), window - top, window - low edge)."""
    base = ly.Y_NAV0 if prm[ly.P_NAV_ENABLED] != 0.0 else 0
    along, _ = target_coordinates(y[base + ly.Y_LON], y[base + ly.Y_LAT], prm)
    window = window_value(y, base, prm)
    return -along - prm[ly.P_RANGE_TO_GO], window - prm[ly.P_WINDOW_MAX], window - prm[ly.P_WINDOW_MIN]


@njit
def trigger_cause(y, prm):
    """Which term fired the trigger at ``y`` (its deploy state): an index of ``DEPLOY_CAUSES``."""
    if prm[ly.P_TRIGGER] == ly.TRIGGER_VELOCITY:
        cause = 0
    else:
        to_go, above_top, above_low = trigger_terms(y, prm)
        if above_low <= max(to_go, above_top):
            cause = 2  # the window's low edge came first
        elif to_go >= above_top:
            cause = 1  # the range, inside the window
        else:
            cause = 3  # the range was passed above the window: deployed at its top
    return cause


@njit
def trigger_value(y, prm):
    """The trigger's event function at state ``y``: positive before the parachute deploys, 0 where it does."""
    if prm[ly.P_TRIGGER] == ly.TRIGGER_VELOCITY:
        base = ly.Y_NAV0 if prm[ly.P_NAV_ENABLED] != 0.0 else 0
        value = y[base + ly.Y_V] - prm[ly.P_V_FINAL]
    else:
        to_go, above_top, above_low = trigger_terms(y, prm)
        value = min(max(to_go, above_top), above_low)
    return value
