//! The simulated arm is the model: its link frames match forward kinematics, and its free
//! motion matches the model's own dynamics (RNEA forward dynamics of the control library),
//! so the back-drivability seen in the other tests is the model's, not an artefact.

use touchfit::{
    dynamics::ArmDynamics,
    kinematics::fk_all,
    math::{Joints, DOF},
    robot::Robot,
};
use touchfit_sim::{Scene, SimRobot};

fn q_test() -> Joints {
    Joints::from([0.3, 0.7, -0.4, 1.6, 0.5, -0.6, 0.8])
}

#[test]
fn link_frames_match_forward_kinematics() {
    let mut scene = Scene::wam_free(q_test());
    scene.sensor.quantum = 0.0;
    let sim = SimRobot::new(&scene).unwrap();
    let t = sim.truth();
    let frames = fk_all(&scene.arm, &q_test());
    for i in 0..DOF {
        let d = (t.link_poses[i].to_homogeneous() - frames[i].to_homogeneous()).norm();
        assert!(d < 1e-12, "link {} off by {d}", i + 1);
    }
    assert!((t.q - q_test()).norm() < 1e-15);
    assert_eq!(sim.state().q, q_test());
}

#[test]
fn free_motion_matches_the_model_dynamics() {
    // From rest, under torques tau, the first tick's velocity change is dt * M^-1 (tau - g).
    let mut scene = Scene::wam_free(q_test());
    scene.sensor.quantum = 0.0;
    scene.physics.substeps = 4;
    let model = scene.arm.clone();
    let dynamics = ArmDynamics::new(&model);
    let tau = Joints::from([1.0, -2.0, 0.5, 1.0, 0.1, -0.2, 0.05]);
    let mut sim = SimRobot::new(&scene).unwrap();
    // The simulator adds reflected motor inertia (armature) to the mass matrix's diagonal.
    let m = touchfit::dynamics::mass_matrix(&dynamics, &q_test())
        + touchfit::dynamics::JointMatrix::from_diagonal(&scene.armature);
    let qdd = m
        .lu()
        .solve(&(tau - touchfit::dynamics::gravity_torques(&dynamics, &q_test())))
        .unwrap();
    sim.apply_torques(&tau).unwrap();
    let qd = sim.truth().qd;
    let expected = qdd * sim.period();
    // Also without armature, against the library's own forward dynamics.
    let mut bare = scene.clone();
    bare.armature = Joints::zeros();
    let mut sim_bare = SimRobot::new(&bare).unwrap();
    sim_bare.apply_torques(&tau).unwrap();
    let qdd_bare =
        touchfit::dynamics::forward_dynamics(&dynamics, &q_test(), &Joints::zeros(), &tau).unwrap();
    let qd_bare = sim_bare.truth().qd;
    for i in 0..DOF {
        let e = qdd_bare[i] * sim.period();
        assert!(
            (qd_bare[i] - e).abs() < 0.02 * (qdd_bare * sim.period()).amax() + 1e-6,
            "no armature, joint {}: sim {} model {e}",
            i + 1,
            qd_bare[i]
        );
    }
    for i in 0..DOF {
        let err = (qd[i] - expected[i]).abs();
        assert!(
            err < 0.02 * expected.amax() + 1e-6,
            "joint {}: sim {} model {}",
            i + 1,
            qd[i],
            expected[i]
        );
    }
}

#[test]
fn gravity_compensation_holds_the_arm_still() {
    // Torque = the model's gravity: the arm stays put (to the integration error); no torque:
    // it falls. This proves gravity acts and the torque path is a true generalised force.
    let mut scene = Scene::wam_free(q_test());
    scene.sensor.quantum = 0.0;
    let model = scene.arm.clone();
    let dynamics = ArmDynamics::new(&model);
    let mut held = SimRobot::new(&scene).unwrap();
    let mut fall = SimRobot::new(&scene).unwrap();
    for _ in 0..100 {
        let g = touchfit::dynamics::gravity_torques(&dynamics, &held.truth().q);
        held.apply_torques(&g).unwrap();
        fall.apply_torques(&Joints::zeros()).unwrap();
    }
    let drift = (held.truth().q - q_test()).amax();
    let fell = (fall.truth().q - q_test()).amax();
    assert!(drift < 1e-3, "held arm drifted {drift} rad in 0.2 s");
    assert!(
        fell > 0.05,
        "unsupported arm moved only {fell} rad in 0.2 s"
    );
}
