//! The goal-posture heuristics of 3.2.1: over the theta3 grid and every IK branch, the
//! solution that keeps the elbow farthest behind the tool plate ([`grasp_posture`]) or the
//! one of largest manipulability ([`max_manipulability`]).

use super::ClosestIk;
use crate::kinematics::dh::Frame;
use crate::kinematics::fk::{link_frames, manipulability};
use crate::kinematics::ik::WamIk;
use crate::math::{manhattan, Joints, Pose, DOF};
use crate::model::ArmModel;

/// Score of the grasp-posture heuristic (3.2.1) for a configuration: how far the
/// intermediate joint origins lie behind the tool plate along its z axis,
/// `sum_i (p_e - p_i) . z_e` over frames 1-6. With the tool plate fixed only the elbow's
/// position changes with theta3, so maximising the score pushes the elbow (and with it the
/// links) away from the held part, which lies in front of the plate along +z_e.
#[must_use]
pub fn grasp_posture_score(model: &ArmModel, q: &Joints) -> f64 {
    let frames = link_frames(model, q);
    let e = &frames[DOF - 1];
    let z = e.r.column(2);
    frames[..DOF - 1].iter().map(|f| (e.p - f.p).dot(&z)).sum()
}

/// A goal configuration by the grasp-posture heuristic of 3.2.1: over the theta3 grid and
/// all branches, the solution with the largest [`grasp_posture_score`]. `reference` only
/// resolves the free angles at singularities. `evaluations` counts IK calls; `manhattan` is
/// the distance to `reference`.
#[must_use]
pub fn grasp_posture(
    model: &ArmModel,
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
) -> Option<ClosestIk> {
    best_over_theta3(ik, x_we, reference, step, |q| {
        Some(grasp_posture_score(model, q))
    })
}

/// The solution of maximum manipulability `sqrt(det(J J^T))` over the theta3 grid and all
/// branches (Yoshikawa; the alternative criterion of 3.2.1).
#[must_use]
pub fn max_manipulability(
    model: &ArmModel,
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
) -> Option<ClosestIk> {
    best_over_theta3(ik, x_we, reference, step, |q| {
        Some(manipulability(model, q))
    })
}

/// Over the theta3 grid of spacing `step` and every IK branch, the solution of the largest
/// `score`; solutions scored `None` are not candidates.
pub(crate) fn best_over_theta3(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
    score: impl Fn(&Joints) -> Option<f64>,
) -> Option<ClosestIk> {
    let (lo, hi) = ik.theta3_range();
    if !(step.is_finite() && step > 0.0) {
        return None;
    }
    let frame = Frame::from_pose(x_we);
    let n = ((hi - lo) / step).floor() as usize + 1;
    let mut best: Option<(Joints, f64, f64)> = None;
    for i in 0..n {
        let t3 = lo + step * i as f64;
        for q in ik.solve_frame(&frame, t3, reference).iter() {
            let Some(s) = score(q) else { continue };
            if best.is_none_or(|(_, _, bs)| s > bs) {
                best = Some((*q, t3, s));
            }
        }
    }
    best.map(|(q, t3, _)| ClosestIk {
        joints: q,
        theta3: t3,
        manhattan: manhattan(&q, reference),
        evaluations: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::fk::{fk, fk_frame};

    #[test]
    fn grasp_posture_puts_the_elbow_behind_the_plate() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        // Tool plate pointing down (z_e = -z) in front of the robot, as for a part on a table.
        let q = Joints::from([0.0, 1.0, 0.0, 1.8, 0.0, 0.35, 0.0]);
        let x = fk(&m, &q);
        let g = grasp_posture(&m, &ik, &x, &q, 0.01).unwrap();
        let f = fk_frame(&m, &g.joints);
        assert!((f.p - x.translation.vector).norm() < 1e-9);
        // Brute force over a finer grid never beats it by more than the grid effect.
        let s = grasp_posture_score(&m, &g.joints);
        let mut best = f64::NEG_INFINITY;
        for i in 0..=5600 {
            let t3 = -2.8 + 0.001 * f64::from(i);
            for s2 in ik.solve(&x, t3, &q).iter() {
                best = best.max(grasp_posture_score(&m, s2));
            }
        }
        assert!(s >= best - 1e-3, "{s} vs {best}");
        // The elbow (frame 4 origin) lies behind the plate along z_e.
        let frames = link_frames(&m, &g.joints);
        assert!((f.p - frames[3].p).dot(&f.r.column(2)) > 0.0);
    }

    #[test]
    fn max_manipulability_beats_every_grid_point() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let q = Joints::from([0.2, 0.8, -0.3, 1.5, 0.1, 0.6, 0.0]);
        let x = fk(&m, &q);
        let g = max_manipulability(&m, &ik, &x, &q, 0.01).unwrap();
        let w = manipulability(&m, &g.joints);
        for i in 0..=560 {
            let t3 = -2.8 + 0.01 * f64::from(i);
            for s2 in ik.solve(&x, t3, &q).iter() {
                assert!(manipulability(&m, s2) <= w + 1e-12);
            }
        }
    }
}
