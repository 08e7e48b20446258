"""Exponential atmosphere with an optional density-ratio profile, and inverse-square gravity (paper Eq. 7-8).

The plant's density is  rho = f_rho rho0 exp(-h / (f_hs hs)) q(h): the paper's exponential
model (Eq. 7) with its constant dispersion factor, a dispersed scale height, and a
multiplicative profile q(h) (a Gauss-Markov perturbation or a Mars-GRAM-style density
ratio, tabulated per run at the tail of the parameter vector; q = 1 without one).
"""

import math

from entryguide._jit import njit
from entryguide.core import layout as ly
from entryguide.core.hermite import hermite, hermite_slope


@njit
def density(altitude, rho0, scale_height, density_factor):
    """Atmospheric density rho = f_rho rho0 exp(-h/hs) (Eq. 7), kg/m^3.

    The dispersion enters multiplicatively (Delta rho = (f_rho - 1) rho0 e^(-h/hs)).
    """
    return density_factor * rho0 * math.exp(-altitude / scale_height)


@njit
def gravity(radius, mu):
    """Gravitational acceleration g = mu / r^2 (Eq. 8), m/s^2."""
    return mu / (radius * radius)


@njit(inline="always")
def has_profile(prm):
    """Whether the run carries a density-ratio profile (at least two nodes at the tail of prm)."""
    return prm[ly.P_ATM_N] >= 2.0


@njit
def profile_ratio(altitude, prm):
    """q(h) and dq/dh of the run's density-ratio profile (1, 0 without one), -, 1/m.

    C1 cubic Hermite through the nodes prm[N_PARAM + i] at h_i = h0 + i dh with
    centred-difference slopes, so the plant's right-hand side stays smooth for RK4;
    beyond the ends the end values hold.
    """
    n = int(prm[ly.P_ATM_N])
    q = 1.0
    dq = 0.0
    if has_profile(prm):
        h0 = prm[ly.P_ATM_H0]
        dh = prm[ly.P_ATM_DH]
        x = (altitude - h0) / dh
        base = ly.N_PARAM
        if x <= 0.0:
            q = prm[base]
        elif x >= n - 1:
            q = prm[base + n - 1]
        else:
            i = int(x)
            s = x - i
            p0 = prm[base + i]
            p1 = prm[base + i + 1]
            m0 = (p1 - prm[base + max(i - 1, 0)]) / (1.0 + (i > 0))  # per node spacing
            m1 = (prm[base + min(i + 2, n - 1)] - p0) / (1.0 + (i + 2 <= n - 1))
            q = hermite(p0, p1, m0, m1, s, 1.0)  # in node units: the slopes are per node spacing
            dq = hermite_slope(p0, p1, m0, m1, s, 1.0) / dh
    return q, dq
