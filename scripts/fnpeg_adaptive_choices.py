"""The choices of fnpeg-adaptive's parameters, flown again: each variant on the design seed beside fnpeg.

entryguide/laws/fnpeg_adaptive/README.md says how its parameters were chosen, on seed 7 of
``configs/mars-realistic-fixed-vf.toml`` (never the evaluation seed 20190425): FNPEG's fading memory instead of
none, other correlation lengths, a bank at e_f that centres the miss, and what the law costs where its
assumed shape is absent (no Gauss-Markov shape; a 3 % scale-height dispersion, with the law's default
scale-height prior and with a prior of that 3 %).  Each variant is the configuration with a few keys
set over it (``entryguide.config.parse.load_config``'s overlay), flown in-process on its campaign's draws without the
bound flights; on these configurations every draw is within reach, so |downrange error| is the
excess over the bound.  Prints |downrange error| statistics (km), the mean miss, the median altitude
at V_f and the share of draws in the deploy box; ``--write`` puts the table, headed by its command,
and the sentences that compare the variants into entryguide/laws/fnpeg_adaptive/README.md between its markers.

Usage:  python scripts/fnpeg_adaptive_choices.py [--runs 1000] [--small-runs 300] [--seed 7] [--write]
"""
from __future__ import annotations

import argparse
import datetime as dt
import subprocess
import sys
from pathlib import Path

from entryguide.laws.fnpeg_adaptive import kernels as fnpeg_adaptive

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "mars-realistic-fixed-vf.toml"
PAGE = ROOT / "entryguide" / "laws" / "fnpeg_adaptive" / "README.md"
DEFAULT = {p.name: p.default for p in fnpeg_adaptive.PARAMETERS}  # the law's defaults the sentences name
NO_SHAPE = {"atmosphere": {"perturbation": {"model": "none"}}}
HS_3PCT = {**NO_SHAPE, "dispersions": {"scale_height": {"sigma_pct": 3.0, "low_pct": -9.0, "high_pct": 9.0}}}
#: (key, what is set over the configuration, law, "large" or "small" draws)
VARIANTS = (
    ("fnpeg", {}, "fnpeg", "large"),
    ("default", {}, "fnpeg-adaptive", "large"),
    ("beta 0.8", {"fnpeg-adaptive": {"filter_beta": 0.8}}, "fnpeg-adaptive", "large"),
    ("correlation 5", {"fnpeg-adaptive": {"correlation_km": 5.0}}, "fnpeg-adaptive", "large"),
    ("correlation 20", {"fnpeg-adaptive": {"correlation_km": 20.0}}, "fnpeg-adaptive", "large"),
    ("bank 65", {"fnpeg-adaptive": {"bank_final_deg": 65.0}}, "fnpeg-adaptive", "large"),
    ("no shape, fnpeg", NO_SHAPE, "fnpeg", "small"),
    ("no shape", NO_SHAPE, "fnpeg-adaptive", "small"),
    ("hs 3 %, fnpeg", HS_3PCT, "fnpeg", "small"),
    ("hs 3 %", HS_3PCT, "fnpeg-adaptive", "small"),
    ("hs 3 %, prior 3 %", {**HS_3PCT, "fnpeg-adaptive": {"scale_height_sigma_pct": 3.0}}, "fnpeg-adaptive", "small"),
)


def describe_overlay(overlay: dict) -> str:
    """``overlay``'s keys by table, ``[table] key = value, ...`` each, or "-"."""
    def leaves(table: dict, path: str):
        for key, value in table.items():
            yield from leaves(value, f"{path}.{key}" if path else key) if isinstance(value, dict) else [(path, key, value)]

    tables: dict[str, list[str]] = {}
    for path, key, value in leaves(overlay, ""):
        tables.setdefault(path, []).append(f"{key} = {value!r}".replace("'", '"'))
    return "; ".join(f"`[{path}] {', '.join(items)}`" for path, items in tables.items()) or "-"


def fly_variant(overlay: dict, law: str, runs: int, seed: int) -> dict:
    """|downrange error| statistics (km) of ``law`` on ``runs`` draws of the configuration with ``overlay``
    set over it (scripts/lookahead_limit.py's statistics: the mean miss, the median altitude at V_f, the
    deploy-box share)."""
    from lookahead_limit import stats  # beside this script

    from entryguide.campaign.plan import campaign_inputs, plan_with
    from entryguide.config.parse import load_config
    from entryguide.flight.simulate import fly_many

    config = plan_with(load_config(CONFIG, overlay=overlay), runs=runs, seed=seed).config
    setup, reference, _, inputs = campaign_inputs(config)
    out, _, _ = fly_many(setup, law, inputs.draws, reference, model=inputs.model)
    return stats(out, setup)


def verdict(a: dict, b: dict) -> str:
    """``a`` against ``b`` in median and p99 of |downrange error|: better, worse, or which where."""
    median, p99 = a["median"] < b["median"], a["p99"] < b["p99"]
    if median == p99:
        return "better" if median else "worse"
    return f"{'better' if median else 'worse'} in median, {'better' if p99 else 'worse'} at p99"


def sentences(s: dict) -> list[str]:
    """What the table says about each choice, from its numbers (km)."""
    def fig(key):
        return f"{s[key]['median']:.3f} / {s[key]['p90']:.3f} / {s[key]['p99']:.3f} km"

    d, b65 = s["default"], s["bank 65"]
    hs_default = verdict(s["hs 3 %"], s["hs 3 %, fnpeg"])
    return [
        f"On these draws this law flies median / p90 / p99 {fig('default')}, FNPEG {fig('fnpeg')}.",
        f"`filter_beta` 0.8 (FNPEG's fading memory) flies {fig('beta 0.8')}: "
        f"{verdict(s['beta 0.8'], d)} than the default {DEFAULT['filter_beta']:g}.",
        f"`correlation_km` 5 and 20 fly median {s['correlation 5']['median']:.3f} and "
        f"{s['correlation 20']['median']:.3f} km (p99 {s['correlation 5']['p99']:.3f} and "
        f"{s['correlation 20']['p99']:.3f} km) against {d['median']:.3f} km (p99 {d['p99']:.3f} km) at the "
        f"default {DEFAULT['correlation_km']:g} km.",
        f"`bank_final_deg` 65 gives a mean miss of {b65['mean']:+.3f} km instead of {d['mean']:+.3f} km and "
        f"median {b65['median']:.3f} km; it reaches V_f at {b65['h_final']:.2f} km instead of {d['h_final']:.2f} km, "
        + (f"in the deploy box on {b65['box']:.0%} of the draws instead of {d['box']:.0%}."
           if b65['box'] or d['box'] else "outside the deploy box on every draw either way (at V_f the flown "
           "atmosphere's own temperature makes it Mach 2.38, above the box's 2.2: docs/campaigns.md#end-of-flight)."),
        f"Without the density shape this law flies {fig('no shape')} against FNPEG's {fig('no shape, fnpeg')}: "
        + (f"{verdict(s['no shape'], s['no shape, fnpeg'])}; it assumes a shape that is not there."
           if verdict(s["no shape"], s["no shape, fnpeg"]) != "better" else "it loses nothing there."),
        f"With a 3 % scale-height dispersion and no shape it flies {fig('hs 3 %')} with its default prior "
        f"(`scale_height_sigma_pct` {DEFAULT['scale_height_sigma_pct']:g} %; {hs_default} than FNPEG's "
        f"{fig('hs 3 %, fnpeg')}"
        + (": the prior holds the trend it identifies near zero" if hs_default != "better" else "")
        + f"), and {fig('hs 3 %, prior 3 %')} with a prior of that 3 % "
        f"({verdict(s['hs 3 %, prior 3 %'], s['hs 3 %, fnpeg'])} than FNPEG).",
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000, help="draws of the variants on the configuration")
    ap.add_argument("--small-runs", type=int, default=300, help="draws of the variants without the shape")
    ap.add_argument("--seed", type=int, default=7, help="the design seed (not the evaluation seed)")
    ap.add_argument("--write", action="store_true", help="put the table into entryguide/laws/fnpeg_adaptive/README.md")
    args = ap.parse_args()
    from entryguide import Error

    sys.path.insert(0, str(Path(__file__).resolve().parent))  # lookahead_limit and docblock, beside this script
    results = {}
    try:
        for key, overlay, law, size in VARIANTS:
            runs = args.runs if size == "large" else args.small_runs
            results[key] = fly_variant(overlay, law, runs, args.seed) | {"law": law, "overlay": overlay}
            print(f"  {key}: {law}, {runs} draws, median {results[key]['median']:.3f} km", file=sys.stderr)
    except Error as exc:  # --runs or --seed out of range: the package's one-line message
        ap.error(str(exc))
    command = " ".join(["python scripts/fnpeg_adaptive_choices.py", *sys.argv[1:]])
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout
    lines = [f"`{command}` (git {rev.strip() or '?'}, {dt.date.today()}; {CONFIG.name}, seed {args.seed}; "
             f"|downrange error| in km; in-process flights without the bound flights):", "",
             "| set over the configuration | law | draws | median | p90 | p99 | mean miss | ok | h at V_f, median "
             "| in the deploy box |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for s in results.values():
        lines.append(f"| {describe_overlay(s['overlay'])} | `{s['law']}` | {s['n']} | {s['median']:.3f} | "
                     f"{s['p90']:.3f} | {s['p99']:.3f} | {s['mean']:+.3f} | {s['ok']} / {s['n']} | "
                     f"{s['h_final']:.2f} km | {s['box']:.0%} |")
    lines += [""] + [" ".join(sentences(results))]
    table = "\n".join(lines)
    print(table)
    if args.write:
        from docblock import write_block  # scripts/docblock.py, on the path above

        write_block(PAGE, "fnpeg_adaptive_choices", table)


if __name__ == "__main__":
    main()
