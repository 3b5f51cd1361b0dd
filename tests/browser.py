"""Headless Chromium for the tests that open what the build wrote (the report, the SVG files).

Debian's ``chromium`` (installed by ``.ci/run``); where it is absent, the tests that need it are
skipped with the reason shown in pytest's summary (``-rs``).  WebGL runs on SwiftShader, asked for
explicitly (``--use-angle=swiftshader --enable-unsafe-swiftshader``): Chromium's automatic
fallback to it logs a deprecation message to the page's console, which the tests count.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

needs_chromium = pytest.mark.skipif(
    CHROMIUM is None, reason="headless Chromium not installed (apt-get install chromium; .ci/run does)")


def chromium(args, tmp_path, timeout: float = 180):
    """Run headless Chromium with a fresh profile under ``tmp_path``; the completed process."""
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
           "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
           "--disable-quic", f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def console_lines(stderr: str) -> list[str]:
    """What the page wrote to its console (any level), from Chromium's ``--enable-logging`` output."""
    return [line for line in stderr.splitlines() if ":CONSOLE" in line]


def page_requests(netlog_path) -> list[str]:
    """URLs of the network requests the page made, from a ``--log-net-log`` file.

    A request of the page carries the page's network isolation key (``file://`` for a local file);
    Chromium's own background requests carry none of it.
    """
    data = json.loads(netlog_path.read_text("utf-8"))
    start = data["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
    return [e["params"]["url"] for e in data["events"]
            if e["type"] == start and "file://" in str(e.get("params", {}).get("network_isolation_key", ""))]
