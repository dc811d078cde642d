#!/usr/bin/env python3
"""snell against POV-Ray 3.7 on the SPD scenes, side by side.

Usage: python3 tests/bench/povray.py [--runs N] [--spd DIR] [--out docs/povray.md]

What it does, from a clean checkout:
- installs povray (Debian package) when it is missing;
- builds snell in release mode;
- takes the five SPD scenes of ../shared, and writes the six other SPD databases
  at their published sizes with `snell generate` (rings: 4,200 cylinders and 4,200
  spheres; gears: 64 gears of concave 144-gons and rectangles, some of glass;
  lattice: 2,197 spheres and 6,084 cylinders; shells: 5,761 overlapping spheres;
  jacks: one jack of 3 cylinders and 6 spheres, at 256x256; sombrero: 1,922
  triangles);
- converts each NFF scene with snell's own converter (`snell pov`, src/pov.rs);
- renders each scene N times (default 3) with both renderers, alternating, at the
  same settings: the scene's resolution (512x512 but for jacks), no antialiasing,
  max depth 5, no adaptive cutoff, both cores. snell runs in --spd mode (one ray per pixel corner, 513x513 eye rays);
  POV-Ray traces one ray per pixel centre (512x512), so snell traces 0.4% more eye
  rays;
- reports the median of each time: parse (snell: reading the file plus building the
  BVH; POV-Ray: its parse plus bounding time), trace, and total wall-clock time of
  the process, and the ratios POV-Ray / snell;
- runs snell on one thread in each round too, for the speed-up of the second core;
- compares the ray counts: snell's --stats against POV-Ray's own statistics
  (`+GS`: rays, shadow ray tests, reflected and refracted rays);
- writes the tables, with the date and the machine, to docs/povray.md.

Only the Python standard library is used.
"""

import argparse
import datetime
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCENES = ["balls", "mount", "teapot", "tetra", "tree"]
# SPD databases ../shared does not carry, written by `snell generate` at their
# published size.
GENERATED = ["rings", "gears", "lattice", "shells", "jacks", "sombrero"]


def ensure_povray():
    if shutil.which("povray"):
        return
    print("povray is missing; installing the Debian package", file=sys.stderr)
    sudo = [] if os.geteuid() == 0 else ["sudo"]
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(sudo + ["apt-get", "update", "-qq"], check=True, env=env)
    subprocess.run(sudo + ["apt-get", "install", "-y", "-qq", "povray"], check=True, env=env)
    if not shutil.which("povray"):
        sys.exit("error: povray is still not on PATH after installing it")


def seconds(pattern, text):
    """The '(1.234 seconds)' figure on the line that starts with `pattern`."""
    m = re.search(pattern + r".*?\(([0-9.]+) seconds\)", text)
    return float(m.group(1)) if m else 0.0


def count(pattern, text):
    """The first integer after `pattern` in POV-Ray's statistics, or None."""
    m = re.search(pattern + r"\s*([0-9]+)", text)
    return int(m.group(1)) if m else None


def run_snell(snell, nff, work, threads=2):
    stats = work / "stats.json"
    start = time.perf_counter()
    subprocess.run(
        [snell, "render", str(nff), "--spd", "--quiet", "--threads", str(threads), "-o", str(work / "snell.exr"),
         "--stats-json", str(stats)],
        check=True,
    )
    total = time.perf_counter() - start
    s = json.loads(stats.read_text())
    return {
        "parse": s["input_seconds"] + s["setup_seconds"],
        "trace": s["trace_seconds"],
        "total": total,
        "rays": s["camera"] + s["reflection"] + s["refraction"] + s["shadow"],
        "stats": s,
    }


def resolution(nff):
    """The NFF file's `resolution` line, as (width, height), or 512 x 512."""
    m = re.search(r"^resolution\s+([0-9]+)\s+([0-9]+)", Path(nff).read_text(), re.M)
    return (int(m.group(1)), int(m.group(2))) if m else (512, 512)


def run_povray(pov, work, size=(512, 512)):
    start = time.perf_counter()
    w, h = size
    p = subprocess.run(
        ["povray", f"+I{pov}", f"+O{work / 'pov.png'}", f"+W{w}", f"+H{h}", "-A", "+WT2", "-D", "+FN", "-V", "+GS", "-GR"],
        capture_output=True,
        text=True,
    )
    total = time.perf_counter() - start
    if p.returncode != 0:
        sys.exit(f"error: povray failed on {pov}:\n{p.stderr[-2000:]}")
    log = p.stderr + p.stdout
    return {
        "parse": seconds(r"Parse Time:", log) + seconds(r"Bounding Time:", log),
        "trace": seconds(r"Trace Time:", log),
        "total": total,
        "rays": count(r"\nRays:", log),
        "shadow": count(r"Shadow Ray Tests:", log),
        "shadow_blocked": count(r"Shadow Ray Tests:\s*[0-9]+\s*Succeeded:", log),
        "reflected": count(r"Reflected Rays:", log),
        "refracted": count(r"Refracted Rays:", log),
    }


def machine():
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = ""
    try:
        kb = int(Path("/proc/meminfo").read_text().split()[1])
        mem = f", {kb / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    return f"{cpu}, {os.cpu_count()} cores{mem}, {platform.system()} {platform.release()}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--spd", type=Path, default=ROOT.parent / "shared" / "scenes" / "spd")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "povray.md")
    ap.add_argument(
        "--only",
        nargs="+",
        choices=SCENES + GENERATED,
        help="race these scenes alone and print their rows, writing no file",
    )
    args = ap.parse_args()
    if args.runs < 1:
        sys.exit("error: --runs must be at least 1")
    missing = [s for s in SCENES if not (args.spd / f"{s}.nff").is_file()]
    if missing:
        sys.exit(f"error: no {', '.join(missing)} .nff in {args.spd}; pass --spd DIR")

    ensure_povray()
    pov_version = subprocess.run(["povray", "--version"], capture_output=True, text=True)
    pov_lines = (pov_version.stdout + pov_version.stderr).splitlines()
    pov_version = next((l.strip() for l in pov_lines if l.startswith("POV-Ray")), pov_lines[0].strip())
    subprocess.run(["cargo", "build", "--release", "--locked", "--quiet"], cwd=ROOT, check=True)
    snell = str(ROOT / "target" / "release" / "snell")

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for scene in GENERATED:
            subprocess.run([snell, "generate", scene, "-o", str(work / f"{scene}.nff")], check=True)
        for scene in args.only or SCENES + GENERATED:
            nff = (work if scene in GENERATED else args.spd) / f"{scene}.nff"
            pov = work / f"{scene}.pov"
            subprocess.run([snell, "pov", str(nff), "-o", str(pov)], check=True)
            sn, pv, one = [], [], []
            for _ in range(args.runs):
                sn.append(run_snell(snell, nff, work))
                pv.append(run_povray(pov, work, resolution(nff)))
                # One thread, in the same rounds, so that both see the same load.
                one.append(run_snell(snell, nff, work, threads=1)["trace"])
            med = lambda runs, k: statistics.median(r[k] for r in runs)
            row = {"scene": scene}
            for k in ("parse", "trace", "total"):
                row["snell_" + k] = med(sn, k)
                row["pov_" + k] = med(pv, k)
            # POV-Ray's trace over snell's within each round, whose two runs see the
            # same load (this machine has slow spells of minutes), and the ratio of
            # each renderer's fastest run.
            row["ratio_rounds"] = statistics.median(p["trace"] / s["trace"] for s, p in zip(sn, pv))
            row["ratio_best"] = min(p["trace"] for p in pv) / min(s["trace"] for s in sn)
            row["rays"] = sn[0]["rays"]
            row["mrays"] = row["rays"] / row["snell_trace"] / 1e6
            row["speedup"] = statistics.median(one) / row["snell_trace"]
            # The same two ways as the trace ratio: within each round, and fastest runs.
            row["speedup_rounds"] = statistics.median(o / s["trace"] for o, s in zip(one, sn))
            row["speedup_best"] = min(one) / min(s["trace"] for s in sn)
            row["snell_stats"] = sn[0]["stats"]
            row["pov_counts"] = pv[0]
            rows.append(row)
            print(
                f"{scene:7} snell parse {row['snell_parse']:.3f} trace {row['snell_trace']:.3f} "
                f"total {row['snell_total']:.3f} | povray parse {row['pov_parse']:.3f} "
                f"trace {row['pov_trace']:.3f} total {row['pov_total']:.3f} | "
                f"trace ratio {row['pov_trace'] / row['snell_trace']:.2f} "
                f"(rounds {row['ratio_rounds']:.2f}, best {row['ratio_best']:.2f})",
                file=sys.stderr,
            )

    ratio = lambda a, b: f"{a / b:.1f}×" if b > 0 else "–"
    lines = [
        "# snell against POV-Ray 3.7 on the SPD scenes",
        "",
        "The five SPD scenes of ../shared, and the six other SPD databases (rings, gears, "
        "lattice, shells, jacks, sombrero) written by `snell generate` at the size the SPD "
        "publishes (src/generate.rs).",
        "",
        "Written by `python3 tests/bench/povray.py` "
        f"(median of {args.runs} alternating runs per renderer and scene).",
        "",
        f"- Date: {datetime.date.today().isoformat()}",
        f"- Machine: {machine()}",
        f"- POV-Ray: {pov_version}",
        "- Settings for both: the scene's resolution (512×512; jacks 256×256), no antialiasing, max trace depth 5, no adaptive "
        "cutoff, 2 threads. snell: `--spd` (513×513 corner rays, classic shading, "
        "32 wavelengths; on a machine of two CPUs its two workers are pinned, one to each, "
        "src/workers.rs); POV-Ray: one ray per pixel (`-A +WT2`, `max_trace_level 5`, "
        "`adc_bailout 0`), scene from `snell pov`.",
        "- Parse is reading the scene plus building the acceleration structure (POV-Ray: "
        "parse plus bounding time). Total is the wall-clock time of the whole process, "
        "writing the image included.",
        "",
        "| scene | snell parse s | snell trace s | snell total s | POV parse s | POV trace s | POV total s "
        "| parse ratio | trace ratio | trace ratio, rounds | trace ratio, best | total ratio "
        "| snell rays | snell Mrays/s |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scene']} | {r['snell_parse']:.3f} | {r['snell_trace']:.3f} | {r['snell_total']:.3f} "
            f"| {r['pov_parse']:.3f} | {r['pov_trace']:.3f} | {r['pov_total']:.3f} "
            f"| {ratio(r['pov_parse'], r['snell_parse'])} | {ratio(r['pov_trace'], r['snell_trace'])} "
            f"| {r['ratio_rounds']:.2f}× | {r['ratio_best']:.2f}× "
            f"| {ratio(r['pov_total'], r['snell_total'])} | {r['rays']} | {r['mrays']:.2f} |"
        )
    lines += [
        "",
        "Ratios are POV-Ray's time over snell's: above 1× snell is faster. The goal is a "
        "trace ratio of 3× or more (snell's trace at most a third of POV-Ray's). "
        "The trace ratio is of the two medians; *rounds* is the median of the ratios "
        "within each round (POV-Ray's run and snell's, one after the other, see the same "
        "load); *best* is of each renderer's fastest run. This machine is shared and "
        "has slow spells of minutes, which the last two see least of.",
        "",
        "## Two threads against one",
        "",
        "snell's trace on one thread over its trace on two, from the same runs: the ratio "
        "of the medians, the median of the ratios within each round (the two-thread run "
        "and the one-thread run of a round are two runs apart), and the ratio of the "
        "fastest runs. The goal is 1.85× or more.",
        "",
        "| scene | speed-up | rounds | best |",
        "|---|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['scene']} | {r['speedup']:.2f}× | {r['speedup_rounds']:.2f}× | {r['speedup_best']:.2f}× |"
        )
    lines += [
        "",
        "## Ray counts",
        "",
        "snell's `--stats` (one eye ray per pixel corner, 513²) against POV-Ray's own "
        "statistics (`+GS`, one per pixel, 512²). POV-Ray counts a shadow ray test per "
        "light and intersection it shades, and reports how many were blocked.",
        "",
        "| scene | snell eye | snell shadow | snell reflection | snell refraction "
        "| POV rays | POV shadow tests (blocked) | POV reflected | POV refracted |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        s, p = r["snell_stats"], r["pov_counts"]
        lines.append(
            f"| {r['scene']} | {s['camera']} | {s['shadow']} | {s['reflection']} | {s['refraction']} "
            f"| {p['rays']} | {p['shadow']} ({p['shadow_blocked']}) | {p['reflected'] or 0} | {p['refracted'] or 0} |"
        )
    lines.append("")
    if args.only:
        return
    args.out.write_text("\n".join(lines))
    print(f"wrote {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
