//! Lane widths: a render of n wavelengths carries its spectra in the narrowest of
//! 4, 8, 16 or 32 lanes that holds them. Every lane op is per lane and every decision
//! (the cutoff, zero tests, dispersion groups) reads only the packet's lanes, so the
//! narrow width must give the 32-lane radiance to the bit: here on every example
//! scene, in both shading modes, with every dispersion strategy, with the reflect
//! and refract terms kept, and at every packet size across the width boundaries.

use crate::common::{data_dir, settings};
use snell::integrator::{Integrator, RayCounts};
use snell::options::{Dispersion, RenderOptions, ShadingMode};
use snell::sampler::SampleRng;
use snell::scene::Scene;
use snell::spectrum::{MAX_WAVELENGTHS, lane_width};

/// What one camera sample gives at width `N`: the bits of its packet's lanes, its XYZ,
/// the first hit's distance and terms, and its ray counts.
type Sample = (Vec<u32>, [u64; 3], Option<(u32, [u64; 3], [u64; 3])>, RayCounts);

fn sample_at<const N: usize>(int: &Integrator, x: f32, y: f32, scene: &Scene, key: u64) -> Sample {
    let camera = scene.camera.with_resolution(24, 18);
    let mut rng = SampleRng::new(3, key, 0);
    let wl = int.wavelengths().sample(rng.uniform());
    let mut counts = RayCounts::default();
    let s = int.pixel_sample_in::<N>(
        &camera.ray(x, y),
        wl,
        &mut rng,
        None,
        &mut counts,
        &mut Default::default(),
    );
    let bits = |v: [f64; 3]| v.map(f64::to_bits);
    (
        s.l.0[..wl.n].iter().map(|v| v.to_bits()).collect(),
        bits(wl.to_xyz(&s.l)),
        s.first.map(|f| (f.t.to_bits(), bits(f.reflect), bits(f.refract))),
        counts,
    )
}

/// Every camera sample of a 24 × 18 grid at the render's width and at 32 lanes;
/// returns how many samples saw a surface, and how many dispersive splits they made.
fn compare(scene: &Scene, o: RenderOptions, what: &str) -> (usize, u64) {
    let set = settings(scene, o);
    let n = set.wavelengths;
    for keep in [false, true] {
        let int = Integrator::new(scene, &set).with_terms(keep);
        assert_eq!(int.lanes(), lane_width(n), "{what}: n = {n}");
        let (mut hits, mut splits) = (0, 0);
        for j in 0..18 {
            for i in 0..24 {
                let (x, y) = (i as f32 + 0.37, j as f32 + 0.61);
                let key = (j * 24 + i) as u64;
                let narrow = match int.lanes() {
                    4 => sample_at::<4>(&int, x, y, scene, key),
                    8 => sample_at::<8>(&int, x, y, scene, key),
                    16 => sample_at::<16>(&int, x, y, scene, key),
                    _ => sample_at::<MAX_WAVELENGTHS>(&int, x, y, scene, key),
                };
                let wide = sample_at::<MAX_WAVELENGTHS>(&int, x, y, scene, key);
                assert_eq!(
                    narrow.0, wide.0,
                    "{what}: n = {n}, terms {keep}, pixel ({i}, {j}): radiance"
                );
                assert_eq!(narrow.1, wide.1, "{what}: n = {n}, pixel ({i}, {j}): XYZ");
                assert_eq!(narrow.2, wide.2, "{what}: n = {n}, pixel ({i}, {j}): first hit");
                assert_eq!(narrow.3, wide.3, "{what}: n = {n}, pixel ({i}, {j}): ray counts");
                hits += narrow.2.is_some() as usize;
                splits += narrow.3.splits;
            }
        }
        if keep {
            return (hits, splits);
        }
    }
    unreachable!()
}

#[test]
fn narrow_lanes_give_the_32_lane_bits_on_every_example_scene() {
    let dir = data_dir().join("scenes");
    let mut scenes: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 7, "the example scenes are missing");
    for path in &scenes {
        let scene = Scene::load(path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy();
        for n in [1, 3, 4, 5, 8, 9, 16, 17, 31] {
            for mode in [ShadingMode::Classic, ShadingMode::Physical] {
                let o = RenderOptions {
                    wavelengths: Some(n),
                    mode: Some(mode),
                    light_samples: Some(2),
                    ..Default::default()
                };
                let (hits, _) = compare(&scene, o, &format!("{name} {mode:?}"));
                assert!(hits > 0, "{name}: the grid sees no surface, so it tests nothing");
            }
        }
    }
}

#[test]
fn narrow_lanes_give_the_32_lane_bits_under_every_dispersion_strategy() {
    for file in ["prism.toml", "gem.toml"] {
        let scene = Scene::load(&data_dir().join("scenes").join(file)).unwrap();
        assert!(scene.has_dispersion());
        for dispersion in [Dispersion::Adaptive, Dispersion::Split, Dispersion::Hero] {
            for n in [2, 7, 8, 12, 16, 24] {
                let o = RenderOptions {
                    wavelengths: Some(n),
                    dispersion: Some(dispersion),
                    ..Default::default()
                };
                let (_, splits) = compare(&scene, o, &format!("{file} {dispersion:?}"));
                assert!(
                    splits > 0,
                    "{file} {dispersion:?}, n = {n}: no packet split, so it tests nothing"
                );
            }
        }
    }
}
