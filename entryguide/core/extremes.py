"""Constant-bank flights of the plant alone, for the per-draw bounds: an embedded Runge-Kutta pair with step control.

A bound flight is open loop, at a constant bank (0 or 180 deg), with no guidance cycle, actuator or
reversal: its right-hand side is the plant's alone (Eq. 4-8) and smooth.  So it is not flown by the
closed loop's fixed 0.2 s RK4 and event machinery but by the Dormand-Prince 5(4) pair (Dormand &
Prince, J. Comp. Appl. Math. 6, 1980) with the error control and the 4th-order continuous
extension of Hairer, Norsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed., Sec.
II.4-II.6 (their DOPRI5 code): the step grows to tens of seconds where the flight is smooth, and the
end at V_f (or on the ground) is located on the dense output.  A skip-out (above the interface) or
the time limit ends the flight at the step where it is seen, as in the closed loop.
"""
import math

import numpy as np

from entryguide._jit import njit
from entryguide.core import layout as ly
from entryguide.core.atmosphere import gravity
from entryguide.core.dynamics import aero_accelerations, plant_derivatives

# Dormand-Prince 5(4): nodes, stages, 5th-order weights (the 7th stage is FSAL) and the error weights b - b*
C2, C3, C4, C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
B1, B3, B4, B5, B6 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
E1, E3, E4, E5, E6, E7 = (71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0,
                          -1.0 / 40.0)
# dense output (Hairer's contd5)
D1, D3, D4, D5, D6, D7 = (-12715105075.0 / 11282082432.0, 87487479700.0 / 32700410799.0,
                          -10690763975.0 / 1880347072.0, 701980252875.0 / 199316789632.0,
                          -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0)
RTOL = 1e-9  #: relative tolerance of the step control
H_FIRST = 1.0  #: first step, s
H_MAX = 20.0  #: longest step, s
# absolute tolerances per plant state: r (m), lon, lat (rad), V (m/s), gamma, chi (rad), s (m)
ATOL = (1e-3, 1e-10, 1e-10, 1e-5, 1e-10, 1e-10, 1e-3)
N = ly.N_PLANT


@njit
def constant_bank_rhs(y, prm, cos_bank, sin_bank, dy):
    """The plant's derivatives at y with the bank held (cos_bank, sin_bank)."""
    drag, lift, _ = aero_accelerations(y[ly.Y_R], y[ly.Y_V], prm)
    g = gravity(y[ly.Y_R], prm[ly.P_MU])
    plant_derivatives(y, drag, lift, g, math.sin(y[ly.Y_GAMMA]), math.cos(y[ly.Y_GAMMA]), cos_bank, sin_bank, prm, dy)


@njit
def _dense(r1, r2, r3, r4, r5, i, theta):
    """Component i of the continuous extension at theta in [0, 1] of the step."""
    th1 = 1.0 - theta
    return r1[i] + theta * (r2[i] + th1 * (r3[i] + theta * (r4[i] + th1 * r5[i])))


@njit
def _locate(r1, r2, r3, r4, r5, i, level):
    """theta in [0, 1] where component i of the dense output crosses ``level`` (bisection, then secant)."""
    lo, hi = 0.0, 1.0
    f_lo = _dense(r1, r2, r3, r4, r5, i, lo) - level
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = _dense(r1, r2, r3, r4, r5, i, mid) - level
        if (f_mid > 0.0) == (f_lo > 0.0):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
        if hi - lo < 1e-13:
            break
    return 0.5 * (lo + hi)


@njit(allocates=True)
def fly_constant_bank(y0, prm, cos_bank, out):
    """Fly the plant from y0 (its first N_PLANT states, SI) at constant bank to V_f, the ground, a skip-out or
    the time limit.  ``out``: [status, t_end (s), then the N_PLANT final states]."""
    sin_bank = math.sin(math.acos(min(max(cos_bank, -1.0), 1.0)))
    y = np.empty(N)
    for i in range(N):
        y[i] = y0[i]
    y[ly.Y_R] += prm[ly.P_ENTRY_DR]  # entry-state dispersions, as the closed loop applies them
    y[ly.Y_V] += prm[ly.P_ENTRY_DV]
    y[ly.Y_GAMMA] += prm[ly.P_ENTRY_DGAMMA]
    y[ly.Y_HEADING] += prm[ly.P_ENTRY_DHEADING]
    r0 = prm[ly.P_R0]
    v_final = prm[ly.P_V_FINAL]
    t_max = prm[ly.P_T_MAX]
    h_interface = max(prm[ly.P_H_INTERFACE], y[ly.Y_R] - r0)
    k1, k2, k3, k4 = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    k5, k6, k7, yt, y1 = np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    r1, r2, r3, r4, r5 = np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    constant_bank_rhs(y, prm, cos_bank, sin_bank, k1)
    t = 0.0
    h = H_FIRST
    status = ly.STATUS_TIME_LIMIT
    for _ in range(100000):
        h = min(h, H_MAX)
        for i in range(N):
            yt[i] = y[i] + h * A21 * k1[i]
        constant_bank_rhs(yt, prm, cos_bank, sin_bank, k2)
        for i in range(N):
            yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
        constant_bank_rhs(yt, prm, cos_bank, sin_bank, k3)
        for i in range(N):
            yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        constant_bank_rhs(yt, prm, cos_bank, sin_bank, k4)
        for i in range(N):
            yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        constant_bank_rhs(yt, prm, cos_bank, sin_bank, k5)
        for i in range(N):
            yt[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
        constant_bank_rhs(yt, prm, cos_bank, sin_bank, k6)
        for i in range(N):
            y1[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        constant_bank_rhs(y1, prm, cos_bank, sin_bank, k7)
        err = 0.0
        finite = True
        for i in range(N):
            e = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
            scale = ATOL[i] + RTOL * max(abs(y[i]), abs(y1[i]))
            err += (e / scale) ** 2
            finite = finite and math.isfinite(y1[i])
        err = math.sqrt(err / N)
        if not finite or not math.isfinite(err):
            if h < 1e-6:
                status = ly.STATUS_NONFINITE
                break
            h *= 0.2
            continue
        if err > 1.0:  # rejected: a smaller step
            h *= max(0.2, 0.9 * err ** -0.2)
            continue
        # accepted: events inside the step are located on the continuous extension
        event = -1
        if y1[ly.Y_V] <= v_final:
            event = 0
        if y1[ly.Y_R] <= r0:
            event = 1 if event < 0 else event
        if event >= 0:
            for i in range(N):
                ydiff = y1[i] - y[i]
                bspl = h * k1[i] - ydiff
                r1[i] = y[i]
                r2[i] = ydiff
                r3[i] = bspl
                r4[i] = ydiff - h * k7[i] - bspl
                r5[i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i])
            theta_v = _locate(r1, r2, r3, r4, r5, ly.Y_V, v_final) if y1[ly.Y_V] <= v_final else 2.0
            theta_r = _locate(r1, r2, r3, r4, r5, ly.Y_R, r0) if y1[ly.Y_R] <= r0 else 2.0
            theta = min(theta_v, theta_r)
            status = ly.STATUS_OK if theta_v <= theta_r else ly.STATUS_GROUND
            for i in range(N):
                y[i] = _dense(r1, r2, r3, r4, r5, i, theta)
            t += theta * h
            break
        for i in range(N):
            y[i] = y1[i]
            k1[i] = k7[i]  # first same as last
        t += h
        if y[ly.Y_R] - r0 > h_interface:
            status = ly.STATUS_SKIP_OUT
            break
        if t > t_max:
            status = ly.STATUS_TIME_LIMIT
            break
        h *= min(5.0, max(0.2, 0.9 * err ** -0.2)) if err > 0.0 else 5.0
    out[0] = status
    out[1] = t
    for i in range(N):
        out[2 + i] = y[i]


@njit(allocates=True)
def fly_constant_bank_batch(y0, prm_batch, cos_bank, out_batch):
    """:func:`fly_constant_bank` for every row of ``prm_batch``; results into ``out_batch`` (n, 2 + N_PLANT)."""
    for j in range(prm_batch.shape[0]):
        fly_constant_bank(y0, prm_batch[j], cos_bank, out_batch[j])
