//! Closest IK knot by knot backwards from the goal, without the singularity check (3.2.1):
//! the walk of [`convert_path`](super::convert_path) carried on to the first knot, for
//! comparing the closest-IK searches over a whole path. `convert_path` stops at the first
//! singular segment, where the searches start to differ; this goes on, so that each search's
//! answers, their cost and the smoothness of the joint path can be compared everywhere.

use super::CartesianPath;
use crate::kinematics::{closest_ik, ClosestIk, SearchMethod, SearchOptions, WamIk};
use crate::math::{Joints, Pose};

/// The closest-IK chain of a path: each knot's closest solution to the next knot's.
#[derive(Debug, Clone, PartialEq)]
pub struct IkChain {
    /// Joint configuration per knot, in path order; the last is the given goal configuration.
    pub joints: Vec<Joints>,
    /// Analytic IK evaluations (one theta3 each) over all knots but the goal.
    pub ik_evaluations: usize,
    /// Knots for which the search found nothing and the exhaustive search was run.
    pub fallbacks: usize,
}

/// Converts `path` backwards from `q_goal` (taken as the last knot's configuration as given):
/// each earlier knot's closest-IK solution to the later knot's configuration by `method`,
/// the exhaustive search when that finds nothing, as [`convert_path`](super::convert_path)
/// does, but with no singularity check, so the chain always reaches the first knot.
///
/// `None` when a knot has no solution on the exhaustive grid either (out of reach), or the
/// search options are unusable (a step that is not positive and finite).
///
/// # Example
/// ```
/// use touchfit::kinematics::{fk, grasp_posture, SearchMethod, SearchOptions, WamIk};
/// use touchfit::model::ArmModel;
/// use touchfit::path::{closest_ik_chain, sample_slide_turn};
/// let wam = ArmModel::wam();
/// let ik = WamIk::new(&wam).unwrap();
/// let path = sample_slide_turn(&wam).unwrap();
/// let goal = grasp_posture(&wam, &ik, path.goal(), &wam.home, 0.01).unwrap().joints;
/// let opts = SearchOptions::default();
/// let local = closest_ik_chain(&ik, &path, &goal, SearchMethod::Local, &opts).unwrap();
/// assert_eq!(local.joints.len(), path.len());
/// // A few IK evaluations per knot, against the exhaustive search's 561.
/// assert!(local.ik_evaluations < 10 * (path.len() - 1));
/// ```
#[must_use]
pub fn closest_ik_chain(
    ik: &WamIk,
    path: &CartesianPath,
    q_goal: &Joints,
    method: SearchMethod,
    search: &SearchOptions,
) -> Option<IkChain> {
    let knots = path.knots();
    let mut joints = vec![*q_goal; knots.len()];
    let mut ik_evaluations = 0;
    let mut fallbacks = 0;
    for k in (0..knots.len() - 1).rev() {
        let sol = closest_with_fallback(
            ik,
            &knots[k],
            &joints[k + 1],
            method,
            search,
            &mut ik_evaluations,
            &mut fallbacks,
        )?;
        joints[k] = sol.joints;
    }
    Some(IkChain {
        joints,
        ik_evaluations,
        fallbacks,
    })
}

/// One knot of the backwards walk (3.2.1): the closest-IK solution of `x_we` to `reference`
/// by `method`, and when that finds nothing (a local search finding no theta3 near the
/// reference's) the exhaustive search, counted in `fallbacks`. The evaluations of the
/// searches that returned a solution are added to `evaluations`.
pub(crate) fn closest_with_fallback(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    method: SearchMethod,
    search: &SearchOptions,
    evaluations: &mut usize,
    fallbacks: &mut usize,
) -> Option<ClosestIk> {
    let mut found = closest_ik(ik, x_we, reference, method, search);
    if let Some(r) = &found {
        *evaluations += r.evaluations;
    }
    if found.is_none() && method != SearchMethod::Exhaustive {
        *fallbacks += 1;
        found = closest_ik(ik, x_we, reference, SearchMethod::Exhaustive, search);
        *evaluations += found.map_or(0, |r| r.evaluations);
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::fk;
    use crate::math::manhattan;
    use crate::model::ArmModel;
    use crate::path::{convert_path, sample_slide_turn, ConvertOptions, Goal};

    /// A known joint path: theta3 held on the search grid, three other joints moving 0.4 mrad
    /// per knot (1.2 mrad of Manhattan distance, far below the 0.01 rad grid step, so no other
    /// theta3 on the grid and no other branch can be as close to the next knot's joints).
    fn known_joint_path(ik: &WamIk, n: usize) -> Vec<Joints> {
        let (lo, _) = ik.theta3_range();
        let mut q0 = Joints::from([0.2, 0.7, 0.0, 1.5, 0.3, 0.6, -0.2]);
        q0[2] = lo + 0.01 * 150.0; // grid point 150, computed as the grid is (lo + step * i)
        let mut dq = Joints::zeros();
        dq[0] = 4e-4;
        dq[3] = -4e-4;
        dq[5] = 4e-4;
        (0..n).map(|k| q0 + dq * k as f64).collect()
    }

    #[test]
    fn recovers_a_known_joint_path_from_its_fk() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let truth = known_joint_path(&ik, 40);
        let path = CartesianPath::from_knots(truth.iter().map(|q| fk(&m, q)).collect()).unwrap();
        let goal = *truth.last().unwrap();
        let opts = SearchOptions::default();
        for method in SearchMethod::ALL {
            let chain = closest_ik_chain(&ik, &path, &goal, method, &opts).unwrap();
            assert_eq!(chain.joints.len(), truth.len());
            assert_eq!(chain.joints[truth.len() - 1], goal);
            assert_eq!(chain.fallbacks, 0, "{}", method.name());
            for (k, q) in chain.joints.iter().enumerate() {
                // FK, not IK, is the judge: every answer reaches its knot, inside the limits.
                let x = fk(&m, q);
                let x_k = &path.knots()[k];
                assert!((x.translation.vector - x_k.translation.vector).norm() < 1e-9);
                assert!(x.rotation.angle_to(&x_k.rotation) < 1e-9);
                assert!(m.within_limits(q));
            }
            // The grid searches land on the known path itself (theta3 is on their grid); the
            // off-grid ones are at least as close to each reference as the known solution.
            for k in 0..truth.len() - 1 {
                let reference = &chain.joints[k + 1];
                let d = manhattan(&chain.joints[k], reference);
                assert!(
                    d <= manhattan(&truth[k], reference) + 1e-9,
                    "{} knot {k}",
                    method.name()
                );
                if matches!(method, SearchMethod::Exhaustive | SearchMethod::Local) {
                    assert!(
                        manhattan(&chain.joints[k], &truth[k]) < 1e-9,
                        "{} knot {k}",
                        method.name()
                    );
                }
            }
        }
        // The exhaustive search evaluates every grid point of theta3's range at every knot.
        let (lo, hi) = ik.theta3_range();
        let grid = ((hi - lo) / 0.01).floor() as usize + 1;
        let ex = closest_ik_chain(&ik, &path, &goal, SearchMethod::Exhaustive, &opts).unwrap();
        assert_eq!(ex.ik_evaluations, grid * (truth.len() - 1));
    }

    #[test]
    fn agrees_with_convert_path_where_that_converts() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let opts = ConvertOptions::default();
        // A smooth path, and the sample path through the wrist singularity (which every
        // search converts without a singular segment): the two walks are the same, joint for
        // joint and evaluation for evaluation (a goal given as joints costs no evaluations).
        let truth = known_joint_path(&ik, 20);
        let smooth = CartesianPath::from_knots(truth.iter().map(|q| fk(&m, q)).collect()).unwrap();
        let sample = sample_slide_turn(&m).unwrap();
        let sample_goal = crate::kinematics::grasp_posture(&m, &ik, sample.goal(), &m.home, 0.01)
            .unwrap()
            .joints;
        for (path, goal) in [(&smooth, *truth.last().unwrap()), (&sample, sample_goal)] {
            for method in SearchMethod::ALL {
                let o = ConvertOptions { method, ..opts };
                let conv = convert_path(&m, &ik, path, &Goal::Joints(goal), &o).unwrap();
                let chain = closest_ik_chain(&ik, path, &goal, method, &o.search).unwrap();
                assert!(conv.is_complete(), "{}", method.name());
                assert_eq!(conv.joints, chain.joints, "{}", method.name());
                assert_eq!(conv.ik_evaluations, chain.ik_evaluations);
                assert_eq!(conv.fallbacks, chain.fallbacks);
            }
        }
    }
}
