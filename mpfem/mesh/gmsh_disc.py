"""Unstructured quadrilateral mesh of a disc with gmsh (the only module importing gmsh).

The unit disc is meshed once per (fineness, subdivide) and cached; particles scale and translate
that mesh, so a packing of a thousand equal-fineness discs costs one gmsh run.

Settings: Frontal-Delaunay triangulation (``Mesh.Algorithm = 6``) recombined into quads with the
Blossom matching (``Mesh.RecombineAll = 1``, ``Mesh.RecombinationAlgorithm = 1``), uniform element
size ``2 / fineness`` (diameter 2). gmsh's quad-dedicated Frontal-Delaunay (algorithm 8) is not
used: on a circle it often leaves quads with two boundary edges. Algorithm 6 does so rarely (about
one fineness in 25); such a quad has a nearly flat corner (scaled Jacobian ~ sin(2 pi /
n_boundary)) and is split here together with a neighbour (their hexagon becomes four quads
around two new nodes). Where Blossom leaves triangles (seen at some fineness below ~6), or with
``subdivide``, the disc is meshed at twice the size and every element split
(``Mesh.SubdivisionAlgorithm = 1``), which gives quads only.

Blossom prints warnings from C past ``General.Terminal = 0``; the process's stdout and stderr
are pointed at the null device while gmsh meshes.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from functools import lru_cache

import gmsh
import numpy as np

from mpfem.mesh.disc import DiscMesh, MeshParameterError
from mpfem.mesh.topology import boundary_loop, orient_counter_clockwise

_QUAD_TYPE = 3  # gmsh element type of the 4-node quadrangle
_TRIANGLE_TYPE = 2


class GmshMeshError(RuntimeError):
    """gmsh did not produce an all-quadrilateral mesh."""


@lru_cache(maxsize=1024)
def gmsh_unit_disc(fineness: float, subdivide: bool = False) -> DiscMesh:
    """Recombined quadrilateral gmsh mesh of the unit disc, cached, read-only.

    Parameters
    ----------
    fineness : float
        Diameter over element size: the target edge length is ``2 / fineness`` (unit radius).
    subdivide : bool
        Mesh at twice the size and split every element into quads (all-quad guaranteed). Done
        anyway, at no request, where plain recombination leaves triangles.

    Returns
    -------
    DiscMesh
        Counter-clockwise quads; boundary nodes exactly on the unit circle, in a closed
        counter-clockwise loop.

    Raises
    ------
    GmshMeshError
        If triangles are left even after subdivision (gmsh misbehaving).
    """
    if not np.isfinite(fineness) or fineness <= 0.0:
        raise MeshParameterError(f"fineness must be a positive finite number, got {fineness!r}")
    size = 2.0 / fineness * (2.0 if subdivide else 1.0)
    nodes, quads, n_triangles = _run_gmsh(size, subdivide)
    if n_triangles and not subdivide:
        nodes, quads, n_triangles = _run_gmsh(2.0 * size, True)
    if n_triangles:
        raise GmshMeshError(f"gmsh left {n_triangles} triangles at fineness {fineness}")
    used, quads = np.unique(quads, return_inverse=True)
    nodes, quads = nodes[used], quads.reshape(-1, 4)
    quads = orient_counter_clockwise(nodes, quads)
    nodes, quads = _split_flat_boundary_corners(nodes, quads, boundary_loop(quads))
    boundary = boundary_loop(quads)
    nodes[boundary] /= np.linalg.norm(nodes[boundary], axis=1)[:, None]
    for array in (nodes, quads, boundary):
        array.setflags(write=False)
    return DiscMesh(nodes=nodes, elements=quads, boundary=boundary)


def _split_flat_boundary_corners(
    nodes: np.ndarray, quads: np.ndarray, boundary: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Remove every quad corner that sits between two boundary edges of the same quad.

    Such a quad (a, b, c, d), a-b and b-c on the circle, has a nearly flat corner at b (interior
    angle pi - 2 pi / n_boundary). With a neighbour across c-d or d-a it forms a hexagon
    (h0, ..., h5) whose boundary edges are among h0-h1, h1-h2, h2-h3 (b is h1 or h2). Two new
    nodes e, f split it into four quads (h0, h1, e, h5), (h1, h2, f, e), (h2, h3, h4, f),
    (e, f, h4, h5), each holding at most one boundary edge; e and f are placed by Laplace
    smoothing on their edge neighbours (h1, h5, f) and (h2, h4, e). Of the two neighbours the one
    with the larger smallest corner scaled Jacobian is used (if positive). One new node or a
    diagonal swap cannot help: they only move the flat corner along the circle.

    Parameters
    ----------
    nodes : ndarray, shape (n_nodes, 2)
    quads : ndarray of int, shape (n_elements, 4)
        Counter-clockwise connectivity.
    boundary : ndarray of int, shape (n_boundary,)
        Counter-clockwise boundary loop.

    Returns
    -------
    nodes : ndarray, shape (n_nodes + 2 n_fixed, 2)
    quads : ndarray of int, shape (n_elements + 2 n_fixed, 4)
    """
    following = np.full(len(nodes), -1, dtype=np.int64)
    following[boundary] = np.roll(boundary, -1)
    on_boundary_edge = following[quads] == np.roll(quads, -1, axis=1)
    flat = on_boundary_edge & np.roll(on_boundary_edge, 1, axis=1)  # edges into and out of b
    if not flat.any():
        return nodes, quads
    owner = {
        (int(u), int(v)): element
        for element, quad in enumerate(quads)
        for u, v in zip(quad, np.roll(quad, -1), strict=True)
    }
    new_nodes: list[np.ndarray] = []
    replaced: set[int] = set()
    added: list[np.ndarray] = []
    for element, corner in zip(*np.nonzero(flat), strict=True):
        if int(element) in replaced:
            continue
        a, b, c, d = quads[element, (corner + np.arange(-1, 3)) % 4]
        options = []
        for across_cd, edge in ((True, (d, c)), (False, (a, d))):
            neighbour = owner.get((int(edge[0]), int(edge[1])))
            if neighbour is None or neighbour in replaced or neighbour == element:
                continue
            ring = quads[neighbour]
            first = int(np.flatnonzero(ring == edge[0])[0])
            x, y = ring[(first + np.arange(2, 4)) % 4]  # (d, c, x, y) or (a, d, x, y)
            hexagon = np.array([a, b, c, x, y, d] if across_cd else [y, a, b, c, d, x])
            if len(np.unique(hexagon)) < 6:  # the neighbour shares two edges: no hexagon
                continue
            points = _smoothed_pair(nodes[hexagon])
            e, f, h = len(nodes), len(nodes) + 1, hexagon  # renumbered once kept
            split = np.array(
                [
                    [h[0], h[1], e, h[5]],
                    [h[1], h[2], f, e],
                    [h[2], h[3], h[4], f],
                    [e, f, h[4], h[5]],
                ]
            )
            quality = _min_corner_jacobian(np.concatenate([nodes, points]), split)
            options.append((quality, neighbour, split, points))
        if options and max(options, key=lambda option: option[0])[0] > 0.0:
            _, neighbour, split, points = max(options, key=lambda option: option[0])
            replaced.update((int(element), neighbour))
            added.append(np.where(split >= len(nodes), split + len(new_nodes), split))
            new_nodes.extend(points)
    if not added:
        return nodes, quads
    kept = np.delete(quads, sorted(replaced), axis=0)
    return np.concatenate([nodes, np.array(new_nodes)]), np.concatenate([kept, *added])


def _smoothed_pair(hexagon: np.ndarray, sweeps: int = 30) -> np.ndarray:
    """Positions of e, f: Jacobi sweeps of e = mean(h1, h5, f), f = mean(h2, h4, e), (2, 2)."""
    e = f = hexagon.mean(axis=0)
    for _ in range(sweeps):
        e, f = (hexagon[1] + hexagon[5] + f) / 3.0, (hexagon[2] + hexagon[4] + e) / 3.0
    return np.stack([e, f])


def _min_corner_jacobian(nodes: np.ndarray, quads: np.ndarray) -> float:
    """Smallest corner scaled Jacobian of a few quads (cross of the two corner edges)."""
    x = nodes[quads]
    forward = np.roll(x, -1, axis=1) - x
    backward = np.roll(x, 1, axis=1) - x
    cross = forward[..., 0] * backward[..., 1] - forward[..., 1] * backward[..., 0]
    norms = np.linalg.norm(forward, axis=-1) * np.linalg.norm(backward, axis=-1)
    return float((cross / norms).min())


@contextmanager
def _quiet_file_descriptors() -> Iterator[None]:
    """Point file descriptors 1 and 2 at the null device (C-level prints), then restore them."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for descriptor in (*saved, null):
            os.close(descriptor)


def _run_gmsh(size: float, subdivide: bool) -> tuple[np.ndarray, np.ndarray, int]:
    """Mesh the unit disc in a private gmsh model; returns nodes, quads (0-based), triangles."""
    started_here = not gmsh.isInitialized()
    if started_here:
        gmsh.initialize(readConfigFiles=False, interruptible=False)
    settings = (
        ("General.Terminal", 0),
        ("General.NumThreads", 1),
        ("Mesh.Algorithm", 6),
        ("Mesh.RecombineAll", 1),
        ("Mesh.RecombinationAlgorithm", 1),
        ("Mesh.SubdivisionAlgorithm", 1 if subdivide else 0),
        ("Mesh.MeshSizeMin", size),
        ("Mesh.MeshSizeMax", size),
        ("Mesh.MeshSizeFromPoints", 0),
        ("Mesh.MeshSizeExtendFromBoundary", 0),
        ("Mesh.MeshSizeFromCurvature", 0),
    )
    # a session opened by someone else gets its options back afterwards
    previous = [(name, gmsh.option.getNumber(name)) for name, _ in settings]
    try:
        for name, value in settings:
            gmsh.option.setNumber(name, value)
        gmsh.model.add("mpfem_unit_disc")
        gmsh.model.occ.addDisk(0.0, 0.0, 0.0, 1.0, 1.0)
        gmsh.model.occ.synchronize()
        with _quiet_file_descriptors():
            gmsh.model.mesh.generate(2)
        tags, coordinates, _ = gmsh.model.mesh.getNodes()
        types, _, connectivity = gmsh.model.mesh.getElements(2)
    finally:
        gmsh.model.remove()
        if started_here:
            gmsh.finalize()
        else:
            for name, value in previous:
                gmsh.option.setNumber(name, value)
    index = np.zeros(int(tags.max()) + 1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    nodes = coordinates.reshape(-1, 3)[:, :2].copy()
    by_type = {int(t): c.astype(np.int64) for t, c in zip(types, connectivity, strict=True)}
    quads = index[by_type.get(_QUAD_TYPE, np.zeros(0, dtype=np.int64))].reshape(-1, 4)
    n_triangles = len(by_type.get(_TRIANGLE_TYPE, ())) // 3
    return nodes, quads, n_triangles
