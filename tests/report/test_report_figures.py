"""The report's figure writer (entryguide/report/figures.py): figures written in forked processes are the
bytes written one by one, and a figure a child cannot write raises in the report's process."""
import os

import pytest

from entryguide.report import figures
from entryguide.report.figures import parallel_figures, save_figure, setup_matplotlib


@pytest.fixture
def forks(monkeypatch):
    """The writer forks here even where the test runner keeps threads of its own; counts the forks."""
    count = []
    real_fork = os.fork
    monkeypatch.setattr(figures, "fork_safe", lambda: True)
    monkeypatch.setattr(os, "fork", lambda: count.append(1) or real_fork())
    return count


def _draw(plt, k):
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1, 2], [0, k, 2 * k], label=f"line {k}")
    ax.set_title(f"figure {k}")
    ax.legend()
    return fig


def test_figures_written_in_parallel_are_the_bytes_written_one_by_one(tmp_path, forks):
    plt = setup_matplotlib()
    (tmp_path / "one").mkdir()
    (tmp_path / "par").mkdir()
    for k in range(5):
        save_figure(_draw(plt, k), tmp_path / "one", f"f{k}.png")
    with parallel_figures(2):
        for k in range(5):
            save_figure(_draw(plt, k), tmp_path / "par", f"f{k}.png")
    assert len(forks) == 5
    for k in range(5):
        assert (tmp_path / "par" / f"f{k}.png").read_bytes() == (tmp_path / "one" / f"f{k}.png").read_bytes()


def test_a_figure_a_child_cannot_write_raises_in_the_parent(tmp_path, forks):
    plt = setup_matplotlib()
    with pytest.raises(FileNotFoundError):
        with parallel_figures(2):
            save_figure(_draw(plt, 1), tmp_path / "missing-folder", "f.png")
    assert forks


def test_every_law_of_a_report_has_a_colour_of_its_own_the_same_in_every_report():
    """All registered laws in one report: distinct colours; the laws that declare one keep theirs (tab10's
    blue, orange, green and red, written here as hex); a law has the same colour whatever report it is in
    (a free law never takes another's own colour); names beyond the palette cycle instead of failing."""
    from entryguide.plugin.registry import USER_LAWS
    from entryguide.report.figures import _color, law_colors

    laws = list(USER_LAWS)
    assert len(laws) >= 9
    colors = law_colors(tuple(laws))
    assert len(set(colors.values())) == len(laws), colors
    assert (colors["nussbaum"], colors["hgogl"], colors["apollo"], colors["fnpeg"]) == (
        "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728")
    for subset in (("hgogl", "fnpeg-adaptive"), ("open-loop",), ("eso", "apollo", "pd-drag"), tuple(reversed(laws))):
        assert law_colors(subset) == {law: colors[law] for law in subset}, subset
    assert _color("reference", laws) == "black" and _color("eso", ["eso"]) == colors["eso"]
    many = tuple(f"law{k}" for k in range(40))  # unregistered names: the colours no registered law has, then again
    extra = law_colors(many)
    palette = 20 - 4  # tab10 and tab20's ten light shades, less the four own colours
    first = [extra[f"law{k}"] for k in range(palette - (len(laws) - 4))]
    assert len(set(first)) == len(first) and not set(first) & set(colors.values())
    assert extra["law0"] == extra[f"law{palette}"] and len(set(extra.values())) == palette


@pytest.fixture()
def closes_figures():
    yield
    setup_matplotlib().close("all")


def _runs(n=60, seed=3):
    """A synthetic campaign of two laws: the columns the campaign figures read."""
    import numpy as np
    import pandas as pd

    rng = np.random.default_rng(seed)
    rows = []
    for law, spread in (("nussbaum", 1.0), ("hgogl", 3.0)):
        rows.append(pd.DataFrame({
            "law": law, "run": np.arange(n), "status": "ok",
            "downrange_error_km": spread * rng.normal(size=n), "altitude_error_km": spread * rng.normal(size=n),
            **{f"{name}_factor": 1.0 + 0.1 * rng.normal(size=n) for name in ("mass", "density", "cl", "cd")},
            "mach_final": 2.0 + 0.05 * rng.normal(size=n), "dynamic_pressure_final_pa": 600 + 30 * rng.normal(size=n),
            "h_final_km": 8.0 + 2.0 * rng.normal(size=n),
            "along_track_miss_km": spread * rng.normal(size=n), "crossrange_km": 0.3 * spread * rng.normal(size=n)}))
    runs = pd.concat(rows, ignore_index=True)
    runs.loc[0, "downrange_error_km"] = 500.0  # one run far outside every axis range
    return runs


def _draw_campaign(runs):
    from entryguide.config.model import Setup

    plt = setup_matplotlib()
    drawn = {}

    def save(fig, name, caption):
        figures.titled(fig, caption)
        drawn[name] = fig

    figures._campaign_figures(plt, save, runs, ["nussbaum", "hgogl"], Setup())
    return drawn


def test_laws_share_the_scatter_axes_and_a_point_outside_is_counted_on_its_panel(closes_figures):
    drawn = _draw_campaign(_runs())
    axes = [ax for ax in drawn["fig6_mc_scatter.png"].axes if ax.get_visible()]
    assert len(axes) == 2
    assert axes[0].get_xlim() == axes[1].get_xlim() and axes[0].get_ylim() == axes[1].get_ylim()
    notes = [t.get_text() for t in axes[0].texts]
    assert "1 outside the axes" in notes and not axes[1].texts  # run 0 of nussbaum, at +500 km
    for name in ("fig8_mc_error_vs_factors.png",):
        rows = drawn[name].axes
        assert len({ax.get_ylim() for ax in rows[0:4] + rows[4:8]}) == 1  # downrange rows: one range, both laws


def test_every_campaign_figure_has_a_title(closes_figures):
    for name, fig in _draw_campaign(_runs()).items():
        assert fig._suptitle is not None and fig._suptitle.get_text(), name


def test_the_deploy_box_marks_the_runs_below_its_altitude_floor(closes_figures):
    import numpy as np

    runs = _runs()
    fig = _draw_campaign(runs)["fig11_deploy_box.png"]
    ax = fig.axes[0]
    crosses = sum(len(c.get_offsets()) for c in ax.collections if c.get_paths() and len(c.get_offsets())
                  and c.get_label().startswith("_") and c.get_sizes()[0] == 14)
    assert crosses == int(np.sum(runs["h_final_km"] < 5.0))  # the default box's floor, 5 km


def test_the_deploy_ellipse_drawn_has_the_semi_axes_of_the_sample_covariance(closes_figures):
    import numpy as np

    runs = _runs()
    fig = _draw_campaign(runs)["fig13_deploy_ellipses.png"]
    law = runs[runs["law"] == "hgogl"]
    cov = np.cov(np.vstack([law["along_track_miss_km"], law["crossrange_km"]]))
    a, b = np.sqrt(-2.0 * np.log(0.01) * np.linalg.eigvalsh(cov))[::-1]  # chi2 with 2 dof: -2 ln(1 - p)
    labels = [line.get_label() for line in fig.axes[1].get_lines()]
    assert f"99 %: {a:.2f} x {b:.2f} km" in labels
