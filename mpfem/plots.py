"""Figures (matplotlib, headless). The only module that imports matplotlib."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.patches import Circle, Patch

from packings.model import Packing

_COLOURS = ["#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860", "#da8bc3"]


def _save(fig: plt.Figure, path: str | os.PathLike) -> None:
    """Save atomically: render to a temporary file in the same folder, then rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{path.suffix}")
    fig.savefig(tmp, dpi=150, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)


def plot_packing(packing: Packing, path: str | os.PathLike, title: str | None = None) -> None:
    """Draw a 2D packing: discs coloured by material, die walls and punches, axes in mm.

    Parameters
    ----------
    packing : Packing
        A 2D packing.
    path : path-like
        Output image (format from the suffix, e.g. ``.png``).
    title : str, optional
        Figure title; default: generator, N and relative density.
    """
    if packing.dim != 2:
        raise ValueError("plot_packing draws 2D packings only")
    labels = sorted(set(packing.material.tolist()))
    colour = {m: _COLOURS[k % len(_COLOURS)] for k, m in enumerate(labels)}
    w, h = packing.die.width, packing.die.height
    fig, ax = plt.subplots(figsize=(6.0, 6.0 * min(max(h / w, 0.4), 2.5)))
    discs = [Circle(tuple(c), r) for c, r in zip(packing.centres, packing.radii, strict=True)]
    ax.add_collection(
        PatchCollection(
            discs,
            facecolor=[colour[m] for m in packing.material],
            edgecolor="black",
            linewidth=0.4,
        )
    )
    ax.plot([0, 0, w, w], [h, 0, 0, h], color="black", linewidth=2.0)  # die walls, bottom punch
    ax.plot([0, w], [h, h], color="#555555", linewidth=2.0, linestyle="--")  # top punch
    ax.set_aspect("equal")
    margin = 0.03 * max(w, h)
    ax.set_xlim(-margin, w + margin)
    ax.set_ylim(-margin, h + margin)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    generator = packing.meta.get("generator", "packing")
    ax.set_title(
        title or f"{generator}: N = {packing.n_particles}, ρ = {packing.relative_density():.4f}"
    )
    if len(labels) > 1:
        ax.legend(
            handles=[Patch(color=colour[m], label=m) for m in labels],
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
        )
    _save(fig, path)


def size_histogram(diameters: np.ndarray, path: str | os.PathLike) -> None:
    """Histogram of particle diameters (mm) with D10, D50, D90 marked."""
    fig, ax = plt.subplots(figsize=(5.0, 3.5))
    ax.hist(diameters, bins=min(40, max(5, len(diameters) // 5)), color=_COLOURS[0])
    for q in np.percentile(diameters, [10, 50, 90]):
        ax.axvline(q, color="black", linestyle=":")
    ax.set_xlabel("diameter (mm)")
    ax.set_ylabel("particles")
    _save(fig, path)
