//! Closest-IK search over the free shoulder angle theta3 (dissertation 2.3.1, 3.2.1):
//! the solution nearest (Manhattan distance) to a reference configuration.
//!
//! One file per family: this one holds the common API ([`SearchMethod`], [`SearchOptions`],
//! [`ClosestIk`], [`closest_ik`]); `grid` the theta3 grid and the evaluator every search
//! counts its IK calls with; `fast` this crate's searches ([`SearchMethod::Local`],
//! [`SearchMethod::Refined`]); `baselines` the dissertation's algorithms as printed (Fig. 3,
//! Fig. 6, Fig. 8); `posture` the goal-posture heuristics of 3.2.1.

mod baselines;
mod fast;
mod grid;
mod posture;

use super::ik::WamIk;
use crate::math::{Joints, Pose};
use grid::{Evaluator, Grid};

pub use baselines::closest_ik_exhaustive;
pub(crate) use posture::best_over_theta3;
pub use posture::{grasp_posture, grasp_posture_score, max_manipulability};

/// Which search over theta3.
///
/// Two families: the dissertation's algorithms as printed ([`SearchMethod::Exhaustive`],
/// [`SearchMethod::LocalFig6`], [`SearchMethod::RefinedFig8`]), kept for comparison, and this
/// crate's fast searches ([`SearchMethod::Local`], [`SearchMethod::Refined`]), which are what
/// the path conversion uses. The fast searches work on the same theta3 grid as the
/// exhaustive search (`lo + i * step`), so "at the same step" compares like with like: when the
/// grid minimum lies in the basin around the reference's theta3 (as it does along a densely
/// sampled path), `Local` returns a solution at least as close as `Exhaustive`, and `Refined`
/// one at least as close as `Local`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SearchMethod {
    /// Fixed increments over the whole range of theta3 (Fig. 3, the ROS routine).
    Exhaustive,
    /// Fast local search on the exhaustive grid: start at the grid point nearest the
    /// reference's theta3 (the previous knot's, along a path), descend with doubling strides
    /// to bracket the minimum, golden-section steps inside the bracket, then the ERRATA's
    /// epsilon look past the minimum. Usually 3-4 IK evaluations along a dense path.
    Local,
    /// [`SearchMethod::Local`], then refinement of theta3 between the neighbouring grid points
    /// by minimising the piecewise-linear model of the Manhattan distance (the joint angles
    /// interpolated linearly between evaluated points; its minimum lies at a kink where some
    /// joint meets its reference value). The continuous counterpart of Fig. 8. Near the
    /// wrist singularity (|theta6| under 0.05 rad, of the reference or of the answer so far)
    /// also a dense scan of theta3 about the reference's and golden section: the distance's
    /// valley there is about |theta6| wide, far narrower than the grid step.
    Refined,
    /// The local search of Fig. 6 as printed: outward from the reference's theta3 in steps
    /// of `step` (an off-grid sequence), each side stopping once the distance exceeds the
    /// best so far by more than `epsilon` (ERRATA).
    LocalFig6,
    /// [`SearchMethod::LocalFig6`] followed by the contracting-step refinement of Fig. 8 as
    /// printed (`refine_iterations` halvings of `step`).
    RefinedFig8,
}

impl SearchMethod {
    /// Every method, the dissertation's first.
    pub const ALL: [SearchMethod; 5] = [
        SearchMethod::Exhaustive,
        SearchMethod::LocalFig6,
        SearchMethod::RefinedFig8,
        SearchMethod::Local,
        SearchMethod::Refined,
    ];

    /// Short name, as on the command line (`exhaustive`, `local`, `refined`, `local-fig6`,
    /// `refined-fig8`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            SearchMethod::Exhaustive => "exhaustive",
            SearchMethod::Local => "local",
            SearchMethod::Refined => "refined",
            SearchMethod::LocalFig6 => "local-fig6",
            SearchMethod::RefinedFig8 => "refined-fig8",
        }
    }
}

/// Parameters of the searches.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchOptions {
    /// Grid step over theta3 (rad). The dissertation used 0.01 rad.
    pub step: f64,
    /// Slack before the local search gives up on a direction (rad of Manhattan distance);
    /// the "search a limited range after the first local minimum" of 3.2.1 (ERRATA).
    pub epsilon: f64,
    /// Halvings of the step in the refinement of Fig. 8; also the cap on model steps of
    /// [`SearchMethod::Refined`] (which usually converges in 2-3).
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
///
/// `None` when the search found no theta3 with a solution: for the exhaustive search the
/// pose is then out of reach on the grid; for the local searches nothing was found near the
/// reference's theta3, and a caller may fall back to [`SearchMethod::Exhaustive`] (the path
/// conversion does). A local search can also return a local minimum when the reference is
/// far from every solution; it is meant for references near the answer.
#[must_use]
pub fn closest_ik(
    ik: &WamIk,
    x_we: &Pose,
    reference: &Joints,
    method: SearchMethod,
    opts: &SearchOptions,
) -> Option<ClosestIk> {
    if method == SearchMethod::Exhaustive {
        return closest_ik_exhaustive(ik, x_we, reference, opts.step);
    }
    let (lo, hi) = ik.theta3_range();
    if !(opts.step.is_finite() && opts.step > 0.0 && reference.iter().all(|v| v.is_finite())) {
        return None;
    }
    let keep = matches!(method, SearchMethod::Local | SearchMethod::Refined);
    let mut ev = Evaluator::new(ik, x_we, reference, keep);
    let grid = Grid::new(lo, hi, opts.step);
    match method {
        SearchMethod::Exhaustive => unreachable!("handled above"),
        SearchMethod::Local => {
            fast::local_on_grid(&mut ev, &grid, opts.epsilon);
        }
        SearchMethod::Refined => {
            fast::local_on_grid(&mut ev, &grid, opts.epsilon);
            fast::refine_model(&mut ev, &grid, opts.refine_iterations);
            fast::near_wrist(&mut ev, &grid);
        }
        SearchMethod::LocalFig6 => baselines::local_fig6(&mut ev, &grid, opts.epsilon),
        SearchMethod::RefinedFig8 => {
            baselines::local_fig6(&mut ev, &grid, opts.epsilon);
            baselines::refine_fig8(&mut ev, opts.step, opts.refine_iterations);
        }
    }
    ev.finish()
}

#[cfg(test)]
mod tests {
    //! Comparisons across the methods.
    use super::*;
    use crate::kinematics::fk::fk;
    use crate::model::ArmModel;

    /// (pose, reference) pairs near each other, as between neighbouring knots of a densely
    /// sampled path: a random in-limit reference and the pose of a configuration displaced
    /// from it by a random joint step of up to `scale` rad per joint (1.5e-3 moves the tool
    /// plate by about 1 mm).
    fn near_pairs(n: usize, seed: u64, scale: f64) -> Vec<(Pose, Joints)> {
        use rand::{Rng, SeedableRng};
        let m = ArmModel::wam();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            // Keep a margin to the limits so that the neighbouring knot is in limits too.
            let q = Joints::from_fn(|i, _| {
                let (lo, hi) = (m.joint_min[i] + 0.05, m.joint_max[i] - 0.05);
                rng.random_range(lo..hi)
            });
            let dq = Joints::from_fn(|_, _| rng.random_range(-scale..scale));
            let x = fk(&m, &(q + dq));
            out.push((x, q));
        }
        out
    }

    #[test]
    fn local_searches_never_farther_than_exhaustive_on_near_pairs() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let opts = SearchOptions::default();
        // Knots about 1 mm apart, and a coarser set about 4 mm apart.
        let mut pairs = near_pairs(800, 77, 1.5e-3);
        pairs.extend(near_pairs(400, 71, 6e-3));
        let mut evals = [0usize; 5];
        let mut fig_farther = [0usize; 2];
        for (x, r) in &pairs {
            let ex = closest_ik(&ik, x, r, SearchMethod::Exhaustive, &opts).unwrap();
            evals[0] += ex.evaluations;
            let lo = closest_ik(&ik, x, r, SearchMethod::Local, &opts).unwrap();
            let re = closest_ik(&ik, x, r, SearchMethod::Refined, &opts).unwrap();
            assert!(
                lo.manhattan <= ex.manhattan + 1e-12,
                "local {} > exhaustive {} for reference {r:?}",
                lo.manhattan,
                ex.manhattan
            );
            assert!(re.manhattan <= lo.manhattan + 1e-12);
            evals[1] += lo.evaluations;
            evals[2] += re.evaluations;
            // Every answer is a solution of the pose.
            for s in [&ex, &lo, &re] {
                let f = fk(&m, &s.joints);
                assert!((f.translation.vector - x.translation.vector).norm() < 1e-9);
                assert!(m.within_limits(&s.joints));
                assert!((s.joints[2] - s.theta3).abs() < 1e-15);
            }
            let f6 = closest_ik(&ik, x, r, SearchMethod::LocalFig6, &opts).unwrap();
            let f8 = closest_ik(&ik, x, r, SearchMethod::RefinedFig8, &opts).unwrap();
            assert!(f8.manhattan <= f6.manhattan + 1e-12);
            evals[3] += f6.evaluations;
            evals[4] += f8.evaluations;
            fig_farther[0] += usize::from(f6.manhattan > ex.manhattan + 1e-12);
            fig_farther[1] += usize::from(f8.manhattan > ex.manhattan + 1e-12);
        }
        let n = pairs.len() as f64;
        eprintln!(
            "mean evaluations over {} pairs: exhaustive {:.1}, local {:.2}, refined {:.2}, \
             fig6 {:.2}, fig8 {:.2}; fig6/fig8 farther than exhaustive in {}/{} pairs",
            pairs.len(),
            evals[0] as f64 / n,
            evals[1] as f64 / n,
            evals[2] as f64 / n,
            evals[3] as f64 / n,
            evals[4] as f64 / n,
            fig_farther[0],
            fig_farther[1]
        );
        // The point of the fast search: at least 20x fewer evaluations than exhaustive.
        assert!(evals[0] >= 20 * evals[1] && evals[0] >= 20 * evals[2]);
    }

    #[test]
    fn refined_reaches_the_continuous_minimum_of_its_basin() {
        // Independent truth: a 1e-5 rad brute-force grid around the answer.
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let opts = SearchOptions::default();
        for (x, r) in near_pairs(300, 79, 3e-3) {
            let re = closest_ik(&ik, &x, &r, SearchMethod::Refined, &opts).unwrap();
            let mut fine = f64::INFINITY;
            for i in 0..=2000 {
                let t3 = re.theta3 - 0.01 + 1e-5 * f64::from(i);
                if let Some((_, d)) = ik.solve(&x, t3, &r).closest_to(&r) {
                    fine = fine.min(d);
                }
            }
            // Within 1e-6 rad: where the slopes of the joint terms cancel smoothly the minimum is
            // not at a kink, and the piecewise-linear model approaches it more slowly.
            assert!(re.manhattan <= fine + 1e-6, "{} vs {fine}", re.manhattan);
        }
    }

    #[test]
    fn local_searches_find_nothing_for_an_unreachable_pose() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let far = Pose::translation(1.5, 0.0, 0.2);
        for method in SearchMethod::ALL {
            let r = closest_ik(&ik, &far, &m.home, method, &SearchOptions::default());
            assert!(r.is_none(), "{method:?}");
        }
        // Bad options or reference: no answer, no panic.
        let x = fk(&m, &Joints::from([0.2, 0.8, -0.3, 1.5, 0.1, 0.6, 0.0]));
        let bad = SearchOptions {
            step: 0.0,
            ..SearchOptions::default()
        };
        let mut nan_ref = m.home;
        nan_ref[2] = f64::NAN;
        for method in SearchMethod::ALL {
            assert!(closest_ik(&ik, &x, &m.home, method, &bad).is_none());
            assert!(closest_ik(&ik, &x, &nan_ref, method, &SearchOptions::default()).is_none());
        }
    }

    #[test]
    fn local_descends_from_a_far_reference_theta3() {
        // The reference's theta3 is 1 rad off: the doubling strides bracket the minimum and
        // the grid answer equals the exhaustive one (same basin), at a fraction of the cost.
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let q = Joints::from([0.2, 0.8, -0.3, 1.5, 0.1, 0.6, 0.0]);
        let x = fk(&m, &q);
        let mut r = q;
        r[2] += 1.0;
        let opts = SearchOptions::default();
        let ex = closest_ik(&ik, &x, &r, SearchMethod::Exhaustive, &opts).unwrap();
        let lo = closest_ik(&ik, &x, &r, SearchMethod::Local, &opts).unwrap();
        assert!(lo.manhattan <= ex.manhattan + 1e-12, "{lo:?} vs {ex:?}");
        assert!(lo.evaluations < 40, "{}", lo.evaluations);
    }

    #[test]
    fn local_probes_outward_when_the_reference_theta3_has_no_solution() {
        use rand::{Rng, SeedableRng};
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let opts = SearchOptions::default();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut cases = 0;
        while cases < 20 {
            let q = Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]));
            let x = fk(&m, &q);
            // A reference theta3 0.1-0.3 rad from q3 where this pose has no IK solution.
            let off = rng.random_range(0.1..0.3) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let t = q[2] + off;
            if !(-2.8..=2.8).contains(&t) || !ik.solve(&x, t, &q).is_empty() {
                continue;
            }
            cases += 1;
            let mut r = q;
            r[2] = t;
            let lo = closest_ik(&ik, &x, &r, SearchMethod::Local, &opts)
                .expect("the outward probe finds the reachable window");
            let f = fk(&m, &lo.joints);
            assert!((f.translation.vector - x.translation.vector).norm() < 1e-9);
            assert!(lo.evaluations < 60, "{}", lo.evaluations);
        }
    }

    #[test]
    fn never_farther_than_exhaustive_at_other_steps_and_fig6_sees_its_neighbours() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let pairs = near_pairs(150, 81, 1.5e-3);
        for step in [0.005, 0.02, 0.05] {
            let opts = SearchOptions {
                step,
                ..SearchOptions::default()
            };
            for (x, r) in &pairs {
                let ex = closest_ik(&ik, x, r, SearchMethod::Exhaustive, &opts).unwrap();
                for method in [SearchMethod::Local, SearchMethod::Refined] {
                    let s = closest_ik(&ik, x, r, method, &opts).unwrap();
                    assert!(
                        s.manhattan <= ex.manhattan + 1e-12,
                        "{method:?} step {step}"
                    );
                }
                // Fig. 6 always evaluates theta3_ref and theta3_ref +- step (in range): its
                // answer is at least as close as the best of those three.
                let f6 = closest_ik(&ik, x, r, SearchMethod::LocalFig6, &opts).unwrap();
                let near = [-step, 0.0, step]
                    .iter()
                    .filter_map(|o| ik.solve(x, r[2] + o, r).closest_to(r))
                    .map(|(_, d)| d)
                    .fold(f64::INFINITY, f64::min);
                assert!(f6.manhattan <= near + 1e-12);
            }
        }
    }

    /// Pairs across the wrist singularity: a random in-limit configuration with |theta6|
    /// under 0.02 rad, and the pose of it moved by a random step of up to 2 mrad per joint
    /// that takes theta6 to the other side of zero. That moved configuration is itself a
    /// solution 1-norm |dq| away, so the closest one is at most that far: an independent bound.
    fn crossing_pairs(n: usize, seed: u64) -> Vec<(Pose, Joints, f64)> {
        use rand::{Rng, SeedableRng};
        let m = ArmModel::wam();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::with_capacity(n);
        while out.len() < n {
            let mut q = Joints::from_fn(|i, _| {
                let (lo, hi) = (m.joint_min[i] + 0.05, m.joint_max[i] - 0.05);
                rng.random_range(lo..hi)
            });
            q[crate::kinematics::WRIST_JOINT] = rng.random_range(-0.02..0.02);
            let mut dq = Joints::from_fn(|_, _| rng.random_range(-2e-3..2e-3));
            let w = crate::kinematics::WRIST_JOINT;
            dq[w] = -q[w].signum() * (q[w].abs() + rng.random_range(1e-4..2e-3));
            out.push((fk(&m, &(q + dq)), q, dq.abs().sum()));
        }
        out
    }

    #[test]
    fn the_refined_search_finds_the_valley_across_the_wrist_singularity() {
        let m = ArmModel::wam();
        let ik = WamIk::new(&m).unwrap();
        let opts = SearchOptions::default();
        let mut local_jumps = 0;
        for (x, r, bound) in crossing_pairs(60, 2026) {
            let refined = closest_ik(&ik, &x, &r, SearchMethod::Refined, &opts).unwrap();
            assert!(
                refined.manhattan <= bound + 1e-6,
                "refined {} against a known solution {bound} away",
                refined.manhattan
            );
            let local = closest_ik(&ik, &x, &r, SearchMethod::Local, &opts).unwrap();
            if local.manhattan > bound + 0.1 {
                local_jumps += 1;
            }
        }
        // The grid search steps over the valley in most of them (joints 5 and 7 swing): the
        // case the dense scan is there for.
        assert!(
            local_jumps > 30,
            "the grid search jumped in {local_jumps} of 60"
        );
    }
}
