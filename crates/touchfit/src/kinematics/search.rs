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
