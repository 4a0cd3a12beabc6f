//! Releasing the held part: it becomes a free body that falls under gravity (checked against
//! the free fall of the integrator), link 7 stops carrying it, a part dropped onto a face is
//! caught at the face (soft CCD), and a release is refused without a part, twice, or for a
//! massless part.

mod common;

use common::{ik, peg, reference_posture, run, tool_down};
use nalgebra::Vector3;
use touchfit::{control::JointController, robot::Robot};
use touchfit_sim::{ArmBody, Obstacle, Scene, SimRobot};

fn scene_with_peg(mass: f64) -> Scene {
    let mut s = Scene::wam_free(reference_posture());
    // The tool plate 0.45 m above the table, tool down; the peg hangs below it.
    let x_we = tool_down(Vector3::new(0.5, 0.0, 0.1));
    s.q0 = ik(&s.arm, &x_we, &reference_posture());
    let mut held = peg();
    held.mass = mass;
    s.held = Some(held);
    s
}

#[test]
fn a_released_part_falls_freely_and_the_arm_holds_still() {
    let mut sim = SimRobot::new(&scene_with_peg(0.3)).unwrap();
    let mut controller = JointController::experiments(sim.model());
    let q0 = sim.state().q;
    // Hold the arm for a moment, then let go.
    run(&mut sim, &mut controller, &[q0, q0], 1.0, 100, None);
    let before = sim.truth();
    let x0 = before.x_wa.unwrap();
    assert!(!sim.held_released() && sim.released_velocity().is_none());
    sim.release_held().unwrap();
    assert!(sim.held_released());
    let n = 50;
    let log = run(&mut sim, &mut controller, &[q0, q0], 1.0, n, None);
    let after = &log.last().unwrap().truth;
    let x1 = after.x_wa.unwrap();
    // Semi-implicit Euler from rest: after n steps of dt the drop is g dt^2 n (n + 1) / 2.
    let dt = sim.period();
    let g = 9.81;
    let drop = g * dt * dt * (n * (n + 1)) as f64 / 2.0;
    let moved = x1.translation.vector - x0.translation.vector;
    // The arm is nearly at rest at the release: the part starts with its small velocity.
    assert!((moved.z + drop).abs() < 2e-3, "{moved:?} against {drop}");
    assert!(moved.xy().norm() < 2e-3, "{moved:?}");
    let (v, _) = sim.released_velocity().unwrap();
    assert!((v.z + g * dt * n as f64).abs() < 0.02, "{v:?}");
    // The tool plate stays where it was held (link 7 no longer carries the part).
    let plate = (after.x_we.translation.vector - before.x_we.translation.vector).norm();
    assert!(plate < 2e-3, "{plate}");
    // Nothing touches yet (the peg falls clear of the hand).
    assert!(!after
        .contacts
        .iter()
        .any(|c| c.arm == ArmBody::Held || c.obstacle == Obstacle::Held));
    let e = sim.release_held().unwrap_err().to_string();
    assert!(e.contains("released already"), "{e}");
}

#[test]
fn a_release_needs_a_held_part_with_mass() {
    let e = SimRobot::new(&scene_with_peg(0.0))
        .unwrap()
        .release_held()
        .unwrap_err()
        .to_string();
    assert!(e.contains("held.mass"), "{e}");
    let mut free = Scene::wam_free(reference_posture());
    free.held = None;
    let e = SimRobot::new(&free)
        .unwrap()
        .release_held()
        .unwrap_err()
        .to_string();
    assert!(e.contains("nothing is held"), "{e}");
}

#[test]
fn the_released_body_has_the_shapes_analytic_inertia() {
    use touchfit::math::Pose;
    use touchfit_sim::{PartShape, PlantProfile, ReleasedBody};
    // A solid cylinder along A's z: m r^2 / 2 about its axis, m (3 r^2 + l^2) / 12 across.
    let s = scene_with_peg(0.3);
    let b = ReleasedBody::of(&s).unwrap().unwrap();
    let (r, l) = (common::PEG_RADIUS, common::PEG_LENGTH);
    assert_eq!(b.mass, 0.3);
    assert!(b.com_a.norm() < 1e-12, "{:?}", b.com_a);
    let across = 0.3 * (3.0 * r * r + l * l) / 12.0;
    let want = nalgebra::Matrix3::from_diagonal(&Vector3::new(across, across, 0.3 * r * r / 2.0));
    assert!(
        (b.inertia_a - want).norm() < 1e-12 * want.norm().max(1.0),
        "{}",
        b.inertia_a
    );
    // Two equal boxes 2 cm either side of A's y axis: centroid on the axis, and the parallel
    // axis theorem across them.
    let (hx, hy, hz) = (0.01, 0.02, 0.03);
    let piece = |x: f64| {
        (
            Pose::translation(x, 0.0, 0.0),
            PartShape::Cuboid {
                half_extents: [hx, hy, hz],
            },
        )
    };
    let mut two = s.clone();
    two.held.as_mut().unwrap().shape = PartShape::Compound {
        pieces: vec![piece(-0.02), piece(0.02)],
    };
    let b = ReleasedBody::of(&two).unwrap().unwrap();
    let box_i = |a: f64, c: f64| 0.15 * 4.0 * (a * a + c * c) / 12.0;
    let want = nalgebra::Matrix3::from_diagonal(&Vector3::new(
        2.0 * box_i(hy, hz),
        2.0 * (box_i(hx, hz) + 0.15 * 0.02 * 0.02),
        2.0 * (box_i(hx, hy) + 0.15 * 0.02 * 0.02),
    ));
    assert!(b.com_a.norm() < 1e-12, "{:?}", b.com_a);
    assert!(
        (b.inertia_a - want).norm() < 1e-12,
        "{} against {want}",
        b.inertia_a
    );
    // A realistic plant's draw moves the centre of mass by its offset and scales the mass.
    let mut drawn = s.clone();
    drawn.plant = Some(PlantProfile::realistic().draw(7).unwrap());
    let d = drawn.plant.clone().unwrap();
    let b = ReleasedBody::of(&drawn).unwrap().unwrap();
    assert!((b.com_a - Vector3::from(d.held_com_offset_m)).norm() < 1e-12);
    assert!((b.mass - 0.3 * d.held_mass_scale).abs() < 1e-15);
    // No mass, no free body.
    let e = ReleasedBody::of(&scene_with_peg(0.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("held.mass"), "{e}");
}

/// How far the released peg dropped `drop` onto a block face goes into it at most (m), with
/// the scene's physics settings changed by `physics`.
fn landing_penetration(drop: f64, physics: impl Fn(&mut touchfit_sim::PhysicsSettings)) -> f64 {
    let mut scene = scene_with_peg(0.3);
    physics(&mut scene.physics);
    // The peg's lower end is PEG_LENGTH below the tool plate (z = 0.1), the face `drop` lower.
    let face_z = 0.1 - common::PEG_LENGTH - drop;
    scene.parts.push(touchfit_sim::FixedPart {
        name: "block".into(),
        shape: touchfit_sim::PartShape::Cuboid {
            half_extents: [0.1, 0.1, 0.05],
        },
        x_wb: touchfit::math::Pose::translation(0.5, 0.0, face_z - 0.05),
    });
    let mut sim = SimRobot::new(&scene).unwrap();
    let mut controller = JointController::experiments(sim.model());
    let q0 = sim.state().q;
    run(&mut sim, &mut controller, &[q0, q0], 1.0, 20, None);
    sim.release_held().unwrap();
    let mut deepest: f64 = 0.0;
    for tick in run(&mut sim, &mut controller, &[q0, q0], 1.0, 200, None) {
        // The peg's lowest point: the end centre below, then the rim towards -z.
        let x_wa = tick.truth.x_wa.unwrap();
        let axis = x_wa.rotation * Vector3::z();
        let down = -Vector3::z();
        let end =
            x_wa.translation.vector + axis * axis.dot(&down).signum() * common::PEG_LENGTH / 2.0;
        let radial = down - axis * axis.dot(&down);
        let low = if radial.norm() > 1e-12 {
            end + radial.normalize() * common::PEG_RADIUS
        } else {
            end
        };
        deepest = deepest.max(face_z - low.z);
    }
    deepest
}

#[test]
fn a_part_dropped_onto_a_face_is_caught_at_the_face_whatever_the_contact_prediction() {
    // From 2 cm the peg lands at 0.63 m/s, 1.3 mm a step; from 20 cm at 2 m/s, 4 mm a step:
    // five and sixteen times the scene's 0.25 mm contact prediction. Soft CCD stretches each
    // pair's prediction by the distance its bodies close in a step, so the contact is found
    // in the step before the peg would be through the face. How deep the peg goes then
    // depends on where in its last step it meets the face, so each height is tried at five
    // drops around it (measured, 2026-12-24: from 1.5-2.5 cm 0.21-0.48 mm, mean 0.33, and
    // 0.56 without soft CCD; from 18-22 cm 0.38-1.54 mm, mean 0.9-1.0, and 1.8-2.2
    // without, up to 3.7 mm).
    for (drop, spread) in [(0.02, 0.0025), (0.2, 0.01)] {
        let drops: Vec<f64> = (-2..=2).map(|k| drop + spread * f64::from(k)).collect();
        let with: Vec<f64> = drops
            .iter()
            .map(|&d| landing_penetration(d, |_| {}))
            .collect();
        let without: Vec<f64> = drops
            .iter()
            .map(|&d| landing_penetration(d, |p| p.soft_ccd_prediction = 0.0))
            .collect();
        let worst = with.iter().fold(0.0f64, |m, &x| m.max(x));
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        println!(
            "dropped {drop} m (+-{spread}): {:.2?} mm into the face, without soft CCD {:.2?}",
            with.iter().map(|x| x * 1e3).collect::<Vec<_>>(),
            without.iter().map(|x| x * 1e3).collect::<Vec<_>>()
        );
        // Caught within half of its last step's fall, and shallower than without.
        let step = (2.0 * 9.81 * drop).sqrt() * 0.002;
        assert!(
            worst < step / 2.0,
            "dropped {drop} m, the peg went {worst} m into the face (a step is {step} m)"
        );
        assert!(
            mean(&with) < mean(&without),
            "dropped {drop} m: {with:?} with soft CCD, {without:?} without"
        );
    }
}
