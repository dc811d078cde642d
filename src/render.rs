//! Rendering: camera samples over the image, in parallel over rows with rayon.
//!
//! Every pixel sample draws its numbers from a generator keyed by (seed, pixel,
//! sample), and rows are assembled in order, so the image has the same bits for any
//! number of threads.

use crate::film::{Film, FilmRow};
use crate::integrator::{Integrator, RayCounts};
use crate::sampler::{SampleRng, strata};
use crate::scene::Scene;
use crate::settings::{PixelSampling, RenderSettings};
use rayon::prelude::*;
use std::time::{Duration, Instant};

/// A finished render and what it cost.
pub struct Rendered {
    pub film: Film,
    pub counts: RayCounts,
    pub trace_time: Duration,
    /// Samples whose radiance was NaN or infinite; they are left out of the film.
    pub nonfinite: u64,
    /// The first such sample: pixel x, y and sample index, to replay it.
    pub first_nonfinite: Option<(u32, u32, u32)>,
}

/// One finished row: film sums, rays traced, and non-finite samples.
type RowResult = (FilmRow, RayCounts, u64, Option<(u32, u32, u32)>);

/// Render `scene` with `settings`; `on_row` is called once per finished row (for a
/// progress bar), from any thread.
pub fn render(scene: &Scene, settings: &RenderSettings, on_row: &(dyn Fn() + Sync)) -> Rendered {
    if settings.pixel_sampling == PixelSampling::Corners {
        return render_corners(scene, settings, on_row);
    }
    let start = Instant::now();
    let camera = scene.camera.with_resolution(settings.width, settings.height);
    let integrator = Integrator::new(scene, settings);
    let wavelengths = integrator.wavelengths();
    let (nx, ny) = strata(settings.spp);

    let rows: Vec<RowResult> = (0..settings.height)
        .into_par_iter()
        .map(|y| {
            let mut row = FilmRow::new(settings.width);
            let mut counts = RayCounts::default();
            let mut nonfinite = 0;
            let mut first = None;
            for x in 0..settings.width {
                let pixel = y as u64 * settings.width as u64 + x as u64;
                for s in 0..settings.spp {
                    let mut rng = SampleRng::new(settings.seed, pixel, s as u64);
                    // Stratified position in the pixel
                    let (sx, sy) = (s % nx, s / nx);
                    let fx = x as f32 + (sx as f32 + rng.uniform()) / nx as f32;
                    let fy = y as f32 + (sy as f32 + rng.uniform()) / ny as f32;
                    // Wavelengths for this sample
                    let wl = wavelengths.sample(|_| rng.uniform());
                    // Trace and add to the film
                    let (l, hit) = integrator.camera_ray(&camera.ray(fx, fy), wl, &mut counts);
                    let xyz = wl.to_xyz(&l);
                    if xyz.iter().all(|v| v.is_finite()) {
                        row.add_sample(x as usize, xyz, hit);
                    } else {
                        nonfinite += 1;
                        first.get_or_insert((x, y, s));
                    }
                }
            }
            on_row();
            (row, counts, nonfinite, first)
        })
        .collect();

    let mut counts = RayCounts::default();
    let mut nonfinite = 0;
    let mut first_nonfinite = None;
    let mut film_rows = Vec::with_capacity(rows.len());
    for (row, c, n, first) in rows {
        counts += c;
        nonfinite += n;
        if first_nonfinite.is_none() {
            first_nonfinite = first;
        }
        film_rows.push(row);
    }
    let film = Film::from_rows(settings.width, settings.height, film_rows, settings.spp);
    Rendered {
        film,
        counts,
        trace_time: start.elapsed(),
        nonfinite,
        first_nonfinite,
    }
}

/// The SPD's sampling: one eye ray through every pixel corner, (w+1)×(h+1) in all,
/// and each pixel the mean of its four corners. `on_row` is called per corner row.
fn render_corners(scene: &Scene, settings: &RenderSettings, on_row: &(dyn Fn() + Sync)) -> Rendered {
    let start = Instant::now();
    let camera = scene.camera.with_resolution(settings.width, settings.height);
    let integrator = Integrator::new(scene, settings);
    let wavelengths = integrator.wavelengths();
    let (cw, ch) = (settings.width + 1, settings.height + 1);

    /// One corner row: XYZ and hit per corner, rays, and non-finite corners.
    type CornerRow = (Vec<([f64; 3], bool)>, RayCounts, u64, Option<(u32, u32, u32)>);
    let rows: Vec<CornerRow> = (0..ch)
        .into_par_iter()
        .map(|y| {
            let mut counts = RayCounts::default();
            let mut nonfinite = 0;
            let mut first = None;
            let corners = (0..cw)
                .map(|x| {
                    let corner = y as u64 * cw as u64 + x as u64;
                    let mut rng = SampleRng::new(settings.seed, corner, 0);
                    let wl = wavelengths.sample(|_| rng.uniform());
                    let (l, hit) = integrator.camera_ray(&camera.ray(x as f32, y as f32), wl, &mut counts);
                    let xyz = wl.to_xyz(&l);
                    if xyz.iter().all(|v| v.is_finite()) {
                        (xyz, hit)
                    } else {
                        nonfinite += 1;
                        first.get_or_insert((x, y, 0));
                        ([0.0; 3], hit)
                    }
                })
                .collect();
            on_row();
            (corners, counts, nonfinite, first)
        })
        .collect();

    let mut counts = RayCounts::default();
    let mut nonfinite = 0;
    let mut first_nonfinite = None;
    for (_, c, n, first) in &rows {
        counts += *c;
        nonfinite += n;
        if first_nonfinite.is_none() {
            first_nonfinite = *first;
        }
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
    Rendered {
        film,
        counts,
        trace_time: start.elapsed(),
        nonfinite,
        first_nonfinite,
    }
}
