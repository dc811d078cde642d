"""snell's colorimetry, stage by stage, against colour-science."""

import numpy as np
import pytest

from conftest import CMFS, COLOURSPACES, SHAPE, colour, delta_e, matrix, probe, report, sd, xyz_reference

TEMPERATURES = list(range(2000, 10001, 500))


def xy(xyz):
    xyz = np.asarray(xyz)
    return xyz[:2] / xyz.sum()


@pytest.mark.parametrize("kelvin", TEMPERATURES)
def test_blackbody_chromaticity_matches_colour_science(kelvin):
    p = probe("--emission", f"{{ blackbody = {kelvin} }}", "--samples", "4096")
    reference = xy(colour.sd_to_XYZ(colour.sd_blackbody(kelvin, SHAPE), CMFS.copy().align(SHAPE), method="Integration"))
    # Stage 1: the 1 nm integral; stage 2: the renderer's stratified estimator.
    assert np.abs(xy(p["xyz_1nm"]) - reference).max() < 1e-4, (p["xyz_1nm"], reference)
    assert np.abs(xy(p["xyz"]) - reference).max() < 1e-4, (p["xyz"], reference)


def test_constant_one_has_unit_luminance():
    p = probe("--emission", "1", "--wavelength-sampling", "quadrature")
    assert abs(p["xyz"][1] - 1.0) < 1e-6
    assert abs(p["xyz_1nm"][1] - 1.0) < 1e-9
    ref = xyz_reference(sd(np.array([360.0, 830.0]), np.array([1.0, 1.0])))
    assert np.abs(np.array(p["xyz_1nm"]) - ref).max() < 1e-9


def srgb_grid():
    levels = [0.0, 0.05, 0.2, 0.5, 0.8, 1.0]
    rng = np.random.default_rng(7)
    grid = [(r, g, b) for r in levels for g in levels for b in levels]
    return grid + [tuple(c) for c in rng.uniform(0, 1, (40, 3)).round(4)]


def test_rgb_upsampling_round_trips_under_d65():
    worst = 0.0
    to_rgb = matrix("srgb")
    from_rgb = np.linalg.inv(to_rgb)
    for rgb in srgb_grid():
        p = probe(
            "--reflectance", f"{{ rgb = [{rgb[0]}, {rgb[1]}, {rgb[2]}] }}",
            "--illuminant", '{ illuminant = "D65" }', "--samples", "1",
        )
        lo, hi = p["reflectance_range"]
        assert -1e-6 <= lo and hi <= 1 + 1e-6, (rgb, lo, hi)
        de = delta_e(from_rgb @ np.array(p["rgb_1nm"]), from_rgb @ np.array(rgb))
        worst = max(worst, de)
    report(f"RGB -> spectrum -> RGB under D65: max CIEDE2000 {worst:.4f} over {len(srgb_grid())} colours")
    assert worst <= 0.05


@pytest.mark.parametrize("space", ["srgb", "rec2020", "acescg", "aces2065-1", "xyz"])
def test_colour_space_matrices_match_colour_science(space):
    spaces = {s["name"]: s for s in probe("--spaces")}
    s = spaces[space]
    assert np.abs(np.array(s["rgb_from_xyz"]) - matrix(space)).max() < 1e-5
    if space != "xyz":
        cs = colour.RGB_COLOURSPACES[COLOURSPACES[space]]
        assert np.allclose([s["red"], s["green"], s["blue"]], cs.primaries, atol=1e-9)
        assert np.allclose(s["white"], cs.whitepoint, atol=1e-9)


def test_probe_stages_are_consistent():
    # The RGB stage is the matrix applied to the XYZ stage, in every space, unadapted
    # (the space's own matrix) and adapted from D65 by Bradford (the default), as
    # colour-science computes them.
    d65 = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]
    for space in COLOURSPACES:
        cs = colour.RGB_COLOURSPACES[COLOURSPACES[space]]
        for adapt, transform in [("none", None), ("bradford", "Bradford")]:
            m = colour.XYZ_to_RGB(np.eye(3), cs, illuminant=d65, chromatic_adaptation_transform=transform).T
            p = probe("--reflectance", "{ rgb = [0.9, 0.3, 0.1] }", "--illuminant", '{ illuminant = "A" }',
                      "--colour-space", space, "--samples", "16", "--adapt", adapt)
            assert p["adaptation"] == adapt
            assert np.allclose(m @ np.array(p["xyz"]), p["rgb"], atol=2e-5)
            assert np.allclose(m @ np.array(p["xyz_1nm"]), p["rgb_1nm"], atol=2e-5)


def test_every_named_illuminant_has_its_published_chromaticity():
    """snell's 24 named illuminants against the CIE's published xy (colour-science's
    CCS_ILLUMINANTS, given to four decimals for the F and LED series)."""
    from conftest import ILLUMINANTS

    published = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]
    worst = 0.0
    for name, key in ILLUMINANTS.items():
        p = probe("--emission", f'{{ illuminant = "{name}" }}', "--samples", "1")
        assert abs(p["xyz_1nm"][1] - 1.0) < 1e-6, name
        d = np.abs(xy(p["xyz_1nm"]) - published[key]).max()
        worst = max(worst, d)
        assert d < 3e-4, (name, xy(p["xyz_1nm"]), published[key])
    report(f"named illuminants: xy within {worst:.1e} of the published values ({len(ILLUMINANTS)} lights)")
