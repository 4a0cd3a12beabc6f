//! The references the follower samples: a joint-space reference as a function of the move's
//! time ([`JointReference`]), a plainly sampled trajectory ([`SampledTrajectory`]) and the
//! path module's spline.

use crate::control::ControlError;
use crate::math::Joints;
use crate::path::JointSpline;

/// A joint-space reference the follower can sample: the planned joints and velocities as
/// functions of the move's time (s, from 0 at the start of the move). The path module's
/// [`JointSpline`] implements it; [`SampledTrajectory`] is a plain sampled one.
pub trait JointReference {
    /// The time at which the reference ends (s); sampling later returns the final point.
    fn duration(&self) -> f64;
    /// Planned joint positions and velocities at time `t` (clamped into [0, duration]).
    fn sample(&self, t: f64) -> (Joints, Joints);
}

/// A joint trajectory given as samples `(time, joints)`, interpolated by piecewise-cubic
/// Hermite curves whose knot velocities are the three-point (non-uniform) derivative
/// estimates, zero at both ends (moves start and end at rest). One sample is a constant
/// reference (hold a point).
#[derive(Debug, Clone, PartialEq)]
pub struct SampledTrajectory {
    times: Vec<f64>,
    q: Vec<Joints>,
    v: Vec<Joints>,
}

impl SampledTrajectory {
    /// Builds the trajectory. Times must be finite and strictly increasing, joints finite;
    /// the first sample's time is the start of the move (move time 0), so absolute times
    /// work as well as times from 0. Errors name the offending sample.
    pub fn new(samples: &[(f64, Joints)]) -> Result<SampledTrajectory, ControlError> {
        if samples.is_empty() {
            return Err(ControlError::BadTrajectory {
                index: 0,
                reason: "no samples".into(),
            });
        }
        for (i, (t, q)) in samples.iter().enumerate() {
            if !t.is_finite() {
                return Err(ControlError::BadTrajectory {
                    index: i,
                    reason: format!("time {t} is not finite"),
                });
            }
            if let Some(j) = q.iter().position(|v| !v.is_finite()) {
                return Err(ControlError::BadTrajectory {
                    index: i,
                    reason: format!("joint {} is not finite", j + 1),
                });
            }
            if i > 0 && *t <= samples[i - 1].0 {
                return Err(ControlError::BadTrajectory {
                    index: i,
                    reason: format!("time {t} does not increase (previous {})", samples[i - 1].0),
                });
            }
        }
        let times: Vec<f64> = samples.iter().map(|s| s.0).collect();
        let q: Vec<Joints> = samples.iter().map(|s| s.1).collect();
        let n = q.len();
        let mut v = vec![Joints::zeros(); n];
        for k in 1..n.saturating_sub(1) {
            let h0 = times[k] - times[k - 1];
            let h1 = times[k + 1] - times[k];
            let s0 = (q[k] - q[k - 1]) / h0;
            let s1 = (q[k + 1] - q[k]) / h1;
            // Second-order derivative estimate on a non-uniform grid.
            v[k] = (s0 * h1 + s1 * h0) / (h0 + h1);
        }
        Ok(SampledTrajectory { times, q, v })
    }

    /// The sample times (s).
    #[must_use]
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The sampled joints.
    #[must_use]
    pub fn joints(&self) -> &[Joints] {
        &self.q
    }
}

impl JointReference for SampledTrajectory {
    fn duration(&self) -> f64 {
        self.times[self.times.len() - 1] - self.times[0]
    }

    fn sample(&self, t: f64) -> (Joints, Joints) {
        let t = self.times[0] + t;
        let n = self.times.len();
        if n == 1 || t <= self.times[0] {
            return (self.q[0], Joints::zeros());
        }
        if t >= self.times[n - 1] {
            return (self.q[n - 1], Joints::zeros());
        }
        // Segment k: times[k] <= t < times[k + 1].
        let k = self.times.partition_point(|&x| x <= t) - 1;
        let h = self.times[k + 1] - self.times[k];
        let s = (t - self.times[k]) / h;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        let (q0, q1, v0, v1) = (&self.q[k], &self.q[k + 1], &self.v[k], &self.v[k + 1]);
        let q = q0 * h00 + v0 * (h * h10) + q1 * h01 + v1 * (h * h11);
        let d00 = 6.0 * s2 - 6.0 * s;
        let d10 = 3.0 * s2 - 4.0 * s + 1.0;
        let d01 = -6.0 * s2 + 6.0 * s;
        let d11 = 3.0 * s2 - 2.0 * s;
        let qd = q0 * (d00 / h) + v0 * d10 + q1 * (d01 / h) + v1 * d11;
        (q, qd)
    }
}

/// The path module's spline, from its own start time.
impl JointReference for JointSpline {
    fn duration(&self) -> f64 {
        JointSpline::duration(self)
    }

    fn sample(&self, t: f64) -> (Joints, Joints) {
        self.eval(self.start() + t)
    }
}
