"""Command-line interface. Commands parse, call the Python API (:mod:`entryguide.api`) and print; nothing more.

Help is plain text wrapped to the terminal (it reads cleanly at 80 columns), and a
command line that does not parse is one line ``error: ...`` with exit code 2.  The options'
flags are known here only: an error of the API names an option by its keyword, which
:data:`FLAGS` spells as the flag of this command line (:func:`entryguide.errors.option_names`).
"""
from __future__ import annotations

import json
import shlex
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import List, Optional

import typer
from typer.core import TyperGroup

import entryguide
from entryguide import __version__
from entryguide.errors import CampaignError, CampaignInterrupted, ConfigError, Error, option_names

ClickException = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "ClickException")


class _Commands(TyperGroup):
    """The command group: a command line that does not parse ends in one line, not a usage box."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        try:
            code = super().main(args, prog_name, complete_var, False, **extra)
        except ClickException as exc:
            where = f" (see: {exc.ctx.command_path} --help)" if getattr(exc, "ctx", None) is not None else ""
            typer.echo("error: " + _one_line(exc.format_message()) + where, err=True)
            sys.exit(exc.exit_code)
        except typer.Abort:
            typer.echo("aborted", err=True)
            sys.exit(1)
        sys.exit(code if isinstance(code, int) else 0)


app = typer.Typer(cls=_Commands, add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None, help="Monte Carlo campaigns for drag-tracking entry guidance "
                  "(Yan, He & Wei).")


#: an error line is cut in its middle beyond this many characters (a huge bad value is never echoed whole)
MAX_ERROR_CHARS = 400


def _one_line(text: str) -> str:
    """``text`` on one line, its middle cut when it is longer than MAX_ERROR_CHARS."""
    text = " ".join(str(text).split())
    if len(text) <= MAX_ERROR_CHARS:
        return text
    return f"{text[:250]} ...[{len(text) - 380} characters cut]... {text[-130:]}"


def _fail(exc: Exception, debug: bool) -> None:
    if debug:
        raise exc
    typer.echo(f"error: {_one_line(exc)}", err=True)
    raise typer.Exit(2)


def _command_line() -> str:
    return "entryguide " + " ".join(shlex.quote(a) for a in sys.argv[1:])


#: the API's keyword -> this command line's flag (errors name options so)
FLAGS = {"law": "--law", "laws": "--law", "config": "--config", "bank_deg": "--bank-deg", "mass_factor": "--mass-factor",
         "density_factor": "--density-factor", "cl_factor": "--cl-factor", "cd_factor": "--cd-factor", "runs": "--runs",
         "seed": "--seed", "workers": "--workers", "out": "--out", "resume": "--resume",
         "save_trajectories": "--save-trajectories", "backend": "--backend", "scheduler": "--scheduler",
         "scheduler_timeout": "--scheduler-timeout", "run": "--run", "folder": "--from", "source": "--from",
         "fly_nominal": "--fly-nominal"}


def _guard(debug: bool):
    """Context: expected errors (entryguide.Error) become 'error: ...' on stderr and exit code 2; a stop of a campaign
    (Ctrl-C, SIGTERM, SIGHUP) one line on stderr saying what was kept and how to go on, and the stop's exit code."""
    @contextmanager
    def guard():
        with option_names(FLAGS):  # the API's errors name this command line's options (rendered in this block)
            try:
                yield
            except CampaignInterrupted as exc:  # a message, not a result: stdout keeps only what the command produces
                typer.echo(str(exc), err=True)
                raise typer.Exit(exc.code)
            except Error as exc:
                _fail(exc, debug)
            except OSError as exc:  # a path the user gave that the system refuses (too long, no permission, ...)
                if debug:
                    raise
                name = f": {exc.filename}" if exc.filename is not None else ""
                _fail(OSError(f"{exc.strerror or exc}{name}"), False)

    return guard()


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"entryguide {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True,
                                       help="Print the version and exit.")) -> None:
    """Monte Carlo campaigns for drag-tracking entry guidance (Yan, He & Wei)."""


def _number(kind: type):
    """A number option's parser: the text as an int (for an integer option) or a float (for a number option) when
    it is one, else the text itself, which the API then refuses naming the option and its allowed range (``--runs
    1e3``: ``--runs (montecarlo.runs): must be an integer in [1, 1e+07] runs, got '1e3'``)."""
    casts = (int,) if kind is int else (float,)  # an integer option echoes a text that is no integer as typed

    def parse(value):
        if not isinstance(value, str):
            return value
        for cast in casts:
            try:
                return cast(value)
            except ValueError:
                pass
        return value

    parse.__name__ = kind.__name__
    return parse


INT, FLOAT = _number(int), _number(float)

ConfigOpt = typer.Option(None, "--config", metavar="FILE",
                         help="TOML file overlaying the built-in defaults (= configs/paper.toml).")
DebugOpt = typer.Option(False, "--debug", help="Show tracebacks.")
ProgressOpt = typer.Option(True, "--progress/--no-progress", show_default=False,
                           help="Show a progress bar while the runs fly (default: shown).")
CampaignLawOpt = typer.Option(None, "--law", metavar="LAW", help="Law to fly, a name listed by `entryguide laws`; "
                              "repeat for several, or `all` (default: montecarlo.laws of the config, nussbaum and "
                              "hgogl).")
RunsOpt = typer.Option(None, "--runs", metavar="N", parser=INT, help="Runs per law (default: montecarlo.runs, 1000).")
SeedOpt = typer.Option(None, "--seed", metavar="N", parser=INT, help="Root seed (default: montecarlo.seed).")
WorkersOpt = typer.Option(None, "--workers", metavar="N", parser=INT, help="Worker processes: 1 to 4 per usable CPU core "
                          "(default: one per usable core).")
BackendOpt = typer.Option("local", "--backend", metavar="NAME", show_default=False, help="Where the runs fly: local (worker processes, "
                          "the default) or dask (a Dask cluster: the one at --scheduler, else a local one of --workers "
                          "processes; needs pip install \"entryguide[dask]\"). Results do not depend on it.")
SchedulerOpt = typer.Option(None, "--scheduler", metavar="ADDRESS", help="With --backend dask: the address of a "
                            "running Dask scheduler, tcp://HOST:PORT or tls://HOST:PORT, e.g. tcp://10.0.0.5:8786.")
SchedulerTimeoutOpt = typer.Option(None, "--scheduler-timeout", metavar="S", parser=FLOAT, help="With --scheduler: seconds in "
                                   "(0, 600] the scheduler has to answer (default: 10).")


def _factor(name: str):
    label = {"cl": "C_L", "cd": "C_D"}.get(name, name)
    return typer.Option(None, f"--{name}-factor", metavar="X", parser=FLOAT, help=f"Plant {label} factor in [0.01, 100] "
                        "(default: 1).")


@app.command()
def single(
    law: Optional[str] = typer.Option(None, "--law", metavar="LAW", help="Guidance law, a name listed by "
                                      "`entryguide laws` (default: nussbaum; with --from, the campaign's first law)."),
    config: Optional[Path] = ConfigOpt,
    bank_deg: Optional[float] = typer.Option(None, "--bank-deg", metavar="DEG", parser=FLOAT, help="With --law open-loop: a "
                                             "constant bank in [0, 180] deg (default: the reference bank history)."),
    mass_factor: Optional[float] = _factor("mass"),
    density_factor: Optional[float] = _factor("density"),
    cl_factor: Optional[float] = _factor("cl"),
    cd_factor: Optional[float] = _factor("cd"),
    out: Optional[Path] = typer.Option(None, "--out", metavar="DIR", help="Folder for trajectory.parquet and "
                                       "reference.parquet."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object instead of the report."),
    from_dir: Optional[Path] = typer.Option(None, "--from", metavar="DIR", help="Campaign folder: re-fly one of "
                                            "its runs."),
    run: Optional[int] = typer.Option(None, "--run", metavar="N", parser=INT, help="With --from: the run index to "
                                      "re-fly; every stored field is checked (exit 1 when one differs)."),
    debug: bool = DebugOpt,
):
    """Fly one entry and print its terminal report."""
    with _guard(debug):
        # lazy: report.terminal costs --help 1 ms (9 ms with no cached bytecode) and --help needs none of it
        from entryguide.report import terminal as display

        display.check_out_folder(out)
        if from_dir is not None or run is not None:
            given = [opt for opt, v in (("--config", config), ("--bank-deg", bank_deg), ("--mass-factor", mass_factor),
                                        ("--density-factor", density_factor), ("--cl-factor", cl_factor),
                                        ("--cd-factor", cd_factor)) if v is not None]
            if from_dir is None or run is None:
                raise ConfigError("--from/--run", "re-flying needs both --from DIR and --run N")
            if given:
                raise ConfigError(given[0], "cannot be combined with --from: the run is re-flown with the campaign's "
                                  "own configuration and factors")
            try:
                campaign = entryguide.open_campaign(from_dir)
            except CampaignError as exc:
                raise CampaignError(f"--from: {exc}") from None
            flight = campaign.refly(run, law, trajectory=out is not None)
            stored = {**campaign.stored_run(run, law), "flown_by": campaign.flown_by}
        else:
            flight = entryguide.fly(law, config=config, mass_factor=mass_factor,
                                    density_factor=density_factor, cl_factor=cl_factor, cd_factor=cd_factor,
                                    bank_deg=bank_deg, trajectory=out is not None)
            stored = None
        from entryguide.config.parse import load_config  # lazy: numba (config.model's registry), 0.5 s on --help

        # a re-flown run flies everything its campaign dispersed; a single flight flies none of it
        skipped = [] if from_dir is not None else display.not_flown(load_config(config))
        written = []
        if out is not None:
            written = display.write_single_outputs(out, flight, with_reference=bank_deg is None)
        if as_json:
            typer.echo(json.dumps(display.single_json(flight, stored, skipped)))
        else:
            typer.echo(display.single_report(flight, stored, written, skipped))
        if stored is not None and not display.matches(flight, stored):
            raise typer.Exit(1)  # a re-flown run that differs from what the campaign stored is a failed check


@app.command()
def montecarlo(
    runs: Optional[int] = RunsOpt,
    law: Optional[List[str]] = CampaignLawOpt,
    config: Optional[Path] = ConfigOpt,
    seed: Optional[int] = SeedOpt,
    workers: Optional[int] = WorkersOpt,
    out: Optional[Path] = typer.Option(None, "--out", metavar="DIR", help="Output folder (default: "
                                       "runs/montecarlo-<time>)."),
    resume: bool = typer.Option(False, "--resume", help="Complete the interrupted campaign in --out; with "
                                "--runs above its count, grow a finished one."),
    from_dir: Optional[Path] = typer.Option(None, "--from", metavar="DIR", help="Fly --law on the draws of the "
                                            "finished campaign in DIR, beside its laws (copied, paired)."),
    save_trajectories: bool = typer.Option(False, "--save-trajectories", help="Also save every run's time "
                                           "history."),
    backend: str = BackendOpt,
    scheduler: Optional[str] = SchedulerOpt,
    scheduler_timeout: Optional[float] = SchedulerTimeoutOpt,
    progress: bool = ProgressOpt,
    debug: bool = DebugOpt,
):
    """Fly a paired Monte Carlo campaign and summarise it.

    Every law flies the same draws; the results do not depend on --workers or --backend.
    `--runs 2000 --resume --out DIR` grows a finished 1000-run campaign (where its design
    keeps its first draws); `--from DIR --law apollo` flies another law on its draws.
    """
    with _guard(debug):
        # lazy: report.terminal costs --help 1 ms (9 ms with no cached bytecode) and --help needs none of it
        from entryguide.report import terminal as display

        campaign = entryguide.run_campaign(out=out, config=config, runs=runs, laws=law or None, seed=seed,
                                           save_trajectories=save_trajectories, resume=resume, backend=backend,
                                           workers=workers, scheduler=scheduler, scheduler_timeout=scheduler_timeout,
                                           progress=progress, source=from_dir, log=typer.echo,
                                           _command=_command_line())
        typer.echo(display.campaign_report(campaign))


@app.command("compare-laws")
def compare_laws(
    law: Optional[List[str]] = CampaignLawOpt,
    runs: Optional[int] = RunsOpt,
    config: Optional[Path] = ConfigOpt,
    seed: Optional[int] = SeedOpt,
    workers: Optional[int] = WorkersOpt,
    out: Optional[Path] = typer.Option(None, "--out", metavar="DIR", help="Output folder (default: "
                                       "runs/compare-<time>)."),
    resume: bool = typer.Option(False, "--resume", help="Complete the stopped comparison in --out where it stopped "
                                "(campaign, extra flights, report); nothing is flown twice."),
    backend: str = BackendOpt,
    scheduler: Optional[str] = SchedulerOpt,
    scheduler_timeout: Optional[float] = SchedulerTimeoutOpt,
    progress: bool = ProgressOpt,
    debug: bool = DebugOpt,
):
    """Nominal flights, a paired campaign, equal tuning, report.

    The report (report.md, report.html and figures) goes into --out; a stopped
    comparison goes on with --resume --out DIR.
    """
    with _guard(debug):
        campaign = entryguide.compare_laws(out=out, config=config, runs=runs, laws=law or None, seed=seed,
                                           resume=resume, backend=backend, workers=workers, scheduler=scheduler,
                                           scheduler_timeout=scheduler_timeout, progress=progress, log=typer.echo,
                                           _command=_command_line())
        typer.echo(f"report: {campaign.folder / 'report.md'} and {campaign.folder / 'report.html'}")


@app.command()
def report(
    folder: Path = typer.Argument(..., metavar="DIR", help="A campaign folder (montecarlo or compare-laws), finished."),
    out: Optional[Path] = typer.Option(None, "--out", metavar="DIR", help="Folder for the report (default: DIR "
                                       "itself; another for a read-only campaign)."),
    fly_nominal: bool = typer.Option(False, "--fly-nominal", help="Fly and store into DIR what compare-laws adds "
                                     "first: the nominal cases, the ideal loop and each applicable study's extras (a "
                                     "montecarlo folder gets a statistics-only report without it)."),
    debug: bool = DebugOpt,
):
    """Rebuild the report of a campaign folder.

    No run is flown; with --fly-nominal, only what compare-laws adds to a campaign, on its workers.
    """
    with _guard(debug):
        written = entryguide.build_report(folder, fly_nominal=fly_nominal, out=out,
                                          log=lambda m: typer.echo(m, err=True), _command=_command_line())
        typer.echo(f"report: {written} and {written.with_suffix('.html')}")


@app.command()
def reference(
    config: Optional[Path] = ConfigOpt,
    out: Path = typer.Option(Path("reference.parquet"), "--out", metavar="FILE", help="Parquet file for the "
                             "profile."),
    debug: bool = DebugOpt,
):
    """Export the reference drag profile and its bank history.

    The profile is designed from the configuration and written as parquet.
    """
    with _guard(debug):
        # lazy: report.terminal costs --help 1 ms (9 ms with no cached bytecode) and --help needs none of it
        from entryguide.report import terminal as display

        display.check_out_file(out)
        ref = entryguide.design_reference(config)
        display.write_reference(ref, out)
        typer.echo(f"reference bank {ref.bank_high_deg:.4f} deg at entry -> {ref.bank_low_deg:.4f} deg at V_f; "
                   f"nominal miss {ref.downrange_error_km * 1e3:.3g} m downrange, "
                   f"{ref.altitude_error_km * 1e3:.3g} m altitude; V_f at {ref.t_final_s:.2f} s, the table to "
                   f"{ref.time_s[-1]:.1f} s; {len(ref.table)} rows -> {out}")


@app.command()
def sensitivity(
    folder: Path = typer.Argument(..., metavar="DIR", help="A campaign folder, finished."),
    out: Optional[Path] = typer.Option(None, "--out", metavar="DIR", help="Folder for sensitivity.csv and .md "
                                       "(default: DIR itself)."),
    debug: bool = DebugOpt,
):
    """Which dispersion drives which miss (Sobol or regression).

    With sampling = "saltelli": first-order and total Sobol indices with 95 %
    confidence intervals; otherwise standardised regression coefficients and
    correlation ratios. Writes sensitivity.csv and sensitivity.md (into --out).
    """
    with _guard(debug):
        from entryguide.analysis.sensitivity import markdown  # lazy: pandas (0.3 s), not for --help or single

        typer.echo(markdown(entryguide.analyse_sensitivity(folder, out=out)))


@app.command("laws")
def laws_command(debug: bool = DebugOpt):
    """List the guidance laws, their labels and sources."""
    with _guard(debug):
        # lazy: report.terminal costs --help 1 ms (9 ms with no cached bytecode) and --help needs none of it
        from entryguide.report import terminal as display

        typer.echo(display.laws_table(entryguide.list_laws()))


def main() -> None:  # console-script entry point
    app()
