//! From CIE XYZ to the output RGB spaces.
//!
//! snell's XYZ is relative to the CIE 1931 2° observer with the normalisation of
//! docs/radiometry.md, and its white is D65. Every output space is a fixed linear map
//! from that XYZ: for the ACES spaces, whose white is not D65, a von Kries adaptation
//! (Bradford by default, CAT02, or none; [`Adaptation`]) comes first, so that a D65
//! neutral stays neutral (docs/radiometry.md#how-white-is-handled). palette has no
//! CAT02 and no ACES white, so the two 3×3 cone matrices are written here from their
//! publications. Values are not clamped: out-of-gamut colours keep their negative
//! components and highlights their values above 1.
//!
//! Linear sRGB uses the XYZ → RGB matrix that IEC 61966-2-1:1999 publishes (to four
//! decimals, as colour-science does). palette's built-in sRGB matrix is a different
//! rounding (up to 2.4e-4 away), so it is not used for output; palette does CIELAB and
//! CIEDE2000 here. The other spaces use the normalised primary matrix derived from
//! their published chromaticities (SMPTE RP 177-1993).

use glam::{DMat3, DVec3};
use palette::Xyz;
use palette::convert::FromColorUnclamped;
use palette::white_point::D65;

/// Chromaticities (x, y) of an RGB space's red, green and blue primaries and white.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chromaticities {
    pub red: [f64; 2],
    pub green: [f64; 2],
    pub blue: [f64; 2],
    pub white: [f64; 2],
}

const D65_XY: [f64; 2] = [0.3127, 0.3290];
/// The ACES white, "approximately D60" (SMPTE ST 2065-1:2012).
const ACES_XY: [f64; 2] = [0.32168, 0.33767];

/// An output colour space, chosen with `--colour-space`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ColourSpace {
    /// Linear sRGB / Rec.709 primaries, D65 white (ITU-R BT.709-6).
    #[default]
    #[value(name = "srgb")]
    LinearSrgb,
    /// Linear Rec.2020 primaries, D65 white (ITU-R BT.2020-2).
    #[value(name = "rec2020")]
    LinearRec2020,
    /// ACEScg: AP1 primaries, ACES white (Academy S-2014-004).
    #[value(name = "acescg")]
    AcesCg,
    /// ACES2065-1: AP0 primaries, ACES white (SMPTE ST 2065-1).
    #[value(name = "aces2065-1")]
    Aces2065_1,
    /// CIE XYZ itself, stored in R, G, B.
    #[value(name = "xyz")]
    Xyz,
}

impl ColourSpace {
    pub const ALL: [ColourSpace; 5] = [
        ColourSpace::LinearSrgb,
        ColourSpace::LinearRec2020,
        ColourSpace::AcesCg,
        ColourSpace::Aces2065_1,
        ColourSpace::Xyz,
    ];

    /// The name `--colour-space` takes.
    pub fn key(self) -> &'static str {
        match self {
            ColourSpace::LinearSrgb => "srgb",
            ColourSpace::LinearRec2020 => "rec2020",
            ColourSpace::AcesCg => "acescg",
            ColourSpace::Aces2065_1 => "aces2065-1",
            ColourSpace::Xyz => "xyz",
        }
    }

    /// A human-readable name, stored in the EXR.
    pub fn description(self) -> &'static str {
        match self {
            ColourSpace::LinearSrgb => "linear sRGB / Rec.709 primaries, D65 white",
            ColourSpace::LinearRec2020 => "linear Rec.2020 primaries, D65 white",
            ColourSpace::AcesCg => "ACEScg (AP1 primaries, ACES white)",
            ColourSpace::Aces2065_1 => "ACES2065-1 (AP0 primaries, ACES white)",
            ColourSpace::Xyz => "CIE 1931 XYZ in R, G, B",
        }
    }

    /// The primaries and white, as the EXR `chromaticities` attribute records them.
    /// For XYZ this is the OpenEXR convention: (1, 0), (0, 1), (0, 0), white (⅓, ⅓).
    pub fn chromaticities(self) -> Chromaticities {
        let c = |red, green, blue, white| Chromaticities {
            red,
            green,
            blue,
            white,
        };
        match self {
            ColourSpace::LinearSrgb => c([0.64, 0.33], [0.30, 0.60], [0.15, 0.06], D65_XY),
            ColourSpace::LinearRec2020 => c([0.708, 0.292], [0.170, 0.797], [0.131, 0.046], D65_XY),
            ColourSpace::AcesCg => c([0.713, 0.293], [0.165, 0.830], [0.128, 0.044], ACES_XY),
            ColourSpace::Aces2065_1 => c([0.7347, 0.2653], [0.0, 1.0], [0.0001, -0.0770], ACES_XY),
            ColourSpace::Xyz => c([1.0, 0.0], [0.0, 1.0], [0.0, 0.0], [1.0 / 3.0, 1.0 / 3.0]),
        }
    }

    /// The matrix taking XYZ to this space's RGB, rows first.
    pub fn rgb_from_xyz(self) -> [[f64; 3]; 3] {
        let m = match self {
            ColourSpace::Xyz => DMat3::IDENTITY,
            ColourSpace::LinearSrgb => DMat3::from_cols_array_2d(&SRGB_FROM_XYZ).transpose(),
            _ => xyz_from_rgb(self.chromaticities()).inverse(),
        };
        let r = m.transpose().to_cols_array_2d();
        [r[0], r[1], r[2]]
    }

    /// A converter for many pixels: the matrix computed once.
    pub fn converter(self) -> impl Fn([f64; 3]) -> [f64; 3] {
        self.converter_adapted(Adaptation::None)
    }

    /// The matrix taking snell's XYZ (D65-relative) to this space's RGB, with the
    /// white adapted from D65 to the space's white by `adapt`. Spaces whose white is
    /// D65 (sRGB, Rec.2020) and XYZ itself are never adapted.
    pub fn rgb_from_xyz_adapted(self, adapt: Adaptation) -> [[f64; 3]; 3] {
        let m = DMat3::from_cols_array_2d(&self.rgb_from_xyz()).transpose();
        let white = self.chromaticities().white;
        let m = match adapt.cone_matrix() {
            Some(cone) if self != ColourSpace::Xyz && white != D65_XY => m * von_kries(cone, D65_XY, white),
            _ => m,
        };
        let r = m.transpose().to_cols_array_2d();
        [r[0], r[1], r[2]]
    }

    /// [`ColourSpace::converter`] with the white adapted by `adapt`.
    pub fn converter_adapted(self, adapt: Adaptation) -> impl Fn([f64; 3]) -> [f64; 3] {
        let m = self.rgb_from_xyz_adapted(adapt);
        move |xyz| std::array::from_fn(|i| m[i][0] * xyz[0] + m[i][1] * xyz[1] + m[i][2] * xyz[2])
    }

    /// The OpenEXR 3.4 `colorInteropID` of the space (the Color Interop Forum's
    /// identifiers for scene-referred linear spaces).
    pub fn interop_id(self) -> &'static str {
        match self {
            ColourSpace::LinearSrgb => "lin_rec709_scene",
            ColourSpace::LinearRec2020 => "lin_rec2020_scene",
            ColourSpace::AcesCg => "lin_ap1_scene",
            ColourSpace::Aces2065_1 => "lin_ap0_scene",
            ColourSpace::Xyz => "lin_ciexyzd65_scene",
        }
    }
}

/// How the white is carried from D65 (the film's) to an output space's own white.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Adaptation {
    /// Keep XYZ as it is: a D65 neutral comes out slightly coloured in ACES spaces.
    None,
    /// The Bradford cone space (Lam 1985), as ACES and ICC use.
    #[default]
    Bradford,
    /// CIECAM02's CAT02 cone space (CIE 159:2004).
    Cat02,
}

impl Adaptation {
    pub fn key(self) -> &'static str {
        match self {
            Adaptation::None => "none",
            Adaptation::Bradford => "bradford",
            Adaptation::Cat02 => "cat02",
        }
    }

    /// XYZ → cone response, rows first (published matrices, data/README.md).
    fn cone_matrix(self) -> Option<DMat3> {
        let rows = match self {
            Adaptation::None => return None,
            Adaptation::Bradford => [
                [0.8951, 0.2664, -0.1614],
                [-0.7502, 1.7135, 0.0367],
                [0.0389, -0.0685, 1.0296],
            ],
            Adaptation::Cat02 => [
                [0.7328, 0.4296, -0.1624],
                [-0.7036, 1.6975, 0.0061],
                [0.0030, 0.0136, 0.9834],
            ],
        };
        Some(DMat3::from_cols_array_2d(&rows).transpose())
    }
}

/// The von Kries transform in the cone space `cone` from white `from` to white `to`
/// (both xy, Y = 1): XYZ → XYZ.
fn von_kries(cone: DMat3, from: [f64; 2], to: [f64; 2]) -> DMat3 {
    let xyz = |[x, y]: [f64; 2]| DVec3::new(x / y, 1.0, (1.0 - x - y) / y);
    let (src, dst) = (cone * xyz(from), cone * xyz(to));
    cone.inverse() * DMat3::from_diagonal(dst / src) * cone
}

/// The normalised primary matrix: RGB → XYZ for primaries and white given as xy,
/// scaled so that RGB (1, 1, 1) is the white with Y = 1 (SMPTE RP 177-1993, §3.3).
pub fn xyz_from_rgb(c: Chromaticities) -> DMat3 {
    let xyz = |[x, y]: [f64; 2]| DVec3::new(x / y, 1.0, (1.0 - x - y) / y);
    let p = DMat3::from_cols(xyz(c.red), xyz(c.green), xyz(c.blue));
    let s = p.inverse() * xyz(c.white);
    DMat3::from_cols(p.x_axis * s.x, p.y_axis * s.y, p.z_axis * s.z)
}

/// IEC 61966-2-1:1999, equation (F.7): linear sRGB from XYZ, rows first.
const SRGB_FROM_XYZ: [[f64; 3]; 3] = [
    [3.2406, -1.5372, -0.4986],
    [-0.9689, 1.8758, 0.0415],
    [0.0557, -0.2040, 1.0570],
];

/// Linear sRGB / Rec.709 from XYZ, unclamped.
#[inline]
pub fn linear_srgb_from_xyz(xyz: [f64; 3]) -> [f64; 3] {
    let m = &SRGB_FROM_XYZ;
    std::array::from_fn(|i| m[i][0] * xyz[0] + m[i][1] * xyz[1] + m[i][2] * xyz[2])
}

/// The sRGB transfer function (IEC 61966-2-1), for 8-bit previews only.
pub fn srgb_encode(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// CIEDE2000 colour difference between two XYZ colours (Y = 1 is the reference
/// white's luminance, D65), through palette's CIELAB.
pub fn delta_e2000(a: [f64; 3], b: [f64; 3]) -> f64 {
    use palette::Lab;
    use palette::color_difference::Ciede2000;
    let lab = |c: [f64; 3]| Lab::<D65, f64>::from_color_unclamped(Xyz::<D65, f64>::new(c[0], c[1], c[2]));
    lab(a).difference(lab(b))
}
