"""Run a sweep on Dask: chunks of vectorised samples, local or on a cluster (docs/sweep.md).

A sweep is split into chunks of :data:`DEFAULT_CHUNK` samples; one Dask task evaluates one chunk
with the vectorised model (:func:`evaluate_chunk`) and returns its rows of ``sweep.csv``
already formatted, with its arrays for the statistics.  Chunk ``k`` draws its samples from
``SeedSequence(seed, spawn_key=(k,))`` (a Latin hypercube is drawn once, from
``SeedSequence(seed)``, and handed to the chunks in slices), and the rows are assembled in chunk
order, so the same seed gives the same ``sweep.csv`` bytes whatever scheduler runs it and
however many workers share it.

Where it runs (``scheduler``):

``None`` / ``"threads"``
    the local machine, Dask's threaded scheduler on every core (the default);
``"processes"``
    the local machine, one process per core (Dask's multiprocessing scheduler);
``"tcp://HOST:PORT"`` (any address ``distributed.Client`` accepts)
    an existing ``dask.distributed`` cluster.  Tasks are submitted with ``retries``; a worker
    lost mid-sweep has its tasks (and the results it held) recomputed elsewhere by the
    scheduler, and since rows are keyed by chunk index none is lost or written twice.

Nothing is written here: the result comes back once every chunk is in, and
:mod:`catr_fab.pipeline.sweep_files` then writes ``sweep.csv`` and ``sweep.json`` atomically,
so an interrupted sweep leaves no partial file.
"""

from __future__ import annotations

import hashlib
import math
import os
import pickle
import time
from dataclasses import dataclass

import numpy as np

from catr_fab.errors import CatrFabError, InputError
from catr_fab.sweep import stats
from catr_fab.sweep.design import MAX_POINTS, DesignSpace, check_space, lhs_unit, points
from catr_fab.sweep.evaluate import Base, base_of, evaluate
from catr_fab.sweep.fe_factor import FeFactors, sample_factors
from catr_fab.sweep.rows import format_values
from catr_fab.sweep.tolerance import ToleranceSpec, as_cut, check_ranges, draw

__all__ = [
    "DEFAULT_CHUNK",
    "DEFAULT_SAMPLES",
    "CSV_FORMAT",
    "Plan",
    "make_plan",
    "ChunkResult",
    "evaluate_chunk",
    "SweepResult",
    "run_plan",
    "summarise",
    "headline_outputs",
]

#: Samples per Dask task: hundreds of vectorised analytic samples, so that a task costs a few
#: milliseconds of numpy and formatting against the scheduler's ≈ 1 ms per task.
DEFAULT_CHUNK = 500

#: Default number of samples (tolerance Monte-Carlo; a Latin hypercube's default is a tenth).
DEFAULT_SAMPLES = 10_000

#: Floats in sweep.csv: 12 significant digits in scientific notation, trailing zeros dropped
#: (``"%.11e"`` tidied, :func:`catr_fab.sweep.rows.sci12`; 5e-13 relative, a femtometre on a
#: millimetre), written by numpy (:func:`catr_fab.sweep.rows.format_values`).  The statistics
#: use the full doubles.
CSV_FORMAT = "%.11e"

_LOCAL = ("threads", "processes")


@dataclass(frozen=True)
class Plan:
    """Everything a chunk needs (picklable; the same object is sent with every task)."""

    kind: str
    base: Base
    samples: int
    seed: int
    chunk: int = DEFAULT_CHUNK
    tolerance: ToleranceSpec | None = None
    space: DesignSpace | None = None
    fe: FeFactors | None = None

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.samples / self.chunk)

    def rows(self, k: int) -> np.ndarray:
        return np.arange(k * self.chunk, min((k + 1) * self.chunk, self.samples))

    @property
    def waive_table1(self) -> bool:
        """Tolerance samples report Table I bounds as warnings (they bound the optimiser, not a part)."""
        return self.kind == "tolerance"


def _whole(value, name: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= value <= hi:
        raise InputError(f"{name} = {value!r}: must be a whole number in {lo}..{hi:,}")
    return int(value)


def make_plan(kind: str, robot, samples: int | None = None, seed: int = 0, chunk: int = DEFAULT_CHUNK,
              tolerance: ToleranceSpec | None = None, space: DesignSpace | None = None,
              fe: FeFactors | None = None) -> Plan:
    """A checked :class:`Plan`: ranges refused here, before any sample is drawn (InputError).

    ``fe``: a tolerance sweep's FE strain concentrations (:mod:`catr_fab.sweep.fe_factor`), solved
    for this robot and these tolerances (:func:`catr_fab.pipeline.fe_runs.tolerance_factors`).
    """
    base = base_of(robot)
    seed = _whole(seed, "--seed", 0, 2**63 - 1)
    chunk = _whole(chunk, "--chunk", 1, 100_000)
    if kind == "tolerance":
        if tolerance is None:
            raise InputError("sweep tolerance: needs the tolerances (catr_fab.io.sweep_toml.load_tolerances(None) "
                             "reads the documented defaults)")
        check_ranges(tolerance, base)
        samples = _whole(DEFAULT_SAMPLES if samples is None else samples, "--samples", 1, MAX_POINTS)
        return Plan("tolerance", base, samples, seed, chunk, tolerance=tolerance, fe=fe)
    if kind != "design":
        raise InputError(f"sweep kind = {kind!r}: one of tolerance, design")
    if fe is not None:
        raise InputError("--fe: applies to `sweep tolerance` (the FE strain is carried to first order in the "
                         "tolerances, not across a design space)")
    if space is None:
        raise InputError("sweep design: needs --grid GRID.toml (the parameters to sweep and their ranges)")
    check_space(space, base)
    if space.method == "grid":
        if samples is not None:
            raise InputError(f"--samples = {samples}: a grid has its own {space.size(None):,} points "
                             "(use method = \"lhs\" to choose the number)")
        samples = space.size(None)
        if samples > MAX_POINTS:
            raise InputError(f"{space.source}: a grid of {samples:,} points: above {MAX_POINTS:,}, "
                             "use fewer steps or method = \"lhs\"")
    else:
        samples = _whole(DEFAULT_SAMPLES // 10 if samples is None else samples, "--samples", 1, MAX_POINTS)
    return Plan("design", base, samples, seed, chunk, space=space)


@dataclass
class ChunkResult:
    """One chunk's rows of sweep.csv (bytes) and its arrays, with their column names."""

    index: int
    text: bytes
    input_names: tuple[str, ...]
    derived_names: tuple[str, ...]
    output_names: tuple[str, ...]
    error_names: tuple[str, ...]
    warning_names: tuple[str, ...]
    X: np.ndarray
    D: np.ndarray
    Y: np.ndarray
    passed: np.ndarray
    E: np.ndarray
    W: np.ndarray


def _stack(columns: dict, m: int, dtype=float) -> np.ndarray:
    return np.column_stack(list(columns.values())).astype(dtype) if columns else np.zeros((m, 0), dtype)


def _rows_text(rows: np.ndarray, V: np.ndarray, passed: np.ndarray, E: np.ndarray,
               error_names: tuple[str, ...]) -> bytes:
    """sweep.csv rows: ``sample, values…, pass (0/1), failed`` (``;``-joined rule ids).

    Values as :func:`catr_fab.sweep.rows.sci12` writes them (12 significant digits).
    """
    body, lengths = format_values(V)
    ends = np.cumsum(lengths).tolist()
    uniq, inv = np.unique(E, axis=0, return_inverse=True)
    labels = [";".join(name for name, bad in zip(error_names, u) if bad).encode("utf-8") for u in uniq.tolist()]
    out = [b"%d,%s%d,%s\n" % (r, body[end - n:end], p, labels[i])
           for r, n, end, p, i in zip(rows.tolist(), lengths.tolist(), ends, passed.tolist(), inv.reshape(-1).tolist())]
    return b"".join(out)


def evaluate_chunk(plan: Plan, k: int, unit: np.ndarray | None = None) -> ChunkResult:
    """Evaluate chunk ``k`` of a plan (one Dask task; ``unit``: its Latin-hypercube rows)."""
    rows = plan.rows(k)
    m = len(rows)
    factors = None
    if plan.kind == "tolerance":
        dev = draw(plan.tolerance, plan.base, plan.seed, k, m)
        params, inputs, derived = as_cut(plan.tolerance, plan.base, dev)
        if plan.fe is not None:
            factors = sample_factors(plan.fe, plan.base, dev)
    else:
        params, inputs, derived = points(plan.space, plan.base, rows, unit)
    ev = evaluate(plan.base, params, waive_table1=plan.waive_table1, strain_factor=factors)
    X = _stack(inputs, m)
    D = _stack(derived, m)
    Y = _stack(ev.columns, m)
    E = _stack(ev.errors, m, bool)
    W = _stack(ev.warnings, m, bool)
    names = tuple(ev.errors)
    text = _rows_text(rows, np.hstack([X, D, Y]), ev.passed, E, names)
    return ChunkResult(k, text, tuple(inputs), tuple(derived), tuple(ev.columns), names, tuple(ev.warnings),
                       X, D, Y, ev.passed, E, W)


@dataclass
class SweepResult:
    """A finished sweep: its plan, where it ran, the arrays and the bytes of sweep.csv."""

    plan: Plan
    scheduler: str
    input_names: list[str]
    derived_names: list[str]
    output_names: list[str]
    error_names: list[str]
    warning_names: list[str]
    X: np.ndarray
    D: np.ndarray
    Y: np.ndarray
    passed: np.ndarray
    E: np.ndarray
    W: np.ndarray
    csv: bytes
    seconds: float


def _payloads(plan: Plan) -> list:
    if plan.kind == "design" and plan.space.method == "lhs":
        unit = lhs_unit(plan.samples, len(plan.space.axes), plan.seed)
        return [unit[plan.rows(k)] for k in range(plan.n_chunks)]
    return [None] * plan.n_chunks


def _run_local(plan: Plan, payloads: list, mode: str, progress) -> list[ChunkResult]:
    import dask
    import dask.threaded
    from dask.callbacks import Callback

    n = plan.n_chunks
    name = "catr-sweep-chunk-"
    plan_d = dask.delayed(plan, traverse=False)
    tasks = [dask.delayed(evaluate_chunk, pure=False)(plan_d, k, payloads[k], dask_key_name=f"{name}{k}")
             for k in range(n)]
    done = [0]

    class _Progress(Callback):
        def _posttask(self, key, result, dsk, state, worker_id):
            if isinstance(key, str) and key.startswith(name) and progress is not None:
                done[0] += 1
                progress(done[0], n)

    # The scheduler is passed as its function, not its name: given a name, dask imports
    # ``distributed`` (0.4 s of a build's CPU) only to ask whether a client is current, and then
    # runs the same function.
    if mode != "threads":
        import dask.multiprocessing

        with _Progress():
            return list(dask.compute(*tasks, scheduler=dask.multiprocessing.get, num_workers=os.cpu_count() or 1))
    # A thread pool of our own for each run: dask keeps its threaded scheduler's pool per thread
    # for the life of the process, and a process forked after one run (the build's stages) would
    # inherit that pool without its threads and wait on it for ever.
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(os.cpu_count() or 1) as pool, _Progress():
        return list(dask.compute(*tasks, scheduler=dask.threaded.get, pool=pool))


def _run_distributed(plan: Plan, payloads: list, address: str, progress, timeout: float) -> list[ChunkResult]:
    from distributed import Client, as_completed

    try:
        client = Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"--scheduler {address}: cannot reach a dask.distributed scheduler there "
                         f"({' '.join(str(exc).split()) or type(exc).__name__}); start one with `dask scheduler`") from None
    n = plan.n_chunks
    token = hashlib.sha256(pickle.dumps((plan, os.getpid(), time.time_ns()))).hexdigest()[:16]
    keys = [f"catr-sweep-{token}-{k}" for k in range(n)]
    index = {key: k for k, key in enumerate(keys)}
    results: list[ChunkResult | None] = [None] * n
    try:
        with client.as_current():
            futures = [client.submit(evaluate_chunk, plan, k, payloads[k], key=keys[k], retries=3)
                       for k in range(n)]
            done = 0
            for fut, res in as_completed(futures, with_results=True):
                results[index[fut.key]] = res
                fut.release()
                done += 1
                if progress is not None:
                    progress(done, n)
    except ModuleNotFoundError as exc:
        raise CatrFabError(f"--scheduler {address}: the workers cannot import {exc.name!r}: install catr_fab "
                           "in the workers' Python environment") from None
    finally:
        client.close()
    missing = [k for k, r in enumerate(results) if r is None]
    if missing:  # as_completed yields every future once; this would be a bug, never silent
        raise CatrFabError(f"sweep: {len(missing)} chunk(s) missing after the cluster finished (first {missing[0]})")
    return results


def run_plan(plan: Plan, scheduler: str | None = None, progress=None, timeout: float = 10.0) -> SweepResult:
    """Run every chunk of ``plan`` and assemble them in chunk order (module docstring).

    ``progress(done, total)`` is called as chunks finish.  ``timeout`` (s): connecting to a
    cluster scheduler.
    """
    t0 = time.perf_counter()
    payloads = _payloads(plan)
    if scheduler is None or scheduler in _LOCAL:
        where = scheduler or "threads"
        results = _run_local(plan, payloads, where, progress)
        where = f"local-{where}"
    else:
        results = _run_distributed(plan, payloads, scheduler, progress, timeout)
        where = scheduler
    first = results[0]
    assert all(r.index == k for k, r in enumerate(results))
    header = ",".join(("sample",) + first.input_names + first.derived_names + first.output_names
                      + ("pass", "failed")) + "\n"
    csv = header.encode("utf-8") + b"".join(r.text for r in results)
    def cat(attr: str) -> np.ndarray:
        return np.concatenate([getattr(r, attr) for r in results])

    return SweepResult(plan, where, list(first.input_names), list(first.derived_names), list(first.output_names),
                       list(first.error_names), list(first.warning_names), cat("X"), cat("D"), cat("Y"),
                       cat("passed"), cat("E"), cat("W"), csv, time.perf_counter() - t0)


def headline_outputs(base: Base) -> list[str]:
    """The outputs the sensitivity ranking is taken over: every segment's push and pull lock angle."""
    return [f"{s.name}.theta_{d}" for s in base.segments for d in ("push", "pull")]


#: What the sweep's strain check (the ``spine-strain`` warning) compares with the material's limit
#: (docs/sweep.md §3): the uniform-curvature fibre strain at each reachable lock, not the FE peak.
YIELD_LIMIT = {"strain": "uniform-curvature bound at each lock (docs/model.md §3.5), not the FE peak strain",
               "bound_by": "lock",
               "note": "the FE peak at the spine roots is 2.7-4.7x this bound on the paper design; the elastic "
                       "stroke (catr-fab analyse, kinematics.json) is where the FE peak reaches the limit; "
                       "`sweep tolerance --fe` adds the FE peak"}

#: The same with ``--fe``: the ``fe-strain`` warning compares the FE peak, first order in the tolerances.
FE_YIELD_LIMIT = {"strain": "FE peak strain at each reachable lock: the nominal FE strain concentration and its "
                            "first-order change with the tolerances (docs/sweep.md §7) times the uniform bound",
                  "bound_by": "lock",
                  "note": "warnings fe-strain (FE peak) and spine-strain (uniform bound) are counted beside the "
                          "yield; neither fails a sample"}


def _fe_summary(result: SweepResult) -> dict:
    """sweep.json ``fe``: the factors, and the largest error estimate relative to its factor."""
    fe = result.plan.fe
    names = result.output_names
    worst = {}
    for key in result.plan.base.tube_keys:
        k = result.Y[:, names.index(f"{key}.fe_factor")]
        err = result.Y[:, names.index(f"{key}.fe_factor_error")]
        worst[key] = float(np.max(err / k))
    return {"level": fe.level,
            "method": "k = FE peak strain per curvature / uniform fibre distance, solved at the nominal cut and at "
                      "+-h (the tolerance half-width) in each varied parameter; k(sample) = k0 + sum(slope * "
                      "deviate); error estimate = 3 sigma (the plane's residual standard deviation) + 1/2 sum(|curvature| * "
                      "deviate^2) (docs/sweep.md §7)",
            "tubes": fe.as_dict(), "max_relative_error_estimate": worst}


def summarise(result: SweepResult) -> dict:
    """sweep.json: docs/model.md §8 keys ``kind, samples, seed, scheduler, metrics, yield`` and more."""
    plan = result.plan
    names = result.output_names + ["pass"]
    Y = np.column_stack([result.Y, result.passed.astype(float)])
    coef, r2 = stats.src(result.X, Y)
    headline = headline_outputs(plan.base)
    hist_names = headline + [f"{s.name}.closure_mismatch" for s in plan.base.segments]
    if plan.kind == "tolerance":
        parameters = plan.tolerance.as_dict(plan.base)
        method = "monte-carlo"
    else:
        parameters = [{"name": a.key, "values": list(a.values)} if a.values is not None else
                      {"name": a.key, "min": a.lo, "max": a.hi, **({"steps": a.steps} if a.steps else {})}
                      for a in plan.space.axes]
        method = plan.space.method
    return {
        "kind": plan.kind,
        "design": plan.base.name,
        "method": method,
        "samples": plan.samples,
        "seed": plan.seed,
        "chunk": plan.chunk,
        "scheduler": result.scheduler,
        "metrics": stats.describe(Y, names),
        "yield": float(result.passed.mean()),
        "yield_limit": FE_YIELD_LIMIT if plan.fe is not None else YIELD_LIMIT,
        "checks": {
            "errors": {n: float(result.E[:, j].mean()) for j, n in enumerate(result.error_names)},
            "warnings": {n: float(result.W[:, j].mean()) for j, n in enumerate(result.warning_names)},
        },
        "sensitivity": {
            "method": "standardised regression coefficients (SRC) of each output on the varied inputs; "
                      "SRC² is the share of variance explained to first order, r2 that of the linear fit",
            "inputs": result.input_names,
            "outputs": {n: {"r2": float(r2[j]), "src": {x: float(coef[i, j]) for i, x in enumerate(result.input_names)}}
                        for j, n in enumerate(names)},
        },
        "ranking": stats.ranking(coef, result.input_names, names, headline),
        "yield_ranking": stats.ranking(coef, result.input_names, names, ["pass"]),
        "histograms": {n: stats.histogram(Y[:, names.index(n)]) for n in hist_names if n in names},
        "parameters": parameters,
        "files": {"csv": "sweep.csv", "json": "sweep.json", "svg": "sweep.svg"},
        **({"fe": _fe_summary(result)} if plan.fe is not None else {}),
    }
