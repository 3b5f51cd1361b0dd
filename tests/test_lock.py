"""The locks agree with pyproject.toml's ranges and with each other (docs/dependencies.md).

requirements/app.lock is what the README's build command installs, requirements/test.lock what
the test command and .ci/run install; both are written by scripts/lock.  A range edited without
refreshing the locks, or a lock edited by hand, fails here before it reaches a user.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

REPO = Path(__file__).resolve().parent.parent
PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9_.\-]*)==([^\s;\\]+)(?:\s*;\s*([^\\]+?))?\s*\\?$", re.M)


def _lock(name: str) -> dict[str, dict]:
    text = (REPO / "requirements" / name).read_text("utf-8")
    pins = {}
    blocks = re.split(r"\n(?=[A-Za-z0-9])", text)
    for block in blocks:
        m = PIN.match(block.splitlines()[0]) if block.strip() and not block.startswith("#") else None
        if m:
            hashes = re.findall(r"--hash=sha256:([0-9a-f]{64})", block)
            pins[canonicalize_name(m.group(1))] = {"version": m.group(2), "marker": m.group(3), "hashes": hashes}
    return pins


def _project() -> dict:
    return tomllib.loads((REPO / "pyproject.toml").read_text("utf-8"))["project"]


APP = _lock("app.lock")
TEST = _lock("test.lock")


def test_the_locks_are_not_empty_and_every_pin_is_hashed():
    assert len(APP) > 40 and len(TEST) > len(APP)
    for name, pin in {**APP, **TEST}.items():
        assert pin["hashes"], f"{name}=={pin['version']} has no --hash (pip --require-hashes refuses it)"


@pytest.mark.parametrize("extra", [None, "test"])
def test_every_dependency_is_pinned_inside_its_range(extra):
    project = _project()
    reqs = project["dependencies"] if extra is None else project["optional-dependencies"][extra]
    lock = APP if extra is None else TEST
    for line in reqs:
        req = Requirement(line)
        name = canonicalize_name(req.name)
        assert name in lock, f"{req.name} is in pyproject.toml but not in the lock: run scripts/lock --keep"
        assert req.specifier.contains(lock[name]["version"], prereleases=True), (
            f"{req.name}=={lock[name]['version']} in the lock is outside pyproject.toml's {req.specifier}")


def test_the_application_lock_is_the_test_lock_without_the_test_tools():
    """The tests ran with the versions a user installs: every application pin is a test pin."""
    for name, pin in APP.items():
        assert name in TEST, name
        assert TEST[name]["version"] == pin["version"], (name, pin["version"], TEST[name]["version"])
        assert set(pin["hashes"]) == set(TEST[name]["hashes"]), name


def test_the_build_backend_is_locked_for_the_no_isolation_install():
    """`pip install --no-deps --no-build-isolation -e .` builds with what the lock installed."""
    backend = tomllib.loads((REPO / "pyproject.toml").read_text("utf-8"))["build-system"]["requires"]
    build_in = [line for line in (REPO / "requirements" / "build.in").read_text("utf-8").splitlines()
                if line.strip() and not line.startswith("#")]
    assert sorted(map(str, map(Requirement, build_in))) == sorted(map(str, map(Requirement, backend)))
    for line in backend:
        req = Requirement(line)
        name = canonicalize_name(req.name)
        assert name in APP, f"build requirement {req.name} is not in app.lock"
        assert req.specifier.contains(APP[name]["version"]), (req.name, APP[name]["version"])


def test_the_readme_and_ci_install_through_the_locks():
    readme = (REPO / "README.md").read_text("utf-8")
    ci = (REPO / ".ci" / "run").read_text("utf-8")
    assert "--require-hashes -r requirements/app.lock" in readme
    test_cmd = [line for line in readme.splitlines() if "python3 -m venv" in line and "test.lock" in line]
    assert len(test_cmd) == 1, "the README gives one test command"
    assert test_cmd[0].strip() in ci, ".ci/run runs the README's test command verbatim"
