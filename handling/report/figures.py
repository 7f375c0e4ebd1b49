"""Writing figures: one checked, atomic way for every figure the package draws."""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import PathError, SpecificationError
from ..tabular import atomic_write

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: The figure formats written (by the file name's extension).
FORMATS = (".png", ".pdf", ".svg")


def check_figure_path(path: str | os.PathLike[str]) -> Path:
    """A figure path with a supported extension, checked before anything is computed.

    Raises
    ------
    SpecificationError
        For another extension, naming the ones supported.
    """
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise SpecificationError(f"cannot draw a figure as {str(path)!r}: name a {', '.join(FORMATS)} file "
                                 f"(the format follows the extension)")
    return path


class LayoutWarning(UserWarning):
    """A figure drawn with something outside its canvas (a clipped title, label or legend); the
    test suite turns it into an error (pyproject.toml's ``filterwarnings``)."""


#: How far, inches, a drawn artist may reach past the canvas before it counts as outside.
LAYOUT_SLACK = 0.02


def layout_problems(figure: Figure) -> list[str]:
    """What of ``figure`` is drawn outside its canvas: the figure's tight bounding box (every
    visible artist that takes part in the layout — titles, labels, tick labels, legends) against
    the canvas, and each axes' title and labels.

    Returns
    -------
    list of str
        One line per problem, naming the text and the side it crosses; empty when all is inside.
    """
    # matplotlib's stubs give get_renderer to the Agg canvas only, which every figure here draws on
    renderer = figure.canvas.get_renderer()  # type: ignore[attr-defined]
    width, height = figure.get_size_inches()
    dpi = figure.dpi
    problems = []
    # the suptitle and the axes' side titles: private attributes matplotlib's stubs leave out (no public getter
    # gives the Text)
    texts = [figure._suptitle] if getattr(figure, "_suptitle", None) is not None else []  # type: ignore[attr-defined]
    for ax in figure.axes:
        if ax.get_visible():
            texts += [ax.title, ax._left_title, ax._right_title,  # type: ignore[attr-defined]
                      ax.xaxis.label, ax.yaxis.label]
            legend = ax.get_legend()
            if legend is not None:
                texts.append(legend)
    for artist in texts:
        if not artist.get_visible() or (hasattr(artist, "get_text") and not artist.get_text().strip()):
            continue
        box = artist.get_window_extent(renderer)
        sides = [side for side, out in (("left", box.x0 < -LAYOUT_SLACK * dpi),
                                        ("right", box.x1 > (width + LAYOUT_SLACK) * dpi),
                                        ("bottom", box.y0 < -LAYOUT_SLACK * dpi),
                                        ("top", box.y1 > (height + LAYOUT_SLACK) * dpi)) if out]
        if sides:
            name = artist.get_text() if hasattr(artist, "get_text") else type(artist).__name__.lower()
            problems.append(f"{name[:60]!r} crosses the canvas's {' and '.join(sides)} edge")
    tight = figure.get_tightbbox(renderer)
    if not problems and tight is not None and (tight.x0 < -LAYOUT_SLACK or tight.y0 < -LAYOUT_SLACK
                                               or tight.x1 > width + LAYOUT_SLACK or tight.y1 > height + LAYOUT_SLACK):
        problems.append(f"the drawn artists span {tight.x0:.2f}..{tight.x1:.2f} x {tight.y0:.2f}..{tight.y1:.2f} in "
                        f"on a {width:.2f} x {height:.2f} in canvas")
    return problems


def save_figure(figure: Figure, path: str | os.PathLike[str], dpi: int = 110) -> Path:
    """Save a matplotlib figure to ``path`` (PNG, PDF or SVG by its extension), atomically.

    Raises
    ------
    SpecificationError
        For an unsupported extension.
    PathError
        If the file cannot be written.
    """
    path = check_figure_path(path)
    figure.set_dpi(dpi)  # drawn at the figure's own dpi: the layout checked below is the one saved
    from matplotlib.layout_engine import PlaceHolderLayoutEngine
    if isinstance(figure.get_layout_engine(), PlaceHolderLayoutEngine):
        # what Figure.tight_layout leaves behind: the layout is done, but with any engine set savefig draws the
        # whole figure once more before it draws it for the file (a third of the time of saving)
        figure.set_layout_engine(None)
    with atomic_write(path, "wb", "figure file") as handle:
        figure.savefig(handle, dpi=dpi, format=path.suffix[1:].lower())
    for problem in layout_problems(figure):  # the layout as drawn (savefig has laid it out)
        warnings.warn(f"{path.name}: {problem}", LayoutWarning, stacklevel=2)
    return path


__all__ = ["FORMATS", "LayoutWarning", "PathError", "check_figure_path", "layout_problems", "save_figure"]
