"""The fnpeg targets of issue 11: downrange miss in excess of the per-run bound, status counts, cost.

For the default configuration and ``configs/flight.toml`` (1 Hz, MSL-class actuator,
reversals), on the Table 2 campaign draws (``--runs``, ``--seed``): fnpeg flies every draw,
and the same dispersed vehicle is flown open loop at bank 0 and 180 deg from entry (the
per-run bound of docs/laws/index.md ("The per-run downrange bound"): 0 when the target lies between the two ranges, else the
shortfall or the overshoot).  Prints the median and 99th percentile of
``|downrange_error_km| - |downrange_bound_km|``, the status counts, and the kernel cost per
run of fnpeg and of hgogl on the same draws (in-process, one core, process time, best of
``--repeat``; the machine is shared, so timings are noisy).

Targets: excess median <= 0.1 km and 99th percentile <= 2 km with both configurations, every
run ``ok``, nominal case ``ok`` within 0.1 km, <= 20 ms per run.

Usage:  python scripts/fnpeg_targets.py [--runs 1000] [--seed 20190425] [--repeat 3] [--flight-only]
(choices of the law's parameters were made with --seed 1, never on the evaluation seed).
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def bounds_km(setup, reference, factors):
    """Signed downrange bound per draw, km: the campaigns' own (entryguide.bounds)."""
    from entryguide.bounds import fly_bounds

    return np.asarray(fly_bounds(setup, reference, factors)["downrange_bound_km"])



def report(name, config, runs, seed, repeat):
    from entryguide.campaign import campaign_inputs, plan_with
    from entryguide.simulate import fly_entry, kernel_ms_per_run, terminal_table

    setup, reference, _, factors = campaign_inputs(plan_with(config, runs=runs, seed=seed).config)
    nominal = fly_entry(setup, "fnpeg", reference=reference).terminal
    ms_fnpeg, out = kernel_ms_per_run(setup, "fnpeg", factors, reference, repeat)
    ms_hgogl, _ = kernel_ms_per_run(setup, "hgogl", factors, reference, repeat)
    table = terminal_table(setup, out, "fnpeg")
    bound = bounds_km(setup, reference, factors)
    error = table["downrange_error_km"]
    excess = np.abs(error) - np.abs(bound)
    status, counts = np.unique(table["status"], return_counts=True)
    print(f"== {name}: {runs} runs, seed {seed}")
    print(f"nominal: status {nominal['status']}, downrange error {nominal['downrange_error_km'] * 1e3:+.1f} m, "
          f"altitude error {nominal['altitude_error_km']:+.3f} km")
    print("status: " + ", ".join(f"{s} {c}" for s, c in zip(status, counts)))
    print(f"unreachable draws (bound != 0): {np.count_nonzero(bound)} "
          f"(short {np.count_nonzero(bound < 0)}, long {np.count_nonzero(bound > 0)})")
    print(f"downrange error, km: mean {error.mean():+.4f}, std {error.std(ddof=1):.4f}, "
          f"min {error.min():+.4f}, max {error.max():+.4f}")
    print(f"excess over the bound, km: median {np.median(excess):.4f}, p90 {np.percentile(excess, 90):.4f}, "
          f"p99 {np.percentile(excess, 99):.4f}, max {excess.max():.4f}"
          f"   (targets: median <= 0.1, p99 <= 2)")
    reach = bound == 0.0
    if np.any(~reach):
        print(f"  reachable draws: median {np.median(excess[reach]):.4f}, p99 {np.percentile(excess[reach], 99):.4f}; "
              f"unreachable: median {np.median(excess[~reach]):.4f}, max {excess[~reach].max():.4f}")
    preds = table["fnpeg_predictions"]
    print(f"predictions per run: median {np.median(preds):.0f}, max {preds.max():.0f}")
    print(f"kernel, in-process, 1 core, best of {repeat}: fnpeg {ms_fnpeg:.3f} ms/run, hgogl {ms_hgogl:.3f} ms/run "
          f"(ratio {ms_fnpeg / ms_hgogl:.1f}; target <= 20 ms/run)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=20190425)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--flight-only", action="store_true")
    ap.add_argument("--default-only", action="store_true")
    args = ap.parse_args()

    from entryguide.config import load_config

    configs = [("default (configs/paper.toml)", load_config(None)),
               ("configs/flight.toml", load_config(ROOT / "configs" / "flight.toml"))]
    if args.flight_only:
        configs = configs[1:]
    if args.default_only:
        configs = configs[:1]
    for name, config in configs:
        report(name, config, args.runs, args.seed, args.repeat)


if __name__ == "__main__":
    main()
