"""The benchmark harness: what a run, a campaign, a start and a compile cost, this checkout alone or side by side
with another commit; ``--write`` puts each table into its block of docs/benchmarks.md.

Subcommands (``python scripts/bench.py SUB --help`` for their options):

  kernel             per-run kernel cost of every law (``fly_many``), alternating bursts pinned to one core;
                     with ``--rev REV`` that commit's beside this checkout's, and the ratio
  variants           what each part of the flight-like loop, the full loop build and the atmosphere models
                     cost when on alone in the paper's loop, side by side in one worker
  reference-kernels  standalone numba kernels of the HGOGL and Nussbaum closed loops (``bench_standalone.py``):
                     their agreement with the project's terminal values on the same draws, then their time per
                     run against the project's ``fly_batch`` and ``fly_many`` + ``fly_bounds``, and scipy's
  campaign           CLI ``montecarlo`` law-runs per second with and without the bounds, at several sizes and
                     worker counts, peak memory; optionally the report and ``compare-laws``
  startup            warm ``single``, ``single --json`` and a 10-run ``montecarlo`` against ``python -c "import
                     numba"`` measured in the same run; the slowest imports
  compile            cold compile per law on an empty cache; ``--plugin`` what an added or edited law compiles;
                     ``--profile`` where a cold compile goes (numba's compile events)
  versus REV         kernel, reference-kernels, startup, compile and campaign with ``--rev REV``

The careful part is shared (``bench_trees.py``): the other commit is exported once with ``git archive`` into
``$XDG_CACHE_HOME/entryguide-bench`` (with its own kernel cache) and imported through PYTHONPATH; per-run
costs are bursts in worker processes pinned to one core, taken in turn (A, B, B, A, ...), each figure a
cell's fastest burst with its median beside it; whole commands alternate between the trees too.
Figures are printed (and written), never judged by a test.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_page as page  # noqa: E402  (scripts/, beside this file)
import bench_trees as bt  # noqa: E402

ROOT = bt.ROOT
CONFIGS = ROOT / "configs"
PAPER_LAWS = ("nussbaum", "hgogl")


def scratch_folder():
    return tempfile.TemporaryDirectory(prefix="entryguide-bench-")


def overlay_of(path: str | None) -> dict:
    """A TOML file's tables (a configuration overlay), or {} for the defaults."""
    return tomllib.loads(Path(path).read_text()) if path else {}


def cell(fastest_median: tuple[float, float]) -> str:
    return f"{page.number(fastest_median[0])} ({page.number(fastest_median[1])})"


def met(value: float, limit: float, at_most: bool = True) -> str:
    ok = value <= limit if at_most else value >= limit
    return "met" if ok else "not met"


# ------------------------------------------------------------------------------------ kernel -----

def kernel(args) -> None:
    """Per-run kernel cost of each law in each tree, alternating bursts on one core."""
    with scratch_folder() as tmp:
        trees = bt.trees(args.rev, Path(tmp))
        prov = page.Provenance({t.name: t.commit for t in trees})
        workers = {t.name: bt.tree_worker(t, args.core) for t in trees}
        try:
            have = {name: w.ask(op="laws")["laws"] for name, w in workers.items()}
            laws = args.laws or have[bt.THIS]
            overlay = overlay_of(args.config)
            for name, w in workers.items():
                for law in laws:
                    if law in have[name]:
                        w.ask(op="prepare", key=law, law=law, runs=args.runs, overlay=overlay)
            cells = {(name, law): (lambda w=w, law=law: w.ask(op="burst", key=law, what=args.what)["ms"])
                     for name, w in workers.items() for law in laws if law in have[name]}
            ms = {key: bt.fastest_median(v) for key, v in bt.alternate(cells, args.reps).items()}
        finally:
            for w in workers.values():
                w.close()
    names = [t.name for t in trees]
    if len(names) == 1:
        hgogl = ms.get((bt.THIS, "hgogl"), (float("nan"),))[0]
        rows = [[law, ms[(bt.THIS, law)][0], ms[(bt.THIS, law)][1], 1e3 / ms[(bt.THIS, law)][0],
                 ms[(bt.THIS, law)][0] / hgogl] for law in laws]
        columns = ["law", "ms per run (fastest)", "median", "runs/s/core", "× hgogl"]
    else:
        old, new = names
        rows = [[law, cell(ms[(old, law)]) if (old, law) in ms else "—", cell(ms[(new, law)]),
                 ms[(new, law)][0] / ms[(old, law)][0] if (old, law) in ms else "—",
                 ms[(new, law)][1] / ms[(old, law)][1] if (old, law) in ms else "—"] for law in laws]
        columns = ["law", f"{old} ms per run", f"{new} ms per run", f"ratio {new} / {old}", "ratio of medians"]
    what = {"fly_many": "`fly_many` (packing and kernel)", "kernel": "the loop build's `fly_batch` alone"}[args.what]
    notes = [page.table(columns, rows),
             f"Process time of {what} per run, over bursts of {args.runs} runs of the default campaign's draws"
             f"{' in ' + args.config if args.config else ''}; one worker per tree pinned to core {args.core}, "
             f"{args.reps} bursts per cell, taken in turn: fastest burst (median)."]
    if (bt.THIS, "fnpeg") in ms:
        fnpeg = ms[(bt.THIS, "fnpeg")][0]
        notes.append(f"Issue 36's target, fnpeg at most 5 ms per run per core: {page.number(fnpeg)} ms, "
                     f"{met(fnpeg, 5.0)}.")
    name = "kernel" + (f"-{Path(args.config).stem}" if args.config else "")
    page.emit(name, prov, notes, args.write)


# ---------------------------------------------------------------------------------- variants -----

def variants_of(runs: int) -> list[tuple[str, dict, str]]:
    """(label, configuration overlay, build) of each variant of the paper's loop."""
    flight = tomllib.loads((CONFIGS / "flight.toml").read_text())
    realistic = tomllib.loads((CONFIGS / "mars-realistic-fixed-vf.toml").read_text())
    profiles = {"model": "profiles", "file": str(CONFIGS / "profiles-example.csv")}
    mission = tomllib.loads((CONFIGS / "mars-realistic.toml").read_text())
    velocity_end = {**mission, "targets": {**mission["targets"], "deploy": {"trigger": "velocity"}},
                    "navigation": {"enabled": False}}
    return [
        ("paper loop (the law's plain build)", {}, "auto"),
        ("paper loop, the full loop build", {}, "full"),
        ("1 Hz guidance cycle", {"guidance": flight["guidance"]}, "auto"),
        ("bank actuator", {"actuator": flight["actuator"]}, "auto"),
        ("lateral logic", {"lateral": flight["lateral"]}, "auto"),
        ("sensor errors (no noise)", {"sensors": {k: v for k, v in realistic["sensors"].items()
                                                  if not k.endswith("_noise_ms2")}}, "auto"),
        ("1 Hz cycle + sensor noise", {"guidance": flight["guidance"], "sensors": realistic["sensors"]}, "auto"),
        ("all of flight.toml", {k: v for k, v in flight.items() if k != "montecarlo"}, "auto"),
        ("Gauss-Markov atmosphere, 10 %", {"atmosphere": {"perturbation": {"model": "gauss-markov",
                                                                           "sigma_pct": 10.0}}}, "auto"),
        ("density profiles (configs/profiles-example.csv)", {"atmosphere": {"perturbation": profiles}}, "auto"),
        (END_BASE, velocity_end, "auto"),
        (END_NAV, {**velocity_end, "navigation": mission["navigation"]}, "auto"),
        (END_RANGE, {**velocity_end, "targets": mission["targets"]}, "auto"),
        (END_BOTH, mission, "auto"),
    ]


END_BASE = "mars-realistic.toml, velocity trigger, navigation off"  #: the end of flight's costs (issue 35) against this
END_NAV = "mars-realistic.toml, velocity trigger, navigation on"
END_RANGE = "mars-realistic.toml, range trigger, navigation off"
END_BOTH = "mars-realistic.toml as it is: range trigger, navigation on"


def variants(args) -> None:
    """What each variant of the paper's loop costs per run, side by side in one worker per law."""
    with scratch_folder() as tmp:
        tree = bt.this_checkout(Path(tmp))
        prov = page.Provenance({tree.name: tree.commit})
        rows, same = [], {}
        for law in args.laws:
            w = bt.tree_worker(tree, args.core)
            try:
                builds = {}
                for i, (label, overlay, build) in enumerate(variants_of(args.runs)):
                    got = w.ask(op="prepare", key=str(i), law=law, runs=args.runs, overlay=overlay, build=build)
                    builds[i] = "full" if got["features"] or build == "full" else "plain"
                same[law] = w.ask(op="digest", key="0") == w.ask(op="digest", key="1")
                cells = {i: (lambda w=w, i=i: w.ask(op="burst", key=str(i), what="fly_many")["ms"]) for i in builds}
                ms = {i: bt.fastest_median(v) for i, v in bt.alternate(cells, args.reps).items()}
            finally:
                w.close()
            for i, (label, _, _) in enumerate(variants_of(args.runs)):
                rows.append([label, law, builds[i], ms[i][0], ms[i][1], ms[i][0] / ms[0][0]])
    notes = [page.table(["variant", "law", "loop build", "ms per run (fastest)", "median", "× paper loop"], rows),
             f"Process time of `fly_many` per run over bursts of {args.runs} runs of the default campaign's draws, "
             f"each variant's configuration the paper's with one part on; the variants of a law in one worker "
             f"pinned to core {args.core}, {args.reps} bursts each, taken in turn.",
             "The full loop build flies the paper's runs bit for bit as the law's plain build: "
             + ", ".join(f"{law} {'yes' if ok else 'NO'}" for law, ok in same.items()) + ".",
             _end_of_flight_cost(rows)]
    page.emit("variants", prov, notes, args.write)


def _end_of_flight_cost(rows: list) -> str:
    """What navigation and the range trigger cost per run against the same campaign without them (issue 35's target:
    at most 10 %), per law, from the variants' fastest bursts."""
    parts = []
    for law in dict.fromkeys(r[1] for r in rows):
        ms = {r[0]: r[3] for r in rows if r[1] == law}
        base = ms[END_BASE]
        parts.append(f"{law}: navigation x {ms[END_NAV] / base:.3f}, range trigger x {ms[END_RANGE] / base:.3f}, "
                     f"both x {ms[END_BOTH] / base:.3f} ({met(ms[END_BOTH] / base, 1.10)} the target, at most 1.10)")
    return ("The end of flight's cost (issue 35), against `mars-realistic.toml` flown with the velocity trigger and "
            "navigation off: " + "; ".join(parts) + ".")


# ------------------------------------------------------------------------- reference kernels -----

STANDALONE = ("scalar", "lanes-step", "lanes-stage")
STANDALONE_LABELS = {
    "scalar": "standalone, plain scalar kernel (one run at a time, float locals, nothing allocated in the loop)",
    "lanes-step": "standalone, 64 lanes struct-of-arrays, finished lanes masked, one lane loop per RK4 step",
    "lanes-stage": "standalone, 64 lanes struct-of-arrays, finished lanes masked, one lane loop per RK4 stage",
}


def _agreement_text(law: str, tree: str, a: dict) -> str:
    return (f"{law}, {tree}: over {a['runs']} draws the standalone scalar kernel's terminal values are the "
            f"project's bit for bit in {a['bitwise_equal_runs']} runs (status equal in {a['status_equal']}); at most "
            f"{page.number(a['max_abs_downrange_m'])} m in downrange, {page.number(a['max_abs_altitude_m'])} m in "
            f"altitude, {page.number(a['max_abs_t_final_s'])} s in final time; {page.number(a['rhs_per_run'])} "
            f"right-hand sides per run; the batched kernels' results equal the scalar one's: "
            f"{'yes' if a['lanes_equal_scalar'] else 'NO'}.")


def reference_kernels(args) -> None:
    """The standalone kernels checked against the project's terminal values, then timed beside its kernel."""
    with scratch_folder() as tmp:
        tmp = Path(tmp)
        trees = bt.trees(args.rev, tmp)
        prov = page.Provenance({t.name: t.commit for t in trees})
        workers = {t.name: bt.tree_worker(t, args.core) for t in trees}
        alone = bt.standalone_worker(args.core, tmp)
        agreements, cells, inputs = [], {}, {}
        try:
            for law in args.laws:
                for name, w in workers.items():
                    w.ask(op="prepare", key=law, law=law, runs=args.runs, overlay={})
                    path = inputs[(name, law)] = str(tmp / f"{law}-{len(inputs)}.npz")
                    w.ask(op="export", key=law, path=path)
                    alone.ask(op="load", key=f"{name}/{law}", path=path)
                    agreements.append(_agreement_text(law, name, alone.ask(op="check", key=f"{name}/{law}")))
                    for what in ("kernel", "fly_many_bounds"):
                        cells[(law, name, what)] = lambda w=w, law=law, what=what: w.ask(op="burst", key=law,
                                                                                         what=what)["ms"]
                for kernel in STANDALONE:
                    cells[(law, "standalone", kernel)] = lambda law=law, kernel=kernel: alone.ask(
                        op="burst", key=f"{bt.THIS}/{law}", kernel=kernel)["ms"]
            ms = {key: bt.fastest_median(v) for key, v in bt.alternate(cells, args.reps).items()}
            rhs = {law: alone.ask(op="check", key=f"{bt.THIS}/{law}")["rhs_per_run"] for law in args.laws}
        finally:
            for w in [*workers.values(), alone]:
                w.close()
        scipy = _scipy_rows(trees[-1], args, inputs) if args.scipy_runs else {}
    notes = []
    for law in args.laws:
        notes.append(_reference_table(law, ms, rhs[law], [t.name for t in trees], scipy.get(law)))
    notes.append(f"Process time per run on the default campaign's first {args.runs} draws (Table 2, seed "
                 f"20190425); every cell a worker process pinned to core {args.core}, the cells' bursts taken in "
                 f"turn, {args.reps} each: the fastest (its median in the last column). ns per RHS: µs per run over "
                 "the right-hand sides the standalone kernel evaluates per run (the project's loop takes the same "
                 "steps and located events). *kernel only* is the loop build's `fly_batch` on the packed "
                 "parameters; `fly_many` + `fly_bounds` is what a campaign task flies for one law: the packing, "
                 "the kernel and the draws' two bound flights.")
    notes += agreements
    page.emit("reference-kernels", prov, notes, args.write)


def _reference_table(law: str, ms: dict, rhs: float, names: list[str], scipy: dict | None) -> str:
    """One law's table: the standalone kernels, the project's kernel and campaign task in each tree, scipy."""
    best = min(ms[(law, "standalone", k)][0] for k in STANDALONE if k != "scalar")
    rows = [[STANDALONE_LABELS[k], *_speeds(ms[(law, "standalone", k)], rhs, best)] for k in STANDALONE]
    for name in names:
        rows.append([f"the project's `fly_batch` (kernel only), {name}",
                     *_speeds(ms[(law, name, "kernel")], rhs, best)])
        rows.append([f"the project's `fly_many` + `fly_bounds`, {name}",
                     *_speeds(ms[(law, name, "fly_many_bounds")], None, best)])
    text = []
    if scipy:
        rows.append([f"plain Python + scipy `solve_ivp` (RK45, rtol 1e-8), {scipy['runs']} runs, wall time",
                     scipy["ms"] * 1e3, scipy["ms"] * 1e6 / scipy["rhs"], 1e3 / scipy["ms"], "—", scipy["ms"] / best])
        text.append(f"scipy's runs (their own {page.number(scipy['rhs'])} right-hand sides per run) end at most "
                    f"{page.number(scipy['max_downrange_m'])} m from the project's RK4 in downrange.")
    ratios = [(name, ms[(law, name, "kernel")][0] / best) for name in names]
    text.insert(0, "Issue 36's target, the project's kernel at most 1.3 × the batched standalone kernel's time per "
                "run: " + "; ".join(f"{name} {page.number(r)}, {met(r, 1.3)}" for name, r in ratios) + ".")
    columns = ["version", "µs per run", "ns per RHS", "runs/s/core", "median µs", "× batched standalone"]
    return f"**{law}**\n\n" + page.table(columns, rows) + "\n\n" + " ".join(text)


def _speeds(fastest_median: tuple[float, float], rhs: float | None, best: float) -> list:
    fast, median = fastest_median
    return [fast * 1e3, fast * 1e6 / rhs if rhs else "—", 1e3 / fast, median * 1e3, fast / best]


def _scipy_rows(tree: bt.Tree, args, inputs: dict) -> dict:
    """scipy's closed loop on the first ``--scipy-runs`` draws of each law (a worker with NUMBA_DISABLE_JIT=1)."""
    import numpy as np

    w = bt.Worker([sys.executable, str(bt.SCRIPTS / "bench_worker.py")], tree.env(NUMBA_DISABLE_JIT="1"),
                  tree.scratch, args.core)
    try:
        out = {}
        for law in args.laws:
            got = w.ask(op="scipy", law=law, runs=args.scipy_runs)
            project = np.load(inputs[(tree.name, law)])["project"][:args.scipy_runs, 2 + 6]  # downrange s, m
            out[law] = dict(got, runs=args.scipy_runs,
                            max_downrange_m=float(np.max(np.abs(np.array(got["downrange_m"]) - project))))
        return out
    finally:
        w.close()


# ---------------------------------------------------------------------------------- campaign -----

def _montecarlo(tree: bt.Tree, runs: int, laws: list[str], workers: int, backend: str, bounds: bool,
                folder: Path) -> dict | None:
    """One ``montecarlo`` campaign through the CLI, timed with its memory; None when the tree has no bounds to
    turn off (its configuration refuses ``[montecarlo] bounds``)."""
    config = tree.scratch / f"bounds-{'on' if bounds else 'off'}.toml"
    config.write_text(f"[montecarlo]\nbounds = {'true' if bounds else 'false'}\n")
    shutil.rmtree(folder, ignore_errors=True)
    argv = tree.command("montecarlo", "--runs", str(runs), *[a for law in laws for a in ("--law", law)],
                        "--workers", str(workers), "--backend", backend, "--no-progress", "--out", str(folder),
                        *(["--config", str(config)] if not bounds else []))
    return bt.run_timed(argv, tree.env(), tree.scratch, memory=True, refused_ok=not bounds)


def campaign(args) -> None:
    """Law-runs per second of CLI campaigns with and without the bounds, their memory, optionally the report."""
    with scratch_folder() as tmp:
        trees = bt.trees(args.rev, Path(tmp))
        prov = page.Provenance({t.name: t.commit for t in trees})
        for t in trees:  # unmeasured: compiles or loads what a campaign flies, stores the reference
            _montecarlo(t, 20, args.laws, min(args.workers), args.backend, True, t.scratch / "warm")
        rows, reports = [], []
        for n in args.sizes:
            for workers in args.workers:
                for pair in range(args.pairs):
                    for t in (trees if pair % 2 == 0 else trees[::-1]):
                        folder = t.scratch / f"mc-{n}-{workers}"
                        order = (True, False) if pair % 2 == 0 else (False, True)
                        got = {b: _montecarlo(t, n, args.laws, workers, args.backend, b, folder / str(b))
                               for b in order}
                        on, off = got[True], got[False]
                        law_runs = n * len(args.laws)
                        rows.append([n, workers, t.name, law_runs / on["wall_s"],
                                     law_runs / off["wall_s"] if off else "no bounds in this tree",
                                     on["wall_s"] / off["wall_s"] if off else "—", on["cpu_s"], on["peak_mb"],
                                     on["pss_mb"]])
                        if args.report and pair == 0:
                            r = bt.run_timed(t.command("report", str(folder / "True")), t.env(), t.scratch,
                                             memory=True)
                            reports.append([n, workers, t.name, r["wall_s"], r["peak_mb"], r["pss_mb"]])
                        shutil.rmtree(folder, ignore_errors=True)
        compare = _compare_laws(trees, args.compare_laws) if args.compare_laws else None
    columns = ["runs", "workers", "tree", "law-runs/s with bounds", "without", "wall with / without",
               "CPU s with bounds", "largest process MB", "all processes MB"]
    laws = " ".join(f"--law {law}" for law in args.laws)
    notes = [page.table(columns, rows),
             f"Whole `entryguide montecarlo --runs N {laws} --workers W --backend {args.backend}` processes (start-up "
             "included, kernels and reference warm), with the bounds (the default) and with `[montecarlo] bounds = "
             f"false`, in turn, {args.pairs} pair(s) each: law-runs per second of wall time. CPU: user + system of "
             "the campaign and its workers. *largest process*: the peak resident set of the campaign process or "
             "of its largest worker (`wait4`); *all processes*: the peak of their summed proportional set sizes "
             "(Pss), sampled every 0.1 s."]
    notes += _campaign_targets(rows, args)
    if reports:
        notes.append(page.table(["runs", "workers", "tree", "`entryguide report` s", "largest process MB",
                                 "all processes MB"], reports))
    if compare:
        notes.append(compare)
    page.emit(args.block or "campaign" + ("-dask" if args.backend == "dask" else ""), prov, notes, args.write)


def _campaign_targets(rows: list, args) -> list[str]:
    notes = []
    for row in rows:
        if row[0] == 10_000 and row[1] == 2 and row[2] == bt.THIS:
            notes.append(f"Issue 36's target, at least 5,000 law-runs/s with bounds on 2 workers for a 10,000-run "
                         f"campaign: {page.number(row[3])}, {met(row[3], 5000.0, at_most=False)}.")
            break
    mine = [row for row in rows if row[2] == bt.THIS]
    for n in sorted({row[0] for row in mine}):
        rate = {row[1]: row[3] for row in mine if row[0] == n}
        if 1 in rate and len(rate) > 1:
            notes.append(f"Parallel efficiency at {n:,} runs, with bounds: " + ", ".join(
                f"{w} workers {page.number(rate[w] / (w * rate[1]) * 100)} %" for w in sorted(rate) if w > 1)
                + " (law-runs/s over the workers times one worker's).")
    if len({row[0] for row in mine}) > 1:
        small, large = min(mine, key=lambda r: r[0]), max(mine, key=lambda r: r[0])
        notes.append(f"Memory from {small[0]:,} to {large[0]:,} runs (all processes): {page.number(small[8])} to "
                     f"{page.number(large[8])} MB, × {page.number(large[8] / small[8])}.")
    return notes


def _compare_laws(trees: list, repeat: int) -> str:
    """The default ``compare-laws`` (1000 runs of the paper's laws, report and extras), warm, in turn."""
    walls = {t.name: [] for t in trees}
    for i in range(repeat + 1):  # the first round is unmeasured: it fills the reference store and the caches
        for t in (trees if i % 2 == 0 else trees[::-1]):
            folder = t.scratch / f"cl-{i}"
            got = bt.run_timed(t.command("compare-laws", "--no-progress", "--out", str(folder)), t.env(), t.scratch)
            shutil.rmtree(folder, ignore_errors=True)
            if i:
                walls[t.name].append(got["wall_s"])
    rows = [[name, *bt.fastest_median(w)] for name, w in walls.items()]
    return page.table(["default `entryguide compare-laws`, warm", "wall s (fastest)", "median"], rows)


# ----------------------------------------------------------------------------------- startup -----

def startup(args) -> None:
    """Warm starts of whole commands beside the floor every command that flies stands on, in the same run."""
    with scratch_folder() as tmp:
        trees = bt.trees(args.rev, Path(tmp))
        prov = page.Provenance({t.name: t.commit for t in trees})
        floor = [sys.executable, "-c", "import numba"]
        cases = {"`entryguide single --law nussbaum`": ("single", "--law", "nussbaum"),
                 "`entryguide single --law nussbaum --json`": ("single", "--law", "nussbaum", "--json"),
                 "`entryguide montecarlo --runs 10 --law hgogl`": ("montecarlo", "--runs", "10", "--law", "hgogl",
                                                                   "--no-progress", "--out", "mc10")}
        cells = {("floor", bt.THIS): lambda: bt.run_timed(floor, trees[-1].env(), trees[-1].scratch)}
        for label, argv in cases.items():
            for t in trees:
                def one(t=t, argv=argv):
                    shutil.rmtree(t.scratch / "mc10", ignore_errors=True)
                    return bt.run_timed(t.command(*argv), t.env(), t.scratch)
                cells[(label, t.name)] = one
        for f in cells.values():
            f()  # warm-up: kernels compiled or loaded, the reference stored, the bytecode cache written
        runs = bt.alternate(cells, args.repeat)
        top = _import_offenders(trees[-1], args.top) if args.top else []
    import statistics

    floor_median = statistics.median(r["wall_s"] for r in runs[("floor", bt.THIS)])
    rows, ratios = [], {}
    for (label, name), got in runs.items():
        walls = [r["wall_s"] for r in got]
        median = statistics.median(walls)
        ratios[(label, name)] = median / floor_median
        rows.append([label if label != "floor" else '`python -c "import numba"` (the floor)', name, min(walls),
                     median, max(walls), statistics.median(r["cpu_s"] for r in got), median / floor_median])
    notes = [page.table(["command", "tree", "wall s (fastest)", "median", "slowest", "CPU s median", "× floor"],
                        rows),
             f"Whole processes, warm (kernel cache, stored reference and bytecode cache filled by one unmeasured "
             f"run each), {args.repeat} runs of each taken in turn; CPU: user + system. × floor: median over the "
             "floor's median, measured in the same run."]
    single, mc = ratios.get((list(cases)[0], bt.THIS)), ratios.get((list(cases)[2], bt.THIS))
    notes.append(f"Issue 36's targets: warm `single` at most 1.5 × the floor: {page.number(single)}, "
                 f"{met(single, 1.5)}; a warm 10-run `montecarlo` at most 2.5 ×: {page.number(mc)}, {met(mc, 2.5)}.")
    if top:
        notes.append(f"Import time of `entryguide single --law nussbaum`, {bt.THIS}, by top-level package "
                     "(`python -X importtime`, self times summed):\n\n" + page.table(["package", "s"], top))
    page.emit("startup", prov, notes, args.write)


def _import_offenders(tree: bt.Tree, top: int) -> list[list]:
    from collections import Counter

    done = subprocess.run(tree.command("single", "--law", "nussbaum"), env=tree.env(PYTHONPROFILEIMPORTTIME="1"),
                          cwd=tree.scratch, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    per_package: Counter = Counter()
    for line in done.stderr.splitlines():
        if line.startswith("import time:") and line.count("|") == 2:
            self_us, _, name = (part.strip() for part in line[len("import time:"):].split("|"))
            if self_us.isdigit():
                per_package[name.split(".")[0]] += int(self_us) / 1e6
    return [[f"`{name}`", seconds] for name, seconds in per_package.most_common(top)]


# ----------------------------------------------------------------------------------- compile -----

COMPILE_EVERY_LAW = """
import time
t0 = time.perf_counter()
from entryguide.plugin.registry import USER_LAWS
from entryguide.flight.simulate import compile_kernels
compile_kernels(laws=USER_LAWS)  # the loop builds and every law's kernels
print(f"{time.perf_counter() - t0:.3f}")
"""


def compile_(args) -> None:
    """Cold compile per law: ``single --law L --json`` in turn on each tree's empty kernel cache."""
    with scratch_folder() as tmp:
        tmp = Path(tmp)
        trees = bt.trees(args.rev, tmp)
        prov = page.Provenance({t.name: t.commit for t in trees})
        have = {}
        for t in trees:
            w = bt.tree_worker(t, bt.default_core())
            have[t.name] = w.ask(op="laws")["laws"]
            w.close()
        laws = args.laws or have[bt.THIS]
        caches = {t.name: tmp / f"cold-cache-{i}" for i, t in enumerate(trees)}
        walls = {}
        for i, law in enumerate(laws):
            for t in (trees if i % 2 == 0 else trees[::-1]):
                if law in have[t.name]:
                    got = bt.run_timed(t.command("single", "--law", law, "--json"), t.env(caches[t.name]), t.scratch)
                    walls[(law, t.name)] = got["wall_s"]
        for t in trees:
            walls[("warm", t.name)] = bt.run_timed(t.command("single", "--law", laws[0], "--json"),
                                                   t.env(caches[t.name]), t.scratch)["wall_s"]
        if args.compare_laws:
            walls.update(_cold_compare_laws(trees, tmp))
    names = [t.name for t in trees]
    rows = [[f"`single --law {law} --json`" + (" (the first: the loop too)" if i == 0 else ""),
             *[walls.get((law, n), "—") for n in names]] for i, law in enumerate(laws)]
    rows.append([f"`single --law {laws[0]} --json` again, warm", *[walls[("warm", n)] for n in names]])
    if args.compare_laws:
        rows += [["the README's first command, `compare-laws`, on an empty cache",
                  *[walls[("cl cold", n)] for n in names]],
                 ["`compare-laws` again, warm", *[walls[("cl warm", n)] for n in names]]]
    first = walls[(laws[0], bt.THIS)]
    notes = [page.table(["command, in turn on an empty kernel cache", *[f"{n} wall s" for n in names]], rows),
             "Whole processes, each tree on a kernel cache of its own, empty at the start (`NUMBA_CACHE_DIR`), the "
             "laws in this order: the first one's time holds the loop build it flies, the reference designer's "
             "and the reference's design, each later one what that law adds (its own plain build and kernels).",
             f"Issue 36's target, the cold compile of one law at most 10 s wall: {page.number(first)} s for the "
             f"first, {met(first, 10.0)}."]
    page.emit("compile", prov, notes, args.write)
    if args.plugin:
        compile_plugin(args)
    if args.profile:
        compile_profile(args)


def _cold_compare_laws(trees: list, tmp: Path) -> dict:
    """The default ``compare-laws`` (what the README runs first) on an empty kernel cache, then warm, per tree."""
    walls = {}
    for i, t in enumerate(trees):
        cache = tmp / f"compare-laws-cache-{i}"
        for kind in ("cl cold", "cl warm"):
            folder = t.scratch / f"compare-laws-{kind[3:]}"
            got = bt.run_timed(t.command("compare-laws", "--no-progress", "--out", str(folder)), t.env(cache),
                               t.scratch)
            walls[(kind, t.name)] = got["wall_s"]
            shutil.rmtree(folder, ignore_errors=True)
    return walls


def _compile_seconds(env: dict, cwd: Path) -> list:
    got = bt.run_timed([sys.executable, "-c", COMPILE_EVERY_LAW], env, cwd)
    return [got["wall_s"], got["cpu_s"]]


def compile_plugin(args) -> None:
    """Every law cold and warm in one process; then a plug-in law added, then one law's file edited, on that cache."""
    import entryguide

    package = Path(entryguide.__file__).resolve().parent
    with scratch_folder() as tmp:
        tmp = Path(tmp)
        prov = page.Provenance({bt.THIS: bt.commit_of_checkout()})
        env = {k: v for k, v in bt.this_checkout(tmp).env().items() if k not in ("NUMBA_CACHE_DIR", "PYTHONPATH")}
        env["XDG_CACHE_HOME"] = str(tmp / "cache")  # the per-user cache, empty
        rows = [["every law, cold (empty cache)", *_compile_seconds(env, tmp)],
                ["every law, warm (cache filled)", *_compile_seconds(env, tmp)]]
        copy = tmp / "copy"
        shutil.copytree(package, copy / "entryguide", ignore=shutil.ignore_patterns("__pycache__"))
        shutil.copytree(ROOT / "tests" / "plugin" / "demo_law", tmp / "demo_law")
        subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(tmp / "plugin"),
                        str(tmp / "demo_law")], check=True)
        env_copy = dict(env, PYTHONPATH=f"{copy}:{tmp / 'plugin'}")
        rows.append(["a law added (the plug-in distribution tests/plugin/demo_law), same cache",
                     *_compile_seconds(env_copy, tmp)])
        edited = copy / "entryguide" / "laws" / "hgogl" / "kernels.py"
        edited.write_text(edited.read_text() + "\n# an edit\n")
        rows.append(["one law's file edited (laws/hgogl/kernels.py), same cache", *_compile_seconds(env_copy, tmp)])
    notes = [page.table(["`compile_kernels(laws=USER_LAWS)` in a fresh process", "wall s", "CPU s"], rows),
             "One process compiles (or loads) the loop builds and every law's kernels, one after the other (no "
             "helper process), on the default per-user cache (`XDG_CACHE_HOME`), empty at the start; then a copy "
             "of the package with a plug-in law installed beside it, on the filled cache, and the same copy with "
             "one law's kernel file edited: what an added or an edited law compiles again."]
    page.emit("compile-plugin", prov, notes, args.write)


def compile_profile(args) -> None:
    """Where a cold ``entryguide ARGS`` spends its compile: numba's compile events in its own process."""
    with scratch_folder() as tmp:
        tmp = Path(tmp)
        tree = bt.this_checkout(tmp)
        prov = page.Provenance({tree.name: tree.commit})
        argv = args.profile_command or ["single", "--law", "nussbaum", "--json"]
        done = subprocess.run([sys.executable, str(bt.SCRIPTS / "bench_worker.py"), "--profile-compile",
                               str(args.top), *argv], env=tree.env(tmp / "cache"), cwd=tree.scratch,
                              capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"the compile profile failed:\n{done.stderr[-3000:]}")
    import json

    got = json.loads(done.stdout.strip().splitlines()[-1])
    rows = [[f"`{name}`", own, total, count] for name, own, total, count in got["rows"]]
    notes = [f"`entryguide {' '.join(argv)}` on an empty kernel cache: {page.number(got['wall_s'])} s in its "
             f"process, {page.number(got['compile_s'])} s compiling {got['functions']} functions, of which LLVM "
             f"{page.number(got['llvm_s'])} s (optimisation and code generation).",
             page.table(["function", "own s", "with callees s", "compiles"], rows),
             "numba's `numba:compile` events (one per function compiled; a cache hit sends none) give each "
             "function's time with and without the compiles it set off; `numba:llvm_lock` the time in LLVM. A law "
             "compiled by the cold start's helper process on the other core (`flight/aside.py`) is not in this "
             "process's list."]
    page.emit("compile-profile", prov, notes, args.write)


# ------------------------------------------------------------------------------------ versus -----

def versus(args) -> None:
    """Every side-by-side figure against ``REV``: kernel, reference-kernels, startup, compile (with this checkout's
    plug-in and profile blocks), campaign (with the report and ``compare-laws``)."""
    common = ["--rev", args.rev] + (["--write"] if args.write else [])
    plan = [["kernel", "--runs", str(args.runs), "--reps", str(args.reps)],
            ["reference-kernels", "--runs", str(args.reference_runs), "--reps", str(args.reference_reps)],
            ["startup", "--repeat", str(args.repeat)],
            ["compile", "--plugin", "--profile", "--compare-laws"],
            ["campaign", "--sizes", *map(str, args.sizes), "--report", "--compare-laws", str(args.compare_laws)]]
    for sub in plan:
        print(f"\n== {' '.join(sub)}", flush=True)
        step = parser().parse_args(sub + common)
        step.run(step)


# ------------------------------------------------------------------------------------ parser -----

def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0], formatter_class=argparse.RawTextHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, metavar="SUB")

    def add(name, run, help_, rev=True):
        p = sub.add_parser(name, help=help_, description=help_)
        p.set_defaults(run=run)
        p.add_argument("--write", action="store_true", help="also write the table into docs/benchmarks.md")
        p.add_argument("--core", type=int, default=bt.default_core(), help="the core the workers are pinned to")
        if rev:
            p.add_argument("--rev", help="another commit (any git revision), measured beside this checkout")
        return p

    p = add("kernel", kernel, "per-run kernel cost of every law, alternating bursts on one core")
    p.add_argument("--laws", nargs="+", help="laws (default: every campaign law)")
    p.add_argument("--runs", type=int, default=100, help="runs per burst (default 100)")
    p.add_argument("--reps", type=int, default=20, help="bursts per law and tree (default 20)")
    p.add_argument("--config", help="a TOML overlay (e.g. configs/flight.toml); its block is kernel-<stem>")
    p.add_argument("--what", choices=("fly_many", "kernel"), default="fly_many",
                   help="fly_many (packing and kernel, the default) or the loop build's fly_batch alone")
    p = add("variants", variants, "what each part of the flight-like loop and the atmosphere models cost", rev=False)
    p.add_argument("--laws", nargs="+", default=list(PAPER_LAWS))
    p.add_argument("--runs", type=int, default=100)
    p.add_argument("--reps", type=int, default=12)
    p = add("reference-kernels", reference_kernels, "standalone numba kernels against the project's kernel")
    p.add_argument("--laws", nargs="+", default=["hgogl", "nussbaum"], choices=("hgogl", "nussbaum"))
    p.add_argument("--runs", type=int, default=2000, help="draws flown by every version (default 2000)")
    p.add_argument("--reps", type=int, default=3, help="bursts per cell (default 3)")
    p.add_argument("--scipy-runs", type=int, default=3, help="runs of the scipy closed loop (0: none; default 3)")
    p = add("campaign", campaign, "CLI montecarlo law-runs/s with and without the bounds, and memory")
    p.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000, 100_000])
    p.add_argument("--laws", nargs="+", default=["hgogl"])
    p.add_argument("--workers", type=int, nargs="+", default=[len(os.sched_getaffinity(0))])
    p.add_argument("--backend", choices=("local", "dask"), default="local")
    p.add_argument("--pairs", type=int, default=1, help="with/without pairs per size (default 1)")
    p.add_argument("--report", action="store_true", help="also time `entryguide report` of each campaign")
    p.add_argument("--compare-laws", type=int, default=0, metavar="N",
                   help="also time the default compare-laws, warm, N times per tree")
    p.add_argument("--block", help="the page block written (default: campaign, or campaign-dask)")
    p = add("startup", startup, "warm starts of single and montecarlo beside `python -c \"import numba\"`")
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--top", type=int, default=8, help="packages listed by import time (0: none)")
    p = add("compile", compile_, "cold compile per law; --plugin, --profile")
    p.add_argument("--laws", nargs="+", help="laws in turn (default: every campaign law, the paper's first)")
    p.add_argument("--plugin", action="store_true", help="also what an added and an edited law compile")
    p.add_argument("--profile", action="store_true", help="also where a cold compile goes")
    p.add_argument("--compare-laws", action="store_true", help="also the default compare-laws on an empty cache")
    p.add_argument("--top", type=int, default=12, help="functions listed by the profile")
    p.add_argument("--profile-command", nargs="+", metavar="ARG", help="the entryguide command profiled "
                   "(default: single --law nussbaum --json)")
    p = add("versus", versus, "every side-by-side figure against another commit", rev=False)
    p.add_argument("rev", help="the other commit (any git revision)")
    p.add_argument("--runs", type=int, default=100)
    p.add_argument("--reps", type=int, default=20)
    p.add_argument("--reference-runs", type=int, default=2000)
    p.add_argument("--reference-reps", type=int, default=3)
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000, 100_000])
    p.add_argument("--compare-laws", type=int, default=2, metavar="N")
    return ap


def main(argv: list[str] | None = None) -> None:
    args = parser().parse_args(argv)
    args.run(args)


if __name__ == "__main__":
    main()
