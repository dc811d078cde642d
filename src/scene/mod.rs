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
mod ray;
mod words;

pub use build::{SpectrumKind, parse_spectrum, parse_spectrum_csv};
pub use camera::Camera;
pub use error::{Location, SceneError};
pub use light::{Falloff, Incident, Light, LightShape};
pub use material::Material;

use crate::accel::Accel;
use crate::options::RenderOptions;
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
    /// The name of each object (a TOML shape, an NFF entity), by index: what
    /// Cryptomatte and the objectId pass identify.
    pub objects: Vec<String>,
    /// Render options the file asks for; command-line flags override them.
    pub render: RenderOptions,
    /// How long reading the file and building the BVH took.
    pub times: LoadTimes,
    /// Every file the scene was read from: the scene file first (when there is one),
    /// then the meshes and tables it names. No output may replace one of these.
    pub inputs: Vec<std::path::PathBuf>,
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
    /// The JHU ray-tracing course's `.ray` files (dialects V2 to V4).
    Ray,
}

impl Format {
    /// The format of `path` by its extension: `.nff` is NFF, `.toml` TOML; any other
    /// extension is refused with a message that says which formats are read.
    pub fn of(path: &Path) -> Result<Format, SceneError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ext.eq_ignore_ascii_case("nff") {
            Ok(Format::Nff)
        } else if ext.eq_ignore_ascii_case("ray") {
            Ok(Format::Ray)
        } else if ext.eq_ignore_ascii_case("toml") {
            Ok(Format::Toml)
        } else {
            Err(SceneError::Unsupported {
                path: path.to_owned(),
                why: match ext.to_ascii_lowercase().as_str() {
                    "" => "the file has no extension".into(),
                    e => format!("the .{e} extension is not a scene format"),
                },
            })
        }
    }
}

/// How a scene is read.
#[derive(Clone, Copy, Debug, Default)]
pub struct LoadOptions {
    /// A `.ray` file's missing sub-files and textures are left out with a warning
    /// instead of being an error (`--allow-missing`).
    pub allow_missing: bool,
}

/// What a scene reader produces: everything but the BVH, for [`Scene::assemble`].
pub(crate) struct SceneParts {
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub background: Spectrum,
    /// Σ_L I_L^A, as the format defines it.
    pub ambient: Spectrum,
    pub geometry: crate::geometry::Geometry,
    /// One name per object that `geometry` began ([`crate::geometry::Geometry::begin_object`]).
    pub objects: Vec<String>,
    pub render: RenderOptions,
    /// The files read besides the scene file itself (meshes, tables).
    pub inputs: Vec<std::path::PathBuf>,
    pub warnings: Vec<String>,
}

impl Scene {
    /// The one tail of every scene reader: check the geometry's extent, warn where it
    /// is too small for f32, build the BVH (timed as setup) and name the scene.
    pub(crate) fn assemble(path: &Path, parts: SceneParts) -> Result<Scene, SceneError> {
        let SceneParts {
            camera,
            lights,
            materials,
            background,
            ambient,
            mut geometry,
            objects,
            render,
            inputs,
            mut warnings,
        } = parts;
        geometry.check_extent().map_err(|message| SceneError::Scene {
            path: path.to_owned(),
            message,
        })?;
        warnings.extend(geometry.precision_warning());
        let setup_start = Instant::now();
        // Only a textured material reads a hit's uv (for its texels and the albedo
        // pass). Instances' prototypes keep theirs.
        geometry.skip_uvs = !materials.iter().any(|m| m.textures.iter().any(Option::is_some));
        let accel = Accel::build(geometry);
        let setup = setup_start.elapsed();
        let name = path
            .file_name()
            .map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
        Ok(Scene {
            name,
            camera,
            lights,
            materials,
            background,
            ambient,
            accel,
            objects,
            render,
            inputs,
            times: LoadTimes {
                setup,
                ..Default::default()
            },
            warnings,
        })
    }

    /// Read and validate a scene file. Relative paths in it are relative to its folder.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        Scene::load_with(path, &LoadOptions::default())
    }

    /// [`Scene::load`], with `options`.
    pub fn load_with(path: &Path, options: &LoadOptions) -> Result<Scene, SceneError> {
        let start = Instant::now();
        let format = Format::of(path)?;
        let text = crate::input::read_text(path, crate::input::MAX_SCENE_BYTES, "a scene")?;
        let read = start.elapsed();
        let base = path.parent().unwrap_or(Path::new("."));
        let mut scene = Scene::parse_format_with(&text, format, path, base, options)?;
        scene.times.input += read;
        scene.inputs.insert(0, path.to_owned());
        Ok(scene)
    }

    /// Validate TOML scene text; `path` names it in errors, `base` resolves relative paths.
    pub fn parse(text: &str, path: &Path, base: &Path) -> Result<Scene, SceneError> {
        Scene::parse_format(text, Format::Toml, path, base)
    }

    /// Validate scene text in the given format.
    pub fn parse_format(text: &str, format: Format, path: &Path, base: &Path) -> Result<Scene, SceneError> {
        Scene::parse_format_with(text, format, path, base, &LoadOptions::default())
    }

    /// [`Scene::parse_format`], with `options`.
    pub fn parse_format_with(
        text: &str,
        format: Format,
        path: &Path,
        base: &Path,
        options: &LoadOptions,
    ) -> Result<Scene, SceneError> {
        let start = Instant::now();
        let mut scene = match format {
            Format::Toml => build::build(text, path, base),
            Format::Nff => nff::parse(text, path),
            Format::Ray => ray::parse(text, path, options),
        }?;
        scene.times.input = start.elapsed().saturating_sub(scene.times.setup);
        Ok(scene)
    }

    /// Every spectrum the scene emits: light intensities and ambients, emissive
    /// materials, the background. The wavelength density is built from these.
    pub fn emitters(&self) -> impl Iterator<Item = &Spectrum> {
        let lights = self.lights.iter().flat_map(|l| {
            [Some(&l.intensity), Some(&l.ambient), l.specular.as_ref()]
                .into_iter()
                .flatten()
        });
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
