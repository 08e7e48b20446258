"""The report's figures of a campaign: nominal flights, Monte Carlo scatter and histograms, the bounds.

Any set of laws: colours come from each law's specification (``Law.color``), the observer panel shows
the laws that declare an observer.  A study adds its own figures through its ``figures`` hook.

matplotlib loads in the functions that draw (:func:`setup_matplotlib`), not with this module: a measured
start-up cost (0.4-0.5 s, ``python -X importtime``) that the commands importing the report without
drawing (``entryguide sensitivity``; a comparison until its campaign is flown) do without.
"""
from __future__ import annotations

import functools
import os
import threading
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd

from entryguide.analysis.stats import QUANTITIES
from entryguide.config.model import FACTOR_NAMES, Setup
from entryguide.flight.bounds import has_bounds
from entryguide.flight.deploy import deploy_ellipse
from entryguide.plugin import registry

MAX_SCATTER_RUNS = 5000  # scatter figures show runs 0 to 4999 (the same draws for every law)
MAX_FACTOR_ROWS = 3  # laws shown in the errors-against-factors figure (two rows each)
REFERENCE = "reference"


def _label(law: str) -> str:
    """A law's label in figures (the registry's, marked when it is an idealisation)."""
    return REFERENCE if law == REFERENCE else registry.label(law)


@functools.lru_cache(maxsize=None)
def law_colors(laws: tuple[str, ...]) -> dict[str, str]:
    """Each law's colour in every figure of a report on ``laws``, the same in every report: its own
    (``Law.color``), else the one its place among the registered laws without a colour of their own
    gives it from matplotlib's tab10 and then tab20's light shades (no law's own colour among them);
    a law that is not registered takes the next ones; hex strings."""
    from matplotlib import colormaps, colors  # lazy: matplotlib, module docstring

    to_hex = colors.to_hex

    def own(law):
        return registry.get(law).law.color if law in registry.REGISTRY else None

    owned = {to_hex(own(law)) for law in registry.USER_LAWS if own(law)}
    tab20 = colormaps["tab20"].colors
    palette = [c for c in [to_hex(c) for c in colormaps["tab10"].colors] + [to_hex(c) for c in tab20[1::2]]
               if c not in owned]
    order = [law for law in registry.USER_LAWS if not own(law)]
    order += [law for law in laws if law not in order and not own(law)]
    return {law: to_hex(own(law)) if own(law) else palette[order.index(law) % len(palette)] for law in laws}


def _color(law: str, laws: list[str]) -> str:
    """``law``'s colour in a report on ``laws`` (:func:`law_colors`); the reference is black."""
    return "black" if law == REFERENCE else law_colors(tuple(laws))[law]


#: the share of each law's runs a shared axis may leave out at each end (its 0.5 and 99.5 percentiles)
ROBUST_TAIL_PCT = 0.5
#: a law whose 0.5-99.5 percentile span is wider than this many times the median law's sets no shared axis
WIDE_LAW_FACTOR = 3.0
#: legends with more entries than this go outside the axes (beside them), fewer take the emptiest corner
MAX_LEGEND_INSIDE = 4


def robust_range(data: list[np.ndarray]) -> tuple[float, float] | None:
    """A shared axis range for several laws' values that one law's outliers do not set: the union of the
    laws' 0.5-99.5 percentile ranges, leaving out a law whose span is more than WIDE_LAW_FACTOR times the
    median span (with three laws or more); None without values."""
    spans = [(float(np.percentile(d, ROBUST_TAIL_PCT)), float(np.percentile(d, 100 - ROBUST_TAIL_PCT)))
             for d in data if len(d)]
    if not spans:
        return None
    widths = np.array([hi - lo for lo, hi in spans])
    keep = [s for s, w in zip(spans, widths) if len(spans) < 3 or w <= WIDE_LAW_FACTOR * np.median(widths)]
    lo, hi = min(s[0] for s in keep), max(s[1] for s in keep)
    if not hi > lo:
        lo, hi = min(s[0] for s in spans) - 0.5, max(s[1] for s in spans) + 0.5
    pad = 0.03 * (hi - lo)
    return lo - pad, hi + pad


def outside_counts(data: list[np.ndarray], laws: list[str], lim) -> str:
    """"law n" for every law with values outside ``lim`` ("" when none are)."""
    if lim is None:
        return ""
    counts = [(law, int(np.sum((d < lim[0]) | (d > lim[1])))) for law, d in zip(laws, data)]
    return ", ".join(f"{_label(law)} {n}" for law, n in counts if n)


def titled(fig, caption: str) -> None:
    """Give ``fig`` a title when it has none: its caption's first clause (up to a parenthesis or semicolon)."""
    if fig._suptitle is not None and fig._suptitle.get_text():
        return
    title = caption.split(" (")[0].split("; ")[0]
    fig.suptitle(title if len(title) <= 110 else title[:107].rsplit(" ", 1)[0] + " ...", fontsize=10)


def outside_note(ax, n: int) -> None:
    """Say on the axes how many of its points lie outside them."""
    if n:
        ax.text(0.99, 0.01, f"{n} outside the axes", transform=ax.transAxes, ha="right", va="bottom", fontsize=7,
                color="dimgray")


def legend(ax, **kw) -> None:
    """A legend that covers no data: in the emptiest corner when short, beside the axes when long."""
    handles, _ = ax.get_legend_handles_labels()
    if len(handles) > MAX_LEGEND_INSIDE:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)
    else:
        ax.legend(loc="best", **kw)


def setup_matplotlib():
    """matplotlib on the Agg backend with the report's style; returns pyplot."""
    import matplotlib  # lazy: matplotlib, module docstring

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # lazy: after the backend is chosen

    plt.rcParams.update({"figure.dpi": 110, "font.size": 9, "axes.grid": True, "grid.alpha": 0.3,
                         "legend.fontsize": 8, "svg.hashsalt": "entryguide"})
    return plt


def save_figure(fig, folder: Path, name: str) -> None:
    """Write ``fig`` as folder/name (PNG, no creation metadata: the same bytes for the same figure) and close it;
    within :func:`parallel_figures`, in a forked process while the next figure is drawn."""
    import matplotlib.pyplot as plt  # lazy: matplotlib, module docstring (setup_matplotlib has loaded it)

    writer = _WRITER[0]
    if writer is not None and writer.submit(fig, Path(folder) / name):
        plt.close(fig)
        return
    _write(fig, Path(folder) / name)
    plt.close(fig)


def _write(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})


class _ForkedWriter:
    """Lays out and writes figures in forked child processes, at most ``jobs`` at a time: rendering a PNG is
    most of a figure's cost, and the parent draws the next one meanwhile.  Only where fork is safe (POSIX, a
    single thread: the Agg backend holds no other); else :meth:`submit` declines and the figure is written
    in place.  A child that fails is reported by writing the figure again in the parent (its error, whole)."""

    def __init__(self, jobs: int):
        self.jobs, self.children = jobs, {}

    def submit(self, fig, path: Path) -> bool:
        if self.jobs < 2 or not fork_safe():
            return False
        while len(self.children) >= self.jobs:
            self._reap_oldest()
        pid = os.fork()
        if pid == 0:  # the child: write, and leave without running the parent's exit handlers
            code = 1
            try:
                _write(fig, path)
                code = 0
            finally:
                os._exit(code)
        self.children[pid] = (fig, path)
        return True

    def _reap_oldest(self, rewrite: bool = True) -> None:
        pid = next(iter(self.children))
        fig, path = self.children.pop(pid)
        _, status = os.waitpid(pid, 0)
        if rewrite and os.waitstatus_to_exitcode(status) != 0:
            _write(fig, path)  # raises what the child met (a full disk, an unwritable folder)

    def close(self, rewrite: bool = True) -> None:
        """Wait for every child; ``rewrite``: write again (in this process) what a child failed to write."""
        while self.children:
            self._reap_oldest(rewrite)


def fork_safe() -> bool:
    """Whether this process may fork a figure writer: POSIX, and no thread but this one (a lock another
    thread holds would stay held in the child)."""
    return hasattr(os, "fork") and threading.active_count() == 1


_WRITER: list = [None]  # the writer of the parallel_figures block in progress, if any


@contextmanager
def parallel_figures(jobs: int = 2):
    """Within the block, :func:`save_figure` writes up to ``jobs`` figures at once (forked processes); every
    figure is written when the block ends.  The files are the same bytes as written one by one."""
    writer = _ForkedWriter(jobs)
    _WRITER[0] = writer
    try:
        yield
    except BaseException:  # Ctrl-C or an error: the children are waited for, nothing is written again
        _WRITER[0] = None
        writer.close(rewrite=False)
        raise
    _WRITER[0] = None
    writer.close()


def figure_saver(folder: Path):
    """(save, figs): ``save(fig, name, caption)`` titles ``fig`` (:func:`titled`), writes it as folder/name and
    appends (name, caption) to the list ``figs``."""
    figs = []

    def save(fig, name, caption):
        titled(fig, caption)
        save_figure(fig, folder, name)
        figs.append((name, caption))

    return save, figs


def draw_figures(folder: Path, setup: Setup, nominal: dict[str, pd.DataFrame] | None, runs: pd.DataFrame,
                 laws: list[str]) -> list[tuple[str, str]]:
    """Draw the figures into ``folder``; (file name, caption) of each (``nominal`` None: no nominal figures)."""
    plt = setup_matplotlib()
    save, figs = figure_saver(folder)
    flown = [REFERENCE] + laws
    if nominal is None:  # no nominal flights (a montecarlo folder): the campaign's figures only
        _campaign_figures(plt, save, runs, laws, setup)
        return figs

    def overlay(ax, x, y, ylabel, xlabel="time (s)", which=flown):
        for law in which:
            df = nominal[law]
            ls = "--" if law == REFERENCE else "-"
            ax.plot(df[x], df[y], ls, color=_color(law, laws), lw=1.2, label=_label(law))
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        legend(ax)

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    overlay(axes[0], "t_s", "drag_ms2", "drag acceleration (m/s^2)", which=laws)
    ref = nominal[REFERENCE]
    axes[0].plot(ref["t_s"], ref["drag_ms2"], "k--", lw=1.0, label="reference D*")
    legend(axes[0])
    overlay(axes[1], "t_s", "v_kms", "velocity (km/s)")
    save(fig, "fig2_drag_velocity.png", "Nominal case: drag acceleration with its reference, and velocity")

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    overlay(axes[0], "t_s", "h_km", "altitude (km)")
    for law in laws:
        df = nominal[law]
        s_ref = np.interp(df["t_s"], ref["t_s"], ref["downrange_km"])
        axes[1].plot(df["t_s"], df["downrange_km"] - s_ref, color=_color(law, laws), lw=1.2,
                     label=_label(law))
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("downrange minus reference\ndownrange at equal time (km)")
    legend(axes[1])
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
    lowest = min(float(nominal[law]["bank_deg"].min()) for law in flown)
    axes[0].set_ylim(min(-5.0, lowest - 5.0), 185)  # reversals fly negative banks
    overlay(axes[1], "t_s", "gamma_deg", "flight-path angle (deg)")
    save(fig, "fig4_bank_gamma.png", "Nominal case: bank angle and flight-path angle")

    observed = [law for law in laws if registry.get(law).law.observer]  # the observer panel: laws with one
    fig, axes = plt.subplots(1, 2 if observed else 1, figsize=(10 if observed else 5.5, 3.6), squeeze=False)
    overlay(axes[0, 0], "t_s", "drag_rate_ms3", "drag rate (m/s^3)", which=laws)
    for law in observed:
        df = nominal[law]
        on = df["feedback_active"].to_numpy()
        axes[0, 1].plot(df["t_s"][on], (df["drag_rate_hat_ms3"] - df["drag_rate_ms3"])[on],
                        color=_color(law, laws), lw=1.2, label=_label(law))
    if observed:
        axes[0, 1].set_xlabel("time (s)")
        axes[0, 1].set_ylabel("drag-rate estimate error (m/s^3)")
        legend(axes[0, 1])
    save(fig, "fig5_drag_rate.png", "Nominal case: drag rate" + (", and the drag-rate estimate error of the laws "
         "with an observer (feedback on)" if observed else ""))

    _campaign_figures(plt, save, runs, laws, setup)
    return figs


def _campaign_figures(plt, save, runs: pd.DataFrame, laws: list[str], setup: Setup) -> None:
    """The Monte Carlo figures (6-11 and 13): they need the campaign's runs only."""
    ok = runs[runs["status"] == "ok"]
    # scatter plots show the runs below MAX_SCATTER_RUNS (the same draws for every law): their cost stays flat
    n_runs = int(runs["run"].max()) + 1 if len(runs) else 0
    scatter = ok[ok["run"] < MAX_SCATTER_RUNS]
    cut = f" (runs 0-{MAX_SCATTER_RUNS - 1} of {n_runs} shown)" if n_runs > MAX_SCATTER_RUNS else ""
    scatter_figure(plt, save, ok, scatter, laws, cut)
    histogram_figure(plt, save, ok, laws)
    factor_figure(plt, save, ok, scatter, laws, cut)
    if has_bounds(runs):
        bounds_figures(plt, save, ok, scatter, laws, cut)
    if "mach_final" in runs.columns:
        deploy_box_figure(plt, save, scatter, laws, setup.targets.deploy, cut)
    if "along_track_miss_km" in runs.columns:
        deploy_ellipse_figure(plt, save, ok, laws, setup.targets.deploy.trigger, "fig13_deploy_ellipses.png", cut,
                              scatter)


def scatter_figure(plt, save, ok: pd.DataFrame, scatter: pd.DataFrame, laws: list[str], cut: str) -> None:
    """Fig. 6: downrange against altitude error, one panel per law (``scatter``: the runs shown, ``cut``: the
    caption's note on them)."""
    ncol = min(len(laws), 4)
    nrow = -(-len(laws) // ncol)
    # shared axes, so that laws compare by eye: the union of the laws' 0.5-99.5 percentile ranges, a law far wider
    # than the others left out of it (robust_range); what falls outside is counted on its panel
    fig, axes = plt.subplots(nrow, ncol, figsize=(5 * ncol, 3.8 * nrow), squeeze=False)
    for ax in axes.flat[len(laws):]:
        ax.set_visible(False)
    xlim = robust_range([ok[ok["law"] == law]["downrange_error_km"].to_numpy() for law in laws])
    ylim = robust_range([ok[ok["law"] == law]["altitude_error_km"].to_numpy() for law in laws])
    for i, law in enumerate(laws):
        sub = scatter[scatter["law"] == law]
        ax = axes.flat[i]
        ax.scatter(sub["downrange_error_km"], sub["altitude_error_km"], s=5, alpha=0.6, color=_color(law, laws))
        if xlim is not None and ylim is not None:
            ax.set_xlim(xlim)
            ax.set_ylim(ylim)
            x, y = sub["downrange_error_km"], sub["altitude_error_km"]
            outside_note(ax, int(((x < xlim[0]) | (x > xlim[1]) | (y < ylim[0]) | (y > ylim[1])).sum()))
        ax.set_title(f"{_label(law)} ({len(sub)} runs)")
        ax.set_xlabel("downrange error (km)")
        ax.set_ylabel("altitude error (km)")
    save(fig, "fig6_mc_scatter.png", "Monte Carlo: downrange against altitude error per law (the paper's Figs. 6-7)"
         + ("; the panels share their axes (the laws' 0.5-99.5 percentile ranges), the points outside counted on each"
            if len(laws) > 1 else "") + cut)


def histogram_figure(plt, save, ok: pd.DataFrame, laws: list[str]) -> None:
    """Fig. 7: histograms of the terminal errors, every law on shared bins."""
    fig, axes = plt.subplots(1, 2, figsize=(10 if len(laws) <= MAX_LEGEND_INSIDE else 12, 3.6))
    left_out = []
    for j, q in enumerate(QUANTITIES):
        data = [ok[ok["law"] == law][q].to_numpy() for law in laws]
        lim = robust_range(data)  # one law's tails do not set the shared bins
        bins = np.linspace(lim[0], lim[1], 41) if lim is not None else 10
        for i, law in enumerate(laws):
            axes[j].hist(data[i], bins=bins, histtype="step", lw=1.4, color=_color(law, laws),
                         label=_label(law))
        axes[j].set_xlabel(QUANTITIES[q])
        axes[j].set_ylabel("runs")
        if j == len(QUANTITIES) - 1 or len(laws) <= MAX_LEGEND_INSIDE:
            legend(axes[j])
        outside = outside_counts(data, laws, lim)
        if outside:
            left_out.append(f"{QUANTITIES[q].split(' (')[0].lower()}: {outside}")
    save(fig, "fig7_mc_histograms.png", "Monte Carlo: histograms of the terminal errors (shared bins over the laws' "
         "0.5-99.5 percentile ranges" + (f"; runs outside the bins, not shown: {'; '.join(left_out)}" if left_out
                                         else "") + ")")


def factor_figure(plt, save, ok: pd.DataFrame, scatter: pd.DataFrame, laws: list[str], cut: str) -> None:
    """Fig. 8: the terminal errors against each dispersion factor, one row per law and error (the first laws)."""
    # one row per (quantity, law), so that no law hides another (the campaign's first three laws)
    shown = laws[:MAX_FACTOR_ROWS]
    fig, axes = plt.subplots(2 * len(shown), 4, figsize=(13, 2.6 * 2 * len(shown)), sharex="col", squeeze=False)
    qlim = {q: robust_range([ok[ok["law"] == law][q].to_numpy() for law in shown]) for q in QUANTITIES}
    for c, name in enumerate(FACTOR_NAMES):
        for r, q in enumerate(QUANTITIES):
            for i, law in enumerate(shown):
                ax = axes[r * len(shown) + i, c]
                sub = scatter[scatter["law"] == law]
                ax.scatter(sub[f"{name}_factor"], sub[q], s=3, alpha=0.5, color=_color(law, laws))
                if qlim[q] is not None:  # one error's rows share its range over the laws
                    ax.set_ylim(qlim[q])
                    outside_note(ax, int(((sub[q] < qlim[q][0]) | (sub[q] > qlim[q][1])).sum()))
                if r == len(QUANTITIES) - 1 and i == len(shown) - 1:
                    ax.set_xlabel(f"{name} factor (-)")
                if c == 0:
                    ax.set_ylabel(f"{QUANTITIES[q]}\n{_label(law)}")
    save(fig, "fig8_mc_error_vs_factors.png", "Monte Carlo: terminal errors against each dispersion factor "
         "(one row per law and error, the rows of one error on one shared range, the points outside counted on each" + ("" if len(shown) == len(laws) else f"; {', '.join(shown)} of the "
                                          f"{len(laws)} laws") + ")" + cut)


def bounds_figures(plt, save, ok: pd.DataFrame, scatter: pd.DataFrame, laws: list[str], cut: str) -> None:
    """Figs. 9 and 10: the errors against the per-draw bounds, and the downrange miss beyond the bound."""
    fig, axes = plt.subplots(1, 2, figsize=(11 if len(laws) <= MAX_LEGEND_INSIDE else 13, 4.2))
    for law in laws:
        sub = scatter[scatter["law"] == law]
        axes[0].scatter(sub["altitude_floor_km"], sub["altitude_error_km"], s=4, alpha=0.5, color=_color(law, laws),
                        label=_label(law))
        axes[1].scatter(sub["downrange_bound_km"], sub["downrange_error_km"], s=4, alpha=0.5,
                        color=_color(law, laws), label=_label(law))
    lim = np.array([ok["altitude_floor_km"].min(), ok["altitude_floor_km"].max()])
    axes[0].plot(lim, lim, "k--", lw=1.0, label="error = floor")
    axes[0].set_xlabel("altitude floor: error of an exact drag tracker (km)")
    axes[0].set_ylabel("altitude error (km)")
    lo = min(ok["downrange_bound_km"].min(), 0.0)
    axes[1].plot([lo, 0.0], [lo, 0.0], "k--", lw=1.0, label="error = bound")
    axes[1].set_xlabel("downrange bound: error left for the best bank history (km)")
    axes[1].set_ylabel("downrange error (km)")
    data = [ok[ok["law"] == law]["downrange_error_km"].to_numpy() for law in laws]
    lim = robust_range(data + [ok["downrange_bound_km"].to_numpy()])
    if lim is not None:
        axes[1].set_ylim(min(lim[0], lo * 1.05), lim[1])
    outside = outside_counts(data, laws, axes[1].get_ylim())
    axes[0].legend(loc="best", handles=axes[0].get_legend_handles_labels()[0][-1:])  # the dashed line only
    legend(axes[1], markerscale=3)
    save(fig, "fig9_bounds.png", "What bounds the miss: altitude error against the altitude floor, and downrange "
         "error against the downrange bound (0 for reachable draws; for a draw that falls short, bound < 0, no bank "
         "history ends above the dashed line)" + (f"; runs beyond the downrange axis, not shown: {outside}"
                                                    if outside else "") + cut)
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


def deploy_box_figure(plt, save, scatter: pd.DataFrame, laws: list[str], box, cut: str) -> None:
    """Fig. 11: the state at the end of flight in Mach and dynamic pressure, and the deploy box ``box``."""
    fig, ax = plt.subplots(figsize=(7.5, 4.6))
    ax.add_patch(plt.Rectangle((box.mach_min, box.dynamic_pressure_min_pa), box.mach_max - box.mach_min,
                               box.dynamic_pressure_max_pa - box.dynamic_pressure_min_pa, fill=False, lw=1.5,
                               ls="--", color="black", label="deploy box"))
    for law in laws:
        sub = scatter[scatter["law"] == law]
        high = sub["h_final_km"] >= box.altitude_min_km
        ax.scatter(sub["mach_final"][high], sub["dynamic_pressure_final_pa"][high], s=5, alpha=0.5,
                   color=_color(law, laws), label=_label(law))
        ax.scatter(sub["mach_final"][~high], sub["dynamic_pressure_final_pa"][~high], s=14, marker="x",
                   color=_color(law, laws))
    ax.scatter([], [], s=14, marker="x", color="gray", label=f"below {box.altitude_min_km:g} km: outside")
    legend(ax, markerscale=2)
    end = "V_f" if box.trigger == "velocity" else "deploy"
    ax.set_xlabel(f"Mach at {end} (-)")
    ax.set_ylabel(f"dynamic pressure at {end} (Pa)")
    save(fig, "fig11_deploy_box.png", f"The state at {end} of every run with status ok in Mach (the flown "
         f"atmosphere's own temperature) and dynamic pressure, and the deploy box (dashed; a run deploying below "
         f"its altitude floor, {box.altitude_min_km:g} km, is drawn as a cross: outside the box wherever it lies "
         "in Mach and pressure)" + cut)


def other_trigger_figure(folder: Path, flown: pd.DataFrame, laws: list[str], trigger: str) -> list[tuple[str, str]]:
    """The deploy ellipses of the laws flown with the other parachute trigger (variants/other_trigger.parquet, a
    ``variant`` column naming the law); (file name, caption) of the figure."""
    plt = setup_matplotlib()
    save, figs = figure_saver(folder)
    rows = flown.assign(law=flown["variant"])
    ok = rows[rows["status"] == "ok"]
    deploy_ellipse_figure(plt, save, ok, [law for law in laws if (rows["law"] == law).any()], trigger,
                          "fig14_other_trigger_ellipses.png", scatter=ok[ok["run"] < MAX_SCATTER_RUNS])
    return figs


def deploy_ellipse_figure(plt, save, ok: pd.DataFrame, laws: list[str], trigger: str, name: str, cut: str = "",
                          scatter: pd.DataFrame | None = None) -> None:
    """Where the parachute deploys, per law: true deploy points in the target's frame (crossrange against along-track,
    the target at the origin) and the 99 % ellipse of all the law's runs ``ok`` (the points: ``scatter``'s)."""
    scatter = ok if scatter is None else scatter
    ncol = min(len(laws), 4)
    nrow = -(-len(laws) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 3.9 * nrow), squeeze=False)
    for ax in axes.flat[len(laws):]:
        ax.set_visible(False)
    theta = np.linspace(0.0, 2.0 * np.pi, 181)
    for i, law in enumerate(laws):
        ax = axes.flat[i]
        mine = ok[ok["law"] == law]
        pts = scatter[scatter["law"] == law]
        ax.scatter(pts["along_track_miss_km"], pts["crossrange_km"], s=4, alpha=0.5, color=_color(law, laws))
        e = deploy_ellipse(mine["along_track_miss_km"], mine["crossrange_km"])
        if np.isfinite(e["ellipse_semi_major_km"]):
            phi = np.radians(e["ellipse_orientation_deg"])
            a, b = e["ellipse_semi_major_km"], e["ellipse_semi_minor_km"]
            x = e["ellipse_center_along_km"] + a * np.cos(theta) * np.cos(phi) - b * np.sin(theta) * np.sin(phi)
            y = e["ellipse_center_cross_km"] + a * np.cos(theta) * np.sin(phi) + b * np.sin(theta) * np.cos(phi)
            ax.plot(x, y, "k-", lw=1.2, label=f"99 %: {a:.2f} x {b:.2f} km")
        ax.plot([0.0], [0.0], marker="+", color="red", ms=12, mew=2, ls="none", label="target")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{_label(law)}\n{trigger} trigger, {len(mine)} runs", fontsize=9)
        ax.set_xlabel("along-track from the target (km)")
        ax.set_ylabel("crossrange (km)")
        legend(ax)
    save(fig, name, f"Where the parachute deploys with the {trigger} trigger: each law's true deploy points in the "
         "target's frame (along-track positive past the target, crossrange to the right; the target at the cross), "
         "and the 99 % ellipse of its runs ok (equal scales on both axes)" + cut)
