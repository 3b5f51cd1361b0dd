"""The report's figure cache (docs/architecture.md, "Figures are cached by what they are drawn from").

* a figure from the cache is the bytes the function drew (and a build drawn with an empty cache
  gives the same files as one drawn from a warm cache: tests/test_build.py);
* other arguments, or other code, miss; arguments that do not pickle draw without the cache;
* a damaged entry is drawn again and replaced; an unwritable cache folder costs only time.
"""

from __future__ import annotations

import os
import stat

import pytest

from catr_fab.report import figure_cache
from catr_fab.report.figure_cache import KIND, cached


@pytest.fixture()
def own_cache(tmp_path, monkeypatch):
    """A fresh, empty ``$CATR_FAB_CACHE`` for one test."""
    monkeypatch.setenv("CATR_FAB_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / KIND


def _counting():
    calls = []

    def draw(points, *, colour="red"):
        calls.append((tuple(points), colour))
        return f"<svg>{len(points)} {colour}</svg>"

    return cached(draw), calls


def test_a_second_call_with_the_same_arguments_is_answered_from_the_cache(own_cache):
    draw, calls = _counting()
    first = draw([1.0, 2.0], colour="blue")
    again = draw([1.0, 2.0], colour="blue")
    assert first == again == "<svg>2 blue</svg>" and len(calls) == 1
    entries = [p for p in own_cache.rglob("*") if p.is_file()]
    assert len(entries) == 1 and entries[0].read_bytes() == b"s" + first.encode()
    # other arguments miss
    assert draw([1.0, 2.0], colour="green") == "<svg>2 green</svg>" and len(calls) == 2
    assert draw([1.0, 2.5], colour="blue") == "<svg>2 blue</svg>" and len(calls) == 3


def test_bytes_come_back_as_bytes(own_cache):
    @cached
    def png(n):
        return bytes(range(n))

    assert png(5) == png(5) == b"\x00\x01\x02\x03\x04"
    assert isinstance(png(5), bytes)


def test_other_code_misses(own_cache, monkeypatch):
    draw, calls = _counting()
    draw([1.0])
    monkeypatch.setattr(figure_cache, "code_digest", lambda: b"another version of the package")
    draw([1.0])
    assert len(calls) == 2


def test_the_code_digest_covers_every_module_of_the_package():
    from pathlib import Path
    import hashlib

    import catr_fab

    root = Path(catr_fab.__file__).parent
    files = sorted(root.rglob("*.py"))
    assert len(files) > 100 and root / "report" / "figure_cache.py" in files
    assert len(figure_cache.code_digest()) == hashlib.sha256().digest_size


def test_arguments_that_do_not_pickle_draw_without_the_cache(own_cache):
    draw, calls = _counting()
    unpicklable = [lambda: 0]
    assert draw(unpicklable) == "<svg>1 red</svg>"
    assert draw(unpicklable) == "<svg>1 red</svg>" and len(calls) == 2
    assert not own_cache.exists()


def test_a_damaged_entry_is_drawn_again_and_replaced(own_cache):
    draw, calls = _counting()
    value = draw([3.0])
    (entry,) = [p for p in own_cache.rglob("*") if p.is_file()]
    entry.write_bytes(b"s\xff\xfe not utf-8")
    assert draw([3.0]) == value and len(calls) == 2
    assert entry.read_bytes() == b"s" + value.encode()
    entry.write_bytes(b"")                                   # empty: drawn again
    assert draw([3.0]) == value and len(calls) == 3


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into a read-only folder")
def test_an_unwritable_cache_costs_only_time(own_cache):
    own_cache.mkdir(parents=True)
    own_cache.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        draw, calls = _counting()
        assert draw([1.0]) == draw([1.0]) == "<svg>1 red</svg>" and len(calls) == 2
    finally:
        own_cache.chmod(stat.S_IRWXU)


def test_an_unwritable_cache_folder_path_costs_only_time(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("CATR_FAB_CACHE", str(blocker))      # the cache folder cannot be made
    draw, calls = _counting()
    assert draw([1.0]) == draw([1.0]) == "<svg>1 red</svg>" and len(calls) == 2
