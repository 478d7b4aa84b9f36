//! Lemma `xy` of Appendix A (used by [`super::schedule_power`]): global bounds on the bilinear f(x, y) = xy from its difference
//! of squares, xy = ¼[(x + y)² − (x − y)²], with one square replaced by its tangent at the
//! local point (x⁰, y⁰):
//!
//!   f_lb = ¼[−(x⁰ + y⁰)² + 2(x⁰ + y⁰)(x + y) − (x − y)²]   (concave, ≤ xy everywhere),
//!   f_ub = ¼[(x + y)² + (x⁰ − y⁰)² − 2(x⁰ − y⁰)(x − y)]    (convex, ≥ xy everywhere),
//!
//! both equal to xy, with xy's gradient, at the local point. Their gaps are
//! xy − f_lb = ¼(Δx + Δy)² and f_ub − xy = ¼(Δx − Δy)², Δ the step from the local point.

use crate::conic::{Affine, Program};

/// f_lb(x, y; x⁰, y⁰).
pub fn lower(x: f64, y: f64, x0: f64, y0: f64) -> f64 {
    let s0 = x0 + y0;
    0.25 * (-s0 * s0 + 2.0 * s0 * (x + y) - (x - y) * (x - y))
}

/// f_ub(x, y; x⁰, y⁰).
pub fn upper(x: f64, y: f64, x0: f64, y0: f64) -> f64 {
    let d0 = x0 - y0;
    0.25 * ((x + y) * (x + y) + d0 * d0 - 2.0 * d0 * (x - y))
}

/// Adds t ≤ f_lb(x, y; x⁰, y⁰): the restrictive (inner) form of t ≤ xy, one rotated
/// second-order cone for (x − y)².
pub fn at_most_lower(
    prog: &mut Program,
    t: impl Into<Affine>,
    x: impl Into<Affine>,
    y: impl Into<Affine>,
    x0: f64,
    y0: f64,
) {
    let (x, y) = (x.into(), y.into());
    let square = prog.var(); // ≥ (x − y)²
    prog.rotated_soc(square, 1.0, vec![x.clone() - y.clone()]);
    let s0 = x0 + y0;
    let bound = ((x + y) * (2.0 * s0) - square - s0 * s0) * 0.25;
    prog.le(t, bound);
}

/// Adds t ≥ f_ub(x, y; x⁰, y⁰): the restrictive form of t ≥ xy, one rotated second-order
/// cone for (x + y)².
pub fn at_least_upper(
    prog: &mut Program,
    t: impl Into<Affine>,
    x: impl Into<Affine>,
    y: impl Into<Affine>,
    x0: f64,
    y0: f64,
) {
    let (x, y) = (x.into(), y.into());
    let square = prog.var(); // ≥ (x + y)²
    prog.rotated_soc(square, 1.0, vec![x.clone() + y.clone()]);
    let d0 = x0 - y0;
    let bound = (Affine::from(square) - (x - y) * (2.0 * d0) + d0 * d0) * 0.25;
    prog.le(bound, t);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_touch_xy_at_the_local_point() {
        for &(x0, y0) in &[(0.0, 1.0), (1.0, 1.0), (-2.5, 0.3), (7.0, -4.0)] {
            assert!((lower(x0, y0, x0, y0) - x0 * y0).abs() < 1e-12);
            assert!((upper(x0, y0, x0, y0) - x0 * y0).abs() < 1e-12);
        }
    }
}
