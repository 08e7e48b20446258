"""Monte Carlo figures of the `apollo` law: Table 2 campaign with the default and the flight-like config.

For each configuration (built-in defaults = configs/paper.toml, and configs/flight.toml) flies
the campaign's draws with `apollo` and prints: signed and absolute downrange and altitude
statistics over the `ok` runs, status counts, the downrange miss in excess of the per-run
physical bound (docs/laws/index.md ("The per-run downrange bound"): from two open-loop flights of the dispersed vehicle, bank 0 and
bank 180 from entry, in the same loop; excess = |downrange error| - |bound|), and the per-run
kernel cost against hgogl on the same draws (process time, one core, best of --repeat).

Usage:  python scripts/apollo_figures.py [--runs 1000] [--seed 20190425] [--config default flight]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from entryguide.campaign import campaign_inputs, plan_with
from entryguide.config import load_config
from entryguide.simulate import fly_entry, fly_many, kernel_ms_per_run, terminal_table
from entryguide.stats import describe

CONFIGS = {"default": None, "flight": Path(__file__).resolve().parents[1] / "configs" / "flight.toml"}


def downrange_bound_km(setup, factors: np.ndarray) -> tuple[np.ndarray, dict]:
    """Per-run signed bound (km) and the status counts of the two bounding flights.

    0 when the target lies between the ranges of bank 0 (lift up) and bank 180 (lift down)
    from entry; else lift-up range minus target (< 0, short) or lift-down range minus target
    (> 0, long).  The range is the downrange at the end of the flight, whatever its status.
    """
    from entryguide.bounds import fly_bounds
    from entryguide.reference import build_reference

    cols = fly_bounds(setup, build_reference(setup), factors)  # the campaigns' own bound
    statuses: dict[str, int] = {}
    for status in list(cols["lift_up_status"]) + list(cols["lift_down_status"]):
        statuses[status] = statuses.get(status, 0) + 1
    return np.asarray(cols["downrange_bound_km"]), statuses



def _row(name: str, d: dict) -> str:
    return f"  {name:32s}" + "".join(f"{d[k]:>11.4f}" for k in ("min", "p01", "median", "mean", "std", "p99", "max"))


def figures(name: str, runs: int, seed: int, repeat: int) -> None:
    path = CONFIGS[name]
    config = plan_with(load_config(path), runs=runs, seed=seed).config
    setup, ref, _, factors = campaign_inputs(config)
    out, _, _ = fly_many(setup, "apollo", factors, ref)
    t = terminal_table(setup, out, "apollo")
    ok = t["status"] == "ok"
    bound, bound_status = downrange_bound_km(setup, factors)
    excess = np.abs(t["downrange_error_km"]) - np.abs(bound)
    values = {k: round(v, 6) for k, v in vars(setup.laws.apollo).items()}
    print(f"\n== apollo, {name} config ({path or 'built-in defaults = configs/paper.toml'}), {runs} runs, seed {seed}")
    print(f"   [apollo] {values}; guidance cycle {setup.guidance.cycle_s} s, actuator {setup.actuator.model}, "
          f"reversals {setup.lateral.reversals}")
    nominal = fly_entry(setup, "apollo").terminal
    print(f"   nominal vehicle: {nominal['status']}, downrange error {nominal['downrange_error_km']:+.6f} km, "
          f"altitude error {nominal['altitude_error_km']:+.6f} km")
    counts = {s: int((t["status"] == s).sum()) for s in dict.fromkeys(t["status"])}
    print(f"   status: {counts}   (bound flights: {bound_status})")
    print("  statistics over ok runs, km       " + "".join(f"{k:>11s}" for k in
                                                     ("min", "p01", "median", "mean", "std", "p99", "max")))
    for q in ("downrange_error_km", "altitude_error_km", "crossrange_km"):
        print(_row(q, describe(t[q][ok])))
        print(_row("|" + q + "|", describe(np.abs(t[q][ok]))))
    print(_row("downrange_bound_km", describe(bound[ok])))
    print(_row("excess over bound, km", describe(excess[ok])))
    print(f"   runs with a nonzero bound: {int((bound != 0).sum())}; excess > 0.1 km: {int((excess[ok] > 0.1).sum())}, "
          f"> 1 km: {int((excess[ok] > 1.0).sum())}")
    ms = {law: kernel_ms_per_run(setup, law, factors, ref, repeat)[0] for law in ("apollo", "hgogl")}
    print(f"   kernel cost (process time, 1 core, best of {repeat}): apollo {ms['apollo']:.3f} ms/run, "
          f"hgogl {ms['hgogl']:.3f} ms/run, ratio {ms['apollo'] / ms['hgogl']:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=20190425)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--config", nargs="+", choices=list(CONFIGS), default=list(CONFIGS))
    args = ap.parse_args()
    for name in args.config:
        figures(name, args.runs, args.seed, args.repeat)


if __name__ == "__main__":
    main()
