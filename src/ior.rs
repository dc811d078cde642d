//! Index of refraction as a function of wavelength.
//!
//! Models (λ in µm inside the formulas, nm at the interface of this module):
//! - constant: `ior = 1.5`;
//! - Cauchy: `n = A + B/λ² + C/λ⁴`, `ior = { cauchy = [1.5046, 0.00420] }`;
//! - Sellmeier: `n² − 1 = Σ Bᵢ λ² / (λ² − Cᵢ)`,
//!   `ior = { sellmeier = { b = [...], c = [...] } }` (Cᵢ in µm²);
//! - tabulated: `ior = { samples = [[400, 1.53], [700, 1.51]] }` (nm, n), linear between;
//! - the Abbe form artists know, `ior = { abbe = { nd = 1.5168, vd = 64.17 } }`: the
//!   two-term Cauchy law `A + B/λ²` through n_d with the given V_d, as glTF's
//!   KHR_materials_dispersion defines it;
//! - a named glass from data/glass/catalogue.toml: `ior = "N-BK7"`.

use crate::spectrum::interpolate_linear;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// A refractive index model.
#[derive(Clone, Debug, PartialEq)]
pub enum Ior {
    Constant(f32),
    /// Coefficients A, B (µm²), C (µm⁴).
    Cauchy([f64; 3]),
    /// Pairs (Bᵢ, Cᵢ) with Cᵢ in µm².
    Sellmeier(Vec<(f64, f64)>),
    /// `(nm, n)` samples sorted by wavelength.
    Tabulated(Vec<(f64, f64)>),
}

/// Wavelengths of the Fraunhofer d, F and C lines in nm, for Abbe numbers.
pub const LAMBDA_D: f64 = 587.5618;
pub const LAMBDA_F: f64 = 486.1327;
pub const LAMBDA_C: f64 = 656.2725;

impl Ior {
    /// The two-term Cauchy law with index `nd` at the d line and Abbe number `vd`:
    /// `B = (n_d − 1) / (V_d (λ_F⁻² − λ_C⁻²))`, `A = n_d − B/λ_d²` (λ in µm).
    pub fn from_abbe(nd: f64, vd: f64) -> Ior {
        let inv2 = |l: f64| 1.0 / (l * 1e-3 * l * 1e-3);
        let b = (nd - 1.0) / (vd * (inv2(LAMBDA_F) - inv2(LAMBDA_C)));
        Ior::Cauchy([nd - b * inv2(LAMBDA_D), b, 0.0])
    }

    /// n at `lambda_nm`.
    #[inline]
    pub fn eval(&self, lambda_nm: f32) -> f32 {
        match self {
            Ior::Constant(n) => *n,
            _ => self.eval_f64(lambda_nm as f64) as f32,
        }
    }

    /// n at `lambda_nm`, in double precision.
    pub fn eval_f64(&self, lambda_nm: f64) -> f64 {
        let l = lambda_nm * 1e-3;
        let l2 = l * l;
        match self {
            Ior::Constant(n) => *n as f64,
            Ior::Cauchy([a, b, c]) => a + b / l2 + c / (l2 * l2),
            Ior::Sellmeier(terms) => (1.0 + terms.iter().map(|(b, c)| b * l2 / (l2 - c)).sum::<f64>()).sqrt(),
            Ior::Tabulated(samples) => interpolate_linear(samples, lambda_nm),
        }
    }

    /// True when n varies with wavelength, so refraction must split a packet.
    pub fn is_dispersive(&self) -> bool {
        !matches!(self, Ior::Constant(_))
    }

    /// Abbe number V_d = (n_d − 1) / (n_F − n_C).
    pub fn abbe_number(&self) -> f64 {
        (self.eval_f64(LAMBDA_D) - 1.0) / (self.eval_f64(LAMBDA_F) - self.eval_f64(LAMBDA_C))
    }

    /// The smallest n over the visible range (for validation).
    ///
    /// NaN if n is not a finite number somewhere in the range: a Sellmeier model
    /// whose n² goes negative, or one with a pole (λ² = Cᵢ) in it. Sampled every
    /// 0.25 nm, and at each pole, in the f32 the renderer evaluates n in.
    pub fn min_visible(&self) -> f64 {
        if let Ior::Sellmeier(terms) = self {
            let in_range = |c: f64| c > 0.0 && (0.36..=0.83).contains(&c.sqrt());
            if terms.iter().any(|(b, c)| *b != 0.0 && in_range(*c)) {
                return f64::NAN;
            }
        }
        let mut min = f64::INFINITY;
        for i in 0..=(470 * 4) {
            let n = self.eval(360.0 + i as f32 * 0.25) as f64;
            if !n.is_finite() {
                return f64::NAN;
            }
            min = min.min(n);
        }
        min
    }
}

/// One entry of the glass catalogue.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CatalogueEntry {
    pub source: String,
    pub sellmeier: SellmeierCoefficients,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SellmeierCoefficients {
    pub b: Vec<f64>,
    pub c: Vec<f64>,
}

impl SellmeierCoefficients {
    pub fn to_ior(&self) -> Option<Ior> {
        (self.b.len() == self.c.len() && !self.b.is_empty())
            .then(|| Ior::Sellmeier(self.b.iter().copied().zip(self.c.iter().copied()).collect()))
    }
}

/// The embedded glass catalogue, by name.
pub fn catalogue() -> &'static BTreeMap<String, CatalogueEntry> {
    static CAT: OnceLock<BTreeMap<String, CatalogueEntry>> = OnceLock::new();
    CAT.get_or_init(|| {
        toml::from_str(include_str!("../data/glass/catalogue.toml")).expect("data/glass/catalogue.toml is valid")
    })
}

/// A named glass from the catalogue.
pub fn named_glass(name: &str) -> Option<Ior> {
    catalogue().get(name).and_then(|e| e.sellmeier.to_ior())
}
