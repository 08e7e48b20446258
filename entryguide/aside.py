"""A cold start's second core: the flown laws' kernels compile in a helper process beside the loop.

On an empty kernel cache the closed loop is two thirds of the compile, and it does not need
the laws' kernels (it takes them as first-class functions).  A command names what it will
fly (:func:`expect`); at its first compile (``_jit.on_first_compile``: never on a warm
start) a helper process starts that compiles those laws' kernels (and, for a campaign, the
bound flights') into the same cache while this process compiles the loop; :func:`join`
waits for it where this process would compile them itself, and then loads them.  Nothing
starts for what is cached, nor with ``NUMBA_DISABLE_JIT=1``.  The helper reads its standard
input, a pipe from this process, and exits when it closes: it never outlives the command.
A failed or slow helper costs only time: this process compiles what it did not.

Run as ``python -m entryguide.aside [--bounds] LAW ...``.
"""
from __future__ import annotations

import atexit
import os
import subprocess
import sys
import threading

BOUNDS = "--bounds"
JOIN_TIMEOUT_S = 120.0  # beyond this the caller compiles on its own

_expected: list[str] = []  # what the command will fly and has not needed yet
_pending: dict[str, subprocess.Popen] = {}  # what the running helper compiles -> the helper
_hooked = False  # _start is registered with _jit.on_first_compile (with NUMBA_DISABLE_JIT=1 it never runs)


def expect(laws, bounds: bool = False) -> None:
    """This command will fly ``laws`` (registered names) and, with ``bounds``, the bound flights."""
    global _hooked
    _expected.extend(name for name in [*laws, *([BOUNDS] if bounds else [])] if name not in _expected)
    if not _hooked:
        from entryguide._jit import on_first_compile

        _hooked = True
        on_first_compile(_start)


def _worth_compiling(name: str) -> bool:
    """Whether the helper would leave ``name``'s kernels in the cache for this process: cacheable, not cached."""
    from entryguide import laws as registry
    from entryguide._jit import is_cached, keeps_cache
    from entryguide.core import extremes

    kernel = extremes.fly_constant_bank_batch if name == BOUNDS else registry.get(name).law.command
    return keeps_cache(kernel) and not is_cached(kernel)


def _start() -> None:
    """Compile in a helper what is expected, cacheable and not cached (at most one helper at a time)."""
    names = [name for name in _expected if _worth_compiling(name)]
    if _pending or not names:
        return
    try:
        helper = subprocess.Popen([sys.executable, "-m", "entryguide.aside", *names], stdin=subprocess.PIPE,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:
        return
    atexit.register(_stop, helper)
    for name in names:
        _pending[name] = helper


def join(name: str) -> None:
    """``name`` (a law, or BOUNDS) is needed now: wait (at most JOIN_TIMEOUT_S) if the helper compiles it."""
    if name in _expected:
        _expected.remove(name)
    helper = _pending.pop(name, None)
    if helper is not None:
        try:
            helper.wait(timeout=JOIN_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            pass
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


def main(names: list[str]) -> None:
    """The helper: compile the kernels of the laws in ``names`` and, with BOUNDS among them, the bound flights'."""
    threading.Thread(target=_exit_with_parent, daemon=True).start()
    from entryguide import laws as registry

    for name in names:
        if name == BOUNDS:
            from numba import types

            from entryguide.core.extremes import fly_constant_bank_batch

            # as bounds.fly_physical_extremes calls it (C-contiguous float64 arrays); numba types, not a
            # string: the cache's index keys an entry by the signature object it was compiled for
            fly_constant_bank_batch.compile((types.float64[::1], types.float64[:, ::1], types.float64,
                                             types.float64[:, ::1]))
        else:
            registry.get(name).kernels


if __name__ == "__main__":
    main(sys.argv[1:])
    os._exit(0)  # not a normal shutdown: the watching thread holds stdin's lock (the interpreter would abort)
