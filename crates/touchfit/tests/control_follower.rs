//! The trajectory follower against the model-based test robot (a test double: the arm's
//! own rigid-body dynamics, semi-implicit Euler, a penalty wall). The physics-engine tests
//! live in the simulator crate.

use nalgebra::Vector3;
use touchfit::{
    control::{
        estimate_force, ControlError, JointController, JointReference, ModelRobot, PenaltyWall,
        Phase, PidGains, SampledTrajectory, StopReason, TickRecord, TrajectoryFollower,
    },
    dynamics::ArmDynamics,
    kinematics::{fk, fk_frame, WamIk},
    math::Joints,
    model::ArmModel,
    robot::Robot,
};

const Q_START: [f64; 7] = [0.0, 0.6, 0.0, 1.6, 0.0, 0.5, 0.0];

/// Quintic rest-to-rest blend from a to b over `duration`, sampled every `step`.
fn quintic(a: &Joints, b: &Joints, duration: f64, step: f64) -> Vec<(f64, Joints)> {
    let n = (duration / step).round() as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 * step;
            let s = t / duration;
            let blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            (t, a + (b - a) * blend)
        })
        .collect()
}

/// The test double at rest at q, with the armature that keeps libbarrett's gains stable at
/// 500 Hz (the bare wrist link inertia is not, see `PidGains::stabilising_armature`).
fn robot_at(m: &ArmModel, q: Joints) -> ModelRobot {
    let armature = PidGains::from_model(m).stabilising_armature(0.002);
    ModelRobot::new(ArmDynamics::new(m).with_armature(armature), q, 0.002, 4)
}

#[test]
fn sampled_trajectory_interpolates_its_knots_with_consistent_velocities() {
    let a = Joints::from(Q_START);
    let b = a + Joints::from([0.4, -0.2, 0.3, -0.4, 0.5, 0.3, -0.5]);
    let samples = quintic(&a, &b, 1.0, 0.05);
    let tr = SampledTrajectory::new(&samples).unwrap();
    for (t, q) in &samples {
        assert!((tr.sample(*t).0 - q).norm() < 1e-12);
    }
    assert_eq!(tr.duration(), 1.0);
    // Velocity = derivative of the interpolated position (central differences), and close
    // to the quintic's own derivative.
    for k in 1..200 {
        let t = k as f64 * 0.005 + 0.0013;
        let h = 1e-6;
        let fd = (tr.sample(t + h).0 - tr.sample(t - h).0) / (2.0 * h);
        assert!((tr.sample(t).1 - fd).norm() < 1e-6, "{t}");
        let s = t;
        let exact = (b - a) * (30.0 * s * s - 60.0 * s * s * s + 30.0 * s * s * s * s);
        assert!(
            (tr.sample(t).1 - exact).norm() < 0.02 * (b - a).norm(),
            "{t}"
        );
    }
    // Clamped outside, at rest at both ends.
    assert_eq!(tr.sample(-1.0), (a, Joints::zeros()));
    assert_eq!(tr.sample(5.0), (b, Joints::zeros()));
}

#[test]
fn references_run_on_move_time_from_their_own_start() {
    let a = Joints::from(Q_START);
    let b = a + Joints::repeat(0.1);
    // Absolute times starting at 5 s behave like the same samples from 0.
    let from0 = SampledTrajectory::new(&quintic(&a, &b, 1.0, 0.1)).unwrap();
    let shifted: Vec<_> = quintic(&a, &b, 1.0, 0.1)
        .into_iter()
        .map(|(t, q)| (t + 5.0, q))
        .collect();
    let from5 = SampledTrajectory::new(&shifted).unwrap();
    assert!((from5.duration() - 1.0).abs() < 1e-12);
    for k in 0..=20 {
        let t = f64::from(k) * 0.05;
        let (q0, v0) = from0.sample(t);
        let (q5, v5) = from5.sample(t);
        assert!((q0 - q5).norm() < 1e-12 && (v0 - v5).norm() < 1e-9);
    }
    // The path module's spline through the same knots, started at 2 s.
    let knots = touchfit::path::TimedKnots {
        times: vec![2.0, 2.5, 3.0],
        joints: vec![a, (a + b) * 0.5, b],
    };
    let spline = touchfit::path::JointSpline::fit_unlimited(&knots).unwrap();
    assert!((JointReference::duration(&spline) - 1.0).abs() < 1e-12);
    for k in 0..=20 {
        let t = f64::from(k) * 0.05;
        assert_eq!(JointReference::sample(&spline, t), spline.eval(2.0 + t));
    }
    assert_eq!(JointReference::sample(&spline, 1.0).0, b);
}

#[test]
fn malformed_trajectories_name_the_sample() {
    let q = Joints::zeros();
    let err = SampledTrajectory::new(&[(0.0, q), (0.1, q), (0.1, q)]).unwrap_err();
    assert!(
        matches!(err, ControlError::BadTrajectory { index: 2, .. }),
        "{err}"
    );
    let mut bad = q;
    bad[3] = f64::NAN;
    let err = SampledTrajectory::new(&[(0.0, q), (0.1, bad)]).unwrap_err();
    assert!(err.to_string().contains("sample 1") && err.to_string().contains("joint 4"));
    assert!(SampledTrajectory::new(&[]).is_err());
}

#[test]
fn free_space_tracking_within_a_millimetre_and_gravity_is_real() {
    let m = ArmModel::wam();
    let a = Joints::from(Q_START);
    let b = a + Joints::from([0.4, -0.2, 0.3, -0.4, 0.5, 0.3, -0.5]);
    let tr = SampledTrajectory::new(&quintic(&a, &b, 2.0, 0.01)).unwrap();

    let mut robot = robot_at(&m, a);
    let mut follower = TrajectoryFollower::new(&m, JointController::libbarrett(&m));
    let mut streamed = 0usize;
    let mut worst = 0.0f64;
    let report = follower
        .follow(&mut robot, &tr, &mut |r: &TickRecord| {
            streamed += 1;
            worst = worst.max(r.position_error);
        })
        .unwrap();
    assert_eq!(report.stop, StopReason::Completed);
    assert_eq!(streamed, report.ticks);
    // 2 s + 0.2 s settling at 500 Hz, plus the final tick.
    assert_eq!(report.ticks, 1101);
    assert!(
        report.max_position_error < 1e-3,
        "{}",
        report.max_position_error
    );
    assert_eq!(worst, report.max_position_error);
    let end = fk(&m, &report.final_state.q).translation.vector;
    assert!((end - fk(&m, &b).translation.vector).norm() < 1e-3);

    // Without gravity compensation the saturated PID cannot carry the arm: it sags past
    // Eq. 32's 2 cm and the move stops.
    let mut robot = robot_at(&m, a);
    let mut off = JointController::libbarrett(&m);
    off.gravity_model = None;
    let mut follower = TrajectoryFollower::new(&m, off);
    let (report, log) = follower.follow_collect(&mut robot, &tr).unwrap();
    assert!(
        matches!(report.stop, StopReason::PositionError { .. }),
        "{:?}",
        report.stop
    );
    // The tool plate went down (sagged), not sideways.
    let last = log.last().unwrap();
    assert!(fk(&m, &last.q).translation.z < fk(&m, &last.q_planned).translation.z - 0.01);
    assert_eq!(report.hold, last.q);
}

/// A wall 5 mm in front of the tool plate along world +x, normal pointing back at it.
fn wall_in_front(m: &ArmModel, q: &Joints) -> PenaltyWall {
    let p = fk_frame(m, q).p;
    PenaltyWall {
        point_w: p + Vector3::new(0.005, 0.0, 0.0),
        normal_w: Vector3::new(-1.0, 0.0, 0.0),
        stiffness: 2.0e4,
        damping: 300.0,
        contact_point_e: Vector3::zeros(),
    }
}

/// Joints that move the tool plate by `dx` along world x from q (damped least squares).
fn joints_moved_by(m: &ArmModel, q: &Joints, dx: &Vector3<f64>) -> Joints {
    let mut out = *q;
    let target = fk_frame(m, q).p + dx;
    for _ in 0..50 {
        let j = touchfit::kinematics::jacobian_world(m, &out);
        let jp = j.fixed_rows::<3>(0).into_owned();
        let err = target - fk_frame(m, &out).p;
        let jjt = jp * jp.transpose() + nalgebra::Matrix3::identity() * 1e-6;
        out += jp.transpose() * jjt.try_inverse().unwrap() * err;
    }
    out
}

#[test]
fn guarded_move_into_a_wall_stops_on_position_error_and_eq_22_reads_the_contact() {
    let m = ArmModel::wam();
    let a = Joints::from(Q_START);
    // Planned 4 cm past a wall 5 mm away: 3.5 cm of nominal penetration.
    let b = joints_moved_by(&m, &a, &Vector3::new(0.04, 0.0, 0.0));
    let tr = SampledTrajectory::new(&quintic(&a, &b, 2.0, 0.01)).unwrap();
    let mut robot = robot_at(&m, a);
    robot.wall = Some(wall_in_front(&m, &a));
    let mut follower = TrajectoryFollower::new(&m, JointController::experiments(&m));
    follower.options.hold_time = 1.0;

    let mut log = Vec::new();
    let mut truth = Vec::new();
    let report = {
        // The sink only sees the record; ground truth is read from the double between
        // ticks by wrapping it.
        struct Probe<'r> {
            inner: &'r mut ModelRobot,
            forces: &'r mut Vec<Vector3<f64>>,
        }
        impl Robot for Probe<'_> {
            fn period(&self) -> f64 {
                self.inner.period()
            }
            fn state(&self) -> touchfit::robot::RobotState {
                self.inner.state()
            }
            fn apply_torques(
                &mut self,
                tau: &Joints,
            ) -> Result<touchfit::robot::RobotState, touchfit::robot::RobotError> {
                let s = self.inner.apply_torques(tau)?;
                self.forces.push(self.inner.contact_force());
                Ok(s)
            }
        }
        let mut probe = Probe {
            inner: &mut robot,
            forces: &mut truth,
        };
        follower
            .follow(&mut probe, &tr, &mut |r| log.push(*r))
            .unwrap()
    };
    match report.stop {
        StopReason::PositionError { error, limit } => {
            assert!(error > 0.02 && limit == 0.02);
        }
        other => panic!("expected a guard stop, got {other:?}"),
    }
    // It touched: the sensed tool plate stopped at the wall (within the spring's give).
    let wall_x = fk_frame(&m, &a).p.x + 0.005;
    let x_stop = fk_frame(&m, &report.hold).p.x;
    assert!((x_stop - wall_x).abs() < 3e-3, "{x_stop} vs {wall_x}");

    // Bounded contact force: in quasi-static contact the saturated PID torques balance the
    // wall force f along its normal n through J^T, tau_i = f (J_p^T n)_i with each
    // |tau_i| <= w_i, so f <= min_i w_i / |(J_p^T n)_i| (joint 4 binds here, ~25 N). While
    // the plan keeps pushing, the arm still moves (|qd| ~ 0.1 rad/s, sliding along the
    // frictionless wall) and its inertia adds a few per cent: allow 15 %.
    let w = m.control.torque_limits;
    let static_bound = |q: &Joints| {
        let jp = touchfit::kinematics::jacobian_world(&m, q);
        let lever = jp.fixed_rows::<3>(0).transpose() * Vector3::new(1.0, 0.0, 0.0);
        (0..7)
            .filter(|&i| lever[i].abs() > 1e-9)
            .map(|i| w[i] / lever[i].abs())
            .fold(f64::INFINITY, f64::min)
    };
    let f_max = truth.iter().map(|f| f.norm()).fold(0.0, f64::max);
    assert!(f_max > 10.0, "no real contact: {f_max}");
    let mut worst_ratio = 0.0f64;
    for (k, r) in log.iter().enumerate().skip(1) {
        worst_ratio = worst_ratio.max(truth[k - 1].norm() / static_bound(&r.q));
    }
    eprintln!(
        "peak wall force {f_max:.2} N, static bound at the stop {:.2} N, \
         worst force / bound {worst_ratio:.3}",
        static_bound(&report.hold)
    );
    assert!(worst_ratio < 1.15, "{worst_ratio}");

    // Steady contact while holding (the hold target is where the stop found the tool, a
    // little inside the spring wall, so the arm keeps pressing): the Eq. 22 estimate (arm
    // on wall) is the negative of the wall's force on the arm. Compare over the last
    // 100 ms of a 1 s hold, where the arm has come to rest (joint 4's lightly damped mode,
    // about 10 Hz on the bare link inertia, rings for most of a second).
    let stop_tick = log.iter().position(|r| r.stop.is_some()).unwrap();
    let mut compared = 0;
    let mut worst_rel = 0.0f64;
    for k in (log.len() - 50)..log.len() {
        let r = &log[k];
        assert_eq!(r.phase, Phase::Hold);
        let f_true = truth[k - 1];
        assert!(f_true.norm() > 5.0, "{f_true:?}");
        assert!(r.qd.norm() < 2e-3, "{}", r.qd.norm());
        let est = r.force.expect("away from singularities");
        worst_rel = worst_rel.max((est.force + f_true).norm() / f_true.norm());
        compared += 1;
    }
    eprintln!("Eq. 22 vs wall force in steady hold: {compared} ticks, worst relative error {worst_rel:.2e}");
    assert!(worst_rel < 0.03, "{worst_rel}");
    // The stop holds position: the hold phase is logged and keeps the arm near the hold
    // target; the integral was cleared so the push relaxes.
    let holds: Vec<_> = log.iter().filter(|r| r.phase == Phase::Hold).collect();
    assert_eq!(holds.len(), 500);
    assert!(holds.iter().all(|r| r.position_error < 5e-3));
    assert!(truth.last().unwrap().norm() < f_max);
    // Cross-check the logged estimate with a direct call.
    let r = &log[stop_tick - 1];
    let direct = estimate_force(&m, &r.q, &r.torque.pid).unwrap();
    assert_eq!(direct.force, r.force.unwrap().force);
}

#[test]
fn force_threshold_stops_a_move_before_the_position_error_does() {
    let m = ArmModel::wam();
    let a = Joints::from(Q_START);
    let b = joints_moved_by(&m, &a, &Vector3::new(0.04, 0.0, 0.0));
    let tr = SampledTrajectory::new(&quintic(&a, &b, 2.0, 0.01)).unwrap();
    let mut robot = robot_at(&m, a);
    robot.wall = Some(wall_in_front(&m, &a));
    let mut follower = TrajectoryFollower::new(&m, JointController::experiments(&m));
    follower.options.stop = follower.options.stop.with_force_max(4.0);
    let (report, log) = follower.follow_collect(&mut robot, &tr).unwrap();
    match report.stop {
        StopReason::Force { force, limit } => assert!(force > 4.0 && limit == 4.0),
        other => panic!("{other:?}"),
    }
    assert!(log.last().unwrap().position_error < 0.02);
}

#[test]
fn orientation_hold_keeps_the_tool_orientation_while_contact_pushes_the_arm() {
    let m = ArmModel::wam();
    let ik = WamIk::new(&m).unwrap();
    let a = Joints::from(Q_START);
    // Slide along the wall (y) while pressing 1 cm into it (x).
    let b = joints_moved_by(&m, &a, &Vector3::new(0.015, 0.08, 0.0));
    let tr = SampledTrajectory::new(&quintic(&a, &b, 2.0, 0.01)).unwrap();
    let run = |hold: bool| {
        let mut robot = robot_at(&m, a);
        robot.wall = Some(wall_in_front(&m, &a));
        let mut follower = TrajectoryFollower::new(&m, JointController::experiments(&m));
        if hold {
            follower.orientation_hold = Some(&ik);
        }
        let (report, log) = follower.follow_collect(&mut robot, &tr).unwrap();
        let worst = log
            .iter()
            .map(|r| {
                touchfit::math::rotation_angle_between(
                    &fk_frame(&m, &r.q).r,
                    &fk_frame(&m, &r.q_planned).r,
                )
            })
            .fold(0.0, f64::max);
        (report, log, worst)
    };
    let (report, log, worst_hold) = run(true);
    assert_eq!(report.stop, StopReason::Completed);
    assert_eq!(report.wrist_fallbacks, 0);
    assert!(log.iter().all(|r| r.wrist_from_ik == Some(true)));
    // Deviation from the planned orientation, against the same run without the hold.
    let (_, _, worst_plain) = run(false);
    eprintln!("orientation deviation: hold {worst_hold:.5} rad, plain {worst_plain:.5} rad");
    // The wrist's 1-2 N m limits yield to part of the contact moment (3.3: "to some
    // extent"), so the hold halves the deviation rather than removing it.
    assert!(
        worst_hold < 0.6 * worst_plain,
        "{worst_hold} vs {worst_plain}"
    );
}

#[test]
fn log_rows_match_the_header_and_robot_errors_surface() {
    let m = ArmModel::wam();
    let a = Joints::from(Q_START);
    let tr = SampledTrajectory::new(&[(0.0, a)]).unwrap();
    let mut robot = robot_at(&m, a);
    let mut follower = TrajectoryFollower::new(&m, JointController::experiments(&m));
    let mut rows = vec![TickRecord::csv_header()];
    let report = follower
        .follow(&mut robot, &tr, &mut |r| rows.push(r.csv_row()))
        .unwrap();
    assert_eq!(report.stop, StopReason::Completed);
    let n = rows[0].split(',').count();
    assert!(rows.iter().all(|r| r.split(',').count() == n));
    assert!(rows.last().unwrap().ends_with("completed"));

    struct Broken;
    impl Robot for Broken {
        fn period(&self) -> f64 {
            0.002
        }
        fn state(&self) -> touchfit::robot::RobotState {
            touchfit::robot::RobotState {
                time: 0.0,
                q: Joints::from(Q_START),
                qd: Joints::zeros(),
            }
        }
        fn apply_torques(
            &mut self,
            _: &Joints,
        ) -> Result<touchfit::robot::RobotState, touchfit::robot::RobotError> {
            Err(touchfit::robot::RobotError::Failure {
                time: 0.0,
                message: "e-stop".into(),
            })
        }
    }
    let err = follower.follow_collect(&mut Broken, &tr).unwrap_err();
    assert!(err.to_string().contains("e-stop"));
}

#[test]
fn an_unmodelled_payload_reads_as_its_weight_through_eq_22() {
    // The plant holds 1 kg 10 cm out along the tool z axis; the controller's gravity model
    // does not know it. Holding still, the PID carries the payload, and Eq. 22 at the
    // payload's centre of mass reads the force the arm exerts on it: +m g upwards.
    let m = ArmModel::wam();
    let q = Joints::from(Q_START);
    let com_e = Vector3::new(0.0, 0.0, 0.1);
    let armature = PidGains::from_model(&m).stabilising_armature(0.002);
    let plant = ArmDynamics::new(&m)
        .with_armature(armature)
        .with_payload(&touchfit::dynamics::Payload::point_mass(1.0, com_e));
    let mut robot = ModelRobot::new(plant, q, 0.002, 4);
    let mut follower = TrajectoryFollower::new(&m, JointController::libbarrett(&m));
    follower.options.force_point_e = com_e;
    let tr = SampledTrajectory::new(&[(0.0, q), (2.0, q)]).unwrap();
    let (report, log) = follower.follow_collect(&mut robot, &tr).unwrap();
    assert_eq!(report.stop, StopReason::Completed);
    let weight = touchfit::dynamics::STANDARD_GRAVITY;
    for r in &log[log.len() - 50..log.len() - 1] {
        let f = r.force.unwrap();
        assert!(
            (f.force - Vector3::new(0.0, 0.0, weight)).norm() < 0.02 * weight,
            "{:?}",
            f.force
        );
        assert!(f.torque.norm() < 0.02 * weight * 0.1, "{:?}", f.torque);
        // Where the com is: reduced to that point, the payload's weight has no moment.
        let p = fk_frame(&m, &r.q);
        assert!((f.point_w - (p.p + p.r * com_e)).norm() < 1e-12);
    }
    // The arm sagged a little under the extra load before the PID took it up.
    assert!(report.max_position_error > 1e-5);
}

/// The test double with a drag at the tool plate, `-c v` (N s/m, v the plate's velocity),
/// applied through `J^T` on joints 1-4: a resistance that holds the moving arm a steady distance behind
/// its plan, as joint friction does, and none at rest.
struct Dragged {
    inner: ModelRobot,
    model: ArmModel,
    c: f64,
}

impl Robot for Dragged {
    fn period(&self) -> f64 {
        self.inner.period()
    }
    fn state(&self) -> touchfit::robot::RobotState {
        self.inner.state()
    }
    fn apply_torques(
        &mut self,
        tau: &Joints,
    ) -> Result<touchfit::robot::RobotState, touchfit::robot::RobotError> {
        let s = self.inner.state();
        let jp = touchfit::kinematics::jacobian_world(&self.model, &s.q)
            .fixed_rows::<3>(0)
            .into_owned();
        let mut drag = jp.transpose() * (jp * s.qd * -self.c);
        // Through the shoulder and elbow only: an explicit damping this stiff on the wrist's
        // small inertia would be unstable at 2 ms.
        drag.fixed_rows_mut::<3>(4).fill(0.0);
        self.inner.apply_torques(&(tau + drag))
    }
}

/// Joints along a straight line of the tool plate from q by `dx`, at constant speed `v`
/// (m/s) after a 0.2 s quintic start, sampled every 10 ms.
fn line(m: &ArmModel, q: &Joints, dx: &Vector3<f64>, v: f64) -> SampledTrajectory {
    let (len, ramp) = (dx.norm(), 0.2);
    // Distance covered at time t: the ramp's quintic blend of speed, then constant speed.
    let s_at = |t: f64| {
        if t < ramp {
            let u = t / ramp;
            v * ramp * (u.powi(4) * (2.5 - 3.0 * u + u * u))
        } else {
            v * (t - ramp) + v * ramp * 0.5
        }
    };
    let end = (len - v * ramp * 0.5) / v + ramp;
    let n = (end / 0.01).ceil() as usize;
    let samples: Vec<_> = (0..=n)
        .map(|k| {
            let t = (k as f64 * 0.01).min(end);
            (t, joints_moved_by(m, q, &(dx * (s_at(t) / len).min(1.0))))
        })
        .collect();
    SampledTrajectory::new(&samples).unwrap()
}

#[test]
fn a_stall_check_lets_a_dragged_arm_go_on_and_stops_it_at_a_wall() {
    use touchfit::control::{StallCheck, StopCriteria};
    let m = ArmModel::wam();
    let a = Joints::from(Q_START);
    // 4 cm along world +x at 15 mm/s; the drag holds the plate some 1.5 mm behind.
    let tr = line(&m, &a, &Vector3::new(0.04, 0.0, 0.0), 0.015);
    let criteria = |stall: bool| StopCriteria {
        position_error_max: 0.0014,
        force_max: None,
        stall: stall.then_some(StallCheck {
            window_s: 0.3,
            max_travel_fraction: 0.6,
            error_max: 0.02,
        }),
    };
    let run = |stall: bool, wall: bool| {
        let mut inner = robot_at(&m, a);
        if wall {
            // 2 cm ahead of the start.
            let mut w = wall_in_front(&m, &a);
            w.point_w.x += 0.015;
            inner.wall = Some(w);
        }
        let mut robot = Dragged {
            inner,
            model: m.clone(),
            c: 1000.0,
        };
        let mut follower = TrajectoryFollower::new(&m, JointController::experiments(&m));
        follower.options.stop = criteria(stall);
        follower.follow_collect(&mut robot, &tr).unwrap()
    };
    // The lag is real: Eq. 32 alone stops the free move partway.
    let (plain, log) = run(false, false);
    let stop = log.iter().position(|r| r.stop.is_some()).unwrap();
    assert!(
        matches!(plain.stop, StopReason::PositionError { .. }) && log[stop].time < 1.0,
        "{:?} at {}",
        plain.stop,
        log[stop].time
    );
    // With the stall check the same move runs to its end, lagging all the way.
    let (free, log) = run(true, false);
    assert_eq!(free.stop, StopReason::Completed);
    let lag = log.iter().map(|r| r.position_error).fold(0.0, f64::max);
    eprintln!("steady lag with the drag: {:.2} mm", lag * 1e3);
    assert!(lag > 0.0014 && lag < 0.02, "{lag}");
    // And a wall stops it: the point is blocked, the error passes the threshold, it stops
    // at the wall, well before the hard limit.
    let (walled, log) = run(true, true);
    match walled.stop {
        StopReason::PositionError { error, limit } => {
            assert!(limit == 0.0014 && error < 0.01, "{error}");
        }
        other => panic!("expected a stop at the wall, got {other:?}"),
    }
    let wall_x = fk_frame(&m, &a).p.x + 0.02;
    let x_stop = fk_frame(&m, &walled.hold).p.x;
    assert!((x_stop - wall_x).abs() < 3e-3, "{x_stop} vs {wall_x}");
    assert!(log
        .iter()
        .any(|r| r.position_error > 0.0014 && r.stop.is_none()));
}
