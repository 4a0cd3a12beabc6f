//! Joint splines through timed knots (3.2.2, "we fit the path using splines"), sampled at
//! the control rate.
//!
//! Each joint is a monotone piecewise cubic Hermite interpolant (Fritsch-Carlson with the
//! Fritsch-Butland tangents): C1, zero velocity at both ends, and no overshoot between
//! knots, so every sample lies between two knot values and therefore inside the joint
//! limits when the knots do. Speed limits hold by construction too: the velocity of each
//! cubic is a quadratic whose maximum is computed exactly, and segments that would be too
//! fast are stretched in time (see [`JointSpline::fit`]).

use super::speed_bound::{lever_bounds, segment_speed_bound, SegmentVelocity};
use super::timing::{SpeedLimits, TimedKnots};
use super::{positive, PathError};
use crate::kinematics::{jacobian_world, Jacobian};
use crate::math::{Joints, DOF};
use crate::model::ArmModel;

/// How [`JointSpline::fit_with_cartesian_check`] keeps the tool plate within its speed
/// limits between the knots.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CartesianCheck {
    /// A conservative bound of each segment's peak speed from the Jacobians at its two
    /// knots (computed once per fit) and the joint-space polynomial (see
    /// `path/speed_bound.rs`): holds everywhere between the knots, not only at check
    /// points, and costs one Jacobian per knot.
    #[default]
    Bound,
    /// The speed at [`CARTESIAN_CHECKS`] + 1 points of every segment, one Jacobian each,
    /// against the limits reduced by [`CARTESIAN_MARGIN`] (the method before the bound;
    /// kept so that earlier conversions can be reproduced exactly).
    Sampled,
}

/// Check points per segment for the Cartesian speed limit of [`CartesianCheck::Sampled`].
pub const CARTESIAN_CHECKS: usize = 32;
/// Relative margin below the Cartesian limits that the check points must keep (1%).
pub const CARTESIAN_MARGIN: f64 = 0.01;
/// Extra factor on each per-segment stretch.
const STRETCH_SLACK: f64 = 1.001;

/// One sample of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySample {
    /// Time (s) from the start.
    pub t: f64,
    /// Joint positions (rad).
    pub q: Joints,
    /// Joint velocities (rad/s).
    pub qd: Joints,
}

/// A C1 joint trajectory through knots: one monotone cubic Hermite per joint and segment.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpline {
    times: Vec<f64>,
    q: Vec<Joints>,
    m: Vec<Joints>,
}

/// Fritsch-Butland tangents, zero at the ends and at every local extremum: the interpolant
/// is monotone on each segment (its tangents satisfy the Fritsch-Carlson conditions
/// alpha, beta <= 3).
fn tangents(times: &[f64], q: &[Joints]) -> Vec<Joints> {
    let n = q.len();
    let mut m = vec![Joints::zeros(); n];
    for k in 1..n.saturating_sub(1) {
        let h0 = times[k] - times[k - 1];
        let h1 = times[k + 1] - times[k];
        let w1 = 2.0 * h1 + h0;
        let w2 = h1 + 2.0 * h0;
        for j in 0..DOF {
            let d0 = (q[k][j] - q[k - 1][j]) / h0;
            let d1 = (q[k + 1][j] - q[k][j]) / h1;
            if d0 * d1 > 0.0 {
                m[k][j] = (w1 + w2) / (w1 / d0 + w2 / d1);
            }
        }
    }
    m
}

/// Largest |v| over s in [0, 1] of the Hermite velocity on a segment of length `h` from
/// `q0` to `q1` with end tangents `m0`, `m1`: `v(s) = a s^2 + b s + c` with
/// `a = 3 m0 + 3 m1 - 6 d`, `b = 6 d - 4 m0 - 2 m1`, `c = m0`, `d = (q1 - q0) / h`.
fn segment_max_speed(h: f64, q0: f64, q1: f64, m0: f64, m1: f64) -> f64 {
    let d = (q1 - q0) / h;
    let a = 3.0 * m0 + 3.0 * m1 - 6.0 * d;
    let b = 6.0 * d - 4.0 * m0 - 2.0 * m1;
    let mut v = m0.abs().max(m1.abs());
    if a != 0.0 {
        let s = -b / (2.0 * a);
        if s > 0.0 && s < 1.0 {
            v = v.max((a * s * s + b * s + m0).abs());
        }
    }
    v
}

impl JointSpline {
    /// Fits the spline through `knots` and slows it down where needed so that no joint
    /// exceeds `joint_speed` (rad/s) anywhere.
    ///
    /// Repeated knots (same joints, same time) are merged. The stretch: while a segment's
    /// exact peak speed exceeds a limit, its duration is multiplied by the excess ratio and
    /// the tangents recomputed (at most 32 rounds); then, if any excess remains, every
    /// duration is multiplied by the largest ratio, which divides all velocities by it
    /// exactly (the tangents scale with 1/time). So the result never exceeds the limits,
    /// and knots that already obey them (a cubic's peak can be 1.5x its secant speed) only
    /// lose time where they must.
    pub fn fit(knots: &TimedKnots, joint_speed: &Joints) -> Result<JointSpline, PathError> {
        for v in joint_speed.iter() {
            positive("max joint speed", *v)?;
        }
        let mut s = Self::fit_unlimited(knots)?;
        s.stretch(|sp, k| sp.segment_ratio(k, joint_speed));
        Ok(s)
    }

    /// Like [`JointSpline::fit`], and also keeps the end-effector's linear and angular
    /// speed (tool-plate origin, `|J q'|` from [`jacobian_world`]) within `limits.linear`
    /// and `limits.angular` between the knots, not only on average over each segment as
    /// Eq. 30 does (a cubic's peak can be 1.5x its secant). By [`CartesianCheck::Bound`].
    pub fn fit_with_cartesian(
        knots: &TimedKnots,
        model: &ArmModel,
        limits: &SpeedLimits,
    ) -> Result<JointSpline, PathError> {
        Self::fit_with_cartesian_check(knots, model, limits, CartesianCheck::Bound)
    }

    /// [`JointSpline::fit_with_cartesian`] by the chosen check.
    ///
    /// [`CartesianCheck::Bound`]: a segment's ratio is the larger of its exact joint-speed
    /// ratio and its bounded tool-plate speed over the limits; segments above 1 are
    /// stretched as in [`JointSpline::fit`].
    ///
    /// [`CartesianCheck::Sampled`]: the Cartesian speed is not polynomial in time, so it is
    /// checked rather than solved:
    /// on [`CARTESIAN_CHECKS`] + 1 evenly spaced points of every segment, against the limits
    /// reduced by [`CARTESIAN_MARGIN`] (a smooth peak between check points exceeds the
    /// checked values by a relative amount of order `(1 / 2 CARTESIAN_CHECKS)^2`, far below
    /// the margin). Segments that exceed are stretched as in [`JointSpline::fit`], with the
    /// same uniform rescaling at the end.
    pub fn fit_with_cartesian_check(
        knots: &TimedKnots,
        model: &ArmModel,
        limits: &SpeedLimits,
        check: CartesianCheck,
    ) -> Result<JointSpline, PathError> {
        let limits = SpeedLimits::per_joint(limits.linear, limits.angular, limits.joint)?;
        let mut s = Self::fit_unlimited(knots)?;
        match check {
            CartesianCheck::Sampled => s.stretch(|sp, k| {
                let (v, w) = sp.segment_cartesian_peak(model, k);
                let cart = (v / limits.linear).max(w / limits.angular) / (1.0 - CARTESIAN_MARGIN);
                sp.segment_ratio(k, &limits.joint).max(cart)
            }),
            CartesianCheck::Bound => {
                // The knots do not move when segments are stretched: one Jacobian each.
                let jac: Vec<Jacobian> = s.q.iter().map(|q| jacobian_world(model, q)).collect();
                let levers = lever_bounds(model);
                s.stretch(|sp, k| {
                    let (v, w) =
                        segment_speed_bound(&sp.segment_velocity(k), &jac[k], &jac[k + 1], &levers);
                    let cart = (v / limits.linear).max(w / limits.angular);
                    sp.segment_ratio(k, &limits.joint).max(cart)
                });
            }
        }
        Ok(s)
    }

    /// Segment `k`'s Hermite velocity polynomial per joint and its exact peak.
    fn segment_velocity(&self, k: usize) -> SegmentVelocity {
        let h = self.times[k + 1] - self.times[k];
        let (q0, q1, m0, m1) = (&self.q[k], &self.q[k + 1], &self.m[k], &self.m[k + 1]);
        let d = (q1 - q0) / h;
        SegmentVelocity {
            h,
            a: (m0 + m1) * 3.0 - d * 6.0,
            b: d * 6.0 - m0 * 4.0 - m1 * 2.0,
            c: *m0,
            peak: Joints::from_fn(|j, _| segment_max_speed(h, q0[j], q1[j], m0[j], m1[j])),
        }
    }

    /// Upper bounds of the linear and angular tool-plate speed (m/s, rad/s) over every
    /// segment by [`CartesianCheck::Bound`]'s bound (for reports and tests).
    #[must_use]
    pub fn cartesian_bound(&self, model: &ArmModel) -> (f64, f64) {
        let levers = lever_bounds(model);
        let jac: Vec<Jacobian> = self.q.iter().map(|q| jacobian_world(model, q)).collect();
        (0..self.q.len().saturating_sub(1))
            .map(|k| segment_speed_bound(&self.segment_velocity(k), &jac[k], &jac[k + 1], &levers))
            .fold((0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)))
    }

    /// Peak linear and angular tool-plate speed over the check points of segment `k`.
    fn segment_cartesian_peak(&self, model: &ArmModel, k: usize) -> (f64, f64) {
        let mut peak: (f64, f64) = (0.0, 0.0);
        for i in 0..=CARTESIAN_CHECKS {
            let (q, qd) = self.eval_segment(k, i as f64 / CARTESIAN_CHECKS as f64);
            let twist = jacobian_world(model, &q) * qd;
            let v = twist.fixed_rows::<3>(0).norm();
            let w = twist.fixed_rows::<3>(3).norm();
            peak = (peak.0.max(v), peak.1.max(w));
        }
        peak
    }

    /// Peak linear and angular tool-plate speed (m/s, rad/s) over `per_segment` + 1 evenly
    /// spaced points of every segment (a sampled estimate, for reports and tests).
    #[must_use]
    pub fn cartesian_peak(&self, model: &ArmModel, per_segment: usize) -> (f64, f64) {
        let n = per_segment.max(1);
        let mut peak: (f64, f64) = (0.0, 0.0);
        for k in 0..self.q.len().saturating_sub(1) {
            for i in 0..=n {
                let (q, qd) = self.eval_segment(k, i as f64 / n as f64);
                let twist = jacobian_world(model, &q) * qd;
                peak = (
                    peak.0.max(twist.fixed_rows::<3>(0).norm()),
                    peak.1.max(twist.fixed_rows::<3>(3).norm()),
                );
            }
        }
        peak
    }

    /// Stretches segments whose ratio (peak speed / limit, by `ratio(spline, segment)`)
    /// exceeds 1: up to 32 rounds of per-segment stretching, then one uniform scale by the
    /// worst remaining ratio, which divides every velocity (joint and Cartesian) by it
    /// exactly.
    fn stretch(&mut self, ratio: impl Fn(&JointSpline, usize) -> f64) {
        if self.q.len() < 2 {
            return;
        }
        let segs = self.q.len() - 1;
        let mut h: Vec<f64> = self.times.windows(2).map(|w| w[1] - w[0]).collect();
        let mut r: Vec<f64> = (0..segs).map(|k| ratio(self, k)).collect();
        for _ in 0..32 {
            let over: Vec<usize> = (0..segs).filter(|&k| r[k] > 1.0).collect();
            if over.is_empty() {
                return;
            }
            // A little slack (0.1%) so that the neighbours' tangents, which change with the
            // stretch, do not push a segment just over its limit again round after round.
            for &k in &over {
                h[k] *= r[k] * STRETCH_SLACK;
            }
            self.set_durations(&h);
            // Stretching segment k changes the tangents at knots k and k + 1, so only
            // segments k - 1, k and k + 1 need a new ratio.
            let mut dirty = vec![false; segs];
            for &k in &over {
                for d in dirty
                    .iter_mut()
                    .take((k + 2).min(segs))
                    .skip(k.saturating_sub(1))
                {
                    *d = true;
                }
            }
            for k in 0..segs {
                if dirty[k] {
                    r[k] = ratio(self, k);
                }
            }
        }
        let worst = r.iter().copied().fold(1.0, f64::max);
        if worst > 1.0 {
            for hk in &mut h {
                *hk *= worst * (1.0 + 1e-12);
            }
            self.set_durations(&h);
        }
    }

    /// Fits the spline through `knots` with their times as given (no speed limit).
    pub fn fit_unlimited(knots: &TimedKnots) -> Result<JointSpline, PathError> {
        if knots.times.len() != knots.joints.len() {
            return Err(PathError::LengthMismatch {
                poses: knots.times.len(),
                joints: knots.joints.len(),
            });
        }
        if knots.joints.is_empty() {
            return Err(PathError::TooFewKnots { found: 0, min: 1 });
        }
        let mut times: Vec<f64> = Vec::with_capacity(knots.times.len());
        let mut q: Vec<Joints> = Vec::with_capacity(knots.joints.len());
        for (k, (t, qk)) in knots.times.iter().zip(&knots.joints).enumerate() {
            if !qk.iter().all(|v| v.is_finite()) {
                return Err(PathError::NonFiniteJoints { knot: k });
            }
            if !t.is_finite() {
                return Err(PathError::BadParameter {
                    name: "knot time",
                    value: *t,
                });
            }
            if let (Some(tp), Some(qp)) = (times.last(), q.last()) {
                if *t == *tp && qk == qp {
                    continue; // a repeated knot: nothing to interpolate
                }
                if *t <= *tp {
                    return Err(PathError::TimesNotIncreasing {
                        knot: k,
                        t: *t,
                        previous: *tp,
                    });
                }
            }
            times.push(*t);
            q.push(*qk);
        }
        let m = tangents(&times, &q);
        Ok(JointSpline { times, q, m })
    }

    fn set_durations(&mut self, h: &[f64]) {
        let t0 = self.times[0];
        let mut t = t0;
        for (k, hk) in h.iter().enumerate() {
            t += hk;
            self.times[k + 1] = t;
        }
        self.m = tangents(&self.times, &self.q);
    }

    /// Per segment, the largest ratio of exact peak joint speed to the joint's limit.
    fn segment_ratio(&self, k: usize, joint_speed: &Joints) -> f64 {
        let h = self.times[k + 1] - self.times[k];
        (0..DOF)
            .map(|j| {
                segment_max_speed(
                    h,
                    self.q[k][j],
                    self.q[k + 1][j],
                    self.m[k][j],
                    self.m[k + 1][j],
                ) / joint_speed[j]
            })
            .fold(0.0, f64::max)
    }

    /// Exact peak speed of each joint over the whole trajectory (rad/s).
    #[must_use]
    pub fn max_speed(&self) -> Joints {
        let mut out = Joints::zeros();
        for k in 0..self.q.len().saturating_sub(1) {
            let h = self.times[k + 1] - self.times[k];
            for j in 0..DOF {
                out[j] = out[j].max(segment_max_speed(
                    h,
                    self.q[k][j],
                    self.q[k + 1][j],
                    self.m[k][j],
                    self.m[k + 1][j],
                ));
            }
        }
        out
    }

    /// Knot times (s), after any stretching.
    #[must_use]
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Joint knots the spline passes through.
    #[must_use]
    pub fn knots(&self) -> &[Joints] {
        &self.q
    }

    /// Start time (s).
    #[must_use]
    pub fn start(&self) -> f64 {
        self.times[0]
    }

    /// Duration (s).
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }

    /// Position and velocity at time `t` (clamped to the spline's time range: before the
    /// start it holds the first knot, after the end the last, at zero velocity).
    #[must_use]
    pub fn eval(&self, t: f64) -> (Joints, Joints) {
        let n = self.q.len();
        if n == 1 || t <= self.times[0] || t.is_nan() {
            return (self.q[0], Joints::zeros());
        }
        if t >= self.times[n - 1] {
            return (self.q[n - 1], Joints::zeros());
        }
        // The segment k with times[k] <= t < times[k+1].
        let k = self.times.partition_point(|tk| *tk <= t) - 1;
        let h = self.times[k + 1] - self.times[k];
        self.eval_segment(k, (t - self.times[k]) / h)
    }

    /// Position and velocity at the fraction `s` in [0, 1] of segment `k`.
    fn eval_segment(&self, k: usize, s: f64) -> (Joints, Joints) {
        let h = self.times[k + 1] - self.times[k];
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let (q0, q1, m0, m1) = (&self.q[k], &self.q[k + 1], &self.m[k], &self.m[k + 1]);
        let q = q0 * h00 + m0 * (h10 * h) + q1 * h01 + m1 * (h11 * h);
        let d00 = 6.0 * s2 - 6.0 * s;
        let d10 = 3.0 * s2 - 4.0 * s + 1.0;
        let d11 = 3.0 * s2 - 2.0 * s;
        let qd = (q0 - q1) * (d00 / h) + m0 * d10 + m1 * d11;
        (q, qd)
    }

    /// Samples at `rate_hz` (500 Hz for the WAM's control loop): t = start + k / rate up to
    /// the end, plus the end itself when it falls between ticks.
    pub fn sample(&self, rate_hz: f64) -> Result<Vec<TrajectorySample>, PathError> {
        let rate = positive("control rate", rate_hz)?;
        let dur = self.duration();
        let ticks = (dur * rate + 1e-9).floor() as usize;
        let mut out: Vec<TrajectorySample> = (0..=ticks)
            .map(|k| {
                let t = (k as f64 / rate).min(dur);
                let (q, qd) = self.eval(self.start() + t);
                TrajectorySample { t, q, qd }
            })
            .collect();
        if out[out.len() - 1].t < dur {
            let (q, qd) = self.eval(self.start() + dur);
            out.push(TrajectorySample { t: dur, q, qd });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_knots(rng: &mut ChaCha8Rng, n: usize) -> TimedKnots {
        let mut t = 0.0;
        let mut q = Joints::zeros();
        let mut times = vec![];
        let mut joints = vec![];
        for _ in 0..n {
            times.push(t);
            joints.push(q);
            t += rng.random_range(0.01..0.3);
            q += Joints::from_fn(|_, _| rng.random_range(-0.2..0.2));
        }
        TimedKnots { times, joints }
    }

    #[test]
    fn interpolates_knots_with_zero_end_velocity_and_continuous_velocity() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let k = random_knots(&mut rng, 12);
        let s = JointSpline::fit_unlimited(&k).unwrap();
        for (t, q) in k.times.iter().zip(&k.joints) {
            assert!((s.eval(*t).0 - q).norm() < 1e-12);
        }
        assert!(s.eval(0.0).1.norm() == 0.0);
        assert!(s.eval(k.duration()).1.norm() == 0.0);
        // C1 at interior knots: left and right limits of velocity agree; velocity matches a
        // central finite difference of position.
        for t in &k.times[1..k.times.len() - 1] {
            // A jump would be of the order of the velocities (0.1-10 rad/s); the acceleration
            // over 2e-10 s changes them by < 1e-6.
            let (_, l) = s.eval(t - 1e-10);
            let (_, r) = s.eval(t + 1e-10);
            assert!((l - r).norm() < 1e-5, "{}", (l - r).norm());
        }
        for i in 0..200 {
            let t = k.duration() * (i as f64 + 0.5) / 200.0;
            let fd = (s.eval(t + 1e-6).0 - s.eval(t - 1e-6).0) / 2e-6;
            assert!((fd - s.eval(t).1).norm() < 1e-6);
        }
    }

    #[test]
    fn no_overshoot_and_speed_limits_hold_on_dense_samples() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        for _ in 0..50 {
            let k = random_knots(&mut rng, 10);
            let lim = Joints::from_fn(|_, _| rng.random_range(0.3..2.0));
            let s = JointSpline::fit(&k, &lim).unwrap();
            // Still through the same joint knots.
            assert_eq!(s.knots(), &k.joints[..]);
            let samples = s.sample(2000.0).unwrap();
            for w in s.times().windows(2).zip(s.knots().windows(2)) {
                let ((t0, t1), (q0, q1)) = ((w.0[0], w.0[1]), (w.1[0], w.1[1]));
                for smp in samples.iter().filter(|x| x.t >= t0 && x.t <= t1) {
                    for j in 0..DOF {
                        let (lo, hi) = (q0[j].min(q1[j]), q0[j].max(q1[j]));
                        assert!(smp.q[j] >= lo - 1e-12 && smp.q[j] <= hi + 1e-12);
                    }
                }
            }
            for smp in &samples {
                for j in 0..DOF {
                    assert!(
                        smp.qd[j].abs() <= lim[j] * (1.0 + 1e-9),
                        "{} > {}",
                        smp.qd[j],
                        lim[j]
                    );
                }
            }
            // The analytic peak agrees with a dense sample's peak (from above, within the
            // sampling resolution).
            let peak = s.max_speed();
            for j in 0..DOF {
                let sampled = samples.iter().map(|x| x.qd[j].abs()).fold(0.0, f64::max);
                assert!(sampled <= peak[j] + 1e-9 && sampled >= peak[j] * 0.99);
            }
        }
    }

    #[test]
    fn sampling_hits_the_control_ticks_and_the_end() {
        let k = TimedKnots {
            times: vec![0.0, 0.5, 1.003],
            joints: vec![Joints::zeros(), Joints::repeat(0.1), Joints::repeat(0.3)],
        };
        let s = JointSpline::fit_unlimited(&k).unwrap();
        let v = s.sample(500.0).unwrap();
        assert!((v[1].t - 0.002).abs() < 1e-15);
        assert_eq!(v.len(), 503); // 0..=501 ticks, then 1.003
        assert!((v[v.len() - 1].t - 1.003).abs() < 1e-15);
        assert!((v[v.len() - 1].q - Joints::repeat(0.3)).norm() < 1e-15);
        assert!(s.sample(0.0).is_err());
    }

    #[test]
    fn bad_knots_are_errors() {
        let k = TimedKnots {
            times: vec![0.0, 0.0],
            joints: vec![Joints::zeros(), Joints::repeat(0.1)],
        };
        assert!(matches!(
            JointSpline::fit_unlimited(&k),
            Err(PathError::TimesNotIncreasing { knot: 1, .. })
        ));
        let k = TimedKnots {
            times: vec![0.0, 0.0, 1.0],
            joints: vec![Joints::zeros(), Joints::zeros(), Joints::repeat(f64::NAN)],
        };
        assert_eq!(
            JointSpline::fit_unlimited(&k),
            Err(PathError::NonFiniteJoints { knot: 2 })
        );
    }
}
