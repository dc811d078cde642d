//! The published tables snell embeds: the CIE 1931 2° colour-matching functions at
//! 1 nm and the CIE illuminants (D65, D50, A, F1–F12, the LED series). The CSV files live in data/ with their
//! sources (data/README.md) and are compiled into the binary.

use super::{DENSE_LEN, LAMBDA_MIN, Spectrum};
use std::sync::OnceLock;

/// A named CIE illuminant: daylight, tungsten, the twelve fluorescent lamps and the
/// nine LED sources of CIE 015:2018.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize)]
pub enum Illuminant {
    D65,
    D50,
    A,
    F1,
    F2,
    F3,
    F4,
    F5,
    F6,
    F7,
    F8,
    F9,
    F10,
    F11,
    F12,
    #[serde(rename = "LED-B1")]
    LedB1,
    #[serde(rename = "LED-B2")]
    LedB2,
    #[serde(rename = "LED-B3")]
    LedB3,
    #[serde(rename = "LED-B4")]
    LedB4,
    #[serde(rename = "LED-B5")]
    LedB5,
    #[serde(rename = "LED-BH1")]
    LedBh1,
    #[serde(rename = "LED-RGB1")]
    LedRgb1,
    #[serde(rename = "LED-V1")]
    LedV1,
    #[serde(rename = "LED-V2")]
    LedV2,
}

const F_SERIES: &str = include_str!("../../data/spectra/illuminants_cie_f.csv");
const LED_SERIES: &str = include_str!("../../data/spectra/illuminants_cie_led.csv");

impl Illuminant {
    /// Every illuminant snell knows, for error messages and tests.
    pub const ALL: [Illuminant; 24] = {
        use Illuminant::*;
        [
            D65, D50, A, F1, F2, F3, F4, F5, F6, F7, F8, F9, F10, F11, F12, LedB1, LedB2, LedB3, LedB4, LedB5, LedBh1,
            LedRgb1, LedV1, LedV2,
        ]
    };

    /// The name a scene file uses: `D65`, `F11`, `LED-B1`.
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 24] = [
            "D65", "D50", "A", "F1", "F2", "F3", "F4", "F5", "F6", "F7", "F8", "F9", "F10", "F11", "F12", "LED-B1",
            "LED-B2", "LED-B3", "LED-B4", "LED-B5", "LED-BH1", "LED-RGB1", "LED-V1", "LED-V2",
        ];
        NAMES[self.index()]
    }

    fn index(self) -> usize {
        Illuminant::ALL.iter().position(|i| *i == self).unwrap_or(0)
    }

    /// The embedded table and the column of this illuminant in it.
    fn table(self) -> (&'static str, usize) {
        match self {
            Illuminant::D65 => (include_str!("../../data/spectra/illuminant_D65.csv"), 1),
            Illuminant::D50 => (include_str!("../../data/spectra/illuminant_D50.csv"), 1),
            Illuminant::A => (include_str!("../../data/spectra/illuminant_A.csv"), 1),
            f if self.index() <= Illuminant::F12.index() => (F_SERIES, f.index() - Illuminant::F1.index() + 1),
            led => (LED_SERIES, led.index() - Illuminant::LedB1.index() + 1),
        }
    }
}

/// Parse an embedded CSV: `#` comment lines, one header line, then numeric rows.
pub(crate) fn parse_embedded_csv(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse::<f64>().expect("embedded table is numeric"))
                .collect()
        })
        .collect()
}

/// The CIE 1931 2° colour-matching functions x̄, ȳ, z̄ at 1 nm, 360..=830 nm.
pub fn cie_cmf() -> &'static [[f64; 3]; DENSE_LEN] {
    static CMF: OnceLock<[[f64; 3]; DENSE_LEN]> = OnceLock::new();
    CMF.get_or_init(|| {
        let rows = parse_embedded_csv(include_str!("../../data/cie/cie1931_2deg_1nm.csv"));
        let mut out = [[0.0; 3]; DENSE_LEN];
        for row in rows {
            let i = (row[0] - LAMBDA_MIN as f64).round() as usize;
            out[i] = [row[1], row[2], row[3]];
        }
        out
    })
}

/// `∫ ȳ(λ) dλ` over 360–830 nm, as the 1 nm sum the CIE prescribes (≈ 106.857 nm).
pub fn cie_y_integral() -> f64 {
    static Y: OnceLock<f64> = OnceLock::new();
    *Y.get_or_init(|| cie_cmf().iter().map(|c| c[1]).sum())
}

/// The relative spectral power of a CIE illuminant, normalised to unit luminance;
/// linear between the table's 5 nm samples ([`Spectrum::from_samples_linear`]).
pub fn illuminant(which: Illuminant) -> &'static Spectrum {
    static CACHE: OnceLock<Vec<Spectrum>> = OnceLock::new();
    let all = CACHE.get_or_init(|| {
        Illuminant::ALL
            .iter()
            .map(|ill| {
                let (csv, column) = ill.table();
                let rows = parse_embedded_csv(csv);
                let samples: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[column])).collect();
                let s = Spectrum::from_samples_linear(&samples);
                let y = s.luminance();
                s.scaled((1.0 / y) as f32)
            })
            .collect()
    });
    &all[which.index()]
}
