//! Scenes: the TOML file ([`file`]), its validation and lowering ([`build`]), and the
//! validated scene the renderer reads: camera, lights, materials, background and the
//! acceleration structure over all shapes.

mod build;
mod camera;
mod error;
pub mod file;
mod light;
mod material;
pub mod nff;

pub use build::{SpectrumKind, parse_spectrum};
pub use camera::Camera;
pub use error::{Location, SceneError};
pub use file::{RenderDef, ShadingMode};
pub use light::{Falloff, Incident, Light, LightShape};
pub use material::Material;

use crate::accel::Accel;
use crate::spectrum::Spectrum;
use std::path::Path;
use std::time::{Duration, Instant};

/// The scene built into the binary, rendered by `snell` with no arguments.
pub const DEFAULT_SCENE: &str = include_str!("../../data/scenes/room.toml");

/// A validated scene, ready to render.
pub struct Scene {
    /// The scene's file name, for messages and metadata.
    pub name: String,
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub background: Spectrum,
    /// Σ_L I_L^A: every light's ambient spectrum, summed.
    pub ambient: Spectrum,
    pub accel: Accel,
    /// Render settings the file asks for; command-line flags override them.
    pub defaults: RenderDef,
    pub mode: ShadingMode,
    /// How long reading the file and building the BVH took.
    pub times: LoadTimes,
    /// What was read but left out (degenerate polygons, say), for the user to see.
    pub warnings: Vec<String>,
}

/// The two parts of loading a scene, as the SPD reports them.
#[derive(Clone, Copy, Debug, Default)]
pub struct LoadTimes {
    /// Reading and parsing the file, and lowering it into primitives.
    pub input: Duration,
    /// Building the acceleration structure.
    pub setup: Duration,
}

/// The scene formats snell reads, told apart by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// snell's own TOML scenes (docs/scene-format.md).
    Toml,
    /// Eric Haines' Neutral File Format, as the SPD scenes are written.
    Nff,
}

impl Format {
    /// The format of `path` by its extension: `.nff` is NFF, anything else TOML.
    pub fn of(path: &Path) -> Format {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("nff") => Format::Nff,
            _ => Format::Toml,
        }
    }
}

impl Scene {
    /// Read and validate a scene file. Relative paths in it are relative to its folder.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let start = Instant::now();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
            path: path.to_owned(),
            source,
        })?;
        let read = start.elapsed();
        let base = path.parent().unwrap_or(Path::new("."));
        let mut scene = Scene::parse_format(&text, Format::of(path), path, base)?;
        scene.times.input += read;
        Ok(scene)
    }

    /// Validate TOML scene text; `path` names it in errors, `base` resolves relative paths.
    pub fn parse(text: &str, path: &Path, base: &Path) -> Result<Scene, SceneError> {
        Scene::parse_format(text, Format::Toml, path, base)
    }

    /// Validate scene text in the given format.
    pub fn parse_format(text: &str, format: Format, path: &Path, base: &Path) -> Result<Scene, SceneError> {
        let start = Instant::now();
        let mut scene = match format {
            Format::Toml => build::build(text, path, base),
            Format::Nff => nff::parse(text, path),
        }?;
        scene.times.input = start.elapsed().saturating_sub(scene.times.setup);
        Ok(scene)
    }

    /// Every spectrum the scene emits: light intensities and ambients, emissive
    /// materials, the background. The wavelength density is built from these.
    pub fn emitters(&self) -> impl Iterator<Item = &Spectrum> {
        let lights = self.lights.iter().flat_map(|l| [&l.intensity, &l.ambient]);
        let materials = self.materials.iter().map(|m| &m.emission);
        lights.chain(materials).chain(std::iter::once(&self.background))
    }

    /// True when some material's index of refraction varies with wavelength.
    pub fn has_dispersion(&self) -> bool {
        self.materials
            .iter()
            .any(|m| m.ior.is_dispersive() && !m.transmission.is_zero())
    }
}
