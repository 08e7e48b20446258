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


def test_every_law_of_a_report_has_a_colour_of_its_own():
    """All registered laws in one report: distinct colours, nussbaum and hgogl keep theirs (tab10's blue and
    orange), and a law's colour is the same whatever figure asks (it depends on the report's laws only)."""
    from entryguide.laws import USER_LAWS
    from entryguide.report.figures import _color, law_colors

    laws = list(USER_LAWS)
    assert len(laws) >= 9
    colors = law_colors(tuple(laws))
    assert len(set(colors.values())) == len(laws), colors
    assert colors["nussbaum"] == "#1f77b4" and colors["hgogl"] == "#ff7f0e"
    assert [_color(law, laws) for law in laws] == [colors[law] for law in laws]
    assert _color("reference", laws) == "black"
    many = [f"law{k}" for k in range(20)]  # unregistered names: the free colours, 20 before any repeats
    assert len(set(law_colors(tuple(many)).values())) == 20
