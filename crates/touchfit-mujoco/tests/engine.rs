//! The MuJoCo engine against independent truths and against the rapier backend: link poses
//! from the DH forward kinematics, gravity torques from touchfit's RNEA, a contact force from
//! static equilibrium, joint stiction from the plant's figures, and the same scene in both
//! engines coming to rest at the same contact. Needs `--features engine` (and
//! scripts/setup-mujoco.sh).
#![cfg(feature = "engine")]

use nalgebra::{Vector3, Vector6};
use touchfit::dynamics::{gravity_torques, ArmDynamics};
use touchfit::kinematics::{fk, fk_all, jacobian_world_at};
use touchfit::math::{Joints, Pose, DOF};
use touchfit::robot::Robot;
use touchfit_mujoco::MujocoRobot;
use touchfit_sim::{
    FixedPart, HeldPart, Obstacle, PartShape, PlantProfile, Scene, SimRobot, SimTruth,
};

const Q0: [f64; 7] = [0.0, 0.6, 0.0, 1.8, 0.0, 0.7, 0.0];

fn joints(v: [f64; 7]) -> Joints {
    Joints::from(v)
}

#[test]
fn link_poses_are_the_dh_forward_kinematics() {
    let mut s: u64 = 11;
    for _ in 0..20 {
        let q = Joints::from_fn(|_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 3.0 - 1.5
        });
        let sim = MujocoRobot::new(&Scene::wam_free(q)).unwrap();
        let t = sim.truth();
        let want = fk_all(&Scene::wam_free(q).arm, &q);
        for i in 0..DOF {
            let d = (t.link_poses[i].translation.vector - want[i].translation.vector).norm();
            let a = t.link_poses[i].rotation.angle_to(&want[i].rotation);
            assert!(d < 1e-9 && a < 1e-9, "link {}: {d} m {a} rad", i + 1);
        }
        assert!((t.q - q).norm() < 1e-15);
    }
}

/// Runs `ticks` control periods under `tau(q_true)`.
fn hold(sim: &mut MujocoRobot, ticks: usize, tau: impl Fn(&Joints) -> Joints) {
    for _ in 0..ticks {
        let q = sim.truth().q;
        sim.apply_torques(&tau(&q)).unwrap();
    }
}

#[test]
fn the_models_gravity_torques_hold_the_arm_still() {
    let scene = Scene::wam_free(joints(Q0));
    let dynamics = ArmDynamics::new(&scene.arm).with_gravity(Vector3::new(0.0, 0.0, -9.81));
    let mut sim = MujocoRobot::new(&scene).unwrap();
    hold(&mut sim, 500, |q| gravity_torques(&dynamics, q));
    let drift = (sim.truth().q - joints(Q0)).norm();
    assert!(drift < 1e-6, "compensated: drifted {drift} rad in 1 s");
    let mut fall = MujocoRobot::new(&scene).unwrap();
    hold(&mut fall, 100, |_| Joints::zeros());
    let d = (fall.truth().q - joints(Q0)).norm();
    assert!(d > 1e-2, "uncompensated: moved only {d} rad in 0.2 s");
}

/// The WAM at Q0 holding a 2 cm ball 10 cm out from the tool plate, a block (a convex hull)
/// with its top `gap` below the ball.
fn ball_over_block(gap: f64) -> Scene {
    let mut scene = Scene::wam_free(joints(Q0));
    let x_ea = Pose::translation(0.0, 0.0, 0.1);
    scene.held = Some(HeldPart {
        name: "ball".into(),
        shape: PartShape::Ball { radius: 0.02 },
        x_ea,
        mass: 0.0,
    });
    let c = (fk(&scene.arm, &joints(Q0)) * x_ea).translation.vector;
    let top = c.z - 0.02 - gap;
    let mut points = Vec::new();
    for sx in [-0.05, 0.05] {
        for sy in [-0.05, 0.05] {
            for sz in [-0.04, 0.0] {
                points.push([sx, sy, sz]);
            }
        }
    }
    scene.parts.push(FixedPart {
        name: "block".into(),
        shape: PartShape::ConvexHull { points },
        x_wb: Pose::translation(c.x, c.y, top),
    });
    scene
}

/// Gravity compensation plus a 15 N push straight down at the ball's centre.
fn push_down(scene: &Scene) -> impl Fn(&Joints) -> Joints {
    let arm = scene.arm.clone();
    let dynamics = ArmDynamics::new(&arm).with_gravity(Vector3::new(0.0, 0.0, -9.81));
    let x_ea = scene.held.as_ref().unwrap().x_ea;
    move |q| {
        let c = (fk(&arm, q) * x_ea).translation.vector;
        let j = jacobian_world_at(&arm, q, &c);
        let wrench = Vector6::new(0.0, 0.0, -15.0, 0.0, 0.0, 0.0);
        gravity_torques(&dynamics, q) + j.transpose() * wrench
    }
}

fn force_from_block(t: &SimTruth) -> Vector3<f64> {
    t.held_force_from(0)
}

#[test]
fn a_push_at_rest_is_balanced_by_the_contact_force() {
    let scene = ball_over_block(0.003);
    let top = scene.parts[0].x_wb.translation.vector.z;
    let mut sim = MujocoRobot::new(&scene).unwrap();
    let tau = push_down(&scene);
    assert!(sim.truth().contacts.is_empty());
    hold(&mut sim, 1000, &tau);
    let t = sim.truth();
    let f = force_from_block(&t);
    assert!(
        (f - Vector3::new(0.0, 0.0, 15.0)).norm() < 0.3,
        "contact force {f}"
    );
    for c in t
        .contacts
        .iter()
        .filter(|c| c.obstacle == Obstacle::Part(0))
    {
        assert!(
            (c.point_w.z - top).abs() < 1e-3,
            "contact at z {} vs top {top}",
            c.point_w.z
        );
        assert!(c.normal_w.z > 0.999, "normal {}", c.normal_w);
    }
}

#[test]
fn both_engines_come_to_rest_at_the_same_contact() {
    let scene = ball_over_block(0.003);
    let tau = push_down(&scene);
    let mut mj = MujocoRobot::new(&scene).unwrap();
    let mut rp = SimRobot::new(&scene).unwrap();
    for _ in 0..1000 {
        let q = mj.truth().q;
        mj.apply_torques(&tau(&q)).unwrap();
        let q = rp.truth().q;
        rp.apply_torques(&tau(&q)).unwrap();
    }
    let (a, b) = (mj.truth(), rp.truth());
    let (fa, fb) = (force_from_block(&a), force_from_block(&b));
    assert!((fa - fb).norm() < 0.5, "mujoco {fa} vs rapier {fb}");
    let (pa, pb) = (
        a.x_wa.unwrap().translation.vector,
        b.x_wa.unwrap().translation.vector,
    );
    assert!((pa - pb).norm() < 1e-3, "ball at {pa} vs {pb}");
}

#[test]
fn the_same_scene_runs_the_same_bit_for_bit() {
    let mut scene = ball_over_block(0.003);
    scene.sensor.position_noise = 1e-5;
    scene.sensor.seed = 3;
    let tau = push_down(&scene);
    let run = || {
        let mut sim = MujocoRobot::new(&scene).unwrap();
        (0..400)
            .map(|_| {
                let q = sim.state().q;
                sim.apply_torques(&tau(&q)).unwrap()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn a_realistic_plant_holds_a_joint_under_a_torque_below_its_stiction() {
    let mut scene = Scene::wam_free(joints(Q0));
    scene.plant = PlantProfile::realistic().draw(5);
    let d = scene.plant.clone().unwrap();
    // Gravity of the physical arm (the truth; this test checks the plant, not a controller).
    let physical = scene.physical().arm;
    let dynamics = ArmDynamics::new(&physical).with_gravity(Vector3::new(0.0, 0.0, -9.81));
    let stiction = d.friction.static_nm[6];
    let run = |extra: f64| {
        let mut sim = MujocoRobot::new(&scene).unwrap();
        hold(&mut sim, 250, |q| {
            let mut t = gravity_torques(&dynamics, q);
            t[6] += extra;
            t
        });
        (sim.truth().q[6] - Q0[6]).abs()
    };
    let below = run(0.5 * stiction);
    let above = run(3.0 * stiction);
    assert!(
        below < 1e-4,
        "joint 7 moved {below} rad under half its stiction ({stiction} N m)"
    );
    assert!(
        above > 1e-2,
        "joint 7 moved only {above} rad under 3x its stiction"
    );
    assert!(MujocoRobot::new(&scene).unwrap().plant().is_some());
}
