"""Pictures of packings and compacts: discs, stress fields, contacts, per-particle values."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.collections import LineCollection, PatchCollection, PolyCollection
from matplotlib.patches import Circle, Patch, Wedge

from mpfem.plots.base import _COLOURS, _save, plt
from packings.model import Packing

if TYPE_CHECKING:
    from mpfem.analysis import ContactNetwork, LineProfile, ParticleStatistics, Snapshot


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
    discs = [
        Circle(tuple(c), r) if side == 0 else Wedge(tuple(c), r, -90.0 * side, 90.0 * side)
        for c, r, side in zip(packing.centres, packing.radii, packing.cut_sides(), strict=True)
    ]  # a half disc on a mirror wall: the wedge inside the die
    ax.add_collection(
        PatchCollection(
            discs,
            facecolor=[colour[m] for m in packing.material],
            edgecolor="black",
            linewidth=0.4,
        )
    )
    if packing.die.mirror_walls:  # mirror planes dash-dotted, bottom punch solid
        ax.plot([0, 0], [0, h], [w, w], [0, h], color="black", linewidth=1.2, linestyle="-.")
        ax.plot([0, w], [0, 0], color="black", linewidth=2.0)
    else:
        ax.plot([0, 0, w, w], [h, 0, 0, h], color="black", linewidth=2.0)  # walls, bottom punch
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


_FIELD_LABELS = {
    "von_mises": "von Mises stress (MPa)",
    "pressure": "pressure (MPa)",
    "equivalent_plastic_strain": "equivalent plastic strain (-)",
}


def _field_label(field: str) -> str:
    """Axis label with unit of a snapshot field."""
    return _FIELD_LABELS.get(field, field)


def _die_outline(ax, width: float | None, height: float | None) -> None:
    """Die walls and bottom punch (solid) and top punch (dashed), mm."""
    if width is None or height is None:
        return
    ax.plot([0, 0, width, width], [height, 0, 0, height], color="black", linewidth=1.5)
    ax.plot([0, width], [height, height], color="#555555", linewidth=1.5, linestyle="--")


def _frame(ax, snapshot: Snapshot) -> None:
    """Equal axes in mm around the die (or the mesh), with a small margin."""
    low, high = snapshot.nodes.min(axis=0), snapshot.nodes.max(axis=0)
    if snapshot.die_width is not None and snapshot.cavity_height is not None:
        low = np.minimum(low, 0.0)
        high = np.maximum(high, [snapshot.die_width, snapshot.cavity_height])
    margin = 0.03 * float(np.max(high - low))
    ax.set_xlim(low[0] - margin, high[0] + margin)
    ax.set_ylim(low[1] - margin, high[1] + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")


def plot_field_snapshot(
    snapshot: Snapshot,
    path: str | os.PathLike,
    field: str = "von_mises",
    limits: tuple[float, float] | None = None,
    title: str | None = None,
) -> None:
    """The deformed compact, every quad filled with an element field, with a colour bar.

    Parameters
    ----------
    snapshot : mpfem.analysis.Snapshot
    path : path-like
        Output image.
    field : str
        Element field; ``von_mises`` and ``pressure`` are labelled in MPa.
    limits : (float, float), optional
        Colour scale (min, max), field units; default the field's range.
    title : str, optional
        Default: the time and, when known, the punch pressure.
    """
    values = snapshot.cell_field(field)
    polygons = snapshot.nodes[snapshot.quads]
    width = 6.0
    extent = np.ptp(snapshot.nodes, axis=0)
    fig, ax = plt.subplots(figsize=(width, width * min(max(extent[1] / extent[0], 0.4), 2.5)))
    low, high = limits if limits is not None else (float(values.min()), float(values.max()))
    cells = PolyCollection(polygons, array=values, cmap="jet", edgecolors="face", linewidths=0.1)
    cells.set_clim(low, high if high > low else low + 1.0)
    ax.add_collection(cells)
    _die_outline(ax, snapshot.die_width, snapshot.cavity_height)
    _frame(ax, snapshot)
    fig.colorbar(cells, ax=ax, label=_field_label(field), shrink=0.8)
    if title is None:
        title = f"t = {snapshot.time_s:.4g} s"
        if snapshot.punch_pressure is not None:
            title += f", P = {snapshot.punch_pressure:.4g} MPa"
    ax.set_title(title)
    _save(fig, path)


def plot_coordination_histograms(
    coordination: list[np.ndarray], path: str | os.PathLike, labels: list[str] | None = None
) -> None:
    """Fraction of particles with each coordination number, one bar group per data set."""
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    top = max(int(np.max(c, initial=0)) for c in coordination)
    numbers = np.arange(top + 1)
    bar = 0.8 / max(len(coordination), 1)
    for k, cn in enumerate(coordination):
        fraction = np.bincount(np.asarray(cn, dtype=int), minlength=top + 1) / max(len(cn), 1)
        ax.bar(
            numbers - 0.4 + (k + 0.5) * bar,
            fraction,
            width=bar,
            color=_COLOURS[k % len(_COLOURS)],
            label=labels[k] if labels else None,
        )
    ax.set_xticks(numbers)
    ax.set_xlabel("coordination number (walls counted)")
    ax.set_ylabel("fraction of particles")
    if labels:
        ax.legend()
    _save(fig, path)


def plot_particle_statistics(statistics: ParticleStatistics, path: str | os.PathLike) -> None:
    """Per-particle mean (bars) and maximum (dots) of a field, coloured by material."""
    labels = sorted(set(statistics.material))
    colour = {m: _COLOURS[k % len(_COLOURS)] for k, m in enumerate(labels)}
    index = np.arange(len(statistics.mean))
    fig, ax = plt.subplots(figsize=(max(5.0, min(0.12 * len(index), 16.0)), 4.0))
    ax.bar(index, statistics.mean, color=[colour[m] for m in statistics.material], width=0.8)
    ax.plot(index, statistics.maximum, "k.", markersize=3, label="maximum")
    ax.set_xlabel("particle")
    ax.set_ylabel(f"particle {_field_label(statistics.field)}")
    handles = [Patch(color=colour[m], label=f"{m} (mean)") for m in labels]
    ax.legend(handles=[*handles, *ax.get_legend_handles_labels()[0]], fontsize=8)
    _save(fig, path)


def plot_force_chains(
    snapshot: Snapshot, contacts: ContactNetwork, path: str | os.PathLike, title: str | None = None
) -> None:
    """Force network: lines between the centres of touching particles, width ∝ contact force.

    Wall contacts are drawn from the particle centre to the wall. Particles are drawn faintly.
    """
    fig, ax = plt.subplots(figsize=(6.0, 6.0))
    ax.add_collection(
        PolyCollection(snapshot.nodes[snapshot.quads], facecolors="#dddddd", edgecolors="none")
    )
    centre = snapshot.body_centroids
    segments = [centre[a] for a in contacts.pairs.T] if len(contacts.pairs) else []
    lines = list(np.stack(segments, axis=1)) if segments else []
    forces = list(contacts.force)
    width, height = snapshot.die()
    bodies, walls = np.nonzero(contacts.wall_contact)
    for b, w in zip(bodies, walls, strict=True):
        x, y = centre[b]
        end = [(0.0, y), (width, y), (x, 0.0), (x, height)][w]
        lines.append(np.array([[x, y], end]))
        forces.append(contacts.wall_force[b, w])
    forces = np.nan_to_num(np.array(forces), nan=1.0)  # no forces known: equal widths
    scale = forces.max() if forces.size and forces.max() > 0 else 1.0
    ax.add_collection(
        LineCollection(lines, linewidths=0.3 + 4.0 * forces / scale, colors=_COLOURS[3])
    )
    _die_outline(ax, width, height)
    _frame(ax, snapshot)
    ax.set_title(title or f"contact forces ({contacts.force_source}), max {scale:.3g} N/mm")
    _save(fig, path)


def plot_line_profiles(
    profiles: list[LineProfile], path: str | os.PathLike, labels: list[str] | None = None
) -> None:
    """Field values against the distance from the particle centre along each line."""
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for k, profile in enumerate(profiles):
        ax.plot(
            profile.distance,
            profile.values,
            color=_COLOURS[k % len(_COLOURS)],
            marker=".",
            markersize=3,
            label=labels[k] if labels else None,
        )
    ax.set_xlabel("distance from the start point (mm)")
    ax.set_ylabel(_field_label(profiles[0].field) if profiles else "")
    ax.grid(alpha=0.3)
    if labels:
        ax.legend()
    _save(fig, path)
