//! The theta3 grid `lo + i * step` that the exhaustive and the fast searches share, and the
//! evaluator that runs the analytic IK for one theta3, counts the calls and keeps the best.

use super::ClosestIk;
use crate::kinematics::dh::Frame;
use crate::kinematics::ik::WamIk;
use crate::math::{Joints, Pose};

/// The theta3 grid shared by the exhaustive and the fast local searches.
pub(super) struct Grid {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) step: f64,
    pub(super) n: usize,
}

impl Grid {
    pub(super) fn new(lo: f64, hi: f64, step: f64) -> Grid {
        Grid {
            lo,
            hi,
            step,
            n: ((hi - lo) / step).floor() as usize + 1,
        }
    }
    /// Grid point `i`, computed exactly as the exhaustive loop does (bitwise the same).
    #[inline]
    pub(super) fn at(&self, i: usize) -> f64 {
        self.lo + self.step * i as f64
    }
    /// Index of the grid point nearest `t`, clamped into the grid.
    pub(super) fn nearest(&self, t: f64) -> usize {
        let x = ((t - self.lo) / self.step).round();
        if x <= 0.0 {
            0
        } else {
            (x as usize).min(self.n - 1)
        }
    }
    pub(super) fn contains(&self, t: f64) -> bool {
        t >= self.lo && t <= self.hi
    }
}

/// One evaluated theta3: the closest branch to the reference and its distance.
#[derive(Clone, Copy)]
pub(super) struct Sample {
    pub(super) t3: f64,
    pub(super) q: Joints,
    pub(super) d: f64,
}

/// Counts IK evaluations and keeps every feasible sample (the best is the answer).
pub(super) struct Evaluator<'a> {
    ik: &'a WamIk,
    frame: Frame,
    pub(super) reference: &'a Joints,
    evaluations: usize,
    pub(super) best: Option<Sample>,
    /// Feasible samples of the local searches (not filled by the exhaustive loop).
    pub(super) samples: Vec<Sample>,
    keep: bool,
}

impl<'a> Evaluator<'a> {
    pub(super) fn new(ik: &'a WamIk, x_we: &Pose, reference: &'a Joints, keep: bool) -> Self {
        Evaluator {
            ik,
            frame: Frame::from_pose(x_we),
            reference,
            evaluations: 0,
            best: None,
            samples: Vec::new(),
            keep,
        }
    }

    /// One analytic IK call; the Manhattan distance of the closest branch, or infinity.
    pub(super) fn eval(&mut self, t3: f64) -> f64 {
        self.evaluations += 1;
        let sols = self.ik.solve_frame(&self.frame, t3, self.reference);
        let Some((q, d)) = sols.closest_to(self.reference) else {
            return f64::INFINITY;
        };
        let s = Sample { t3, q, d };
        if self.best.is_none_or(|b| d < b.d) {
            self.best = Some(s);
        }
        if self.keep {
            self.samples.push(s);
        }
        d
    }

    pub(super) fn finish(self) -> Option<ClosestIk> {
        let n = self.evaluations;
        self.best.map(|b| ClosestIk {
            joints: b.q,
            theta3: b.t3,
            manhattan: b.d,
            evaluations: n,
        })
    }
}
