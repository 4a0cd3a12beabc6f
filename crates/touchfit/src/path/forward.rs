//! Conversion forwards from the arm's configuration: the alternative when the backwards
//! conversion of 3.2.1 starts on another branch than the arm is on.
//!
//! The backwards walk starts from a goal configuration chosen at the path's far end, and
//! nothing ties that goal's redundancy to the arm's at the start. Where the path crosses the
//! wrist singularity (theta6 = 0, joints 5 and 7 aligned) only the sum of joints 5 and 7 is
//! fixed there, and a walk that leaves the singularity backwards can leave it with another
//! split than the arm has: the converted path then starts half a radian or more from the
//! arm's joints in joints 5 and 7. The forward walk starts from the arm's configuration and
//! takes each knot's closest solution to the previous knot's, so it stays on the arm's branch
//! through the crossing.

use super::cartesian::CartesianPath;
use super::convert::{
    check_walk_options, Conversion, ConvertOptions, Singularity, SingularityReason, Walk,
};
use super::PathError;
use crate::kinematics::WamIk;
use crate::math::Joints;
use crate::model::ArmModel;

/// Converts `path` forwards from `start` (the arm's configuration, at or near the first
/// knot's pose): each knot's closest-IK solution to the previous knot's configuration (the
/// first knot's to `start`) by the configured search, the exhaustive one when that finds
/// nothing, as [`convert_path`](super::convert_path) does backwards, and every segment
/// checked by [`check_segment`](super::check_segment) in the same direction as there (from the later knot towards
/// the earlier).
///
/// All or nothing: either complete (`valid_from == 0`, one joint knot per path knot), or with
/// `singularity` set, `valid_from` equal to the path's length and no joints (the valid part
/// of a forward walk is a head, and a step cannot end on a head).
///
/// # Errors
/// A search step that is not positive and finite, an unusable singularity threshold, or a
/// start that is not finite.
///
/// # Example
/// ```
/// use nalgebra::Vector3;
/// use touchfit::kinematics::{fk, WamIk};
/// use touchfit::math::Joints;
/// use touchfit::model::ArmModel;
/// use touchfit::path::{convert_path_forward, CartesianPath, ConvertOptions, StepLimits};
/// let wam = ArmModel::wam();
/// let ik = WamIk::new(&wam).unwrap();
/// let q = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]);
/// let path = CartesianPath::straight(&fk(&wam, &q), &Vector3::new(0.0, 0.02, 0.0),
///     &StepLimits::default()).unwrap();
/// let conv = convert_path_forward(&wam, &ik, &path, &q, &ConvertOptions::default()).unwrap();
/// assert!(conv.is_complete());
/// assert!((conv.joints[0] - q).abs().max() < 1e-9);
/// ```
pub fn convert_path_forward(
    model: &ArmModel,
    ik: &WamIk,
    path: &CartesianPath,
    start: &Joints,
    opts: &ConvertOptions,
) -> Result<Conversion, PathError> {
    check_walk_options(opts)?;
    if let Some(k) = (0..start.len()).find(|&k| !start[k].is_finite()) {
        return Err(PathError::NonFiniteStart { joint: k + 1 });
    }
    let knots = path.knots();
    let mut walk = Walk {
        model,
        ik,
        opts,
        knots,
        evaluations: 0,
        fallbacks: 0,
    };
    let mut joints: Vec<Joints> = Vec::with_capacity(knots.len());
    let mut singularity = None;
    match walk.closest(0, start) {
        Some(q) => joints.push(q),
        None => {
            singularity = Some(Singularity {
                between: (0, 0),
                reason: SingularityReason::Unreachable,
                fault: None,
            });
        }
    }
    for i in 1..knots.len() {
        if singularity.is_some() {
            break;
        }
        match walk.step((i - 1, i), true, &joints[i - 1]) {
            Ok(q) => joints.push(q),
            Err(s) => singularity = Some(s),
        }
    }
    if singularity.is_some() {
        joints.clear();
    }
    Ok(Conversion {
        valid_from: knots.len() - joints.len(),
        joints,
        singularity,
        ik_evaluations: walk.evaluations,
        fallbacks: walk.fallbacks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{fk, WRIST_JOINT};
    use crate::path::{convert_path, Goal, StepLimits};
    use nalgebra::Vector3;

    /// A slide that crosses the wrist singularity: the arm holds A low in the groove with
    /// theta6 = +0.65 and slides it 18 cm along the groove, 2 mm a knot (the cradle's slide-in
    /// of seed 7's sweep trial 75, start and travel taken from its run).
    fn crossing_slide() -> (ArmModel, WamIk, CartesianPath, Joints) {
        let wam = ArmModel::wam();
        let ik = WamIk::new(&wam).unwrap();
        let q = Joints::from([
            1.634566, 1.641930, -1.631910, 2.263900, 0.121928, 0.648067, -0.144254,
        ]);
        let d = Vector3::new(0.052863, -0.170973, 0.0);
        let limits = StepLimits {
            linear: 0.002,
            angular: 0.02,
        };
        let path = CartesianPath::straight(&fk(&wam, &q), &d, &limits).unwrap();
        (wam, ik, path, q)
    }

    #[test]
    fn it_keeps_the_arms_branch_where_the_backwards_conversion_starts_on_another() {
        let (wam, ik, path, q) = crossing_slide();
        let opts = ConvertOptions::default();
        // Backwards from the closest goal: complete, but it starts on another split of joints
        // 5 and 7 than the arm's.
        let back = convert_path(&wam, &ik, &path, &Goal::Closest(q), &opts).unwrap();
        assert!(back.is_complete());
        let back_span = (back.joints[0] - q).abs().max();
        assert!(
            back_span > 0.5,
            "backwards start {back_span} rad from the arm"
        );
        // Forwards: complete, from the arm's joints, across the singularity.
        let fwd = convert_path_forward(&wam, &ik, &path, &q, &opts).unwrap();
        assert!(fwd.is_complete(), "{:?}", fwd.singularity);
        assert_eq!(fwd.valid_from, 0);
        assert_eq!(fwd.joints.len(), path.len());
        assert!((fwd.joints[0] - q).abs().max() < 1e-6);
        let w = |k: usize| fwd.joints[k][WRIST_JOINT];
        assert!(
            w(0) > 0.5 && w(path.len() - 1) < 0.0,
            "theta6 must cross zero"
        );
        for (x, qk) in path.knots().iter().zip(&fwd.joints) {
            let f = fk(&wam, qk);
            assert!((f.translation.vector - x.translation.vector).norm() < 1e-6);
            assert!(f.rotation.angle_to(&x.rotation) < 1e-6);
        }
        // Neighbouring knots stay close: no swing of joints 5 and 7 (2 mm of travel a knot).
        for pair in fwd.joints.windows(2) {
            let step = (pair[1] - pair[0]).abs().max();
            assert!(step < 0.05, "a knot step of {step} rad");
        }
    }

    #[test]
    fn away_from_singularities_it_finds_what_the_backwards_conversion_finds() {
        let wam = ArmModel::wam();
        let ik = WamIk::new(&wam).unwrap();
        let q = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]);
        let path = CartesianPath::straight(
            &fk(&wam, &q),
            &Vector3::new(0.0, 0.08, 0.0),
            &StepLimits::default(),
        )
        .unwrap();
        let opts = ConvertOptions::default();
        let fwd = convert_path_forward(&wam, &ik, &path, &q, &opts).unwrap();
        assert!(fwd.is_complete());
        let goal = *fwd.joints.last().unwrap();
        let back = convert_path(&wam, &ik, &path, &Goal::Joints(goal), &opts).unwrap();
        assert!(back.is_complete());
        for (a, b) in fwd.joints.iter().zip(&back.joints) {
            assert!((a - b).abs().max() < 2e-3, "{a:?} against {b:?}");
        }
    }

    #[test]
    fn an_unreachable_knot_leaves_nothing() {
        let (wam, ik, _, q) = crossing_slide();
        // 2 m along x: out of the arm's reach.
        let path = CartesianPath::straight(
            &fk(&wam, &q),
            &Vector3::new(2.0, 0.0, 0.0),
            &StepLimits::default(),
        )
        .unwrap();
        let c = convert_path_forward(&wam, &ik, &path, &q, &ConvertOptions::default()).unwrap();
        let s = c.singularity.expect("out of reach");
        assert_eq!(s.reason, SingularityReason::Unreachable);
        assert!(c.joints.is_empty() && !c.is_complete());
        assert_eq!(c.valid_from, path.len());
        assert!(c.knot_joints(0).is_none());
    }

    #[test]
    fn a_start_that_is_not_finite_is_named() {
        let (wam, ik, path, mut q) = crossing_slide();
        q[3] = f64::NAN;
        let e = convert_path_forward(&wam, &ik, &path, &q, &ConvertOptions::default());
        let e = e.unwrap_err();
        assert_eq!(e, PathError::NonFiniteStart { joint: 4 });
        assert_eq!(e.to_string(), "start joints: joint 4 is not finite");
    }
}
