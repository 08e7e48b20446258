"""How rough is each law's response: the change of the miss under a 0.1 % change of one input.

For each configuration (``--config``: ``default`` = the built-in defaults = configs/paper.toml,
``flight`` = configs/flight.toml, or a TOML path) and each law (``--law``, repeatable; default: the
default campaign's laws, apollo and fnpeg), flies the campaign's draws (Table 2, ``--runs``,
``--seed``) twice: as drawn, and with the mass factor times (1 + ``--step``) (0.1 % by default),
everything else equal.  Prints, over the draws where both flights reach V_f, the median, 90th
percentile and maximum of |change| of the downrange error, the range to the target and the altitude
error (m), beside the change the linear fit would give (|slope of the least-squares line of the
quantity on the mass factor over the draws| x step x mean mass factor, m): a maximum far above it
marks a response that jumps between neighbouring inputs.

Usage:  python scripts/response_roughness.py [--law hgogl --law apollo] [--config default flight]
        [--runs 1000] [--seed 20190425] [--step 0.001]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from entryguide.campaign.plan import campaign_inputs, plan_with
from entryguide.config.parse import load_config
from entryguide.flight.dispersions import RunInputs
from entryguide.flight.simulate import fly_many, terminal_table
from entryguide.plugin import registry as law_registry

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {"default": None, "flight": ROOT / "configs" / "flight.toml"}
QUANTITIES = ("downrange_error_km", "along_track_miss_km", "altitude_error_km")


def roughness(setup, reference, inputs: RunInputs, law: str, step: float) -> dict[str, np.ndarray]:
    """Per draw: |change| (m) of each quantity when the mass factor is multiplied by 1 + step (nan: not ok)."""
    draws = inputs.draws.copy()
    draws["mass_factor"] = draws["mass_factor"] * (1.0 + step)
    base = terminal_table(setup, fly_many(setup, law, inputs, reference)[0], law)
    moved = terminal_table(setup, fly_many(setup, law, RunInputs(draws, inputs.model), reference)[0], law)
    ok = (base["status"] == "ok") & (moved["status"] == "ok")
    mass = inputs.draws["mass_factor"].to_numpy(float)[ok]
    linear = {f"{q}_linear": abs(np.polyfit(mass, base[q][ok], 1)[0]) * step * mass.mean() * 1e3 for q in QUANTITIES}
    return {q: np.where(ok, np.abs(moved[q] - base[q]) * 1e3, np.nan) for q in QUANTITIES} | linear


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--law", action="append", default=None)
    ap.add_argument("--config", nargs="+", default=list(CONFIGS))
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=20190425)
    ap.add_argument("--step", type=float, default=1e-3, help="relative change of the mass factor")
    args = ap.parse_args()
    laws = args.law or [*law_registry.DEFAULT_LAWS, "apollo", "fnpeg"]
    for name in args.config:
        config = plan_with(load_config(CONFIGS.get(name, name)), runs=args.runs, seed=args.seed).config
        setup, reference, _, inputs = campaign_inputs(config)
        print(f"\n=== {name}: {args.runs} runs, seed {args.seed}; mass factor x (1 + {args.step:g}); |change| in m "
              f"over the draws where both flights reach V_f; 'linear': the change of the least-squares line")
        print(f"{'law':18}{'quantity':22}{'median':>10}{'p90':>10}{'max':>10}{'linear':>10}{'runs':>6}")
        for law in laws:
            r = roughness(setup, reference, inputs, law, args.step)
            for q in QUANTITIES:
                v = r[q][np.isfinite(r[q])]
                print(f"{law:18}{q:22}{np.median(v):>10.3f}{np.percentile(v, 90):>10.3f}{v.max():>10.3f}"
                      f"{r[f'{q}_linear']:>10.3f}{len(v):>6}")


if __name__ == "__main__":
    main()
