//! MuJoCo's release of the held part, against independent truths: a released ball falls as
//! the integrator's free fall says; a released cube dropped on a block comes to rest on its
//! top in both engines alike; the same errors as the rapier
//! backend for a release that cannot be; a diverging world is reported, not reset. Needs
//! `--features engine` (and scripts/setup-mujoco.sh).
#![cfg(feature = "engine")]

use nalgebra::Vector3;
use touchfit::dynamics::{gravity_torques, ArmDynamics};
use touchfit::kinematics::fk;
use touchfit::math::{Joints, Pose};
use touchfit::robot::Robot;
use touchfit_mujoco::MujocoRobot;
use touchfit_sim::{ArmBody, FixedPart, HeldPart, Obstacle, PartShape, Scene, SimRobot, SimWorld};

const Q0: [f64; 7] = [0.0, 0.6, 0.0, 1.8, 0.0, 0.7, 0.0];

/// The WAM at Q0 holding a 2 cm, 0.2 kg ball 10 cm out from the tool plate; with `gap`, a
/// block whose top is that far below the ball.
fn ball_scene(gap: Option<f64>) -> Scene {
    let mut scene = Scene::wam_free(Joints::from(Q0));
    let x_ea = Pose::translation(0.0, 0.0, 0.1);
    scene.held = Some(HeldPart {
        name: "ball".into(),
        shape: PartShape::Ball { radius: 0.02 },
        x_ea,
        mass: 0.2,
    });
    if gap.is_some() {
        // A cube rests where it lands; a ball would roll on.
        scene.held.as_mut().unwrap().shape = PartShape::Cuboid {
            half_extents: [0.02; 3],
        };
    }
    if let Some(gap) = gap {
        let c = (fk(&scene.arm, &Joints::from(Q0)) * x_ea)
            .translation
            .vector;
        let top = c.z - 0.02 - gap;
        scene.parts.push(FixedPart {
            name: "block".into(),
            shape: PartShape::Cuboid {
                half_extents: [0.08, 0.08, 0.02],
            },
            x_wb: Pose::translation(c.x, c.y, top - 0.02),
        });
    }
    scene
}

/// Gravity compensation of the arm with the ball's mass on the plate, then of the bare arm.
fn hold(sim: &mut dyn SimWorld, scene: &Scene, ticks: usize) {
    let bare = ArmDynamics::new(&scene.arm).with_gravity(Vector3::new(0.0, 0.0, -9.81));
    for _ in 0..ticks {
        let q = sim.truth().q;
        sim.apply_torques(&gravity_torques(&bare, &q)).unwrap();
    }
}

#[test]
fn a_released_ball_falls_freely() {
    let scene = ball_scene(None);
    let mut sim = MujocoRobot::new(&scene).unwrap();
    hold(&mut sim, &scene, 50);
    assert!(sim.released_velocity().is_none());
    sim.release_held().unwrap();
    // Where the release put it (the world is brought up to date at the release).
    let x0 = sim.truth().x_wa.unwrap();
    // The arm sags under the ball it was not compensated for: the ball leaves with the
    // plate's velocity there.
    let (v0, w0) = sim.released_velocity().unwrap();
    let n = 50;
    hold(&mut sim, &scene, n);
    let x1 = sim.truth().x_wa.unwrap();
    // Semi-implicit Euler over m physics steps of h: v0 m h - g h^2 m (m + 1) / 2 (the
    // bodies' poses lag the state by one physics step: m is one less than the steps run).
    let h = sim.period() / scene.physics.substeps as f64;
    let m = (n * scene.physics.substeps) as f64 - 1.0;
    let want = v0 * m * h - Vector3::z() * (9.81 * h * h * m * (m + 1.0) / 2.0);
    let moved = x1.translation.vector - x0.translation.vector;
    assert!((moved - want).norm() < 1e-4, "{moved:?} against {want:?}");
    let (v, w) = sim.released_velocity().unwrap();
    let v_want = v0 - Vector3::z() * (9.81 * h * (m + 1.0));
    assert!((v - v_want).norm() < 1e-6, "{v:?} against {v_want:?}");
    // Nothing turns a free ball.
    assert!((w - w0).norm() < 1e-9, "{w:?} against {w0:?}");
    let e = sim.release_held().unwrap_err().to_string();
    assert!(e.contains("released already"), "{e}");
}

#[test]
fn a_released_cube_comes_to_rest_on_the_block_in_both_engines() {
    let scene = ball_scene(Some(0.01));
    let mut mj = MujocoRobot::new(&scene).unwrap();
    let mut rp = SimRobot::new(&scene).unwrap();
    let worlds: [&mut dyn SimWorld; 2] = [&mut mj, &mut rp];
    let mut rest = Vec::new();
    for w in worlds {
        hold(w, &scene, 10);
        w.release_held().unwrap();
        hold(w, &scene, 500);
        let t = w.truth();
        let (v, _) = w.released_velocity().unwrap();
        assert!(v.norm() < 1e-3, "{}: still moving at {v:?}", w.engine());
        // Resting on the block: it touches part 0 and carries its weight.
        let f: Vector3<f64> = t
            .contacts
            .iter()
            .filter(|c| c.arm == ArmBody::Held && c.obstacle == Obstacle::Part(0))
            .map(|c| c.force_on_arm)
            .sum();
        assert!((f.z - 0.2 * 9.81).abs() < 0.05, "{}: {f:?}", w.engine());
        rest.push(t.x_wa.unwrap().translation.vector);
    }
    // The block's top is 1 cm below where the cube was: both come to rest there, alike.
    let d = (rest[0] - rest[1]).norm();
    assert!(d < 1e-3, "MuJoCo {:?}, rapier {:?}", rest[0], rest[1]);
    let top = scene.parts[0].x_wb.translation.vector.z + 0.02;
    for (engine, r) in ["MuJoCo", "rapier"].iter().zip(&rest) {
        assert!(
            (r.z - (top + 0.02)).abs() < 1e-3,
            "{engine}: {r:?} on a top at {top}"
        );
    }
}

#[test]
fn a_release_needs_a_held_part_with_mass() {
    let mut massless = ball_scene(None);
    massless.held.as_mut().unwrap().mass = 0.0;
    let e = MujocoRobot::new(&massless)
        .unwrap()
        .release_held()
        .unwrap_err()
        .to_string();
    assert!(e.contains("held.mass"), "{e}");
    let mut empty = ball_scene(None);
    empty.held = None;
    let e = MujocoRobot::new(&empty)
        .unwrap()
        .release_held()
        .unwrap_err()
        .to_string();
    assert!(e.contains("nothing is held"), "{e}");
}

#[test]
fn a_diverging_world_is_an_error_not_a_reset() {
    // A torque of 1e12 N m is no motion MuJoCo can integrate: it finds a bad acceleration,
    // resets the state and carries on; the robot must say so instead of reporting the reset
    // pose as the arm's.
    let mut sim = MujocoRobot::new(&ball_scene(None)).unwrap();
    let mut failed = None;
    for _ in 0..50 {
        if let Err(e) = sim.apply_torques(&Joints::from_element(1e12)) {
            failed = Some(e.to_string());
            break;
        }
    }
    let e = failed.expect("an error within 50 periods");
    assert!(e.contains("diverged"), "{e}");
}
