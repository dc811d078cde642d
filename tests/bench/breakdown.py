#!/usr/bin/env python3
"""Where snell's trace time goes on the SPD scenes: BVH traversal, primitive tests, shading.

The five SPD scenes of ../shared, and rings and gears from `snell generate`.

Usage: python3 tests/bench/breakdown.py [--spd DIR] [--out docs/breakdown.md]

Renders each SPD scene in --spd mode under `perf record` (installing the Debian
package `linux-perf` when perf is missing) and sorts the samples of the render's
worker threads by function:
- BVH traversal: the two walks in `snell::accel` (`closest_hit` and `shadow`, with
  the kernel of `accel/wide.rs` inlined in them, the 4-wide triangle-leaf test
  included; with the AVX node test, the same walks inside pulp's
  `V3::vectorize::imp_fastcall`) and any of `accel::wide` left out of line;
- primitive tests: `Primitive::intersect` and `Primitive::crossings` (the dispatch),
  `Sphere::crossings`, `Cone::crossings`, `Triangle::intersect` and its f64 fallback
  (kept out of line for this, at no measurable cost);
- shading and the rest: everything else the workers run (the recursion, spectra,
  Phong, the sampler, camera rays, film rows).
The main thread (reading the scene, building the BVH, writing the EXR) and the EXR
compression threads are left out. Only the Python standard library is used.
"""

import argparse
import datetime
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from povray import machine  # the same machine line as docs/povray.md

ROOT = Path(__file__).resolve().parents[2]
SCENES = ["balls", "mount", "teapot", "tetra", "tree"]
# SPD databases ../shared does not carry, written by `snell generate` at their
# published size.
GENERATED = ["rings", "gears"]
# With the AVX node test the walks run inside pulp's `V3::vectorize`, whose inner
# function (`imp_fastcall`) is what perf names; snell uses pulp for nothing else.
TRAVERSAL = (
    "snell::accel::closest_hit",
    "snell::accel::shadow",
    "snell::accel::wide::",
    "snell::accel::Accel::",
    "pulp::x86::v3::V3::vectorize",
)
TESTS = (
    "Sphere::crossings",
    "Sphere::intersect",
    "Cone::crossings",
    "Triangle::intersect",
    "Triangle::plane_distance_f64",
    "Primitive::intersect",
    "Primitive::crossings",
)


def ensure_perf():
    if shutil.which("perf"):
        return
    sudo = [] if os.geteuid() == 0 else ["sudo"]
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(sudo + ["apt-get", "install", "-y", "-qq", "linux-perf"], check=True, env=env)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spd", type=Path, default=ROOT.parent / "shared" / "scenes" / "spd")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "breakdown.md")
    args = ap.parse_args()
    ensure_perf()
    subprocess.run(["cargo", "build", "--release", "--locked", "--quiet"], cwd=ROOT, check=True)
    snell = str(ROOT / "target" / "release" / "snell")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for scene in GENERATED:
            subprocess.run([snell, "generate", scene, "-o", str(work / f"{scene}.nff")], check=True)
        for scene in SCENES + GENERATED:
            nff = (work if scene in GENERATED else args.spd) / f"{scene}.nff"
            data = work / "perf.data"
            stats = work / "stats.json"
            subprocess.run(
                ["perf", "record", "-q", "-F", "10000", "-o", str(data), "--", snell, "render",
                 str(nff), "--spd", "--quiet", "-o", str(work / "o.exr"),
                 "--stats-json", str(stats)],
                check=True, stderr=subprocess.DEVNULL,
            )
            report = subprocess.run(
                ["perf", "report", "-i", str(data), "--no-children", "--sort", "pid,sym", "--stdio"],
                capture_output=True, text=True, check=True,
            ).stdout
            lines = []
            for line in report.splitlines():
                m = re.match(r"\s*([0-9.]+)%\s+(\d+):(\S.*?)\s+\[[.k]\]\s+(.*)$", line)
                if m:
                    lines.append((float(m.group(1)), int(m.group(2)), m.group(3).strip(), m.group(4).strip()))
            snell_tids = sorted({tid for _, tid, comm, _ in lines if comm == "snell"})
            workers = set(snell_tids[1:])  # the first is the main thread
            total = sum(p for p, tid, _, _ in lines if tid in workers)
            trav = sum(p for p, tid, _, s in lines if tid in workers and s.startswith(TRAVERSAL))
            test = sum(p for p, tid, _, s in lines if tid in workers and any(t in s for t in TESTS))
            st = json.loads(stats.read_text())
            rays = st["camera"] + st["reflection"] + st["refraction"] + st["shadow"]
            row = {
                "scene": scene,
                "trace": st["trace_seconds"],
                "rays": rays,
                "mrays": rays / st["trace_seconds"] / 1e6,
                "traversal": trav / total,
                "tests": test / total,
                "shading": (total - trav - test) / total,
                "tests_per_ray": st["prim_tests"] / rays,
                "nodes_per_ray": st["node_visits"] / rays,
            }
            rows.append(row)
            print(f"{scene}: traversal {row['traversal']:.0%} tests {row['tests']:.0%} "
                  f"shading {row['shading']:.0%}", file=sys.stderr)
    out = [
        "# Where the trace time goes on the SPD scenes",
        "",
        f"Written by `python3 tests/bench/breakdown.py`, {datetime.date.today().isoformat()}, "
        f"{machine()}: one `--spd` render per scene under `perf record -F 10000`, "
        "the samples of the render's worker threads sorted by function (the script's "
        "docstring lists which). One run per scene, so single figures are good to a few per cent.",
        "",
        "| scene | trace s | rays | Mrays/s | BVH traversal | primitive tests | shading and the rest "
        "| tests/ray | node visits/ray |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        out.append(
            f"| {r['scene']} | {r['trace']:.3f} | {r['rays']} | {r['mrays']:.2f} | {r['traversal']:.0%} "
            f"| {r['tests']:.0%} | {r['shading']:.0%} | {r['tests_per_ray']:.2f} | {r['nodes_per_ray']:.2f} |"
        )
    out.append("")
    args.out.write_text("\n".join(out))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
