//! What a render did, counted as it goes: rays by kind (the SPD's statistics),
//! ray–primitive tests and BVH node visits. Each thread counts into its own
//! [`RayCounts`]; the sums are exact and do not depend on the thread count.

use serde::Serialize;

/// Rays traced, by kind, and the work of finding their hits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct RayCounts {
    /// Eye rays, and how many of them hit a surface.
    pub camera: u64,
    pub camera_hits: u64,
    pub reflection: u64,
    pub refraction: u64,
    pub shadow: u64,
    /// Packets split into single wavelengths at a dispersive interface.
    pub splits: u64,
    /// Ray–primitive intersection tests, every kind of ray together.
    pub prim_tests: u64,
    /// BVH nodes whose children's boxes were tested (the wide BVH tests up to 8 at once).
    pub node_visits: u64,
}

impl RayCounts {
    pub fn total(&self) -> u64 {
        self.camera + self.reflection + self.refraction + self.shadow
    }
}

impl std::ops::AddAssign for RayCounts {
    fn add_assign(&mut self, o: RayCounts) {
        self.camera += o.camera;
        self.camera_hits += o.camera_hits;
        self.reflection += o.reflection;
        self.refraction += o.refraction;
        self.shadow += o.shadow;
        self.splits += o.splits;
        self.prim_tests += o.prim_tests;
        self.node_visits += o.node_visits;
    }
}

/// Everything `--stats` reports about one render: the SPD's counts and times.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub scene: String,
    pub width: u32,
    pub height: u32,
    pub primitives: usize,
    pub lights: usize,
    #[serde(flatten)]
    pub counts: RayCounts,
    /// Seconds: reading the file, building the BVH, choosing the wavelength density
    /// and tabulating the scene's spectra over its packets, tracing, and all four.
    pub input_seconds: f64,
    pub setup_seconds: f64,
    pub spectral_seconds: f64,
    pub trace_seconds: f64,
    pub total_seconds: f64,
    /// Every kind of ray per second of trace time.
    pub rays_per_second: f64,
    /// The worker threads, and the CPUs they were pinned to, thread i to the i-th
    /// (empty when they were left to the scheduler: src/workers.rs).
    pub threads: usize,
    pub pinned_cpus: Vec<usize>,
}

impl std::fmt::Display for Report {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        let c = &self.counts;
        let pct = |a: u64, b: u64| if b == 0 { 0.0 } else { 100.0 * a as f64 / b as f64 };
        writeln!(
            f,
            "{}: {}x{}, {} primitives, {} lights",
            self.scene, self.width, self.height, self.primitives, self.lights
        )?;
        writeln!(
            f,
            "  eye rays          {:>12}  ({} hit, {:.1}%)",
            c.camera,
            c.camera_hits,
            pct(c.camera_hits, c.camera)
        )?;
        writeln!(f, "  reflection rays   {:>12}", c.reflection)?;
        writeln!(f, "  refraction rays   {:>12}", c.refraction)?;
        writeln!(f, "  shadow rays       {:>12}", c.shadow)?;
        writeln!(f, "  all rays          {:>12}", c.total())?;
        writeln!(f, "  dispersive splits {:>12}", c.splits)?;
        writeln!(
            f,
            "  primitive tests   {:>12}  ({:.2} per ray)",
            c.prim_tests,
            c.prim_tests as f64 / c.total().max(1) as f64
        )?;
        writeln!(
            f,
            "  BVH node visits   {:>12}  ({:.2} per ray)",
            c.node_visits,
            c.node_visits as f64 / c.total().max(1) as f64
        )?;
        writeln!(
            f,
            "  time: input {:.3} s, setup {:.3} s, spectral setup {:.3} s, trace {:.3} s, total {:.3} s",
            self.input_seconds, self.setup_seconds, self.spectral_seconds, self.trace_seconds, self.total_seconds
        )?;
        writeln!(f, "  {:.2} M rays/s", self.rays_per_second / 1e6)?;
        match self.pinned_cpus.as_slice() {
            [] => write!(f, "  worker threads: {}, left to the scheduler", self.threads),
            cpus => write!(f, "  worker threads: {}, pinned to CPUs {cpus:?}", self.threads),
        }
    }
}
