"""Matplotlib figures from result objects, drawn headless. No physics here.

:func:`new_figure` and :func:`save_png` are the cheap way to make a figure: a
:class:`matplotlib.figure.Figure` on the Agg canvas directly (no :mod:`matplotlib.pyplot`, no
figure manager, nothing to close) with fixed margins in inches instead of ``tight_layout`` /
``constrained_layout`` (which measure every text once more and make ``savefig`` draw the figure
twice). matplotlib is imported inside these functions only, so importing this module costs
nothing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flexexu.errors import InputError
from flexexu.results import ModalResult

__all__ = ["new_figure", "plain_log_labels", "plot_modal_result", "save_png"]

#: PNG resolution of the package's figures [dots per inch]
DPI = 110


def new_figure(width: float, height: float, nrows: int = 1, ncols: int = 1, *,
               left: float = 0.85, right: float = 0.2, bottom: float = 0.55, top: float = 0.45,
               hspace: float = 0.25, wspace: float = 0.75, sharex: bool = False,
               sharey: bool = False, squeeze: bool = True):
    """A figure with an ``nrows`` x ``ncols`` grid of axes and fixed margins.

    Parameters
    ----------
    width, height : float
        Figure size [inch].
    nrows, ncols : int, optional
        Axes grid.
    left, right, bottom, top : float, optional
        Margins between the figure edge and the axes grid [inch]: ``left`` holds the y tick
        labels and label, ``bottom`` the x ones, ``top`` the title (about 0.2 in per title line
        at 10 pt, more for a multi-line one).
    hspace, wspace : float, optional
        Gaps between rows / columns of axes [inch].
    sharex, sharey : bool, optional
        Share the x / y axis among the axes (inner tick labels hidden).
    squeeze : bool, optional
        Drop grid dimensions of length one from ``axes`` (else always 2-D).

    Returns
    -------
    fig : matplotlib.figure.Figure
        The figure, on an Agg canvas (save it with :func:`save_png`).
    axes : numpy.ndarray of matplotlib.axes.Axes
        Shape ``(nrows, ncols)``; with ``squeeze``, as :func:`matplotlib.pyplot.subplots` gives
        it (a single Axes for a 1 x 1 grid, 1-D for one row or column).

    Raises
    ------
    InputError
        If the margins and gaps leave no room for the axes.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=DPI)
    FigureCanvasAgg(fig)
    ax_w = (width - left - right - (ncols - 1) * wspace) / ncols
    ax_h = (height - bottom - top - (nrows - 1) * hspace) / nrows
    if ax_w <= 0 or ax_h <= 0:
        raise InputError(f"margins (left {left}, right {right}, bottom {bottom}, top {top}, "
                         f"hspace {hspace}, wspace {wspace} in) leave no room for a {nrows} x "
                         f"{ncols} grid of axes in a {width} x {height} in figure; allowed: "
                         "margins and gaps smaller than the figure")
    axes = fig.subplots(nrows, ncols, sharex=sharex, sharey=sharey, squeeze=False,
                        gridspec_kw={"left": left / width, "right": 1.0 - right / width,
                                     "bottom": bottom / height, "top": 1.0 - top / height,
                                     "hspace": hspace / ax_h, "wspace": wspace / ax_w})
    if not squeeze:
        return fig, axes
    return fig, (axes[0, 0] if axes.size == 1 else np.squeeze(axes))


def plain_log_labels(axis) -> None:
    """Label a log-scaled ``axis`` (``ax.xaxis`` / ``ax.yaxis``) with plain numbers ("30",
    "200", "1000") instead of matplotlib's default mathtext powers of ten, which are slower to
    lay out; which ticks get a label is unchanged.

    Parameters
    ----------
    axis : matplotlib.axis.Axis
        An axis on a log scale.
    """
    from matplotlib.ticker import LogFormatter

    axis.set_major_formatter(LogFormatter())
    axis.set_minor_formatter(LogFormatter(labelOnlyBase=False))


def save_png(fig, path: str | Path, dpi: int = DPI) -> Path:
    """Write ``fig`` as a PNG file at ``dpi`` and return its path.

    Text is rendered without font hinting, which cuts the cost of laying out and rendering each
    glyph in matplotlib's FreeType text path (the bulk of drawing a labelled figure) at no
    visible loss at this resolution; zlib level 1 encodes faster than the default level 6 for
    somewhat larger files (``benchmarks/figures_cpu.py`` measures both). A figure from :func:`new_figure` needs no
    closing; one made with :mod:`matplotlib.pyplot` still has to be closed by its caller.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        PNG file to write (its directory is created).
    dpi : int, optional
        Resolution [dots per inch].

    Returns
    -------
    Path
        The written file.
    """
    from matplotlib import rc_context

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with rc_context({"text.hinting": "no_hinting"}):
        fig.savefig(path, dpi=dpi, pil_kwargs={"compress_level": 1})
    return path


def plot_modal_result(result: ModalResult, path: str | Path, title: str | None = None) -> Path:
    """Write a figure of the mode shapes (if the result has them) and the frequencies.

    Parameters
    ----------
    result : ModalResult
        Output of a modal analysis.
    path : str or Path
        PNG file to write.
    title : str, optional
        Figure title.

    Returns
    -------
    Path
        The written file.
    """
    has_shapes = result.mode_shapes is not None and result.shape_positions is not None
    fig, axes = new_figure(11 if has_shapes else 6, 4.2, 1, 2 if has_shapes else 1, left=0.8,
                           right=0.2, bottom=0.55, top=0.45, wspace=1.0, squeeze=False)
    ax = axes[0, 0]
    k = np.arange(1, len(result.omega_rad_s) + 1)
    ax.semilogy(k, result.frequency_hz, "o-")
    plain_log_labels(ax.yaxis)
    for ki, f in zip(k, result.frequency_hz):
        ax.annotate(f"{f:.4g} Hz", (ki, f), textcoords="offset points", xytext=(5, -12), fontsize=8)
    ax.set_xlabel("mode number")
    ax.set_ylabel("natural frequency f [Hz]")
    ax.set_xticks(k)
    ax.grid(True, which="both", alpha=0.3)
    if has_shapes:
        ax = axes[0, 1]
        shapes = np.asarray(result.mode_shapes)
        s = np.asarray(result.shape_positions)
        for i in range(shapes.shape[1]):
            w = shapes[:, i]
            scale = np.max(np.abs(w)) or 1.0
            ax.plot(s, w / scale, label=f"mode {i + 1}: {result.frequency_hz[i]:.4g} Hz")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel("position along the link s [m]")
        ax.set_ylabel("transverse shape\n(max-normalised) [-]")
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or f"Bending modes ({result.method})")
    return save_png(fig, path, dpi=120)
