//! Time scaling of the joint knots (3.2.3, Eqs. 30-31, with the max(1, c) of ERRATA).

use super::{positive, PathError};
use crate::math::{rotation_angle_between, Joints, Pose, DOF};

/// Speed limits for a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLimits {
    /// Largest end-effector linear speed v (m/s).
    pub linear: f64,
    /// Largest end-effector angular speed omega (rad/s).
    pub angular: f64,
    /// Largest speed of each joint (rad/s).
    pub joint: Joints,
}

impl SpeedLimits {
    /// Limits with one speed limit for every joint; errors name the bad value.
    pub fn new(linear: f64, angular: f64, joint: f64) -> Result<SpeedLimits, PathError> {
        Self::per_joint(linear, angular, Joints::repeat(joint))
    }

    /// Limits with a speed limit per joint.
    pub fn per_joint(linear: f64, angular: f64, joint: Joints) -> Result<SpeedLimits, PathError> {
        positive("max linear speed", linear)?;
        positive("max angular speed", angular)?;
        for v in joint.iter() {
            positive("max joint speed", *v)?;
        }
        Ok(SpeedLimits {
            linear,
            angular,
            joint,
        })
    }
}

/// Joint knots with their times (s), first at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedKnots {
    /// Knot times (s), non-decreasing; equal only for repeated knots (no motion).
    pub times: Vec<f64>,
    /// Joint knots.
    pub joints: Vec<Joints>,
}

impl TimedKnots {
    /// Total duration (s).
    #[must_use]
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Largest ratio over segments and joints of the piecewise-linear joint speed
    /// `|dtheta| / dt` to the joint's limit (0 for no motion).
    #[must_use]
    pub fn max_speed_ratio(&self, joint_speed: &Joints) -> f64 {
        let mut c: f64 = 0.0;
        for k in 1..self.joints.len() {
            let dt = self.times[k] - self.times[k - 1];
            for j in 0..DOF {
                let dq = (self.joints[k][j] - self.joints[k - 1][j]).abs();
                if dq > 0.0 {
                    c = c.max(dq / (dt * joint_speed[j]));
                }
            }
        }
        c
    }
}

/// What time scaling did.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// The timed knots.
    pub knots: TimedKnots,
    /// Eq. 30 increments before the joint-speed scaling (s), one per segment.
    pub cartesian_dt: Vec<f64>,
    /// c of Eq. 31 (the factor applied is max(1, c)).
    pub c: f64,
}

/// Times the knots (3.2.3): `dt_i = max(|dP_i| / v, phi_i / omega)` (Eq. 30, the trace
/// angle clamped), then every `dt_i` times `max(1, c)` with
/// `c = max_i max_k |dtheta_{i,k}| / (dt_i * joint_speed_k)` (Eq. 31, per joint limit).
/// Scaling all increments by one factor keeps the synchronised translation and rotation.
///
/// A segment whose poses coincide (dt_i = 0) while its joints move would have an infinite
/// ratio; it is given the time its fastest joint needs at its limit instead.
pub fn time_knots(
    poses: &[Pose],
    joints: &[Joints],
    limits: &SpeedLimits,
) -> Result<Timing, PathError> {
    if poses.len() != joints.len() {
        return Err(PathError::LengthMismatch {
            poses: poses.len(),
            joints: joints.len(),
        });
    }
    if joints.is_empty() {
        return Err(PathError::TooFewKnots { found: 0, min: 1 });
    }
    if let Some(k) = joints.iter().position(|q| !q.iter().all(|v| v.is_finite())) {
        return Err(PathError::NonFiniteJoints { knot: k });
    }
    let limits = SpeedLimits::per_joint(limits.linear, limits.angular, limits.joint)?;
    let mut dts = Vec::with_capacity(poses.len().saturating_sub(1));
    for i in 1..poses.len() {
        let dp = (poses[i].translation.vector - poses[i - 1].translation.vector).norm();
        let phi = rotation_angle_between(
            poses[i].rotation.to_rotation_matrix().matrix(),
            poses[i - 1].rotation.to_rotation_matrix().matrix(),
        );
        let mut dt = (dp / limits.linear).max(phi / limits.angular);
        if dt == 0.0 {
            let dq = joints[i] - joints[i - 1];
            dt = (0..DOF)
                .map(|k| dq[k].abs() / limits.joint[k])
                .fold(0.0, f64::max);
        }
        dts.push(dt);
    }
    // Eq. 31.
    let mut c: f64 = 0.0;
    for (i, dt) in dts.iter().enumerate() {
        for k in 0..DOF {
            let dq = (joints[i + 1][k] - joints[i][k]).abs();
            if dq > 0.0 {
                c = c.max(dq / (dt * limits.joint[k]));
            }
        }
    }
    let scale = c.max(1.0);
    let mut times = Vec::with_capacity(joints.len());
    let mut t = 0.0;
    times.push(t);
    for dt in &dts {
        t += dt * scale;
        times.push(t);
    }
    Ok(Timing {
        knots: TimedKnots {
            times,
            joints: joints.to_vec(),
        },
        cartesian_dt: dts,
        c,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::pose_from_translation_axis_angle;
    use nalgebra::Vector3;

    #[test]
    fn eq30_and_eq31_by_hand() {
        // Three knots: 1 cm translation, then 0.1 rad rotation.
        let p0 = pose_from_translation_axis_angle(&Vector3::zeros(), &Vector3::zeros());
        let p1 = pose_from_translation_axis_angle(&Vector3::new(0.01, 0.0, 0.0), &Vector3::zeros());
        let p2 = pose_from_translation_axis_angle(
            &Vector3::new(0.01, 0.0, 0.0),
            &Vector3::new(0.0, 0.0, 0.1),
        );
        let q0 = Joints::zeros();
        let mut q1 = q0;
        q1[0] = 0.02;
        let mut q2 = q1;
        q2[6] = 0.1;
        // v = 0.1 m/s: dt1 = 0.1 s; omega = 0.5 rad/s: dt2 = 0.2 s. Joint speeds 0.2 and 0.5
        // rad/s against a limit of 1 rad/s: c = 0.5, no scaling (ERRATA: max(1, c)).
        let lim = SpeedLimits::new(0.1, 0.5, 1.0).unwrap();
        let t = time_knots(&[p0, p1, p2], &[q0, q1, q2], &lim).unwrap();
        assert!((t.cartesian_dt[0] - 0.1).abs() < 1e-12);
        assert!((t.cartesian_dt[1] - 0.2).abs() < 1e-12);
        assert!((t.c - 0.5).abs() < 1e-9);
        assert!((t.knots.duration() - 0.3).abs() < 1e-12);
        // A joint limit of 0.25 rad/s: c = 0.5 / 0.25 = 2, every increment doubles.
        let lim = SpeedLimits::new(0.1, 0.5, 0.25).unwrap();
        let t = time_knots(&[p0, p1, p2], &[q0, q1, q2], &lim).unwrap();
        assert!((t.c - 2.0).abs() < 1e-9);
        assert!((t.knots.times[1] - 0.2).abs() < 1e-12);
        assert!((t.knots.duration() - 0.6).abs() < 1e-12);
        assert!(t.knots.max_speed_ratio(&lim.joint) <= 1.0 + 1e-12);
        // Coinciding poses with moving joints get the joint-limited time.
        let t = time_knots(&[p0, p0], &[q0, q1], &lim).unwrap();
        assert!((t.knots.duration() - 0.08).abs() < 1e-12);
    }

    #[test]
    fn bad_limits_and_lengths_are_errors() {
        assert!(matches!(
            SpeedLimits::new(0.1, f64::NAN, 1.0),
            Err(PathError::BadParameter {
                name: "max angular speed",
                ..
            })
        ));
        assert!(matches!(
            SpeedLimits::new(0.1, 0.1, -1.0),
            Err(PathError::BadParameter {
                name: "max joint speed",
                ..
            })
        ));
        let lim = SpeedLimits::new(0.1, 0.5, 1.0).unwrap();
        assert_eq!(
            time_knots(&[Pose::identity()], &[], &lim),
            Err(PathError::LengthMismatch {
                poses: 1,
                joints: 0
            })
        );
    }
}
