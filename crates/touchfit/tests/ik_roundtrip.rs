//! The property test of the analytic IK (Appendix A.2 with ERRATA.md):
//! FK(IK(FK(q), q3)) recovers q modulo 2*pi, for every branch, over 10,000 seeded random
//! in-limit configurations.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{PI, TAU};
use touchfit::{
    kinematics::{fk_frame, Frame, WamIk},
    math::{Joints, DOF},
    model::ArmModel,
};

fn random_q(m: &ArmModel, rng: &mut ChaCha8Rng) -> Joints {
    Joints::from_fn(|i, _| rng.random_range(m.joint_min[i]..m.joint_max[i]))
}

/// Largest joint difference modulo 2*pi.
fn max_diff_mod_2pi(a: &Joints, b: &Joints) -> f64 {
    (0..DOF)
        .map(|i| {
            let d = (a[i] - b[i]).rem_euclid(TAU);
            d.min(TAU - d)
        })
        .fold(0.0, f64::max)
}

fn pose_error(a: &Frame, b: &Frame) -> f64 {
    (a.p - b.p).norm() + (a.r - b.r).norm()
}

#[test]
fn fk_ik_fk_recovers_q_for_every_branch() {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(0x5a71c);
    let n = 10_000;
    let mut branch_counts = [0usize; 9];
    let mut theta6_signs = [0usize; 2];
    for _ in 0..n {
        let q = random_q(&m, &mut rng);
        let x = fk_frame(&m, &q);
        // The reference only breaks ties at singularities; use one far from q.
        let sols = ik.solve_frame(&x, q[2], &m.home);
        branch_counts[sols.len()] += 1;
        // q itself is among the branches, modulo 2*pi.
        let best = sols
            .iter()
            .map(|s| max_diff_mod_2pi(s, &q))
            .fold(f64::INFINITY, f64::min);
        assert!(
            best < 1e-7,
            "q = {q:?} not recovered: {:?}",
            sols.as_slice()
        );
        for s in sols.iter() {
            // Every branch: in limits, finite, on the pose, with the requested theta3 ...
            assert!(m.within_limits(s), "{s:?}");
            assert!(s.iter().all(|v| v.is_finite()));
            assert!((s[2] - q[2]).abs() < 1e-15);
            let xs = fk_frame(&m, s);
            assert!(pose_error(&xs, &x) < 1e-9, "branch {s:?} misses the pose");
            // ... and the round trip from that branch recovers it in turn.
            let back = ik.solve_frame(&xs, s[2], &m.home);
            assert!(
                back.iter().any(|b| max_diff_mod_2pi(b, s) < 1e-7),
                "branch {s:?} not recovered from its own pose"
            );
            theta6_signs[usize::from(s[5] >= 0.0)] += 1;
        }
    }
    assert_eq!(branch_counts[0], 0);
    // Both wrist flips occur and some poses have all 8 branches inside the limits.
    assert!(theta6_signs[0] > 0 && theta6_signs[1] > 0);
    assert!(branch_counts[8] > 0, "{branch_counts:?}");
    eprintln!("branches per pose (0..=8): {branch_counts:?}");
    // Joint 5's range (-4.8, 1.3) is wider than pi on the negative side: the -2*pi shift is
    // exercised (ERRATA). Checked through the recovered q above; here just that it occurs.
    let mut rng = ChaCha8Rng::seed_from_u64(0x5a71c);
    let shifted = (0..n).filter(|_| random_q(&m, &mut rng)[4] < -PI).count();
    assert!(shifted > n / 5, "{shifted}");
}
