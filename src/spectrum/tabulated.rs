//! Spectra sampled ahead of time at every packet a render can draw.
//!
//! A stratified render draws its packets from a fixed set (one per jitter level), so
//! each scene spectrum can be sampled at all of them once, before tracing. Looking a
//! spectrum up is then one contiguous load of the sampler's lane width (128 bytes at
//! 32 lanes) instead of a gather and a lerp per lane. The values are the same bits
//! sampling gives; a packet from another sampler (or built by hand), or a lookup at
//! another width, falls back to sampling the spectra.

use super::sampled::NO_SAMPLER;
use super::{SampledSpectrum, Spectrum, WavelengthSampler, Wavelengths};
use std::collections::HashMap;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::sync::Arc;

/// A spectrum, or the product of two, tabulated over one sampler's packets.
#[derive(Clone, Debug)]
pub struct Tabulated {
    a: Spectrum,
    b: Spectrum,
    /// The sampler the table was built over, and the values at each of its packets:
    /// `lanes` values per packet, at the sampler's lane width.
    sampler: u32,
    lanes: usize,
    table: Arc<[f32]>,
    /// The product when both are constants: every lane of every packet, looked up
    /// without a call.
    constant: Option<f32>,
}

/// Every packet of `sampler`, its values from `f` in the sampler's lane width, one
/// packet after another.
fn lay_out<T: FromIterator<f32>>(sampler: &WavelengthSampler, f: impl Fn(&Wavelengths) -> SampledSpectrum) -> T {
    let lanes = sampler.lanes();
    sampler
        .packets()
        .iter()
        .flat_map(|wl| f(wl).0.into_iter().take(lanes))
        .collect()
}

/// Packet `index`'s row of a table laid out `lanes` wide, if it is `N` wide.
#[inline(always)]
fn row<const N: usize>(table: &[f32], lanes: usize, index: u32) -> Option<SampledSpectrum<N>> {
    if lanes != N {
        return None;
    }
    let row = table.get(index as usize * N..)?.first_chunk::<N>()?;
    Some(SampledSpectrum(*row))
}

impl Tabulated {
    /// `spectrum` sampled at every packet of `sampler`.
    pub fn new(spectrum: &Spectrum, sampler: &WavelengthSampler) -> Tabulated {
        Tabulated::product(spectrum, &Spectrum::Constant(1.0), sampler)
    }

    /// `a.sample(wl) * b.sample(wl)` at every packet of `sampler`. Constants and
    /// zeros need no table.
    pub fn product(a: &Spectrum, b: &Spectrum, sampler: &WavelengthSampler) -> Tabulated {
        let constant = match (a, b) {
            (Spectrum::Constant(x), Spectrum::Constant(y)) => Some(x * y),
            _ => None,
        };
        let (id, table) = if constant.is_some() || a.is_zero() || b.is_zero() {
            (NO_SAMPLER, Arc::default())
        } else {
            (sampler.id(), lay_out(sampler, |wl| a.sample(wl) * b.sample(wl)))
        };
        Tabulated {
            a: a.clone(),
            b: b.clone(),
            sampler: id,
            lanes: sampler.lanes(),
            table,
            constant,
        }
    }

    /// The values at `wl`, in `N` lanes.
    #[inline(always)]
    pub fn get<const N: usize>(&self, wl: &Wavelengths) -> SampledSpectrum<N> {
        if let Some(c) = self.constant {
            return SampledSpectrum::splat(c);
        }
        let tabulated = || row::<N>(&self.table, self.lanes, wl.index);
        match (wl.sampler == self.sampler && self.sampler != NO_SAMPLER)
            .then(tabulated)
            .flatten()
        {
            Some(v) => v,
            None => self.a.sample_in(wl) * self.b.sample_in(wl),
        }
    }

    pub fn is_zero(&self) -> bool {
        self.a.is_zero() || self.b.is_zero()
    }
}

/// Tables over one sampler, each built once per distinct spectrum or product and
/// shared after: a scene's materials often repeat their spectra (an NFF file repeats
/// its `f` lines; rings has 842 materials and 8 distinct ones), and a table per
/// material would multiply both the tabulating and the memory the shading reads.
pub struct Tables<'s> {
    sampler: &'s WavelengthSampler,
    /// The tables built so far, by a hash of their two spectra's bits.
    built: HashMap<u64, Vec<Tabulated>>,
    /// The same tables by the identity of their two spectra: a constant's bits, or
    /// the address of a dense one's shared table. Materials that share their
    /// spectra (an NFF file's repeated `f` lines; lattice has 8,282 of four kinds)
    /// then find their tables without hashing 471 values each. Each entry holds
    /// its two spectra, so that no address it is keyed by is freed and reused
    /// while the map lives (a table found by value holds the first equal
    /// spectra, not these).
    shared: HashMap<(SpectrumId, SpectrumId), ([Spectrum; 2], Tabulated)>,
}

/// A spectrum's identity: a constant's bits, or a dense table's address.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum SpectrumId {
    Constant(u32),
    Dense(usize),
}

impl SpectrumId {
    fn of(s: &Spectrum) -> SpectrumId {
        match s {
            Spectrum::Constant(c) => SpectrumId::Constant(c.to_bits()),
            Spectrum::Dense(t) => SpectrumId::Dense(Arc::as_ptr(t) as usize),
        }
    }
}

/// A hash of a spectrum's bits.
fn hash_spectrum(s: &Spectrum, h: &mut DefaultHasher) {
    match s {
        Spectrum::Constant(c) => (0u8, c.to_bits()).hash(h),
        Spectrum::Dense(t) => {
            1u8.hash(h);
            // One write of all the bytes: a write per value cost 20 instructions each.
            h.write(bytemuck::cast_slice(&t.values));
        }
    }
}

impl<'s> Tables<'s> {
    pub fn new(sampler: &'s WavelengthSampler) -> Tables<'s> {
        Tables {
            sampler,
            built: HashMap::new(),
            shared: HashMap::new(),
        }
    }

    /// [`Tabulated::product`], shared with any earlier one of the same spectra.
    pub fn product(&mut self, a: &Spectrum, b: &Spectrum) -> Tabulated {
        let id = (SpectrumId::of(a), SpectrumId::of(b));
        if let Some((_, t)) = self.shared.get(&id) {
            return t.clone();
        }
        let t = self.product_by_value(a, b);
        self.shared.insert(id, ([a.clone(), b.clone()], t.clone()));
        t
    }

    /// [`Tables::product`] found by the spectra's values.
    fn product_by_value(&mut self, a: &Spectrum, b: &Spectrum) -> Tabulated {
        let mut h = DefaultHasher::new();
        hash_spectrum(a, &mut h);
        hash_spectrum(b, &mut h);
        let same = self.built.entry(h.finish()).or_default();
        if let Some(t) = same.iter().find(|t| t.a == *a && t.b == *b) {
            return t.clone();
        }
        let t = Tabulated::product(a, b, self.sampler);
        same.push(t.clone());
        t
    }

    /// [`Tabulated::new`], shared with any earlier one of the same spectrum.
    pub fn of(&mut self, s: &Spectrum) -> Tabulated {
        self.product(s, &Spectrum::Constant(1.0))
    }
}

/// An index of refraction tabulated the same way: n at every lane of every packet,
/// computed once (a Sellmeier index costs a square root and three divisions in f64
/// per wavelength), with the same values `Ior::eval` gives.
#[derive(Clone, Debug)]
pub struct TabulatedIor {
    ior: crate::ior::Ior,
    sampler: u32,
    lanes: usize,
    table: Box<[f32]>,
}

impl TabulatedIor {
    pub fn new(ior: &crate::ior::Ior, sampler: &WavelengthSampler) -> TabulatedIor {
        let (id, table) = if ior.is_dispersive() {
            let lanes = |wl: &Wavelengths| SampledSpectrum::from_fn(|i| ior.eval(wl.lambda[i]));
            (sampler.id(), lay_out::<Box<[f32]>>(sampler, lanes))
        } else {
            (NO_SAMPLER, Box::default())
        };
        TabulatedIor {
            ior: ior.clone(),
            sampler: id,
            lanes: sampler.lanes(),
            table,
        }
    }

    /// n at every lane of `wl`, in `N` lanes.
    #[inline]
    pub fn get<const N: usize>(&self, wl: &Wavelengths) -> SampledSpectrum<N> {
        let tabulated = || row::<N>(&self.table, self.lanes, wl.index);
        match &self.ior {
            crate::ior::Ior::Constant(n) => SampledSpectrum::splat(*n),
            ior => match (wl.sampler == self.sampler && self.sampler != NO_SAMPLER)
                .then(tabulated)
                .flatten()
            {
                Some(v) => v,
                None => SampledSpectrum::from_fn(|i| ior.eval(wl.lambda[i])),
            },
        }
    }

    pub fn is_dispersive(&self) -> bool {
        self.ior.is_dispersive()
    }

    /// n, when it is the same at every wavelength.
    #[inline]
    pub fn constant(&self) -> Option<f32> {
        match self.ior {
            crate::ior::Ior::Constant(n) => Some(n),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::WavelengthSampling;

    #[test]
    fn equal_spectra_share_one_table_that_samples_alike() {
        let sampler = WavelengthSampler::new(WavelengthSampling::Stratified, 32, None);
        let mut tables = Tables::new(&sampler);
        let ramp = |top: f64| Spectrum::from_samples(&[(400.0, 0.2), (700.0, top)]);
        // Equal spectra in separate allocations, and one that differs.
        let (a, a_again, b) = (ramp(0.9), ramp(0.9), ramp(0.8));
        let (x, y, z) = (tables.of(&a), tables.of(&a_again), tables.of(&b));
        assert!(Arc::ptr_eq(&x.table, &y.table));
        assert!(!Arc::ptr_eq(&x.table, &z.table));
        // A product is keyed by both factors.
        let p = tables.product(&a, &b);
        assert!(!Arc::ptr_eq(&p.table, &x.table) && !Arc::ptr_eq(&p.table, &z.table));
        // Found again by the identity of the spectra (a shared dense table, a
        // constant's bits) and by their values, in either order of asking.
        assert!(Arc::ptr_eq(&tables.product(&a.clone(), &b.clone()).table, &p.table));
        assert!(Arc::ptr_eq(&tables.product(&a_again, &ramp(0.8)).table, &p.table));
        let (one, half) = (Spectrum::Constant(1.0), Spectrum::Constant(0.5));
        assert!(Arc::ptr_eq(&tables.product(&a, &one).table, &x.table));
        assert!(!Arc::ptr_eq(&tables.product(&a, &half).table, &x.table));
        for wl in sampler.packets() {
            assert_eq!(x.get::<32>(wl).0, a.sample(wl).0);
            assert_eq!(z.get::<32>(wl).0, b.sample(wl).0);
            assert_eq!(p.get::<32>(wl).0, (a.sample(wl) * b.sample(wl)).0);
        }
    }
}
