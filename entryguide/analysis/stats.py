"""Summary statistics of a campaign, in the paper's Table 3 layout plus percentiles and status counts."""
from __future__ import annotations

import functools
import math

import numpy as np
import pandas as pd

from entryguide.core.layout import STATUS_NAMES
from entryguide.flight.deploy import ELLIPSE_KEYS, deploy_ellipse
from entryguide.plugin import registry

ELLIPSE_LEVEL = 0.99  #: the deploy ellipse's probability (MSL's and Mars 2020's landing ellipses are 99 %)

QUANTITIES = {"downrange_error_km": "Downrange error (km)", "altitude_error_km": "Altitude error (km)"}
#: statistics of |error|, beside the signed ones (the paper's Table 3 minima look like |error|)
ABS_QUANTITIES = {"abs_downrange_error_km": "Absolute downrange error (km)",
                  "abs_altitude_error_km": "Absolute altitude error (km)"}
#: against the per-draw bounds (entryguide.flight.bounds); present when runs.parquet carries them
BOUND_QUANTITIES = {
    "downrange_excess_km": "Downrange miss beyond the bound (km)",
    "altitude_residual_km": "Altitude error minus the floor (km)",
    "downrange_bound_km": "Downrange bound (km)",
    "downrange_beyond_loop_reach_km": "Downrange miss beyond the loop's reach (km)",
    "downrange_loop_reach_km": "Downrange reach of the loop at the lift extremes (km)",
    "altitude_floor_km": "Altitude floor (km)",
}
#: the lateral channel (crossrange at V_f from the entry-to-target great circle; bank reversals)
LATERAL_QUANTITIES = {"crossrange_km": "Crossrange (km)", "abs_crossrange_km": "Absolute crossrange (km)",
                      "reversals": "Bank reversals"}
#: where the runs ended relative to the target (entryguide.flight.target): past it along the track, and the distance
TARGET_QUANTITIES = {"along_track_miss_km": "Along-track miss (km)",
                     "abs_along_track_miss_km": "Absolute along-track miss (km)",
                     "miss_distance_km": "Miss distance (km)"}
#: with [navigation] on: the navigated minus the true state at the end (entryguide.flight.simulate.navigation_errors)
NAVIGATION_QUANTITIES = {"nav_position_error_km": "Navigation position error (km)",
                         "nav_along_track_error_km": "Navigation along-track error (km)",
                         "nav_crossrange_error_km": "Navigation crossrange error (km)",
                         "nav_altitude_error_km": "Navigation altitude error (km)",
                         "nav_speed_error_ms": "Navigation speed error (m/s)"}
#: loads and heating over the flight (entryguide.flight.simulate.terminal_table): what structures and thermal protection see
LOAD_QUANTITIES = {"peak_decel_g": "Peak deceleration (Earth g)", "peak_dynamic_pressure_kpa": "Peak dynamic pressure (kPa)",
                   "peak_heat_rate_wcm2": "Peak heat rate (W/cm^2)", "heat_load_jcm2": "Heat load (J/cm^2)"}
#: when and where the loads peak
LOAD_TIMES = {"t_peak_decel_s": "Time of peak deceleration (s)",
              "t_peak_dynamic_pressure_s": "Time of peak dynamic pressure (s)",
              "h_peak_dynamic_pressure_km": "Altitude of peak dynamic pressure (km)",
              "t_peak_heat_rate_s": "Time of peak heat rate (s)", "h_peak_heat_rate_km": "Altitude of peak heat rate (km)"}
#: the state at deploy against the parachute deploy box (entryguide.flight.deploy)
DEPLOY_QUANTITIES = {"mach_final": "Mach at deploy", "dynamic_pressure_final_pa": "Dynamic pressure at deploy (Pa)",
                     "h_final_km": "Altitude at deploy (km)", "v_final_kms": "Speed at deploy (km/s)",
                     "t_final_s": "Time of deploy (s)"}
STATISTICS = {
    "min": "Minimum",
    "max": "Maximum",
    "mean": "Average",
    "std": "Standard deviation",
    "median": "Median",
    "p01": "1st percentile",
    "p90": "90th percentile",
    "p99": "99th percentile",
}
CAMPAIGN_STATUSES = STATUS_NAMES[:5]  # buffer_full cannot occur without recording
#: the tail percentiles an EDL review reads, with their confidence intervals: the 1st and 99th, and the
#: 0.135th and 99.865th (a normal's 3-sigma points, "3-sigma low/high" in MSL-style reviews), in %
TAIL_PERCENTILES = {"p01": 1.0, "p99": 99.0, "p00135": 0.135, "p99865": 99.865}
TAIL_LABELS = {"p01": "1st percentile", "p99": "99th percentile", "p00135": "0.135th percentile (3-sigma low)",
               "p99865": "99.865th percentile (3-sigma high)"}
CI_LEVEL = 0.95  #: confidence level of the percentile intervals
#: the tails given only where the runs pin them (both interval ends inside the sample): a 3-sigma point of fewer
#: runs is an interpolation between the last two values.  The 1st and 99th percentiles are Table 3's sample
#: percentiles too, always given, their intervals saying when an end is open.
PINNED_ONLY = ("p00135", "p99865")


def describe(values: np.ndarray) -> dict[str, float]:
    """min, max, mean, std (ddof=1), median, 1st, 90th and 99th percentile of ``values``."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {k: float("nan") for k in STATISTICS}
    return {
        "min": float(v.min()),
        "max": float(v.max()),
        "mean": float(v.mean()),
        "std": float(v.std(ddof=1)) if v.size > 1 else float("nan"),
        "median": float(np.median(v)),
        "p01": float(np.percentile(v, 1)),
        "p90": float(np.percentile(v, 90)),
        "p99": float(np.percentile(v, 99)),
    }


def percentile_interval(values: np.ndarray, percent: float, level: float = CI_LEVEL,
                        presorted: bool = False) -> tuple[float, float]:
    """Distribution-free confidence interval of the ``percent``-th percentile from order statistics.

    With n values and B ~ Binomial(n, p) the number at or below the true p-quantile q,
    P(x_(r) <= q <= x_(s)) >= ``level`` for r the smallest k with P(B <= k) >= alpha/2 and s one more
    than the smallest k with P(B <= k) >= 1 - alpha/2 (1-based order statistics, alpha = 1 - level;
    e.g. Conover, Practical Nonparametric Statistics, 3rd ed., Sec. 3.2).  An end that needs an order
    statistic beyond the sample is -inf / +inf: the runs do not pin the percentile on that side (1000
    runs leave the 99.865th percentile's upper end open: 1.35 values are expected above it).
    ``presorted``: ``values`` is sorted already.
    """
    v = np.asarray(values, dtype=float) if presorted else np.sort(np.asarray(values, dtype=float))
    n = v.size
    if n == 0:
        return float("nan"), float("nan")
    r, s = _order_ranks(n, percent / 100.0, level)
    return (float(v[r - 1]) if r >= 1 else -math.inf), (float(v[s - 1]) if s <= n else math.inf)


@functools.lru_cache(maxsize=256)
def _order_ranks(n: int, p: float, level: float) -> tuple[int, int]:
    """(r, s) of :func:`percentile_interval` for n values: they depend on n, p and the level alone (one
    campaign's quantities share them)."""
    alpha = 1.0 - level
    first, cdf = binomial_cdf(n, p)
    r = first + int(np.searchsorted(cdf, alpha / 2.0, side="left"))  # the smallest k with P(B <= k) >= alpha/2
    s = first + int(np.searchsorted(cdf, 1.0 - alpha / 2.0, side="left")) + 1
    return min(r, n), min(s, n + 1)


def binomial_cdf(n: int, p: float) -> tuple[int, np.ndarray]:
    """(k0, [P(B <= k) for k = k0, k0 + 1, ...]) for B ~ Binomial(n, p), over the k that carry its mass.

    The terms are summed in log space from lgamma over a window about n p, widened until the terms at
    both its ends are below 1e-300 (the pmf falls off geometrically beyond them, so what is left out
    is below 1e-290), so the cost grows with sqrt(n).  Replaces scipy.stats.binom, whose import alone
    takes about a second of every campaign's start.
    """
    if p <= 0.0 or p >= 1.0:
        first = 0 if p <= 0.0 else n
        return first, np.ones(1)
    lgamma = np.frompyfunc(math.lgamma, 1, 1)

    def log_pmf(k):
        return (math.lgamma(n + 1.0) - lgamma(k + 1.0).astype(float) - lgamma(n - k + 1.0).astype(float)
                + k * math.log(p) + (n - k) * math.log1p(-p))

    half = 40.0 * math.sqrt(n * p * (1.0 - p)) + 50.0
    while True:
        first, last = max(0, int(n * p - half)), min(n, int(n * p + half))
        ends = log_pmf(np.array([first, last], dtype=float))
        if (first == 0 or ends[0] < -691.0) and (last == n or ends[1] < -691.0):  # exp(-691) = 1e-300
            break
        half *= 2.0
    return first, np.cumsum(np.exp(log_pmf(np.arange(first, last + 1, dtype=float))))


@functools.lru_cache(maxsize=64)
def runs_for_closed_interval(percent: float, level: float = CI_LEVEL) -> int:
    """The fewest values whose :func:`percentile_interval` of the ``percent``-th percentile is closed at both ends
    (99.865th at 95 %: 2731; 99th: 368).  Fewer values leave an end beyond the sample: the percentile is not pinned."""
    def closed(n: int) -> bool:
        r, s = _order_ranks(n, percent / 100.0, level)
        return r >= 1 and s <= n

    high = 2
    while not closed(high):  # closedness grows with n: bracket, then bisect
        high *= 2
    low = high // 2
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (low, mid) if closed(mid) else (mid, high)
    return high


def tails(values: np.ndarray) -> dict[str, float]:
    """The tail percentiles of :data:`TAIL_PERCENTILES` with their :data:`CI_LEVEL` intervals.

    A 3-sigma point (:data:`PINNED_ONLY`) whose interval is open on a side (too few values:
    :func:`runs_for_closed_interval`) has no point value (nan): interpolating between the last two values would
    present as the tail what the runs do not show.
    """
    v = np.sort(np.asarray(values, dtype=float))
    out = {}
    for key, percent in TAIL_PERCENTILES.items():
        low, high = percentile_interval(v, percent, presorted=True)
        pinned = v.size > 0 and (key not in PINNED_ONLY or (math.isfinite(low) and math.isfinite(high)))
        out[key] = float(np.percentile(v, percent)) if pinned else float("nan")
        out[f"{key}_ci_low"], out[f"{key}_ci_high"] = low, high
    return out


def tail_text(row, key: str, digits: int = 4) -> str:
    """A tail percentile of a summary row with its interval, or, for a 3-sigma point (:data:`PINNED_ONLY`),
    "needs at least N runs" where the runs do not pin it."""
    low, high = row[f"{key}_ci_low"], row[f"{key}_ci_high"]
    if math.isnan(low):
        return "nan"  # no values at all
    if key in PINNED_ONLY and (math.isinf(low) or math.isinf(high)):  # (an older summary kept the point value)
        return f"needs at least {runs_for_closed_interval(TAIL_PERCENTILES[key])} runs"
    return f"{fmt(row[key], digits)} {interval_text(low, high, digits)}"


def tails_note(n_runs: int) -> str:
    """What the tails of ``n_runs`` runs pin: the sentence beside every tail table."""
    need = runs_for_closed_interval(TAIL_PERCENTILES["p99865"])
    pinned = "pin" if n_runs >= need else "do not pin"
    return (f"Order-statistic intervals at {CI_LEVEL * 100:.0f} % (distribution-free). The 0.135th and 99.865th "
            f"percentiles are a normal's 3-sigma points; their intervals close from {need} runs on, so these "
            f"{n_runs} runs {pinned} them, and where they do not, the runs they need are given instead. An end "
            f"*above the sample* (or below it) is one these runs do not pin.")


def quantity_values(runs: pd.DataFrame, quantity: str) -> np.ndarray:
    """The values of a summary quantity: a column, or |column| for the ``abs_`` quantities."""
    if quantity.startswith("abs_"):
        return np.abs(runs[quantity[len("abs_"):]].to_numpy(dtype=float))
    return runs[quantity].to_numpy(dtype=float)


def summary_quantities(columns) -> list[str]:
    """Signed errors, |errors|, the bound quantities and the lateral channel (when ``columns``, a runs
    table's columns, carry them)."""
    cols = set(columns)
    return (list(QUANTITIES) + list(ABS_QUANTITIES) + [q for q in BOUND_QUANTITIES if q in cols]
            + [q for q in LATERAL_QUANTITIES if q.replace("abs_", "") in cols]
            + [q for q in TARGET_QUANTITIES if q.replace("abs_", "") in cols]
            + [q for q in LOAD_QUANTITIES if q in cols] + [q for q in LOAD_TIMES if q in cols]
            + [q for q in DEPLOY_QUANTITIES if q in cols]
            + [q for q in NAVIGATION_QUANTITIES if q in cols])


def summary_columns(columns) -> list[str]:
    """The columns of a runs table (with ``columns``) that its summary reads."""
    needed = {q.replace("abs_", "") for q in summary_quantities(columns)} | {"downrange_bound_km", "in_deploy_box"}
    return ["law", "status"] + [c for c in columns if c in needed]


def summary_table(runs: pd.DataFrame, laws: list[str] | None = None) -> pd.DataFrame:
    """One row per (law, quantity): statistics over the runs with status ``ok``, and status counts.

    ``in_deploy_box_share`` is the share of the law's runs (all of them: a run that does not end ok is
    outside) that end inside the deploy box ``[targets.deploy]``, nan without the column.
    ``unreachable_share`` is the share of the law's runs whose draw cannot reach the target
    downrange with any bank history (nonzero ``downrange_bound_km``), nan without bounds.
    The ``ellipse_*`` columns (:data:`entryguide.flight.deploy.ELLIPSE_KEYS`) are the law's 99 % deploy ellipse of
    its ok runs' (along-track miss, crossrange), nan without those columns.
    """
    return summary_of_batches([runs], laws or list(dict.fromkeys(runs["law"])), list(runs.columns))


def summary_of_batches(batches, laws: list[str], columns: list[str]) -> pd.DataFrame:
    """:func:`summary_table` of the rows of ``batches`` (DataFrames of at least
    :func:`summary_columns` of ``columns``) read one at a time: only the ``ok`` values of the
    quantities are kept (8 bytes a run and quantity)."""
    quantities = summary_quantities(columns)
    with_bounds = "downrange_bound_km" in columns
    n = {law: 0 for law in laws}
    n_unreachable = {law: 0 for law in laws}
    with_box = "in_deploy_box" in columns
    n_in_box = {law: 0 for law in laws}
    counts = {law: dict.fromkeys(CAMPAIGN_STATUSES, 0) for law in laws}
    values: dict = {(law, q): [] for law in laws for q in quantities}
    for batch in batches:
        for law in laws:
            sub = batch[batch["law"] == law]
            n[law] += len(sub)
            for status in CAMPAIGN_STATUSES:
                counts[law][status] += int((sub["status"] == status).sum())
            if with_bounds:
                n_unreachable[law] += int((sub["downrange_bound_km"].to_numpy() != 0.0).sum())
            if with_box:
                n_in_box[law] += int(sub["in_deploy_box"].to_numpy(dtype=bool).sum())
            ok = sub[sub["status"] == "ok"]
            for q in quantities:
                values[(law, q)].append(quantity_values(ok, q))
    rows = []
    for law in laws:
        unreachable = n_unreachable[law] / n[law] if with_bounds and n[law] else float("nan")
        in_box = n_in_box[law] / n[law] if with_box and n[law] else float("nan")
        joined = {q: np.concatenate(values[(law, q)]) if values[(law, q)] else np.zeros(0) for q in quantities}
        ellipse = (deploy_ellipse(joined["along_track_miss_km"], joined["crossrange_km"], ELLIPSE_LEVEL)
                   if {"along_track_miss_km", "crossrange_km"} <= set(joined) else dict.fromkeys(ELLIPSE_KEYS, np.nan))
        for q in quantities:
            v = joined[q]
            rows.append({"law": law, "quantity": q, "n_runs": n[law], **describe(v), **tails(v),
                         **{f"n_{s}": counts[law][s] for s in CAMPAIGN_STATUSES}, "unreachable_share": unreachable,
                         "in_deploy_box_share": in_box, **ellipse})
    return pd.DataFrame(rows)


def fmt(x: float, digits: int = 4) -> str:
    """A number with ``digits`` decimals; "nan" for None or a non-finite value (every table's formatter)."""
    return "nan" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def table3_markdown(summary: pd.DataFrame, quantities: dict[str, str] = QUANTITIES) -> str:
    """Markdown in the layout of the paper's Table 3 (columns: quantity x law)."""
    laws = list(dict.fromkeys(summary["law"]))
    head = "| Statistic | " + " | ".join(f"{quantities[q]}, {law_heading(law)}" for q in quantities for law in laws) + " |"
    sep = "|---|" + "---:|" * (len(quantities) * len(laws))
    lines = [head, sep]
    rows = {(q, law): _row(summary, law, q) for q in quantities for law in laws}  # one look-up per column
    for key, label in STATISTICS.items():
        cells = [fmt(rows[(q, law)][key]) for q in quantities for law in laws]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def interval_text(low: float, high: float, digits: int = 4) -> str:
    """"[low, high]", an open end written as "below the sample" / "above the sample"."""
    lo = "below the sample" if low == -math.inf else fmt(low, digits)
    hi = "above the sample" if high == math.inf else fmt(high, digits)
    return f"[{lo}, {hi}]"


def tails_markdown(summary: pd.DataFrame, quantities=ABS_QUANTITIES) -> str:
    """Markdown: per law and quantity, the tail percentiles with their confidence intervals."""
    laws = list(dict.fromkeys(summary["law"]))
    head = "| Law | quantity | " + " | ".join(f"{TAIL_LABELS[k]} [{CI_LEVEL * 100:.0f} % CI]" for k in TAIL_PERCENTILES)
    lines = [head + " |", "|---|---|" + "---:|" * len(TAIL_PERCENTILES)]
    for law in laws:
        for q, label in quantities.items():
            row = _row(summary, law, q)
            cells = [tail_text(row, k) for k in TAIL_PERCENTILES]
            lines.append(f"| {law_heading(law)} | {label} | " + " | ".join(cells) + " |")
    n_ok = int(summary["n_ok"].min()) if len(summary) else 0
    return tails_note(n_ok) + "\n\n" + "\n".join(lines)


def deploy_markdown(summary: pd.DataFrame) -> str:
    """Markdown: per law, the share of runs inside the deploy box and the Mach and dynamic pressure at V_f."""
    laws = list(dict.fromkeys(summary["law"]))
    lines = ["| Law | inside the box | Mach: 1st percentile | median | 99th percentile | dynamic pressure (Pa): 1st "
             "percentile | median | 99th percentile |", "|---|" + "---:|" * 7]
    for law in laws:
        m, q = _row(summary, law, "mach_final"), _row(summary, law, "dynamic_pressure_final_pa")
        lines.append(f"| {law_heading(law)} | {m['in_deploy_box_share'] * 100:.1f} % | {fmt(m['p01'], 3)} | "
                     f"{fmt(m['median'], 3)} | {fmt(m['p99'], 3)} | {fmt(q['p01'], 1)} | {fmt(q['median'], 1)} | "
                     f"{fmt(q['p99'], 1)} |")
    return "\n".join(lines)


def ellipse_markdown(summary: pd.DataFrame) -> str:
    """Markdown: per law, the 99 % deploy ellipse of the end points (along-track, crossrange) of its ok runs."""
    laws = list(dict.fromkeys(summary["law"]))
    lines = [f"{ELLIPSE_LEVEL * 100:g} % ellipse of the end points (sample covariance, chi-square with 2 degrees of "
             "freedom):\n", "| Law | centre along (km) | centre cross (km) | semi-major (km) | semi-minor (km) | "
             "major axis from along-track (deg) | area (km^2) | runs inside |", "|---|" + "---:|" * 7]
    for law in laws:
        r = _row(summary, law, "along_track_miss_km")
        lines.append(f"| {law_heading(law)} | {fmt(r['ellipse_center_along_km'], 3)} | "
                     f"{fmt(r['ellipse_center_cross_km'], 3)} | {fmt(r['ellipse_semi_major_km'], 3)} | "
                     f"{fmt(r['ellipse_semi_minor_km'], 3)} | {fmt(r['ellipse_orientation_deg'], 1)} | "
                     f"{fmt(r['ellipse_area_km2'], 3)} | {r['ellipse_share_inside'] * 100:.1f} % |")
    return "\n".join(lines)


def status_markdown(summary: pd.DataFrame) -> str:
    """Markdown table of the run count per status and law."""
    laws = list(dict.fromkeys(summary["law"]))
    lines = ["| Law | runs | " + " | ".join(CAMPAIGN_STATUSES) + " |", "|---|" + "---:|" * (1 + len(CAMPAIGN_STATUSES))]
    for law in laws:
        row = summary[summary["law"] == law].iloc[0]
        lines.append(f"| {law_heading(law)} | {row['n_runs']} | " + " | ".join(str(row[f'n_{s}']) for s in CAMPAIGN_STATUSES)
                     + " |")
    return "\n".join(lines)


def _row(summary: pd.DataFrame, law: str, quantity: str):
    return summary[(summary["law"] == law) & (summary["quantity"] == quantity)].iloc[0]


def bounds_markdown(summary: pd.DataFrame) -> str:
    """Markdown: per law, the downrange miss beyond the bound, the altitude residual and the unreachable share."""
    laws = list(dict.fromkeys(summary["law"]))
    lines = ["| Law | downrange miss beyond the bound (km): median | p90 | p99 | altitude error minus floor (km): "
             "mean | std | unreachable draws |", "|---|" + "---:|" * 6]
    for law in laws:
        ex, res = _row(summary, law, "downrange_excess_km"), _row(summary, law, "altitude_residual_km")
        lines.append(f"| {law_heading(law)} | {fmt(ex['median'])} | {fmt(ex['p90'])} | {fmt(ex['p99'])} | {fmt(res['mean'])} | "
                     f"{fmt(res['std'])} | {ex['unreachable_share'] * 100:.1f} % |")
    return "\n".join(lines)


def summary_markdown(summary: pd.DataFrame, title: str = "Monte Carlo summary") -> str:
    """The whole summary.md: Table 3 layout over ``ok`` runs (signed and |error|), the bounds, status counts."""
    text = (
        f"# {title}\n\nStatistics over the runs whose parachute trigger fired (status `ok`); "
        "errors are final minus target (downrange 723.32 km, altitude 10 km by default).\n\n"
        + table3_markdown(summary)
        + "\n\n## Statistics of the absolute errors\n\n"
        + table3_markdown(summary, ABS_QUANTITIES)
    )
    text += "\n\n## Tails\n\n" + tails_markdown(summary)
    if "abs_crossrange_km" in set(summary["quantity"]):
        text += "\n\n## Lateral channel\n\n" + table3_markdown(summary, LATERAL_QUANTITIES)
    if "abs_along_track_miss_km" in set(summary["quantity"]):
        text += ("\n\n## Where the flight ended relative to the target\n\nAlong the entry-to-target great circle, "
                 "positive past the target (`along_track_miss_km`), and the great-circle distance to it "
                 "(`miss_distance_km`); the downrange error compares the flown track length instead "
                 "(entryguide.flight.target).\n\n" + table3_markdown(summary, TARGET_QUANTITIES)
                 + "\n\n" + ellipse_markdown(summary))
    if "nav_position_error_km" in set(summary["quantity"]):
        text += ("\n\n## Navigation at the end\n\nThe navigated minus the true state where the flight ended.\n\n"
                 + table3_markdown(summary, NAVIGATION_QUANTITIES))
    if "peak_decel_g" in set(summary["quantity"]):
        text += ("\n\n## Loads and heating\n\nPeak sensed deceleration, dynamic pressure and stagnation-point "
                 "convective heat rate (Sutton-Graves) over the flight, and the heat load.\n\n"
                 + table3_markdown(summary, LOAD_QUANTITIES) + "\n\n" + tails_markdown(summary, LOAD_QUANTITIES))
    if "mach_final" in set(summary["quantity"]):
        text += ("\n\n## Parachute deploy box\n\nThe state at deploy against `[targets.deploy]`, Mach in the flown "
                 "atmosphere's own temperature "
                 "(entryguide.flight.deploy); the share counts every run, a run that does not end ok being outside.\n\n"
                 + deploy_markdown(summary))
    if "downrange_excess_km" in set(summary["quantity"]):
        text += ("\n\n## What bounds the miss\n\nPer draw: the downrange error no bank history can remove "
                 "(`downrange_bound_km`) and the altitude error of an exact drag tracker (`altitude_floor_km`); "
                 "see `entryguide.flight.bounds`.\n\n" + bounds_markdown(summary))
    return text + "\n\n## Run status\n\n" + status_markdown(summary) + "\n"


def law_heading(law: str) -> str:
    """A law's name in tables: marked when the law is an idealisation (it reads what no vehicle measures)."""
    return f"{law} (idealisation)" if law in registry.REGISTRY and registry.get(law).idealised else law


def _per_law_text(summary: pd.DataFrame, laws: list[str]) -> list[str]:
    """One line per law (for many laws): signed and absolute downrange and altitude statistics."""
    lw = max(24, max(len(law_heading(law)) for law in laws) + 2)  # the widest law name sets the first column
    head = (f"{'law':{lw}}{'downrange: mean':>16}{'std':>9}{'|dr| p99':>10}{'altitude: mean':>16}{'std':>9}"
            f"{'|alt| p99':>10}")
    lines = [head]
    for law in laws:
        dr, adr = _row(summary, law, "downrange_error_km"), _row(summary, law, "abs_downrange_error_km")
        al, aal = _row(summary, law, "altitude_error_km"), _row(summary, law, "abs_altitude_error_km")
        lines.append(f"{law_heading(law):{lw}}{fmt(dr['mean']):>16}{fmt(dr['std']):>9}{fmt(adr['p99']):>10}"
                     f"{fmt(al['mean']):>16}{fmt(al['std']):>9}{fmt(aal['p99']):>10}")
    return lines


def terminal_text(summary: pd.DataFrame) -> str:
    """A compact fixed-width table for the terminal (statistics over runs with status ok)."""
    laws = list(dict.fromkeys(summary["law"]))
    if len(laws) > 3:
        lines = ["Statistics over runs with status ok, km"] + _per_law_text(summary, laws)
        return "\n".join(lines + _status_and_bound_lines(summary, laws))
    # a column per law under each quantity: wide enough for the law's name and, together, for the quantity's label
    widest = max(len(label) for label in QUANTITIES.values()) + 2
    w = max(11, max(len(law) for law in laws) + 2, -(-widest // len(laws)))
    span = w * len(laws)
    lines = [f"{'':20}" + "".join(f"{QUANTITIES[q]:>{span}}" for q in QUANTITIES),
             f"{'':20}" + "".join(f"{law:>{w}}" for _ in QUANTITIES for law in laws)]
    for key, label in STATISTICS.items():
        cells = ""
        for q in QUANTITIES:
            for law in laws:
                row = summary[(summary["law"] == law) & (summary["quantity"] == q)].iloc[0]
                cells += f"{fmt(row[key]):>{w}}"
        lines.append(f"{label:20}{cells}")
    return "\n".join(lines + _status_and_bound_lines(summary, laws))


def _status_and_bound_lines(summary: pd.DataFrame, laws: list[str]) -> list[str]:
    lines = []
    for law in laws:
        row = summary[summary["law"] == law].iloc[0]
        counts = ", ".join(f"{s} {row[f'n_{s}']}" for s in CAMPAIGN_STATUSES if row[f"n_{s}"])
        lines.append(f"{law}: {row['n_runs']} runs ({counts}); statistics over status ok")
    if "downrange_excess_km" in set(summary["quantity"]):
        for law in laws:
            ex, res = _row(summary, law, "downrange_excess_km"), _row(summary, law, "altitude_residual_km")
            lines.append(f"{law}: downrange miss beyond the bound median {fmt(ex['median'])}, p90 {fmt(ex['p90'])}, "
                         f"p99 {fmt(ex['p99'])} km; altitude error minus floor mean {fmt(res['mean'])}, "
                         f"std {fmt(res['std'])} km; {ex['unreachable_share'] * 100:.1f} % of draws cannot reach "
                         "the target downrange")
    if "abs_crossrange_km" in set(summary["quantity"]):
        for law in laws:
            xr, rev = _row(summary, law, "abs_crossrange_km"), _row(summary, law, "reversals")
            lines.append(f"{law}: |crossrange| at the end median {fmt(xr['median'])}, p99 {fmt(xr['p99'])} km; "
                         f"bank reversals median {rev['median']:.0f}, max {rev['max']:.0f}")
    if "miss_distance_km" in set(summary["quantity"]):
        for law in laws:
            miss, along = _row(summary, law, "miss_distance_km"), _row(summary, law, "along_track_miss_km")
            box = _row(summary, law, "mach_final") if "mach_final" in set(summary["quantity"]) else None
            lines.append(f"{law}: deploy point to the target p99 {fmt(miss['p99'])} km, 99 % ellipse "
                         f"{fmt(along['ellipse_semi_major_km'])} x {fmt(along['ellipse_semi_minor_km'])} km"
                         + (f"; inside the deploy box {box['in_deploy_box_share'] * 100:.1f} %" if box is not None
                            else ""))
    return lines


def _pairs(laws: list[str], against: str | None) -> list[tuple[str, str]]:
    if against is not None:
        return [(against, law) for law in laws if law != against]
    return [(a, b) for i, a in enumerate(laws) for b in laws[i + 1:]]


def paired_differences(runs: pd.DataFrame, laws: list[str], against: str | None = None) -> list[dict]:
    """Paired differences (same draws) between every pair of laws (or each law against ``against``),
    with 95 % t intervals.  Only runs where both laws reached V_f are paired.
    """
    # lazy: scipy.special (0.2 s) that montecarlo's summary does without; stdtrit, Student's t quantile, is
    # scipy.stats.t.ppf's own, without scipy.stats' import (0.5 s more)
    from scipy.special import stdtrit

    out = []
    for a, b in _pairs(laws, against):
        ra = runs[runs["law"] == a].set_index("run")
        rb = runs[runs["law"] == b].set_index("run")
        both = ra.index[(ra["status"] == "ok") & (rb.loc[ra.index, "status"] == "ok")]
        for q in QUANTITIES:
            for absolute in (False, True):
                xa = ra.loc[both, q].to_numpy()
                xb = rb.loc[both, q].to_numpy()
                if absolute:
                    xa, xb = np.abs(xa), np.abs(xb)
                d = xa - xb
                n = len(d)
                mean = float(d.mean()) if n else math.nan
                half = float(stdtrit(n - 1, 0.975) * d.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
                out.append({"a": a, "b": b, "quantity": q, "absolute": absolute, "n": n, "mean": mean,
                            "ci_low": mean - half, "ci_high": mean + half,
                            "a_better": float(np.mean(np.abs(xa) < np.abs(xb))) if n else math.nan})
    return out
