//! Materials: the terms of the Whitted shading equation, each a spectrum.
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
//! absorption = 0.2              # σ_a per unit length inside (Beer–Lambert), default 0
//! # or, instead of absorption, the colour seen through a given thickness:
//! # transmittance = { rgb = [0.9, 0.3, 0.2] }
//! # transmittance_distance = 2
//! priority = 0                  # nesting: the higher medium wins where media overlap
//! ```

use crate::ior::Ior;
use crate::spectrum::Spectrum;

#[derive(Clone, Debug)]
pub struct Material {
    /// The material's name: its key in a TOML scene, `surface<N>` for the Nth NFF
    /// `f` line (Cryptomatte's material names).
    pub name: String,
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
    /// Beer–Lambert absorption coefficient σ_a per unit length, inside the material.
    pub absorption: Spectrum,
    /// Which medium wins where media overlap (src/media.rs); higher wins.
    pub priority: i32,
    /// Textures multiplying K_A, K_D, K_S and K_T, in that order (src/texture.rs).
    pub textures: [Option<std::sync::Arc<crate::texture::Texture>>; 4],
}

impl Material {
    /// A material that blocks shadow rays outright.
    pub fn is_opaque(&self) -> bool {
        self.transmission.is_zero()
    }
}
