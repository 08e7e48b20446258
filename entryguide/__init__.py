"""entryguide: Monte Carlo campaigns for drag-tracking entry guidance (Yan, He & Wei).

The Python API (what the ``entryguide`` command runs; see :mod:`entryguide.api`):

* :func:`fly` one entry: terminal values and, on request, the trajectory;
* :func:`run_campaign`: a paired Monte Carlo campaign into a folder (local worker
  processes or a Dask cluster); returns a :class:`Campaign` (``runs``, ``summary``);
* :func:`compare_laws`: a campaign with its nominal flights, equal tuning and report;
* :func:`open_campaign`: a campaign folder; :func:`build_report`: its report;
  :func:`analyse_sensitivity`: which dispersion drives which miss;
* :func:`list_laws`: the guidance laws; :func:`design_reference`: the reference profile.

Errors are :class:`Error` (:class:`ConfigError`, :class:`CampaignError`,
:class:`OutputError`).  Importing the package imports neither numba nor Dask: they
load when a function needs them.
"""
import importlib

from entryguide.errors import CampaignError, CampaignInterrupted, ConfigError, Error, OutputError
from entryguide.provenance import __version__  # written at build time from the git revision (setuptools-scm)

_API = ("fly", "run_campaign", "compare_laws", "open_campaign", "build_report", "analyse_sensitivity", "list_laws",
        "design_reference")
#: the classes the functions return, by the module that defines them
_CLASSES = {"Campaign": "entryguide.campaign.handle", "LawInfo": "entryguide.plugin.registry",
            "Flight": "entryguide.flight.simulate"}

__all__ = ["__version__", *_API, *_CLASSES, "Error", "ConfigError", "CampaignError", "OutputError",
           "CampaignInterrupted"]


def __getattr__(name):  # lazy: importing the package imports no numba, pandas or Dask
    if name in _API:
        return getattr(importlib.import_module("entryguide.api"), name)
    if name in _CLASSES:
        return getattr(importlib.import_module(_CLASSES[name]), name)
    raise AttributeError(f"module 'entryguide' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
