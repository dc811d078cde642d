//! Snell's law per wavelength, the critical angle, and the Fresnel equations.

use glam::Vec3A;
use snell::ior::named_glass;
use snell::optics::{cos_transmitted, fresnel_dielectric, refract};

/// sin of the angle between a unit direction and the normal, in f64.
fn sin_to_normal(d: Vec3A, n: Vec3A) -> f64 {
    let (d, n) = (d.as_dvec3(), n.as_dvec3());
    d.cross(n).length() / d.length()
}

#[test]
fn snell_law_holds_per_wavelength_to_1e6() {
    let glass = named_glass("N-SF11").unwrap();
    let n = Vec3A::Y;
    let mut checked = 0;
    for lambda in (360..=830).step_by(10) {
        let ior = glass.eval(lambda as f32);
        for deg in 0..90 {
            let th = (deg as f32).to_radians();
            let d = Vec3A::new(th.sin(), -th.cos(), 0.0);
            // Entering glass from air: eta = 1 / n.
            let t = refract(d, n, 1.0 / ior).expect("air to glass always refracts");
            let lhs = 1.0 * sin_to_normal(d, n);
            let rhs = ior as f64 * sin_to_normal(t, -n);
            assert!((lhs - rhs).abs() <= 1e-6, "λ={lambda} θ={deg}°: {lhs} vs {rhs}");
            // The refracted ray goes into the surface, in the plane of incidence.
            assert!(t.y < 0.0 && t.z.abs() < 1e-7);
            checked += 1;
        }
    }
    assert_eq!(checked, 48 * 90);
}

#[test]
fn dispersion_bends_blue_more_than_red() {
    let glass = named_glass("N-BK7").unwrap();
    let d = Vec3A::new(0.6, -0.8, 0.0);
    let blue = refract(d, Vec3A::Y, 1.0 / glass.eval(420.0)).unwrap();
    let red = refract(d, Vec3A::Y, 1.0 / glass.eval(680.0)).unwrap();
    // Bent further toward the normal: smaller x component.
    assert!(blue.x < red.x, "blue {blue} red {red}");
}

#[test]
fn total_internal_reflection_starts_exactly_at_the_critical_angle() {
    let glass = named_glass("N-BK7").unwrap();
    for lambda in (360..=830).step_by(5) {
        let n = glass.eval(lambda as f32) as f64;
        // Leaving glass into air: eta = n, critical angle asin(1/n).
        let critical = (1.0 / n).asin();
        for (angle, tir) in [
            (critical - 1e-5, false),
            (critical + 1e-5, true),
            (critical + 0.3, true),
            (0.0, false),
        ] {
            let d = Vec3A::new(angle.sin() as f32, -angle.cos() as f32, 0.0);
            let t = refract(d, Vec3A::Y, n as f32);
            assert_eq!(t.is_none(), tir, "λ={lambda} nm, θ={angle} rad, θc={critical}");
            if tir {
                assert_eq!(fresnel_dielectric(angle.cos() as f32, n as f32), 1.0);
            }
        }
    }
    // Within f32's rounding of the critical angle the ray grazes out (cos θt = 0)
    // rather than being trapped: eta = 2 and sin θi = 1/2. The band is under 0.001°.
    let cos_i = (0.75f32).sqrt();
    assert_eq!(cos_transmitted(cos_i, 2.0), Some(0.0));
    assert!(cos_transmitted(cos_i.next_up(), 2.0).is_some());
    let past = |deg: f64| ((30.0f64 + deg).to_radians().cos()) as f32;
    assert_eq!(cos_transmitted(past(1e-3), 2.0), None);
    assert_eq!(cos_transmitted(past(1e-4), 2.0), Some(0.0));
}

#[test]
fn fresnel_at_normal_incidence_is_the_textbook_value() {
    for n in [1.33f32, 1.5, 2.42] {
        let r0 = ((n - 1.0) / (n + 1.0)).powi(2);
        assert!((fresnel_dielectric(1.0, 1.0 / n) - r0).abs() < 1e-6);
        // The same from inside: reflectance is symmetric at normal incidence.
        assert!((fresnel_dielectric(1.0, n) - r0).abs() < 1e-6);
    }
    // Grazing incidence reflects everything.
    assert!((fresnel_dielectric(1e-6, 1.0 / 1.5) - 1.0).abs() < 1e-4);
}

#[test]
fn fresnel_brewster_angle_has_no_p_reflection() {
    // At Brewster's angle tan θB = n, only the s-polarised part reflects, so the
    // unpolarised reflectance is rs²/2 with rs = cos(θi+θt)... checked numerically.
    let n = 1.5f64;
    let tb = n.atan();
    let cos_i = tb.cos();
    let sin_t = tb.sin() / n;
    let cos_t = (1.0 - sin_t * sin_t).sqrt();
    let rs = (cos_i - n * cos_t) / (cos_i + n * cos_t);
    let expected = 0.5 * rs * rs;
    let got = fresnel_dielectric(cos_i as f32, (1.0 / n) as f32) as f64;
    assert!((got - expected).abs() < 1e-6, "{got} vs {expected}");
}
