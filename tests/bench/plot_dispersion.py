#!/usr/bin/env python3
"""Plot time against error from `cargo bench --bench dispersion` CSV, and write the
markdown table. Usage: python3 tests/bench/plot_dispersion.py CSV PNG  (needs matplotlib)."""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = list(csv.DictReader(open(sys.argv[1])))
scenes = sorted({r["scene"] for r in rows}, key=[r["scene"] for r in rows].index)
fig, axes = plt.subplots(1, len(scenes), figsize=(4.2 * len(scenes), 3.6))
if len(scenes) == 1:
    axes = [axes]
marks = {"adaptive": "o-", "split": "s-", "hero": "^-"}
for ax, scene in zip(axes, scenes):
    for strategy, mark in marks.items():
        pts = [(float(r["time_vs_constant_ior"]), float(r["mean_de2000"]), r["spp"])
               for r in rows if r["scene"] == scene and r["strategy"] == strategy]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], mark, label=strategy)
        for x, y, spp in pts:
            ax.annotate(f"{spp} spp", (x, y), fontsize=7, textcoords="offset points", xytext=(4, 3))
    ax.axhline(1.0, color="grey", lw=0.8, ls="--")
    ax.axvline(3.0, color="grey", lw=0.8, ls=":")
    ax.set_yscale("log")
    ax.set_title(scene)
    ax.set_xlabel("time / time with constant IOR")
    ax.set_ylabel("mean CIEDE2000 vs 1 nm reference")
    ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)

print("| scene | strategy | spp | seconds | × constant | refraction rays | splits | mean ΔE | p95 ΔE |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
for r in rows:
    if True:
        print(f"| {r['scene']} | {r['strategy']} | {r['spp']} | {float(r['seconds']):.3f} | "
              f"{float(r['time_vs_constant_ior']):.1f} | {r['refraction_rays']} | {r['splits']} | "
              f"{float(r['mean_de2000']):.2f} | {float(r['p95_de2000']):.2f} |")
