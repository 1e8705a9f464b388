"""The one place cadgen chooses matplotlib's backend and writes its PNG figures.

Figures are only ever written to files, so the backend is Agg (no display needed); it is chosen
when the first figure is made, not when a module is imported. PNGs are written atomically and
without the matplotlib version in their metadata, so the same figure gives the same bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import atomic, memory


def pyplot():
    """``matplotlib.pyplot`` with the Agg backend selected."""
    import matplotlib  # imported on first use: only the plotting stages need it

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def preload() -> None:
    """Import matplotlib (Agg) and its 3D toolkit now. A process that forks workers which draw
    (the pipeline) calls this first: each forked worker then inherits the imported modules,
    shared with this process, instead of importing them again (some 0.4 s of CPU and 15 MB of
    memory per worker)."""
    pyplot()
    import mpl_toolkits.mplot3d.art3d  # noqa: F401  (the renders' 3D collections)


#: A 2D axes' title position (axes fraction), given so that matplotlib does not place it itself:
#: that measures every tick label of the axes on each drawing, to keep the title clear of ticks
#: on top or a y offset text, which cadgen's plots do not have (the title lands here either way).
TITLE_Y = 1.0

#: zlib level of the PNGs: 3 is some 30 % faster to encode than PIL's default 6 (the figures are
#: large flat areas, so the files grow only ~4 %, and stay smaller than matplotlib's RGBA ones).
PNG_COMPRESS_LEVEL = 3


def margins(fig, *, left_in: float, right_in: float, bottom_in: float, top_in: float,
            wspace: float = 0.2, hspace: float = 0.2) -> None:
    """Place the figure's subplot grid with fixed margins (inches from each edge) and gaps
    (``wspace``/``hspace``: fractions of an axes' width/height, as in ``subplots_adjust``).

    What ``tight_layout`` would find, written down: it measures every tick label and title of
    every axes to get there, which costs more than drawing the figure."""
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=left_in / w, right=1.0 - right_in / w, bottom=bottom_in / h,
                        top=1.0 - top_in / h, wspace=wspace, hspace=hspace)


def add_patch(ax, patch):
    """``ax.add_patch(patch)`` without its update of the data limits, for axes whose limits are
    set explicitly: that update finds the extrema of every Bezier segment of the outline in
    Python (a circle is eight), and costs more than drawing the patch. Returns the patch."""
    return ax.add_artist(patch)


def save_png(fig, path: str | Path, *, dpi: float | None = None) -> Path:
    """Write ``fig`` to ``path`` as PNG atomically (at ``dpi``, else the figure's), then close it.

    Drawn once on the Agg canvas and encoded by PIL directly (what ``savefig`` does, without
    its second, output-less drawing pass when a layout engine is set): opaque figures as RGB,
    no text chunks (no version stamp), the dpi in the pHYs chunk, zlib level
    :data:`PNG_COMPRESS_LEVEL`."""
    plt = pyplot()
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    try:
        if dpi is not None:
            fig.set_dpi(dpi)
        canvas = fig.canvas if isinstance(fig.canvas, FigureCanvasAgg) else FigureCanvasAgg(fig)
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        pixels = np.ascontiguousarray(rgba[..., :3]) if bool((rgba[..., 3] == 255).all()) else rgba
        write_png(pixels, path, dpi=fig.dpi)
    finally:
        plt.close(fig)
        memory.release()  # a drawing worker draws one picture after another: keep it small
    return Path(path)


def write_png(pixels: np.ndarray, path: str | Path, *, dpi: float = 100.0) -> Path:
    """Write an (H, W, 3 or 4) uint8 image to ``path`` as PNG atomically: encoded by PIL at
    zlib level :data:`PNG_COMPRESS_LEVEL`, no text chunks, ``dpi`` in the pHYs chunk."""
    from PIL import Image

    with atomic.atomic_path(path) as tmp:
        Image.fromarray(np.ascontiguousarray(pixels)).save(tmp, format="png", compress_level=PNG_COMPRESS_LEVEL,
                                                           dpi=(dpi, dpi))
    return Path(path)
