"""The EXR's layers against independent readers: colour tags per space, the white
adaptation against colour-science, the Fichet 2021 spectral layout through
colour-science's reader, and the passes as OpenImageIO's oiiotool and Blender see
them."""

import json
import shutil
import subprocess

import numpy as np
import OpenEXR
import pytest

from conftest import CMFS, COLOURSPACES, DATA, colour, exrheader, read_exr, render, report

ROOM = (DATA / "scenes" / "room.toml").read_text()
PRISM = (DATA / "scenes" / "prism.toml").read_text()
W, H = 48, 36
D65 = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]

# The Color Interop Forum identifiers that OpenEXR 3.4's colorInteropID takes.
INTEROP = {
    "srgb": "lin_rec709_scene",
    "rec2020": "lin_rec2020_scene",
    "acescg": "lin_ap1_scene",
    "aces2065-1": "lin_ap0_scene",
    "xyz": "lin_ciexyzd65_scene",
}
PASSES = ["Z", "P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "Ng.X", "Ng.Y", "Ng.Z", "albedo.R", "albedo.G",
          "albedo.B", "objectId.X", "materialId.X", "coverage.X", "reflect.R", "reflect.G", "reflect.B",
          "refract.R", "refract.G", "refract.B"]


def header_text(h, key):
    v = h[key]
    return v.decode() if isinstance(v, bytes) else v


@pytest.mark.parametrize("space", list(INTEROP))
def test_colour_interop_id_and_chromaticities(tmp_path, space):
    exr, _ = render(tmp_path, ROOM, "--width", 16, "--height", 12, "--colour-space", space, name=space)
    header, _, _ = read_exr(exr)
    assert header_text(header, "colorInteropID") == INTEROP[space]
    c = np.array(header["chromaticities"], dtype=np.float64).reshape(4, 2)
    if space == "xyz":
        want = np.array([[1, 0], [0, 1], [0, 0], [1 / 3, 1 / 3]])
    else:
        cs = colour.RGB_COLOURSPACES[COLOURSPACES[space]]
        want = np.vstack([cs.primaries, cs.whitepoint])
    assert np.abs(c - want).max() < 1e-6, (c, want)


def fitted_matrix(xyz_exr, rgb_exr):
    """The 3x3 map from one render's XYZ pixels to another's RGB, by least squares:
    what snell did, read off its output alone."""
    _, xyz, _ = read_exr(xyz_exr)
    _, rgb, _ = read_exr(rgb_exr)
    a = xyz[..., :3].reshape(-1, 3).astype(np.float64)
    b = rgb[..., :3].reshape(-1, 3).astype(np.float64)
    m, *_ = np.linalg.lstsq(a, b, rcond=None)
    return m.T


@pytest.mark.parametrize("adapt", ["bradford", "cat02", "none"])
def test_white_adaptation_keeps_neutrals_neutral_in_acescg(tmp_path, adapt):
    flags = ("--width", W, "--height", H, "--spp", 2)
    xyz_exr, _ = render(tmp_path, ROOM, *flags, "--colour-space", "xyz", name="xyz")
    rgb_exr, _ = render(tmp_path, ROOM, *flags, "--colour-space", "acescg", "--adapt", adapt, name=adapt)
    m = fitted_matrix(xyz_exr, rgb_exr)
    cs = colour.RGB_COLOURSPACES["ACEScg"]
    transform = {"bradford": "Bradford", "cat02": "CAT02", "none": None}[adapt]
    want = colour.XYZ_to_RGB(np.eye(3), cs, illuminant=D65, chromatic_adaptation_transform=transform).T
    assert np.abs(m - want).max() < 2e-5, (m, want)
    white = colour.xy_to_XYZ(D65)  # Y = 1
    grey = m @ white
    spread = (grey.max() - grey.min()) / grey.mean()
    header, _, _ = read_exr(rgb_exr)
    assert header_text(header, "snell:adaptation") == adapt
    if adapt == "none":
        assert spread > 1e-2, grey  # the check can fail: unadapted D65 is bluish in ACEScg
        report(f"ACEScg without adaptation: D65 white -> {np.round(grey, 4).tolist()}")
    else:
        assert spread < 1e-4, grey
        report(f"ACEScg with {adapt}: D65 white -> {np.round(grey, 6).tolist()} (spread {spread:.1e})")


def test_fichet_spectral_layers_read_by_colour_science_and_integrate_to_the_colour(tmp_path):
    from colour.io import read_spectral_image_Fichet2021

    bin_nm = 5
    exr, film = render(tmp_path, PRISM, "--width", W, "--height", H, "--spp", 4, "--spectral",
                       "--spectral-bin", bin_nm, name="spectral")
    components, spec = read_spectral_image_Fichet2021(str(exr), additional_data=True)
    assert spec.is_emissive and not spec.is_polarised
    wavelengths, values = components["S0"]
    assert np.allclose(wavelengths, np.arange(360 + bin_nm / 2, 830, bin_nm))
    assert values.shape == (H, W, len(wavelengths))
    # XYZ of the binned spectra: each bin's mean radiance times the CMFs integrated
    # over the bin (colour-science's 1 nm table), over ∫ȳ — snell's normalisation.
    cmfs = CMFS.copy().align(colour.SpectralShape(360, 830, 1))
    grid = cmfs.wavelengths
    table = cmfs.values
    # 1 nm samples on 360..830 integrated by the trapezoid rule, per bin
    per_bin = np.zeros((len(wavelengths), 3))
    for k, centre in enumerate(wavelengths):
        lo, hi = centre - bin_nm / 2, centre + bin_nm / 2
        x = np.linspace(lo, hi, 101)
        per_bin[k] = [np.trapezoid(np.interp(x, grid, table[:, c]), x) for c in range(3)]
    y_integral = np.trapezoid(table[:, 1], grid)
    xyz = values.astype(np.float64) @ per_bin / y_integral
    want = np.array(film["xyz"]).reshape(H, W, 3)
    # Per pixel the two differ by the CMFs' variation within a bin at the pixel's few
    # sampled wavelengths; over the image that averages out.
    peak = want[..., 1].max()
    per_pixel = np.abs(xyz - want).max() / peak
    mean = np.abs(xyz.mean(axis=(0, 1)) - want.mean(axis=(0, 1))).max() / want[..., 1].mean()
    report(f"Fichet spectra ({bin_nm} nm bins) integrate to the film's XYZ: image mean within {mean:.1e}, "
           f"every pixel within {per_pixel:.1e} of the peak Y")
    assert mean < 2e-3 and per_pixel < 5e-2
    # The RGB channels stay the colour.
    _, pixels, _ = read_exr(exr)
    assert np.array_equal(pixels, np.array(film["rgba"], dtype=np.float32).reshape(H, W, 4))


def all_layers(tmp_path):
    return render(tmp_path, PRISM, "--width", W, "--height", H, "--spp", 4, "--aov", "all", "--cryptomatte",
                  "--spectral", name="layers")


def test_oiiotool_lists_every_pass(tmp_path):
    tool = shutil.which("oiiotool")
    assert tool, "oiiotool (Debian package openimageio-tools) is missing; tests/run.sh installs it"
    exr, _ = all_layers(tmp_path)
    out = subprocess.run([tool, "--info", "-v", str(exr)], capture_output=True, text=True, check=True).stdout
    listed = out.split("channel list:")[1].split("\n")[0]
    # (Names are comma-separated there, and Fichet's names hold a comma themselves.)
    names = [c.strip() for c in listed.split(",")]
    for name in ["R", "G", "B", "A", *PASSES, "CryptoObject00.R", "CryptoMaterial02.A"]:
        assert name in names, f"oiiotool does not list {name}: {listed}"
    assert " S0.365,00nm," in listed and " S0.825,00nm," in listed, listed
    assert "cryptomatte/" in out and "colorInteropID" in out


def test_blender_sees_the_passes_and_reads_the_same_values(tmp_path):
    blender = shutil.which("blender")
    assert blender, "blender (Debian package blender) is missing; tests/run.sh installs it"
    exr, _ = all_layers(tmp_path)
    out = tmp_path / "blender"
    out.mkdir()
    sockets = ["Depth", "P", "N", "Ng", "albedo", "objectId", "coverage", "reflect"]
    script = DATA.parent / "tests" / "reference" / "blender" / "read_passes.py"
    r = subprocess.run([blender, "-b", "--factory-startup", "--python", str(script), "--", str(exr), str(out),
                        str(W), str(H), *sockets], capture_output=True, text=True, timeout=600)
    line = [l for l in r.stdout.splitlines() if l.startswith("SNELL-SOCKETS ")]
    assert line, f"Blender did not run the script:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    seen = json.loads(line[0].split(" ", 1)[1])
    for s in ["Combined", "Alpha", *sockets, "materialId", "refract", "CryptoObject00", "CryptoMaterial00"]:
        assert s in seen, f"Blender shows no {s} socket: {seen}"
    ours = OpenEXR.File(str(exr)).channels()

    def channel(name):
        # The bindings group a layer's R, G, B into one entry named after the layer.
        if name in ours:
            return ours[name].pixels
        layer, c = name.rsplit(".", 1)
        return ours[layer].pixels[..., "RGB".index(c)]
    layer = {"Depth": ["Z"], "objectId": ["objectId.X"], "coverage": ["coverage.X"]}
    for s in sockets:
        names = layer.get(s) or [f"{s}.{c}" for c in ("RGB" if s in ("albedo", "reflect") else "XYZ")]
        want = np.stack([channel(n) for n in names], axis=-1)
        got = OpenEXR.File(str(out / f"{s}.exr")).channels()["RGBA"].pixels[..., : len(names)]
        assert got.shape == want.shape
        assert np.array_equal(got, want), f"{s}: Blender read {np.abs(got - want).max()} away"
    report(f"Blender 3.4 sees {len(seen)} sockets and reads {', '.join(sockets)} bit for bit")


TWO_BALLS = (DATA.parent / "tests" / "data" / "passes" / "two_spheres.toml").read_text()


def cryptomatte_decode(channels, header, layer):
    """Each name's matte, decoded as a Cryptomatte reader does (specification 1.2.0):
    the manifest's hash, as float32 through `uint32_to_float32`, matched against every
    rank's id channel, its coverage summed."""
    keys = [k[: -len("/name")] for k in header if k.startswith("cryptomatte/") and k.endswith("/name")
            and header_text(header, k) == layer]
    assert len(keys) == 1, keys
    key = keys[0]
    assert header_text(header, key + "/hash") == "MurmurHash3_32"
    assert header_text(header, key + "/conversion") == "uint32_to_float32"
    manifest = json.loads(header_text(header, key + "/manifest"))
    ranks = []
    for k in range(3):
        px = channels[f"{layer}{k:02d}"].pixels
        ranks += [(px[..., 0], px[..., 1]), (px[..., 2], px[..., 3])]
    mattes = {}
    for name, hexid in manifest.items():
        h = np.uint32(int(hexid, 16))
        exponent = (h >> np.uint32(23)) & np.uint32(255)
        if exponent == 0 or exponent == 255:
            h = h ^ np.uint32(1 << 23)  # 0 becomes 1 and 255 becomes 254, as the clamp does
        as_float = np.array([h], dtype=np.uint32).view(np.float32)[0]
        mattes[name] = sum(np.where(ids == as_float, cov, 0.0) for ids, cov in ranks)
    return key, manifest, mattes


def test_cryptomatte_decodes_with_an_independent_hash(tmp_path):
    import mmh3

    exr, film = render(tmp_path, TWO_BALLS, "--spp", 16, "--cryptomatte", "--aov", "objectId,materialId,coverage",
                       name="crypto")
    header, _, _ = read_exr(exr)
    channels = OpenEXR.File(str(exr)).channels()
    for layer, names in [("CryptoObject", ["left ball", "sphere1"]), ("CryptoMaterial", ["grey", "red"])]:
        key, manifest, mattes = cryptomatte_decode(channels, header, layer)
        assert key == "cryptomatte/" + f"{mmh3.hash(layer, signed=False):08x}"[:7]
        assert sorted(manifest) == sorted(names)
        for n in names:
            assert int(manifest[n], 16) == mmh3.hash(n, signed=False), n
        # The mattes add up to coverage, and each object's matte is 1 exactly where
        # the id pass says the pixel is wholly that object's.
        coverage = channels["coverage.X"].pixels
        assert np.abs(sum(mattes.values()) - coverage).max() < 1e-6
        ids = channels[("objectId" if layer == "CryptoObject" else "materialId") + ".X"].pixels
        for k, n in enumerate(names):
            whole = (mattes[n] == 1.0)
            assert whole.sum() > 50, n
            assert np.all(ids[whole] == k + 1), n
    report("Cryptomatte: keys, manifests and ids agree with mmh3's MurmurHash3; mattes add up to coverage")


def test_metadata_and_camera_matrices(tmp_path):
    """Every setting that changes pixels is in the header, and the camera matrices
    are right: each hit's world position (the P pass) through worldToNDC lands in its
    own pixel, and through worldToCamera lies at its depth (Z) from the origin."""
    exr, _ = render(tmp_path, TWO_BALLS, "--spp", 4, "--aov", "P,Z", "--filter", "box", "--dispersion",
                    "split", "--dispersion-tolerance", 0.5, "--seed", 7, name="meta")
    header, _, _ = read_exr(exr)
    want = {"snell:spp": 4, "snell:seed": "7", "snell:filter": "box", "snell:dispersion": "split",
            "snell:mode": "classic", "snell:colourSpace": "srgb", "snell:adaptation": "bradford",
            "snell:pixelSampling": "jittered", "snell:alpha": "coverage", "colorInteropID": "lin_rec709_scene"}
    for k, v in want.items():
        got = header[k]
        got = got.decode() if isinstance(got, bytes) else got
        assert got == v, (k, got, v)
    assert abs(header["snell:dispersionTolerance"] - 0.5) < 1e-6
    assert abs(header["fov"] - 40) < 1e-4
    assert header["snell:renderSeconds"] > 0
    date = header_text(header, "capDate")
    assert len(date) == 19 and date[4] == ":" and date[10] == " ", date
    channels = OpenEXR.File(str(exr)).channels()
    p = np.stack([channels[f"P.{c}"].pixels for c in "XYZ"], axis=-1).astype(np.float64)
    z = channels["Z"].pixels.astype(np.float64)
    hit = np.isfinite(z)
    assert hit.sum() > 150
    ones = np.ones(p.shape[:2] + (1,))
    ph = np.concatenate([p, ones], axis=-1)
    to_camera = np.asarray(header["worldToCamera"], dtype=np.float64).reshape(4, 4)
    to_ndc = np.asarray(header["worldToNDC"], dtype=np.float64).reshape(4, 4)
    cam = ph @ to_camera  # Imath: row vectors
    assert np.all(cam[..., 2][hit] < 0), "the camera looks down -z"
    dist = np.linalg.norm(cam[..., :3], axis=-1)
    # A pixel's P and Z are means over its samples, so they agree to the pixel's spread.
    assert np.abs(dist - z)[hit].max() < 0.05 * z[hit].max()
    ndc = ph @ to_ndc
    ndc = ndc[..., :2] / ndc[..., 3:4]
    h, w = z.shape
    ys, xs = np.mgrid[0:h, 0:w]
    centre = np.stack([(xs + 0.5) / w * 2 - 1, 1 - (ys + 0.5) / h * 2], axis=-1)
    # Box filter: a pixel's samples, and so the mean of their positions (on a sphere's
    # convex silhouette, projected), lie inside the pixel: within half a pixel of
    # its centre on each axis.
    off = np.abs(ndc - centre)[hit] * np.array([w / 2, h / 2])
    assert off.max() < 0.5 + 1e-3, off.max()
    report(f"worldToNDC puts each hit's mean position within {off.max():.3f} pixel of its pixel centre")


GREY_SKY = """
background = { rgb = [0.1866, 0.1866, 0.1866] }
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40
resolution = [16, 12]
"""


def test_blender_sees_an_acescg_grey_as_grey(tmp_path):
    """The complaint this fixes: a D65 grey written as ACEScg and read in Blender as
    "Linear ACEScg" came back blue. With Bradford adaptation it comes back grey."""
    blender = shutil.which("blender")
    assert blender, "blender (Debian package blender) is missing; tests/run.sh installs it"
    script = DATA.parent / "tests" / "reference" / "blender" / "read_passes.py"
    spread = {}
    for adapt in ["bradford", "none"]:
        exr, _ = render(tmp_path, GREY_SKY, "--spp", 4, "--colour-space", "acescg", "--adapt", adapt, name=adapt)
        out = tmp_path / f"blender-{adapt}"
        out.mkdir()
        r = subprocess.run([blender, "-b", "--factory-startup", "--python", str(script), "--", str(exr), str(out),
                            "16", "12", "colorspace=Linear ACEScg", "Image"], capture_output=True, text=True,
                           timeout=600)
        assert (out / "Image.exr").exists(), f"Blender wrote nothing:\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
        rgb = OpenEXR.File(str(out / "Image.exr")).channels()["RGBA"].pixels[..., :3].reshape(-1, 3).mean(axis=0)
        spread[adapt] = (rgb.max() - rgb.min()) / rgb.mean()
        report(f"Blender 3.4, Linear ACEScg, --adapt {adapt}: grey 0.1866 reads as {np.round(rgb, 4).tolist()}")
    assert spread["bradford"] < 1e-3, spread
    assert spread["none"] > 5e-2, spread  # the fault it fixes is real
