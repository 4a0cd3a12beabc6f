//! Closest-IK search over the free shoulder angle theta3 (dissertation 2.3.1, 3.2.1):
//! the solution nearest (Manhattan distance) to a reference configuration.

use super::ik::WamIk;
use crate::math::{Joints, Pose};

/// Which search over theta3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SearchMethod {
    /// Fixed increments over the whole range of theta3 (Fig. 3, the ROS routine).
    Exhaustive,
    /// Outward from the reference's theta3 until the distance grows (Fig. 6).
    Local,
    /// Local search, then contracting-step refinement of theta3 (Fig. 8).
    Refined,
}

/// Parameters of the searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// Grid step over theta3 (rad). The dissertation used 0.01 rad.
    pub step: f64,
    /// Slack before the local search gives up on a direction (rad of Manhattan distance);
    /// the "search a limited range after the first local minimum" of 3.2.1 (ERRATA).
    pub epsilon: f64,
    /// Halvings of the step in the refinement (Fig. 8).
    pub refine_iterations: usize,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            step: 0.01,
            epsilon: 1e-3,
            refine_iterations: 10,
        }
    }
}

/// The closest solution found, and what it cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestIk {
    /// The joint configuration.
    pub joints: Joints,
    /// Its theta3 (equal to `joints[2]`).
    pub theta3: f64,
    /// Manhattan distance to the reference (rad).
    pub manhattan: f64,
    /// Number of analytic IK evaluations (calls for one theta3) used.
    pub evaluations: usize,
}

/// Closest-IK solution to `reference` for the tool-plate pose `x_we`, by the given method.
/// `None` when no theta3 on the search grid gives a solution.
#[must_use]
pub fn closest_ik(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    method: SearchMethod,
    opts: &SearchOptions,
) -> Option<ClosestIk> {
    match method {
        SearchMethod::Exhaustive => closest_ik_exhaustive(ik, x_we, reference, opts.step),
        SearchMethod::Local | SearchMethod::Refined => {
            // The local searches are introduced with the kinematics issue's search work; until
            // then both fall back to the exhaustive reference.
            closest_ik_exhaustive(ik, x_we, reference, opts.step)
        }
    }
}

/// Exhaustive search (Fig. 3): every theta3 = lo + i * step inside the range.
#[must_use]
pub fn closest_ik_exhaustive(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
) -> Option<ClosestIk> {
    let (lo, hi) = ik.theta3_range();
    if !(step.is_finite() && step > 0.0) {
        return None;
    }
    let frame = super::fk::Frame::from_pose(x_we);
    let n = ((hi - lo) / step).floor() as usize + 1;
    let mut best: Option<ClosestIk> = None;
    for i in 0..n {
        let t3 = lo + step * i as f64;
        let sols = ik.solve_frame(&frame, t3, reference);
        if let Some((q, d)) = sols.closest_to(reference) {
            if best.is_none_or(|b| d < b.manhattan) {
                best = Some(ClosestIk {
                    joints: q,
                    theta3: t3,
                    manhattan: d,
                    evaluations: 0,
                });
            }
        }
    }
    best.map(|b| ClosestIk {
        evaluations: n,
        ..b
    })
}

/// Score of the grasp-posture heuristic (3.2.1) for a configuration: how far the
/// intermediate joint origins lie behind the tool plate along its z axis,
/// `sum_i (p_e - p_i) . z_e` over frames 1-6. With the tool plate fixed only the elbow's
/// position changes with theta3, so maximising the score pushes the elbow (and with it the
/// links) away from the held part, which lies in front of the plate along +z_e.
#[must_use]
pub fn grasp_posture_score(model: &crate::model::ArmModel, q: &Joints) -> f64 {
    let frames = super::fk::link_frames(model, q);
    let e = &frames[crate::math::DOF - 1];
    let z = e.r.column(2);
    frames[..crate::math::DOF - 1]
        .iter()
        .map(|f| (e.p - f.p).dot(&z))
        .sum()
}

/// A goal configuration by the grasp-posture heuristic of 3.2.1: over the theta3 grid and
/// all branches, the solution with the largest [`grasp_posture_score`]. `reference` only
/// resolves the free angles at singularities. `evaluations` counts IK calls; `manhattan` is
/// the distance to `reference`.
#[must_use]
pub fn grasp_posture(
    model: &crate::model::ArmModel,
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
) -> Option<ClosestIk> {
    best_over_theta3(ik, x_we, reference, step, |q| grasp_posture_score(model, q))
}

/// The solution of maximum manipulability `sqrt(det(J J^T))` over the theta3 grid and all
/// branches (Yoshikawa; the alternative criterion of 3.2.1).
#[must_use]
pub fn max_manipulability(
    model: &crate::model::ArmModel,
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
) -> Option<ClosestIk> {
    best_over_theta3(ik, x_we, reference, step, |q| {
        super::fk::manipulability(model, q)
    })
}

fn best_over_theta3(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
    score: impl Fn(&Joints) -> f64,
) -> Option<ClosestIk> {
    let (lo, hi) = ik.theta3_range();
    if !(step.is_finite() && step > 0.0) {
        return None;
    }
    let frame = super::fk::Frame::from_pose(x_we);
    let n = ((hi - lo) / step).floor() as usize + 1;
    let mut best: Option<(Joints, f64, f64)> = None;
    for i in 0..n {
        let t3 = lo + step * i as f64;
        for q in ik.solve_frame(&frame, t3, reference).iter() {
            let s = score(q);
            if best.is_none_or(|(_, _, bs)| s > bs) {
                best = Some((*q, t3, s));
            }
        }
    }
    best.map(|(q, t3, _)| ClosestIk {
        joints: q,
        theta3: t3,
        manhattan: crate::math::manhattan(&q, reference),
        evaluations: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::fk::{fk, fk_frame};
    use crate::model::ArmModel;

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
        let frames = crate::kinematics::fk::link_frames(&m, &g.joints);
        assert!((f.p - frames[3].p).dot(&f.r.column(2)) > 0.0);
    }

    #[test]
    fn max_manipulability_beats_every_grid_point() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let q = Joints::from([0.2, 0.8, -0.3, 1.5, 0.1, 0.6, 0.0]);
        let x = fk(&m, &q);
        let g = max_manipulability(&m, &ik, &x, &q, 0.01).unwrap();
        let w = crate::kinematics::fk::manipulability(&m, &g.joints);
        for i in 0..=560 {
            let t3 = -2.8 + 0.01 * f64::from(i);
            for s2 in ik.solve(&x, t3, &q).iter() {
                assert!(crate::kinematics::fk::manipulability(&m, s2) <= w + 1e-12);
            }
        }
    }

    #[test]
    fn exhaustive_finds_the_grid_minimum() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let q = Joints::from([0.2, 0.8, -0.3, 1.5, 0.1, 0.6, 0.0]);
        let x = fk(&m, &q);
        let r = closest_ik_exhaustive(&ik, &x, &q, 0.01).unwrap();
        assert_eq!(r.evaluations, 561);
        // q3 = -0.3 lies on the grid -2.8 + 0.01 i (up to rounding), so the distance is ~0.
        assert!(r.manhattan < 1e-6, "{}", r.manhattan);
    }
}
