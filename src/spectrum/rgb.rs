//! RGB to spectrum upsampling by spectral primary decomposition (Mallett & Yuksel,
//! EGSR 2019).
//!
//! Three smooth basis reflectances r(λ), g(λ), b(λ) sum to 1 at every wavelength and
//! integrate, under D65 with the CIE 1931 observer, to the linear sRGB primaries. A
//! linear sRGB colour (r, g, b) becomes `r·r(λ) + g·g(λ) + b·b(λ)`, which:
//! - stays in [0, 1] for any reflectance with 0 ≤ r, g, b ≤ 1;
//! - gives back (r, g, b) when lit by D65 and converted to linear sRGB;
//! - is the constant 1 for white, so `rgb = [1, 1, 1]` is a perfect white reflector.
//!
//! The published basis was fitted with a slightly different integration (5 nm
//! tables), so under snell's own 1 nm integration and output matrix it maps to the
//! primaries only within about 1e-3. snell calibrates it once: the weights are
//! `M⁻¹ (r, g, b)`, where column k of M is what basis k comes out as under D65, so the
//! round trip is exact. A reflectance is clamped to [0, 1], which only touches the
//! gamut's corners, by less than 1e-3. Greys stay exactly constant.
//!
//! Emitters and absorption coefficients take any non-negative RGB: the same
//! combination with no upper clamp, so it stays linear in the RGB (and in `scale`).
//! An emitter is that shape times D65 of unit luminance, so `rgb = [1, 1, 1]` emits D65
//! white of luminance 1 and `[3, 0.5, 0.1]` comes out as (3, 0.5, 0.1) in linear sRGB.
//!
//! Scene syntax: `diffuse = { rgb = [0.8, 0.1, 0.1] }`.

use super::tables::parse_embedded_csv;
use super::{Illuminant, Spectrum, illuminant};
use crate::colour::linear_srgb_from_xyz;
use glam::{DMat3, DVec3};
use std::sync::OnceLock;

fn basis() -> &'static [Spectrum; 3] {
    static BASIS: OnceLock<[Spectrum; 3]> = OnceLock::new();
    BASIS.get_or_init(|| {
        let rows = parse_embedded_csv(include_str!("../../data/spectra/rgb_basis_mallett2019.csv"));
        let column = |c: usize| {
            let samples: Vec<(f64, f64)> = rows.iter().map(|r| (r[0], r[c])).collect();
            Spectrum::from_samples(&samples)
        };
        [column(1), column(2), column(3)]
    })
}

/// White and the three basis spectra: the reflectances the wavelength density is
/// chosen on (every RGB reflectance is a combination of the basis).
pub(super) fn test_reflectances() -> &'static [Spectrum; 4] {
    static TESTS: OnceLock<[Spectrum; 4]> = OnceLock::new();
    TESTS.get_or_init(|| {
        let [r, g, b] = basis().clone();
        [Spectrum::Constant(1.0), r, g, b]
    })
}

/// M⁻¹: from a linear sRGB colour to the weights of the basis spectra.
fn weights_from_rgb() -> &'static DMat3 {
    static M: OnceLock<DMat3> = OnceLock::new();
    M.get_or_init(|| {
        let d65 = illuminant(Illuminant::D65);
        let column = |b: &Spectrum| {
            let lit = Spectrum::from_fn(|l| (b.eval(l as f32) * d65.eval(l as f32)) as f64);
            DVec3::from(linear_srgb_from_xyz(lit.xyz()))
        };
        let [r, g, b] = basis();
        DMat3::from_cols(column(r), column(g), column(b)).inverse()
    })
}

/// The three basis spectra r(λ), g(λ), b(λ).
pub fn rgb_basis() -> &'static [Spectrum; 3] {
    basis()
}

/// The weights of the basis spectra for a linear sRGB colour: the reflectance is
/// `Σ w_k basis_k(λ)`, clamped to [0, 1] ([`rgb_reflectance`]).
pub fn rgb_basis_weights(rgb: [f32; 3]) -> [f32; 3] {
    let w = *weights_from_rgb() * DVec3::new(rgb[0] as f64, rgb[1] as f64, rgb[2] as f64);
    [w.x as f32, w.y as f32, w.z as f32]
}

/// `r·r(λ) + g·g(λ) + b·b(λ)` with the calibrated weights, clamped to `[0, max]`.
fn upsample(rgb: [f32; 3], max: f64) -> Spectrum {
    if rgb[0] == rgb[1] && rgb[1] == rgb[2] {
        // The basis sums to one, so greys are exactly constant.
        return Spectrum::Constant(rgb[0].min(max as f32));
    }
    let w = *weights_from_rgb() * DVec3::new(rgb[0] as f64, rgb[1] as f64, rgb[2] as f64);
    let b = basis();
    Spectrum::from_fn(|l| {
        let l = l as f32;
        (w.x * b[0].eval(l) as f64 + w.y * b[1].eval(l) as f64 + w.z * b[2].eval(l) as f64).clamp(0.0, max)
    })
}

/// A reflectance spectrum for a linear sRGB colour: in [0, 1] at every wavelength.
pub fn rgb_reflectance(rgb: [f32; 3]) -> Spectrum {
    upsample(rgb, 1.0)
}

/// A spectrum for any non-negative linear sRGB triple, with no upper bound: an
/// absorption coefficient, or the shape of an emitter. It is linear in the RGB, so
/// `{ rgb = [3, 2, 0.5] }` is three times as strong in the red as `[1, 2/3, 1/6]`.
/// Only values below zero are clamped (at the gamut's corners, by less than 1e-3).
pub fn rgb_unbounded(rgb: [f32; 3]) -> Spectrum {
    upsample(rgb, f64::INFINITY)
}

/// An emission spectrum for a linear sRGB colour: [`rgb_unbounded`] times
/// unit-luminance D65, so its XYZ is the RGB's, at any brightness.
pub fn rgb_illuminant(rgb: [f32; 3]) -> Spectrum {
    let shape = rgb_unbounded(rgb);
    let d65 = illuminant(Illuminant::D65);
    Spectrum::from_fn(|l| (shape.eval(l as f32) * d65.eval(l as f32)) as f64)
}
