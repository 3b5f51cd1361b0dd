"""Shared fixtures: the paper's designs and the repository paths (keep this file small)."""

from __future__ import annotations

from pathlib import Path

import pytest

from catr_fab.io.design_toml import load_design

REPO = Path(__file__).resolve().parent.parent
TEMPLATES = REPO / "templates"


#: Fixtures that make a test ``slow``: the full build of the paper design (its first build in a
#: session solves the finite-element stiffness, ≈ 35 s) and the paper design's STEP files.
SLOW_FIXTURES = frozenset({"paper_build", "paper_step"})


def pytest_collection_modifyitems(config, items):
    """Every test that needs a :data:`SLOW_FIXTURES` fixture is marked ``slow``; the other slow
    tests are marked where they are.  ``pytest -m "not slow"`` skips them locally; CI runs all."""
    for item in items:
        names = set(getattr(item, "fixturenames", ()))
        if SLOW_FIXTURES & names:
            item.add_marker(pytest.mark.slow)
        if "paper_build" in names or item.get_closest_marker("paper_build_group"):
            # one worker builds the paper design once and runs every test that reads it
            # (pytest-xdist --dist loadgroup); the other worker runs the rest meanwhile
            item.add_marker(pytest.mark.xdist_group("paper-build"))


@pytest.fixture(scope="session", autouse=True)
def stiffness_cache(tmp_path_factory):
    """The caches of every run in the tests (``$CATR_FAB_CACHE``: its ``stiffness`` and ``step``
    folders; subprocesses inherit it): a session folder, never the user's ``~/.cache``; the
    first build of the paper design fills it.  Tests that must make their STEP files anew say
    ``cache=False``.  Under pytest-xdist the workers share one folder (entries are written
    atomically, so a worker reads a whole entry or none), and a finite-element solve done by
    one worker is not done again by the other."""
    import os

    if os.environ.get("PYTEST_XDIST_WORKER"):
        folder = tmp_path_factory.getbasetemp().parent / "stiffness-cache-shared"
        folder.mkdir(exist_ok=True)
    else:
        folder = tmp_path_factory.mktemp("stiffness-cache")
    old = os.environ.get("CATR_FAB_CACHE")
    os.environ["CATR_FAB_CACHE"] = str(folder)
    yield folder
    if old is None:
        os.environ.pop("CATR_FAB_CACHE", None)
    else:
        os.environ["CATR_FAB_CACHE"] = old


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def paper_robot():
    """The embedded default design: the paper's dual-segment Table II/III robot (docs/model.md §8)."""
    return load_design(None)


@pytest.fixture(scope="session")
def single_robot():
    """``templates/paper-single-segment.toml``: the proximal segment alone."""
    return load_design(TEMPLATES / "paper-single-segment.toml")


@pytest.fixture(scope="session")
def paper_toml_text() -> str:
    """Text of ``templates/paper-dual-segment.toml``."""
    return (TEMPLATES / "paper-dual-segment.toml").read_text("utf-8")


@pytest.fixture(scope="session")
def paper_build(tmp_path_factory):
    """One full ``catr-fab build`` of the paper design: ``(output folder, summary dict)``.

    Shared by the build and report tests: the full pipeline costs seconds, so it runs once.
    """
    from catr_fab.pipeline import run_build

    out = tmp_path_factory.mktemp("paper-build") / "paper-dual-segment"
    return out, run_build(load_design(None), out)
