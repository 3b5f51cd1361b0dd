"""The build's final stage ``verification-file``: ``verification.json`` (docs/files.md "Bench verification").

It gathers the ``verification`` stage's sweeps, workspace and Table IV statics with the ``loads``
stage's Table IV under every set-up (the rod of docs/model.md §3.7).  The two stages run in
different processes, so a final stage writes the file.
"""

from __future__ import annotations

from catr_fab.io.atomic import write_text
from catr_fab.pipeline.stages import json_text

__all__ = ["stage_verification_file"]


def stage_verification_file(ctx) -> list:
    """``verification.json`` (docs/files.md "Bench verification"); nothing when the
    ``verification`` stage did not run."""
    if ctx.results.get("verification") is None:
        return []
    data = {k: ctx.results.get(k) for k in ("verification", "workspace", "statics")}
    # the arrays behind the report's figures stay out of the file (its rows are in the sweep CSVs)
    data["verification"] = {k: v for k, v in data["verification"].items() if k != "expected"}
    if data["statics"]:
        data["statics"] = {k: v for k, v in data["statics"].items() if k != "columns"}
        loads = ctx.results.get("loads") or {}
        data["statics"]["setups"] = (loads.get("table_iv") or {}).get("setups")
    path = ctx.out / "verification.json"
    write_text(path, json_text(data))
    return [path]
