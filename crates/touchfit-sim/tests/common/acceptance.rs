//! The simulator's acceptance checks, written once for any engine's world: `make` builds the
//! world of a scene (the rapier backend's tests pass `SimRobot`, the MuJoCo crate's tests
//! pass `MujocoRobot`), so both engines are held to the same bounds.

use super::*;
use touchfit::{control::JointController, kinematics::fk};
use touchfit_sim::{FixedPart, PartShape, Scene, SimWorld};

/// Builds an engine's world of a scene.
pub type Make = fn(&Scene) -> Box<dyn SimWorld>;

/// Top face of the block of the contact checks (world z).
pub const FACE_Z: f64 = -0.25;

/// The free-space move: lateral, with a rise; q6 stays near 0.5 rad, away from the wrist
/// singularity.
pub fn free_space_setup() -> (Scene, Vec<touchfit::math::Joints>) {
    let model = touchfit::model::ArmModel::wam();
    // Lateral, with a rise: q6 stays near 0.5 rad, away from the wrist singularity.
    let a = Vector3::new(0.4, -0.08, -0.15);
    let b = Vector3::new(0.4, 0.08, -0.12);
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let knots = line_knots(&model, a, b, 0.002, &q0);
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(peg());
    (scene, knots)
}

/// With the model's gravity compensation and the libbarrett gains, a joint trajectory is
/// tracked to within 1 mm at the tool plate.
pub fn tracks_a_trajectory_within_a_millimetre(make: Make) {
    let (scene, knots) = free_space_setup();
    let model = scene.arm.clone();
    let mut sim = make(&scene);
    let mut ctl = JointController::libbarrett(&model);
    // 15 cm in 1.5 s (10 cm/s), then 0.2 s of hold.
    let log = run_world(sim.as_mut(), &model, &mut ctl, &knots, 1.5, 850, None);
    let mut worst: f64 = 0.0;
    for t in &log {
        let (q_des, _) = sample(&knots, 1.5, t.truth.time);
        let e = (fk(&model, &q_des).translation.vector - t.truth.x_we.translation.vector).norm();
        worst = worst.max(e);
    }
    println!(
        "free-space tracking: worst tool-plate error {:.3} mm",
        worst * 1e3
    );
    assert!(worst < 1e-3, "worst tracking error {worst} m");
    assert!(
        log.iter().all(|t| t.truth.contacts.is_empty()),
        "free space touched something"
    );
}

/// With the compensation off the arm sags, which proves the simulated gravity is real.
pub fn without_gravity_compensation_the_arm_sags(make: Make) {
    let (scene, knots) = free_space_setup();
    let model = scene.arm.clone();
    let mut with = make(&scene);
    let mut without = make(&scene);
    let mut ctl_with = JointController::libbarrett(&model);
    let mut ctl_without = JointController::libbarrett(&model);
    ctl_without.gravity_model = None;
    // Hold the start for 0.5 s.
    let hold = &knots[..1];
    let a = run_world(with.as_mut(), &model, &mut ctl_with, hold, 0.0, 250, None);
    let b = run_world(
        without.as_mut(),
        &model,
        &mut ctl_without,
        hold,
        0.0,
        250,
        None,
    );
    let z0 = fk(&model, &knots[0]).translation.z;
    let sag_with = z0 - a.last().unwrap().truth.x_we.translation.z;
    let sag_without = z0 - b.last().unwrap().truth.x_we.translation.z;
    println!(
        "sag after 0.5 s: {:.3} mm compensated, {:.3} mm uncompensated",
        sag_with * 1e3,
        sag_without * 1e3
    );
    assert!(sag_with.abs() < 2e-4, "compensated arm moved {sag_with} m");
    assert!(
        sag_without > 2e-3,
        "uncompensated arm sagged only {sag_without} m"
    );
}

/// The peg's tip 1 cm above a block's top face, then straight down to `depth_into_face`
/// below it.
pub fn scene_and_path(depth_into_face: f64) -> (Scene, Vec<touchfit::math::Joints>) {
    let model = touchfit::model::ArmModel::wam();
    // Peg tip 1 cm above the face, then straight down to `depth_into_face` below it.
    let a = Vector3::new(0.4, 0.0, FACE_Z + 0.01 + PEG_LENGTH);
    let b = Vector3::new(0.4, 0.0, FACE_Z - depth_into_face + PEG_LENGTH);
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let knots = line_knots(&model, a, b, 0.001, &q0);
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(peg());
    scene.parts.push(FixedPart {
        name: "block".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.1, 0.15, 0.05],
        },
        x_wb: Pose::translation(0.4, 0.0, FACE_Z - 0.05),
    });
    (scene, knots)
}

/// A guarded move into a fixed block stops on contact by the Eq. 32 criterion.
pub fn guarded_move_stops_on_contact(make: Make) {
    // Planned 4 cm past the face: Eq. 32 (2 cm) must fire once the commanded point is about
    // 2 cm inside, with the peg resting on the face.
    let (scene, knots) = scene_and_path(0.04);
    let model = scene.arm.clone();
    let mut sim = make(&scene);
    let mut ctl = JointController::experiments(&model);
    let err_max = model.control.position_error_max_m;
    let log = run_world(
        sim.as_mut(),
        &model,
        &mut ctl,
        &knots,
        1.0,
        700,
        Some(err_max),
    );
    let stop = log
        .iter()
        .position(|t| t.stopped)
        .expect("Eq. 32 never fired");
    let tip = |t: &Tick| t.truth.x_we.translation.z - PEG_LENGTH;
    let desired_depth = FACE_Z - (log[stop].p_desired.z - PEG_LENGTH);
    println!(
        "stopped at t = {:.3} s, tip {:.3} mm from the face, commanded point {:.2} mm inside",
        log[stop].time,
        (tip(&log[stop]) - FACE_Z) * 1e3,
        desired_depth * 1e3
    );
    assert!((tip(&log[stop]) - FACE_Z).abs() < 5e-4);
    assert!((desired_depth - err_max).abs() < 2e-3, "{desired_depth}");
    // Holding afterwards, the peg stays on the face.
    for t in &log[stop..] {
        assert!(
            (tip(t) - FACE_Z).abs() < 1e-3,
            "tip left the face: {}",
            tip(t)
        );
    }
    assert!(log.iter().all(|t| !t.truth.links_in_contact()));
}

/// Pressing on the block, the contact force stays below what the saturated joint torques can
/// hold through J^T, and the Eq. 22 estimate from the commanded PID torques agrees with it
/// within 20 %.
pub fn pressing_force_is_bounded_and_estimated(make: Make) {
    // Planned 2 cm into the block and held there: the arm presses with saturated torques.
    let (scene, knots) = scene_and_path(0.02);
    let model = scene.arm.clone();
    let mut sim = make(&scene);
    let mut ctl = JointController::experiments(&model);
    let torque_limits = ctl.pid.torque_limits;
    let log = run_world(sim.as_mut(), &model, &mut ctl, &knots, 0.6, 600, None);
    let mut worst_ratio: f64 = 0.0;
    let mut worst_bound_use: f64 = 0.0;
    let mut steady = 0;
    for t in &log {
        let f_true = -t.truth.held_force_from(0); // the arm's push on the block
        if f_true.norm() < 1e-9 {
            continue;
        }
        let bound = force_bound(&model, &t.q, &torque_limits);
        // In steady contact (arm at rest), the equilibrium bound must hold.
        if t.truth.qd.norm() < 1e-3 {
            worst_bound_use = worst_bound_use.max(f_true.norm() / bound);
        }
        if t.time > 0.9 {
            steady += 1;
            // The library's Eq. 22 (QR), cross-checked against an SVD solve.
            let f_est = touchfit::control::estimate_force(&model, &t.q, &t.tau_pid)
                .unwrap()
                .force;
            let w = force_estimate(&model, &t.q, &t.tau_pid);
            assert!((Vector3::new(w[0], w[1], w[2]) - f_est).norm() < 1e-6 * (1.0 + f_est.norm()));
            worst_ratio = worst_ratio.max((f_est - f_true).norm() / f_true.norm());
        }
    }
    let last = log.last().unwrap();
    let f_last = -last.truth.held_force_from(0);
    let w = force_estimate(&model, &last.q, &last.tau_pid);
    println!(
        "steady contact: true force {:.2?} N, Eq. 22 estimate {:.2?} N, bound {:.2} N; \
         worst relative error {:.1} %, worst force/bound {:.2}",
        f_last.as_slice(),
        &w.as_slice()[..3],
        force_bound(&model, &last.q, &torque_limits),
        worst_ratio * 100.0,
        worst_bound_use
    );
    assert!(steady > 100, "contact was not steady: {steady} ticks");
    assert!(f_last.z < -1.0, "the arm does not press down: {f_last:?}");
    assert!(
        worst_bound_use <= 1.0,
        "force exceeded the saturation bound: {worst_bound_use}"
    );
    assert!(
        worst_ratio < 0.2,
        "Eq. 22 estimate off by {:.1} %",
        worst_ratio * 100.0
    );
}

/// The simulator's own contact points of the peg with the block lie on its face (within
/// 0.1 mm), with upward normals.
fn assert_contacts_on_the_face(t: &Tick) {
    for c in t.truth.held_contacts_with(0) {
        assert!(
            (c.point_w.z - FACE_Z).abs() < 1e-4,
            "truth point {:?}",
            c.point_w
        );
        assert!(c.normal_w.z > 0.99, "truth normal {:?}", c.normal_w);
    }
}

/// The compliant slide's run: the tip 1 mm above the face at y = -6 cm, planned down to 1 cm
/// below the face, then 12 cm along y, in 2 s, then held (2.1 s in all).
fn slide_run(make: Make) -> (Scene, Vec<Tick>) {
    let model = touchfit::model::ArmModel::wam();
    let a = Vector3::new(0.4, -0.06, FACE_Z + 0.001 + PEG_LENGTH);
    let b = Vector3::new(0.4, -0.06, FACE_Z - 0.01 + PEG_LENGTH);
    let c = Vector3::new(0.4, 0.06, FACE_Z - 0.01 + PEG_LENGTH);
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let mut knots = line_knots(&model, a, b, 0.001, &q0);
    let last = *knots.last().unwrap();
    knots.extend(line_knots(&model, b, c, 0.001, &last).into_iter().skip(1));
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(peg());
    scene.parts.push(FixedPart {
        name: "block".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.1, 0.15, 0.05],
        },
        x_wb: Pose::translation(0.4, 0.0, FACE_Z - 0.05),
    });
    let mut sim = make(&scene);
    let mut ctl = JointController::experiments(&model);
    let log = run_world(sim.as_mut(), &model, &mut ctl, &knots, 2.0, 1050, None);
    (scene, log)
}

/// The check of the compliant slide, on every tick from the peg's first contact with
/// the face to the end of the planned motion, a stretch of more than 8 cm along the face: the
/// contact point computed from the sensed joints and the nominal geometry lies within 0.5 mm of
/// the true face, and so does the peg's true lowest point (it stays on the face); the
/// simulator's own contact points lie on the face with upward normals, and no link touches.
/// Unlike [`slides_along_a_face_keeping_contact`] it does not ask the engine for a contact on
/// every tick nor for the Coulomb ratio (MuJoCo's peg hops 0.06 mm along the face: see
/// docs/engines.md).
pub fn slides_along_a_face_with_the_sensed_contact_point_on_it(make: Make) {
    let (_, log) = slide_run(make);
    let model = touchfit::model::ArmModel::wam();
    let first = log
        .iter()
        .position(|t| t.truth.held_contacts_with(0).next().is_some())
        .expect("the peg never touched the face");
    let end = log
        .iter()
        .rposition(|t| t.time <= 2.0)
        .expect("the motion's ticks");
    let span = &log[first..=end];
    let travel = span[span.len() - 1].truth.x_we.translation.y - span[0].truth.x_we.translation.y;
    let (mut sensed_worst, mut true_worst, mut touching): (f64, f64, usize) = (0.0, 0.0, 0);
    for t in span {
        let sensed = peg_support(&fk(&model, &t.q), &-Vector3::z());
        sensed_worst = sensed_worst.max((sensed.z - FACE_Z).abs());
        let lowest = peg_support(&t.truth.x_we, &-Vector3::z());
        true_worst = true_worst.max((lowest.z - FACE_Z).abs());
        assert_contacts_on_the_face(t);
        touching += usize::from(t.truth.held_contacts_with(0).next().is_some());
        assert!(
            !t.truth.links_in_contact(),
            "a link touched at {} s",
            t.time
        );
    }
    println!(
        "slide: {:.1} mm from the first contact to the end of the motion ({} ticks, {touching} \
         with contact); worst sensed contact point off the face {:.3} mm, worst true lowest \
         point {:.3} mm",
        travel * 1e3,
        span.len(),
        sensed_worst * 1e3,
        true_worst * 1e3
    );
    assert!(travel > 0.08, "the slide covered only {travel} m");
    assert!(
        sensed_worst < 5e-4,
        "sensed contact point {sensed_worst} m off the face"
    );
    assert!(
        true_worst < 5e-4,
        "the peg's lowest point {true_worst} m off the face"
    );
}

/// A move planned to penetrate a face by 1 cm slides along it, keeping contact over 8 cm;
/// the contact point computed from the *sensed* joints lies on the true face within 0.5 mm
/// throughout, and the friction ratio while sliding is the scene's.
pub fn slides_along_a_face_keeping_contact(make: Make) {
    let (scene, log) = slide_run(make);
    let model = touchfit::model::ArmModel::wam();

    // The longest stretch of consecutive ticks in contact, and the slide length within it.
    let mut best = (0usize, 0usize);
    let mut start = None;
    for (k, t) in log.iter().enumerate() {
        let touching = t.truth.held_contacts_with(0).next().is_some();
        match (touching, start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                if k - s > best.1 - best.0 {
                    best = (s, k);
                }
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        if log.len() - s > best.1 - best.0 {
            best = (s, log.len());
        }
    }
    let (s, e) = best;
    let slide = log[e - 1].truth.x_we.translation.y - log[s].truth.x_we.translation.y;
    let mut worst: f64 = 0.0;
    for t in &log[s..e] {
        // Contact point from sensed joints and the nominal face normal only.
        let x_we = fk(&model, &t.q);
        let p = peg_support(&x_we, &-Vector3::z());
        worst = worst.max((p.z - FACE_Z).abs());
        assert_contacts_on_the_face(t);
    }
    // Coulomb friction while sliding: the block's force on the peg opposes the motion (+y)
    // and is mu = 0.3 times the normal force.
    let mut ratios = Vec::new();
    for w in log[s..e].windows(2) {
        let v = (w[1].truth.x_we.translation.y - w[0].truth.x_we.translation.y) / 0.002;
        if v > 0.02 {
            let f = w[1].truth.held_force_from(0);
            assert!(f.y < 0.0, "friction does not oppose sliding: {f:?}");
            ratios.push(-f.y / f.z);
        }
    }
    ratios.sort_by(f64::total_cmp);
    let mu = ratios[ratios.len() / 2];
    println!(
        "sliding friction ratio (median over {} ticks): {mu:.3}",
        ratios.len()
    );
    let tilt = log[s..e]
        .iter()
        .map(|t| (t.truth.x_we.rotation * Vector3::z()).angle(&-Vector3::z()))
        .fold(0.0, f64::max);
    println!(
        "slide: contact kept over {:.1} mm ({} ticks); worst sensed contact point off the face \
         {:.3} mm; worst peg tilt {:.2} deg",
        slide * 1e3,
        e - s,
        worst * 1e3,
        tilt.to_degrees()
    );
    assert!(slide > 0.08, "contact kept over only {slide} m");
    assert!(worst < 5e-4, "sensed contact point {worst} m off the face");
    assert!(log.iter().all(|t| !t.truth.links_in_contact()));
    assert!((mu - scene.friction).abs() < 0.03, "{mu}");
}

/// A world forked in the middle of a slide on a face (the realistic plant of seed 3: joint
/// friction, stops, motor encoders with noise) goes on bit for bit as the original: the
/// same torques give the same sensed joints, the same true joints, pose and contact forces
/// on every tick, and an unforked world run through the same ticks agrees with both (the
/// fork copies the state, it does not share it).
pub fn a_forked_world_goes_on_exactly_as_the_original(make: Make) {
    let model = touchfit::model::ArmModel::wam();
    let a = Vector3::new(0.4, -0.03, FACE_Z + 0.001 + PEG_LENGTH);
    let b = Vector3::new(0.4, 0.03, FACE_Z - 0.01 + PEG_LENGTH);
    let q0 = ik(&model, &tool_down(a), &reference_posture());
    let knots = line_knots(&model, a, b, 0.001, &q0);
    let mut scene = Scene::wam_free(q0);
    scene.held = Some(peg());
    scene.plant = touchfit_sim::PlantProfile::realistic().draw(3);
    scene.parts.push(FixedPart {
        name: "block".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.1, 0.15, 0.05],
        },
        x_wb: Pose::translation(0.4, 0.0, FACE_Z - 0.05),
    });
    let (fork_at, ticks) = (250, 500);
    let mut original = make(&scene);
    let mut unforked = make(&scene);
    let mut forked: Option<Box<dyn SimWorld>> = None;
    let mut ctl = JointController::experiments(&model);
    let dt = original.period();
    let mut state = original.state();
    let bits = |w: &dyn SimWorld| -> Vec<u64> {
        let s = w.state();
        let t = w.truth();
        s.q.iter()
            .chain(s.qd.iter())
            .chain(t.q.iter())
            .chain(t.x_we.translation.vector.iter())
            .chain(t.x_we.rotation.coords.iter())
            .copied()
            .chain(t.contacts.iter().flat_map(|c| {
                c.force_on_arm
                    .iter()
                    .chain(c.point_w.iter())
                    .copied()
                    .collect::<Vec<_>>()
            }))
            .chain(std::iter::once(s.time))
            .map(f64::to_bits)
            .collect()
    };
    let mut in_contact_after_fork = 0;
    for k in 0..ticks {
        if k == fork_at {
            let f = original.fork();
            assert_eq!(
                bits(f.as_ref()),
                bits(original.as_ref()),
                "the fork is not a copy"
            );
            assert!(
                original.truth().held_contacts_with(0).next().is_some(),
                "the fork is meant to be taken in contact"
            );
            forked = Some(f);
        }
        let (q_d, qd_d) = sample(&knots, 0.8, state.time);
        let cmd = ctl.update(dt, &q_d, &qd_d, &state.q, &state.qd);
        state = original.apply_torques(&cmd.total).unwrap();
        unforked.apply_torques(&cmd.total).unwrap();
        assert_eq!(
            bits(unforked.as_ref()),
            bits(original.as_ref()),
            "tick {k}: not deterministic"
        );
        if let Some(f) = forked.as_mut() {
            f.apply_torques(&cmd.total).unwrap();
            assert_eq!(
                bits(f.as_ref()),
                bits(original.as_ref()),
                "tick {k}: the fork parted"
            );
            if original.truth().held_contacts_with(0).next().is_some() {
                in_contact_after_fork += 1;
            }
        }
    }
    assert!(
        in_contact_after_fork > 100,
        "only {in_contact_after_fork} ticks in contact after the fork"
    );
    // Stepping the fork on its own leaves the original where it was; the fork's joints move.
    let f = forked.as_mut().unwrap();
    let before = bits(original.as_ref());
    let qd_before = original.truth().qd;
    f.apply_torques(&Joints::from([0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
        .unwrap();
    assert_eq!(bits(original.as_ref()), before);
    assert_ne!(f.truth().qd, qd_before, "the fork's step did not move it");
}
