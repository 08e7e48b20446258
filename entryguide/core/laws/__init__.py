"""The guidance laws the closed loop can fly, and the dispatch that reaches them.

``LAWS`` is the registry: one module per law (see :mod:`entryguide.core.laws.base`
for what a module provides).  A law's index is its position here; the Python
registry :mod:`entryguide.laws` names the laws for the config, the CLI and the
report.  The dispatchers below select the law's kernel by iterating over the
registry (``literal_unroll``), so the loop holds no branch on any law and every call
is a direct call.  The two the right-hand side makes at every stage (``law_command``,
``law_derivatives``) are inlined into it (measured 11 % less per run for both paper laws,
in alternating bursts on one core; the cold compile, 50-64 s against 49-54 s before the
inlining of the right-hand side, is not separable from the machine's drift).
"""
import math

from numba import literal_unroll

from entryguide._jit import njit
from entryguide.core.laws import apollo, eso, fnpeg, hgogl, linear_bank, nussbaum, open_loop, pd_drag, state_feedback

# the registry: a new law adds its module here
LAWS = (open_loop, linear_bank, hgogl, nussbaum, pd_drag, state_feedback, eso, apollo, fnpeg)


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


_COMMAND = tuple(m.command for m in LAWS)
_DERIVATIVES = tuple(getattr(m, "derivatives", _no_derivatives) for m in LAWS)
_ACTIVATE = tuple(getattr(m, "activate", _no_activation) for m in LAWS)
_CYCLE = tuple(getattr(m, "cycle", _ode_cycle) for m in LAWS)
_PROJECT = tuple(getattr(m, "project", _no_projection) for m in LAWS)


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
