//! A conservative bound of the tool plate's linear and angular speed over one cubic
//! Hermite segment of a [`super::JointSpline`], from the Jacobians at its two knots only
//! ([`super::CartesianCheck::Bound`]).
//!
//! Over a segment `q(s)`, `s in [0, 1]`, the twist is `J(q(s)) qdot(s)`. Split
//! `J(q(s)) = Jl(s) + E(s)` with `Jl(s) = (1 - s) J(q_0) + s J(q_1)` the linear
//! interpolation between the knots' Jacobians. Then
//! - `Jl(s) qdot(s)` is a vector polynomial of degree 3 (`qdot` is quadratic); in Bernstein
//!   form it lies in the convex hull of its four control points, so its norm is at most the
//!   largest control point's, and de Casteljau halving makes that bound as tight as wanted
//!   (it converges to the true maximum);
//! - each column of `E` is at most `max |col''(s)| / 8` (linear interpolation error), and
//!   `col'' = sum_ij d2col/dq_i dq_j q'_i q'_j + sum_i dcol/dq_i q''_i`. For a revolute DH
//!   chain, column `c` is `[z x r; z]` with `z` the unit axis and `r` the lever from joint
//!   `c` to the tool plate, a sum of the link offsets `(a_k, d_k)` of links `k >= c` each
//!   rotated by joints `<= k`. Every derivative of a rotated vector by a joint angle has
//!   at most the vector's length (the derivative of `Rz(theta)` has norm 1), so
//!   `|dr| , |d2r| <= R_c = sum_{k >= c} sqrt(a_k^2 + d_k^2)` and `|dz|, |d2z| <= 1`; hence
//!   `|d(z x r)| <= 2 R_c`, `|d2(z x r)| <= 4 R_c`, and for the angular part 1 and 1.
//!
//! The bound is the first term plus `sum_c |E_c| max |qdot_c|`. On smooth paths with short
//! segments `E` is of second order in the joint step (about 1e-5 of the speed on the
//! bench's 1,000-knot circle), so the bound exceeds the true peak by little.

use crate::kinematics::Jacobian;
use crate::math::{Joints, DOF};
use crate::model::ArmModel;
use nalgebra::Vector3;

/// Stop halving a Bernstein piece when its hull bound is within this fraction of the
/// largest true value at its ends (or after [`MAX_DEPTH`] halvings).
const TIGHTNESS: f64 = 1e-4;
const MAX_DEPTH: u32 = 8;

/// `R_c` of the module docs for each joint: the sum of the link offsets' lengths from
/// that joint to the tool plate (m).
#[must_use]
pub fn lever_bounds(model: &ArmModel) -> [f64; DOF] {
    let mut out = [0.0; DOF];
    let mut acc = 0.0;
    for c in (0..DOF).rev() {
        let row = &model.dh[c];
        acc += row.a.hypot(row.d);
        out[c] = acc;
    }
    out
}

/// One segment's data in joint space: duration `h` (s), the Hermite velocity
/// `qdot(s) = a s^2 + b s + c` per joint (rad/s), and the exact peak `|qdot|` per joint.
#[derive(Debug, Clone, Copy)]
pub struct SegmentVelocity {
    /// Duration (s).
    pub h: f64,
    /// Quadratic coefficient of each joint's velocity (rad/s).
    pub a: Joints,
    /// Linear coefficient (rad/s).
    pub b: Joints,
    /// Constant coefficient: the velocity at the segment's start (rad/s).
    pub c: Joints,
    /// The exact largest `|qdot|` of each joint over the segment (rad/s).
    pub peak: Joints,
}

/// Upper bounds of the linear (m/s) and angular (rad/s) tool-plate speed over the segment,
/// given the Jacobians `j0`, `j1` at its knots and [`lever_bounds`].
#[must_use]
pub fn segment_speed_bound(
    seg: &SegmentVelocity,
    j0: &Jacobian,
    j1: &Jacobian,
    levers: &[f64; DOF],
) -> (f64, f64) {
    // Bernstein control points of qdot (degree 2) and of Jl qdot (degree 3).
    let q0 = seg.c;
    let q1 = seg.c + seg.b * 0.5;
    let q2 = seg.a + seg.b + seg.c;
    let p = [
        j0 * q0,
        (j1 * q0) / 3.0 + (j0 * q1) * (2.0 / 3.0),
        (j1 * q1) * (2.0 / 3.0) + (j0 * q2) / 3.0,
        j1 * q2,
    ];
    let lin: [Vector3<f64>; 4] = std::array::from_fn(|k| p[k].fixed_rows::<3>(0).into_owned());
    let ang: [Vector3<f64>; 4] = std::array::from_fn(|k| p[k].fixed_rows::<3>(3).into_owned());
    // Interpolation error of the Jacobian's columns (module docs), in s units:
    // q' = h qdot, q'' = h (2 a s + b).
    let s1: f64 = (0..DOF).map(|i| seg.h * seg.peak[i]).sum();
    let s2: f64 = (0..DOF)
        .map(|i| seg.h * seg.b[i].abs().max((2.0 * seg.a[i] + seg.b[i]).abs()))
        .sum();
    let mut e_lin = 0.0;
    let mut e_ang = 0.0;
    for c in 0..DOF {
        e_lin += seg.peak[c] * levers[c] * (4.0 * s1 * s1 + 2.0 * s2) / 8.0;
        e_ang += seg.peak[c] * (s1 * s1 + s2) / 8.0;
    }
    // 1 + 1e-12 covers the rounding of the control points.
    let up = 1.0 + 1e-12;
    (
        (hull_bound(&lin, MAX_DEPTH) + e_lin) * up,
        (hull_bound(&ang, MAX_DEPTH) + e_ang) * up,
    )
}

/// An upper bound of `|P(s)|` over `[0, 1]` for the cubic with Bernstein control points
/// `p`: the largest control point, refined by de Casteljau halving while it is loose.
fn hull_bound(p: &[Vector3<f64>; 4], depth: u32) -> f64 {
    let hull = p.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let ends = p[0].norm().max(p[3].norm());
    if depth == 0 || hull <= ends * (1.0 + TIGHTNESS) {
        return hull;
    }
    let p01 = (p[0] + p[1]) * 0.5;
    let p12 = (p[1] + p[2]) * 0.5;
    let p23 = (p[2] + p[3]) * 0.5;
    let p012 = (p01 + p12) * 0.5;
    let p123 = (p12 + p23) * 0.5;
    let mid = (p012 + p123) * 0.5;
    hull_bound(&[p[0], p01, p012, mid], depth - 1)
        .max(hull_bound(&[mid, p123, p23, p[3]], depth - 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_bound_is_above_and_close_to_the_sampled_peak() {
        // A cubic whose norm peaks inside: (1 - 2s)^2-like bump on a constant.
        let p = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(1.0, 2.0, 0.0),
            Vector3::new(0.5, 2.0, 1.0),
            Vector3::new(0.0, 0.3, 1.0),
        ];
        let eval = |s: f64| {
            let t = 1.0 - s;
            p[0] * (t * t * t)
                + p[1] * (3.0 * t * t * s)
                + p[2] * (3.0 * t * s * s)
                + p[3] * (s * s * s)
        };
        let sampled = (0..=100_000)
            .map(|i| eval(i as f64 / 100_000.0).norm())
            .fold(0.0, f64::max);
        let b = hull_bound(&p, MAX_DEPTH);
        assert!(b >= sampled, "{b} < {sampled}");
        assert!(b <= sampled * (1.0 + 1e-3), "{b} vs {sampled}");
    }

    #[test]
    fn levers_sum_the_links_from_the_tool_plate_back() {
        let m = ArmModel::wam();
        let l = lever_bounds(&m);
        assert!((l[DOF - 1] - m.dh[DOF - 1].a.hypot(m.dh[DOF - 1].d)).abs() < 1e-15);
        let total: f64 = m.dh.iter().map(|r| r.a.hypot(r.d)).sum();
        assert!((l[0] - total).abs() < 1e-12);
    }
}
