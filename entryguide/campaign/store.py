"""The campaign folder: its files, the lock that makes one process its owner, resume and growth, and assembly.

Layout of a campaign folder::

    campaign.json                  the plan (resolved config, laws, runs, seed), the command that started it and
                                   the kind of campaign (montecarlo or compare-laws); written first
    parts/<law>/runs-AAAAAAA-BBBBBBB.parquet   one atomically written part per chunk of a law
    bounds/runs-AAAAAAA-BBBBBBB.parquet        the per-draw bounds (two open-loop flights per draw), shared by
                                   every law (none with [montecarlo] bounds = false)
    trajectories/law=<law>/runs-...parquet     with --save-trajectories (hive-partitioned dataset)
    runs.parquet, summary.csv, summary.md      assembled when every part exists
    manifest.json                  written last: its presence with "complete": true marks a finished campaign

A part counts only when it reads whole, carries the plan's fingerprint and holds exactly its runs, so an
interrupted campaign resumes with nothing lost or flown twice.  A resume must agree with the stored plan
(:func:`check_resume_options`); a finished campaign grows (:func:`resumed_plan`, with a plan of
:func:`entryguide.campaign.plan.extended_plan`), and another law flies on its draws (:func:`plan_from`).
Every hint this module gives is a command that works (:func:`resume_command`).
"""
from __future__ import annotations

import errno
import fcntl
import os
import platform
import re
import time
from contextlib import contextmanager
from functools import cached_property
from pathlib import Path
from typing import Callable

import numba
import numpy as np
import pandas as pd
import pyarrow as pa
import scipy

from entryguide.analysis.stats import summary_columns, summary_markdown, summary_of_batches
from entryguide.campaign.plan import Plan, plan_with
from entryguide.config.model import Config, Setup, bounds_flown
from entryguide.config.parse import config_to_dict
from entryguide.errors import CampaignError, excerpt, option
from entryguide.flight import bounds as bd
from entryguide.flight.reference import Reference
from entryguide.flight.simulate import terminal_table, trajectory_frame
from entryguide.io import (
    OutputError,
    check_output_path,
    columns_table,
    iter_parquet,
    make_folder,
    parquet_appender,
    parquet_metadata,
    read_json,
    read_parquet,
    read_table,
    write_json,
    write_parquet,
    write_text,
)
from entryguide.plugin import registry
from entryguide.provenance import describe, provenance

PLAN_FILE = "campaign.json"


MANIFEST_FILE = "manifest.json"


LOCK_FILE = ".entryguide.lock"  # flock()ed by the one process that owns the folder


def part_path(folder: Path, law: str, start: int, stop: int) -> Path:
    return folder / "parts" / law / f"runs-{start:07d}-{stop:07d}.parquet"


def bounds_part_path(folder: Path, start: int, stop: int) -> Path:
    """The part of the per-draw bounds of runs [start, stop) (a step of the campaign, shared by its laws)."""
    return folder / "bounds" / f"runs-{start:07d}-{stop:07d}.parquet"


def trajectory_part_path(folder: Path, law: str, start: int, stop: int) -> Path:
    return folder / "trajectories" / f"law={law}" / f"runs-{start:07d}-{stop:07d}.parquet"


def part_is_valid(path: Path, plan: Plan, law: str | None, start: int, stop: int, trajectories: bool = False) -> bool:
    """A part (of ``law``, or of the bounds for None) counts only if it reads whole, belongs to this plan and holds
    exactly its runs."""
    try:
        if parquet_metadata(path).get("fingerprint") not in plan.fingerprints:
            return False
        df = read_parquet(path)
    except Exception:  # truncated, corrupted, unreadable: fly it again
        return False
    if trajectories:
        return set(df["run"].unique()) == set(range(start, stop))  # every run of the chunk has its history
    return (
        len(df) == stop - start
        and (law is None or (df["law"] == law).all())
        and np.array_equal(np.sort(df["run"].to_numpy()), np.arange(start, stop))
    )


def store_law_part(folder: Path, plan: Plan, setup: Setup, law: str, start: int, stop: int, draws: np.ndarray,
                   out: np.ndarray, traj: list[np.ndarray] | None) -> None:
    """Store a flown chunk of ``law``: its trajectories (if recorded), then its runs part, the chunk's commit marker
    (the law, the chunk's draws, a record array, and its runs' terminal values)."""
    meta = {"fingerprint": plan.fingerprint, "law": law, "start": start, "stop": stop}
    spec = registry.get(law)
    if traj is not None:
        frames = []
        for j, rows in enumerate(traj):  # the law is the hive partition key (folder law=<law>), not a column
            f = trajectory_frame(setup, rows, spec)
            f.insert(0, "run", np.int64(start + j))
            frames.append(f)
        write_parquet(pd.concat(frames, ignore_index=True), trajectory_part_path(folder, law, start, stop), meta)
    table = columns_table({"law": law, **{name: draws[name] for name in draws.dtype.names},
                           **terminal_table(setup, out, spec)})
    write_parquet(table, part_path(folder, law, start, stop), meta)


def store_bounds_part(folder: Path, plan: Plan, start: int, stop: int, draws: np.ndarray, columns: dict) -> None:
    """Store the flown bounds of the draws of runs [start, stop)."""
    meta = {"fingerprint": plan.fingerprint, "bounds": True, "start": start, "stop": stop}
    write_parquet(bd.bounds_table(draws["run"], columns), bounds_part_path(folder, start, stop), meta)


_LOCKS: dict[str, int] = {}  # folders this process owns: real path -> locked file descriptor


def held_lock_fds() -> tuple[int, ...]:
    """The file descriptors of the folder locks this process holds (a forked worker closes them)."""
    return tuple(_LOCKS.values())


@contextmanager
def campaign_lock(folder: str | Path, command: str = "", create: bool = False):
    """Own a campaign folder while the block runs: an OS-level lock, released when the process ends.

    A second process asking for the same folder gets a CampaignError naming the holder.  Re-entrant
    within a process.  With ``create`` a missing folder is made, and removed again if the block fails
    before writing anything into it.
    """
    folder = Path(folder)
    check_output_path(folder, "‹out›" if create else "campaign folder")
    if folder.exists() and not folder.is_dir():
        raise CampaignError(f"‹out›: {folder} is a file, not a folder" if create else
                            f"{folder}: {not_a_folder(folder)}")
    key = os.path.realpath(folder)
    if key in _LOCKS:
        yield
        return
    made = create and not folder.exists()
    if create:
        make_folder(folder)
    elif not folder.is_dir():
        raise CampaignError(f"{folder}: {not_a_folder(folder)}")
    path = folder / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    except OSError as first:
        try:  # a read-only folder can still be locked for reading
            fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
        except OSError as exc:
            # no lock file to read: the first refusal (read-only file system, no permission) is the cause
            cause = first if exc.errno == errno.ENOENT else exc
            named = "‹out›: " if create else ""
            raise OutputError(cause.errno, f"{named}cannot write into {folder}: {cause.strerror or cause}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        holder = os.pread(fd, 300, 0).decode("utf-8", "replace").strip() or "starting"
        os.close(fd)
        raise CampaignError(f"{folder} is in use by another entryguide process ({holder}); "
                            "wait for it to end or stop it") from None
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"pid {os.getpid()}: {command or 'entryguide'}"[:280].encode() + b"\n", 0)
    except OSError:
        pass
    _LOCKS[key] = fd
    try:
        yield
    except BaseException:
        if made and [p.name for p in folder.iterdir()] == [LOCK_FILE]:
            os.unlink(path)
            folder.rmdir()
        raise
    finally:
        del _LOCKS[key]
        os.close(fd)


def lock_holder(folder: str | Path) -> str | None:
    """What holds ``folder``'s lock (the holder's pid and command) while another process flies it; None when
    no process does (nothing is created or written)."""
    path = Path(folder) / LOCK_FILE
    if os.path.realpath(folder) in _LOCKS:
        return None
    try:
        fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return os.pread(fd, 300, 0).decode("utf-8", "replace").strip() or "starting"
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def unfinished_hint(folder: Path) -> str:
    """How to finish the campaign in ``folder``: wait for the process flying it, else resume it."""
    holder = lock_holder(folder)
    if holder is not None:
        return f"it is being flown by another entryguide process ({holder}); wait for it to end"
    return f"complete it with: {resume_command(folder)}"


def prepare_folder(folder: Path, plan: Plan, resume: bool, command: str = "", kind: str = "montecarlo") -> Plan:
    """Check or create the campaign folder (its plan records ``command``, the one that starts it, and ``kind``, the
    command that resumes it: ``montecarlo`` or ``compare-laws``); on resume return the stored plan."""
    if resume:
        return read_plan(folder, "‹resume›")[0]
    check_new_folder(folder)
    make_folder(folder)
    write_json({**provenance(), "fingerprint": plan.fingerprint, "plan": plan.to_dict(), "command": command,
                "kind": kind}, folder / PLAN_FILE)
    return plan


DERIVED_FILES = (MANIFEST_FILE, "report.md", "report.html", "runs.parquet", "summary.csv", "summary.md")


def resumed_plan(folder: Path, plan: Plan, command: str = "") -> Plan:
    """The plan a resume flies: the stored one, or ``plan`` where it grows the stored one (then the
    folder's finished outputs go, the manifest first: they describe fewer runs; the plan records
    ``command`` among its growths)."""
    stored, record = read_plan(folder, "‹resume›")
    if not (plan.earlier and plan.earlier[-1] == (stored.runs, stored.fingerprint) and plan.runs > stored.runs):
        return stored
    for name in DERIVED_FILES:
        try:
            (folder / name).unlink()
        except FileNotFoundError:
            pass
        except OSError as exc:
            raise OutputError(exc.errno, f"‹resume›: cannot remove {folder / name}: {exc.strerror or exc}") from None
    grown = [*record.get("grown", []), {"from_runs": stored.runs, "to_runs": plan.runs, **provenance(),
                                        "command": command}]
    write_json({**record, "fingerprint": plan.fingerprint, "plan": plan.to_dict(), "grown": grown}, folder / PLAN_FILE)
    return plan


def check_new_folder(folder: Path) -> None:
    """CampaignError unless ``folder`` can take a new campaign (missing, or empty but for its lock)."""
    if (folder / PLAN_FILE).exists() or (folder / MANIFEST_FILE).exists():
        raise CampaignError(f"‹out›: {folder} already holds a campaign; {how_to_go_on(folder)}, or pick another "
                            "folder")
    if folder.exists() and not folder.is_dir():
        raise CampaignError(f"‹out›: {folder} is a file, not a folder")
    if folder.exists() and any(p.name != LOCK_FILE for p in folder.iterdir()):
        raise CampaignError(f"‹out›: {folder} exists and is not empty; pick a new or empty folder")


class CampaignResult:
    """A finished campaign: plan, folder, summary and manifest; ``runs`` is read from runs.parquet when asked."""

    def __init__(self, plan: Plan, folder: Path, summary: pd.DataFrame, manifest: dict):
        self.plan, self.folder, self.summary, self.manifest = plan, Path(folder), summary, manifest

    @cached_property
    def runs(self) -> pd.DataFrame:
        return read_parquet(self.folder / "runs.parquet")


def command_history(folder: Path, command: str) -> list[dict]:
    """The invocations that make the campaign in ``folder``, in order: the one that started it, each that
    grew it, and ``command`` (the one finishing it) when it is another, a resume (resumes interrupted in
    between are not listed: resuming changes no result); ``{"role", "command"}`` each, a command as
    typed (its paths relative to where it ran; "" where none was recorded)."""
    _, record = read_plan(folder)
    history = [{"role": "started", "command": record.get("command", "")}]
    history += [{"role": "grown", "command": g.get("command", "")} for g in record.get("grown", [])]
    if command != history[-1]["command"]:
        history.append({"role": "resumed", "command": command})
    return history


def assemble(plan: Plan, folder: Path, setup: Setup, reference: Reference, where: dict, wall: float, flown: int,
             command: str) -> CampaignResult:
    """The finished campaign from its parts: runs.parquet, the summary, and the manifest written last (its presence
    with ``"complete": true`` marks a finished campaign)."""
    schema = assemble_runs(plan, folder)
    summary = summary_of_batches(iter_parquet(folder / "runs.parquet", summary_columns(schema.names),
                                              categories=["law", "status"]), list(plan.laws), schema.names)
    write_text(summary.to_csv(index=False), folder / "summary.csv")
    write_text(summary_markdown(summary), folder / "summary.md")
    manifest = manifest_record(plan, folder, setup, reference, where, wall, flown, command)
    write_json(manifest, folder / MANIFEST_FILE)
    return CampaignResult(plan, folder, summary, manifest)


def assemble_runs(plan: Plan, folder: Path):
    """runs.parquet from the parts, streamed part by part, each law's joined with its draws' bounds (memory does
    not grow with the number of runs); returns its schema."""
    hint = resume_hint(folder)
    bounds_read: dict[tuple[int, int], object] = {}  # the bounds part last read (a law's chunks go in order)

    def part(law: str, start: int, stop: int):
        """The law's part of runs [start, stop) with its draws' bounds (checked: those runs, that law)."""
        path = part_path(folder, law, start, stop)
        table = read_campaign_file(path, hint, arrow=True)
        if not (np.array_equal(table.column("run").to_numpy(), np.arange(start, stop))
                and set(table.column("law").unique().to_pylist()) == {law}):
            raise CampaignError(f"{path} does not hold runs {start}-{stop - 1} of {law}; {hint}")
        if not bounds_flown(plan.config):
            return table
        a, b = plan.bound_chunk_of(start, stop)
        bounds_path = bounds_part_path(folder, a, b)
        if (a, b) not in bounds_read:
            bounds_read.clear()
            bounds_read[a, b] = read_campaign_file(bounds_path, hint, arrow=True)
        try:
            return bd.join_bounds(table, bounds_read[a, b].slice(start - a, stop - start))
        except (KeyError, ValueError, pa.ArrowException):
            raise CampaignError(f"{bounds_path} does not hold the bounds of runs {start}-{stop - 1}; {hint}") from None

    first = [part(law, *plan.chunks()[0]) for law in plan.laws]  # a law's parts share its columns
    try:
        schema = pa.unify_schemas([t.schema.remove_metadata() for t in first])
    except (ValueError, pa.ArrowException):
        raise CampaignError(f"{folder}: the parts of different laws have incompatible columns; {hint}") from None
    with parquet_appender(folder / "runs.parquet", schema, {"fingerprint": plan.fingerprint}) as append:
        for law in plan.laws:
            for start, stop in plan.chunks():
                append(part(law, start, stop))
    return schema


def manifest_record(plan: Plan, folder: Path, setup: Setup, reference: Reference, where: dict, wall: float,
                    flown: int, command: str) -> dict:
    """What manifest.json says of a finished campaign: the code that flew it, its commands, plan and machine."""
    return {
        "complete": True,
        **provenance(),  # the code that flew: version, git revision, source hash, kernel cache key
        "command": command,  # the invocation that finished it; the history: below
        "commands": command_history(folder, command),
        "fingerprint": plan.fingerprint,
        "root_seed": plan.config.montecarlo.seed,
        "sampling": plan.config.montecarlo.sampling,
        "runs": plan.runs,
        "laws": list(plan.laws),
        "backend": where["backend"],
        "scheduler": where["scheduler"],  # a Dask scheduler's address; None: local processes or a local cluster
        "workers": where["workers"],
        "runs_flown_this_invocation": flown,
        "wall_time_s": wall,
        "runs_per_s": flown / wall if wall > 0 and flown else None,
        "step_s": setup.numerics.step_s,
        "observer_gain_eps": setup.observer.observer_gain_eps,
        "reference": {
            "bank_at_entry_deg": reference.bank_high_deg,
            "bank_at_v_final_deg": reference.bank_low_deg,
            "nominal_downrange_error_km": reference.downrange_error_km,
            "nominal_altitude_error_km": reference.altitude_error_km,
            "t_final_s": reference.t_final_s,
        },
        "save_trajectories": plan.save_trajectories,
        "trajectory_step_s": plan.config.montecarlo.trajectory_step_s if plan.save_trajectories else None,
        "config": plan.to_dict()["config"],
        "versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "numba": numba.__version__,
            "pandas": pd.__version__,
        },
    }


def read_campaign_file(path: Path, fix: str, columns: list[str] | None = None, arrow: bool = False,
                       categories: list[str] | None = None):
    """A JSON or parquet file of a campaign folder (parquet: ``columns`` of it, ``categories`` as
    categoricals, or an arrow table if ``arrow``); missing or damaged: a CampaignError saying ``fix``."""
    try:
        if path.suffix == ".json":
            return read_json(path)
        return read_table(path, columns) if arrow else read_parquet(path, columns, categories)
    except FileNotFoundError:
        raise CampaignError(f"{path} is missing; {fix}") from None
    except (OSError, ValueError, pa.ArrowException) as exc:  # truncated, corrupted, not parquet / JSON
        raise CampaignError(f"{path} is damaged ({damage_detail(exc)}); {fix}") from None


#: a reader's complaint about a damaged file is quoted up to this many characters, whole sentences only
MAX_DETAIL_CHARS = 160


def damage_detail(exc: Exception) -> str:
    """What a reader said of a damaged file, in whole sentences: its first ones up to MAX_DETAIL_CHARS
    (a first sentence longer than that ends at a word, marked "..."), without pyarrow's
    "Could not open Parquet input source '<Buffer>': " preamble."""

    text = " ".join(str(exc).split()) or type(exc).__name__
    text = re.sub(r"^Could not open Parquet input source '[^']*': ", "", text)
    if len(text) <= MAX_DETAIL_CHARS:
        return text
    head = text[:MAX_DETAIL_CHARS]
    end = max(head.rfind(". "), head.rfind("! "), head.rfind("? "))
    return head[:end + 1] if end > 0 else head.rsplit(" ", 1)[0] + " ..."


KINDS = ("montecarlo", "compare-laws")  #: the commands that start (and resume) a campaign folder


def campaign_kind(folder: Path) -> str:
    """The command that started the campaign in ``folder`` (``montecarlo`` where none is recorded or readable)."""
    try:
        kind = read_json(Path(folder) / PLAN_FILE).get("kind")
    except (OSError, ValueError, AttributeError):
        return KINDS[0]
    return kind if kind in KINDS else KINDS[0]


def resume_command(folder: Path) -> str:
    """The command that completes (or rebuilds) the campaign in ``folder``: its own command with ``--resume``."""
    return f"entryguide {campaign_kind(folder)} --resume --out {folder}"


def how_to_go_on(folder: Path) -> str:
    """What to do with the campaign that ``folder`` holds: wait for the process flying it, or resume it."""
    holder = lock_holder(folder)
    if holder is not None:
        return f"it is being flown by another entryguide process ({holder}); wait for it to end"
    return f"resume it with: {resume_command(folder)}"


def resume_hint(folder: Path) -> str:
    return f"rebuild it with: {resume_command(folder)}"


def not_a_folder(folder: Path) -> str:
    """Why ``folder``, not a folder, holds no campaign: it is missing, or it is a file."""
    return "a file, not a campaign folder" if folder.exists() else "no such campaign folder"


def read_plan(folder: Path, option: str = "") -> tuple[Plan, dict]:
    """The plan stored in ``folder`` and the whole plan record; CampaignError if there is none."""
    folder = Path(folder)
    prefix = f"{option}: " if option else ""
    plan_file = folder / PLAN_FILE
    if not folder.is_dir():
        raise CampaignError(f"{prefix}{folder}: {not_a_folder(folder)}")
    if not plan_file.exists():
        raise CampaignError(f"{prefix}{folder} holds no campaign ({PLAN_FILE} missing)")
    record = read_campaign_file(plan_file, "the campaign's plan is lost: fly it again into a new folder")
    try:
        return Plan.from_dict(record["plan"], source=str(plan_file)), record
    except (KeyError, TypeError):
        raise CampaignError(f"{plan_file} is damaged (no plan); the campaign's plan is lost: "
                            "fly it again into a new folder") from None


def check_finished(folder: Path) -> dict:
    """The manifest of the finished campaign in ``folder``; CampaignError if it is not one."""
    read_plan(folder)
    path = Path(folder) / MANIFEST_FILE
    manifest = read_campaign_file(path, resume_hint(folder)) if path.exists() else {}
    if not (isinstance(manifest, dict) and manifest.get("complete")):
        raise CampaignError(f"{folder}: the campaign is not finished; {unfinished_hint(Path(folder))}")
    return manifest


def load_campaign(folder: str | Path, columns: list[str] | None = None,
                  categories: list[str] | None = None) -> tuple[Plan, pd.DataFrame, dict]:
    """Read a finished campaign: its plan, runs table (or only ``columns`` of it, ``categories`` as
    categoricals) and manifest."""
    folder = Path(folder)
    manifest = check_finished(folder)
    plan, _ = read_plan(folder)
    return plan, read_campaign_file(folder / "runs.parquet", resume_hint(folder), columns, categories=categories), manifest


def default_folder(prefix: str = "montecarlo") -> Path:
    """A new folder under ./runs named by the local time."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = Path("runs") / f"{prefix}-{stamp}"
    folder, n = base, 1
    while folder.exists():
        n += 1
        folder = base.with_name(f"{base.name}-{n}")
    return folder


def plan_from(source: Path, laws: list[str]) -> Plan:
    """A plan that flies ``laws`` on the draws of the finished campaign in ``source``, beside its
    own laws (every law on the same draws: paired); its stored parts are copied, not flown again."""
    try:
        check_finished(source)
    except CampaignError as exc:
        raise CampaignError(f"‹source›: {exc}") from None
    stored, _ = read_plan(source, "‹source›")
    new = [law for law in laws if law not in stored.laws]
    if not new:
        raise CampaignError(f"‹laws›: {source} already flew {', '.join(laws)}; name a law it did not fly "
                            f"(it flew {', '.join(stored.laws)})")
    return stored.successor(plan_with(stored.config, laws=[*stored.laws, *new]).config)


def check_finished_before_growing(folder: Path, runs: int) -> None:
    """CampaignError unless the campaign in ``folder`` is finished (an unfinished one is completed first)."""
    try:
        check_finished(folder)
    except CampaignError:
        raise CampaignError(f"‹runs›: the campaign in {folder} is not finished; complete it first with: "
                            f"entryguide montecarlo --resume --out {folder}, then grow it to {runs} runs") from None


def check_resume_options(folder: Path, config, cfg: Config | None, runs, laws, seed, save_trajectories: bool,
                         warn: Callable[[str], None]) -> None:
    """With resume, the options given must agree with the stored plan (each difference is named); a change of
    code since the campaign started is reported through ``warn``.  ``config``: the configuration option as given
    (None: not given), ``cfg`` what it reads as."""
    stored, record = read_plan(Path(folder), "‹resume›")
    now = provenance()
    if any(record.get(k) is not None and record.get(k) != v for k, v in now.items()):
        warn(f"warning: the campaign was started by {describe(record)} and is resumed by {describe(now)}; "
             "chunks flown by different code may differ")
    # what the options given define: the config (or else the stored one) with the options' values
    base = cfg if config is not None else stored.config
    given = _flatten(config_to_dict(plan_with(base, runs, seed, laws).config))
    have = _flatten(config_to_dict(stored.config))
    named = {"montecarlo.runs": ("runs", runs), "montecarlo.seed": ("seed", seed), "montecarlo.laws": ("laws", laws)}
    diffs = []
    for key in sorted(set(given) | set(have)):
        if given.get(key) != have.get(key):
            name, value = named.get(key, (None, None))
            who = option(name) if value not in (None, []) else f"‹config› {config}"
            diffs.append(f"{who} gives {key} = {excerpt(given.get(key))}, the campaign has {excerpt(have.get(key))}")
    if save_trajectories and not stored.save_trajectories:
        diffs.append("‹save_trajectories› was not given when the campaign started")
    if diffs:
        more = f" (and {len(diffs) - 2} more)" if len(diffs) > 2 else ""
        raise CampaignError(f"‹resume›: {'; '.join(diffs[:2])}{more}; resume with ‹out› alone")


def _flatten(tree: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = list(value) if isinstance(value, tuple) else value
    return out
