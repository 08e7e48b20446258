"""Exponential atmosphere with an optional density-ratio profile, and inverse-square gravity (paper Eq. 7-8).

The plant's density is  rho = f_rho rho0 exp(-h / (f_hs hs)) q(h): the paper's exponential
model (Eq. 7) with its constant dispersion factor, a dispersed scale height, and a
multiplicative profile q(h) (a Gauss-Markov perturbation or a Mars-GRAM-style density
ratio, tabulated per run at the tail of the parameter vector; q = 1 without one).

The atmosphere states its own temperature, the one its density implies in hydrostatic balance: the
exponential's is isothermal, T = g0 hs / R; a profiled density's is integrated from it
(:func:`profile_temperatures`).  The speed of sound of the deploy box's Mach is taken from it.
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


@njit
def isothermal_temperature(scale_height, prm):
    """T = g0 hs / R: the temperature of an exponential atmosphere of scale height ``scale_height`` (m) in hydrostatic
    balance under the surface gravity g0 = mu / r0^2 (dp/dh = -rho g0, p = rho R T), K."""
    return gravity(prm[ly.P_R0], prm[ly.P_MU]) * scale_height / prm[ly.P_GAS_CONSTANT]


@njit
def plant_temperature(altitude, prm):
    """The flown atmosphere's own temperature at ``altitude`` (m), K: its profile's hydrostatic temperatures (linear
    between the nodes, :func:`profile_temperatures`), or, without a profile, the isothermal temperature of the plant's
    scale height f_hs hs."""
    if has_profile(prm) and prm[ly.P_ATM_TEMPERATURE] != 0.0:
        n = int(prm[ly.P_ATM_N])
        x = (altitude - prm[ly.P_ATM_H0]) / prm[ly.P_ATM_DH]
        base = ly.N_PARAM + n
        if x <= 0.0:
            temperature = prm[base]
        elif x >= n - 1:
            temperature = prm[base + n - 1]
        else:
            i = int(x)
            s = x - i
            temperature = (1.0 - s) * prm[base + i] + s * prm[base + i + 1]
    else:
        temperature = isothermal_temperature(prm[ly.P_HS] * prm[ly.P_HS_FACTOR], prm)
    return temperature


GAUSS_NODES = (-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831, 0.9061798459386640)
GAUSS_WEIGHTS = (0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665, 0.2369268850561891)


@njit
def profile_temperatures(prm, out):
    """The hydrostatic temperature of the run's profiled density at each of its nodes into ``out`` (n,), K.

    rho = c exp(-h / H) q(h) (H = f_hs hs, q the profile of :func:`profile_ratio`) in balance under g0:
    T(h_i) = g0 / (R rho(h_i)) * integral_{h_i}^inf rho dh, each node interval by 5-point Gauss-Legendre on q's
    own Hermite, above the top node q holding its last value (the integral's tail q_top H exp(-h_top / H)).
    With q = 1 this is the isothermal g0 H / R.
    """
    n = int(prm[ly.P_ATM_N])
    h0, dh = prm[ly.P_ATM_H0], prm[ly.P_ATM_DH]
    scale = prm[ly.P_HS] * prm[ly.P_HS_FACTOR]
    g0 = gravity(prm[ly.P_R0], prm[ly.P_MU])
    above = prm[ly.N_PARAM + n - 1] * scale  # the integral above the top node, over exp(-h_top / H)
    for i in range(n - 1, -1, -1):
        h = h0 + i * dh
        if i < n - 1:  # add this node interval's integral, all over exp(-h_i / H)
            part = 0.0
            for k in range(5):
                x = h + 0.5 * dh * (1.0 + GAUSS_NODES[k])
                q, _ = profile_ratio(x, prm)
                part += GAUSS_WEIGHTS[k] * q * math.exp(-(x - h) / scale)
            above = above * math.exp(-dh / scale) + 0.5 * dh * part
        q_here = prm[ly.N_PARAM + i]
        out[i] = g0 * above / (prm[ly.P_GAS_CONSTANT] * q_here)
