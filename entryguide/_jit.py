"""The one place that owns the numba decorator policy.

Every kernel in :mod:`entryguide.core` is compiled with ``njit`` from here:
no-python mode, on-disk cache (so the compile cost is paid once per machine and
worker processes load the cached machine code), no fast-math (IEEE semantics,
so NaN detection and results are reproducible), and ``nogil``.

Setting ``NUMBA_DISABLE_JIT=1`` runs every kernel as plain Python, which is how
the fast tests give Python coverage of the kernels.
"""
from __future__ import annotations

import numba

__all__ = ["njit"]


def njit(func):
    """Compile ``func`` with the project's numba policy (cache, no fastmath, nogil)."""
    return numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")(func)
