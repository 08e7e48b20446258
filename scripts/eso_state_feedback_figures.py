"""Monte Carlo figures of `state-feedback` (idealisation) and `eso`, with `hgogl` and `nussbaum` on the same draws.

For the default Table 2 campaign (1000 runs, seed 20190425) and for the same campaign
with configs/flight.toml, prints per law: the nominal case's terminal errors; status counts; signed and absolute statistics
of the downrange and altitude errors over the `ok` runs (km); the excess of the downrange
miss over the per-run bound, abs(downrange_error_km) - abs(downrange_bound_km) (km); and
the kernel cost in ms/run (in-process, one core, time.process_time, minimum of
``--repeat`` passes) with its ratio to hgogl measured in the same pass.

The per-run bound follows docs/laws/index.md ("The per-run downrange bound"): two open-loop flights of the dispersed vehicle,
bank 0 and bank 180 deg from entry, flown with the paper's loop (continuous, ideal
actuator, no reversals) whatever the config; 0 when the target lies between their
ranges, else lift-up range minus target (shortfall, < 0) or lift-down range minus
target (overshoot, > 0).

Last, the first ``--loop-parts`` draws flown with each part of configs/flight.toml (1 s
cycle, actuator, reversals) added alone to the paper's loop.

It also prints the linear analysis behind the ESO's default bandwidths: the spectral
radius of the linearised closed loop (double integrator, ESO, PD on the estimates) over
one 1 s guidance cycle with the measurements held, for w_o = m w_c.

Usage:  python scripts/eso_state_feedback_figures.py [--runs 1000] [--repeat 3] [--laws ...] [--loop-parts 200]
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np
from scipy.linalg import expm

from entryguide import laws as law_registry
from entryguide.campaign import campaign_inputs, plan_with
from entryguide.config import load_config
from entryguide.simulate import fly_entry, fly_many, kernel_ms_per_run, terminal_table
from entryguide.stats import describe

ROOT = Path(__file__).resolve().parents[1]
BASELINE = "hgogl"


def downrange_bounds_km(setup, factors: np.ndarray) -> np.ndarray:
    """Signed per-run downrange bound (km): the campaigns' own (entryguide.bounds), in the set-up's loop."""
    from entryguide.bounds import fly_bounds
    from entryguide.reference import build_reference

    return np.asarray(fly_bounds(setup, build_reference(setup), factors)["downrange_bound_km"])


def sampled_spectral_radius(omega_o: float, omega_c: float, cycle_s: float) -> float:
    """Largest |eigenvalue| of the linearised ESO loop over one cycle, measurements and input held.

    Plant x1'' = w (the model cancelled); at each instant w = -z3 - w_c^2 z1 - 2 w_c z2 is held;
    the ESO is integrated over the cycle with x1 and w held (what the loop does with an ODE law).
    """
    b1, b2, b3 = 3.0 * omega_o, 3.0 * omega_o**2, omega_o**3
    m = np.zeros((5, 5))  # [z1, z2, z3, x1_held, w_held]
    m[0, :] = [-b1, 1.0, 0.0, b1, 0.0]
    m[1, :] = [-b2, 0.0, 1.0, b2, 1.0]
    m[2, :] = [-b3, 0.0, 0.0, b3, 0.0]
    p = expm(m * cycle_s)
    k = np.array([-omega_c**2, -2.0 * omega_c, -1.0])  # w = k . z
    a = np.zeros((5, 5))  # [x1, x2, z1, z2, z3] from one instant to the next
    a[0, :2] = [1.0, cycle_s]
    a[0, 2:] = 0.5 * cycle_s**2 * k
    a[1, :2] = [0.0, 1.0]
    a[1, 2:] = cycle_s * k
    a[2:, 2:] = p[:3, :3] + np.outer(p[:3, 4], k)
    a[2:, 0] = p[:3, 3]
    return float(np.max(np.abs(np.linalg.eigvals(a))))


def _row(name: str, values: np.ndarray) -> str:
    d = describe(values)
    return (f"  {name:28s} mean {d['mean']:8.3f}  std {d['std']:7.3f}  min {d['min']:8.3f}  p01 {d['p01']:8.3f}  "
            f"median {d['median']:8.3f}  p99 {d['p99']:8.3f}  max {d['max']:8.3f}")



def campaign(label: str, config, laws: list[str], repeat: int) -> None:
    setup, reference, _, factors = campaign_inputs(config)
    mc = config.montecarlo
    print(f"\n=== {label}: {mc.runs} runs, seed {mc.seed}, {mc.sampling}; guidance cycle {setup.guidance.cycle_s} s, "
          f"actuator {setup.actuator.model}, reversals {setup.lateral.reversals}; observer eps {setup.observer.observer_gain_eps} s")
    for law in laws:  # the nominal vehicle, single-case set-up (observer eps of [observer])
        n = fly_entry(config.setup, law).terminal
        print(f"nominal {law:15s} {n['status']}: downrange error {n['downrange_error_km'] * 1e3:9.3f} m, "
              f"altitude error {n['altitude_error_km'] * 1e3:9.3f} m")
    bounds = downrange_bounds_km(setup, factors)
    print(f"downrange bound: {int((bounds < 0).sum())} runs short of the target with full lift up, "
          f"{int((bounds > 0).sum())} beyond it with full lift down, {int((bounds == 0).sum())} reachable")
    cost = {law: kernel_ms_per_run(setup, law, factors, reference, repeat)[0] for law in laws}
    for law in laws:
        out, _, _ = fly_many(setup, law, factors, reference)
        t = terminal_table(setup, out, law)
        ok = t["status"] == "ok"
        names, counts = np.unique(t["status"], return_counts=True)
        status = ", ".join(f"{n} {c}" for n, c in zip(names, counts))
        print(f"\n{law_registry.label(law)} [{law}]: {status}; {cost[law]:.3f} ms/run "
              f"({cost[law] / cost[BASELINE]:.2f} x {BASELINE})")
        dr, alt = t["downrange_error_km"][ok], t["altitude_error_km"][ok]
        print(_row("downrange_error_km", dr))
        print(_row("abs downrange_error_km", np.abs(dr)))
        print(_row("altitude_error_km", alt))
        print(_row("abs altitude_error_km", np.abs(alt)))
        print(_row("excess over bound, km", np.abs(dr) - np.abs(bounds[ok])))


def loop_parts(runs: int, laws: list[str]) -> None:
    """Mean and median |downrange error| with each part of configs/flight.toml added alone to the paper's loop."""
    flight = load_config(ROOT / "configs" / "flight.toml").setup
    setup, reference, _, factors = campaign_inputs(plan_with(load_config(), runs=runs).config)
    variants = {
        "paper loop": setup,
        "+ 1 s cycle only": dataclasses.replace(setup, guidance=flight.guidance),
        "+ actuator only": dataclasses.replace(setup, actuator=flight.actuator),
        "+ reversals only": dataclasses.replace(setup, lateral=flight.lateral),
        "flight.toml (all three)": dataclasses.replace(setup, guidance=flight.guidance, actuator=flight.actuator,
                                                       lateral=flight.lateral),
    }
    print(f"\n=== parts of configs/flight.toml, first {runs} draws: downrange error mean / median |.| (km), ok runs")
    for name, s in variants.items():
        cells = []
        for law in laws:
            t = terminal_table(s, fly_many(s, law, factors, reference)[0], law)
            d = t["downrange_error_km"][t["status"] == "ok"]
            cells.append(f"{law} {d.mean():7.2f} / {np.median(np.abs(d)):6.2f} ({len(d)} ok)")
        print(f"  {name:24s} " + "  ".join(cells))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3, help="timing passes (the minimum is reported)")
    ap.add_argument("--laws", nargs="+", default=["state-feedback", "eso", "hgogl", "nussbaum"])
    ap.add_argument("--loop-parts", type=int, default=200, metavar="N",
                    help="draws for the flight.toml decomposition (0: skip)")
    args = ap.parse_args()
    laws = list(dict.fromkeys([BASELINE, *args.laws]))
    default = load_config()
    eso = law_registry.get("eso").resolved(default.setup)
    wc, wo = eso["omega_c_per_s"], eso["omega_o_per_s"]
    print(f"ESO defaults: w_c = {wc:.4f} 1/s (sqrt(alpha2)/eps0), w_o = {wo:.4f} 1/s ({wo / wc:g} w_c); "
          f"RK4 w_o step = {wo * default.setup.numerics.step_s:.3f} (stable below 2.785)")
    radii = ", ".join(f"{m:g} w_c: {sampled_spectral_radius(m * wc, wc, 1.0):.3f}" for m in (2, 3, 4, 5, 6, 8, 10))
    print(f"linearised loop, 1 s cycle with measurements held, spectral radius for w_o = {radii}")
    for label, path in (("default (configs/paper.toml)", None), ("configs/flight.toml", ROOT / "configs" / "flight.toml")):
        config = plan_with(load_config(path), runs=args.runs).config
        campaign(label, config, laws, args.repeat)
    if args.loop_parts:
        loop_parts(args.loop_parts, laws)


if __name__ == "__main__":
    main()
