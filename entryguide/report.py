"""The comparison report: set-up, Table 3 statistics, paired differences and the paper's figures.

The content is built once as a list of blocks and rendered twice: ``report.md``
(figures as PNG files beside it) and a self-contained ``report.html`` (the same
figures embedded).  Output is deterministic for the same campaign folder.
"""
from __future__ import annotations

import base64
import dataclasses
import html
import math
from pathlib import Path

import numpy as np
import pandas as pd

from entryguide.campaign import CampaignError, load_campaign, read_campaign_file
from entryguide.config import config_to_dict
from entryguide.io import dumps_toml, parquet_metadata, write_parquet, write_text
from entryguide.model import FACTOR_NAMES, Setup
from entryguide.provenance import describe
from entryguide.reference import build_reference
from entryguide.simulate import fly_entry
from entryguide.bounds import has_bounds
from entryguide.stats import (
    CAMPAIGN_STATUSES,
    QUANTITIES,
    STATISTICS,
    law_heading,
    summary_table,
)

#: The paper's Table 3 (proposed law = nussbaum, "the law in [Yan]" = hgogl), km.
PAPER_TABLE3 = {
    ("nussbaum", "downrange_error_km"): {"min": 0.0141, "max": 21.5357, "mean": 4.0354, "std": 5.9681},
    ("hgogl", "downrange_error_km"): {"min": -0.0191, "max": 26.2333, "mean": 2.4492, "std": 7.3655},
    ("nussbaum", "altitude_error_km"): {"min": 0.000682, "max": 1.4304, "mean": 0.4576, "std": 0.3247},
    ("hgogl", "altitude_error_km"): {"min": 0.000311, "max": 4.5474, "mean": 0.7056, "std": 1.0129},
}
MAX_SCATTER_RUNS = 5000  # scatter figures show runs 0 to 4999 (the same draws for every law)
LAW_COLORS = {"nussbaum": "tab:blue", "hgogl": "tab:orange", "reference": "black"}
PAPER_LAWS = ("nussbaum", "hgogl")  # the two laws of the paper's comparison (its claims, its Table 3)
MAX_FACTOR_ROWS = 3  # laws shown in the errors-against-factors figure (two rows each)


def _label(law: str) -> str:
    """A law's label in figures (the registry's, marked when it is an idealisation)."""
    from entryguide import laws as registry

    return "reference" if law == "reference" else registry.label(law)


def _color(law: str, i: int) -> str:
    return LAW_COLORS.get(law, f"C{i + 2}")


# ----------------------------------------------------------------- blocks -----

@dataclasses.dataclass
class Block:
    kind: str  # "h1", "h2", "p", "table", "figure", "code"
    text: str = ""
    rows: list | None = None  # table: first row is the header
    path: str = ""  # figure file name


def _md(blocks: list[Block]) -> str:
    out = []
    for b in blocks:
        if b.kind == "h1":
            out.append(f"# {b.text}")
        elif b.kind == "h2":
            out.append(f"## {b.text}")
        elif b.kind == "p":
            out.append(b.text)
        elif b.kind == "code":
            out.append(f"```\n{b.text}\n```")
        elif b.kind == "figure":
            out.append(f"![{b.text}]({b.path})\n\n*{b.text}*")
        elif b.kind == "table":
            head, *body = b.rows
            cell = lambda c: c.replace("|", "\\|")  # noqa: E731
            lines = ["| " + " | ".join(map(cell, head)) + " |", "|" + "|".join("---" for _ in head) + "|"]
            lines.extend("| " + " | ".join(map(cell, r)) + " |" for r in body)
            out.append("\n".join(lines))
        out.append("")
    return "\n".join(out)


def _html(blocks: list[Block], folder: Path) -> str:
    css = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
           "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
           "text-align:right}th{background:#eee}td:first-child{text-align:left}img{max-width:100%}"
           "pre{background:#f4f4f4;padding:8px;overflow-x:auto}figcaption{font-style:italic}")
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>entryguide comparison report</title>"
             f"<style>{css}</style></head><body>"]
    for b in blocks:
        if b.kind in ("h1", "h2"):
            parts.append(f"<{b.kind}>{html.escape(b.text)}</{b.kind}>")
        elif b.kind == "p":
            parts.append(f"<p>{_inline(b.text)}</p>")
        elif b.kind == "code":
            parts.append(f"<pre>{html.escape(b.text)}</pre>")
        elif b.kind == "figure":
            data = base64.b64encode((folder / b.path).read_bytes()).decode()
            parts.append(f"<figure><img alt='{html.escape(b.text)}' src='data:image/png;base64,{data}'>"
                         f"<figcaption>{html.escape(b.text)}</figcaption></figure>")
        elif b.kind == "table":
            head, *body = b.rows
            rows = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in body)
            parts.append("<table><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head) + f"</tr>{rows}</table>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _inline(text: str) -> str:
    """Escape, then render `code` spans."""
    out = html.escape(text)
    pieces = out.split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(pieces))


# ------------------------------------------------------------------ stats -----

def _pairs(laws: list[str], against: str | None) -> list[tuple[str, str]]:
    if against is not None:
        return [(against, law) for law in laws if law != against]
    return [(a, b) for i, a in enumerate(laws) for b in laws[i + 1:]]


def paired_differences(runs: pd.DataFrame, laws: list[str], against: str | None = None) -> list[dict]:
    """Paired differences (same draws) between every pair of laws (or each law against ``against``),
    with 95 % t intervals.  Only runs where both laws reached V_f are paired.
    """
    from scipy import stats

    out = []
    for a, b in _pairs(laws, against):
        if True:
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
                    half = float(stats.t.ppf(0.975, n - 1) * d.std(ddof=1) / math.sqrt(n)) if n > 1 else math.nan
                    out.append({"a": a, "b": b, "quantity": q, "absolute": absolute, "n": n, "mean": mean,
                                "ci_low": mean - half, "ci_high": mean + half,
                                "a_better": float(np.mean(np.abs(xa) < np.abs(xb))) if n else math.nan})
    return out


def _f(x: float, digits: int = 4) -> str:
    return "nan" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


# ---------------------------------------------------------------- figures -----

def _figures(folder: Path, setup: Setup, nominal: dict[str, pd.DataFrame], runs: pd.DataFrame,
             laws: list[str]) -> list[tuple[str, str]]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"figure.dpi": 110, "font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                         "legend.fontsize": 8, "svg.hashsalt": "entryguide"})
    figs = []

    def save(fig, name, caption):
        fig.tight_layout()
        fig.savefig(folder / name, metadata={"Software": None})
        plt.close(fig)
        figs.append((name, caption))

    flown = ["reference"] + laws

    def overlay(ax, x, y, ylabel, xlabel="time (s)", which=flown):
        for i, law in enumerate(which):
            df = nominal[law]
            ls = "--" if law == "reference" else "-"
            ax.plot(df[x], df[y], ls, color=_color(law, i), lw=1.2, label=_label(law))
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.legend(loc="best")

    # Fig. 1 of the paper: tanh against sat
    u = np.linspace(-3, 3, 601)
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(u, np.tanh(u), label="g(u) = tanh(u)")
    ax.plot(u, np.clip(u, -1, 1), "--", label="sat(u)")
    ax.set_xlabel("u (-)")
    ax.set_ylabel("g(u), sat(u) (-)")
    ax.legend()
    save(fig, "fig1_tanh_sat.png", "Fig. 1: tanh(u) against sat(u)")

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    overlay(axes[0], "t_s", "drag_ms2", "drag acceleration (m/s^2)", which=laws)
    ref = nominal["reference"]
    axes[0].plot(ref["t_s"], ref["drag_ms2"], "k--", lw=1.0, label="reference D*")
    axes[0].legend(loc="best")
    overlay(axes[1], "t_s", "v_kms", "velocity (km/s)")
    save(fig, "fig2_drag_velocity.png", "Nominal case: drag acceleration with its reference, and velocity")

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    overlay(axes[0], "t_s", "h_km", "altitude (km)")
    for i, law in enumerate(laws):
        df = nominal[law]
        s_ref = np.interp(df["t_s"], ref["t_s"], ref["downrange_km"])
        axes[1].plot(df["t_s"], df["downrange_km"] - s_ref, color=_color(law, i), lw=1.2,
                     label=_label(law))
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("downrange minus reference\ndownrange at equal time (km)")
    axes[1].legend(loc="best")
    ends = []
    for law in laws:
        df = nominal[law]
        equal_time = df["downrange_km"].iloc[-1] - np.interp(df["t_s"].iloc[-1], ref["t_s"], ref["downrange_km"])
        ends.append(f"{_label(law)} {equal_time * 1e3:+.1f} m at equal time, "
                    f"{df['downrange_error_km'].iloc[-1] * 1e3:+.1f} m against the target")
    save(fig, "fig3_altitude_downrange_error.png",
         "Nominal case: altitude, and downrange minus the reference's downrange at the same time, which is not the "
         f"downrange error at V_f of the nominal table (at V_f: {'; '.join(ends)})")

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    overlay(axes[0], "t_s", "bank_deg", "bank angle (deg)")
    axes[0].set_ylim(-5, 185)
    overlay(axes[1], "t_s", "gamma_deg", "flight-path angle (deg)")
    save(fig, "fig4_bank_gamma.png", "Nominal case: bank angle and flight-path angle")

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    overlay(axes[0], "t_s", "drag_rate_ms3", "drag rate (m/s^3)", which=laws)
    for i, law in enumerate(laws):
        df = nominal[law]
        on = df["feedback_active"].to_numpy()
        axes[1].plot(df["t_s"][on], (df["drag_rate_hat_ms3"] - df["drag_rate_ms3"])[on], color=_color(law, i), lw=1.2,
                     label=_label(law))
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("drag-rate estimate error (m/s^3)")
    axes[1].legend(loc="best")
    save(fig, "fig5_drag_rate.png", "Nominal case: drag rate, and the observer's estimate error (feedback on)")

    ok = runs[runs["status"] == "ok"]
    # scatter plots show the runs below MAX_SCATTER_RUNS (the same draws for every law): their cost stays flat
    n_runs = int(runs["run"].max()) + 1 if len(runs) else 0
    scatter = ok[ok["run"] < MAX_SCATTER_RUNS]
    cut = f" (runs 0-{MAX_SCATTER_RUNS - 1} of {n_runs} shown)" if n_runs > MAX_SCATTER_RUNS else ""
    ncol = min(len(laws), 4)
    nrow = -(-len(laws) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5 * ncol, 3.8 * nrow), sharex=True, sharey=True, squeeze=False)
    for ax in axes.flat[len(laws):]:
        ax.set_visible(False)
    for i, law in enumerate(laws):
        sub = scatter[scatter["law"] == law]
        ax = axes.flat[i]
        ax.scatter(sub["downrange_error_km"], sub["altitude_error_km"], s=5, alpha=0.6, color=_color(law, i))
        ax.set_title(f"{_label(law)} ({len(sub)} runs)")
        ax.set_xlabel("downrange error (km)")
        ax.set_ylabel("altitude error (km)")
    save(fig, "fig6_mc_scatter.png", "Monte Carlo: downrange against altitude error per law (the paper's Figs. 6-7)"
         + cut)

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for j, q in enumerate(QUANTITIES):
        data = [ok[ok["law"] == law][q].to_numpy() for law in laws]
        allv = np.concatenate(data) if data else np.zeros(1)
        bins = np.linspace(allv.min(), allv.max(), 41) if allv.size and allv.min() < allv.max() else 10
        for i, law in enumerate(laws):
            axes[j].hist(data[i], bins=bins, histtype="step", lw=1.4, color=_color(law, i),
                         label=_label(law))
        axes[j].set_xlabel(QUANTITIES[q])
        axes[j].set_ylabel("runs")
        axes[j].legend(loc="best")
    save(fig, "fig7_mc_histograms.png", "Monte Carlo: histograms of the terminal errors")

    # one row per (quantity, law), so that no law hides another (the paper's laws first, at most three)
    shown = ([x for x in laws if x in PAPER_LAWS] + [x for x in laws if x not in PAPER_LAWS])[:MAX_FACTOR_ROWS]
    fig, axes = plt.subplots(2 * len(shown), 4, figsize=(13, 2.6 * 2 * len(shown)), sharey="row", squeeze=False)
    for c, name in enumerate(FACTOR_NAMES):
        for r, q in enumerate(QUANTITIES):
            for i, law in enumerate(shown):
                ax = axes[r * len(shown) + i, c]
                sub = scatter[scatter["law"] == law]
                ax.scatter(sub[f"{name}_factor"], sub[q], s=3, alpha=0.5, color=_color(law, laws.index(law)))
                if r == len(QUANTITIES) - 1 and i == len(shown) - 1:
                    ax.set_xlabel(f"{name} factor (-)")
                if c == 0:
                    ax.set_ylabel(f"{QUANTITIES[q]}\n{_label(law)}")
    save(fig, "fig8_mc_error_vs_factors.png", "Monte Carlo: terminal errors against each dispersion factor "
         "(one row per law and error" + ("" if len(shown) == len(laws) else f"; {', '.join(shown)} of the "
                                          f"{len(laws)} laws") + ")" + cut)
    if has_bounds(runs):
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for i, law in enumerate(laws):
            sub = scatter[scatter["law"] == law]
            axes[0].scatter(sub["altitude_floor_km"], sub["altitude_error_km"], s=4, alpha=0.5, color=_color(law, i),
                            label=_label(law))
            axes[1].scatter(sub["downrange_bound_km"], sub["downrange_error_km"], s=4, alpha=0.5,
                            color=_color(law, i), label=_label(law))
        lim = np.array([ok["altitude_floor_km"].min(), ok["altitude_floor_km"].max()])
        axes[0].plot(lim, lim, "k--", lw=1.0, label="error = floor")
        axes[0].set_xlabel("altitude floor: error of an exact drag tracker (km)")
        axes[0].set_ylabel("altitude error (km)")
        lo = min(ok["downrange_bound_km"].min(), 0.0)
        axes[1].plot([lo, 0.0], [lo, 0.0], "k--", lw=1.0, label="error = bound")
        axes[1].set_xlabel("downrange bound: error left for the best bank history (km)")
        axes[1].set_ylabel("downrange error (km)")
        for ax in axes:
            ax.legend(loc="best", markerscale=3)
        save(fig, "fig9_bounds.png", "What bounds the miss: altitude error against the altitude floor, and downrange "
             "error against the downrange bound (0 for reachable draws; for a draw that falls short, bound < 0, no bank "
             "history ends above the dashed line)" + cut)
        fig, ax = plt.subplots(figsize=(max(6.0, 1.2 * len(laws) + 2.0), 4.2))
        data = [ok[ok["law"] == law]["downrange_excess_km"].to_numpy() for law in laws]
        ax.boxplot(data, whis=(1, 99), showfliers=True, flierprops={"markersize": 2})
        ax.set_xticks(range(1, len(laws) + 1), [_label(law) for law in laws], rotation=25, ha="right")
        ax.set_yscale("symlog", linthresh=0.1)
        values = np.concatenate([d for d in data if len(d)]) if any(len(d) for d in data) else np.zeros(1)
        ax.set_ylim(min(-0.02, 1.5 * values.min()), max(1.0, 2.0 * values.max()))
        ax.set_ylabel("downrange miss beyond the bound (km)")
        save(fig, "fig10_excess.png", "Downrange miss beyond the per-draw bound, per law (box: quartiles, whiskers: 1st "
             "and 99th percentiles; symmetric-log scale, linear within 0.1 km): what a better bank history could "
             "still have removed")
    return figs


def _law_parameters_text(setup: Setup, law: str) -> str:
    """A law's resolved parameters (config units), for the set-up table."""
    from entryguide import laws as registry

    spec = registry.get(law)
    values = spec.resolved(setup)
    units = {p.name: p.unit for p in spec.module.PARAMETERS}
    text = ", ".join(f"{k} {v:.6g}" for k, v in values.items() if k in units)
    return (text or "no parameters") + (" (an idealisation)" if spec.idealised else "")


def _loop_text(setup: Setup) -> str:
    g, a, la = setup.guidance, setup.actuator, setup.lateral
    cycle = f"sampled at {g.cycle_s:g} s, command held" if g.cycle_s > 0 else "continuous (the paper)"
    act = ("ideal (the paper)" if a.model == "ideal" else
           f"second order, kp {a.kp_per_s2:g} 1/s^2, kd {a.kd_per_s:g} 1/s, {a.rate_max_degs:g} deg/s, "
           f"{a.accel_max_degs2:g} deg/s^2")
    lat = (f"reversals on (K {la.deadband_gain:g}, y_min {la.deadband_min_km:g} km, |bank| >= {la.min_bank_deg:g} deg)"
           if la.reversals else "no reversals (the paper)")
    return f"law {cycle}; actuator {act}; {lat}"


def _dispersion_rows(config) -> list[list[str]]:
    """Every dispersed quantity with its distribution (the paper's Table 2 first), the atmosphere and the sensors."""
    from entryguide.model import DISPERSED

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


NOMINAL_DIR = "nominal"


def store_nominal(folder: Path, setup: Setup, laws: list[str]) -> None:
    """Fly the nominal case of every law (and the reference bank open loop) into folder/nominal/."""
    reference = build_reference(setup)
    step = setup.numerics.record_step_s
    cases = [("reference", "open-loop")] + [(law, law) for law in laws]
    for name, law in cases:
        f = fly_entry(setup, law, reference=reference, record_step_s=step)
        write_parquet(f.trajectory, Path(folder) / NOMINAL_DIR / f"{name}.parquet", {"terminal": f.terminal, "law": law})


def load_nominal(folder: Path, laws: list[str]) -> tuple[dict, dict]:
    """The stored nominal trajectories and terminal values; CampaignError if absent."""
    trajectories, terminal = {}, {}
    for name in ["reference"] + laws:
        path = Path(folder) / NOMINAL_DIR / f"{name}.parquet"
        if not path.exists():
            raise CampaignError(f"{folder} holds no nominal flight of '{name}' (a montecarlo folder?); "
                                f"add them with: entryguide report {folder} --fly-nominal")
        fix = f"fly the nominal cases again with: entryguide report {folder} --fly-nominal"
        trajectories[name] = read_campaign_file(path, fix)
        terminal[name] = parquet_metadata(path).get("terminal")
        if not isinstance(terminal[name], dict):
            raise CampaignError(f"{path} is damaged (no terminal values); {fix}")
    return trajectories, terminal


def store_ablation(folder: Path, config, fingerprint: str, workers: int = 1) -> None:
    """Fly the ablation variants on the campaign's draws (and their nominal cases) into folder/variants/."""
    from entryguide.variants import ablation_variants, fly_variant_nominals, fly_variants, store_variants, variant_inputs

    setup, reference, draws, factors = variant_inputs(config)
    variants = ablation_variants(setup)
    flown = fly_variants(variants, setup, reference, draws, factors, workers)
    nominal = fly_variant_nominals(variants, config.setup, reference)
    store_variants(folder, flown, variants, nominal, fingerprint)


def _table3_by_law(summary: pd.DataFrame, laws: list[str]) -> list[Block]:
    """Table 3 for many laws: one row per law (and per paper column), one table per error."""
    b = []
    keys = ("min", "max", "mean", "std", "median", "p01", "p99")
    for q in QUANTITIES:
        rows = [["Law", "error"] + [STATISTICS[k] for k in keys]]
        for law in laws:
            rows.append([law_heading(law), "signed"] + [_f(_summary_row(summary, law, q)[k]) for k in keys])
            rows.append([law_heading(law), "absolute"] + [_f(_summary_row(summary, law, "abs_" + q)[k]) for k in keys])
            if (law, q) in PAPER_TABLE3:
                paper = PAPER_TABLE3[(law, q)]
                rows.append([f"{law} (paper)", "as printed"] + [str(paper[k]) if k in paper else "-" for k in keys])
        b.append(Block("p", f"**{QUANTITIES[q]}**"))
        b.append(Block("table", rows=rows))
    return b


def _table3_blocks(summary: pd.DataFrame, laws: list[str]) -> list[Block]:
    """Table 3: our signed and absolute statistics beside the paper's, per quantity and law."""
    b = [Block("h2", "Monte Carlo statistics (Table 3 layout)")]
    b.append(Block("p", "Over the runs that reached V_f (status `ok`). For each error and law: our statistics of the "
                        "signed error, of its absolute value, and the paper's Table 3 (*paper*). The paper's altitude "
                        "minima (0.000682 and 0.000311 km against means of 0.46 and 0.71 km) and the proposed law's "
                        "downrange minimum (0.0141 km) look like statistics of the absolute error, while the HGOGL "
                        "downrange minimum (-0.0191 km) is signed: compare each paper column with the one of ours it "
                        "resembles. Why the spreads differ is in *What bounds the miss*."))
    if len(laws) > 2:
        return b + _table3_by_law(summary, laws)
    head = ["Statistic"]
    for q in QUANTITIES:
        for law in laws:
            head += [f"{QUANTITIES[q]}, {law}", f"{QUANTITIES[q]}, {law}, absolute"]
            if (law, q) in PAPER_TABLE3:
                head.append(f"{QUANTITIES[q]}, {law} (paper)")
    rows = [head]
    for key, label in STATISTICS.items():
        row = [label]
        for q in QUANTITIES:
            for law in laws:
                row.append(_f(_summary_row(summary, law, q)[key]))
                row.append(_f(_summary_row(summary, law, "abs_" + q)[key]))
                if (law, q) in PAPER_TABLE3:
                    row.append(str(PAPER_TABLE3[(law, q)][key]) if key in PAPER_TABLE3[(law, q)] else "-")
        rows.append(row)
    b.append(Block("table", rows=rows))
    return b


def _summary_row(summary: pd.DataFrame, law: str, quantity: str):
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


def _bounds_blocks(runs: pd.DataFrame, laws: list[str], figs: list, requested: bool) -> list[Block]:
    """``requested``: the campaign's ``[montecarlo] bounds`` (without them, say why they are missing)."""
    b = [Block("h2", "What bounds the miss")]
    if not has_bounds(runs):
        b.append(Block("p", "This campaign was flown without the per-draw bounds (`[montecarlo] bounds = false`); "
                            "fly it with `bounds = true` to see them." if not requested else
                            "This campaign was flown before the per-draw bounds existed; fly it again to see them."))
        return b
    fx = bounds_facts(runs, laws)
    b.append(Block("p", "Two limits hold for every draw whatever the law (`entryguide.bounds`). *Altitude floor*: a "
                        "vehicle that tracks the reference drag exactly reaches V_f with the reference's drag, so, in "
                        "the exponential atmosphere, at an altitude shifted by hs ln(k_rho k_CD / k_m) (the density, "
                        "C_D and mass factors). *Downrange bound*: the same dispersed vehicle flown at constant bank 0 "
                        "(full lift up) and 180 deg (full lift down) from entry brackets the downrange it can reach at "
                        "V_f; a target outside the bracket leaves a shortfall (or overshoot) that no bank history "
                        "removes. Two open-loop flights per draw, flown once and shared by every law."))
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
        rows.append([law_heading(law), _f(lf["altitude_std_km"], 3), _f(lf["floor_correlation"], 3), _f(lf["residual_mean_km"], 3),
                     _f(lf["residual_std_km"], 3), _f(lf["excess_median_km"], 2), _f(lf["excess_p90_km"], 2),
                     _f(lf["excess_p99_km"], 2), f"{fx['unreachable_share'] * 100:.1f} %"])
    b.append(Block("table", rows=rows))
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


IDEAL_LOOP = "ideal_loop"  # variants/ideal_loop.parquet: the campaign's laws in the ideal loop, same draws


def ideal_loop_changes() -> dict:
    """The changes that make a loop the paper's: continuous law, ideal actuator, fixed bank sign."""
    return {"guidance": {"cycle_s": 0.0}, "actuator": {"model": "ideal"}, "lateral": {"reversals": False}}


def flight_like(setup: Setup) -> bool:
    """Whether the set-up's loop is not the paper's (a guidance cycle, an actuator or reversals)."""
    return setup.guidance.cycle_s > 0.0 or setup.actuator.model != "ideal" or setup.lateral.reversals


def store_ideal_loop(folder: Path, config, fingerprint: str, workers: int = 1) -> None:
    """For a flight-like loop: fly the campaign's laws in the paper's ideal loop on the same draws."""
    from entryguide.variants import Variant, fly_variant_nominals, fly_variants, store_variants, variant_inputs

    setup, reference, draws, inputs = variant_inputs(config)
    variants = [Variant(law, f"{law}, ideal loop", law, ideal_loop_changes()) for law in config.montecarlo.laws]
    flown = fly_variants(variants, setup, reference, draws, inputs, workers)
    nominal = fly_variant_nominals(variants, config.setup, reference)
    store_variants(folder, flown, variants, nominal, fingerprint, name=IDEAL_LOOP)


def _realism_blocks(folder: Path, plan, runs: pd.DataFrame, laws: list[str]) -> list[Block]:
    """What the flight-like loop costs each law: its figures beside those of the ideal loop on the same draws."""
    from entryguide.variants import load_variants, same_runs

    setup = plan.config.setup
    if not flight_like(setup):
        return []
    b = [Block("h2", "What realism costs")]
    stored = load_variants(folder, IDEAL_LOOP)
    if stored is None:
        b.append(Block("p", f"The ideal-loop flights were not flown for this folder; `entryguide report {folder} "
                            "--fly-nominal` flies them."))
        return b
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
                         _f(np.mean(dr) if len(dr) else math.nan, 2), _f(np.std(dr, ddof=1) if len(dr) > 1 else math.nan, 2),
                         _f(np.percentile(np.abs(dr), 99) if len(dr) else math.nan, 2),
                         _f(np.mean(alt) if len(alt) else math.nan, 3),
                         _f(np.std(alt, ddof=1) if len(alt) > 1 else math.nan, 3),
                         _f(ok["saturation_time_s"].mean(), 1),
                         _f(np.percentile(np.abs(ok["crossrange_km"]), 99) if len(ok) else math.nan, 2)])
    b.append(Block("table", rows=rows))
    return b


def _lateral_blocks(summary: pd.DataFrame, laws: list[str], setup: Setup) -> list[Block]:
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
        xr, axr, rev = (_summary_row(summary, law, q) for q in ("crossrange_km", "abs_crossrange_km", "reversals"))
        rows.append([law_heading(law), _f(xr["mean"], 3), _f(xr["std"], 3), _f(axr["median"], 3), _f(axr["p99"], 3),
                     _f(axr["max"], 3), f"{rev['median']:.0f}", f"{rev['max']:.0f}"])
    b.append(Block("table", rows=rows))
    return b


def _sensitivity_blocks(config, runs: pd.DataFrame, laws: list[str]) -> list[Block]:
    """Which dispersion drives which miss (entryguide.sensitivity): the ranking per law and error."""
    from entryguide.sensitivity import regression_indices, sobol_indices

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
                text = "; ".join(f"{r.input} S1 {_f(r.first_order, 2)}, ST {_f(r.total, 2)} +- {_f(r.total_ci95, 2)}"
                                 for r in sub.itertuples())
                method = "Sobol"
            else:
                r2 = sub["linear_r2"].iloc[0]
                sub = sub.sort_values("correlation_ratio", ascending=False).head(3)
                text = "; ".join(f"{r.input} eta^2 {_f(r.correlation_ratio, 2)}, SRC {_f(r.src, 2)}"
                                 for r in sub.itertuples())
                method = f"SRC (linear R^2 {_f(r2, 2)}), eta^2"
            rows.append([law_heading(law), output, method, text])
    b.append(Block("table", rows=rows))
    return b


def _ablation_rows(folder: Path, plan, runs: pd.DataFrame):
    from entryguide.variants import load_variants, variant_summary

    stored = load_variants(folder)
    if stored is None:
        return None, None, None
    flown, variants, nominal, fingerprint = stored
    return variant_summary(flown, variants, runs if has_bounds(runs) else None), nominal, fingerprint == plan.fingerprint


def _ablation_blocks(rows, nominal, same_plan, folder: Path, plan_runs: int = 0) -> list[Block]:
    b = [Block("h2", "Ablation: which part of the paper's law does what")]
    if rows is None:
        b.append(Block("p", f"Not flown for this folder; `entryguide report {folder} --fly-nominal` flies it."))
        return b
    flown_runs = max((r["runs"] for r in rows), default=0)
    b.append(Block("p", "The paper's law with one part changed at a time, and HGOGL, flown by `compare-laws` on the "
                        + (f"campaign's first {flown_runs} draws" if flown_runs < plan_runs else "campaign's draws")
                        + " (same set-up and reference; statistics over runs with status `ok`); "
                        "*nominal* is each variant's undispersed flight with the single-case observer epsilon."
                        + ("" if same_plan else " (These variants were flown for another plan of this folder.)")))
    table = [["Variant", "changes", "runs ok", "downrange mean (km)", "downrange std (km)", "altitude mean (km)",
              "altitude std (km)", "mean time in saturation (s)", "max abs X", "miss beyond bound p99 (km)",
              "altitude residual std (km)", "nominal downrange error (m)", "nominal altitude error (m)"]]
    for r in rows:
        nom = nominal[r["key"]]
        nom_dr = _f(nom["downrange_error_km"] * 1e3, 1) if nom["status"] == "ok" else nom["status"]
        nom_alt = _f(nom["altitude_error_km"] * 1e3, 2) if nom["status"] == "ok" else nom["status"]
        table.append([r["variant"], r["changes"], f"{r['ok']}/{r['runs']}", _f(r["downrange_mean_km"], 2),
                      _f(r["downrange_std_km"], 2), _f(r["altitude_mean_km"], 3), _f(r["altitude_std_km"], 3),
                      _f(r["saturation_time_mean_s"], 1),
                      _f(r["max_abs_nussbaum_x"], 4) if np.isfinite(r["max_abs_nussbaum_x"]) else "-",
                      _f(r.get("excess_p99_km", math.nan), 2), _f(r.get("residual_std_km", math.nan), 3), nom_dr,
                      nom_alt])
    b.append(Block("table", rows=table))
    by = {r["key"]: r for r in rows}
    notes = []
    if {"default", "larger_k"} <= set(by):
        d, k = by["default"], by["larger_k"]
        # the same law up to rounding (which the saturation switches amplify a little)
        same = (abs(k["downrange_std_km"] - d["downrange_std_km"]) < 1e-3
                and abs(k["downrange_mean_km"] - d["downrange_mean_km"]) < 1e-3
                and abs(k["saturation_time_mean_s"] - d["saturation_time_mean_s"]) < 0.01 * d["saturation_time_mean_s"])
        figures = (f"downrange std {k['downrange_std_km']:.3f} against {d['downrange_std_km']:.3f} km, saturation "
                   f"{k['saturation_time_mean_s']:.2f} against {d['saturation_time_mean_s']:.2f} s")
        notes.append(f"The damping-gain cap acts as a larger k: the law without the damping term but with k + cap "
                     f"flies the same campaign to rounding ({figures}), so the uncapped gain 1/2 (dg*/dx1 D)^2 is above the cap "
                     "wherever it matters and G's damping term is just cap times g~." if same else
                     f"The law without the damping term but with k + cap differs from the default ({figures}): the "
                     "cap is not just a larger k on these draws.")
    if {"default", "analytic"} <= set(by):
        d, a = by["default"], by["analytic"]
        notes.append(f"The derivative filter is a choice, not a necessity: dg*/dt follows by the chain rule from "
                     f"measured quantities (p from D, v, gamma, r; the observer's own x2_hat'; the reference table's "
                     f"derivatives) and the exact dg*/dx1; with it the campaign's downrange std is "
                     f"{a['downrange_std_km']:.2f} km (filter {d['downrange_std_km']:.2f} km) and the nominal miss "
                     f"{nominal['analytic']['downrange_error_km'] * 1e3:.1f} m (filter "
                     f"{nominal['default']['downrange_error_km'] * 1e3:.1f} m).")
    notes.append("G's Young's-inequality term is flown as 1/2 g~ (dg*/dx1 D)^2: the paper prints "
                 "1/2 ||g~ dg*/dx1 D||^2, one power of g~ too many for the proof's dV_c/dt, which needs g~ G to "
                 "contain 1/2 g~^2 (dg*/dx1 D)^2 (g~ is dimensionless: the fix is about the power, not dimensions).")
    if "paper_literal" in by:
        lit = by["paper_literal"]
        notes.append(f"Paper-literal (every safeguard off, chain-rule dg*/dt): {lit['ok']} of {lit['runs']} runs reach "
                     f"V_f; the nominal flight ends `{nominal['paper_literal']['status']}`.")
    if notes:
        b.append(Block("p", " ".join(notes)))
    return b


def _claims_blocks(runs: pd.DataFrame, summary: pd.DataFrame, nominal_terminal: dict, ablation: list | None,
                   laws: list[str], tuned: tuple | None = None) -> list[Block]:
    """Which claims of the paper (Sec. 5, Table 3) this campaign confirms and which it refutes, with numbers."""
    if not {"nussbaum", "hgogl"} <= set(laws):
        return []
    from entryguide.core.guidance import nussbaum_gain

    b = [Block("h2", "The paper's claims against this campaign")]
    s = {(law, q): _summary_row(summary, law, q) for law in ("nussbaum", "hgogl") for q in
         ("downrange_error_km", "altitude_error_km")}
    pairs = {(d["quantity"], d["absolute"]): d for d in paired_differences(runs, ["nussbaum", "hgogl"])}
    items = []
    dn, dh = s[("nussbaum", "downrange_error_km")]["std"], s[("hgogl", "downrange_error_km")]["std"]
    an, ah = s[("nussbaum", "altitude_error_km")]["std"], s[("hgogl", "altitude_error_km")]["std"]
    pdr, palt = pairs[("downrange_error_km", True)], pairs[("altitude_error_km", True)]
    items.append(("Downrange errors closer to zero with the proposed law (Table 3, Sec. 5)",
                  "confirmed" if dn < dh and pdr["mean"] < 0 else "refuted",
                  f"downrange std {dn:.2f} km against {dh:.2f} km; smaller absolute error in {pdr['a_better'] * 100:.1f} % "
                  f"of the paired runs"))
    items.append(("Altitude errors closer to zero with the proposed law (Table 3, Sec. 5)",
                  "confirmed" if an < ah and palt["mean"] < 0 else "refuted",
                  f"altitude std {an:.2f} km against {ah:.2f} km; smaller absolute error in {palt['a_better'] * 100:.1f} % "
                  "of the paired runs" + (_residual_note(runs) if has_bounds(runs) else "")))
    if tuned is not None:  # entryguide.tuning.tuned_claim
        items.append(tuned)
    by = {r["key"]: r for r in ablation} if ablation else {}
    if {"no_integral", "hgogl"} <= set(by):
        ni, hg = by["no_integral"], by["hgogl"]
        items.append(("The integral term is what further removes the uncertainties (Sec. 5)",
                      "confirmed" if ni["downrange_std_km"] > dn else "refuted",
                      f"without it the paper's law gives downrange std {ni['downrange_std_km']:.2f} km, HGOGL "
                      f"{hg['downrange_std_km']:.2f} km, with it {dn:.2f} km"))
    max_x = float(runs.loc[runs["law"] == "nussbaum", "max_abs_nussbaum_x"].max())
    unit = f"; with N replaced by 1 the downrange std is {by['unit_nussbaum']['downrange_std_km']:.2f} km" \
        if "unit_nussbaum" in by else ""
    inactive = abs(1.0 - nussbaum_gain(max_x)) < 1e-3 and (
        "unit_nussbaum" not in by or abs(by["unit_nussbaum"]["downrange_std_km"] - dn) < 0.01 * dn)
    items.append(("The Nussbaum gain handles the saturation (Remark 3, Eq. 24)",
                  "refuted: it never acts" if inactive else "not refuted",
                  f"|X| stays below {max_x:.4f}, so N(X) stays within {abs(1.0 - nussbaum_gain(max_x)):.1e} of 1{unit}"))
    sat = {law: float(runs[(runs["law"] == law) & (runs["status"] == "ok")]["saturation_time_s"].mean())
           for law in ("nussbaum", "hgogl")}
    cap_note = (f"; with the damping-gain cap at 1.0 1/s instead of 1.7 it is {by['cap_1']['saturation_time_mean_s']:.1f} s"
                if "cap_1" in by else "")
    items.append(("The proposed law saturates for much shorter than HGOGL (Sec. 5, Fig. 4)",
                  "refuted" if sat["nussbaum"] >= sat["hgogl"] else "confirmed",
                  f"mean time in saturation {sat['nussbaum']:.1f} s against {sat['hgogl']:.1f} s over the campaign; "
                  f"nominal {nominal_terminal['nussbaum']['saturation_time_s']:.1f} s against "
                  f"{nominal_terminal['hgogl']['saturation_time_s']:.1f} s{cap_note}"))
    if has_bounds(runs):
        fx = bounds_facts(runs, laws)
        paper_alt = min(PAPER_TABLE3[("nussbaum", "altitude_error_km")]["std"],
                        PAPER_TABLE3[("hgogl", "altitude_error_km")]["std"])
        paper_dr = max(max(abs(PAPER_TABLE3[(law, "downrange_error_km")]["min"]),
                           abs(PAPER_TABLE3[(law, "downrange_error_km")]["max"])) for law in ("nussbaum", "hgogl"))
        draws = runs[runs["law"] == laws[0]]
        beyond = int((draws["downrange_bound_km"].abs() > paper_dr).sum())
        items.append(("Table 3's altitude spread (std 0.32 km, proposed law) with Table 2 as plant factors",
                      "refuted" if fx["floor_std_km"] > 2 * paper_alt else "not refuted",
                      f"an exact drag tracker's altitude error alone has std {fx['floor_std_km']:.2f} km on these draws, "
                      "so no drag-tracking law can reach the paper's spread"))
        items.append(("Table 3's largest downrange errors (21.5 and 26.2 km) with Table 2 as plant factors",
                      "refuted" if beyond else "not refuted",
                      f"{beyond} draws ({beyond / max(fx['n_draws'], 1) * 100:.1f} %) fall short of 723.32 km by more than "
                      f"{paper_dr:.1f} km even flying full lift up"
                      + (f" (the worst by {-fx['worst_shortfall_km']:.1f} km)" if fx["n_unreachable"] else "")))
    rows = [["Claim", "verdict", "measured"]] + [[c, v, m] for c, v, m in items]
    b.append(Block("table", rows=rows))
    return b


def _residual_note(runs: pd.DataFrame) -> str:
    fx = bounds_facts(runs, ["nussbaum", "hgogl"])
    n, h = fx["laws"]["nussbaum"], fx["laws"]["hgogl"]
    return (f"; but the altitude error is set by the floor (correlation {n['floor_correlation']:.3f} and "
            f"{h['floor_correlation']:.3f}) and the paper's law tracks it better: residual std {n['residual_std_km']:.2f} "
            f"against {h['residual_std_km']:.2f} km")


def build_report(folder: Path, command: str = "", fly_nominal: bool = False) -> Path:
    """Write report.md, report.html, config.toml and the figures into a finished campaign folder.

    Nothing is flown: the nominal flights come from folder/nominal/, the ablation and the equal
    tuning from folder/variants/ (all written by compare-laws), unless ``fly_nominal`` asks to fly
    and store them first.
    """
    from entryguide.tuning import TUNED_LAWS, store_tuning, tuned_claim, tuning_blocks

    folder = Path(folder)
    plan, runs, manifest = load_campaign(folder)
    config = plan.config
    laws = list(plan.laws)
    setup = config.setup
    ref_info = manifest["reference"]  # the reference designed when the campaign was flown
    if fly_nominal:
        store_nominal(folder, setup, laws)
        store_ablation(folder, config, plan.fingerprint)
        if set(TUNED_LAWS) <= set(laws):
            store_tuning(folder, config, plan.fingerprint)
        if flight_like(setup):
            store_ideal_loop(folder, config, plan.fingerprint)
    nominal, nominal_terminal = load_nominal(folder, laws)
    summary = summary_table(runs, laws)
    write_text(config_toml(config), folder / "config.toml")
    figs = _figures(folder, setup, nominal, runs, laws)

    mc = config.montecarlo
    e, t, pl, ve, ob, nu, sg = (setup.entry, setup.targets, setup.planet, setup.vehicle, setup.observer,
                                setup.nussbaum, setup.safeguards)
    k1, k2 = setup.hgogl_gains()
    b: list[Block] = [Block("h1", "entryguide comparison report")]
    b.append(Block("p", f"Laws compared: {', '.join(f'`{x}`' for x in laws)}. {mc.runs} paired Monte Carlo runs per law "
                        f"(every law flies the same draws), root seed {mc.seed}, sampling `{mc.sampling}`, "
                        f"fixed-step RK4 with step {setup.numerics.step_s} s. Flown by {describe(manifest)}."))
    b.append(Block("p", "Reproduce: the campaign was flown by"))
    b.append(Block("code", manifest.get("command") or "(command not recorded)"))
    b.append(Block("p", "and flies again from the resolved configuration saved beside this report:"))
    b.append(Block("code", f"entryguide compare-laws --config config.toml --out <new folder>  "
                           f"# laws {' '.join('--law ' + x for x in laws)}"))
    if command:
        b.append(Block("p", f"This report was built by `{command}`."))

    b.append(Block("h2", "Set-up"))
    b.append(Block("table", rows=[
        ["Quantity", "Value"],
        ["planet", f"r0 {pl.radius_km:g} km, mu {pl.mu_m3s2:g} m^3/s^2, rho0 {pl.density_ref_kgm3:g} kg/m^3, "
                   f"hs {pl.scale_height_m:g} m (spherical, non-rotating, exponential atmosphere)"],
        ["vehicle", f"ballistic coefficient {ve.ballistic_coefficient_kgm2:g} kg/m^2, L/D {ve.lift_to_drag:g}, "
                    "bank 0-180 deg"],
        ["initial state (Table 1)", f"h {e.altitude_km:g} km, V {e.speed_kms:g} km/s, gamma {e.flight_path_deg:g} deg, "
                                    f"lon {e.longitude_deg:g} deg, lat {e.latitude_deg:g} deg, heading {e.heading_deg:g} deg"],
        ["final state (Table 1)", f"V_f {t.speed_final_ms:g} m/s, h_f {t.altitude_final_km:g} km, "
                                  f"downrange {t.downrange_km:g} km"],
        ["reference", f"bank linear in speed, {ref_info['bank_at_entry_deg']:.3f} deg at entry to "
                      f"{ref_info['bank_at_v_final_deg']:.3f} deg at V_f; nominal miss "
                      f"{ref_info['nominal_downrange_error_km'] * 1e3:.2g} m downrange, "
                      f"{ref_info['nominal_altitude_error_km'] * 1e3:.2g} m altitude"],
        ["nussbaum law", f"a {nu.alpha1:g}, b {nu.alpha2:g}, c {nu.alpha3:g}, eps0 {nu.eps0:g} s, tau {nu.tau:g} s, "
                         f"gamma_x {nu.gamma_x:g}, k {nu.k:g} 1/s"],
        ["hgogl law", f"k1 {k1:.6g} 1/s^2, k2 {k2:.6g} 1/s"],
        *[[f"{law} law", _law_parameters_text(setup, law)] for law in laws if law not in PAPER_LAWS],
        ["guidance loop", _loop_text(setup)],
        ["observer", f"h1 {ob.h1:g}, h2 {ob.h2:g}, eps {ob.observer_gain_eps:g} s (nominal flights), "
                     f"{mc.observer_gain_eps:g} s (Monte Carlo)"],
        ["safeguards", f"activation at D >= {sg.activation_drag_ms2:g} m/s^2, |g*| <= {sg.gstar_max:g}, damping gain cap "
                       f"{sg.damping_gain_cap_per_s:g} 1/s, |X| <= {sg.nussbaum_x_max:g}, dg*/dt filter "
                       f"{sg.gstar_filter_tau_s:g} s, dg*/dt `{sg.gstar_rate}`, observer input `{sg.observer_input}`"],
    ]))
    b.append(Block("table", rows=_dispersion_rows(config)))

    b.append(Block("h2", "Nominal case"))
    rows = [["Law", "status", "downrange error (km)", "altitude error (km)", "final time (s)", "time in saturation (s)",
             "max abs drag error (m/s^2)"]]
    for law in laws:
        tt = nominal_terminal[law]
        rows.append([law_heading(law), tt["status"], _f(tt["downrange_error_km"]), _f(tt["altitude_error_km"]), _f(tt["t_final_s"], 2),
                     _f(tt["saturation_time_s"], 2), _f(tt["max_abs_drag_error_ms2"])])
    b.append(Block("table", rows=rows))

    b.extend(_table3_blocks(summary, laws))
    rows = [["Law", "runs"] + list(CAMPAIGN_STATUSES)]
    for law in laws:
        s = summary[summary["law"] == law].iloc[0]
        rows.append([law_heading(law), str(s["n_runs"])] + [str(s[f"n_{x}"]) for x in CAMPAIGN_STATUSES])
    b.append(Block("table", rows=rows))

    if len(laws) > 1:
        b.append(Block("h2", "Paired differences between laws"))
        b.append(Block("p", "Run by run on the same draws (both laws `ok`): mean of (first law - second law) with a 95 % "
                            "t confidence interval; *first better* is the share of runs where the first law's absolute "
                            "error is smaller." + (" With more than three laws, each law against the paper's law."
                                                   if len(laws) > 3 and "nussbaum" in laws else "")))
        rows = [["Pair", "quantity", "n", "mean difference (km)", "95 % CI (km)", "first better"]]
        for d in paired_differences(runs, laws, against="nussbaum" if len(laws) > 3 and "nussbaum" in laws else None):
            label = f"abs({QUANTITIES[d['quantity']]})" if d["absolute"] else QUANTITIES[d["quantity"]]
            rows.append([f"{d['a']} - {d['b']}", label, str(d["n"]), _f(d["mean"]),
                         f"[{_f(d['ci_low'])}, {_f(d['ci_high'])}]", _f(d["a_better"], 3)])
        b.append(Block("table", rows=rows))

    b.extend(_sensitivity_blocks(config, runs, laws))
    b.extend(_lateral_blocks(summary, laws, setup))
    b.extend(_realism_blocks(folder, plan, runs, laws))
    b.extend(_bounds_blocks(runs, laws, figs, requested=config.montecarlo.bounds))
    if "nussbaum" in laws:
        ablation, ablation_nominal, same_plan = _ablation_rows(folder, plan, runs)
        b.extend(_ablation_blocks(ablation, ablation_nominal, same_plan, folder, plan.runs))
        b.extend(tuning_blocks(folder, plan, runs))  # equal tuning (entryguide.tuning), with nussbaum and hgogl
        if "hgogl" in laws:
            b.extend(_claims_blocks(runs, summary, nominal_terminal, ablation, laws, tuned_claim(folder, plan, runs)))

    b.append(Block("h2", "Figures"))
    for name, caption in figs:
        if name not in ("fig9_bounds.png", "fig10_excess.png"):  # shown in "What bounds the miss"
            b.append(Block("figure", caption, path=name))

    write_text(_md(b), folder / "report.md")
    write_text(_html(b, folder), folder / "report.html")
    return folder / "report.md"
