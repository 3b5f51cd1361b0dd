"""Benchmark: 100,000 analytic tolerance samples of the paper design (docs/sweep.md).

Run as a script: ``.venv/bin/python benchmarks/bench_sweep.py [--samples N]``.  It times

* the whole command, ``catr-fab sweep tolerance --samples N -o DIR`` in a fresh interpreter
  (imports, sampling, the model, sweep.csv/json/svg written), on the local threaded scheduler
  and on the local process scheduler (both cores);
* the vectorised model alone (draw + as-cut map + :func:`catr_fab.sweep.evaluate.evaluate`), one
  thread, and the formatting of the rows, to give the cost per sample of each.

The bar (issue 13): N = 100,000 in ≤ 10 s on this 2-core machine.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BAR_SECONDS = 10.0


def _command(samples: int, scheduler: str, out: Path) -> float:
    exe = Path(sys.executable).with_name("catr-fab")
    t = time.perf_counter()
    subprocess.run([str(exe), "sweep", "tolerance", "--samples", str(samples), "--scheduler", scheduler,
                    "-o", str(out), "-q"], check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def _parts(samples: int) -> dict[str, float]:
    from catr_fab.io.design_toml import load_design
    from catr_fab.io.sweep_toml import load_tolerances
    from catr_fab.sweep.evaluate import evaluate
    from catr_fab.sweep.run import evaluate_chunk, make_plan
    from catr_fab.sweep.tolerance import as_cut, draw

    plan = make_plan("tolerance", load_design(None), samples=samples, tolerance=load_tolerances(None))
    t = time.perf_counter()
    for k in range(plan.n_chunks):
        m = len(plan.rows(k))
        params, _, _ = as_cut(plan.tolerance, plan.base, draw(plan.tolerance, plan.base, plan.seed, k, m))
        evaluate(plan.base, params, waive_table1=True)
    model = time.perf_counter() - t
    t = time.perf_counter()
    for k in range(plan.n_chunks):
        evaluate_chunk(plan, k)
    chunk = time.perf_counter() - t
    return {"model": model, "chunk": chunk}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=100_000)
    args = ap.parse_args()
    n = args.samples
    print(f"load before: {Path('/proc/loadavg').read_text().strip()}  cores: {os.cpu_count()}")
    parts = _parts(n)
    print(f"model alone (draw + as-cut + evaluate), 1 thread: {parts['model']:.2f} s = "
          f"{parts['model'] / n * 1e6:.1f} µs/sample")
    print(f"chunk task (model + sweep.csv rows), 1 thread:    {parts['chunk']:.2f} s = "
          f"{parts['chunk'] / n * 1e6:.1f} µs/sample")
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        for scheduler in ("threads", "processes"):
            out = Path(tmp) / scheduler
            wall = _command(n, scheduler, out)
            size = (out / "sweep.csv").stat().st_size / 1e6
            ok &= wall <= BAR_SECONDS
            print(f"catr-fab sweep tolerance --samples {n} --scheduler {scheduler}: {wall:.2f} s wall "
                  f"({wall / n * 1e6:.1f} µs/sample), sweep.csv {size:.0f} MB  "
                  f"[{'ok' if wall <= BAR_SECONDS else 'SLOW'}: bar {BAR_SECONDS:g} s]")
        same = (Path(tmp) / "threads" / "sweep.csv").read_bytes() == (Path(tmp) / "processes" / "sweep.csv").read_bytes()
        print(f"threads and processes wrote the same sweep.csv bytes: {same}")
    print(f"load after: {Path('/proc/loadavg').read_text().strip()}")
    return 0 if ok and same else 1


if __name__ == "__main__":
    sys.exit(main())
