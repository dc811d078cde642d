#!/usr/bin/env python3
"""How input, setup (BVH build) and trace time grow with scene size.

Usage: python3 tests/bench/scaling.py [--runs N] [--out docs/scaling.md]

Generates sphereflakes and Sierpinski tetrahedra of growing depth with snell's own
generators (`snell generate`, src/generate.rs), from about 10^3 to 10^6 primitives,
renders each in --spd mode (513x513 corner rays, depth 5, both cores) and writes the
median of N runs (default 3) of each time, from `--stats-json`, to docs/scaling.md.
Only the Python standard library is used.
"""

import argparse
import datetime
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CASES = [("sphereflake", d) for d in (2, 3, 4, 5, 6)] + [("tetra", d) for d in (4, 5, 6, 7, 8, 9)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "scaling.md")
    args = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "--locked", "--quiet"], cwd=ROOT, check=True)
    snell = str(ROOT / "target" / "release" / "snell")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for kind, depth in CASES:
            nff = work / f"{kind}{depth}.nff"
            subprocess.run([snell, "generate", kind, "--depth", str(depth), "-o", str(nff)], check=True)
            runs = []
            for _ in range(args.runs):
                stats = work / "stats.json"
                subprocess.run(
                    [snell, "render", str(nff), "--spd", "--quiet", "-o", str(work / "out.exr"),
                     "--stats-json", str(stats)],
                    check=True,
                )
                runs.append(json.loads(stats.read_text()))
            med = lambda k: statistics.median(r[k] for r in runs)
            s = runs[0]
            rays = s["camera"] + s["reflection"] + s["refraction"] + s["shadow"]
            row = (kind, depth, s["primitives"], nff.stat().st_size / 2**20, med("input_seconds"),
                   med("setup_seconds"), med("trace_seconds"), rays, s["prim_tests"] / rays,
                   s["node_visits"] / rays)
            rows.append(row)
            print(f"{kind} {depth}: {row[2]} prims, input {row[4]:.3f} setup {row[5]:.3f} trace {row[6]:.3f}",
                  file=sys.stderr)
            nff.unlink()
    lines = [
        "# Scaling: setup and trace time against scene size",
        "",
        f"Written by `python3 tests/bench/scaling.py` (median of {args.runs} runs), "
        f"{datetime.date.today().isoformat()}, on {os.cpu_count()} cores. Scenes from "
        "`snell generate` (src/generate.rs); every render is `--spd` (513×513 corner rays, "
        "depth 5, no cutoff).",
        "",
        "Input is reading and parsing the NFF text and lowering it into primitives; setup is "
        "building the BVH (obvhs CWBVH; above 100,000 primitives its fast build).",
        "",
        "| scene | depth | primitives | file MiB | input s | setup s | trace s | rays | tests/ray | nodes/ray |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.1f} | {r[4]:.3f} | {r[5]:.3f} | {r[6]:.3f} | {r[7]} "
            f"| {r[8]:.2f} | {r[9]:.2f} |"
        )
    lines.append("")
    args.out.write_text("\n".join(lines))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
