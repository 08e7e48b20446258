"""High-gain observer of the drag-error rate (paper Eq. 22)."""
from entryguide._jit import njit


@njit
def observer_derivatives(x1, x1_hat, x2_hat, f, drag_accel_ref, g0, g_input, h1, h2, eps):
    """Right-hand side of the observer, Eq. (22).

    Parameters
    ----------
    x1 : measured drag error D - D*, m/s^2
    x1_hat, x2_hat : observer states, m/s^2 and m/s^3
    f, g0 : drag-dynamics terms of Eq. (14), m/s^4
    drag_accel_ref : d2D*/dt2, m/s^4
    g_input : the input the observer assumes, g(u) or cos(sigma), -
    h1, h2 : observer coefficients (F0 Hurwitz), -
    eps : observer gain constant, s

    Returns
    -------
    (dx1_hat/dt, dx2_hat/dt)
    """
    innovation = x1 - x1_hat
    dx1_hat = x2_hat + h1 / eps * innovation  # Eq. (22a)
    dx2_hat = f - drag_accel_ref + g0 * g_input + h2 / (eps * eps) * innovation  # Eq. (22b)
    return dx1_hat, dx2_hat
