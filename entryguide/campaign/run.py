"""Flying a campaign: its chunks as tasks on the workers, the per-draw bounds as a step of their own, progress.

:func:`start` is what a command asks for (a folder, a configuration and options, a resume or a growth,
a backend): it checks the options against the folder, owns the folder and calls :func:`run_campaign`,
the engine that flies a :class:`~entryguide.campaign.plan.Plan` into a folder.  The engine flies the
draws' bounds first (:class:`BoundsChunk`: two open-loop flights per draw, shared by every law), then
each law's chunks (:class:`LawChunk`), every one a pure function of its arguments
(:func:`fly_chunk`), so the same arguments give the same result wherever they fly; each finished chunk
is stored at once as a part (:mod:`entryguide.campaign.store`), and the campaign is assembled when all
are there.
"""
from __future__ import annotations

import signal
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from entryguide.campaign import backends
from entryguide.campaign.plan import Plan, campaign_inputs, check_source_options, extended_plan, plan_with
from entryguide.campaign.store import (
    LOCK_FILE,
    CampaignResult,
    assemble,
    bounds_part_path,
    campaign_lock,
    check_finished_before_growing,
    check_new_folder,
    check_resume_options,
    default_folder,
    held_lock_fds,
    part_is_valid,
    part_path,
    plan_from,
    prepare_folder,
    read_plan,
    resume_command,
    resumed_plan,
    store_bounds_part,
    store_law_part,
    trajectory_part_path,
)
from entryguide.config.model import Setup, bounds_flown
from entryguide.config.parse import as_config
from entryguide.errors import CampaignError, CampaignInterrupted, ConfigError
from entryguide.flight import aside
from entryguide.flight import bounds as bd
from entryguide.flight.dispersions import DispersionModel, RunInputs
from entryguide.flight.reference import Reference
from entryguide.flight.simulate import fly_many, law_table
from entryguide.io import copy_file, remove_stale_temp
from entryguide.plugin import registry

#: the signals that end a campaign as Ctrl-C does: parts kept, workers ended, the command to go on printed
#: (SIGTERM: what a batch scheduler sends at its time limit; SIGHUP: a closed terminal)
STOP_SIGNALS = (signal.SIGTERM, signal.SIGHUP)


@dataclass(frozen=True)
class ChunkContext:
    """What every chunk of a campaign shares: the set-up, the reference, the trajectory spacing (s, or
    None) and the campaign's random models (atmosphere shape, sensor noise)."""

    setup: Setup
    reference: Reference
    traj_step_s: float | None = None
    model: DispersionModel = DispersionModel()


@dataclass(frozen=True)
class LawChunk:
    """Runs [start, stop) of ``law``; ``draws`` is the chunk's rows of the draws table (a numpy record array)."""

    law: str
    start: int
    stop: int
    draws: np.ndarray

    def __str__(self) -> str:
        return f"{self.law}-{self.start}-{self.stop}"


@dataclass(frozen=True)
class BoundsChunk:
    """The per-draw bounds of runs [start, stop): the draws' lift-up and lift-down flights (every law shares them)."""

    start: int
    stop: int
    draws: np.ndarray

    def __str__(self) -> str:
        return f"bounds-{self.start}-{self.stop}"


def fly_chunk(ctx: ChunkContext, task: LawChunk | BoundsChunk) -> tuple[np.ndarray | dict, list[np.ndarray] | None]:
    """Fly one chunk in one kernel call: its result rows (n, N_OUT), or the bounds' columns, and, if asked, each
    run's recorded rows.

    A pure function of its arguments: every backend calls it, and the same arguments give the
    same result wherever it runs.
    """
    inputs = RunInputs(task.draws, ctx.model)  # the chunk's record array, read as it is
    if isinstance(task, BoundsChunk):
        return bd.fly_bounds(ctx.setup, ctx.reference, inputs), None
    out, traj, n_rec = fly_many(ctx.setup, registry.get(task.law), inputs, ctx.reference, ctx.traj_step_s)
    if not ctx.traj_step_s:
        return out, None
    return out, [traj[j, : n_rec[j]] for j in range(len(n_rec))]


def run_campaign(plan: Plan, folder: str | Path, workers: int | None = None, resume: bool = False,
                 progress: bool = True, command: str = "", on_start=None, backend: str = "local",
                 scheduler: str | None = None, source: str | Path | None = None,
                 kind: str = "montecarlo") -> CampaignResult:
    """Fly (or complete) a campaign into ``folder``, owning the folder throughout; returns the results.

    ``backend`` "local" (worker processes) or "dask" (``scheduler``: an existing cluster's
    address; None: a local cluster of ``workers`` processes).  ``on_start(folder)`` is called
    once the folder is checked and owned, before anything flies.  With ``resume``, a plan
    from :func:`~entryguide.campaign.plan.extended_plan` grows the finished campaign in ``folder``;
    ``source``: the campaign folder whose valid parts a new campaign from
    :func:`~entryguide.campaign.store.plan_from` copies.  ``kind``: the command that resumes the folder.
    """
    choice = backends.check_backend(backend, workers, scheduler)
    with campaign_lock(folder, command, create=not resume):
        return _run(plan, Path(folder), choice, resume, progress, command, on_start,
                    None if source is None else Path(source), kind)


def _run(plan: Plan, folder: Path, choice: backends.BackendChoice, resume: bool, progress: bool, command: str,
         on_start, source: Path | None, kind: str) -> CampaignResult:
    """The engine, in the folder it owns: what is left to fly, the compile, the chunks, then the assembly."""
    if resume:
        plan = resumed_plan(folder, plan, command)
    else:
        check_new_folder(folder)
    config = plan.config
    aside.expect(plan.laws, bounds=bounds_flown(config))  # a cold start compiles them beside the loop
    # a configuration without a reference fails here, before any output
    setup, reference, draws, inputs = campaign_inputs(config)
    traj_step = config.montecarlo.trajectory_step_s if plan.save_trajectories else None
    todo, copies = _left_to_fly(plan, folder, resume, source, traj_step)
    if todo:
        _compile(plan, setup, reference, inputs)
    records = draws.to_records(index=False)  # the one copy of the draws kept while the chunks fly
    tasks = [BoundsChunk(a, b, records[a:b]) if law is None else LawChunk(law, a, b, records[a:b])
             for law, a, b in todo]
    law_runs = sum(stop - start for law, start, stop in todo if law is not None)  # the bounds count as no run
    model = inputs.model
    del draws, inputs
    with _maybe(todo, lambda: backends.open_backend(choice, held_lock_fds())) as backend:
        if not resume:  # the cluster answered: now the folder gets its plan
            plan = prepare_folder(folder, plan, resume=False, command=command, kind=kind)
        for part_from, part_to in copies:  # before the folder's first flown part: the copies come first
            copy_file(part_from, part_to)
        if on_start is not None:
            on_start(folder)
        remove_stale_temp(folder)
        t0 = time.perf_counter()
        if backend is not None:
            _fly_tasks(backend, ChunkContext(setup, reference, traj_step, model), tasks, plan, folder, setup, progress)
        wall = time.perf_counter() - t0
        where = backend.describe() if backend is not None else {"backend": choice.name, "scheduler": choice.scheduler,
                                                                 "workers": choice.workers}
    return assemble(plan, folder, setup, reference, where, wall, law_runs, command)


def _left_to_fly(plan: Plan, folder: Path, resume: bool, source: Path | None, traj_step) -> tuple[list, list]:
    """(law or None for the bounds, start, stop) of every chunk not stored yet, the bounds' first; and the
    (from, to) parts of the source campaign this one takes (copied once it owns its folder)."""
    copies: list[tuple[Path, Path]] = []

    def done(law: str | None, start: int, stop: int) -> bool:
        """Whether the chunk is in the folder (resume), or in the source campaign (then it is copied)."""
        if law is None:
            kinds = [lambda where, a, b: bounds_part_path(where, a, b)]
        else:
            kinds = [lambda where, a, b: part_path(where, law, a, b)]
            if traj_step:
                kinds.append(lambda where, a, b: trajectory_part_path(where, law, a, b))
        for where in [folder] * resume + [source] * (source is not None):
            paths = [kind(where, start, stop) for kind in kinds]
            if all(part_is_valid(p, plan, law, start, stop, trajectories=i > 0) for i, p in enumerate(paths)):
                copies.extend((p, kind(folder, start, stop)) for p, kind in zip(paths, kinds) if where != folder)
                return True
        return False

    todo = [(None, a, b) for a, b in plan.bound_chunks if bounds_flown(plan.config) and not done(None, a, b)]
    todo += [(law, a, b) for law in plan.laws for a, b in plan.chunks() if not done(law, a, b)]
    return todo, copies


def _compile(plan: Plan, setup: Setup, reference: Reference, inputs: RunInputs) -> None:
    """Compile (or load from the kernel cache) here, once, before any worker starts: the loop and each flown
    law's kernels (no other law's), its table (e.g. Apollo's), and the bound flights' kernels."""
    for law in plan.laws:
        fly_many(setup, registry.get(law), inputs[:1], reference)
        law_table(setup, registry.get(law), reference)
    if bounds_flown(plan.config):
        aside.join(aside.BOUNDS)
        bd.fly_bounds(setup, reference, inputs[:1])


def _fly_tasks(backend, ctx: ChunkContext, tasks: list, plan: Plan, folder: Path, setup: Setup,
               progress: bool) -> None:
    """Fly ``tasks`` on ``backend``, each result stored as it arrives, with a progress bar of the law runs and
    the draws' bound flights; a stop (Ctrl-C, SIGTERM, SIGHUP) keeps every stored part and says how to go on."""
    from tqdm import tqdm  # lazy: the progress bar (6 ms) loads here: a campaign with nothing left to fly needs none

    runs = len(plan.laws) * plan.runs
    bounds = plan.runs if bounds_flown(plan.config) else 0
    left = sum(t.stop - t.start for t in tasks)
    tqdm.monitor_interval = 0  # no monitor thread in the parent before workers are forked
    what = f"{runs} law runs" + (f" + {bounds} draws' bounds" if bounds else "")
    bar = tqdm(total=runs + bounds, initial=runs + bounds - left, unit="run", disable=not progress,
               desc=f"montecarlo ({what})", dynamic_ncols=True, smoothing=0.1)

    def store(task, result) -> None:
        out, traj = result
        if isinstance(task, BoundsChunk):
            store_bounds_part(folder, plan, task.start, task.stop, task.draws, out)
        else:
            store_law_part(folder, plan, setup, task.law, task.start, task.stop, task.draws, out, traj)
        bar.update(task.stop - task.start)

    with stopping_signals() as stopped:
        try:
            backend.run(fly_chunk, ctx, tasks, store, notify=bar.write)
        except KeyboardInterrupt:
            bar.close()
            how = "stopped by " + stopped[0] if stopped else "interrupted"
            code = 128 + stopped[1] if stopped else 130
            raise CampaignInterrupted(f"{how}; finished chunks are saved in {folder}. Resume with: "
                                      f"{resume_command(folder)}", code) from None
    bar.close()


@contextmanager
def stopping_signals():
    """While the block runs, SIGTERM and SIGHUP stop it as Ctrl-C does (a KeyboardInterrupt in this process);
    yields a list that holds (the signal's name, its number) once one came."""
    stopped: list = []

    def stop(number, frame):
        if not stopped:
            stopped.extend([signal.Signals(number).name, number])
        raise KeyboardInterrupt

    previous = {}
    for sig in STOP_SIGNALS:
        try:
            previous[sig] = signal.signal(sig, stop)
        except ValueError:  # not the main thread: the signals keep their handlers
            pass
    try:
        yield stopped
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


@contextmanager
def _maybe(needed, opener):
    """``opener()``'s context when ``needed``, else None (nothing left to fly: no workers started)."""
    if not needed:
        yield None
        return
    with opener() as value:
        yield value


# ------------------------------------------------------------ a command's start -----

def start(out, *, config=None, runs=None, laws=None, seed=None, save_trajectories: bool = False,
          resume: bool = False, choice: backends.BackendChoice, source=None, progress: bool = False,
          say: Callable[[str], None], warn: Callable[[str], None], command: str, kind: str = "montecarlo",
          folder_prefix: str = "montecarlo", on_folder: Callable[[Path], None] = lambda folder: None
          ) -> CampaignResult:
    """A campaign as a command starts it: the options checked (against the stored plan on a resume), the plan
    made (grown, or on a source campaign's draws), the scheduler asked, then :func:`run_campaign`."""
    stated = config is not None or runs is not None or seed is not None or laws is not None or source is not None
    laws = registry.campaign_laws(laws)
    if resume and out is None:
        raise ConfigError("‹resume›", "needs ‹out› DIR, the folder of the campaign to complete")
    if source is not None:
        check_source_options(resume, config, runs, seed, laws, save_trajectories)
        cfg, plan = None, plan_from(Path(source), laws)
    else:
        cfg = as_config(config, check_runs=runs is None)  # runs replaces the file's count before the design is checked
        plan = plan_with(cfg, runs, seed, laws, save_trajectories)
    folder = Path(out) if out is not None else default_folder(folder_prefix)
    if resume and _never_started(folder):  # a campaign killed in its start-up left the folder empty
        if not stated:  # nothing says what it was: the defaults would silently fly another campaign
            started = _started_by(folder)
            raise CampaignError(f"‹resume›: {folder} holds no campaign: it was stopped before its plan was saved"
                                + (f" (started by: {started}); run that command again" if started else
                                   "; run the command that started it again, without ‹resume›"))
        say(f"‹resume›: no campaign had started in {folder} (it holds nothing); starting it as this command says")
        resume = False
    if resume:
        stored = read_plan(folder, "‹resume›")[0]
        grow = runs is not None and runs != stored.runs
        check_resume_options(folder, config, cfg, stored.runs if grow else runs, laws, seed, save_trajectories, warn)
        if grow:  # a finished campaign grows; an unfinished one is completed at its count first
            check_finished_before_growing(folder, runs)
            plan = extended_plan(stored, runs)
            say(f"‹runs›: the campaign in {folder} grows from {stored.runs} to {runs} runs per law")
    if choice.scheduler is not None:  # a scheduler that does not answer leaves no folder (nor runs/) behind
        backends.probe_scheduler(choice.scheduler, choice.timeout)
    with campaign_lock(folder, command, create=not resume):
        return run_campaign(plan, folder, choice.workers, resume, progress, command,
                            on_start=lambda f: (on_folder(f), say(f"campaign folder: {f}")), backend=choice,
                            scheduler=choice.scheduler, source=source, kind=kind)


def _started_by(folder: Path) -> str:
    """The command recorded in ``folder``'s lock file by the process that made it ("" when none is readable)."""
    try:
        text = (folder / LOCK_FILE).read_text("utf-8", "replace").strip()
    except OSError:
        return ""
    command = text.split(": ", 1)[1] if text.startswith("pid ") and ": " in text else ""
    return "" if "--resume" in command.split() else command


def _never_started(folder: Path) -> bool:
    """Whether ``folder`` is a folder that holds nothing but (perhaps) a campaign's lock file: nothing to lose."""
    try:
        return folder.is_dir() and all(p.name == LOCK_FILE for p in folder.iterdir())
    except OSError:
        return False

