"""Helpers every ``catr-fab`` command shares: loading the design, JSON on stdout, output folders,
the progress bar."""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

__all__ = ["version", "load", "emit_json", "output_dir", "length_bounds", "check_chord", "design_arg", "fe_args",
           "progress_bar", "ProgressTasks", "quiet_run"]


def design_arg(sp) -> None:
    """The optional ``DESIGN`` positional argument of a command."""
    sp.add_argument("design", nargs="?", metavar="DESIGN",
                    help="design TOML file (default: the embedded paper-dual-segment design)")


def fe_args(sp, what: str = "the section stiffness") -> None:
    """``--level``, ``--cache`` and ``--no-cache``: where the FE records of a command come from."""
    sp.add_argument("--level", choices=("coarse", "default", "fine"), default="default",
                    help=f"FE mesh level of {what} (default: default)")
    sp.add_argument("--cache", metavar="DIR", help="stiffness cache folder (default $CATR_FAB_CACHE/stiffness)")
    sp.add_argument("--no-cache", action="store_true", help="solve the FE without reading or writing the cache")


def fe_records(args, robot, tubes) -> dict:
    """The FE records of ``tubes`` (names like ``proximal-outer``) under :func:`fe_args`' options,
    from the cache or solved with a progress bar (unless ``--quiet``)."""
    from catr_fab.pipeline.fe_runs import stiffness_records

    cache = False if args.no_cache else args.cache
    with progress_bar(quiet_run(args), unit="meshes") as bar:
        def progress(name, done, total):
            bar.update(name, done, total, f"{name}: FE solve")

        return stiffness_records(robot, args.level, cache, progress if bar is not None else None, list(tubes))


def version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("catr_fab")
    except PackageNotFoundError:
        return "0.0.0+unknown"


def load(args):
    from catr_fab.io.design_toml import load_design

    return load_design(getattr(args, "design", None))


def emit_json(data) -> None:
    from catr_fab.io.jsonio import dumps

    sys.stdout.write(dumps(data))


def output_dir(path, option: str = "-o", files: tuple[str, ...] = ()) -> Path:
    from catr_fab.io.paths import output_dir

    return output_dir(path, option, files)


def length_bounds(columns) -> dict[str, tuple[float, str]]:
    """CSV columns in mm (positions, advances, strokes), each bounded by the plausible ±LENGTH_MAX."""
    from catr_fab.design.limits import LENGTH_MAX

    return {c: (LENGTH_MAX, "mm") for c in columns if c in ("x", "y", "z", "Dp") or c.startswith(("q_", "Dp_"))}


def parse_formats(text: str | None, known: tuple[str, ...]) -> tuple[str, ...]:
    """``--format "dxf,svg"`` → ``("dxf", "svg")`` (lower case, in order, repeats dropped);
    ``None`` → every one of ``known``.  An unknown or an empty list is bad input."""
    from catr_fab.errors import InputError

    if text is None:
        return known
    items = tuple(dict.fromkeys(t.strip().lower() for t in str(text).split(",") if t.strip()))
    for f in items:
        if f not in known:
            raise InputError(f"--format {f!r}: unknown; choose from {', '.join(known)}")
    if not items:
        raise InputError(f"--format {text!r}: give at least one of {', '.join(known)}")
    return items


def check_chord(chord) -> None:
    """``--chord``: ``ARC_CHORD ≤ chord < 0.1`` mm, checked before any work."""
    if chord is None:
        return
    from catr_fab.errors import InputError
    from catr_fab.tolerances import ARC_CHORD

    # Finer facets than the 1 nm the slit outlines are flattened to add triangles, not accuracy
    # (and a 1e-12 mm chord would ask for billions of them); coarser than 0.1 mm misses slits.
    if not (ARC_CHORD <= chord < 0.1):
        raise InputError(f"--chord = {chord!r} mm: must lie in [{ARC_CHORD:g}, 0.1) mm (finer facets than the "
                         f"{ARC_CHORD:g} mm the slit arcs are flattened to add triangles, not accuracy)")


def quiet_run(args) -> bool:
    """Whether a command shows no progress: ``--quiet``, ``--json``, or stderr is not a terminal."""
    return bool(getattr(args, "quiet", False) or getattr(args, "json", False) or not sys.stderr.isatty())


class ProgressTasks:
    """The tasks of one progress bar (:func:`progress_bar`), by key, made on first use."""

    def __init__(self, live):
        self._live = live
        self._ids: dict = {}

    def update(self, key, completed: float, total: float, description: str) -> None:
        """Show task ``key`` at ``completed`` of ``total`` with ``description``."""
        if key not in self._ids:
            self._ids[key] = self._live.add_task(description, total=total)
        self._live.update(self._ids[key], completed=completed, total=total, description=description)


@contextlib.contextmanager
def progress_bar(quiet: bool, unit: str | None = None):
    """A transient rich progress bar on stderr while the block runs: yields its
    :class:`ProgressTasks`, or ``None`` when ``quiet``.  ``unit`` adds a "done/total unit" count
    and the elapsed time to the bar."""
    if quiet:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    columns = ((TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total} " + unit),
                TimeElapsedColumn()) if unit else Progress.get_default_columns())
    live = Progress(*columns, transient=True, console=Console(stderr=True))
    live.start()
    try:
        yield ProgressTasks(live)
    finally:
        live.stop()
