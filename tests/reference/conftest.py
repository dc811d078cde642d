"""Shared helpers for the reference tests: run snell, read its files, and compute the
same quantities independently with colour-science and the OpenEXR bindings."""

import json
import os
import pathlib
import shutil
import subprocess
import warnings

import numpy as np
import pytest

warnings.filterwarnings("ignore")  # colour-science warns about optional packages
import colour  # noqa: E402
import OpenEXR  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "data"
SNELL = pathlib.Path(os.environ.get("SNELL_BIN", ROOT / "target" / "release" / "snell"))
REPORT = pathlib.Path(os.environ.get("SNELL_REPORT", ROOT / "target" / "reference-report.txt"))

CMFS = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
SHAPE = colour.SpectralShape(360, 830, 1)
# colour-science's names for snell's output spaces (XYZ is handled apart).
COLOURSPACES = {"srgb": "sRGB", "rec2020": "ITU-R BT.2020", "acescg": "ACEScg", "aces2065-1": "ACES2065-1"}


def report(line):
    """Add a line to the report that tests/run.sh prints at the end."""
    with open(REPORT, "a") as f:
        f.write(line + "\n")


def snell(*args, cwd=None):
    """Run snell; fail with its stderr if it fails."""
    r = subprocess.run([str(SNELL), *map(str, args)], capture_output=True, text=True, cwd=cwd)
    if r.returncode != 0:
        pytest.fail(f"snell {' '.join(map(str, args))} failed:\n{r.stderr}")
    return r


def probe(*args):
    """`snell colour ...` as a dict."""
    return json.loads(snell("colour", *args).stdout)


def read_csv(path):
    """A snell data CSV: '#' comments, a header row, numeric rows."""
    lines = [l for l in open(path) if not l.startswith("#") and l.strip()]
    header = lines[0].strip().split(",")
    rows = np.array([[float(v) for v in l.split(",")] for l in lines[1:]])
    return header, rows


def sd(wavelengths, values, name="sd"):
    """A spectral distribution on 360-830 nm at 1 nm, interpolated as colour-science
    does by default (Sprague for six or more samples at a uniform step) and held
    constant past the ends; linear between fewer or uneven samples, as snell reads
    them."""
    wavelengths, values = np.asarray(wavelengths, float), np.asarray(values, float)
    steps = np.diff(wavelengths)
    if len(wavelengths) >= 6 and np.allclose(steps, steps[0]):
        return colour.SpectralDistribution(values, wavelengths, name=name).align(SHAPE)
    grid = np.arange(360, 831, 1.0)
    return colour.SpectralDistribution(np.interp(grid, wavelengths, values), grid, name=name)


# snell's illuminant names for colour-science's.
ILLUMINANTS = {"D65": "D65", "D50": "D50", "A": "A"}
ILLUMINANTS.update({f"F{i}": f"FL{i}" for i in range(1, 13)})
ILLUMINANTS.update({n: n for n in ["LED-B1", "LED-B2", "LED-B3", "LED-B4", "LED-B5", "LED-BH1", "LED-RGB1", "LED-V1", "LED-V2"]})


def illuminant(name):
    """A CIE illuminant from colour-science's own tables (not snell's copy)."""
    return colour.SDS_ILLUMINANTS[ILLUMINANTS[name]].copy()


def xyz_reference(sd_, illuminant_=None, cmfs=CMFS):
    """XYZ with snell's normalisation (docs/radiometry.md): Y = 1 for a flat 1, or for a
    perfect reflector under the illuminant."""
    cmfs = cmfs.copy().align(SHAPE)
    if illuminant_ is None:
        flat = sd(np.array([360.0, 830.0]), np.array([1.0, 1.0]))
        k = 1.0 / colour.sd_to_XYZ(flat, cmfs, method="Integration", k=1)[1]
        return k * colour.sd_to_XYZ(sd_, cmfs, method="Integration", k=1)
    return colour.sd_to_XYZ(sd_, cmfs, illuminant_, method="Integration") / 100.0


def matrix(space):
    """colour-science's XYZ -> RGB matrix for one of snell's spaces."""
    if space == "xyz":
        return np.eye(3)
    return np.array(colour.RGB_COLOURSPACES[COLOURSPACES[space]].matrix_XYZ_to_RGB)


def delta_e(xyz_a, xyz_b):
    """CIEDE2000 between XYZ colours (Y = 1 white), in CIELAB relative to D65."""
    white = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
    lab = lambda xyz: colour.XYZ_to_Lab(np.asarray(xyz), white)
    return colour.delta_E(lab(xyz_a), lab(xyz_b), method="CIE 2000")


def read_exr(path):
    """(header, pixels) of an EXR; pixels is H x W x 4 float32 RGBA."""
    with OpenEXR.File(str(path)) as f:
        header = dict(f.header())
        channels = f.channels()
        if "RGBA" in channels:
            px = channels["RGBA"].pixels
        else:
            px = np.stack([channels[c].pixels for c in "RGBA"], axis=-1)
        types = {name: c.type() for name, c in channels.items()}
        return header, np.array(px), types


def exrheader(path):
    """Debian's exrheader (the OpenEXR library's own tool) must parse the file."""
    tool = shutil.which("exrheader")
    assert tool, "exrheader (Debian package openexr) is missing; tests/run.sh installs it"
    r = subprocess.run([tool, str(path)], capture_output=True, text=True)
    assert r.returncode == 0, f"exrheader rejects {path}: {r.stderr}"
    return r.stdout


def render(tmp_path, scene_text, *flags, name="scene"):
    """Render scene text with snell; return (exr path, film JSON). Every EXR the
    reference tests write passes through here, and so through exrheader."""
    scene = tmp_path / f"{name}.toml"
    scene.write_text(scene_text)
    exr = tmp_path / f"{name}.exr"
    film = tmp_path / f"{name}.json"
    snell("render", scene, "-o", exr, "--film-json", film, "-q", *flags)
    exrheader(exr)
    return exr, json.loads(film.read_text())


@pytest.fixture(scope="session", autouse=True)
def _fresh_report():
    REPORT.parent.mkdir(parents=True, exist_ok=True)
    REPORT.write_text("")
    assert SNELL.exists(), f"{SNELL} is missing: build it with cargo build --release"
