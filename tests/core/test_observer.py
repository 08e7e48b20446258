"""The high-gain observer (Eq. 22) on its own: exact estimation error dynamics e' = (F0/eps) e."""
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from entryguide.core.observer import observer_derivatives

H1, H2, EPS = 2.0, 1.0, 0.425


def _observer_on_sine(t_end):
    """Observe x1 = sin t (so x2 = cos t, dx2/dt = -sin t supplied through f) from a wrong start."""

    def rhs(t, z):
        f = -math.sin(t)  # the model part of dx2/dt; D*'' = 0, g0 = 0
        return observer_derivatives(math.sin(t), z[0], z[1], f, 0.0, 0.0, 0.0, H1, H2, EPS)

    return solve_ivp(rhs, (0.0, t_end), [0.5, -1.0], rtol=1e-11, atol=1e-12, dense_output=True)


def test_estimate_converges_to_the_true_rate():
    sol = _observer_on_sine(10.0)
    x1_hat, x2_hat = sol.y[:, -1]
    assert abs(x1_hat - math.sin(10.0)) < 1e-8
    assert abs(x2_hat - math.cos(10.0)) < 1e-8


def test_error_follows_the_F0_over_eps_dynamics():
    """With an exact model the error e = x - x_hat solves e' = [[-h1/eps, 1], [-h2/eps^2, 0]] e (Eq. 22)."""
    sol = _observer_on_sine(3.0)
    a = np.array([[-H1 / EPS, 1.0], [-H2 / EPS**2, 0.0]])
    e0 = np.array([0.0 - 0.5, 1.0 - (-1.0)])  # x(0) - x_hat(0)
    for t in (0.5, 1.0, 2.0, 3.0):
        expected = expm(a * t) @ e0  # h1 = 2 h2 = 2: a double pole at -h1/(2 eps) (critically damped)
        x_hat = sol.sol(t)
        error = np.array([math.sin(t) - x_hat[0], math.cos(t) - x_hat[1]])
        np.testing.assert_allclose(error, expected, rtol=1e-6, atol=1e-9)
    assert np.all(np.real(np.linalg.eigvals(a)) < 0)  # F0 Hurwitz: h1 > 0, h2 > 0
