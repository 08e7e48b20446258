"""The end of flight as missions fly it (issue 35): velocity against range trigger, navigation on and off.

Flies ``configs/mars-realistic.toml`` (range trigger, dead-reckoned navigation) and three variants of it on the
same draws: navigation off, and the velocity trigger (deploy at the known V_f) with navigation on and off.  Prints,
per law and case, where the parachute deploys against the target (the 99 % ellipse, the p99 of the miss distance
and of the along-track miss), what the vehicle believed (the p99 of the horizontal navigation error at deploy), and
the share of runs inside the deploy box judged with the flown atmosphere's own temperature; then the issue's three
moonshot figures, reached or not.  ``python scripts/make_docs.py --page end-of-flight`` writes the same tables into
docs/results/end-of-flight.md (with the campaigns' provenance); this script prints them.

Usage:  python scripts/end_of_flight.py [--runs 1000] [--law all] [--workers 2]
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

import entryguide
from entryguide.config.parse import load_config
from entryguide.flight.deploy import deploy_ellipse
from entryguide.provenance import describe

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "mars-realistic.toml"
CASES = {  # name: overlay on configs/mars-realistic.toml
    "range, navigation on": {},
    "range, navigation off": {"navigation": {"enabled": False}},
    "velocity, navigation on": {"targets": {"deploy": {"trigger": "velocity"}}},
    "velocity, navigation off": {"targets": {"deploy": {"trigger": "velocity"}}, "navigation": {"enabled": False}},
}
BOX_SHARE = 0.9973  # 3-sigma
NAV_MARGIN = 1.10  # (a): the deploy miss p99 within 10 % of the navigation error's
ALONG_P99_KM = 0.050  # (b)


def p99(x) -> float:
    x = np.asarray(x, float)
    return float(np.percentile(x, 99)) if len(x) else float("nan")


def case_rows(runs: pd.DataFrame, case: str, box) -> list[dict]:
    """Per law of ``runs``: the deploy figures of ``case`` (``box``: its [targets.deploy])."""
    rows = []
    for law, every in runs.groupby("law", sort=False):
        ok = every[every["status"] == "ok"]
        e = deploy_ellipse(ok["along_track_miss_km"], ok["crossrange_km"])
        nav = (np.hypot(ok["nav_along_track_error_km"], ok["nav_crossrange_error_km"])
               if "nav_along_track_error_km" in ok else pd.Series(0.0, index=ok.index))
        rows.append({
            "law": law, "case": case, "runs": len(every), "ok": len(ok),
            "ellipse_km": f"{e['ellipse_semi_major_km']:.2f} x {e['ellipse_semi_minor_km']:.2f}",
            "miss_p99_km": p99(ok["miss_distance_km"]), "along_abs_p99_km": p99(ok["along_track_miss_km"].abs()),
            "nav_horizontal_p99_km": p99(nav), "box_share": float(every["in_deploy_box"].mean()),
            "speed_p01_ms": float(np.percentile(ok["v_final_kms"] * 1e3, 1)),
            "speed_p99_ms": float(np.percentile(ok["v_final_kms"] * 1e3, 99)),
            "mach_p99": p99(ok["mach_final"]), "q_p99_pa": p99(ok["dynamic_pressure_final_pa"]),
            "h_p01_km": float(np.percentile(ok["h_final_km"], 1)),
            "outside_low_h": int((every["h_final_km"] < box.altitude_min_km).sum()),
            "causes": ", ".join(f"{k} {v}" for k, v in every["deploy_cause"].value_counts().items()),
        })
    return rows


def table(rows: list[dict]) -> str:
    head = ["law", "case", "ok", "99 % ellipse (km)", "miss p99 (km)", "abs along p99 (km)",
            "nav error p99, horizontal (km)", "inside the box", "speed p01-p99 (m/s)", "Mach p99", "q p99 (Pa)",
            "h p01 (km)", "below the box's altitude", "deploy causes"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join([
            r["law"], r["case"], f"{r['ok']}/{r['runs']}", r["ellipse_km"], f"{r['miss_p99_km']:.3f}",
            f"{r['along_abs_p99_km']:.3f}", f"{r['nav_horizontal_p99_km']:.3f}", f"{r['box_share'] * 100:.1f} %",
            f"{r['speed_p01_ms']:.0f}-{r['speed_p99_ms']:.0f}", f"{r['mach_p99']:.3f}", f"{r['q_p99_pa']:.0f}",
            f"{r['h_p01_km']:.2f}", str(r["outside_low_h"]), r["causes"]]) + " |")
    return "\n".join(lines)


def moonshot(rows: list[dict]) -> str:
    by = {(r["law"], r["case"]): r for r in rows}
    lines = ["| law | (a) miss p99 / nav error p99, range, nav on (<= 1.10) | (b) abs along p99, range, nav off "
             "(<= 0.050 km) | (c) inside the box, range, nav on / off (>= 99.73 %) |", "|---|---:|---:|---:|"]
    for law in dict.fromkeys(r["law"] for r in rows):
        on, off = by[(law, "range, navigation on")], by[(law, "range, navigation off")]
        ratio = on["miss_p99_km"] / on["nav_horizontal_p99_km"]
        lines.append(f"| {law} | {ratio:.2f} {'met' if ratio <= NAV_MARGIN else 'not met'} | "
                     f"{off['along_abs_p99_km']:.3f} {'met' if off['along_abs_p99_km'] <= ALONG_P99_KM else 'not met'}"
                     f" | {on['box_share'] * 100:.1f} / {off['box_share'] * 100:.1f} % "
                     f"{'met' if min(on['box_share'], off['box_share']) >= BOX_SHARE else 'not met'} |")
    return "\n".join(lines)


def case_config(case: str):
    """The configuration of ``case``: configs/mars-realistic.toml with the case's overlay."""
    return load_config(CONFIG, overlay=CASES[case])


def why_not_in_box(runs: pd.DataFrame, box) -> str:
    """Which limit of the box the runs outside it break (counts over all runs)."""
    ok = runs["status"] == "ok"
    parts = {f"below {box.altitude_min_km:g} km": int((ok & (runs["h_final_km"] < box.altitude_min_km)).sum()),
             f"above {box.dynamic_pressure_max_pa:g} Pa": int((ok & (runs["dynamic_pressure_final_pa"]
                                                                     > box.dynamic_pressure_max_pa)).sum()),
             f"above Mach {box.mach_max:g}": int((ok & (runs["mach_final"] > box.mach_max)).sum()),
             "not ok": int((~ok).sum())}
    return ", ".join(f"{n} {what}" for what, n in parts.items() if n)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--law", action="append", default=None, help="a law, repeatable, or all (default: all)")
    ap.add_argument("--workers", type=int, default=None)
    args = ap.parse_args(argv)
    laws = args.law or ["all"]
    scratch = Path(tempfile.mkdtemp(prefix="end-of-flight-"))
    rows = []
    try:
        for i, case in enumerate(CASES):
            config = case_config(case)
            t0 = time.perf_counter()
            c = entryguide.run_campaign(scratch / f"case{i}", config=config, runs=args.runs, laws=laws,
                                        workers=args.workers)
            print(f"[{case}] {time.perf_counter() - t0:.1f} s, {describe(c.manifest)}", file=sys.stderr)
            rows += case_rows(c.runs, case, config.setup.targets.deploy)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    rows.sort(key=lambda r: (r["law"], list(CASES).index(r["case"])))
    print(table(rows) + "\n\nMoonshot (issue 35):\n\n" + moonshot(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
