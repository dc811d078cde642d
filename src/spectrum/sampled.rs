//! Wavelength packets and the spectra sampled at them.
//!
//! A camera ray carries `n ≤ MAX_WAVELENGTHS` wavelengths at once. Lanes past `n`,
//! and lanes whose path throughput is zero (after a dispersive split), carry nothing:
//! their film weight is zero, so the arithmetic on them is harmless.

use super::{DENSE_LEN, Emitters, LAMBDA_MAX, LAMBDA_MIN, SCENE_WEIGHTS, WavelengthDensity, cie_cmf, cie_y_integral};
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Sub};

/// The largest packet, and the widest [`SampledSpectrum`].
pub const MAX_WAVELENGTHS: usize = 32;

/// The lane widths the renderer is compiled for; a render of `n` wavelengths carries
/// its spectra in the narrowest one that holds them ([`lane_width`]).
pub const LANE_WIDTHS: [usize; 4] = [4, 8, 16, MAX_WAVELENGTHS];

/// The narrowest of [`LANE_WIDTHS`] that holds `n` wavelengths.
pub fn lane_width(n: usize) -> usize {
    LANE_WIDTHS.into_iter().find(|&w| n <= w).unwrap_or(MAX_WAVELENGTHS)
}

/// Values of a spectrum at the wavelengths of a packet, in `N` lanes (32 unless a
/// render chose a narrower width for fewer wavelengths).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledSpectrum<const N: usize = MAX_WAVELENGTHS>(pub [f32; N]);

impl<const N: usize> SampledSpectrum<N> {
    pub const ZERO: SampledSpectrum<N> = SampledSpectrum([0.0; N]);

    #[inline]
    pub fn splat(v: f32) -> Self {
        SampledSpectrum([v; N])
    }

    #[inline]
    pub fn from_fn(f: impl FnMut(usize) -> f32) -> Self {
        SampledSpectrum(std::array::from_fn(f))
    }

    /// The first `N` lanes of a wider spectrum (all of a narrower one's, the rest 0).
    #[inline]
    pub fn resized<const M: usize>(&self) -> SampledSpectrum<M> {
        SampledSpectrum::from_fn(|i| if i < N { self.0[i] } else { 0.0 })
    }

    #[inline]
    pub fn max(&self) -> f32 {
        // The largest lane above 0; negative and NaN lanes are ignored. Four lanes at
        // a time in SSE: `maxps(v, m)` is `v > m ? v : m`, which keeps m where v is
        // NaN, as `pick` does. (Eight running maxima in a loop over `m[i % 8]`
        // compiled to a chain of scalar maxima through memory, 5% of a glass scene's
        // profile.)
        let pick = |a: f32, b: f32| if b > a { b } else { a };
        let mut m = glam::Vec4::ZERO;
        let chunks = self.0.chunks_exact(4);
        let rest = chunks.remainder();
        for c in chunks {
            m = glam::Vec4::from_slice(c).max(m);
        }
        rest.iter()
            .fold(m.to_array().into_iter().fold(0.0, pick), |a, v| pick(a, *v))
    }

    #[inline]
    pub fn is_zero(&self) -> bool {
        self.0.iter().all(|v| *v == 0.0)
    }

    /// Number of lanes that are not zero.
    #[inline]
    pub fn nonzero_lanes(&self) -> usize {
        self.0.iter().filter(|v| **v != 0.0).count()
    }

    /// e^x lane by lane (Beer–Lambert attenuation).
    #[inline]
    pub fn exp(&self) -> Self {
        Self(self.0.map(f32::exp))
    }

    /// This spectrum with every lane but `lane` set to zero.
    #[inline]
    pub fn only_lane(&self, lane: usize) -> Self {
        let mut out = Self::ZERO;
        out.0[lane] = self.0[lane];
        out
    }
}

macro_rules! lanewise {
    ($trait:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $trait for SampledSpectrum<N> {
            type Output = SampledSpectrum<N>;
            #[inline]
            fn $f(self, o: SampledSpectrum<N>) -> SampledSpectrum<N> {
                SampledSpectrum(std::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
        impl<const N: usize> $trait<f32> for SampledSpectrum<N> {
            type Output = SampledSpectrum<N>;
            #[inline]
            fn $f(self, o: f32) -> SampledSpectrum<N> {
                SampledSpectrum(std::array::from_fn(|i| self.0[i] $op o))
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl<const N: usize> AddAssign for SampledSpectrum<N> {
    #[inline]
    fn add_assign(&mut self, o: SampledSpectrum<N>) {
        for i in 0..N {
            self.0[i] += o.0[i];
        }
    }
}

impl<const N: usize> MulAssign for SampledSpectrum<N> {
    #[inline]
    fn mul_assign(&mut self, o: SampledSpectrum<N>) {
        for i in 0..N {
            self.0[i] *= o.0[i];
        }
    }
}

/// How the wavelengths of each camera sample are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum WavelengthSampling {
    /// Like `stratified`, but the strata are equal slices of probability under a
    /// density built from the scene's emitters (weighted by the colour-matching
    /// functions) mixed with the uniform one, so spiky
    /// lights are sampled where their lines are. A scene whose emitters are all flat
    /// gets exactly `stratified`.
    Scene,
    /// One wavelength in each of `n` equal strata of 360–830 nm, all strata shifted by
    /// one jitter, stratified over the pixel's samples. Unbiased (to a 1/256-stratum
    /// grid); its colour noise falls as spp grows.
    Stratified,
    /// The centres of `n` equal bins, weighted by the CMFs integrated over each bin.
    /// No noise; biased where a spectrum varies within a bin.
    Quadrature,
}

/// The wavelengths of one packet and their film weights.
#[derive(Clone, Debug)]
pub struct Wavelengths {
    /// Wavelengths in nm; lanes `n..` are unused.
    pub lambda: [f32; MAX_WAVELENGTHS],
    /// How many lanes are in use.
    pub n: usize,
    /// For X, Y and Z, per lane, the weights that turn a radiance sample into that
    /// coordinate: the estimator of `∫ L(λ) cmf(λ) dλ / ∫ ȳ dλ`. Zero on unused
    /// lanes. Stored by coordinate, so that [`Wavelengths::to_xyz`] runs four lanes
    /// at a time.
    pub xyz_weight: [[f32; MAX_WAVELENGTHS]; 3],
    /// Per lane, the weight that makes `Σ lane_weight L(λ)` over the lanes in a band
    /// an estimate of `∫ L dλ` over that band (in nm): the lane's stratum width, or
    /// `1 / (n p(λ))` under importance sampling. For the spectral EXR layers.
    pub lane_weight: [f32; MAX_WAVELENGTHS],
    /// Per lane, the cell of the 1 nm grid the wavelength falls in and the fraction
    /// across it: every dense spectrum shares the grid, so sampling one is two loads
    /// and a lerp per lane.
    pub(super) cell: [u16; MAX_WAVELENGTHS],
    pub(super) frac: [f32; MAX_WAVELENGTHS],
    /// Which sampler built this packet, and its index there, so that spectra
    /// tabulated over that sampler's packets ([`super::Tabulated`]) can be looked up;
    /// `NO_SAMPLER` for a packet built by hand.
    pub(super) sampler: u32,
    pub(super) index: u32,
}

/// The sampler id of packets that no sampler built.
pub(super) const NO_SAMPLER: u32 = 0;

/// `MAX_WAVELENGTHS` ones, then as many zeros: a window of it that starts at
/// `MAX_WAVELENGTHS - n` is `n` ones and zeros after.
const ONES_THEN_ZEROS: [f32; 2 * MAX_WAVELENGTHS] = {
    let mut a = [0.0; 2 * MAX_WAVELENGTHS];
    let mut i = 0;
    while i < MAX_WAVELENGTHS {
        a[i] = 1.0;
        i += 1;
    }
    a
};

impl Wavelengths {
    /// 1 on the packet's lanes and 0 on the unused ones, in `N` lanes: a copy out of
    /// a constant (built lane by lane, it compiled to 32 inserts).
    #[inline]
    pub fn ones<const N: usize>(&self) -> SampledSpectrum<N> {
        let start = MAX_WAVELENGTHS - self.n.min(MAX_WAVELENGTHS);
        let mut out = [0.0; N];
        out.copy_from_slice(&ONES_THEN_ZEROS[start..start + N]);
        SampledSpectrum(out)
    }

    /// A packet of the given wavelengths, with per-lane film weights from `weight`.
    pub fn new(lambdas: &[f32], weight: impl Fn(usize, f32) -> [f32; 3]) -> Wavelengths {
        assert!(lambdas.len() <= MAX_WAVELENGTHS);
        let mut w = Wavelengths {
            lambda: [550.0; MAX_WAVELENGTHS],
            n: lambdas.len(),
            xyz_weight: [[0.0; MAX_WAVELENGTHS]; 3],
            lane_weight: [0.0; MAX_WAVELENGTHS],
            cell: [0; MAX_WAVELENGTHS],
            frac: [0.0; MAX_WAVELENGTHS],
            sampler: NO_SAMPLER,
            index: 0,
        };
        w.lambda[..lambdas.len()].copy_from_slice(lambdas);
        // Grid cells, in a loop the compiler can vectorise: x is clamped below the
        // last cell's end, so the cell index never needs its own bound check.
        const LAST: f32 = (DENSE_LEN - 1) as f32 - 1e-3;
        for i in 0..MAX_WAVELENGTHS {
            let x = (w.lambda[i] - LAMBDA_MIN).clamp(0.0, LAST);
            let c = x as i32;
            w.cell[i] = c as u16;
            w.frac[i] = x - c as f32;
        }
        for (i, &l) in lambdas.iter().enumerate() {
            let [x, y, z] = weight(i, l);
            (w.xyz_weight[0][i], w.xyz_weight[1][i], w.xyz_weight[2][i]) = (x, y, z);
        }
        w
    }

    /// A packet of chosen wavelengths with zero film weights (for tests and probes).
    pub fn fixed(lambdas: &[f32]) -> Wavelengths {
        Wavelengths::new(lambdas, |_, _| [0.0; 3])
    }

    /// X, Y, Z of radiance sampled at this packet.
    ///
    /// Four partial sums per coordinate, lane i going to sum i mod 4, then added in
    /// pairs: a chain of N/4 additions rather than N. Unused lanes add +0 whatever
    /// they hold, so every width N that holds the packet gives the same bits.
    #[inline]
    pub fn to_xyz<const N: usize>(&self, l: &SampledSpectrum<N>) -> [f64; 3] {
        use glam::Vec4;
        let n = Vec4::splat(self.n as f32);
        let mut sums = [Vec4::ZERO; 3];
        for k in 0..N / 4 {
            let used = (Vec4::new(0.0, 1.0, 2.0, 3.0) + Vec4::splat((4 * k) as f32)).cmplt(n);
            let radiance = Vec4::from_slice(&l.0[4 * k..]);
            for (c, sum) in sums.iter_mut().enumerate() {
                let product = radiance * Vec4::from_slice(&self.xyz_weight[c][4 * k..]);
                *sum += Vec4::select(used, product, Vec4::ZERO);
            }
        }
        sums.map(|s| ((s.x + s.y) + (s.z + s.w)) as f64)
    }
}

/// Draws packets for one render: a sampling mode and a packet size.
///
/// Every packet the render can use is built once, here: quadrature has one; stratified
/// sampling has one per jitter level, the jitter being quantised to
/// [`JITTER_LEVELS`] steps across a stratum (at most 470 / 256 ≈ 1.8 nm for a packet of
/// one, 0.06 nm at 32 wavelengths), finer than the 1 nm tables every spectrum is read
/// from. Drawing a packet is then an index, not 32 table lookups.
#[derive(Clone, Debug)]
pub struct WavelengthSampler {
    mode: WavelengthSampling,
    packets: Vec<Wavelengths>,
    id: u32,
    /// Scene sampling: the mixture weight α it chose (0 is uniform).
    scene_weight: Option<f64>,
    /// The lane width its packets are carried in ([`lane_width`] of their size).
    lanes: usize,
}

/// Jitter levels per stratum for stratified sampling.
pub const JITTER_LEVELS: usize = 256;

/// Scene sampling scores each candidate density on every this-many-th jitter level.
const CHOICE_STRIDE: usize = 32;

/// The CIE CMFs at any wavelength, linear between the 1 nm samples.
pub fn cmf_at(lambda: f32) -> [f64; 3] {
    let cmf = cie_cmf();
    let x = ((lambda - LAMBDA_MIN) as f64).clamp(0.0, (DENSE_LEN - 1) as f64);
    let i = (x as usize).min(DENSE_LEN - 2);
    let f = x - i as f64;
    std::array::from_fn(|c| cmf[i][c] * (1.0 - f) + cmf[i + 1][c] * f)
}

impl WavelengthSampler {
    /// `n` must be in 1..=MAX_WAVELENGTHS (the settings check it). `emitters` are the
    /// scene's ([`Emitters::of`]); only `Scene` sampling reads them, and without any it
    /// samples uniformly.
    pub fn new(mode: WavelengthSampling, n: usize, emitters: Option<&Emitters>) -> Self {
        assert!((1..=MAX_WAVELENGTHS).contains(&n));
        static NEXT_ID: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(NO_SAMPLER + 1);
        let id = NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let uniform = || (0..JITTER_LEVELS).map(|q| shifted_lattice(n, q)).collect::<Vec<_>>();
        let (mut packets, scene_weight) = match (mode, emitters) {
            (WavelengthSampling::Quadrature, _) => (vec![quadrature(n)], None),
            (WavelengthSampling::Stratified, _) => (uniform(), None),
            (WavelengthSampling::Scene, None) => (uniform(), Some(0.0)),
            (WavelengthSampling::Scene, Some(e)) => {
                let (packets, alpha) = scene_packets(n, e);
                (packets, Some(alpha))
            }
        };
        for (i, p) in packets.iter_mut().enumerate() {
            p.sampler = id;
            p.index = i as u32;
        }
        WavelengthSampler {
            mode,
            packets,
            id,
            scene_weight,
            lanes: lane_width(n),
        }
    }

    /// The lane width a render of these packets carries its spectra in: the
    /// narrowest of [`LANE_WIDTHS`] that holds the packet size.
    pub fn lanes(&self) -> usize {
        self.lanes
    }

    /// For scene sampling, the weight α of the scene's shape in the density it chose
    /// (0: uniform); None for the other modes.
    pub fn scene_weight(&self) -> Option<f64> {
        self.scene_weight
    }

    /// Every packet this sampler can return, in index order.
    pub(super) fn packets(&self) -> &[Wavelengths] {
        &self.packets
    }

    pub(super) fn id(&self) -> u32 {
        self.id
    }

    /// `f` of every packet this sampler can return, in index order, to be looked up
    /// with [`WavelengthSampler::index_of`].
    pub fn tabulate<T>(&self, f: impl Fn(&Wavelengths) -> T) -> Vec<T> {
        self.packets.iter().map(f).collect()
    }

    /// The index of `wl` among this sampler's packets; None for a packet it did not
    /// build.
    #[inline]
    pub fn index_of(&self, wl: &Wavelengths) -> Option<usize> {
        (wl.sampler == self.id && self.id != NO_SAMPLER).then_some(wl.index as usize)
    }

    /// The packet for one sample, from its jitter `u` in [0, 1): the sample's own
    /// stratum of the pixel's samples plus a uniform offset within it (see
    /// `sampler::jitter`). Quadrature ignores it.
    #[inline]
    pub fn sample(&self, u: f32) -> &Wavelengths {
        match self.mode {
            WavelengthSampling::Quadrature => &self.packets[0],
            WavelengthSampling::Scene | WavelengthSampling::Stratified => {
                let q = ((u * JITTER_LEVELS as f32) as usize).min(JITTER_LEVELS - 1);
                &self.packets[q]
            }
        }
    }
}

/// The stratified packet for jitter level `q`: one wavelength in each of `n` equal
/// strata, all at the same relative position (q + ½) / JITTER_LEVELS in their stratum.
/// With q uniform, each lane is uniform over its stratum's jitter grid, so the estimate
/// of `∫ L cmf dλ` is unbiased up to that grid's resolution; one jitter shared by every
/// stratum is far less noisy for smooth spectra than independent jitter
/// (docs/spectral-sampling.md has the measurements).
fn shifted_lattice(n: usize, q: usize) -> Wavelengths {
    let width = (LAMBDA_MAX - LAMBDA_MIN) as f64 / n as f64;
    let jitter = (q as f64 + 0.5) / JITTER_LEVELS as f64;
    let norm = width / cie_y_integral();
    let lambdas: Vec<f32> = (0..n)
        .map(|i| (LAMBDA_MIN as f64 + (i as f64 + jitter) * width) as f32)
        .collect();
    let mut w = Wavelengths::new(&lambdas, |_, l| cmf_at(l).map(|c| (c * norm) as f32));
    w.lane_weight[..n].fill(width as f32);
    w
}

/// Scene sampling's packets and the mixture weight α they use: the candidate whose
/// packets have the least expected error, scored on every CHOICE_STRIDE-th jitter
/// level (ties go to the smaller weight, α = 0 being uniform).
fn scene_packets(n: usize, e: &Emitters) -> (Vec<Wavelengths>, f64) {
    let packets = |alpha: f64, levels: &mut dyn Iterator<Item = usize>| -> Vec<Wavelengths> {
        match e.density(alpha) {
            Some(d) => levels.map(|q| importance_lattice(n, q, &d)).collect(),
            None => levels.map(|q| shifted_lattice(n, q)).collect(),
        }
    };
    let errors: Vec<f64> = SCENE_WEIGHTS
        .iter()
        .map(|&alpha| {
            e.expected_error(&packets(
                alpha,
                &mut (CHOICE_STRIDE / 2..JITTER_LEVELS).step_by(CHOICE_STRIDE),
            ))
        })
        .collect();
    let best = (0..SCENE_WEIGHTS.len()).fold(0, |b, i| if errors[i] < errors[b] { i } else { b });
    let alpha = SCENE_WEIGHTS[best];
    (packets(alpha, &mut (0..JITTER_LEVELS)), alpha)
}

/// The scene-density packet for jitter level `q`: lane i at the wavelength where the
/// density's CDF is `(i + (q + ½) / JITTER_LEVELS) / n`, so each lane is distributed
/// by the density restricted to its slice of probability, with density `n p(λ)`
/// there; its film weight `cmf(λ) / (n p(λ) ∫ȳ)` makes the sum over lanes an unbiased
/// estimate of `∫ L cmf dλ / ∫ȳ`. Lanes stay in wavelength order.
fn importance_lattice(n: usize, q: usize, density: &WavelengthDensity) -> Wavelengths {
    debug_assert!(q < JITTER_LEVELS);
    let jitter = (q as f64 + 0.5) / JITTER_LEVELS as f64;
    let mut lambdas = [0.0f32; MAX_WAVELENGTHS];
    let mut pdfs = [0.0f64; MAX_WAVELENGTHS];
    for i in 0..n {
        let (l, p) = density.invert((i as f64 + jitter) / n as f64);
        lambdas[i] = l as f32;
        pdfs[i] = p;
    }
    let norm = 1.0 / (n as f64 * cie_y_integral());
    let mut w = Wavelengths::new(&lambdas[..n], |i, l| cmf_at(l).map(|c| (c * norm / pdfs[i]) as f32));
    for (lane, pdf) in w.lane_weight.iter_mut().zip(&pdfs[..n]) {
        *lane = (1.0 / (n as f64 * pdf)) as f32;
    }
    w
}

/// Bin centres, each weighted by the CMFs integrated over its bin (linear between the
/// 1 nm table samples, integrated with 0.01 nm midpoint steps).
fn quadrature(n: usize) -> Wavelengths {
    let width = (LAMBDA_MAX - LAMBDA_MIN) as f64 / n as f64;
    let steps_per_nm = 100usize;
    let total_steps = (LAMBDA_MAX - LAMBDA_MIN) as usize * steps_per_nm;
    let mut bins = vec![[0.0f64; 3]; n];
    for s in 0..total_steps {
        let lambda = LAMBDA_MIN as f64 + (s as f64 + 0.5) / steps_per_nm as f64;
        let bin = (((lambda - LAMBDA_MIN as f64) / width) as usize).min(n - 1);
        let c = cmf_at(lambda as f32);
        for (b, v) in bins[bin].iter_mut().zip(c) {
            *b += v;
        }
    }
    // Normalise so the weights of ȳ sum to exactly 1: a constant 1 gives Y = 1.
    let y_total: f64 = bins.iter().map(|b| b[1]).sum();
    let lambdas: Vec<f32> = (0..n)
        .map(|i| (LAMBDA_MIN as f64 + (i as f64 + 0.5) * width) as f32)
        .collect();
    let mut w = Wavelengths::new(&lambdas, |i, _| bins[i].map(|v| (v / y_total) as f32));
    w.lane_weight[..n].fill(width as f32);
    w
}

#[cfg(test)]
mod tests {
    use super::SampledSpectrum;

    /// The largest lane that is positive and not NaN, or +0: the definition, lane by lane.
    fn reference(v: &[f32]) -> f32 {
        v.iter().copied().filter(|x| *x > 0.0).fold(0.0, f32::max)
    }

    fn check<const N: usize>(values: &[f32]) {
        let s = SampledSpectrum::<N>(std::array::from_fn(|i| values[i % values.len()]));
        assert_eq!(s.max().to_bits(), reference(&s.0).to_bits(), "{:?}", s.0);
    }

    #[test]
    fn max_ignores_nan_and_negative_lanes_at_every_width() {
        let cases: [&[f32]; 6] = [
            &[0.5, f32::NAN, 2.0, -3.0, 1.0],
            &[f32::NAN],
            &[-0.0, -1.0],
            &[-2.0, f32::NAN, -0.0, 0.25],
            &[3.0, 1e-40, f32::INFINITY, 7.0, 2.0, 9.0],
            &[1e-40, 0.0, -0.0],
        ];
        for c in cases {
            check::<1>(c);
            check::<4>(c);
            check::<8>(c);
            check::<16>(c);
            check::<32>(c);
            check::<7>(c);
        }
        // The largest lane anywhere in the packet, the last included.
        let mut v = [0.1f32; 32];
        v[31] = 5.0;
        assert_eq!(SampledSpectrum(v).max(), 5.0);
    }
}
