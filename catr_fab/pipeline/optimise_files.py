"""Files of an optimiser run: ``pareto.csv``, the chosen ``design.toml``, the front plot and
``summary.json`` (docs/model.md §8 ``optimise``, §5).  Shared by ``catr-fab optimise`` and the build."""

from __future__ import annotations

from pathlib import Path
from collections.abc import Mapping

from catr_fab.io.atomic import write_bytes, write_text
from catr_fab.io.csvio import write_rows
from catr_fab.io.design_toml import dumps_design
from catr_fab.io.jsonio import dumps

__all__ = ["write_optimise_outputs"]


def write_optimise_outputs(result, out: Path, figures: Mapping[str, bytes] | None = None) -> tuple[list[Path], dict]:
    """Write every file of ``result`` (an :class:`~catr_fab.optimise.run.OptimiseResult`) into ``out``.

    ``figures`` maps file names to bytes already rendered (the front plot,
    :func:`catr_fab.report.pareto.front_files`): ``io`` writes, it does not draw.  Returns the
    written paths and the summary dict (as written to ``summary.json``).
    """
    from catr_fab.optimise import CSV_COLUMNS, csv_rows

    out = Path(out)
    rows = [[str(x) if isinstance(x, int) else x for x in row] for row in csv_rows(result)]
    files = [
        write_text(out / "pareto.csv", write_rows(CSV_COLUMNS, rows)),
        write_text(out / "design.toml", dumps_design(result.robot)),
    ]
    files += [write_bytes(out / name, data) for name, data in (figures or {}).items()]
    summary = {**result.summary, "files": [f.name for f in files] + ["summary.json"]}
    # Strict JSON (catr_fab.io.jsonio: allow_nan=False, a non-finite number is null); the
    # optimiser itself writes None where a value does not exist (stage 1's ε, a skipped bound).
    files.append(write_text(out / "summary.json", dumps(summary)))
    return files, summary
