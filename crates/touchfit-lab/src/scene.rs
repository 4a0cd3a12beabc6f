//! The simulated scene of a task: the arm at its start joints, the held part in the hand,
//! B at a true pose, the table, friction and sensor noise from the task's truth.

use nalgebra::{Translation3, Vector3};
use touchfit::math::Pose;
use touchfit::task::{ShapeSpec, Task, Truth};
use touchfit_sim::{FixedPart, HeldPart, PartShape, Scene, SensorModel, Table};

/// The simulator scene of `task` with B at `x_wb_true`, friction and encoder figures from
/// `truth`, and the sensor noise seeded with `seed`.
///
/// The simulator puts a held part's mass at the part's origin, so the held part is given to
/// it in a frame at its centroid; the returned pose `x_aac` (A's centroid frame in A's frame)
/// converts the simulator's truth back to A's frame.
#[must_use]
pub fn scene_for(task: &Task, truth: &Truth, x_wb_true: &Pose, seed: u64) -> (Scene, Pose) {
    let (held_shape, x_aac) = held_shape(task);
    let fixed_shape = PartShape::from_pieces(&task.fixed.pieces);
    let mut scene = Scene::wam_free(task.start_joints);
    scene.arm = task.arm.clone();
    scene.held = Some(HeldPart {
        name: task.held.name.clone(),
        shape: held_shape,
        x_ea: task.x_ea * x_aac,
        mass: task.held.mass,
    });
    scene.parts = vec![FixedPart {
        name: task.fixed.name.clone(),
        shape: fixed_shape,
        x_wb: *x_wb_true,
    }];
    scene.table = Some(Table {
        height_below_shoulder: -task.table.height,
        half_size: 1.0,
    });
    scene.friction = truth.friction;
    scene.sensor = SensorModel {
        quantum: if truth.encoder_resolution_rad > 0.0 {
            truth.encoder_resolution_rad
        } else {
            SensorModel::default().quantum
        },
        position_noise: truth.encoder_noise_rad,
        velocity_noise: 0.0,
        seed,
    };
    (scene, x_aac)
}

/// The held part's simulator shape in a frame at its centroid, and that frame in A's.
fn held_shape(task: &Task) -> (PartShape, Pose) {
    match &task.held.shape {
        // The exact cylinder, centred on its axis.
        ShapeSpec::Cylinder { radius, length } => (
            PartShape::Cylinder {
                radius: *radius,
                half_height: length / 2.0,
            },
            Pose::translation(0.0, 0.0, length / 2.0),
        ),
        _ => {
            let mut c = Vector3::zeros();
            let mut n = 0.0;
            for p in &task.held.pieces {
                for v in p.vertices() {
                    c += v.coords;
                    n += 1.0;
                }
            }
            let x = Pose::from(Translation3::from(c / n));
            let inv = x.inverse();
            let pieces = task
                .held
                .pieces
                .iter()
                .map(|p| (inv, PartShape::hull_of(p)))
                .collect();
            (PartShape::Compound { pieces }, x)
        }
    }
}
