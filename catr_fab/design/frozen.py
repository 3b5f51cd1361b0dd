"""A read-only mapping that pickles, hashes and compares like the dict it was made from.

``types.MappingProxyType`` cannot be pickled, and the build sends designs and results to other
processes; this is the one read-only mapping the design and the build result use
(docs/architecture.md, design).
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ["FrozenMap"]


class FrozenMap(Mapping):
    """An immutable mapping (insertion order kept).  ``FrozenMap({"a": 1})["a"] == 1``; no item or
    attribute can be set."""

    __slots__ = ("_data",)

    def __init__(self, data=()):
        object.__setattr__(self, "_data", dict(data))

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"FrozenMap({self._data!r})"

    def __hash__(self) -> int:
        return hash(tuple(self._data.items()))

    def __setattr__(self, name, value):
        raise AttributeError("FrozenMap is read-only")

    def __reduce__(self):
        return (FrozenMap, (self._data,))
