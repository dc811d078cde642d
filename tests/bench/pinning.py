#!/usr/bin/env python3
"""Two threads pinned to CPUs against two left to the scheduler, on the SPD scenes.

Usage: python3 tests/bench/pinning.py [--runs N] [--spd DIR] [--only SCENE ...]

Renders each SPD scene (the five of ../shared and the six that `snell generate`
writes, as tests/bench/povray.py does) in --spd mode, N paired rounds (default 9),
each round three renders in turn: two threads pinned (the default on a machine of two
CPUs, src/workers.rs), two threads with --no-pin, and one thread. Prints, per scene,
the median trace time (`trace_seconds` from --stats-json) of each, its interquartile
range, and the medians of the per-round speed-ups of two threads over one. Only the
Python standard library is used.
"""

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCENES = ["balls", "mount", "teapot", "tetra", "tree"]
GENERATED = ["rings", "gears", "lattice", "shells", "jacks", "sombrero"]
KINDS = [("pinned", ["--threads", "2"]), ("unpinned", ["--threads", "2", "--no-pin"]), ("one", ["--threads", "1"])]


def trace(snell, nff, work, flags):
    stats = work / "stats.json"
    subprocess.run(
        [snell, "render", str(nff), "--spd", "--quiet", "-o", str(work / "out.exr"), "--stats-json", str(stats)]
        + flags,
        check=True,
    )
    return json.loads(stats.read_text())["trace_seconds"]


def quartiles(v):
    q = statistics.quantiles(v, n=4)
    return q[0], q[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=9)
    ap.add_argument("--spd", type=Path, default=ROOT.parent / "shared" / "scenes" / "spd")
    ap.add_argument("--only", nargs="+", choices=SCENES + GENERATED)
    args = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "--locked", "--quiet"], cwd=ROOT, check=True)
    snell = str(ROOT / "target" / "release" / "snell")
    scenes = args.only or SCENES + GENERATED
    print("| scene | 2 pinned ms (IQR) | 2 unpinned ms (IQR) | 1 thread ms | pinned / 1 | unpinned / 1 |")
    print("|---|---:|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for scene in scenes:
            if scene in GENERATED:
                nff = work / f"{scene}.nff"
                subprocess.run([snell, "generate", scene, "-o", str(nff)], check=True)
            else:
                nff = args.spd / f"{scene}.nff"
                if not nff.exists():
                    print(f"skipped {scene}: {nff} is not here", file=sys.stderr)
                    continue
            t = {k: [] for k, _ in KINDS}
            for _ in range(args.runs):
                for kind, flags in KINDS:
                    t[kind].append(trace(snell, nff, work, flags))
            med = {k: statistics.median(v) * 1e3 for k, v in t.items()}
            iqr = {k: tuple(x * 1e3 for x in quartiles(v)) for k, v in t.items()}
            up = {k: statistics.median(o / s for o, s in zip(t["one"], t[k])) for k in ("pinned", "unpinned")}
            print(
                f"| {scene} | {med['pinned']:.1f} ({iqr['pinned'][0]:.1f}–{iqr['pinned'][1]:.1f}) "
                f"| {med['unpinned']:.1f} ({iqr['unpinned'][0]:.1f}–{iqr['unpinned'][1]:.1f}) "
                f"| {med['one']:.1f} | {up['pinned']:.2f} | {up['unpinned']:.2f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
