"""Warm start-up of the commands: whole `entryguide` processes, with the kernel cache and the reference store filled.

Prints the wall time (min, median and max of --repeat runs, after one warm-up run that fills
the compiled-kernel cache, the stored reference and Python's bytecode cache) and the median CPU
time (user + system, the command's processes and their workers) of
  * `entryguide single --law nussbaum` (the terminal report) and the same with `--json`;
  * a 10-run `entryguide montecarlo --law hgogl --no-progress` into a new temporary folder each run;
  * the floor every command that flies stands on: `python -c "import numba"`;
then the packages that take longest to import in `entryguide single --law nussbaum`
(``python -X importtime``: the self times of their modules, summed per top-level package).

Issue 23's targets, warm: `single` at most 1.0 s, the 10-run `montecarlo` at most 2.0 s.  The
figures are printed, never judged: on a shared machine read them beside the floor (and the CPU
times, which other jobs disturb less than the wall times).

Usage:  python scripts/bench_startup.py [--repeat 5] [--top 12] [--command "CMD"]

``--command`` times another `entryguide` (e.g. an earlier tree: ``--command "env PYTHONPATH=OLD python -m
entryguide"``, run from a folder outside this checkout) instead of the installed one.
"""
from __future__ import annotations

import argparse
import os
import resource
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path


def entryguide_command() -> list[str]:
    """The installed `entryguide` script beside this Python, else ``python -m entryguide``."""
    script = Path(sys.executable).with_name("entryguide")
    return [str(script)] if script.exists() else [sys.executable, "-m", "entryguide"]


def environment() -> dict[str, str]:
    """This environment with Python's bytecode cache on (as a user's is) and the kernels compiled."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE", "NUMBA_DISABLE_JIT")}


def timed(command: list[str], env: dict[str, str], folder: Path | None = None) -> tuple[float, float]:
    """(wall s, CPU s) of one run of ``command`` (``folder``, if given, is removed first: a new campaign)."""
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        sys.exit(f"{' '.join(command)} failed ({r.returncode}):\n{r.stderr[-2000:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def import_offenders(command: list[str], env: dict[str, str], top: int) -> list[tuple[str, float]]:
    """The ``top`` top-level packages by summed self import time (s) in one run of ``command``."""
    r = subprocess.run(command, env={**env, "PYTHONPROFILEIMPORTTIME": "1"}, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    per_package: Counter = Counter()
    for line in r.stderr.splitlines():
        if not line.startswith("import time:") or line.count("|") != 2:
            continue
        self_us, _, name = (part.strip() for part in line[len("import time:"):].split("|"))
        if self_us.isdigit():
            per_package[name.split(".")[0]] += int(self_us) / 1e6
    return per_package.most_common(top)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="counted runs of each command (after one warm-up)")
    ap.add_argument("--top", type=int, default=12, help="packages listed by import time")
    ap.add_argument("--command", help="the entryguide command to time (default: the installed script)")
    args = ap.parse_args()
    env = environment()
    eg = shlex.split(args.command) if args.command else entryguide_command()
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        campaign = Path(tmp) / "campaign"
        cases = [
            ("entryguide single --law nussbaum", eg + ["single", "--law", "nussbaum"], None),
            ("entryguide single --law nussbaum --json", eg + ["single", "--law", "nussbaum", "--json"], None),
            ("entryguide montecarlo --runs 10 --law hgogl", eg + ["montecarlo", "--runs", "10", "--law", "hgogl",
                                                                 "--out", str(campaign), "--no-progress"], campaign),
            ('floor: python -c "import numba"', [sys.executable, "-c", "import numba"], None),
        ]
        print(f"{os.cpu_count()} cores, Python {sys.version.split()[0]}; seconds of whole processes, "
              f"{args.repeat} runs after 1 warm-up (caches filled, bytecode cache on)")
        print(f"{'command':46s} {'wall min':>8s} {'median':>7s} {'max':>7s} {'CPU median':>11s}")
        for label, command, folder in cases:
            timed(command, env, folder)  # warm-up: compiles the kernels and stores the reference if needed
            walls, cpus = zip(*(timed(command, env, folder) for _ in range(args.repeat)))
            print(f"{label:46s} {min(walls):8.3f} {statistics.median(walls):7.3f} {max(walls):7.3f} "
                  f"{statistics.median(cpus):11.3f}")
    print(f"\nimport time of `{' '.join(eg)} single --law nussbaum` by top-level package (self times summed, s):")
    for package, seconds in import_offenders(eg + ["single", "--law", "nussbaum"], env, args.top):
        print(f"  {package:24s} {seconds:6.3f}")


if __name__ == "__main__":
    main()
