"""Effect of each safeguard of the Nussbaum law: each one switched off in turn.

Prints, for the default campaign's draws (Table 2) and for the nominal case, the status
counts and the downrange statistics with all safeguards on, with each one off, with the
paper-literal form, and the nominal miss for several damping-gain caps.

Usage:  python scripts/safeguard_effects.py [--runs 1000]
"""
from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np

from entryguide.campaign import campaign_inputs, plan_with
from entryguide.model import Config, Safeguards
from entryguide.simulate import fly_entry, fly_many, terminal_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    args = ap.parse_args()
    config = plan_with(Config(), runs=args.runs).config
    base, reference, _, factors = campaign_inputs(config)
    sg = base.safeguards
    variants = {
        "all safeguards (default)": sg,
        "paper-literal (all off)": Safeguards.paper_literal(),
        "no activation threshold": dataclasses.replace(sg, activation_drag_ms2=0.0),
        "no demand limit": dataclasses.replace(sg, gstar_max=math.inf),
        "no damping-gain cap": dataclasses.replace(sg, damping_gain_cap_per_s=math.inf),
        "no X projection": dataclasses.replace(sg, nussbaum_x_max=math.inf),
        "observer fed tanh(u)": dataclasses.replace(sg, observer_input="smooth"),
    }
    for name, v in variants.items():
        setup = dataclasses.replace(base, safeguards=v)
        out, _, _ = fly_many(setup, "nussbaum", factors, reference)
        t = terminal_table(setup, out)
        ok = t["status"] == "ok"
        counts = ", ".join(f"{s} {n}" for s, n in zip(*np.unique(t["status"], return_counts=True)))
        stats = (f"downrange mean {t['downrange_error_km'][ok].mean():7.2f} km, std {t['downrange_error_km'][ok].std(ddof=1):6.2f} km"
                 if ok.sum() > 1 else "")
        nominal = fly_entry(dataclasses.replace(config.setup, safeguards=v), "nussbaum", reference=reference).terminal
        miss = f", downrange error {nominal['downrange_error_km'] * 1e3:.1f} m" if nominal["status"] == "ok" else ""
        print(f"{name:26s} campaign: {counts:28s} {stats}; nominal: {nominal['status']}{miss}")
    for cap in (1.0, 1.5, 1.7, 2.0, 3.0):
        s = dataclasses.replace(config.setup, safeguards=dataclasses.replace(sg, damping_gain_cap_per_s=cap))
        t = fly_entry(s, "nussbaum", reference=reference).terminal
        print(f"damping-gain cap {cap:3.1f} 1/s: nominal downrange error {t['downrange_error_km'] * 1e3:7.1f} m, "
              f"altitude error {t['altitude_error_km'] * 1e3:5.1f} m")


if __name__ == "__main__":
    main()
