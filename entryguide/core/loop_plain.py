"""The closed loop of :mod:`entryguide.core.loop` without the features a run may not fly.

The same source, executed here with its compile-time switch ``FEATURES`` off: numba
drops the code of the sampled guidance, the bank actuator, the lateral logic and the
dense event placement of a density profile.  It flies a run that uses none of them
(:func:`entryguide.core.loop.features_flown` false; the paper's set-up) exactly as
:mod:`entryguide.core.loop` does, bit for bit, and compiles in about two thirds of the
time.  :func:`loop_for` picks the loop of a run or batch.
"""
import sys

from entryguide.core import loop as loop_full

_DOC = __doc__
FEATURES = False
exec(loop_full.__loader__.get_code(loop_full.__name__))  # loop.py's code (its bytecode cache), the switch preset
__doc__ = _DOC


def loop_for(prm_batch):
    """The loop module that flies every row of ``prm_batch`` (n, N_PARAM): this one if none flies a feature."""
    return loop_full if loop_full.features_flown(prm_batch) else sys.modules[__name__]
