//! The film: what each camera sample leaves in the pixels around it, and the
//! finished image with its passes.
//!
//! Every sample becomes a short vector of values (1, X, Y, Z, hit, and whatever
//! passes were asked for), and a pixel keeps the filter-weighted sum of those vectors
//! in f64 ([`Accum`]). The finished pixel divides by the sum of weights: the colour
//! and coverage by all of it, the surface passes by the part that hit a surface.
//! Object and material ids keep a weight per id, for Cryptomatte's ranks and the
//! id passes.
//!
//! A render is split into bands of rows; each row's samples are splatted into a
//! small buffer of their own, and the buffers are added into the film in row order.
//! So every pixel's sums are added in the same order, whatever the thread count, and
//! a crop of the image adds exactly what the whole image adds there.

mod buffer;
mod filter;

pub use buffer::Buffer;
pub use filter::Filter;

use crate::colour::{Adaptation, ColourSpace};
use crate::integrator::CameraSample;
use crate::spectrum::{LAMBDA_MAX, LAMBDA_MIN, Wavelengths};

/// A window of pixels, half-open: columns x0..x1 and rows y0..y1, from the top left.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

impl Window {
    pub fn full(width: u32, height: u32) -> Window {
        Window {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
    pub fn pixels(&self) -> usize {
        self.width() as usize * self.height() as usize
    }
}

/// The data passes `--aov` can ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, clap::ValueEnum)]
pub enum Aov {
    /// Distance from the camera to the first hit, in scene units (channel `Z`).
    #[value(name = "Z")]
    Z,
    /// World position of the first hit (`P.X`, `P.Y`, `P.Z`).
    #[value(name = "P")]
    P,
    /// Shading normal, turned toward the camera (`N.X`, `N.Y`, `N.Z`).
    #[value(name = "N")]
    N,
    /// Geometric normal, turned toward the camera (`Ng.X`, `Ng.Y`, `Ng.Z`).
    #[value(name = "Ng")]
    Ng,
    /// Reflectance of the first hit under D65, in the output RGB space.
    #[value(name = "albedo")]
    Albedo,
    /// The object covering most of the pixel, 1-based; 0 is the background.
    #[value(name = "objectId")]
    ObjectId,
    /// The material covering most of the pixel, 1-based; 0 is the background.
    #[value(name = "materialId")]
    MaterialId,
    /// The filtered fraction of samples that hit a surface.
    #[value(name = "coverage")]
    Coverage,
    /// K_S I_R at the first hit, as RGB.
    #[value(name = "reflect")]
    Reflect,
    /// K_T I_T at the first hit, as RGB.
    #[value(name = "refract")]
    Refract,
}

impl Aov {
    pub const ALL: [Aov; 10] = [
        Aov::Z,
        Aov::P,
        Aov::N,
        Aov::Ng,
        Aov::Albedo,
        Aov::ObjectId,
        Aov::MaterialId,
        Aov::Coverage,
        Aov::Reflect,
        Aov::Refract,
    ];
}

/// Spectral bins for `--spectral`: equal bins over 360–830 nm.
#[derive(Clone, Debug, PartialEq)]
pub struct Bins {
    pub width_nm: f64,
    pub count: usize,
}

impl Bins {
    pub fn new(width_nm: f64) -> Bins {
        let span = (LAMBDA_MAX - LAMBDA_MIN) as f64;
        let count = (span / width_nm).round().max(1.0) as usize;
        Bins {
            width_nm: span / count as f64,
            count,
        }
    }
    /// The centre of bin `i`, in nm.
    pub fn centre(&self, i: usize) -> f64 {
        LAMBDA_MIN as f64 + (i as f64 + 0.5) * self.width_nm
    }
    #[inline]
    fn of(&self, lambda: f32) -> usize {
        (((lambda - LAMBDA_MIN) as f64 / self.width_nm) as usize).min(self.count - 1)
    }
}

/// What the film keeps beyond the colour: chosen by the output flags.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layers {
    pub aovs: Vec<Aov>,
    pub cryptomatte: bool,
    pub spectral: Option<Bins>,
}

impl Layers {
    /// Bytes per pixel the layers add at the busiest moment: the f64 sums, the
    /// finished f32 passes, the EXR's channels and their encoding, and (for ids) a
    /// few entries per pixel.
    pub fn bytes_per_pixel(&self) -> u64 {
        let o = Offsets::new(self);
        let extra = (o.len - BASE) as u64;
        let ids = if self.ids() { 2 * (24 + 3 * 16) } else { 0 };
        let crypto = if self.cryptomatte { 2 * 12 * 4 * 2 } else { 0 };
        extra * 8 + extra * 4 * 3 + ids + crypto
    }

    fn has(&self, a: Aov) -> bool {
        self.aovs.contains(&a)
    }
    /// Whether the samples must carry the reflected and refracted terms.
    pub fn terms(&self) -> bool {
        self.has(Aov::Reflect) || self.has(Aov::Refract)
    }

    /// Whether the film needs the surface record of each sample.
    fn surface(&self) -> bool {
        [Aov::Z, Aov::P, Aov::N, Aov::Ng, Aov::Albedo]
            .iter()
            .any(|a| self.has(*a))
    }
    fn ids(&self) -> bool {
        self.cryptomatte || self.has(Aov::ObjectId) || self.has(Aov::MaterialId)
    }
}

/// A material's albedo as XYZ under D65 of unit luminance: fixed, or K_D times a
/// texture, whose texel's spectrum is Σ w_k basis_k(λ) (the RGB upsampling, linear in
/// the RGB before its clamp): then the XYZ is Σ w_k XYZ(D65 · K_D · basis_k).
#[derive(Clone, Debug)]
pub enum Albedo {
    Fixed([f64; 3]),
    Textured {
        texture: std::sync::Arc<crate::texture::Texture>,
        /// XYZ of D65 · K_D · basis_k, for k = r, g, b.
        basis: [[f64; 3]; 3],
        /// XYZ of D65 · K_D: a grey texel is a constant spectrum, as the renderer
        /// takes it.
        plain: [f64; 3],
    },
}

impl Albedo {
    pub fn at(&self, uv: glam::Vec2) -> [f64; 3] {
        match self {
            Albedo::Fixed(xyz) => *xyz,
            Albedo::Textured { texture, basis, plain } => {
                let rgb = texture.rgb(uv);
                if rgb[0] == rgb[1] && rgb[1] == rgb[2] {
                    return plain.map(|v| v * rgb[0].clamp(0.0, 1.0) as f64);
                }
                let w = crate::spectrum::rgb_basis_weights(rgb);
                std::array::from_fn(|i| (0..3).map(|k| w[k] as f64 * basis[k][i]).sum())
            }
        }
    }
}

/// Everything that decides the film's layout: the full image, the window rendered,
/// the filter and the layers.
#[derive(Clone, Debug)]
pub struct FilmSpec {
    /// The whole image (the EXR display window).
    pub width: u32,
    pub height: u32,
    /// The pixels rendered and written (the EXR data window).
    pub window: Window,
    pub filter: Filter,
    pub layers: Layers,
    /// Each material's reflectance (K_D, or K_S + K_T where K_D is zero) as XYZ under
    /// D65 of unit luminance, for the albedo pass.
    pub albedo: Vec<Albedo>,
    /// Where each quantity sits in a pixel's sums (from `layers`, computed once).
    offsets: Offsets,
}

/// Offsets of each quantity in a pixel's value vector.
#[derive(Clone, Copy, Debug)]
struct Offsets {
    /// Total channels.
    len: usize,
    /// Hit weight, Z, P, N, Ng, albedo (16 values), when the layers need them.
    surface: Option<usize>,
    reflect: Option<usize>,
    refract: Option<usize>,
    spectral: Option<usize>,
}

/// Fixed channels: weight, X, Y, Z, hit.
const BASE: usize = 5;
const SURFACE: usize = 1 + 1 + 3 + 3 + 3 + 3;

impl Offsets {
    fn new(l: &Layers) -> Offsets {
        let mut len = BASE;
        let mut take = |on: bool, n: usize| {
            on.then(|| {
                len += n;
                len - n
            })
        };
        let surface = take(l.surface(), SURFACE);
        let reflect = take(l.has(Aov::Reflect), 3);
        let refract = take(l.has(Aov::Refract), 3);
        let spectral = take(l.spectral.is_some(), l.spectral.as_ref().map_or(0, |b| b.count));
        Offsets {
            len,
            surface,
            reflect,
            refract,
            spectral,
        }
    }
}

/// One camera sample as the film records it: position on the image and its values.
pub struct FilmSample {
    pub fx: f64,
    pub fy: f64,
    values: Vec<f64>,
    object: Option<u32>,
    material: Option<u32>,
}

/// Weight per id in one pixel, in the order ids first arrived.
type IdWeights = Vec<(u32, f64)>;

/// Filter-weighted sums over a window of pixels.
#[derive(Clone, Debug)]
pub struct Accum {
    window: Window,
    len: usize,
    sums: Vec<f64>,
    /// Objects and materials, when the layers need ids.
    ids: Option<Vec<[IdWeights; 2]>>,
}

impl Accum {
    fn new(window: Window, offsets: &Offsets, ids: bool) -> Accum {
        Accum {
            window,
            len: offsets.len,
            sums: vec![0.0; window.pixels() * offsets.len],
            ids: ids.then(|| vec![[Vec::new(), Vec::new()]; window.pixels()]),
        }
    }

    /// Add `w` times the sample to pixel (x, y), which must be in the window.
    #[inline]
    fn add(&mut self, x: u32, y: u32, w: f64, s: &FilmSample) {
        let i = (y - self.window.y0) as usize * self.window.width() as usize + (x - self.window.x0) as usize;
        for (sum, v) in self.sums[i * self.len..(i + 1) * self.len].iter_mut().zip(&s.values) {
            *sum += w * v;
        }
        if let Some(ids) = &mut self.ids {
            for (map, id) in ids[i].iter_mut().zip([s.object, s.material]) {
                if let Some(id) = id {
                    add_id(map, id, w);
                }
            }
        }
    }

    /// Add another accumulator's sums over their shared pixels.
    fn add_accum(&mut self, o: &Accum) {
        let (a, b) = (self.window, o.window);
        let (x0, x1) = (a.x0.max(b.x0), a.x1.min(b.x1));
        let (y0, y1) = (a.y0.max(b.y0), a.y1.min(b.y1));
        for y in y0..y1.max(y0) {
            for x in x0..x1.max(x0) {
                let i = (y - a.y0) as usize * a.width() as usize + (x - a.x0) as usize;
                let j = (y - b.y0) as usize * b.width() as usize + (x - b.x0) as usize;
                let n = self.len;
                for (s, v) in self.sums[i * n..(i + 1) * n]
                    .iter_mut()
                    .zip(&o.sums[j * n..(j + 1) * n])
                {
                    *s += v;
                }
                if let (Some(dst), Some(src)) = (&mut self.ids, &o.ids) {
                    for (d, s) in dst[i].iter_mut().zip(&src[j]) {
                        for &(id, w) in s {
                            add_id(d, id, w);
                        }
                    }
                }
            }
        }
    }
}

#[inline]
fn add_id(map: &mut IdWeights, id: u32, w: f64) {
    match map.iter_mut().find(|(i, _)| *i == id) {
        Some((_, sum)) => *sum += w,
        None => map.push((id, w)),
    }
}

impl FilmSpec {
    pub fn new(width: u32, height: u32, window: Window, filter: Filter, layers: Layers, albedo: Vec<Albedo>) -> Self {
        let offsets = Offsets::new(&layers);
        FilmSpec {
            width,
            height,
            window,
            filter,
            layers,
            albedo,
            offsets,
        }
    }

    #[inline]
    fn offsets(&self) -> Offsets {
        self.offsets
    }

    /// The source rows whose samples reach the window: the window's rows and the
    /// filter's margin around them, inside the image.
    pub fn source_rows(&self) -> std::ops::Range<u32> {
        let m = self.filter.margin();
        self.window.y0.saturating_sub(m)..(self.window.y1 + m).min(self.height)
    }

    /// The source columns likewise.
    pub fn source_columns(&self) -> std::ops::Range<u32> {
        let m = self.filter.margin();
        self.window.x0.saturating_sub(m)..(self.window.x1 + m).min(self.width)
    }

    /// An empty accumulator for the whole window.
    pub fn accum(&self) -> Accum {
        Accum::new(self.window, &self.offsets(), self.layers.ids())
    }

    /// An empty accumulator for what source row `y` can reach.
    pub fn row_accum(&self, y: u32) -> Accum {
        let m = self.filter.margin();
        let w = self.window;
        let rows = Window {
            x0: w.x0,
            x1: w.x1,
            y0: y.saturating_sub(m).clamp(w.y0, w.y1),
            y1: (y + m + 1).clamp(w.y0, w.y1),
        };
        Accum::new(rows, &self.offsets(), self.layers.ids())
    }

    /// A sample buffer for [`FilmSpec::fill`], reused sample after sample.
    pub fn empty_sample(&self) -> FilmSample {
        FilmSample {
            fx: 0.0,
            fy: 0.0,
            values: vec![0.0; self.offsets().len],
            object: None,
            material: None,
        }
    }

    /// Set `out` to one sample's values: what `add` splats.
    pub fn fill<const N: usize>(
        &self,
        out: &mut FilmSample,
        fx: f64,
        fy: f64,
        wl: &Wavelengths,
        xyz: [f64; 3],
        s: &CameraSample<N>,
    ) {
        let o = self.offsets();
        let values = &mut out.values;
        if o.len > BASE {
            values[BASE..].fill(0.0);
        }
        values[0] = 1.0;
        values[1..4].copy_from_slice(&xyz);
        values[4] = s.first.is_some() as u32 as f64;
        if let (Some(at), Some(v)) = (o.surface, &s.first) {
            let d = &mut values[at..at + SURFACE];
            let (n, ng) = (v.ns * v.facing, v.ng * v.facing);
            d[0] = 1.0;
            d[1] = v.t as f64;
            d[2..5].copy_from_slice(&v.p.to_array().map(f64::from));
            d[5..8].copy_from_slice(&n.to_array().map(f64::from));
            d[8..11].copy_from_slice(&ng.to_array().map(f64::from));
            let albedo = self.albedo.get(v.material as usize).map_or([0.0; 3], |a| a.at(v.uv));
            d[11..14].copy_from_slice(&albedo);
        }
        if let (Some(at), Some(v)) = (o.reflect, &s.first) {
            values[at..at + 3].copy_from_slice(&v.reflect);
        }
        if let (Some(at), Some(v)) = (o.refract, &s.first) {
            values[at..at + 3].copy_from_slice(&v.refract);
        }
        if let (Some(at), Some(bins)) = (o.spectral, &self.layers.spectral) {
            for i in 0..wl.n.min(N) {
                let b = bins.of(wl.lambda[i]);
                values[at + b] += wl.lane_weight[i] as f64 * s.l.0[i] as f64 / bins.width_nm;
            }
        }
        out.fx = fx;
        out.fy = fy;
        out.object = s.first.map(|v| v.object);
        out.material = s.first.map(|v| v.material);
    }

    /// Splat a sample into every pixel of `acc` that its filter reaches.
    #[inline]
    pub fn add(&self, acc: &mut Accum, s: &FilmSample) {
        if self.filter == Filter::Box {
            let (x, y) = (s.fx.floor() as u32, s.fy.floor() as u32);
            let w = acc.window;
            if (w.x0..w.x1).contains(&x) && (w.y0..w.y1).contains(&y) {
                acc.add(x, y, 1.0, s);
            }
            return;
        }
        let r = self.filter.radius();
        let w = acc.window;
        let lo = |c: f64, min: u32| ((c - r - 0.5).ceil().max(min as f64)) as u32;
        let hi = |c: f64, max: u32| ((c + r - 0.5).floor() + 1.0).clamp(0.0, max as f64) as u32;
        for y in lo(s.fy, w.y0)..hi(s.fy, w.y1) {
            let wy = self.filter.weight(0.0, s.fy - (y as f64 + 0.5));
            if wy == 0.0 {
                continue;
            }
            for x in lo(s.fx, w.x0)..hi(s.fx, w.x1) {
                let wt = wy * self.filter.weight(s.fx - (x as f64 + 0.5), 0.0);
                if wt != 0.0 {
                    acc.add(x, y, wt, s);
                }
            }
        }
    }

    /// Add a row's accumulator into the film's.
    pub fn fold(&self, film: &mut Accum, row: &Accum) {
        film.add_accum(row);
    }

    /// The finished image from the sums.
    pub fn finish(&self, acc: &Accum) -> Film {
        let o = self.offsets();
        let n = acc.window.pixels();
        let mut film = Film {
            width: acc.window.width(),
            height: acc.window.height(),
            display: (self.width, self.height),
            origin: (acc.window.x0, acc.window.y0),
            filter: self.filter,
            xyz: Buffer::zeroed(n),
            coverage: Buffer::zeroed(n),
            passes: Vec::new(),
            ids: [Vec::new(), Vec::new()],
            spectral: None,
        };
        let mut passes: Vec<(Pass, Vec<f32>)> = Vec::new();
        let mut want = |p: Pass, on: bool| {
            if on {
                passes.push((p, Vec::with_capacity(n * p.channels())));
            }
        };
        let l = &self.layers;
        want(Pass::Z, l.has(Aov::Z));
        want(Pass::P, l.has(Aov::P));
        want(Pass::N, l.has(Aov::N));
        want(Pass::Ng, l.has(Aov::Ng));
        want(Pass::AlbedoXyz, l.has(Aov::Albedo));
        want(Pass::ObjectId, l.has(Aov::ObjectId));
        want(Pass::MaterialId, l.has(Aov::MaterialId));
        want(Pass::Coverage, l.has(Aov::Coverage));
        want(Pass::ReflectXyz, l.has(Aov::Reflect));
        want(Pass::RefractXyz, l.has(Aov::Refract));
        let mut spectral = l
            .spectral
            .as_ref()
            .map(|b| (b.clone(), Vec::with_capacity(n * b.count)));
        for i in 0..n {
            let v = &acc.sums[i * o.len..(i + 1) * o.len];
            let inv = if v[0] != 0.0 { 1.0 / v[0] } else { 0.0 };
            film.xyz[i] = [v[1] * inv, v[2] * inv, v[3] * inv];
            let coverage = (v[4] * inv) as f32;
            film.coverage[i] = coverage;
            // Surface passes: the mean over the samples that hit.
            let (hit_inv, d) = match o.surface {
                Some(at) => {
                    let d = &v[at..at + SURFACE];
                    let hit = d[0].abs() > 1e-9 * v[0].abs();
                    (if hit { 1.0 / d[0] } else { 0.0 }, d)
                }
                None => (0.0, &v[..0]),
            };
            let top = |k: usize| -> f32 {
                acc.ids
                    .as_ref()
                    .and_then(|ids| ranked(&ids[i][k], v[0]).first().map(|(id, _)| (*id + 1) as f32))
                    .unwrap_or(0.0)
            };
            for (p, out) in &mut passes {
                match p {
                    Pass::Z => out.push(if hit_inv != 0.0 {
                        (d[1] * hit_inv) as f32
                    } else {
                        f32::INFINITY
                    }),
                    Pass::P => out.extend(d[2..5].iter().map(|c| (c * hit_inv) as f32)),
                    Pass::N => out.extend(d[5..8].iter().map(|c| (c * hit_inv) as f32)),
                    Pass::Ng => out.extend(d[8..11].iter().map(|c| (c * hit_inv) as f32)),
                    Pass::AlbedoXyz => out.extend(d[11..14].iter().map(|c| (c * hit_inv) as f32)),
                    Pass::ObjectId => out.push(top(0)),
                    Pass::MaterialId => out.push(top(1)),
                    Pass::Coverage => out.push(coverage),
                    Pass::ReflectXyz => {
                        let at = o.reflect.unwrap_or(0);
                        out.extend(v[at..at + 3].iter().map(|c| (c * inv) as f32))
                    }
                    Pass::RefractXyz => {
                        let at = o.refract.unwrap_or(0);
                        out.extend(v[at..at + 3].iter().map(|c| (c * inv) as f32))
                    }
                }
            }
            if let (Some((bins, out)), Some(at)) = (&mut spectral, o.spectral) {
                out.extend(v[at..at + bins.count].iter().map(|c| (c * inv) as f32));
            }
        }
        if let Some(ids) = &acc.ids {
            for (k, out) in film.ids.iter_mut().enumerate() {
                *out = ids
                    .iter()
                    .enumerate()
                    .map(|(i, id)| ranked(&id[k], acc.sums[i * o.len]))
                    .collect();
            }
            if !l.cryptomatte {
                film.ids = [Vec::new(), Vec::new()];
            }
        }
        film.passes = passes;
        film.spectral = spectral;
        film
    }
}

/// Each id's share of the pixel's weight, largest first (ties: smaller id first).
fn ranked(map: &IdWeights, total: f64) -> Vec<(u32, f32)> {
    let inv = if total != 0.0 { 1.0 / total } else { 0.0 };
    let mut v: Vec<(u32, f32)> = map.iter().map(|(id, w)| (*id, (w * inv) as f32)).collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    v
}

/// A data pass of the finished film. Colour passes are XYZ here; the writer turns
/// them into the output space.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    Z,
    P,
    N,
    Ng,
    AlbedoXyz,
    ObjectId,
    MaterialId,
    Coverage,
    ReflectXyz,
    RefractXyz,
}

impl Pass {
    pub fn channels(self) -> usize {
        match self {
            Pass::Z | Pass::ObjectId | Pass::MaterialId | Pass::Coverage => 1,
            _ => 3,
        }
    }
    /// The EXR layer and channel names (channel `layer.name`, or `name` alone).
    pub fn names(self) -> (&'static str, &'static [&'static str]) {
        match self {
            Pass::Z => ("", &["Z"]),
            Pass::P => ("P", &["X", "Y", "Z"]),
            Pass::N => ("N", &["X", "Y", "Z"]),
            Pass::Ng => ("Ng", &["X", "Y", "Z"]),
            Pass::AlbedoXyz => ("albedo", &["R", "G", "B"]),
            // One-channel layers, as Blender writes its own (`IndexOB.X`), so that
            // Blender shows them as passes too.
            Pass::ObjectId => ("objectId", &["X"]),
            Pass::MaterialId => ("materialId", &["X"]),
            Pass::Coverage => ("coverage", &["X"]),
            Pass::ReflectXyz => ("reflect", &["R", "G", "B"]),
            Pass::RefractXyz => ("refract", &["R", "G", "B"]),
        }
    }
    /// Whether the values are colours (XYZ, converted on output).
    pub fn is_colour(self) -> bool {
        matches!(self, Pass::AlbedoXyz | Pass::ReflectXyz | Pass::RefractXyz)
    }
    /// Whether the values must stay exact in f32 (ids, depth and position), so
    /// `--half` does not apply to them.
    pub fn keeps_f32(self) -> bool {
        matches!(self, Pass::Z | Pass::P | Pass::ObjectId | Pass::MaterialId)
    }
}

/// A finished image: the data window's pixels, row by row from the top.
#[derive(Clone, Debug)]
pub struct Film {
    /// The data window's size.
    pub width: u32,
    pub height: u32,
    /// The whole image's size (the display window).
    pub display: (u32, u32),
    /// The data window's top-left pixel in the whole image.
    pub origin: (u32, u32),
    pub filter: Filter,
    /// Filtered mean XYZ of each pixel's samples.
    pub xyz: Buffer<[f64; 3]>,
    /// Filtered fraction of each pixel's camera samples that hit a surface.
    pub coverage: Buffer<f32>,
    /// The data passes asked for, each `channels()` values per pixel.
    pub passes: Vec<(Pass, Vec<f32>)>,
    /// Cryptomatte: per pixel, each object's (then material's) share, largest first.
    pub ids: [Vec<Vec<(u32, f32)>>; 2],
    /// Spectral bins: per pixel `count` mean spectral radiances.
    pub spectral: Option<(Bins, Vec<f32>)>,
}

impl Film {
    /// A film of colour and coverage only (the SPD's corner sampling).
    pub fn beauty(width: u32, height: u32, xyz: Buffer<[f64; 3]>, coverage: Buffer<f32>) -> Film {
        Film {
            width,
            height,
            display: (width, height),
            origin: (0, 0),
            filter: Filter::Box,
            xyz,
            coverage,
            passes: Vec::new(),
            ids: [Vec::new(), Vec::new()],
            spectral: None,
        }
    }

    /// Every pixel in `space`, row by row from the top (no white adaptation).
    pub fn rgb(&self, space: ColourSpace) -> Vec<[f32; 3]> {
        self.rgb_adapted(space, Adaptation::None)
    }

    /// Every pixel in `space`, the white adapted by `adapt` where the space's white
    /// is not D65.
    pub fn rgb_adapted(&self, space: ColourSpace, adapt: Adaptation) -> Vec<[f32; 3]> {
        let convert = space.converter_adapted(adapt);
        self.xyz.iter().map(|xyz| convert(*xyz).map(|v| v as f32)).collect()
    }

    /// Alpha of every pixel: coverage when the background is black (a premultiplied
    /// image) or `coverage` is asked for, otherwise 1.
    pub fn alpha(&self, coverage: bool) -> impl Iterator<Item = f32> + '_ {
        self.coverage.iter().map(move |c| if coverage { *c } else { 1.0 })
    }
}
