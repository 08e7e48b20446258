"""Benchmark: campaign throughput on 1 and 2 workers vs the same closed loop in plain scipy.

Prints, all measured in this one invocation:
  * runs/s of a 1000-run campaign of each law on 1 and on 2 workers, and the parallel efficiency;
  * the per-run cost of the compiled kernel (in-process, one core);
  * the per-run cost of the same closed loop written plainly (the kernels' Python source run
    with NUMBA_DISABLE_JIT=1, integrated by scipy solve_ivp RK45, rtol 1e-8) on a few runs,
    the ratio, and the terminal difference between the two integrations.

Usage:  python scripts/bench_montecarlo.py [--runs 1000] [--scipy-runs 5]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def scipy_baseline(n_runs: int) -> None:
    """Child process (NUMBA_DISABLE_JIT=1): fly the first runs with solve_ivp; print JSON."""
    import numpy as np
    from scipy.integrate import solve_ivp

    from entryguide.campaign import plan_with, sample_factors
    from entryguide.core import layout as ly
    from entryguide.core.dynamics import aero_accelerations
    from entryguide.core.loop import activate_feedback, closed_loop_rhs
    from entryguide.model import Config, Factors, initial_state, parameter_vector
    from entryguide.reference import build_reference
    from entryguide.simulate import campaign_setup, terminal_table

    config = plan_with(Config(), runs=max(n_runs, 1)).config
    setup = campaign_setup(config.setup, config.montecarlo.observer_gain_eps)
    ref = build_reference(setup)
    draws = sample_factors(config)
    results = []
    for law_name, law in (("nussbaum", ly.LAW_NUSSBAUM), ("hgogl", ly.LAW_HGOGL)):
        for i in range(n_runs):
            row = draws.iloc[i]
            f = Factors(row.mass_factor, row.density_factor, row.cl_factor, row.cd_factor)
            prm = parameter_vector(setup, f, ref_dt=ref.dt_s)
            dy = np.zeros(ly.N_STATE)
            aux = np.zeros(ly.N_AUX)
            t0 = time.perf_counter()

            def rhs(active):
                def fun(t, y):
                    closed_loop_rhs(t, y, prm, law, active, ref.table, dy, aux)
                    return dy.copy()
                return fun

            def speed(t, y):
                return y[ly.Y_V] - setup.targets.speed_final_ms

            def drag_on(t, y):
                return prm[ly.P_ACTIVATION_DRAG] - aero_accelerations(y[ly.Y_R], y[ly.Y_V], prm)[0]

            def ground(t, y):
                return y[ly.Y_R] - prm[ly.P_R0]

            for ev in (speed, drag_on, ground):
                ev.terminal = True
            y = initial_state(setup)
            s1 = solve_ivp(rhs(0), (0.0, setup.targets.time_limit_s), y, method="RK45", rtol=1e-8, atol=1e-8,
                           events=(drag_on, ground))
            y = s1.y[:, -1].copy()
            t = s1.t[-1]
            activate_feedback(t, y, prm, law, ref.table, dy, aux)
            s2 = solve_ivp(rhs(1), (t, setup.targets.time_limit_s), y, method="RK45", rtol=1e-8, atol=1e-8,
                           events=(speed, ground))
            elapsed = time.perf_counter() - t0
            out = np.zeros(ly.N_OUT)
            out[ly.O_T_FINAL] = s2.t[-1]
            out[ly.O_Y0:ly.O_Y0 + ly.N_STATE] = s2.y[:, -1]
            term = terminal_table(setup, out)
            results.append({"law": law_name, "run": i, "seconds": elapsed, "nfev": int(s1.nfev + s2.nfev),
                            "downrange_km": float(term["downrange_km"][0]), "h_final_km": float(term["h_final_km"][0])})
    print(json.dumps(results))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--scipy-runs", type=int, default=5)
    ap.add_argument("--scipy-baseline", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.scipy_baseline is not None:
        scipy_baseline(args.scipy_baseline)
        return

    import numpy as np

    from entryguide.campaign import plan_with, run_campaign, sample_factors
    from entryguide.model import Config
    from entryguide.reference import build_reference
    from entryguide.simulate import campaign_setup, fly_many, terminal_table

    config = Config()
    setup = campaign_setup(config.setup, config.montecarlo.observer_gain_eps)
    print(f"step {setup.numerics.step_s} s fixed-step RK4; observer eps {setup.observer.observer_gain_eps} s; "
          f"{os.cpu_count()} cores; runs {args.runs}")
    ref = build_reference(setup)
    plan = plan_with(config, runs=args.runs)
    factors = sample_factors(plan.config)[["mass_factor", "density_factor", "cl_factor", "cd_factor"]].to_numpy()
    kernel_ms = {}
    kernel_out = {}
    for law in ("nussbaum", "hgogl"):
        fly_many(setup, law, factors[:2], ref)  # compile / load cache
        t0 = time.perf_counter()
        out, _, _ = fly_many(setup, law, factors, ref)
        kernel_ms[law] = (time.perf_counter() - t0) / len(factors) * 1e3
        kernel_out[law] = terminal_table(setup, out)
        print(f"kernel, in-process, 1 core   {law:9s} {kernel_ms[law]:7.3f} ms/run  "
              f"({1e3 / kernel_ms[law]:7.0f} runs/s)")

    rates = {}
    with tempfile.TemporaryDirectory() as tmp:
        for law in ("nussbaum", "hgogl"):
            for workers in (1, 2):
                p = plan_with(config, runs=args.runs, laws=[law])
                res = run_campaign(p, Path(tmp) / f"{law}-{workers}", workers=workers, progress=False)
                rates[(law, workers)] = res.manifest["runs_per_s"]
                print(f"campaign {args.runs} runs        {law:9s} {workers} worker(s): "
                      f"{res.manifest['wall_time_s']:6.3f} s  {res.manifest['runs_per_s']:7.0f} runs/s")
            eff = rates[(law, 2)] / (2 * rates[(law, 1)])
            print(f"parallel efficiency (2 workers) {law:9s} {eff * 100:5.1f} %")

    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    child = subprocess.run([sys.executable, __file__, "--scipy-baseline", str(args.scipy_runs)], env=env,
                           capture_output=True, text=True, check=True)
    baseline = json.loads(child.stdout.strip().splitlines()[-1])
    for law in ("nussbaum", "hgogl"):
        rows = [r for r in baseline if r["law"] == law]
        sec = float(np.mean([r["seconds"] for r in rows]))
        ratio = sec * 1e3 / kernel_ms[law]
        d_s = max(abs(r["downrange_km"] - kernel_out[law]["downrange_km"][r["run"]]) for r in rows) * 1e3
        d_h = max(abs(r["h_final_km"] - kernel_out[law]["h_final_km"][r["run"]]) for r in rows) * 1e3
        print(f"plain scipy solve_ivp (RK45, rtol 1e-8) {law:9s} {sec * 1e3:8.1f} ms/run over {len(rows)} runs "
              f"({np.mean([r['nfev'] for r in rows]):.0f} f-evals); kernel is {ratio:6.0f}x faster per core; "
              f"terminal difference vs RK4 {setup.numerics.step_s} s: downrange {d_s:.2f} m, altitude {d_h:.2f} m")


if __name__ == "__main__":
    main()
