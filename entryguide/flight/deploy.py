"""The parachute deploy: Mach in the flown atmosphere, the deploy box, and the deploy ellipse.

Mach is V over the speed of sound sqrt(gamma R T) of the flown atmosphere's own temperature at the
deploy altitude (the kernel's ``O_TEMPERATURE_FINAL``: the temperature its density implies in
hydrostatic balance, isothermal T = g0 hs / R for the exponential of Eq. 7, about 181 K for the
paper's hs = 9354.5 m; :mod:`entryguide.core.atmosphere`).  With it the paper's V_f = 503 m/s is Mach
2.37 at every altitude of the exponential atmosphere, outside MSL's Mach 2.2 limit; the NASA Glenn
temperature fit used before (227.6 K at 10 km, Mach 2.12) belongs to Glenn's own density, not to
this one (Glenn's pressure fit p = 0.699 exp(-0.00009 h) kPa would be hydrostatic only at 215 K).

The deploy ellipse: the 99 % (or any level) ellipse of the deploy points' along-track and crossrange
coordinates from their sample covariance and the chi-square quantile with two degrees of freedom,
-2 ln(1 - level); its semi-axes, orientation (of the major axis, from the along-track axis towards the
right, deg), area and the share of the runs inside it.
"""
from __future__ import annotations

import math

import numpy as np


def speed_of_sound_ms(temperature_k, gas_constant_jkgk: float, specific_heat_ratio: float):
    """sqrt(gamma R T), m/s (nan where the temperature is not positive)."""
    t = np.asarray(temperature_k, dtype=float)
    return np.where(t > 0.0, np.sqrt(specific_heat_ratio * gas_constant_jkgk * np.maximum(t, 0.0)), np.nan)


def in_box(box, mach, dynamic_pressure_pa, altitude_km, ok) -> np.ndarray:
    """Whether each run ended (status ok) inside ``box`` (a :class:`entryguide.config.model.DeployBox`)."""
    return (np.asarray(ok, bool) & (box.mach_min <= mach) & (mach <= box.mach_max)
            & (box.dynamic_pressure_min_pa <= dynamic_pressure_pa) & (dynamic_pressure_pa <= box.dynamic_pressure_max_pa)
            & (altitude_km >= box.altitude_min_km))


def chi2_2dof_quantile(level: float) -> float:
    """The ``level`` quantile of the chi-square distribution with two degrees of freedom, -2 ln(1 - level)."""
    return -2.0 * math.log1p(-level)


ELLIPSE_KEYS = ("ellipse_center_along_km", "ellipse_center_cross_km", "ellipse_semi_major_km", "ellipse_semi_minor_km",
                "ellipse_orientation_deg", "ellipse_area_km2", "ellipse_share_inside")


def deploy_ellipse(along_km, cross_km, level: float = 0.99) -> dict[str, float]:
    """The ``level`` ellipse of points (along, cross) in km: :data:`ELLIPSE_KEYS` (nan with fewer than 3 points).

    Centre the sample mean, shape the sample covariance C (ddof 1): the points x with
    (x - m)' C^-1 (x - m) <= chi2_2(level); semi-axes sqrt(chi2 lambda) of C's eigenvalues lambda.
    """
    x = np.column_stack([np.asarray(along_km, float), np.asarray(cross_km, float)])
    if len(x) < 3:
        return dict.fromkeys(ELLIPSE_KEYS, math.nan)
    centre = x.mean(axis=0)
    cov = np.cov(x, rowvar=False, ddof=1)
    values, vectors = np.linalg.eigh(cov)  # ascending
    k = chi2_2dof_quantile(level)
    major, minor = math.sqrt(k * max(values[1], 0.0)), math.sqrt(k * max(values[0], 0.0))
    direction = vectors[:, 1]
    orientation = math.degrees(math.atan2(direction[1], direction[0]))
    orientation = (orientation + 90.0) % 180.0 - 90.0  # an axis, not a direction: in (-90, 90]
    d = x - centre
    try:
        inside = float(np.mean(np.einsum("ij,jk,ik->i", d, np.linalg.inv(cov), d) <= k))
    except np.linalg.LinAlgError:  # all points on a line
        inside = math.nan
    return dict(zip(ELLIPSE_KEYS, (float(centre[0]), float(centre[1]), major, minor, orientation,
                                   math.pi * major * minor, inside)))
