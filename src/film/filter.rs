//! Pixel reconstruction filters (`--filter`). A sample at image position (fx, fy)
//! adds `weight(fx − cx, fy − cy)` times its values to every pixel whose centre
//! (cx, cy) lies within the filter's radius, and each pixel is the weighted mean of
//! the samples it received (docs/output.md#filters).

/// A separable pixel filter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Filter {
    /// Each sample counts only in its own pixel, with equal weight (radius ½).
    #[default]
    Box,
    /// A Gaussian of σ = 0.5 pixel, truncated at radius 1.5 and shifted to reach
    /// zero there (pbrt-v4's default).
    Gaussian,
    /// Mitchell–Netravali with B = C = ⅓, radius 2: sharper, with small negative lobes.
    Mitchell,
}

const SIGMA: f64 = 0.5;

impl Filter {
    /// Half the width of the filter's support, in pixels.
    pub fn radius(self) -> f64 {
        match self {
            Filter::Box => 0.5,
            Filter::Gaussian => 1.5,
            Filter::Mitchell => 2.0,
        }
    }

    /// How many pixels beyond its own a sample can reach, in each direction.
    pub fn margin(self) -> u32 {
        (self.radius() - 0.5).ceil() as u32
    }

    /// The weight of a sample at offset (dx, dy) from a pixel centre.
    #[inline]
    pub fn weight(self, dx: f64, dy: f64) -> f64 {
        self.weight_1d(dx) * self.weight_1d(dy)
    }

    fn weight_1d(self, x: f64) -> f64 {
        let x = x.abs();
        match self {
            Filter::Box => {
                if x <= 0.5 {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Gaussian => {
                let g = |x: f64| (-x * x / (2.0 * SIGMA * SIGMA)).exp();
                (g(x) - g(1.5)).max(0.0)
            }
            Filter::Mitchell => mitchell(x, 1.0 / 3.0, 1.0 / 3.0),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Filter::Box => "box",
            Filter::Gaussian => "gaussian",
            Filter::Mitchell => "mitchell",
        }
    }
}

/// The Mitchell–Netravali cubic ("Reconstruction Filters in Computer Graphics",
/// SIGGRAPH 1988, eq. 8) at |x| < 2, zero beyond.
fn mitchell(x: f64, b: f64, c: f64) -> f64 {
    let (x2, x3) = (x * x, x * x * x);
    let v = if x < 1.0 {
        (12.0 - 9.0 * b - 6.0 * c) * x3 + (-18.0 + 12.0 * b + 6.0 * c) * x2 + (6.0 - 2.0 * b)
    } else if x < 2.0 {
        (-b - 6.0 * c) * x3 + (6.0 * b + 30.0 * c) * x2 + (-12.0 * b - 48.0 * c) * x + (8.0 * b + 24.0 * c)
    } else {
        0.0
    };
    v / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A filter's weights over a unit lattice of pixel centres sum to a constant
    /// wherever the sample falls (partition of unity for Mitchell with B + 2C = 1),
    /// and each reaches zero at its radius.
    #[test]
    fn mitchell_partition_of_unity_and_supports() {
        for i in 0..=20 {
            let dx = i as f64 / 20.0 - 0.5;
            let s: f64 = (-3..=3).map(|k| Filter::Mitchell.weight_1d(dx + k as f64)).sum();
            assert!((s - 1.0).abs() < 1e-12, "{dx}: {s}");
        }
        for f in [Filter::Gaussian, Filter::Mitchell] {
            assert!(f.weight_1d(f.radius()).abs() < 1e-12);
            assert!(f.weight_1d(f.radius() + 0.1) == 0.0);
        }
        assert_eq!(Filter::Box.margin(), 0);
        assert_eq!(Filter::Gaussian.margin(), 1);
        assert_eq!(Filter::Mitchell.margin(), 2);
    }
}
