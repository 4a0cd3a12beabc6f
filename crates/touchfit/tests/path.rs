//! Integration tests of compliant path conversion (dissertation 3.2, 4.4).

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use touchfit::{
    kinematics::{closest_ik_exhaustive, fk, fk_frame, jacobian_world, SearchMethod, WamIk},
    math::{manhattan, Joints, Pose, DOF},
    model::ArmModel,
    path::{
        check_segment, convert_path, patch, time_knots, CartesianPath, ConvertOptions, Goal,
        JointSpline, PatchMode, PathError, SingularityOptions, SingularityReason, SpeedLimits,
        StepLimits,
    },
};

fn wam() -> (ArmModel, WamIk) {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    (m, ik)
}

/// Angle between two orientations, accurate near zero (atan2 of the sine from the skew part
/// and the cosine from the trace; acos of the trace alone loses digits below ~1e-8 rad).
fn angle(a: &Pose, b: &Pose) -> f64 {
    let d = a.rotation.to_rotation_matrix().matrix().transpose()
        * b.rotation.to_rotation_matrix().matrix();
    let s = 0.5
        * Vector3::new(
            d[(2, 1)] - d[(1, 2)],
            d[(0, 2)] - d[(2, 0)],
            d[(1, 0)] - d[(0, 1)],
        )
        .norm();
    let c = 0.5 * (d.trace() - 1.0);
    s.atan2(c)
}

/// FK of every converted knot against its Cartesian knot: (max metres, max radians).
fn knot_errors(m: &ArmModel, path: &CartesianPath, from: usize, joints: &[Joints]) -> (f64, f64) {
    joints
        .iter()
        .enumerate()
        .fold((0.0, 0.0), |(dp, da), (k, q)| {
            let x = fk(m, q);
            let t = &path.knots()[from + k];
            (
                dp.max((x.translation.vector - t.translation.vector).norm()),
                da.max(angle(&x, t)),
            )
        })
}

/// MoveIt-style relative jump test (computeCartesianPath's jump_threshold): a segment is a
/// jump when its joint distance exceeds `factor` times the mean over the path. Returns the
/// first such segment (index of its earlier knot).
fn relative_jump(joints: &[Joints], factor: f64) -> Option<usize> {
    let d: Vec<f64> = joints.windows(2).map(|w| (w[1] - w[0]).norm()).collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    d.iter().position(|x| *x > factor * mean)
}

/// The tool plate carried about the world z axis by `turn` rad (knot 0) back to the goal
/// configuration `goal` (last knot); joint 1 alone would do it, but past its limit of 2.6
/// rad only the shoulder-flipped branch (theta1 - pi, -theta2) reaches the poses.
fn turn_past_joint1_limit(m: &ArmModel, goal: &Joints, turn: f64) -> CartesianPath {
    let xg = fk(m, goal);
    let p = CartesianPath::rotate_about_axis(
        &xg,
        &Vector3::zeros(),
        &Vector3::z(),
        turn,
        &StepLimits::default(),
    )
    .unwrap();
    CartesianPath::from_knots(p.knots().iter().rev().copied().collect()).unwrap()
}

/// The backwards closest-IK chain without any singularity check (the independent truth of
/// where consecutive solutions jump), in path order.
fn unchecked_chain(ik: &WamIk, path: &CartesianPath, goal: &Joints) -> Vec<Option<Joints>> {
    let mut out = vec![Some(*goal)];
    let mut q = *goal;
    for x in path.knots()[..path.len() - 1].iter().rev() {
        match closest_ik_exhaustive(ik, x, &q, 0.01) {
            Some(r) => {
                q = r.joints;
                out.push(Some(q));
            }
            None => {
                out.push(None);
                break;
            }
        }
    }
    out.reverse();
    out
}

#[test]
fn slide_of_8cm_converts_without_singularity_and_continuously() {
    let (m, ik) = wam();
    // Tool plate over a table in front of the robot; slide 8 cm sideways (the exploratory
    // move of 4.5), goal by the grasp-posture heuristic.
    let q_start = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]);
    let x0 = fk(&m, &q_start);
    let path = CartesianPath::straight(&x0, &Vector3::new(0.0, 0.08, 0.0), &StepLimits::default())
        .unwrap();
    assert_eq!(path.len(), 17);
    let goal = Goal::GraspPosture(m.clamp_to_limits(&m.home));
    let c = convert_path(&m, &ik, &path, &goal, &ConvertOptions::default()).unwrap();
    assert!(c.is_complete(), "{:?}", c.singularity);
    assert_eq!((c.valid_from, c.joints.len()), (0, 17));
    let (dp, da) = knot_errors(&m, &path, 0, &c.joints);
    assert!(dp < 1e-9 && da < 1e-9, "{dp} {da}");
    // Continuous: each 5 mm step moves the joints by a few hundredths of a radian, and a
    // dense FK of the joint-space segments stays within 0.1 mm of the straight line.
    let steps: Vec<f64> = c
        .joints
        .windows(2)
        .map(|w| manhattan(&w[0], &w[1]))
        .collect();
    assert!(steps.iter().all(|s| *s < 0.05), "{steps:?}");
    let (a, b) = (x0.translation.vector, path.goal().translation.vector);
    let dir = (b - a).normalize();
    for w in c.joints.windows(2) {
        for j in 0..=50 {
            let q = w[0] + (w[1] - w[0]) * (f64::from(j) / 50.0);
            let p = fk_frame(&m, &q).p - a;
            assert!((p - dir * dir.dot(&p)).norm() < 1e-4);
        }
    }
    // All knots inside the joint limits.
    assert!(c.joints.iter().all(|q| m.within_limits(q)));
}

#[test]
fn a_forced_shoulder_flip_is_flagged_at_its_segment_and_the_tail_kept() {
    let (m, ik) = wam();
    let goal = Joints::from([2.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.0]);
    let path = turn_past_joint1_limit(&m, &goal, 1.0);
    // Exhaustive search, so that the tail can be compared with the unchecked exhaustive
    // chain knot for knot (a local search may settle on a neighbouring theta3).
    let opts = ConvertOptions {
        method: SearchMethod::Exhaustive,
        ..ConvertOptions::default()
    };
    let c = convert_path(&m, &ik, &path, &Goal::Joints(goal), &opts).unwrap();
    let s = c.singularity.expect("the flip is detected");
    // Truth: the segment where the unchecked chain of closest solutions jumps (by about 2 pi
    // of Manhattan distance: theta1 - pi, theta2 -> -theta2, theta3 - pi).
    let chain = unchecked_chain(&ik, &path, &goal);
    let jumps: Vec<usize> = (1..chain.len())
        .filter(|&i| manhattan(&chain[i - 1].unwrap(), &chain[i].unwrap()) > 1.0)
        .collect();
    assert_eq!(jumps.len(), 1, "{jumps:?}");
    let i = jumps[0];
    assert_eq!(s.between, (i - 1, i));
    assert_eq!(c.valid_from, i);
    // The valid tail is the chain's tail and reproduces its Cartesian knots.
    assert_eq!(c.joints.len(), path.len() - i);
    for (k, q) in c.joints.iter().enumerate() {
        assert_eq!(*q, chain[i + k].unwrap());
    }
    let (dp, da) = knot_errors(&m, &path, i, &c.joints);
    assert!(dp < 1e-9 && da < 1e-9);
    // The reason, by a brute force 30x denser than the check: the first sample along the
    // joint-space segment where the distance (Eq. 27) or the angle (Eq. 29) rises. The
    // flip swings the plate away in both at once; Eq. 27 is reported first on ties.
    let (q_later, q_earlier) = (chain[i].unwrap(), chain[i - 1].unwrap());
    let target = path.knots()[i - 1];
    let n = 10_000;
    let mut first_pos = None;
    let mut first_ang = None;
    let mut prev = (f64::INFINITY, f64::INFINITY);
    for j in 0..=n {
        let q = q_later + (q_earlier - q_later) * (f64::from(j) / f64::from(n));
        let x = fk(&m, &q);
        let cur = (
            (x.translation.vector - target.translation.vector).norm(),
            angle(&x, &target),
        );
        if j > 0 {
            if first_pos.is_none() && cur.0 > prev.0 + 1e-8 && cur.0 > 1e-4 {
                first_pos = Some(j);
            }
            if first_ang.is_none() && cur.1 > prev.1 + 1e-8 && cur.1 > 1e-4 {
                first_ang = Some(j);
            }
        }
        prev = cur;
    }
    let f = s.fault.unwrap();
    let s_lib = f.sample as f64 / f.samples as f64;
    let s_pos = f64::from(first_pos.unwrap()) / f64::from(n);
    assert_eq!(s.reason, SingularityReason::Position);
    assert!(first_pos.unwrap() <= first_ang.unwrap_or(u32::MAX));
    // The check's coarser samples see the rise within one of its own sample spacings.
    assert!(s_lib >= s_pos - 1e-12 && s_lib <= s_pos + 1.0 / f.samples as f64 + 1e-12);
    // And the swing is physical: centimetres away from a 5 mm step.
    let mid = fk(&m, &((q_later + q_earlier) * 0.5));
    assert!((mid.translation.vector - target.translation.vector).norm() > 0.05);
}

#[test]
fn relative_jump_thresholds_miss_the_flip_or_raise_false_alarms_this_check_does_not() {
    let (m, ik) = wam();
    let goal = Joints::from([2.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.0]);
    let path = turn_past_joint1_limit(&m, &goal, 1.0);
    // Exhaustive search: the step sizes along the tail, which the relative threshold
    // judges, then do not depend on the local search's implementation.
    let opts = ConvertOptions {
        method: SearchMethod::Exhaustive,
        ..ConvertOptions::default()
    };
    let c = convert_path(&m, &ik, &path, &Goal::Joints(goal), &opts).unwrap();
    let i = c.valid_from;
    assert!(i > 1);

    // False alarm: on the valid tail, where self-motion (theta3) keeps joint 1 at its limit,
    // the steps are up to 25x larger than along the plain turn (8x the mean). A relative
    // threshold of 5x the mean flags one of them; the tail is continuous (a dense FK of the
    // segment stays within 2 mm of the arc) and this check passes it.
    let k = relative_jump(&c.joints, 5.0).expect("the relative threshold fires on the tail");
    let a = path.knots()[i + k];
    let r = a.translation.vector.xy().norm();
    let z = a.translation.vector.z;
    for j in 0..=100 {
        let q = c.joints[k] + (c.joints[k + 1] - c.joints[k]) * (f64::from(j) / 100.0);
        let p = fk_frame(&m, &q).p;
        // The arc about world z: same radius, same height.
        assert!((p.xy().norm() - r).abs() < 2e-3 && (p.z - z).abs() < 2e-3);
    }
    assert!(check_segment(&m, &c.joints[k + 1], &c.joints[k], &a, &opts.singularity).is_none());

    // Missed flip: on a short plan of three knots around the flip, the flip is itself most
    // of the mean, so a relative threshold of any factor >= 2 never fires. This check flags
    // the same segment as on the full path.
    let short = CartesianPath::from_knots(path.knots()[i - 2..=i].to_vec()).unwrap();
    let chain: Vec<Joints> = unchecked_chain(&ik, &short, &c.joints[0])
        .into_iter()
        .map(Option::unwrap)
        .collect();
    assert!(manhattan(&chain[1], &chain[2]) > 1.0, "the chain flips");
    for factor in [2.0, 3.0, 5.0, 10.0] {
        assert_eq!(relative_jump(&chain, factor), None);
    }
    // So no factor serves both: below ~8 it raises the false alarm on the tail, from 2 up it
    // misses the short flip.
    for factor in [1.5, 2.0, 3.0, 5.0, 7.0, 10.0, 20.0] {
        let false_alarm = relative_jump(&c.joints, factor).is_some();
        let missed = relative_jump(&chain, factor).is_none();
        assert!(false_alarm || missed, "factor {factor}");
    }
    let cs = convert_path(&m, &ik, &short, &Goal::Joints(c.joints[0]), &opts).unwrap();
    assert_eq!(cs.singularity.map(|s| s.between), Some((1, 2)));
    assert_eq!(cs.valid_from, 2);
}

#[test]
fn knots_out_of_reach_stop_the_conversion_as_unreachable() {
    let (m, ik) = wam();
    // A horizontal line outwards from the shoulder, orientation held, goal inside.
    let goal = Joints::from([0.0, 1.2, 0.0, 1.2, 0.0, -0.8, 0.0]);
    let xg = fk(&m, &goal);
    let out = xg.translation.vector.xy().normalize();
    let dir = Vector3::new(out.x, out.y, 0.0);
    let p = CartesianPath::straight(&xg, &(dir * 0.6), &StepLimits::default()).unwrap();
    let path = CartesianPath::from_knots(p.knots().iter().rev().copied().collect()).unwrap();
    let c = convert_path(
        &m,
        &ik,
        &path,
        &Goal::Joints(goal),
        &ConvertOptions::default(),
    )
    .unwrap();
    let s = c.singularity.expect("the far knots are out of reach");
    assert_eq!(s.reason, SingularityReason::Unreachable);
    // The local search found nothing there, so the exhaustive search was run before the knot
    // was called unreachable.
    assert!(c.fallbacks >= 1);
    // Truth by geometry: the wrist centre (tool plate minus 0.06 m along z_e) is at most
    // |shoulder-elbow| + |elbow-wrist| = sqrt(0.55^2 + 0.045^2) + sqrt(0.3^2 + 0.045^2)
    // from the shoulder. Knot valid_from is within reach, knot valid_from - 1 beyond it or
    // within a 5 mm step of the boundary (where joint limits cut the stretched arm).
    let reach =
        (0.55f64.powi(2) + 0.045f64.powi(2)).sqrt() + (0.3f64.powi(2) + 0.045f64.powi(2)).sqrt();
    let wrist = |x: &Pose| (x.translation.vector - x.rotation * Vector3::z() * 0.06).norm();
    let i = c.valid_from;
    assert_eq!(s.between, (i - 1, i));
    assert!(wrist(&path.knots()[i]) <= reach);
    assert!(
        wrist(&path.knots()[i - 1]) > reach - 0.005,
        "{} {}",
        wrist(&path.knots()[i - 1]),
        reach
    );
    // Every knot beyond reach is before the tail.
    for (k, x) in path.knots().iter().enumerate() {
        if wrist(x) > reach + 1e-9 {
            assert!(k < i);
        }
    }
    let (dp, da) = knot_errors(&m, &path, i, &c.joints);
    assert!(dp < 1e-9 && da < 1e-9);
}

#[test]
fn mirrored_wrist_segments_are_flagged_by_the_quantity_that_swings() {
    let (m, _) = wam();
    let opts = SingularityOptions::default();
    // Two solutions of one pose, mirror-inverted at the wrist (theta5 + pi, -theta6,
    // theta7 - pi). With theta6 = 0.1 the tool-plate origin, 0.06 m out on the wrist axis,
    // moves less than the 0.1 mm dead band per sample while the plate turns: orientation.
    // With theta6 = 1.0 it moves 0.5 mm at the first sample: position.
    for (t6, want) in [
        (0.1, SingularityReason::Orientation),
        (1.0, SingularityReason::Position),
    ] {
        let q = Joints::from([0.1, 0.8, 0.2, 1.6, -0.6, t6, 0.5]);
        let mut mirror = q;
        mirror[4] += std::f64::consts::PI;
        mirror[5] = -t6;
        mirror[6] -= std::f64::consts::PI;
        let (x, xm) = (fk(&m, &q), fk(&m, &mirror));
        assert!(
            (x.translation.vector - xm.translation.vector).norm() < 1e-12 && angle(&x, &xm) < 1e-7
        );
        let f = check_segment(&m, &q, &mirror, &xm, &opts).expect("the flip is detected");
        assert_eq!(f.reason, want, "theta6 = {t6}: {f:?}");
        assert_eq!(f.sample, 1);
    }
}

#[test]
fn pure_rotations_pass_thanks_to_the_dead_band_and_fail_without_it() {
    let (m, ik) = wam();
    let q = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]);
    let x0 = fk(&m, &q);
    // Turn the plate by 0.5 rad about its own x axis, in place.
    let axis = x0.rotation * Vector3::x();
    let path = CartesianPath::rotate_about_axis(
        &x0,
        &x0.translation.vector,
        &axis,
        0.5,
        &StepLimits::default(),
    )
    .unwrap();
    let opts = ConvertOptions::default();
    let c = convert_path(&m, &ik, &path, &Goal::Closest(q), &opts).unwrap();
    assert!(c.is_complete(), "{:?}", c.singularity);
    let (dp, da) = knot_errors(&m, &path, 0, &c.joints);
    assert!(dp < 1e-9 && da < 1e-9);
    // Literal Eq. 27 (no dead band): the second-order drift of the plate origin (~1e-5 m)
    // under linear joint interpolation counts as moving away.
    let literal = ConvertOptions {
        singularity: SingularityOptions {
            position_floor: 0.0,
            angle_floor: 0.0,
            ..SingularityOptions::default()
        },
        ..opts
    };
    let c = convert_path(&m, &ik, &path, &Goal::Closest(q), &literal).unwrap();
    let s = c
        .singularity
        .expect("literal Eq. 27 flags the pure rotation");
    assert_eq!(s.reason, SingularityReason::Position);
    let f = s.fault.unwrap();
    assert!(f.distance.1 < 1e-4, "{f:?}");
}

#[test]
fn bad_goals_are_errors_naming_the_problem() {
    let (m, ik) = wam();
    let q = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]);
    let path = CartesianPath::from_knots(vec![fk(&m, &q)]).unwrap();
    let opts = ConvertOptions::default();
    let mut off = q;
    off[0] += 0.01;
    assert!(matches!(
        convert_path(&m, &ik, &path, &Goal::Joints(off), &opts),
        Err(PathError::GoalMismatch { .. })
    ));
    let mut out = q;
    out[3] = 3.2;
    assert!(matches!(
        convert_path(&m, &ik, &path, &Goal::Joints(out), &opts),
        Err(PathError::GoalOutsideLimits { joint: 4, .. })
    ));
    let far = Pose::translation(2.0, 0.0, 0.0);
    let path = CartesianPath::from_knots(vec![far]).unwrap();
    assert_eq!(
        convert_path(&m, &ik, &path, &Goal::Closest(q), &opts),
        Err(PathError::GoalUnreachable { knot: 0 })
    );
    // A one-knot path converts to the goal alone.
    let path = CartesianPath::from_knots(vec![fk(&m, &q)]).unwrap();
    let c = convert_path(&m, &ik, &path, &Goal::Joints(q), &opts).unwrap();
    assert_eq!(
        (c.valid_from, c.joints.len(), c.is_complete()),
        (0, 1, true)
    );
}

/// Random smooth reachable paths: a random configuration well inside the limits, a
/// straight move of up to 6 cm and a turn of up to 0.3 rad about an axis through a point
/// near the plate, densified at the default steps.
#[test]
fn property_converted_knots_reproduce_the_path_and_samples_obey_the_limits() {
    let (m, ik) = wam();
    let mut rng = ChaCha8Rng::seed_from_u64(2014);
    let mut complete = 0;
    let cases = 16;
    for case in 0..cases {
        let q = Joints::from_fn(|i, _| {
            let (lo, hi) = (m.joint_min[i], m.joint_max[i]);
            let margin = 0.25 * (hi - lo);
            rng.random_range(lo + margin..hi - margin)
        });
        let x0 = fk(&m, &q);
        let v = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let straight = CartesianPath::straight(
            &x0,
            &(v.normalize() * rng.random_range(0.01..0.06)),
            &StepLimits::default(),
        )
        .unwrap();
        let axis = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
        let centre = straight.goal().translation.vector
            + Vector3::from_fn(|_, _| rng.random_range(-0.05..0.05));
        let turn = CartesianPath::rotate_about_axis(
            straight.goal(),
            &centre,
            &axis,
            rng.random_range(-0.3..0.3),
            &StepLimits::default(),
        )
        .unwrap();
        // Reversed, so that the goal is FK(q): reachable by construction.
        let fwd = straight.then(&turn);
        let path = CartesianPath::from_knots(fwd.knots().iter().rev().copied().collect()).unwrap();
        let c = convert_path(&m, &ik, &path, &Goal::Joints(q), &ConvertOptions::default()).unwrap();
        complete += usize::from(c.is_complete());
        let (dp, da) = knot_errors(&m, &path, c.valid_from, &c.joints);
        assert!(dp < 1e-9 && da < 1e-9, "case {case}: {dp} {da}");
        // Time, spline, sample at the WAM's 500 Hz.
        let lim = SpeedLimits::new(
            rng.random_range(0.02..0.2),
            rng.random_range(0.1..1.0),
            rng.random_range(0.2..1.5),
        )
        .unwrap();
        let timing = time_knots(&path.knots()[c.valid_from..], &c.joints, &lim).unwrap();
        assert!(timing.knots.max_speed_ratio(&lim.joint) <= 1.0 + 1e-9);
        // Eq. 30: no Cartesian segment faster than v or omega (only slower, by max(1, c)).
        for (k, w) in path.knots()[c.valid_from..].windows(2).enumerate() {
            let dt = timing.knots.times[k + 1] - timing.knots.times[k];
            let dpk = (w[1].translation.vector - w[0].translation.vector).norm();
            assert!(
                dpk <= lim.linear * dt * (1.0 + 1e-9)
                    && angle(&w[0], &w[1]) <= lim.angular * dt * (1.0 + 1e-9)
            );
        }
        // (With JointSpline::fit alone the angular speed check below fails: case 3 reaches
        // 0.683 rad/s against 0.680 between knots.)
        let spline = JointSpline::fit_with_cartesian(&timing.knots, &m, &lim).unwrap();
        let samples = spline.sample(m.control.control_rate_hz).unwrap();
        for smp in &samples {
            assert!(m.within_limits(&smp.q), "case {case}: {:?}", smp.q);
            // The tool plate's speeds at every control tick, by the Jacobian.
            let twist = jacobian_world(&m, &smp.q) * smp.qd;
            let (v, w) = (
                twist.fixed_rows::<3>(0).norm(),
                twist.fixed_rows::<3>(3).norm(),
            );
            assert!(
                v <= lim.linear * (1.0 + 1e-9),
                "case {case}: {v} m/s > {}",
                lim.linear
            );
            assert!(
                w <= lim.angular * (1.0 + 1e-9),
                "case {case}: {w} rad/s > {}",
                lim.angular
            );
            for j in 0..DOF {
                assert!(
                    smp.qd[j].abs() <= lim.joint[j] * (1.0 + 1e-9),
                    "case {case}: joint {j} {}",
                    smp.qd[j]
                );
            }
        }
        assert_eq!(samples[0].qd, Joints::zeros());
        assert_eq!(samples[samples.len() - 1].qd, Joints::zeros());
        // The spline passes through the converted knots, so FK at the knot times gives the
        // Cartesian knots back.
        for (k, t) in spline.times().iter().enumerate() {
            let x = fk(&m, &spline.eval(*t).0);
            let target = path.knots()[c.valid_from + k];
            assert!((x.translation.vector - target.translation.vector).norm() < 1e-9);
        }
    }
    // Not vacuous: most random paths convert whole.
    assert!(
        complete * 4 >= cases * 3,
        "only {complete} of {cases} complete"
    );
}

#[test]
fn patching_joins_the_current_joints_to_a_replanned_path() {
    let (m, ik) = wam();
    let q = Joints::from([0.0, 0.9, 0.0, 1.8, 0.0, 0.4, 0.0]);
    let x0 = fk(&m, &q);
    let path = CartesianPath::straight(&x0, &Vector3::new(0.0, 0.04, 0.0), &StepLimits::default())
        .unwrap();
    let c = convert_path(
        &m,
        &ik,
        &path,
        &Goal::GraspPosture(q),
        &ConvertOptions::default(),
    )
    .unwrap();
    assert!(c.is_complete());
    let lim = SpeedLimits::new(0.05, 0.3, 0.5).unwrap();
    let timing = time_knots(path.knots(), &c.joints, &lim).unwrap();
    // Where the exploratory move ended: near knot 3 of the new plan, off by a few mrad.
    let current = c.joints[3] + Joints::repeat(0.003);
    for mode in [PatchMode::Straight, PatchMode::SkipToClosest] {
        let p = patch(&current, &timing.knots, mode, &lim.joint).unwrap();
        assert_eq!(p.knots.joints[0], current);
        assert_eq!(p.entry, if mode == PatchMode::Straight { 0 } else { 3 });
        let spline = JointSpline::fit(&p.knots, &lim.joint).unwrap();
        let samples = spline.sample(500.0).unwrap();
        assert!((samples[0].q - current).norm() < 1e-15);
        assert!((samples[samples.len() - 1].q - c.joints[c.joints.len() - 1]).norm() < 1e-15);
        for smp in &samples {
            assert!(smp
                .qd
                .iter()
                .zip(lim.joint.iter())
                .all(|(v, l)| v.abs() <= l * (1.0 + 1e-9)));
        }
    }
}

#[test]
fn a_path_through_the_wrist_singularity_with_a_continuous_solution_is_not_flagged() {
    let (m, ik) = wam();
    // Joint 6 from 0.3 to -0.3 rad: at the middle knot theta6 = 0 exactly, joints 5 and 7
    // are aligned and only theta5 + theta7 is determined. The closest solutions stay on the
    // same branch (the mirrored one is 2 pi away), so nothing is flagged and the joints
    // move continuously through the singular pose.
    let q_at = |s: f64| Joints::from([0.2, 0.9, 0.1, 1.7, 0.4, 0.3 - 0.6 * s, -0.2]);
    let n = 30;
    let knots: Vec<Pose> = (0..=n)
        .map(|k| fk(&m, &q_at(f64::from(k) / f64::from(n))))
        .collect();
    let path = CartesianPath::from_knots(knots).unwrap();
    let c = convert_path(
        &m,
        &ik,
        &path,
        &Goal::Joints(q_at(1.0)),
        &ConvertOptions::default(),
    )
    .unwrap();
    assert!(c.is_complete(), "{:?}", c.singularity);
    let (dp, da) = knot_errors(&m, &path, 0, &c.joints);
    assert!(dp < 1e-9 && da < 1e-9, "{dp} {da}");
    assert!(
        c.joints[15][5].abs() < 1e-9,
        "theta6 at the singular knot: {}",
        c.joints[15][5]
    );
    for w in c.joints.windows(2) {
        assert!(manhattan(&w[0], &w[1]) < 0.1, "{:?} -> {:?}", w[0], w[1]);
    }
}
