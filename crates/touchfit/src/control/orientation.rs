//! Orientation hold during exploratory moves (dissertation 3.3): joints 1-4 follow the
//! planned trajectory while joints 5-7 are recomputed every tick from the *sensed* joints
//! 1-4 so that the tool plate keeps the planned orientation (Eq. 107), picking the wrist
//! solution closest to the current joints.

use crate::kinematics::WamIk;
use crate::math::Joints;
use nalgebra::Matrix3;

/// The joint target of one tick under orientation hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationHoldTarget {
    /// Joints 1-4 as planned, joints 5-7 from Eq. 107 (or as planned on fallback).
    pub q: Joints,
    /// Whether joints 5-7 came from Eq. 107; `false` means no wrist solution within the
    /// limits existed and the planned wrist joints were kept.
    pub from_ik: bool,
}

/// Joint target holding the tool-plate orientation `r_we` (world frame) given the planned
/// joints `q_planned` and the sensed joints `q_sensed`: the wrist angles that give `r_we`
/// with the *sensed* joints 1-4 (Eq. 107), closest to the sensed wrist; joints 1-4 of the
/// target stay as planned. Falls back to the planned wrist when Eq. 107 has no solution
/// inside the joint limits.
#[must_use]
pub fn orientation_hold_target(
    ik: &WamIk,
    q_planned: &Joints,
    q_sensed: &Joints,
    r_we: &Matrix3<f64>,
) -> OrientationHoldTarget {
    let first4 = [q_sensed[0], q_sensed[1], q_sensed[2], q_sensed[3]];
    let mut q = *q_planned;
    match ik.wrist_for_orientation(first4, r_we, q_sensed) {
        Some(w) => {
            q[4] = w[0];
            q[5] = w[1];
            q[6] = w[2];
            OrientationHoldTarget { q, from_ik: true }
        }
        None => OrientationHoldTarget { q, from_ik: false },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::fk_frame;
    use crate::model::ArmModel;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn sensed_first_four_with_held_wrist_reproduce_the_orientation() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(121);
        let mut held = 0;
        for _ in 0..500 {
            let mut planned = Joints::from_fn(|i, _| {
                rng.random_range(m.joint_min[i] + 0.3..m.joint_max[i] - 0.3)
            });
            // Away from the wrist singularity (theta6 = 0), where only theta5 + theta7 is
            // determined and "nearest" is a matter of splitting it.
            if planned[5].abs() < 0.3 {
                planned[5] = 0.3_f64.copysign(planned[5]);
            }
            let r_we = fk_frame(&m, &planned).r;
            // Contact pushed joints 1-4 off the plan a little; the wrist lags too.
            let sensed = planned + Joints::from_fn(|_, _| rng.random_range(-0.05..0.05));
            let t = orientation_hold_target(&ik, &planned, &sensed, &r_we);
            for i in 0..4 {
                assert_eq!(t.q[i], planned[i]);
            }
            if t.from_ik {
                held += 1;
                let mut actual = sensed;
                actual[4] = t.q[4];
                actual[5] = t.q[5];
                actual[6] = t.q[6];
                assert!((fk_frame(&m, &actual).r - r_we).norm() < 1e-9);
                assert!(m.within_limits(&actual));
                // The nearest solution: close to the sensed wrist for a small push (the other
                // branch flips theta6's sign and is far away).
                let d: f64 = (4..7).map(|i| (t.q[i] - sensed[i]).abs()).sum();
                assert!(d < 0.6, "{d}");
                // And no farther than the other branch (theta5 + pi, -theta6, theta7 + pi),
                // whichever 2*pi shift of it is nearest.
                let wrap_near = |a: f64, r: f64| {
                    let two_pi = 2.0 * std::f64::consts::PI;
                    a + two_pi * ((r - a) / two_pi).round()
                };
                let alt = [
                    wrap_near(t.q[4] + std::f64::consts::PI, sensed[4]),
                    -t.q[5],
                    wrap_near(t.q[6] + std::f64::consts::PI, sensed[6]),
                ];
                let d_alt: f64 = (0..3).map(|k| (alt[k] - sensed[4 + k]).abs()).sum();
                assert!(d <= d_alt + 1e-9, "{d} vs {d_alt}");
            } else {
                assert_eq!(t.q, planned);
            }
        }
        assert!(held > 450, "{held}");
    }

    #[test]
    fn falls_back_to_the_planned_wrist_without_a_solution() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        // Ask for an orientation whose theta6 lies far past its 1.6 rad limit for these
        // first four joints: the tool z axis opposite to frame 4's z (theta6 = pi).
        let planned = Joints::from([0.2, 0.5, 0.1, 1.2, 0.0, 0.3, 0.0]);
        let r04 = fk_frame(&m, &Joints::from([0.2, 0.5, 0.1, 1.2, 0.0, 0.0, 0.0])).r;
        // Frame 4's orientation with the wrist at zero is r04 (wrist twists net to identity);
        // flip z and y to turn the tool over.
        let flip = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
        let r = r04 * flip;
        let t = orientation_hold_target(&ik, &planned, &planned, &r);
        assert!(!t.from_ik);
        assert_eq!(t.q, planned);
    }
}
