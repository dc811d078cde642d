//! The colour pipeline, stage by stage, for one spectrum: what the renderer's own
//! integration makes of it in XYZ, and what each output space makes of that XYZ.
//! `snell colour` prints this, so a test that disagrees with a reference can say
//! which stage is wrong (the spectrum, the XYZ integration, or the matrix).

use crate::colour::{Adaptation, ColourSpace};
use crate::sampler::{SampleRng, jitter};
use crate::spectrum::{Spectrum, WavelengthSampler};

/// The stages for one spectrum.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Probe {
    /// XYZ by the 1 nm sum over 360–830 nm: the film's target value.
    pub xyz_1nm: [f64; 3],
    /// XYZ as the renderer estimates it: the mean over `samples` packets drawn by the
    /// render's wavelength sampler (their jitter stratified over the samples, as a
    /// pixel's are) and integrated by `Wavelengths::to_xyz`.
    pub xyz: [f64; 3],
    /// `xyz` in the chosen output space.
    pub rgb: [f64; 3],
    /// `xyz_1nm` in the chosen output space.
    pub rgb_1nm: [f64; 3],
    /// The output space, the white adaptation, and the matrix applied (rows first).
    pub colour_space: &'static str,
    pub adaptation: &'static str,
    pub rgb_from_xyz: [[f64; 3]; 3],
}

/// Probe `spectrum` with `samples` packets from `sampler`, seeded by `seed`.
pub fn probe(
    spectrum: &Spectrum,
    sampler: &WavelengthSampler,
    samples: u32,
    seed: u64,
    space: ColourSpace,
    adapt: Adaptation,
) -> Probe {
    // Stage 1: the 1 nm sum, the reference the sampler estimates
    let xyz_1nm = spectrum.xyz();
    // Stage 2: the renderer's estimator, packet by packet
    let mut xyz = [0.0; 3];
    for s in 0..samples {
        let mut rng = SampleRng::new(seed, 0, s as u64);
        let wl = sampler.sample(jitter(seed, 0, s, samples, rng.uniform()));
        let v = wl.to_xyz(&spectrum.sample(wl));
        for k in 0..3 {
            xyz[k] += v[k] / samples as f64;
        }
    }
    // Stage 3: the output space
    let convert = space.converter_adapted(adapt);
    Probe {
        xyz_1nm,
        xyz,
        rgb: convert(xyz),
        rgb_1nm: convert(xyz_1nm),
        colour_space: space.key(),
        adaptation: adapt.key(),
        rgb_from_xyz: space.rgb_from_xyz_adapted(adapt),
    }
}
