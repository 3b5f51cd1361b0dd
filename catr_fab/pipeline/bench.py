"""Which segment of a design is the one the paper's bench measured (docs/model.md §7.2).

Table IV holds only for the paper's proximal segment, whatever the design is called; the build
compares with it only there.  The embedded paper design is the reference, read by
:mod:`catr_fab.io.design_toml`, so this sits with the stages, above the readers.
"""

from __future__ import annotations

import functools

from catr_fab.io.design_toml import load_design

__all__ = ["is_bench_segment"]


def is_bench_segment(segment) -> bool:
    """Whether ``segment`` is the paper's proximal segment, the one its Table IV bench measured.

    Table IV (docs/model.md §7.2) holds only for that segment, whatever the design is called;
    elsewhere there is no measurement to compare with (and its loads can fold a longer segment).
    """
    return segment == _bench_segment()


@functools.lru_cache(maxsize=1)
def _bench_segment():
    """The embedded design's proximal segment, parsed once (segments are immutable)."""
    return load_design(None).segments[0]

