"""Where a cold compile goes: each kernel's own compile time (callees excluded) and LLVM's share.

Runs one ``entryguide`` command (default: ``single --law nussbaum --json``) in a fresh process on an
empty kernel cache, listening to numba's compile events: ``numba:compile`` (one per function compiled;
a cache hit sends none) gives each function's time with and without the compiles it triggered inside
it, ``numba:llvm_lock`` the time spent in LLVM (optimisation and code generation).

Usage:  python scripts/compile_profile.py [--top 25] [-- entryguide arguments ...]
"""
from __future__ import annotations

import argparse
import collections
import contextlib
import io
import os
import subprocess
import sys
import tempfile
import time

CHILD = "--child"


def child(argv: list[str], top: int) -> None:
    import numba.core.event as ev

    stack, own, total, count = [], collections.Counter(), collections.Counter(), collections.Counter()

    class Compiles(ev.Listener):
        def on_start(self, event):
            func = getattr((event.data or {}).get("dispatcher"), "py_func", None)
            stack.append([f"{getattr(func, '__module__', '?')}.{getattr(func, '__qualname__', '?')}",
                          time.perf_counter(), 0.0])

        def on_end(self, event):
            name, t0, inner = stack.pop()
            dt = time.perf_counter() - t0
            total[name] += dt
            own[name] += dt - inner
            count[name] += 1
            if stack:
                stack[-1][2] += dt

    llvm = ev.TimingListener()
    ev.register("numba:compile", Compiles())
    ev.register("numba:llvm_lock", llvm)
    t0 = time.perf_counter()
    from entryguide.cli import app

    sys.argv = ["entryguide", *argv]
    with contextlib.suppress(SystemExit), contextlib.redirect_stdout(io.StringIO()):
        app()
    wall = time.perf_counter() - t0
    print(f"entryguide {' '.join(argv)}: {wall:.1f} s in the process, {sum(own.values()):.1f} s compiling "
          f"({len(own)} functions), of which LLVM {llvm.duration if llvm.done else 0.0:.1f} s")
    print("    own s  with callees s  compiles  function")
    for name, seconds in own.most_common(top):
        print(f"{seconds:9.2f} {total[name]:15.2f} {count[name]:9d}  {name}")


def main() -> None:
    if sys.argv[1:2] == [CHILD]:
        child(sys.argv[3:], int(sys.argv[2]))
        return
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("command", nargs="*", default=["single", "--law", "nussbaum", "--json"])
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as cache:
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_JIT"}
        env["NUMBA_CACHE_DIR"] = cache
        subprocess.run([sys.executable, __file__, CHILD, str(args.top), *args.command], env=env, check=True,
                       cwd=cache)


if __name__ == "__main__":
    main()
