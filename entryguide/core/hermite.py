"""The one cubic Hermite interpolant of the core: value and time derivative on an interval of length h.

Used by the reference profile, the Apollo table, FNPEG's predictor end, the density-ratio profile
and the RK4 step's dense output (each with its own nodes and slopes).
"""
from entryguide._jit import njit


@njit
def hermite(p0, p1, m0, m1, s, h):
    """Cubic Hermite between p0 and p1 with slopes m0, m1 (per unit of the abscissa), s in [0, 1] of length h."""
    s2 = s * s
    s3 = s2 * s
    return (2.0 * s3 - 3.0 * s2 + 1.0) * p0 + (s3 - 2.0 * s2 + s) * h * m0 + (-2.0 * s3 + 3.0 * s2) * p1 + (s3 - s2) * h * m1


@njit
def hermite_slope(p0, p1, m0, m1, s, h):
    """Derivative of :func:`hermite` along the abscissa (per unit of it, not per unit of s), s in [0, 1]."""
    s2 = s * s
    return ((6.0 * s2 - 6.0 * s) * p0 + (3.0 * s2 - 4.0 * s + 1.0) * h * m0 + (-6.0 * s2 + 6.0 * s) * p1
            + (3.0 * s2 - 2.0 * s) * h * m1) / h
