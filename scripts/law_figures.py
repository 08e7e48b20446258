"""Monte Carlo figures of any laws, on the same draws, in the paper's loop and in configs/flight.toml.

For each configuration (``--config``: ``default`` = built-in defaults = configs/paper.toml, ``flight`` =
configs/flight.toml, or a TOML path) and each law (``--law``, repeatable; default apollo, fnpeg,
state-feedback, eso and the paper's two), flies the campaign's draws (Table 2, ``--runs``, ``--seed``)
and prints: the nominal case's terminal errors; the status counts; signed and absolute statistics of
the downrange and altitude errors over the ``ok`` runs (km); the downrange miss beyond the per-draw
bounds (``|downrange_error_km| - |downrange_bound_km|``, km: the physical bound, two open-loop flights
of the dispersed vehicle at bank 0 and 180 deg from entry in the paper's ideal loop; and the same
against the loop's reach ``downrange_loop_reach_km`` (not a bound), those flights in the config's loop;
``entryguide.flight.bounds``); and the kernel cost
in ms/run (in-process, one core, process time, best of ``--repeat``) with its ratio to the first law.
With ``--eso-radius`` it also prints the linear analysis behind the ESO's default bandwidths: the
spectral radius of the linearised loop (double integrator, ESO, PD on the estimates) over one 1 s
guidance cycle with the measurements held, for w_o = m w_c.

What each part of configs/flight.toml costs is ``scripts/realism_breakdown.py``.

``--overlay FILE`` sets a TOML file's keys over every config (e.g. ``[apollo] lod_source = "sensed"``; a table
the config has is merged key by key).

Usage:  python scripts/law_figures.py [--law apollo --law fnpeg] [--config default flight] [--runs 1000]
        [--seed 20190425] [--repeat 3] [--eso-radius] [--overlay FILE]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from entryguide import Error
from entryguide.analysis.stats import describe
from entryguide.campaign.plan import campaign_inputs, plan_with
from entryguide.config.parse import Config, load_config
from entryguide.flight.bounds import fly_bounds
from entryguide.flight.simulate import fly_entry, kernel_ms_per_run, terminal_table
from entryguide.plugin import registry as law_registry

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {"default": None, "flight": ROOT / "configs" / "flight.toml"}
KEYS = ("min", "p01", "median", "mean", "std", "p99", "max")


def sampled_spectral_radius(omega_o: float, omega_c: float, cycle_s: float) -> float:
    """Largest |eigenvalue| of the linearised ESO loop over one cycle, measurements and input held.

    Plant x1'' = w (the model cancelled); at each instant w = -z3 - w_c^2 z1 - 2 w_c z2 is held;
    the ESO is integrated over the cycle with x1 and w held (what the loop does with an ODE law).
    """
    from scipy.linalg import expm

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
    return f"  {name:28s}" + "".join(f"{d[k]:>11.4f}" for k in KEYS)


def figures(label: str, path, laws: list[str], runs: int, seed: int, repeat: int) -> None:
    """The figures of ``laws`` on the configuration at ``path`` (or a Config: an overlaid one)."""
    config = plan_with(path if isinstance(path, Config) else load_config(path), runs=runs, seed=seed).config
    setup, reference, _, inputs = campaign_inputs(config)
    where = (config.source + " with --overlay" if isinstance(path, Config) else path) or \
        "built-in defaults = configs/paper.toml"
    print(f"\n=== {label} ({where}): {runs} runs, seed {seed}; guidance "
          f"cycle {setup.guidance.cycle_s} s, actuator {setup.actuator.model}, reversals {setup.lateral.reversals}")
    cols = fly_bounds(setup, reference, inputs)  # the campaigns' per-draw bounds
    bound = np.asarray(cols["downrange_bound_km"])
    loop_bound = np.asarray(cols["downrange_loop_reach_km"])
    for name, b in (("physical downrange bound", bound), ("loop downrange reach", loop_bound)):
        print(f"{name}: {int((b < 0).sum())} draws short of the target with full lift up, "
              f"{int((b > 0).sum())} beyond it with full lift down, {int((b == 0).sum())} reachable")
    cost = {}
    for law in laws:
        nominal = fly_entry(config.setup, law).terminal  # single-case set-up (observer eps of [observer])
        cost[law], out = kernel_ms_per_run(setup, law, inputs, reference, repeat)
        t = terminal_table(setup, out, law)
        ok = t["status"] == "ok"
        names, counts = np.unique(t["status"], return_counts=True)
        print(f"\n{law_registry.label(law)} [{law}]: {', '.join(f'{n} {c}' for n, c in zip(names, counts))}; "
              f"{cost[law]:.3f} ms/run ({cost[law] / cost[laws[0]]:.2f} x {laws[0]}); nominal {nominal['status']}, "
              f"downrange error {nominal['downrange_error_km'] * 1e3:+.1f} m, altitude error "
              f"{nominal['altitude_error_km'] * 1e3:+.1f} m")
        print("  over the ok runs, km        " + "".join(f"{k:>11s}" for k in KEYS))
        for q in ("downrange_error_km", "altitude_error_km"):
            print(_row(q, t[q][ok]))
            print(_row(f"abs {q}", np.abs(t[q][ok])))
        for name, b in (("the bound", bound), ("the loop's reach", loop_bound)):
            excess = np.abs(t["downrange_error_km"][ok]) - np.abs(b[ok])
            print(_row(f"excess over {name}", excess))
            print(f"  excess over {name} > 0.1 km: {int((excess > 0.1).sum())} runs, > 1 km: "
                  f"{int((excess > 1.0).sum())}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--law", action="append", default=None, help="a law to fly (repeat; the first is the baseline)")
    ap.add_argument("--config", nargs="+", default=list(CONFIGS), help="default, flight or TOML paths")
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=20190425)
    ap.add_argument("--repeat", type=int, default=3, help="timing passes (the minimum is reported)")
    ap.add_argument("--eso-radius", action="store_true", help="print the ESO's sampled-loop spectral radii")
    ap.add_argument("--overlay", default=None, help="a TOML file whose keys are set over every config (tables merged key by key)")
    args = ap.parse_args()
    laws = args.law or [*law_registry.DEFAULT_LAWS, "apollo", "fnpeg", "state-feedback", "eso"]
    if args.eso_radius:
        default = load_config()
        eso = law_registry.get("eso").resolved(default.setup)
        wc, wo = eso["omega_c_per_s"], eso["omega_o_per_s"]
        print(f"ESO defaults: w_c = {wc:.4f} 1/s (sqrt(alpha2)/eps0), w_o = {wo:.4f} 1/s ({wo / wc:g} w_c); "
              f"RK4 w_o step = {wo * default.setup.numerics.step_s:.3f} (stable below 2.785)")
        ratios = (2, 3, 4, 5, 6, 8, 10)
        radius = {m: sampled_spectral_radius(m * wc, wc, 1.0) for m in ratios}
        print("linearised loop, 1 s cycle with measurements held, spectral radius for w_o = "
              + ", ".join(f"{m:g} w_c: {radius[m]:.3f}" for m in ratios))
        above = [m for m in ratios if radius[m] > 1.0]
        if above and above[0] != ratios[0]:
            from scipy.optimize import brentq

            low = ratios[ratios.index(above[0]) - 1]
            onset = brentq(lambda m: sampled_spectral_radius(m * wc, wc, 1.0) - 1.0, low, above[0], xtol=1e-6)
            print(f"  the radius crosses 1 at w_o = {onset:.2f} w_c (unstable beyond)")
    for name in args.config:
        path = CONFIGS.get(name, name)
        try:
            if args.overlay:
                path = with_overlay(path, Path(args.overlay))
            figures(name, path, laws, args.runs, args.seed, args.repeat)
        except Error as exc:  # a bad file, option or overlay: the package's one-line message, exit 2
            ap.error(str(exc))


def with_overlay(path, overlay: Path):
    """The config at ``path`` (None: the built-in defaults) with ``overlay``'s keys set over it (a table the
    config has is merged key by key: ``[atmosphere.perturbation] model = "none"`` switches its shape off)."""
    import tomllib

    from entryguide.config.parse import ConfigError

    try:
        text = overlay.read_text()
        extra = tomllib.loads(text)
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ConfigError("--overlay", f"{overlay}: {exc}") from None
    print(f"(config {path or 'built-in defaults'} with {overlay}: {' '.join(text.split())})")
    return load_config(path, overlay=extra)


if __name__ == "__main__":
    main()
