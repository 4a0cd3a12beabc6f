//! The 3D replay of a run for the Rerun viewer (the `rerun` feature): `touchfit run --rrd`
//! and `touchfit replay RUN_DIR --rrd` write an .rrd recording of the arm's link shapes, the
//! parts, the table, the contact points, B's estimates and the Eq. 22 force, on the
//! simulation clock (timeline [`TIMELINE`], seconds).
//!
//! Both commands build the recording from the run's output folder (log.csv, truth.csv,
//! report.json; see [`files`]) after the run, never from inside it: the run's path stays
//! untouched by the feature, a user's own run folder replays exactly as a fresh run does, and
//! the executor never sees the truth the replay draws (B's true pose, the true contacts).
//!
//! Entity paths (see docs/replay.md): [`TABLE`], [`link_path`] (`world/arm/link3`, ...),
//! [`PART_A`], [`PART_B_TRUE`], [`PART_B_NOMINAL`], [`PART_B_ESTIMATE`],
//! [`CONTACTS_SENSED`], [`CONTACTS_TRUE`], [`FORCE`].

mod files;
mod shapes;

pub use files::RunFiles;

use anyhow::{bail, Context, Result};
use nalgebra::Vector3;
use re_sdk::RecordingStream;
use re_sdk_types::archetypes::{
    Arrows3D, Boxes3D, Capsules3D, Cylinders3D, Mesh3D, Points3D, TextLog, Transform3D,
    ViewCoordinates,
};
use re_sdk_types::datatypes::Quaternion;
use shapes::{link_primitive, part_mesh, LinkPrimitive, TriMesh};
use std::path::{Path, PathBuf};
use touchfit::kinematics::{fk, fk_all};
use touchfit::math::{Pose, DOF};
use touchfit::task::{Task, Truth};
use touchfit_lab::{scene_for, PlantProfile, TRUTH_EVERY};

/// The timeline: simulation time (s).
pub const TIMELINE: &str = "sim_time";
/// The table slab (static).
pub const TABLE: &str = "world/table";
/// The held part A, posed by FK of the logged joints through the grasp.
pub const PART_A: &str = "world/part_a";
/// B at its true pose (static; from report.json, the scoring side).
pub const PART_B_TRUE: &str = "world/part_b/true";
/// B at its nominal pose (static).
pub const PART_B_NOMINAL: &str = "world/part_b/nominal";
/// B at the current estimate of x_wb: nominal at t = 0, then each update.
pub const PART_B_ESTIMATE: &str = "world/part_b/estimate";
/// The contact points the estimator used so far (world, from sensed joints).
pub const CONTACTS_SENSED: &str = "world/contacts/sensed";
/// The simulator's strongest contact point of A with B (50 Hz; empty without contact).
pub const CONTACTS_TRUE: &str = "world/contacts/true";
/// The Eq. 22 force estimate as an arrow.
pub const FORCE: &str = "world/force";
/// The steps, as text at each step's first tick.
pub const STEPS: &str = "run/steps";
/// Arrow length per newton of the force estimate (m/N).
pub const FORCE_SCALE_M_PER_N: f64 = 0.01;

/// Link `n`'s (1-based) entity: a transform (FK of the logged joints, DH frame n) and the
/// simulator's collision primitive in that frame.
#[must_use]
pub fn link_path(n: usize) -> String {
    format!("world/arm/link{n}")
}

/// What a recording holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// The .rrd file.
    pub rrd: PathBuf,
    /// The entity paths logged.
    pub entities: Vec<String>,
    /// Time points of the arm (one per [`TRUTH_EVERY`] ticks of log.csv).
    pub frames: usize,
}

/// Writes the replay of the run in `dir` (made from `task`) to `rrd`.
pub fn record_run_dir(task: &Task, truth: &Truth, dir: &Path, rrd: &Path) -> Result<Recorded> {
    let files = RunFiles::read(dir)?;
    if files.task != task.name {
        bail!(
            "{} is a run of task {:?}, not of {:?}: give its task file",
            dir.display(),
            files.task,
            task.name
        );
    }
    let rec = re_sdk::RecordingStreamBuilder::new("touchfit")
        .recording_name(format!("{} ({})", task.name, dir.display()))
        .save(rrd)
        .with_context(|| format!("cannot create {}", rrd.display()))?;
    let mut entities = log_static(&rec, task, truth, &files)?;
    let frames = log_timeline(&rec, task, truth, &files, &mut entities)?;
    rec.flush_blocking()
        .with_context(|| format!("cannot write {}", rrd.display()))?;
    entities.sort();
    entities.dedup();
    Ok(Recorded {
        rrd: rrd.to_path_buf(),
        entities,
        frames,
    })
}

/// The scene the simulator ran (shapes, table), rebuilt from the task like the run built it.
fn sim_scene(task: &Task, truth: &Truth, files: &RunFiles) -> touchfit_sim::Scene {
    // The plant changes masses, friction and sensing, not the shapes drawn here.
    scene_for(task, truth, &files.x_wb_true, 0, &PlantProfile::Ideal).0
}

fn f3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn transform(x: &Pose) -> Transform3D {
    let q = x.rotation.coords;
    Transform3D::from_translation_rotation(
        f3(&x.translation.vector),
        Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32]),
    )
}

fn mesh(m: &TriMesh, rgba: [u8; 4]) -> Mesh3D {
    Mesh3D::new(m.vertices.clone())
        .with_triangle_indices(m.triangles.clone())
        .with_albedo_factor(re_sdk_types::datatypes::Rgba32::from_unmultiplied_rgba(
            rgba[0], rgba[1], rgba[2], rgba[3],
        ))
}

fn quat(q: &nalgebra::UnitQuaternion<f64>) -> Quaternion {
    let c = q.coords;
    Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32])
}

/// Everything that does not move: axes, table, link shapes, part meshes, B's true and
/// nominal poses.
fn log_static(
    rec: &RecordingStream,
    task: &Task,
    truth: &Truth,
    files: &RunFiles,
) -> Result<Vec<String>> {
    let scene = sim_scene(task, truth, files);
    let mut out = Vec::new();
    let mut put = |path: &str, r: Result<(), re_sdk::RecordingStreamError>| -> Result<()> {
        r.with_context(|| format!("cannot log {path}"))?;
        out.push(path.to_string());
        Ok(())
    };
    put(
        "world",
        rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP()),
    )?;
    if let Some(t) = &scene.table {
        let half = t.half_size as f32;
        put(
            TABLE,
            rec.log_static(
                TABLE,
                &Boxes3D::from_centers_and_half_sizes(
                    [[0.0, 0.0, (-t.height_below_shoulder - 0.05) as f32]],
                    [[half, half, 0.05]],
                )
                .with_colors([re_sdk_types::datatypes::Rgba32::from_rgb(150, 120, 90)]),
            ),
        )?;
    }
    for i in 0..DOF {
        let path = link_path(i + 1);
        match link_primitive(&scene.arm, &scene.links, i) {
            Some(LinkPrimitive::Capsule {
                radius,
                length,
                rotation,
            }) => put(
                &path,
                rec.log_static(
                    path.as_str(),
                    &Capsules3D::from_lengths_and_radii([length as f32], [radius as f32])
                        .with_quaternions([quat(&rotation)]),
                ),
            )?,
            Some(LinkPrimitive::Cylinder {
                radius,
                length,
                centre,
                rotation,
            }) => put(
                &path,
                rec.log_static(
                    path.as_str(),
                    &Cylinders3D::from_lengths_and_radii([length as f32], [radius as f32])
                        .with_centers([f3(&centre)])
                        .with_quaternions([quat(&rotation)]),
                ),
            )?,
            // No collider in the simulator: only the frame's transform is logged.
            None => {}
        }
    }
    if let Some(h) = &scene.held {
        let m = part_mesh(&h.shape, &h.name)?;
        put(
            PART_A,
            rec.log_static(PART_A, &mesh(&m, [70, 130, 220, 255])),
        )?;
    }
    let b = scene
        .parts
        .first()
        .context("the task's scene has no fixed part")?;
    let m = part_mesh(&b.shape, &b.name)?;
    for (path, x, rgba) in [
        (PART_B_TRUE, &files.x_wb_true, [80, 180, 80, 255]),
        (PART_B_NOMINAL, &files.x_wb_nominal, [160, 160, 160, 60]),
    ] {
        put(path, rec.log_static(path, &transform(x)))?;
        put(path, rec.log_static(path, &mesh(&m, rgba)))?;
    }
    put(
        PART_B_ESTIMATE,
        rec.log_static(PART_B_ESTIMATE, &mesh(&m, [230, 140, 40, 110])),
    )?;
    Ok(out)
}

/// The time the update of `step` was made: the step's last tick in log.csv.
fn update_time(files: &RunFiles, step: &str) -> Option<f64> {
    files
        .log
        .iter()
        .rev()
        .find(|r| r.step == step)
        .map(|r| r.time)
}

/// Everything on the timeline; returns the arm's time points.
fn log_timeline(
    rec: &RecordingStream,
    task: &Task,
    truth: &Truth,
    files: &RunFiles,
    entities: &mut Vec<String>,
) -> Result<usize> {
    let scene = sim_scene(task, truth, files);
    let x_ea = scene.held.as_ref().map_or(task.x_ea, |h| h.x_ea);
    let err = |path: &str| format!("cannot log {path}");
    let t0 = files.log.first().map_or(0.0, |r| r.time);
    rec.set_duration_secs(TIMELINE, t0);
    rec.log(PART_B_ESTIMATE, &transform(&files.x_wb_nominal))
        .with_context(|| err(PART_B_ESTIMATE))?;
    let mut sensed: Vec<[f32; 3]> = Vec::new();
    for u in &files.updates {
        let t = update_time(files, &u.step).unwrap_or(t0);
        rec.set_duration_secs(TIMELINE, t);
        rec.log(PART_B_ESTIMATE, &transform(&u.x_wb))
            .with_context(|| err(PART_B_ESTIMATE))?;
        sensed.extend(u.contact_points_w.iter().map(f3));
        rec.log(
            CONTACTS_SENSED,
            &Points3D::new(sensed.clone())
                .with_radii([0.003_f32])
                .with_colors([re_sdk_types::datatypes::Rgba32::from_rgb(230, 60, 60)]),
        )
        .with_context(|| err(CONTACTS_SENSED))?;
    }
    if !files.updates.is_empty() {
        entities.push(CONTACTS_SENSED.to_string());
    }
    log_true_contacts(rec, files)?;
    entities.push(CONTACTS_TRUE.to_string());
    entities.push(PART_B_ESTIMATE.to_string());
    let mut frames = 0;
    let mut step = "";
    let mut truth_at = 0;
    for (k, row) in files.log.iter().enumerate() {
        rec.set_duration_secs(TIMELINE, row.time);
        if row.step != step {
            step = &row.step;
            rec.log(STEPS, &TextLog::new(format!("step {step}")))
                .with_context(|| err(STEPS))?;
        }
        if k % TRUTH_EVERY != 0 && k + 1 != files.log.len() {
            continue;
        }
        frames += 1;
        for (i, x) in fk_all(&task.arm, &row.q).iter().enumerate() {
            let path = link_path(i + 1);
            rec.log(path.as_str(), &transform(x))
                .with_context(|| err(&path))?;
        }
        let x_wa = fk(&task.arm, &row.q) * x_ea;
        rec.log(PART_A, &transform(&x_wa))
            .with_context(|| err(PART_A))?;
        // The arrow starts at the simulator's contact point when A touches B, else at A.
        while truth_at + 1 < files.truth.len() && files.truth[truth_at + 1].time <= row.time {
            truth_at += 1;
        }
        let origin = files
            .truth
            .get(truth_at)
            .filter(|s| s.time <= row.time)
            .and_then(|s| s.contact_b)
            .map_or(x_wa.translation.vector, |c| {
                files.x_wb_true.transform_point(&c.into()).coords
            });
        let arrows = match row.force_w {
            Some(f) => Arrows3D::from_vectors([f3(&(f * FORCE_SCALE_M_PER_N))])
                .with_origins([f3(&origin)])
                .with_colors([re_sdk_types::datatypes::Rgba32::from_rgb(240, 200, 0)]),
            None => Arrows3D::from_vectors(Vec::<[f32; 3]>::new()),
        };
        rec.log(FORCE, &arrows).with_context(|| err(FORCE))?;
    }
    if frames > 0 {
        entities.extend((1..=DOF).map(link_path));
        entities.extend([PART_A.to_string(), FORCE.to_string(), STEPS.to_string()]);
    }
    Ok(frames)
}

/// truth.csv's contact point of A with B, in the world, at each row.
fn log_true_contacts(rec: &RecordingStream, files: &RunFiles) -> Result<()> {
    for s in &files.truth {
        rec.set_duration_secs(TIMELINE, s.time);
        let pts: Vec<[f32; 3]> = s
            .contact_b
            .iter()
            .map(|c| f3(&files.x_wb_true.transform_point(&(*c).into()).coords))
            .collect();
        rec.log(
            CONTACTS_TRUE,
            &Points3D::new(pts)
                .with_radii([0.004_f32])
                .with_colors([re_sdk_types::datatypes::Rgba32::from_rgb(40, 200, 240)]),
        )
        .with_context(|| format!("cannot log {CONTACTS_TRUE}"))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
