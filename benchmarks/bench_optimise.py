"""Slit optimiser benchmark (issue 5): front tracing time, and NSGA-II as an independent cross-check.

Run from the repository root: ``python benchmarks/bench_optimise.py``.  Prints a markdown table.
Times are wall-clock in a warm process (imports excluded), best of three; the end-to-end row
includes the cvxpy relaxation bound and its import.
"""

from __future__ import annotations

import math
import time

import numpy as np

from catr_fab.design.model import TABLE1_BOUNDS
from catr_fab.io.design_toml import load_design
from catr_fab.optimise import PairModel, formulation_for, trace_front
from catr_fab.optimise.run import with_material
from catr_fab.physics.sections import lateral_moment, neutral_offset, spine_fibre_distance
from catr_fab.validation.optimise import optimise_checked

TWO_PI = 2 * math.pi


def best_of(fn, n=3):
    """Best wall time and best process CPU time of ``n`` runs (CPU time shows the cost without
    the other jobs that share the cores)."""
    best, cpu, out = math.inf, math.inf, None
    for _ in range(n):
        t, c = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t)
        cpu = min(cpu, time.process_time() - c)
    return (best, cpu), out


def nsga2_crosscheck(seg, form, front, pop=100, gens=150, seed=1):
    """NSGA-II (pymoo) on the original variables; how far any of its designs beats the front."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    B = TABLE1_BOUNDS
    L = seg.length
    tubes = [(seg.outer.R_o, seg.outer.R_i), (seg.inner.R_o, seg.inner.R_i)]
    m = form.feature

    class Pair(Problem):
        def __init__(self):
            lo = [0.05, 0.05, B["N"][0], B["N"][0], -0.49, -0.49, B["d_s"][0], B["theta_s"][0], B["theta_s"][0],
                  B["d_h"][0], B["d_h"][0]]
            hi = [6.2, 6.2, 120.49, 120.49, 2.49, 2.49, B["d_s"][1], B["theta_s"][1], B["theta_s"][1],
                  B["d_h"][1], B["d_h"][1]]
            super().__init__(n_var=11, n_obj=2, n_ieq_constr=1, xl=lo, xu=hi)

        def _evaluate(self, X, out, *args, **kwargs):
            b = (X[:, 0], X[:, 1])
            N = (np.round(X[:, 2]), np.round(X[:, 3]))
            n = (2 * np.round(X[:, 4]) + 1, 2 * np.round(X[:, 5]) + 1)
            th = (X[:, 7], X[:, 8])
            dh = (X[:, 9], X[:, 10])
            K = N[0] * X[:, 6] / np.cos(th[0])
            ds = (X[:, 6], K / N[1])                       # closure
            viol = np.zeros(len(X))
            d, I, c = [], [], []
            for t, (R_o, R_i) in enumerate(tubes):
                a = dh[t] / np.tan(th[t])
                ls = (TWO_PI - b[t]) * R_o / (2 * n[t]) + a
                dg = L / N[t] - ds[t]
                neck = ls - 2 * a
                for g in (B["d_s"][0] - ds[t], ds[t] - B["d_s"][1], B["d_g"][0] - dg, dg - B["d_g"][1],
                          B["l_s"][0] - ls, ls - B["l_s"][1], m - neck, m - (neck - ds[t]),
                          ds[t] - neck, m - (dg - dh[t]), m - b[t] * R_i, form.kerf - ds[t]):
                    viol += np.maximum(g, 0)
                d.append(neutral_offset(R_o, R_i, b[t]))
                I.append(lateral_moment(R_o, R_i, b[t]))
                c.append(spine_fibre_distance(R_o, R_i, b[t]))
            theta = K / (d[0] + d[1])
            viol += np.maximum(K - form.stroke_push, 0)   # K is the push that reaches θ_U
            for t in range(2):
                viol += np.maximum(theta * c[t] / L - form.strain_limit[t], 0)
            out["F"] = np.column_stack([L / theta, 1 / (I[0] + I[1])])
            out["G"] = viol[:, None] - 1e-12

    t = time.perf_counter()
    res = minimize(Pair(), NSGA2(pop_size=pop), ("n_gen", gens), seed=seed, verbose=False)
    dt = time.perf_counter() - t
    # The front's f1 at each NSGA-II design's f2, interpolated in log space between adjacent front
    # points; excess < 0 would mean NSGA-II beat the front.
    order = np.argsort([p.f2 for p in front.points])
    F1 = np.log([front.points[k].f1 for k in order])
    F2 = np.log([front.points[k].f2 for k in order])
    closest = math.inf
    if res.F is not None:
        for a, b2 in np.atleast_2d(res.F):
            ref = math.exp(np.interp(math.log(b2), F2, F1))
            closest = min(closest, a / ref - 1.0)
    return dt, (0 if res.F is None else len(np.atleast_2d(res.F))), closest


def main():
    paper = load_design(None)
    rows = []
    for material in ("NiTi", "SS304-spring", "SS304"):
        robot = with_material(paper, material)
        for seg in robot.segments:
            form = formulation_for(seg, "physical", robot.rules.min_feature, 0.01)
            dt, front = best_of(lambda: trace_front(PairModel(seg, form)))
            ns_t, ns_n, worst = nsga2_crosscheck(seg, form, front)
            rows.append((f"{seg.name} / {material} / physical", len(front.points), front.solves, dt,
                         f"{ns_n} designs in {ns_t:.1f} s; closest is {worst:+.3%} in f1 from the front"))
    for seg in paper.segments:
        form = formulation_for(seg, "paper", paper.rules.min_feature, 0.01)
        dt, front = best_of(lambda: trace_front(PairModel(seg, form)))
        rows.append((f"{seg.name} / any / paper", len(front.points), front.solves, dt, "degenerate (one point)"))
    t = time.perf_counter()
    optimise_checked(with_material(paper, "NiTi"), "physical")
    e2e = time.perf_counter() - t
    print(f"load average: {open('/proc/loadavg').read().split()[0]}")
    print("| pair / material / formulation | front points | ε-solves | trace wall (s) | trace CPU (s) | NSGA-II cross-check |")
    print("|---|---|---|---|---|---|")
    for name, pts, solves, (dt, cpu), ns in rows:
        print(f"| {name} | {pts} | {solves} | {dt:.2f} | {cpu:.2f} | {ns} |")
    print(f"\nend to end, both segments, NiTi, incl. cvxpy import and relaxation bounds: {e2e:.2f} s")


if __name__ == "__main__":
    main()
