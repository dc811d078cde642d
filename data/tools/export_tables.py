"""Export the published colorimetric tables snell embeds, from colour-science.

Run once by hand (python3 data/tools/export_tables.py) with colour-science installed;
the CSV files it writes are committed, so building snell needs no Python.
Each file starts with '#' lines naming its source. See data/README.md.
"""
import pathlib

import colour
import numpy as np
from colour.colorimetry import SDS_BASIS_FUNCTIONS_CIE_ILLUMINANT_D_SERIES as DBASIS
from colour.recovery import MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019 as MALLETT

root = pathlib.Path(__file__).resolve().parent.parent


def write(path, header, columns, rows):
    with open(root / path, "w") as f:
        for line in header:
            f.write(f"# {line}\n")
        f.write(",".join(columns) + "\n")
        for row in rows:
            f.write(",".join(f"{v:.10g}" for v in row) + "\n")


cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
write(
    "cie/cie1931_2deg_1nm.csv",
    [
        "CIE 1931 2-degree standard observer colour-matching functions, 360-830 nm at 1 nm.",
        "Source: CIE 018:2019 / CIE 015:2018 tables (CIE S 014-1/E:2006), as shipped in",
        f"colour-science {colour.__version__}, MSDS_CMFS['CIE 1931 2 Degree Standard Observer'].",
    ],
    ["nm", "x_bar", "y_bar", "z_bar"],
    [(w, *cmfs[w]) for w in cmfs.wavelengths],
)


def daylight_extension(name, wavelengths):
    """CIE 015:2018 eq. 4.x: S(l) = S0 + M1 S1 + M2 S2 at the illuminant's xy."""
    xy = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"][name]
    x, y = xy
    m = 0.0241 + 0.2562 * x - 0.7341 * y
    m1 = (-1.3515 - 1.7703 * x + 5.9114 * y) / m
    m2 = (0.0300 - 31.4424 * x + 30.0717 * y) / m
    m1, m2 = round(m1, 3), round(m2, 3)
    return [DBASIS["S0"][w] + m1 * DBASIS["S1"][w] + m2 * DBASIS["S2"][w] for w in wavelengths]


for name, file_name in [("D65", "D65"), ("D50", "D50"), ("A", "A")]:
    sd = colour.SDS_ILLUMINANTS[name]
    rows = [(w, sd[w]) for w in sd.wavelengths if w >= 300]
    header = [
        f"CIE standard illuminant {file_name}, relative spectral power distribution.",
        f"Source: CIE 015:2018 tables, as shipped in colour-science {colour.__version__}, SDS_ILLUMINANTS['{name}'].",
    ]
    if name in ("D65", "D50") and sd.wavelengths[-1] < 830:
        extra = np.arange(sd.wavelengths[-1] + 5, 831, 5)
        rows += list(zip(extra, daylight_extension(name, extra)))
        header.append(
            f"{extra[0]:.0f}-830 nm: computed from the CIE daylight basis S0, S1, S2 (CIE 015:2018 sec. 4.1) "
            "at the illuminant's chromaticity, because the shipped table stops at 780 nm."
        )
    write(f"spectra/illuminant_{file_name}.csv", header, ["nm", "value"], rows)


def series(path, names, columns, header):
    """Several illuminants on one wavelength grid, one column each."""
    sds = [colour.SDS_ILLUMINANTS[n] for n in names]
    wavelengths = sds[0].wavelengths
    assert all(np.array_equal(s.wavelengths, wavelengths) for s in sds)
    write(path, header, ["nm"] + columns, [(w, *(s[w] for s in sds)) for w in wavelengths])


series(
    "spectra/illuminants_cie_f.csv",
    [f"FL{i}" for i in range(1, 13)],
    [f"F{i}" for i in range(1, 13)],
    [
        "CIE fluorescent illuminants F1-F12, relative spectral power distributions, 380-780 nm at 5 nm.",
        f"Source: CIE 015:2018 tables, as shipped in colour-science {colour.__version__}, SDS_ILLUMINANTS['FL1'..'FL12'].",
        "Outside 380-780 nm snell holds the end values, as colour-science's default extrapolation does.",
    ],
)
LEDS = ["LED-B1", "LED-B2", "LED-B3", "LED-B4", "LED-B5", "LED-BH1", "LED-RGB1", "LED-V1", "LED-V2"]
series(
    "spectra/illuminants_cie_led.csv",
    LEDS,
    LEDS,
    [
        "CIE LED illuminants (phosphor-converted blue B1-B5, hybrid BH1, RGB1, violet-pumped V1-V2),",
        "relative spectral power distributions, 380-780 nm at 5 nm.",
        f"Source: CIE 015:2018 tables, as shipped in colour-science {colour.__version__}, SDS_ILLUMINANTS['LED-*'].",
        "Outside 380-780 nm snell holds the end values, as colour-science's default extrapolation does.",
    ],
)

write(
    "spectra/rgb_basis_mallett2019.csv",
    [
        "sRGB spectral primary basis: three reflectance spectra that sum to 1 at every wavelength",
        "and map to the linear sRGB primaries under D65 with the CIE 1931 2-degree observer.",
        "Source: I. Mallett and C. Yuksel, 'Spectral Primary Decomposition for Rendering with sRGB",
        "Reflectance', EGSR 2019; values as shipped in colour-science "
        f"{colour.__version__}, MSDS_BASIS_FUNCTIONS_sRGB_MALLETT2019. 380-780 nm at 5 nm.",
    ],
    ["nm", "red", "green", "blue"],
    [(w, *MALLETT[w]) for w in MALLETT.wavelengths],
)
print("ok")

checker = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
names = list(checker.keys())
wavelengths = checker[names[0]].wavelengths
write(
    "spectra/colorchecker_n_ohta.csv",
    [
        "Spectral reflectances of the 24 patches of the ColorChecker, 380-780 nm at 5 nm.",
        "Source: N. Ohta, 'The Basis of Color Reproduction Engineering' (Corona-sha, 1997),",
        f"as shipped in colour-science {colour.__version__}, SDS_COLOURCHECKERS['ColorChecker N Ohta'].",
        "Columns: nm, then the patches in chart order (row by row from dark skin to black).",
    ],
    ["nm"] + [n.replace(" ", "_") for n in names],
    [(w, *(checker[n][w] for n in names)) for w in wavelengths],
)
