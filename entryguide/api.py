"""The Python API: fly one entry, run or open a campaign, compare laws, build a report, list the laws.

What the ``entryguide`` command runs; arguments in user units, the unit in the name; bad input raises an
:class:`entryguide.Error` naming the keyword argument and what is allowed.  Every function delegates to the
package that owns the work.  ``import entryguide`` loads this module on first use (numba with it); what a
campaign, a comparison or a report needs beside (pandas, pyarrow, matplotlib, Dask) loads in the function
that needs it, so that a single flight starts without them (a measured start-up cost).
"""
from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Sequence

from entryguide.campaign.backends import check_backend
from entryguide.config.parse import as_config, check_factors
from entryguide.flight.reference import build_reference
from entryguide.flight.simulate import check_bank, fly_entry
from entryguide.plugin import registry
from entryguide.provenance import python_command

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

    from entryguide.campaign.handle import Campaign
    from entryguide.config.model import Config
    from entryguide.flight.reference import Reference
    from entryguide.flight.simulate import Flight
    from entryguide.plugin.registry import LawInfo
PathLike = str | os.PathLike
_IGNORE = lambda message: None  # noqa: E731 - messages nobody asked for (no ``log``); warnings still warn


def list_laws() -> list["LawInfo"]:
    """The guidance laws that can be flown: every law registered under ``entryguide.laws``, in registry order.

    Returns
    -------
    list of LawInfo
        ``name`` (the ``law`` argument), ``label``, ``source``, ``feedback``, ``idealised``, ``parameters``, ...

    Examples
    --------
    >>> import entryguide
    >>> all(law.label and law.source for law in entryguide.list_laws()), entryguide.list_laws()[0].name
    (True, 'nussbaum')
    """
    return registry.law_infos()


def fly(law: str | None = None, *, config: "PathLike | Config | None" = None, mass_factor: float = 1.0,
        density_factor: float = 1.0, cl_factor: float = 1.0, cd_factor: float = 1.0, bank_deg: float | None = None,
        trajectory: bool = False) -> "Flight":
    """Fly one entry; its terminal values (and, with ``trajectory``, its time history every ``record_step_s``).

    Parameters
    ----------
    law, config : optional
        A name of :func:`list_laws` (default: the paper's law); a TOML file over the built-in defaults, or a Config.
    mass_factor, density_factor, cl_factor, cd_factor : float
        The plant's dispersions, each in [0.01, 100] (-); 1 is nominal.
    bank_deg : float, optional
        A constant bank in [0, 180] deg, flown by the law that flies one (``entryguide laws`` marks it).

    Returns
    -------
    Flight
        ``status`` ("ok": V_f reached), ``terminal`` (units in the keys), ``trajectory`` (a DataFrame, or None).

    Examples
    --------
    >>> import entryguide
    >>> t = entryguide.fly(density_factor=0.9).terminal; t["status"], round(t["downrange_error_km"], 3)  # the paper's law
    ('ok', 0.478)
    >>> entryguide.fly(trajectory=True).trajectory[["t_s", "h_km", "v_kms"]].iloc[-1].round(2).tolist()
    [226.08, 10.0, 0.5]
    """
    spec = registry.get(registry.DEFAULT_LAWS[0] if law is None else registry.check_law(law))
    setup = as_config(config).setup
    factors = check_factors(mass_factor, density_factor, cl_factor, cd_factor)
    return fly_entry(setup, spec, factors, check_bank(spec, bank_deg),
                     record_step_s=setup.numerics.record_step_s if trajectory else None)


def design_reference(config: "PathLike | Config | None" = None) -> "Reference":
    """The reference drag profile the laws track, designed from ``config``: a TOML path, a Config, or None.

    Returns
    -------
    Reference
        ``bank_high_deg``, ``bank_low_deg`` (deg), the nominal miss (km), ``to_frame()``.

    Examples
    --------
    >>> import entryguide
    >>> ref = entryguide.design_reference()
    >>> round(ref.bank_high_deg, 2), round(ref.bank_low_deg, 2)
    (56.04, 47.35)
    """
    return build_reference(as_config(config).setup)


def open_campaign(folder: PathLike) -> "Campaign":
    """The campaign in ``folder``; nothing is flown or written, ``runs`` and ``summary`` are read when asked.

    Returns
    -------
    Campaign
        ``folder``, ``config``, ``laws``, ``n_runs``, ``complete``, ``runs``, ``summary``, ``refly(run, law)``.

    Examples
    --------
    >>> import tempfile, pathlib, entryguide
    >>> again = entryguide.open_campaign(entryguide.run_campaign(pathlib.Path(tempfile.mkdtemp()) / "d", runs=6).folder)
    >>> len(again.laws), again.n_runs, again.complete
    (2, 6, True)
    >>> again.refly(3).terminal["downrange_km"] == again.stored_run(3)["downrange_km"]
    True
    """
    from entryguide.campaign.handle import Campaign  # lazy: pandas, pyarrow (0.3 s): module docstring

    return Campaign(folder)


def run_campaign(out: PathLike | None = None, *, config: "PathLike | Config | None" = None, runs: int | None = None,
                 laws: str | Sequence[str] | None = None, seed: int | None = None, save_trajectories: bool = False,
                 resume: bool = False, backend: str = "local", workers: int | None = None,
                 scheduler: str | None = None, scheduler_timeout: float | None = None, source: PathLike | None = None,
                 progress: bool = False, log: Callable[[str], None] | None = None, _command: str = "") -> "Campaign":
    """Fly a paired Monte Carlo campaign into ``out`` (default ``runs/montecarlo-<time>``), or complete it (``resume``).

    Every law flies the same draws; the results depend on the configuration and the seed alone.

    Parameters
    ----------
    runs, laws, seed : optional
        Runs per law in [1, 1e7], law names or "all", the root seed (default: the configuration's).
    resume : bool
        Complete the campaign in ``out``; with ``runs`` above its count, grow a finished one.
    backend, workers, scheduler, scheduler_timeout : optional
        "local" (``workers`` processes, 1 to 4 per core) or "dask" (the cluster at ``scheduler``, which has
        ``scheduler_timeout`` s in (0, 600] to answer; else a local one).
    source : path, optional
        Fly ``laws`` on the draws of that finished campaign, beside its laws.

    Returns
    -------
    Campaign
        Finished (CampaignInterrupted on a stop: finished chunks kept).

    Examples
    --------
    >>> import tempfile, pathlib, entryguide
    >>> campaign = entryguide.run_campaign(pathlib.Path(tempfile.mkdtemp()) / "demo", runs=20, seed=7, workers=1)
    >>> campaign.runs["status"].value_counts().to_dict(), campaign.laws  # the paper's two laws, 20 runs each
    ({'ok': 40}, ('nussbaum', 'hgogl'))
    >>> campaign.summary.set_index(["law", "quantity"]).loc[("nussbaum", "downrange_error_km"), ["mean", "std"]].round(3).tolist()
    [-7.295, 17.611]
    """
    from entryguide.campaign.handle import Campaign  # lazy: pandas, pyarrow (0.3 s): module docstring
    from entryguide.campaign.run import start  # lazy: pandas, pyarrow (0.3 s): module docstring

    choice = check_backend(backend, workers, scheduler, scheduler_timeout)  # before anything is read or written
    result = start(out, config=config, runs=runs, laws=laws, seed=seed, save_trajectories=save_trajectories,
                   resume=resume, choice=choice, source=source, progress=progress, say=log or _IGNORE,
                   warn=log or warnings.warn,
                   command=_command or python_command("run_campaign", out=out, runs=runs, laws=laws, resume=resume))
    return Campaign(result.folder, result.plan, result.summary, result.manifest)


def compare_laws(out: PathLike | None = None, *, config: "PathLike | Config | None" = None, runs: int | None = None,
                 laws: str | Sequence[str] | None = None, seed: int | None = None, resume: bool = False,
                 backend: str = "local", workers: int | None = None, scheduler: str | None = None,
                 scheduler_timeout: float | None = None, progress: bool = False,
                 log: Callable[[str], None] | None = None, _command: str = "") -> "Campaign":
    """A comparison into ``out``: the campaign of :func:`run_campaign`, its nominal flights, the equal tuning, each
    applicable study's extras and ``report.md`` / ``report.html``; ``resume`` completes a stopped one where it
    stopped, nothing flown twice.

    Returns
    -------
    Campaign
        Finished, its folder (default ``runs/compare-<time>``) holding the report.

    Examples
    --------
    >>> import tempfile, pathlib, entryguide
    >>> campaign = entryguide.compare_laws(pathlib.Path(tempfile.mkdtemp()) / "cmp", runs=4, laws="hgogl", workers=1)
    >>> (campaign.folder / "report.html").exists(), (campaign.folder / "nominal" / "hgogl.parquet").exists()
    (True, True)
    """
    from entryguide.compare import compare_laws as compare  # lazy: pandas, pyarrow (0.3 s): module docstring
    from entryguide.studies import STUDIES  # lazy: the studies load the report and pandas: module docstring

    choice = check_backend(backend, workers, scheduler, scheduler_timeout)
    return compare(out, config=config, runs=runs, laws=laws, seed=seed, resume=resume, choice=choice,
                   studies=STUDIES, progress=progress, say=log or _IGNORE, warn=log or warnings.warn,
                   command=_command or python_command("compare_laws", out=out, runs=runs, laws=laws, resume=resume))


def build_report(folder: PathLike, *, fly_nominal: bool = False, out: PathLike | None = None,
                 log: Callable[[str], None] | None = None, _command: str = "") -> Path:
    """Write ``report.md``, ``report.html``, ``config.toml`` and the figures of a finished campaign folder into ``out``
    or the folder itself; ``fly_nominal`` first flies what :func:`compare_laws` adds, into the campaign folder.

    Returns
    -------
    Path
        ``report.md``.

    Examples
    --------
    >>> import tempfile, pathlib, entryguide
    >>> out = entryguide.run_campaign(pathlib.Path(tempfile.mkdtemp()) / "demo", runs=8, workers=1).folder
    >>> entryguide.build_report(out, fly_nominal=True).name
    'report.md'
    >>> sorted(p.name for p in out.glob("fig[1-2]_*.png"))
    ['fig1_tanh_sat.png', 'fig2_drag_velocity.png']
    """
    from entryguide.compare import report_folder  # lazy: pandas, pyarrow (0.3 s): module docstring
    from entryguide.studies import STUDIES  # lazy: the studies load the report and pandas: module docstring

    return report_folder(folder, studies=STUDIES, fly_nominal=fly_nominal, out=out, say=log or _IGNORE,
                         command=_command or python_command("build_report", folder=folder, fly_nominal=fly_nominal))


def analyse_sensitivity(folder: PathLike, *, out: PathLike | None = None) -> "pd.DataFrame":
    """Which dispersion drives which miss, per law of a finished campaign folder; also ``sensitivity.csv`` and ``.md``,
    into ``out`` or the folder.

    Returns
    -------
    pandas.DataFrame
        Sobol indices with 95 % half-widths for ``sampling = "saltelli"``, else regression measures.

    Examples
    --------
    >>> import pathlib, tempfile, entryguide
    >>> from entryguide.config.parse import config_from_dict
    >>> design = config_from_dict({"montecarlo": {"sampling": "saltelli", "runs": 12}})  # N = 2: far too few
    >>> out = entryguide.run_campaign(pathlib.Path(tempfile.mkdtemp()) / "sobol", config=design, workers=1).folder
    >>> table = entryguide.analyse_sensitivity(out)
    >>> table["method"].iloc[0], table["input"].unique().tolist()
    ('Sobol', ['mass', 'density', 'cl', 'cd'])
    """
    from entryguide.compare import sensitivity_of  # lazy: pandas, pyarrow (0.3 s): module docstring

    return sensitivity_of(folder, out)
