"""Per-run cost of every law, of the flight-like loop and of the atmosphere models; cold compile time.

Prints, all measured in this one invocation on the draws of the default campaign
(Table 2, seed 20190425):
  * the kernel cost per run of every law (in-process, one core, best of --repeat passes of
    --runs runs, process time), with the paper's loop and with configs/flight.toml, and its
    ratio to HGOGL measured in the same pass;
  * the cost of the Gauss-Markov and the profiles atmosphere against constant factors for
    the tracking laws (issue 12: at most 1.5 times);
  * the cold compile and load time of everything `compare-laws` flies (a fresh process with
    an empty kernel cache; one loop holds every law), and the warm start of the same process.

Usage:  python scripts/bench_laws.py [--runs 300] [--repeat 3] [--no-cold]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMPILE = """
import time
t0 = time.perf_counter()
from entryguide.simulate import compile_kernels
compile_kernels()
print(f"{time.perf_counter() - t0:.2f}")
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-compile measurement")
    ap.add_argument("--only-atmosphere", action="store_true", help="only the atmosphere models' costs")
    ap.add_argument("--atmosphere-laws", nargs="+", default=["nussbaum", "hgogl"],
                    help="the laws whose atmosphere costs are measured")
    args = ap.parse_args()

    from entryguide.campaign import campaign_inputs, plan_with
    from entryguide.config import config_from_dict
    from entryguide.dispersions import DispersionModel, sample_draws
    from entryguide.laws import CAMPAIGN_LAWS
    from entryguide.model import Config
    from entryguide.simulate import fly_many, kernel_ms_per_run

    print(f"{os.cpu_count()} cores; {args.runs} runs of the default campaign's draws; best of {args.repeat}; "
          "process time")
    flight = tomllib.loads((ROOT / "configs" / "flight.toml").read_text())
    for label, config in (() if args.only_atmosphere else (("paper loop", Config()),
                                                            ("flight.toml", config_from_dict(flight)))):
        setup, ref, draws, _ = campaign_inputs(plan_with(config, runs=args.runs).config)
        costs = {law: kernel_ms_per_run(setup, law, draws, ref, args.repeat)[0]
                 for law in CAMPAIGN_LAWS}
        for law, ms in costs.items():
            print(f"{label:12s} {law:15s} {ms:7.3f} ms/run   {ms / costs['hgogl']:5.2f} x hgogl")

    base = {"montecarlo": {"runs": args.runs}}
    models = {
        "constant factors": base,
        "gauss-markov 10 %": {**base, "atmosphere": {"perturbation": {"model": "gauss-markov", "sigma_pct": 10.0}}},
        "profiles (example)": {**base, "atmosphere": {"perturbation": {
            "model": "profiles", "file": str(ROOT / "configs" / "profiles-example.csv")}}},
    }
    for law in args.atmosphere_laws:
        # the passes alternate between the models (best of 4 x --repeat each): on a shared machine whose
        # speed drifts by tens of % within a minute, only passes taken side by side give a fair ratio
        prepared = {}
        for label, data in models.items():
            config = config_from_dict(data)
            setup, ref, _, _ = campaign_inputs(config)
            prepared[label] = (setup, ref, sample_draws(config), DispersionModel.of(config))
            fly_many(setup, law, prepared[label][2][:2], ref, model=prepared[label][3])  # compile / load
        best = dict.fromkeys(models, float("inf"))
        for _ in range(4 * args.repeat):
            for label, (setup, ref, draws, model) in prepared.items():
                t0 = time.process_time()
                fly_many(setup, law, draws, ref, model=model)
                best[label] = min(best[label], time.process_time() - t0)
        costs = {label: b / args.runs * 1e3 for label, b in best.items()}
        for label, ms in costs.items():
            print(f"atmosphere {label:20s} {law:9s} {ms:7.3f} ms/run   {ms / costs['constant factors']:5.2f} x "
                  "constant factors")

    if not (args.no_cold or args.only_atmosphere):
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            for kind in ("cold (empty cache)", "warm (cache filled)"):
                t0 = time.perf_counter()
                inner = subprocess.run([sys.executable, "-c", COMPILE], env=env, capture_output=True, text=True,
                                       check=True).stdout.strip()
                print(f"kernels of every law, {kind}: {time.perf_counter() - t0:6.2f} s wall "
                      f"({inner} s inside the process)")

if __name__ == "__main__":
    main()
