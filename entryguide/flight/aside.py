"""A cold start's second core: the flown laws' loops and kernels compile in a helper process.

On an empty kernel cache a command compiles the reference designer's loop first (the
linear-bank law's build), then the loop of every law it flies.  It names what it will fly
(:func:`expect`); at its first compile (``_jit.on_first_compile``: never on a warm start) a
helper process starts that compiles, into the same cache, each law's plain loop build
(:mod:`entryguide.core.loop_plain`: what the paper's runs fly), the bound flights' kernels
(for a campaign), then each law's own kernels (what the full loop calls; first for a law with
its own guidance cycle, which always flies the full loop).  It reports each item as it starts
and ends; :func:`join` waits where this process needs an item the helper is compiling (or has
compiled) and returns at once for one it has not started (this process compiles it itself).
Once every expected law and the bounds are joined, the helper is stopped.  Nothing starts for
what is cached, nor with ``NUMBA_DISABLE_JIT=1``.  The helper reads its standard input, a pipe
from this process, and exits when it closes: it never outlives the command.  A failed or slow
helper costs only time: this process compiles what it did not.

Run as ``python -m entryguide.flight.aside [--bounds] LAW ...``.
"""
from __future__ import annotations

import atexit
import os
import subprocess
import sys
import threading

from numba import types

from entryguide._jit import is_cached, keeps_cache, on_first_compile
from entryguide.core.contract import kernel_functions
from entryguide.core.loop_plain import plain_loop
from entryguide.plugin import registry

BOUNDS = "--bounds"
JOIN_TIMEOUT_S = 120.0  # beyond this the caller compiles on its own
PLAIN, KERNELS = "plain", "kernels"  # a law's two items: its plain loop build, its own kernels (the full loop's)

_expected: list[str] = []  # what the command will fly and has not needed yet
_pending: dict[str, subprocess.Popen] = {}  # what the running helper works on and is not joined -> the helper
_hooked = False  # _start is registered with _jit.on_first_compile (with NUMBA_DISABLE_JIT=1 it never runs)


class _Progress:
    """What the helper reported: the items it started and those it finished (a reader thread fills it)."""

    def __init__(self, helper: subprocess.Popen):
        self.started: set[str] = set()
        self.finished: set[str] = set()
        self.ended = False  # the helper closed its output (it exited, or was stopped)
        self.changed = threading.Condition()
        threading.Thread(target=self._read, args=(helper,), daemon=True).start()

    def _read(self, helper: subprocess.Popen) -> None:
        for line in helper.stdout:
            what, _, item = line.strip().partition(" ")
            with self.changed:
                (self.started if what == "start" else self.finished).add(item)
                self.changed.notify_all()
        with self.changed:
            self.ended = True
            self.changed.notify_all()

    def wait(self, item: str, timeout: float) -> None:
        """Until ``item`` is finished, or the helper ended or has not started it."""
        with self.changed:
            self.changed.wait_for(lambda: item in self.finished or self.ended or item not in self.started, timeout)


_progress: dict[int, _Progress] = {}  # helper pid -> its progress


def expect(laws, bounds: bool = False) -> None:
    """This command will fly ``laws`` (registered names) and, with ``bounds``, the bound flights."""
    global _hooked
    _expected.extend(name for name in [*laws, *([BOUNDS] if bounds else [])] if name not in _expected)
    if not _hooked:
        _hooked = True
        on_first_compile(_start)


def item(name: str, kind: str = PLAIN) -> str:
    """The helper's name of law ``name``'s item ``kind`` (PLAIN or KERNELS), or of the bounds (``name`` BOUNDS)."""
    return name if name == BOUNDS else f"{kind}:{name}"


def own_cycle(name: str) -> bool:
    """Whether law ``name`` has its own guidance cycle (``Law.cycle_parameter``: it always flies the full loop, so
    there is no plain build to make)."""
    return registry.get(name).law.cycle_parameter is not None


def _first_kernel(name: str):
    """The kernel whose cache entry tells whether ``name``'s first item is compiled (see :func:`main`'s order)."""
    if name == BOUNDS:
        # lazy: only the bound flights need it; at import it would cost every single flight 1.5 ms (8 ms uncached)
        from entryguide.core.extremes import fly_constant_bank_batch

        return fly_constant_bank_batch
    if own_cycle(name):
        return registry.get(name).law.command
    return plain_loop(kernel_functions(registry.get(name).law)).fly_batch


def _worth_compiling(name: str) -> bool:
    """Whether the helper would leave ``name``'s first item in the cache for this process: cacheable, not cached."""
    kernel = _first_kernel(name)
    return keeps_cache(kernel) and not is_cached(kernel)


def _start() -> None:
    """Compile in a helper what is expected, cacheable and not cached (at most one helper at a time)."""
    names = [name for name in _expected if _worth_compiling(name)]
    if _pending or not names:
        return
    try:
        helper = subprocess.Popen([sys.executable, "-m", "entryguide.flight.aside", *names], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    except OSError:
        return
    atexit.register(_stop, helper)
    _progress[helper.pid] = _Progress(helper)
    for name in names:
        _pending[name] = helper


def join(name: str, plain: bool = True) -> None:
    """``name`` (a law, or BOUNDS) is needed now, as its plain build (``plain``) or its kernels.

    Waits (at most JOIN_TIMEOUT_S) if the helper compiles that item or has compiled it; returns at
    once if it has not started it.  The helper stops once nothing expected is left to join.
    """
    if name in _expected:
        _expected.remove(name)
    helper = _pending.pop(name, None)
    if helper is not None:
        _progress[helper.pid].wait(item(name, PLAIN if plain else KERNELS), JOIN_TIMEOUT_S)
        if not any(h is helper for h in _pending.values()):
            _stop(helper)


def _stop(helper: subprocess.Popen) -> None:
    if helper.poll() is None:
        helper.kill()
        helper.wait()
    if helper.stdin and not helper.stdin.closed:
        helper.stdin.close()


def _exit_with_parent() -> None:
    sys.stdin.buffer.read()  # returns at end of file: the parent closed the pipe, or died
    os._exit(0)


def _say(what: str, name: str) -> None:
    print(what, name, flush=True)


def main(names: list[str]) -> None:
    """The helper: compile the items of ``names`` (laws, and BOUNDS for the bound flights'), reporting each."""
    threading.Thread(target=_exit_with_parent, daemon=True).start()

    laws = [n for n in names if n != BOUNDS]
    plains = [n for n in laws if not own_cycle(n)]
    order = ([item(n, KERNELS) if own_cycle(n) else item(n, PLAIN) for n in laws] + [BOUNDS] * (BOUNDS in names)
             + [item(n, KERNELS) for n in plains])
    vec, mat = types.float64[::1], types.float64[:, ::1]
    for work in order:
        kind, _, name = work.partition(":")
        if work == BOUNDS:
            _say("start", work)
            # as bounds.fly_physical_extremes calls it (C-contiguous float64 arrays); numba types, not a
            # string: the cache's index keys an entry by the signature object it was compiled for
            _first_kernel(BOUNDS).compile((vec, mat, types.float64, mat))
        elif kind == PLAIN:
            build = _first_kernel(name)
            if is_cached(build):
                continue
            _say("start", work)
            # as simulate.fly_many calls it (law argument NO_LAW, an int); its fly, as fly_entry calls it,
            # compiles with it
            build.compile((vec, mat, types.int64, mat, mat, types.float64, types.int64, types.float64[:, :, ::1],
                           types.int64[::1], mat))
        else:
            _say("start", work)
            registry.get(name).kernels
        _say("done", work)


if __name__ == "__main__":
    main(sys.argv[1:])
    os._exit(0)  # not a normal shutdown: the watching thread holds stdin's lock (the interpreter would abort)
