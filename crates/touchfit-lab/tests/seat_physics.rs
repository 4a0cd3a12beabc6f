//! The physical seat test on real physics: the cradle task's A placed by the arm at a chosen
//! pose on B (the arm's joints from closest IK), released at once, the hand
//! withdrawn, and A scored where it comes to rest. The cases: propped 3 mm above the
//! floor (on shims), pitched 3 deg (on a shim), in the groove 5 mm short of the back wall:
//! none seated; in the groove against the wall: seated. On the rim beside the groove A does
//! not stay: it rolls in.

use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::path::Path;
use touchfit::kinematics::{closest_ik, SearchMethod, SearchOptions, WamIk};
use touchfit::math::Pose;
use touchfit::task::{LoadedTask, Task, Truth};
use touchfit_lab::release::{release_and_settle, ReleaseOptions, Touch};
use touchfit_lab::seat::Rest;
use touchfit_lab::{scene_for, seat_at_rest, NotSeated, PlantProfile, RestSeat};
use touchfit_sim::{FixedPart, PartShape, SimRobot};

fn cradle() -> (Task, Truth) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let loaded = LoadedTask::from_file(root.join("tasks/cradle.toml")).unwrap();
    (loaded.task, loaded.truth.unwrap())
}

/// A box lying on the groove's floor (B's y = -slot radius) under A, `thick` high, centred
/// at `z` along the groove, as a fixed part in B's frame.
fn shim(x_wb: &Pose, z: f64, thick: f64) -> FixedPart {
    let floor = -0.042275;
    FixedPart {
        name: "shim".into(),
        shape: PartShape::Cuboid {
            half_extents: [0.004, thick / 2.0, 0.004],
        },
        x_wb: x_wb * Pose::translation(0.0, floor + thick / 2.0, z),
    }
}

/// A placed at `x_ba` (in B's frame, B at its nominal pose), with `extra` fixed parts,
/// released and left to settle on the ideal plant; scored against the task's goal.
fn place_and_release(x_ba: &Pose, extra: &dyn Fn(&Pose) -> Vec<FixedPart>) -> RestSeat {
    let (task, truth) = cradle();
    let x_wb = task.x_wb_nominal;
    let (mut scene, x_aac) = scene_for(&task, &truth, &x_wb, 1, &PlantProfile::Ideal);
    let x_we = x_wb * x_ba * task.x_ea.inverse();
    let ik = WamIk::new(&task.arm).unwrap();
    let q = closest_ik(
        &ik,
        &x_we,
        &task.start_joints,
        SearchMethod::Exhaustive,
        &SearchOptions::default(),
    )
    .expect("the pose is in reach")
    .joints;
    scene.q0 = q;
    scene.parts.extend(extra(&x_wb));
    let mut sim = SimRobot::new(&scene).unwrap();
    let settled = release_and_settle(&task, &mut sim, &ReleaseOptions::default()).unwrap();
    assert_eq!(settled.robot_error, None);
    let goal = task.goal.unwrap();
    seat_at_rest(
        &goal,
        &(settled.x_wa_sim * x_aac.inverse()),
        &x_wb,
        &settled.touches,
        &Rest {
            at_rest: settled.at_rest,
            settle_s: settled.settle_s,
            final_speeds: settled.final_speeds,
        },
    )
}

/// The goal pose moved by `d` (B's frame) and pitched by `pitch` about B's x (positive
/// raises A's front end).
fn near_goal(d: Vector3<f64>, pitch: f64) -> Pose {
    let (task, _) = cradle();
    let g = task.goal.unwrap().x_ba;
    Pose::from_parts(
        Translation3::from(g.translation.vector + d),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch) * g.rotation,
    )
}

fn none(_: &Pose) -> Vec<FixedPart> {
    Vec::new()
}

#[test]
fn released_in_the_groove_against_the_wall_it_seats() {
    // Half a millimetre above the floor and off the wall: A drops onto the floor.
    let s = place_and_release(&near_goal(Vector3::new(0.0, 0.0005, -0.0005), 0.0), &none);
    assert!(s.seated, "{s:?}");
    assert!(s.at_rest, "{s:?}");
    assert!(s.height_m.abs() < 0.0005, "{s:?}");
    assert_eq!(s.touching_other, Vec::<Touch>::new());
}

#[test]
fn released_five_millimetres_short_of_the_wall_it_stays_short() {
    let s = place_and_release(&near_goal(Vector3::new(0.0, 0.0005, -0.005), 0.0), &none);
    assert!(!s.seated, "{s:?}");
    assert!((s.depth_m - 0.005).abs() < 0.001, "{s:?}");
    assert!(s.height_m.abs() < 0.0005, "{s:?}");
    let goal = cradle().0.goal.unwrap();
    assert!(
        matches!(NotSeated::of(&goal, &s), Some(NotSeated::Short { .. })),
        "{s:?}"
    );
}

#[test]
fn propped_three_millimetres_above_the_floor_it_is_not_seated() {
    // Two 3 mm shims under A, near each end of its length in the groove.
    let s = place_and_release(&near_goal(Vector3::new(0.0, 0.0035, -0.0005), 0.0), &|x| {
        vec![shim(x, 0.09, 0.003), shim(x, -0.11, 0.003)]
    });
    assert!(!s.seated, "{s:?}");
    assert!((s.height_m - 0.003).abs() < 0.0005, "{s:?}");
    assert!(s.axis_error_deg < 0.2, "{s:?}");
}

#[test]
fn pitched_three_degrees_on_a_shim_it_is_not_seated() {
    // The bottom end on the floor, a shim 0.2 m along the groove lifting A by 3 deg.
    let lift = 0.2 * 3f64.to_radians().tan();
    let pitch = 3f64.to_radians();
    let s = place_and_release(
        &near_goal(Vector3::new(0.0, 0.0005, -0.0005), pitch),
        &|x| vec![shim(x, 0.11 - 0.2, lift)],
    );
    assert!(!s.seated, "{s:?}");
    assert!((s.axis_error_deg - 3.0).abs() < 0.5, "{s:?}");
}

#[test]
fn released_on_the_rim_beside_the_groove_it_rolls_in_and_seats() {
    // A along the groove but 5 cm to the side, lying on B's top face beside the groove (the
    // strip between the groove's edge at 42.3 mm and B's side at 65 mm), half a millimetre
    // above it. A cylinder on the rim is not at rest: released, it rolls into the groove. (A
    // at rest on the rims, lying across the groove, is out of the arm's reach from here; the
    // scoring of such a pose is tested in the crate's seat tests.)
    let s = place_and_release(&near_goal(Vector3::new(0.05, 0.0428, -0.0005), 0.0), &none);
    assert!(s.seated, "{s:?}");
    assert!(
        s.lateral_m.abs() < 0.001 && s.height_m.abs() < 0.0005,
        "{s:?}"
    );
}
