//! Spectra sampled ahead of time at every packet a render can draw.
//!
//! A stratified render draws its packets from a fixed set (one per jitter level), so
//! each scene spectrum can be sampled at all of them once, before tracing. Looking a
//! spectrum up is then one contiguous 128-byte load instead of a gather and a lerp
//! per lane. The values are the same bits sampling gives; a packet from another
//! sampler (or built by hand) falls back to sampling the spectra.

use super::sampled::NO_SAMPLER;
use super::{SampledSpectrum, Spectrum, WavelengthSampler, Wavelengths};

/// A spectrum, or the product of two, tabulated over one sampler's packets.
#[derive(Clone, Debug)]
pub struct Tabulated {
    a: Spectrum,
    b: Spectrum,
    /// The sampler the table was built over, and the values at each of its packets.
    sampler: u32,
    table: Box<[SampledSpectrum]>,
}

impl Tabulated {
    /// `spectrum` sampled at every packet of `sampler`.
    pub fn new(spectrum: &Spectrum, sampler: &WavelengthSampler) -> Tabulated {
        Tabulated::product(spectrum, &Spectrum::Constant(1.0), sampler)
    }

    /// `a.sample(wl) * b.sample(wl)` at every packet of `sampler`. Constants and
    /// zeros need no table.
    pub fn product(a: &Spectrum, b: &Spectrum, sampler: &WavelengthSampler) -> Tabulated {
        let constant = matches!((a, b), (Spectrum::Constant(_), Spectrum::Constant(_)));
        let (sampler, table) = if constant || a.is_zero() || b.is_zero() {
            (NO_SAMPLER, Box::default())
        } else {
            let table = sampler.packets().iter().map(|wl| a.sample(wl) * b.sample(wl)).collect();
            (sampler.id(), table)
        };
        Tabulated {
            a: a.clone(),
            b: b.clone(),
            sampler,
            table,
        }
    }

    #[inline]
    pub fn get(&self, wl: &Wavelengths) -> SampledSpectrum {
        if wl.sampler == self.sampler && self.sampler != NO_SAMPLER {
            self.table[wl.index as usize]
        } else {
            self.a.sample(wl) * self.b.sample(wl)
        }
    }

    pub fn is_zero(&self) -> bool {
        self.a.is_zero() || self.b.is_zero()
    }
}

/// An index of refraction tabulated the same way: n at every lane of every packet,
/// computed once (a Sellmeier index costs a square root and three divisions in f64
/// per wavelength), with the same values `Ior::eval` gives.
#[derive(Clone, Debug)]
pub struct TabulatedIor {
    ior: crate::ior::Ior,
    sampler: u32,
    table: Box<[SampledSpectrum]>,
}

impl TabulatedIor {
    pub fn new(ior: &crate::ior::Ior, sampler: &WavelengthSampler) -> TabulatedIor {
        let (id, table) = if ior.is_dispersive() {
            let lanes = |wl: &Wavelengths| SampledSpectrum::from_fn(|i| ior.eval(wl.lambda[i]));
            (sampler.id(), sampler.packets().iter().map(lanes).collect())
        } else {
            (NO_SAMPLER, Box::default())
        };
        TabulatedIor {
            ior: ior.clone(),
            sampler: id,
            table,
        }
    }

    /// n at every lane of `wl`.
    #[inline]
    pub fn get(&self, wl: &Wavelengths) -> SampledSpectrum {
        match &self.ior {
            crate::ior::Ior::Constant(n) => SampledSpectrum::splat(*n),
            _ if wl.sampler == self.sampler && self.sampler != NO_SAMPLER => self.table[wl.index as usize],
            ior => SampledSpectrum::from_fn(|i| ior.eval(wl.lambda[i])),
        }
    }

    pub fn is_dispersive(&self) -> bool {
        self.ior.is_dispersive()
    }
}
