"""Colour accuracy against time: the ColorChecker under CIE illuminants, per pixel,
against colour-science (docs/colour-accuracy.md).

For every light, wavelength-sampling mode and spp, snell renders the 24 patches
(N. Ohta's 5 nm reflectances) lit head-on by a directional light of that illuminant,
and every pixel inside a patch is compared with colour-science's XYZ of the same
patch under the same light: its own tables (SDS_COLOURCHECKERS, SDS_ILLUMINANTS), its
default interpolation (linear for its illuminants, Sprague for the 5 nm reflectances)
and the 1 nm integration. Reported: the per-pixel mean, 95th percentile and maximum
CIEDE2000, the median trace time of three runs, and the median time spent before
tracing on the wavelength packets and the spectra tabulated over them (`scene` mode
chooses its density there). Pixels on a patch border mix two patches and are left
out.

Run (after tests/run.sh has built the venv and snell):
    target/reference-venv/bin/python tests/bench/colour_accuracy.py [--quick] [--plot]
It prints CSV on stdout; --plot also writes docs/images/colour-accuracy.png (needs
matplotlib in the venv: pip install matplotlib).
"""

import json
import os
import pathlib
import subprocess
import sys
import tempfile
import warnings

import numpy as np

warnings.filterwarnings("ignore")
import colour  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
SNELL = pathlib.Path(os.environ.get("SNELL_BIN", ROOT / "target" / "release" / "snell"))
CMFS = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
SHAPE = colour.SpectralShape(360, 830, 1)
WHITE = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]

LIGHTS = {"D65": "D65", "A": "A", "F2": "FL2", "F7": "FL7", "F11": "FL11", "LED-B1": "LED-B1", "LED-RGB1": "LED-RGB1"}
MODES = ["scene", "stratified", "quadrature"]
SPPS = [1, 4, 16]
COLS, ROWS, PX = 6, 4, 40
FOV = 2 * np.degrees(np.arctan(0.2))


def chart():
    checker = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    return list(checker.values())


def scene(light):
    out = [
        '[render]\nmode = "classic"\n',
        f"[camera]\nposition = [0, 0, 10]\nlook_at = [0, 0, 0]\nfov = {FOV:.10f}\nresolution = [{COLS * PX}, {ROWS * PX}]\n",
        f'[[lights]]\ntype = "directional"\ndirection = [0, 0, -1]\nintensity = {{ illuminant = "{light}" }}\n',
    ]
    for i, patch in enumerate(chart()):
        samples = ", ".join(f"[{w:g}, {v:.10g}]" for w, v in zip(patch.wavelengths, patch.values))
        out.append(f"[materials.patch{i}]\ndiffuse = {{ samples = [{samples}] }}\n")
        col, row = i % COLS, i // COLS
        x0, y1 = col - COLS / 2, ROWS / 2 - row
        out.append(
            f'[[shapes]]\ntype = "quad"\nvertices = [[{x0}, {y1 - 1}, 0], [{x0 + 1}, {y1 - 1}, 0], '
            f'[{x0 + 1}, {y1}, 0], [{x0}, {y1}, 0]]\nmaterial = "patch{i}"\n'
        )
    return "\n".join(out)


def reference_xyz(light):
    """colour-science's XYZ of each patch, with snell's normalisation (Y = 1 for a
    perfect reflector under the light)."""
    ill = colour.SDS_ILLUMINANTS[LIGHTS[light]].copy()
    cmfs = CMFS.copy().align(SHAPE)
    return np.array([colour.sd_to_XYZ(p.copy(), cmfs, ill, method="Integration") / 100.0 for p in chart()])


def patch_index():
    """Per pixel, the patch it lies wholly inside, or -1 on a border."""
    idx = -np.ones((ROWS * PX, COLS * PX), dtype=int)
    for i in range(COLS * ROWS):
        col, row = i % COLS, i // COLS
        idx[row * PX + 1 : (row + 1) * PX - 1, col * PX + 1 : (col + 1) * PX - 1] = i
    return idx


def delta_e(a, b):
    lab = lambda xyz: colour.XYZ_to_Lab(xyz, WHITE)
    return colour.delta_E(lab(a), lab(b), method="CIE 2000")


def render(tmp, text, mode, spp, seed=1):
    path = pathlib.Path(tmp) / "chart.toml"
    path.write_text(text)
    film, stats = pathlib.Path(tmp) / "film.json", pathlib.Path(tmp) / "stats.json"
    subprocess.run(
        [SNELL, "render", path, "-o", pathlib.Path(tmp) / "chart.exr", "-q", "--spp", str(spp),
         "--wavelength-sampling", mode, "--seed", str(seed), "--film-json", film, "--stats-json", stats],
        check=True,
    )
    xyz = np.array(json.loads(film.read_text())["xyz"]).reshape(ROWS * PX, COLS * PX, 3)
    s = json.loads(stats.read_text())
    return xyz, s["trace_seconds"], s["spectral_seconds"]


def main():
    quick = "--quick" in sys.argv
    runs = 1 if quick else 3
    idx = patch_index()
    inside = idx >= 0
    rows = []
    print("light,mode,spp,trace_seconds,spectral_seconds,mean_de2000,p95_de2000,max_de2000")
    with tempfile.TemporaryDirectory() as tmp:
        for light in LIGHTS:
            text = scene(light)
            ref = reference_xyz(light)[idx[inside]]
            for mode in MODES:
                for spp in SPPS:
                    times, spectral = [], []
                    for _ in range(runs):
                        xyz, t, s = render(tmp, text, mode, spp)
                        times.append(t)
                        spectral.append(s)
                    de = delta_e(xyz[inside], ref)
                    row = (light, mode, spp, float(np.median(times)), float(np.median(spectral)),
                           de.mean(), np.percentile(de, 95), de.max())
                    rows.append(row)
                    print("{},{},{},{:.4f},{:.5f},{:.4f},{:.4f},{:.4f}".format(*row), flush=True)
    if "--plot" in sys.argv:
        plot(rows)


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lights = list(LIGHTS)
    fig, axes = plt.subplots(1, len(lights), figsize=(3.0 * len(lights), 3.2), sharey=True)
    for ax, light in zip(axes, lights):
        for mode, style in zip(MODES, ["o-", "s--", "^:"]):
            pts = [(r[3], r[5]) for r in rows if r[0] == light and r[1] == mode]
            ax.loglog(*zip(*pts), style, label=mode)
        ax.set_title(light)
        ax.set_xlabel("trace time (s)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("mean per-pixel ΔE2000")
    axes[0].legend()
    fig.suptitle("ColorChecker, per-pixel error against colour-science (spp 1, 4, 16)")
    fig.tight_layout()
    fig.savefig(ROOT / "docs" / "images" / "colour-accuracy.png", dpi=110)


if __name__ == "__main__":
    main()
