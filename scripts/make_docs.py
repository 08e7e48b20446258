"""Write the results pages docs/results/*.md and the README's figure from campaigns flown now.

Every number on a results page comes from a campaign this script flies through the public
Python API (``entryguide.run_campaign``, ``Campaign.summary``, ``Campaign.runs``,
``entryguide.analyse_sensitivity``, ``entryguide.list_laws``); sentences that interpret a
number are generated here from the numbers, so a page cannot drift from the code that
flew it. Each page is headed by the command that regenerates it, the entryguide version
and git revision, the date, and the campaigns (configuration, seed, runs) it comes from.

Usage:
    python scripts/make_docs.py                       # every page and docs/figures/campaign.png
    python scripts/make_docs.py --page paper          # one page (repeatable)
    python scripts/make_docs.py --runs 200            # fewer runs per campaign (a quick check)

Pages: paper, all-laws (+ the figure), flight, realistic, gauss-markov, sensitivity, end-of-flight.  The campaigns fly
into runs/docs/ (git-ignored); a campaign already complete there with the same plan is
reused, not flown again (``--fresh`` flies everything again).
"""
from __future__ import annotations

import argparse
import datetime as dt
import math
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import entryguide

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
RESULTS = DOCS / "results"
FIGURES = DOCS / "figures"
WORK = ROOT / "runs" / "docs"
SEED = 20190425  # the default campaign's seed (configs/paper.toml)
TARGET_DOWNRANGE_KM = 723.32
PAGES = ("paper", "all-laws", "flight", "realistic", "gauss-markov", "sensitivity", "end-of-flight")
CAVEAT_DOWNRANGE = ("*Downrange* is the track length flown, s (ds/dt = v r0 cos(gamma)/r), against the target "
                    f"s = {TARGET_DOWNRANGE_KM} km; it is not the distance to a target point.")
CAVEAT_FNPEG = ("`fnpeg`'s predictor is structurally the plant's model (the same longitudinal equations, exponential "
                "density, nominal vehicle scaled by two ratios). Under constant plant factors such as Table 2's its "
                "fading-memory filters converge to the true ratios, so its small miss there shows what a predictor "
                "with a perfect model does, not what it does when the model is wrong.")

OPTS: argparse.Namespace  # set in main
_FLOWN: dict = {}  # campaigns flown by this invocation, by name


# ---------------------------------------------------------------- helpers

def fmt(x: float, nd: int = 2) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "nan"
    return f"{x:.{nd}f}"


def pct(x: float, nd: int = 1) -> str:
    return f"{100.0 * x:.{nd}f} %"


def table(header: list[str], rows: list[list[str]], align: list[str] | None = None) -> str:
    align = align or ["---"] + ["---:"] * (len(header) - 1)
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def git_revision() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=ROOT, capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "entryguide", "configs"], cwd=ROOT,
                               capture_output=True, text=True).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def law_labels() -> dict[str, str]:
    return {x.name: x.name + (" (idealisation)" if x.idealised else "") for x in entryguide.list_laws()}


def all_laws() -> list[str]:
    return [x.name for x in entryguide.list_laws()]


class Flown:
    """A campaign flown (or reused) for a page, and how to say where it came from."""

    def __init__(self, name: str, cli: str, campaign, seconds: float, reused: bool):
        self.name, self.cli, self.campaign, self.seconds, self.reused = name, cli, campaign, seconds, reused

    @property
    def manifest(self) -> dict:
        return self.campaign.manifest

    def stat(self, law: str, quantity: str, key: str) -> float:
        s = self.campaign.summary
        row = s[(s["law"] == law) & (s["quantity"] == quantity)]
        if row.empty:
            raise KeyError(f"{self.name}: no {quantity} for {law}")
        return float(row.iloc[0][key])

    def runs(self) -> pd.DataFrame:
        return self.campaign.runs

    def provenance(self) -> str:
        m = self.manifest
        return (f"`{self.cli}` - {m['runs']} runs per law, seed {m['root_seed']}, sampling `{m['sampling']}`, "
                f"laws {', '.join('`' + x + '`' for x in m['laws'])}; flown by entryguide "
                f"{m['entryguide_version']} (git {m['git_revision'] or 'unknown'}), kernels "
                f"`{m['kernel_cache_key']}`; {m['runs_flown_this_invocation']} law-runs in "
                f"{m['wall_time_s']:.1f} s wall on {m['workers']} local workers "
                f"({m['runs_per_s']:.0f} law-runs/s, the per-draw bound flights included; manifest.json)")


def fly(name: str, cli: str, *, runs: int, laws: list[str], config: Path | None = None, report: bool = False,
        seed: int = SEED) -> Flown:
    """Run (or reuse) the campaign ``runs/docs/<name>``."""
    out = WORK / name
    t0 = time.perf_counter()
    if name in _FLOWN:  # flown already by this invocation (for another page)
        return _FLOWN[name]
    if out.exists() and not OPTS.fresh:
        try:
            c = entryguide.open_campaign(out)
            m = c.manifest
            same = (c.complete and m["runs"] == runs and list(m["laws"]) == list(laws) and m["root_seed"] == seed
                    and m["entryguide_version"] == entryguide.__version__
                    and (not report or (out / "report.md").exists()))
            if same:
                print(f"[make_docs] {name}: reusing {out}", flush=True)
                return Flown(name, cli, c, time.perf_counter() - t0, True)
        except entryguide.Error:
            pass
    if out.exists():
        shutil.rmtree(out)
    print(f"[make_docs] {name}: flying {runs} runs x {len(laws)} laws ({cli})", flush=True)
    fly_into = entryguide.compare_laws if report else entryguide.run_campaign
    c = fly_into(out, config=config, runs=runs, laws=laws, seed=seed, workers=OPTS.workers)
    _FLOWN[name] = Flown(name, cli, c, time.perf_counter() - t0, False)
    return _FLOWN[name]


def header(page: str, title: str, flown: list[Flown], extra: str = "") -> str:
    now = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    runs_opt = f" --runs {OPTS.runs}" if OPTS.runs != 1000 else ""
    lines = ["<!-- generated by scripts/make_docs.py; do not edit by hand: edit the script and run it -->",
             f"# {title}", "",
             f"Regenerate: `python scripts/make_docs.py --page {page}{runs_opt}`. "
             f"Generated on {now} by entryguide {entryguide.__version__} (git {git_revision()}).", "",
             "Campaigns on this page:", ""]
    lines += [f"* {f.provenance()}" for f in flown]
    lines += ["", "Statistics are over the runs with status `ok`; km unless a unit is given. " + CAVEAT_DOWNRANGE]
    if extra:
        lines += ["", extra]
    return "\n".join(lines) + "\n"


def status_sentence(f: Flown) -> str:
    s = f.campaign.summary
    d = s[s["quantity"] == "downrange_error_km"]
    bad = d[d["n_ok"] < d["n_runs"]]
    if bad.empty:
        return f"Every run of every law ended with status `ok` ({int(d['n_runs'].iloc[0])} per law)."
    parts = [f"`{r.law}` {int(r.n_ok)}/{int(r.n_runs)}" for r in bad.itertuples()]
    return "Runs with status `ok` (the rest are excluded from the statistics): " + ", ".join(parts) + "."


def report_section(folder: Path, title_prefix: str) -> str:
    """The section of the campaign's report.md whose heading starts with ``title_prefix``, without figures."""
    text = (folder / "report.md").read_text()
    parts = re.split(r"(?m)^## ", text)
    for p in parts[1:]:
        if p.startswith(title_prefix):
            body = p.split("\n", 1)[1]
            lines = [ln for ln in body.splitlines() if not ln.startswith("![") and not re.match(r"^\*.*\*$", ln)]
            return re.sub(r"\n{3,}", "\n\n", "\n".join(lines)).strip() + "\n"
    raise SystemExit(f"report.md in {folder} has no section '{title_prefix}': the report changed; update "
                     "scripts/make_docs.py")


def paper_table3() -> dict:
    """The paper's Table 3, as the study holds it."""
    from entryguide.studies.yan2019.table3 import PAPER_TABLE3

    return PAPER_TABLE3


def write(page: str, text: str) -> None:
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{page}.md"
    path.write_text(text.rstrip() + "\n")
    print(f"[make_docs] wrote {path.relative_to(ROOT)}", flush=True)


def per_law_table(f: Flown, laws: list[str], columns: list[tuple[str, str, str, int]]) -> str:
    labels = law_labels()
    rows = []
    for law in laws:
        rows.append([labels.get(law, law)] + [fmt(f.stat(law, q, k), nd) for _, q, k, nd in columns])
    return table(["law"] + [c[0] for c in columns], rows)


# ---------------------------------------------------------------- pages

def page_paper() -> None:
    runs = OPTS.runs
    f = fly("paper", f"entryguide compare-laws --runs {runs}", runs=runs, laws=["nussbaum", "hgogl"], report=True)
    folder = f.campaign.folder
    paper = paper_table3()
    laws = ["nussbaum", "hgogl"]
    rows = []
    stats = [("Minimum", "min"), ("Maximum", "max"), ("Average", "mean"), ("Standard deviation", "std")]
    for label, key in stats:
        rows.append([label] + [fmt(f.stat(law, q, key), 4) for q in ("downrange_error_km", "altitude_error_km")
                               for law in laws])
    for label, key in stats:
        rows.append([f"{label} of \\|error\\|"] + [fmt(f.stat(law, q, key), 4) for q in
                                                  ("abs_downrange_error_km", "abs_altitude_error_km") for law in laws])
    for label, key in stats:
        rows.append([f"*Paper: {label}*"] + [str(paper[(law, q)][key]) for q in
                                             ("downrange_error_km", "altitude_error_km") for law in laws])
    t3 = table(["", "downrange, nussbaum", "downrange, HGOGL", "altitude, nussbaum", "altitude, HGOGL"], rows)

    r = f.runs()
    ok = r[r["status"] == "ok"]
    nu = ok[ok["law"] == "nussbaum"].set_index("run")
    hg = ok[ok["law"] == "hgogl"].set_index("run")
    both = nu.index.intersection(hg.index)
    better_dr = float((nu.loc[both, "downrange_error_km"].abs() < hg.loc[both, "downrange_error_km"].abs()).mean())
    better_h = float((nu.loc[both, "altitude_error_km"].abs() < hg.loc[both, "altitude_error_km"].abs()).mean())
    sd_nu, sd_hg = f.stat("nussbaum", "downrange_error_km", "std"), f.stat("hgogl", "downrange_error_km", "std")
    ph_nu, ph_hg = f.stat("nussbaum", "altitude_error_km", "std"), f.stat("hgogl", "altitude_error_km", "std")
    paper_sd = paper[("nussbaum", "downrange_error_km")]["std"], paper[("hgogl", "downrange_error_km")]["std"]
    ratio = sd_nu / paper_sd[0]
    read = (f"On these draws the paper's law has the {'smaller' if sd_nu < sd_hg else 'larger'} downrange spread "
            f"(std {fmt(sd_nu)} against {fmt(sd_hg)} km; smaller \\|downrange error\\| in {pct(better_dr)} of the "
            f"{len(both)} paired runs) and the {'smaller' if ph_nu < ph_hg else 'larger'} altitude spread (std "
            f"{fmt(ph_nu, 3)} against {fmt(ph_hg, 3)} km; smaller \\|altitude error\\| in {pct(better_h)}). "
            f"Its downrange std is {ratio:.1f} times the paper's ({paper_sd[0]} km); *What bounds the miss* "
            "below shows how much of that no drag-tracking law can remove.")
    pa = [paper[(law, "altitude_error_km")] for law in laws]
    minima = (f"The paper's altitude minima ({pa[0]['min']} and {pa[1]['min']} km, against means of {pa[0]['mean']} "
              f"and {pa[1]['mean']} km) look like statistics of \\|error\\|, its HGOGL downrange minimum "
              f"({paper[('hgogl', 'downrange_error_km')]['min']} km) is signed, so ours are given both ways.")

    sens = entryguide.analyse_sensitivity(folder)
    srows = []
    for law in laws:
        for out in ("downrange", "altitude"):
            s = sens[(sens["law"] == law) & (sens["output"] == out)].sort_values("correlation_ratio", ascending=False)
            top = ", ".join(f"{x.input} {x.correlation_ratio:.2f}" for x in s.head(3).itertuples())
            srows.append([law, out, fmt(float(s["linear_r2"].iloc[0])), top])
    stab = table(["law", "error", "linear R^2", "largest correlation ratios (share of the variance an input explains alone)"],
                 srows, ["---", "---", "---:", "---"])
    s = sens[(sens["law"] == "nussbaum") & (sens["output"] == "downrange")].sort_values("correlation_ratio",
                                                                                       ascending=False)
    first, second = s.iloc[0], s.iloc[1]
    sens_read = (f"For the paper's law, `{first.input}` alone explains {pct(first.correlation_ratio, 0)} of the "
                 f"downrange variance and `{second.input}` {pct(second.correlation_ratio, 0)}.")

    # HGOGL at stiffer gains: does a smaller downrange std mean a smaller miss?
    stiff_cfg = WORK / "hgogl-stiff.toml"
    stiff_cfg.write_text("# HGOGL at stiffer gains (scripts/make_docs.py)\n[hgogl]\nk1_per_s2 = 1.0\nk2_per_s = 1.5\n")
    stiff = fly("hgogl-stiff", f"entryguide montecarlo --law hgogl --config runs/docs/hgogl-stiff.toml --runs {runs}",
                runs=runs, laws=["hgogl"], config=stiff_cfg)
    sr = stiff.runs()
    p95 = lambda frame, law: float(frame.loc[(frame["law"] == law) & (frame["status"] == "ok"),
                                             "downrange_error_km"].abs().quantile(0.95))
    rows = [["hgogl, default gains"] +
            [fmt(f.stat("hgogl", q, k)) for q, k in (("downrange_error_km", "mean"), ("downrange_error_km", "std"),
                                                       ("abs_downrange_error_km", "mean"))] + [fmt(p95(r, "hgogl"))],
            ["hgogl, k1 1.0 1/s^2, k2 1.5 1/s"] +
            [fmt(stiff.stat("hgogl", q, k)) for q, k in (("downrange_error_km", "mean"), ("downrange_error_km", "std"),
                                                           ("abs_downrange_error_km", "mean"))] + [fmt(p95(sr, "hgogl"))],
            ["nussbaum, default gains"] +
            [fmt(f.stat("nussbaum", q, k)) for q, k in (("downrange_error_km", "mean"), ("downrange_error_km", "std"),
                                                          ("abs_downrange_error_km", "mean"))] + [fmt(p95(r, "nussbaum"))]]
    d_std = stiff.stat("hgogl", "downrange_error_km", "std") - f.stat("hgogl", "downrange_error_km", "std")
    d_abs = stiff.stat("hgogl", "abs_downrange_error_km", "mean") - f.stat("hgogl", "abs_downrange_error_km", "mean")
    d_mean = stiff.stat("hgogl", "downrange_error_km", "mean") - f.stat("hgogl", "downrange_error_km", "mean")
    stiff_text = ("The same draws flown by HGOGL at stiffer gains (`[hgogl] k1_per_s2 = 1.0`, `k2_per_s = 1.5`; the "
                  "equal tuning below searches gains systematically), km:\n\n"
                  + table(["", "downrange mean", "std", "mean \\|error\\|", "p95 \\|error\\|"], rows) + "\n\n"
                  f"The stiffer gains change HGOGL's downrange std by {fmt(d_std)} km, its mean by {fmt(d_mean)} km and "
                  f"its mean \\|downrange error\\| by {fmt(d_abs)} km"
                  + (": the std alone overstates the gain, because the mean shifts." if d_std < 0 and d_abs > d_std
                     else ".") + "\n")
    text = header("paper", "The paper's comparison: Table 3 on the default campaign", [f, stiff],
                  "The default configuration is the paper's set-up (`configs/paper.toml`): the Table 2 dispersions "
                  "as constant plant factors, the continuous loop, the paper's two laws. `nussbaum` is the paper's "
                  "proposed law, `hgogl` the earlier law it is compared with ([laws](../laws/index.md)). The "
                  "sections after Table 3 are copied from the campaign's `report.md` (written by "
                  "`entryguide compare-laws`), so their sentences are the report's own, computed from the same runs.")
    text += f"\n## Table 3\n\n{minima}\n\n{t3}\n\n{status_sentence(f)} {read}\n"
    text += f"\n## Which factor drives the miss\n\n{stab}\n\n{sens_read}\n"
    text += f"\n## HGOGL at stiffer gains\n\n{stiff_text}"
    for title, prefixes in (("Paired differences", ("Paired differences",)), ("What bounds the miss", ("What bounds",)),
                            ("Ablation", ("Ablation",)),
                            ("Equal tuning", ("Equal tuning: every", "Equal tuning: the comparison")),
                            ("The paper's claims against this campaign", ("The paper's claims",))):
        text += f"\n## {title}\n\n" + "\n".join(report_section(folder, prefix) for prefix in prefixes)
    write("paper", text)


def excess_sentences(f: Flown) -> list[str]:
    """Generated reading of a campaign of every law: observer vs true rate, range controllers, fnpeg caveat."""
    out = []
    laws = f.manifest["laws"]
    if "state-feedback" in laws and "nussbaum" in laws:
        keys = [("downrange_error_km", "mean"), ("downrange_error_km", "std"), ("abs_downrange_error_km", "median"),
                ("abs_downrange_error_km", "p99"), ("downrange_excess_km", "median"), ("downrange_excess_km", "p99")]
        d = max(abs(f.stat("state-feedback", q, k) - f.stat("nussbaum", q, k)) for q, k in keys)
        verdict = ("so here the observer costs the paper's law little against the true drag rate"
                   if d < 0.1 * f.stat("nussbaum", "downrange_error_km", "std") else
                   "so here the true drag rate is worth that much to the paper's law")
        out.append(f"`state-feedback` (the paper's virtual control with the true drag rate, an idealisation) and "
                   f"`nussbaum` (the same with the observer) differ by at most {fmt(d)} km in downrange mean, std, "
                   f"median and p99 of \\|error\\| and of the excess, {verdict}.")
    r = f.runs()
    ok = r[r["status"] == "ok"]
    unreachable = ok[(ok["law"] == laws[0]) & (ok["downrange_bound_km"] != 0)]
    n_short = int((unreachable["downrange_bound_km"] < 0).sum())
    n_over = int((unreachable["downrange_bound_km"] > 0).sum())
    out.append(f"{len(unreachable)} of the {int((ok['law'] == laws[0]).sum())} draws cannot reach the target "
               f"whatever the bank history (short even flying full lift up from entry: {n_short}; overshooting even "
               f"flying full lift down: {n_over}); the excess is the miss beyond that bound.")
    for law in ("apollo", "fnpeg"):
        if law not in laws:
            continue
        x = ok[ok["law"] == law]
        big = x[x["downrange_excess_km"] > 1.0]
        s = (f"`{law}` (range control): excess median {fmt(f.stat(law, 'downrange_excess_km', 'median'), 3)} km, "
             f"p99 {fmt(f.stat(law, 'downrange_excess_km', 'p99'))} km; {len(big)} runs have an excess above 1 km")
        if len(big):
            short = int((big["downrange_error_km"] < 0).sum())
            lod = (big["cl_factor"] / big["cd_factor"])
            lod_all = (x["cl_factor"] / x["cd_factor"])
            s += (f", {short} of them short of the target; their C_L/C_D factor is at most {lod.max():.2f} "
                  f"(median {lod.median():.2f}, against a median of {lod_all.median():.2f} over all draws)")
        if law == "apollo" and "open-loop" in laws:
            a, o = f.stat(law, "altitude_error_km", "std"), f.stat("open-loop", "altitude_error_km", "std")
            s += (f"; its altitude std is {fmt(a, 3)} km against {fmt(o, 3)} km for the reference bank flown open "
                  "loop on the same draws" + (", so its range control does not hold the altitude at V_f any better "
                                             "than no feedback" if a >= o else ""))
        out.append(s + ".")
    if "fnpeg" in laws:
        out.append(CAVEAT_FNPEG)
    return out


STD_COLUMNS = [("downrange mean", "downrange_error_km", "mean", 2), ("std", "downrange_error_km", "std", 2),
               ("\\|dr\\| median", "abs_downrange_error_km", "median", 3),
               ("\\|dr\\| p99", "abs_downrange_error_km", "p99", 2),
               ("altitude mean", "altitude_error_km", "mean", 3), ("std", "altitude_error_km", "std", 3),
               ("excess median", "downrange_excess_km", "median", 3), ("excess p99", "downrange_excess_km", "p99", 2),
               ("residual std", "altitude_residual_km", "std", 3)]
LATERAL_COLUMNS = [("\\|crossrange\\| p99", "abs_crossrange_km", "p99", 2), ("reversals median", "reversals", "median", 0)]
TERMS = ("*excess* is the downrange miss beyond the per-draw bound, \\|downrange error\\| - \\|downrange bound\\| "
         "(what a better bank history could still remove); *residual* is the altitude error minus the altitude floor "
         "(the altitude error of an exact drag tracker on that draw). Both bounds: [campaigns](../campaigns.md#what-bounds-the-miss).")


def figure(f: Flown) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from entryguide.report.figures import law_colors

    r = f.runs()
    ok = r[r["status"] == "ok"].sort_values(["law", "run"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    shown = [x for x in ("hgogl", "nussbaum", "apollo", "fnpeg") if x in f.manifest["laws"]]
    colors = law_colors(("nussbaum", "hgogl", "apollo", "fnpeg"))  # the reports' colours of these four laws
    for law in shown:
        x = ok[ok["law"] == law]
        axes[0].scatter(x["downrange_error_km"], x["altitude_error_km"], s=5, alpha=0.5, color=colors[law], label=law)
    axes[0].set_xlabel("downrange error (km, track length flown - 723.32 km)")
    axes[0].set_ylabel("altitude error at V_f (km)")
    axes[0].axhline(0, color="0.7", lw=0.8)
    axes[0].axvline(0, color="0.7", lw=0.8)
    axes[0].legend(markerscale=3, loc="lower left")
    axes[0].set_title(f"{f.manifest['runs']} Table 2 draws, every law on the same draws")
    data = [np.sort(ok.loc[ok["law"] == law, "downrange_excess_km"].to_numpy()) for law in shown]
    for law, d in zip(shown, data):
        axes[1].plot(d, np.linspace(0, 1, len(d), endpoint=False), color=colors[law], label=law)
    axes[1].set_xscale("symlog", linthresh=0.01)
    axes[1].set_xlabel("downrange miss beyond the per-draw bound (km, symlog)")
    axes[1].set_ylabel("share of runs")
    axes[1].set_title("what a better bank history could still remove")
    axes[1].legend(loc="lower right")
    axes[1].grid(alpha=0.3)
    FIGURES.mkdir(parents=True, exist_ok=True)
    path = FIGURES / "campaign.png"
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)
    print(f"[make_docs] wrote {path.relative_to(ROOT)}", flush=True)


def page_all_laws() -> None:
    laws = all_laws()
    f = fly("all-laws", f"entryguide montecarlo --law all --runs {OPTS.runs}", runs=OPTS.runs, laws=laws)
    text = header("all-laws", "Every law on the default campaign", [f],
                  "The paper's set-up (Table 2 factors, continuous loop, no actuator, no reversals) flown by every "
                  "law `entryguide laws` lists, on the same draws. The figure "
                  "[`docs/figures/campaign.png`](../figures/campaign.png) is drawn from this campaign.")
    text += f"\n{per_law_table(f, laws, STD_COLUMNS)}\n\n{TERMS}\n\n{status_sentence(f)}\n\n"
    text += "\n\n".join(excess_sentences(f)) + "\n"
    text += "\n![Downrange against altitude error, and the downrange miss beyond the bound](../figures/campaign.png)\n"
    write("all-laws", text)
    figure(f)


def _flight_overlay(sections: tuple[str, ...], name: str) -> Path:
    """A config with some sections of configs/flight.toml (their text copied), the rest the defaults."""
    text = (ROOT / "configs" / "flight.toml").read_text()
    blocks = re.split(r"(?m)^(?=\[)", text)
    keep = [b for b in blocks if b.startswith("[") and b[1:].split("]")[0] in sections]
    path = WORK / f"{name}.toml"
    WORK.mkdir(parents=True, exist_ok=True)
    path.write_text(f"# configs/flight.toml's {', '.join(sections)} only (scripts/make_docs.py)\n" + "".join(keep))
    return path


def page_flight() -> None:
    laws = all_laws()
    runs = OPTS.runs
    cfg = ROOT / "configs" / "flight.toml"
    f = fly("flight", f"entryguide compare-laws --law all --config configs/flight.toml --runs {runs}", runs=runs,
            laws=laws, config=cfg, report=True)
    ideal = fly("all-laws", f"entryguide montecarlo --law all --runs {runs}", runs=runs, laws=laws)
    parts_laws = ["nussbaum", "hgogl", "apollo", "fnpeg"]
    parts = {"1 s cycle only": ("guidance",), "actuator only": ("actuator",), "reversals only": ("lateral",)}
    part_runs = {}
    for label, sections in parts.items():
        name = "flight-" + sections[0]
        cfgp = _flight_overlay(sections, name)
        part_runs[label] = fly(name, f"entryguide montecarlo --config runs/docs/{name}.toml --law "
                                     f"{' --law '.join(parts_laws)} --runs {runs}", runs=runs, laws=parts_laws,
                               config=cfgp)
    text = header("flight", "The flight-like loop (`configs/flight.toml`)", [f, ideal, *part_runs.values()],
                  "`configs/flight.toml`: guidance at 1 Hz (command held over the cycle), the MSL-class bank "
                  "actuator (20 deg/s, 5 deg/s^2) and bank reversals; the dispersions and draws are the default "
                  "campaign's, so every row pairs with the same row of [all-laws](all-laws.md). The configs of "
                  "the breakdown hold one section of `flight.toml` each (`[guidance]`, `[actuator]` or "
                  "`[lateral]`), written by the script into `runs/docs/`.")
    text += f"\n{per_law_table(f, laws, STD_COLUMNS + LATERAL_COLUMNS)}\n\n{TERMS}\n\n{status_sentence(f)}\n"
    text += "\n" + flight_tuning_text(f)
    # what realism costs: the same draws in the ideal loop, and one part of the loop at a time
    rows = []
    for law in laws:
        rows.append([law_labels()[law], fmt(ideal.stat(law, "downrange_error_km", "mean")),
                     fmt(f.stat(law, "downrange_error_km", "mean")),
                     fmt(f.stat(law, "downrange_error_km", "mean") - ideal.stat(law, "downrange_error_km", "mean"))]
                    + [fmt(p.stat(law, "downrange_error_km", "mean")) if law in parts_laws else "-"
                       for p in part_runs.values()])
    text += "\n## What realism costs\n\nMean downrange error (km) on the same draws:\n\n"
    text += table(["law", "ideal loop", "flight.toml", "change", *parts.keys()], rows) + "\n\n"
    changes = {law: f.stat(law, "downrange_error_km", "mean") - ideal.stat(law, "downrange_error_km", "mean")
               for law in laws}
    trackers = [x for x in ("hgogl", "nussbaum", "pd-drag", "state-feedback", "eso") if x in laws]
    ranged = [x for x in ("apollo", "fnpeg") if x in laws]
    tr = [changes[x] for x in trackers]
    rg = [abs(changes[x]) for x in ranged]
    sent = (f"The drag trackers ({', '.join(trackers)}) change their mean downrange error by {fmt(min(tr))} to "
            f"{fmt(max(tr))} km in the flight-like loop; the range-controlling laws ({', '.join(ranged)}) by at most "
            f"{fmt(max(rg))} km in magnitude.")
    alone = {label: p.stat("nussbaum", "downrange_error_km", "mean") - ideal.stat("nussbaum", "downrange_error_km", "mean")
             for label, p in part_runs.items()}
    worst = min(alone, key=alone.get)
    sent += (f" For `nussbaum` the single part that moves the mean most is the {worst.replace(' only', '')} "
             f"({fmt(alone[worst])} km alone; " + ", ".join(f"{k.replace(' only', '')} alone {fmt(v)} km"
                                                            for k, v in alone.items() if k != worst) + ").")
    text += sent + "\n\n" + tuned_realism_text(f)
    p99 = max(f.stat(x, "abs_crossrange_km", "p99") for x in laws if x != "open-loop")
    rev = [f.stat(x, "reversals", "median") for x in laws if x != "open-loop"]
    text += (f"\nWith reversals, the 99th percentile of \\|crossrange\\| at V_f is at most {fmt(p99)} km for every "
             f"closed-loop law, with a median of {rev and int(min(rev))} to {rev and int(max(rev))} reversals "
             "(the paper's loop has no reversals: its crossrange is not controlled).\n")
    text += "\n" + "\n\n".join(excess_sentences(f)) + "\n"
    write("flight", text)


def _miss(values) -> tuple[float, float]:
    """(mean, 95th percentile) of |downrange error| over the values given (runs with status ok), km."""
    a = np.abs(np.asarray(values, dtype=float))
    return float(np.mean(a)), float(np.percentile(a, 95))


def _ok(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[frame["status"] == "ok"]


def _tunings(f: Flown):
    """The compare-laws folder's equal tuning in its own loop and in the ideal loop (entryguide.comparison.tuning), and the
    ideal loop at default gains (entryguide.comparison.extras), all stored by the campaign's extras."""
    from entryguide.comparison.extras import IDEAL_LOOP
    from entryguide.comparison.tuning import TUNING, TUNING_IDEAL_LOOP, load_tuning
    from entryguide.comparison.variants import load_variants

    folder = f.campaign.folder
    here, there, ideal = load_tuning(folder, TUNING), load_tuning(folder, TUNING_IDEAL_LOOP), load_variants(folder,
                                                                                                          IDEAL_LOOP)
    if here is None or there is None or ideal is None:
        raise SystemExit(f"{folder} holds no equal tuning: compare-laws changed; update scripts/make_docs.py")
    return here, there, ideal[0]


def flight_tuning_text(f: Flown) -> str:
    """## Equal tuning in the flight loop: each tunable law at default and tuned gains, generated sentences."""
    here, _, _ = _tunings(f)
    result, flown = here[0], here[1]
    runs = f.runs()
    labels = law_labels()
    rows, moved = [], {}
    for law in result.laws:
        c = result.chosen(law)
        d_mean, d_p95 = _miss(_ok(runs[(runs["law"] == law) & runs["run"].isin(flown["run"])])["downrange_error_km"])
        t = _ok(flown[flown["variant"] == f"tuned_{law}"])
        t_mean, t_p95 = _miss(t["downrange_error_km"]) if c is not None else (math.nan, math.nan)
        moved[law] = (d_mean, t_mean, d_p95, t_p95)
        edge = result.on_edge(law)
        rows.append([labels[law], result.default(law).describe(), "none feasible" if c is None else c.describe(),
                     f"m = {c.bandwidth_factor:.3g}, r = {c.second_factor:.3g}" + (f", q = {c.observer_factor:.3g}"
                                                                                  if result.refined(law) else "")
                     + (f" (edge: {', '.join(edge)})" if edge else ""),
                     fmt(d_mean), fmt(t_mean), fmt(d_p95), fmt(t_p95)])
    n_eval = flown["run"].nunique()
    text = ("## Equal tuning in the flight loop\n\n"
            f"The same campaign's equal tuning (`compare-laws` tunes every flown law with tuning knobs, in the loop "
            f"the campaign flies: [campaigns](../campaigns.md#equal-tuning)): {result.runs} tuning draws of seed "
            f"{result.seed}, not the evaluation draws; {result.grid.describe()}. The tuned gains flown on the "
            f"{n_eval} evaluation draws, mean and 95th percentile of \\|downrange error\\| (km; the objective was "
            "the p95 on the tuning draws):\n\n")
    text += table(["law", "default gains", "tuned gains", "grid point", "mean \\|dr\\| default", "tuned",
                   "p95 default", "tuned"], rows, ["---", "---", "---", "---", "---:", "---:", "---:", "---:"]) + "\n\n"
    better = [law for law, (d, t, _, _) in moved.items() if t < d]
    edges = [law for law in result.laws if "bandwidth" in result.on_edge(law)]
    low = [law for law in result.laws if result.chosen(law) is not None and result.chosen(law).bandwidth_factor < 1]
    text += (f"Tuned for this loop, {len(better)} of the {len(moved)} tuned laws lower their mean \\|downrange error\\| "
             "on the evaluation draws (" + ", ".join(f"`{law}` {fmt(d)} to {fmt(t)} km" for law, (d, t, _, _) in
                                                    moved.items()) + "). ")
    if low:
        sat = {law: (float(_ok(runs[(runs["law"] == law) & runs["run"].isin(flown["run"])])["saturation_time_s"].mean()),
                     float(_ok(flown[flown["variant"] == f"tuned_{law}"])["saturation_time_s"].mean())) for law in low}
        text += (f"{len(low)} of them chose a lower bandwidth than the default (m < 1), and their mean time in "
                 "saturation goes from " + ", ".join(f"{fmt(a, 1)} to {fmt(b, 1)} s (`{law}`)"
                                                    for law, (a, b) in sat.items()) + ". ")
    if edges:
        text += (f"The choice of {', '.join('`' + x + '`' for x in edges)} lies on the edge of the grid in bandwidth: "
                 "the best gains in this loop may lie beyond it (the default grid was laid out around the paper's "
                 "loop; `python scripts/tune_gains.py --config configs/flight.toml --grid large` searches the paper's "
                 "two laws down to m = 0.296).")
    return text.rstrip() + "\n"


def tuned_realism_text(f: Flown) -> str:
    """What realism costs at default and at tuned gains: each law tuned in each loop, on the same draws."""
    here, there, ideal = _tunings(f)
    runs = f.runs()
    labels = law_labels()
    rows, cost = [], {}
    for law in here[0].laws:
        flight_rows = runs[(runs["law"] == law) & runs["run"].isin(ideal["run"])]
        d_ideal, d_flight = _miss(_ok(ideal[ideal["variant"] == law])["downrange_error_km"]), \
            _miss(_ok(flight_rows)["downrange_error_km"])
        t_ideal = _miss(_ok(there[1][there[1]["variant"] == f"tuned_{law}"])["downrange_error_km"])
        t_flight = _miss(_ok(here[1][here[1]["variant"] == f"tuned_{law}"])["downrange_error_km"])
        cost[law] = (d_flight[0] - d_ideal[0], t_flight[0] - t_ideal[0])
        rows.append([labels[law], fmt(d_ideal[0]), fmt(d_flight[0]), fmt(cost[law][0]), fmt(t_ideal[0]),
                     fmt(t_flight[0]), fmt(cost[law][1])])
    text = ("At default and at tuned gains: each law tuned for each loop on its own (the same search once in the ideal "
            "loop and once in the flight loop, on the same tuning draws), then flown in that loop on the same "
            f"{ideal['run'].nunique()} evaluation draws; mean \\|downrange error\\| (km) of `compare-laws` through "
            "`configs/flight.toml`:\n\n")
    text += table(["law", "default: ideal loop", "flight.toml", "cost", "tuned: ideal loop", "flight.toml", "cost"],
                  rows) + "\n\n"
    gains = [[labels[law], here[0].chosen(law).describe() if here[0].chosen(law) else "none feasible",
              there[0].chosen(law).describe() if there[0].chosen(law) else "none feasible"] for law in here[0].laws]
    text += table(["law", "tuned in the flight loop", "tuned in the ideal loop"], gains, ["---", "---", "---"]) + "\n\n"
    text += ("Realism costs the tuned laws " + ", ".join(f"`{law}` {fmt(d)} km" for law, (d, _) in cost.items())
             + " of mean \\|downrange error\\| at the default gains and "
             + ", ".join(f"{fmt(t)} km" for _, (_, t) in cost.items()) + " with each loop's own tuned gains")
    removed = [f"`{law}` " + ("all of it" if t <= 0 else pct(1.0 - t / d, 0)) for law, (d, t) in cost.items() if d > 0]
    if removed:
        text += ("; of the cost at default gains, tuning for the loop removes (" + ", ".join(removed) + ") a part "
                 "that belonged to the gains, not to the loop")
    return text + ".\n"


def page_realistic() -> None:
    laws = all_laws()
    runs = OPTS.runs_realistic or OPTS.runs
    f = fly("realistic", f"entryguide montecarlo --law all --config configs/mars-realistic-fixed-vf.toml --runs {runs}",
            runs=runs, laws=laws, config=ROOT / "configs" / "mars-realistic-fixed-vf.toml")
    table2 = None
    try:
        table2 = fly("all-laws", f"entryguide montecarlo --law all --runs {OPTS.runs}", runs=OPTS.runs, laws=laws)
    except entryguide.Error:
        pass
    text = header("realistic", "Dispersions beyond Table 2 (`configs/mars-realistic-fixed-vf.toml`)",
                  [f] + ([table2] if table2 else []),
                  "`configs/mars-realistic-fixed-vf.toml` is an uncertainty set in the style of published Mars EDL studies "
                  "(C_D, C_L 5 %, rho0 6.7 %, hs 0.67 %, entry flight-path angle and azimuth; a Gauss-Markov density "
                  "shape; accelerometer and navigation errors) flown through the flight-like loop; the file cites "
                  "where each value comes from and which are assumed ([campaigns](../campaigns.md)).")
    text += f"\n{per_law_table(f, laws, STD_COLUMNS + LATERAL_COLUMNS)}\n\n{TERMS}\n\n{status_sentence(f)}\n"
    r = f.runs()
    first = r[r["law"] == laws[0]]
    n_unreach = int((first["downrange_bound_km"] != 0).sum())
    floor = f.stat(laws[0], "altitude_floor_km", "std")
    s = (f"\n{n_unreach} of the {len(first)} draws cannot reach the target whatever the bank history"
         + (" (the whole miss is the loop's and the laws')" if n_unreach == 0 else "") + ". ")
    s += f"The altitude floor has a standard deviation of {fmt(floor)} km here"
    if table2:
        floor2 = table2.stat(laws[0], "altitude_floor_km", "std")
        s += (f", against {fmt(floor2)} km on Table 2's draws, so the altitude errors say "
              f"{'more' if floor < floor2 else 'less'} about tracking here than there")
    s += "."
    if table2:
        for law in ("apollo", "fnpeg"):
            if law in laws:
                s += (f" `{law}`'s excess p99 is {fmt(f.stat(law, 'downrange_excess_km', 'p99'))} km here against "
                      f"{fmt(table2.stat(law, 'downrange_excess_km', 'p99'))} km on Table 2's draws.")
    text += s + "\n\n" + CAVEAT_FNPEG.replace("such as Table 2's ", "") + (
        " Here the density has a shape the predictor does not model (Gauss-Markov) and the sensed accelerations "
        "carry errors, so this page is the fairer test of it.\n")
    write("realistic", text)


def page_gauss_markov() -> None:
    laws = all_laws()
    runs = OPTS.runs
    f = fly("gauss-markov", f"entryguide montecarlo --law all --config configs/gauss-markov.toml --runs {runs}",
            runs=runs, laws=laws, config=ROOT / "configs" / "gauss-markov.toml")
    table2 = fly("all-laws", f"entryguide montecarlo --law all --runs {OPTS.runs}", runs=OPTS.runs, laws=laws)
    text = header("gauss-markov", "Table 2 with a density shape (`configs/gauss-markov.toml`)", [f, table2],
                  "`configs/gauss-markov.toml` is the paper's campaign (Table 2 factors, its continuous loop) with a "
                  "Gauss-Markov density perturbation in altitude on top of the constant density factor (10 % "
                  "1-sigma, 10 km correlation length): a density error no constant ratio represents. The draws "
                  "of the four Table 2 factors are those of [all-laws](all-laws.md), run for run.")
    text += f"\n{per_law_table(f, laws, STD_COLUMNS)}\n\n{TERMS}\n\n{status_sentence(f)}\n\n"
    rows = [[law_labels()[law]] + [fmt(x.stat(law, "downrange_excess_km", q)) for x in (table2, f)
                                   for q in ("median", "p99")] for law in laws]
    text += ("## The excess over the bound, with and without the density shape\n\n"
             "Downrange miss beyond the per-draw physical bound (km), on the same Table 2 draws:\n\n")
    text += table(["law", "Table 2 median", "Table 2 p99", "with the shape: median", "with the shape: p99"], rows)
    text += "\n\n" + "\n\n".join(excess_sentences(f)) + "\n\n"
    sent = []
    for law in ("apollo", "fnpeg"):
        if law in laws:
            sent.append(f"`{law}`'s excess median / p99 is {fmt(f.stat(law, 'downrange_excess_km', 'median'))} / "
                        f"{fmt(f.stat(law, 'downrange_excess_km', 'p99'))} km with the density shape, against "
                        f"{fmt(table2.stat(law, 'downrange_excess_km', 'median'))} / "
                        f"{fmt(table2.stat(law, 'downrange_excess_km', 'p99'))} km on Table 2's draws alone.")
    text += " ".join(sent) + (" With the density shape `fnpeg`'s model (above) is wrong in a way its two constant "
                              "ratios cannot absorb; the change of its excess between the two columns measures what "
                              "that costs.\n")
    write("gauss-markov", text)


def page_sensitivity() -> None:
    n = OPTS.sobol_n
    cfg_src = (ROOT / "configs" / "mars-realistic-fixed-vf.toml").read_text()
    WORK.mkdir(parents=True, exist_ok=True)
    # the number of draw dimensions D: the error of a wrong run count names the counts that fit
    dims = None
    probe = WORK / "sobol-probe.toml"
    probe.write_text(cfg_src + '\n[montecarlo]\nsampling = "saltelli"\nruns = 3\n')
    try:
        entryguide.run_campaign(WORK / "sobol-probe", config=probe, laws=["nussbaum"])
    except entryguide.Error as exc:
        m = re.search(r"over (\d+) inputs", str(exc))
        if m:
            dims = int(m.group(1))
        else:
            raise SystemExit(f"cannot tell the draw dimensions from: {exc}")
    finally:
        shutil.rmtree(WORK / "sobol-probe", ignore_errors=True)
    runs = n * (dims + 2)
    cfg = WORK / "sobol.toml"
    cfg.write_text(cfg_src + f'\n[montecarlo]\nsampling = "saltelli"\nruns = {runs}\n')
    laws = ["nussbaum", "hgogl"]
    f = fly("sobol", "(cat configs/mars-realistic-fixed-vf.toml; printf '\\n[montecarlo]\\nsampling = \"saltelli\"\\nruns = "
                     f"{runs}\\n') > sobol.toml && entryguide montecarlo --config sobol.toml --out runs/sobol && "
                     "entryguide sensitivity runs/sobol", runs=runs, laws=laws, config=cfg)
    sens = entryguide.analyse_sensitivity(f.campaign.folder)
    text = header("sensitivity", "Which dispersion drives the miss: Sobol indices (`configs/mars-realistic-fixed-vf.toml`)",
                  [f], f"A Saltelli design of N = {n} for the {dims} draw dimensions of `configs/mars-realistic-fixed-vf.toml` "
                       f"({runs} runs per law); first-order and total Sobol indices of the downrange error, as shares of "
                       "its variance, with 95 % confidence half-widths (SALib). `--sobol-n` sets N (a power of 2). Inputs are the "
                       "campaign's draw dimensions: `mass`, `density`, `cl`, `cd`, `scale_height` plant factors, "
                       "`entry_*` entry-state offsets, `altitude`, `speed`, `flight_path` navigation errors, `drag_*` and "
                       "`lift_*` accelerometer errors, `noise` the accelerometer noise, `atmosphere` the Gauss-Markov "
                       "density shape ([campaigns](../campaigns.md#dispersions-beyond-table-2)).")
    cols = [c for c in sens.columns]
    s1 = next(c for c in cols if c.lower() in ("s1", "first_order"))
    st = next(c for c in cols if c.lower() in ("st", "total"))
    s1c = next(c for c in cols if c.lower() in ("s1_conf", "first_order_ci95"))
    stc = next(c for c in cols if c.lower() in ("st_conf", "total_ci95"))
    d = sens[sens["output"] == "downrange"]
    pivot = {law: d[d["law"] == law].set_index("input") for law in laws}
    order = pivot["nussbaum"].sort_values(st, ascending=False).index
    rows = [[inp] + [f"{pivot[law].loc[inp, s1]:.2f} +- {pivot[law].loc[inp, s1c]:.2f}" if k == 0 else
                     f"{pivot[law].loc[inp, st]:.2f} +- {pivot[law].loc[inp, stc]:.2f}"
                     for law in laws for k in (0, 1)] for inp in order]
    text += "\n" + table(["input", "nussbaum: first order", "total", "HGOGL: first order", "total"], rows) + "\n"
    widths = d[s1c]
    neg = d[d[s1] < 0]
    top = {law: pivot[law].sort_values(st, ascending=False).index[0] for law in laws}
    first = {law: pivot[law].sort_values(st, ascending=False).index[0] for law in laws}
    same = first["nussbaum"] == first["hgogl"]
    text += ("\nThe largest total index is " + (f"`{first['nussbaum']}` for both laws. " if same else
             f"`{first['nussbaum']}` for nussbaum and `{first['hgogl']}` for HGOGL. "))
    within = int((d[s1].abs() <= d[s1c]).sum())
    text += (f"**At N = {n} the first-order indices are not converged**: their 95 % half-widths reach "
             f"{widths.max():.2f}, {within} of the {len(d)} first-order estimates lie within their half-width of 0, and "
             f"{len(neg)} are negative (an index cannot be; that is the estimator's sampling error). Read the ranking "
             "of the total indices, not the first-order values; a larger N (`--sobol-n 512` or more) narrows the "
             "intervals.\n")
    small = [inp for inp in order if all(pivot[law].loc[inp, st] + pivot[law].loc[inp, stc] < 0.05 for law in laws)]
    if small:
        text += (f"\nInputs whose total index stays below 0.05 (upper end of its interval) for both laws: "
                 f"{', '.join('`' + x + '`' for x in small)}; at the sizes assumed they hardly move the downrange.\n")
    tot = {law: float(pivot[law][s1].sum()) for law in laws}
    text += (f"\nThe first-order estimates sum to {tot['nussbaum']:.2f} (nussbaum) and {tot['hgogl']:.2f} (HGOGL) "
             "against totals that sum to "
             f"{float(pivot['nussbaum'][st].sum()):.2f} and {float(pivot['hgogl'][st].sum()):.2f}: a first-order sum far "
             "below 1 with totals far above it would mean interactions between dispersions carry the variance, but "
             "with intervals this wide the first-order sum is not a reliable measure of that.\n")
    c = sens[sens["output"] == "crossrange"]
    if not c.empty:
        tops = []
        for law in laws:
            x = c[c["law"] == law].sort_values(st, ascending=False).iloc[0]
            tops.append(f"`{x.input}` for {law} (total {x[st]:.2f} +- {x[stc]:.2f})")
        text += "\nFor the crossrange the largest total index is " + " and ".join(tops) + ". "
    text += "`sensitivity.md` in the campaign folder holds the altitude and crossrange tables in full.\n"
    write("sensitivity", text)


def page_end_of_flight() -> None:
    """The end of flight as missions fly it (issue 35): configs/mars-realistic.toml four ways, the moonshot figures."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import end_of_flight as eof  # scripts/, beside this file

    laws = all_laws()
    runs = OPTS.runs
    flown, rows, why = [], [], {}
    for i, case in enumerate(eof.CASES):
        overlay = eof.CASES[case]
        said = "; ".join(f"[{k}] {v}" for k, v in overlay.items()) or "as it is"
        config = eof.case_config(case)
        f = fly(f"end-of-flight-{i}", f"entryguide montecarlo --law all --config configs/mars-realistic.toml "
                f"--runs {runs}, overlay: {said}", runs=runs, laws=laws, config=config)
        flown.append(f)
        rows += eof.case_rows(f.runs(), case, config.setup.targets.deploy)
        why[case] = {law: eof.why_not_in_box(r, config.setup.targets.deploy) for law, r in f.runs().groupby("law")}
    rows.sort(key=lambda r: (laws.index(r["law"]), list(eof.CASES).index(r["case"])))
    text = header("end-of-flight", "The end of flight: velocity against range trigger, navigation on and off", flown,
                  "`configs/mars-realistic.toml` (the range trigger in a 380-450 m/s window, V_f = 423 m/s, "
                  "dead-reckoned navigation from MSL's 2.8 km / 2 m/s entry knowledge) flown four ways on the same "
                  "draws: as it is, with navigation off, and with the velocity trigger (deploy at the known V_f) with "
                  "navigation on and off. The miss is the true deploy point's distance to the target; the navigation "
                  "error the horizontal distance between the navigated and the true position at deploy; the box "
                  "(Mach 1.1-2.2, 250-850 Pa, at least 5 km) is judged with the flown atmosphere's own temperature "
                  "([campaigns](../campaigns.md#end-of-flight)). The box share is over all runs.")
    text += "\n" + eof.table(rows) + "\n\n## The moonshot (issue 35)\n\n" + eof.moonshot(rows) + "\n\n"
    by = {(r["law"], r["case"]): r for r in rows}
    met = [law for law in laws if by[(law, "range, navigation on")]["miss_p99_km"]
           <= eof.NAV_MARGIN * by[(law, "range, navigation on")]["nav_horizontal_p99_km"]]
    best = min(laws, key=lambda law: by[(law, "range, navigation on")]["miss_p99_km"])
    on = by[(best, "range, navigation on")]
    text += (f"The smallest deploy miss with the range trigger and navigation on is `{best}`'s: p99 "
             f"{fmt(on['miss_p99_km'], 3)} km against a horizontal navigation error p99 of "
             f"{fmt(on['nav_horizontal_p99_km'], 3)} km at deploy. (a) is met by "
             + (", ".join(f"`{law}`" for law in met) if met else "no law")
             + ": with them the trigger deploys where the vehicle believes the target is, and what is left is what "
             "it cannot know. (b) is met by construction wherever the range fires inside the window: the trigger "
             "reads the true state, and the crossing is located inside the step. ")
    text += ("(c) is met by no law here. Outside the box, per law with the range trigger and navigation on: "
             + "; ".join(f"`{law}` {why['range, navigation on'][law]}" for law in laws
                         if why["range, navigation on"][law]) + ". ")
    setup = eof.case_config("range, navigation on").setup
    pl, box = setup.planet, setup.targets.deploy
    kelvin = pl.mu_m3s2 / (pl.radius_km * 1e3) ** 2 * pl.scale_height_m / pl.gas_constant_jkgk
    v_mach_max = box.mach_max * math.sqrt(pl.specific_heat_ratio * pl.gas_constant_jkgk * kelvin)
    text += (f"The paper's exponential atmosphere is isothermal at g0 hs / R = {kelvin:.1f} K, where Mach "
             f"{box.mach_max:g} is {v_mach_max:.0f} m/s; at the {setup.targets.speed_final_ms:g} m/s this "
             f"configuration aims for, the reference is designed to {setup.targets.altitude_final_km:g} km (the "
             "highest it reaches there leaves the laws little lift to steer; configs/mars-realistic.toml says "
             "why), and the deploy altitude's scatter is the laws' own (the p01 column). A higher deploy needs a faster "
             "one, whose Mach in this cold atmosphere the box soon refuses; neither this configuration nor another "
             "was tuned on these figures, and the paper's vehicle (L/D 0.18) here keeps no law's runs inside the box "
             "at the 3-sigma share. The drag-tracking laws "
             "fall short of the target and reach the window's low edge first (`window_low`): they track a drag "
             "profile, not the range, and in this loop they are tens of km short already at a fixed V_f "
             "([realistic](realistic.md)).\n")
    write("end-of-flight", text)


def main(argv=None) -> int:
    global OPTS
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--page", action="append", choices=PAGES, help="page to write (repeatable; default: all)")
    ap.add_argument("--runs", type=int, default=1000, help="runs per law of each campaign (default 1000)")
    ap.add_argument("--runs-realistic", type=int, default=None, help="runs of the realistic page (default --runs)")
    ap.add_argument("--sobol-n", type=int, default=128, help="Saltelli N of the sensitivity page (default 128)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--fresh", action="store_true", help="fly every campaign again, reusing none in runs/docs/")
    OPTS = ap.parse_args(argv)
    t0, c0 = time.perf_counter(), time.process_time()
    for page in OPTS.page or PAGES:
        t = time.perf_counter()
        {"paper": page_paper, "all-laws": page_all_laws, "flight": page_flight, "realistic": page_realistic, "gauss-markov": page_gauss_markov,
         "sensitivity": page_sensitivity, "end-of-flight": page_end_of_flight}[page]()
        print(f"[make_docs] {page}: {time.perf_counter() - t:.0f} s", flush=True)
    print(f"[make_docs] total {time.perf_counter() - t0:.0f} s wall, this process {time.process_time() - c0:.0f} s CPU "
          "(workers not counted)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
