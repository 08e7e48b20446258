"""The guidance laws the closed loop can fly, and the dispatch that reaches them.

``LAWS`` is the registry: one module per law (see :mod:`entryguide.core.laws.base`
for what a module provides).  A law's index is its position here; the Python
registry :mod:`entryguide.laws` names the laws for the config, the CLI and the
report.

The loop reaches a law only through the five dispatchers below (``law_command``, ...),
with the law's index as a compile-time literal (``numba.literally`` in
:func:`entryguide.core.loop.fly`): each dispatcher resolves to the law's own kernel
while numba compiles, so every law gets a loop of its own with direct calls and no
branch on the law, compiled the first time that law flies.  Under
``NUMBA_DISABLE_JIT=1`` the same dispatchers index ``KERNELS`` at run time.
"""
import math

from numba.core import errors, types
from numba.extending import overload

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


#: each law's kernels (command, derivatives, activate, cycle, project), in registry order
KERNELS = tuple((m.command, getattr(m, "derivatives", _no_derivatives), getattr(m, "activate", _no_activation),
                 getattr(m, "cycle", _ode_cycle), getattr(m, "project", _no_projection)) for m in LAWS)


def _kernel(law, slot: int):
    """Law ``law``'s kernel in ``slot``: under the JIT ``law`` must be a compile-time literal."""
    if isinstance(law, types.Literal):
        return KERNELS[law.literal_value][slot]
    if isinstance(law, types.Integer):  # not literal yet: ask numba to specialise on its value
        raise errors.RequireLiteralValue(f"the law index must be a literal, got {law}")
    return None


def law_command(law, t, y, meas, prm, tab, aux):
    """The cos(sigma) demand of law number ``law`` (before saturation), -."""
    return KERNELS[law][0](t, y, meas, prm, tab, aux)


def law_derivatives(law, t, y, meas, prm, tab, dy, aux):
    """The derivatives of law ``law``'s states into ``dy``."""
    KERNELS[law][1](t, y, meas, prm, tab, dy, aux)


def law_activate(law, t, y, meas, prm, tab, aux):
    """Reset law ``law``'s states as its feedback switches on."""
    KERNELS[law][2](t, y, meas, prm, tab, aux)


def law_cycle(law, t, y, meas, prm, tab, aux):
    """Law ``law``'s discrete update at a guidance-cycle instant: the demand to hold, or nan for an ODE law."""
    return KERNELS[law][3](t, y, meas, prm, tab, aux)


def law_project(law, y, prm):
    """Keep law ``law``'s states inside their bounds; True if they changed."""
    return KERNELS[law][4](y, prm)


@overload(law_command)
def _law_command(law, t, y, meas, prm, tab, aux):
    fn = _kernel(law, 0)
    return lambda law, t, y, meas, prm, tab, aux: fn(t, y, meas, prm, tab, aux)


@overload(law_derivatives)
def _law_derivatives(law, t, y, meas, prm, tab, dy, aux):
    fn = _kernel(law, 1)
    return lambda law, t, y, meas, prm, tab, dy, aux: fn(t, y, meas, prm, tab, dy, aux)


@overload(law_activate)
def _law_activate(law, t, y, meas, prm, tab, aux):
    fn = _kernel(law, 2)
    return lambda law, t, y, meas, prm, tab, aux: fn(t, y, meas, prm, tab, aux)


@overload(law_cycle)
def _law_cycle(law, t, y, meas, prm, tab, aux):
    fn = _kernel(law, 3)
    return lambda law, t, y, meas, prm, tab, aux: fn(t, y, meas, prm, tab, aux)


@overload(law_project)
def _law_project(law, y, prm):
    fn = _kernel(law, 4)
    return lambda law, y, prm: fn(y, prm)
