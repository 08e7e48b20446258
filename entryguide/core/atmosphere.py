"""Exponential atmosphere and inverse-square gravity (paper Eq. 7-8)."""
import math

from entryguide._jit import njit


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
