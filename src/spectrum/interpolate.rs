//! Tabulated spectra to a function of wavelength, the way CIE 167:2005 recommends and
//! colour-science does by default: Sprague (1880) quintic interpolation for data at a
//! uniform step (at least six samples), linear interpolation otherwise. Outside the
//! table the end values are held (colour-science's default constant extrapolation).
//!
//! Sprague's interpolant is a piecewise quintic through every sample, smooth across
//! them; it reproduces cubics exactly away from the table's ends (lines everywhere),
//! and is linear in the data, so a set of spectra that sums to one (the RGB basis)
//! still sums to one once interpolated.
//!
//! Scene syntax that reaches it: `{ samples = [[380, 0.1], [385, 0.12], …] }` and
//! `{ file = "x.csv" }`.

/// The extra points Sprague's method needs beyond each end of the table: two before
/// the first sample and two after the last, each a fixed combination of the six
/// samples at that end. Coefficients over 209, as CIE 167:2005 gives them (see also
/// Westland, Ripamonti & Cheung, *Computational Colour Science Using MATLAB*, 2012).
const END_POINTS: [[f64; 6]; 2] = [
    [884.0, -1960.0, 3033.0, -2648.0, 1080.0, -180.0],
    [508.0, -540.0, 488.0, -367.0, 144.0, -24.0],
];

/// A tabulated function ready to evaluate anywhere.
#[derive(Clone, Debug)]
pub(crate) enum Interpolant<'a> {
    /// Uniform samples from `x0` at `step`; `y` padded by the two end points each side.
    Sprague { x0: f64, step: f64, y: Vec<f64> },
    /// Linear between sorted samples.
    Linear(&'a [(f64, f64)]),
}

impl Interpolant<'_> {
    /// Sprague when `samples` (sorted by x) are uniform and at least six, else linear.
    pub(crate) fn new(samples: &[(f64, f64)]) -> Interpolant<'_> {
        if samples.len() >= 6 && is_uniform(samples) {
            let n = samples.len();
            let step = (samples[n - 1].0 - samples[0].0) / (n - 1) as f64;
            let y: Vec<f64> = samples.iter().map(|s| s.1).collect();
            let end = |c: &[f64; 6], v: &[f64]| c.iter().zip(v).map(|(c, v)| c * v).sum::<f64>() / 209.0;
            let first: Vec<f64> = y[..6].to_vec();
            let last: Vec<f64> = y[n - 6..].iter().rev().copied().collect();
            let mut padded = Vec::with_capacity(n + 4);
            padded.push(end(&END_POINTS[0], &first));
            padded.push(end(&END_POINTS[1], &first));
            padded.extend_from_slice(&y);
            // The coefficients after the table mirror those before it.
            padded.push(end(&END_POINTS[1], &last));
            padded.push(end(&END_POINTS[0], &last));
            Interpolant::Sprague {
                x0: samples[0].0,
                step,
                y: padded,
            }
        } else {
            Interpolant::Linear(samples)
        }
    }

    /// The value at `x`, holding the end values outside the table.
    pub(crate) fn eval(&self, x: f64) -> f64 {
        match self {
            Interpolant::Linear(samples) => linear(samples, x),
            Interpolant::Sprague { x0, step, y } => {
                let intervals = y.len() - 5;
                let u = (x - x0) / step;
                if u <= 0.0 {
                    return y[2];
                }
                if u >= intervals as f64 {
                    return y[y.len() - 3];
                }
                let i = (u as usize).min(intervals - 1);
                let t = u - i as f64;
                // The quintic through y[i..i + 6], on the interval between the middle
                // two (y[i + 2] at t = 0, y[i + 3] at t = 1).
                let [a, b, c, d, e, f] = [y[i], y[i + 1], y[i + 2], y[i + 3], y[i + 4], y[i + 5]];
                let c1 = (2.0 * a - 16.0 * b + 16.0 * d - 2.0 * e) / 24.0;
                let c2 = (-a + 16.0 * b - 30.0 * c + 16.0 * d - e) / 24.0;
                let c3 = (-9.0 * a + 39.0 * b - 70.0 * c + 66.0 * d - 33.0 * e + 7.0 * f) / 24.0;
                let c4 = (13.0 * a - 64.0 * b + 126.0 * c - 124.0 * d + 61.0 * e - 12.0 * f) / 24.0;
                let c5 = (-5.0 * a + 25.0 * b - 50.0 * c + 50.0 * d - 25.0 * e + 5.0 * f) / 24.0;
                c + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5))))
            }
        }
    }
}

/// Equal steps, to a millionth of a step.
fn is_uniform(samples: &[(f64, f64)]) -> bool {
    let n = samples.len();
    let step = (samples[n - 1].0 - samples[0].0) / (n - 1) as f64;
    step > 0.0
        && samples
            .windows(2)
            .all(|w| ((w[1].0 - w[0].0) - step).abs() <= 1e-6 * step)
}

/// Linear interpolation in sorted `(x, y)` samples, holding the end values outside.
pub(crate) fn linear(samples: &[(f64, f64)], x: f64) -> f64 {
    match samples {
        [] => 0.0,
        [only] => only.1,
        _ => {
            let first = samples[0];
            let last = samples[samples.len() - 1];
            if x <= first.0 {
                return first.1;
            }
            if x >= last.0 {
                return last.1;
            }
            let j = samples.partition_point(|s| s.0 <= x);
            let (x0, y0) = samples[j - 1];
            let (x1, y1) = samples[j];
            if x1 == x0 {
                return y1;
            }
            y0 + (y1 - y0) * (x - x0) / (x1 - x0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sprague_passes_through_samples_and_reproduces_cubics() {
        let p = |x: f64| 0.3 - 0.02 * x + 1e-3 * x * x - 2e-5 * x.powi(3);
        let samples: Vec<(f64, f64)> = (0..12).map(|i| (i as f64 * 5.0, p(i as f64 * 5.0))).collect();
        let s = Interpolant::new(&samples);
        assert!(matches!(s, Interpolant::Sprague { .. }));
        // Through every sample
        for (x, y) in &samples {
            assert!((s.eval(*x) - y).abs() < 1e-12, "x = {x}");
        }
        // Exact for a cubic away from the ends, where only real samples are used
        // (the end points' coefficients reproduce constants and lines only)
        for x in (10..=45).map(|x| x as f64) {
            assert!((s.eval(x) - p(x)).abs() < 1e-12, "x = {x}");
        }
        let line: Vec<(f64, f64)> = (0..8).map(|i| (i as f64, 2.0 - 0.1 * i as f64)).collect();
        let l = Interpolant::new(&line);
        for x in (0..=70).map(|x| x as f64 / 10.0) {
            assert!((l.eval(x) - (2.0 - 0.1 * x)).abs() < 1e-12, "x = {x}");
        }
        assert_eq!(s.eval(-10.0), samples[0].1);
        assert_eq!(s.eval(100.0), samples[11].1);
    }

    #[test]
    fn short_or_uneven_tables_are_linear() {
        let two = [(400.0, 0.2), (700.0, 0.8)];
        assert!(matches!(Interpolant::new(&two), Interpolant::Linear(_)));
        assert!((Interpolant::new(&two).eval(550.0) - 0.5).abs() < 1e-12);
        let uneven: Vec<(f64, f64)> = [400.0, 410.0, 430.0, 440.0, 450.0, 460.0]
            .iter()
            .map(|x| (*x, 1.0))
            .collect();
        assert!(matches!(Interpolant::new(&uneven), Interpolant::Linear(_)));
    }
}
