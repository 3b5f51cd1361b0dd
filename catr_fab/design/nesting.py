"""How tubes nest: the radial gap between a bore and the tube inside it (docs/model.md §8.1).

Within a segment the inner tube runs in the outer tube's bore; between segments the distal
outer tube passes through the proximal inner tube.  Either way the gap is ``(id - od) / 2`` and
must be at least ``rules.radial_gap``, with :data:`~catr_fab.tolerances.GAP_SLACK` of slack so
that a gap written exactly at the limit passes.  One home for the rule: the design's validation
uses it on numbers, the sweeps on arrays of samples.
"""

from __future__ import annotations

from catr_fab import tolerances

__all__ = ["radial_gap", "gap_too_small"]


def radial_gap(bore_id, od):
    """Radial gap (mm) between a bore of diameter ``bore_id`` and a tube of diameter ``od``
    inside it, ``(id - od) / 2`` (scalars or arrays)."""
    return (bore_id - od) / 2.0


def gap_too_small(gap, minimum):
    """Whether ``gap`` breaks the minimum radial gap ``minimum`` (mm; scalars or arrays)."""
    return gap < minimum - tolerances.GAP_SLACK
