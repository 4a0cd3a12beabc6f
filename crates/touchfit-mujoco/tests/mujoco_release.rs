//! MuJoCo's release of the held part, against independent truths: a released ball falls as
//! the integrator's free fall says; a released cube dropped on a block comes to rest on its
//! top in both engines alike; on a slope it stays or slides as Coulomb's law says; the cradle's
//! cylinder let go on the groove's edge falls in without leaving the back wall; the same
//! errors as the rapier backend for a release that cannot be; a diverging world is reported,
//! not reset. Needs `--features engine` (and scripts/setup-mujoco.sh).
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

/// The WAM at Q0 holding a 4 cm cube (0.2 kg) 15 cm below the plate, turned `slope` about
/// world x, 1 mm above a mesh block (as the cradle's pieces are) whose top is turned alike.
fn cube_over_slope(slope: f64) -> Scene {
    let mut scene = Scene::wam_free(Joints::from(Q0));
    let x_we = fk(&scene.arm, &Joints::from(Q0));
    let tilt = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), slope);
    let c = x_we.translation.vector - Vector3::z() * 0.15;
    scene.held = Some(HeldPart {
        name: "cube".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.02; 3],
        },
        x_ea: x_we.inverse() * Pose::from_parts(c.into(), tilt),
        mass: 0.2,
    });
    let h = 0.02;
    let block = touchfit::geometry::cuboid("slope", &[0.12, 0.2, h], &[0.0; 3]).unwrap();
    scene.parts.push(FixedPart {
        name: "slope".into(),
        shape: PartShape::hull_of(&block),
        x_wb: Pose::from_parts((c - tilt * Vector3::z() * (0.02 + 0.001 + h)).into(), tilt),
    });
    scene
}

/// How far the released cube moves from `from` s to `to` s after its release.
fn slide(w: &mut dyn SimWorld, scene: &Scene, from: f64, to: f64) -> f64 {
    let dt = w.period();
    let ticks = |t: f64| (t / dt).round() as usize;
    w.release_held().unwrap();
    hold(w, scene, ticks(from));
    let x0 = w.truth().x_wa.unwrap();
    hold(w, scene, ticks(to) - ticks(from));
    let x1 = w.truth().x_wa.unwrap();
    (x1.translation.vector - x0.translation.vector).norm()
}

#[test]
fn a_part_on_a_slope_stays_or_slides_as_coulombs_law_says_in_both_engines() {
    // The scene's friction is 0.3: its cone's half angle is atan(0.3) = 16.7 deg. MuJoCo's
    // pyramidal cone at impratio 1 let the cube creep down 15 deg at 2.3 mm/s; the elliptic
    // cone at impratio 10 at 0.008 mm/s (rapier: 0.000).
    let mu: f64 = 0.3;
    let inside = cube_over_slope(15f64.to_radians());
    let mut mj = MujocoRobot::new(&inside).unwrap();
    let mut rp = SimRobot::new(&inside).unwrap();
    let worlds: [&mut dyn SimWorld; 2] = [&mut mj, &mut rp];
    for w in worlds {
        let crept = slide(w, &inside, 0.5, 1.5);
        assert!(crept < 5e-5, "{}: crept {crept} m in 1 s", w.engine());
    }
    // Outside the cone it slides from its landing with a = g (sin a - mu cos a): from 0.2 s
    // to 0.4 s after the release, a (0.4^2 - 0.2^2) / 2 (measured: within 4 %).
    for deg in [25.0f64, 35.0] {
        let scene = cube_over_slope(deg.to_radians());
        let a = 9.81 * (deg.to_radians().sin() - mu * deg.to_radians().cos());
        let want = 0.5 * a * (0.4f64.powi(2) - 0.2f64.powi(2));
        let mut mj = MujocoRobot::new(&scene).unwrap();
        let mut rp = SimRobot::new(&scene).unwrap();
        let worlds: [&mut dyn SimWorld; 2] = [&mut mj, &mut rp];
        for w in worlds {
            let slid = slide(w, &scene, 0.2, 0.4);
            assert!(
                (slid - want).abs() < 0.06 * want,
                "{} at {deg} deg: slid {slid} m, Coulomb {want} m",
                w.engine()
            );
        }
    }
}

/// The WAM at Q0 holding the cradle task's cylinder (radius 41.275 mm, 30 cm, 0.4 kg) level
/// over the task's cradle (tasks/cradle.toml), `lateral` off the groove's axis and resting on
/// its top edge (1 mm above it), its bottom 0.5 mm from the back wall: where a put-down on a
/// wrong estimate leaves it.
fn cylinder_on_the_groove_edge(lateral: f64) -> (Scene, Pose) {
    use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
    use touchfit::geometry::{cradle_pieces, CradleSpec};
    let spec = CradleSpec {
        width: 0.13,
        height: 0.25,
        length: 0.26,
        slot_radius: 0.042275,
        back_wall: 0.02,
        slabs: 18,
    };
    let mut scene = Scene::wam_free(Joints::from(Q0));
    let x_we = fk(&scene.arm, &Joints::from(Q0));
    let r = 0.041275;
    // A's bottom centre in B's frame: on the edge at x = slot_radius.
    let h = (r * r - (spec.slot_radius - lateral).powi(2)).sqrt() + 0.001;
    let wall = spec.length / 2.0 - spec.back_wall;
    let p_ba = Vector3::new(lateral, h, wall - 0.0005);
    // B as in Eq. 65: its x world x, its y world z, its z world -y. A's z (bottom to top)
    // points out of the groove, along B's -z.
    let r_wb = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&Matrix3::new(
        1.0, 0.0, 0.0, //
        0.0, 0.0, -1.0, //
        0.0, 1.0, 0.0,
    )));
    let r_ba = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::PI);
    // A's middle 15 cm below the plate.
    let c = x_we.translation.vector - Vector3::z() * 0.15;
    let x_wa = Pose::from_parts((c - r_wb * r_ba * Vector3::z() * 0.15).into(), r_wb * r_ba);
    let x_wb = x_wa * Pose::from_parts(p_ba.into(), r_ba).inverse();
    scene.held = Some(HeldPart {
        name: "cylinder".into(),
        shape: PartShape::Cylinder {
            radius: r,
            half_height: 0.15,
        },
        x_ea: x_we.inverse() * x_wa * Pose::translation(0.0, 0.0, 0.15),
        mass: 0.4,
    });
    scene.parts.push(FixedPart {
        name: "cradle".into(),
        shape: PartShape::from_pieces(&cradle_pieces(&spec, "cradle").unwrap()),
        x_wb,
    });
    (scene, x_wb)
}

#[test]
fn a_cylinder_let_go_on_the_groove_edge_falls_in_without_leaving_the_back_wall() {
    // Nothing pushes the cylinder along the groove but friction and the back wall it starts
    // 0.5 mm from: it rolls and slides down into the groove and comes to rest on the floor
    // (its axis 1 mm below B's top: the groove's radius minus its own) at the back wall.
    // Measured after 3 s, bottom along the groove from 109.5 mm: rapier 109.4-109.6 mm;
    // MuJoCo with the cylinder as a prism 109.4-109.9 mm, as a MuJoCo cylinder 98.6 mm at 2 cm
    // off the axis (kicked off the back wall's edge).
    for lateral in [0.01, 0.02, 0.03] {
        let (scene, x_wb) = cylinder_on_the_groove_edge(lateral);
        let mut mj = MujocoRobot::new(&scene).unwrap();
        let mut rp = SimRobot::new(&scene).unwrap();
        let worlds: [&mut dyn SimWorld; 2] = [&mut mj, &mut rp];
        for w in worlds {
            let bottom = |w: &dyn SimWorld| {
                (x_wb.inverse() * w.truth().x_wa.unwrap() * Pose::translation(0.0, 0.0, -0.15))
                    .translation
                    .vector
            };
            let b0 = bottom(w);
            w.release_held().unwrap();
            hold(w, &scene, 1500);
            let b = bottom(w);
            let (engine, along) = (w.engine(), b.z - b0.z);
            assert!(
                along.abs() < 1e-3,
                "{engine}, {lateral} m off: moved {along} m along the groove"
            );
            assert!(
                b.x.abs() < 5e-4,
                "{engine}, {lateral} m off: {} m off the axis",
                b.x
            );
            assert!(
                (b.y + 1e-3).abs() < 1e-4,
                "{engine}, {lateral} m off: {} m high",
                b.y
            );
        }
    }
}
