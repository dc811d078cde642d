//! Where in the spectrum a scene's light is: the density that wavelengths are drawn
//! from (docs/spectral-sampling.md).
//!
//! Every pixel's colour is `∫ L(λ) cmf(λ) dλ`, and L is an emitter's spectrum times
//! smooth reflectances, so much of the integrand's shape is known before tracing: the
//! emitters' spectra, weighted by the colour-matching functions. For a fluorescent tube
//! that shape is a few mercury and rare-earth lines, which a uniform draw rarely hits.
//!
//! The density is a *defensive mixture* (Hesterberg 1995) of the scene's shape and the
//! uniform density over 360–830 nm:
//!
//! `p(λ) = α p_scene(λ) + (1 − α) / 470 nm`,
//! `p_scene ∝ Σ_j √(E_j(λ) c(λ)) / ∫ √(E_j c)`, `c = x̄ + ȳ + z̄`,
//!
//! over the distinct emitter spectra E_j (light intensities and ambients, emissive
//! materials, the background), each carrying the same weight whatever its brightness.
//! - The uniform part bounds every sample's weight by `1 / (1 − α)` times the uniform
//!   one, so no wavelength is starved: light that a reflectance or an absorbing medium
//!   moves away from the emitters' lines is still found. A one-sample MIS with the
//!   balance heuristic over the same two densities is the same estimator; a mixture
//!   is one density with one inverse CDF, so the stratified lattice spans both parts.
//! - The square root tempers the lines. Strata are slices of probability, and a line's
//!   colour barely changes across it, so giving each line its full share of the light
//!   spends lanes where they are not needed and leaves the continuum between lines
//!   coarsely sampled.
//! - α is chosen per render, from {0, ¼, ½, ¾, 0.9}, as the one whose estimator has the
//!   least expected error over the packets the render draws (every 32nd of the 256):
//!   the mean CIEDE2000 of each emitter, alone, on four test reflectances (white and
//!   the three smooth sRGB basis spectra that every RGB reflectance is made of).
//!   α = 0 is uniform sampling, which a smooth light may pick.
//!
//! p is linear between the 1 nm grid points the scene's spectra are tabulated on, and is
//! inverted exactly there, so each sample's weight uses its true density.

use super::{DENSE_LEN, LAMBDA_MIN, Spectrum, Wavelengths, cie_cmf};
use crate::colour::delta_e2000;

/// Cells of the 1 nm grid.
const CELLS: usize = DENSE_LEN - 1;

/// Entries of the guide table.
const GUIDE: usize = 1024;

/// The mixture weights α the render chooses among.
pub const SCENE_WEIGHTS: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 0.9];

/// A density over 360–830 nm, linear between the 1 nm grid points.
#[derive(Clone, Debug, PartialEq)]
pub struct WavelengthDensity {
    /// Density at each grid point, per nm.
    node: Box<[f64; DENSE_LEN]>,
    /// Cumulative probability at each grid point; the last is 1.
    cdf: Box<[f64; DENSE_LEN]>,
    /// For each of GUIDE equal slices of probability, the cell its start falls in,
    /// so that inversion starts next to its answer (Chen & Asau's guide table).
    guide: Box<[u16; GUIDE]>,
}

/// The scene's emitters, ready for choosing a density.
pub struct Emitters {
    /// Each distinct emitter (at unit luminance) times each test reflectance, with its
    /// XYZ by the 1 nm sum.
    lit: Vec<(Spectrum, [f64; 3])>,
    /// `Σ_j √(E_j c) / ∫ √(E_j c)` at the grid points.
    shape: [f64; DENSE_LEN],
}

impl Emitters {
    /// The distinct emitters that are not the same at every wavelength, or None when
    /// there are none: then the scene says nothing about where its light is, and
    /// uniform sampling is right.
    pub fn of<'a>(emitters: impl IntoIterator<Item = &'a Spectrum>) -> Option<Emitters> {
        let mut distinct: Vec<&Spectrum> = Vec::new();
        for e in emitters {
            if !e.is_zero() && !distinct.contains(&e) {
                distinct.push(e);
            }
        }
        if !distinct.iter().any(|e| matches!(e, Spectrum::Dense(_))) {
            return None;
        }
        let cmf = cie_cmf();
        let mut shape = [0.0f64; DENSE_LEN];
        let mut lit = Vec::new();
        for e in distinct {
            let root: Vec<f64> = (0..DENSE_LEN)
                .map(|i| (e.eval(LAMBDA_MIN + i as f32) as f64 * (cmf[i][0] + cmf[i][1] + cmf[i][2])).sqrt())
                .collect();
            let total: f64 = root.iter().sum();
            let y = e.luminance();
            if !(total > 0.0 && total.is_finite() && y > 0.0) {
                continue;
            }
            for (s, r) in shape.iter_mut().zip(&root) {
                *s += r / total;
            }
            for r in super::rgb::test_reflectances() {
                let l = Spectrum::from_fn(|l| (e.eval(l as f32) as f64 / y) * r.eval(l as f32) as f64);
                let xyz = l.xyz();
                lit.push((l, xyz));
            }
        }
        (!lit.is_empty()).then_some(Emitters { lit, shape })
    }

    /// The mixture with weight `alpha` (None for 0: uniform).
    pub fn density(&self, alpha: f64) -> Option<WavelengthDensity> {
        (alpha > 0.0).then(|| WavelengthDensity::mixture(&self.shape, alpha))
    }

    /// The expected error of packets from `packets`: the mean CIEDE2000, over every
    /// packet and over each emitter lighting each test reflectance, against the 1 nm
    /// integral.
    pub fn expected_error(&self, packets: &[Wavelengths]) -> f64 {
        let mut total = 0.0;
        for (lit, truth) in &self.lit {
            for wl in packets {
                total += delta_e2000(wl.to_xyz(&lit.sample(wl)), *truth);
            }
        }
        total / (self.lit.len() * packets.len()).max(1) as f64
    }
}

impl WavelengthDensity {
    /// `alpha` of the scene's shape (summing to one over the grid) and the rest uniform.
    fn mixture(shape: &[f64; DENSE_LEN], alpha: f64) -> WavelengthDensity {
        // Normalise the shape as a density linear between grid points
        let area: f64 = (0..CELLS).map(|i| 0.5 * (shape[i] + shape[i + 1])).sum();
        let node = Box::new(shape.map(|s| alpha * s / area + (1.0 - alpha) / CELLS as f64));
        let mut cdf = Box::new([0.0; DENSE_LEN]);
        for i in 0..CELLS {
            cdf[i + 1] = cdf[i] + 0.5 * (node[i] + node[i + 1]);
        }
        let total = cdf[CELLS];
        let node = Box::new(node.map(|v| v / total));
        for c in cdf.iter_mut() {
            *c /= total;
        }
        cdf[CELLS] = 1.0;
        let mut guide = Box::new([0u16; GUIDE]);
        let mut cell = 0;
        for (k, g) in guide.iter_mut().enumerate() {
            let u = k as f64 / GUIDE as f64;
            while cell < CELLS - 1 && cdf[cell + 1] <= u {
                cell += 1;
            }
            *g = cell as u16;
        }
        WavelengthDensity { node, cdf, guide }
    }

    /// The wavelength (nm) at which the cumulative probability is `u` in [0, 1), and
    /// the density there (per nm).
    pub fn invert(&self, u: f64) -> (f64, f64) {
        // The cell holding u: the last whose start is at most u
        let mut i = self.guide[((u * GUIDE as f64) as usize).min(GUIDE - 1)] as usize;
        while i < CELLS - 1 && self.cdf[i + 1] <= u {
            i += 1;
        }
        let (a, b) = (self.node[i], self.node[i + 1]);
        // Within it the CDF is a t + (b − a) t² / 2; solved in the form that does not
        // cancel when a ≈ b.
        let r = (u - self.cdf[i]).max(0.0);
        let root = (a * a + 2.0 * (b - a) * r).max(0.0).sqrt();
        let t = if a + root > 0.0 {
            (2.0 * r / (a + root)).min(1.0)
        } else {
            0.5
        };
        (LAMBDA_MIN as f64 + i as f64 + t, a + (b - a) * t)
    }

    /// The density at `lambda` nm (zero outside 360–830 nm).
    pub fn pdf(&self, lambda: f64) -> f64 {
        let x = lambda - LAMBDA_MIN as f64;
        if !(0.0..=CELLS as f64).contains(&x) {
            return 0.0;
        }
        let i = (x as usize).min(CELLS - 1);
        let t = x - i as f64;
        self.node[i] * (1.0 - t) + self.node[i + 1] * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::{Illuminant, illuminant};

    #[test]
    fn flat_emitters_say_nothing() {
        let flat = [Spectrum::Constant(1.0), Spectrum::Constant(3.0), Spectrum::ZERO];
        assert!(Emitters::of(&flat).is_none());
        assert!(Emitters::of(std::iter::empty()).is_none());
    }

    #[test]
    fn inversion_is_the_cdf_inverse_and_the_density_integrates_to_one() {
        let e = Emitters::of([illuminant(Illuminant::F11)]).unwrap();
        for alpha in [0.25, 0.9] {
            let d = e.density(alpha).unwrap();
            let area: f64 = (0..CELLS).map(|i| 0.5 * (d.node[i] + d.node[i + 1])).sum();
            assert!((area - 1.0).abs() < 1e-12);
            for k in 0..2000 {
                let u = (k as f64 + 0.5) / 2000.0;
                let (lambda, p) = d.invert(u);
                let i = (lambda - LAMBDA_MIN as f64) as usize;
                let t = lambda - LAMBDA_MIN as f64 - i as f64;
                let back = d.cdf[i] + d.node[i] * t + 0.5 * (d.node[i + 1] - d.node[i]) * t * t;
                assert!((back - u).abs() < 1e-12, "u = {u}");
                assert!((p - d.pdf(lambda)).abs() < 1e-12);
                // The defensive part: never below (1 − α) of uniform
                assert!(p >= (1.0 - alpha) / CELLS as f64 * (1.0 - 1e-9));
            }
        }
    }
}
