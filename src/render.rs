//! Rendering: camera samples over the image (or a crop of it), in bands of rows,
//! each row in parallel with rayon into a buffer of its own.
//!
//! Every pixel sample draws its numbers from a generator keyed by (seed, pixel,
//! sample), with the pixel numbered in the whole image, and the rows' buffers are
//! added into the film in row order, so the image has the same bits for any number
//! of threads, and a crop the same bits as the whole image there.

use crate::film::{Accum, Albedo, Buffer, Film, FilmSample, FilmSpec, Layers, Window};
use crate::integrator::{CameraSample, Integrator, Occluders, PixelSample, RayCounts};
use crate::sampler::{SampleRng, jitter, strata};
use crate::scene::{Camera, Scene};
use crate::settings::{PixelSampling, RenderSettings};
use crate::spectrum::{Illuminant, SampledSpectrum, Spectrum, illuminant};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// A finished render and what it cost.
pub struct Rendered {
    pub film: Film,
    pub counts: RayCounts,
    /// Choosing the wavelength density and tabulating the scene's spectra over its
    /// packets, before any ray.
    pub spectral_time: Duration,
    /// Scene wavelength sampling: the weight α of the emitters in the density it chose.
    pub scene_weight: Option<f64>,
    pub trace_time: Duration,
    /// Samples whose radiance was NaN or infinite; they are left out of the film.
    pub nonfinite: u64,
    /// The first such sample: pixel x, y and sample index, to replay it.
    pub first_nonfinite: Option<(u32, u32, u32)>,
}

/// What some rows of a render traced: rays, and the samples that came out NaN or
/// infinite (left out of the film), with the first of them.
#[derive(Clone, Copy, Debug, Default)]
struct Tally {
    counts: RayCounts,
    nonfinite: u64,
    first: Option<(u32, u32, u32)>,
}

impl Tally {
    /// Whether a sample's XYZ may go on the film; counts it if not.
    #[inline]
    fn finite(&mut self, xyz: &[f64; 3], at: (u32, u32, u32)) -> bool {
        let ok = xyz.iter().all(|v| v.is_finite());
        if !ok {
            self.nonfinite += 1;
            self.first.get_or_insert(at);
        }
        ok
    }

    /// Add another tally; the first non-finite sample stays the earliest row's.
    fn add(&mut self, o: &Tally) {
        self.counts += o.counts;
        self.nonfinite += o.nonfinite;
        self.first = self.first.or(o.first);
    }

    fn into_rendered(self, film: Film, integrator: &Integrator, spectral_time: Duration, start: Instant) -> Rendered {
        Rendered {
            film,
            counts: self.counts,
            spectral_time,
            scene_weight: integrator.wavelengths().scene_weight(),
            trace_time: start.elapsed(),
            nonfinite: self.nonfinite,
            first_nonfinite: self.first,
        }
    }
}

/// How often to hand out the film so far, and to whom.
pub type Checkpoint<'a> = (Duration, &'a (dyn Fn(&Film) + Sync));

/// What a render writes into its film beyond the defaults: the window, the layers,
/// alpha, and a checkpoint callback.
#[derive(Default)]
pub struct FilmOptions<'a> {
    /// The pixels to render; None for the whole image.
    pub window: Option<Window>,
    pub layers: Layers,
    /// Camera rays that miss every surface add no colour (the background is seen
    /// only in reflections and through glass), so that alpha can be coverage.
    pub transparent_background: bool,
    /// Called with the film so far, at most once per interval (between bands of rows).
    pub checkpoint: Option<Checkpoint<'a>>,
}

/// Render `scene` with `settings`; `on_row` is called once per finished row (for a
/// progress bar), from any thread.
pub fn render(scene: &Scene, settings: &RenderSettings, on_row: &(dyn Fn() + Sync)) -> Rendered {
    render_until(scene, settings, on_row, &|| false).expect("a render that is never stopped finishes")
}

/// [`render`], stopped early if `stop` turns true (it is read before every pixel):
/// then None.
pub fn render_until(
    scene: &Scene,
    settings: &RenderSettings,
    on_row: &(dyn Fn() + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> Option<Rendered> {
    render_film(scene, settings, &FilmOptions::default(), on_row, stop)
}

/// The film's layout for a render of `scene`: its window, filter and layers, and the
/// materials' albedos.
pub fn film_spec(scene: &Scene, settings: &RenderSettings, options: &FilmOptions) -> FilmSpec {
    let d65 = illuminant(Illuminant::D65);
    let y65 = d65.luminance();
    let lit = |r: &Spectrum, b: &Spectrum| {
        Spectrum::from_fn(|l| (r.eval(l as f32) * b.eval(l as f32) * d65.eval(l as f32)) as f64 / y65).xyz()
    };
    let one = Spectrum::Constant(1.0);
    let albedo = scene
        .materials
        .iter()
        .map(|m| {
            let r = if m.diffuse.is_zero() {
                Spectrum::sum([&m.specular, &m.transmission].into_iter())
            } else {
                m.diffuse.clone()
            };
            match &m.textures[1] {
                Some(texture) if !m.diffuse.is_zero() => Albedo::Textured {
                    texture: texture.clone(),
                    basis: crate::spectrum::rgb_basis().each_ref().map(|b| lit(&r, b)),
                    plain: lit(&r, &one),
                },
                _ => Albedo::Fixed(lit(&r, &one)),
            }
        })
        .collect();
    FilmSpec::new(
        settings.width,
        settings.height,
        options.window.unwrap_or(Window::full(settings.width, settings.height)),
        settings.filter,
        options.layers.clone(),
        albedo,
    )
}

/// One camera sample, from pixel and sample index to what the film keeps: the one
/// per-sample function of both render loops.
struct SampleMaker<'a> {
    integrator: &'a Integrator<'a>,
    camera: Camera,
    settings: &'a RenderSettings,
    spec: &'a FilmSpec,
    strata: (u32, u32),
    transparent_background: bool,
}

impl<'a> SampleMaker<'a> {
    fn new(
        integrator: &'a Integrator<'a>,
        scene: &Scene,
        settings: &'a RenderSettings,
        spec: &'a FilmSpec,
        transparent_background: bool,
    ) -> SampleMaker<'a> {
        SampleMaker {
            integrator,
            camera: scene.camera.with_resolution(settings.width, settings.height),
            settings,
            spec,
            strata: strata(settings.spp),
            transparent_background,
        }
    }

    /// Sample `s` of pixel (x, y) into `out`, its spectra `N` lanes wide; false (and
    /// counted) when its radiance is not finite. `row` is what the row's samples
    /// before it left ([`RowState`]).
    #[allow(clippy::too_many_arguments)]
    fn sample<const N: usize>(
        &self,
        x: u32,
        y: u32,
        s: u32,
        tally: &mut Tally,
        row: &mut RowState,
        out: &mut FilmSample,
    ) -> bool {
        let settings = self.settings;
        let (nx, ny) = self.strata;
        let pixel = y as u64 * settings.width as u64 + x as u64;
        let mut rng = SampleRng::new(settings.seed, pixel, s as u64);
        // Stratified position in the pixel
        let (sx, sy) = (s % nx, s / nx);
        let fx = x as f32 + (sx as f32 + rng.uniform()) / nx as f32;
        let fy = y as f32 + (sy as f32 + rng.uniform()) / ny as f32;
        // Wavelengths for this sample, stratified over the pixel's samples
        let wavelengths = self.integrator.wavelengths();
        let wl = wavelengths.sample(jitter(settings.seed, pixel, s, settings.spp, rng.uniform()));
        let ray = self.camera.ray(fx, fy);
        let pixel = PixelSample {
            key: crate::sampler::pixel_key(settings.seed, pixel, 0),
            index: s,
            count: settings.spp,
        };
        // After a sample that saw the background, the root's node test may tell that
        // this one does too (Integrator::background_sample): the same sample and
        // counts as the full trace, without its set-up.
        let seen = if row.missed {
            self.integrator.background_sample::<N>(&ray, wl, &mut tally.counts)
        } else {
            None
        };
        let (xyz, sample) = match seen {
            Some(sample) => finish_sample(
                self.integrator,
                wl,
                sample,
                self.transparent_background,
                tally,
                (x, y, s),
            ),
            None => trace_sample::<N>(
                self.integrator,
                &ray,
                wl,
                &mut rng,
                Some(pixel),
                self.transparent_background,
                tally,
                &mut row.occluders,
                (x, y, s),
            ),
        };
        row.missed = sample.first.is_none();
        if let Some(xyz) = xyz {
            self.spec.fill(out, fx as f64, fy as f64, wl, xyz, &sample);
        }
        xyz.is_some()
    }
}

/// One camera ray traced, as both render loops trace it: its XYZ, or None (counted in
/// `tally`, `at` being pixel and sample) when the radiance is not finite, and the
/// sample. With a transparent background a ray that misses adds no colour.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn trace_sample<const N: usize>(
    integrator: &Integrator,
    ray: &crate::geometry::Ray,
    wl: &crate::spectrum::Wavelengths,
    rng: &mut SampleRng,
    pixel: Option<PixelSample>,
    transparent_background: bool,
    tally: &mut Tally,
    occluders: &mut Occluders,
    at: (u32, u32, u32),
) -> (Option<[f64; 3]>, CameraSample<N>) {
    let sample = integrator.pixel_sample_in::<N>(ray, wl, rng, pixel, &mut tally.counts, occluders);
    finish_sample(integrator, wl, sample, transparent_background, tally, at)
}

/// A camera sample's XYZ, or None (counted in `tally`) when it is not finite, and
/// the sample, its radiance zero where a transparent background is seen.
#[inline(always)]
fn finish_sample<const N: usize>(
    integrator: &Integrator,
    wl: &crate::spectrum::Wavelengths,
    mut sample: CameraSample<N>,
    transparent_background: bool,
    tally: &mut Tally,
    at: (u32, u32, u32),
) -> (Option<[f64; 3]>, CameraSample<N>) {
    if transparent_background && sample.first.is_none() {
        sample.l = SampledSpectrum::ZERO;
    }
    // A miss sees the background, whose XYZ per packet the integrator keeps.
    let xyz = match (&sample.first, transparent_background) {
        (None, false) => integrator.background_xyz(wl).unwrap_or_else(|| wl.to_xyz(&sample.l)),
        _ => wl.to_xyz(&sample.l),
    };
    (tally.finite(&xyz, at).then_some(xyz), sample)
}

/// `$body` with the const `$n` set to `$lanes`, a width of
/// [`crate::spectrum::LANE_WIDTHS`]: the one place a render's lane width, a run-time
/// value, picks the shading code compiled for it.
macro_rules! at_lane_width {
    ($lanes:expr, $n:ident => $body:expr) => {
        match $lanes {
            4 => {
                const $n: usize = 4;
                $body
            }
            8 => {
                const $n: usize = 8;
                $body
            }
            16 => {
                const $n: usize = 16;
                $body
            }
            _ => {
                const $n: usize = crate::spectrum::MAX_WAVELENGTHS;
                $body
            }
        }
    };
}

/// What one row's samples hand on to the next: the shadow cache (see
/// `Occluders`), and whether the last camera ray saw the background. Each row starts
/// afresh, so that what a row does does not depend on the thread that traces it.
#[derive(Default)]
struct RowState {
    occluders: Occluders,
    missed: bool,
}

/// One row of the film's samples, in spectra `N` lanes wide, stopping early if
/// `stop` turns true.
fn film_row<const N: usize>(
    maker: &SampleMaker,
    y: u32,
    columns: std::ops::Range<u32>,
    stop: &(dyn Fn() -> bool + Sync),
) -> (Accum, Tally) {
    let spec = maker.spec;
    let mut acc = spec.row_accum(y);
    let mut tally = Tally::default();
    let mut row = RowState::default();
    let mut sample = spec.empty_sample();
    for x in columns {
        if stop() {
            break;
        }
        for s in 0..maker.settings.spp {
            if maker.sample::<N>(x, y, s, &mut tally, &mut row, &mut sample) {
                spec.add(&mut acc, &sample);
            }
        }
    }
    (acc, tally)
}

/// Rows traced in parallel before their buffers are added into the film: enough to
/// keep every thread busy, few enough that the buffers stay small and checkpoints
/// come often.
fn band_rows() -> usize {
    (rayon::current_num_threads() * 8).max(16)
}

/// Render the film `options` describe.
pub fn render_film(
    scene: &Scene,
    settings: &RenderSettings,
    options: &FilmOptions,
    on_row: &(dyn Fn() + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> Option<Rendered> {
    render_film_banded(scene, settings, options, on_row, stop, band_rows())
}

/// [`render_film`] with bands of `band` rows (checkpoints come between bands; the
/// image does not depend on the band size).
pub fn render_film_in_bands(
    scene: &Scene,
    settings: &RenderSettings,
    options: &FilmOptions,
    band: usize,
) -> Option<Rendered> {
    render_film_banded(scene, settings, options, &|| {}, &|| false, band.max(1))
}

fn render_film_banded(
    scene: &Scene,
    settings: &RenderSettings,
    options: &FilmOptions,
    on_row: &(dyn Fn() + Sync),
    stop: &(dyn Fn() -> bool + Sync),
    band: usize,
) -> Option<Rendered> {
    if settings.pixel_sampling == PixelSampling::Corners {
        return render_corners(scene, settings, on_row, stop);
    }
    let spectral_start = Instant::now();
    let spec = film_spec(scene, settings, options);
    let integrator = Integrator::new(scene, settings)
        .with_stop(stop)
        .with_terms(spec.layers.terms());
    let spectral_time = spectral_start.elapsed();
    let start = Instant::now();
    let maker = SampleMaker::new(&integrator, scene, settings, &spec, options.transparent_background);
    let columns = spec.source_columns();
    let rows: Vec<u32> = spec.source_rows().collect();
    let mut film = spec.accum();
    let mut total = Tally::default();
    let mut last_checkpoint = Instant::now();
    for band in rows.chunks(band) {
        let done: Vec<(Accum, Tally)> = band
            .par_iter()
            // One row per job (ROW_JOBS).
            .with_max_len(1)
            .map(|&y| {
                let row = at_lane_width!(integrator.lanes(), N => film_row::<N>(&maker, y, columns.clone(), stop));
                on_row();
                row
            })
            .collect();
        for (acc, tally) in &done {
            spec.fold(&mut film, acc);
            total.add(tally);
        }
        if stop() {
            return None;
        }
        if let Some((every, write)) = options.checkpoint
            && last_checkpoint.elapsed() >= every
            && band.last() != rows.last()
        {
            write(&spec.finish(&film));
            last_checkpoint = Instant::now();
        }
    }
    let film = spec.finish(&film);
    Some(total.into_rendered(film, &integrator, spectral_time, start))
}

// ROW_JOBS: rows are handed to the threads one at a time. Left to itself, rayon
// splits a range into a few chunks per thread and splits a chunk further only when
// another thread steals it, so one thread could be left with the last, costliest
// chunk of rows (glass near the top of mount) while the other idled: two threads
// gave 1.4-1.8x one. A row is thousands of rays, so a job per row costs nothing.

/// One row of pixel corners: each corner's XYZ and whether its ray hit, and the
/// row's tally. The XYZ is kept as the f32 sums it is rounded up from
/// ([`crate::spectrum::Wavelengths::to_xyz`]), so nothing is lost, in half the memory.
type CornerRow = (Vec<Corner>, Tally);

/// One pixel corner: its XYZ and whether its ray hit.
type Corner = ([f32; 3], bool);

/// One row of the film being written: its XYZ and its coverage.
type PixelRow<'a> = (&'a mut [[f64; 3]], &'a mut [f32]);

/// Corner row `y` of the SPD's sampling, its spectra `N` lanes wide; a corner whose
/// radiance is not finite counts as black.
fn corner_row<const N: usize>(
    integrator: &Integrator,
    camera: &Camera,
    settings: &RenderSettings,
    y: u32,
    stop: &(dyn Fn() -> bool + Sync),
) -> CornerRow {
    let mut tally = Tally::default();
    let mut row = RowState::default();
    let cw = settings.width + 1;
    // Sized up front: a row collected from an iterator of unknown length grew by
    // reallocation.
    let mut corners = Vec::with_capacity(cw as usize);
    for x in 0..cw {
        if stop() {
            break;
        }
        let corner = y as u64 * cw as u64 + x as u64;
        let mut rng = SampleRng::new(settings.seed, corner, 0);
        let wl = integrator.wavelengths().sample(rng.uniform());
        let ray = camera.ray(x as f32, y as f32);
        // After a corner that saw the background, this one likely does too, and the
        // root's node test may tell so (Integrator::background_seen), with the same
        // XYZ and counts as the full trace. Not tried after a hit, where it would be
        // a second test of the ray that mostly fails.
        if row.missed
            && let Some(xyz) = integrator.background_seen::<N>(&ray, wl, &mut tally.counts)
        {
            let xyz = tally.finite(&xyz, (x, y, 0)).then_some(xyz);
            corners.push((xyz.map_or([0.0; 3], |c| c.map(|v| v as f32)), false));
            continue;
        }
        let (xyz, sample) = trace_sample::<N>(
            integrator,
            &ray,
            wl,
            &mut rng,
            None,
            false,
            &mut tally,
            &mut row.occluders,
            (x, y, 0),
        );
        row.missed = sample.first.is_none();
        corners.push((xyz.map_or([0.0; 3], |c| c.map(|v| v as f32)), !row.missed));
    }
    (corners, tally)
}

/// A corner row's slot, locked (a poisoned lock still holds whole rows: each is
/// stored in one assignment).
fn lock_row(m: &Mutex<Option<Vec<Corner>>>) -> std::sync::MutexGuard<'_, Option<Vec<Corner>>> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A row of pixels, each the mean of its four corners from the corner rows `above`
/// and `below` (one corner longer), summed in a fixed order.
fn average_corners(above: &[Corner], below: &[Corner], (xyz, coverage): &mut PixelRow) {
    for x in 0..xyz.len() {
        let (mut sum, mut hits) = ([0.0f64; 3], 0u32);
        for corners in [above, below] {
            for (c, hit) in &corners[x..x + 2] {
                for (s, v) in sum.iter_mut().zip(c) {
                    *s += f64::from(*v);
                }
                hits += *hit as u32;
            }
        }
        xyz[x] = sum.map(|c| c * 0.25);
        coverage[x] = (hits as f64 * 0.25) as f32;
    }
}

/// The SPD's sampling: one eye ray through every pixel corner, (w+1)×(h+1) in all,
/// and each pixel the mean of its four corners. `on_row` is called per corner row.
fn render_corners(
    scene: &Scene,
    settings: &RenderSettings,
    on_row: &(dyn Fn() + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> Option<Rendered> {
    let spectral_start = Instant::now();
    let camera = scene.camera.with_resolution(settings.width, settings.height);
    let integrator = Integrator::new(scene, settings).with_stop(stop);
    let spectral_time = spectral_start.elapsed();
    let start = Instant::now();
    let ch = settings.height + 1;

    // Each pixel is the mean of its four corners, summed in a fixed order. Pixel row
    // y is averaged as soon as corner rows y and y + 1 are both done, by the job that
    // finishes the second of them, and a corner row is freed once both pixel rows
    // beside it are averaged. So a thread's next row reuses the memory of one it
    // freed: fresh pages cost a fault each, and keeping every row until the end took
    // a twentieth of tetra's trace in page faults.
    let (w, h) = (settings.width as usize, settings.height as usize);
    // In huge pages where the system has them: the film's first touch is part of the
    // trace (crate::film::Buffer).
    let mut xyz = Buffer::zeroed(w * h);
    let mut coverage = Buffer::zeroed(w * h);
    let rows: Vec<Mutex<Option<Vec<Corner>>>> = (0..ch).map(|_| Mutex::new(None)).collect();
    let tallies: Vec<OnceLock<Tally>> = (0..ch).map(|_| OnceLock::new()).collect();
    // Per pixel row, how many of its two corner rows are done; per corner row, how
    // many of the pixel rows beside it are not yet averaged.
    let arrived: Vec<AtomicU8> = (0..h).map(|_| AtomicU8::new(0)).collect();
    let users: Vec<AtomicU8> = (0..ch as usize)
        .map(|y| AtomicU8::new(u8::from(y > 0) + u8::from(y < h)))
        .collect();
    let pixel_rows: Vec<Mutex<PixelRow>> = xyz
        .chunks_mut(w.max(1))
        .zip(coverage.chunks_mut(w.max(1)))
        .map(Mutex::new)
        .collect();
    (0..ch as usize)
        .into_par_iter()
        // One row per job (ROW_JOBS).
        .with_max_len(1)
        .for_each(|y| {
            let (corners, tally) =
                at_lane_width!(integrator.lanes(), N => corner_row::<N>(&integrator, &camera, settings, y as u32, stop));
            *lock_row(&rows[y]) = Some(corners);
            let _ = tallies[y].set(tally);
            // Pixel rows y − 1 and y lie between this corner row and its neighbours.
            for py in y.saturating_sub(1)..(y + 1).min(h) {
                // The second to arrive averages (the counter orders the other row's
                // writes before these reads), then frees what no pixel row needs.
                if arrived[py].fetch_add(1, Ordering::AcqRel) != 1 {
                    continue;
                }
                {
                    let (above, below) = (lock_row(&rows[py]), lock_row(&rows[py + 1]));
                    let (above, below) = (above.as_deref().unwrap_or(&[]), below.as_deref().unwrap_or(&[]));
                    // A row cut short by `stop` is never averaged: the render is dropped.
                    if w > 0 && above.len() == w + 1 && below.len() == w + 1 {
                        let mut out = pixel_rows[py].lock().unwrap_or_else(|e| e.into_inner());
                        average_corners(above, below, &mut out);
                    }
                }
                for r in [py, py + 1] {
                    if users[r].fetch_sub(1, Ordering::AcqRel) == 1 {
                        drop(lock_row(&rows[r]).take());
                    }
                }
            }
            on_row();
        });
    drop(pixel_rows);

    if stop() {
        return None;
    }
    let mut total = Tally::default();
    for tally in &tallies {
        // (Every job sets its row's tally; a missing one would mean no render.)
        total.add(tally.get()?);
    }
    let film = Film::beauty(settings.width, settings.height, xyz, coverage);
    Some(total.into_rendered(film, &integrator, spectral_time, start))
}

/// The work of each row of a render, as counted by its rays' node visits and
/// primitive tests (the traversal, which dominates the time): a deterministic cost
/// estimate, from a render as cheap as `settings` make it.
pub fn row_costs(scene: &Scene, settings: &RenderSettings) -> Vec<u64> {
    let spec = film_spec(scene, settings, &FilmOptions::default());
    let integrator = Integrator::new(scene, settings);
    let maker = SampleMaker::new(&integrator, scene, settings, &spec, false);
    (0..settings.height)
        .into_par_iter()
        .map(|y| {
            let mut tally = Tally::default();
            let mut row = RowState::default();
            let mut sample = spec.empty_sample();
            for x in 0..settings.width {
                for s in 0..settings.spp {
                    at_lane_width!(integrator.lanes(), N => maker.sample::<N>(x, y, s, &mut tally, &mut row, &mut sample));
                }
            }
            let c = tally.counts;
            c.node_visits + c.prim_tests + c.total()
        })
        .collect()
}
