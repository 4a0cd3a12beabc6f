//! The spline's tool-plate speed bound (CartesianCheck::Bound): every segment of the
//! spline, sampled densely, within the joint and tool-plate limits; the bound above the
//! dense peak of every segment; and no much slower than the sampled check.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use touchfit::{
    kinematics::{fk, jacobian_world, WamIk},
    math::{Joints, Pose, DOF},
    model::ArmModel,
    path::{
        convert_path, time_knots, CartesianCheck, CartesianPath, ConvertOptions, Goal, JointSpline,
        SpeedLimits, TimedKnots,
    },
};

/// The bench's path: a 5 cm circle of the tool plate while it turns by up to 0.3 rad.
fn circle_path(m: &ArmModel, q: &Joints, n: usize) -> CartesianPath {
    let x0 = fk(m, q);
    let z_e = x0.rotation * Vector3::z_axis();
    let knots = (0..n)
        .map(|k| {
            let s = k as f64 / (n - 1) as f64;
            let a = 2.0 * PI * s;
            let dp = Vector3::new(0.05 * (a.cos() - 1.0), 0.05 * a.sin(), 0.0);
            let turn = UnitQuaternion::from_axis_angle(&z_e, 0.3 * (PI * s).sin());
            Pose::from_parts(
                Translation3::from(x0.translation.vector + dp),
                turn * x0.rotation,
            )
        })
        .collect();
    CartesianPath::from_knots(knots).unwrap()
}

/// Samples every segment of `s` at `per` + 1 points (by time, between its knots) and checks
/// the joint limits, joint speed limits and tool-plate speed limits; returns the peaks.
fn check_dense(m: &ArmModel, s: &JointSpline, lim: &SpeedLimits, per: usize) -> (f64, f64) {
    let t = s.times();
    let mut peak: (f64, f64) = (0.0, 0.0);
    for k in 0..t.len() - 1 {
        for i in 0..=per {
            let (q, qd) = s.eval(t[k] + (t[k + 1] - t[k]) * i as f64 / per as f64);
            assert!(m.within_limits(&q), "segment {k}: {q:?}");
            for j in 0..DOF {
                assert!(
                    qd[j].abs() <= lim.joint[j] * (1.0 + 1e-9),
                    "segment {k} joint {j}"
                );
            }
            let twist = jacobian_world(m, &q) * qd;
            let (v, w) = (
                twist.fixed_rows::<3>(0).norm(),
                twist.fixed_rows::<3>(3).norm(),
            );
            assert!(v <= lim.linear * (1.0 + 1e-9), "segment {k}: {v} m/s");
            assert!(w <= lim.angular * (1.0 + 1e-9), "segment {k}: {w} rad/s");
            peak = (peak.0.max(v), peak.1.max(w));
        }
    }
    peak
}

#[test]
fn the_bench_circle_keeps_every_limit_between_the_knots() {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let q = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]);
    let path = circle_path(&m, &q, 1000);
    let lim = SpeedLimits::new(0.05, 0.5, 1.0).unwrap();
    let c = convert_path(&m, &ik, &path, &Goal::Joints(q), &ConvertOptions::default()).unwrap();
    let timed = time_knots(&path.knots()[c.valid_from..], &c.joints, &lim).unwrap();
    let bound = JointSpline::fit_with_cartesian(&timed.knots, &m, &lim).unwrap();
    let (v, _) = check_dense(&m, &bound, &lim, 40);
    // Linear speed dominates this path: the spline runs close to its limit, not far below.
    assert!(v > 0.98 * lim.linear, "{v}");
    // The bound is above the dense peak and tight.
    let (vb, wb) = bound.cartesian_bound(&m);
    let (vp, wp) = bound.cartesian_peak(&m, 40);
    assert!(vb >= vp && wb >= wp);
    assert!(vb <= vp * 1.001, "{vb} vs {vp}");
    let sampled =
        JointSpline::fit_with_cartesian_check(&timed.knots, &m, &lim, CartesianCheck::Sampled)
            .unwrap();
    check_dense(&m, &sampled, &lim, 40);
    // The sampled check keeps a 1% margin; the bound needs none.
    let r = bound.duration() / sampled.duration();
    assert!((0.98..=1.0).contains(&r), "duration ratio {r}");
}

#[test]
fn random_joint_knots_keep_every_limit_between_the_knots() {
    let m = ArmModel::wam();
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut used = 0;
    for case in 0..20 {
        // Knots wandering from a mid-range configuration, coarse steps (up to 0.1 rad) and
        // uneven times, so that the bound's interpolation term matters.
        let mut q = Joints::from([0.0, 0.5, 0.0, 1.5, 0.0, 0.3, 0.0]);
        let (mut times, mut joints, mut t) = (vec![], vec![], 0.0);
        for _ in 0..30 {
            times.push(t);
            joints.push(q);
            t += rng.random_range(0.02..0.4);
            q += Joints::from_fn(|_, _| rng.random_range(-0.1..0.1));
        }
        let lim = SpeedLimits::new(
            rng.random_range(0.02..0.3),
            rng.random_range(0.1..1.0),
            rng.random_range(0.3..1.5),
        )
        .unwrap();
        let knots = TimedKnots { times, joints };
        if !knots.joints.iter().all(|q| m.within_limits(q)) {
            continue; // the knots themselves leave the limits: nothing to test here
        }
        used += 1;
        let s = JointSpline::fit_with_cartesian(&knots, &m, &lim).unwrap();
        assert_eq!(s.knots(), &knots.joints[..], "case {case}");
        check_dense(&m, &s, &lim, 200);
        let (vb, wb) = s.cartesian_bound(&m);
        let (vp, wp) = s.cartesian_peak(&m, 200);
        assert!(vb >= vp && wb >= wp, "case {case}");
        assert!(vb <= lim.linear * (1.0 + 1e-9) && wb <= lim.angular * (1.0 + 1e-9));
    }
    assert!(used >= 10, "{used} cases within the joint limits");
}
