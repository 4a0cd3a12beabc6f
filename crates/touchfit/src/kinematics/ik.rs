//! Analytic inverse kinematics of the 7-DOF Barrett WAM for a given shoulder angle theta3
//! (Appendix A.2, Eqs. 82-110, with the corrections of ERRATA.md).
//!
//! For one tool-plate pose and one theta3 there are up to 2 (theta4) x 2 (theta1) x
//! 2 (theta6) = 8 candidates; those inside the joint limits (after trying 2*pi shifts, which
//! joint 5's range of [-4.8, 1.3] needs) are returned.

use super::dh::Frame;
use crate::math::{wrap_angle, Joints, Pose, DOF};
use crate::model::ArmModel;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::{PI, TAU};

/// Index of the wrist's pitch joint (joint 6): the wrist is singular at `theta6 = 0`, where
/// the axes of joints 5 and 7 line up.
pub const WRIST_JOINT: usize = 5;

/// Below this `sin(theta6)` the axes of joints 5 and 7 are taken as aligned (wrist
/// singularity): only theta5 + theta7 is determined.
const WRIST_SINGULAR: f64 = 1e-10;
/// Below this distance (m) of the wrist centre from the base z axis, theta1 is free.
const SHOULDER_SINGULAR: f64 = 1e-12;

/// Up to 8 IK solutions, without heap allocation.
#[derive(Debug, Clone, Copy)]
pub struct IkSolutions {
    sols: [Joints; 8],
    len: usize,
}

impl IkSolutions {
    /// No solutions.
    #[must_use]
    pub fn new() -> Self {
        IkSolutions {
            sols: [Joints::zeros(); 8],
            len: 0,
        }
    }
    fn push(&mut self, q: Joints) {
        // Duplicates arise at the singular cases (a double root of theta4, theta6 = 0).
        if self.sols[..self.len]
            .iter()
            .any(|s| (s - q).abs().max() < 1e-12)
        {
            return;
        }
        self.sols[self.len] = q;
        self.len += 1;
    }
    /// Number of solutions.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The solutions.
    #[must_use]
    pub fn as_slice(&self) -> &[Joints] {
        &self.sols[..self.len]
    }
    /// Iterates over the solutions.
    pub fn iter(&self) -> std::slice::Iter<'_, Joints> {
        self.as_slice().iter()
    }
    /// The solution closest to `reference` in Manhattan distance, with that distance.
    #[must_use]
    pub fn closest_to(&self, reference: &Joints) -> Option<(Joints, f64)> {
        let mut best: Option<(Joints, f64)> = None;
        for s in self.iter() {
            let d = crate::math::manhattan(s, reference);
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((*s, d));
            }
        }
        best
    }
}

impl Default for IkSolutions {
    fn default() -> Self {
        Self::new()
    }
}

/// The arm's structure did not match the WAM's, so the analytic IK does not apply.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the analytic WAM IK does not apply to arm model `{model}`: {reason}")]
pub struct IkStructureError {
    /// Model name.
    pub model: String,
    /// What differs.
    pub reason: String,
}

/// The analytic IK solver for arms with the WAM's structure (Table 1 with any link lengths):
/// spherical shoulder (joints 1-3), elbow offsets +k / -k, spherical wrist (joints 5-7).
///
/// Build it once per model; it copies the lengths and limits it needs.
#[derive(Debug, Clone)]
pub struct WamIk {
    l1: f64,
    l2: f64,
    l3: f64,
    k: f64,
    /// sin and cos of the twists of joints 1-4 (Eq. 14), computed once.
    alpha_sc: [(f64, f64); 4],
    /// Lower joint limits.
    pub joint_min: Joints,
    /// Upper joint limits.
    pub joint_max: Joints,
}

impl WamIk {
    /// Checks that `model` has the WAM's kinematic structure and builds the solver.
    pub fn new(model: &ArmModel) -> Result<WamIk, IkStructureError> {
        let err = |reason: String| IkStructureError {
            model: model.name.clone(),
            reason,
        };
        let h = std::f64::consts::FRAC_PI_2;
        let want_alpha = [-h, h, -h, h, -h, h, 0.0];
        for (i, row) in model.dh.iter().enumerate() {
            if (row.alpha - want_alpha[i]).abs() > 1e-12 {
                return Err(err(format!(
                    "joint {} twist {} is not {}",
                    i + 1,
                    row.alpha,
                    want_alpha[i]
                )));
            }
            if row.theta_offset != 0.0 {
                return Err(err(format!("joint {} has a theta offset", i + 1)));
            }
        }
        let zero = |v: f64, what: &str| {
            if v == 0.0 {
                Ok(())
            } else {
                Err(err(format!("{what} must be 0, is {v}")))
            }
        };
        zero(model.dh[0].a, "a1")?;
        zero(model.dh[0].d, "d1")?;
        zero(model.dh[1].a, "a2")?;
        zero(model.dh[1].d, "d2")?;
        zero(model.dh[3].d, "d4")?;
        zero(model.dh[4].a, "a5")?;
        zero(model.dh[5].a, "a6")?;
        zero(model.dh[5].d, "d6")?;
        zero(model.dh[6].a, "a7")?;
        if (model.dh[3].a + model.dh[2].a).abs() > 1e-12 {
            return Err(err(format!(
                "a4 = {} must be -a3 = {}",
                model.dh[3].a, -model.dh[2].a
            )));
        }
        Ok(WamIk {
            l1: model.dh[2].d,
            l2: model.dh[4].d,
            l3: model.dh[6].d,
            k: model.dh[2].a,
            alpha_sc: [
                model.dh[0].alpha.sin_cos(),
                model.dh[1].alpha.sin_cos(),
                model.dh[2].alpha.sin_cos(),
                model.dh[3].alpha.sin_cos(),
            ],
            joint_min: model.joint_min,
            joint_max: model.joint_max,
        })
    }

    /// Lower and upper limit of the free parameter theta3.
    #[must_use]
    pub fn theta3_range(&self) -> (f64, f64) {
        (self.joint_min[2], self.joint_max[2])
    }

    /// Shifts `a` by a multiple of 2*pi into joint `j`'s limits, choosing the shift closest
    /// to `reference` when more than one fits; `None` when no shift fits.
    #[inline]
    fn fit_limits(&self, j: usize, a: f64, reference: f64) -> Option<f64> {
        let (lo, hi) = (self.joint_min[j], self.joint_max[j]);
        let mut best: Option<f64> = None;
        for c in [a, a - TAU, a + TAU] {
            if c >= lo
                && c <= hi
                && best.is_none_or(|b| (c - reference).abs() < (b - reference).abs())
            {
                best = Some(c);
            }
        }
        best
    }

    /// All valid IK solutions for tool-plate pose `x_we` with joint 3 at `theta3`.
    ///
    /// `reference` resolves the free angles at singular configurations (theta1 when the
    /// wrist centre is on the base axis; theta5 when joints 5 and 7 are aligned) and the
    /// choice among 2*pi shifts. Never returns NaN; returns no solutions when the pose is
    /// out of reach or every candidate violates a joint limit.
    #[must_use]
    pub fn solve(&self, x_we: &Pose, theta3: f64, reference: &Joints) -> IkSolutions {
        let t = Frame::from_pose(x_we);
        self.solve_frame(&t, theta3, reference)
    }

    /// [`WamIk::solve`] for a target given as a rotation matrix and origin.
    #[must_use]
    pub fn solve_frame(&self, t: &Frame, theta3: f64, reference: &Joints) -> IkSolutions {
        let mut out = IkSolutions::new();
        if !theta3.is_finite()
            || theta3 < self.joint_min[2]
            || theta3 > self.joint_max[2]
            || !t.p.iter().all(|v| v.is_finite())
            || !t.r.iter().all(|v| v.is_finite())
        {
            return out;
        }
        let (l1, l2, k) = (self.l1, self.l2, self.k);
        // Eq. 82: wrist centre.
        let w: Vector3<f64> = t.p - self.l3 * t.r.column(2);
        let w2 = w.norm_squared();
        // Eqs. 90-94: theta4 from the wrist centre's distance alone.
        let Some((t4, n4)) = self.elbow_roots(w2) else {
            return out; // wrist centre out of reach (ERRATA, Eq. 91)
        };
        let (s3, c3) = theta3.sin_cos();
        let rho = (w.x * w.x + w.y * w.y).sqrt();
        for &tt in &t4[..n4] {
            let theta4 = 2.0 * tt.atan();
            let Some(theta4) = self.fit_limits(3, theta4, reference[3]) else {
                continue;
            };
            let (s4, c4) = theta4.sin_cos();
            // Frames 2 -> 4 depend on theta3 and theta4 only: once per elbow root.
            let r24 = self.r24((s3, c3), (s4, c4));
            // Eq. 86: v in frame 2.
            let g = k - k * c4 + l2 * s4;
            let vx = c3 * g;
            let vy = s3 * g;
            let vz = l1 + l2 * c4 + k * s4;
            // theta1 candidates (Eqs. 96-97 with the ERRATA's sqrt).
            let mut t1 = [0.0f64; 2];
            if rho < SHOULDER_SINGULAR {
                if vy.abs() > SHOULDER_SINGULAR {
                    continue;
                }
                t1[0] = reference[0];
                t1[1] = wrap_angle(reference[0] + PI);
            } else {
                let arg = vy / rho;
                if arg.abs() > 1.0 + 1e-12 {
                    continue;
                }
                let delta1 = arg.clamp(-1.0, 1.0).asin();
                let phi1 = w.y.atan2(w.x);
                t1[0] = wrap_angle(phi1 - delta1);
                t1[1] = wrap_angle(phi1 + delta1 + PI);
            }
            for &theta1 in &t1 {
                let Some(theta1) = self.fit_limits(0, theta1, reference[0]) else {
                    continue;
                };
                let (s1, c1) = theta1.sin_cos();
                // Eq. 101.
                let theta2 = wrap_angle((w.x * c1 + w.y * s1).atan2(w.z) - vx.atan2(vz));
                let Some(theta2) = self.fit_limits(1, theta2, reference[1]) else {
                    continue;
                };
                // theta3 was checked against its limits on entry.
                let theta3v = theta3;
                // Eq. 107: Q = (R_0^4)^T R.
                let r04 = self.r01((s1, c1)) * self.r12(theta2.sin_cos()) * r24;
                let q = r04.transpose() * t.r;
                self.push_wrist(&mut out, [theta1, theta2, theta3v, theta4], &q, reference);
            }
        }
        out
    }

    /// Eqs. 90-94: the roots `t = tan(theta4 / 2)` of `a t^2 + b t + c = 0` for the squared
    /// distance `w2` of the wrist centre from the shoulder, and how many there are (1 or
    /// 2); `None` when the wrist centre is out of reach (ERRATA, Eq. 91).
    fn elbow_roots(&self, w2: f64) -> Option<([f64; 2], usize)> {
        let (l1, l2, k) = (self.l1, self.l2, self.k);
        let a = (l1 - l2).powi(2) + 4.0 * k * k - w2;
        let b = 4.0 * (l1 * k + l2 * k);
        let c = (l1 + l2).powi(2) - w2;
        let mut t4 = [0.0f64; 2];
        if a.abs() < 1e-14 {
            // Degenerate quadratic: one finite root (the other is theta4 = pi).
            t4[0] = -c / b;
            return Some((t4, 1));
        }
        let disc = b * b - 4.0 * a * c;
        if disc < 0.0 {
            return None;
        }
        let sq = disc.sqrt();
        t4[0] = (-b + sq) / (2.0 * a);
        t4[1] = (-b - sq) / (2.0 * a);
        Some((t4, if sq == 0.0 { 1 } else { 2 }))
    }

    /// Rotation of frame 4 for the first four joints.
    #[inline]
    fn r04(&self, q1: f64, q2: f64, q3: f64, q4: f64) -> Matrix3<f64> {
        self.r01(q1.sin_cos()) * self.r12(q2.sin_cos()) * self.r24(q3.sin_cos(), q4.sin_cos())
    }

    /// Rotation part of DH row `i` (Eq. 14) from sin/cos of its joint angle.
    #[inline]
    fn dh_rot(&self, i: usize, (st, ct): (f64, f64)) -> Matrix3<f64> {
        let (sa, ca) = self.alpha_sc[i];
        Matrix3::new(ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca)
    }
    #[inline]
    fn r01(&self, sc1: (f64, f64)) -> Matrix3<f64> {
        self.dh_rot(0, sc1)
    }
    #[inline]
    fn r12(&self, sc2: (f64, f64)) -> Matrix3<f64> {
        self.dh_rot(1, sc2)
    }
    #[inline]
    fn r24(&self, sc3: (f64, f64), sc4: (f64, f64)) -> Matrix3<f64> {
        self.dh_rot(2, sc3) * self.dh_rot(3, sc4)
    }

    /// Eqs. 108-110 (and the ERRATA's singular case): wrist angles for a given
    /// `Q = (R_0^4)^T R`; pushes every in-limit completion of `first4`.
    fn push_wrist(
        &self,
        out: &mut IkSolutions,
        first4: [f64; 4],
        q: &Matrix3<f64>,
        reference: &Joints,
    ) {
        let c6 = q[(2, 2)].clamp(-1.0, 1.0);
        // |sin(theta6)| from the third column (Eq. 102: Q13 = c5 s6, Q23 = s5 s6), accurate to
        // rounding near theta6 = 0 where sin(acos(Q33)) is not: Q33 = 1 - 1e-16 would give
        // 1.5e-8 and send an exactly singular wrist down the regular branch, where theta5 is
        // then the angle of rounding noise.
        let s6 = q[(0, 2)].hypot(q[(1, 2)]);
        let theta6_abs = s6.atan2(c6);
        if s6 < WRIST_SINGULAR {
            // Joints 5 and 7 aligned. cos(theta6) = 1 (theta6 = pi is out of every sane
            // range; handled alike with the sum replaced by the difference).
            let theta6 = if c6 > 0.0 { 0.0 } else { PI };
            let theta5 = reference[4];
            let theta7 = if c6 > 0.0 {
                // Q11 = cos(t5 + t7), Q12 = -sin(t5 + t7).
                (-q[(0, 1)]).atan2(q[(0, 0)]) - theta5
            } else {
                // cos(theta6) = -1: Q11 = -cos(t5 - t7), Q12 = -sin(t5 - t7).
                theta5 - (-q[(0, 1)]).atan2(-q[(0, 0)])
            };
            self.push_checked(out, first4, [theta5, theta6, wrap_angle(theta7)], reference);
            return;
        }
        for sign in [1.0, -1.0] {
            let theta6 = sign * theta6_abs;
            // Eqs. 109-110: dividing by sin(theta6) only flips signs; use its sign.
            let theta5 = (sign * q[(1, 2)]).atan2(sign * q[(0, 2)]);
            let theta7 = (sign * q[(2, 1)]).atan2(-sign * q[(2, 0)]);
            self.push_checked(out, first4, [theta5, theta6, theta7], reference);
        }
    }

    #[inline]
    fn push_checked(
        &self,
        out: &mut IkSolutions,
        first4: [f64; 4],
        wrist: [f64; 3],
        reference: &Joints,
    ) {
        let Some(t5) = self.fit_limits(4, wrist[0], reference[4]) else {
            return;
        };
        let Some(t6) = self.fit_limits(5, wrist[1], reference[5]) else {
            return;
        };
        let Some(t7) = self.fit_limits(6, wrist[2], reference[6]) else {
            return;
        };
        out.push(Joints::from([
            first4[0], first4[1], first4[2], first4[3], t5, t6, t7,
        ]));
    }

    /// Wrist angles (joints 5-7) that give the tool plate rotation `r_we` when joints 1-4
    /// are at `first4` (Eq. 107). This is the orientation hold of dissertation 3.3: joints
    /// 1-4 follow the plan (or the sensors), joints 5-7 are recomputed. Up to two
    /// solutions; the returned one is the closest to `reference[4..7]` (Manhattan), or `None`
    /// when neither is inside the limits.
    #[must_use]
    pub fn wrist_for_orientation(
        &self,
        first4: [f64; 4],
        r_we: &Matrix3<f64>,
        reference: &Joints,
    ) -> Option<[f64; 3]> {
        let r04 = self.r04(first4[0], first4[1], first4[2], first4[3]);
        let q = r04.transpose() * r_we;
        let mut out = IkSolutions::new();
        self.push_wrist(&mut out, first4, &q, reference);
        let mut best: Option<([f64; 3], f64)> = None;
        for s in out.iter() {
            let d: f64 = (4..DOF).map(|i| (s[i] - reference[i]).abs()).sum();
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some(([s[4], s[5], s[6]], d));
            }
        }
        best.map(|(w, _)| w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::fk::{fk, fk_frame};
    use crate::math::manhattan;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_q(m: &ArmModel, rng: &mut ChaCha8Rng) -> Joints {
        Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]))
    }

    fn pose_err(m: &ArmModel, q: &Joints, target: &Frame) -> (f64, f64) {
        let f = fk_frame(m, q);
        ((f.p - target.p).norm(), (f.r - target.r).norm())
    }

    #[test]
    fn every_branch_reproduces_the_pose_and_one_recovers_q() {
        // ERRATA check: FK(IK(FK(q), theta3 = q3)) recovers q for random in-limit q.
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(2024);
        let mut max_count = 0;
        let mut needed_shift5 = 0;
        for _ in 0..10_000 {
            let q = random_q(&m, &mut rng);
            let t = fk_frame(&m, &q);
            let sols = ik.solve_frame(&t, q[2], &m.home);
            assert!(!sols.is_empty(), "no solution for {q:?}");
            max_count = max_count.max(sols.len());
            let mut found = false;
            for s in sols.iter() {
                assert!(s.iter().all(|v| v.is_finite()));
                assert!(m.within_limits(s), "{s:?}");
                let (ep, er) = pose_err(&m, s, &t);
                assert!(
                    ep < 1e-9 && er < 1e-9,
                    "branch off the pose by {ep} m / {er}"
                );
                if manhattan(s, &q) < 1e-7 {
                    found = true;
                }
            }
            assert!(found, "q = {q:?} not among {:?}", sols.as_slice());
            if q[4] < -PI {
                needed_shift5 += 1;
            }
        }
        assert!((4..=8).contains(&max_count), "{max_count}");
        // About a quarter of configurations need joint 5's -2*pi shift (ERRATA).
        assert!(needed_shift5 > 1000, "{needed_shift5}");
    }

    #[test]
    fn unreachable_pose_has_no_solution_and_no_nan() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let far = Pose::translation(2.0, 0.0, 0.0);
        for i in 0..100 {
            let t3 = -2.8 + 5.6 * f64::from(i) / 99.0;
            assert!(ik.solve(&far, t3, &m.home).is_empty());
        }
        // theta3 outside its limits, NaN inputs.
        let x = fk(&m, &m.home);
        assert!(ik.solve(&x, 3.0, &m.home).is_empty());
        assert!(ik.solve(&x, f64::NAN, &m.home).is_empty());
        let nan = Pose::translation(f64::NAN, 0.0, 0.0);
        assert!(ik.solve(&nan, 0.0, &m.home).is_empty());
    }

    #[test]
    fn wrist_singularity_keeps_reference_theta5() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let q = Joints::from([0.3, 0.7, -0.4, 1.2, 0.5, 0.0, -0.3]);
        let t = fk_frame(&m, &q);
        let mut reference = q;
        reference[4] = 0.9; // a different split of the aligned rotation
        let sols = ik.solve_frame(&t, q[2], &reference);
        assert!(!sols.is_empty());
        for s in sols.iter() {
            let (ep, er) = pose_err(&m, s, &t);
            assert!(ep < 1e-9 && er < 1e-9);
        }
        // One solution keeps theta5 = 0.9 and theta6 = 0 with theta5 + theta7 preserved.
        assert!(sols.iter().any(|s| (s[4] - 0.9).abs() < 1e-12
            && s[5].abs() < 1e-12
            && (s[4] + s[6] - 0.2).abs() < 1e-9));
    }

    #[test]
    fn shoulder_singularity_keeps_reference_theta1() {
        // Wrist centre on the base z axis: arm straight up with a bent wrist.
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let q = Joints::from([0.0, 0.0, 0.0, 0.0, 0.4, 0.9, 0.2]);
        let t = fk_frame(&m, &q);
        let mut reference = q;
        reference[0] = 0.6;
        let sols = ik.solve_frame(&t, 0.0, &reference);
        assert!(!sols.is_empty());
        for s in sols.iter() {
            let (ep, er) = pose_err(&m, s, &t);
            assert!(ep < 1e-9 && er < 1e-9, "{ep} {er}");
        }
        assert!(sols.iter().any(|s| (s[0] - 0.6).abs() < 1e-12));
    }

    #[test]
    fn orientation_hold_recovers_wrist() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for _ in 0..1000 {
            let q = random_q(&m, &mut rng);
            let t = fk_frame(&m, &q);
            let w = ik
                .wrist_for_orientation([q[0], q[1], q[2], q[3]], &t.r, &q)
                .unwrap();
            assert!((w[0] - q[4]).abs() + (w[1] - q[5]).abs() + (w[2] - q[6]).abs() < 1e-7);
        }
    }

    #[test]
    fn rejects_other_structures() {
        let mut m = ArmModel::wam();
        m.dh[5].a = 0.01;
        assert!(WamIk::new(&m).unwrap_err().to_string().contains("a6"));
    }
}
