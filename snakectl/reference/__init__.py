"""The reference motion: the piecewise-linear table of v_r with g_r and eta_r of (36)
(:mod:`~snakectl.reference.table`), its settings (:mod:`~snakectl.reference.spec`) and the
named generators (:mod:`~snakectl.reference.generators`, registered on import)."""

from snakectl.reference import generators  # noqa: F401  (registration)
from snakectl.reference.spec import ReferenceSpecBase, RowSpec
from snakectl.reference.table import Reference, ReferenceSamples, Segment, visited_shapes

__all__ = ["Reference", "ReferenceSamples", "ReferenceSpecBase", "RowSpec", "Segment", "visited_shapes"]
