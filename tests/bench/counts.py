#!/usr/bin/env python3
"""Deterministic counts for an A/B of two snell builds: instructions, branches and
simulated branch mispredictions of one render each, under Valgrind's cachegrind.

Usage: python3 tests/bench/counts.py OLD_SNELL NEW_SNELL SCENE [render flags...]

Either side may start with environment assignments, in one quoted argument, to
compare one binary under two environments: for the two node tests,
`counts.py "SNELL_KERNEL=baseline target/release/snell" target/release/snell SCENE`.

On a shared machine a single timing moves by 5-20% between runs, more than most
changes to the kernel or the shading gain. These counts hardly move: the same
binary and scene gave instruction counts 0.05% apart in two runs (the thread
pool's idle spinning differs). They are not a time: a walk
that waits on memory gains nothing from fewer instructions, and cachegrind's branch
predictor is simpler than a real core's. So use them beside the timings, to tell a
small real change from noise, not instead of them (docs/benchmarks.md, "Memory in
huge pages", has two examples, and "Counts instead of times" says how to run it).

Each render runs on one thread, in `--spd` mode unless other flags are given, and
about 50 times slower than natively. The modelled cycles assume two instructions
per cycle and 13 cycles per misprediction (a Zen 3 or Sapphire Rapids core's
order of magnitude); the ratio is printed for that model only.

Needs valgrind (Debian's `valgrind` package). Only the Python standard library is
used.
"""

import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

IPC = 2.0
MISPREDICT_CYCLES = 13.0


def split_side(side):
    """The environment assignments at the start of `side`, and the binary after them."""
    words = shlex.split(side)
    env = {}
    while len(words) > 1 and "=" in words[0]:
        key, value = words.pop(0).split("=", 1)
        env[key] = value
    if len(words) != 1:
        sys.exit(f"error: expected [KEY=VALUE ...] SNELL, got {side!r}")
    return env, words[0]


def counts(side, scene, flags, work):
    extra, snell = split_side(side)
    out = Path(work) / "cachegrind.out"
    cmd = [
        "valgrind",
        "--tool=cachegrind",
        "--cache-sim=no",
        "--branch-sim=yes",
        f"--cachegrind-out-file={out}",
        snell,
        "render",
        scene,
        "--threads",
        "1",
        "--quiet",
        "-o",
        str(Path(work) / "out.exr"),
        *flags,
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **extra})
    if run.returncode != 0:
        sys.exit(f"error: {snell} failed under valgrind:\n{run.stderr[-2000:]}")
    numbers = {}
    for key, pattern in [
        ("instructions", r"I\s+refs:\s+([\d,]+)"),
        ("branches", r"Branches:\s+([\d,]+)"),
        ("mispredicts", r"Mispredicts:\s+([\d,]+)"),
    ]:
        m = re.search(pattern, run.stderr)
        if not m:
            sys.exit(f"error: no '{key}' in valgrind's summary for {snell}")
        numbers[key] = int(m.group(1).replace(",", ""))
    numbers["cycles"] = numbers["instructions"] / IPC + numbers["mispredicts"] * MISPREDICT_CYCLES
    return numbers


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__.split("\n\n")[1])
    if not shutil.which("valgrind"):
        sys.exit("error: valgrind is not on PATH (Debian: apt-get install valgrind)")
    old, new, scene, *flags = sys.argv[1:]
    if not flags:
        flags = ["--spd"]
    with tempfile.TemporaryDirectory() as work:
        a = counts(old, scene, flags, work)
        b = counts(new, scene, flags, work)
    print(f"{'':14} {'old':>16} {'new':>16} {'new/old':>8}")
    for key in ["instructions", "branches", "mispredicts", "cycles"]:
        label = "modelled cycles" if key == "cycles" else key
        print(f"{label:15} {a[key]:16,.0f} {b[key]:16,.0f} {b[key] / a[key]:8.4f}")


if __name__ == "__main__":
    main()
