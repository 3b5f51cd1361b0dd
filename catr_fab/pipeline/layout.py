"""Which stage of ``catr-fab build`` runs in which process (docs/architecture.md, pipeline).

Each :class:`Stage` declares the results it reads and writes and what it costs.  :func:`plan`
derives the process layout from those declarations and the number of workers: stages linked by
their data (one reads what another writes) stay in one process, the group holding the first
stage runs in the build's own process, and the other groups are placed on the workers largest
first, each on the least loaded (the longest-processing-time rule).  The bytes of every file do
not depend on the layout (tests/test_build.py builds with 1, 2 and 4 workers).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

__all__ = ["Stage", "Layout", "plan", "check_declarations"]


@dataclass(frozen=True, slots=True)
class Stage:
    """One stage of the build.

    name : shown in the progress and ``manifest.json``.  run : ``run(ctx) -> list[Path]`` writes
    its files into ``ctx.out`` and leaves its results in ``ctx.results``.
    reads : the result keys it reads (only these are in its ``ctx.results``).
    writes : the result keys it leaves (exactly these; it may replace a key it reads).
    cost : CPU seconds on the paper design with warm caches, one core (benchmarks/README.md
        "Build end to end"): only the layout uses it.
    final : runs after every other stage, in the build's own process.
    opt_in : the build option that turns the stage on (``step``); without it the stage does
        nothing and the layout counts it as free.
    cold_cost : what the stage costs when its cache cannot answer (CPU seconds, the same
        measure), used instead of ``cost`` when the build option ``f"{name}_cold"`` is true.
    """

    name: str
    run: Callable[..., list[Path]]
    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()
    cost: float = 0.0
    final: bool = False
    opt_in: str | None = None
    cold_cost: float | None = None

    def cost_with(self, options: dict) -> float:
        """The declared cost; its ``cold_cost`` when ``options`` say its cache is cold; 0 when the
        stage is opt-in and ``options`` leave it off."""
        if self.opt_in is not None and not options.get(self.opt_in):
            return 0.0
        if self.cold_cost is not None and options.get(f"{self.name}_cold"):
            return self.cold_cost
        return self.cost


@dataclass(frozen=True, slots=True)
class Layout:
    """``home``: the stages of the build's own process, in order; ``away``: one tuple of stages
    per other process (empty with one worker)."""

    home: tuple[Stage, ...]
    away: tuple[tuple[Stage, ...], ...]


def _groups(stages: tuple[Stage, ...]) -> list[list[int]]:
    """Indices of ``stages`` joined where one reads what another writes (connected components)."""
    parent = list(range(len(stages)))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    writer = {}
    for i, s in enumerate(stages):
        for key in s.writes:
            writer.setdefault(key, i)
    for i, s in enumerate(stages):
        for key in s.reads:
            if key in writer:
                parent[root(i)] = root(writer[key])
    groups: dict[int, list[int]] = {}
    for i in range(len(stages)):
        groups.setdefault(root(i), []).append(i)
    return sorted(groups.values())


def plan(stages, workers: int, options: dict | None = None) -> Layout:
    """The process layout of ``stages`` (not final) on ``workers`` processes (≥ 1), with the
    build ``options`` (which opt-in stages run).

    The first stage's group is the build's own process's (it holds the stages the report's early
    figures read); every other group goes, largest declared cost first, to the process whose
    load is least so far (the build's own on a tie).  Stages keep their order within a process.
    """
    stages = tuple(s for s in stages if not s.final)
    if not stages:
        return Layout(home=(), away=())
    options = options or {}
    cost = [s.cost_with(options) for s in stages]
    groups = _groups(stages)
    home = next(g for g in groups if 0 in g)
    others = sorted((g for g in groups if g is not home), key=lambda g: (-sum(cost[i] for i in g), g[0]))
    load = [sum(cost[i] for i in home)] + [0.0] * (max(1, int(workers)) - 1)
    placed: list[list[int]] = [list(home)] + [[] for _ in load[1:]]
    for g in others:
        k = min(range(len(load)), key=lambda j: (load[j], j))
        placed[k] += g
        load[k] += sum(cost[i] for i in g)
    as_stages = [tuple(stages[i] for i in sorted(p)) for p in placed]
    return Layout(home=as_stages[0], away=tuple(p for p in as_stages[1:] if p))


def check_declarations(stage: Stage, before: dict, after: dict) -> None:
    """Raise ``AssertionError`` unless ``stage`` kept to what it declares writing.

    ``before``: its ``ctx.results`` as given (those of its declared reads that exist); ``after``:
    as it left it.  It may change or add only keys it declares writing, must leave every key it
    writes and does not read, and drops none.
    """
    changed = {k for k in after if k not in before or after[k] is not before[k]}
    missing = {k for k in stage.writes if k not in stage.reads and k not in after}
    dropped = set(before) - set(after)
    if not changed <= set(stage.writes) or missing or dropped:
        raise AssertionError(f"build stage {stage.name!r} declares writing {sorted(stage.writes)} but changed "
                             f"{sorted(changed)}, did not leave {sorted(missing)}, dropped {sorted(dropped)}")
