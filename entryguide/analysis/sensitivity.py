"""Which dispersion drives which miss: global sensitivity of a finished campaign.

* ``sampling = "saltelli"``: first-order and total Sobol indices with 95 % bootstrap
  confidence intervals (SALib, Saltelli 2010 / Jansen estimators) over every draw
  dimension, the atmosphere's shape and the sensor noise included (they are
  deterministic functions of their draws, so the decomposition holds); each also at half
  the base samples, flagged when its interval spans zero or it moved by more than its
  half-width from N/2 to N, and the ranking called "not resolved" when the two largest
  totals' intervals overlap (:func:`sobol_table`).
* any other plan: standardised regression coefficients (SRC, with the R^2 of the linear
  model: SRC^2 sums to R^2 for independent inputs) and correlation ratios (eta^2, the
  share of the variance explained by the input alone, from 20 quantile bins), labelled as
  such; random processes (atmosphere shape, noise) have no scalar input there and stay in
  the residual 1 - R^2.

Outputs: the downrange, altitude and crossrange errors at the end of each run, for
every law; runs that did not reach V_f keep their terminal values (their count is shown).
"""
from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd

from entryguide.analysis.stats import fmt
from entryguide.config.design import dimensions
from entryguide.config.model import DISPERSED, NAVIGATION_DRAWS
from entryguide.flight.dispersions import ATMOSPHERE_PROFILE, ATMOSPHERE_SEED, NOISE_SEED

OUTPUTS = {"downrange_error_km": "downrange", "altitude_error_km": "altitude", "crossrange_km": "crossrange"}
N_BINS = 20


def _input_columns(config) -> list[tuple[str, str | None]]:
    """(dimension name, runs.parquet column or None for a random process), in draw order."""
    columns = {d.name: d.column for d in (*DISPERSED, *NAVIGATION_DRAWS)}
    return [(name, columns.get(name)) for name in dimensions(config)]


def _sobol(problem, y: np.ndarray, seed: int) -> dict:
    from SALib.analyze import sobol  # lazy: SALib loads scipy.stats (0.5 s); only a Saltelli design needs it

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return sobol.analyze(problem, y, calc_second_order=False, conf_level=0.95, seed=seed)


def sobol_table(problem, y: np.ndarray, seed: int = 0) -> pd.DataFrame:
    """First-order and total Sobol indices of the outputs ``y`` of a Saltelli design (SALib's layout), with
    their 95 % bootstrap half-widths, their values at half the base samples, and what is not resolved.

    SALib's design (``SALib.sample.sobol``, no second order) is N blocks of D + 2 rows, one per point of
    a 2D-dimensional Sobol sequence (A, the D cross-samples, B); its first N/2 blocks are the design of
    the sequence's first N/2 points, so the indices at N/2 are those of the first half of the rows.
    Per index: ``*_spans_zero`` when its interval contains 0 (not distinguishable from no effect),
    ``*_moved`` when it changed by more than its half-width between N/2 and N (not converged).
    ``first_order_above_total`` (S_i > S_Ti) and ``first_order_sum_above_one`` (sum S_i > 1) flag what exact
    indices cannot show: the design has not converged.
    ``rank`` orders the inputs by total index; ``ranking_resolved`` is False (the ranking is "not
    resolved") when the intervals of the two largest totals overlap.
    """
    d = problem["num_vars"]
    y = np.asarray(y, float)
    n_base = len(y) // (d + 2)
    res = _sobol(problem, y, seed)
    half = n_base // 2
    if half >= 2:
        res_half = _sobol(problem, y[:half * (d + 2)], seed)
    else:
        res_half = {"S1": np.full(d, np.nan), "ST": np.full(d, np.nan)}
    table = pd.DataFrame({"input": problem["names"], "n_base": n_base,
                          "first_order": res["S1"], "first_order_ci95": res["S1_conf"],
                          "first_order_at_half_n": res_half["S1"],
                          "total": res["ST"], "total_ci95": res["ST_conf"], "total_at_half_n": res_half["ST"]})
    for key in ("first_order", "total"):
        value, width = table[key], table[f"{key}_ci95"]
        table[f"{key}_spans_zero"] = ~((value - width > 0.0) | (value + width < 0.0))
        # not converged: moved by more than the half-width (or the half-width itself is unknown)
        table[f"{key}_moved"] = ~(np.abs(value - table[f"{key}_at_half_n"]) <= width)
    # impossible for exact indices (S_i <= S_Ti, sum S_i <= 1): estimates that show either have not converged
    table["first_order_above_total"] = table["first_order"] > table["total"]
    table["first_order_sum_above_one"] = bool(table["first_order"].sum() > 1.0)
    order = np.argsort(-table["total"].to_numpy(), kind="stable")
    table["rank"] = np.empty(d, dtype=np.int64)
    table.loc[table.index[order], "rank"] = np.arange(1, d + 1)
    resolved = True
    if d >= 2:
        a, b = table.iloc[order[0]], table.iloc[order[1]]
        resolved = bool(a["total"] - a["total_ci95"] > b["total"] + b["total_ci95"])
    table["ranking_resolved"] = resolved
    return table


def sobol_indices(config, runs: pd.DataFrame, law: str, seed: int = 0) -> pd.DataFrame:
    """First-order and total Sobol indices of each output for ``law`` (a Saltelli campaign): :func:`sobol_table`."""
    dims = [name for name, _ in _input_columns(config)]
    problem = {"num_vars": len(dims), "names": dims, "bounds": [[0.0, 1.0]] * len(dims)}
    sub = runs[runs["law"] == law].sort_values("run")
    frames = []
    for column, label in OUTPUTS.items():
        table = sobol_table(problem, sub[column].to_numpy(float), seed)
        table.insert(0, "method", "Sobol")
        table.insert(0, "output", label)
        table.insert(0, "law", law)
        frames.append(table)
    return pd.concat(frames, ignore_index=True)


def n_bins(n: int) -> int:
    """Quantile bins for a correlation ratio over n runs: about 50 runs per bin, 2 to 20 bins."""
    return int(min(N_BINS, max(2, n // 50)))


def correlation_ratio(x: np.ndarray, y: np.ndarray, bins: int | None = None) -> float:
    """eta^2: variance of E[y | x in bin] over var(y), quantile bins of x, less its bias under independence.

    With B bins and n runs an input unrelated to y still scores about (B - 1)/(n - 1); that
    expectation is subtracted (and the result kept >= 0); nan with one run per bin.
    """
    if np.ptp(x) == 0 or np.var(y) == 0:
        return math.nan
    bins = bins or n_bins(len(y))
    edges = np.unique(np.quantile(x, np.linspace(0, 1, bins + 1)))
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    total = np.mean(y)
    between = sum(np.sum(idx == k) * (np.mean(y[idx == k]) - total) ** 2 for k in np.unique(idx))
    eta2 = between / (len(y) * np.var(y))
    bias = (len(np.unique(idx)) - 1) / (len(y) - 1)
    if bias >= 1.0:  # one run per bin: the ratio says nothing
        return math.nan
    return float(max(0.0, (eta2 - bias) / (1.0 - bias)))


def regression_indices(config, runs: pd.DataFrame, law: str) -> pd.DataFrame:
    """Standardised regression coefficients, the linear model's R^2, and correlation ratios."""
    inputs = [(name, col) for name, col in _input_columns(config) if col is not None]
    sub = runs[runs["law"] == law].sort_values("run")
    x = np.column_stack([sub[col].to_numpy(float) for _, col in inputs])
    rows = []
    for column, label in OUTPUTS.items():
        y = sub[column].to_numpy(float)
        sx = x.std(axis=0)
        sy = y.std()
        keep = sx > 0
        src = np.full(len(inputs), math.nan)
        r2 = math.nan
        if sy > 0 and keep.any():
            z = (x[:, keep] - x[:, keep].mean(axis=0)) / sx[keep]
            zy = (y - y.mean()) / sy
            design = np.column_stack([np.ones(len(y)), z])
            coef = np.linalg.lstsq(design, zy, rcond=None)[0]
            src[keep] = coef[1:]
            r2 = float(1.0 - np.sum((zy - design @ coef) ** 2) / np.sum(zy**2))
        for j, (name, col) in enumerate(inputs):
            rows.append({"law": law, "output": label, "input": name, "method": "SRC and correlation ratio",
                         "src": src[j], "linear_r2": r2, "correlation_ratio": correlation_ratio(x[:, j], y)})
    return pd.DataFrame(rows)


def analyse(config, runs: pd.DataFrame, laws) -> pd.DataFrame:
    """The sensitivity table of every law of a campaign (its configuration and runs): Sobol indices for a Saltelli
    design, else regression measures; with the count of each law's runs that did not reach V_f."""
    frames = []
    for law in laws:
        if config.montecarlo.sampling == "saltelli":
            frames.append(sobol_indices(config, runs, law, seed=config.montecarlo.seed % (2**32)))
        else:
            frames.append(regression_indices(config, runs, law))
    table = pd.concat(frames, ignore_index=True)
    counts = runs.groupby("law")["status"].apply(lambda s: int((s != "ok").sum())).to_dict()
    table["runs_not_ok"] = table["law"].map(counts)
    return table


def _flags_text(r) -> str:
    """The flags of one Sobol row: which index spans zero, which moved between N/2 and N."""
    flags = [text for flag, text in ((r.first_order_spans_zero, "first order spans 0"),
                                     (r.first_order_moved, "first order moved"),
                                     (r.total_spans_zero, "total spans 0"), (r.total_moved, "total moved"),
                                     (getattr(r, "first_order_above_total", False), "first order above total"))
             if flag]
    return ", ".join(flags)


def markdown(table: pd.DataFrame) -> str:
    """The sensitivity table, ranked by the main index, per law and output."""
    lines = []
    for (law, output), sub in table.groupby(["law", "output"], sort=False):
        if sub["method"].iloc[0] == "Sobol":
            sub = sub.sort_values("total", ascending=False)
            n = int(sub["n_base"].iloc[0])
            lines.append(f"**{law}, {output} error** (Sobol indices, 95 % bootstrap half-widths, N = {n} base "
                         f"samples; in brackets the value at N/2 = {n // 2})\n")
            lines.append("| input | first order | total | not resolved |\n|---|---:|---:|---|")
            lines.extend(f"| {r.input} | {fmt(r.first_order, 3)} +- {fmt(r.first_order_ci95, 3)} "
                         f"({fmt(r.first_order_at_half_n, 3)}) | {fmt(r.total, 3)} +- {fmt(r.total_ci95, 3)} "
                         f"({fmt(r.total_at_half_n, 3)}) | {_flags_text(r)} |" for r in sub.itertuples())
            top = sub.iloc[:2]
            if not bool(sub["ranking_resolved"].iloc[0]):
                lines.append(f"\nRanking **not resolved**: the intervals of the two largest totals overlap "
                             f"({top['input'].iloc[0]} {fmt(top['total'].iloc[0], 3)} +- {fmt(top['total_ci95'].iloc[0], 3)}, "
                             f"{top['input'].iloc[-1]} {fmt(top['total'].iloc[-1], 3)} +- "
                             f"{fmt(top['total_ci95'].iloc[-1], 3)}); more runs are needed to rank them.")
            else:
                lines.append(f"\nRanking resolved: {top['input'].iloc[0]} has the largest total index, its "
                             "interval clear of the next one's.")
            if sub["first_order_moved"].any() or sub["total_moved"].any():
                lines.append("Indices that moved by more than their half-width between N/2 and N have not "
                             "converged.")
            lines.append(f"The first-order indices sum to {fmt(sub['first_order'].sum(), 2)}, the totals to "
                         f"{fmt(sub['total'].sum(), 2)} (both 1 for an additive response; totals far above 1 with "
                         "first orders near 0: interactions, or a response too rough for this N).")
            above = [r.input for r in sub.itertuples() if getattr(r, "first_order_above_total", False)]
            if above or bool(sub.get("first_order_sum_above_one", pd.Series([False])).iloc[0]):
                why = ([f"first order above total for {', '.join(above)}"] if above else []) + (
                    ["first orders summing above 1"] if sub["first_order"].sum() > 1.0 else [])
                lines.append(f"**Not converged**: {' and '.join(why)}, which exact indices cannot show "
                             "(S_i <= S_Ti, sum S_i <= 1); more base samples are needed before these indices are "
                             "read.")
        else:
            sub = sub.sort_values("correlation_ratio", ascending=False)
            lines.append(f"**{law}, {output} error** (standardised regression coefficients, linear R^2 "
                         f"{fmt(sub['linear_r2'].iloc[0], 3)}; correlation ratios, bias-corrected, from quantile bins)\n")
            lines.append("| input | SRC | correlation ratio |\n|---|---:|---:|")
            lines.extend(f"| {r.input} | {fmt(r.src, 3)} | {fmt(r.correlation_ratio, 3)} |" for r in sub.itertuples())
        not_ok = int(sub["runs_not_ok"].iloc[0]) if "runs_not_ok" in sub else 0
        if not_ok:
            lines.append(f"\n({not_ok} runs of {law} did not reach V_f; their terminal values are included.)")
        lines.append("")
    return "\n".join(lines)


__all__ = ["analyse", "sobol_indices", "sobol_table", "regression_indices", "correlation_ratio", "markdown", "OUTPUTS",
           "ATMOSPHERE_SEED", "ATMOSPHERE_PROFILE", "NOISE_SEED"]
