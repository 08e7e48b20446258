"""Which dispersion drives which miss: global sensitivity of a finished campaign.

* ``sampling = "saltelli"``: first-order and total Sobol indices with 95 % bootstrap
  confidence intervals (SALib, Saltelli 2010 / Jansen estimators) over every draw
  dimension, the atmosphere's shape and the sensor noise included (they are
  deterministic functions of their draws, so the decomposition holds).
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
from pathlib import Path

import numpy as np
import pandas as pd

from entryguide.dispersions import ATMOSPHERE_PROFILE, ATMOSPHERE_SEED, NOISE_SEED, dimensions
from entryguide.model import DISPERSED
from entryguide.stats import fmt

OUTPUTS = {"downrange_error_km": "downrange", "altitude_error_km": "altitude", "crossrange_km": "crossrange"}
N_BINS = 20


def _input_columns(config) -> list[tuple[str, str | None]]:
    """(dimension name, runs.parquet column or None for a random process), in draw order."""
    columns = {d.name: d.column for d in DISPERSED}
    return [(name, columns.get(name)) for name in dimensions(config)]


def sobol_indices(config, runs: pd.DataFrame, law: str, seed: int = 0) -> pd.DataFrame:
    """First-order and total Sobol indices of each output for ``law`` (a Saltelli campaign)."""
    from SALib.analyze import sobol

    dims = [name for name, _ in _input_columns(config)]
    problem = {"num_vars": len(dims), "names": dims, "bounds": [[0.0, 1.0]] * len(dims)}
    sub = runs[runs["law"] == law].sort_values("run")
    rows = []
    for column, label in OUTPUTS.items():
        y = sub[column].to_numpy(float)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = sobol.analyze(problem, y, calc_second_order=False, conf_level=0.95, seed=seed)
        for j, name in enumerate(dims):
            rows.append({"law": law, "output": label, "input": name, "method": "Sobol",
                         "first_order": res["S1"][j], "first_order_ci95": res["S1_conf"][j],
                         "total": res["ST"][j], "total_ci95": res["ST_conf"][j]})
    return pd.DataFrame(rows)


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


def analyse(folder: str | Path) -> pd.DataFrame:
    """The sensitivity table of every law of a finished campaign folder (and sensitivity.csv / .md in it)."""
    from entryguide.campaign import load_campaign
    from entryguide.io import write_text

    plan, runs, _ = load_campaign(Path(folder))
    config = plan.config
    frames = []
    for law in plan.laws:
        if config.montecarlo.sampling == "saltelli":
            frames.append(sobol_indices(config, runs, law, seed=config.montecarlo.seed % (2**32)))
        else:
            frames.append(regression_indices(config, runs, law))
    table = pd.concat(frames, ignore_index=True)
    counts = runs.groupby("law")["status"].apply(lambda s: int((s != "ok").sum())).to_dict()
    table["runs_not_ok"] = table["law"].map(counts)
    write_text(table.to_csv(index=False), Path(folder) / "sensitivity.csv")
    write_text(markdown(table), Path(folder) / "sensitivity.md")
    return table


def markdown(table: pd.DataFrame) -> str:
    """The sensitivity table, ranked by the main index, per law and output."""
    lines = []
    for (law, output), sub in table.groupby(["law", "output"], sort=False):
        if sub["method"].iloc[0] == "Sobol":
            sub = sub.sort_values("total", ascending=False)
            lines.append(f"**{law}, {output} error** (Sobol indices, 95 % confidence half-widths)\n")
            lines.append("| input | first order | total |\n|---|---:|---:|")
            lines.extend(f"| {r.input} | {fmt(r.first_order, 3)} +- {fmt(r.first_order_ci95, 3)} | {fmt(r.total, 3)} +- "
                         f"{fmt(r.total_ci95, 3)} |" for r in sub.itertuples())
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


__all__ = ["analyse", "sobol_indices", "regression_indices", "correlation_ratio", "markdown", "OUTPUTS",
           "ATMOSPHERE_SEED", "ATMOSPHERE_PROFILE", "NOISE_SEED"]
