//! The tiles of a farm render and the plan file that records them.

use crate::film::Window;
use crate::options::RenderOptions;
use crate::scene::Scene;
use crate::settings::RenderSettings;
use std::path::{Path, PathBuf};

/// The plan's format version; a farm folder written by another version is refused.
pub const PLAN_VERSION: u32 = 1;

/// One tile: its index in the job array and its crop.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tile {
    pub index: usize,
    /// x0, y0, x1, y1, ends exclusive (as `--crop`).
    pub crop: [u32; 4],
    /// The estimated share of the frame's work (from the pre-pass), 0 to 1.
    pub cost: f64,
}

impl Tile {
    pub fn window(&self) -> Window {
        let [x0, y0, x1, y1] = self.crop;
        Window { x0, y0, x1, y1 }
    }
    pub fn crop_arg(&self) -> String {
        let [x0, y0, x1, y1] = self.crop;
        format!("{x0},{y0},{x1},{y1}")
    }
}

/// A job the farm submitted.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Job {
    /// `tiles` (a job array) or `merge`.
    pub kind: String,
    pub id: String,
    /// For a tile array: the tile indices it renders.
    #[serde(default)]
    pub tiles: Vec<usize>,
}

/// Everything a tile or merge job needs, in the farm folder's `plan.json`.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    pub version: u32,
    /// Absolute paths: the jobs may start in any folder on any node.
    pub snell: PathBuf,
    pub scene: PathBuf,
    pub output: PathBuf,
    /// The render flags, passed to every tile's `snell render` as given.
    pub render_args: Vec<String>,
    pub width: u32,
    pub height: u32,
    pub tiles: Vec<Tile>,
    pub jobs: Vec<Job>,
}

impl Plan {
    /// The farm folder of an output: `OUT.exr.farm` beside it.
    pub fn folder_of(output: &Path) -> PathBuf {
        let mut name = output.file_name().unwrap_or_default().to_owned();
        name.push(".farm");
        output.with_file_name(name)
    }
    pub fn folder(&self) -> PathBuf {
        Plan::folder_of(&self.output)
    }
    pub fn tile_path(&self, i: usize) -> PathBuf {
        self.folder().join("tiles").join(format!("tile-{i}.exr"))
    }
    pub fn tile_log(&self, i: usize) -> PathBuf {
        self.folder().join("logs").join(format!("tile-{i}.log"))
    }
    pub fn path(folder: &Path) -> PathBuf {
        folder.join("plan.json")
    }

    /// Read the plan of the farm render that writes `output`.
    pub fn load(output: &Path) -> Result<Plan, String> {
        let folder = Plan::folder_of(output);
        let path = Plan::path(&folder);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            format!(
                "cannot read {} ({e}); was {} submitted with `snell farm submit`?",
                path.display(),
                output.display()
            )
        })?;
        let plan: Plan = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        if plan.version != PLAN_VERSION {
            return Err(format!(
                "{} is a version {} plan; this snell reads version {PLAN_VERSION}",
                path.display(),
                plan.version
            ));
        }
        Ok(plan)
    }

    /// Write the plan (atomically).
    pub fn save(&self) -> Result<(), crate::output::OutputError> {
        let text = serde_json::to_string_pretty(self).expect("a plan serialises") + "\n";
        crate::output::write_text_atomically(&Plan::path(&self.folder()), &text)
    }
}

/// The settings of the cost pre-pass: the render at a quarter of its size (at least
/// 16 rows), one sample per pixel: for a 4K frame at spp 256, 1/4096 of its samples.
pub fn prepass_settings(settings: &RenderSettings, scene: &Scene) -> Option<RenderSettings> {
    let scale = (settings.height as f64 / 4.0).max(16.0).min(settings.height as f64) / settings.height as f64;
    let options = RenderOptions {
        width: Some(((settings.width as f64 * scale).round() as u32).max(1)),
        height: Some(((settings.height as f64 * scale).round() as u32).max(1)),
        spp: Some(1),
        wavelengths: Some(settings.wavelengths as u32),
        wavelength_sampling: Some(settings.sampling),
        max_depth: Some(settings.max_depth),
        cutoff: Some(settings.cutoff as f64),
        mode: Some(settings.mode),
        seed: Some(settings.seed),
        dispersion: Some(settings.dispersion),
        ..Default::default()
    };
    RenderSettings::for_scene(&options, scene).ok()
}

/// The estimated cost of each of the frame's `height` rows, from the pre-pass's rows.
pub fn row_costs(scene: &Scene, settings: &RenderSettings) -> Vec<f64> {
    let Some(pre) = prepass_settings(settings, scene) else {
        return vec![1.0; settings.height as usize];
    };
    let low = crate::render::row_costs(scene, &pre);
    (0..settings.height)
        .map(|y| {
            let at = ((y as f64 + 0.5) / settings.height as f64 * low.len() as f64) as usize;
            // Every row costs something (its camera rays), so no strip is empty of work.
            low[at.min(low.len() - 1)] as f64 + 1.0
        })
        .collect()
}

/// `n` full-width strips of rows whose estimated costs are as equal as rows allow
/// (greedy cuts at the cumulative cost's multiples of total / n). Each strip has at
/// least one row; `n` is at most the height.
pub fn plan_strips(costs: &[f64], width: u32, n: usize) -> Vec<Tile> {
    let height = costs.len();
    let n = n.clamp(1, height.max(1));
    let total: f64 = costs.iter().sum();
    let mut cuts = vec![0usize];
    let mut acc = 0.0;
    let mut next = 1;
    for (y, c) in costs.iter().enumerate() {
        let before = acc;
        acc += c;
        while next < n && acc >= total * next as f64 / n as f64 {
            // Cut before or after this row, whichever is nearer the target.
            let target = total * next as f64 / n as f64;
            let cut = if target - before < acc - target { y } else { y + 1 };
            let cut = cut.max(cuts.last().unwrap() + 1);
            cuts.push(cut);
            next += 1;
        }
    }
    cuts.push(height);
    // Leave room for every remaining strip to have a row.
    for k in 1..cuts.len() - 1 {
        let most = height - (cuts.len() - 1 - k);
        cuts[k] = cuts[k].max(cuts[k - 1] + 1).min(most);
    }
    cuts.dedup();
    cuts.windows(2)
        .enumerate()
        .map(|(index, w)| Tile {
            index,
            crop: [0, w[0] as u32, width, w[1] as u32],
            cost: costs[w[0]..w[1]].iter().sum::<f64>() / total.max(f64::MIN_POSITIVE),
        })
        .collect()
}

/// Strips of (nearly) equal height, for comparison (`cargo bench --bench farm`).
pub fn equal_strips(costs: &[f64], width: u32, n: usize) -> Vec<Tile> {
    let flat = vec![1.0; costs.len()];
    let mut tiles = plan_strips(&flat, width, n);
    let total: f64 = costs.iter().sum();
    for t in &mut tiles {
        t.cost = costs[t.crop[1] as usize..t.crop[3] as usize].iter().sum::<f64>() / total;
    }
    tiles
}
