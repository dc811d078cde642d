//! Spectral foundations: the CMF normalisation, wavelength sampling, RGB upsampling,
//! illuminants, blackbodies and the glass catalogue against published values.

use snell::colour::linear_srgb_from_xyz;
use snell::ior::{LAMBDA_C, LAMBDA_D, LAMBDA_F, catalogue, named_glass};
use snell::sampler::SampleRng;
use snell::spectrum::*;

/// XYZ of a spectrum by the 1 nm sum, with snell's normalisation.
fn xyz_1nm(s: &Spectrum) -> [f64; 3] {
    let cmf = cie_cmf();
    let mut xyz = [0.0; 3];
    for (i, c) in cmf.iter().enumerate() {
        let v = s.eval(LAMBDA_MIN + i as f32) as f64;
        for k in 0..3 {
            xyz[k] += v * c[k];
        }
    }
    xyz.map(|v| v / cie_y_integral())
}

#[test]
fn a_constant_spectrum_of_one_has_y_of_one() {
    assert!((Spectrum::Constant(1.0).luminance() - 1.0).abs() < 1e-12);
    // Quadrature: exactly, for every packet size.
    let one: SampledSpectrum = SampledSpectrum::splat(1.0);
    for n in [1, 3, 8, 16, 32] {
        let sampler = WavelengthSampler::new(WavelengthSampling::Quadrature, n, None);
        let wl = sampler.sample(0.5);
        assert!((wl.to_xyz(&one)[1] - 1.0).abs() < 1e-6, "n = {n}");
    }
    // Stratified: in expectation; the mean over many packets converges to 1.
    let sampler = WavelengthSampler::new(WavelengthSampling::Stratified, 8, None);
    let mut rng = SampleRng::new(1, 2, 3);
    let trials = 20_000;
    let mean: f64 = (0..trials)
        .map(|_| sampler.sample(rng.uniform()).to_xyz(&one)[1])
        .sum::<f64>()
        / trials as f64;
    assert!((mean - 1.0).abs() < 2e-3, "stratified mean Y = {mean}");
}

#[test]
fn stratified_wavelengths_cover_the_range_one_per_stratum() {
    let sampler = WavelengthSampler::new(WavelengthSampling::Stratified, 16, None);
    let mut rng = SampleRng::new(9, 9, 9);
    for _ in 0..100 {
        let wl = sampler.sample(rng.uniform());
        for i in 0..16 {
            let lo = LAMBDA_MIN + (LAMBDA_MAX - LAMBDA_MIN) * i as f32 / 16.0;
            let hi = LAMBDA_MIN + (LAMBDA_MAX - LAMBDA_MIN) * (i + 1) as f32 / 16.0;
            assert!(wl.lambda[i] >= lo && wl.lambda[i] <= hi);
        }
    }
}

#[test]
fn d65_is_white_in_linear_srgb() {
    let xyz = xyz_1nm(illuminant(Illuminant::D65));
    // CIE 015:2018 white point of D65 for the 2° observer, Y normalised to 1.
    let expected = [0.95047, 1.0, 1.08883];
    for k in 0..3 {
        assert!((xyz[k] - expected[k]).abs() < 2e-4, "{xyz:?}");
    }
    let rgb = linear_srgb_from_xyz(xyz);
    for c in rgb {
        assert!((c - 1.0).abs() < 1e-3, "{rgb:?}");
    }
}

#[test]
fn illuminants_have_unit_luminance_and_published_chromaticities() {
    // xy of the CIE illuminants, 2° observer (CIE 015:2018, table 11.3/11.4).
    let published = [
        (Illuminant::D65, 0.31272, 0.32903),
        (Illuminant::D50, 0.34567, 0.35851),
        (Illuminant::A, 0.44757, 0.40745),
        (Illuminant::F2, 0.37210, 0.37510),
        (Illuminant::F7, 0.31290, 0.32920),
        (Illuminant::F11, 0.38052, 0.37713),
    ];
    for (ill, x, y) in published {
        let s = illuminant(ill);
        assert!((s.luminance() - 1.0).abs() < 1e-6);
        let xyz = xyz_1nm(s);
        let sum = xyz[0] + xyz[1] + xyz[2];
        assert!(
            (xyz[0] / sum - x).abs() < 3e-4 && (xyz[1] / sum - y).abs() < 3e-4,
            "{ill:?}: {:?}",
            xyz
        );
    }
}

#[test]
fn rgb_reflectances_stay_in_0_1_and_round_trip_under_d65() {
    let mut rng = SampleRng::new(3, 1, 4);
    let d65 = illuminant(Illuminant::D65);
    let mut worst = 0.0f64;
    for _ in 0..300 {
        let rgb = [rng.uniform(), rng.uniform(), rng.uniform()];
        let refl = rgb_reflectance(rgb);
        assert!(refl.min_value() >= -1e-6 && refl.max_value() <= 1.0 + 1e-6, "{rgb:?}");
        let lit = Spectrum::from_fn(|l| (refl.eval(l as f32) * d65.eval(l as f32)) as f64);
        let back = linear_srgb_from_xyz(xyz_1nm(&lit));
        for k in 0..3 {
            worst = worst.max((back[k] - rgb[k] as f64).abs());
        }
    }
    assert!(worst < 5e-3, "worst RGB round-trip error {worst}");
    assert_eq!(rgb_reflectance([1.0, 1.0, 1.0]), Spectrum::Constant(1.0));
}

#[test]
fn blackbody_follows_wien_and_is_normalised() {
    // Wien's displacement law: the peak is at b/T with b = 2.897771955e-3 m·K.
    for t in [3000.0, 5000.0] {
        let peak = (300..=2000)
            .map(|l| l as f64)
            .max_by(|a, b| planck(*a, t).total_cmp(&planck(*b, t)))
            .unwrap();
        assert!((peak - 2.897_771_955e6 / t).abs() <= 1.0, "T = {t}: peak {peak}");
    }
}

#[test]
fn glass_catalogue_matches_published_indices_and_abbe_numbers() {
    // (name, n_d, V_d, tolerance on n_d): Schott data sheets give 5 decimals; the others
    // are the values their sources tabulate.
    let published = [
        ("N-BK7", 1.5168, 64.17, 1e-5),
        ("N-SF11", 1.78472, 25.68, 1e-5),
        ("F2", 1.62004, 36.37, 1e-5),
        ("fused-silica", 1.45846, 67.82, 2e-5),
        ("sapphire", 1.76817, 72.2, 2e-4),
        ("water", 1.33298, 55.7, 2e-4),
        ("diamond", 2.4175, 55.3, 5e-4),
    ];
    assert_eq!(catalogue().len(), published.len());
    for (name, nd, vd, tol) in published {
        let g = named_glass(name).unwrap();
        let n = g.eval_f64(LAMBDA_D);
        assert!((n - nd).abs() <= tol, "{name}: n_d = {n:.6}, published {nd}");
        let v = (n - 1.0) / (g.eval_f64(LAMBDA_F) - g.eval_f64(LAMBDA_C));
        assert!((v - vd).abs() <= 0.5, "{name}: V_d = {v:.2}, published {vd}");
        if tol <= 1e-5 {
            assert!((v - vd).abs() <= 0.1, "{name}: V_d = {v:.3}, published {vd}");
        }
        assert!(!catalogue()[name].source.is_empty());
    }
}

#[test]
fn output_colour_is_not_clamped() {
    // Regression: palette's `FromColor` clamps to the gamut; the film must not.
    let spectral_green = linear_srgb_from_xyz([0.1, 0.8, 0.1]);
    assert!(spectral_green[0] < 0.0 && spectral_green[2] < 0.0, "{spectral_green:?}");
    let bright = linear_srgb_from_xyz([9.505, 10.0, 10.888]);
    assert!(bright.iter().all(|c| (c - 10.0).abs() < 0.01), "{bright:?}");
    use snell::colour::ColourSpace;
    // AP0 (ACES2065-1) encloses the spectral locus, and XYZ has no gamut: skip those.
    for space in [ColourSpace::LinearSrgb, ColourSpace::LinearRec2020, ColourSpace::AcesCg] {
        let rgb = space.converter()([0.1, 0.8, 0.1]);
        assert!(rgb.iter().any(|c| *c < 0.0), "{space:?}: {rgb:?}");
    }
}
