"""The STEP cache (docs/step.md §5): an unchanged tube is read back byte for byte, with the checks
made when it was first written; any change of its geometry writes it again; a damaged entry is
ignored and rewritten; ``cache=False`` neither reads nor writes."""

from __future__ import annotations

from dataclasses import replace

import pytest
from test_step import SMALL

from catr_fab.io import step_cache
from catr_fab.pipeline import step_files
from catr_fab.io.design_toml import load_design


@pytest.fixture()
def small_robot(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL, "utf-8")
    return load_design(path)


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.glob("*.step"))}


def test_second_write_is_read_from_the_cache_with_the_same_bytes(small_robot, tmp_path):
    cache = tmp_path / "cache"
    _f, first = step_files.write_step(small_robot, tmp_path / "a", cache=cache, workers=1)
    assert [t["cached"] for t in first["tubes"]] == [False, False]
    assert len(list(cache.glob("*.step-block"))) == 2
    _f, again = step_files.write_step(small_robot, tmp_path / "b", cache=cache, workers=1)
    assert [t["cached"] for t in again["tubes"]] == [True, True]
    assert _files(tmp_path / "a") == _files(tmp_path / "b")
    keys = ("valid", "solids", "volume", "volume_analytic", "relative_error", "through_holes", "passed")
    for a, b in zip(first["tubes"], again["tubes"]):
        assert {k: a[k] for k in keys} == {k: b[k] for k in keys}
        assert b["passed"] is True
    # Without the cache: the same bytes, made again.
    _f, plain = step_files.write_step(small_robot, tmp_path / "c", cache=False, workers=1)
    assert [t["cached"] for t in plain["tubes"]] == [False, False]
    assert _files(tmp_path / "c") == _files(tmp_path / "a")


def test_the_key_follows_the_solid_and_nothing_else(small_robot):
    seg = small_robot.segments[0]
    k = step_cache.step_key(seg, "outer")
    assert k == step_cache.step_key(replace(seg, translation=(1.0, 2.0)), "outer")   # not the solid
    assert k != step_cache.step_key(seg, "inner")
    assert k != step_cache.step_key(replace(seg, name="other"), "outer")            # the solid's name
    slits = replace(seg.outer.slits, d_s=seg.outer.slits.d_s * 1.001)
    assert k != step_cache.step_key(replace(seg, outer=replace(seg.outer, slits=slits)), "outer")
    assert k != step_cache.step_key(replace(seg, outer=replace(seg.outer, tip_length=1.5)), "outer")
    # The other tube's slits change this tube's first entity id, not its key.
    other = replace(seg.outer.slits, N=3)
    assert step_cache.step_key(replace(seg, outer=replace(seg.outer, slits=other)), "inner") == \
        step_cache.step_key(seg, "inner")


def test_an_entry_numbered_from_another_first_id_is_renumbered_exactly(small_robot, tmp_path):
    """Fewer slits on the outer tube move the inner tube's first entity id: its entry is read
    and renumbered, and the file is the one the writer makes from the new id."""
    cache = tmp_path / "cache"
    step_files.write_step(small_robot, tmp_path / "a", cache=cache, workers=1)
    seg = small_robot.segments[0]
    fewer = replace(small_robot, segments=(replace(seg, outer=replace(seg.outer, slits=replace(seg.outer.slits, N=3))),))
    _f, moved = step_files.write_step(fewer, tmp_path / "b", cache=cache, workers=1)
    assert [t["cached"] for t in moved["tubes"]] == [False, True]
    step_files.write_step(fewer, tmp_path / "c", cache=False, workers=1)
    assert _files(tmp_path / "b") == _files(tmp_path / "c")
    a = (tmp_path / "a" / "proximal-inner.step").read_text("ascii")
    b = (tmp_path / "b" / "proximal-inner.step").read_text("ascii")
    assert a != b                                            # the ids did move
    assert [t["passed"] for t in moved["tubes"]] == [True, True]


def test_an_unchecked_entry_is_not_used_for_a_checked_write(small_robot, tmp_path):
    cache = tmp_path / "cache"
    _f, quick = step_files.write_step(small_robot, tmp_path / "a", cache=cache, check=False, workers=1)
    assert [t["valid"] for t in quick["tubes"]] == [None, None]
    _f, checked = step_files.write_step(small_robot, tmp_path / "b", cache=cache, workers=1)
    assert [t["cached"] for t in checked["tubes"]] == [False, False]
    assert all(t["passed"] is True for t in checked["tubes"])
    # An unchecked run reads the checked entry but reports what an unchecked run reports.
    _f, again = step_files.write_step(small_robot, tmp_path / "c", cache=cache, check=False, workers=1)
    assert [t["cached"] for t in again["tubes"]] == [True, True]
    assert [(t["valid"], t["passed"]) for t in again["tubes"]] == [(None, None), (None, None)]
    assert [t["volume_analytic"] for t in again["tubes"]] == [t["volume_analytic"] for t in quick["tubes"]]


def test_the_key_holds_the_installed_ocp_and_numpy():
    versions = step_cache._versions()
    assert versions["ocp"] != "absent" and versions["numpy"] != "absent"


@pytest.mark.parametrize("damage", ["garbage block", "one digit changed", "record not an object",
                                    "record of another tube", "checks missing"])
def test_a_damaged_entry_is_written_again(small_robot, tmp_path, caplog, damage):
    import json

    cache = tmp_path / "cache"
    step_files.write_step(small_robot, tmp_path / "a", cache=cache, workers=1)
    block = min(cache.glob("*.step-block"))
    record = block.with_suffix(".json")
    meta = json.loads(record.read_text("utf-8"))
    if damage == "garbage block":
        block.write_text("#1=garbage;\n", "ascii")
    elif damage == "one digit changed":
        text = block.read_text("ascii")
        i = text.index("CARTESIAN_POINT('',(") + 21
        block.write_text(text[:i] + ("1" if text[i] != "1" else "2") + text[i + 1:], "ascii")
    elif damage == "record not an object":
        record.write_text("[]", "utf-8")
    elif damage == "record of another tube":
        record.write_text(json.dumps({**meta, "name": "../elsewhere"}), "utf-8")
    else:
        record.write_text(json.dumps({**meta, "checks": {"volume_analytic": 1.0}}), "utf-8")
    _f, again = step_files.write_step(small_robot, tmp_path / "b", cache=cache, workers=1)
    assert sorted(t["cached"] for t in again["tubes"]) == [False, True]
    assert "unreadable" in caplog.text
    assert _files(tmp_path / "a") == _files(tmp_path / "b")
    assert json.loads(record.read_text("utf-8"))["sha256"] == meta["sha256"]      # rewritten


def test_a_cache_that_cannot_be_written_only_warns(small_robot, tmp_path, caplog):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the cache folder should be", "utf-8")
    _f, summary = step_files.write_step(small_robot, tmp_path / "a", cache=blocker / "step", workers=1)
    assert all(t["passed"] is True and t["cached"] is False for t in summary["tubes"])
    assert "not written" in caplog.text


def test_the_cache_drops_its_least_recently_used_entries(small_robot, tmp_path):
    import os

    cache = tmp_path / "cache"
    step_files.write_step(small_robot, tmp_path / "a", cache=cache, workers=1)
    records = sorted(cache.glob("*.json"))
    assert len(records) == 2
    sizes = {r.stem: r.stat().st_size + r.with_suffix(".step-block").stat().st_size for r in records}
    old, new = records
    os.utime(old, ns=(1, 1))                                  # the older one
    assert step_cache.prune(cache, limit=sum(sizes.values()) - 1) == [old.stem]
    assert not old.exists() and not old.with_suffix(".step-block").exists() and new.exists()
    # A hit makes an entry recent again; the entry kept is never dropped.
    os.utime(new, ns=(1, 1))
    _f, again = step_files.write_step(small_robot, tmp_path / "b", cache=cache, workers=1)
    assert sorted(t["cached"] for t in again["tubes"]) == [False, True]
    assert new.stat().st_mtime_ns > 1
    assert step_cache.prune(cache, limit=0, keep=new.stem) == [old.stem]
    assert [r.stem for r in cache.glob("*.json")] == [new.stem]
