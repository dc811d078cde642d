//! Spectra: continuous spectral functions of wavelength, and the sampled packets that
//! carry radiance through the renderer.
//!
//! Every colour in a scene becomes a [`Spectrum`] when the scene is loaded. A
//! spectrum is either a constant or a dense table at 1 nm over the visible range
//! [`LAMBDA_MIN`, `LAMBDA_MAX`], so evaluating it at any wavelength costs one linear
//! interpolation, whatever it was made from (RGB, a CIE illuminant, a blackbody, or
//! tabulated samples). Wavelengths are in nanometres throughout.

mod blackbody;
mod density;
mod interpolate;
mod rgb;
mod sampled;
mod tables;
mod tabulated;

pub use blackbody::planck;
pub use density::{Emitters, SCENE_WEIGHTS, WavelengthDensity};
pub(crate) use interpolate::linear as interpolate_linear;
pub use rgb::{rgb_basis, rgb_basis_weights, rgb_illuminant, rgb_reflectance, rgb_unbounded};
pub use sampled::{
    JITTER_LEVELS, LANE_WIDTHS, MAX_WAVELENGTHS, SampledSpectrum, WavelengthSampler, WavelengthSampling, Wavelengths,
    cmf_at, lane_width,
};
pub use tables::{Illuminant, cie_cmf, cie_y_integral, illuminant};
pub use tabulated::{Tables, Tabulated, TabulatedIor};

use std::sync::Arc;

/// Shortest wavelength carried, in nm.
pub const LAMBDA_MIN: f32 = 360.0;
/// Longest wavelength carried, in nm.
pub const LAMBDA_MAX: f32 = 830.0;
/// Number of 1 nm samples in a dense table (360..=830).
pub const DENSE_LEN: usize = (LAMBDA_MAX - LAMBDA_MIN) as usize + 1;

/// A spectral function of wavelength, ready to be sampled.
#[derive(Clone, Debug, PartialEq)]
pub enum Spectrum {
    /// The same value at every wavelength.
    Constant(f32),
    /// Values at 1 nm steps from 360 to 830 nm, linearly interpolated between.
    Dense(Arc<DenseTable>),
}

/// A 1 nm table with its extremes, so that `is_zero` and `max_value` cost nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseTable {
    values: [f32; DENSE_LEN],
    min: f32,
    max: f32,
}

impl DenseTable {
    fn new(values: [f32; DENSE_LEN]) -> DenseTable {
        let min = values.iter().copied().fold(f32::INFINITY, f32::min);
        let max = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        DenseTable { values, min, max }
    }
}

impl Spectrum {
    /// The zero spectrum.
    pub const ZERO: Spectrum = Spectrum::Constant(0.0);

    /// A dense spectrum from any function of wavelength (nm), sampled at 1 nm.
    pub fn from_fn(f: impl Fn(f64) -> f64) -> Spectrum {
        let mut table = [0.0f32; DENSE_LEN];
        for (i, v) in table.iter_mut().enumerate() {
            *v = f(LAMBDA_MIN as f64 + i as f64) as f32;
        }
        Spectrum::Dense(Arc::new(DenseTable::new(table)))
    }

    /// A dense spectrum from tabulated `(nm, value)` samples, sorted by wavelength:
    /// Sprague-interpolated at a uniform step, linear otherwise, the end values held
    /// outside ([`interpolate`]). Samples are never negative, and where Sprague's
    /// quintic overshoots below zero next to a sharp line, it is clamped to zero.
    pub fn from_samples(samples: &[(f64, f64)]) -> Spectrum {
        let f = interpolate::Interpolant::new(samples);
        Spectrum::from_fn(|lambda| f.eval(lambda).max(0.0))
    }

    /// A dense spectrum from sorted `(nm, value)` samples, linear between them and
    /// holding the end values outside: how the CIE illuminant tables are read
    /// (CIE 015 recommends linear interpolation for the D series, and colour-science
    /// reads every illuminant that way).
    pub fn from_samples_linear(samples: &[(f64, f64)]) -> Spectrum {
        Spectrum::from_fn(|lambda| interpolate::linear(samples, lambda))
    }

    /// The value at `lambda` nm.
    #[inline]
    pub fn eval(&self, lambda: f32) -> f32 {
        match self {
            Spectrum::Constant(c) => *c,
            Spectrum::Dense(t) => {
                let table = &t.values;
                let x = (lambda - LAMBDA_MIN).clamp(0.0, (DENSE_LEN - 1) as f32);
                let i = (x as usize).min(DENSE_LEN - 2);
                let f = x - i as f32;
                table[i] * (1.0 - f) + table[i + 1] * f
            }
        }
    }

    /// The values at each wavelength of a packet.
    #[inline]
    pub fn sample(&self, wl: &Wavelengths) -> SampledSpectrum {
        self.sample_in(wl)
    }

    /// [`Spectrum::sample`] in `N` lanes (lanes past the packet's are zero, except
    /// for a constant).
    #[inline]
    pub fn sample_in<const N: usize>(&self, wl: &Wavelengths) -> SampledSpectrum<N> {
        match self {
            Spectrum::Constant(c) => SampledSpectrum::splat(*c),
            Spectrum::Dense(t) => {
                let mut out = SampledSpectrum::ZERO;
                for i in 0..wl.n.min(N) {
                    let c = wl.cell[i] as usize;
                    let f = wl.frac[i];
                    out.0[i] = t.values[c] * (1.0 - f) + t.values[c + 1] * f;
                }
                out
            }
        }
    }

    /// True when the spectrum is zero everywhere, so terms it scales can be skipped.
    pub fn is_zero(&self) -> bool {
        match self {
            Spectrum::Constant(c) => *c == 0.0,
            Spectrum::Dense(t) => t.min == 0.0 && t.max == 0.0,
        }
    }

    /// The largest value over the visible range.
    pub fn max_value(&self) -> f32 {
        match self {
            Spectrum::Constant(c) => *c,
            Spectrum::Dense(t) => t.max,
        }
    }

    /// The smallest value over the visible range.
    pub fn min_value(&self) -> f32 {
        match self {
            Spectrum::Constant(c) => *c,
            Spectrum::Dense(t) => t.min,
        }
    }

    /// The sum of spectra (zero for none).
    pub fn sum<'a>(spectra: impl Iterator<Item = &'a Spectrum> + Clone) -> Spectrum {
        let all: Vec<&Spectrum> = spectra.filter(|s| !s.is_zero()).collect();
        if let Some(c) = all.iter().try_fold(0.0, |acc, s| match s {
            Spectrum::Constant(c) => Some(acc + c),
            Spectrum::Dense(_) => None,
        }) {
            return Spectrum::Constant(c);
        }
        Spectrum::from_fn(|l| all.iter().map(|s| s.eval(l as f32) as f64).sum())
    }

    /// This spectrum multiplied by `k`.
    pub fn scaled(&self, k: f32) -> Spectrum {
        match self {
            Spectrum::Constant(c) => Spectrum::Constant(c * k),
            Spectrum::Dense(t) => Spectrum::Dense(Arc::new(DenseTable::new(t.values.map(|v| v * k)))),
        }
    }

    /// X, Y, Z by the 1 nm sum over 360–830 nm, normalised by `∫ ȳ dλ` so that a
    /// constant spectrum of 1 has Y = 1 (docs/radiometry.md): the value the film's
    /// estimators converge to.
    pub fn xyz(&self) -> [f64; 3] {
        let mut xyz = [0.0; 3];
        for (i, c) in cie_cmf().iter().enumerate() {
            let v = self.eval(LAMBDA_MIN + i as f32) as f64;
            for k in 0..3 {
                xyz[k] += v * c[k];
            }
        }
        xyz.map(|v| v / cie_y_integral())
    }

    /// Y of [`Spectrum::xyz`].
    pub fn luminance(&self) -> f64 {
        self.xyz()[1]
    }
}
