"""Where a campaign's chunks fly: worker processes on this machine, or a Dask cluster.

A backend calls ``fn(context, task)`` for every task on its workers and hands each
result to ``on_result(task, result)`` in the campaign process, in completion order
and exactly once per task, whatever happens to the workers: the tasks of a lost
worker fly again elsewhere, and a result that arrives twice is stored once.  ``fn``
is a pure function of its arguments (the campaign passes the chunk task), so where a
task flies does not change its result.  At most ``WINDOW_PER_WORKER`` tasks per
worker are in flight, so the campaign process holds a bounded number of results
whatever the number of tasks.

* ``local``: a pool of forked worker processes (one worker: the campaign process
  itself).  Workers die with the campaign process and never hold its folder lock.
* ``dask``: a ``dask.distributed`` cluster (the optional extra ``entryguide[dask]``):
  an existing one reached at a scheduler address, or, without one, a local cluster on
  the loopback interface started for the campaign and closed with it.  Every result
  carries the source hash and kernel-cache key of the worker that flew it; a worker
  running other code is refused.  A scheduler address is checked in
  :mod:`entryguide.campaign.dask_scheduler`, and probed before distributed's Client meets it in
  :mod:`entryguide.campaign.dask_probe`.

Nothing here imports Dask until a Dask backend is opened.
"""
from __future__ import annotations

import ctypes
import logging
import math
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
import uuid
from concurrent.futures import FIRST_COMPLETED, CancelledError, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable, Iterator, Sequence

from entryguide._jit import cache_key
from entryguide.campaign.dask_scheduler import check_scheduler_address, probe_scheduler
from entryguide.errors import CampaignError, ConfigError, Error
from entryguide.provenance import source_sha256

BACKENDS = ("local", "dask")
DASK_INSTALL = 'pip install "entryguide[dask]"'
MAX_RESTARTS = 5  # pool restarts (local) or re-submissions of one task (dask) before giving up
MAX_WORKERS_PER_CORE = 4  # more processes only add memory (about 150 MB each) and contention
PARENT_POLL_S = 0.5  # a local worker checks this often that its parent is alive
WINDOW_PER_WORKER = 4  # tasks in flight per worker: one flying, three queued (the campaign process may lag)
CONNECT_TIMEOUT_S = 10.0  # default of --scheduler-timeout: waiting for a Dask scheduler to answer
MAX_SCHEDULER_TIMEOUT_S = 600.0  # --scheduler-timeout is in (0, MAX_SCHEDULER_TIMEOUT_S]
# A local cluster is on the loopback interface: a worker that does not answer within 3 s is dead
# (distributed's default, 30 s, stalled the campaign that long after a worker was lost).  Its
# workers do not run Dask's statistical profiler (a stack sample every 10 ms): with it a 10k-run
# campaign on 2 cores flew at about 570 runs/s, without it at 900-1300 (noisy, shared machine).
LOCAL_CLUSTER_CONFIG = {"distributed.comm.timeouts.connect": "3s", "distributed.worker.profile.enabled": False}
# every server of a local cluster listens on the loopback interface only (its HTTP server on a free port)
LOCAL_SCHEDULER = {"dashboard": False, "dashboard_address": "127.0.0.1:0"}


def usable_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def check_workers(workers: int | None) -> int:
    """The worker count: default the usable cores; refused beyond MAX_WORKERS_PER_CORE per core."""
    cores = usable_cores()
    if workers is None:
        return cores
    limit = MAX_WORKERS_PER_CORE * cores
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= limit:
        raise ConfigError("‹workers›", f"must be in [1, {limit}] ({MAX_WORKERS_PER_CORE} per usable CPU core, "
                          f"{cores} here), got {workers!r}")
    return workers


@dataclass(frozen=True)
class BackendChoice:
    """Where to fly: ``name`` local or dask; ``workers`` for local ones; ``scheduler`` an existing Dask cluster,
    ``timeout`` how long (s) its scheduler has to answer."""

    name: str = "local"
    workers: int = 1
    scheduler: str | None = None
    timeout: float = CONNECT_TIMEOUT_S


def check_backend(name: "str | BackendChoice" = "local", workers: int | None = None, scheduler: str | None = None,
                  scheduler_timeout: float | None = None) -> BackendChoice:
    """Validate the backend options; ConfigError naming the option (and how to install Dask) otherwise.

    Nothing is connected here: the address is checked for its form only (see
    :func:`probe_scheduler`).  A BackendChoice already checked is returned as it is.
    """
    if isinstance(name, BackendChoice):
        return name
    if name not in BACKENDS:
        raise ConfigError("‹backend›", f"must be one of {', '.join(BACKENDS)}, got {name!r}")
    if scheduler is not None and name != "dask":
        raise ConfigError("‹scheduler›", "needs ‹backend› dask")
    if scheduler_timeout is not None and scheduler is None:
        raise ConfigError("‹scheduler_timeout›", "needs ‹scheduler› ADDRESS (a local cluster answers at once)")
    timeout = check_scheduler_timeout(scheduler_timeout)
    if scheduler is not None:
        scheduler = check_scheduler_address(scheduler)
        if workers is not None:
            raise ConfigError("‹workers›", "cannot be combined with ‹scheduler›: the cluster has its own workers")
    workers = check_workers(workers) if scheduler is None else 0
    if name == "dask":
        _import_distributed()
    return BackendChoice(name, workers, scheduler, timeout)


def check_scheduler_timeout(timeout: float | None) -> float:
    """The scheduler's time to answer (s): default CONNECT_TIMEOUT_S, else in (0, MAX_SCHEDULER_TIMEOUT_S]."""
    if timeout is None:
        return CONNECT_TIMEOUT_S
    if (isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not math.isfinite(timeout)
            or not 0 < timeout <= MAX_SCHEDULER_TIMEOUT_S):
        raise ConfigError("‹scheduler_timeout›", f"must be a number of seconds in (0, {MAX_SCHEDULER_TIMEOUT_S:g}], "
                          f"got {timeout!r}")
    return float(timeout)


def _import_distributed():
    """The ``distributed`` module for the campaign's side (a task on a worker imports its own); a ConfigError saying
    how to install it when it is not."""
    try:
        import distributed  # lazy: an optional dependency (the dask extra)
    except ImportError:
        raise ConfigError("‹backend›", f"dask is not installed; install the extra with: {DASK_INSTALL}") from None
    return distributed


@contextmanager
def open_backend(choice: BackendChoice, close_in_workers: Sequence[int] = ()) -> Iterator["LocalBackend | DaskBackend"]:
    """The backend for ``choice``, started (or connected) for the block and stopped after it.

    ``close_in_workers``: file descriptors a forked local worker closes at once (the
    campaign's folder locks).  Errors reaching a cluster are CampaignErrors.
    """
    if choice.name == "local":
        yield LocalBackend(choice.workers, tuple(close_in_workers))
        return
    distributed = _import_distributed()
    import dask  # lazy: an optional dependency (the dask extra; loaded already by distributed)

    cluster = None
    if choice.scheduler is not None:  # a server that is not a Dask scheduler is refused before distributed meets it
        probe_scheduler(choice.scheduler, choice.timeout)
    settings = {} if choice.scheduler else LOCAL_CLUSTER_CONFIG
    with dask.config.set(settings), _quiet(choice.scheduler is None):
        if choice.scheduler is None:
            cluster = distributed.LocalCluster(n_workers=choice.workers, threads_per_worker=1, processes=True,
                                               host="127.0.0.1", dashboard_address=None,
                                               scheduler_kwargs=LOCAL_SCHEDULER, silence_logs=logging.CRITICAL)
        try:
            address = cluster.scheduler_address if cluster is not None else choice.scheduler
            try:
                client = distributed.Client(cluster if cluster is not None else address, timeout=choice.timeout,
                                            set_as_default=False)
            except Exception as exc:  # noqa: BLE001 - past the probe, whatever a scheduler does is one line too
                if cluster is not None and not isinstance(exc, (OSError, TimeoutError, ValueError)):
                    raise
                detail = " ".join(str(exc).split())[:120] or type(exc).__name__
                raise CampaignError(f"‹scheduler›: cannot reach a Dask scheduler at {address} ({detail})") from None
            try:
                yield DaskBackend(client, choice.scheduler)
            finally:
                client.close()
        finally:
            if cluster is not None:
                cluster.close()


@contextmanager
def _quiet(local: bool):
    """Keep distributed's own log lines (a lost worker, its restart) out of the campaign's output for a
    local cluster: the campaign reports what it does about them."""
    if not local:
        yield
        return
    logger = logging.getLogger("distributed")
    level = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(level)


# ------------------------------------------------------------------ local -----

_POOL: dict = {}  # in a pool worker: the function and context of its tasks


def _init_pool_worker(parent_pid: int, close_fds: tuple[int, ...], fn: Callable, context) -> None:
    """Initializer of a pool worker: it must not outlive the campaign process, nor hold its folder lock, nor answer
    Ctrl-C, SIGTERM or SIGHUP as the campaign does (the terminal sends SIGINT to the whole process group: the campaign process stops its workers,
    and a worker waiting for its next chunk would otherwise print a KeyboardInterrupt traceback)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for sig in (signal.SIGTERM, signal.SIGHUP):  # the campaign's own stop handlers (inherited through fork): a
        signal.signal(sig, signal.SIG_DFL)  # worker the pool terminates ends without a KeyboardInterrupt traceback
    for fd in close_fds:  # inherited through fork; closing (not unlocking) leaves the parent's lock
        try:
            os.close(fd)
        except OSError:
            pass
    _die_with_parent(parent_pid)
    _POOL.update(fn=fn, context=context)


def _pool_call(task):
    return _POOL["fn"](_POOL["context"], task)


def _die_with_parent(parent_pid: int) -> None:
    """End this process within PARENT_POLL_S once ``parent_pid`` is gone, whatever signal killed it.

    Linux: the kernel sends SIGKILL when the parent dies (prctl PR_SET_PDEATHSIG); everywhere: a
    daemon thread polls the parent pid (a worker's parent never changes while it lives).
    """
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    if os.getppid() != parent_pid:  # the parent died before the line above
        os._exit(1)
    threading.Thread(target=watch, name="entryguide-parent-watch", daemon=True).start()


def _mp_context():
    methods = mp.get_all_start_methods()
    # fork inherits the compiled kernels; elsewhere workers load them from the kernel cache
    return mp.get_context("fork" if "fork" in methods else "spawn")


class LocalBackend:
    """Worker processes on this machine (forked from the campaign process), or the process itself."""

    name = "local"

    def __init__(self, workers: int, close_in_workers: tuple[int, ...] = ()):
        self.workers = workers
        self._close_fds = close_in_workers

    def describe(self) -> dict:
        return {"backend": "local", "scheduler": None, "workers": self.workers}

    def run(self, fn: Callable, context, tasks: Sequence, on_result: Callable, notify: Callable = print) -> None:
        """``on_result(task, fn(context, task))`` for every task, once each (see the module docstring)."""
        if self.workers == 1:
            for task in tasks:
                on_result(task, fn(context, task))
            return
        pending = dict(enumerate(tasks))  # not stored yet, in order
        restarts = 0
        while pending:
            pool = ProcessPoolExecutor(max_workers=min(self.workers, len(pending)), mp_context=_mp_context(),
                                       initializer=_init_pool_worker,
                                       initargs=(os.getpid(), self._close_fds, fn, context))
            try:
                queue = iter(list(pending))
                running: dict = {}

                def submit_next() -> None:
                    i = next(queue, None)
                    if i is not None:
                        running[pool.submit(_pool_call, pending[i])] = i

                for _ in range(WINDOW_PER_WORKER * self.workers):
                    submit_next()
                while running:
                    done, _ = wait(running, return_when=FIRST_COMPLETED)
                    for fut in done:
                        i = running.pop(fut)
                        result = fut.result()  # BrokenProcessPool when a worker died
                        on_result(pending.pop(i), result)
                        submit_next()
            except BrokenProcessPool:
                restarts += 1
                pool.shutdown(wait=False, cancel_futures=True)
                if restarts > MAX_RESTARTS:
                    raise CampaignError(f"worker processes died {restarts} times; saved chunks are kept, "
                                        "re-run with ‹resume›") from None
                notify(f"a worker process died; restarting the pool and re-flying {len(pending)} unfinished chunks")
                continue
            except BaseException:
                procs = list((getattr(pool, "_processes", None) or {}).values())
                pool.shutdown(wait=False, cancel_futures=True)
                for proc in procs:  # do not leave workers flying chunks nobody will store
                    proc.terminate()
                raise
            pool.shutdown(wait=True)


# ------------------------------------------------------------------- dask -----

def code_identity() -> tuple[str, str]:
    """(source hash, kernel-cache key) of the running entryguide: what a worker must share with the client."""
    return source_sha256(), cache_key()


def _context(context):
    """A task returning its argument: the context lives on the cluster and is re-made from it if lost."""
    return context


def _dask_call(fn: Callable, context, task):
    """Run ``fn(context, task)`` on a Dask worker; returns (worker, its code identity, result)."""
    try:
        from distributed import get_worker  # lazy: an optional dependency (loaded on a Dask worker)

        where = get_worker().address
    except (ImportError, ValueError):
        where = f"pid {os.getpid()}"
    return where, code_identity(), fn(context, task)


class DaskBackend:
    """A ``dask.distributed`` cluster reached through ``client``."""

    name = "dask"

    def __init__(self, client, scheduler: str | None):
        self.client = client
        self.scheduler = scheduler  # None: the local cluster started for the campaign
        self.workers = self._threads()

    def _threads(self) -> int:
        try:
            return int(sum(self.client.nthreads().values()))
        except Exception:  # noqa: BLE001 - a busy scheduler: the count is informative only
            return 0

    def describe(self) -> dict:
        return {"backend": "dask", "scheduler": self.scheduler, "workers": self.workers}

    def _where(self) -> str:
        return f"the Dask scheduler at {self.scheduler}" if self.scheduler else "the local Dask cluster"

    def run(self, fn: Callable, context, tasks: Sequence, on_result: Callable, notify: Callable = print) -> None:
        """``on_result(task, fn(context, task))`` for every task, once each (see the module docstring)."""
        if not tasks:
            return
        client = self.client
        mine = code_identity()
        token = uuid.uuid4().hex[:12]
        ctx = client.submit(_context, context, key=f"entryguide-context-{token}", pure=False)
        queue = iter(range(len(tasks)))
        running: dict = {}  # future -> task index
        attempts = [0] * len(tasks)
        stored = set()
        window_at = [0.0, WINDOW_PER_WORKER]
        ac = _import_distributed().as_completed(loop=client.loop)

        def window() -> int:
            now = time.monotonic()
            if now - window_at[0] > 1.0:  # a cluster may grow or shrink while the campaign flies
                window_at[:] = [now, max(WINDOW_PER_WORKER, WINDOW_PER_WORKER * self._threads())]
            return window_at[1]

        def submit(i: int) -> None:
            attempts[i] += 1
            fut = client.submit(_dask_call, fn, ctx, tasks[i], key=f"entryguide-{_label(tasks[i])}-{token}-{attempts[i]}",
                                pure=False)
            running[fut] = i
            ac.add(fut)

        def refill() -> None:
            while len(running) < window():
                i = next(queue, None)
                if i is None:
                    return
                submit(i)

        try:
            refill()
            for fut in ac:
                i = running.pop(fut)
                try:
                    where, identity, result = fut.result()
                except Exception as exc:  # noqa: BLE001 - sorted below
                    if getattr(exc, "reason", None) == "scheduler-connection-lost":
                        raise ConnectionError("connection lost") from None  # reported below
                    if _worker_lost(exc):
                        if attempts[i] > MAX_RESTARTS:
                            raise CampaignError(f"chunk {_label(tasks[i])} lost its worker {attempts[i]} times on "
                                                f"{self._where()}; saved chunks are kept, re-run with ‹resume›") from None
                        notify(f"a Dask worker was lost; re-flying chunk {_label(tasks[i])}")
                        submit(i)
                        continue
                    raise  # the scheduler is gone (below), or the task itself failed: a bug, shown as such
                finally:
                    fut.release()
                if identity != mine:
                    raise CampaignError(f"Dask worker {where} runs other entryguide code (source {identity[0]}, "
                                        f"kernels {identity[1]}) than this process (source {mine[0]}, kernels "
                                        f"{mine[1]}); install the same entryguide on the workers")
                if i not in stored:  # a task flown twice is stored once
                    stored.add(i)
                    on_result(tasks[i], result)
                refill()
        except (OSError, TimeoutError) as exc:
            if isinstance(exc, Error):  # e.g. OutputError: the campaign folder cannot be written
                raise
            detail = " ".join(str(exc).split())[:60] or type(exc).__name__
            raise CampaignError(f"lost {self._where()} ({detail}); saved chunks are kept, re-run with "
                                "‹resume›") from None
        finally:
            try:
                if running:  # interrupted or failed: nobody will store these
                    client.cancel(list(running), force=True)
                ctx.release()
            except Exception:  # noqa: BLE001 - the cluster is already gone
                pass


def _worker_lost(exc: BaseException) -> bool:
    """True for the errors of a task whose worker died (or was lost) rather than of the task itself."""
    lost = (_import_distributed().KilledWorker, CancelledError)
    return isinstance(exc, lost) or type(exc).__name__ in ("FutureCancelledError",)


def _label(task) -> str:
    """A readable name of a task (law and runs) for keys and messages."""
    law, start, stop = (getattr(task, k, None) for k in ("law", "start", "stop"))
    return f"{law}-{start}-{stop}" if law is not None else str(task)[:40]
