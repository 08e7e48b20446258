"""Per-run kernel cost of this checkout against an earlier commit, measured side by side.

The machine's speed drifts by tens of % within a minute (shared cores), so the two trees are
measured at the same time, each pinned to its own core, then again with the cores swapped;
the ratio of the two passes taken together is what the figure means.  The other commit is
exported with ``git archive`` into a temporary folder (its own kernel cache there too) and
imported through PYTHONPATH; both fly the default campaign's draws with ``fly_many``, which
every version since the first campaign has had.

Usage:  python scripts/bench_against.py REV [--runs 200] [--laws nussbaum hgogl]
Example: python scripts/bench_against.py 8a7cf0c   # the code before the laws became plug-ins
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PASS = """
import sys, time
from entryguide.campaign import campaign_inputs, plan_with
from entryguide.model import Config
from entryguide.simulate import fly_many
runs, laws = int(sys.argv[1]), sys.argv[2:]
setup, ref, draws, _ = campaign_inputs(plan_with(Config(), runs=runs).config)
factors = draws[["mass_factor", "density_factor", "cl_factor", "cd_factor"]].to_numpy()
for law in laws:
    fly_many(setup, law, factors[:2], ref)  # compile or load the cache
for law in laws:
    best = float("inf")
    for _ in range(15):
        t0 = time.process_time()
        fly_many(setup, law, factors, ref)
        best = min(best, time.process_time() - t0)
    print(law, best / runs * 1e3)
"""


def _passes(trees: dict, runs: int, laws: list[str]) -> dict:
    """Both trees at once, tree i on core i; {tree: {law: ms/run}}."""
    procs = {}
    for core, (name, (path, cache)) in enumerate(trees.items()):
        env = dict(os.environ, PYTHONPATH=str(path), NUMBA_CACHE_DIR=str(cache))
        cmd = ["taskset", "-c", str(core % (os.cpu_count() or 1)), sys.executable, "-c", PASS, str(runs), *laws]
        procs[name] = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True, cwd=tempfile.gettempdir())
    out = {}
    for name, p in procs.items():
        text, _ = p.communicate()
        if p.returncode != 0:
            sys.exit(f"{name}: the benchmark pass failed")
        out[name] = {law: float(ms) for law, ms in (line.split() for line in text.splitlines())}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rev", help="the earlier commit (any git revision)")
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--laws", nargs="+", default=["nussbaum", "hgogl"])
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        old.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.rev], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", str(old)], input=archive.stdout, check=True)
        here = {"this checkout": (ROOT, Path(tmp) / "cache-new"), args.rev: (old, Path(tmp) / "cache-old")}
        first = _passes(here, args.runs, args.laws)
        second = _passes(dict(reversed(list(here.items()))), args.runs, args.laws)  # cores swapped
    print(f"kernel ms/run, best of 15 passes of {args.runs} default-campaign runs, process time; two rounds, "
          "the trees side by side on separate cores, swapped in the second")
    for law in args.laws:
        new = [r["this checkout"][law] for r in (first, second)]
        old_ms = [r[args.rev][law] for r in (first, second)]
        print(f"{law:10s} {args.rev}: {old_ms[0]:.3f} / {old_ms[1]:.3f}   this checkout: {new[0]:.3f} / {new[1]:.3f}"
              f"   ratio {sum(new) / sum(old_ms):.2f}")


if __name__ == "__main__":
    main()
