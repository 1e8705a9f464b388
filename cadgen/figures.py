"""The one place cadgen chooses matplotlib's backend and writes its PNG figures.

Figures are only ever written to files, so the backend is Agg (no display needed); it is chosen
when the first figure is made, not when a module is imported. PNGs are written atomically and
without the matplotlib version in their metadata, so the same figure gives the same bytes.
"""

from __future__ import annotations

from pathlib import Path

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


def save_png(fig, path: str | Path, *, dpi: float | None = None) -> Path:
    """Write ``fig`` to ``path`` as PNG atomically (at ``dpi``, else the figure's), then close it."""
    plt = pyplot()
    from matplotlib.layout_engine import PlaceHolderLayoutEngine

    extra = {} if dpi is None else {"dpi": dpi}
    if isinstance(fig.get_layout_engine(), PlaceHolderLayoutEngine):
        # What a finished fig.tight_layout() leaves: a layout engine that does nothing, but whose
        # presence makes savefig draw the whole figure once more (without output) first.
        fig.set_layout_engine(None)
    try:
        with atomic.atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", metadata={"Software": None}, **extra)
    finally:
        plt.close(fig)
        memory.release()  # a drawing worker draws one picture after another: keep it small
    return Path(path)
