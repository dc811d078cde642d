"""snell's EXR files against the OpenEXR reference library (Python bindings and
Debian's exrheader), and its colour spaces against colour-science."""

import subprocess

import numpy as np
import OpenEXR
import pytest

from conftest import COLOURSPACES, DATA, SNELL, colour, exrheader, matrix, read_exr, render, report

SPACES = ["srgb", "rec2020", "acescg", "aces2065-1", "xyz"]
SCENE = (DATA / "scenes" / "room.toml").read_text()
W, H = 64, 48


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("exr")
    return {
        space: render(tmp, SCENE, "--width", W, "--height", H, "--spp", 2, "--colour-space", space, name=space)
        for space in SPACES
    }


@pytest.mark.parametrize("space", SPACES)
def test_openexr_reads_every_attribute(renders, space):
    exr, film = renders[space]
    header, pixels, types = read_exr(exr)
    assert pixels.shape == (H, W, 4) and pixels.dtype == np.float32
    assert all(t == OpenEXR.FLOAT for t in types.values()), types
    for window in ("dataWindow", "displayWindow"):
        lo, hi = header[window]
        assert tuple(lo) == (0, 0) and tuple(hi) == (W - 1, H - 1)
    chroma = np.array(header["chromaticities"], dtype=np.float64).reshape(4, 2)
    if space == "xyz":
        expected = np.array([[1, 0], [0, 1], [0, 0], [1 / 3, 1 / 3]])
    else:
        cs = colour.RGB_COLOURSPACES[COLOURSPACES[space]]
        expected = np.vstack([cs.primaries, cs.whitepoint])
    assert np.abs(chroma - expected).max() < 1e-6, chroma
    assert header["software"].startswith("snell ")
    assert header["snell:scene"] == f"{space}.toml"
    assert header["snell:spp"] == 2
    assert header["snell:wavelengths"] == 32
    assert header["snell:maxDepth"] == 5
    assert abs(header["snell:cutoff"] - 1e-4) < 1e-9
    assert header["snell:colourSpace"] == space
    assert header["snell:mode"] == "classic"


@pytest.mark.parametrize("space", SPACES)
def test_pixels_equal_snells_own_film_values(renders, space):
    exr, film = renders[space]
    _, pixels, _ = read_exr(exr)
    own = np.array(film["rgba"], dtype=np.float32).reshape(H, W, 4)
    assert np.array_equal(pixels, own)


@pytest.mark.parametrize("space", [s for s in SPACES if s != "xyz"])
def test_each_space_is_colour_science_conversion_of_the_xyz_image(renders, space):
    _, xyz_pixels, _ = read_exr(renders["xyz"][0])
    _, rgb_pixels, _ = read_exr(renders[space][0])
    xyz = xyz_pixels[..., :3].astype(np.float64)
    cs = colour.RGB_COLOURSPACES[COLOURSPACES[space]]
    # snell's XYZ is relative to D65; the default --adapt bradford carries that white
    # to the space's own (ACES's D60-like white), as colour-science does here.
    d65 = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
    expected = colour.XYZ_to_RGB(xyz, cs, illuminant=d65, chromatic_adaptation_transform="Bradford")
    scale = np.abs(expected).max()
    assert np.abs(rgb_pixels[..., :3] - expected).max() <= 1e-5 * scale
    # The check can fail: a transposed matrix is caught.
    transposed = np.einsum("ij,hwj->hwi", matrix(space).T, xyz)
    assert np.abs(rgb_pixels[..., :3] - transposed).max() > 1e-2 * scale
    if space == "srgb":
        report(f"fault check: a transposed sRGB matrix is off by {np.abs(rgb_pixels[..., :3] - transposed).max():.3f} (scale {scale:.3f})")


def test_exrheader_reads_snells_attributes(renders):
    # (conftest.render runs exrheader on every file; here, what it reads back.)
    for space, (exr, _) in renders.items():
        out = exrheader(exr)
        for key in ("chromaticities", "snell:spp", "snell:wavelengths", "snell:maxDepth", "snell:cutoff", "software"):
            assert key in out, (space, key, out)


def test_a_failed_render_leaves_no_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(SCENE.replace("radius = 0.7", "radius = -0.7"))
    out = tmp_path / "bad.exr"
    r = subprocess.run([str(SNELL), "render", bad, "-o", out], capture_output=True, text=True)
    assert r.returncode != 0 and "bad.toml:" in r.stderr
    assert list(tmp_path.iterdir()) == [bad]
