"""The report's figures, kept by what they are drawn from (docs/architecture.md, "Caches").

matplotlib draws the report's eleven figures and the four shop drawings in about as many CPU
seconds as the rest of a rebuild takes, and a rebuild of an unchanged design draws the same figures from the same data.
:func:`cached` keeps each figure's SVG (or PNG) in ``$CATR_FAB_CACHE/figures``
(:func:`catr_fab.io.cache.cache_dir`) under the sha256 of

* the drawing function's module and name, and its arguments as pickled;
* the source of every module of catr_fab (a change anywhere in the package draws afresh, so a
  figure can never come from older code), and the versions of matplotlib and numpy.

A figure from the cache is the bytes the function returned when it drew them, so the report's
bytes do not depend on whether the cache answered.  Arguments that do not pickle, or pickle
differently in another process (a set of strings follows the hash seed), only miss the cache.
Deleting the folder is always safe.
"""

from __future__ import annotations

import functools
import hashlib
import pickle
from pathlib import Path

from catr_fab.io.atomic import write_bytes
from catr_fab.io.cache import cache_dir

__all__ = ["KIND", "cached", "cached_in", "code_digest"]

#: The cache folder's name under ``$CATR_FAB_CACHE``.
KIND = "figures"


@functools.lru_cache(maxsize=1)
def code_digest() -> bytes:
    """sha256 of every ``.py`` file of the catr_fab package (relative path and bytes, sorted) and
    of the matplotlib and numpy versions: read once per process (about 200 files, milliseconds)."""
    import matplotlib
    import numpy

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256(f"matplotlib {matplotlib.__version__} numpy {numpy.__version__}".encode())
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode("utf-8") + b"\0")
        h.update(path.read_bytes())
    return h.digest()


def _key(fn, args, kwargs) -> str | None:
    try:
        blob = pickle.dumps((fn.__module__, fn.__qualname__, args, sorted(kwargs.items())), protocol=4)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None
    return hashlib.sha256(code_digest() + blob).hexdigest()


def cached_in(kind: str, ignore: tuple[str, ...] = ()):
    """A decorator like :func:`cached` keeping its values in ``$CATR_FAB_CACHE/<kind>``: for another
    result that is slow, pure and a function of picklable arguments (the build's rod load cases,
    :mod:`catr_fab.pipeline.loads_files`).  Keyword arguments named in ``ignore`` stay out of the
    key: they change how the value is computed (on how many processes), not the value."""
    def decorate(fn):
        return _cached(fn, kind, ignore)
    return decorate


def cached(fn):
    """``fn`` (returning ``str`` or ``bytes``) answered from the figure cache when it drew the
    same arguments with the same code before (module docstring)."""
    return _cached(fn, KIND)


def _cached(fn, kind: str, ignore: tuple[str, ...] = ()):
    @functools.wraps(fn)
    def inner(*args, **kwargs):
        key = _key(fn, args, {k: v for k, v in kwargs.items() if k not in ignore})
        if key is None:
            return fn(*args, **kwargs)
        path = cache_dir(kind) / key[:2] / key
        try:
            data = path.read_bytes()
        except OSError:
            data = b""
        if data[:1] == b"s":
            try:
                return data[1:].decode("utf-8")
            except UnicodeDecodeError:
                pass                             # a damaged entry: drawn again and overwritten
        elif data[:1] == b"b":
            return data[1:]
        value = fn(*args, **kwargs)
        tagged = b"s" + value.encode("utf-8") if isinstance(value, str) else b"b" + bytes(value)
        try:
            write_bytes(path, tagged)
        except OSError:                          # a read-only or full cache folder costs only time
            pass
        return value
    inner.uncached = fn
    return inner
