"""Workspace benchmark (issue 6): volume convergence by two methods (voxel occupancy, alpha
shape; convex hull as an upper bound), the paper's 870 cm³,
2D projections (Fig. 7(c)) and a dexterity map.

The workspace is lock-bounded (``D_p`` within the stroke and the segment locks, docs/model.md
§3.4); beside it the same convergence for the angle-limited workspace the paper's stated
maximum angles would give (Table II: 170° / 160° either way, stroke ignored).

Run: ``python benchmarks/bench_workspace.py [--max 8000000] [--json]``.  Writes
``benchmarks/workspace_projections.svg`` and ``benchmarks/dexterity_map.svg``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from catr_fab.io.design_toml import load_design
from catr_fab.kinematics.fk import RobotModel
from catr_fab.kinematics.workspace import (ALPHA, angle_limited_model, dexterity_map, hull_volume, projections,
                                           sample_tips, volumes)
from catr_fab.validation.workspace import PAPER_VOLUME_CM3, paper_angles

HERE = Path(__file__).resolve().parent


def _plots(P, dm):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    matplotlib.rcParams["svg.hashsalt"] = "catr-fab"
    pr = projections(P, bins=150)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    for ax, (name, (H, ea, eb)) in zip(axes, pr.items()):
        ax.imshow((H.T > 0).astype(float), origin="lower", extent=[ea[0], ea[-1], eb[0], eb[-1]],
                  cmap="Blues", vmin=0, vmax=1.3)
        ax.set_xlabel(f"{name[0]} (mm)")
        ax.set_ylabel(f"{name[1]} (mm)")
        ax.set_title(f"tip samples projected on {name}")
    fig.tight_layout()
    fig.savefig(HERE / "workspace_projections.svg", format="svg", metadata={"Date": None})
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5, 4))
    im = ax.pcolormesh(dm["a"], dm["b"], dm["dex"], vmin=0, vmax=1, shading="nearest", cmap="viridis")
    fig.colorbar(im, ax=ax, label="Dex = H_c / 2R_s")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title("dexterity on the slice y = 0 (blank: unreachable)")
    ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(HERE / "dexterity_map.svg", format="svg", metadata={"Date": None})
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--max", type=int, default=8_000_000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    model = RobotModel.from_design(load_design(None))
    ns = [n for n in (10_000, 30_000, 100_000, 300_000, 1_000_000, 3_000_000, 8_000_000) if n <= args.max]
    t0 = time.perf_counter()
    P, _ = sample_tips(model, ns[-1], seed=0)
    t_sample = time.perf_counter() - t0
    Pa, _ = sample_tips(angle_limited_model(model, paper_angles(model)), ns[-1], seed=0)
    rows, rows_angle = [], []
    for pts, out in ((P, rows), (Pa, rows_angle)):
        for n in ns:
            t0 = time.perf_counter()
            # the alpha shape's Delaunay costs ~40 s per million points: up to 1M samples
            v = volumes(pts[:n], alpha=ALPHA if n <= 1_000_000 else None)
            v["seconds"] = time.perf_counter() - t0
            out.append(v)
    # What would it take to reach the paper's 870 cm³?  An active proximal translation q_p.
    qp = []
    for q in (10.0, 20.0, 30.0, 40.0):
        Pq, _ = sample_tips(model, 1_000_000, seed=1, q_p_range=(0.0, q))
        qp.append({"q_p_max": q, "hull_cm3": hull_volume(Pq) / 1e3})
    t0 = time.perf_counter()
    dm = dexterity_map(model, cells=31, starts=64)
    t_dex = time.perf_counter() - t0
    _plots(P[:1_000_000], dm)
    summary = {"sampling_seconds": t_sample, "convergence": rows, "convergence_angle_limited": rows_angle,
               "angle_limited_deg": [float(np.degrees(a)) for a in paper_angles(model)], "q_p_active": qp,
               "paper_cm3": PAPER_VOLUME_CM3, "dexterity_map_seconds": t_dex,
               "dexterity_reachable_cells": int(np.isfinite(dm["dex"]).sum()),
               "dexterity_median": float(np.nanmedian(dm["dex"]))}
    if args.json:
        json.dump(summary, sys.stdout, indent=2, default=float)
        return 0
    print(f"sampled {ns[-1]} tips in {t_sample:.1f} s")
    angles = ", ".join(f"{d:.0f}°" for d in summary["angle_limited_deg"])
    for title, table in (("lock-bounded (stroke and segment locks)", rows),
                         (f"angle-limited ({angles} either way, stroke ignored)", rows_angle)):
        print(title)
        print(f"| samples | voxel (cm³) | alpha shape α = {ALPHA:g} mm (cm³) | voxel vs alpha | hull (cm³) | "
              "voxel edge (mm) | bounding cylinder (cm³) | s |")
        print("|---|---|---|---|---|---|---|---|")
        for r in table:
            alpha = f"{r['alpha_cm3']:.1f}" if r["alpha_cm3"] is not None else "—"
            diff = f"{100 * (r['voxel_cm3'] - r['alpha_cm3']) / r['alpha_cm3']:+.1f} %" if r["alpha_cm3"] else "—"
            print(f"| {r['samples']:,} | {r['voxel_cm3']:.1f} | {alpha} | {diff} | {r['hull_cm3']:.1f} | "
                  f"{r['voxel_edge_mm']:.2f} | {r['bounding_cylinder_cm3']:.1f} | {r['seconds']:.2f} |")
    print("q_p active:", ", ".join(f"[0, {r['q_p_max']:.0f}] mm → {r['hull_cm3']:.0f} cm³" for r in qp))
    print(f"extent: {rows[-1]['extent_mm']}; bounding box {rows[-1]['bounding_box_cm3']:.0f} cm³")
    print(f"dexterity map 31×31 (64 IK starts per cell) in {t_dex:.1f} s, reachable cells "
          f"{summary['dexterity_reachable_cells']}, median Dex {summary['dexterity_median']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
