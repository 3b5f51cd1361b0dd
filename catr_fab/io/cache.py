"""Where catr_fab keeps results that are costly to make and depend only on their inputs.

One folder per kind (``stiffness``, ``step``): ``$CATR_FAB_CACHE/<kind>`` when that variable is
set, else ``$XDG_CACHE_HOME/catr_fab/<kind>``, else ``~/.cache/catr_fab/<kind>``.  Each kind
keys its entries by the sha256 of everything its result depends on (see its module), writes
them atomically, and ignores (and later overwrites) an entry it cannot read.  Deleting a folder
is always safe: the next run makes its entries again.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

__all__ = ["cache_dir", "digest", "source_digest"]


def cache_dir(kind: str) -> Path:
    """The folder of the ``kind`` cache (see the module docstring); not created here."""
    root = os.environ.get("CATR_FAB_CACHE")
    if root:
        return Path(root) / kind
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "catr_fab" / kind


def digest(data) -> str:
    """sha256 (hex) of plain data (dicts, lists, str, numbers) in canonical JSON (sorted keys)."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def source_digest(*modules: str) -> str:
    """sha256 (hex) of the source files of the named modules (found, not imported): a key part
    that changes with the code that makes a cached result."""
    from importlib.util import find_spec

    h = hashlib.sha256()
    for name in modules:
        h.update(name.encode("utf-8") + b"\0")
        h.update(Path(find_spec(name).origin).read_bytes())
    return h.hexdigest()
