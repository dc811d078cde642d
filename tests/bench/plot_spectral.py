"""Plot docs/spectral-sampling.png from the CSV that `cargo bench --bench spectral` prints.

Usage: python3 tests/bench/plot_spectral.py docs/spectral-sampling.csv docs/images/spectral-sampling.png
Needs matplotlib (not part of the test setup).
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker

rows = list(csv.DictReader(open(sys.argv[1])))
scenes = list(dict.fromkeys(r["scene"] for r in rows))
fig, axes = plt.subplots(1, len(scenes), figsize=(5 * len(scenes), 4.2), sharey=True)
for ax, scene in zip(axes, scenes):
    series = defaultdict(list)
    for r in rows:
        if r["scene"] == scene:
            series[(r["mode"], int(r["wavelengths"]))].append((float(r["seconds"]), float(r["mean_de2000"])))
    for (mode, n), pts in sorted(series.items()):
        pts.sort()
        style = {"Scene": "-o", "Stratified": "-.^"}.get(mode, "--s")
        ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=f"{mode.lower()} {n}", markersize=4)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_title(scene)
    ax.set_xlabel("trace time, s (160×120; spp 1, 4, 16 along each line)")
    ax.grid(True, which="both", alpha=0.3)
axes[0].set_ylabel("mean CIEDE2000 vs reference")
axes[-1].legend(fontsize=8, ncol=2)
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
