"""The study of Yan, He & Wei, *Observer-Based Drag-Tracking Guidance for Entry Vehicles Considering Input
Saturation Constraint*: its law (``nussbaum``) against the earlier high-gain-observer law (``hgogl``).

What the engine does not know and this study adds to a campaign that flies both laws: the paper's
Table 3 beside ours (:mod:`.table3`), its Fig. 1, the ablation of the paper's law (:mod:`.ablation`),
the paper's ordering at equal tuning (:mod:`.tuning`: the framework tunes both laws' gains, the study judges
the result), and the paper's claims judged with the numbers
that decide them (:mod:`.claims`).  The plain-Python re-implementation of both laws that cross-checks
the compiled loop is :mod:`.crosscheck`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from entryguide.plugin.study import ExtrasContext, ReportContext, Study
from entryguide.report.figures import save_figure, setup_matplotlib
from entryguide.studies.yan2019.ablation import ablation_blocks, ablation_rows, store_ablation
from entryguide.studies.yan2019.claims import claims_blocks
from entryguide.studies.yan2019.table3 import PAPER_LAWS, PAPER_TABLE3, TABLE3_NOTE
from entryguide.studies.yan2019.tuning import tuned_claim, tuning_blocks


class Yan2019(Study):
    name = "yan2019"
    title = "paper"
    laws = PAPER_LAWS

    def reference_statistics(self) -> dict:
        return PAPER_TABLE3

    def table3_note(self) -> str:
        return TABLE3_NOTE

    def fly(self, ctx: ExtrasContext) -> None:
        ctx.say("ablation: the paper's law with one part changed at a time, and HGOGL, on the same draws")
        store_ablation(ctx.folder, ctx.config, ctx.fingerprint, ctx.workers)
        # the equal tuning of both laws is the framework's (entryguide.comparison.extras.fly_extras); the study judges it

    def figures(self, folder: Path, nominal: dict, laws: list[str]) -> list[tuple[str, str]]:
        plt = setup_matplotlib()
        u = np.linspace(-3, 3, 601)  # Fig. 1 of the paper: tanh against sat
        fig, ax = plt.subplots(figsize=(5, 3.2))
        ax.plot(u, np.tanh(u), label="g(u) = tanh(u)")
        ax.plot(u, np.clip(u, -1, 1), "--", label="sat(u)")
        ax.set_xlabel("u (-)")
        ax.set_ylabel("g(u), sat(u) (-)")
        ax.legend()
        save_figure(fig, folder, "fig1_tanh_sat.png")
        return [("fig1_tanh_sat.png", "Fig. 1: tanh(u) against sat(u)")]

    def sections(self, ctx: ReportContext) -> list:
        ablation, ablation_nominal, same_plan = ablation_rows(ctx.folder, ctx.plan, ctx.runs)
        return (ablation_blocks(ablation, ablation_nominal, same_plan, ctx.folder, ctx.plan.runs)
                + tuning_blocks(ctx.folder, ctx.plan, ctx.runs)
                + claims_blocks(ctx.runs, ctx.summary, ctx.nominal_terminal, ablation, ctx.laws,
                                tuned_claim(ctx.folder, ctx.plan, ctx.runs)))


STUDY = Yan2019()
