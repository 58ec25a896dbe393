"""The one plotting set-up: matplotlib without a display (Agg), for every study's PNG files, and the two
helpers that keep figures fast to write: many curves as one artist, and a layout from fixed margins."""
from __future__ import annotations

import numpy as np


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (no screen needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # titles at a fixed height above their axes: matplotlib otherwise measures every tick label of every
    # panel at each draw to place them (half the drawing time of a figure of eight log-scaled panels)
    matplotlib.rcParams["axes.titley"] = 1.0
    return plt


def curves(ax, x, Y, log: bool = False, **style):
    """The rows of ``Y`` (n_curves, len(x)) against ``x`` as one LineCollection — the same picture as one
    ``plot`` per row, drawn as one artist (a study's 60 angles per panel: 10× fewer objects to lay out and
    draw); ``log``: a logarithmic y axis (rows ≤ 0 are left out there, as ``semilogy`` leaves them)."""
    from matplotlib.collections import LineCollection

    Y = np.atleast_2d(np.asarray(Y, float))
    x = np.asarray(x, float)
    segs = np.stack([np.broadcast_to(x, Y.shape), np.where(Y > 0, Y, np.nan) if log else Y], axis=-1)
    style.setdefault("linewidths", style.pop("lw", 1.0))
    if "color" in style:
        style["colors"] = style.pop("color")
    lc = ax.add_collection(LineCollection(segs, **style))
    if log:
        ax.set_yscale("log")
    finite = segs[..., 1][np.isfinite(segs[..., 1])]
    if finite.size:
        ax.update_datalim(np.column_stack([[x.min(), x.max()], [finite.min(), finite.max()]]))
    ax.autoscale_view()
    return lc


def fixed_layout(fig, left: float = 0.85, right: float = 0.2, top: float = 0.75, bottom: float = 0.55,
                 wspace: float = 0.28, hspace: float = 0.3) -> None:
    """Subplot margins in inches (left, right, top, bottom) and gaps as fractions of a panel: what
    ``tight_layout`` finds for our panels (titles, one y label, tick labels), without measuring every tick
    label of every axis first (it took more time than drawing the figure)."""
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h, bottom=bottom / h,
                        wspace=wspace, hspace=hspace)
