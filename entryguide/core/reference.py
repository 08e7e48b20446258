"""Time-indexed reference drag profile: interpolation of the tabulated D*(t)."""
from entryguide._jit import njit
from entryguide.core import layout as ly
from entryguide.core.hermite import hermite, hermite_slope


@njit
def _centred_slope(ref, k, col, h):
    """Slope of a tabulated column at node k by centred (one-sided at the ends) differences."""
    n = ref.shape[0]
    # one exit: numba cannot prune the reference counting of array arguments across several returns
    if k <= 0:
        slope = (ref[1, col] - ref[0, col]) / h
    elif k >= n - 1:
        slope = (ref[n - 1, col] - ref[n - 2, col]) / h
    else:
        slope = (ref[k + 1, col] - ref[k - 1, col]) / (2.0 * h)
    return slope


@njit(inline="always")
def reference_at(t, ref, ref_dt):
    """D*, dD*/dt, d2D*/dt2 and cos(sigma_ref) at time t (s).

    ``ref`` is tabulated on t_k = k ref_dt.  Every column is interpolated by a
    C1 cubic Hermite: D* with the tabulated dD*/dt as slope, dD*/dt with the
    tabulated d2D*/dt2, and d2D*/dt2 and the bank with centred-difference slopes
    (Catmull-Rom), so the closed loop's right-hand side stays smooth in t and RK4
    keeps its order.  Before t=0 the first values hold; after the end, D* and the
    bank hold their last values and the rates are zero (paper: D*(t)).
    """
    n = ref.shape[0]
    x = t / ref_dt
    i = int(x) if t > 0.0 else 0
    # one exit: numba cannot prune the reference counting of array arguments across several returns
    if t <= 0.0:
        drag, rate, accel, cos_bank = ref[0, ly.REF_DRAG], ref[0, ly.REF_DRAG_RATE], ref[0, ly.REF_DRAG_ACCEL], \
            ref[0, ly.REF_COS_BANK]
    elif i >= n - 1:
        drag, rate, accel, cos_bank = ref[n - 1, ly.REF_DRAG], 0.0, 0.0, ref[n - 1, ly.REF_COS_BANK]
    else:
        s = x - i
        h = ref_dt
        drag = hermite(ref[i, ly.REF_DRAG], ref[i + 1, ly.REF_DRAG], ref[i, ly.REF_DRAG_RATE],
                        ref[i + 1, ly.REF_DRAG_RATE], s, h)
        rate = hermite(ref[i, ly.REF_DRAG_RATE], ref[i + 1, ly.REF_DRAG_RATE], ref[i, ly.REF_DRAG_ACCEL],
                        ref[i + 1, ly.REF_DRAG_ACCEL], s, h)
        accel = hermite(ref[i, ly.REF_DRAG_ACCEL], ref[i + 1, ly.REF_DRAG_ACCEL],
                         _centred_slope(ref, i, ly.REF_DRAG_ACCEL, h), _centred_slope(ref, i + 1, ly.REF_DRAG_ACCEL, h),
                         s, h)
        cos_bank = hermite(ref[i, ly.REF_COS_BANK], ref[i + 1, ly.REF_COS_BANK],
                            _centred_slope(ref, i, ly.REF_COS_BANK, h), _centred_slope(ref, i + 1, ly.REF_COS_BANK, h),
                            s, h)
    return drag, rate, accel, cos_bank


@njit(inline="always")
def reference_rates(t, ref, ref_dt):
    """Time derivatives of the interpolated D* and d2D*/dt2 of :func:`reference_at` at t (s).

    Returns (d/dt of the interpolated D*, m/s^3; d/dt of the interpolated d2D*/dt2, m/s^5), the
    exact derivatives of the interpolants the closed loop flies (zero outside the table).
    """
    n = ref.shape[0]
    x = t / ref_dt
    i = int(x) if t > 0.0 else 0
    rate, jerk = 0.0, 0.0  # held values before the table and after its end
    if t > 0.0 and i < n - 1:  # one exit (see reference_at)
        s = x - i
        h = ref_dt
        rate = hermite_slope(ref[i, ly.REF_DRAG], ref[i + 1, ly.REF_DRAG], ref[i, ly.REF_DRAG_RATE],
                              ref[i + 1, ly.REF_DRAG_RATE], s, h)
        jerk = hermite_slope(ref[i, ly.REF_DRAG_ACCEL], ref[i + 1, ly.REF_DRAG_ACCEL],
                              _centred_slope(ref, i, ly.REF_DRAG_ACCEL, h),
                              _centred_slope(ref, i + 1, ly.REF_DRAG_ACCEL, h), s, h)
    return rate, jerk
