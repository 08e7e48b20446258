"""What FNPEG's predictor could reach if it knew the air below it: the limit of on-line identification.

``fnpeg-adaptive`` (entryguide/laws/fnpeg_adaptive/README.md) identifies the density ratio from the drag it has
sensed.  This script asks how much better any identification of the air already flown could make
it, by flying FNPEG's profile, corrector and cycle with an *oracle* predictor that reads the truth
(the run's dispersion slots and density profile; no law of the package may do this):

* ``k(h)``: the plant's drag over the nominal model's at altitude h, exactly, from the altitude
  ``lookahead_km`` below the vehicle upwards (the plant's density factor, scale-height factor, C_D
  and mass factors, and the run's density-ratio profile q(h) = 1 + delta(h));
* below that altitude h_c: the same constant factors and scale height, exactly, times the
  conditional mean of the Gauss-Markov shape given its value at h_c,
  1 + delta(h_c) exp(-(h_c - h)/l), l the configuration's correlation length (the best estimate
  there of a shape that is Markov in altitude; the plant's q(h) is a C1 Hermite curve through
  the process's nodes 1 km apart, so it is Markov at the nodes only, and a depth between nodes
  also pins the curve down to the next node below);
* the L/D ratio exactly (C_L factor over C_D factor), and the true state (r, v, gamma, s), not the
  navigated one, as the predictor's initial state.

``lookahead_km`` 0 is a perfect identification of everything but the air not yet flown through; a
large value is the whole profile.  Flown through the configuration's loop (actuator, reversals,
sensors and navigation errors act on the loop as for any law) on the campaign's draws, beside
fnpeg and fnpeg-adaptive (and fnpeg on the same draws without the density shape); prints median,
p90, p99 and maximum of |downrange error| (km), and with ``--write`` puts the table, headed by its
command, into entryguide/laws/fnpeg_adaptive/README.md between its markers. On ``mars-realistic-fixed-vf.toml`` every draw
is within the physical bound's reach (its 1000-run campaign), so |downrange error| is the excess
over the bound there.

The oracle is the package's own ``fnpeg`` module executed again in a module of its own with its
``predictor_rates`` replaced (the way ``core/loop_plain.py`` builds a loop per law): the corrector,
profile, filters and fallback it flies are fnpeg's code, not a copy.

Usage:  python scripts/lookahead_limit.py [--config configs/mars-realistic-fixed-vf.toml] [--runs 1000]
        [--seed 20190425] [--lookahead 0 1 2 3 1000] [--bank-final 0 30 70 90 120] [--write]
"""
from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import functools
import math
import subprocess
import sys
import time
import types
from pathlib import Path

import numba
import numpy as np

from entryguide.core import layout as ly
from entryguide.core import loop as loop_full
from entryguide.core.actuator import clip
from entryguide.core.atmosphere import density, gravity, profile_ratio
from entryguide.core.contract import kernels
from entryguide.core.dynamics import drag_and_lift, longitudinal_derivatives, model_drag
from entryguide.laws.fnpeg import LAW as FNPEG_LAW
from entryguide.laws.fnpeg import kernels as fnpeg
from entryguide.laws.fnpeg_adaptive import kernels as fnpeg_adaptive

ROOT = Path(__file__).resolve().parents[1]
# this script's own kernels compile in memory (the package's policy but its disk cache, which keys
# functions on their module, here __main__ or an importer's name); fnpeg's code run again is cached
njit = numba.njit(cache=False, fastmath=False, nogil=True, error_model="numpy")
PAGE = ROOT / "entryguide" / "laws" / "fnpeg_adaptive" / "README.md"
GOAL_MEDIAN_KM, GOAL_P99_KM = 0.05, 0.5  # issue 22's goal for |downrange error| on mars-realistic-fixed-vf.toml
P_LOOKAHEAD = fnpeg_adaptive.P_HS_SIGMA + 1  # the slot after fnpeg-adaptive's parameters (free in the law block)
assert P_LOOKAHEAD < ly.P_LAW0 + ly.N_LAW_PARAM


@njit
def true_ratio(altitude, prm, shape):
    """The plant's drag over the nominal model's at ``altitude`` with the density shape q = ``shape``, -.

    The plant's own density (Eq. 7 with the run's factors, core.dynamics.plant_density but for q) and
    drag (core.dynamics.drag_and_lift) over core.dynamics.model_drag, at a speed that cancels.
    """
    rho = density(altitude, prm[ly.P_RHO0], prm[ly.P_HS] * prm[ly.P_HS_FACTOR], prm[ly.P_DENSITY_FACTOR]) * shape
    return drag_and_lift(rho, 1.0, prm)[0] / model_drag(prm[ly.P_R0] + altitude, 1.0, prm, 1.0)


@njit
def oracle_ratio(altitude, ratio, prm):
    """The oracle's drag ratio at ``altitude`` (m): the truth down to h_c = ratio[0], below it the
    conditional mean of the shape given q(h_c) over the correlation length ratio[1] (m), -."""
    h_c, decay = ratio[0], ratio[1]
    if altitude >= h_c:
        return true_ratio(altitude, prm, profile_ratio(altitude, prm)[0])
    q_c = profile_ratio(h_c, prm)[0]
    return true_ratio(altitude, prm, 1.0 + (q_c - 1.0) * math.exp(-(h_c - altitude) / decay))


@njit
def oracle_rates(r, v, gam, e0, ef, sigma0, sigmaf, ratio, k_lod, prm):
    """fnpeg.predictor_rates with the oracle's drag ratio and the true L/D ratio (``k_lod`` unused); SI."""
    drag = model_drag(r, v, prm, oracle_ratio(r - prm[ly.P_R0], ratio, prm))
    lift = drag * prm[ly.P_LOD] * prm[ly.P_CL_FACTOR] / prm[ly.P_CD_FACTOR]
    g = gravity(r, prm[ly.P_MU])
    bank = fnpeg.profile_bank(fnpeg.energy(r, v, prm[ly.P_MU]), e0, ef, sigma0, sigmaf)
    cos_bank = clip(math.cos(bank), prm[ly.P_COS_BANK_MAX])
    return longitudinal_derivatives(r, v, math.cos(gam), math.sin(gam), drag, lift, cos_bank, g, prm[ly.P_R0])


@functools.lru_cache(maxsize=None)
def oracle_module() -> types.ModuleType:
    """fnpeg's code executed in a module of its own whose predictor flies :func:`oracle_rates`."""
    name = f"{fnpeg.__name__}_lookahead_oracle"
    module = types.ModuleType(name, fnpeg.__doc__)
    module.__file__ = fnpeg.__file__
    module.LAW_SOURCES = (str(Path(__file__).resolve()),)  # its cache entries are keyed on this script too
    sys.modules[name] = module
    exec(fnpeg.__loader__.get_code(fnpeg.__name__), module.__dict__)
    module.predictor_rates = oracle_rates  # predict() resolves it when it compiles

    @njit
    def cycle(t, y, meas, prm, tab, aux):
        """fnpeg's cycle on the oracle's ratio, predicting from the true state (the navigated one restored after)."""
        module.begin_cycle(meas, prm, y)
        r, v, gam, s = meas[ly.M_R], meas[ly.M_V], meas[ly.M_GAMMA], meas[ly.M_S]
        meas[ly.M_R], meas[ly.M_V], meas[ly.M_GAMMA], meas[ly.M_S] = y[ly.Y_R], y[ly.Y_V], y[ly.Y_GAMMA], y[ly.Y_S]
        h_c = y[ly.Y_R] - prm[ly.P_R0] - prm[P_LOOKAHEAD]
        demand = module.solve_cycle(t, y, meas, prm, aux, (h_c, prm[fnpeg_adaptive.P_CORRELATION], 0.0, 0.0, 0.0))
        meas[ly.M_R], meas[ly.M_V], meas[ly.M_GAMMA], meas[ly.M_S] = r, v, gam, s
        return demand

    module.oracle_cycle = cycle
    module.LAW = dataclasses.replace(FNPEG_LAW, name="fnpeg-lookahead-oracle", cycle=cycle, command=module.command,
                                     idealised=True)
    return module


def fly(setup, reference, inputs, law: str, changes: dict | None = None, oracle_m: tuple | None = None) -> np.ndarray:
    """The loop's out rows of every draw flown by ``law`` (a registered one, its parameters with ``changes``:
    ``simulate.fly_many``, as a campaign flies it), or, with ``oracle_m`` = (lookahead, correlation) in m, by
    the oracle on fnpeg-adaptive's parameters."""
    from entryguide.flight.simulate import fly_many, law_parameters
    from entryguide.flight.vectors import initial_state, parameter_vector, run_parameters

    if not oracle_m:
        flown = setup.with_law(law, **changes) if changes else setup
        return fly_many(flown, law, inputs.draws, reference, model=inputs.model)[0]
    params = dataclasses.replace(law_parameters(setup, "fnpeg-adaptive"), **(changes or {}))
    batch = run_parameters(parameter_vector(setup, "fnpeg-adaptive", params=params, ref_dt=reference.dt_s),
                           inputs.draws, inputs.model)
    batch[:, P_LOOKAHEAD], batch[:, fnpeg_adaptive.P_CORRELATION] = oracle_m
    out = np.zeros((batch.shape[0], ly.N_OUT))
    loop_full.fly_batch(initial_state(setup), batch, kernels(oracle_module().LAW), reference.table, np.zeros((1, 1)),
                        setup.numerics.step_s, 0, np.zeros((batch.shape[0], 0, ly.N_RECORD)),
                        np.zeros(batch.shape[0], dtype=np.int64), out)
    return out


def stats(out, setup) -> dict:
    """|downrange error| statistics (km), also about its mean; the runs ok, the final altitude, the deploy box."""
    from entryguide.flight.simulate import terminal_table

    table = terminal_table(setup, out)
    error = table["downrange_error_km"]
    miss = np.abs(error)
    centred = np.abs(error - np.mean(error))  # the miss of the same flights aimed at the target plus their mean miss
    return dict(median=np.median(miss), p90=np.percentile(miss, 90), p99=np.percentile(miss, 99), max=miss.max(),
                mean=float(np.mean(error)), sd=float(np.std(error)), centred_median=np.median(centred),
                centred_p99=np.percentile(centred, 99), ok=int(np.sum(table["status"] == "ok")),
                n=len(miss), h_final=float(np.median(table["h_final_km"])),
                box=float(np.mean(table["in_deploy_box"])))


def family_sentence(shaped: dict, default: dict, default_deg: float) -> str:
    """What the perfect identification reaches over the profiles flown: ``shaped`` the statistics for each
    other ``bank_final_deg`` (deg), ``default`` those at the law's ``default_deg``; against issue 22's goal."""
    family = {**shaped, "default": default}

    def name(b):
        return f"{default_deg:.1f} deg (the default)" if b == "default" else f"{b:g} deg"

    best_median = min(family, key=lambda b: family[b]["median"])
    best_p99 = min(family, key=lambda b: family[b]["p99"])
    met = [b for b, s in family.items() if s["median"] <= GOAL_MEDIAN_KM and s["p99"] <= GOAL_P99_KM]
    goal = f"the goal (median <= {GOAL_MEDIAN_KM} km, p99 <= {GOAL_P99_KM} km)"
    b = family[best_median]
    return (f"The perfect identification on every profile flown here (`bank_final_deg` "
            f"{', '.join(name(b) for b in family)}): its smallest median is {b['median']:.3f} km (`bank_final_deg` "
            f"{name(best_median)}: p99 {b['p99']:.3f} km, V_f reached at {b['h_final']:.2f} km, {b['box']:.0%} in the "
            f"deploy box), its smallest p99 {family[best_p99]['p99']:.3f} km (`bank_final_deg` {name(best_p99)}); "
            + (f"{goal} is met with `bank_final_deg` {', '.join(name(b) for b in met)}." if met else
               f"none of these profiles meets {goal} even with a perfect identification."))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "mars-realistic-fixed-vf.toml"),
                    help="a TOML file with a gauss-markov density shape")
    ap.add_argument("--runs", type=int, default=1000, help="draws of the campaign")
    ap.add_argument("--seed", type=int, default=20190425, help="the campaign's root seed")
    ap.add_argument("--lookahead", type=float, nargs="+", default=[0.0, 1.0, 2.0, 3.0, 1000.0], help="km")
    ap.add_argument("--bank-final", type=float, nargs="*", default=[0.0, 30.0, 70.0, 90.0, 120.0],
                    help="also fly fnpeg-adaptive and the perfect identification with these bank_final_deg "
                         "(deg)")
    ap.add_argument("--write", action="store_true", help="put the table into entryguide/laws/fnpeg_adaptive/README.md")
    args = ap.parse_args()

    from entryguide import Error
    from entryguide.campaign.plan import campaign_inputs, plan_with
    from entryguide.config.model import AtmospherePerturbation
    from entryguide.config.parse import load_config
    from entryguide.flight.reference import reference_final_bank_deg
    from entryguide.flight.simulate import law_parameters, terminal_table

    try:
        config = plan_with(load_config(args.config), runs=args.runs, seed=args.seed).config
    except Error as exc:  # a bad file, --runs or --seed: the package's one-line message
        ap.error(str(exc))
    bank_range = next(prm for prm in fnpeg.PARAMETERS if prm.name == "bank_final_deg")
    for bank in args.bank_final:
        if not bank_range.lo <= bank <= bank_range.hi:
            ap.error(f"--bank-final: must be in [{bank_range.lo:g}, {bank_range.hi:g}] deg, got {bank:g}")
    for depth in args.lookahead:
        if not depth >= 0.0:
            ap.error(f"--lookahead: must be in [0, inf] km, got {depth:g}")
    if config.atmosphere.model != "gauss-markov":
        ap.error(f"--config {args.config}: [atmosphere.perturbation] model must be gauss-markov (the oracle's "
                 f"conditional mean is that shape's), got {config.atmosphere.model!r}")
    setup, reference, _, inputs = campaign_inputs(config)
    correlation_m = config.atmosphere.correlation_km * 1e3
    rows = {}
    sensed = {}  # |downrange error| of each draw, km, for the paired comparison
    for law in ("fnpeg", "fnpeg-adaptive"):
        out = fly(setup, reference, inputs, law)
        rows[f"`{law}`: what it has sensed"] = stats(out, setup)
        sensed[law] = np.abs(np.asarray(terminal_table(setup, out)["downrange_error_km"]))
    for bank in args.bank_final:
        rows[f"`fnpeg-adaptive`, `bank_final_deg` {bank:g}"] = stats(
            fly(setup, reference, inputs, "fnpeg-adaptive", {"bank_final_deg": bank}), setup)
    oracle, shaped = {}, {}
    for depth in args.lookahead:
        t0 = time.time()
        what = ("oracle: the whole density profile" if depth >= 100.0 else
                "oracle: the state, constants, scale height, L/D and the air flown through (perfect identification)"
                if depth == 0.0 else f"oracle: and the density down to {depth:g} km below the vehicle")
        oracle[depth] = rows[what] = stats(fly(setup, reference, inputs, "", oracle_m=(depth * 1e3, correlation_m)),
                                           setup)
        print(f"  lookahead {depth:g} km flown in {time.time() - t0:.1f} s", file=sys.stderr)
        if depth == 0.0:  # the perfect identification flown on each other profile of FNPEG's family
            for bank in args.bank_final:
                shaped[bank] = rows[f"oracle: perfect identification, `bank_final_deg` {bank:g}"] = stats(
                    fly(setup, reference, inputs, "", {"bank_final_deg": bank}, oracle_m=(0.0, correlation_m)),
                    setup)
    flat = dataclasses.replace(inputs, model=dataclasses.replace(inputs.model, atmosphere=AtmospherePerturbation()))
    rows["`fnpeg`, the same draws without the density shape"] = stats(fly(setup, reference, flat, "fnpeg"), setup)
    command = " ".join(["python scripts/lookahead_limit.py", *sys.argv[1:]])
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout
    lines = [f"`{command}` (git {rev.strip() or '?'}, {dt.date.today()}; {Path(args.config).name}, seed {args.seed}, "
             f"{args.runs} draws; |downrange error| in km):", "",
             "| the predictor knows | median | p90 | p99 | max | mean miss | ok | h at V_f, median | in the deploy box |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for what, s in rows.items():
        lines.append(f"| {what} | {s['median']:.3f} | {s['p90']:.3f} | {s['p99']:.3f} | {s['max']:.3f} | "
                     f"{s['mean']:+.3f} | {s['ok']} / {s['n']} | {s['h_final']:.2f} km | {s['box']:.0%} |")
    adaptive = rows["`fnpeg-adaptive`: what it has sensed"]
    gain = sensed["fnpeg-adaptive"] - sensed["fnpeg"]
    lines += ["", f"Paired, `fnpeg-adaptive` misses by less than `fnpeg` on {np.mean(gain < 0):.0%} of the draws "
              f"(by more on {np.mean(gain > 0):.0%}; median difference of |downrange error| {np.median(gain):+.3f} km)."]
    if 0.0 in oracle:
        perfect = oracle[0.0]
        lines += ["", f"A perfect identification of everything but the air below the vehicle flies median "
                  f"{perfect['median']:.3f} km and p99 {perfect['p99']:.3f} km, where `fnpeg-adaptive` flies "
                  f"{adaptive['median']:.3f} and {adaptive['p99']:.3f} km: "
                  + ("identifying the air already flown better leaves most of the miss."
                     if perfect["median"] > 0.5 * adaptive["median"] else "identification is what is missing."),
                  "", ("Its miss is mostly spread, not bias" if perfect["sd"] > abs(perfect["mean"]) else
                        "Its miss is mostly bias") + f": standard deviation {perfect['sd']:.3f} km, mean "
                  f"{perfect['mean']:+.3f} km. Centred on its mean (as an aim point that knew the bias would fly, "
                  f"to first order), it would be median {perfect['centred_median']:.3f} km and p99 "
                  f"{perfect['centred_p99']:.3f} km."]
    for bank in args.bank_final:
        b = rows[f"`fnpeg-adaptive`, `bank_final_deg` {bank:g}"]
        lines += ["", f"`bank_final_deg` {bank:g} deg against the default: median {b['median']:.3f} km "
                  f"({'better' if b['median'] < adaptive['median'] else 'worse'}), p99 {b['p99']:.3f} km "
                  f"({'better' if b['p99'] < adaptive['p99'] else 'worse'}), V_f reached at {b['h_final']:.2f} km "
                  f"instead of {adaptive['h_final']:.2f} km, {b['box']:.0%} of the draws in the deploy box "
                  f"instead of {adaptive['box']:.0%}"
                  + (f"; {b['n'] - b['ok']} of its {b['n']} runs end otherwise than ok (their miss is counted "
                     f"where they ended)." if b["ok"] < b["n"] else ".")]
    if shaped and 0.0 in oracle:
        default_deg = law_parameters(setup, "fnpeg-adaptive").bank_final_deg
        lines += ["", family_sentence(shaped, oracle[0.0],
                                      reference_final_bank_deg(setup) if default_deg is None else default_deg)]
    seen = [d for d in sorted(oracle) if 0.0 < d < 100.0]
    if seen:
        lines += ["", "Seeing the air below the vehicle: " + "; ".join(
            f"{d:g} km, median {oracle[d]['median']:.3f} / p99 {oracle[d]['p99']:.3f} km" for d in seen) + "."]
    table = "\n".join(lines)
    print(table)
    if args.write:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from docblock import write_block  # scripts/docblock.py, beside this script

        write_block(PAGE, "lookahead_limit", table)


if __name__ == "__main__":
    main()
