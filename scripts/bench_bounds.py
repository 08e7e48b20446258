"""What the per-draw bounds cost a campaign: `entryguide montecarlo` with and without them, side by side.

Flies the same campaign (``--runs`` runs of ``--law``, the default Table 2 dispersions, seed 20190425, default
workers) through the command line, with the bounds (the default) and with ``[montecarlo] bounds = false``,
alternating the two ``--pairs`` times, each in a fresh process and folder, and prints each one's wall time and
CPU time (user + system of the process and its workers) with the median ratio of the pairs.  Start-up and the
kernel cache are included (the cache is warmed by a first, unmeasured pair).

Usage:  python scripts/bench_bounds.py [--runs 10000] [--law hgogl] [--pairs 3] [--config FILE]
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _campaign(args, folder: Path, bounds: bool) -> tuple[float, float]:
    config = folder.parent / f"{folder.name}.toml"
    base = Path(args.config).read_text() if args.config else ""
    config.write_text(base + f"\n[montecarlo]\nbounds = {'true' if bounds else 'false'}\n")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "entryguide", "montecarlo", "--runs", str(args.runs), "--law", args.law,
                    "--config", str(config), "--out", str(folder), "--no-progress"], check=True,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10_000)
    ap.add_argument("--law", default="hgogl")
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--config", default=None, help="a TOML overlay (its [montecarlo] must not set bounds)")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores; montecarlo --runs {args.runs} --law {args.law}"
          + (f" --config {args.config}" if args.config else "") + "; wall and CPU seconds")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _campaign(args, tmp / "warm_on", True)  # fills the kernel cache, unmeasured
        ratios_wall, ratios_cpu = [], []
        for i in range(args.pairs):
            order = (True, False) if i % 2 == 0 else (False, True)
            got = {b: _campaign(args, tmp / f"p{i}_{'on' if b else 'off'}", b) for b in order}
            (w1, c1), (w0, c0) = got[True], got[False]
            ratios_wall.append(w1 / w0)
            ratios_cpu.append(c1 / c0)
            print(f"pair {i + 1}: with bounds {w1:6.2f} s wall, {c1:6.2f} s CPU; without {w0:6.2f} s wall, "
                  f"{c0:6.2f} s CPU; ratio {w1 / w0:.3f} wall, {c1 / c0:.3f} CPU")
        print(f"median ratio with / without bounds: {statistics.median(ratios_wall):.3f} wall, "
              f"{statistics.median(ratios_cpu):.3f} CPU")


if __name__ == "__main__":
    main()
