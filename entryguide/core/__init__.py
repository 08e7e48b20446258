"""Compiled core: numba kernels on plain float64 scalars and preallocated arrays.

Nothing in this package allocates inside the integration step loop, uses
pandas or dataclasses, or raises: kernels report outcomes as integer status
codes (see :mod:`entryguide.core.layout`).
"""
