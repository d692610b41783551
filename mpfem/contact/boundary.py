"""The contact boundary of a multi-body mesh: oriented segments, their neighbours, body moduli.

Every boundary node starts exactly one boundary segment, so slave node ``i`` of the contact
arrays is ``segments[i, 0]`` and per-slave data (state, pressures) are indexed like segments.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from mpfem.contact.settings import ContactParameterError

if TYPE_CHECKING:
    from mpfem.mesh.multibody import MultiBodyMesh


@dataclass(frozen=True, eq=False)
class ContactBoundary:
    """Boundary segments of all bodies and what contact needs to know about them.

    Attributes
    ----------
    n_nodes : int
        Nodes of the whole mesh (the force vector has 2 n_nodes entries).
    segments : (n_segments, 2) int
        Node pairs, counter-clockwise around each body; slave ``i`` is node ``segments[i, 0]``.
    segment_previous, segment_next : (n_segments,) int
        Neighbouring segments on the same body loop.
    segment_body : (n_segments,) int
        Body of each segment.
    body_segment_start : (n_bodies + 1,) int
        Body ``b`` owns segments ``body_segment_start[b]:body_segment_start[b + 1]``.
    body_modulus : (n_bodies,) float
        Plane-strain modulus E* = E / (1 - nu^2) of each body, MPa.
    """

    n_nodes: int
    segments: np.ndarray
    segment_previous: np.ndarray
    segment_next: np.ndarray
    segment_body: np.ndarray
    body_segment_start: np.ndarray
    body_modulus: np.ndarray

    @property
    def n_segments(self) -> int:
        """Number of boundary segments (= slave nodes)."""
        return len(self.segments)

    @property
    def n_bodies(self) -> int:
        """Number of bodies."""
        return len(self.body_modulus)

    @property
    def slave_nodes(self) -> np.ndarray:
        """Node id of every slave, shape (n_segments,)."""
        return self.segments[:, 0]


def contact_boundary(mesh: MultiBodyMesh, laws: Mapping[str, object] | Sequence) -> ContactBoundary:
    """Contact boundary of a 2D multi-body mesh.

    Parameters
    ----------
    mesh : MultiBodyMesh
        Bodies with closed counter-clockwise boundary loops.
    laws : mapping from material label to law, or sequence in ``mesh.materials`` order
        Material laws (any object with ``youngs_modulus`` and ``poisson_ratio`` in MPa, as the
        laws of :mod:`mpfem.material`).
    """
    if mesh.dim != 2:
        raise ContactParameterError("contact boundaries are implemented for 2D meshes only")
    if isinstance(laws, Mapping):
        missing = [m for m in mesh.materials if m not in laws]
        if missing:
            raise ContactParameterError(f"no material law for {missing}")
        ordered = [laws[m] for m in mesh.materials]
    else:
        ordered = list(laws)
        if len(ordered) != len(mesh.materials):
            raise ContactParameterError(
                f"{len(ordered)} laws given for {len(mesh.materials)} materials"
            )
    moduli = np.array(
        [law.youngs_modulus / (1.0 - law.poisson_ratio**2) for law in ordered], dtype=float
    )
    segments = np.asarray(mesh.boundary_segments, dtype=np.int64)
    starts = np.asarray(mesh.body_segment_start, dtype=np.int64)
    index = np.arange(len(segments))
    body = np.asarray(mesh.segment_body, dtype=np.int64)
    first, last = starts[body], starts[body + 1]
    previous = np.where(index == first, last - 1, index - 1)
    following = np.where(index == last - 1, first, index + 1)
    if not (
        np.array_equal(segments[previous, 1], segments[:, 0])
        and np.array_equal(segments[following, 0], segments[:, 1])
    ):
        raise ContactParameterError("boundary segments of a body do not form a closed loop")
    return ContactBoundary(
        n_nodes=mesh.n_nodes,
        segments=segments,
        segment_previous=previous,
        segment_next=following,
        segment_body=body,
        body_segment_start=starts,
        body_modulus=moduli[np.asarray(mesh.body_material)],
    )
