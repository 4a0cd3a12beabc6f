//! The simulated scene of a task: the arm at its start joints, the held part in the hand,
//! B at a true pose, the table, friction and sensor noise from the task's truth.

use nalgebra::{Translation3, Vector3};
use touchfit::math::Pose;
use touchfit::task::{ShapeSpec, Task, Truth, WorldFault};
use touchfit_sim::{
    FixedPart, HeldPart, PartShape, PlantProfile, Scene, SceneFault, SensorModel, Table,
};

/// The seed of a run's plant draw: the run seed through a SplitMix64 step after a fixed
/// tag, so that the plant's stream is a different ChaCha8 stream from the sensor noise's
/// (seeded with the run seed itself) and the ideal plant's noise is never disturbed.
#[must_use]
pub fn plant_seed(seed: u64) -> u64 {
    // "plant" in ASCII.
    let mut z = seed ^ 0x0070_6c61_6e74;
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The simulator scene of `task` with B at `x_wb_true`, friction and encoder figures from
/// `truth`, the sensor noise seeded with `seed`, and the plant drawn from `plant` with
/// [`plant_seed`]`(seed)` (none for the ideal plant).
///
/// The simulator puts a held part's mass at the part's origin, so the held part is given to
/// it in a frame at its centroid; the returned pose `x_aac` (A's centroid frame in A's frame)
/// converts the simulator's truth back to A's frame.
#[must_use]
pub fn scene_for(
    task: &Task,
    truth: &Truth,
    x_wb_true: &Pose,
    seed: u64,
    plant: &PlantProfile,
) -> (Scene, Pose) {
    let (held_shape, x_aac) = held_shape(task);
    // The cradle's groove meets a cylinder with its exact surface (touchfit_sim::groove).
    let fixed_shape = match &task.fixed.shape {
        ShapeSpec::Cradle(c) => PartShape::cradle(c, &task.fixed.name)
            .expect("a validated task's cradle builds (the task's check built its pieces)"),
        _ => PartShape::from_pieces(&task.fixed.pieces),
    };
    let mut scene = Scene::wam_free(task.start_joints);
    scene.arm = task.arm.clone();
    // The links' collision shapes are the outline the planner keeps clear of the table.
    scene.links = (&task.keepout.outline).into();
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
    scene.plant = plant.draw(plant_seed(seed));
    add_faults(&mut scene, &truth.faults, x_wb_true);
    (scene, x_aac)
}

/// The truth's world faults in the simulator's world frame: an encoder jump as it is, B's
/// move turned from B's axes into the world's, an obstacle as one more fixed part (a box
/// named `obstacle`, after B).
fn add_faults(scene: &mut Scene, faults: &[WorldFault], x_wb_true: &Pose) {
    for f in faults {
        match *f {
            WorldFault::EncoderJump {
                time,
                joint,
                offset_rad,
            } => scene.faults.push(SceneFault::EncoderJump {
                time,
                joint,
                offset_rad,
            }),
            WorldFault::BMoves { time, displacement } => {
                let d = x_wb_true.rotation * displacement;
                scene.faults.push(SceneFault::PartMoves {
                    time,
                    part: 0,
                    displacement_w: [d.x, d.y, d.z],
                });
            }
            WorldFault::Obstacle {
                centre,
                half_extents,
            } => scene.parts.push(FixedPart {
                name: "obstacle".into(),
                shape: PartShape::Cuboid {
                    half_extents: [half_extents.x, half_extents.y, half_extents.z],
                },
                x_wb: x_wb_true * Pose::from(Translation3::from(centre.coords)),
            }),
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plant_seed_is_not_the_noise_seed() {
        let seeds: Vec<u64> = (0..100).map(plant_seed).collect();
        for (s, p) in seeds.iter().enumerate() {
            assert_ne!(*p, s as u64);
        }
        let mut sorted = seeds.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), seeds.len());
        assert_eq!(plant_seed(7), plant_seed(7));
    }
}
