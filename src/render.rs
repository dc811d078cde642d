//! Rendering: camera samples over the image, in parallel over rows with rayon.
//!
//! Every pixel sample draws its numbers from a generator keyed by (seed, pixel,
//! sample), and rows are assembled in order, so the image has the same bits for any
//! number of threads.

use crate::film::{Film, FilmRow};
use crate::integrator::{Integrator, RayCounts};
use crate::sampler::{SampleRng, jitter, strata};
use crate::scene::Scene;
use crate::settings::{PixelSampling, RenderSettings};
use rayon::prelude::*;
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
    if settings.pixel_sampling == PixelSampling::Corners {
        return render_corners(scene, settings, on_row, stop);
    }
    let spectral_start = Instant::now();
    let camera = scene.camera.with_resolution(settings.width, settings.height);
    let integrator = Integrator::new(scene, settings).with_stop(stop);
    let spectral_time = spectral_start.elapsed();
    let start = Instant::now();
    let wavelengths = integrator.wavelengths();
    let (nx, ny) = strata(settings.spp);

    let rows: Vec<(FilmRow, Tally)> = (0..settings.height)
        .into_par_iter()
        .map(|y| {
            let mut row = FilmRow::new(settings.width);
            let mut tally = Tally::default();
            for x in 0..settings.width {
                if stop() {
                    break;
                }
                let pixel = y as u64 * settings.width as u64 + x as u64;
                for s in 0..settings.spp {
                    let mut rng = SampleRng::new(settings.seed, pixel, s as u64);
                    // Stratified position in the pixel
                    let (sx, sy) = (s % nx, s / nx);
                    let fx = x as f32 + (sx as f32 + rng.uniform()) / nx as f32;
                    let fy = y as f32 + (sy as f32 + rng.uniform()) / ny as f32;
                    // Wavelengths for this sample, stratified over the pixel's samples
                    let wl = wavelengths.sample(jitter(settings.seed, pixel, s, settings.spp, rng.uniform()));
                    // Trace and add to the film
                    let (l, hit) = integrator.camera_ray(&camera.ray(fx, fy), wl, &mut tally.counts);
                    let xyz = wl.to_xyz(&l);
                    if tally.finite(&xyz, (x, y, s)) {
                        row.add_sample(x as usize, xyz, hit);
                    }
                }
            }
            on_row();
            (row, tally)
        })
        .collect();

    let mut total = Tally::default();
    let mut film_rows = Vec::with_capacity(rows.len());
    for (row, tally) in rows {
        total.add(&tally);
        film_rows.push(row);
    }
    if stop() {
        return None;
    }
    let film = Film::from_rows(settings.width, settings.height, film_rows, settings.spp);
    Some(total.into_rendered(film, &integrator, spectral_time, start))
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
    let wavelengths = integrator.wavelengths();
    let (cw, ch) = (settings.width + 1, settings.height + 1);

    /// One row of corners: XYZ and hit per corner.
    type CornerRow = (Vec<([f64; 3], bool)>, Tally);
    let rows: Vec<CornerRow> = (0..ch)
        .into_par_iter()
        .map(|y| {
            let mut tally = Tally::default();
            let corners = (0..cw)
                .take_while(|_| !stop())
                .map(|x| {
                    let corner = y as u64 * cw as u64 + x as u64;
                    let mut rng = SampleRng::new(settings.seed, corner, 0);
                    let wl = wavelengths.sample(rng.uniform());
                    let (l, hit) = integrator.camera_ray(&camera.ray(x as f32, y as f32), wl, &mut tally.counts);
                    let xyz = wl.to_xyz(&l);
                    (if tally.finite(&xyz, (x, y, 0)) { xyz } else { [0.0; 3] }, hit)
                })
                .collect();
            on_row();
            (corners, tally)
        })
        .collect();

    if stop() {
        return None;
    }
    let mut total = Tally::default();
    for (_, tally) in &rows {
        total.add(tally);
    }
    let film_rows = rows
        .windows(2)
        .map(|pair| {
            let mut row = FilmRow::new(settings.width);
            for x in 0..settings.width as usize {
                for corners in [&pair[0].0, &pair[1].0] {
                    for (xyz, hit) in &corners[x..x + 2] {
                        row.add_sample(x, *xyz, *hit);
                    }
                }
            }
            row
        })
        .collect();
    let film = Film::from_rows(settings.width, settings.height, film_rows, 4);
    Some(total.into_rendered(film, &integrator, spectral_time, start))
}
