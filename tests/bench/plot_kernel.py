"""Plot docs/images/kernel-vs-embree.png from the Markdown table that
`cargo bench --bench kernel` prints (kept in docs/kernel-vs-embree.md): its first
table, the run the plot shows.

Usage: python3 tests/bench/plot_kernel.py docs/kernel-vs-embree.md docs/images/kernel-vs-embree.png
Needs matplotlib (not part of the test setup).
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

rows = []
columns = None
for line in open(sys.argv[1]):
    if rows and line.startswith("## "):
        # Only the first table: later sections hold runs on other machines.
        break
    cells = [c.strip() for c in line.strip().strip("|").split("|")]
    if cells and cells[0] == "mesh":
        # The header names the columns (the table has gained some over time).
        columns = {name: i for i, name in enumerate(cells)}
        continue
    if columns is None or len(cells) < len(columns) or not cells[1].isdigit():
        continue
    ratio = lambda a, b: float(cells[columns[a]]) / float(cells[columns[b]])
    rows.append(
        {
            "mesh": cells[0],
            "tris": int(cells[1]),
            "rays": cells[2],
            "closest": ratio("snell closest Mrays/s", "Embree closest"),
            "any": ratio("snell any-hit Mrays/s", "Embree any-hit"),
        }
    )

fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
for ax, key, title in [(axes[0], "closest", "closest hit"), (axes[1], "any", "any hit (shadow rays)")]:
    for mesh, marker in [("bumpy sphere", "o"), ("tetra", "s")]:
        for rays, style in [("coherent", "-"), ("random", "--")]:
            pts = sorted((r["tris"], r[key]) for r in rows if r["mesh"] == mesh and r["rays"] == rays)
            ax.plot([p[0] for p in pts], [p[1] for p in pts], style + marker, label=f"{mesh}, {rays}")
    ax.axhline(0.7, color="grey", linestyle=":", label="goal 0.7×")
    ax.axhline(1.0, color="black", linewidth=0.5)
    ax.set_xscale("log")
    ax.set_xlabel("triangles")
    ax.set_title(f"snell / Embree 3, {title}, 1 thread")
    ax.set_ylim(0, 1.1)
    ax.grid(alpha=0.3)
axes[0].set_ylabel("throughput ratio (rays/s)")
axes[1].legend(fontsize=8, loc="lower left")
fig.tight_layout()
fig.savefig(sys.argv[2], dpi=110)
