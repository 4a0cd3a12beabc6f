//! The cradle task's scenarios on both engines, with and without estimation: the executor on
//! MuJoCo and on rapier from the same scene, scored from each engine's truth (A's pose at the
//! end of the run against the goal, before any release), with each engine's wall time.
//!
//! `cargo run --release -p touchfit-mujoco --features engine --example cradle_both_engines`

use std::time::Instant;
use touchfit::robot::Robot;
use touchfit::task::{execute, ExecOptions, Execution, LoadedTask, Task};
use touchfit_lab::{pose_error, scene_for, seat};
use touchfit_mujoco::MujocoRobot;
use touchfit_sim::{PlantProfile, Scene, SimRobot, SimTruth};

/// The executor on `engine` from `scene`: its record, the engine's truth at the end and the
/// run's wall time (s, the scene's construction left out).
fn run_on(
    engine: &str,
    task: &Task,
    scene: &Scene,
    opts: &ExecOptions,
) -> (Execution, SimTruth, f64) {
    if engine == "mujoco" {
        let mut r = MujocoRobot::new(scene).expect("mujoco scene");
        let wall = Instant::now();
        let e = execute(task, &mut r as &mut dyn Robot, opts, &mut |_| {});
        (e, r.truth(), wall.elapsed().as_secs_f64())
    } else {
        let mut r = SimRobot::new(scene).expect("rapier scene");
        let wall = Instant::now();
        let e = execute(task, &mut r as &mut dyn Robot, opts, &mut |_| {});
        (e, r.truth(), wall.elapsed().as_secs_f64())
    }
}

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let loaded = LoadedTask::from_file(root.join("tasks/cradle.toml")).expect("the cradle task");
    let (task, truth) = (loaded.task, loaded.truth.expect("a truth section"));
    let goal = task.goal.expect("a goal");
    let plant = match std::env::args().nth(1).as_deref() {
        Some("realistic") => PlantProfile::realistic(),
        _ => PlantProfile::Ideal,
    };
    println!("plant {}", plant.name());
    println!("scenario      estimation  engine   seated  pos_err_mm axis_deg  final_err_mm  sim_s  wall_s  x_rt");
    for sc in &truth.scenarios {
        for estimation in [false, true] {
            let (scene, x_aac) = scene_for(&task, &truth, &sc.x_wb, 1, &plant);
            let opts = ExecOptions {
                estimation,
                ..ExecOptions::default()
            };
            for name in ["mujoco", "rapier"] {
                let (e, t, wall) = run_on(name, &task, &scene, &opts);
                let x_wa = t.x_wa.expect("held") * x_aac.inverse();
                let s = seat(&goal, &x_wa, &sc.x_wb);
                let (err_m, _) = pose_error(&e.x_wb_final, &sc.x_wb);
                println!(
                    "{:<13} {:<11} {:<8} {:<7} {:>10.2} {:>8.2} {:>13.2} {:>6.1} {:>7.2} {:>5.0}{}",
                    sc.name,
                    estimation,
                    name,
                    s.seated,
                    s.position_error_m * 1e3,
                    s.axis_error_deg,
                    err_m * 1e3,
                    e.end_time,
                    wall,
                    e.end_time / wall,
                    e.failure
                        .as_ref()
                        .map(|f| format!("  failed: {}", f.reason()))
                        .unwrap_or_default()
                );
            }
        }
    }
}
