//! The dissertation's searches as printed, kept as baselines for the fast ones: the
//! exhaustive grid of Fig. 3 (the ROS routine), the local search of Fig. 6 and the
//! contracting-step refinement of Fig. 8 (with the ERRATA's epsilon).

use super::grid::{Evaluator, Grid};
use super::ClosestIk;
use crate::kinematics::ik::WamIk;
use crate::math::{Joints, Pose};

/// Exhaustive search (Fig. 3): every theta3 = lo + i * step inside the range.
#[must_use]
pub fn closest_ik_exhaustive(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    step: f64,
) -> Option<ClosestIk> {
    let (lo, hi) = ik.theta3_range();
    if !(step.is_finite() && step > 0.0 && reference.iter().all(|v| v.is_finite())) {
        return None;
    }
    let grid = Grid::new(lo, hi, step);
    let mut ev = Evaluator::new(ik, x_we, reference, false);
    for i in 0..grid.n {
        ev.eval(grid.at(i));
    }
    ev.finish()
}

/// Fig. 6 as printed (with the ERRATA's epsilon): outward from theta3_ref in steps of
/// `step`, both sides at once, each side stopping when its distance exceeds the best so far
/// by more than `epsilon`; points without a solution do not stop a side.
pub(super) fn local_fig6(ev: &mut Evaluator<'_>, grid: &Grid, epsilon: f64) {
    let t_ref = ev.reference[2];
    let mut min_dist = f64::INFINITY;
    if grid.contains(t_ref) {
        min_dist = ev.eval(t_ref);
    }
    let (mut flag_l, mut flag_r) = (true, true);
    let mut k = 1usize;
    loop {
        let delta = grid.step * k as f64;
        let t_r = flag_r && t_ref + delta <= grid.hi;
        let t_l = flag_l && t_ref - delta >= grid.lo;
        if !(t_r || t_l) {
            break;
        }
        if t_r {
            let d = ev.eval(t_ref + delta);
            if d.is_finite() {
                if d < min_dist {
                    min_dist = d;
                } else if d > min_dist + epsilon {
                    flag_r = false;
                }
            }
        }
        if t_l {
            let d = ev.eval(t_ref - delta);
            if d.is_finite() {
                if d < min_dist {
                    min_dist = d;
                } else if d > min_dist + epsilon {
                    flag_l = false;
                }
            }
        }
        k += 1;
    }
}

/// Fig. 8 as printed: `iterations` halvings of the step from the best theta3, trying the
/// + side first and the - side only when + did not improve.
pub(super) fn refine_fig8(ev: &mut Evaluator<'_>, step: f64, iterations: usize) {
    let Some(best) = ev.best else { return };
    let mut t3 = best.t3;
    let mut min_dist = best.d;
    let mut s = step;
    for _ in 0..iterations {
        s /= 2.0;
        let d = ev.eval(t3 + s);
        if d < min_dist {
            t3 += s;
            min_dist = d;
        } else {
            let d = ev.eval(t3 - s);
            if d < min_dist {
                t3 -= s;
                min_dist = d;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::fk::fk;
    use crate::model::ArmModel;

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
