"""Equal tuning of the paper's law and HGOGL: both searched the same way by the framework (:mod:`entryguide.comparison.tuning`,
flown by :func:`entryguide.comparison.extras.fly_extras` for every campaign with two tunable laws) on other draws, then
compared on the campaign's draws: does the paper's ordering survive?  The study flies nothing of its own here: it
reads the framework's stored search and tuned rows (``variants/tuning.*``)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from entryguide.analysis.stats import ABS_QUANTITIES, QUANTITIES, STATISTICS, describe, paired_differences
from entryguide.comparison.tuning import TuningResult, load_tuning
from entryguide.comparison.tuning import procedure_text as engine_procedure_text
from entryguide.comparison.variants import same_runs
from entryguide.report.render import Block, fmt

TUNED_LAWS = ("nussbaum", "hgogl")


def comparison(default_rows: pd.DataFrame, tuned_rows: pd.DataFrame) -> dict:
    """Table 3 statistics of both laws at default and tuned gains, and their paired differences.

    Each frame holds rows of the same draws with ``law``, ``run``, ``status`` and the errors.
    """
    out = {}
    for setting, rows in (("default", default_rows), ("tuned", tuned_rows)):
        rows = rows[rows["law"].isin(TUNED_LAWS)]
        laws = {}
        for law in TUNED_LAWS:
            sub = rows[rows["law"] == law]
            ok = sub[sub["status"] == "ok"]
            laws[law] = {"runs": len(sub), "ok": len(ok),
                         **{q: describe(ok[q].to_numpy()) for q in QUANTITIES},
                         **{a: describe(np.abs(ok[a[len("abs_"):]].to_numpy())) for a in ABS_QUANTITIES}}
        pairs = {}
        for a, b in (("nussbaum", "hgogl"), ("hgogl", "nussbaum")):
            for d in paired_differences(rows, [a, b]):
                pairs[(a, d["quantity"], d["absolute"])] = d
        out[setting] = {"laws": laws, "pairs": pairs}
    return out


def ordering(cmp: dict, setting: str) -> str:
    """"holds", "is reversed" or "is not resolved": the paper's law against HGOGL in downrange at ``setting``.

    Holds: smaller downrange std and a paired mean |downrange error| difference whose 95 % interval is below
    0; reversed: the opposite; otherwise not resolved.
    """
    s = cmp[setting]
    dn = s["laws"]["nussbaum"]["downrange_error_km"]["std"]
    dh = s["laws"]["hgogl"]["downrange_error_km"]["std"]
    p = s["pairs"][("nussbaum", "downrange_error_km", True)]
    if dn < dh and p["ci_high"] < 0:
        return "holds"
    if dn > dh and p["ci_low"] > 0:
        return "is reversed"
    return "is not resolved"


def verdict(cmp: dict) -> str:
    """One sentence, from the numbers: does the paper's ordering in downrange survive equal tuning?"""
    t, d = cmp["tuned"], cmp["default"]
    std = {s: (cmp[s]["laws"]["nussbaum"]["downrange_error_km"]["std"],
               cmp[s]["laws"]["hgogl"]["downrange_error_km"]["std"]) for s in ("default", "tuned")}
    p = t["pairs"][("nussbaum", "downrange_error_km", True)]
    p0 = d["pairs"][("nussbaum", "downrange_error_km", True)]
    return (f"With both laws tuned the same way, the paper's ordering (its law beats HGOGL in downrange) "
            f"{ordering(cmp, 'tuned')} (at the default gains it {ordering(cmp, 'default')}): downrange std "
            f"{std['tuned'][0]:.2f} km against HGOGL's {std['tuned'][1]:.2f} km (default gains "
            f"{std['default'][0]:.2f} against {std['default'][1]:.2f} km), the paper's law has the smaller "
            f"|downrange error| in {p['a_better'] * 100:.1f} % of the paired runs (default gains "
            f"{p0['a_better'] * 100:.1f} %) and a mean |downrange error| difference of {p['mean']:+.2f} km, "
            f"95 % CI [{p['ci_low']:+.2f}, {p['ci_high']:+.2f}] km.")


def side_by_side_rows(cmp: dict) -> list[list[str]]:
    """Table 3 at default and at tuned gains, one column per (law, setting)."""
    cols = [(law, s) for s in ("default", "tuned") for law in TUNED_LAWS]
    rows = [["Statistic (runs with status `ok`, km)"] + [f"{law}, {s} gains" for law, s in cols]]
    labels = {**QUANTITIES, **ABS_QUANTITIES}
    for q in ("downrange_error_km", "abs_downrange_error_km", "altitude_error_km", "abs_altitude_error_km"):
        for key in ("min", "max", "mean", "std"):
            rows.append([f"{labels[q]}: {STATISTICS[key]}"] + [fmt(cmp[s]["laws"][law][q][key]) for law, s in cols])
    rows.append(["runs ok"] + [f"{cmp[s]['laws'][law]['ok']}/{cmp[s]['laws'][law]['runs']}" for law, s in cols])
    for q in QUANTITIES:
        rows.append([f"smaller {labels['abs_' + q].lower().replace(' (km)', '')} than the other law (share of "
                     "paired runs)"] + [fmt(cmp[s]["pairs"][(law, q, True)]["a_better"], 3) for law, s in cols])
    return rows


ORDERING_TEXT = ("The ordering *holds* when the paper's law has the smaller downrange std and the paired mean "
                 "|downrange error| difference has its 95 % interval below 0, is *reversed* in the opposite case, "
                 "otherwise it is *not resolved*.")


def procedure_text(result: TuningResult) -> str:
    """The engine's account of the search, and how this study judges the ordering (scripts/tune_gains.py)."""
    return engine_procedure_text(result) + " " + ORDERING_TEXT


def tuned_claim(folder: Path, plan, runs: pd.DataFrame) -> tuple[str, str, str] | None:
    """The claims-table row (claim, verdict, measured) for the comparison at equal tuning, or None if not flown."""
    stored = load_tuning(folder) if set(TUNED_LAWS) <= set(plan.laws) else None
    if stored is None:
        return None
    flown = stored[1]
    tuned = flown[flown["variant"].str.startswith("tuned_") & flown["law"].isin(TUNED_LAWS)]
    if set(tuned["law"]) != set(TUNED_LAWS):
        return None
    cmp = comparison(same_runs(runs[runs["law"].isin(TUNED_LAWS)], tuned), tuned)  # the same draws
    p = cmp["tuned"]["pairs"][("nussbaum", "downrange_error_km", True)]
    std = [cmp["tuned"]["laws"][law]["downrange_error_km"]["std"] for law in TUNED_LAWS]
    verdicts = {"holds": "confirmed", "is reversed": "refuted", "is not resolved": "not resolved"}
    return ("The proposed law beats HGOGL in downrange because of the law, not of its gains (Sec. 5)",
            verdicts[ordering(cmp, "tuned")] + " at equal tuning",
            f"both laws tuned on other draws: downrange std {std[0]:.2f} km against {std[1]:.2f} km; smaller "
            f"|downrange error| in {p['a_better'] * 100:.1f} % of the paired runs")


def tuning_blocks(folder: Path, plan, runs: pd.DataFrame) -> list:
    """The report's section "Equal tuning: the comparison at other gains": Table 3 at default and at the gains the
    framework's equal tuning chose (its section *Equal tuning* shows the search), side by side, and one computed
    sentence on the paper's ordering.  Flies nothing."""
    if not set(TUNED_LAWS) <= set(plan.laws):
        return []
    b = [Block("h2", "Equal tuning: the comparison at other gains")]
    stored = load_tuning(folder)
    if stored is None or not set(TUNED_LAWS) <= set(stored[0].laws):
        b.append(Block("p", f"Not flown for this folder; `entryguide report {folder} --fly-nominal` flies it."))
        return b
    result, flown, _, nominal, fingerprint = stored
    n_flown = flown["run"].nunique()
    on = f"the first {n_flown} of this campaign's {plan.runs} draws" if n_flown < plan.runs else "this campaign's draws"
    b.append(Block("p", f"Both laws at the gains the equal tuning chose (section *Equal tuning: every tunable law "
                        f"searched the same way*: {result.runs} tuning draws of seed {result.seed}, not the evaluation "
                        f"draws of seed {result.evaluation_seed}), flown on {on}; the default columns are the "
                        f"campaign's own runs of the same draws. {ORDERING_TEXT}"))
    tuned = flown[flown["variant"].str.startswith("tuned_") & flown["law"].isin(TUNED_LAWS)]
    if set(tuned["law"]) != set(TUNED_LAWS):
        b.append(Block("p", "A law has no feasible candidate: the ordering at equal tuning is not judged."))
        return b
    cmp = comparison(same_runs(runs[runs["law"].isin(TUNED_LAWS)], tuned), tuned)  # the same draws
    b.append(Block("p", "Table 3 on this campaign's draws, at the default and at the tuned gains:"))
    b.append(Block("table", rows=side_by_side_rows(cmp)))
    b.append(Block("p", verdict(cmp)))
    return b
