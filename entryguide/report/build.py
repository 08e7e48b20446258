"""Build the comparison report of a finished campaign folder: it renders, it flies nothing."""
from __future__ import annotations

from pathlib import Path

from entryguide.analysis.stats import CAMPAIGN_STATUSES, QUANTITIES, law_heading, paired_differences, summary_table
from entryguide.campaign.store import load_campaign
from entryguide.comparison.extras import NOMINAL_DIR, OTHER_TRIGGER, load_nominal, other_trigger
from entryguide.comparison.variants import load_variants
from entryguide.config.model import bounds_flown
from entryguide.io import make_folder, write_text
from entryguide.plugin import registry
from entryguide.plugin.study import ReportContext
from entryguide.provenance import describe
from entryguide.report.figures import draw_figures, other_trigger_figure, parallel_figures
from entryguide.report.render import Block, fmt, to_html, to_markdown
from entryguide.report.sections import (
    bounds_blocks,
    config_toml,
    deploy_blocks,
    dispersion_rows,
    lateral_blocks,
    law_parameters_text,
    loads_blocks,
    loop_text,
    realism_blocks,
    sensitivity_blocks,
    table3_blocks,
    trigger_blocks,
    tuning_blocks,
)

#: how a report without nominal flights gets them (and the extra flights of compare-laws)
NO_NOMINAL_FIX = "entryguide report {folder} --fly-nominal"


FIGURE_JOBS = 2  #: figures laid out and written at once (forked processes; see report.figures.parallel_figures)


def build_report(folder: Path, command: str = "", studies=(), out: Path | None = None, kind: str = "montecarlo") -> Path:
    """Write report.md, report.html, config.toml and the figures of a finished campaign folder into ``out`` (default:
    the folder itself; ``kind``: the command that made the folder).

    Nothing is flown: the nominal flights come from folder/nominal/ (a folder without it, made by
    ``montecarlo``, gets the campaign's statistics and figures without the nominal ones), the ideal loop and each study's
    extras from folder/variants/ (all written by :func:`entryguide.comparison.extras.fly_extras`).  ``studies``:
    the registered studies; those that apply to the campaign's laws add their published statistics,
    figures and sections.
    """
    folder = Path(folder)
    out = Path(out) if out is not None else folder
    make_folder(out, "‹out›")
    plan, runs, manifest = load_campaign(folder)
    config = plan.config
    laws = list(plan.laws)
    setup = config.setup
    applying = [s for s in studies if s.applies(laws)]
    # a montecarlo folder has no nominal flights: its report is the campaign's statistics without them
    has_nominal = (folder / NOMINAL_DIR).is_dir()
    nominal, nominal_terminal = load_nominal(folder, laws) if has_nominal else (None, {})
    summary = summary_table(runs, laws)
    write_text(config_toml(config), out / "config.toml")
    figs = _draw(folder, out, setup, nominal, runs, laws, applying)

    b: list[Block] = [Block("h1", "entryguide comparison report")]
    b.extend(_reproduce_blocks(config, laws, manifest, command))
    b.extend(_setup_blocks(config, laws, manifest["reference"]))  # the reference designed when the campaign was flown
    b.extend(_nominal_blocks(nominal, nominal_terminal, laws, kind, folder))
    b.extend(_statistics_blocks(summary, laws, applying))
    b.extend(_paired_blocks(runs, laws))
    b.extend(sensitivity_blocks(config, runs, laws))
    b.extend(lateral_blocks(summary, laws, setup))
    b.extend(loads_blocks(summary, laws, setup))
    b.extend(deploy_blocks(summary, runs, laws, setup, figs))
    b.extend(trigger_blocks(folder, plan, runs, laws, figs))
    b.extend(tuning_blocks(folder, plan, runs, laws))
    b.extend(realism_blocks(folder, plan, runs, laws))
    b.extend(bounds_blocks(runs, laws, figs, requested=bounds_flown(config), setup=setup))
    ctx = ReportContext(folder, plan, runs, summary, nominal_terminal, figs)
    for study in applying:
        b.extend(study.sections(ctx))
    b.extend(_figure_blocks(figs))

    write_text(to_markdown(b), out / "report.md")
    write_text(to_html(b, out), out / "report.html")
    return out / "report.md"


def _draw(folder: Path, out: Path, setup, nominal, runs, laws: list[str], applying) -> list[tuple[str, str]]:
    """Every figure of the report into ``out``: the studies' first, then the campaign's, then the other trigger's;
    (file name, caption) of each."""
    with parallel_figures(FIGURE_JOBS):
        figs = [f for s in applying for f in s.figures(out, nominal or {}, laws)] + draw_figures(
            out, setup, nominal, runs, laws)
        other = load_variants(folder, OTHER_TRIGGER) if setup.targets.deploy.compare_triggers else None
        if other is not None:
            figs += other_trigger_figure(out, other[0], laws, other_trigger(setup))
    return figs


def _reproduce_blocks(config, laws: list[str], manifest: dict, command: str) -> list[Block]:
    """What was flown, by which code, and the commands that flew it and fly it again."""
    mc, setup = config.montecarlo, config.setup
    b = [Block("p", f"Laws compared: {', '.join(f'`{x}`' for x in laws)}. {mc.runs} paired Monte Carlo runs per law "
                    f"(every law flies the same draws), root seed {mc.seed}, sampling `{mc.sampling}`, "
                    f"fixed-step RK4 with step {setup.numerics.step_s} s. Flown by {describe(manifest)}.")]
    history = manifest.get("commands") or [{"role": "started", "command": manifest.get("command", "")}]
    b.append(Block("p", "Reproduce: the campaign was flown by" if len(history) == 1 else
                   "Reproduce: the campaign was " + ", then ".join({"resumed": "finished"}.get(h["role"], h["role"])
                                                                   for h in history)
                   + " by these commands in turn (as typed, paths relative to where each ran)"))
    b.append(Block("code", "\n".join(h["command"] or "(command not recorded)" for h in history)))
    b.append(Block("p", "and flies again from the resolved configuration saved beside this report:"))
    b.append(Block("code", f"entryguide compare-laws --config config.toml --out <new folder>  "
                           f"# laws {' '.join('--law ' + x for x in laws)}"))
    if command:
        b.append(Block("p", f"This report was built by `{command}`."))
    return b


def _setup_blocks(config, laws: list[str], ref_info: dict) -> list[Block]:
    """The set-up section: planet, vehicle, states, reference, laws, loop (``ref_info``: the manifest's reference)."""
    mc, setup = config.montecarlo, config.setup
    e, t, pl, ve, ob, sg = setup.entry, setup.targets, setup.planet, setup.vehicle, setup.observer, setup.safeguards
    uses = {section for law in laws for section in registry.get(law).law.uses}
    return [Block("h2", "Set-up"), Block("table", rows=[
        ["Quantity", "Value"],
        ["planet", f"r0 {pl.radius_km:g} km, mu {pl.mu_m3s2:g} m^3/s^2, rho0 {pl.density_ref_kgm3:g} kg/m^3, "
                   f"hs {pl.scale_height_m:g} m (spherical, "
                   + (f"rotating at {pl.rotation_rad_s:g} rad/s" if pl.rotation_rad_s else "non-rotating")
                   + ", exponential atmosphere)"],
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
        *[[f"{law} law", law_parameters_text(setup, law)] for law in laws],
        ["guidance loop", loop_text(setup)],
        *([["observer", f"h1 {ob.h1:g}, h2 {ob.h2:g}, eps {ob.observer_gain_eps:g} s (nominal flights), "
                        f"{mc.observer_gain_eps:g} s (Monte Carlo)"]] if "observer" in uses else []),
        *([["safeguards", f"feedback activation at D >= {sg.activation_drag_ms2:g} m/s^2 (a law's own safeguards: "
                          "its row above)"]] if "safeguards" in uses else []),
    ]), Block("table", rows=dispersion_rows(config))]


def _nominal_blocks(nominal, nominal_terminal: dict, laws: list[str], kind: str, folder: Path) -> list[Block]:
    """The nominal case: each law's undispersed flight, or what a folder without them lacks and how to add it."""
    b = [Block("h2", "Nominal case")]
    if nominal is None:
        why = ("a `montecarlo` campaign" if kind != "compare-laws" else
               "the comparison stopped before its nominal flights")
        b.append(Block("p", f"This folder holds no nominal flights ({why}): the nominal table, the "
                            "nominal figures and the sections of the extra flights are left out. "
                            f"`{NO_NOMINAL_FIX.format(folder=folder)}` flies and adds them."))
        return b
    rows = [["Law", "status", "downrange error (km)", "altitude error (km)", "final time (s)",
             "time in saturation (s)", "max abs drag error (m/s^2)"]]
    for law in laws:
        tt = nominal_terminal[law]
        rows.append([law_heading(law), tt["status"], fmt(tt["downrange_error_km"]), fmt(tt["altitude_error_km"]),
                     fmt(tt["t_final_s"], 2), fmt(tt["saturation_time_s"], 2), fmt(tt["max_abs_drag_error_ms2"])])
    b.append(Block("table", rows=rows))
    return b


def _statistics_blocks(summary, laws: list[str], applying) -> list[Block]:
    """Table 3 (beside the applying studies' published statistics), the run status counts, each law's reading."""
    b = table3_blocks(summary, laws, [(s.title, s.reference_statistics(), s.table3_note()) for s in applying
                                      if s.reference_statistics()])
    rows = [["Law", "runs"] + list(CAMPAIGN_STATUSES)]
    for law in laws:
        s = summary[summary["law"] == law].iloc[0]
        rows.append([law_heading(law), str(s["n_runs"])] + [str(s[f"n_{x}"]) for x in CAMPAIGN_STATUSES])
    b.append(Block("table", rows=rows))
    readings = [(law, registry.get(law).law.reading) for law in laws if registry.get(law).law.reading]
    if readings:  # what a law's statistics mean, in its own words (its specification's ``reading``)
        b.append(Block("p", "Reading these numbers: " + " ".join(f"`{law}`: {text}" for law, text in readings)))
    return b


def _paired_blocks(runs, laws: list[str]) -> list[Block]:
    """The paired differences between laws (each law against the first beyond three laws); none for one law."""
    if len(laws) <= 1:
        return []
    b = [Block("h2", "Paired differences between laws")]
    b.append(Block("p", "Run by run on the same draws (both laws `ok`): mean of (first law - second law) with a 95 % "
                        "t confidence interval; *first better* is the share of runs where the first law's absolute "
                        "error is smaller." + (" With more than three laws, each law against the first."
                                               if len(laws) > 3 else "")))
    rows = [["Pair", "quantity", "n", "mean difference (km)", "95 % CI (km)", "first better"]]
    for d in paired_differences(runs, laws, against=laws[0] if len(laws) > 3 else None):
        label = f"abs({QUANTITIES[d['quantity']]})" if d["absolute"] else QUANTITIES[d["quantity"]]
        rows.append([f"{d['a']} - {d['b']}", label, str(d["n"]), fmt(d["mean"]),
                     f"[{fmt(d['ci_low'])}, {fmt(d['ci_high'])}]", fmt(d["a_better"], 3)])
    b.append(Block("table", rows=rows))
    return b


def _figure_blocks(figs: list[tuple[str, str]]) -> list[Block]:
    """The figures section: every figure not shown in its own section already."""
    b = [Block("h2", "Figures")]
    for name, caption in figs:
        if name not in ("fig9_bounds.png", "fig10_excess.png", "fig11_deploy_box.png",
                        "fig13_deploy_ellipses.png", "fig14_other_trigger_ellipses.png"):  # shown in their sections
            b.append(Block("figure", caption, path=name))
    return b
