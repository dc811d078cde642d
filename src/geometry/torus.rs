//! Tori: a ring of radius `ring` about the object-space y axis, swept by a circle of
//! radius `tube` (`tube < ring`).
//!
//! Scene syntax:
//! `{ type = "torus", center = [0, 0, 0], ring = 1, tube = 0.25, material = "m" }`
//! (the ring lies in the xz plane; `transform` turns and places it).
//!
//! The line's quartic is written about the middle of the line's stretch inside the
//! bounding cylinder, in object-space distance units, which keeps its coefficients
//! of the torus's size. Its roots are bracketed by the roots of its derivatives
//! (a polynomial is monotone between consecutive critical points), so two roots a
//! hair apart at a grazing ray are still told apart. Each bracket is then bisected to
//! the last f64 bit on `g = (ρ − R)² + y² − r²`, which has the quartic's sign
//! everywhere (the quartic is `g` times a factor that is positive when r < R) but
//! does not cancel catastrophically for thin rings, as the quartic's constant term
//! does (it loses (R/r)² of its precision).
//! uv: u is the angle about the axis, v the angle about the tube.

use super::solid::{Shape, slab};
use glam::{DVec3, Vec2};
use std::f64::consts::TAU;
use std::ops::ControlFlow;

#[derive(Clone, Debug)]
pub struct Torus {
    pub ring: f64,
    pub tube: f64,
}

/// Up to four numbers, in increasing order.
#[derive(Clone, Copy, Default)]
struct Roots {
    v: [f64; 4],
    n: usize,
}

impl Roots {
    fn push(&mut self, x: f64) {
        if self.n < 4 {
            self.v[self.n] = x;
            self.n += 1;
        }
    }
    fn as_slice(&self) -> &[f64] {
        &self.v[..self.n]
    }
}

/// The polynomial Σ c[i] xⁱ of degree `c.len() − 1` at x (Horner).
#[inline]
fn eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

/// The critical points of the polynomial `c` (degree 1 to 4) in [a, b], in
/// increasing order: the roots of its derivative there (none for a line).
fn critical_brackets(c: &[f64], a: f64, b: f64) -> Roots {
    if c.len() <= 2 {
        return Roots::default();
    }
    // The derivative's coefficients, on the stack (this runs for every torus test).
    let mut deriv = [0.0; 4];
    for i in 1..c.len() {
        deriv[i - 1] = c[i] * i as f64;
    }
    sign_changes(&deriv[..c.len() - 1], a, b)
}

/// The roots of the polynomial `c` in [a, b], by recursion on its derivatives.
fn sign_changes(c: &[f64], a: f64, b: f64) -> Roots {
    let mut out = Roots::default();
    if c.len() == 2 {
        if c[1] != 0.0 {
            let x = -c[0] / c[1];
            if x >= a && x <= b {
                out.push(x);
            }
        }
        return out;
    }
    let crit = critical_brackets(c, a, b);
    let mut lo = a;
    for &hi in crit.as_slice().iter().chain(std::iter::once(&b)) {
        if let Some(x) = bisect(|x| eval(c, x), lo, hi) {
            out.push(x);
        }
        lo = hi;
    }
    out
}

/// A root of `f` in [lo, hi] where it changes sign, to the last bit.
#[inline]
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> Option<f64> {
    let (mut flo, fhi) = (f(lo), f(hi));
    if flo == 0.0 {
        return Some(lo);
    }
    if fhi == 0.0 {
        return Some(hi);
    }
    if (flo < 0.0) == (fhi < 0.0) {
        return None;
    }
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return Some(if flo.abs() <= fhi.abs() { lo } else { hi });
        }
        let fm = f(mid);
        if fm == 0.0 {
            return Some(mid);
        }
        if (fm < 0.0) == (flo < 0.0) {
            lo = mid;
            flo = fm;
        } else {
            hi = mid;
        }
    }
}

impl Torus {
    /// (ρ − R)² + y² − r²: negative inside, with the quartic's sign.
    #[inline]
    fn g(&self, p: DVec3) -> f64 {
        let rho = (p.x * p.x + p.z * p.z).sqrt();
        let a = rho - self.ring;
        a * a + p.y * p.y - self.tube * self.tube
    }

    /// The roots of the line `o + u e` (unit e) in [lo, hi], in order.
    fn roots(&self, o: DVec3, e: DVec3, lo: f64, hi: f64) -> Roots {
        let (rr, r2) = (self.ring * self.ring, self.tube * self.tube);
        let b = o.dot(e);
        let g = o.length_squared() + rr - r2;
        let exz = e.x * e.x + e.z * e.z;
        let oexz = o.x * e.x + o.z * e.z;
        let oxz = o.x * o.x + o.z * o.z;
        let c = [
            g * g - 4.0 * rr * oxz,
            4.0 * b * g - 8.0 * rr * oexz,
            4.0 * b * b + 2.0 * g - 4.0 * rr * exz,
            4.0 * b,
            1.0,
        ];
        let crit = critical_brackets(&c, lo, hi);
        let f = |u: f64| self.g(o + e * u);
        let mut out = Roots::default();
        let mut a = lo;
        for &x in crit.as_slice().iter().chain(std::iter::once(&hi)) {
            if let Some(u) = bisect(f, a, x) {
                // A root at a shared bracket end is found once.
                if out.n == 0 || out.v[out.n - 1] < u {
                    out.push(u);
                }
            }
            a = x;
        }
        out
    }
}

impl Shape for Torus {
    fn crossings(&self, o: DVec3, d: DVec3, visit: &mut dyn FnMut(f64, bool) -> ControlFlow<()>) -> ControlFlow<()> {
        let len = d.length();
        if !(len > 0.0 && len.is_finite()) {
            return ControlFlow::Continue(());
        }
        let e = d / len;
        // The stretch inside the bounding slab and cylinder, in object distance.
        let reach = self.ring + self.tube;
        let Some((y0, y1)) = slab(o.y, e.y, -self.tube, self.tube) else {
            return ControlFlow::Continue(());
        };
        let a = e.x * e.x + e.z * e.z;
        let (c0, c1) = if a == 0.0 {
            if o.x * o.x + o.z * o.z > reach * reach {
                return ControlFlow::Continue(());
            }
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            let b = 2.0 * (o.x * e.x + o.z * e.z);
            let c = o.x * o.x + o.z * o.z - reach * reach;
            match super::solid::quadratic(a, b, c) {
                None => return ControlFlow::Continue(()),
                Some(r) => r,
            }
        };
        let (lo, hi) = (y0.max(c0), y1.min(c1));
        if lo.partial_cmp(&hi).is_none_or(|o| o.is_gt()) || !lo.is_finite() || !hi.is_finite() {
            return ControlFlow::Continue(());
        }
        // Widen the stretch a little so that roots at its ends are bracketed.
        let pad = (hi - lo) * 1e-9 + reach * 1e-12;
        let mid = 0.5 * (lo + hi);
        let om = o + e * mid;
        let roots = self.roots(om, e, lo - mid - pad, hi - mid + pad);
        // The stretch starts outside the torus, and every root is a change of sign,
        // so the crossings alternate: in, out, in, out.
        for (i, &u) in roots.as_slice().iter().enumerate() {
            visit((mid + u) / len, i % 2 == 0)?;
        }
        ControlFlow::Continue(())
    }

    fn project(&self, p: DVec3) -> (DVec3, DVec3, Vec2) {
        let rho = (p.x * p.x + p.z * p.z).sqrt();
        let (ux, uz) = if rho > 0.0 { (p.x / rho, p.z / rho) } else { (1.0, 0.0) };
        let centre = DVec3::new(ux * self.ring, 0.0, uz * self.ring);
        let n = (p - centre).try_normalize().unwrap_or(DVec3::new(ux, 0.0, uz));
        let q = centre + n * self.tube;
        let u = (p.z.atan2(p.x) / TAU).rem_euclid(1.0);
        let v = (p.y.atan2(rho - self.ring) / TAU).rem_euclid(1.0);
        (q, n, Vec2::new(u as f32, v as f32))
    }

    fn bounds(&self) -> (DVec3, DVec3) {
        let r = self.ring + self.tube;
        (DVec3::new(-r, -self.tube, -r), DVec3::new(r, self.tube, r))
    }

    fn inside(&self, p: DVec3) -> bool {
        self.g(p) <= 0.0
    }

    fn detail(&self) -> f64 {
        self.tube
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartic_brackets_find_close_roots() {
        // (x − 1)(x − 1.000001)(x + 2)(x − 3)
        let r = [1.0, 1.000001, -2.0, 3.0];
        let mut c = [1.0, 0.0, 0.0, 0.0, 0.0];
        for root in r {
            // multiply by (x − root)
            let mut n = [0.0; 5];
            for i in 0..5 {
                n[i] = -root * c[i] + if i > 0 { c[i - 1] } else { 0.0 };
            }
            c = n;
        }
        let found = sign_changes(&c, -10.0, 10.0);
        assert_eq!(found.n, 4);
        let mut want = r;
        want.sort_by(f64::total_cmp);
        for (f, w) in found.as_slice().iter().zip(want) {
            assert!((f - w).abs() < 1e-9, "{f} vs {w}");
        }
    }
}
