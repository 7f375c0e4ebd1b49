"""Every figure the package draws is checked as it is saved: nothing outside the canvas
(handling.report.figures.layout_problems; pyproject.toml turns its LayoutWarning, and
matplotlib's layout warnings, into errors in every test that draws a figure). Here: that the
check catches what it should, and passes what it should."""

import warnings

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from handling.report.figures import LayoutWarning, layout_problems, save_figure


def _figure(title: str, layout: bool = True, legend_outside: bool = False):
    figure = Figure(figsize=(4, 3))
    FigureCanvasAgg(figure)
    ax = figure.subplots()
    ax.plot([0, 1], [0, 1], label="a line")
    ax.set_title(title)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if legend_outside:
        ax.legend(loc="upper left", bbox_to_anchor=(1.05, 1.0))
    if layout:
        figure.tight_layout()
    return figure


def test_a_laid_out_figure_has_no_problem(tmp_path):
    figure = _figure("a short title")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        save_figure(figure, tmp_path / "fine.png")
    assert layout_problems(figure) == []


def _saved_with_warnings(figure, path) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        save_figure(figure, path)
    assert all(issubclass(w.category, LayoutWarning) for w in caught)
    return [str(w.message) for w in caught]


def test_a_clipped_title_is_caught_and_named(tmp_path):
    figure = _figure("a title far too long for a figure only four inches wide, running off its edges", layout=False)
    messages = _saved_with_warnings(figure, tmp_path / "clipped.png")
    assert any("'a title far too long" in m and "crosses the canvas's left and right edge" in m for m in messages)
    assert (tmp_path / "clipped.png").exists()  # the figure is still written: a layout fault loses nothing


def test_a_legend_beyond_the_edge_is_caught(tmp_path):
    figure = _figure("a title", layout=False, legend_outside=True)
    assert any("'legend' crosses the canvas's right edge" in m
               for m in _saved_with_warnings(figure, tmp_path / "legend.png"))
    figure = _figure("a title", layout=True, legend_outside=True)  # tight_layout makes room for it
    save_figure(figure, tmp_path / "legend_fixed.png")
    assert layout_problems(figure) == []


def test_the_suite_treats_a_layout_warning_as_an_error():
    """The filter in pyproject.toml is in force (else the check above would only warn)."""
    with pytest.raises(LayoutWarning):
        warnings.warn("probe", LayoutWarning)


def test_a_laid_out_figure_is_drawn_once_as_it_is_saved_and_the_file_is_the_same(tmp_path):
    """After ``tight_layout`` matplotlib keeps a placeholder layout engine, and savefig draws a figure
    with any engine twice; save_figure draws it once, and the file is the one the double draw gives."""
    once, twice = _figure("a title"), _figure("a title")
    draws = []
    once.canvas.mpl_connect("draw_event", lambda event: draws.append(event))
    save_figure(once, tmp_path / "once.png")
    assert len(draws) == 1
    twice.set_dpi(110)
    twice.savefig(tmp_path / "twice.png", dpi=110, format="png")  # as matplotlib saves it, layout engine kept
    assert (tmp_path / "once.png").read_bytes() == (tmp_path / "twice.png").read_bytes()
