"""The guidance laws the closed loop can fly, and the dispatch that reaches them.

``MODULES`` is the registry: one module per law, each ending with ``LAW = Law(...)``
(:mod:`entryguide.core.laws.base`); adding a law is adding its module's name here.  A law's
index is its position; ``LAWS`` holds the validated specifications (an error at import names
the law and the field at fault).  The Python registry :mod:`entryguide.laws` names the laws
for the config, the CLI and the report.  The dispatchers below select the law's kernel by
iterating over the registry (``literal_unroll``), so the loop holds no branch on any law and
every call is a direct call.  The two the right-hand side makes at every stage
(``law_command``, ``law_derivatives``) are inlined into it.
"""
import importlib
import math

from numba import literal_unroll

from entryguide._jit import njit
from entryguide.core.laws.base import validate

# the registry: a new law adds its module's name here (the laws flown by default first)
MODULES = ("nussbaum", "hgogl", "open_loop", "linear_bank", "pd_drag", "state_feedback", "eso", "apollo", "fnpeg", "fnpeg_adaptive")
LAWS = tuple(validate(importlib.import_module(f"{__name__}.{name}")) for name in MODULES)


@njit
def _no_derivatives(t, y, meas, prm, tab, dy, aux):
    return


@njit
def _no_activation(t, y, meas, prm, tab, aux):
    return


@njit
def _ode_cycle(t, y, meas, prm, tab, aux):
    return math.nan


@njit
def _no_projection(y, prm):
    return False


_COMMAND = tuple(law.command for law in LAWS)
_DERIVATIVES = tuple(law.derivatives or _no_derivatives for law in LAWS)
_ACTIVATE = tuple(law.activate or _no_activation for law in LAWS)
_CYCLE = tuple(law.cycle or _ode_cycle for law in LAWS)
_PROJECT = tuple(law.project or _no_projection for law in LAWS)


@njit(inline="always")
def law_command(law, t, y, meas, prm, tab, aux):
    """The cos(sigma) demand of law number ``law`` (before saturation), -."""
    demand = math.nan
    i = 0
    for fn in literal_unroll(_COMMAND):
        if i == law:
            demand = fn(t, y, meas, prm, tab, aux)
        i += 1
    return demand


@njit(inline="always")
def law_derivatives(law, t, y, meas, prm, tab, dy, aux):
    """The derivatives of law ``law``'s states into ``dy``."""
    i = 0
    for fn in literal_unroll(_DERIVATIVES):
        if i == law:
            fn(t, y, meas, prm, tab, dy, aux)
        i += 1


@njit
def law_activate(law, t, y, meas, prm, tab, aux):
    """Reset law ``law``'s states as its feedback switches on."""
    i = 0
    for fn in literal_unroll(_ACTIVATE):
        if i == law:
            fn(t, y, meas, prm, tab, aux)
        i += 1


@njit
def law_cycle(law, t, y, meas, prm, tab, aux):
    """Law ``law``'s discrete update at a guidance-cycle instant: the demand to hold, or nan for an ODE law."""
    demand = math.nan
    i = 0
    for fn in literal_unroll(_CYCLE):
        if i == law:
            demand = fn(t, y, meas, prm, tab, aux)
        i += 1
    return demand


@njit
def law_project(law, y, prm):
    """Keep law ``law``'s states inside their bounds; True if they changed."""
    changed = False
    i = 0
    for fn in literal_unroll(_PROJECT):
        if i == law:
            changed = fn(y, prm)
        i += 1
    return changed
