"""Point-mass entry dynamics over a spherical planet (paper Eq. 4-6), non-rotating unless ``P_OMEGA`` is set.

With a rotation rate Omega the states stay planet-relative (r, longitude, latitude, the relative
speed V, flight-path angle and heading of the relative velocity) and Eq. (4) gains the Coriolis
and centripetal terms of the rotating frame (Vinh, Busemann & Culp, *Hypersonic and Planetary
Entry Flight Mechanics*, 1980, Ch. 2; in Lu, "Entry guidance: a unified method", JGCD 37(3), 2014,
Eq. 1-6): :func:`rotation_terms`.  Drag and lift act on the relative velocity.
"""
import math

from entryguide._jit import njit
from entryguide.core import layout as ly
from entryguide.core.atmosphere import density, has_profile, profile_ratio


@njit
def model_drag(radius, speed, prm, density_ratio):
    """Drag of the nominal vehicle in the nominal atmosphere scaled by ``density_ratio`` (Eq. 6b, 7), m/s^2.

    D = rho v^2 / (2 B) with rho = density_ratio rho0 exp(-h/hs) and the nominal B.
    """
    rho = density(radius - prm[ly.P_R0], prm[ly.P_RHO0], prm[ly.P_HS], density_ratio)
    return 0.5 * rho * speed * speed / prm[ly.P_BALLISTIC]


@njit
def plant_density(radius, prm):
    """Density of the (dispersed) plant's atmosphere (Eq. 7 times the profile q(h)), kg/m^3, and q'/q, 1/m.

    rho = f_rho rho0 exp(-h / (f_hs hs)) q(h): the dispersions scale the density and the scale
    height, and the run's density-ratio profile q(h) multiplies it (q = 1, q'/q = 0 without one).
    """
    altitude = radius - prm[ly.P_R0]
    q, dq = 1.0, 0.0
    if has_profile(prm):  # no call without one
        q, dq = profile_ratio(altitude, prm)
    rho = density(altitude, prm[ly.P_RHO0], prm[ly.P_HS] * prm[ly.P_HS_FACTOR], prm[ly.P_DENSITY_FACTOR]) * q
    return rho, dq / q


@njit
def drag_and_lift(rho, speed, prm):
    """Drag and lift accelerations of the (dispersed) plant at density ``rho`` (Eq. 6), m/s^2.

    D = rho v^2 / (2 B) with B = m/(C_D S); dispersions scale m, C_L and C_D.
    """
    drag = 0.5 * rho * speed * speed / prm[ly.P_BALLISTIC] * prm[ly.P_CD_FACTOR] / prm[ly.P_MASS_FACTOR]
    lift = drag * prm[ly.P_LOD] * prm[ly.P_CL_FACTOR] / prm[ly.P_CD_FACTOR]
    return drag, lift


@njit
def aero_accelerations(radius, speed, prm):
    """Drag and lift accelerations of the (dispersed) plant (Eq. 6), m/s^2, and d ln(q)/dh, 1/m.

    D = rho v^2 / (2 B) with B = m/(C_D S); dispersions scale m, rho, C_L, C_D, the
    scale height, and the density-ratio profile q(h).  Returns (D, L, q'/q): the
    profile's part of d ln(rho)/dh (the exponential's is -1/(f_hs hs)).
    """
    rho, dlnq_dh = plant_density(radius, prm)
    drag, lift = drag_and_lift(rho, speed, prm)
    return drag, lift, dlnq_dh


@njit
def aero_loads(radius, speed, prm):
    """Loads of the (dispersed) plant: sensed deceleration sqrt(D^2 + L^2) (m/s^2), dynamic pressure rho V^2/2 (Pa)
    and the stagnation-point convective heat rate of Sutton & Graves (1971), k sqrt(rho / r_n) V^3 (W/m^2)."""
    rho, _ = plant_density(radius, prm)  # one density for the three
    drag, lift = drag_and_lift(rho, speed, prm)
    heat = prm[ly.P_HEATING_K] * math.sqrt(rho / prm[ly.P_NOSE_RADIUS]) * speed * speed * speed
    return math.sqrt(drag * drag + lift * lift), 0.5 * rho * speed * speed, heat


@njit
def longitudinal_derivatives(r, v, cg, sg, drag, lift, cos_bank, g, r0):
    """(dr, dv, dgamma, ds)/dt of Eq. (4a), (4d), (4e) and (5), given cos and sin of gamma; SI.

    The longitudinal motion does not depend on the lateral states: an on-board
    predictor of downrange integrates these alone.
    """
    dr = v * sg  # Eq. (4a)
    dv = -drag - g * sg  # Eq. (4d)
    dgam = lift * cos_bank / v - (g / v - v / r) * cg  # Eq. (4e)
    ds = v * r0 * cg / r  # Eq. (5), positive along track
    return dr, dv, dgam, ds


@njit
def rotation_terms(r, lat, v, sin_gam, cos_gam, chi, omega):
    """Coriolis and centripetal terms of Eq. (4d-f) on a planet rotating at ``omega`` (rad/s): (dV, dgamma, dchi)/dt.

    dV     += Omega^2 r cos(phi) (sin(gamma) cos(phi) - cos(gamma) sin(phi) cos(chi))
    dgamma += 2 Omega cos(phi) sin(chi) + Omega^2 r cos(phi) (cos(gamma) cos(phi) + sin(gamma) cos(chi) sin(phi)) / V
    dchi   += -2 Omega (tan(gamma) cos(chi) cos(phi) - sin(phi)) + Omega^2 r sin(phi) cos(phi) sin(chi) / (V cos(gamma))

    with phi the latitude and chi the heading from north, clockwise (Vinh et al. 1980; Lu 2014, Eq. 4-6).
    """
    s_lat = math.sin(lat)
    c_lat = math.cos(lat)
    s_chi = math.sin(chi)
    c_chi = math.cos(chi)
    w2r = omega * omega * r
    dv = w2r * c_lat * (sin_gam * c_lat - cos_gam * s_lat * c_chi)
    dgam = 2.0 * omega * c_lat * s_chi + w2r * c_lat * (cos_gam * c_lat + sin_gam * c_chi * s_lat) / v
    dchi = (-2.0 * omega * (sin_gam / cos_gam * c_chi * c_lat - s_lat)
            + w2r * s_lat * c_lat * s_chi / (v * cos_gam))
    return dv, dgam, dchi


@njit
def plant_derivatives(y, drag, lift, g, sin_gam, cos_gam, cos_bank, sin_bank, prm, dy, at=0):
    """Eq. (4) plus the downrange rate ds/dt = v r0 cos(gamma)/r (Eq. 5, counted positive).

    Writes the N_PLANT derivatives into ``dy``; ``y`` in SI units and radians; ``drag``,
    ``lift``, ``g`` (Eq. 8) in m/s^2 and ``sin_gam``, ``cos_gam`` of y's flight-path angle,
    as :func:`entryguide.core.loop.plant_truth` gives them.  ``at``: the first slot of the block
    (0: the plant; :data:`~entryguide.core.layout.Y_NAV0`: the navigated state, which obeys the same equations).
    """
    r = y[at + ly.Y_R]
    lat = y[at + ly.Y_LAT]
    v = y[at + ly.Y_V]
    chi = y[at + ly.Y_HEADING]
    cg = cos_gam
    sg = sin_gam
    sc = math.sin(chi)
    dr, dv, dgam, ds = longitudinal_derivatives(r, v, cg, sg, drag, lift, cos_bank, g, prm[ly.P_R0])
    dy[at + ly.Y_R] = dr
    dy[at + ly.Y_LON] = v * cg * sc / (r * math.cos(lat))  # Eq. (4b)
    dy[at + ly.Y_LAT] = v * cg * math.cos(chi) / r  # Eq. (4c)
    dy[at + ly.Y_V] = dv
    dy[at + ly.Y_GAMMA] = dgam
    dy[at + ly.Y_HEADING] = lift * sin_bank / (v * cg) + v * cg * sc * math.tan(lat) / r  # Eq. (4f)
    dy[at + ly.Y_S] = ds
    omega = prm[ly.P_OMEGA]
    if omega != 0.0:  # a rotating planet (the paper's is not: its arithmetic is untouched)
        dv_rot, dgam_rot, dchi_rot = rotation_terms(r, lat, v, sg, cg, chi, omega)
        dy[at + ly.Y_V] += dv_rot
        dy[at + ly.Y_GAMMA] += dgam_rot
        dy[at + ly.Y_HEADING] += dchi_rot
