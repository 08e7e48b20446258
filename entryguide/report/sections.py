"""The report's sections that hold for any set of laws: set-up, nominal case, Table 3, statuses, paired
differences, sensitivity, lateral channel, equal tuning, what realism costs (at default and at tuned gains),
what bounds the miss.

Each returns a list of :class:`~entryguide.report.render.Block`; none flies anything.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd

from entryguide.analysis.sensitivity import regression_indices, sobol_indices
from entryguide.analysis.stats import (
    ABS_QUANTITIES,
    LOAD_QUANTITIES,
    LOAD_TIMES,
    QUANTITIES,
    STATISTICS,
    TAIL_LABELS,
    TAIL_PERCENTILES,
    law_heading,
    tail_text,
    tails_note,
)
from entryguide.comparison.extras import IDEAL_LOOP, OTHER_TRIGGER, flight_like, other_trigger, tuning_laws
from entryguide.comparison.tuning import (
    TUNING,
    TUNING_IDEAL_LOOP,
    candidate_table,
    gains_rows,
    load_tuning,
    procedure_text,
    refinement_table,
)
from entryguide.comparison.variants import apply_changes, load_variants, same_runs
from entryguide.config.model import DISPERSED, FACTOR_NAMES, Setup
from entryguide.config.parse import config_to_dict
from entryguide.flight.bounds import has_bounds
from entryguide.flight.deploy import deploy_ellipse, in_box
from entryguide.io import dumps_toml
from entryguide.plugin import registry
from entryguide.report.render import Block, fmt


def law_parameters_text(setup: Setup, law: str) -> str:
    """A law's resolved parameters (config units), for the set-up table."""
    spec = registry.get(law)
    values = spec.resolved(setup)
    units = {p.name: p.unit for p in spec.law.parameters}
    text = ", ".join(f"{k} {v}" if isinstance(v, str) else f"{k} {v:.6g}" for k, v in values.items() if k in units)
    return (text or "no parameters") + (" (an idealisation)" if spec.idealised else "")


def loop_text(setup: Setup) -> str:
    g, a, la = setup.guidance, setup.actuator, setup.lateral
    cycle = f"sampled at {g.cycle_s:g} s, command held" if g.cycle_s > 0 else "continuous (the paper)"
    act = ("ideal (the paper)" if a.model == "ideal" else
           f"second order, kp {a.kp_per_s2:g} 1/s^2, kd {a.kd_per_s:g} 1/s, {a.rate_max_degs:g} deg/s, "
           f"{a.accel_max_degs2:g} deg/s^2")
    lat = (f"reversals on (K {la.deadband_gain:g}, y_min {la.deadband_min_km:g} km, |bank| >= {la.min_bank_deg:g} deg)"
           if la.reversals else "no reversals (the paper)")
    return f"law {cycle}; actuator {act}; {lat}"


def dispersion_rows(config) -> list[list[str]]:
    """Every dispersed quantity with its distribution (the paper's Table 2 first), the atmosphere and the sensors."""
    rows = [["Dispersion", "distribution", "bounds or moments"]]
    for spec in DISPERSED:
        if spec.name not in config.dispersions:
            continue
        d, u = config.dispersions[spec.name], spec.unit
        lo, hi, mean, sigma = (getattr(d, f"{k}_{u}") for k in ("low", "high", "mean", "sigma"))
        unit = {"pct": "%", "ms": "m/s", "ms2": "m/s^2"}.get(u, u)
        if d.distribution == "uniform":
            text = f"[{lo:g}, {hi:g}] {unit}"
        elif d.distribution == "normal":
            text = f"mean {mean:g}, sigma {sigma:g} {unit}"
        else:
            text = f"mean {mean:g}, sigma {sigma:g}, truncated to [{lo:g}, {hi:g}] {unit}"
        label = f"{spec.name} deviation" if spec.name in FACTOR_NAMES else f"{spec.doc}"
        rows.append([label, d.distribution, text])
    atm = config.atmosphere
    if atm.model == "gauss-markov":
        rows.append(["density shape", "Gauss-Markov in altitude",
                     f"sigma {atm.sigma_pct:g} %, correlation length {atm.correlation_km:g} km, nodes every "
                     f"{atm.grid_km:g} km"])
    elif atm.model == "profiles":
        rows.append(["density shape", "profiles from a file, one drawn per run", Path(atm.file).name])
    s = config.sensors
    if s.drag_noise_ms2 > 0 or s.lift_noise_ms2 > 0:
        rows.append(["accelerometer noise", "white, per guidance cycle",
                     f"sigma {s.drag_noise_ms2:g} (drag), {s.lift_noise_ms2:g} (lift) m/s^2"])
    return rows


def config_toml(config) -> str:
    """The resolved configuration as TOML (loads back to the same configuration)."""
    return dumps_toml(config_to_dict(config), "resolved configuration of this campaign (entryguide --config accepts it)")


def table3_blocks(summary: pd.DataFrame, laws: list[str], published=(), ) -> list[Block]:
    """Table 3 layout, one table per error: per law our statistics of the signed error and of its absolute value,
    and beside them each study's published statistics of that law (``published``: (label, {(law, quantity):
    {statistic: value}}, note) per study that applies)."""
    b = [Block("h2", "Monte Carlo statistics (Table 3 layout)")]
    text = "Over the runs that reached V_f (status `ok`): for each error and law, our statistics of the signed error " \
           "and of its absolute value"
    notes = [note for _, _, note in published if note]
    b.append(Block("p", text + ("; beside them, as printed, the published statistics of " +
                                ", ".join(f"*{label}*" for label, _, _ in published) if published else "") + ". "
                   + " ".join(notes)))
    keys = tuple(STATISTICS)
    for q in QUANTITIES:
        rows = [["Law", "error"] + [STATISTICS[k] for k in keys]]
        for law in laws:
            rows.append([law_heading(law), "signed"] + [fmt(summary_row(summary, law, q)[k]) for k in keys])
            rows.append([law_heading(law), "absolute"] + [fmt(summary_row(summary, law, "abs_" + q)[k]) for k in keys])
            for label, stats, _ in published:
                if (law, q) in stats:
                    paper = stats[(law, q)]
                    rows.append([f"{law} ({label})", "as printed"] + [str(paper[k]) if k in paper else "-" for k in keys])
        b.append(Block("p", f"**{QUANTITIES[q]}**"))
        b.append(Block("table", rows=rows))
    b.append(Block("p", "**Tails of the absolute errors.** " + tails_note(int(summary["n_ok"].min()))))
    rows = [["Law", "error"] + [f"{TAIL_LABELS[k]} [CI]" for k in TAIL_PERCENTILES]]
    for law in laws:
        for q, label in ABS_QUANTITIES.items():
            row = summary_row(summary, law, q)
            rows.append([law_heading(law), label] + [tail_text(row, k) for k in TAIL_PERCENTILES])
    b.append(Block("table", rows=rows))
    return b


def summary_row(summary: pd.DataFrame, law: str, quantity: str):
    return summary[(summary["law"] == law) & (summary["quantity"] == quantity)].iloc[0]


def bounds_facts(runs: pd.DataFrame, laws: list[str]) -> dict:
    """The numbers of "What bounds the miss": per draw (one law's rows) and per law (runs with status ok)."""
    draws = runs[runs["law"] == laws[0]]
    bound = draws["downrange_bound_km"].to_numpy()
    facts = {
        "n_draws": len(draws),
        "floor_std_km": float(np.std(draws["altitude_floor_km"], ddof=1)),
        "floor_min_km": float(draws["altitude_floor_km"].min()),
        "floor_max_km": float(draws["altitude_floor_km"].max()),
        "n_unreachable": int(np.sum(bound != 0.0)),
        "unreachable_share": float(np.mean(bound != 0.0)),
        "worst_shortfall_km": float(min(bound.min(), 0.0)),
        "worst_overshoot_km": float(max(bound.max(), 0.0)),
        "lift_up_not_ok": int((draws["lift_up_status"] != "ok").sum()),
        "laws": {},
    }
    for law in laws:
        ok = runs[(runs["law"] == law) & (runs["status"] == "ok")]
        alt, floor = ok["altitude_error_km"].to_numpy(), ok["altitude_floor_km"].to_numpy()
        res, ex = ok["altitude_residual_km"].to_numpy(), ok["downrange_excess_km"].to_numpy()
        facts["laws"][law] = {
            "n_ok": len(ok),
            "altitude_std_km": float(np.std(alt, ddof=1)) if len(ok) > 1 else math.nan,
            "floor_correlation": float(np.corrcoef(alt, floor)[0, 1]) if len(ok) > 2 else math.nan,
            "residual_mean_km": float(np.mean(res)) if len(ok) else math.nan,
            "residual_std_km": float(np.std(res, ddof=1)) if len(ok) > 1 else math.nan,
            "excess_median_km": float(np.median(ex)) if len(ok) else math.nan,
            "excess_p90_km": float(np.percentile(ex, 90)) if len(ok) else math.nan,
            "excess_p99_km": float(np.percentile(ex, 99)) if len(ok) else math.nan,
            "downrange_std_km": float(np.std(ok["downrange_error_km"], ddof=1)) if len(ok) > 1 else math.nan,
            "saturation_mean_s": float(np.mean(ok["saturation_time_s"])) if len(ok) else math.nan,
        }
    return facts


def bounds_blocks(runs: pd.DataFrame, laws: list[str], figs: list, requested: bool, setup: Setup | None = None
                  ) -> list[Block]:
    """``requested``: whether the campaign flew the bounds (without them, say why they are missing)."""
    b = [Block("h2", "What bounds the miss")]
    if setup is not None and setup.targets.deploy.trigger == "range":
        b.append(Block("p", "The per-draw bounds are what the lift extremes reach at V_f, the velocity trigger's end. "
                            "Under the range trigger the flight ends at the trigger's range wherever the window allows, "
                            "so the along-track miss no bank history avoids shows instead as the runs deploying at the "
                            "window's edge (short of the range at its low edge, beyond it at its top); no bounds are "
                            "flown."))
        if "deploy_cause" in runs.columns:
            rows = [["Law", "at the trigger's range", "at the window's low edge", "at the window's top", "not ok"]]
            for law in laws:
                cause = runs.loc[runs["law"] == law, "deploy_cause"]
                rows.append([law_heading(law)] + [str(int((cause == c).sum())) for c in
                                                  ("range", "window_low", "window_high", "none")])
            b.append(Block("table", rows=rows))
        return b
    if not has_bounds(runs):
        b.append(Block("p", "This campaign was flown without the per-draw bounds (`[montecarlo] bounds = false`); "
                            "fly it with `bounds = true` to see them." if not requested else
                            "This campaign was flown before the per-draw bounds existed; fly it again to see them."))
        return b
    fx = bounds_facts(runs, laws)
    b.append(Block("p", "Two limits hold for every draw whatever the law (`entryguide.flight.bounds`). *Altitude floor*: a "
                        "vehicle that tracks the reference drag exactly reaches V_f with the reference's drag, so, in "
                        "the exponential atmosphere, at an altitude shifted by hs ln(k_rho k_CD / k_m) (the density, "
                        "C_D and mass factors). *Downrange bound*: the same dispersed vehicle flown at constant bank 0 "
                        "(full lift up) and 180 deg (full lift down) from entry brackets the downrange it can reach at "
                        "V_f; a target outside the bracket leaves a shortfall (or overshoot) that no bank history "
                        "removes. Two open-loop flights per draw in the paper's ideal loop (bank exactly 0 and 180 deg; "
                        "full lift up is the range maximum within 12 m), flown once and shared by every law."))
    b.append(Block("p", f"On these {fx['n_draws']} draws the floor alone has a standard deviation of "
                        f"{fx['floor_std_km']:.2f} km (from {fx['floor_min_km']:+.2f} to {fx['floor_max_km']:+.2f} km). "
                        + (f"{fx['n_unreachable']} draw{'' if fx['n_unreachable'] == 1 else 's'} "
                           f"({fx['unreachable_share'] * 100:.1f} %) cannot reach the target "
                           f"downrange even flying full lift up from entry, by up to {-fx['worst_shortfall_km']:.1f} km"
                           if fx["n_unreachable"] else "Every draw can reach the target downrange")
                        + (f" ({fx['lift_up_not_ok']} lift-up flights did not end at V_f)" if fx["lift_up_not_ok"] else "")
                        + (f"; the largest overshoot flying full lift down is {fx['worst_overshoot_km']:.1f} km"
                           if fx["worst_overshoot_km"] > 0 else "; no draw overshoots flying full lift down") + "."))
    rows = [["Law", "altitude error std (km)", "correlation with the floor", "altitude error minus floor: mean (km)",
             "std (km)", "downrange miss beyond the bound: median (km)", "p90 (km)", "p99 (km)",
             "unreachable draws"]]
    for law in laws:
        lf = fx["laws"][law]
        rows.append([law_heading(law), fmt(lf["altitude_std_km"], 3), fmt(lf["floor_correlation"], 3), fmt(lf["residual_mean_km"], 3),
                     fmt(lf["residual_std_km"], 3), fmt(lf["excess_median_km"], 2), fmt(lf["excess_p90_km"], 2),
                     fmt(lf["excess_p99_km"], 2), f"{fx['unreachable_share'] * 100:.1f} %"])
    b.append(Block("table", rows=rows))
    b.extend(loop_reach_blocks(runs, laws))
    text = []
    for law in laws:
        lf = fx["laws"][law]
        text.append(f"`{law}`: altitude error std {lf['altitude_std_km']:.2f} km, correlation {lf['floor_correlation']:.3f} "
                    f"with the floor, residual std {lf['residual_std_km']:.2f} km")
    b.append(Block("p", "; ".join(text) + ". A small altitude spread is not better tracking: the residual over the floor "
                        "measures the tracking, the floor the physics. The downrange miss beyond the bound is what a "
                        "better bank history could still have removed."))
    for name, caption in figs:
        if name in ("fig9_bounds.png", "fig10_excess.png"):
            b.append(Block("figure", caption, path=name))
    return b


def loop_reach_blocks(runs: pd.DataFrame, laws: list[str]) -> list[Block]:
    """When the campaign's loop is not the ideal one: its reach (the lift extremes flown through its clamp,
    actuator and reversals; not a bound) and each law's miss beyond it; nothing when it is the physical bound."""
    if "downrange_loop_reach_km" not in runs.columns:
        return []
    draws = runs.drop_duplicates("run")
    loop, physical = draws["downrange_loop_reach_km"].to_numpy(), draws["downrange_bound_km"].to_numpy()
    if np.array_equal(loop, physical):
        return []
    parts = []
    for law in laws:
        ok = runs[(runs["law"] == law) & (runs["status"] == "ok")]
        ex = ok["downrange_beyond_loop_reach_km"].to_numpy()
        parts.append(f"`{law}` median {fmt(float(np.median(ex)) if len(ex) else math.nan, 2)}, p99 "
                     f"{fmt(float(np.percentile(ex, 99)) if len(ex) else math.nan, 2)} km")
    return [Block("p", f"The same two flights in this campaign's loop (its guidance cycle, actuator, reversals and "
                       f"minimum-bank clamp) give the loop's reach (`downrange_loop_reach_km`): {int(np.sum(loop != 0.0))} "
                       f"draws do not reach the target at the lift extremes through this loop, against "
                       f"{int(np.sum(physical != 0.0))} physically. It is not a bound: those flights' reversals and "
                       "actuator path are theirs, a law's differ, and a law may reach farther (a negative miss beyond "
                       "it). The miss beyond the loop's reach: " + "; ".join(parts) + ".")]


def miss_facts(rows: pd.DataFrame) -> dict:
    """Runs, runs ok and the downrange statistics of ``rows`` (one law's) over the runs with status ok, km."""
    ok = rows[rows["status"] == "ok"]
    dr = ok["downrange_error_km"].to_numpy()
    alt = ok["altitude_error_km"].to_numpy()
    a = np.abs(dr)
    return {"runs": len(rows), "ok": len(ok),
            "abs_mean_km": float(np.mean(a)) if len(a) else math.nan,
            "abs_p95_km": float(np.percentile(a, 95)) if len(a) else math.nan,
            "mean_km": float(np.mean(dr)) if len(dr) else math.nan,
            "std_km": float(np.std(dr, ddof=1)) if len(dr) > 1 else math.nan,
            "altitude_std_km": float(np.std(alt, ddof=1)) if len(alt) > 1 else math.nan}


def _tuned_rows(flown: pd.DataFrame, law: str) -> pd.DataFrame:
    return flown[flown["variant"] == f"tuned_{law}"]


def tuning_blocks(folder: Path, plan, runs: pd.DataFrame, laws: list[str]) -> list[Block]:
    """The equal tuning of every flown law that declares knobs (when the campaign flies at least two): the search,
    the tuned gains, and each law at default and tuned gains on the campaign's draws.  Flies nothing."""
    tuned_laws = tuning_laws(laws)
    if not tuned_laws:
        return []
    b = [Block("h2", "Equal tuning: every tunable law searched the same way")]
    stored = load_tuning(folder, TUNING)
    if stored is None:
        b.append(Block("p", f"Not flown for this folder; `entryguide report {folder} --fly-nominal` flies it."))
        return b
    result, flown, _, nominal, fingerprint = stored
    n_flown = flown["run"].nunique()
    on = f"the first {n_flown} of this campaign's {plan.runs} draws" if n_flown < plan.runs else "this campaign's draws"
    b.append(Block("p", procedure_text(result) + f" The tuned gains are then flown on {on}."
                   + ("" if fingerprint == plan.fingerprint else " (This search was flown for another plan of this "
                                                                 "folder.)")))
    b.append(Block("table", rows=gains_rows(result, nominal)))
    b.append(Block("p", "The objective of every candidate on the tuning draws (km; *lost n*: n runs not `ok`, "
                        "*rejected*: not flown; *best (m, r)*: the grid point where the observer refinement was flown, "
                        "when a refined epsilon did better):"))
    for law in result.laws:
        b.append(Block("table", rows=candidate_table(result, law)))
        refined = refinement_table(result, law)
        if refined:
            b.append(Block("table", rows=refined))
    b.append(Block("p", "On this campaign's draws (the same runs for both settings; statistics over runs with status "
                        "`ok`, km), each law at its default and at its tuned gains:"))
    rows = [["Law", "gains", "runs ok", "mean abs downrange", "p95 abs downrange", "downrange mean", "downrange std",
             "altitude std"]]
    same = same_runs(runs, flown)
    facts = {}
    for law in result.laws:
        for setting, sub in (("default", same[same["law"] == law]), ("tuned", _tuned_rows(flown, law))):
            if sub.empty:
                continue
            f = facts[(law, setting)] = miss_facts(sub)
            rows.append([law_heading(law), setting, f"{f['ok']}/{f['runs']}", fmt(f["abs_mean_km"], 2),
                         fmt(f["abs_p95_km"], 2), fmt(f["mean_km"], 2), fmt(f["std_km"], 2),
                         fmt(f["altitude_std_km"], 3)])
    b.append(Block("table", rows=rows))
    parts = [f"`{law}` from {fmt(facts[(law, 'default')]['abs_mean_km'], 2)} to "
             f"{fmt(facts[(law, 'tuned')]['abs_mean_km'], 2)} km (p95 {fmt(facts[(law, 'default')]['abs_p95_km'], 2)} "
             f"to {fmt(facts[(law, 'tuned')]['abs_p95_km'], 2)} km)"
             for law in result.laws if (law, "tuned") in facts and (law, "default") in facts]
    if parts:
        b.append(Block("p", "Tuning moves the mean |downrange error| of " + "; ".join(parts) + "."))
    return b


def not_flown_block(folder: Path, what: str) -> Block:
    """The paragraph saying ``what`` (a report's extra flights) was not flown for ``folder``, and what flies it."""
    return Block("p", f"{what} were not flown for this folder; `entryguide report {folder} --fly-nominal` flies them.")


def realism_blocks(folder: Path, plan, runs: pd.DataFrame, laws: list[str]) -> list[Block]:
    """What the flight-like loop costs each law: its figures beside those of the ideal loop on the same draws."""
    setup = plan.config.setup
    if not flight_like(setup):
        return []
    b = [Block("h2", "What realism costs")]
    stored = load_variants(folder, IDEAL_LOOP)
    if stored is None:
        return b + [not_flown_block(folder, "The ideal-loop flights")]
    flown, _, _, fingerprint = stored
    loop = (f"guidance cycle {setup.guidance.cycle_s:g} s, actuator `{setup.actuator.model}`"
            + (f" ({setup.actuator.rate_max_degs:g} deg/s, {setup.actuator.accel_max_degs2:g} deg/s^2)"
               if setup.actuator.model != "ideal" else "")
            + f", reversals {'on' if setup.lateral.reversals else 'off'}")
    b.append(Block("p", f"Each law flown in this campaign's loop ({loop}) and, on the same draws, in the paper's ideal "
                        "loop (continuous law, ideal actuator, fixed bank sign); statistics over runs with status "
                        "`ok`." + ("" if fingerprint == plan.fingerprint else " (Flown for another plan of this folder.)")))
    rows = [["Law", "loop", "runs ok", "downrange mean (km)", "downrange std (km)", "abs downrange p99 (km)",
             "altitude mean (km)", "altitude std (km)", "mean time in saturation (s)", "abs crossrange p99 (km)"]]
    runs = same_runs(runs, flown)  # the ideal loop flew the campaign's first VARIANT_RUNS draws
    if len(runs["run"].unique()) < plan.runs:
        b.append(Block("p", f"Both loops over the campaign's first {len(runs['run'].unique())} of {plan.runs} draws "
                            "(the ideal loop flies at most that many)."))
    for law in laws:
        for label, sub in (("this campaign", runs[runs["law"] == law]), ("ideal", flown[flown["variant"] == law])):
            ok = sub[sub["status"] == "ok"]
            dr, alt = ok["downrange_error_km"].to_numpy(), ok["altitude_error_km"].to_numpy()
            rows.append([law_heading(law), label, f"{len(ok)}/{len(sub)}",
                         fmt(np.mean(dr) if len(dr) else math.nan, 2), fmt(np.std(dr, ddof=1) if len(dr) > 1 else math.nan, 2),
                         fmt(np.percentile(np.abs(dr), 99) if len(dr) else math.nan, 2),
                         fmt(np.mean(alt) if len(alt) else math.nan, 3),
                         fmt(np.std(alt, ddof=1) if len(alt) > 1 else math.nan, 3),
                         fmt(ok["saturation_time_s"].mean(), 1),
                         fmt(np.percentile(np.abs(ok["crossrange_km"]), 99) if len(ok) else math.nan, 2)])
    b.append(Block("table", rows=rows))
    b.extend(realism_tuned_blocks(folder, plan, runs, flown, laws))
    return b


def trigger_rows(label: str, rows: pd.DataFrame, setup: Setup) -> list[str]:
    """One row of the trigger comparison: the deploy ellipse, the box share, and the deploy state's spread."""
    ok = rows[rows["status"] == "ok"]
    e = deploy_ellipse(ok["along_track_miss_km"], ok["crossrange_km"])
    box = in_box(setup.targets.deploy, rows["mach_final"].to_numpy(), rows["dynamic_pressure_final_pa"].to_numpy(),
                 rows["h_final_km"].to_numpy(), (rows["status"] == "ok").to_numpy())

    def spread(column, digits, scale=1.0):
        x = ok[column].to_numpy() * scale
        return f"{fmt(np.percentile(x, 1), digits)} - {fmt(np.percentile(x, 99), digits)}" if len(x) else "nan"

    return [label, f"{len(ok)}/{len(rows)}", f"{fmt(e['ellipse_semi_major_km'], 2)} x {fmt(e['ellipse_semi_minor_km'], 2)}",
            fmt(e["ellipse_area_km2"], 2), f"{np.mean(box) * 100:.1f} %" if len(rows) else "nan",
            spread("v_final_kms", 0, 1e3), spread("mach_final", 2), spread("dynamic_pressure_final_pa", 0),
            spread("h_final_km", 2)]


def trigger_blocks(folder: Path, plan, runs: pd.DataFrame, laws: list[str], figs: list = ()) -> list[Block]:
    """Velocity against range trigger on the same draws, per law, as Dutta & Way (AIAA 2017-0245) tabulate them;
    the other trigger's deploy ellipses (``fig14_other_trigger_ellipses.png`` of ``figs``)."""
    setup = plan.config.setup
    if not setup.targets.deploy.compare_triggers:
        return []
    b = [Block("h2", "Velocity against range trigger")]
    stored = load_variants(folder, OTHER_TRIGGER)
    if stored is None:
        return b + [not_flown_block(folder, "The other trigger's flights")]
    flown = stored[0]
    mine, other = setup.targets.deploy.trigger, other_trigger(setup)
    runs = same_runs(runs, flown)
    b.append(Block("p", f"Every law with this campaign's {mine} trigger and, on the same {len(runs['run'].unique())} "
                        f"draws, with the {other} trigger ({trigger_text(setup)} in this campaign). The 99 % deploy "
                        "ellipse of the true deploy points, the share of the runs deploying inside the box, and the "
                        "deploy state's 1st to 99th percentiles over the runs `ok`."))
    rows = [["Law, trigger", "runs ok", "ellipse semi-axes (km)", "area (km^2)", "inside the box", "speed (m/s)",
             "Mach", "dynamic pressure (Pa)", "altitude (km)"]]
    other_setup = apply_changes(setup, {"targets": {"deploy": dataclasses.replace(setup.targets.deploy,
                                                                                  trigger=other)}})
    for law in laws:
        rows.append(trigger_rows(f"{law_heading(law)}, {mine}", runs[runs["law"] == law], setup))
        rows.append(trigger_rows(f"{law_heading(law)}, {other}", flown[flown["variant"] == law], other_setup))
    b.append(Block("table", rows=rows))
    for name, caption in figs:
        if name == "fig14_other_trigger_ellipses.png":  # this trigger's: in Parachute deploy
            b.append(Block("figure", caption, path=name))
    return b


def realism_tuned_blocks(folder: Path, plan, runs: pd.DataFrame, ideal: pd.DataFrame, laws: list[str]) -> list[Block]:
    """What realism costs at default and at tuned gains: each tuned law in each loop at the gains tuned for that
    loop (``variants/tuning.*`` in this campaign's loop, ``variants/tuning_ideal_loop.*`` in the ideal one)."""
    tuned_laws = tuning_laws(laws)
    if not tuned_laws:
        return []
    here, there = load_tuning(folder, TUNING), load_tuning(folder, TUNING_IDEAL_LOOP)
    if here is None or there is None:
        return [not_flown_block(folder, "The tuned gains of each loop")]
    b = [Block("p", "At default and at tuned gains: each law tuned for each loop on its own (the same equal tuning, on "
                    f"the same {here[0].runs} tuning draws, once in this loop and once in the ideal loop), then flown in "
                    "that loop on the same draws as above; the mean and 95th percentile of |downrange error| over runs "
                    "with status `ok` (km). The *cost* is this loop's figure minus the ideal loop's."
                    + ("" if here[4] == plan.fingerprint and there[4] == plan.fingerprint else
                       " (Flown for another plan of this folder.)"))]
    same = same_runs(runs, ideal)
    rows = [["Law", "gains", "ideal loop: mean", "p95", "this loop: mean", "p95", "cost: mean", "p95"]]
    cost = {}
    for law in tuned_laws:
        pairs = (("default", ideal[ideal["variant"] == law], same[same["law"] == law]),
                 ("tuned", _tuned_rows(there[1], law), _tuned_rows(here[1], law)))
        for setting, a, c in pairs:
            if a.empty or c.empty:
                rows.append([law_heading(law), setting, "-", "-", "-", "-", "-", "-"])
                continue
            fa, fc = miss_facts(a), miss_facts(c)
            cost[(law, setting)] = (fc["abs_mean_km"] - fa["abs_mean_km"], fc["abs_p95_km"] - fa["abs_p95_km"])
            rows.append([law_heading(law), setting, fmt(fa["abs_mean_km"], 2), fmt(fa["abs_p95_km"], 2),
                         fmt(fc["abs_mean_km"], 2), fmt(fc["abs_p95_km"], 2),
                         f"{cost[(law, setting)][0]:+.2f}", f"{cost[(law, setting)][1]:+.2f}"])
    b.append(Block("table", rows=rows))
    gains = [["Law", "tuned in this loop", "tuned in the ideal loop"]]
    for law in tuned_laws:
        c_here, c_there = here[0].chosen(law), there[0].chosen(law)
        gains.append([law_heading(law), "none feasible" if c_here is None else c_here.describe(),
                      "none feasible" if c_there is None else c_there.describe()])
    b.append(Block("table", rows=gains))
    parts = []
    for law in tuned_laws:
        if (law, "default") in cost and (law, "tuned") in cost:
            d, t = cost[(law, "default")][0], cost[(law, "tuned")][0]
            share = ("" if d <= 0 else " (none left)" if t <= 0 else
                     f" ({abs(1 - t / d) * 100:.0f} % {'less' if t < d else 'more'})")
            parts.append(f"`{law}` {d:+.2f} km at default gains, {t:+.2f} km at each loop's tuned gains{share}")
    if parts:
        b.append(Block("p", "Realism costs, in mean |downrange error|: " + "; ".join(parts) + ". The part of the cost "
                            "that tuning for the loop removes was a cost of the gains, not of the loop."))
    return b


def lateral_blocks(summary: pd.DataFrame, laws: list[str], setup: Setup) -> list[Block]:
    """Crossrange at V_f and bank reversals per law."""
    if "abs_crossrange_km" not in set(summary["quantity"]):
        return []
    b = [Block("h2", "Lateral channel: crossrange and reversals")]
    la = setup.lateral
    b.append(Block("p", "Crossrange at V_f from the great circle through the entry point and the target (positive to "
                        "its right), over runs with status `ok`. " +
                        (f"Bank reversals are on: the lateral logic of Apollo / MSL reverses when the target's "
                         f"lateral angle leaves a corridor (L/D)/{la.deadband_gain:g} (v/v_sat)^2 + "
                         f"{la.deadband_min_km:g} km / r0, |bank| kept in [{la.min_bank_deg:g}, "
                         f"{180 - la.min_bank_deg:g}] deg." if la.reversals else
                         "Bank reversals are off (the paper's fixed positive bank sign): the crossrange is not "
                         "controlled.")))
    rows = [["Law", "crossrange mean (km)", "std (km)", "abs crossrange median (km)", "p99 (km)", "max (km)",
             "reversals median", "reversals max"]]
    for law in laws:
        xr, axr, rev = (summary_row(summary, law, q) for q in ("crossrange_km", "abs_crossrange_km", "reversals"))
        rows.append([law_heading(law), fmt(xr["mean"], 3), fmt(xr["std"], 3), fmt(axr["median"], 3), fmt(axr["p99"], 3),
                     fmt(axr["max"], 3), f"{rev['median']:.0f}", f"{rev['max']:.0f}"])
    b.append(Block("table", rows=rows))
    return b


def sensitivity_blocks(config, runs: pd.DataFrame, laws: list[str]) -> list[Block]:
    """Which dispersion drives which miss (entryguide.analysis.sensitivity): the ranking per law and error."""
    b = [Block("h2", "Which factor drives the miss")]
    saltelli = config.montecarlo.sampling == "saltelli"
    b.append(Block("p", ("First-order and total Sobol indices with 95 % confidence half-widths (SALib, Saltelli "
                         "design of this campaign), over every draw dimension." if saltelli else
                         "Standardised regression coefficients (SRC; their squares sum to the linear model's R^2 for "
                         "independent inputs) and bias-corrected correlation ratios (the share of the variance the "
                         "input explains alone, nonlinearly), over all runs. A random process (atmosphere shape, "
                         "noise) has no scalar input here: its share is in 1 - R^2. For Sobol indices fly "
                         "`sampling = \"saltelli\"` and run `entryguide sensitivity DIR`.")
                        + " The three largest inputs per error; `entryguide sensitivity DIR` prints all."))
    rows = [["Law", "error", "method", "largest inputs"]]
    seed = config.montecarlo.seed % (2**32)
    for law in laws:
        table = sobol_indices(config, runs, law, seed) if saltelli else regression_indices(config, runs, law)
        for output, sub in table.groupby("output", sort=False):
            if saltelli:
                sub = sub.sort_values("total", ascending=False).head(3)
                text = "; ".join(f"{r.input} S1 {fmt(r.first_order, 2)}, ST {fmt(r.total, 2)} +- {fmt(r.total_ci95, 2)}"
                                 for r in sub.itertuples())
                method = "Sobol"
            else:
                r2 = sub["linear_r2"].iloc[0]
                sub = sub.sort_values("correlation_ratio", ascending=False).head(3)
                text = "; ".join(f"{r.input} eta^2 {fmt(r.correlation_ratio, 2)}, SRC {fmt(r.src, 2)}"
                                 for r in sub.itertuples())
                method = f"SRC (linear R^2 {fmt(r2, 2)}), eta^2"
            rows.append([law_heading(law), output, method, text])
    b.append(Block("table", rows=rows))
    return b


def loads_blocks(summary: pd.DataFrame, laws: list[str], setup: Setup) -> list[Block]:
    """Loads and heating per law: peak deceleration, dynamic pressure, heat rate and heat load, with their tails."""
    if "peak_decel_g" not in set(summary["quantity"]):
        return []
    b = [Block("h2", "Loads and heating")]
    b.append(Block("p", "Over the flight of every run with status `ok` (values at the RK4 step ends): the peak sensed "
                        "deceleration sqrt(D^2 + L^2) in Earth g (9.80665 m/s^2), the peak dynamic pressure, the peak "
                        "stagnation-point convective heat rate of Sutton & Graves (1971), q = k sqrt(rho / r_n) V^3 "
                        f"with k = {setup.planet.heating_constant:g} kg^0.5/m and nose radius "
                        f"{setup.vehicle.nose_radius_m:g} m, and its integral, the heat load. The 99.865th percentile "
                        "is the 3-sigma high a review reads; where these runs do not pin it, the runs it needs."))
    rows = [["Law", "quantity", "median", "99th percentile", "99.865th percentile [95 % CI]", "maximum"]]
    for law in laws:
        for q, label in LOAD_QUANTITIES.items():
            r = summary_row(summary, law, q)
            rows.append([law_heading(law), label, fmt(r["median"], 3), fmt(r["p99"], 3),
                         tail_text(r, "p99865", 3),
                         fmt(r["max"], 3)])
    b.append(Block("table", rows=rows))
    if "t_peak_heat_rate_s" in set(summary["quantity"]):
        b.append(Block("p", "When and where they peak (1st percentile, median, 99th percentile over the runs `ok`):"))
        rows = [["Law", "quantity", "1st percentile", "median", "99th percentile"]]
        for law in laws:
            for q, label in LOAD_TIMES.items():
                r = summary_row(summary, law, q)
                rows.append([law_heading(law), label, fmt(r["p01"], 1), fmt(r["median"], 1), fmt(r["p99"], 1)])
        b.append(Block("table", rows=rows))
    return b


def trigger_text(setup: Setup) -> str:
    """What ends a run: the parachute trigger of ``[targets.deploy]``, in words."""
    box = setup.targets.deploy
    if box.trigger == "velocity":
        return f"the parachute deploys at V_f = {setup.targets.speed_final_ms:g} m/s (the velocity trigger, the paper's end)"
    low, high = box.window_range()
    unit = {"speed": " m/s", "mach": "", "dynamic_pressure": " Pa"}[box.window]
    what = {"speed": "speed", "mach": "Mach", "dynamic_pressure": "dynamic pressure"}[box.window]
    knows = "navigated" if setup.navigation.enabled else "true"
    return (f"the parachute deploys when the {knows} along-track range to the target reaches "
            f"{box.range_to_go_km:g} km with the {what} at most {high:g}{unit}, or when the {what} falls to "
            f"{low:g}{unit} first (the range trigger, Mars 2020's)")


def deploy_blocks(summary: pd.DataFrame, runs: pd.DataFrame, laws: list[str], setup: Setup, figs: list) -> list[Block]:
    """The parachute deploy: the trigger, the share of each law's runs deploying inside the box, Mach and dynamic
    pressure there, the 99 % deploy ellipse, and with navigation on, what the vehicle believed."""
    if "mach_final" not in set(summary["quantity"]):
        return []
    box = setup.targets.deploy
    pl = setup.planet
    b = [Block("h2", "Parachute deploy")]
    b.append(Block("p", f"Every run ends where {trigger_text(setup)}. The state there against the deploy box "
                        f"`[targets.deploy]`: Mach {box.mach_min:g} to {box.mach_max:g}, dynamic pressure "
                        f"{box.dynamic_pressure_min_pa:g} to {box.dynamic_pressure_max_pa:g} Pa, altitude at least "
                        f"{box.altitude_min_km:g} km. Mach is V over the speed of sound sqrt(gamma R T) of the flown "
                        "atmosphere's own temperature (the one its density implies in hydrostatic balance: "
                        "isothermal g0 hs / R for the exponential of Eq. 7; gamma "
                        f"{pl.specific_heat_ratio:g}, R {pl.gas_constant_jkgk:g} J/(kg K); entryguide.flight.deploy), "
                        "the dynamic pressure the plant's own. The share counts every run of the law: one that does "
                        "not end `ok` is outside."))
    rows = [["Law", "inside the box", "Mach: 1st percentile", "median", "99th percentile",
             "dynamic pressure (Pa): 1st percentile", "median", "99th percentile", "altitude (km): 1st percentile",
             "median"]]
    quantities = set(summary["quantity"])
    for law in laws:
        m, q = summary_row(summary, law, "mach_final"), summary_row(summary, law, "dynamic_pressure_final_pa")
        h = summary_row(summary, law, "h_final_km") if "h_final_km" in quantities else None
        rows.append([law_heading(law), f"{m['in_deploy_box_share'] * 100:.1f} %", fmt(m["p01"], 3), fmt(m["median"], 3),
                     fmt(m["p99"], 3), fmt(q["p01"], 1), fmt(q["median"], 1), fmt(q["p99"], 1),
                     fmt(h["p01"], 2) if h is not None else "-", fmt(h["median"], 2) if h is not None else "-"])
    b.append(Block("table", rows=rows))
    b.extend(ellipse_blocks(summary, laws))
    b.extend(navigation_blocks(summary, laws, setup))
    for name, caption in figs:
        if name in ("fig11_deploy_box.png", "fig13_deploy_ellipses.png"):
            b.append(Block("figure", caption, path=name))
    return b


def ellipse_blocks(summary: pd.DataFrame, laws: list[str]) -> list[Block]:
    """Per law: the 99 % deploy ellipse of the true deploy points in the target's frame, and the along-track miss."""
    if "along_track_miss_km" not in set(summary["quantity"]):
        return []
    b = [Block("p", "Where the parachute deploys, true position in the target's frame (along the entry-to-target "
                    "great circle, positive past the target; crossrange positive to its right; "
                    "entryguide.flight.target): the 99 % deploy ellipse of the runs `ok`, from their sample covariance "
                    "and the chi-square quantile with two degrees of freedom (9.21), and the share of the runs inside "
                    "it (99 % for a Gaussian scatter).")]
    rows = [["Law", "centre along / cross (km)", "semi-axes (km)", "major axis from along-track (deg)", "area (km^2)",
             "runs inside", "along-track miss p99 of abs (km)", "miss distance p99 (km)"]]
    for law in laws:
        r = summary_row(summary, law, "along_track_miss_km")
        a = summary_row(summary, law, "abs_along_track_miss_km")
        d = summary_row(summary, law, "miss_distance_km")
        rows.append([law_heading(law), f"{fmt(r['ellipse_center_along_km'], 3)} / {fmt(r['ellipse_center_cross_km'], 3)}",
                     f"{fmt(r['ellipse_semi_major_km'], 3)} x {fmt(r['ellipse_semi_minor_km'], 3)}",
                     fmt(r["ellipse_orientation_deg"], 1), fmt(r["ellipse_area_km2"], 3),
                     f"{r['ellipse_share_inside'] * 100:.1f} %", fmt(a["p99"], 3), fmt(d["p99"], 3)])
    b.append(Block("table", rows=rows))
    return b


def navigation_blocks(summary: pd.DataFrame, laws: list[str], setup: Setup) -> list[Block]:
    """With navigation on: what the vehicle believed at deploy against where it was."""
    if "nav_position_error_km" not in set(summary["quantity"]):
        return []
    nav = setup.navigation
    b = [Block("p", f"Navigation is on: the laws, the lateral logic and the trigger read a state dead-reckoned from "
                    f"an entry state known to {nav.position_error_km:g} km and {nav.velocity_error_ms:g} m/s (3-sigma "
                    "per component) with the accelerometers of `[sensors]`; the scores above are on the true state. "
                    "The navigated minus the true state at deploy:")]
    rows = [["Law", "position error (km): median", "p99", "along-track (km): p01", "p99", "crossrange (km): p01", "p99",
             "speed (m/s): p01", "p99"]]
    for law in laws:
        p = summary_row(summary, law, "nav_position_error_km")
        a = summary_row(summary, law, "nav_along_track_error_km")
        c = summary_row(summary, law, "nav_crossrange_error_km")
        v = summary_row(summary, law, "nav_speed_error_ms")
        rows.append([law_heading(law), fmt(p["median"], 3), fmt(p["p99"], 3), fmt(a["p01"], 3), fmt(a["p99"], 3),
                     fmt(c["p01"], 3), fmt(c["p99"], 3), fmt(v["p01"], 2), fmt(v["p99"], 2)])
    b.append(Block("table", rows=rows))
    return b
