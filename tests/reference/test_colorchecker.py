"""The 24 ColorChecker patches rendered by snell under CIE illuminants, against
colour-science's sd_to_XYZ + XYZ_to_RGB of the same spectra: patch means at accurate
settings, every pixel at the defaults under spiky lights, and the 1 nm stage under every
named illuminant."""

import numpy as np
import pytest

from conftest import DATA, colour, delta_e, illuminant, matrix, read_csv, read_exr, render, report, sd, xyz_reference

# 6 x 4 patches of 1 x 1 units fill a 240 x 160 image exactly: the camera is 10 units
# in front of the chart with a vertical field of view of 2 atan(0.2).
COLS, ROWS, PX = 6, 4, 40
FOV = 2 * np.degrees(np.arctan(0.2))


def chart():
    header, rows = read_csv(DATA / "spectra" / "colorchecker_n_ohta.csv")
    return header[1:], rows[:, 0], rows[:, 1:].T


def scene(light):
    names, nm, patches = chart()
    out = [
        "[render]\nmode = \"classic\"\n",
        f"[camera]\nposition = [0, 0, 10]\nlook_at = [0, 0, 0]\nfov = {FOV:.10f}\nresolution = [{COLS * PX}, {ROWS * PX}]\n",
        f'[[lights]]\ntype = "directional"\ndirection = [0, 0, -1]\nintensity = {{ illuminant = "{light}" }}\n',
    ]
    for i, (name, values) in enumerate(zip(names, patches)):
        samples = ", ".join(f"[{w:g}, {v:g}]" for w, v in zip(nm, values))
        out.append(f"[materials.patch{i}]\ndiffuse = {{ samples = [{samples}] }}\n")
        col, row = i % COLS, i // COLS
        x0, y1 = col - COLS / 2, ROWS / 2 - row
        x1, y0 = x0 + 1, y1 - 1
        out.append(
            f'[[shapes]]\ntype = "quad"\nvertices = [[{x0}, {y0}, 0], [{x1}, {y0}, 0], [{x1}, {y1}, 0], [{x0}, {y1}, 0]]\n'
            f'material = "patch{i}"\n'
        )
    return "\n".join(out)


def patch_means(pixels):
    """Mean RGB of the central half of each patch, in chart order."""
    out = []
    for i in range(COLS * ROWS):
        col, row = i % COLS, i // COLS
        block = pixels[row * PX + PX // 4 : (row + 1) * PX - PX // 4, col * PX + PX // 4 : (col + 1) * PX - PX // 4, :3]
        out.append(block.reshape(-1, 3).mean(axis=0, dtype=np.float64))
    return np.array(out)


def reference_rgb(light, cmfs=None):
    _, nm, patches = chart()
    ill = illuminant(light)
    kw = {} if cmfs is None else {"cmfs": cmfs}
    xyz = np.array([xyz_reference(sd(nm, p), ill, **kw) for p in patches])
    # XYZ_to_RGB with no chromatic adaptation: the plain matrix, as snell applies it.
    rgb = np.array([colour.XYZ_to_RGB(x, "sRGB", chromatic_adaptation_transform=None) for x in xyz])
    return xyz, rgb


def errors(snell_rgb, ref_xyz):
    rgb_to_xyz = np.linalg.inv(matrix("srgb"))
    return np.array([delta_e(rgb_to_xyz @ s, r) for s, r in zip(snell_rgb, ref_xyz)])


def patch_pixels():
    """Per pixel, the patch it lies wholly inside, or -1 on a patch border (where a
    pixel mixes two patches)."""
    idx = -np.ones((ROWS * PX, COLS * PX), dtype=int)
    for i in range(COLS * ROWS):
        col, row = i % COLS, i // COLS
        idx[row * PX + 1 : (row + 1) * PX - 1, col * PX + 1 : (col + 1) * PX - 1] = i
    return idx


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """Per-patch RGB from snell's EXR: accurate settings, and the defaults."""
    tmp = tmp_path_factory.mktemp("checker")
    out = {}
    for light in ["D65", "A"]:
        exr, _ = render(tmp, scene(light), "--spp", "16", "--wavelengths", "32", name=f"accurate-{light}")
        out[("accurate", light)] = patch_means(read_exr(exr)[1])
        exr, _ = render(tmp, scene(light), name=f"default-{light}")
        out[("default", light)] = patch_means(read_exr(exr)[1])
    return out


@pytest.mark.parametrize("light", ["D65", "A"])
def test_colorchecker_matches_colour_science(rendered, light):
    ref_xyz, ref_rgb = reference_rgb(light)
    de = errors(rendered[("accurate", light)], ref_xyz)
    default = errors(rendered[("default", light)], ref_xyz)
    report(
        f"ColorChecker under {light}: max CIEDE2000 {de.max():.4f} (spp 16, 32 wavelengths); "
        f"at the defaults (spp 1, 32 wavelengths) max {default.max():.4f}, mean {default.mean():.4f}"
    )
    assert de.max() <= 0.05, f"worst patch {np.argmax(de)}: {de.max():.4f}"
    # The RGB itself agrees with colour-science's XYZ_to_RGB.
    assert np.abs(rendered[("accurate", light)] - ref_rgb).max() < 2e-3


def test_suite_catches_cmfs_shifted_by_1nm(rendered):
    """A fault the tolerance must catch: colour-matching functions shifted by 1 nm."""
    shifted = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy()
    shifted.wavelengths = shifted.wavelengths + 1
    ref_xyz, _ = reference_rgb("D65", cmfs=shifted)
    de = errors(rendered[("accurate", "D65")], ref_xyz)
    report(f"fault check: CMFs shifted by 1 nm give max CIEDE2000 {de.max():.3f} (tolerance 0.05)")
    assert de.max() > 0.05


def test_suite_catches_a_wrong_white(rendered):
    """A fault the tolerance must catch: adapting to D50 where snell adapts nothing."""
    ref_xyz, _ = reference_rgb("D65")
    d65, d50 = (colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"][w] for w in ("D65", "D50"))
    wrong = np.array([colour.chromatic_adaptation(x, colour.xy_to_XYZ(d65), colour.xy_to_XYZ(d50)) for x in ref_xyz])
    de = errors(rendered[("accurate", "D65")], wrong)
    report(f"fault check: a D65->D50 adaptation gives max CIEDE2000 {de.max():.3f}")
    assert de.max() > 0.05


# Per-pixel limits at the defaults (spp 1): the targets of docs/colour-accuracy.md.
PIXEL_LIMITS = {"mean": 0.5, "p95": 1.5}


@pytest.mark.parametrize("light", ["F11", "F2", "LED-B1", "LED-RGB1"])
def test_every_pixel_at_the_defaults_under_spiky_lights(tmp_path, light):
    """Each pixel inside a patch, not a patch average: colour noise is per pixel."""
    exr, _ = render(tmp_path, scene(light), name=f"pixels-{light}")
    rgb = read_exr(exr)[1][..., :3].astype(np.float64)
    idx = patch_pixels()
    inside = idx >= 0
    ref_xyz, _ = reference_rgb(light)
    xyz = rgb[inside] @ np.linalg.inv(matrix("srgb")).T
    de = delta_e(xyz, ref_xyz[idx[inside]])
    mean, p95, worst = de.mean(), np.percentile(de, 95), de.max()
    report(f"ColorChecker under {light}, every pixel at the defaults: CIEDE2000 mean {mean:.3f}, p95 {p95:.3f}, max {worst:.3f}")
    assert mean <= PIXEL_LIMITS["mean"], mean
    assert p95 <= PIXEL_LIMITS["p95"], p95
    assert worst <= 4.0, f"worst pixel {worst:.3f}"


def test_uniform_sampling_misses_the_limits_under_f11(tmp_path):
    """The per-pixel test can fail: uniform stratified sampling is far outside it."""
    exr, _ = render(tmp_path, scene("F11"), "--wavelength-sampling", "stratified", name="pixels-uniform")
    rgb = read_exr(exr)[1][..., :3].astype(np.float64)
    idx = patch_pixels()
    ref_xyz, _ = reference_rgb("F11")
    de = delta_e(rgb[idx >= 0] @ np.linalg.inv(matrix("srgb")).T, ref_xyz[idx[idx >= 0]])
    report(f"fault check: uniform stratified sampling under F11 gives per-pixel mean CIEDE2000 {de.mean():.2f}")
    assert de.mean() > 5 * PIXEL_LIMITS["mean"]


def test_the_1nm_stage_matches_colour_science_under_every_illuminant():
    """snell's 1 nm XYZ against colour-science's own illuminant and ColorChecker data
    by its default interpolation: linear for its illuminant tables, Sprague for a 5 nm
    reflectance, the end values held."""
    from conftest import ILLUMINANTS, probe

    checker = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(colour.SpectralShape(360, 830, 1))
    worst, worst_e308 = {}, {}
    for light in ILLUMINANTS:
        ill = illuminant(light)
        de, de_e308 = [], []
        for patch in checker.values():
            samples = ", ".join(f"[{w:g}, {v:.10g}]" for w, v in zip(patch.wavelengths, patch.values))
            p = probe("--reflectance", f"{{ samples = [{samples}] }}", "--illuminant", f'{{ illuminant = "{light}" }}',
                      "--samples", "1")
            ref = colour.sd_to_XYZ(patch.copy(), cmfs, ill, method="Integration") / 100
            de.append(delta_e(p["xyz_1nm"], ref))
            # colour-science's default method, ASTM E308, for the record
            de_e308.append(delta_e(p["xyz_1nm"], colour.sd_to_XYZ(patch.copy(), cmfs, ill) / 100))
        worst[light], worst_e308[light] = max(de), max(de_e308)
    line = ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
    report(f"1 nm stage against colour-science's data and default interpolation, max CIEDE2000 per light: {line}")
    report(f"  and against its ASTM E308 method: max {max(worst_e308.values()):.3f} ({max(worst_e308, key=worst_e308.get)})")
    assert max(worst.values()) <= 0.05, worst
