"""``fnpeg-adaptive``: FNPEG with an on-line identification of the density ratio in altitude.

Its kernels, parameters and slots are in :mod:`~entryguide.laws.fnpeg_adaptive.kernels`; this module is its
specification, registered under the ``entryguide.laws`` entry-point group (``pyproject.toml``).  Its page is
``README.md`` beside this file.
"""
from entryguide.laws import fnpeg
from entryguide.laws.fnpeg_adaptive.kernels import DIAGNOSTICS, PARAMETERS, STATES, cycle
from entryguide.plugin.law import Law

LAW = Law(
    name="fnpeg-adaptive",
    label="FNPEG, density shape identified",
    source="Lu (2014) FNPEG (predictor, corrector, filters) with an on-line estimate of the drag ratio in altitude: "
           "scale-height trend and Gauss-Markov shape (this work)",
    command=fnpeg.command,
    feedback=False,
    cycle_parameter="cycle_s",
    monitor="fnpeg_adaptive_predictions",  # runs.parquet: predictions over the flight
    cycle=cycle,
    parameters=PARAMETERS,
    states=STATES,
    diagnostics=DIAGNOSTICS,
    derived_default=fnpeg.derived_default,
    reading=("fnpeg's predictor (the plant's model) with the drag ratio identified in altitude (a scale-height "
             "trend and a Gauss-Markov shape, its defaults the uncertainty model of configs/mars-realistic-fixed-vf.toml); "
             "under constant factors it flies like fnpeg, and where the density has no shape it does worse than "
             "fnpeg (entryguide/laws/fnpeg_adaptive/README.md)."),
    order=8,
)
