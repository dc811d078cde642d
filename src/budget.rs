//! What a render will need, estimated before it starts (docs/reliability.md): the
//! memory for its image, against what the machine has free, and an upper bound on
//! the size of its ray tree, which grows as 2^depth when every hit both reflects and
//! refracts and the cutoff does not stop it.

use crate::options::ShadingMode;
use crate::scene::Scene;
use crate::settings::{PixelSampling, RenderSettings};

/// Bytes per pixel at the busiest moment: the film's rows (XYZ in f64 and a hit count)
/// and the assembled film, or the film with the RGB, alpha and encoded EXR beside it.
pub const BYTES_PER_PIXEL: u64 = 80;
/// Extra bytes per pixel when the film is also written as JSON text.
pub const JSON_BYTES_PER_PIXEL: u64 = 160;

/// The memory the image will take, in bytes.
pub fn image_bytes(settings: &RenderSettings, film_json: bool) -> u64 {
    image_bytes_with(settings, film_json, &crate::film::Layers::default(), None)
}

/// The memory an image with these layers, of this window (None: all of it), takes.
pub fn image_bytes_with(
    settings: &RenderSettings,
    film_json: bool,
    layers: &crate::film::Layers,
    window: Option<crate::film::Window>,
) -> u64 {
    let (w, h) = match window {
        Some(c) => (c.width() as u64, c.height() as u64),
        None => (settings.width as u64, settings.height as u64),
    };
    let pixels = match settings.pixel_sampling {
        PixelSampling::Jittered => w * h,
        PixelSampling::Corners => (w + 1) * (h + 1) + w * h,
    };
    pixels * (BYTES_PER_PIXEL + layers.bytes_per_pixel() + if film_json { JSON_BYTES_PER_PIXEL } else { 0 })
}

/// The memory this process may still allocate: the smaller of the system's available
/// memory and the room left under a cgroup limit. None where neither can be read.
pub fn available_memory() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok().and_then(|text| {
        let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb * 1024)
    });
    let read = |f: &str| -> Option<u64> { std::fs::read_to_string(f).ok()?.trim().parse().ok() };
    let cgroup = match (read("/sys/fs/cgroup/memory.max"), read("/sys/fs/cgroup/memory.current")) {
        (Some(max), Some(used)) => Some(max.saturating_sub(used)),
        _ => None,
    };
    match (meminfo, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// An upper bound on the rays one camera ray can spawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayTree {
    /// Children a hit can cast: 2 where one material both reflects and refracts.
    pub branching: u32,
    /// The depth the tree can reach: the depth limit, or less where the cutoff stops
    /// every path sooner.
    pub depth: u32,
    /// Rays per camera sample, shadow rays included.
    pub rays_per_sample: f64,
    /// Rays in the whole render.
    pub total: f64,
}

impl RayTree {
    /// The bound for `scene` rendered with `settings`.
    pub fn bound(scene: &Scene, settings: &RenderSettings) -> RayTree {
        let physical = settings.mode == ShadingMode::Physical;
        let mut branching = 0;
        let mut k_max = 0.0f32;
        let mut splits = false;
        for m in &scene.materials {
            let transmits = !m.transmission.is_zero();
            // In physical mode a dielectric reflects by Fresnel whatever K_S says.
            let reflects = !m.specular.is_zero() || (physical && transmits);
            branching = branching.max(reflects as u32 + transmits as u32);
            let reflect_weight = if physical && transmits {
                1.0
            } else {
                m.specular.max_value()
            };
            k_max = k_max.max(reflect_weight).max(m.transmission.max_value());
            splits |= transmits && m.ior.is_dispersive();
        }
        // Depth d can be reached only while the product of d − 1 weights stays at or
        // above the cutoff.
        let cutoff = settings.cutoff as f64;
        let k = k_max as f64;
        let depth = if cutoff > 0.0 && k < 1.0 {
            let levels = if k <= 0.0 { 0.0 } else { (cutoff.ln() / k.ln()).floor() };
            (1.0 + levels.max(0.0)).min(settings.max_depth as f64) as u32
        } else {
            settings.max_depth
        };
        let b = branching as f64;
        let mut tree: f64 = (0..depth).map(|d| b.powi(d as i32)).sum();
        if splits && settings.dispersion != crate::options::Dispersion::Hero {
            // A packet splits once into single wavelengths.
            tree *= settings.wavelengths as f64;
        }
        let rays_per_sample = tree * (1.0 + scene.lights.len() as f64);
        let samples = settings.width as f64 * settings.height as f64 * settings.spp as f64;
        RayTree {
            branching,
            depth,
            rays_per_sample,
            total: rays_per_sample * samples,
        }
    }
}
