//! Materials: the terms of the seed's shading equation, each a spectrum.
//!
//! Scene syntax (every key optional):
//! ```toml
//! [materials.glass]
//! emission = 0                  # I_E, emitted radiance (an illuminant spectrum)
//! ambient = 0                   # K_A
//! diffuse = { rgb = [0.8, 0.8, 0.8] }  # K_D (default 0)
//! specular = 0.04               # K_S: Phong highlight and mirror reflection
//! exponent = 64                 # n, the Phong exponent (default 1)
//! transmission = 0.9            # K_T
//! ior = "N-BK7"                 # default 1
//! ```

use crate::ior::Ior;
use crate::spectrum::Spectrum;

#[derive(Clone, Debug)]
pub struct Material {
    pub emission: Spectrum,
    pub ambient: Spectrum,
    pub diffuse: Spectrum,
    pub specular: Spectrum,
    pub exponent: f32,
    pub transmission: Spectrum,
    pub ior: Ior,
    /// Both sides are fronts: a hit from behind is shaded as one from outside, with
    /// the normal turned to the ray (NFF's opaque surfaces; SPD's teapot).
    pub two_sided: bool,
}

impl Material {
    /// A material that blocks shadow rays outright.
    pub fn is_opaque(&self) -> bool {
        self.transmission.is_zero()
    }
}
