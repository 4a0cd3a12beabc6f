//! Plant profiles (issue 12, item 1): the realistic plant is really different from the model
//! the controller uses; friction sticks below stiction and slides above it; stops hold at the
//! joint limits; the sensor reports quantised, delayed positions and a derived velocity; draws
//! are reproducible and within their ranges; bad plant files are rejected naming the field.

mod common;

use common::*;
use nalgebra::Vector3;
use touchfit::{
    control::JointController,
    kinematics::fk,
    math::{Joints, Pose, DOF},
    model::ArmModel,
    robot::Robot,
};
use touchfit_sim::{
    plant::{JointFriction, PlantSensing, REALISTIC_TOML},
    FixedPart, PartShape, PlantDraw, PlantError, PlantProfile, PlantRanges, Scene, SimRobot,
};

/// Top face of the block (world z).
const FACE_Z: f64 = -0.25;

/// The guarded-move scene of tests/guarded.rs: peg 1 cm above a block's face, then 2 cm
/// into it, held there (the arm presses with saturated torques).
fn pressing_scene() -> (Scene, Vec<Joints>) {
    let model = ArmModel::wam();
    let a = Vector3::new(0.4, 0.0, FACE_Z + 0.01 + PEG_LENGTH);
    let b = Vector3::new(0.4, 0.0, FACE_Z - 0.02 + PEG_LENGTH);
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

/// Tool-plate tracking error (true plate against the planned one, worst over the free
/// approach) and the Eq. 22 estimate's worst relative error against the simulator's contact
/// force in steady pressing.
fn tracking_and_force_errors(scene: &Scene, knots: &[Joints]) -> (f64, f64) {
    let model = scene.arm.clone();
    let mut sim = SimRobot::new(scene).unwrap();
    let mut ctl = JointController::experiments(&model);
    let log = run(&mut sim, &mut ctl, knots, 0.6, 600, None);
    let mut tracking: f64 = 0.0;
    let mut force: f64 = 0.0;
    for t in &log {
        let f_true = -t.truth.held_force_from(0);
        if f_true.norm() < 1e-9 {
            tracking = tracking.max((t.truth.x_we.translation.vector - t.p_desired).norm());
            continue;
        }
        if t.time > 0.9 {
            let f_est = touchfit::control::estimate_force(&model, &t.q, &t.tau_pid)
                .unwrap()
                .force;
            force = force.max((f_est - f_true).norm() / f_true.norm());
        }
    }
    (tracking, force)
}

#[test]
fn realistic_plant_tracks_and_estimates_worse_than_the_ideal() {
    let (ideal, knots) = pressing_scene();
    let (t_ideal, f_ideal) = tracking_and_force_errors(&ideal, &knots);
    let ranges = PlantRanges::realistic();
    for seed in [1u64, 2] {
        let mut real = ideal.clone();
        real.plant = Some(ranges.draw(seed));
        let (t_real, f_real) = tracking_and_force_errors(&real, &knots);
        println!(
            "seed {seed}: tracking {:.3} mm ideal, {:.3} mm realistic; Eq. 22 worst relative \
             error {:.1} % ideal, {:.1} % realistic",
            t_ideal * 1e3,
            t_real * 1e3,
            f_ideal * 100.0,
            f_real * 100.0
        );
        assert!(
            t_real > 2.0 * t_ideal && t_real - t_ideal > 5e-4,
            "tracking: {t_real} against {t_ideal}"
        );
        assert!(
            f_real > 1.5 * f_ideal && f_real - f_ideal > 0.05,
            "force estimate: {f_real} against {f_ideal}"
        );
    }
}

/// The arm in free space without gravity, joint friction only (static 5 N m on joints 1-6 so
/// that they hold the reaction of joint 7's torque), and `viscous7` on joint 7.
fn friction_only(static7: f64, viscous7: f64, stops: bool) -> SimRobot {
    let q0 = Joints::from([0.0, 0.6, 0.0, 1.8, 0.0, 0.7, 0.0]);
    let mut scene = Scene::wam_free(q0);
    scene.physics.gravity = 0.0;
    let mut plant = PlantDraw::nominal("friction-only");
    plant.friction = JointFriction {
        coulomb_nm: [4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 0.8 * static7],
        static_nm: [5.0, 5.0, 5.0, 5.0, 5.0, 5.0, static7],
        viscous_nms: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, viscous7],
        stribeck_velocity_rad_s: 0.01,
    };
    plant.joint_stops = stops;
    scene.plant = Some(plant);
    SimRobot::new(&scene).unwrap()
}

/// Joint 7's travel after `ticks` ticks under torque `tau7` alone.
fn travel7(sim: &mut SimRobot, tau7: f64, ticks: usize) -> f64 {
    let q_start = sim.truth().q[6];
    let mut tau = Joints::zeros();
    tau[6] = tau7;
    for _ in 0..ticks {
        sim.apply_torques(&tau).unwrap();
    }
    sim.truth().q[6] - q_start
}

#[test]
fn friction_holds_a_joint_below_stiction_and_lets_it_slide_above() {
    let fs = 0.2;
    // 0.9 of the static friction for 1 s: the joint does not move.
    let mut sim = friction_only(fs, 0.0, false);
    let held = travel7(&mut sim, 0.9 * fs, 500);
    println!("joint 7 under 0.9 Fs: moved {held:.3e} rad");
    assert!(held.abs() < 1e-6, "joint 7 crept {held} rad under 0.9 Fs");
    // The other joints (5 N m of stiction against a 0.18 N m reaction) creep: rapier solves
    // the seven coupled friction constraints with one Gauss-Seidel sweep per step
    // (`solver_iterations` 1), which leaves each a residual velocity through the mass
    // matrix's coupling (measured: joint 5 moved 13 mrad in this second, 3.4 mrad with 4
    // iterations, 0.8 mrad with 16). Bounded here so that a change shows.
    let q = sim.truth().q;
    let q0 = Joints::from([0.0, 0.6, 0.0, 1.8, 0.0, 0.7, 0.0]);
    assert!((q - q0).norm() < 0.03, "{q:?}");
    // 1.2 of the static friction: it breaks away and slides (Coulomb 0.8 Fs behind it, so
    // it accelerates at about 0.4 Fs over the joint's inertia, some 1.4 rad in 0.2 s).
    let mut sim = friction_only(fs, 0.0, false);
    let slid = travel7(&mut sim, 1.2 * fs, 100);
    println!("joint 7 under 1.2 Fs: moved {slid:.3} rad in 0.2 s");
    assert!(slid > 0.05, "joint 7 moved only {slid} rad under 1.2 Fs");
    // Without friction the same 0.9 Fs moves it: the hold above was the friction's.
    let mut scene = Scene::wam_free(q0);
    scene.physics.gravity = 0.0;
    let mut sim = SimRobot::new(&scene).unwrap();
    assert!(travel7(&mut sim, 0.9 * fs, 100) > 0.05);
}

#[test]
fn joint_stops_hold_at_the_limit_and_are_reported() {
    let wam = ArmModel::wam();
    let max7 = wam.joint_max[6];
    // Joint 7 driven at 0.5 N m (2.5x its static friction, viscous 0.1 N m s/rad: about
    // 3.4 rad/s at most, a WAM-like speed) from 0 towards its 2.2 rad limit.
    let mut free = friction_only(0.2, 0.1, false);
    let beyond = travel7(&mut free, 0.5, 1500);
    assert!(
        beyond > max7 + 0.1,
        "without stops joint 7 reached {beyond}"
    );
    assert!(free.joint_stop_hits().is_empty());
    let mut stopped = friction_only(0.2, 0.1, true);
    let mut worst: f64 = 0.0;
    let mut tau = Joints::zeros();
    tau[6] = 0.5;
    for _ in 0..1500 {
        stopped.apply_torques(&tau).unwrap();
        worst = worst.max(stopped.truth().q[6]);
    }
    let hits = stopped.joint_stop_hits();
    println!(
        "joint 7 at most {:.5} rad against the {max7} stop; hits {hits:?}",
        worst
    );
    // The stop engages once the joint has passed the limit (rapier's limit constraint), so
    // it may overshoot by one step's travel (3.4 rad/s * 2 ms = 7 mrad) before it is pushed
    // back.
    assert!(worst < max7 + 1e-2, "joint 7 went to {worst} past {max7}");
    assert!((stopped.truth().q[6] - max7).abs() < 2e-3);
    assert_eq!(hits.len(), 1, "{hits:?}");
    assert_eq!((hits[0].joint, hits[0].upper), (7, true));
    assert!(hits[0].time > 0.1 && hits[0].time < 3.0);
}

#[test]
fn the_plants_bodies_follow_its_own_dh_table_and_grasp() {
    let (mut scene, _) = pressing_scene();
    let d = PlantRanges::realistic().draw(5);
    scene.plant = Some(d.clone());
    let sim = SimRobot::new(&scene).unwrap();
    let t = sim.truth();
    let physical = d.physical_arm(&scene.arm);
    let x_true = fk(&physical, &t.q);
    let x_nominal = fk(&scene.arm, &t.q);
    let err = (x_true.inverse() * t.x_we).translation.vector.norm();
    assert!(err < 1e-9, "plant tool plate off its DH table by {err}");
    // Against the nominal model the tool plate is off by millimetres, not nanometres.
    let off = (x_nominal.translation.vector - t.x_we.translation.vector).norm();
    println!("nominal FK off the true tool plate by {:.3} mm", off * 1e3);
    assert!(off > 2e-4 && off < 2e-2, "{off}");
    let x_ea = d.physical_x_ea(&scene.held.as_ref().unwrap().x_ea);
    let x_wa = t.x_wa.unwrap();
    assert!((x_wa.translation.vector - (t.x_we * x_ea).translation.vector).norm() < 1e-12);
    // The controller's model is the nominal one.
    assert_eq!(sim.model(), &scene.arm);
}

#[test]
fn the_sensor_reports_delayed_motor_counts_and_a_derived_velocity() {
    let q0 = Joints::from([0.0, 0.6, 0.0, 1.8, 0.0, 0.7, 0.0]);
    let mut scene = Scene::wam_free(q0);
    let s = PlantRanges::realistic().sensing;
    let sensing = PlantSensing::new(
        s.encoder_counts_per_motor_rev,
        s.j2mp,
        s.latency_ticks,
        s.velocity_low_pass_rad_s,
    );
    let mut plant = PlantDraw::nominal("sensing-only");
    plant.sensing = Some(sensing.clone());
    scene.plant = Some(plant);
    let mut sim = SimRobot::new(&scene).unwrap();
    let j2mp = nalgebra::SMatrix::<f64, DOF, DOF>::from_fn(|r, c| s.j2mp[r][c]);
    let count = std::f64::consts::TAU / 4096.0;
    // Unsupported, the arm falls: every reading is whole motor counts of the true position
    // one tick before, and the velocity is not the simulator's.
    let mut previous_true = sim.truth().q;
    let mut velocity_gap: f64 = 0.0;
    for _ in 0..100 {
        let st = sim.apply_torques(&Joints::zeros()).unwrap();
        let motors = j2mp * st.q;
        for m in motors.iter() {
            let n = m / count;
            assert!((n - n.round()).abs() < 1e-6, "not whole counts: {n}");
        }
        for i in 0..DOF {
            assert!(
                (st.q[i] - previous_true[i]).abs() <= sensing.encoder_step_rad[i] + 1e-12,
                "joint {} reads {} for a true {} one tick before",
                i + 1,
                st.q[i],
                previous_true[i]
            );
        }
        let t = sim.truth();
        velocity_gap = velocity_gap.max((st.qd - t.qd).norm());
        previous_true = t.q;
    }
    assert!(sim.truth().qd.norm() > 0.5, "the arm did not fall");
    assert!(velocity_gap > 0.05, "sensed velocity equals the true one");
}

#[test]
fn draws_are_reproducible_and_within_their_ranges() {
    let r = PlantRanges::realistic();
    assert_eq!(r.draw(7), r.draw(7));
    assert_ne!(r.draw(7), r.draw(8));
    let profile = PlantProfile::Realistic(Box::new(r.clone()));
    assert_eq!(profile.draw(7), Some(r.draw(7)));
    let d = &r.dynamics;
    let k = &r.kinematics;
    let f = &r.friction;
    let within = |v: f64, lo: f64, hi: f64| v >= lo && v <= hi;
    for seed in 0..50u64 {
        let p = r.draw(seed);
        assert_eq!(p.seed, seed);
        assert_eq!(p.profile, "realistic");
        assert!(p.joint_stops && p.sensing.is_some());
        for i in 0..DOF {
            let m = d.link_mass_rel;
            assert!(within(p.link_mass_scale[i], 1.0 - m, 1.0 + m));
            let c = d.link_inertia_rel;
            assert!(within(p.link_inertia_scale[i], 1.0 - c, 1.0 + c));
            assert!(p.link_com_offset_m[i]
                .iter()
                .all(|v| v.abs() <= d.link_com_m));
            assert!(p.dh_a_delta_m[i].abs() <= k.dh_length_m);
            assert!(p.dh_d_delta_m[i].abs() <= k.dh_length_m);
            let ang = k.dh_angle_deg.to_radians();
            assert!(p.dh_alpha_delta_rad[i].abs() <= ang);
            assert!(p.dh_theta_offset_rad[i].abs() <= ang);
            let fr = &p.friction;
            assert!(within(
                fr.coulomb_nm[i],
                f.coulomb_nm[i][0],
                f.coulomb_nm[i][1]
            ));
            assert!(within(
                fr.viscous_nms[i],
                f.viscous_nms[i][0],
                f.viscous_nms[i][1]
            ));
            let ratio = fr.static_nm[i] / fr.coulomb_nm[i];
            assert!(within(
                ratio,
                f.stiction_ratio[0] - 1e-12,
                f.stiction_ratio[1] + 1e-12
            ));
        }
        let hm = d.held_mass_rel;
        assert!(within(p.held_mass_scale, 1.0 - hm, 1.0 + hm));
        assert!(p.held_com_offset_m.iter().all(|v| v.abs() <= d.held_com_m));
        assert!(p.grasp_offset_m.iter().all(|v| v.abs() <= k.grasp_m));
        assert!(p
            .grasp_rotation_rad
            .iter()
            .all(|v| v.abs() <= k.grasp_deg.to_radians()));
    }
    // A draw survives report.json.
    let p = r.draw(3);
    let back: PlantDraw = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(back.seed, 3);
    assert!((back.link_mass_scale[2] - p.link_mass_scale[2]).abs() < 1e-15);
}

#[test]
fn plant_files_with_unknown_keys_or_negative_ranges_are_rejected_naming_the_field() {
    let unknown =
        REALISTIC_TOML.replace("link_com_m = 0.005", "link_com_m = 0.005\nlink_colour = 3");
    match PlantRanges::from_toml_str(&unknown, "bad.toml") {
        Err(PlantError::Parse { origin, message }) => {
            assert_eq!(origin, "bad.toml");
            assert!(message.contains("link_colour"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
    let negative = REALISTIC_TOML.replace("link_com_m = 0.005", "link_com_m = -0.005");
    match PlantRanges::from_toml_str(&negative, "neg.toml") {
        Err(e @ PlantError::Invalid { .. }) => {
            let text = e.to_string();
            assert!(text.contains("dynamics.link_com_m"), "{text}");
            assert!(text.contains("neg.toml"), "{text}");
        }
        other => panic!("expected an invalid-field error, got {other:?}"),
    }
    let reversed = REALISTIC_TOML.replace("[0.3, 0.75], [0.3, 0.75]", "[0.3, -0.75], [0.3, 0.75]");
    match PlantRanges::from_toml_str(&reversed, "rev.toml") {
        Err(PlantError::Invalid { field, .. }) => assert_eq!(field, "friction.coulomb_nm[2]"),
        other => panic!("expected an invalid-field error, got {other:?}"),
    }
    assert!(PlantRanges::from_toml_str(REALISTIC_TOML, "ok.toml").is_ok());
}
