"""Building blocks of the drag-tracking laws: the virtual control (Eq. 23), tanh and sat (Eq. 15, 17),
the Nussbaum function and control law (Lemma 1, Eq. 19, 24).

Each function works on plain floats; the law modules of :mod:`entryguide.core.laws`
combine them.
"""
import math

from entryguide._jit import njit
from entryguide.core.drag import control_gain_g0_rate, drag_accel_f_rate, drag_rate_p


@njit
def nussbaum_gain(x):
    """N(X) = exp(X^2) cos(pi X / 2), the even Nussbaum-type function (Lemma 1)."""
    # exp is capped just below float overflow so that pure-Python execution
    # (NUMBA_DISABLE_JIT=1) overflows to inf like the compiled code instead of raising.
    return math.exp(min(x * x, 709.0)) * math.cos(0.5 * math.pi * x)


@njit
def smooth_input(u):
    """g(u) = tanh(u), the smooth approximation of sat(u) (Eq. 17)."""
    return math.tanh(u)


@njit
def smooth_input_slope(u):
    """dg/du = 4 / (e^u + e^-u)^2 = 1 - tanh(u)^2, in (0, 1]."""
    return smooth_input_slope_from(smooth_input(u))


@njit
def smooth_input_slope_from(g_u):
    """dg/du from g(u) = tanh(u) itself, 1 - g^2 (one tanh serves both), in (0, 1]."""
    return 1.0 - g_u * g_u


@njit
def saturation(u):
    """sat(u) = cos(sigma) clipped to [-1, 1], i.e. sigma in [0, 180] deg (Eq. 15)."""
    if u > 1.0:
        return 1.0
    if u < -1.0:
        return -1.0
    return u


@njit
def virtual_control_gstar(f, drag_accel_ref, g0, x0, x1, x2_hat, alpha1, alpha2, alpha3, eps0):
    """g*, the output-feedback virtual control with the integral term (Eq. 23), -."""
    return (
        -f
        + drag_accel_ref
        - alpha3 / eps0**3 * x0
        - alpha2 / eps0**2 * x1
        - alpha1 / eps0 * x2_hat
    ) / g0


@njit
def nussbaum_law(u, nuss_x, gstar, gstar_rate, g0, drag, dgstar_dx1, tau, gamma_x, k, damping_cap, nuss_x_max):
    """The Nussbaum control law (Eq. 24) driving the auxiliary system (Eq. 19).

    Parameters
    ----------
    u, nuss_x : auxiliary state u and Nussbaum argument X, -
    gstar : virtual control g* (Eq. 23), -
    gstar_rate : dg*/dt, from the derivative filter or :func:`gstar_derivatives`, 1/s
    g0, drag : Eq. (14) gain, m/s^4, and sensed drag, m/s^2
    dgstar_dx1 : dg*/dx1 of the damping term, s^2/m (filter: -alpha2 / (eps0^2 g0); analytic: exact)
    tau, gamma_x, k : Eq. (19), (24) constants
    damping_cap : upper bound on the damping gain 1/2 (dg*/dx1 D)^2, 1/s (inf: paper-literal)
    nuss_x_max : projection bound on |X| (inf: paper-literal)

    Returns
    -------
    (du/dt, dX/dt)

    Notes
    -----
    G (defined after Eq. 24) is  1/2 g0^2 g~ + 1/2 g~ (dg*/dx1 D)^2 - dg*/dt: the sum of the
    partial derivatives of g* the paper lists (t, x0, x1 through p, x2_hat) is the total
    derivative dg*/dt along the flight.  The Young's-inequality term is written with g~ to the
    first power, which is what the proof's V_c derivative needs (g~ G must contain
    1/2 g~^2 (dg*/dx1 D)^2); the paper prints 1/2 ||g~ dg*/dx1 D||^2, one power too many.
    """
    g_u = smooth_input(u)
    slope = smooth_input_slope_from(g_u)
    g_err = g_u - gstar  # g~ = g - g*
    damping = 0.5 * (dgstar_dx1 * drag) ** 2
    if damping > damping_cap:
        damping = damping_cap
    big_g = 0.5 * g0 * g0 * g_err + damping * g_err - gstar_rate  # G(D, t), after Eq. (24)
    u_bar = slope * u / tau - big_g - k * g_err  # Eq. (24b)
    x_eff = min(max(nuss_x, -nuss_x_max), nuss_x_max)  # projection inside RK4 stages
    u_c = tau * nussbaum_gain(x_eff) * u_bar  # Eq. (24a)
    du = (-u + u_c) / tau  # Eq. (19)
    dx = gamma_x * u_bar * g_err  # Eq. (24a), adaptation of X
    # projection of X onto [-x_max, x_max]: stop the adaptation at the bound
    if (nuss_x >= nuss_x_max and dx > 0.0) or (nuss_x <= -nuss_x_max and dx < 0.0):
        dx = 0.0
    return du, dx


@njit
def gstar_derivatives(drag, lift, speed, gamma, radius, gravity_acc, scale_height, cos_bank, f, g0, gstar, x1,
                      x2_hat_rate, drag_rate_ref, drag_jerk_ref, alpha1, alpha2, alpha3, eps0):
    """Exact dg*/dx1 and dg*/dt of Eq. (23) from measured quantities, by the chain rule (no filter).

    Parameters
    ----------
    drag, lift : sensed D and L, m/s^2 (L/D is constant for constant plant factors)
    speed, gamma, radius, gravity_acc : v (m/s), flight-path angle (rad), r (m), g (m/s^2)
    scale_height : hs, m
    cos_bank : applied cos(sigma), -
    f, g0 : Eq. (14) terms at this point, m/s^4
    gstar : g* of Eq. (23) at this point, -
    x1 : drag error D - D*, m/s^2 (its integral x0 has x0' = x1)
    x2_hat_rate : dx2_hat/dt, the observer's own right-hand side (Eq. 22b), m/s^4
    drag_rate_ref, drag_jerk_ref : d/dt of the interpolated D* (m/s^3) and of d2D*/dt2 (m/s^5)
    alpha1, alpha2, alpha3, eps0 : Eq. (23) coefficients, -, and gain constant, s

    Returns
    -------
    (dg*/dx1, s^2/m: the partial at fixed t, x0, x2_hat, including the dependence of f and g0
    on D = x1 + D*;  dg*/dt, 1/s: the total derivative along the flight)

    Notes
    -----
    The rates of the measured states come from Eq. (4) (v' = -D - g sin(gamma), r' = v sin(gamma),
    gamma' with the applied bank), g' = -2 g r'/r, and D' = p (Eq. 13: exact for constant C_D and
    constant density and C_D factors, as in Table 2; the uncertainty term delta D of Eq. 13 is what
    the proof's Young's term covers).  dg*/dt = (N' - g* g0')/g0 with N the bracket of Eq. (23).
    """
    v, r, g = speed, radius, gravity_acc
    sg = math.sin(gamma)
    cg = math.cos(gamma)
    v_rate = -drag - g * sg  # Eq. (4d)
    r_rate = v * sg  # Eq. (4a)
    gamma_rate = lift * cos_bank / v - (g / v - v / r) * cg  # Eq. (4e)
    g_rate = -2.0 * g * r_rate / r  # from Eq. (8)
    d_rate = drag_rate_p(drag, v, gamma, g, scale_height)  # Eq. (13)
    l_rate = lift / drag * d_rate
    f_d = drag_accel_f_rate(drag, v, gamma, r, g, scale_height, 1.0, 0.0, 0.0, 0.0, 0.0)
    g0_d = control_gain_g0_rate(drag, lift, v, gamma, g, scale_height, 1.0, lift / drag, 0.0, 0.0, 0.0)
    f_t = drag_accel_f_rate(drag, v, gamma, r, g, scale_height, d_rate, v_rate, gamma_rate, r_rate, g_rate)
    g0_t = control_gain_g0_rate(drag, lift, v, gamma, g, scale_height, d_rate, l_rate, v_rate, gamma_rate, g_rate)
    c1 = alpha1 / eps0
    c2 = alpha2 / (eps0 * eps0)
    c3 = alpha3 / (eps0 * eps0 * eps0)
    dgstar_dx1 = (-f_d - c2 - gstar * g0_d) / g0
    bracket_rate = -f_t + drag_jerk_ref - c3 * x1 - c2 * (d_rate - drag_rate_ref) - c1 * x2_hat_rate
    return dgstar_dx1, (bracket_rate - gstar * g0_t) / g0
